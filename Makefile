# rl-mapping: every command a user needs. `make install && make test` on a fresh clone.
PY      := .venv/bin/python
PROFILE ?= paper
SEEDS   ?=
TRAIN   ?= 1
MAZE    ?= 0
SHIP    ?= 0
PUBLISH ?= 0
MAPS    ?= 200
SENSOR  ?= local
EPISODES ?= 4000
# TORCH=cuda: PyPI's torch wheel (on Linux it bundles CUDA; several GB) instead of the CPU
# build that requirements.txt's exact pin finds (back to CPU: rm -rf .venv; make install).
TORCH   ?= cpu
# The tests compile the package and pytest rewrites their asserts: cached under .venv/ (also
# where PYTHONDONTWRITEBYTECODE is set), so a run after the first skips both (~5 s a worker).
CACHED  := PYTHONDONTWRITEBYTECODE= PYTHONPYCACHEPREFIX=$(CURDIR)/.venv/pycache

.PHONY: install test test-all research-test lint bench-recipe format bench tune verify reproduce-table train-paper train-rl train-settings ablations multiagent clean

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
	$(CACHED) OMP_NUM_THREADS=1 $(PY) -m pytest -m "not slow" -n auto  # a process a core, one thread each

test-all: install  # the full suite, as CI runs it (~7 min; the 15 slowest tests named at the end)
	$(CACHED) OMP_NUM_THREADS=1 $(PY) -m pytest -n auto --durations=15  # 10.6 min on one process

research-test: install  # the trials' own tests (research/README.md; ~2 min): in CI, not in make test
	$(CACHED) OMP_NUM_THREADS=1 $(PY) -m pytest research/tests -n auto

lint: install
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy

format: install
	$(PY) -m ruff check --fix .
	$(PY) -m ruff format .

bench-recipe: install  # ~4 min idle: the reward recipe's section of results/bench.json alone
	$(PY) -m scripts.bench_recipe

bench: install  # ~15 min on an idle machine; SLICE=10000 also times a train-paper slice (~40 min)
	$(PY) -m scripts.bench $(if $(SLICE),--slice $(SLICE))
	$(PY) -m scripts.readme

# Writes outputs/tables/<profile>/; PUBLISH=1 (a maintainer's flag) rewrites the committed
# pages in results/ and the README's generated blocks instead.
reproduce-table: install
	$(PY) -m rl_mapping.experiments --profile $(PROFILE) $(if $(SEEDS),--seeds $(SEEDS)) --train $(TRAIN) --maze $(MAZE) --ship $(SHIP) --publish $(PUBLISH)
	$(if $(filter 1,$(PUBLISH)),$(PY) -m scripts.readme)

verify: install  # Table 1 checked map for map on its first MAPS held-out maps (~3 min at 200)
	$(PY) -m rl_mapping.run.verify --maps $(MAPS)

# The paper profile's learned runs, one process per architecture side by side (one thread
# each: on 2 cores this beats one process after the other); resumable, and
# `make reproduce-table` reuses what they finished.
train-paper: install  # fails if either process fails (e.g. stopped: resumable)
	OMP_NUM_THREADS=1 $(PY) -m rl_mapping.experiments --profile paper $(if $(SEEDS),--seeds $(SEEDS)) --train-only mlp & mlp=$$!; \
	OMP_NUM_THREADS=1 $(PY) -m rl_mapping.experiments --profile paper $(if $(SEEDS),--seeds $(SEEDS)) --train-only cnn & cnn=$$!; \
	wait $$mlp; a=$$?; wait $$cnn; b=$$?; test $$a -eq 0 -a $$b -eq 0

# The rl profile's seeds (its headline recipe, the first of conf/table/rl.yaml), two processes
# at a time with one thread each, each `python train.py +experiment=<recipe> seed=S`: resumable,
# and `make reproduce-table PROFILE=rl` adopts what they finished.
train-rl: install
	seq 0 $$(( $(or $(SEEDS),3) - 1 )) | xargs -P 2 -I{} env OMP_NUM_THREADS=1 \
	  $(PY) train.py +experiment=$$($(PY) -m rl_mapping.experiments.learned --headlines rl) seed={}

# The settings profile's seeds (each setting's headline recipe in conf/table/settings.yaml;
# SETTINGS picks some, e.g. SETTINGS="drones2"), two processes at a time with one thread each.
train-settings: install
	for i in $$(seq 0 $$(( $(or $(SEEDS),3) - 1 ))); do \
	  for r in $$($(PY) -m rl_mapping.experiments.learned --headlines settings $(SETTINGS)); do \
	    echo "$$r $$i"; done; done | \
	  xargs -P 2 -L 1 sh -c 'OMP_NUM_THREADS=1 $(PY) train.py +experiment=$$0 seed=$$1'

ablations: install  # the paper's A2C one change at a time, 3 seeds each (~1.5 h here)
	$(PY) -m rl_mapping.experiments.ablations
	$(PY) -m scripts.readme

# EPISODES=0 KEEP=results/multiagent.json: the planners anew beside the MLP rows of that record
# (KEEP_PLANNERS=1: its planner rows too, the page re-drawn with the tables' round-two rows;
# REMAKE="sweep_carry_on": those planner rows anew at their tuned options, the rest kept)
multiagent: install
	$(PY) -m rl_mapping.experiments.multiagent --sensor $(SENSOR) --episodes $(EPISODES) $(if $(KEEP),--keep-learned $(KEEP)) $(if $(KEEP_PLANNERS),--keep-planners) $(if $(REMAKE),--remake $(REMAKE))
	$(PY) -m scripts.readme

clean:
	rm -rf outputs multirun .pytest_cache

# The planners' settings chosen on each setting's validation maps (conf/table/tuning.yaml),
# two settings at a time with one thread each: results/tuning/<setting>.json and README.md.
tune: install
	echo paper maze range drones2 drones4 | tr ' ' '\n' | xargs -P 2 -I{} $(PY) -m rl_mapping.run.tuning --setting {}
	$(PY) -m rl_mapping.run.tuning --render
