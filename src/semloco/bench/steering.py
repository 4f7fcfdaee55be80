"""Who steers a benchmark's walk along a trail.

The paper's person steered the robot while the policy chose its speed and gait (Sec. 7: the
perception "does not adjust the heading of the robot"). `operator_steers` is that person for
the trail benchmarks: the policies' own steering law applied to the true pose.
"""

from __future__ import annotations

import numpy as np

STEERING = ("operator", "odometry")
"""Who steers a trail run. ``operator``: as in the paper, where a person steered and the
policy chose speed and gait, the benchmark replaces the policy's yaw rate with the same
steering law (`semloco.policies.steer_to_centre_line`) applied to the robot's true offset
and heading, for every policy alike; the policy never sees them. ``odometry``: the policy's
own yaw rate from its odometry, which drifts (dead reckoning: feet sliding on gravel, the
IMU's yaw drift) and can walk the robot off the trail."""

SWEEP_STEERING = ("operator", "none")
"""Who steers a fixed-speed trial of `semloco.bench.sweep`: ``operator``, as for the trails;
``none``, no yaw command at all (the heading left to wander with every push of the ground)."""


def operator_steers(action, truth) -> np.ndarray:
    """``action`` (a skill action) with its yaw rate, index 1, from the true pose ``truth``
    (a `semloco.robot.types.PrivilegedState`): the operator's steering. Speed and gait stay
    the policy's."""
    from semloco.policies import steer_to_centre_line
    from semloco.robot.geometry import quat_yaw_rad

    steered = np.array(action, np.float32)
    steered[1] = steer_to_centre_line(float(truth.base_pos_m[1]), quat_yaw_rad(truth.base_quat_wxyz))
    return steered
