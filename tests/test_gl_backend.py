import os
import subprocess
import sys

import pytest

from semloco.sensors.camera import select_gl_backend

# The project's machines and CI are headless Linux with Mesa's EGL (libegl1): semloco must pick
# EGL there, and rendering through it must work.
linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="headless EGL is Linux's")


def test_an_explicit_mujoco_gl_is_respected_and_a_display_keeps_the_default():
    assert select_gl_backend({"MUJOCO_GL": "osmesa"}) == "osmesa"
    assert select_gl_backend({"DISPLAY": ":0"}) is None


@linux_only
def test_beside_the_viewer_the_camera_leaves_glfw_even_with_a_display():
    environ = {"DISPLAY": ":0"}
    assert select_gl_backend(environ, beside_viewer=True) == "egl"
    assert environ["MUJOCO_GL"] == "egl"
    assert select_gl_backend({"DISPLAY": ":0", "MUJOCO_GL": "glfw"}, beside_viewer=True) == "glfw"


@linux_only
def test_a_headless_linux_machine_gets_egl():
    environ = {}
    assert select_gl_backend(environ) == "egl", "no libEGL found: apt-get install libegl1 libgl1-mesa-dri"
    assert environ == {"MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "egl"}


def _headless(script: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}
    return subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )


RENDER = (
    "from semloco.envs import make_terrain_env\n"
    "from semloco.sensors.camera import RenderBackendError\n"
    "try:\n"
    "    env = make_terrain_env(trail='course_gravel', camera=True, image_size=(32, 24))\n"
    "    obs, _ = env.reset(seed=0)\n"
    "except RenderBackendError as err:\n"
    "    print('ERROR', err)\n"
    "else:\n"
    "    import os\n"
    "    print('RENDERED', os.environ['MUJOCO_GL'], int(obs['image'].any()))\n"
)


@linux_only
def test_importing_semloco_first_renders_headless_through_egl():
    out = _headless("import semloco\n" + RENDER)
    assert out.stdout.split() == ["RENDERED", "egl", "1"], out.stdout + out.stderr


@linux_only
def test_importing_mujoco_before_semloco_headless_names_the_import_order():
    out = _headless("import mujoco\nimport semloco\n" + RENDER)
    assert out.stdout.startswith("ERROR"), out.stdout + out.stderr
    assert "import semloco before mujoco" in out.stdout and "MUJOCO_GL=egl" in out.stdout, out.stdout
