"""A controller runs its ticks on one BLAS/OpenMP thread and leaves the process's thread
settings (numpy's and scipy's BLAS, OpenMP, torch) as it found them."""

import gymnasium as gym
import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import semloco  # noqa: F401  (registers the envs)
from semloco.control import GaitSelector, LocomotionController, select_qp_backend, stand_up_on
from semloco.control.threads import OneThread
from semloco.robot import MujocoRobot, MujocoRobotConfig
from semloco.sim.scene import WalkSceneSpec, build_walk_scene

torch = pytest.importorskip("torch")


def _thread_settings() -> tuple[int, dict[str, int]]:
    """torch's thread count and each BLAS / OpenMP library's."""
    return torch.get_num_threads(), {lib["filepath"]: lib["num_threads"] for lib in threadpool_info()}


@pytest.fixture
def two_threads_everywhere():
    """Every library at two threads, whatever the machine (given back afterwards)."""
    select_qp_backend()  # ProxSuite's OpenMP and scipy's BLAS: loaded before the limit is set
    torch_threads = torch.get_num_threads()
    torch.set_num_threads(2)
    with threadpool_limits(limits=2):
        before = _thread_settings()
        assert before[0] == 2 and set(before[1].values()) == {2}
        yield before
    torch.set_num_threads(torch_threads)


def test_building_and_ticking_a_controller_leaves_the_thread_settings_alone(two_threads_everywhere):
    robot = MujocoRobot(build_walk_scene(WalkSceneSpec()), MujocoRobotConfig(profile="ideal"))
    controller = LocomotionController()
    assert _thread_settings() == two_threads_everywhere
    inside = []
    solve = controller._stance_qp.solve

    def probed_solve(*args):  # what the libraries are set to while a tick runs
        inside.append({lib["num_threads"] for lib in threadpool_info()})
        return solve(*args)

    controller._stance_qp.solve = probed_solve
    assert stand_up_on(robot, controller, stand_up_s=0.2, settle_s=0.1)
    skill = GaitSelector().skill(1.0)
    for _ in range(20):
        robot.apply(controller.step(robot.read_state(), skill))
    assert inside and all(counts == {1} for counts in inside)
    assert _thread_settings() == two_threads_everywhere


def test_building_and_stepping_an_env_leaves_the_thread_settings_alone(two_threads_everywhere):
    env = gym.make("semloco/A1Terrain-v0", camera=False)
    env.reset(seed=0)
    env.step(np.array([1.0, 0.0], np.float32))
    env.close()
    assert _thread_settings() == two_threads_everywhere


def test_one_thread_limits_every_library_inside_and_gives_each_its_count_back(two_threads_everywhere):
    one_thread = OneThread()
    assert one_thread.num_libraries == len(two_threads_everywhere[1])
    with one_thread:
        assert {lib["num_threads"] for lib in threadpool_info()} == {1}
    assert _thread_settings() == two_threads_everywhere
    with threadpool_limits(limits=1), one_thread:  # already on one thread: nothing to change
        assert {lib["num_threads"] for lib in threadpool_info()} == {1}
    assert _thread_settings() == two_threads_everywhere


def test_nested_blocks_restore_the_thread_counts_only_when_the_outermost_ends(two_threads_everywhere):
    controller = LocomotionController()
    with controller.one_thread:
        with controller.one_thread:
            pass
        assert {lib["num_threads"] for lib in threadpool_info()} == {1}  # still inside the outer
    assert _thread_settings() == two_threads_everywhere
