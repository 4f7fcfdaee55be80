"""The stance QP's solvers, by name: `MpcConfig.solver` picks one from `QP_SOLVERS`.

Each solves ``min ½ xᵀHx + gᵀx  s.t.  Cx ≤ u`` (the stance QP of `ConvexMpc`: dense, 3 force
variables per stance leg and step, 6 rows per leg: friction pyramid and normal-force bounds)
through one method, ``solve(H, g, C, u, x_init, z_init) -> (found, x, z)``, optionally warm
started from a primal ``x_init`` and an inequality dual ``z_init`` (both or neither). ``C``
and ``u`` come back as the same array objects while the QP's size stays (a solver may keep
what it derived from them); ``H`` and ``g`` are new values each tick in the same arrays.
After a solve, ``iterations`` is the solver's iteration count.

=====================  ==========================================================================
name                   solver
=====================  ==========================================================================
``"daqp"``             `DaqpQp`: DAQP, a dual active-set solver; exact on its final active set
                       (the default: the fastest whose forces are within 1e-6 N of an exact
                       solve on every recorded walk problem, docs/controller.md)
``"proxqp"``           `qp_backend.DenseProxQp`: ProxQP's dense solver to ``MpcConfig.eps_abs``
                       (the solver before DAQP; its results are bit for bit those of 5227cf5)
``"qpsolvers:NAME"``   `QpsolversQp`: a fresh problem each tick through ``qpsolvers.solve_problem``
                       for NAME in `QPSOLVERS_NAMES`; ``qpsolvers:proxqp`` is the ``"proxqp"``
                       solve with its settings and solution, only slower
=====================  ==========================================================================

Importing this module loads no solver library: each is imported when its first solver is made.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from semloco.control.qp_backend import DenseProxQp, qpsolvers_module


class StanceQpSolver(Protocol):
    """What `ConvexMpc` asks of a solver (module docstring)."""

    @property
    def iterations(self) -> int: ...

    def solve(
        self,
        H: np.ndarray,
        g: np.ndarray,
        C: np.ndarray,
        u: np.ndarray,
        x_init: np.ndarray | None = None,
        z_init: np.ndarray | None = None,
    ) -> tuple[bool, np.ndarray, np.ndarray]: ...


class DaqpQp:
    """DAQP (Arnström, Bemporad & Axehill 2022) on the stance QP, warm started by active set.

    A dual active-set method: each solve factorises ``H`` and then adds and drops constraints
    until the KKT conditions hold, so the solution is the exact solution of its final active
    set (to the rounding of the factorisation), not a point within a tolerance of it. A warm
    start gives DAQP its initial active set: the constraints whose dual in ``z_init`` is
    positive (last tick's active set, shifted by one step); the primal start is not used
    (DAQP's primal iterate follows from the active set).

    Parameters
    ----------
    primal_tol : largest constraint violation (N) DAQP leaves without adding the constraint.
    dual_tol : smallest multiplier DAQP keeps a constraint active for.
    """

    def __init__(self, primal_tol: float = 1e-9, dual_tol: float = 1e-12):
        import daqp  # loaded with the first solver, not on import

        self._daqp = daqp
        self.settings = {"primal_tol": primal_tol, "dual_tol": dual_tol}
        self._lower: dict[int, np.ndarray] = {}
        self._info: dict = {}

    @property
    def iterations(self) -> int:
        """Iterations of the last solve."""
        return int(self._info.get("iterations", 0))

    def solve(
        self,
        H: np.ndarray,
        g: np.ndarray,
        C: np.ndarray,
        u: np.ndarray,
        x_init: np.ndarray | None = None,
        z_init: np.ndarray | None = None,
    ) -> tuple[bool, np.ndarray, np.ndarray]:
        """Solve one QP, its initial active set from ``z_init`` (module docstring).

        Returns
        -------
        Whether DAQP reported an optimal solution, and the primal and inequality-dual
        solutions.
        """
        m = u.shape[0]
        lower = self._lower.get(m)
        if lower is None:
            lower = self._lower[m] = np.full(m, -np.inf)
        sense = None if z_init is None else (z_init > 0.0).astype(np.int32)
        x, _, exitflag, info = self._daqp.solve(H, g, C, u, lower, sense, **self.settings)
        self._info = info
        return exitflag == 1, x, info["lam"]


class QpsolversQp:
    """Any solver qpsolvers knows, on a fresh ``qpsolvers.Problem`` each tick.

    ProxQP runs with `DenseProxQp`'s settings (dense backend, ``eps_abs``, ``eps_rel`` 0, the
    preconditioner as set) and its primal and dual warm start, so it gives `DenseProxQp`'s
    solution; another solver runs with its own default settings and a primal warm start only.

    Parameters
    ----------
    name : qpsolvers' name of the solver.
    eps_abs, precondition : ProxQP's settings (`MpcConfig.eps_abs`, `MpcConfig.precondition`).
    """

    def __init__(self, name: str, eps_abs: float, precondition: bool):
        self.name = name
        self._proxqp = {"backend": "dense", "eps_abs": eps_abs, "eps_rel": 0.0}
        self._proxqp["compute_preconditioner"] = precondition
        self._result = None

    @property
    def iterations(self) -> int:
        """Iterations of the last solve, where the solver reports them (else 0)."""
        extras = getattr(self._result, "extras", None) or {}
        info = extras.get("info")
        return int(getattr(info, "iter", getattr(info, "iterations", 0)) or 0)

    def solve(self, H, g, C, u, x_init=None, z_init=None) -> tuple[bool, np.ndarray, np.ndarray]:
        """Solve one QP (see the class docstring for the warm start)."""
        if self.name == "proxqp":
            kwargs = dict(self._proxqp)
            if x_init is not None:
                kwargs.update(initvals=x_init, z=z_init)
        else:  # another solver: its own settings, primal warm start only
            kwargs = {} if x_init is None else {"initvals": x_init}
        qpsolvers = qpsolvers_module()  # the first call loads the chosen ProxSuite build
        self._result = result = qpsolvers.solve_problem(
            qpsolvers.Problem(H, g, C, u), solver=self.name, **kwargs
        )
        if not result.found or result.x is None:
            return False, np.zeros(g.shape[0]), np.zeros(u.shape[0])
        z = result.z if result.z is not None else np.zeros(u.shape[0])
        return True, result.x, z


QPSOLVERS_NAMES = ("proxqp", "daqp", "osqp", "piqp", "quadprog", "clarabel", "highs")
"""The qpsolvers solvers ``"qpsolvers:NAME"`` may name (each needs its own package)."""

SolverFactory = Callable[[object], StanceQpSolver]
"""Makes a solver from an `MpcConfig` (which settings it reads is the solver's business)."""

QP_SOLVERS: dict[str, SolverFactory] = {
    "daqp": lambda config: DaqpQp(),
    "proxqp": lambda config: DenseProxQp(config.eps_abs, config.precondition),
    **{
        f"qpsolvers:{name}": (
            lambda config, name=name: QpsolversQp(name, config.eps_abs, config.precondition)
        )
        for name in QPSOLVERS_NAMES
    },
}
"""`MpcConfig.solver` name → the factory of its solver (module docstring)."""


def check_solver_name(name: str) -> None:
    """Refuse a solver name `QP_SOLVERS` does not know.

    Raises
    ------
    ValueError
        Naming the known solvers.
    """
    if name not in QP_SOLVERS:
        known = ", ".join(repr(k) for k in QP_SOLVERS)
        raise ValueError(f"unknown stance-QP solver {name!r}: MpcConfig.solver must be one of {known}")


def make_solver(config) -> StanceQpSolver:
    """The solver `MpcConfig` ``config`` names, made with its settings."""
    check_solver_name(config.solver)
    return QP_SOLVERS[config.solver](config)
