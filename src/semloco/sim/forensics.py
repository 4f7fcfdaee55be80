"""Fall forensics, recorded: the last `RECORD_S` seconds before every failure, at the tick rate.

A `semloco.sim.recorder.TickRecorder` keeps a ring buffer of raw per-tick rows;
`semloco.envs.backends.MujocoBackend` fills it once per control tick (after the tick's
physics), and the env takes a snapshot into a `FailureRecord` whenever it judges a failure. A
record holds what is needed to watch the failure again and to work out why it happened
(`semloco.bench.replay`, `semloco.bench.fall_rules`):

- the simulator's state at the end of each tick (the episode time and the trunk's position in
  float64, the rest of ``qpos`` and ``qvel`` in float32: 0.1 µrad and 10⁻⁷ of a velocity are far
  below anything a contact feels, while a float32 position 450 m along a trail would be off by
  30 µm), so that the world can be rebuilt and every recorded state set again
  (`mujoco.mj_forward` then gives the true contacts, their forces and normals);
- what acted on the robot during the tick: the torque each motor delivered and the
  vegetation layer's force and catch on each foot (float32);
- what the controller believed and did: its mode, estimated trunk velocity, height and ground
  normal, the measured IMU quaternion and foot forces it read, each leg's mode and the
  scheduler's phase, the MPC's solve status, its solver's iteration count
  (`semloco.control.qp_solvers`), size and step-0 forces (ground frame; from them and μ the
  rules tell the feet on their friction pyramid's edges), and the commanded skill (float32;
  NaN where the controller did not run, as under raw motor commands).

The two blocks' columns are named by a `RecordLayout` (`STATE_COLUMNS`, `TICK_COLUMNS`).
`save_records` / `load_records` store a run's records in one compressed ``.npz`` (the float
columns byte-shuffled first, as HDF5's shuffle filter does, which halves the size). A real
robot (`semloco.envs.backends.UdpBackend`) records nothing: it has no simulator state to
replay, and its failures carry no record.
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from semloco.robot.a1 import NUM_JOINTS, NUM_LEGS
from semloco.sim.failures import Failure

RECORD_S = 2.0
"""How much of the time before a failure a record keeps (s)."""

RECORDS_FORMAT = "semloco-failure-records-v1"

CONTROLLER_MODES = ("damping", "stand_up", "stand", "walk", "sit_down")
"""`semloco.control.ControllerMode` values in the order of the ``ctrl_mode`` column's codes."""

TICK_COLUMNS: tuple[tuple[str, int], ...] = (
    # (after the model's ``qpos_rest`` and ``qvel``, `tick_columns`) what acted during the tick
    ("tau_nm", NUM_JOINTS),  # torque each motor delivered at the tick's last physics step
    ("drag_force_n", 2 * NUM_LEGS),  # vegetation / mud force on each foot (x, y; world)
    ("drag_caught", NUM_LEGS),  # 1 where the layer's stems hold the foot (`LayerDrag` catch)
    # what the controller believed and did (NaN where it did not run)
    ("ctrl_mode", 1),  # index into `CONTROLLER_MODES`
    ("v_est_world_mps", 3),
    ("height_est_m", 1),
    ("up_est_world", 3),  # estimated ground normal
    ("imu_quat_wxyz", 4),  # the measured attitude the controller read
    ("foot_force_sensed_n", NUM_LEGS),  # the foot-force readings it read
    ("leg_mode", NUM_LEGS),  # `semloco.control.LegMode` values
    ("phase_fr_rad", 1),  # the trot scheduler's FR phase after the tick's update
    ("mpc_found", 1),
    ("mpc_iterations", 1),  # the solver's count (`semloco.control.qp_solvers`; NaN: none)
    ("mpc_num_variables", 1),
    ("mpc_force_n", 3 * NUM_LEGS),  # step-0 ground reaction forces on the robot (ground frame)
    ("skill", 5),  # forward speed (m/s), yaw rate (rad/s), SF (Hz), SH (m), BH (m)
)
"""The float32 block's columns after the model's state, in order: name and width."""

STATE_COLUMNS: tuple[tuple[str, int], ...] = (("t_s", 1), ("base_pos_m", 3))
"""The float64 block's columns: the episode time at the end of the tick and ``qpos[0:3]``, the
trunk's free-joint position."""


def tick_columns(nq: int, nv: int) -> tuple[tuple[str, int], ...]:
    """The float32 block's columns for a model with ``nq`` positions and ``nv`` velocities:
    ``qpos_rest`` (``qpos[3:]``), ``qvel``, then `TICK_COLUMNS`."""
    return (("qpos_rest", nq - 3), ("qvel", nv), *TICK_COLUMNS)


