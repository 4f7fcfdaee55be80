"""The stance QP's solvers on the QPs of real walks: time per solve, iterations, force error.

Run it from the repository with the project's venv python::

    python benchmarks/qp_solvers.py [--problems build/qp_problems.npz] [--record] \
        [--only daqp,proxqp,...] [--out docs/results/qp_solvers/qp_solvers.json]

First (or with ``--record``) it walks `WALKS` closed loop with the controller on ProxQP (the
solver of 5227cf5) and stores every stance QP the MPC solves, as the `MpcProblem` inputs
(``np.savez_compressed``; the QP itself is rebuilt from them by `ConvexMpc`, bit for bit).
Then each solver in `VARIANTS` replays the recorded problems in order, through `ConvexMpc`
and so with the controller's warm start from its own previous solution where the variant
has one (reset where the walk reset the MPC), and only the solver's call is timed, on one
BLAS thread. Each replay runs ``--repeats`` times; a problem's time is its fastest repeat (on
a shared machine the others carry other processes' time slices), and the repeats must give
the same forces bit for bit. The sparse formulation (states and forces as variables, the dynamics as
equality rows) is built from the same inputs and solved cold.

The force error of a solve is the largest difference of its step-0 foot forces (the ones the
robot applies, N) to those of the exact reference (`exact_solution`: the active set of
ProxQP's dense solver cold with ``eps_abs`` 1e-11, its KKT system then solved directly),
cross-checked against quadprog (Goldfarb–Idnani, exact on its active set) and the tight
ProxQP solve itself.
The replay of ``proxqp`` is checked to give the walk's own forces bit for bit.

Solvers whose packages are missing are skipped (``pip install daqp piqp osqp quadprog``).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import ROOT, checkout_sha, machine_info, write_report

from semloco.control.mpc import ConvexMpc, MpcConfig, MpcProblem
from semloco.control.qp_backend import select_qp_backend
from semloco.control.qp_solvers import QP_SOLVERS, DaqpQp
from semloco.control.threads import OneThread

DEFAULT_PROBLEMS = ROOT / "build" / "qp_problems.npz"
FIELDS = ("x0", "x_ref", "foot_pos_rel_com", "stance", "inertia", "mass_kg", "gravity_dir")
REFERENCE = (
    "exact: the active set of a cold ProxQP dense solve with eps_abs 1e-11, its KKT system "
    "solved directly (numpy), checked feasible and dual feasible to 1e-9"
)
TOLERANCE_N = 1e-6


def _walks():
    from semloco.sim.scene import WalkSceneSpec
    from semloco.sim.walk import WalkConfig

    ramp = WalkSceneSpec(slope_deg=12.0, ramp_start_m=0.3, ramp_length_m=2.0)
    return {
        "0.5 m/s": WalkConfig(0.5, duration_s=2.0),
        "1.5 m/s": WalkConfig(1.5, duration_s=2.0),
        "1.0 m/s, turning 0.8 rad/s": WalkConfig(1.0, 0.8, duration_s=2.0),
        "1.0 m/s, up a 12° ramp": WalkConfig(1.0, duration_s=2.0, scene=ramp),
    }


def record(path: Path) -> dict:
    """Walk `_walks` with ProxQP and store every stance QP's inputs and forces at ``path``."""
    from semloco.control.stance_qp import StanceQp
    from semloco.sim.walk import run_walk

    rows: dict[str, list] = {k: [] for k in (*FIELDS, "forces", "walk", "reset_before")}
    solve, reset = StanceQp.solve, ConvexMpc.reset
    pending_reset, walk_index = [True], [0]

    def recording_solve(self, est, target, refs, plan):
        solution = solve(self, est, target, refs, plan)
        problem = self.last_problem(plan.stance)
        for name in FIELDS:
            rows[name].append(np.array(getattr(problem, name), copy=True))
        rows["forces"].append(solution.forces.copy())
        rows["walk"].append(walk_index[0])
        rows["reset_before"].append(pending_reset[0])
        pending_reset[0] = False
        return solution

    def recording_reset(self):
        pending_reset[0] = True
        return reset(self)

    StanceQp.solve, ConvexMpc.reset = recording_solve, recording_reset
    walks = _walks()
    try:
        for k, config in enumerate(walks.values()):
            pending_reset[0], walk_index[0] = True, k
            controller = replace(config.controller, mpc=replace(config.controller.mpc, solver="proxqp"))
            run_walk(replace(config, controller=controller))
    finally:
        StanceQp.solve, ConvexMpc.reset = solve, reset
    arrays = {k: np.asarray(v) for k, v in rows.items()}
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, walk_names=np.array(list(walks)), **arrays)
    print(f"recorded {len(arrays['walk'])} stance QPs into {path}")
    return dict(np.load(path))


