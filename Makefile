# The two commands of the README. Each creates the virtual environment when it is missing or stale.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
export PATH := $(CURDIR)/$(BIN):$(PATH)
export MLFLOW_DISABLE_TELEMETRY := true
export DVC_NO_ANALYTICS := 1

.PHONY: run test test-cluster venv clean-outputs

venv: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	@# --no-compile: Python compiles the modules a stage imports on first use instead of every installed file
	@# (benchmarks/bench_venv.sh: install + first import about twice as fast)
	$(BIN)/python -m pip install --quiet --no-compile -e '.[dev]'
	@touch $(STAMP)

## run: the whole pipeline on the simulated rig (profile from params.yaml, default full)
run: $(STAMP)
	@$(BIN)/python -m smasense.preflight
	$(BIN)/dvc repro

## test: the test suite
test: $(STAMP)
	$(BIN)/python -m pytest

## test-cluster: the launcher tests with the optional `cluster` extra (Ray, submitit; heavy) in .venv-cluster,
## including a two-job multirun on a local Ray cluster
test-cluster:
	@test -x .venv-cluster/bin/python || $(PYTHON) -m venv .venv-cluster
	.venv-cluster/bin/python -m pip install --quiet -e '.[dev,cluster]'
	.venv-cluster/bin/python -m pytest tests/nets/test_launchers.py

## clean-outputs: remove pipeline outputs (data/raw, reports, ...) but not the venv
clean-outputs:
	rm -rf data/raw data/interim data/processed reports mlflow.db
