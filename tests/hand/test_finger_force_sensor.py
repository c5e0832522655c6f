"""FingerForceSensor: the pad's normal force from the finger joint's contact force, biased."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from assistive_drake.hand import FingerForceSensor, FingerForceSensorParams
from assistive_drake.robot_plant import make_parser

QUIET = FingerForceSensorParams(noise_std_N=0.0)


@pytest.fixture(scope="module")
def gripper():
    plant = MultibodyPlant(time_step=0.001)
    (instance,) = make_parser(plant).AddModels(url="package://assistive_drake/gripper2.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("mount", instance))
    plant.Finalize()
    return plant, instance


def reading(sensor, tau_c, t=0.0):
    ctx = sensor.CreateDefaultContext()
    ctx.SetTime(t)
    sensor.get_input_port_generalized_contact_forces().FixValue(ctx, tau_c)
    ctx.SetDiscreteState(sensor.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0)
                         .CopyToVector())
    return sensor.get_output_port_measured_force().Eval(ctx)[0]


def test_ports(gripper):
    sensor = FingerForceSensor(*gripper, QUIET)
    assert sensor.get_input_port_generalized_contact_forces().get_name() == \
        "generalized_contact_forces"
    assert sensor.get_input_port_generalized_contact_forces().size() == 2
    assert sensor.get_output_port_measured_force().get_name() == "measured_force"
    assert sensor.get_output_port_measured_force().size() == 1
    assert not sensor.HasAnyDirectFeedthrough()


@pytest.mark.parametrize("joint,index", [("left_finger_slide", 0), ("right_finger_slide", 1)])
def test_reads_minus_the_joint_contact_force(gripper, joint, index):
    plant, instance = gripper
    sensor = FingerForceSensor(plant, instance, dataclasses.replace(QUIET, joint=joint))
    assert sensor.index == index
    tau = [-1.3, -2.2]  # the contact pushes both fingers open
    assert reading(sensor, tau) == pytest.approx(-tau[index])
    np.testing.assert_allclose(sensor.true_force(np.array([tau, tau])), [-tau[index]] * 2)


@pytest.mark.parametrize("bias,offset", [(0.2, 0.0), (-0.2, 0.0), (0.0, 0.05), (0.1, -0.02)])
def test_calibration_error(gripper, bias, offset):
    sensor = FingerForceSensor(*gripper, dataclasses.replace(QUIET, gain_bias=bias,
                                                             offset_N=offset))
    assert reading(sensor, [-2.0, -2.0]) == pytest.approx((1 + bias) * 2.0 + offset)


def test_noise_is_seeded(gripper):
    params = dataclasses.replace(QUIET, noise_std_N=0.01)
    a = [reading(FingerForceSensor(*gripper, params, seed=4), [-1.0, 0.0], k * 1e-3)
         for k in range(300)]
    b = [reading(FingerForceSensor(*gripper, params, seed=4), [-1.0, 0.0], k * 1e-3)
         for k in range(300)]
    c = [reading(FingerForceSensor(*gripper, params, seed=5), [-1.0, 0.0], k * 1e-3)
         for k in range(300)]
    assert a == b and a != c
    assert np.mean(a) == pytest.approx(1.0, abs=3e-3)
    assert np.std(a) == pytest.approx(0.01, rel=0.2)


def test_bad_parameters(gripper):
    for bad, match in ((dict(noise_std_N=-1.0), "noise_std_N"), (dict(period=0.0), "period"),
                       (dict(gain_bias=-1.0), "gain_bias"), (dict(offset_N=math.inf), "offset"),
                       (dict(joint="wrist"), "wrist")):
        with pytest.raises(ValueError, match=match):
            FingerForceSensor(*gripper, dataclasses.replace(QUIET, **bad))