def load(path: Path) -> dict:
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def problems_of(data: dict) -> list[MpcProblem]:
    return [
        MpcProblem(*(data[name][i] if name != "mass_kg" else float(data[name][i]) for name in FIELDS))
        for i in range(len(data["walk"]))
    ]


@dataclass
class Run:
    """One solver's replay: per problem the solve time, iterations, found flag, forces."""

    time_s: np.ndarray
    iterations: np.ndarray
    found: np.ndarray
    forces: np.ndarray  # (P, 4, 3) step-0 forces


def replay(config: MpcConfig, problems: list[MpcProblem], resets: np.ndarray, repeats: int = 1) -> Run:
    """``problems`` in order through a fresh `ConvexMpc` of ``config``, ``repeats`` times, its
    solver's calls timed: each problem's time is its fastest repeat (the work is the same each
    time; the others carry whatever else ran on the machine then).

    Raises
    ------
    RuntimeError
        If a repeat gives other forces than the first (the solve is not reproducible).
    """
    runs = [_replay_once(config, problems, resets) for _ in range(repeats)]
    for other in runs[1:]:
        if not np.array_equal(other.forces, runs[0].forces):
            raise RuntimeError(f"{config.solver}: the replay is not bit-reproducible")
    runs[0].time_s = np.min([r.time_s for r in runs], axis=0)
    return runs[0]


def _replay_once(config: MpcConfig, problems: list[MpcProblem], resets: np.ndarray) -> Run:
    mpc = ConvexMpc(config)
    qp = mpc.qp_solver
    inner, spent = qp.solve, [0.0]

    def timed(*args):
        t0 = time.perf_counter()
        out = inner(*args)
        spent[0] = time.perf_counter() - t0
        return out

    qp.solve = timed
    P = len(problems)
    run = Run(np.zeros(P), np.zeros(P, int), np.zeros(P, bool), np.zeros((P, 4, 3)))
    for i, problem in enumerate(problems):
        if resets[i]:
            mpc.reset()
        solution = mpc.solve(problem)
        run.time_s[i], run.iterations[i] = spent[0], qp.iterations
        run.found[i], run.forces[i] = solution.found, solution.forces
    return run


class _PerSize:
    """What a solver derives from the constraint arrays, kept while the same ones come back."""

    def __init__(self, derive: Callable):
        self.derive, self.kept = derive, {}

    def __call__(self, C: np.ndarray, u: np.ndarray):
        key = u.shape[0]
        entry = self.kept.get(key)
        if entry is None or entry[0] is not C or entry[1] is not u:
            entry = self.kept[key] = (C, u, self.derive(C, u))
        return entry[2]


class OsqpQp:
    """OSQP on the condensed QP: one solver object per size, ``update`` of H and g, warm start."""

    def __init__(self, **settings):
        import osqp
        from scipy import sparse

        self.osqp, self.sparse, self.settings = osqp, sparse, {"verbose": False, **settings}
        self.solvers: dict[int, tuple] = {}
        self.iterations = 0

    def _setup(self, H, g, C, u):
        n = g.shape[0]
        rows, cols = np.triu_indices(n)
        order = np.lexsort((rows, cols))  # column-major: what CSC stores
        rows, cols = rows[order], cols[order]
        indptr = np.concatenate(([0], np.cumsum(np.bincount(cols, minlength=n))))
        P = self.sparse.csc_matrix((H[rows, cols], rows, indptr), shape=(n, n))  # explicit zeros kept
        solver = self.osqp.OSQP()
        solver.setup(P, g, self.sparse.csc_matrix(C), np.full(u.shape[0], -np.inf), u, **self.settings)
        self.solvers[n] = (solver, C, u, rows, cols)
        return solver

    def solve(self, H, g, C, u, x_init=None, z_init=None):
        entry = self.solvers.get(g.shape[0])
        if entry is None or entry[1] is not C or entry[2] is not u:
            solver = self._setup(H, g, C, u)
        else:
            solver, _, _, rows, cols = entry
            solver.update(q=g, Px=H[rows, cols])
        if x_init is not None:
            solver.warm_start(x=x_init, y=z_init)
        result = solver.solve()
        self.iterations = result.info.iter
        return result.info.status_val == 1, result.x, result.y


