"""The compiled arithmetic of `semloco.control.mpc.ConvexMpc`: the dynamics, the condensed
cost, and the warm start carried from tick to tick.

Each tick fills in ``A^k``'s gravity column and ``B`` for this tick's feet and inertia, then
gathers Γ for the tick's contact pattern and forms ``H = Γᵀ W Γ + α I`` and
``g = Γᵀ W (Φ x₀ − X_ref)`` (one BLAS product each), scaled to unit curvature.

The kernels take the MPC's arrays as three named structures (`semloco.jit` on how Python
hands them over): `Condensing` (what the horizon and the weights fix, built once per
`ConvexMpc`), `ContactPattern` (what one contact schedule fixes, built once per schedule, with
the buffers its QP is written into) and `WarmStart` (the last solution). They write their
results into those buffers.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from semloco.jit import kernel


class Condensing(NamedTuple):
    """What the horizon and the weights fix in the condensed QP, and where the dynamics go.

    Attributes
    ----------
    powers : (N+1, 13, 13) ``A^k``, k = 0..N; `fill_dynamics` writes their gravity column.
    B : (13, 12) the input matrix for all four legs; `fill_dynamics` writes its force rows.
    blocks : (N+1, r, 12) scratch: the weighted rows of ``A^k B`` (the last block stays zero
        and stands for the blocks above Γ's diagonal).
    block_coef : (N, r, 1) row r of ``A^k B`` is ``block_coef[k, r]`` times row
        ``block_src[r]`` of B (B's rows 0–5 are zero and A^k adds to a state k·dt times its
        rate, so the block product has one term per entry).
    block_src : (r,) int, B's row each weighted row copies.
    rows : (r,) int, the weighted states (only they enter the cost).
    weights : (N r,) the tracking weights of the weighted states, stacked over the horizon.
    dt_s : the horizon's step.
    regularization : α, the weight on ‖f‖².
    step_gram : (N, N, 6) what `structured_cost` weighs products of B's velocity rows with:
        entry ``[j, j', s]`` is ``Σᵢ wᵣ cᵣ(i − j) cᵣ(i − j')`` over the steps
        ``i ≥ max(j, j')`` and the weighted rows r that copy B row ``6 + s``
        (``cᵣ(k)``: ``block_coef[k, r]``; zero where no weighted row copies it).
    """

    powers: np.ndarray
    B: np.ndarray
    blocks: np.ndarray
    block_coef: np.ndarray
    block_src: np.ndarray
    rows: np.ndarray
    weights: np.ndarray
    dt_s: float
    regularization: float
    step_gram: np.ndarray


class ContactPattern(NamedTuple):
    """What one contact schedule fixes in the QP (a trot repeats a handful), and its buffers.

    Attributes
    ----------
    n_var : QP variables: 3 per (step, stance leg).
    cols : (n_var,) int, each variable's index in the full (step, leg, axis) layout.
    dual_cols : (6 n_var / 3,) int, each constraint's index in the full (step, leg, row) layout.
    n_step0 : variables at step 0 (the first ones).
    n_stance_now : legs in stance at step 0 (at least 1).
    gamma_index : (N r, n_var) int, flat indices into `Condensing.blocks` that assemble Γ.
    H, g : (n_var, n_var), (n_var,): the QP cost `condensed_cost` writes.
    x_init, z_init : (n_var,), (6 n_var / 3,): the warm start `warm_start` writes.
    """

    n_var: int
    cols: np.ndarray
    dual_cols: np.ndarray
    n_step0: int
    n_stance_now: int
    gamma_index: np.ndarray
    H: np.ndarray
    g: np.ndarray
    x_init: np.ndarray
    z_init: np.ndarray


class WarmStart(NamedTuple):
    """The last tick's solution in the full layouts, so that the next tick can start from it
    although its set of stance variables shifts.

    Attributes
    ----------
    primal : (N · 4 · 3,) forces by (step, leg, axis); zero where a leg did not push.
    dual : (N · 4 · 6,) constraint multipliers by (step, leg, row).
    """

    primal: np.ndarray
    dual: np.ndarray


@kernel
def fill_dynamics(cond, gravity_dir, foot_rel, inertia, mass) -> None:
    """`ConvexMpc.dynamics` in place: the gravity column of ``A^k`` and ``B``'s force rows."""
    cond = Condensing(*cond)
    powers, B, dt = cond.powers, cond.B, cond.dt_s
    for k in range(powers.shape[0]):
        k2 = k * (k - 1) / 2.0
        for i in range(3):
            powers[k, 9 + i, 12] = k * (gravity_dir[i] * dt)
            powers[k, 3 + i, 12] = k2 * (gravity_dir[i] * dt * dt)
    inv = inverse3(inertia)
    for leg in range(foot_rel.shape[0]):
        r0, r1, r2 = foot_rel[leg, 0], foot_rel[leg, 1], foot_rel[leg, 2]
        # ω̇ = I⁻¹ [r]× f: column a of [r]× is r × e_a
        for a in range(3):
            s0 = 0.0 if a == 0 else (-r2 if a == 1 else r1)
            s1 = r2 if a == 0 else (0.0 if a == 1 else -r0)
            s2 = -r1 if a == 0 else (r0 if a == 1 else 0.0)
            for i in range(3):
                B[6 + i, 3 * leg + a] = (inv[i, 0] * s0 + inv[i, 1] * s1 + inv[i, 2] * s2) * dt
            for i in range(3):
                B[9 + i, 3 * leg + a] = (dt / mass) if i == a else 0.0


@kernel
def inverse3(M) -> np.ndarray:
    """Inverse of a 3 × 3 matrix by its adjugate."""
    inv = np.empty((3, 3))
    inv[0, 0] = M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1]
    inv[0, 1] = M[0, 2] * M[2, 1] - M[0, 1] * M[2, 2]
    inv[0, 2] = M[0, 1] * M[1, 2] - M[0, 2] * M[1, 1]
    inv[1, 0] = M[1, 2] * M[2, 0] - M[1, 0] * M[2, 2]
    inv[1, 1] = M[0, 0] * M[2, 2] - M[0, 2] * M[2, 0]
    inv[1, 2] = M[0, 2] * M[1, 0] - M[0, 0] * M[1, 2]
    inv[2, 0] = M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]
    inv[2, 1] = M[0, 1] * M[2, 0] - M[0, 0] * M[2, 1]
    inv[2, 2] = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    det = M[0, 0] * inv[0, 0] + M[0, 1] * inv[1, 0] + M[0, 2] * inv[2, 0]
    return inv / det


