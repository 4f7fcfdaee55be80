"""The stance QP's solvers (`semloco.control.qp_solvers`): exact forces, the registry, and
ProxQP's results kept as they were."""

from pathlib import Path

import numpy as np
import pytest

from semloco.control import ConvexMpc, MpcConfig, MpcProblem
from semloco.control.qp_solvers import QP_SOLVERS

DATA = Path(__file__).parent / "data" / "stance_qps.npz"
FIELDS = ("x0", "x_ref", "foot_pos_rel_com", "stance", "inertia", "mass_kg", "gravity_dir")
SHIPPED = ("daqp", "proxqp", "qpsolvers:proxqp")
RECORDED_MU = 0.45  # the friction pyramid of the controller whose walks the QPs come from


@pytest.fixture(scope="module")
def recorded():
    """Stance QPs of real walks (`benchmarks/qp_solvers.py --export-tests`: those where 5227cf5's
    ProxQP was furthest from the exact forces) and their exact solutions."""
    with np.load(DATA) as data:
        problems = [
            MpcProblem(*(data[f][i] if f != "mass_kg" else float(data[f][i]) for f in FIELDS))
            for i in range(len(data["mass_kg"]))
        ]
        return problems, data["exact_x"], data["exact_forces"]


def _qp(problem: MpcProblem):
    mpc = ConvexMpc(MpcConfig(solver="proxqp", friction_coef=RECORDED_MU))
    H, g = mpc.condensed_cost(problem)
    G, h = mpc._constraint_rows(g.size // 3)
    return H, g, G, h


def test_the_stored_solutions_are_the_exact_optima_of_the_recorded_qps(recorded):
    # KKT at the stored point: feasible, and −(Hx + g) a non-negative combination of the rows
    # that hold with equality; so the test below measures against the optimum, not a solver
    problems, exact_x, _ = recorded
    binding = 0
    for problem, x_full in zip(problems, exact_x, strict=True):
        H, g, G, h = _qp(problem)
        x = x_full[: g.size]
        slack = h - G @ x
        assert slack.min() > -1e-9
        active = slack < 1e-7
        binding += active.any()
        lam = np.linalg.lstsq(G[active].T, -(H @ x + g), rcond=None)[0] if active.any() else np.zeros(0)
        assert lam.size == 0 or lam.min() > -1e-9
        np.testing.assert_allclose(G[active].T @ lam, -(H @ x + g), rtol=0.0, atol=1e-9)
    assert binding >= 2  # friction or force bounds bind in some, none in others


@pytest.mark.parametrize("solver", SHIPPED)
def test_every_shipped_solver_gives_the_exact_forces_on_recorded_walk_qps(recorded, solver):
    problems, _, exact_forces = recorded
    # ProxQP is exact only to its tolerance: 5227cf5's 1e-4 left up to 1.3 N (docs/controller.md)
    config = MpcConfig(solver=solver, eps_abs=1e-11, warm_start=False, friction_coef=RECORDED_MU)
    for problem, forces in zip(problems, exact_forces, strict=True):
        solution = ConvexMpc(config).solve(problem)
        assert solution.found
        np.testing.assert_allclose(solution.forces, forces, rtol=0.0, atol=1e-6)


def test_daqp_warm_started_along_a_walk_gives_the_exact_forces(recorded):
    # the warm start only chooses DAQP's first active set; the optimum stays the same
    problems, _, exact_forces = recorded
    mpc = ConvexMpc(MpcConfig(solver="daqp", friction_coef=RECORDED_MU))
    for _ in range(2):
        for problem, forces in zip(problems, exact_forces, strict=True):
            np.testing.assert_allclose(mpc.solve(problem).forces, forces, rtol=0.0, atol=1e-6)


def test_the_default_solver_is_daqp_and_proxqp_stays_an_option():
    assert MpcConfig().solver == "daqp"
    assert {"daqp", "proxqp"} <= set(QP_SOLVERS)
    assert type(ConvexMpc(MpcConfig(solver="proxqp")).qp_solver).__name__ == "DenseProxQp"


@pytest.mark.parametrize("name", ["osqp", "DAQP", "qpsolvers:no_such_solver", ""])
def test_an_unknown_solver_name_is_refused_naming_the_known_ones(name):
    with pytest.raises(ValueError, match="unknown stance-QP solver") as err:
        MpcConfig(solver=name)
    message = str(err.value)
    assert repr(name) in message
    for known in QP_SOLVERS:
        assert repr(known) in message


# `semloco walk --speed 1.0 --duration 4 --json` on 5227cf5 (ProxQP, its only solver), less the
# timing fields
REF_5227CF5_WALK = {
    "mean_speed_mps": 0.9994575413275673,
    "mean_yaw_rate": -0.0024177555142785856,
    "lateral_drift_m": 0.07118645533679109,
    "falls": 0,
    "distance_m": 3.378160211903915,
    "duration_s": 4.0,
    "commanded_speed_mps": 1.0,
    "commanded_yaw_rate": 0.0,
    "estimated_speed_mps": 1.0237627207167483,
    "mpc_failures": 0,
    "fall_time_s": None,
    "profile": "a1",
}


def test_a_walk_on_proxqp_is_the_walk_of_5227cf5_bit_for_bit(tmp_path, capsys):
    import json

    from semloco.cli import main

    gains = tmp_path / "proxqp.toml"
    # 5227cf5's controller: its solver and friction, no contact-loss rule, no slip gate
    gains.write_text(
        '[controller.mpc]\nsolver = "proxqp"\nfriction_coef = 0.45\n\n'
        "[controller.scheduler]\ncontact_lost_after_s = inf\n\n"
        "[controller.velocity]\nslip_gate_mps = inf\n"
    )
    assert main(["walk", "--speed", "1.0", "--duration", "4", "--json", "--controller", str(gains)]) == 0
    result = json.loads(capsys.readouterr().out)
    for timing in ("tick_ms_median", "tick_ms_p99", "realtime_factor"):
        result.pop(timing)
    assert result == REF_5227CF5_WALK
