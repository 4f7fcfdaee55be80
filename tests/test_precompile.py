"""`semloco precompile`: the kernels a walk calls are compiled (or loaded from the cache)."""

import pytest

from semloco.cli import main


def test_precompile_compiles_the_controllers_and_the_worlds_kernels_in_this_process():
    from semloco.control.stance_qp import _fill_problem_and_qp
    from semloco.envs.precompile import precompile
    from semloco.robot.actuator import _driver_inputs
    from semloco.terrain.drag import _drag_substep

    assert precompile(workers=1) > 0.0
    # one part each: the stance QP, the motor model, the stems' drag
    assert _fill_problem_and_qp.signatures and _driver_inputs.signatures and _drag_substep.signatures


def test_precompile_refuses_no_workers(capsys):
    with pytest.raises(SystemExit):
        main(["precompile", "--workers", "0"])
    assert "--workers" in capsys.readouterr().err
    from semloco.envs.precompile import precompile

    with pytest.raises(ValueError, match="workers must be ≥ 1"):
        precompile(workers=0)