class PiqpDenseQp:
    """PIQP's dense interior-point solver: one solver object per size, ``update`` of H and g."""

    def __init__(self, **settings):
        import piqp

        self.piqp, self.settings = piqp, settings
        self.solvers: dict[int, tuple] = {}
        self.iterations = 0

    def solve(self, H, g, C, u, x_init=None, z_init=None):
        entry = self.solvers.get(g.shape[0])
        if entry is None or entry[1] is not C or entry[2] is not u:
            solver = self.piqp.DenseSolver()
            for key, value in self.settings.items():
                setattr(solver.settings, key, value)
            solver.setup(H.T, g, None, None, np.asfortranarray(C), None, u)
            self.solvers[g.shape[0]] = (solver, C, u)
        else:
            solver = entry[0]
            solver.update(P=H.T, c=g)  # H is symmetric: its transpose is the F-ordered view
        status = solver.solve()
        result = solver.result
        self.iterations = result.info.iter
        return status == self.piqp.PIQP_SOLVED, result.x.copy(), result.z_u.copy()


class QuadprogQp:
    """quadprog (Goldfarb–Idnani dual active set), cold: ``C x ≤ u`` as ``(−C)ᵀ... ≥ −u``."""

    def __init__(self):
        import quadprog

        self.quadprog = quadprog
        self.iterations = 0
        self._transposed = _PerSize(lambda C, u: (np.ascontiguousarray(-C.T), -u))

    def solve(self, H, g, C, u, x_init=None, z_init=None):
        Ct, b = self._transposed(C, u)
        try:
            x, _, _, iterations, lagrangian, _ = self.quadprog.solve_qp(H, -g, Ct, b, 0)
        except ValueError:
            return False, np.zeros(g.shape[0]), np.zeros(u.shape[0])
        self.iterations = int(iterations[0])
        return True, x, lagrangian


class DaqpBoundsQp:
    """DAQP with the normal-force bounds as simple bounds (4 general rows per leg, not 6).

    Relies on `ConvexMpc`'s row layout: per (step, leg) the 4 pyramid rows, then −fz ≤ −fz_min
    and fz ≤ fz_max.
    """

    def __init__(self, **settings):
        import daqp

        self.daqp, self.settings = daqp, {"primal_tol": 1e-9, **settings}
        self.iterations = 0
        self._split = _PerSize(self._derive)

    @staticmethod
    def _derive(C, u):
        n, blocks = C.shape[1], C.shape[0] // 6
        pyramid = np.concatenate([np.arange(6 * b, 6 * b + 4) for b in range(blocks)])
        upper = np.full(n, np.inf)
        lower = np.full(n, -np.inf)
        upper[2::3], lower[2::3] = u[5::6], -u[4::6]
        bu = np.concatenate([upper, u[pyramid]])
        bl = np.concatenate([lower, np.full(pyramid.size, -np.inf)])
        return np.ascontiguousarray(C[pyramid]), bu, bl, pyramid

    def solve(self, H, g, C, u, x_init=None, z_init=None):
        A, bu, bl, pyramid = self._split(C, u)
        n = g.shape[0]
        sense = None
        if z_init is not None:
            sense = np.zeros(bu.shape[0], np.int32)
            sense[2:n:3] = (z_init[4::6] > 0) | (z_init[5::6] > 0)
            sense[n:] = z_init[pyramid] > 0
        x, _, exitflag, info = self.daqp.solve(H, g, A, bu, bl, sense, **self.settings)
        self.iterations = info["iterations"]
        lam, z = info["lam"], np.zeros(u.shape[0])
        z[pyramid] = lam[n:]
        z[5::6], z[4::6] = np.maximum(lam[2:n:3], 0.0), np.maximum(-lam[2:n:3], 0.0)
        return exitflag == 1, x, z


