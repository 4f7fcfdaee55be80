"""Shared fixtures, and how the suite runs on parallel workers (pytest-xdist, `make test`).

With ``-n N`` (N ≥ 1 workers):

- the compiled kernels' on-disk cache (`semloco.jit`, numba) is filled once, by one warm-up
  process that the controller starts while the workers collect; each worker waits for it
  before its first test, so that a fresh clone compiles the kernels once, not once per
  worker (and once more in each process a test starts meanwhile);
- tests marked ``realtime`` (`realtime`: a 400 Hz loopback link against a wall clock) run
  alone: every other test holds a shared lock, a realtime test the exclusive one, so no
  other test's work competes with its link for the two cores.

- each worker runs torch and OpenMP on one thread (``OMP_NUM_THREADS=1`` unless set, for the
  processes its tests start too): two workers of two threads each on two cores are
  oversubscribed, and torch's threads then wait on each other (a speed-policy inference of
  a 96 × 64 frame measured 18 ms on one thread, 540 ms on two, on this loaded 2-core machine).

Without ``-n`` none of this applies: the tests run one after another as always.
"""

import contextlib
import fcntl
import os
import shutil
import subprocess
import sys
import tempfile
import time

if os.environ.get("PYTEST_XDIST_WORKER"):  # before numpy and torch are loaded
    os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import pytest

from semloco.control import LocomotionController
from semloco.robot import MujocoRobot, MujocoRobotConfig
from semloco.sim.scene import WalkSceneSpec, build_walk_scene


@pytest.fixture(scope="session")
def controller_factory():
    """Controllers are cheap to build but Pinocchio parsing is not free: share the class."""
    return LocomotionController


@pytest.fixture
def flat_robot():
    """The ideal robot (exact sensing, plain torque clip) on flat ground: for exact checks."""
    return MujocoRobot(
        build_walk_scene(WalkSceneSpec()), MujocoRobotConfig(profile="ideal"), rng=np.random.default_rng(0)
    )


def realtime(attempts: int = 3):
    """Retry a wall-clock-sensitive loopback test: on a shared machine a scheduling stall can
    break a 400 Hz link once; a real defect fails every attempt. Marked ``realtime``: on
    parallel workers it runs alone (`pytest_runtest_protocol`)."""
    import functools

    def wrap(test):
        @functools.wraps(test)
        def run(*args, **kwargs):
            for k in range(attempts):
                try:
                    return test(*args, **kwargs)
                except Exception:
                    if k == attempts - 1:
                        raise

        return pytest.mark.realtime(run)

    return wrap


# --- parallel workers (pytest-xdist) -------------------------------------------------------

SHARED_ENV = "SEMLOCO_TEST_SHARED_DIR"
"""The folder the controller and its workers share for one run: the warm-up's done-file and
the realtime lock."""

# every compiled kernel (`semloco.jit`) compiled into the cache by `semloco.envs.precompile` (a
# few seconds when `make setup` has done it already)
WARM_UP = """
import sys
done = sys.argv[1]
try:
    from semloco.envs.precompile import precompile
    precompile()
finally:
    open(done, "w").close()
"""
WARM_UP_TIMEOUT_S = 600.0


def _distributing(config) -> bool:
    """Whether this is the controller of a run on parallel workers."""
    return not hasattr(config, "workerinput") and bool(getattr(config.option, "numprocesses", 0))


def pytest_configure(config):
    config.addinivalue_line("markers", "realtime: a wall-clock-sensitive loopback test; runs alone on -n")
    if hasattr(config, "workerinput") and os.environ.get("OMP_NUM_THREADS") == "1":
        with contextlib.suppress(ImportError):
            import torch

            torch.set_num_threads(1)
    if not _distributing(config):
        return
    shared = tempfile.mkdtemp(prefix="semloco-tests-")
    os.environ[SHARED_ENV] = shared  # the workers, started after this, inherit it
    config._semloco_shared = shared
    config._semloco_warm_up = subprocess.Popen(
        [sys.executable, "-c", WARM_UP, os.path.join(shared, "warm")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def pytest_unconfigure(config):
    warm_up = getattr(config, "_semloco_warm_up", None)
    if warm_up is not None:
        with contextlib.suppress(subprocess.TimeoutExpired):
            warm_up.wait(timeout=WARM_UP_TIMEOUT_S)
        shutil.rmtree(config._semloco_shared, ignore_errors=True)


_WARMED = []


def _wait_for_warm_up(shared: str) -> None:
    if _WARMED:
        return
    deadline = time.monotonic() + WARM_UP_TIMEOUT_S
    while not os.path.exists(os.path.join(shared, "warm")) and time.monotonic() < deadline:
        time.sleep(0.2)
    _WARMED.append(True)


@contextlib.contextmanager
def _turn(shared: str, alone: bool):
    """A shared (or, ``alone``, the exclusive) hold on the run's lock for one test. A gate lock
    taken to enter lets a waiting exclusive test in before any new shared one."""
    with open(os.path.join(shared, "gate"), "a") as gate, open(os.path.join(shared, "turn"), "a") as turn:
        fcntl.flock(gate, fcntl.LOCK_EX)
        try:
            fcntl.flock(turn, fcntl.LOCK_EX if alone else fcntl.LOCK_SH)
        finally:
            fcntl.flock(gate, fcntl.LOCK_UN)
        try:
            yield
        finally:
            fcntl.flock(turn, fcntl.LOCK_UN)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    shared = os.environ.get(SHARED_ENV)
    if shared is None or not hasattr(item.config, "workerinput"):
        yield
        return
    _wait_for_warm_up(shared)
    with _turn(shared, alone=item.get_closest_marker("realtime") is not None):
        yield
