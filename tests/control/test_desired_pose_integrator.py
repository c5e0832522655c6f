"""DesiredPoseIntegrator: eq. (D5) integration, the (D6) shaping, limits, hostile input, reflexes."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.primitives import Linearize

from assistive_drake.control import (DesiredPoseIntegrator, DesiredPoseIntegrator_,
                                     DesiredPoseIntegratorParams)
from assistive_drake.pose import pose_from_vector, pose_vector
from assistive_drake.validation import ScenarioError

X0 = RigidTransform(RollPitchYaw(0.3, -0.2, 1.0), [0.1, -0.2, 0.9])
DT = 0.001


class Harness:
    """The integrator with fixed inputs, stepped by hand through its discrete update."""

    def __init__(self, **params):
        self.params = DesiredPoseIntegratorParams(**params)
        self.system = DesiredPoseIntegrator(self.params)
        self.context = self.system.CreateDefaultContext()
        self.set(V=np.zeros(6), X=X0, wrench=np.zeros(6), collision=np.zeros(4))
        # What the initialization event does: X_WT_desired ← X_WT.
        state = self.context.get_discrete_state(0).get_value().copy()
        state[:7] = pose_vector(X0)
        self.context.get_mutable_discrete_state(0).SetFromVector(state)

    def set(self, V=None, X=None, wrench=None, collision=None):
        s, c = self.system, self.context
        if V is not None:
            s.get_input_port_V_WT_commanded().FixValue(c, np.asarray(V, dtype=float))
        if X is not None:
            self.X = X
            s.get_input_port_X_WT().FixValue(c, pose_vector(X))
        if wrench is not None:
            s.get_input_port_wall_wrench().FixValue(c, np.asarray(wrench, dtype=float))
        if collision is not None:
            s.get_input_port_collision().FixValue(c, np.asarray(collision, dtype=float))

    def step(self, n=1):
        for _ in range(n):
            update = self.system.EvalUniquePeriodicDiscreteUpdate(self.context)
            self.context.SetDiscreteState(update)

    @property
    def desired(self) -> RigidTransform:
        return pose_from_vector(self.system.get_output_port_X_WT_desired().Eval(self.context))

    @property
    def rejected(self) -> float:
        return self.system.get_output_port_rejected_inputs().Eval(self.context)[0]


def test_ports():
    s = DesiredPoseIntegrator()
    names = [s.get_input_port(i).get_name() for i in range(s.num_input_ports())]
    assert names == ["V_WT_commanded", "X_WT", "wall_wrench", "collision", "release_block"]
    assert [s.get_input_port(i).size() for i in range(5)] == [6, 7, 6, 4, 1]
    assert s.get_output_port_X_WT_desired().get_name() == "X_WT_desired"
    assert s.get_output_port_X_WT_desired().size() == 7
    assert s.get_output_port_rejected_inputs().get_name() == "rejected_inputs"


def test_initialises_to_the_measured_pose():
    from pydrake.systems.analysis import Simulator
    s = DesiredPoseIntegrator()
    ctx = s.CreateDefaultContext()
    s.get_input_port_V_WT_commanded().FixValue(ctx, np.zeros(6))
    s.get_input_port_X_WT().FixValue(ctx, pose_vector(X0))
    s.get_input_port_wall_wrench().FixValue(ctx, np.zeros(6))
    s.get_input_port_collision().FixValue(ctx, np.zeros(4))
    Simulator(s, ctx).Initialize()
    assert pose_from_vector(s.get_output_port_X_WT_desired().Eval(ctx)).IsNearlyEqualTo(
        X0, 1e-12)


def test_integrates_linear_and_angular_velocity():
    h = Harness(gain=2.0)
    h.set(V=[0.0, 0.0, 0.1, 0.05, -0.02, 0.01])
    h.step(100)
    np.testing.assert_allclose(h.desired.translation(),
                               X0.translation() + 2.0 * 0.1 * np.array([0.05, -0.02, 0.01]),
                               atol=1e-12)
    R = h.desired.rotation() @ X0.rotation().inverse()
    aa = R.ToAngleAxis()
    np.testing.assert_allclose(aa.angle() * aa.axis(), [0, 0, 2.0 * 0.1 * 0.1], atol=1e-12)


def test_speed_limit_scales_down():
    h = Harness(speed_limit=0.25)
    h.set(V=[0, 0, 0, 0.6, 0.8, 0.0])  # 1 m/s: valid but above the limit
    h.step(10)
    np.testing.assert_allclose(h.desired.translation() - X0.translation(),
                               0.25 * np.array([0.6, 0.8, 0.0]) * 10 * DT, atol=1e-12)
    assert h.rejected == 0


@pytest.mark.parametrize("bad", [
    [0, 0, 0, np.nan, 0, 0], [0, 0, 0, 0, np.inf, 0], [-np.inf, 0, 0, 0, 0, 0],
    [0, 0, 0, 3.0, 0, 0], [0, 0, 0, 0, 0, -1e9], [7.0, 0, 0, 0, 0, 0]])
def test_absurd_or_non_finite_input_is_zero_and_counted(bad):
    h = Harness()
    h.set(V=bad)
    h.step(5)
    assert h.desired.IsNearlyEqualTo(X0, 1e-15)
    assert h.rejected == 5
    assert np.all(np.isfinite(h.system.get_output_port_X_WT_desired().Eval(h.context)))


def test_shaping_removes_only_the_component_into_the_wall():
    """Wall force f_V = +10 N z (the wall is below): moving down-and-along keeps 'along'."""
    h = Harness()
    h.set(V=[0, 0, 0, 0.1, 0.0, -0.1], wrench=[0, 0, 0, 0, 0, 10.0])
    h.step(20)
    np.testing.assert_allclose(h.desired.translation() - X0.translation(),
                               [0.1 * 20 * DT, 0, 0], atol=1e-12)
    # Away from the wall is free.
    h2 = Harness()
    h2.set(V=[0, 0, 0, 0.0, 0.0, 0.1], wrench=[0, 0, 0, 0, 0, 10.0])
    h2.step(20)
    np.testing.assert_allclose(h2.desired.translation() - X0.translation(),
                               [0, 0, 0.1 * 20 * DT], atol=1e-12)


def test_desired_pose_stays_within_reach_of_the_arm():
    h = Harness(max_offset=0.05, max_angle_offset=0.3)
    h.set(V=[0.0, 0.5, 0.0, 0.2, 0.0, 0.0])  # the arm (X) does not follow
    h.step(2000)
    offset = h.desired.translation() - X0.translation()
    assert np.linalg.norm(offset) == pytest.approx(0.05, abs=1e-9)
    R = h.desired.rotation() @ X0.rotation().inverse()
    assert R.ToAngleAxis().angle() == pytest.approx(0.3, abs=1e-9)


def test_contact_stops_and_blocks_commands_into_it():
    h = Harness()
    h.set(V=[0, 0, 0, 0.0, 0.0, -0.1])
    h.step(100)  # moved 1 cm down; the arm lags: X is 5 mm above the desired pose
    X_contact = RigidTransform(X0.rotation(), X0.translation() + [0, 0, -0.005])
    h.set(X=X_contact, collision=[1, 0, 0, 1])  # the table pushes up
    h.step(1)
    assert h.desired.IsNearlyEqualTo(X_contact, 1e-12)  # stop: hold where the arm is
    h.step(50)
    assert h.desired.IsNearlyEqualTo(X_contact, 1e-12)  # the command into it is dropped
    h.set(collision=[0, 0, 0, 0])  # contact over, but the command still points into it
    h.step(50)
    assert h.desired.IsNearlyEqualTo(X_contact, 1e-12)
    h.set(V=[0, 0, 0, 0.05, 0.0, 0.1])  # away from the contact: released
    h.step(10)
    np.testing.assert_allclose(h.desired.translation() - X_contact.translation(),
                               [0.05 * 10 * DT, 0, 0.1 * 10 * DT], atol=1e-12)


def test_collision_retracts_along_the_contact_direction():
    h = Harness(retract_speed=0.05, retract_distance=0.02)
    h.set(V=[0, 0, 0, 0.1, 0, 0], collision=[2, 0.0, -1.0, 0.0])
    h.step(1000)  # 1 s at 5 cm/s, but only 2 cm allowed; user commands ignored
    offset = h.desired.translation() - X0.translation()
    np.testing.assert_allclose(offset, [0, -0.02, 0], atol=1e-3 * 0.05 + 1e-12)


def test_autodiff_and_linearize():
    s = DesiredPoseIntegrator()
    assert isinstance(s.ToAutoDiffXd(), DesiredPoseIntegrator_[AutoDiffXd])
    h = Harness()
    lin = Linearize(h.system, h.context,
                    input_port_index=h.system.get_input_port_V_WT_commanded().get_index(),
                    output_port_index=h.system.get_output_port_X_WT_desired().get_index())
    # The position part integrates the linear command: ∂p_d⁺/∂v = k·dt·I.
    np.testing.assert_allclose(lin.B()[4:7, 3:6], DT * np.eye(3), atol=1e-12)
    assert lin.time_period() == pytest.approx(DT)


def test_bad_params():
    with pytest.raises(ScenarioError, match="kernel.integrator.max_offset: expected a finite "
                                            "number > 0"):
        DesiredPoseIntegratorParams(max_offset=0.0).check("f.yaml", "kernel.integrator")


@pytest.mark.parametrize("release", [None, 0.0, 1.0])
def test_release_block_forgets_the_direction_a_past_contact_blocked(release):
    """After a contact, a command into it stays blocked — until release_block says the
    contact is resolved (the planner's lift after a valid grasp)."""
    s = DesiredPoseIntegrator()
    context = s.CreateDefaultContext()
    X = np.array([1.0, 0, 0, 0, 0.1, 0.2, 0.9])
    state = np.concatenate([X, [0.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # blocked: down
    context.SetDiscreteState(0, state)
    s.get_input_port_V_WT_commanded().FixValue(context, [0, 0, 0, 0, 0, 0.05])  # up: into it
    s.get_input_port_X_WT().FixValue(context, X)
    s.get_input_port_wall_wrench().FixValue(context, np.zeros(6))
    s.get_input_port_collision().FixValue(context, np.zeros(4))
    if release is not None:
        s.get_input_port_release_block().FixValue(context, [release])
    after = s.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()
    moved = after[6] - X[6]
    if release == 1.0:
        assert moved == pytest.approx(0.05 * 0.001) and np.all(after[10:13] == 0.0)
    else:
        assert moved == 0.0 and np.all(after[10:13] == [0.0, 0.0, -1.0])


def test_the_slow_zone_limits_the_speed_near_the_head():
    import dataclasses
    from assistive_drake.control.desired_pose_integrator import (
        desired_pose_initial_state, desired_pose_step, speed_limit_at)
    p = DesiredPoseIntegratorParams(speed_limit=0.25, slow_center=[1.0, 0.0, 1.0],
                                    slow_radius=0.3, slow_ramp=0.1, slow_speed=0.05)
    assert speed_limit_at(DesiredPoseIntegratorParams(), [1.0, 0.0, 1.0]) == 0.25
    assert speed_limit_at(p, [1.0, 0.0, 1.0]) == 0.05
    assert speed_limit_at(p, [0.7, 0.0, 1.0]) == pytest.approx(0.05)
    assert speed_limit_at(p, [0.65, 0.0, 1.0]) == pytest.approx(0.15)
    assert speed_limit_at(p, [0.5, 0.0, 1.0]) == 0.25
    # The law: a 0.2 m/s command inside the zone moves the desired pose 0.05 m/s.
    X = np.r_[1.0, 0.0, 0.0, 0.0, 0.9, 0.0, 1.0]
    state = desired_pose_initial_state(X)
    V = np.r_[0.0, 0.0, 0.0, -0.2, 0.0, 0.0]
    step = desired_pose_step(state, X, V, np.zeros(3), np.zeros(4), p)
    assert (step[4] - 0.9) / p.period == pytest.approx(-0.05)
    for change, fragment in (({"slow_center": [1.0, 0.0]}, "expected 3 numbers"),
                             ({"slow_speed": 0.3}, "expected at most speed_limit"),
                             ({"slow_ramp": 0.0}, "slow_ramp")):
        with pytest.raises(ScenarioError, match=fragment):
            dataclasses.replace(p, **change).check("f.yaml", "integrator")
