# rfseek: `make run` and `make test` set themselves up on a fresh machine with Python 3.11+.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
OUT    ?= out
# The CPU build of torch that the sb3 extra (and its CI test) uses; installed before the extra
# so that pip does not fetch a multi-GB CUDA build.
TORCH  ?= torch==2.13.0

.PHONY: run reproduce test lint docs bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.run-installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.dev-installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet '$(TORCH)'
	$(BIN)/python -m pip install --quiet -e '.[dev,sb3,rt,docs,tune,data,team]'
	$(BIN)/python -m pip install --quiet --no-deps -e examples/my_navigator
	touch $@ $(VENV)/.run-installed $(VENV)/.docs-installed

## run: the main job on the built-in defaults: reproduce the paper (quick preset, minutes)
run: $(VENV)/.run-installed
	$(BIN)/rfseek reproduce --preset quick --out $(OUT)/reproduce-quick

## reproduce: the full paper preset (1000 episodes per point)
reproduce: $(VENV)/.run-installed
	$(BIN)/rfseek reproduce --preset paper --out $(OUT)/reproduce-paper

## test: lint, type-check and the full test suite
test: $(VENV)/.dev-installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
	$(BIN)/python -m pytest -n auto --dist loadgroup

$(VENV)/.docs-installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[docs]'
	touch $@

lint: $(VENV)/.dev-installed
	$(BIN)/ruff check . && $(BIN)/ruff format --check . && $(BIN)/mypy

## docs: the documentation site (MkDocs Material) into site/, warnings as errors
docs: $(VENV)/.docs-installed
	NO_MKDOCS_2_WARNING=1 $(BIN)/python -m mkdocs build --strict --site-dir site

## bench: speed benchmarks (not part of the test suite)
bench: $(VENV)/.dev-installed
	$(BIN)/python -m pytest benchmarks --benchmark-only -p no:xdist

clean:
	rm -rf $(VENV) $(OUT) site .pytest_cache .mypy_cache .ruff_cache
