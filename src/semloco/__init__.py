"""semloco: semantics-aware legged locomotion for the Unitree A1.

A reproduction of "Learning Semantics-Aware Locomotion Skills from Human Demonstration"
(Yang et al., CoRL 2022) as a library: an A1 MuJoCo backend, a convex-MPC locomotion
controller driven by a speed-based gait selector, and the tools around them.
"""

__version__ = "0.1.0"
