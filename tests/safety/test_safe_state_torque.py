"""SafeStateTorque: the kernel's torque until an actuator failure, then gravity (with the
failed joint at its posture) + soft hold + damping; the posture is the last one before the
fault."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from assistive_drake import load_scenario
from assistive_drake.control.robot_model import RobotModel
from assistive_drake.safety import (ACTUATOR_FAILURE, HEALTHY, SENSOR_FAILURE,
                                    SafeStateTorque)
from assistive_drake.robot_plant import make_robot_plant
from assistive_drake.station import make_station

K = [20.0, 20.0, 10.0, 10.0, 2.0, 2.0, 1.0]
D = [8.0, 8.0, 4.0, 4.0, 1.0, 1.0, 0.3]


@pytest.fixture(scope="module")
def robot_plant():
    return make_robot_plant(make_station(load_scenario("reach")), hand_joints=False,
                            payload_frame="tcp")


def test_ports(robot_plant):
    safe = SafeStateTorque(robot_plant, K, D, 0.001)
    assert [safe.get_input_port(i).get_name() for i in range(safe.num_input_ports())] == [
        "kernel_actuation", "estimated_state", "fault", "faulty_joint", "payload_kg"]
    assert safe.get_output_port().get_name() == "actuation"
    with pytest.raises(ValueError, match="damping must be 7 numbers"):
        SafeStateTorque(robot_plant, K, D[:3], 0.001)


def test_the_kernel_passes_until_an_actuator_fails_then_the_safe_law(robot_plant):
    safe = SafeStateTorque(robot_plant, K, D, 0.001)
    context = safe.CreateDefaultContext()
    rng = np.random.default_rng(3)
    kernel = rng.normal(size=7)
    x_before = np.r_[rng.uniform(-1, 1, 7), rng.normal(size=7)]
    safe.get_input_port_kernel_actuation().FixValue(context, kernel)
    safe.get_input_port_estimated_state().FixValue(context, x_before)
    safe.get_input_port_faulty_joint().FixValue(context, [3.0])
    safe.get_input_port_payload_kg().FixValue(context, [0.6])
    for code in (HEALTHY, SENSOR_FAILURE):
        safe.get_input_port_fault().FixValue(context, [float(code)])
        np.testing.assert_array_equal(safe.get_output_port().Eval(context), kernel)
    # The posture is sampled while the arm is not broken...
    simulator = Simulator(safe, context)
    simulator.AdvanceTo(0.0105)
    # ... then the actuator fails and the arm moves on: the posture stays.
    safe.get_input_port_fault().FixValue(context, [float(ACTUATOR_FAILURE)])
    x = np.r_[rng.uniform(-1, 1, 7), rng.normal(size=7)]
    safe.get_input_port_estimated_state().FixValue(context, x)
    simulator.AdvanceTo(0.0205)
    np.testing.assert_array_equal(context.get_discrete_state_vector().value(), x_before[:7])
    robot = RobotModel(robot_plant, float)
    robot.set_payload_mass(0.6)
    q_bar = x[:7].copy()
    q_bar[3] = x_before[3]
    robot.set_state(np.r_[q_bar, x[7:]])
    tau = robot.gravity() + np.array(K) * (x_before[:7] - x[:7]) - np.array(D) * x[7:]
    np.testing.assert_allclose(safe.get_output_port().Eval(context), robot.Bt @ tau,
                               rtol=0, atol=1e-12)
