# Everything installs into .venv; only python3 (>= 3.10), git and make are needed.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= runs
# `make experiment OVERWRITE=1` replaces an earlier run (otherwise it is refused)
OVERWRITE ?=
FLAGS := $(if $(OVERWRITE),--overwrite,)

.PHONY: venv experiment experiments test lint bench clean

venv: $(STAMP)

$(STAMP): requirements.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

## Experiment 1 end to end through the ROS nodes: bag, summary.json, figures
experiment: venv
	$(VENV)/bin/vfo_avoid experiment config/experiment1.yaml --out $(OUT)/experiment1 $(FLAGS)

## All five experiments
experiments: venv
	for n in 1 2 3 4 5; do \
	  $(VENV)/bin/vfo_avoid experiment config/experiment$$n.yaml --out $(OUT)/experiment$$n $(FLAGS) \
	  || exit 1; done

test: venv
	$(PY) -m pytest

lint: venv
	$(PY) -m ruff check .

## The control-step and simulator benchmark: writes benchmarks/results/core.json
bench: venv
	$(PY) -m benchmarks.core

clean:
	rm -rf $(VENV) build install log $(OUT) *.egg-info
