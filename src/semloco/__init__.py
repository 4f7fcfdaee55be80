"""semloco: semantics-aware legged locomotion for the Unitree A1.

A reproduction of "Learning Semantics-Aware Locomotion Skills from Human Demonstration"
(Yang et al., CoRL 2022) as a library: an A1 MuJoCo backend, a convex-MPC locomotion
controller driven by a speed-based gait selector, and the tools around them.
"""

# written once, in semloco/_version.py (the wheel's metadata reads the same file)
from semloco._version import __version__ as __version__
from semloco.sensors.camera import select_gl_backend as _select_gl_backend

# headless by default: choose the GL back end before anything imports MuJoCo (it reads
# MUJOCO_GL once, at import)
_select_gl_backend()

# registers the env ids by string entry point: imports no env module, so no MuJoCo
from semloco.envs.registration import register_envs as _register_envs  # noqa: E402  (after the GL choice)

_register_envs()
