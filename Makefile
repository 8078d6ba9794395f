# The two commands of README.md: `make run` and `make test`. Both create the
# project's own virtual environment (.venv) on first use and reuse it after.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

export MUJOCO_GL ?= egl

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[dev]'
	touch $(STAMP)

.PHONY: venv run test bench
venv: $(STAMP)

run: $(STAMP)
	$(VENV)/bin/flexsim compare --out out/compare

test: $(STAMP)
	$(VENV)/bin/python -m pytest

bench: $(STAMP)
	$(VENV)/bin/python scripts/bench.py
