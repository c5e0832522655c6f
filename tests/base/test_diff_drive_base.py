"""DiffDriveBase: one update of eq. (11) by hand, an arc, rate limits, Linearize, hostile input."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import Linearize

from assistive_drake.base import DiffDriveBase, DiffDriveBase_, DiffDriveParams
from assistive_drake.validation import ScenarioError

FAST = DiffDriveParams(max_acceleration=1e6, max_angular_acceleration=1e6, max_speed=1.0,
                       max_angular_speed=2.0)


def after(params, command, seconds, initial=None):
    base = DiffDriveBase(params)
    simulator = Simulator(base)
    context = simulator.get_mutable_context()
    if initial is not None:
        context.SetDiscreteState(initial)
    base.get_input_port_v_command().FixValue(context, command)
    simulator.AdvanceTo(seconds)
    return base, context


def test_ports():
    base = DiffDriveBase()
    assert base.get_input_port_v_command().size() == 2
    assert [base.get_output_port(i).get_name() for i in range(3)] == [
        "base_pose", "velocity", "desired_state"]
    assert base.get_output_port_desired_state().size() == 10


def test_one_step_by_hand():
    """(v, ω) = (0.3, 0.2) from rest at θ = 0.5: with dt = 1 ms, r = 0.1, W = 0.56."""
    initial = [1.0, 2.0, 0.5, 0.0, 0.0, 0.0, 0.0]
    base, context = after(FAST, [0.3, 0.2], 0.0005, initial)  # one update, at t = 0
    dt = 0.001
    x = context.get_discrete_state_vector().CopyToVector()
    np.testing.assert_allclose(x, [1.0 + 0.3 * np.cos(0.5) * dt, 2.0 + 0.3 * np.sin(0.5) * dt,
                                   0.5 + 0.2 * dt, (0.3 - 0.2 * 0.28) / 0.1 * dt,
                                   (0.3 + 0.2 * 0.28) / 0.1 * dt, 0.3, 0.2], atol=1e-15)
    desired = base.get_output_port_desired_state().Eval(context)
    np.testing.assert_allclose(desired[5:], [0.3 * np.cos(0.5 + 0.2 * dt),
                                             0.3 * np.sin(0.5 + 0.2 * dt), 0.2,
                                             (0.3 - 0.056) / 0.1, (0.3 + 0.056) / 0.1])


def test_arc_and_non_holonomy():
    """Constant (v, ω): a circle of radius v/ω; the base never moves sideways."""
    base, context = after(FAST, [0.2, 0.4], 2.0)
    x, y, theta = base.get_output_port_base_pose().Eval(context)
    R = 0.2 / 0.4
    np.testing.assert_allclose([x, y, theta], [R * np.sin(0.8), R * (1 - np.cos(0.8)), 0.8],
                               atol=2e-4)


def test_rate_and_speed_limits():
    params = DiffDriveParams(max_acceleration=0.5, max_speed=0.4)
    base, context = after(params, [5.0, 0.0], 0.3)
    v, w = base.get_output_port_velocity().Eval(context)
    assert v == pytest.approx(0.5 * 0.300, abs=1e-9)  # 300 updates (t = 0 … 0.299 s)
    base, context = after(params, [5.0, 0.0], 3.0)
    assert base.get_output_port_velocity().Eval(context)[0] == pytest.approx(0.4)


def test_linearize():
    base = DiffDriveBase(FAST)
    assert isinstance(base.ToAutoDiffXd(), DiffDriveBase_[AutoDiffXd])
    context = base.CreateDefaultContext()
    context.SetDiscreteState([0.0, 0.0, 0.3, 0.0, 0.0, 0.2, 0.0])
    base.get_input_port_v_command().FixValue(context, [0.2, 0.0])
    lin = Linearize(base, context, equilibrium_check_tolerance=1e9)
    dt = 0.001
    # ∂x'/∂θ = −v sin θ dt, ∂y'/∂θ = v cos θ dt; ∂v'/∂v_cmd = 1 (no rate limit active).
    assert lin.A()[0, 2] == pytest.approx(-0.2 * np.sin(0.3) * dt)
    assert lin.A()[1, 2] == pytest.approx(0.2 * np.cos(0.3) * dt)
    assert lin.B()[5, 0] == pytest.approx(1.0)


@settings(max_examples=100, deadline=None)
@given(v=st.floats(allow_nan=True, allow_infinity=True),
       w=st.floats(allow_nan=True, allow_infinity=True))
def test_hostile_commands_keep_the_state_finite_and_bounded(v, w):
    base, context = after(DiffDriveParams(), [v, w], 0.02)
    x = context.get_discrete_state_vector().CopyToVector()
    assert np.all(np.isfinite(x))
    assert abs(x[5]) <= 0.5 + 1e-12 and abs(x[6]) <= 1.0 + 1e-12


def test_bad_params():
    with pytest.raises(ScenarioError, match="wheel_radius"):
        DiffDriveParams(wheel_radius=0.0).check("f.yaml", "base")
    with pytest.raises(ScenarioError, match="initial_pose"):
        DiffDriveParams(initial_pose=[0.0]).check("f.yaml", "base")
