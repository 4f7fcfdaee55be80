"""`TickRecorder`: the ring buffer of the last `semloco.sim.forensics.RECORD_S` of ticks.

`semloco.envs.backends.MujocoBackend` calls `TickRecorder.tick` once per control tick, after
the tick's physics; the env turns the buffer into a `semloco.sim.forensics.FailureRecord`
when it judges a failure (`semloco.envs.forensics`). The columns of a row are
`semloco.sim.forensics.RecordLayout`'s.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from semloco.jit import kernel
from semloco.robot.a1 import NUM_LEGS
from semloco.sim.failures import Failure
from semloco.sim.forensics import (
    CONTROLLER_MODES,
    RECORD_S,
    TICK_COLUMNS,
    FailureRecord,
    RecordContext,
    RecordLayout,
)
from semloco.terrain.drag import HOLDS_FORCE_COUNTER as _DRAG_HOLDS_FORCE


class _NoDrag(NamedTuple):
    force: np.ndarray
    caught: np.ndarray
    counters: np.ndarray


class TickRecorder:
    """A ring buffer of the last `RECORD_S` of ticks (see the module docstring).

    Its arrays are allocated once; `tick` writes one row in place through one compiled kernel
    (no allocation: ~2 µs a tick, against ~10 µs for the same writes as numpy slice
    assignments), and `snapshot` copies the rows out, oldest first.

    Parameters
    ----------
    robot : the `semloco.robot.MujocoRobot` whose state is recorded.
    drag : its `semloco.terrain.drag.LayerDrag` (None: no layer).
    record_s : how much time the buffer holds.
    """

    def __init__(self, robot, drag=None, record_s: float = RECORD_S):
        data = robot.data
        self.capacity = max(1, round(record_s / robot.control_dt_s))
        self.layout = RecordLayout.for_model(len(data.qpos), len(data.qvel))
        self._robot, self._drag = robot, drag
        self._state = np.zeros((self.capacity, self.layout.width("state")))
        self._tick = np.full((self.capacity, self.layout.width("tick")), np.nan, np.float32)
        # views: mj_step writes into them
        self._model_state = (data.qpos[:3], data.qpos[3:], data.qvel)
        self._tau_src = robot.delivered_torque_nm
        # stand-ins of a layer that never pushes (counters all 0) and of an unrun controller
        self._no_drag = _NoDrag(np.zeros((NUM_LEGS, 3)), np.zeros(NUM_LEGS, bool), np.zeros(4, np.int64))
        self._no_belief = (
            np.zeros(3), np.zeros(3), np.zeros(4), np.zeros(NUM_LEGS), np.zeros(NUM_LEGS, np.int64),
            np.zeros((NUM_LEGS, 3)), np.zeros(5),
        )  # fmt: skip
        self._mode_index: dict = {}
        self._skill_of: tuple[Any, np.ndarray] = (object(), np.full(5, np.nan))
        self.reset()

    def reset(self) -> None:
        """Forget the rows (the robot was placed anew: earlier ticks are another walk)."""
        self._head = 0
        self.count = 0

    def tick(self, t_s: float, state, controller, skill) -> None:
        """Record the tick that just ran: the simulator at its end (episode time ``t_s``),
        what acted during it, and what ``controller`` computed from the measured ``state``
        under ``skill`` (``state`` None: no controller ran, its columns NaN)."""
        drag = self._drag
        pushed = self._no_drag if drag is None else drag.state
        i = self._head
        if state is None:
            _write_row(
                self._state, self._tick, i, t_s, *self._model_state, self._tau_src, pushed.force,
                pushed.caught, pushed.counters, *self._no_belief, False, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            )  # fmt: skip
        else:
            d = controller.diagnostics
            mpc = d.mpc
            if mpc is None:
                forces, solved, found, nvar, iterations = self._no_belief[5], False, 0.0, 0.0, np.nan
            else:
                forces, solved, found, nvar = mpc.forces, True, float(mpc.found), float(mpc.num_variables)
                iterations = _iterations_of(controller)
            # the skill's row and the mode's code are cached (they change once a step at most)
            skill_row = self._skill_of[1] if skill is self._skill_of[0] else self._skill_row(skill)
            mode = self._mode_index.get(d.mode)
            if mode is None:
                mode = self._mode_code(d.mode)
            _write_row(
                self._state, self._tick, i, t_s, *self._model_state, self._tau_src, pushed.force,
                pushed.caught, pushed.counters, d.velocity_world_mps, d.ground_up_world, state.quat_wxyz,
                state.foot_force_n, d.leg_modes, forces, skill_row, True, solved, mode,
                d.height_m, controller.scheduler.phase_fr_rad, found, iterations, nvar,
            )  # fmt: skip
        self._head = (i + 1) % self.capacity
        self.count = min(self.count + 1, self.capacity)

    def _mode_code(self, mode) -> float:
        """The ``ctrl_mode`` code of a `ControllerMode` (its index in `CONTROLLER_MODES`)."""
        code = self._mode_index.get(mode)
        if code is None:
            code = self._mode_index[mode] = float(CONTROLLER_MODES.index(mode.value))
        return code

    def _skill_row(self, skill) -> np.ndarray:
        """``skill`` as its five numbers, kept until the next skill (a skill lasts a whole step)."""
        if skill is None:
            row = np.full(5, np.nan)
        else:
            g = skill.gait
            row = np.array(
                [skill.forward_speed_mps, skill.yaw_rate_radps, g.stepping_frequency_hz,
                 g.swing_height_m, g.base_height_m]
            )  # fmt: skip
        self._skill_of = (skill, row)
        return row

    def snapshot(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the rows held, oldest first: (state, tick)."""
        n, head = self.count, self._head
        if n < self.capacity:
            return self._state[:n].copy(), self._tick[:n].copy()
        order = np.r_[head : self.capacity, 0:head]
        return self._state[order], self._tick[order]

    def record(self, failure: Failure, context: RecordContext) -> FailureRecord:
        """The rows held as the record of ``failure``."""
        state, tick = self.snapshot()
        return FailureRecord(failure, context, self.layout, state, tick)


