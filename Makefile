# Two entry points a fresh machine needs: `make run` (set up, then a quick tournament of the shipped agents)
# and `make test` (set up, then lint and the whole test suite). `make compat` checks that the playing side runs on
# the reference framework's pins (MuJoCo 3.1.1, numpy 1.26) in a second venv; CI runs it after `make test`.
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
COMPAT_VENV ?= .venv-compat
COMPAT_BIN := $(COMPAT_VENV)/bin

.PHONY: setup run test lint bench clean compat compat-setup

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

$(COMPAT_VENV)/.installed: compat/requirements.txt
	rm -rf $(COMPAT_VENV)
	$(PY) -m venv $(COMPAT_VENV)
	$(COMPAT_BIN)/pip install -q -r compat/requirements.txt
	touch $@

compat-setup: $(COMPAT_VENV)/.installed

# the controller's tests on the pins, then every shipped version closed-loop against the main venv's world (whose
# scene needs a newer MuJoCo)
compat: setup compat-setup
	PYTHONPATH=$(CURDIR) $(COMPAT_BIN)/python -m pytest -p no:cacheprovider tests/control/test_atacom.py
	MUJOCO_GL=egl $(BIN)/python compat/check_playing_side.py --venv $(COMPAT_VENV)

bench: setup
	$(BIN)/python benchmarks/arena.py

clean:
	rm -rf $(VENV) $(COMPAT_VENV) .pytest_cache .ruff_cache