@dataclass(frozen=True)
class RecordLayout:
    """Named columns of a record's two blocks: ``state`` (float64) and ``tick`` (float32).

    Attributes
    ----------
    state : (name, width) of each column of the state block (`STATE_COLUMNS`).
    tick : (name, width) of each column of the tick block (`tick_columns`).
    """

    state: tuple[tuple[str, int], ...]
    tick: tuple[tuple[str, int], ...]
    _where: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        where = {}
        for block in ("state", "tick"):
            start = 0
            for name, width in getattr(self, block):
                if name in where:
                    raise ValueError(f"column {name!r} appears twice in a record layout")
                where[name] = (block, slice(start, start + int(width)))
                start += int(width)
        object.__setattr__(self, "_where", where)

    @classmethod
    def for_model(cls, nq: int, nv: int) -> RecordLayout:
        """The layout of a model with ``nq`` positions and ``nv`` velocities."""
        return cls(STATE_COLUMNS, tick_columns(nq, nv))

    def width(self, block: str) -> int:
        """Columns in ``block`` (``"state"`` or ``"tick"``)."""
        return sum(w for _, w in getattr(self, block))

    def where(self, name: str) -> tuple[str, slice]:
        """The block and the slice of column ``name``."""
        try:
            return self._where[name]
        except KeyError:
            raise KeyError(f"no column {name!r}; the layout has {', '.join(self._where)}") from None

    def slice(self, name: str) -> slice:
        """The slice of column ``name`` within its block."""
        return self.where(name)[1]

    def to_json(self) -> dict:
        return {"state": [list(c) for c in self.state], "tick": [list(c) for c in self.tick]}

    @classmethod
    def from_json(cls, data: dict) -> RecordLayout:
        return cls(
            tuple((str(n), int(w)) for n, w in data["state"]),
            tuple((str(n), int(w)) for n, w in data["tick"]),
        )


@dataclass(frozen=True)
class RecordContext:
    """What a record's world and robot were: enough to rebuild the world and judge the record.

    Attributes
    ----------
    task : ``"trail"`` or ``"field"``.
    course : the trail (a name of ``envs/trails``, a terrain name or a TOML path) or field name.
    course_segments : the trail's stretches, ``(terrain, length_m, slope_deg)`` each, where the
        env was given the trail itself (a `semloco.terrain.trail.TrailSpec`, as the sweep's
        courses are) rather than a name or a file: what rebuilds it (empty otherwise).
    terrain_seed : the world's seed (`semloco.envs.config.EnvConfig.terrain_seed`).
    catalogue : the terrain catalogue TOML (None: the shipped one).
    catalogue_digest : digest of the course's classes in it (`semloco.terrain.catalogue.catalogue_digest`).
    world_config : the streamed window's geometry (`WorldConfig` / `FieldWorldConfig` fields).
    model_path : the A1 MJCF (None: the shipped one).
    profile : the simulated robot (`semloco.robot.profiles`).
    reset_seed : the ``seed`` of the episode's ``reset`` (None: not given).
    put_backs : failures put back earlier in the episode.
    placed_t_s : episode time of the robot's last placement (0 at reset; a put-back's time).
    control_dt_s : the tick period.
    friction_coef, fz_min_n, fz_max_n : the MPC's friction pyramid and force bounds.
    contact_force_n, early_contact_after, lost_contact_before : the scheduler's touchdown
        threshold and its early / lost contact windows (`semloco.control.gait.SchedulerConfig`).
    envelope : the motors' torque–speed envelope: ``peak_torque_nm``, ``braking_torque_nm``,
        ``corner_speed_radps``, ``no_load_speed_radps`` (`semloco.robot.actuator.ActuatorModel`)
        and ``cap_nm`` (the robot's `torque_limit_nm`); infinities are stored as None.
    """

    task: str
    course: str
    terrain_seed: int
    course_segments: tuple[tuple[str, float, float], ...] = ()
    catalogue: str | None = None
    catalogue_digest: str = ""
    world_config: dict = field(default_factory=dict)
    model_path: str | None = None
    profile: str = "a1"
    reset_seed: int | None = None
    put_backs: int = 0
    placed_t_s: float = 0.0
    control_dt_s: float = 0.0025
    friction_coef: float = 0.45
    fz_min_n: float = 5.0
    fz_max_n: float = 300.0
    contact_force_n: float = 12.0
    early_contact_after: float = 0.6
    lost_contact_before: float = 0.5
    envelope: dict = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> RecordContext:
        known = {f.name for f in fields(cls)}
        values = {k: v for k, v in data.items() if k in known}
        segments = values.get("course_segments", ())
        values["course_segments"] = tuple((str(t), float(m), float(s)) for t, m, s in segments)
        return cls(**values)


