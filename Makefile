# rl-mapping: every command a user needs. `make install && make test` on a fresh clone.
PY      := .venv/bin/python
PROFILE ?= paper
SEEDS   ?= 1
TRAIN   ?= 1
MAZE    ?= 0
SENSOR  ?= local
EPISODES ?= 4000

.PHONY: install test lint format bench reproduce-table multiagent clean

.venv/.installed: requirements.txt pyproject.toml
	python3 -m venv .venv
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-build-isolation -e ".[gym,sweep]"
	touch $@

install: .venv/.installed

test: install
	$(PY) -m pytest

lint: install
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy

format: install
	$(PY) -m ruff check --fix .
	$(PY) -m ruff format .

bench: install
	$(PY) -m rl_mapping.bench
	$(PY) -m rl_mapping.readme

reproduce-table: install
	$(PY) -m rl_mapping.reproduce --profile $(PROFILE) --seeds $(SEEDS) --train $(TRAIN) --maze $(MAZE)
	$(PY) -m rl_mapping.readme

multiagent: install
	$(PY) -m rl_mapping.multiagent --sensor $(SENSOR) --episodes $(EPISODES)
	$(PY) -m rl_mapping.readme

clean:
	rm -rf outputs multirun .pytest_cache
