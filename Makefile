# Developer commands. Everything runs from the project's own virtualenv, made on demand.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
VENV45 := .venv-bpy45
PY := $(VENV)/bin/python
PY45 := $(VENV45)/bin/python
# The outside checkers the export tests use: Debian packages where the command is missing, and the
# Khronos glTF-Validator from npm, pinned, under the virtualenv (no global npm install).
GLTF_VALIDATOR := gltf-validator@2.0.0-dev.3.10
APT_PACKAGES = $(if $(shell command -v node),,nodejs) $(if $(shell command -v npm),,npm) \
	$(if $(shell command -v assimp),,assimp-utils)

.PHONY: venv venv45 tools demo test test45 lint build bench samples ci clean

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

tools: $(VENV)/node_modules/gltf-validator/.pinned

$(VENV)/node_modules/gltf-validator/.pinned: Makefile
	@if [ -n "$(strip $(APT_PACKAGES))" ]; then \
	  if [ "$$(id -u)" != 0 ]; then echo "make tools: run as root, or: sudo apt-get install $(APT_PACKAGES)"; exit 1; fi; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $(APT_PACKAGES); \
	fi
	mkdir -p $(VENV)
	npm install --prefix $(VENV) --no-audit --no-fund --silent $(GLTF_VALIDATOR)
	touch $@

demo: venv
	$(PY) tools/demo.py

test: venv
	$(PY) -m pytest

# ruff (lint and format check) over everything; mypy over the core (settings in pyproject.toml)
lint: venv
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy

test45: venv45
	$(PY45) -m pytest -m blender

build: venv
	$(PY) tools/build_extension.py

bench: venv
	$(PY) -m motion_planner.bench

samples: venv
	$(PY) sample_blends/build_samples.py

ci: tools lint test build test45

clean:
	rm -rf dist demo_output .pytest_cache
