# Two commands for a fresh machine: `make demo` and `make test` (both run `make setup` first).
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
WS := ros2_ws
STAMPS := .stamps
PKGS := hgb_sensors hgb_injection hgb_model hgb_identification
SRC_FILES := $(shell find src -type f -not -path '*/__pycache__/*' -not -name '*.pyc' -not -path '*.egg-info*' 2>/dev/null)
SETUP_FILES := $(foreach p,$(PKGS),src/$(p)/setup.py src/$(p)/setup.cfg src/$(p)/package.xml)
# DDS isolation: localhost-only discovery everywhere the Makefile runs ROS.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export COLCON_DEFAULTS_FILE := $(CURDIR)/$(WS)/colcon_defaults.yaml
export MPLBACKEND ?= Agg

.PHONY: setup test demo build clean unit graph benchmark

setup: $(STAMPS)/deps $(STAMPS)/pkgs $(STAMPS)/build

$(STAMPS)/deps: requirements.txt
	@mkdir -p $(STAMPS)
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --upgrade pip
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.txt
	@touch $@

# The four packages, editable, into .venv: command-line tools on PATH once .venv/bin is.
$(STAMPS)/pkgs: $(STAMPS)/deps $(SETUP_FILES)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation \
	  $(foreach p,$(PKGS),-e src/$(p))
	@touch $@

# colcon build into ros2_ws/install: the tree `ros2 run` uses.
$(STAMPS)/build: $(STAMPS)/deps $(SRC_FILES) $(WS)/colcon_defaults.yaml
	cd $(WS) && source ../$(BIN)/activate && colcon build
	@touch $@

build: $(STAMPS)/build

unit: setup
	$(BIN)/python -m pytest src

graph: setup
	$(BIN)/python -m pytest tests

test: setup
	$(BIN)/python -m pytest

demo: setup
	source $(BIN)/activate && hgb-graph --params $(WS)/config/twin.yaml --duration 24 --command 10:d

benchmark: setup
	source $(BIN)/activate && for b in benchmarks/bench_*.py; do python $$b || exit 1; done

clean:
	rm -rf $(STAMPS) $(WS)/build $(WS)/install $(WS)/log