@kernel
def condensed_cost(cond, pattern, gravity_dir, foot_rel, inertia, mass, x0, x_ref) -> None:
    """This tick's dynamics (`fill_dynamics`), then the QP cost of ``pattern`` into
    ``pattern.H``, ``pattern.g``: ``H = Γᵀ W Γ + α I``, ``g = Γᵀ W (Φ x₀ − X_ref)``, scaled to
    unit curvature."""
    cond, pattern = Condensing(*cond), ContactPattern(*pattern)
    fill_dynamics(cond, gravity_dir, foot_rel, inertia, mass)
    _stack_blocks(cond)
    gamma_t, wg = _gamma(cond, pattern.gamma_index)
    werr = _weighted_free_error(cond, x0, x_ref)
    H, g = pattern.H, pattern.g
    np.dot(gamma_t, wg, H)
    np.dot(gamma_t, werr, g)
    largest = 0.0
    for j in range(H.shape[0]):
        H[j, j] += cond.regularization
        largest = max(largest, H[j, j])
    # the cost is tiny in newtons (dt²/m² ~ 1e-5); scale it to unit curvature so ProxQP's
    # absolute tolerance means the same thing whatever the weights (same minimiser)
    scale = 1.0 / largest
    H *= scale
    g *= scale


@kernel
def structured_cost(cond, pattern, gravity_dir, foot_rel, inertia, mass, x0, x_ref) -> None:
    """`condensed_cost` from the structure of Γ rather than by forming it: the same ``H`` and
    ``g`` up to rounding (~1e-16 relative), in half the time (no BLAS product).

    Row (i, r) of Γ's column for the force ``(j, c)`` (step j, column c of B) is
    ``cᵣ(i − j) B[srcᵣ, c]`` for ``i ≥ j`` (`Condensing.block_coef`), so
    ``H[(j, c), (j', c')] = Σₛ step_gram[j, j', s] B[6 + s, c] B[6 + s, c']`` over B's six
    velocity rows, and ``g[(j, c)] = Σᵣ B[srcᵣ, c] Σ_{i ≥ j} cᵣ(i − j) (W e)ᵢᵣ`` with ``e``
    the free response's tracking error."""
    cond, pattern = Condensing(*cond), ContactPattern(*pattern)
    fill_dynamics(cond, gravity_dir, foot_rel, inertia, mass)
    werr = _weighted_free_error(cond, x0, x_ref)
    B, src, coef, gram = cond.B, cond.block_src, cond.block_coef, cond.step_gram
    nr, steps, m = src.shape[0], coef.shape[0], B.shape[1]
    cols, H, g = pattern.cols, pattern.H, pattern.g
    n = cols.shape[0]
    tail = np.empty((steps, nr))  # Σ_{i ≥ j} cᵣ(i − j) (W e)ᵢᵣ
    for j in range(steps):
        for r in range(nr):
            total = 0.0
            for i in range(j, steps):
                total += coef[i - j, r, 0] * werr[i * nr + r]
            tail[j, r] = total
    step = np.empty(n, np.int64)
    rows_of = np.empty((n, 6))  # B's velocity rows at each variable's column
    for p in range(n):
        step[p], c = cols[p] // m, cols[p] % m
        for s in range(6):
            rows_of[p, s] = B[6 + s, c]
        total = 0.0
        for r in range(nr):
            total += B[src[r], c] * tail[step[p], r]
        g[p] = total
    largest = 0.0
    for p in range(n):
        a = rows_of[p]
        for q in range(p, n):
            w, b = gram[step[p], step[q]], rows_of[q]
            # six terms written out: a loop of runtime length would not unroll
            total = (
                w[0] * a[0] * b[0] + w[1] * a[1] * b[1] + w[2] * a[2] * b[2]
                + w[3] * a[3] * b[3] + w[4] * a[4] * b[4] + w[5] * a[5] * b[5]
            )  # fmt: skip
            H[p, q] = total
            H[q, p] = total
        H[p, p] += cond.regularization
        largest = max(largest, H[p, p])
    scale = 1.0 / largest  # unit curvature, as `condensed_cost`
    H *= scale
    g *= scale


