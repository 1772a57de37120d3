# hmp: every target sets up what it needs on a fresh machine (apt packages, .venv, Python packages).
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
HMP := $(VENV)/bin/hmp
STAMP := $(VENV)/.installed
PROFILE ?= full
SEEDS ?= $(if $(filter quick,$(PROFILE)),2,5)
JOBS ?= $(shell nproc)
RESUME ?= 1
FORCE ?=
APT_PACKAGES := xvfb xauth libx11-6 libxext6 libxrender1 libxcb1 libatomic1 libgl1 libglx-mesa0 libgl1-mesa-dri

.PHONY: setup test demo net bench-env bench-learn sb3-example reproduce-table2 direct-tables clean-venv

# System packages: Xvfb runs sumo-gui headless for replay screenshots. Installed only if missing.
.apt.stamp:
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing apt packages:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	fi
	@touch $@

# torch is installed first and pinned: any other torch pin pulls a multi-GB CUDA build.
$(STAMP): pyproject.toml .apt.stamp
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e ".[test,ray,media,tensorboard]"
	@touch $@

setup: $(STAMP)

# The suite on every core, at most 8 (pytest-xdist; each test's files and SUMO ports are its own); a module
# whose tests share an expensive module-scoped fixture is an xdist_group, run by one worker. TEST_JOBS=0 runs
# it in this one process.
TEST_JOBS ?= $(shell n=$$(nproc); echo $$(( n > 8 ? 8 : n )))
test: $(STAMP)
	$(PY) -m pytest -n $(TEST_JOBS) --dist loadgroup

demo: $(STAMP)
	$(HMP) demo --episodes 5

net: $(STAMP)
	cd sumo_net && $$(../$(PY) -c "import sumolib; print(sumolib.checkBinary('netconvert'))") -c intersection.netccfg

bench-env: $(STAMP)
	$(HMP) bench env

bench-learn: $(STAMP)
	$(HMP) bench learn

# An outside learner on hmp: Stable-Baselines3 TD3 on stage 0 with normalize_obs=True (minutes).
sb3-example: $(STAMP)
	$(PY) examples/sb3_td3.py

clean-venv:
	rm -rf $(VENV) .apt.stamp

# The main job: Table II. PROFILE=quick gives a first look in minutes; full is the paper's schedule.
# Runs that finished before (the committed ones in experiments/results/runs included) are kept and
# unfinished ones continued (RESUME=1, the default); FORCE=1 reruns every run from scratch.
# With the full profile, Table II and the comparisons (comparisons.md) carry the committed mps-shared-critic
# runs as a labelled extra column: a variant chosen on test-stage pilots.
VARIANTS ?= $(if $(filter full,$(PROFILE)),--variant mps-shared-critic=experiments/results/mps-shared-critic/runs,)
# With the full profile it also rebuilds the tables of the committed greedy-evaluation reruns (issue 28:
# DDPG and MPs at the defaults with greedy checkpoint evaluations in the test stage; their own README), and
# the learner screen's table from its committed runs (issue 41; experiments/learner_screen/README.md).
GREEDY_RERUNS := experiments/results/greedy-reruns/runs
reproduce-table2: $(STAMP)
	$(HMP) reproduce --profile $(PROFILE) --seeds $(SEEDS) --jobs $(JOBS) $(if $(FORCE),--force,$(if $(RESUME),--resume,)) $(VARIANTS)
	$(if $(filter full,$(PROFILE)),$(HMP) table $(GREEDY_RERUNS),)
	$(if $(filter full,$(PROFILE)),$(PY) experiments/learner_screen.py table >/dev/null,)

# The direct profile's tables (issue 32): `hmp table` of its committed runs, then each learner staged (the
# greedy reruns, same machine) beside direct on paired seeds (staged_vs_direct.md and .csv; its README).
DIRECT := experiments/results/direct
direct-tables: $(STAMP)
	$(HMP) table $(DIRECT)/runs
	$(PY) experiments/staged_vs_direct.py experiments/results/greedy-reruns experiments/results $(DIRECT)
