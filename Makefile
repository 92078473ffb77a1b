# rl-mapping: every command a user needs. `make install && make test` on a fresh clone.
PY      := .venv/bin/python
PROFILE ?= paper
SEEDS   ?=
TRAIN   ?= 1
MAZE    ?= 0
SHIP    ?= 0
SENSOR  ?= local
EPISODES ?= 4000
# TORCH=cuda: PyPI's torch wheel (on Linux it bundles CUDA; several GB) instead of the CPU
# build that this project's machines keep on disk (back to CPU: rm -rf .venv; make install).
TORCH   ?= cpu

.PHONY: install test test-all lint format bench reproduce-table train-paper ablations multiagent clean

.venv/.installed: requirements.txt pyproject.toml
	python3 -m venv .venv
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-build-isolation -e ".[gym,sweep]"
	touch $@

.venv/.torch-$(TORCH): .venv/.installed
ifeq ($(TORCH),cuda)
	PIP_FIND_LINKS= $(PY) -m pip install -q --force-reinstall --no-deps "torch==2.13.0"
	$(PY) -c "import torch; print('torch', torch.__version__, 'CUDA', torch.version.cuda)"
endif
	rm -f .venv/.torch-*
	touch $@

install: .venv/.torch-$(TORCH)

test: install      # the edit-test loop: everything but the tests marked slow (~1 min)
	$(PY) -m pytest -m "not slow"

test-all: install  # the full suite, as CI runs it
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
	$(PY) -m rl_mapping.reproduce --profile $(PROFILE) $(if $(SEEDS),--seeds $(SEEDS)) --train $(TRAIN) --maze $(MAZE) --ship $(SHIP)
	$(PY) -m rl_mapping.readme

# The paper profile's learned runs, one process per architecture side by side (one thread
# each: on 2 cores this beats one process after the other); resumable, and
# `make reproduce-table` reuses what they finished.
train-paper: install  # fails if either process fails (e.g. stopped: resumable)
	OMP_NUM_THREADS=1 $(PY) -m rl_mapping.reproduce --profile paper $(if $(SEEDS),--seeds $(SEEDS)) --train-only mlp & mlp=$$!; \
	OMP_NUM_THREADS=1 $(PY) -m rl_mapping.reproduce --profile paper $(if $(SEEDS),--seeds $(SEEDS)) --train-only cnn & cnn=$$!; \
	wait $$mlp; a=$$?; wait $$cnn; b=$$?; test $$a -eq 0 -a $$b -eq 0

ablations: install  # the paper's A2C one change at a time, 3 seeds each (~1.5 h here)
	$(PY) -m rl_mapping.ablations
	$(PY) -m rl_mapping.readme

multiagent: install
	$(PY) -m rl_mapping.multiagent --sensor $(SENSOR) --episodes $(EPISODES)
	$(PY) -m rl_mapping.readme

clean:
	rm -rf outputs multirun .pytest_cache
