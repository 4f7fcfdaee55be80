"""Replaying a failure record: its world rebuilt, each recorded state set again.

A `semloco.sim.forensics.FailureRecord` keeps the simulator's state at every tick and the world
it walked in (`RecordContext`). `Replay` rebuilds that world (the trail or field with its terrain
seed, catalogue and window geometry, through the env factory, without a camera unless asked),
and `Replay.set_row` puts one recorded state back: ``qpos``, ``qvel``, the motor torques and the
layer's foot forces, the window of tiles around the trunk, then `mujoco.mj_forward`. What the
simulator knew then follows: the true foot contacts, each contact's force and normal, the
foot positions and velocities, the terrain class and the ground height under each foot.
`timeline` works all of it out for every row into the `semloco.bench.fall_timeline.Timeline`
the rule set reads. `frames` and `play_in_viewer` show the
replayed states from the chase camera or in MuJoCo's viewer.

A world whose classes changed since the record (another catalogue digest) is rebuilt as it is
now; `Replay.world_changed` says so, and the explain summary flags the record.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator

import mujoco
import numpy as np

from semloco.bench.fall_rules import WALL_NORMAL_Z, Timeline
from semloco.control.gait import TROT_OFFSETS_RAD
from semloco.robot import a1
from semloco.sim.forensics import FailureRecord, RecordContext

VIEWER_CLOSE_S = 10.0
"""How long `play_in_viewer` waits for the closed viewer's thread to end (s)."""
_CONTROLLED_MODES = (2.0, 3.0)  # `CONTROLLER_MODES` codes of "stand" and "walk"


def rebuild_env(context: RecordContext, camera: bool = False):
    """The env a record was walked in (its world; the robot standing at the start)."""
    from semloco.envs import make_field_env, make_terrain_env
    from semloco.terrain.layouts import FieldWorldConfig, WorldConfig
    from semloco.terrain.trail import Segment, TrailSpec

    options = {
        "terrain_seed": context.terrain_seed,
        "camera": camera,
        "catalogue_path": context.catalogue,
        "profile": context.profile,
        "model_path": context.model_path,
    }
    if context.task == "field":
        world = FieldWorldConfig(**context.world_config) if context.world_config else None
        return make_field_env(field=context.course, field_world=world, **options)
    world = WorldConfig(**context.world_config) if context.world_config else None
    trail = context.course
    if context.course_segments:  # the trail was given itself, not by name
        trail = TrailSpec(context.course, tuple(Segment(*s) for s in context.course_segments))
    return make_terrain_env(trail=trail, world_config=world, **options)


