# Two commands for a fresh machine: `make demo` and `make test` (both run `make setup` first).
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
WS := ros2_ws
STAMPS := .stamps
PKGS := hgb_core hgb_ros hgb_sensors hgb_injection hgb_model hgb_identification hgb_dashboard hgb_bringup
SRC_FILES := $(shell find src -type f -not -path '*/__pycache__/*' -not -name '*.pyc' -not -path '*.egg-info*' 2>/dev/null)
SETUP_FILES := $(foreach p,$(PKGS),src/$(p)/setup.py src/$(p)/setup.cfg src/$(p)/package.xml)
# DDS isolation: localhost-only discovery everywhere the Makefile runs ROS.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export COLCON_DEFAULTS_FILE := $(CURDIR)/$(WS)/colcon_defaults.yaml
export MPLBACKEND ?= Agg

.PHONY: setup test demo build clean unit graph benchmark openfoam chromium typecheck lint rig-check test-py312 derived

setup: $(STAMPS)/deps $(STAMPS)/pkgs $(STAMPS)/build openfoam chromium

# OpenFOAM v1912 (Debian package `openfoam`) for hgb-cfd: installed when missing and
# this machine allows it (root with apt-get); otherwise one line says what to run.
openfoam:
	@if command -v rhoSimpleFoam >/dev/null && command -v blockMesh >/dev/null; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  echo 'installing OpenFOAM (Debian package openfoam) for hgb-cfd'; \
	  (apt-get install -y -q openfoam >/dev/null 2>&1 || (apt-get update -q >/dev/null && apt-get install -y -q openfoam >/dev/null)) \
	    || { echo 'apt-get install openfoam failed'; exit 1; }; \
	else echo 'OpenFOAM is missing (hgb-cfd and its tests need it): run `sudo apt-get install openfoam`'; fi

# Chromium and its WebDriver (Debian packages chromium, chromium-driver) for the dashboard's
# browser tests (selenium): installed the same way.
chromium:
	@if command -v chromium >/dev/null && command -v chromedriver >/dev/null; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  echo 'installing Chromium and chromium-driver (Debian) for the dashboard browser tests'; \
	  (apt-get install -y -q chromium chromium-driver >/dev/null 2>&1 || (apt-get update -q >/dev/null && \
	   apt-get install -y -q chromium chromium-driver >/dev/null)) || { echo 'apt-get install chromium failed'; exit 1; }; \
	else echo 'Chromium is missing (the dashboard browser tests need it): run `sudo apt-get install chromium chromium-driver`'; fi

$(STAMPS)/deps: requirements.txt
	@mkdir -p $(STAMPS)
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --upgrade pip
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.txt
	@touch $@

# The eight packages, editable, into .venv: command-line tools on PATH once .venv/bin is.
$(STAMPS)/pkgs: $(STAMPS)/deps $(SETUP_FILES)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation \
	  $(foreach p,$(PKGS),-e src/$(p))
	@touch $@

# A package's layout changed (its setup.py, setup.cfg or package.xml: executables, data
# files, the package list): colcon's build and install trees are built anew, so that no
# executable or file a package no longer installs outlives it there.
$(STAMPS)/layout: $(SETUP_FILES)
	@mkdir -p $(STAMPS)
	rm -rf $(WS)/build $(WS)/install
	@touch $@

# colcon build into ros2_ws/install: the tree `ros2 run` uses.
$(STAMPS)/build: $(STAMPS)/deps $(STAMPS)/layout $(SRC_FILES) $(WS)/colcon_defaults.yaml
	cd $(WS) && source ../$(BIN)/activate && python -m colcon build
	@# the twin's touchdown kernel compiled into numba's cache beside the installed module, so
	@# that sensor_node's first start does not spend seconds compiling it (docs/twin.md)
	PYTHONPATH=$$(ls -d $(WS)/install/hgb_model/lib/python3*/site-packages):$$PYTHONPATH $(BIN)/python -c \
	  'import hgb_model.twin.contact as c; assert "/install/" in c.__file__, c.__file__; c.warm_up()'
	@touch $@

build: $(STAMPS)/build

unit: setup
	$(BIN)/python -m pytest src

graph: setup
	$(BIN)/python -m pytest tests

# mypy over the typed layers (mypy.ini): hgb_core and hgb_model.film
typecheck: setup
	$(BIN)/python -m mypy

# ruff over every Python file of the project (ruff.toml)
lint: setup
	$(BIN)/python -m ruff check .

