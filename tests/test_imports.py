"""What importing a package loads: the controller stays free of MuJoCo."""

import subprocess
import sys

import pytest


def test_importing_control_loads_no_mujoco_and_gym_make_still_works():
    script = (
        "import sys\n"
        "import semloco.control\n"
        "loaded = sorted(m for m in sys.modules if m.startswith('mujoco'))\n"
        "assert not loaded, loaded\n"
        "import gymnasium as gym\n"
        "import semloco\n"
        "assert 'semloco.envs.env' not in sys.modules  # registered by name only\n"
        "env = gym.make('semloco/A1Terrain-v0', trail='mixed_short', image_size=(64, 48))\n"
        "obs, info = env.reset(seed=0)\n"
        "assert obs['image'].shape == (48, 64, 3) and info['terrain'] == 'asphalt'\n"
        "env.close()\n"
        "print('OK')\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and "OK" in out.stdout, out.stdout + out.stderr


def test_robot_package_gives_the_mujoco_backend_on_first_use():
    import semloco.robot
    from semloco.robot import MujocoRobot, load_robot_spec
    from semloco.robot.model_check import load_robot_spec as loader
    from semloco.robot.mujoco_robot import MujocoRobot as Backend

    assert MujocoRobot is Backend and load_robot_spec is loader
    assert "MujocoRobot" in dir(semloco.robot)
    with pytest.raises(AttributeError, match="no attribute 'Nonexistent'"):
        semloco.robot.Nonexistent  # noqa: B018
