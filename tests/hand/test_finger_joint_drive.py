"""FingerJointDrive: first-order lag with effort limits, hand-computed, linearised, closed loop."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize, LogVectorOutput

from assistive_drake.hand import FingerJointDrive, FingerJointDrive_, FingerJointDriveParams

LIMITS = [0.5, 1.0, 0.6]
H, T = 0.001, 0.002


def make(time_constant=T):
    return FingerJointDrive(LIMITS, FingerJointDriveParams(time_constant=time_constant, period=H))


def test_ports():
    d = make()
    assert d.get_input_port_commanded_torque().get_name() == "commanded_torque"
    assert d.get_input_port_commanded_torque().size() == 3
    assert d.get_output_port_actuation().get_name() == "actuation"
    assert d.get_output_port_actuation().size() == 3
    assert not d.HasDirectFeedthrough(0, 0)
    assert d.alpha == pytest.approx(1 - np.exp(-H / T))


@pytest.mark.parametrize("command,tau", [
    ([0.1, -0.2, 0.3], [0.0, 0.0, 0.0]),
    ([2.0, -5.0, 0.3], [0.1, 0.2, -0.1]),      # saturated at ±τ_max
    ([-0.4, 0.9, -0.59], [0.4, -0.9, 0.59]),
])
def test_hand_computed_update(command, tau):
    d = make()
    ctx = d.CreateDefaultContext()
    d.get_input_port_commanded_torque().FixValue(ctx, command)
    ctx.SetDiscreteState(tau)
    alpha = 1 - np.exp(-H / T)
    sat = np.clip(command, -np.asarray(LIMITS), LIMITS)
    expected = np.asarray(tau) + alpha * (sat - np.asarray(tau))
    np.testing.assert_allclose(d.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().value(),
                               expected, atol=1e-15)
    np.testing.assert_allclose(d.get_output_port_actuation().Eval(ctx), tau)


def test_zero_time_constant_is_a_pure_sample_delay():
    d = make(time_constant=0.0)
    ctx = d.CreateDefaultContext()
    d.get_input_port_commanded_torque().FixValue(ctx, [0.2, 0.3, -0.4])
    np.testing.assert_allclose(d.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().value(),
                               [0.2, 0.3, -0.4])


def test_bad_arguments():
    with pytest.raises(ValueError, match="effort_limits"):
        FingerJointDrive([1.0, 0.0])
    with pytest.raises(ValueError, match="effort_limits"):
        FingerJointDrive([np.inf])
    with pytest.raises(ValueError, match="time_constant"):
        FingerJointDrive([1.0], FingerJointDriveParams(time_constant=-1.0))
    with pytest.raises(ValueError, match="period"):
        FingerJointDrive([1.0], FingerJointDriveParams(period=0.0))


def test_autodiff_and_linearize():
    d = make()
    assert isinstance(d.ToAutoDiffXd(), FingerJointDrive_[AutoDiffXd])
    ctx = d.CreateDefaultContext()
    d.get_input_port_commanded_torque().FixValue(ctx, np.zeros(3))
    lin = Linearize(d, ctx)
    alpha = 1 - np.exp(-H / T)
    np.testing.assert_allclose(lin.A(), (1 - alpha) * np.eye(3), atol=1e-12)
    np.testing.assert_allclose(lin.B(), alpha * np.eye(3), atol=1e-12)
    np.testing.assert_allclose(lin.C(), np.eye(3), atol=1e-12)
    np.testing.assert_allclose(lin.D(), np.zeros((3, 3)), atol=1e-12)


def test_step_response_reaches_63_percent_after_one_time_constant():
    builder = DiagramBuilder()
    d = builder.AddSystem(FingerJointDrive([1.0], FingerJointDriveParams(time_constant=0.01)))
    source = builder.AddSystem(ConstantVectorSource([0.5]))
    builder.Connect(source.get_output_port(), d.get_input_port_commanded_torque())
    log = LogVectorOutput(d.get_output_port_actuation(), builder, H)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(0.1)
    data = log.FindLog(sim.get_context())
    t, tau = data.sample_times(), data.data()[0]
    at = lambda s: tau[np.argmin(np.abs(t - s))]
    # The log at t shows the state after t / H updates: exactly the sampled lag.
    alpha = 1 - np.exp(-H / 0.01)
    for s in (0.001, 0.005, 0.02):
        assert at(s) == pytest.approx(0.5 * (1 - (1 - alpha) ** round(s / H)), rel=1e-9)
    assert at(0.01) == pytest.approx(0.5 * (1 - np.exp(-1)), rel=1e-9)
    assert at(0.1) == pytest.approx(0.5, rel=1e-4)