class DaqpModelQp:
    """DAQP through its ``Model``: one workspace per size, ``update`` of H, g and the active set."""

    def __init__(self, **settings):
        import daqp

        self.daqp, self.settings = daqp, {"primal_tol": 1e-9, **settings}
        self.models: dict[int, tuple] = {}
        self.iterations = 0

    def solve(self, H, g, C, u, x_init=None, z_init=None):
        m = u.shape[0]
        entry = self.models.get(m)
        sense = np.zeros(m, np.int32) if z_init is None else (z_init > 0.0).astype(np.int32)
        if entry is None or entry[1] is not C or entry[2] is not u:
            model = self.daqp.Model()
            model.setup(H, g, C, u, np.full(m, -np.inf), sense)
            model.settings = {**model.settings, **self.settings}
            self.models[m] = (model, C, u)
        else:
            model = entry[0]
            model.update(H=H, f=g, sense=sense)
        x, _, exitflag, info = model.solve()
        self.iterations = info["iterations"]
        return exitflag == 1, x.copy(), info["lam"].copy()


BENCH_SOLVERS = {
    "bench:daqp-model": lambda config: DaqpModelQp(),
    "bench:osqp": lambda config: OsqpQp(),
    "bench:osqp-tight": lambda config: OsqpQp(eps_abs=1e-9, eps_rel=0.0, polishing=True, max_iter=20000),
    "bench:piqp": lambda config: PiqpDenseQp(),
    "bench:piqp-tight": lambda config: PiqpDenseQp(eps_abs=1e-10, eps_rel=0.0),
    "bench:quadprog": lambda config: QuadprogQp(),
    "bench:daqp-bounds": lambda config: DaqpBoundsQp(),
    "bench:daqp-tol1e-6": lambda config: DaqpQp(primal_tol=1e-6),
}
"""Solvers measured here and not shipped, registered beside the shipped ones for the replay."""


@dataclass(frozen=True)
class Variant:
    """One row of the table: a solver name and the `MpcConfig` it runs with."""

    label: str
    solver: str
    package: str
    warm_start: bool = True
    eps_abs: float = 1e-4


VARIANTS = (
    Variant("daqp (shipped default)", "daqp", "daqp"),
    Variant("daqp, cold", "daqp", "daqp", warm_start=False),
    Variant("daqp, primal_tol 1e-6 (DAQP's default)", "bench:daqp-tol1e-6", "daqp"),
    Variant("daqp, fz bounds as simple bounds", "bench:daqp-bounds", "daqp"),
    Variant("daqp through daqp.Model (workspace kept)", "bench:daqp-model", "daqp"),
    Variant("proxqp dense, eps_abs 1e-4 (5227cf5's)", "proxqp", "proxsuite"),
    Variant("proxqp dense, eps_abs 1e-4, cold", "proxqp", "proxsuite", warm_start=False),
    Variant("proxqp dense, eps_abs 1e-8", "proxqp", "proxsuite", eps_abs=1e-8),
    Variant("quadprog, cold", "bench:quadprog", "quadprog", warm_start=False),
    Variant("piqp dense, defaults", "bench:piqp", "piqp", warm_start=False),
    Variant("piqp dense, eps_abs 1e-10", "bench:piqp-tight", "piqp", warm_start=False),
    Variant("osqp, defaults", "bench:osqp", "osqp"),
    Variant("osqp, eps 1e-9, polished", "bench:osqp-tight", "osqp"),
)


