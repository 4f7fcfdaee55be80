import numpy as np
import pytest

from semloco.control import ConvexMpc, MpcConfig, MpcProblem
from semloco.control.mpc import GRAVITY_MPS2, friction_pyramid
from semloco.control.qp_backend import DenseProxQp

MASS = 12.45
INERTIA = np.diag([0.15, 0.38, 0.39])
FEET = np.array([[0.18, -0.13, -0.27], [0.18, 0.13, -0.27], [-0.18, -0.13, -0.27], [-0.18, 0.13, -0.27]])


def _problem(stance, vx_ref=0.0, height=0.27, gravity_dir=(0.0, 0.0, -1.0), n=10):
    x0 = np.zeros(13)
    x0[5], x0[12] = height, GRAVITY_MPS2
    x_ref = np.zeros((n, 13))
    x_ref[:, 5], x_ref[:, 9], x_ref[:, 12] = 0.27, vx_ref, GRAVITY_MPS2
    return MpcProblem(x0, x_ref, FEET, stance, INERTIA, MASS, np.asarray(gravity_dir))


def test_four_leg_balance_at_equilibrium_carries_the_weight_evenly():
    # with a negligible force regulariser the equilibrium (f = m g / 4 per foot) is optimal
    mpc = ConvexMpc(MpcConfig(force_regularization=1e-9))
    sol = mpc.solve(_problem(np.ones((10, 4), bool)))
    assert sol.found
    np.testing.assert_allclose(sol.forces[:, 2], MASS * GRAVITY_MPS2 / 4, rtol=1e-3)
    np.testing.assert_allclose(sol.forces[:, :2], 0.0, atol=1e-2)


@pytest.mark.parametrize("solver", ["daqp", "proxqp"])
def test_unconstrained_optimum_matches_the_closed_form_solution(solver):
    """Without active constraints the QP minimiser is −H⁻¹g of the condensed problem."""
    seen = {}
    mpc = ConvexMpc(MpcConfig(solver=solver, eps_abs=1e-9))
    original = mpc.qp_solver.solve

    def spy(H, g, *args):
        seen["H"], seen["g"] = H.copy(), g.copy()
        return original(H, g, *args)

    mpc.qp_solver.solve = spy
    sol = mpc.solve(_problem(np.ones((10, 4), bool), height=0.26))
    closed_form = -np.linalg.solve(seen["H"], seen["g"])
    np.testing.assert_allclose(sol.forces.reshape(-1), closed_form[:12], atol=1e-3)


def test_trot_qp_respects_friction_pyramid_bounds_and_removes_swing_legs():
    cfg = MpcConfig()
    mpc = ConvexMpc(cfg)
    stance = np.zeros((10, 4), bool)
    stance[:6, [0, 3]] = True
    stance[6:, [1, 2]] = True
    sol = mpc.solve(_problem(stance, vx_ref=1.5))
    assert sol.found
    assert sol.num_variables == 60  # 2 stance legs × 3 forces × 10 steps
    assert sol.num_constraints == 120
    np.testing.assert_array_equal(sol.forces[[1, 2]], 0.0)
    f = sol.forces[[0, 3]]
    tol = 1e-3 * cfg.fz_max_n
    assert np.all(np.abs(f[:, 0]) <= cfg.friction_coef * f[:, 2] + tol)
    assert np.all(np.abs(f[:, 1]) <= cfg.friction_coef * f[:, 2] + tol)
    assert np.all(f[:, 2] >= cfg.fz_min_n - tol) and np.all(f[:, 2] <= cfg.fz_max_n + tol)
    assert f[:, 0].sum() > 0  # accelerating forward


def test_friction_limit_binds_when_asking_for_more_than_grip_allows():
    cfg = MpcConfig(friction_coef=0.1)
    sol = ConvexMpc(cfg).solve(_problem(np.ones((10, 4), bool), vx_ref=3.0))
    f = sol.forces
    assert sol.found
    ratio = np.abs(f[:, 0]) / f[:, 2]
    assert ratio.max() == pytest.approx(0.1, abs=2e-3)


