# Two entry points a fresh machine needs: `make run` (set up, then a quick tournament of the shipped agents)
# and `make test` (set up, then lint and the whole test suite).
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin

.PHONY: setup run test lint bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	# torch first, as the CPU wheel, so that stable-baselines3 does not pull a CUDA build
	$(BIN)/pip install -q torch==2.13.0

$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e '.[test]'
	touch $@

setup: $(VENV)/.installed

run: setup
	MUJOCO_GL=egl $(BIN)/airhockey tournament

test: setup
	$(BIN)/ruff check .
	MUJOCO_GL=egl $(BIN)/python -m pytest -n 2 tests

bench: setup
	$(BIN)/python benchmarks/arena.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
