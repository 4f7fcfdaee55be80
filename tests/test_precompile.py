"""`semloco precompile`: the kernels a walk calls are compiled (or loaded from the cache)."""

from semloco.cli import main


def test_precompile_compiles_the_kernels_of_a_trail_and_a_field_walk(capsys):
    from semloco.control.stance_qp import _fill_problem_and_qp
    from semloco.robot.actuator import _driver_inputs
    from semloco.terrain.drag import _drag_substep
    from semloco.terrain.foot_ground import _place_on_field

    assert main(["precompile"]) == 0
    assert "kernels compiled and cached in" in capsys.readouterr().err
    # the stance QP, the motor model, the stems' drag, the plates on a field
    kernels = (_fill_problem_and_qp, _driver_inputs, _drag_substep, _place_on_field)
    assert all(kernel.signatures for kernel in kernels)