@kernel
def _stack_blocks(cond) -> None:
    """The weighted rows of ``A^k B``, k = 0..N−1, as scaled copies of B's rows."""
    blocks, coef, src, B = cond.blocks, cond.block_coef, cond.block_src, cond.B
    for k in range(coef.shape[0]):
        for r in range(coef.shape[1]):
            c = coef[k, r, 0]
            for col in range(B.shape[1]):
                blocks[k, r, col] = c * B[src[r], col]


@kernel
def _gamma(cond, gamma_index) -> tuple[np.ndarray, np.ndarray]:
    """Γᵀ and W Γ for one contact pattern, both C-ordered for one BLAS product."""
    flat = cond.blocks.reshape(-1)
    n_rows, n_var = gamma_index.shape
    gamma_t = np.empty((n_var, n_rows))
    wg = np.empty((n_rows, n_var))
    for i in range(n_rows):
        for j in range(n_var):
            value = flat[gamma_index[i, j]]
            gamma_t[j, i] = value
            wg[i, j] = cond.weights[i] * value
    return gamma_t, wg


@kernel
def _weighted_free_error(cond, x0, x_ref) -> np.ndarray:
    """W times the tracking error of the free response ``Φ x₀ − X_ref`` (weighted rows)."""
    powers, rows, w = cond.powers, cond.rows, cond.weights
    steps, nrows = x_ref.shape[0], rows.shape[0]
    werr = np.empty(steps * nrows)
    for k in range(steps):
        for r in range(nrows):
            row = rows[r]
            free = 0.0
            for j in range(x0.shape[0]):
                free += powers[k + 1, row, j] * x0[j]
            i = k * nrows + r
            werr[i] = w[i] * (free - x_ref[k, row])
    return werr


