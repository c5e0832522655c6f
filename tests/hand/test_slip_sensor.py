"""SlipSensor: object velocity relative to the pad along gravity, dead zone, dropouts, noise."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant

from assistive_drake.hand import SlipSensor, SlipSensorParams
from assistive_drake.robot_plant import make_parser

QUIET = SlipSensorParams(noise_std=0.0)


@pytest.fixture(scope="module")
def rig():
    """gripper2 welded as in the slip rig (approach along +x, fingers along y), a free bottle."""
    plant = MultibodyPlant(time_step=0.0)
    parser = make_parser(plant)
    (gripper,) = parser.AddModels(url="package://assistive_drake/gripper2.sdf")
    (bottle,) = parser.AddModels(url="package://assistive_drake/bottle.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("mount", gripper),
                     RigidTransform(RotationMatrix.MakeYRotation(np.pi / 2), [-0.09, 0, 0.85]))
    plant.Finalize()
    return plant, gripper, plant.GetBodyByName("bottle_link")


def sensor_and_context(rig, params=QUIET, seed=0, touching=True):
    plant, gripper, bottle = rig
    sensor = SlipSensor(plant, bottle, gripper, params, seed=seed)
    ctx = sensor.CreateDefaultContext()
    sensor.get_input_port_generalized_contact_forces().FixValue(
        ctx, [-1.0, -1.0] if touching else [0.0, 0.0])
    return sensor, ctx


def set_motion(rig, sensor, ctx, v_bottle=(0, 0, 0), w_bottle=(0, 0, 0), v_finger=0.0,
               bottle_xyz=(0.0, 0.0, 0.75)):
    """Feeds the sensor the plant's body poses and velocities for a given motion."""
    plant, gripper, bottle = rig
    pc = plant.CreateDefaultContext()
    plant.SetFreeBodyPose(pc, bottle, RigidTransform(bottle_xyz))
    plant.SetFreeBodySpatialVelocity(
        pc, bottle, SpatialVelocity(np.array(w_bottle, float), np.array(v_bottle, float)))
    plant.GetJointByName("left_finger_slide", gripper).set_translation_rate(pc, v_finger)
    sensor.get_input_port_body_poses().FixValue(
        ctx, AbstractValue.Make(plant.get_body_poses_output_port().Eval(pc)))
    sensor.get_input_port_body_spatial_velocities().FixValue(
        ctx, AbstractValue.Make(plant.get_body_spatial_velocities_output_port().Eval(pc)))
    return plant, pc


def read(sensor, ctx, t=0.0):
    ctx.SetTime(t)
    values = sensor.EvalUniquePeriodicDiscreteUpdate(ctx)
    for i in range(values.num_groups()):
        ctx.get_mutable_discrete_state(i).SetFromVector(values.get_vector(i).CopyToVector())
    return (sensor.get_output_port_slip_velocity().Eval(ctx)[0],
            sensor.get_output_port_true_slip_velocity().Eval(ctx)[0])


def test_ports(rig):
    sensor, _ = sensor_and_context(rig)
    assert [sensor.get_input_port(i).get_name() for i in range(sensor.num_input_ports())] == [
        "body_poses", "body_spatial_velocities", "generalized_contact_forces"]
    assert sensor.get_input_port_generalized_contact_forces().size() == 2
    assert sensor.get_output_port_slip_velocity().get_name() == "slip_velocity"
    assert sensor.get_output_port_true_slip_velocity().size() == 1
    assert not sensor.HasAnyDirectFeedthrough()


@pytest.mark.parametrize("v_bottle,v_finger,expected", [
    ((0, 0, -0.01), 0.0, 0.01),     # bottle sliding down out of the grasp: positive
    ((0, 0, 0.004), 0.0, -0.004),   # pushed up
    ((0.02, 0.01, 0), 0.0, 0.0),    # horizontal motion is not slip along gravity
    ((0, 0, -0.01), 0.03, 0.01),    # the finger closing (horizontally) changes nothing
])
def test_translation_by_hand(rig, v_bottle, v_finger, expected):
    sensor, ctx = sensor_and_context(rig)
    set_motion(rig, sensor, ctx, v_bottle=v_bottle, v_finger=v_finger)
    measured, true = read(sensor, ctx)
    assert true == pytest.approx(expected, abs=1e-12)
    d = QUIET.deadband
    assert measured == pytest.approx(math.copysign(max(abs(expected) - d, 0.0), expected),
                                     abs=1e-12)