class Replay:
    """A record's world rebuilt, to set its states again (see the module docstring).

    Parameters
    ----------
    context : the record's context (`FailureRecord.context`).
    env : an env already built for it (records of one run share one); None builds one.
    camera : build the env with its camera (for `frames`).
    """

    def __init__(self, context: RecordContext, env=None, camera: bool = False):
        self.context = context
        self.env = env if env is not None else rebuild_env(context, camera=camera)
        self.world, self.robot = self.env.world, self.env.robot
        self.model, self.data = self.world.model, self.robot.data
        m = self.model
        self.world_changed = bool(context.catalogue_digest) and context.catalogue_digest != _digest(self.env)
        body = {
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n): leg for leg, n in enumerate(a1.FOOT_BODIES)
        }
        self.foot_bodies = np.array(list(body))
        self._leg_of_geom = np.array([body.get(int(b), -1) for b in m.geom_bodyid])
        trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, a1.TRUNK_BODY)
        self._robot_geom = m.body_rootid[m.geom_bodyid] == trunk
        joints = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in a1.JOINT_NAMES]
        self.dof = np.array([m.jnt_dofadr[j] for j in joints])
        self.actuator = np.array(
            [next(i for i in range(m.nu) if m.actuator_trnid[i, 0] == j) for j in joints]
        )
        self._placed = False

    # --- states ------------------------------------------------------------------------------
    def set_row(self, record: FailureRecord, k: int, qpos=None, qvel=None) -> None:
        """Put row ``k`` of ``record`` back into the simulator and run `mujoco.mj_forward`."""
        d, m = self.data, self.model
        d.qpos[:] = record.qpos[k] if qpos is None else qpos
        d.qvel[:] = record.qvel[k] if qvel is None else qvel
        x, y = float(d.qpos[0]), float(d.qpos[1])
        if not self._placed:
            self.world.reset(x, y)
            self._placed = True
        self.world.update(x, y)
        d.ctrl[self.actuator] = record.column("tau_nm")[k]
        d.xfrc_applied[:] = 0.0
        d.xfrc_applied[self.foot_bodies, :2] = record.column("drag_force_n")[k].reshape(a1.NUM_LEGS, 2)
        if self.world.foot_ground is not None:  # the plates follow the feet
            mujoco.mj_kinematics(m, d)
            self.world.foot_ground.place(m, d)
        mujoco.mj_forward(m, d)

    def rows(self, record: FailureRecord, stride: int = 1) -> Iterator[int]:
        """Set every ``stride``-th row in turn (the last one always), yielding its index."""
        qpos, qvel = record.qpos, record.qvel
        picks = list(range(0, len(record), max(1, stride)))
        if picks and picks[-1] != len(record) - 1:
            picks.append(len(record) - 1)
        for k in picks:
            self.set_row(record, k, qpos[k], qvel[k])
            yield k

    def foot_contacts(self) -> list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
        """The feet's contacts with the world now: (leg, position, normal on the foot, force on
        the foot), world frame."""
        d, m = self.data, self.model
        out, f6 = [], np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            leg1, leg2 = self._leg_of_geom[g1], self._leg_of_geom[g2]
            if leg1 >= 0 and not self._robot_geom[g2]:
                leg, sign = int(leg1), -1.0  # the foot is geom1: the force on it is −F
            elif leg2 >= 0 and not self._robot_geom[g1]:
                leg, sign = int(leg2), 1.0
            else:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            frame = c.frame.reshape(3, 3)
            out.append((leg, c.pos.copy(), sign * frame[0], sign * (frame.T @ f6[:3])))
        return out

    # --- the timeline ------------------------------------------------------------------------
    def timeline(self, record: FailureRecord) -> Timeline:
        """What the simulator knew at each row of ``record``, for the rule set."""
        n, legs = len(record), a1.NUM_LEGS
        feet = np.zeros((n, legs, 3))
        foot_vel = np.zeros((n, legs, 3))
        trunk_contact = np.zeros(n, bool)
        contacts: list[tuple[int, int, np.ndarray, np.ndarray, np.ndarray]] = []
        v6 = np.zeros(6)
        for k in self.rows(record):
            truth = self.robot.privileged_state()
            trunk_contact[k] = truth.trunk_ground_contact
            feet[k] = truth.foot_pos_world_m
            for leg, body in enumerate(self.foot_bodies):
                mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, int(body), v6, 0)
                foot_vel[k, leg] = v6[3:]
            contacts.extend((k, leg, pos, normal, force) for leg, pos, normal, force in self.foot_contacts())
        loads = self._contact_loads(n, contacts)
        return _assemble(record, self, feet, foot_vel, trunk_contact, loads)

    @staticmethod
    def _contact_loads(n: int, contacts) -> dict[str, np.ndarray]:
        """Per row and foot: the normal load Σ fᵢ, the squeeze Σ fᵢ − |Σ fᵢ nᵢ| and the largest
        force of a contact with a horizontal normal (`WALL_NORMAL_Z`)."""
        legs = a1.NUM_LEGS
        load, wall = np.zeros((n, legs)), np.zeros((n, legs))
        net = np.zeros((n, legs, 3))
        if contacts:
            rows = np.array([c[0] for c in contacts])
            leg = np.array([c[1] for c in contacts])
            normal = np.array([c[3] for c in contacts])
            force = np.array([c[4] for c in contacts])
            fn = np.einsum("ij,ij->i", force, normal)
            np.add.at(load, (rows, leg), fn)
            np.add.at(net, (rows, leg), fn[:, None] * normal)
            horizontal = np.abs(normal[:, 2]) < WALL_NORMAL_Z
            np.maximum.at(wall, (rows, leg), np.where(horizontal, np.linalg.norm(force, axis=1), 0.0))
        squeeze = np.maximum(load - np.linalg.norm(net, axis=2), 0.0)
        return {"load": load, "squeeze": squeeze, "wall": wall}

    # --- watching ----------------------------------------------------------------------------
    def frames(self, record: FailureRecord, fps: float = 50.0) -> Iterator[np.ndarray]:
        """The chase camera's RGB frames of the replayed states, ``fps`` of them a second."""
        stride = max(1, round(1.0 / (fps * self.context.control_dt_s)))
        for _ in self.rows(record, stride):
            yield self.env.backend.render("rgb_array", None)

    def close(self) -> None:
        self.env.close()


