# Every target does its own set-up: a fresh machine needs only python3 (>= 3.10).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

## demo: build the FMUs, run the seed experiments, write results/ and plots
demo: $(STAMP)
	$(BIN)/vbfmu demo --out results

## test: lint, then the whole test suite
test: $(STAMP) lint
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy --follow-imports=silent --ignore-missing-imports vbfmu/api.py vbfmu/results.py vbfmu/vehicles.py

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) fmus/*.fmu results .pytest_cache
