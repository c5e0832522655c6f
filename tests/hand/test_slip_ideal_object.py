"""SlipIdealObject: m v̇ = W − μF_a, Ḟ_a = κ v_g."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.primitives import Linearize

from assistive_drake.hand import SlipIdealObject, SlipIdealObject_, SlipIdealObjectParams


def test_ports_and_derivatives_by_hand():
    p = SlipIdealObjectParams(mass_kg=0.5, weight_N=4.9, friction=2.0, stiffness=700.0,
                              initial_slip_velocity=0.01, initial_force_N=1.5)
    obj = SlipIdealObject(p)
    assert obj.get_input_port_finger_velocity().get_name() == "finger_velocity"
    assert obj.get_output_port_applied_force().get_name() == "applied_force"
    assert obj.get_output_port_slip_velocity().get_name() == "slip_velocity"
    assert not obj.HasAnyDirectFeedthrough()
    ctx = obj.CreateDefaultContext()
    obj.get_input_port_finger_velocity().FixValue(ctx, [0.002])
    assert obj.get_output_port_slip_velocity().Eval(ctx)[0] == 0.01
    assert obj.get_output_port_applied_force().Eval(ctx)[0] == 1.5
    np.testing.assert_allclose(obj.EvalTimeDerivatives(ctx).CopyToVector(),
                               [(4.9 - 2.0 * 1.5) / 0.5, 700.0 * 0.002])
    assert isinstance(obj.ToAutoDiffXd(), SlipIdealObject_[AutoDiffXd])
    # At its equilibrium (F_a = W/μ, v_g = 0) the model is a double integrator-like pair.
    ctx.SetContinuousState([0.0, 4.9 / 2.0])
    obj.get_input_port_finger_velocity().FixValue(ctx, [0.0])
    lin = Linearize(obj, ctx)
    np.testing.assert_allclose(lin.A(), [[0.0, -2.0 / 0.5], [0.0, 0.0]])
    np.testing.assert_allclose(lin.B(), [[0.0], [700.0]])


def test_bad_parameters():
    with pytest.raises(ValueError, match="mass_kg"):
        SlipIdealObject(SlipIdealObjectParams(mass_kg=0.0))
    with pytest.raises(ValueError, match="weight_N"):
        SlipIdealObject(SlipIdealObjectParams(weight_N=float("nan")))
