# Developer commands. Everything runs from the project's own virtualenv, made on demand.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
VENV45 := .venv-bpy45
PY := $(VENV)/bin/python
PY45 := $(VENV45)/bin/python

.PHONY: venv venv45 demo test test45 build bench samples ci clean

venv: $(VENV)/.installed
$(VENV)/.installed: requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements.txt
	touch $@

venv45: $(VENV45)/.installed
$(VENV45)/.installed: requirements-bpy45.txt
	$(PYTHON) -m venv $(VENV45)
	$(PY45) -m pip install --quiet -r requirements-bpy45.txt
	touch $@

demo: venv
	$(PY) tools/demo.py

test: venv
	$(PY) -m pytest

test45: venv45
	$(PY45) -m pytest -m blender

build: venv
	$(PY) tools/build_extension.py

bench: venv
	$(PY) -m motion_planner.bench

samples: venv
	$(PY) sample_blends/build_samples.py

ci: test build test45

clean:
	rm -rf dist demo_output .pytest_cache