def _digest(env) -> str:
    from semloco.envs.forensics import static_context

    return static_context(env).catalogue_digest


def tau_limits_nm(envelope: dict, tau_nm: np.ndarray, dq_radps: np.ndarray) -> np.ndarray:
    """The envelope's limit for each delivered torque: at the joint's speed in the direction of
    motion (`semloco.robot.actuator.ActuatorModel.aligned_limit_nm`), the braking limit
    against it, both capped (`RecordContext.envelope`)."""
    peak, braking = (
        float(envelope.get("peak_torque_nm", a1.TORQUE_LIMIT_NM)),
        float(envelope.get("braking_torque_nm", a1.TORQUE_LIMIT_NM)),
    )
    cap = envelope.get("cap_nm")
    cap = math.inf if cap is None else float(cap)
    x1, x2 = envelope.get("corner_speed_radps"), envelope.get("no_load_speed_radps")
    speed = np.abs(dq_radps)
    if x2 is None:
        aligned = np.full_like(speed, peak)
    else:
        x1 = math.inf if x1 is None else float(x1)
        slope = peak / (float(x2) - x1)
        aligned = np.clip(slope * (float(x2) - speed), 0.0, peak)
    with_motion = tau_nm * dq_radps >= 0.0
    return np.minimum(np.where(with_motion, aligned, braking), cap)