def test_dynamics_powers_equal_repeated_multiplication():
    mpc = ConvexMpc()
    g = np.array([0.1, -0.05, -1.0])
    g /= np.linalg.norm(g)
    powers, _ = mpc.dynamics(_problem(np.ones((10, 4), bool), gravity_dir=g))
    A = powers[1]
    for k in range(11):
        np.testing.assert_allclose(powers[k], np.linalg.matrix_power(A, k), atol=1e-12)


def test_no_stance_leg_gives_zero_forces_and_no_solve():
    sol = ConvexMpc().solve(_problem(np.zeros((10, 4), bool)))
    assert not sol.found and sol.num_variables == 0
    np.testing.assert_array_equal(sol.forces, 0.0)


def test_config_rejects_inconsistent_values():
    with pytest.raises(ValueError, match="fz_min_n"):
        MpcConfig(fz_min_n=50.0, fz_max_n=10.0)
    with pytest.raises(ValueError, match="friction_coef"):
        MpcConfig(friction_coef=-1.0)
    with pytest.raises(ValueError, match="'osqp'"):
        MpcConfig(solver="osqp")


@pytest.fixture(scope="module")
def walk_problems():
    """Inputs to `ConvexMpc.solve` from short closed-loop walks: standing, slow, fast, turning."""
    from semloco.control.stance_qp import StanceQp
    from semloco.sim.walk import WalkConfig, run_walk

    recorded = []
    original = StanceQp.solve

    def record(self, est, target, refs, plan):
        solution = original(self, est, target, refs, plan)
        recorded.append(self.last_problem(plan.stance))
        return solution

    StanceQp.solve = record
    try:
        for speed, yaw_rate in ((0.5, 0.0), (1.5, 0.0), (1.0, 0.8)):
            walk = WalkConfig(speed, yaw_rate, duration_s=0.5, settle_s=0.2, ramp_speed_s=0.1)
            run_walk(walk)
    finally:
        StanceQp.solve = original
    return recorded


@pytest.mark.parametrize("warm_start", [True, False])
def test_live_proxqp_gives_the_qpsolvers_forces_on_recorded_walk_problems(walk_problems, warm_start):
    live = ConvexMpc(MpcConfig(warm_start=warm_start, solver="proxqp"))
    fresh = ConvexMpc(MpcConfig(warm_start=warm_start, solver="qpsolvers:proxqp"))
    sizes = set()
    for problem in walk_problems:
        a, b = live.solve(problem), fresh.solve(problem)
        assert a.found == b.found and a.num_variables == b.num_variables
        np.testing.assert_allclose(a.forces, b.forces, rtol=0.0, atol=1e-6)
        sizes.add(a.num_variables)
    assert len(walk_problems) == 3 * 280 and {60, 120} <= sizes


def _textbook_cost(mpc: ConvexMpc, p: MpcProblem) -> tuple[np.ndarray, np.ndarray]:
    """H and g by the definition: A, B from the model, Φ and Γ by repeated products."""
    cfg, n = mpc.config, mpc.config.horizon_steps
    A = np.eye(13)
    A[0:3, 6:9] = A[3:6, 9:12] = np.eye(3) * cfg.dt_s
    A[9:12, 12] = p.gravity_dir * cfg.dt_s
    B = np.zeros((13, 12))
    for leg, r in enumerate(p.foot_pos_rel_com):
        B[6:9, 3 * leg : 3 * leg + 3] = np.linalg.inv(p.inertia) @ np.cross(r, np.eye(3)).T * cfg.dt_s
        B[9:12, 3 * leg : 3 * leg + 3] = np.eye(3) * cfg.dt_s / p.mass_kg
    Phi = np.vstack([np.linalg.matrix_power(A, k + 1) for k in range(n)])
    Gamma = np.zeros((13 * n, 12 * n))
    for i in range(n):
        for j in range(i + 1):
            Gamma[13 * i : 13 * i + 13, 12 * j : 12 * j + 12] = np.linalg.matrix_power(A, i - j) @ B
    active = np.repeat(p.stance.reshape(n, 4), 3, axis=1).reshape(-1)
    Gamma = Gamma[:, active]
    L = np.diag(np.tile(cfg.weights.as_array(), n))
    H = Gamma.T @ L @ Gamma + cfg.force_regularization * np.eye(active.sum())
    g = Gamma.T @ L @ (Phi @ p.x0 - p.x_ref.reshape(-1))
    scale = 1.0 / H.diagonal().max()
    return H * scale, g * scale


