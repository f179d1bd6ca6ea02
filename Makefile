# smaga: every target works on a fresh clone with nothing installed.
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.smaga-setup
PYTEST_ARGS ?=
# pytest-xdist processes for `make test` (1: serial, in one process; auto: one per core)
TEST_WORKERS ?= 2

.PHONY: help setup setup-cuda gpu-check constraints browser run ablations presets test test-slow params check-params clean-outputs

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed 's/:.*## /\t/' | expand -t 18

setup: $(STAMP) browser ## create .venv (CPU torch first, then smaga[dev]); quick when done
$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -c constraints.txt -e '.[dev]'
	touch $(STAMP)

setup-cuda: $(STAMP) ## on a CUDA machine: setup, plus smaga's `cuda` extra (gsplat, built with nvcc on first use)
	$(BIN)/pip install -q -c constraints.txt -e '.[dev,cuda]'

gpu-check: ## on a CUDA machine: setup-cuda, the GPU tests, the cuda bench and the tiny pipeline (scripts/gpu_check.sh)
	scripts/gpu_check.sh

constraints: ## re-pin constraints.txt to the versions installed in .venv (after changing pyproject.toml)
	{ sed -n '1,/^# Regenerate/p' constraints.txt; $(BIN)/pip freeze --exclude-editable | grep -v '^torch=='; } > constraints.txt.tmp
	mv constraints.txt.tmp constraints.txt

browser: ## Debian's chromium (the report test opens the page headless); quick when present
	@test -x /usr/bin/chromium || (apt-get update && apt-get install -y --no-install-recommends chromium)

run: setup ## the full pipeline on the embedded default subject (dvc repro)
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/dvc repro

ablations: setup ## the paper's ablation tables: one cached DVC stage per row, then reports/ablations/
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/dvc repro pipelines/ablations/dvc.yaml

presets: setup ## every preset of presets.subjects through the pipeline, then reports/presets/ (after make run)
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/dvc repro pipelines/presets/dvc.yaml

plots: setup ## `dvc plots show` as reports/plots/index.html, drawn with no network (Vega inline, smaga.report.dvc_plots)
	$(BIN)/python -m smaga.report.dvc_plots build/dvc_plots.html
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/dvc plots show --html-template build/dvc_plots.html -o reports/plots

exps: setup ## `dvc exp show`: per experiment, its headline figures (reports/headline.json), stage times, tau_v
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/dvc exp show --md --no-pager --drop '.*' --keep '^(Experiment|Created|headline\..*|smad\.tau_v|profile\.name|.*seconds(\.total)?)$$'

# --dist loadfile keeps each test file on one worker, in order: a module's tests share its fixtures' state
test: setup ## the test suite (slow tests excluded), in TEST_WORKERS processes
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/pytest -q -m "not slow" $(if $(filter 1,$(TEST_WORKERS)),,-n $(TEST_WORKERS) --dist loadfile) $(PYTEST_ARGS)

test-slow: setup ## only the slow tests
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/pytest -q -m slow $(PYTEST_ARGS)

params: setup ## compose conf/ into params.yaml (the file dvc reads)
	$(BIN)/smaga params > params.yaml.tmp && mv params.yaml.tmp params.yaml

check-params: setup ## fail when params.yaml has drifted from conf/
	$(BIN)/smaga params | diff -u params.yaml -
