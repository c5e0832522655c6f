"""CollisionDetector: levels, hysteresis, direction, faults; no false alarm in free motion."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator

from assistive_drake.control import (ArmControlKernelParams, CollisionDetector,
                                     CollisionDetector_, CollisionDetectorParams,
                                     VelocityProfileSource)
from assistive_drake.validation import ScenarioError
from assistive_drake.typed_yaml import replace_nested

from kernel_fixtures import REST_Q, kernel_rig, rest_context, robot_plant

THRESHOLD = np.array([3.0, 3.0, 2.0, 2.0, 1.0, 0.5, 0.5])


@pytest.fixture(scope="module")
def plant():
    return robot_plant()


class Harness:
    def __init__(self, plant):
        self.system = CollisionDetector(plant, CollisionDetectorParams(
            contact_threshold=list(THRESHOLD), collision_factor=4.0, release_ratio=0.6))
        self.context = self.system.CreateDefaultContext()
        self.system.get_input_port_estimated_state().FixValue(self.context,
                                                              np.r_[REST_Q, np.zeros(7)])

    def step(self, tau):
        self.system.get_input_port_external_torque().FixValue(self.context, tau)
        self.context.SetDiscreteState(self.system.EvalUniquePeriodicDiscreteUpdate(self.context))
        return self.system.get_output_port_collision().Eval(self.context)


def test_ports(plant):
    d = CollisionDetector(plant)
    assert d.get_input_port_estimated_state().get_name() == "estimated_state"
    assert d.get_input_port_external_torque().get_name() == "external_torque"
    assert d.get_input_port_external_torque().size() == 7
    assert d.get_output_port_collision().get_name() == "collision"
    assert d.get_output_port_collision().size() == 4
    assert d.get_output_port_contact().get_name() == "contact"


def test_levels_with_hysteresis(plant):
    h = Harness(plant)
    unit = np.zeros(7)
    unit[3] = 1.0  # joint 4, threshold 2 N·m
    for tau, level in [(1.9, 0), (2.1, 1), (1.5, 1), (1.1, 0), (7.9, 1), (8.1, 2), (5.0, 2),
                       (4.7, 1), (1.3, 1), (1.19, 0)]:
        assert h.step(tau * unit)[0] == level, (tau, level)
    contact = h.system.get_output_port_contact().Eval(h.context)[0]
    assert contact == 0.0


def test_direction_is_the_estimated_external_force(plant):
    """τ_ext = Jᵀ F for a force F at the TCP: the direction is F/‖F‖."""
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, REST_Q)
    J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV,
                                          plant.GetFrameByName("tcp"), np.zeros(3),
                                          plant.world_frame(), plant.world_frame())
    force = np.array([3.0, -4.0, 12.0])
    h = Harness(plant)
    out = h.step(J.T @ np.r_[np.zeros(3), force])
    assert out[0] >= 1
    np.testing.assert_allclose(out[1:], force / np.linalg.norm(force), atol=1e-9)
    assert h.system.get_output_port_contact().Eval(h.context)[0] == 1.0


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_faulty_estimate_stops_the_arm(plant, bad):
    h = Harness(plant)
    tau = np.zeros(7)
    tau[1] = bad
    assert h.step(tau)[0] == 1  # stop, not retract: there is no trustworthy direction
    assert np.all(np.isfinite(h.system.get_output_port_collision().Eval(h.context)))


def test_autodiff(plant):
    assert isinstance(CollisionDetector(plant).ToAutoDiffXd(), CollisionDetector_[AutoDiffXd])


def test_bad_params(plant):
    with pytest.raises(ValueError, match="contact_threshold needs 7 values"):
        CollisionDetector(plant, CollisionDetectorParams(contact_threshold=[1.0, 2.0]))
    with pytest.raises(ScenarioError, match="release_ratio: expected a number in"):
        CollisionDetectorParams(release_ratio=1.5).check("f.yaml", "kernel.detector")


@pytest.mark.slow
def test_no_false_detection_in_free_motion_at_0_3_m_per_s():
    """10 s of back-and-forth TCP motion at 0.3 m/s along x, y and z, nothing touching."""
    params = replace_nested(ArmControlKernelParams(), {"integrator.speed_limit": 0.3})
    directions = [np.eye(3)[i] * s for i in (0, 1, 2) for s in (1.0, -1.0)]
    times, velocities = [], []
    t = 0.0
    while t < 10.0:
        for d in directions:
            times.append(t)
            velocities.append(np.r_[np.zeros(3), 0.3 * d])
            t += 0.4
    source = VelocityProfileSource(times, velocities, hold=0.4)
    diagram, sim_plant, kernel, logs = kernel_rig(params, command=source, log_period=0.002)
    ctx = rest_context(diagram, sim_plant)
    Simulator(diagram, ctx).AdvanceTo(10.0)
    level = logs["collision"].FindLog(ctx).data()[0]
    speed = np.linalg.norm(logs["velocity"].FindLog(ctx).data()[3:], axis=0)
    external = logs["external"].FindLog(ctx).data()
    assert speed.max() > 0.25  # it really moved at about 0.3 m/s
    ratio = np.abs(external).max(axis=1) / THRESHOLD
    assert not np.any(level > 0), f"false detection; peak |τ_ext|/threshold = {ratio}"
