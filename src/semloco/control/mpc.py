"""`ConvexMpc`: the stance-leg convex MPC (after Di Carlo et al. 2018; paper App. A).

The base is a single rigid body with the robot's locked inertia, driven by the ground
reaction forces of the stance feet. With state
``x = (roll, pitch, yaw, p, ω, v, g)`` (13; the last entry is the constant gravity
magnitude) the linearised dynamics, expressed in a yaw-aligned *ground* frame, are

    Θ̇ = ω,   ṗ = v,   ω̇ = I⁻¹ Σ rᵢ × fᵢ,   v̇ = Σ fᵢ / m + g ĝ

with ĝ the gravity direction in that frame (not −z on a slope). Euler discretisation over
``dt_s`` gives ``x⁺ = A x + Σ Bᵢ fᵢ``. Stacking the horizon, ``X = Φ x₀ + Γ U`` (condensed
form), and the QP over the stance-foot forces ``U`` is

    min ½ Uᵀ H U + gᵀ U,   H = Γᵀ L Γ + α I,   g = Γᵀ L (Φ x₀ − X_ref)
    s.t. |fx|, |fy| ≤ μ fz,   fz_min ≤ fz ≤ fz_max          (friction pyramid, force bounds)

Force variables of legs that are predicted to swing at a horizon step are removed, so the
QP has 3 variables per (step, stance leg). It is solved by the solver ``MpcConfig.solver``
names (`semloco.control.qp_solvers`: DAQP by default, ProxQP's dense solver as before),
warm-started from the previous tick's solution. Importing this module loads no solver: the
solver's library is loaded when a `ConvexMpc` is made or at its first solve (ProxQP on the
build `semloco.control.qp_backend` chooses).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from semloco.control.condensing import (
    Condensing,
    ContactPattern,
    TickQp,
    WarmStart,
    condensed_cost,
    fill_dynamics,
    keep_solution,
    structured_cost,
    tick_qp,
)
from semloco.control.qp_solvers import check_solver_name, make_solver
from semloco.jit import as_array
from semloco.robot.a1 import NUM_LEGS

STATE_DIM = 13
GRAVITY_MPS2 = 9.81

PRODUCT_CONDENSING = frozenset({"proxqp", "qpsolvers:proxqp"})
"""The solvers whose QP cost is formed as in 5227cf5 (`condensing.condensed_cost`: Γ gathered,
then one BLAS product), so that their results stay bit for bit those of 5227cf5; the others
get `condensing.structured_cost`, the same cost to rounding in half the time."""


@dataclass(frozen=True)
class MpcWeights:
    """Diagonal tracking weights of the MPC state.

    Defaults are the authors' controller's, except two:

    - ``yaw``: they left heading free (0), which lets the trunk's heading wander ~2° over
      20 s and the robot drift 0.6 m sideways at 1.5 m/s; tracking the integrated yaw-rate
      command with weight 1 keeps the drift ≈ 0.15 m.
    - ``vz``: with 0, the last force of the horizon only costs regularisation, so the
      optimum tapers the forces to zero at the horizon's end and over-pushes now (a standing
      robot gets 1.2 m g at step 0); 0.1, as for vx and vy, removes that end effect.
    """

    roll: float = 1.0
    pitch: float = 1.0
    yaw: float = 1.0
    x: float = 0.0
    y: float = 0.0
    z: float = 20.0
    roll_rate: float = 0.0
    pitch_rate: float = 0.0
    yaw_rate: float = 0.1
    vx: float = 0.1
    vy: float = 0.1
    vz: float = 0.1

    def as_array(self) -> np.ndarray:
        """The 13 weights in state order (gravity entry 0)."""
        w = np.array(
            [
                self.roll,
                self.pitch,
                self.yaw,
                self.x,
                self.y,
                self.z,
                self.roll_rate,
                self.pitch_rate,
                self.yaw_rate,
                self.vx,
                self.vy,
                self.vz,
                0.0,
            ]
        )
        if not np.isfinite(w).all() or (w < 0).any():
            raise ValueError(f"MpcWeights must be finite and non-negative, got {self}")
        return w


@dataclass(frozen=True)
class MpcConfig:
    """Settings of `ConvexMpc`.

    Attributes
    ----------
    horizon_steps, dt_s : prediction horizon (10 × 0.025 s in the paper).
    weights : state tracking weights.
    force_regularization : α, weight on ‖f‖² (1e-5).
    friction_coef : μ of the friction pyramid, below the grip of every ground the robot may
        meet (the catalogue's slipperiest, mud and moss, have 0.3): a QP that counts on more
        grip than the ground has plans forces the foot cannot hold (the authors used 0.4–0.45;
        at 0.45 moss failed 24 times per 100 m on plates, at 0.25 2.5; docs/failures.md).
    fz_min_n, fz_max_n : normal-force bounds per stance foot (N).
    eps_abs : ProxQP's absolute tolerance (solver ``"proxqp"``).
    warm_start : start the solver from the previous tick's primal and dual solution.
    precondition : let ProxQP equilibrate the problem first. Off by default: on this QP it
        gives the same forces and costs ~20 % of the solve (``semloco bench perf``).
    solver : the stance-QP solver, a name in `semloco.control.qp_solvers.QP_SOLVERS`:
        ``"daqp"`` (dual active set, exact on its active set: forces within 1e-6 N of an exact
        solve on every recorded walk problem), ``"proxqp"`` (ProxQP's dense solver to
        ``eps_abs``, the solver of 5227cf5 and its results) or ``"qpsolvers:NAME"``.
    """

    horizon_steps: int = 10
    dt_s: float = 0.025
    weights: MpcWeights = field(default_factory=MpcWeights)
    force_regularization: float = 1e-5
    friction_coef: float = 0.25
    fz_min_n: float = 5.0
    fz_max_n: float = 300.0
    eps_abs: float = 1e-4
    warm_start: bool = True
    precondition: bool = False
    solver: str = "daqp"

    def __post_init__(self):
        check_solver_name(self.solver)
        if self.horizon_steps < 1 or self.dt_s <= 0:
            raise ValueError(
                f"MPC horizon needs ≥ 1 step of positive length: {self.horizon_steps} steps of {self.dt_s} s"
            )
        if not 0 < self.friction_coef < 2:
            raise ValueError(f"friction_coef={self.friction_coef} outside (0, 2)")
        if not 0 <= self.fz_min_n < self.fz_max_n:
            raise ValueError(f"need 0 ≤ fz_min_n < fz_max_n, got {self.fz_min_n}, {self.fz_max_n}")


@dataclass
class MpcProblem:
    """One tick's MPC inputs, all in the yaw-aligned ground frame.

    Attributes
    ----------
    x0 : (13,) current state (roll, pitch, yaw, p, ω, v, g).
    x_ref : (horizon, 13) desired states at steps 1..N.
    foot_pos_rel_com : (4, 3) foot positions relative to the COM (predicted landing
        positions for swinging legs).
    stance : (horizon, 4) bool, which legs may push at each step (row 0 = now).
    inertia : (3, 3) locked inertia about the COM in this frame.
    mass_kg : total mass.
    gravity_dir : (3,) unit gravity direction in this frame ((0, 0, −1) on flat ground).
    """

    x0: np.ndarray
    x_ref: np.ndarray
    foot_pos_rel_com: np.ndarray
    stance: np.ndarray
    inertia: np.ndarray
    mass_kg: float
    gravity_dir: np.ndarray


@dataclass
class MpcSolution:
    """Result of one MPC solve.

    Attributes
    ----------
    found : whether the solver reported the QP solved.
    forces : (4, 3) ground reaction forces on the robot at step 0 (zeros for swing legs).
    num_variables, num_constraints : QP size this tick.
    """

    found: bool
    forces: np.ndarray
    num_variables: int
    num_constraints: int


def friction_pyramid(mu: float) -> np.ndarray:
    """Rows ``C`` with ``C f ≤ (0, 0, 0, 0, −fz_min, fz_max)``: the pyramid and normal bounds."""
    return np.array(
        [
            [1.0, 0.0, -mu],
            [-1.0, 0.0, -mu],
            [0.0, 1.0, -mu],
            [0.0, -1.0, -mu],
            [0.0, 0.0, -1.0],
            [0.0, 0.0, 1.0],
        ]
    )


class ConvexMpc:
    """Condensed convex MPC over stance-foot forces, solved every control tick.

    Constant structure (A's powers pattern, lag indices, weights) is built once, and what a
    contact schedule fixes once per schedule; each `solve` only fills in this tick's inertia,
    foot positions and state.
    """

    def __init__(self, config: MpcConfig | None = None):
        self.config = cfg = config or MpcConfig()
        n = cfg.horizon_steps
        self._pyramid = friction_pyramid(cfg.friction_coef)
        self._h_block = np.array([0.0, 0.0, 0.0, 0.0, -cfg.fz_min_n, cfg.fz_max_n])
        self._condensing = _condensing(cfg)
        self._condensing_fields = tuple(self._condensing)
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        self._lag = np.where(i >= j, i - j, n)  # index n selects Γ's zero block
        self._constraints: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        # each pattern with the plain tuple of its fields, what the kernels take (semloco.jit)
        self._patterns: dict[bytes, tuple[ContactPattern, tuple]] = {}
        self._warm = WarmStart(np.zeros(n * NUM_LEGS * 3), np.zeros(n * NUM_LEGS * len(self._h_block)))
        self._warm_fields = tuple(self._warm)
        self.qp_solver = make_solver(cfg)
        """The `semloco.control.qp_solvers` solver ``config.solver`` names."""
        self._product = cfg.solver in PRODUCT_CONDENSING
        self._cost = condensed_cost if self._product else structured_cost
        self.last_solution: MpcSolution | None = None

    def reset(self) -> None:
        """Forget the warm start (a new episode must not depend on the last one)."""
        self._warm.primal[:] = 0.0
        self._warm.dual[:] = 0.0
        self.last_solution = None

    def _pattern(self, stance: np.ndarray) -> tuple[ContactPattern, tuple]:
        """The `ContactPattern` of ``stance`` and the plain tuple of its fields."""
        key = stance.tobytes()
        pattern = self._patterns.get(key)
        if pattern is None:
            built = self._build_pattern(stance)
            pattern = self._patterns[key] = (built, tuple(built))
        return pattern

    def _build_pattern(self, stance: np.ndarray) -> ContactPattern:
        n, r, m = self.config.horizon_steps, self._condensing.rows.size, 3 * NUM_LEGS
        legs = stance.reshape(n, NUM_LEGS).astype(bool)
        cols = np.flatnonzero(np.repeat(legs, 3, axis=1))
        dual_cols = np.flatnonzero(np.repeat(legs.reshape(-1), len(self._h_block)))
        step, col = cols // m, cols % m
        i = np.repeat(np.arange(n), r)  # Γ row → horizon step
        row = np.tile(np.arange(r), n)  # Γ row → weighted state
        lag = self._lag[i[:, None], step[None, :]]
        return ContactPattern(
            n_var=cols.size,
            cols=cols,
            dual_cols=dual_cols,
            n_step0=int(np.count_nonzero(cols < m)),
            n_stance_now=max(int(legs[0].sum()), 1),
            gamma_index=(lag * r + row[:, None]) * m + col[None, :],
            H=np.zeros((cols.size, cols.size)),
            g=np.zeros(cols.size),
            x_init=np.zeros(cols.size),
            z_init=np.zeros(dual_cols.size),
        )

    def _constraint_rows(self, blocks: int) -> tuple[np.ndarray, np.ndarray]:
        if blocks not in self._constraints:
            G = np.kron(np.eye(blocks), self._pyramid)
            h = np.tile(self._h_block, blocks)
            self._constraints[blocks] = (G, h)
        return self._constraints[blocks]

    def dynamics(self, problem: MpcProblem) -> tuple[np.ndarray, np.ndarray]:
        """Powers ``A^k`` (k = 0..N, shape (N+1, 13, 13)) and ``B`` (13, 12) for all 4 legs.

        ``A = I + M`` with M nilpotent of order 3 (Θ←ω, p←v←g), so
        ``A^k = I + k M + k(k−1)/2 M²`` exactly; only the gravity column depends on the tick.
        The arrays are reused: the next call overwrites them.
        """
        fill_dynamics(self._condensing_fields, *self._checked_body(problem))
        return self._condensing.powers, self._condensing.B

    def _checked_body(self, problem: MpcProblem) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """``(gravity_dir, foot_pos_rel_com, inertia, mass_kg)`` of ``problem``, checked."""
        return (
            as_array("gravity_dir", problem.gravity_dir, (3,)),
            as_array("foot_pos_rel_com", problem.foot_pos_rel_com, (NUM_LEGS, 3)),
            as_array("inertia", problem.inertia, (3, 3)),
            float(problem.mass_kg),
        )

    def condensed_cost(self, problem: MpcProblem) -> tuple[np.ndarray, np.ndarray]:
        """This tick's QP cost ``(H, g)`` over its stance variables, scaled to unit curvature."""
        pattern = self._pattern(problem.stance)
        self._condensed_cost(problem, pattern)
        return pattern[0].H.copy(), pattern[0].g.copy()

    def _condensed_cost(self, problem: MpcProblem, pattern: tuple[ContactPattern, tuple]) -> None:
        """The dynamics and the QP cost of ``problem`` into the pattern's ``H`` and ``g``."""
        x0 = as_array("x0", problem.x0, (STATE_DIM,))
        x_ref = as_array("x_ref", problem.x_ref, (self.config.horizon_steps, STATE_DIM))
        self._cost(self._condensing_fields, pattern[1], *self._checked_body(problem), x0, x_ref)

    def solve(self, problem: MpcProblem) -> MpcSolution:
        """Solve this tick's QP and return the step-0 foot forces."""
        both = self._pattern(problem.stance)
        if both[0].n_var == 0:
            return self.solve_written(both)
        x0 = as_array("x0", problem.x0, (STATE_DIM,))
        x_ref = as_array("x_ref", problem.x_ref, (self.config.horizon_steps, STATE_DIM))
        tick_qp(tuple(self.tick_qp(both, problem.mass_kg)), *self._checked_body(problem), x0, x_ref)
        return self.solve_written(both)

    def pattern_of(self, stance: np.ndarray) -> tuple[ContactPattern, tuple]:
        """The `ContactPattern` of a (horizon, 4) stance and the plain tuple of its fields (made
        once per pattern)."""
        return self._pattern(stance)

    def tick_qp(self, pattern: tuple[ContactPattern, tuple], mass_kg: float) -> TickQp:
        """What `condensing.tick_qp` writes ``pattern``'s QP through, for a body of ``mass_kg``:
        a compiled stage that fills in the tick's problem itself calls it, then `solve_written`."""
        # no force last tick: start at m g / n
        cold_fz = mass_kg * GRAVITY_MPS2 / pattern[0].n_stance_now
        warm = self.config.warm_start
        return TickQp(self._condensing_fields, pattern[1], self._warm_fields, self._product, warm, cold_fz)

    def solve_written(self, pattern: tuple[ContactPattern, tuple]) -> MpcSolution:
        """Solve the QP `condensing.tick_qp` wrote into ``pattern``'s buffers; keep its solution
        as the next warm start and return the step-0 foot forces."""
        pattern, fields = pattern
        forces = np.zeros((NUM_LEGS, 3))
        if pattern.n_var == 0:
            self.last_solution = MpcSolution(False, forces, 0, 0)
            return self.last_solution
        G, h = self._constraint_rows(pattern.n_var // 3)
        x_init, z_init = (pattern.x_init, pattern.z_init) if self.config.warm_start else (None, None)
        found, x, z = self.qp_solver.solve(pattern.H, pattern.g, G, h, x_init, z_init)
        found = keep_solution(found, x, z, self._warm_fields, fields, forces)
        self.last_solution = MpcSolution(found, forces, pattern.n_var, G.shape[0])
        return self.last_solution


def _condensing(cfg: MpcConfig) -> Condensing:
    """The `Condensing` of a horizon and its weights (the gravity column and B stay zero)."""
    n, w = cfg.horizon_steps, cfg.weights.as_array()
    rows = np.flatnonzero(w)  # only weighted states enter the cost
    M = np.zeros((STATE_DIM, STATE_DIM))
    M[0:3, 6:9] = np.eye(3) * cfg.dt_s
    M[3:6, 9:12] = np.eye(3) * cfg.dt_s
    powers = np.eye(STATE_DIM) + np.arange(n + 1, dtype=float)[:, None, None] * M
    # B's rows 0–5 are zero and A^k (below its gravity column) adds to a state k·dt times its
    # rate (Θ←ω, p←v), so row r of A^k B is one row of B, scaled: the block product is one
    # broadcast multiply, and equals the matrix product exactly (one term per entry)
    block_src = np.where(rows < 6, rows + 6, rows)
    block_coef = powers[:n, rows, block_src]  # (N, r)
    # each weighted row copies one of B's velocity rows 6–11 (Θ←ω, p←v; the rates themselves)
    step_gram = np.zeros((n, n, 6))
    for j in range(n):
        for k in range(n):
            for i in range(max(j, k), n):
                np.add.at(step_gram[j, k], block_src - 6, w[rows] * block_coef[i - j] * block_coef[i - k])
    return Condensing(
        powers=powers,
        B=np.zeros((STATE_DIM, 3 * NUM_LEGS)),
        blocks=np.zeros((n + 1, rows.size, 3 * NUM_LEGS)),
        block_coef=np.ascontiguousarray(block_coef[:, :, None]),
        block_src=block_src,
        rows=rows,
        weights=np.tile(w[rows], n),
        dt_s=float(cfg.dt_s),
        regularization=float(cfg.force_regularization),
        step_gram=step_gram,
    )
