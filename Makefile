# semloco: every set-up step lives here, so a fresh machine needs only `make demo` / `make test`.
PYTHON ?= python3
VENV ?= .venv
# the tested CPU torch build, pinned in one place (constraints.txt)
TORCH ?= $(shell grep -E "^torch==" constraints.txt)
# the extras `make setup` installs; CI adds ray and teleop (EXTRAS=dev,video,ray,teleop) so that
# the Ray tests run and pygame (gamepad teleop) is installed
EXTRAS ?= dev,video
BIN := $(VENV)/bin
# the other tested pins, as constraints (constraints.txt without torch, which TORCH may override):
# they fix the version of what is installed, and install nothing that EXTRAS do not ask for
PINS := $(VENV)/pins.txt
STAMP := $(VENV)/.semloco-installed-$(EXTRAS)

.PHONY: setup setup-display demo test test-all test-calibration test-deps-newest test-deps-lowest lint bench \
  bench-compare results docs wheel-check release-check install-check clean

setup: $(STAMP)

# pip installs without byte-compiling (one core, half the set-up); the bytecode is compiled after,
# on every core, beside the compiled kernels (`semloco precompile`), which the first walk would
# otherwise spend most of a minute on. Both are caches: a failure there fails nothing.
PIP_INSTALL := -m pip install --quiet --no-compile
$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python $(PIP_INSTALL) --upgrade pip
	# torch first, pinned: an unpinned torch would pull a multi-GB CUDA build
	$(BIN)/python $(PIP_INSTALL) "$(TORCH)"
	grep -vE "^torch==" constraints.txt > $(PINS)
	$(BIN)/python $(PIP_INSTALL) -e ".[$(EXTRAS)]" "$(TORCH)" -c $(PINS)
	($(BIN)/python -m compileall -q -j 0 $(VENV)/lib > /dev/null 2>&1 || true) & \
	$(BIN)/semloco precompile || echo "make setup: the kernels will compile at their first use"; wait
	touch $@

# Xvfb for the teleop test (tests/test_teleop_xvfb.py), with apt-get where it can run (root or
# sudo); elsewhere a message and nothing else: without Xvfb that test skips. CI runs it.
setup-display:  ## a virtual X display (Xvfb) for the teleop test, when apt-get can install it
	bash tools/setup_display.sh

demo: setup  ## the main job: record demonstrations, train the speed policy, walk a trail, write reports/demo/
	$(BIN)/semloco demo --out reports/demo

# The default run on parallel workers (pytest-xdist: PYTEST_WORKERS processes, `auto` one per
# core; `--dist loadgroup` from pyproject.toml keeps the tests that share a costly module fixture,
# e.g. a Ray cluster, on one worker), its wall time printed at the end. PYTEST_WORKERS: one per
# core up to 4 (each worker holds torch and MuJoCo, ~0.6 GB; past 4 the Ray and training
# groups bound the run); PYTEST_WORKERS=0 runs them one after another in one process.
# PYTEST_ARGS adds options, e.g. PYTEST_ARGS=--durations=20
PYTEST_WORKERS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); echo $$(( n < 4 ? n : 4 )))
PYTEST_ARGS ?=
test: setup  ## the default test run (parallel workers; no slow-marked tests), its wall time printed
	@start=$$(date +%s); $(BIN)/python -m pytest -n $(PYTEST_WORKERS) $(PYTEST_ARGS); status=$$?; \
	echo "make test: $$(( $$(date +%s) - start )) s wall time (pytest -n $(PYTEST_WORKERS), exit $$status)"; \
	exit $$status

test-all: setup
	$(BIN)/python -m pytest -m "slow or not slow"

test-calibration: setup  ## the slow-marked regression of the terrain calibration (a few sweep trials; CI runs it)
	$(BIN)/python -m pytest -m slow tests/test_terrain_calibration.py

# The ranges of pyproject.toml are promises, tested at both ends: DEPS_TESTS in a fresh venv of
# the newest versions the ranges allow (build/venv-newest) and of the lowest (build/venv-lowest:
# every direct dependency, and those of the extras DEPS_FLOORS, at its floor, as
# tools/lowest_constraints.py writes them; the test tools of the dev extra come at their newest).
# Both keep the pinned torch (TORCH): pip here has only that CPU build on disk, and any other
# torch would download a multi-GB CUDA build.
# DEPS_TESTS touches each dependency: gymnasium and mujoco (test_imports: registration,
# gym.make), dm-env and dm-tree (test_dm_env), pin (test_kinematics: Pinocchio against MuJoCo),
# numba (test_kernels), qpsolvers, proxsuite and threadpoolctl (test_mpc: the QP routes, a walk),
# torch (test_fchardnet, test_speed_head), matplotlib and pillow (test_figures), tqdm, torch
# training and imageio-ffmpeg (test_bc's video test), ray (test_ray, a loopback cluster).
DEPS_EXTRAS := dev,ray,video
DEPS_FLOORS := ray,video
DEPS_TESTS := tests/test_imports.py tests/test_dm_env.py tests/test_kinematics.py tests/test_kernels.py \
  tests/test_mpc.py tests/test_fchardnet.py tests/test_speed_head.py tests/test_figures.py \
  tests/test_bc.py::test_video_of_the_learned_policy_walking tests/test_ray.py

