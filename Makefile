# shipstudy: `make help` lists the targets.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
ARGS ?=
PYTEST_ARGS ?=

.DEFAULT_GOAL := help
.PHONY: help install test check lint study run report bench clean clean-cache

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-11s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml setup.py
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,bem]'
	touch $(STAMP)

install: $(STAMP) ## create .venv and install -e .[dev,bem] (skipped when up to date)

lint: install ## ruff check
	$(BIN)/ruff check .

test: install ## ruff, then the whole pytest suite (two workers; PYTEST_ARGS='-n 0' for one), slowest listed
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder --durations=20 $(PYTEST_ARGS)

check: install ## the inner loop: ruff, then the suite without its slow-marked tests
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder -m "not slow" --durations=10 $(PYTEST_ARGS)

study: install ## run the full paper study (study=paper), then its report
	$(BIN)/python -m pipeline.run study=paper $(ARGS)
	$(BIN)/python -m pipeline.report study=paper $(ARGS)

run: install ## run the pipeline with any overrides: make run ARGS='sweep=speed load.m=20'
	$(BIN)/python -m pipeline.run $(ARGS)

report: install ## build the report of a run: make report ARGS='study=paper'
	$(BIN)/python -m pipeline.report $(ARGS)

bench: install ## benchmarks: the solver vs solve_ivp, runner throughput, memory; writes results/bench/bench.json
	$(BIN)/python -m benchmarks.run_all $(ARGS)

clean-cache: install ## remove the result cache, results/.cache (ARGS='results_dir=DIR' for another)
	$(BIN)/python -m pipeline.cache prune --all $(ARGS)

clean: ## remove caches (keeps .venv and results)
	rm -rf .pytest_cache .ruff_cache .hypothesis
	find . -name __pycache__ -type d -prune -not -path './.venv/*' -exec rm -rf {} +