# the suite on an empty store of twin points (hgb_model.twin.store), so that every run computes them;
# on TEST_WORKERS xdist workers (conftest.py: the graph tests two units, first, each on one worker;
# they wait on real-time traffic, about half a core each, so a third worker runs the CPU tests
# beside them: 389 s against 631 s on -n 2 with one graph unit, 2 quiet cores), the 25 slowest
# tests listed at the end
TEST_WORKERS ?= 3
test: setup typecheck lint
	HGB_CACHE_DIR=$$(mktemp -d) $(BIN)/python -m pytest -n $(TEST_WORKERS) --durations=25

# The ROS-free tests on the rig PC's stack: Python 3.12 (pyenv's, or python3.12 on PATH) with
# Ubuntu 24.04's numpy, scipy and the oldest cp312 matplotlib (ros2_ws/ubuntu-noble.txt); the
# test tools at requirements.txt's pins.  No ROS here: the rclpy wheels are cp311.
PY312 ?= $(firstword $(wildcard $(HOME)/.pyenv/versions/3.12*/bin/python3.12) $(shell command -v python3.12 2>/dev/null))
VENV312 := .venv312
PY312_TOOLS := $(shell grep -E '^(pytest|pytest-timeout|pytest-xdist|execnet|hypothesis|pyyaml|rosbags|mcap|nidaqmx|wheel|numba|llvmlite)==' requirements.txt)
PY312_PKGS := hgb_core hgb_sensors hgb_injection hgb_model hgb_identification hgb_bringup
PY312_TESTS := src/hgb_core/test src/hgb_identification/test src/hgb_model/test src/hgb_sensors/test src/hgb_bringup/test \
  --ignore=src/hgb_core/test/test_probe_codec.py --ignore=src/hgb_core/test/test_codec_properties.py \
  --deselect=src/hgb_core/test/test_cli_guard.py::test_hgb_cfd_and_hgb_record_usage_errors_are_one_line \
  --deselect=src/hgb_sensors/test/test_daqmx.py::test_rig_yaml_opens_every_channel_on_the_reference_device

$(STAMPS)/py312: ros2_ws/ubuntu-noble.txt requirements.txt $(SETUP_FILES)
	@test -n "$(PY312)" || { echo 'Python 3.12 not found: pyenv install 3.12 (or put python3.12 on PATH)'; exit 1; }
	@mkdir -p $(STAMPS)
	@test -x $(VENV312)/bin/python || $(PY312) -m venv $(VENV312)
	$(VENV312)/bin/python -m pip install --quiet --disable-pip-version-check -c ros2_ws/ubuntu-noble.txt \
	  -r ros2_ws/ubuntu-noble.txt $(PY312_TOOLS)
	$(VENV312)/bin/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation \
	  $(foreach p,$(PY312_PKGS),-e src/$(p))
	@touch $@

test-py312: $(STAMPS)/py312
	$(VENV312)/bin/python -c 'import sys, numpy, scipy, matplotlib; print("Python", sys.version.split()[0], \
	  "numpy", numpy.__version__, "scipy", scipy.__version__, "matplotlib", matplotlib.__version__)'
	MPLBACKEND=Agg $(VENV312)/bin/python -m pytest -p no:cacheprovider -n $(TEST_WORKERS) --durations=15 $(PY312_TESTS)

demo: setup
	source $(BIN)/activate && hgb-graph --params src/hgb_bringup/config/twin.yaml --duration 24 --command 10:d --dashboard

# A rig PC's check (docs/hardware.md), the installed tool `ros2 run hgb_bringup rig_check`: imports,
# each executable's interpreter, every tool's --help, every node up with rig.yaml below ERROR,
# nilsdev and the DAQ channels (RIG_CHECK_ARGS='--no-hardware --expect-error sensor_node' without
# NI-DAQmx).  It needs only the built workspace (`make build` here, colcon on the rig PC).
rig-check:
	source $(WS)/install/setup.bash && $(WS)/install/hgb_bringup/lib/hgb_bringup/rig_check $(RIG_CHECK_ARGS)

# The shipped derived files (the fit, its draws, the conclusions study: hgb_model.derived) rebuilt
# where stale: an input, the model's code or the file itself changed since it was made
# (tests/test_derived.py fails naming them).  The study takes about 35 min on 2 cores.
derived: setup
	source $(BIN)/activate && hgb-model derived rebuild --workers 2

benchmark: setup
	source $(BIN)/activate && for b in benchmarks/bench_*.py; do python $$b || exit 1; done

clean:
	rm -rf $(STAMPS) $(WS)/build $(WS)/install $(WS)/log $(VENV312)
