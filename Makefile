# Workspace tasks. Every target is idempotent: the venv is rebuilt only when requirements.txt
# or constraints.txt change, the colcon workspace only when a file under ros_ws/src changes.
SHELL := bash
.SHELLFLAGS := -euo pipefail -c
.DEFAULT_GOAL := test
.DELETE_ON_ERROR:

PYTHON ?=
ARGS ?=

VENV_STAMP := .venv/.installed
BUILD_STAMP := ros_ws/install/.built
JS_STAMP := tests/js/node_modules/.installed
# The list of source files is a prerequisite too, so that a deleted or renamed file rebuilds.
SRC_LIST := .cache/make/src-files
# What colcon installs: everything under ros_ws/src but the tests and Python/numba caches.
SRC_FILES := $(shell find ros_ws/src ros_ws/pip_only -type f -not -path '*/test/*' -not -path '*/__pycache__/*' \
                -not -name '*.pyc' -not -path '*.egg-info/*' 2>/dev/null | LC_ALL=C sort)

.PHONY: venv build test js lint demo robot bench constraints clean distclean FORCE

venv: $(VENV_STAMP)

$(VENV_STAMP): requirements.txt constraints.txt tools/make-venv tools/fix-ros-cmake.py
	tools/make-venv $(PYTHON)
	touch $@

# Refreeze constraints.txt after changing requirements.txt: rebuilds the venv from
# requirements.txt alone, so versions that only constraints.txt pinned may move too.
constraints:
	tools/make-venv --unconstrained $(PYTHON)
	.venv/bin/python tools/freeze-constraints.py > constraints.txt
	touch $(VENV_STAMP)

$(SRC_LIST): FORCE
	@mkdir -p $(@D)
	@printf '%s\n' $(SRC_FILES) > $@.new
	@if cmp -s $@.new $@; then rm $@.new; else mv $@.new $@; fi

build: $(BUILD_STAMP)

# A clean build each time (about 30 s, most of it the code generation and compilation of the
# interface package khepera_msgs: docs/building.md): `setup.py install` never removes what an
# earlier build installed, so a module deleted from the sources would otherwise stay importable. No
# --symlink-install: the tests then exercise the installed files, and a change reaches them
# through this rule, which reruns whenever a file under ros_ws/src (tests aside) changes.
# ros_ws/pip_only holds stand-ins for standard interfaces that have no wheel (tf2_msgs): built
# only when the underlay lacks the package, so a ROS install keeps its own (docs/building.md).
$(BUILD_STAMP): $(VENV_STAMP) $(SRC_LIST) $(SRC_FILES)
	rm -rf ros_ws/build ros_ws/install
	source tools/env.sh --underlay && cd ros_ws && \
	  paths="src $$(python ../tools/underlay-gaps.py pip_only)" && \
	  colcon --log-base log build --base-paths $$paths --build-base build --install-base install
	touch $@

test: $(BUILD_STAMP) $(JS_STAMP)
	tools/run-tests $(ARGS)

# Foxglove's JavaScript libraries, pinned in tests/js/package-lock.json, for the test that decodes
# a recording as Foxglove does (tests/test_khepera_graph.py); installed before the tests, which
# run without a network. Without npm the test says it is skipped.
js: $(JS_STAMP)

$(JS_STAMP): tests/js/package.json tests/js/package-lock.json
	if command -v npm > /dev/null; then npm ci --prefix tests/js --no-audit --no-fund && touch $@; \
	else echo "make: npm not found: the JavaScript decoding test will be skipped"; fi

lint: $(VENV_STAMP)
	.venv/bin/ruff check .

# The main job: the simulated Khepera, the driver, the learner and the recorder, in a network
# namespace of their own; results under runs/khepera-<time>/ (ARGS='--minutes 3 --seed 1').
# ARGS='--task cartpole' or '--task dc_motor': the plant graph, results under runs/<task>-<time>/.
# ARGS='--live': in real time with the live view (Foxglove, ws://localhost:8765) until Ctrl-C, on
# this machine's network so that the view is reachable (DDS still limited to localhost).
demo: $(BUILD_STAMP)
	tools/isolated $(if $(filter --live,$(ARGS)),--host-network) \
	  python -m gpfrl_bringup.khepera_demo $(ARGS)

# The real robot (pip path, where ros2 launch does not exist): the khepera_real graph, DDS
# discovery limited to this host; results under runs/robot-<time>/ (ARGS='--port /dev/rfcomm0
# --policy runs/khepera-<time>/policy.npz').
robot: $(BUILD_STAMP)
	source tools/env.sh && export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST && \
	  python -m gpfrl_bringup.robot $(ARGS)

# Every benchmark with its default seed; each writes results.json and PNGs under runs/bench/.
bench: $(BUILD_STAMP)
	source tools/env.sh && \
	  python -m benchmarks.core_step && \
	  python -m benchmarks.cartpole --all && \
	  python -m benchmarks.ahc_cartpole && \
	  python -m benchmarks.dc_motor && \
	  python -m benchmarks.gridworld && \
	  python -m benchmarks.khepera_sim_speed && \
	  python -m benchmarks.driver_loop && \
	  python -m benchmarks.recorder_memory && \
	  python -m benchmarks.khepera_learning && \
	  tools/isolated python -m benchmarks.node_latency && \
	  tools/isolated python -m benchmarks.recorder_throughput

clean:
	rm -rf ros_ws/build ros_ws/install ros_ws/log .cache .pytest_cache .ruff_cache .hypothesis

distclean: clean
	rm -rf .venv