class TickQp(NamedTuple):
    """What `tick_qp` writes a tick's QP through (`ConvexMpc.tick_qp` makes it).

    Attributes
    ----------
    cond : the `Condensing` fields.
    pattern : the tick's `ContactPattern` fields.
    warm : the `WarmStart` fields.
    product : form the cost by `condensed_cost` (else `structured_cost`).
    warm_started : write the warm start (`warm_start`).
    cold_fz : the normal force a leg that did not push last tick starts at.
    """

    cond: tuple
    pattern: tuple
    warm: tuple
    product: bool
    warm_started: bool
    cold_fz: float


@kernel
def tick_qp(qp, gravity_dir, foot_rel, inertia, mass, x0, x_ref) -> None:
    """A tick's QP into its pattern's buffers: the cost (`condensed_cost` or `structured_cost`)
    and, where asked, the warm start; ``qp`` is a `TickQp`."""
    qp = TickQp(*qp)
    if qp.product:
        condensed_cost(qp.cond, qp.pattern, gravity_dir, foot_rel, inertia, mass, x0, x_ref)
    else:
        structured_cost(qp.cond, qp.pattern, gravity_dir, foot_rel, inertia, mass, x0, x_ref)
    if qp.warm_started:
        warm_start(qp.warm, qp.pattern, qp.cold_fz)


@kernel
def warm_start(warm, pattern, cold_fz) -> None:
    """The last tick's primal and dual solution for ``pattern``'s variables and constraints,
    into ``pattern.x_init`` and ``pattern.z_init``; a normal force that was zero starts at
    ``cold_fz``."""
    warm, pattern = WarmStart(*warm), ContactPattern(*pattern)
    cols, x_init = pattern.cols, pattern.x_init
    for i in range(cols.shape[0]):
        x_init[i] = warm.primal[cols[i]]
        if cols[i] % 3 == 2 and x_init[i] == 0.0:
            x_init[i] = cold_fz
    for i in range(pattern.dual_cols.shape[0]):
        pattern.z_init[i] = warm.dual[pattern.dual_cols[i]]


@kernel
def keep_solution(found, x, z, warm, pattern, forces) -> bool:
    """Keep a finite solution ``x``, ``z`` of ``pattern``'s QP as the next warm start and
    write its step-0 forces into ``forces`` (4, 3); anything else clears the warm start.
    Returns whether the solution was kept."""
    warm, pattern = WarmStart(*warm), ContactPattern(*pattern)
    if found:
        for i in range(x.shape[0]):
            found = found and np.isfinite(x[i])
    warm.primal[:] = 0.0
    warm.dual[:] = 0.0
    if found:
        cols, flat = pattern.cols, forces.reshape(-1)
        for i in range(cols.shape[0]):
            warm.primal[cols[i]] = x[i]
            if i < pattern.n_step0:
                flat[cols[i]] = x[i]
        for i in range(pattern.dual_cols.shape[0]):
            warm.dual[pattern.dual_cols[i]] = z[i]
    return found