# $(call deps-venv,DIR,PIP-OPTIONS): a fresh venv DIR, the pinned torch first, then the project
# (editable) with DEPS_EXTRAS and PIP-OPTIONS; the versions it got listed in the log
define deps-venv
	rm -rf $(1)
	$(PYTHON) -m venv $(1)
	$(1)/bin/python -m pip install --quiet --upgrade pip
	$(1)/bin/python -m pip install --quiet "$(TORCH)"
	$(1)/bin/python -m pip install --quiet -e ".[$(DEPS_EXTRAS)]" "$(TORCH)" $(2)
	$(1)/bin/python -m pip freeze --exclude-editable
endef

test-deps-newest:  ## DEPS_TESTS on the newest versions pyproject.toml's ranges allow (build/venv-newest)
	$(call deps-venv,build/venv-newest,)
	build/venv-newest/bin/python -m pytest -p no:cacheprovider $(DEPS_TESTS)

test-deps-lowest: setup  ## DEPS_TESTS on the lowest versions pyproject.toml's ranges allow (build/venv-lowest)
	mkdir -p build
	$(BIN)/python tools/lowest_constraints.py --extras $(DEPS_FLOORS) --pin "$(TORCH)" > build/lowest-constraints.txt
	$(call deps-venv,build/venv-lowest,-c build/lowest-constraints.txt)
	build/venv-lowest/bin/python -m pytest -p no:cacheprovider $(DEPS_TESTS)

lint: setup  ## ruff, the layer contract (import-linter) and the module/function size limits
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports
	$(BIN)/python tools/check_sizes.py src

bench: setup
	$(BIN)/semloco bench perf

# Old (REF, checked out into build/ref-<sha>) against this checkout, alternating runs; see
# docs/benchmarks.md. COMPARE_ARGS passes more options, e.g. COMPARE_ARGS="--quick --only tick".
REF ?= 72f00a6
OUT ?= build/bench-compare.json
bench-compare: setup  ## tick, env step, trail-bench wall time: REF vs this tree, new/old ratios into OUT
	$(BIN)/python benchmarks/compare.py --ref $(REF) --out $(OUT) $(COMPARE_ARGS)

# Every figure under docs/results/, redrawn (PNG + SVG) from the JSON stored there: no walking.
results: setup  ## redraw the figures of docs/results/ from their stored JSON (semloco report redraw)
	$(BIN)/semloco report redraw docs/results

docs: setup  ## the MkDocs site, every page and docstring checked, into build/docs
	$(BIN)/python -m pip install --quiet -e ".[docs]" "$(TORCH)" -c $(PINS)
	$(BIN)/mkdocs build --strict -d build/docs

# The release: the sdist and the wheel as `python -m build` makes them (the wheel built from the
# sdist), each checked to hold every module and data file (tools/check_dist.py).
DIST := build/dist
wheel-check: setup  ## build the sdist and the wheel into build/dist; check their version, modules and data
	rm -rf $(DIST)
	$(BIN)/python -m build --quiet --outdir $(DIST) .
	$(BIN)/python tools/check_dist.py $(DIST)

# The wheel as a user installs it: a clean venv (build/release-venv), the pinned torch, the wheel
# under the other pins; from an empty folder outside the checkout, every env id made and
# stepped, `semloco --version` and `semloco demo --quick` (tools/release_check.sh)
release-check: wheel-check  ## the built wheel in a clean venv: import, data, every env id, --version, demo --quick
	bash tools/release_check.sh $(PYTHON) $(DIST)

# `pip install semloco-*.whl` (non-editable) into a fresh venv that holds a torch of another
# version keeps that torch (tools/check_torch_kept.sh; ~30 s with a warm pip cache)
install-check:
	bash tools/check_torch_kept.sh $(PYTHON)

clean:
	rm -rf build dist $(VENV) .pytest_cache .ruff_cache
