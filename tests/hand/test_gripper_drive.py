"""GripperDrive: closing velocity integrated into the finger servos' set points."""

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.primitives import Linearize

from assistive_drake.hand import GripperDrive, GripperDrive_, GripperDriveParams

P = GripperDriveParams(max_speed=0.05)


def run(drive, v_g, steps, ctx=None):
    ctx = drive.CreateDefaultContext() if ctx is None else ctx
    drive.get_input_port_finger_velocity().FixValue(ctx, [v_g])
    for _ in range(steps):
        ctx.SetDiscreteState(drive.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0)
                             .CopyToVector())
    return drive.get_output_port_desired_state().Eval(ctx), ctx


def test_ports():
    drive = GripperDrive([0.0, 0.0], 0.0, 0.045, P)
    assert drive.get_input_port_finger_velocity().get_name() == "finger_velocity"
    assert drive.get_output_port_desired_state().get_name() == "desired_state"
    assert drive.get_output_port_desired_state().size() == 4
    assert not drive.HasAnyDirectFeedthrough()
    np.testing.assert_array_equal(drive.get_output_port_desired_state().Eval(
        drive.CreateDefaultContext()), [0.0, 0.0, 0.0, 0.0])


def test_integrates_the_closing_velocity():
    drive = GripperDrive([0.01, 0.012], 0.0, 0.045, P)
    x, _ = run(drive, 0.004, 10)
    np.testing.assert_allclose(x, [0.01 + 10 * 1e-3 * 0.004, 0.012 + 10 * 1e-3 * 0.004,
                                   0.004, 0.004], rtol=1e-12)


def test_speed_and_range_limits():
    drive = GripperDrive([0.0, 0.0], 0.0, 0.045, P)
    x, ctx = run(drive, 3.0, 10)
    np.testing.assert_allclose(x, [10e-3 * 0.05] * 2 + [0.05] * 2, rtol=1e-12)
    x, _ = run(drive, 3.0, 2000, ctx)
    np.testing.assert_allclose(x, [0.045, 0.045, 0.0, 0.0], atol=1e-12)
    x, _ = run(drive, -3.0, 2000, ctx)
    np.testing.assert_allclose(x, [0.0, 0.0, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_command_holds(bad):
    drive = GripperDrive([0.02, 0.02], 0.0, 0.045, P)
    x, _ = run(drive, bad, 5)
    np.testing.assert_array_equal(x, [0.02, 0.02, 0.0, 0.0])


def test_bad_arguments():
    with pytest.raises(ValueError, match="q_min < q_max"):
        GripperDrive([0.0], 0.05, 0.0, P)
    with pytest.raises(ValueError, match="finite"):
        GripperDrive([math.nan], 0.0, 0.05, P)


def test_autodiff_and_linearize():
    drive = GripperDrive([0.02, 0.02], 0.0, 0.045, P)
    assert isinstance(drive.ToAutoDiffXd(), GripperDrive_[AutoDiffXd])
    ctx = drive.CreateDefaultContext()
    drive.get_input_port_finger_velocity().FixValue(ctx, [0.0])
    lin = Linearize(drive, ctx)
    h = P.period
    np.testing.assert_allclose(lin.A(), [[1, 0, 0, 0], [0, 1, 0, 0], [0] * 4, [0] * 4])
    np.testing.assert_allclose(lin.B().ravel(), [h, h, 1.0, 1.0])
    np.testing.assert_allclose(lin.C(), np.eye(4))