def _assemble(record: FailureRecord, replay: Replay, feet, foot_vel, trunk_contact, loads) -> Timeline:
    """The `Timeline` of ``record`` from its columns and the replayed quantities."""
    ctx, world = record.context, replay.world
    qpos, qvel = record.qpos, record.qvel
    quat = qpos[:, 3:7]
    up_z = 1.0 - 2.0 * (quat[:, 1] ** 2 + quat[:, 2] ** 2)
    ground_z = world.ground_height(feet[..., 0], feet[..., 1])
    trunk_ground = world.ground_height(qpos[:, 0], qpos[:, 1])
    names = sorted({world.terrain_at(float(x), float(y)).name for x, y in feet[:, :, :2].reshape(-1, 2)})
    index = {name: i for i, name in enumerate(names)}
    foot_terrain = np.array(
        [[index[world.terrain_at(float(x), float(y)).name] for x, y in row] for row in feet[:, :, :2]]
    ).reshape(len(record), a1.NUM_LEGS)
    mode = record.column("ctrl_mode")[:, 0]
    tau = record.column("tau_nm").astype(float)
    # the torque of a tick's last physics step was worked out at its speed half a tick before
    # the row's end: the limit at the mean of the row's and the previous row's speeds
    dq = qvel[:, replay.dof]
    dq = 0.5 * (dq + np.vstack([dq[:1], dq[:-1]]))
    phase_fr = record.column("phase_fr_rad")[:, 0].astype(float)
    f = record.failure
    t_fail = float(f.t_s if f.t_s is not None else record.t_s[-1])
    leg_mode = np.nan_to_num(record.column("leg_mode"), nan=-1).astype(int)
    drag = np.linalg.norm(record.column("drag_force_n").reshape(-1, a1.NUM_LEGS, 2), axis=2)
    return Timeline(
        kind=f.kind, reason=f.reason, terrain=f.terrain, failure_t_s=t_fail,
        put_backs=ctx.put_backs, placed_t_s=ctx.placed_t_s, dt_s=ctx.control_dt_s, t_s=record.t_s.copy(),
        tilt_deg=np.degrees(np.arccos(np.clip(up_z, -1.0, 1.0))), trunk_contact=trunk_contact,
        height_m=qpos[:, 2] - trunk_ground, height_est_m=record.column("height_est_m")[:, 0].astype(float),
        v_true_mps=qvel[:, :3], v_est_mps=record.column("v_est_world_mps").astype(float),
        attitude_error_deg=_tilt_between(quat, record.column("imu_quat_wxyz").astype(float)),
        controlled=np.isin(mode, _CONTROLLED_MODES), leg_mode=leg_mode,
        phase_rad=(phase_fr[:, None] + TROT_OFFSETS_RAD) % (2.0 * math.pi),
        foot_force_n=loads["load"], sensed_force_n=record.column("foot_force_sensed_n").astype(float),
        wall_force_n=loads["wall"], squeeze_n=loads["squeeze"],
        slip_mps=np.linalg.norm(foot_vel[..., :2], axis=2), foot_pos_m=feet,
        drag_force_n=drag, drag_caught=record.column("drag_caught") > 0.5,
        tau_nm=tau, tau_limit_nm=tau_limits_nm(ctx.envelope, tau, dq),
        mpc_found=record.column("mpc_found")[:, 0].astype(float),
        mpc_variables=np.nan_to_num(record.column("mpc_num_variables")[:, 0]).astype(float),
        mpc_iterations=record.column("mpc_iterations")[:, 0].astype(float),
        mpc_force_n=record.column("mpc_force_n").astype(float).reshape(-1, a1.NUM_LEGS, 3),
        skill=record.column("skill").astype(float), contact_force_threshold_n=ctx.contact_force_n,
        early_contact_after=ctx.early_contact_after, friction_coef=ctx.friction_coef, fz_max_n=ctx.fz_max_n,
        foot_terrain=foot_terrain, terrain_names=tuple(names), ground_z_m=ground_z,
        x_m=f.x_m, extra={"world_changed": replay.world_changed, "foot_speed_z_mps": foot_vel[..., 2]},
    )  # fmt: skip


def _tilt_between(quat_a: np.ndarray, quat_b: np.ndarray) -> np.ndarray:
    """(n,) angle (degrees) between the z axes of two rows of (w, x, y, z) quaternions."""

    def z_axis(q):
        w, x, y, z = q.T
        return np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)

    za, zb = z_axis(quat_a), z_axis(quat_b)
    zb = zb / np.maximum(np.linalg.norm(zb, axis=1, keepdims=True), 1e-12)
    cos = np.clip(np.einsum("ij,ij->i", za, zb), -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def play_in_viewer(
    replay: Replay, record: FailureRecord, loops: int = 0, speed: float = 1.0, viewer=None
) -> int:
    """Play ``record`` in MuJoCo's interactive viewer (needs a display), ``loops`` times (0:
    until the window is closed) at ``speed`` × real time; the frames shown."""
    import mujoco.viewer

    dt_s = record.context.control_dt_s
    stride = max(1, round(1.0 / (60.0 * dt_s)))  # ~60 frames a second
    shown, loop = 0, 0
    replay.world.paint_textures()
    running = set(threading.enumerate())
    handle = viewer if viewer is not None else mujoco.viewer.launch_passive(replay.model, replay.data)
    # the viewer's thread, waited for after closing: one still drawing when the model is freed,
    # or when GLFW terminates at exit, crashes or hangs the process
    drawing = set(threading.enumerate()) - running
    try:
        while handle.is_running() and (loops == 0 or loop < loops):
            for _ in replay.rows(record, stride):
                start = time.perf_counter()
                handle.sync()
                shown += 1
                if not handle.is_running():
                    break
                time.sleep(max(0.0, stride * dt_s / speed - (time.perf_counter() - start)))
            loop += 1
    finally:
        if viewer is None:
            handle.close()
            for thread in drawing:
                thread.join(VIEWER_CLOSE_S)
    return shown