@pytest.mark.parametrize("solver", ["daqp", "proxqp"])  # `condensing.structured_cost`, `condensed_cost`
def test_condensed_cost_equals_the_textbook_condensing_on_recorded_walk_problems(walk_problems, solver):
    mpc = ConvexMpc(MpcConfig(solver=solver))
    for problem in walk_problems[::25]:
        H, g = mpc.condensed_cost(problem)
        H_ref, g_ref = _textbook_cost(mpc, problem)
        np.testing.assert_allclose(H, H_ref, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(g, g_ref, rtol=0.0, atol=1e-9 * np.abs(g_ref).max())


def test_condensed_cost_hands_out_its_own_arrays(walk_problems):
    mpc = ConvexMpc()
    H, g = mpc.condensed_cost(walk_problems[0])
    H_kept, g_kept = H.copy(), g.copy()
    for problem in walk_problems[1:40]:  # the same contact patterns come again
        mpc.solve(problem)
    np.testing.assert_array_equal(H, H_kept)
    np.testing.assert_array_equal(g, g_kept)


def test_dense_proxqp_reinitialises_when_other_constraint_arrays_come(walk_problems):
    qpsolvers = pytest.importorskip("qpsolvers")
    mpc = ConvexMpc()
    H, g = (a.copy() for a in mpc.condensed_cost(walk_problems[-1]))
    G = np.kron(np.eye(g.size // 3), friction_pyramid(0.45))
    qp = DenseProxQp(eps_abs=1e-4)
    for fz_max in (300.0, 20.0, 300.0):
        h = np.tile([0.0, 0.0, 0.0, 0.0, -5.0, fz_max], g.size // 3)
        found, x, _ = qp.solve(H, g, G.copy(), h)
        problem = qpsolvers.Problem(H, g, G, h)
        settings = {"backend": "dense", "eps_abs": 1e-4, "eps_rel": 0.0, "compute_preconditioner": False}
        ref = qpsolvers.solve_problem(problem, solver="proxqp", **settings)
        assert found and ref.found
        np.testing.assert_array_equal(x, ref.x)
        assert fz_max > 100 or x[2::3].max() <= fz_max + 1e-3


def test_solver_prefix_qpsolvers_hands_the_qp_to_the_named_qpsolvers_solver():
    pytest.importorskip("qpsolvers")
    problem = _problem(np.ones((10, 4), bool), vx_ref=1.0)
    routed = ConvexMpc(MpcConfig(solver="qpsolvers:daqp"))
    direct = ConvexMpc(MpcConfig(solver="daqp"))
    assert type(routed.qp_solver).__name__ == "QpsolversQp"
    a, b = routed.solve(problem), direct.solve(problem)
    assert a.found and b.found
    # qpsolvers runs DAQP with its default primal tolerance (1e-6), semloco with 1e-9
    np.testing.assert_allclose(a.forces, b.forces, rtol=0.0, atol=1e-5)


_WALK_WITH_SHIFTED_HEAP = """
import sys
import numpy as np
junk = [np.ones(n) for n in map(int, sys.argv[1:])]  # a few allocations move the heap layout
from semloco.control.qp_backend import select_qp_backend
from semloco.sim.walk import WalkConfig, run_walk
r = run_walk(WalkConfig(speed_mps=1.5, duration_s=1.5, settle_s=0.3))
print(select_qp_backend(), repr(r.distance_m), repr(r.mean_speed_mps))
"""


def test_walk_repeats_bit_for_bit_whatever_the_heap_layout():
    # ProxSuite's vector builds round by work-array alignment; with them these four processes
    # gave 4 different last bits (SEMLOCO_PROXSUITE_SIMD=1), which a fall later amplifies
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "SEMLOCO_PROXSUITE_SIMD"}
    outs = {
        subprocess.run(
            [sys.executable, "-c", _WALK_WITH_SHIFTED_HEAP, *shift],
            capture_output=True,
            text=True,
            check=True,
            env=env,
        ).stdout
        for shift in ([], ["3"], ["3", "5", "7"], ["17"])
    }
    assert len(outs) == 1, outs
    assert outs.pop().startswith("proxsuite_pywrap ")


def test_proxsuite_imported_before_semloco_keeps_its_vector_build_with_a_warning():
    import subprocess
    import sys

    def run(code: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)

    native = run("import proxsuite; print(proxsuite._submodule.__name__)").stdout.strip()
    if native.endswith("proxsuite_pywrap"):
        pytest.skip("this CPU has no AVX2: ProxSuite loads its baseline build anyway")
    proc = run(
        "import proxsuite, warnings; warnings.simplefilter('error'); "
        "from semloco.control.qp_backend import select_qp_backend; select_qp_backend()"
    )
    assert proc.returncode != 0 and "imported before semloco" in proc.stderr


def _run_python(code: str, **env: str) -> str:
    """stdout of ``code`` run in a fresh interpreter (``SEMLOCO_PROXSUITE_SIMD`` from ``env`` only)."""
    import os
    import subprocess
    import sys

    base = {k: v for k, v in os.environ.items() if k != "SEMLOCO_PROXSUITE_SIMD"}
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env={**base, **env}
    )
    return proc.stdout.strip()


_LOADED = "print('proxsuite' in sys.modules, 'qpsolvers' in sys.modules)"


def test_importing_mpc_loads_no_qp_solver_until_the_first_solve():
    out = _run_python(
        "import sys\n"
        "import numpy as np\n"
        "import semloco.control, semloco.control.mpc\n"
        f"{_LOADED}\n"
        "from semloco.control import ConvexMpc, MpcProblem\n"
        "x0, x_ref = np.zeros(13), np.zeros((10, 13))\n"
        "x0[5] = x0[12] = x_ref[:, 12] = 9.81\n"
        "feet = np.array([[0.2, -0.1, -0.3], [0.2, 0.1, -0.3], [-0.2, -0.1, -0.3], [-0.2, 0.1, -0.3]])\n"
        "stance, down = np.ones((10, 4), bool), np.array([0.0, 0.0, -1.0])\n"
        "mpc = ConvexMpc(semloco.control.MpcConfig(solver='proxqp'))\n"
        f"{_LOADED}\n"
        "sol = mpc.solve(MpcProblem(x0, x_ref, feet, stance, np.eye(3) * 0.3, 12.0, down))\n"
        f"{_LOADED}\n"
        "print(sol.found, sys.modules['proxsuite']._submodule.__name__)\n"
    )
    assert out.splitlines() == ["False False", "False False", "True True", "True proxsuite.proxsuite_pywrap"]


def test_importing_mpc_loads_no_daqp_until_an_mpc_on_it_is_made():
    out = _run_python(
        "import sys\n"
        "import semloco.control, semloco.control.mpc\n"
        "print('daqp' in sys.modules)\n"
        "semloco.control.ConvexMpc()\n"
        "print('daqp' in sys.modules, 'proxsuite' in sys.modules)\n"
    )
    assert out.splitlines() == ["False", "True False"]


def test_select_qp_backend_loads_the_baseline_build_unless_simd_is_asked_for():
    choose = f"import sys\nfrom semloco.control.qp_backend import select_qp_backend\n{_LOADED}\n"
    choose += "print(select_qp_backend(), select_qp_backend())\n" + _LOADED
    assert _run_python(choose).splitlines() == [
        "False False",
        "proxsuite_pywrap proxsuite_pywrap",
        "True True",
    ]
    native = _run_python("import proxsuite; print(proxsuite._submodule.__name__)").rpartition(".")[2]
    assert _run_python(choose, SEMLOCO_PROXSUITE_SIMD="1").splitlines()[1] == f"{native} {native}"
