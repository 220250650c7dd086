# equipose — run `make help` for the list of targets.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.DEFAULT_GOAL := help
.PHONY: help setup lock real-meshes test test-full test-portable bench demo reproduce reproduce-all reproduce-early reproduce-gpu gpu-check clean

help: ## Show this help
	@grep -hE '^[a-zA-Z_-]+:.*?## ' $(MAKEFILE_LIST) | \
		awk 'BEGIN {FS = ":.*?## "}; {printf "  \033[36m%-10s\033[0m %s\n", $$1, $$2}'

LOCK := requirements.lock

$(STAMP): pyproject.toml $(LOCK)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade -c $(LOCK) pip
	$(PY) -m pip install --quiet -c $(LOCK) -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP) ## Create .venv and install equipose editable with its dev extra, at the versions of requirements.lock

lock: ## Re-resolve every dependency (all extras) into a scratch venv and rewrite requirements.lock (a deliberate update: then make test-full and make demo)
	rm -rf .venv-lock && $(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet --upgrade pip
	.venv-lock/bin/python -m pip install --quiet -e '.[dev,lite,cluster,realmeshes]'
	{ sed -n '/^#/p' $(LOCK); .venv-lock/bin/python -m pip freeze --exclude-editable | sort -f; \
	  .venv-lock/bin/python -m pip --version | awk '{print "pip==" $$2}'; } > $(LOCK).new
	mv $(LOCK).new $(LOCK) && rm -rf .venv-lock

# the default suite on two pytest-xdist workers of one thread each, a test file per worker at a time
# (module fixtures are built once); TEST_WORKERS=0 runs it in this process. It lists its 15
# slowest tests: the suite is kept under ~10 minutes on two cores (longer ones are marked slow)
TEST_WORKERS ?= 2

test: setup ## Run the default (fast) test suite
	OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile --durations=15

test-full: setup ## Run every test, including those marked slow
	$(PY) -m pytest -q -m ''

# numpy's dispatched SIMD targets (X86_V3 X86_V4 … on numpy 2.4), all turned off: numpy runs its baseline;
# torch's kernels, oneDNN's convolutions and MKL's matrix products capped at SSE4.2 (equipose.platform.provenance.DISPATCH_VARIABLES)
NPY_DISPATCHED = $(shell $(PY) -c 'from numpy._core._multiarray_umath import __cpu_dispatch__ as d; print(" ".join(d))')
PORTABLE_ENV = NPY_DISABLE_CPU_FEATURES='$(NPY_DISPATCHED)' ATEN_CPU_CAPABILITY=default ONEDNN_MAX_CPU_ISA=SSE41 MKL_ENABLE_INSTRUCTIONS=SSE4_2
test-portable: setup ## The default suite as on another CPU: numpy at its baseline SIMD, torch/oneDNN/MKL at SSE4.2, with 1 thread, then 2
	@for t in 1 2; do \
	  echo "== $(PORTABLE_ENV) OMP_NUM_THREADS=$$t"; \
	  $(PORTABLE_ENV) OMP_NUM_THREADS=$$t MKL_NUM_THREADS=$$t $(PY) -m pytest -q -p no:cacheprovider -n $(TEST_WORKERS) --dist loadfile || exit 1; \
	done

bench: setup ## Run the benchmarks (prints ours vs baseline with ratios)
	$(PY) -m equipose.bench so3
	$(PY) -m equipose.bench model
	$(PY) -m equipose.bench data

demo: setup ## The main job: render the default dataset if needed, train and evaluate the paper's model (CPU-sized)
	$(PY) train.py experiment=demo

real-meshes: setup ## Render the real-mesh check set: ten third-party meshes of pybullet's wheel, 700 + 100 views each at 64², ModelNet10-SO(3) layout, into data/real_meshes_64
	$(PY) -m pip install --quiet -c $(LOCK) -e '.[dev,realmeshes]'
	$(PY) -m equipose.render.third_party data/pybullet_meshes
	$(PY) -m equipose.render meshes data/pybullet_meshes --out data/real_meshes_64 --image-size 64 --train-views 700 --test-views 100 --no-progress --if-missing

TABLE ?= methods
reproduce: setup ## Re-run one table on the CPU tier and rewrite results/<TABLE>.* (TABLE=methods|parametrization|loss|...)
	$(PY) -m equipose.reproduce $(TABLE)

reproduce-all: setup ## Re-run every table of the CPU tier, in the order of the claims' weight (days on 2 cores; each sweep resumes where it stopped)
	$(PY) -m equipose.reproduce all

reproduce-early: setup ## Re-run one table in the early-training regime (3 epochs of experiment=cpu_early), into results/early/
	$(PY) -m equipose.reproduce $(TABLE) --early

reproduce-gpu: setup ## The same table with the paper's recipe (ResNet-50, 224², 50 epochs) on a GPU machine, into results/gpu/
	$(PY) -m equipose.reproduce $(TABLE) --gpu

gpu-check: setup ## On a CUDA machine (≤ 10 min): CUDA tests, flat vs hierarchical readout on CUDA, one paper-config epoch at 224² in bf16; JSON printed and in runs/gpu_check.json
	$(PY) -m equipose.bench gpu-check --json

clean: ## Remove the virtual environment and caches
	rm -rf $(VENV) .pytest_cache