def sparse_qp(mpc: ConvexMpc, problem: MpcProblem):
    """The stance QP over states and forces: ``z = (x_1..x_N, U)``, the dynamics as equality
    rows, the same friction and force rows on ``U``, scaled as `ConvexMpc` scales the
    condensed cost (same minimiser).

    Returns
    -------
    ``(P, q, A_eq, b_eq, G, h, n_step0_cols)``: scipy CSC matrices and the step-0 forces'
    indices in the (4, 3) layout.
    """
    from scipy import sparse

    cfg, n = mpc.config, mpc.config.horizon_steps
    powers, B = (a.copy() for a in mpc.dynamics(problem))
    A = powers[1]
    legs = problem.stance.reshape(n, 4).astype(bool)
    cols = np.flatnonzero(np.repeat(legs, 3, axis=1))  # (step, leg, axis) of each force
    step, col = cols // 12, cols % 12
    w = cfg.weights.as_array()
    # the condensed cost's scale: 1 / the largest diagonal entry of Γᵀ W Γ + α I
    gamma = np.zeros((13 * n, cols.size))
    for j in range(cols.size):
        for i in range(step[j], n):
            gamma[13 * i : 13 * i + 13, j] = powers[i - step[j]] @ B[:, col[j]]
    diag = np.einsum("ij,i,ij->j", gamma, np.tile(w, n), gamma) + cfg.force_regularization
    scale = 1.0 / diag.max()
    nx = 13 * n
    P = sparse.diags(scale * np.concatenate([np.tile(w, n), np.full(cols.size, cfg.force_regularization)]))
    q = scale * np.concatenate([-(w * problem.x_ref).reshape(-1), np.zeros(cols.size)])
    Aeq = sparse.lil_matrix((nx, nx + cols.size))
    for k in range(n):
        Aeq[13 * k : 13 * k + 13, 13 * k : 13 * k + 13] = np.eye(13)
        if k:
            Aeq[13 * k : 13 * k + 13, 13 * (k - 1) : 13 * k] = -A
    for j in range(cols.size):
        Aeq[13 * step[j] : 13 * step[j] + 13, nx + j] = -B[:, col[j] : col[j] + 1]
    beq = np.zeros(nx)
    beq[:13] = A @ problem.x0
    G, h = mpc._constraint_rows(cols.size // 3)
    Gz = sparse.hstack([sparse.csc_matrix((G.shape[0], nx)), sparse.csc_matrix(G)])
    return P.tocsc(), q, Aeq.tocsc(), beq, Gz.tocsc(), h, cols[step == 0]


def _solve_sparse(name: str, qp) -> tuple[bool, np.ndarray, int]:
    P, q, A, b, G, h, _ = qp
    if name == "proxqp":
        from proxsuite import proxqp

        out = proxqp.sparse.solve(P, q, A, b, G, np.full(h.size, -1e20), h, eps_abs=1e-4, eps_rel=0.0)
        return out.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED, out.x, out.info.iter
    if name == "osqp":
        import osqp
        from scipy import sparse

        solver = osqp.OSQP()
        lower = np.concatenate([b, np.full(h.size, -np.inf)])
        solver.setup(sparse.triu(P).tocsc(), q, sparse.vstack([A, G]).tocsc(), lower, np.concatenate([b, h]),
                     verbose=False)  # fmt: skip
        result = solver.solve()
        return result.info.status_val == 1, result.x, result.info.iter
    import piqp

    solver = piqp.SparseSolver()
    solver.setup(P, q, A, b, G, None, h)
    status = solver.solve()
    return status == piqp.PIQP_SOLVED, solver.result.x, solver.result.info.iter


SPARSE = (("proxqp sparse, eps_abs 1e-4", "proxqp", "proxsuite"), ("osqp sparse, defaults", "osqp", "osqp"),
          ("piqp sparse, defaults", "piqp", "piqp"))  # fmt: skip


def sparse_run(name: str, problems: list[MpcProblem], every: int, repeats: int) -> tuple[Run, np.ndarray]:
    """Every ``every``-th problem in its sparse form, solved cold by a fresh ``name`` solver
    (the fastest of ``repeats`` solves)."""
    mpc = ConvexMpc(MpcConfig(solver="proxqp"))
    picked = np.arange(0, len(problems), every)
    P = picked.size
    run = Run(np.zeros(P), np.zeros(P, int), np.zeros(P, bool), np.zeros((P, 4, 3)))
    for i, k in enumerate(picked):
        qp = sparse_qp(mpc, problems[k])
        spent = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            found, z, iterations = _solve_sparse(name, qp)
            spent.append(time.perf_counter() - t0)
        run.time_s[i] = min(spent)
        run.iterations[i], run.found[i] = iterations, found
        step0 = qp[6]
        if found:
            run.forces[i].reshape(-1)[step0] = z[13 * mpc.config.horizon_steps :][: step0.size]
    return run, picked


def row(label: str, formulation: str, warm: bool, run: Run, ref: np.ndarray, solved: np.ndarray) -> dict:
    """One table row: times and iterations over the solved problems, errors against the reference."""
    t_us = 1e6 * run.time_s[solved]
    error = np.abs(run.forces - ref).reshape(len(run.forces), -1).max(axis=1)[solved]
    failures = int((~run.found[solved]).sum())
    return {
        "solver": label,
        "formulation": formulation,
        "warm_start": warm,
        "problems": int(solved.sum()),
        "median_us": float(np.median(t_us)),
        "p99_us": float(np.percentile(t_us, 99)),
        "iterations_median": float(np.median(run.iterations[solved])),
        "iterations_max": int(run.iterations[solved].max()),
        "max_force_error_n": float(error.max()),
        "median_force_error_n": float(np.median(error)),
        "failures": failures,
        "within_1e-6_n": bool(error.max() <= TOLERANCE_N and failures == 0),
    }


def versions() -> dict:
    names = ("daqp", "proxsuite", "piqp", "osqp", "quadprog", "qpsolvers", "numpy", "scipy", "numba")
    found = {}
    for name in names:
        try:
            found[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            found[name] = None
    return found


def _available(package: str) -> bool:
    try:
        importlib.import_module(package)
    except ImportError:
        return False
    return True


def measure(data: dict, only: set[str] | None, sparse_every: int, repeats: int) -> dict:
    """The table: every available variant replayed on ``data``'s problems (module docstring)."""
    problems, resets = problems_of(data), data["reset_before"]
    solved = np.array([p.stance.any() for p in problems])
    ref_forces, not_exact, _ = exact_reference(problems)
    tight = replay(MpcConfig(solver="proxqp", eps_abs=1e-11, warm_start=False), problems, resets)
    rows = [row("proxqp dense, eps_abs 1e-11, cold", "condensed", False, tight, ref_forces, solved)]
    print(_format(rows[-1]), flush=True)
    check = {"reference_kkt_check_failures": not_exact}
    for v in VARIANTS:
        if (only and v.solver not in only and v.label not in only) or not _available(v.package):
            continue
        config = MpcConfig(solver=v.solver, warm_start=v.warm_start, eps_abs=v.eps_abs)
        run = replay(config, problems, resets, repeats)
        rows.append(row(v.label, "condensed", v.warm_start, run, ref_forces, solved))
        print(_format(rows[-1]), flush=True)
        if v.label.startswith("quadprog"):
            check["reference_vs_quadprog_max_n"] = rows[-1]["max_force_error_n"]
        if v.solver == "proxqp" and v.eps_abs == 1e-4 and v.warm_start:
            same = bool(np.array_equal(run.forces, data["forces"]))
            check["proxqp_replay_equals_the_walk_bit_for_bit"] = same
    for label, name, package in SPARSE if sparse_every else ():
        if not _available(package) or (only and f"sparse:{name}" not in only):
            continue
        run, picked = sparse_run(name, problems, sparse_every, repeats)
        rows.append(row(label, "sparse", False, run, ref_forces[picked], solved[picked]))
        print(_format(rows[-1]), flush=True)
    return {"rows": rows, "checks": check}


def exact_solution(mpc: ConvexMpc, problem: MpcProblem) -> tuple[np.ndarray, np.ndarray, bool, int]:
    """The exact optimum of ``problem``'s QP: the active set of a tight ProxQP solve (eps_abs
    1e-11, ``mpc``'s solver), its KKT system solved directly.

    Returns
    -------
    The solution, its step-0 forces (4, 3), whether it passed the KKT check (feasible to
    1e-9 N, multipliers ≥ −1e-9; where not, the tight solve's own point is returned), and
    how many rows are active.
    """
    H, g = mpc.condensed_cost(problem)
    G, h = mpc._constraint_rows(g.size // 3)
    _, x_tight, z = mpc.qp_solver.solve(H, g, G, h)
    active = (z > 1e-9) | (h - G @ x_tight < 1e-9)
    k = int(active.sum())
    kkt = np.block([[H, G[active].T], [G[active], np.zeros((k, k))]])
    solution = np.linalg.solve(kkt, np.concatenate([-g, h[active]]))
    x, lam = solution[: g.size], solution[g.size :]
    exact = bool((G @ x - h).max() <= 1e-9 and (lam.min() if k else 0.0) >= -1e-9)
    x = x if exact else x_tight
    pattern = mpc._pattern(problem.stance)[0]
    forces = np.zeros((4, 3))
    forces.reshape(-1)[pattern.cols[: pattern.n_step0]] = x[: pattern.n_step0]
    return x, forces, exact, k


def exact_reference(problems: list[MpcProblem]) -> tuple[np.ndarray, int, np.ndarray]:
    """`exact_solution`'s step-0 forces of every problem (P, 4, 3), how many failed its check,
    and each problem's number of active rows."""
    mpc = ConvexMpc(MpcConfig(solver="proxqp", eps_abs=1e-11, warm_start=False))
    forces, failed, active = np.zeros((len(problems), 4, 3)), 0, np.zeros(len(problems), int)
    for i, problem in enumerate(problems):
        if problem.stance.any():
            _, forces[i], exact, active[i] = exact_solution(mpc, problem)
            failed += not exact
    return forces, failed, active


def export_tests(data: dict, path: Path) -> None:
    """Store, for the tests, the problems of each walk where 5227cf5's ProxQP (warm, eps_abs
    1e-4) was furthest from the exact forces, one with no active row and one with (where the
    walk has one), with their exact solutions (`exact_solution`)."""
    problems = problems_of(data)
    ref, _, active = exact_reference(problems)
    error = np.abs(data["forces"] - ref).reshape(len(problems), -1).max(axis=1)
    picked = []
    for w in np.unique(data["walk"]):
        for binding in (active == 0, active > 0):
            where = np.flatnonzero((data["walk"] == w) & binding & (error > 0))
            if where.size:  # a slow walk may never meet a bound
                picked.append(int(where[np.argmax(error[where])]))
    mpc = ConvexMpc(MpcConfig(solver="proxqp", eps_abs=1e-11, warm_start=False))
    exact_x, exact_forces = np.zeros((len(picked), 120)), np.zeros((len(picked), 4, 3))
    for i, k in enumerate(picked):
        x, exact_forces[i], exact, _ = exact_solution(mpc, problems[k])
        assert exact, k
        exact_x[i, : x.size] = x
        print(f"problem {k}: ProxQP 1e-4 off by {error[k]:.2e} N, {active[k]} active rows")
    arrays = {name: data[name][picked] for name in FIELDS}
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, exact_x=exact_x, exact_forces=exact_forces, **arrays)
    print(f"wrote {path} ({path.stat().st_size} bytes)")


def _format(r: dict) -> str:
    return (
        f"| {r['solver']} | {r['formulation']} | {r['median_us']:.0f} | {r['p99_us']:.0f} | "
        f"{r['iterations_median']:.0f} ({r['iterations_max']}) | {r['max_force_error_n']:.1e} | "
        f"{'yes' if r['within_1e-6_n'] else 'no'} |"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--problems", type=Path, default=DEFAULT_PROBLEMS, help="recorded QPs (made if absent)"
    )
    parser.add_argument("--record", action="store_true", help="record the walks' QPs again")
    parser.add_argument("--only", help="comma-separated solver names or labels (default: all)")
    parser.add_argument(
        "--sparse-every", type=int, default=4, help="sparse form of every k-th problem (0: none)"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "qp_solvers.json")
    parser.add_argument("--repeats", type=int, default=3, help="replays per solver (fastest kept)")
    parser.add_argument("--export-tests", type=Path, help="store the tests' QPs there and stop")
    args = parser.parse_args(argv)
    select_qp_backend()
    QP_SOLVERS.update(BENCH_SOLVERS)
    data = record(args.problems) if args.record or not args.problems.exists() else load(args.problems)
    if args.export_tests:
        export_tests(data, args.export_tests)
        return 0
    started = time.perf_counter()
    only = set(args.only.split(",")) if args.only else None
    print("| solver | formulation | median µs | p99 µs | iterations median (max) | max error N | ≤ 1e-6 N |")
    with OneThread():
        table = measure(data, only, args.sparse_every, args.repeats)
    sizes = [int(3 * np.count_nonzero(s)) for s in data["stance"]]
    report = {
        "command": ["python", "benchmarks/qp_solvers.py", *(argv if argv is not None else sys.argv[1:])],
        "sha": checkout_sha(ROOT),
        "machine": machine_info(),
        "versions": versions(),
        "walks": [str(w) for w in data["walk_names"]],
        "problems": {
            "count": len(sizes),
            "per_walk": np.bincount(data["walk"]).tolist(),
            "variables_min_max": [min(s for s in sizes if s), max(sizes)],
        },
        "reference": REFERENCE,
        "force_error": "max over problems of max |f - f_ref| over the 12 step-0 foot forces (N)",
        "timing": (
            "the solver's call only (perf_counter), one BLAS thread, fastest of the repeats per "
            "problem; sparse: setup and solve"
        ),
        "repeats": args.repeats,
        **table,
        "wall_s": time.perf_counter() - started,
    }
    write_report(args.out, report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