def test_rotation_moves_the_material_point_under_the_pad(rig):
    sensor, ctx = sensor_and_context(rig)
    w = np.array([0.3, 0.0, 0.0])  # about world x: the pad side (y = +0.036) goes up
    plant, pc = set_motion(rig, sensor, ctx, w_bottle=w)
    p_WP = plant.GetFrameByName("left_pad").CalcPoseInWorld(pc).translation()
    p_WO = np.array([0.0, 0.0, 0.75])
    expected = -np.cross(w, p_WP - p_WO)[2]  # along gravity (down)
    assert p_WP[1] > 0.03 and expected < 0
    assert read(sensor, ctx)[1] == pytest.approx(expected, rel=1e-12)


def test_dead_zone_and_no_contact(rig):
    sensor, ctx = sensor_and_context(rig)
    set_motion(rig, sensor, ctx, v_bottle=(0, 0, -0.9 * QUIET.deadband))
    assert read(sensor, ctx) == (0.0, pytest.approx(0.9 * QUIET.deadband))
    sensor, ctx = sensor_and_context(rig, touching=False)
    set_motion(rig, sensor, ctx, v_bottle=(0, 0, -0.05))
    measured, true = read(sensor, ctx)
    assert measured == 0.0 and true == pytest.approx(0.05)  # nothing under the pad


def test_scheduled_dropouts_read_nan(rig):
    params = dataclasses.replace(QUIET, dropout_windows=[[0.010, 0.015]])
    sensor, ctx = sensor_and_context(rig, params)
    set_motion(rig, sensor, ctx, v_bottle=(0, 0, -0.01))
    readings = [read(sensor, ctx, k * 1e-3)[0] for k in range(20)]
    missing = [k for k, r in enumerate(readings) if math.isnan(r)]
    assert missing == [10, 11, 12, 13, 14]


def test_random_dropouts_last_their_duration(rig):
    params = dataclasses.replace(QUIET, dropout_rate=20.0, dropout_duration_s=0.005)
    sensor, ctx = sensor_and_context(rig, params, seed=3)
    set_motion(rig, sensor, ctx, v_bottle=(0, 0, -0.01))
    missing = np.array([math.isnan(read(sensor, ctx, k * 1e-3)[0]) for k in range(2000)])
    starts = np.flatnonzero(missing[1:] & ~missing[:-1]) + 1
    ends = np.flatnonzero(~missing[1:] & missing[:-1]) + 1
    lengths = ends[:len(starts)] - starts[:len(ends)]
    assert 20 <= len(starts) <= 60  # about 2 s × 20 /s, some merge
    assert np.all(lengths % 5 == 0) and np.all(lengths >= 5)  # 5 ms each (runs may chain)


def test_noise_is_seeded_and_reproducible(rig):
    params = dataclasses.replace(SlipSensorParams(), noise_std=1e-3, deadband=0.0)

    def sequence(seed):
        sensor, ctx = sensor_and_context(rig, params, seed=seed)
        set_motion(rig, sensor, ctx)
        return np.array([read(sensor, ctx, k * 1e-3)[0] for k in range(400)])

    a, b, c = sequence(1), sequence(1), sequence(2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.std(a) == pytest.approx(1e-3, rel=0.15) and abs(np.mean(a)) < 2e-4


def test_bad_parameters(rig):
    plant, gripper, bottle = rig
    for bad, match in ((dict(deadband=-1e-3), "deadband"), (dict(noise_std=math.nan), "noise"),
                       (dict(period=0.0), "period"), (dict(finger_frame="thumb"), "thumb")):
        with pytest.raises(ValueError, match=match):
            SlipSensor(plant, bottle, gripper, dataclasses.replace(QUIET, **bad))
    with pytest.raises(ValueError, match="seed"):
        SlipSensor(plant, bottle, gripper, QUIET, seed=-1)