def _iterations_of(controller) -> float:
    """The iteration count of the MPC's last solve (`semloco.control.qp_solvers`: its solver's
    ``iterations``); NaN where the controller has no such solver."""
    solver = getattr(getattr(controller, "mpc", None), "qp_solver", None)
    return np.nan if solver is None else float(solver.iterations)


# --- the per-tick kernel -------------------------------------------------------------------------
def _starts(columns) -> tuple[int, ...]:
    out, start = [], 0
    for _, width in columns:
        out.append(start)
        start += width
    return (*out, start)


(_TAU, _DRAG, _CAUGHT, _MODE, _V_EST, _HEIGHT, _UP, _QUAT, _FF, _LEGS, _PHASE, _FOUND, _ITERATIONS,
 _NVAR, _FORCE, _SKILL, _END) = _starts(TICK_COLUMNS)  # fmt: skip
# offsets within `TICK_COLUMNS`, after the model's qpos_rest and qvel


@kernel
def _write_row(
    state_buf, tick_buf, i, t_s, base_pos, qpos_rest, qvel, tau, drag, caught, drag_counters,
    v_est, up, quat, ff, legs, forces, skill, ran, solved, mode, height, phase, found, iterations, nvar,
) -> None:  # fmt: skip
    """One tick's row ``i`` of ``state_buf`` and ``tick_buf``: the time, the model's state,
    the delivered torques, the layer's forces (4, 3) and catches where its counters say it
    pushed (`semloco.terrain.drag.DragState`), and, where the controller ``ran``, its
    estimates, the readings it used, its leg modes, the MPC (where ``solved``: its found
    flag, iterations, variables and forces) and the skill. Separate arguments, not tuples:
    numba takes a tuple of mixed arrays at ~0.3 µs an element, an argument at ~0.1."""
    s, r = state_buf[i], tick_buf[i]
    s[0] = t_s
    for j in range(3):
        s[1 + j] = base_pos[j]
    n_q = qpos_rest.shape[0]
    for j in range(n_q):
        r[j] = qpos_rest[j]
    for j in range(qvel.shape[0]):
        r[n_q + j] = qvel[j]
    o = n_q + qvel.shape[0]
    for j in range(tau.shape[0]):
        r[o + _TAU + j] = tau[j]
    pushed = drag_counters[_DRAG_HOLDS_FORCE] != 0
    for leg in range(4):
        r[o + _DRAG + 2 * leg] = drag[leg, 0] if pushed else 0.0
        r[o + _DRAG + 2 * leg + 1] = drag[leg, 1] if pushed else 0.0
        r[o + _CAUGHT + leg] = 1.0 if pushed and caught[leg] else 0.0
    if not ran:
        for j in range(o + _MODE, o + _END):
            r[j] = np.nan
        return
    r[o + _MODE], r[o + _HEIGHT], r[o + _PHASE] = mode, height, phase
    for j in range(3):
        r[o + _V_EST + j] = v_est[j]
        r[o + _UP + j] = up[j]
    for j in range(4):
        r[o + _QUAT + j] = quat[j]
        r[o + _FF + j] = ff[j]
        r[o + _LEGS + j] = legs[j]
    if solved:
        r[o + _FOUND], r[o + _ITERATIONS], r[o + _NVAR] = found, iterations, nvar
        for leg in range(4):
            for k in range(3):
                r[o + _FORCE + 3 * leg + k] = forces[leg, k]
    else:
        for j in range(o + _FOUND, o + _SKILL):
            r[j] = np.nan
    for j in range(5):
        r[o + _SKILL + j] = skill[j]