@dataclass(frozen=True, eq=False)
class FailureRecord:
    """One failure and the ticks before it (see the module docstring).

    Attributes
    ----------
    failure : the failure, as the env judged it.
    context : the world and robot it happened in.
    layout : the columns of ``state`` and ``tick``.
    state : (n, layout.width("state")) float64, one row per tick, oldest first; the last row's
        ``t_s`` is the failure's time.
    tick : (n, layout.width("tick")) float32, the same ticks.
    """

    failure: Failure
    context: RecordContext
    layout: RecordLayout
    state: np.ndarray
    tick: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.state)
        if self.state.shape != (n, self.layout.width("state")) or self.tick.shape != (
            n,
            self.layout.width("tick"),
        ):
            raise ValueError(
                f"record blocks {self.state.shape} and {self.tick.shape} do not match the layout "
                f"({self.layout.width('state')} and {self.layout.width('tick')} columns)"
            )

    def __len__(self) -> int:
        return len(self.state)

    def column(self, name: str) -> np.ndarray:
        """Column ``name`` of every row, (n, width) (a view)."""
        block, cols = self.layout.where(name)
        return getattr(self, block)[:, cols]

    @property
    def t_s(self) -> np.ndarray:
        """The rows' episode times (s)."""
        return self.state[:, 0]

    @property
    def qpos(self) -> np.ndarray:
        """(n, nq) the simulator's positions (float64)."""
        return np.hstack([self.column("base_pos_m"), self.column("qpos_rest").astype(np.float64)])

    @property
    def qvel(self) -> np.ndarray:
        """(n, nv) the simulator's velocities (float64)."""
        return self.column("qvel").astype(np.float64)


# --- storage -------------------------------------------------------------------------------------
def _shuffled(a: np.ndarray) -> np.ndarray:
    """The bytes of ``a`` (n, c) grouped by byte significance, then column, then row: floats
    whose high bytes change slowly compress far better so (HDF5's shuffle filter)."""
    a = np.ascontiguousarray(a)
    return np.ascontiguousarray(a.view(np.uint8).reshape(*a.shape, a.itemsize).transpose(2, 1, 0))


def _unshuffled(b: np.ndarray, dtype, shape: tuple[int, int]) -> np.ndarray:
    n, c = shape
    itemsize = np.dtype(dtype).itemsize
    return np.ascontiguousarray(b.reshape(itemsize, c, n).transpose(2, 1, 0)).view(dtype).reshape(n, c)


def records_bytes(records: Sequence[FailureRecord]) -> bytes:
    """``records`` as the bytes of a compressed ``.npz`` (what `save_records` writes)."""
    meta = {
        "format": RECORDS_FORMAT,
        "records": [
            {
                "failure": r.failure.to_json(),
                "context": r.context.to_json(),
                "layout": r.layout.to_json(),
                "rows": len(r),
            }
            for r in records
        ],
    }
    arrays = {"meta": np.frombuffer(json.dumps(meta).encode(), np.uint8)}
    for k, r in enumerate(records):
        arrays[f"state_{k}"] = _shuffled(r.state.astype(np.float64))
        arrays[f"tick_{k}"] = _shuffled(r.tick.astype(np.float32))
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def save_records(path: Path | str, records: Sequence[FailureRecord]) -> Path:
    """Write ``records`` to ``path`` (a compressed ``.npz``), atomically; the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(records_bytes(records))
    tmp.replace(path)
    return path


def load_records(path: Path | str | bytes) -> tuple[FailureRecord, ...]:
    """The records in a file written by `save_records` (or its bytes)."""
    source = io.BytesIO(path) if isinstance(path, bytes) else path
    with np.load(source, allow_pickle=False) as npz:
        meta = json.loads(npz["meta"].tobytes().decode())
        if meta.get("format") != RECORDS_FORMAT:
            raise ValueError(
                f"not a failure-record file ({meta.get('format')!r}, expected {RECORDS_FORMAT!r})"
            )
        out = []
        for k, m in enumerate(meta["records"]):
            layout = RecordLayout.from_json(m["layout"])
            n = int(m["rows"])
            state = _unshuffled(npz[f"state_{k}"], np.float64, (n, layout.width("state")))
            tick = _unshuffled(npz[f"tick_{k}"], np.float32, (n, layout.width("tick")))
            out.append(
                FailureRecord(
                    Failure.from_json(m["failure"]),
                    RecordContext.from_json(m["context"]),
                    layout,
                    state,
                    tick,
                )
            )
    return tuple(out)


def finite_or_none(value: float) -> float | None:
    """``value``, or None for an infinity (JSON has none)."""
    return None if math.isinf(value) else float(value)
