"""The compiled arithmetic of `semloco.control.mpc.ConvexMpc`: the dynamics, the condensed
cost, and the warm start carried from tick to tick.

Each tick fills in ``A^k``'s gravity column and ``B`` for this tick's feet and inertia, then
gathers Γ for the tick's contact pattern and forms ``H = Γᵀ W Γ + α I`` and
``g = Γᵀ W (Φ x₀ − X_ref)`` (one BLAS product each), scaled to unit curvature.
"""

from __future__ import annotations

import numpy as np

from semloco.jit import kernel


@kernel
def fill_dynamics(powers, B, dt, g, foot_rel, inertia, mass) -> None:
    """`ConvexMpc.dynamics` in place: the gravity column of ``A^k`` and ``B``'s force rows."""
    for k in range(powers.shape[0]):
        k2 = k * (k - 1) / 2.0
        for i in range(3):
            powers[k, 9 + i, 12] = k * (g[i] * dt)
            powers[k, 3 + i, 12] = k2 * (g[i] * dt * dt)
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
def condense(blocks, block_coef, B, block_src, gamma_index, powers, x0, x_ref, rows, w, regularization):
    """The QP cost ``H = Γᵀ W Γ + α I``, ``g = Γᵀ W (Φ x₀ − X_ref)`` for one contact pattern,
    scaled to unit curvature.

    Row r of ``A^k B`` is one row of B, scaled (B's rows 0–5 are zero and A^k adds to a
    state k·dt times its rate), so each stacked block is a scaled copy of B's rows; the
    last block stays zero and stands for the blocks above the diagonal.
    """
    steps, nrows, ncols = block_coef.shape[0], rows.shape[0], B.shape[1]
    for k in range(steps):
        for r in range(nrows):
            c = block_coef[k, r, 0]
            for col in range(ncols):
                blocks[k, r, col] = c * B[block_src[r], col]
    flat = blocks.reshape(-1)
    n_rows, n_var = gamma_index.shape
    gamma_t = np.empty((n_var, n_rows))  # Γᵀ and W Γ, both C-ordered for one BLAS product
    wg = np.empty((n_rows, n_var))
    for i in range(n_rows):
        for j in range(n_var):
            value = flat[gamma_index[i, j]]
            gamma_t[j, i] = value
            wg[i, j] = w[i] * value
    werr = np.empty(n_rows)  # W times the free response's tracking error
    for k in range(steps):
        for r in range(nrows):
            row = rows[r]
            free = 0.0
            for j in range(x0.shape[0]):
                free += powers[k + 1, row, j] * x0[j]
            i = k * nrows + r
            werr[i] = w[i] * (free - x_ref[k, row])
    H = gamma_t @ wg
    g = gamma_t @ werr
    largest = 0.0
    for j in range(n_var):
        H[j, j] += regularization
        largest = max(largest, H[j, j])
    # the cost is tiny in newtons (dt²/m² ~ 1e-5); scale it to unit curvature so ProxQP's
    # absolute tolerance means the same thing whatever the weights (same minimiser)
    scale = 1.0 / largest
    return H * scale, g * scale


@kernel
def warm_start(warm, warm_dual, cols, dual_cols, cold_fz):
    """The last tick's primal and dual solution for this tick's variables and constraints
    (both kept in the full (step, leg, axis|row) layout); a normal force that was zero starts
    at ``cold_fz``."""
    x_init = np.empty(cols.shape[0])
    for i in range(cols.shape[0]):
        x_init[i] = warm[cols[i]]
        if cols[i] % 3 == 2 and x_init[i] == 0.0:
            x_init[i] = cold_fz
    z_init = np.empty(dual_cols.shape[0])
    for i in range(dual_cols.shape[0]):
        z_init[i] = warm_dual[dual_cols[i]]
    return x_init, z_init


@kernel
def keep_solution(found, x, z, warm, warm_dual, cols, dual_cols, n_step0, forces) -> bool:
    """Store a finite solution as the next warm start and its step-0 forces in ``forces``
    (4, 3); anything else clears the warm start. Returns whether the solution was kept."""
    if found:
        for i in range(x.shape[0]):
            found = found and np.isfinite(x[i])
    warm[:] = 0.0
    warm_dual[:] = 0.0
    if found:
        flat = forces.reshape(-1)
        for i in range(cols.shape[0]):
            warm[cols[i]] = x[i]
            if i < n_step0:
                flat[cols[i]] = x[i]
        for i in range(dual_cols.shape[0]):
            warm_dual[dual_cols[i]] = z[i]
    return found
