import os
import subprocess
import sys

from semloco.sensors.camera import select_gl_backend


def test_an_explicit_mujoco_gl_is_respected_and_a_display_keeps_the_default():
    assert select_gl_backend({"MUJOCO_GL": "osmesa"}) == "osmesa"
    assert select_gl_backend({"DISPLAY": ":0"}) is None


def test_importing_mujoco_before_semloco_headless_names_the_import_order():
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}
    script = (
        "import mujoco\n"
        "import semloco\n"
        "from semloco.envs import A1TerrainEnv\n"
        "from semloco.sensors.camera import RenderBackendError\n"
        "try:\n"
        "    A1TerrainEnv(trail='course_gravel', camera=True)\n"
        "except RenderBackendError as err:\n"
        "    print('ERROR', err)\n"
        "else:\n"
        "    print('RENDERED')\n"
    )
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120)
    # where MuJoCo's default back end happens to work headless, there is nothing to explain
    assert "RENDERED" in out.stdout or "import semloco before mujoco" in out.stdout, out.stdout + out.stderr
