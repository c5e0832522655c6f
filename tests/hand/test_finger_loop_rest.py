"""The hand starts powered: the finger loop at rest holding the open posture against gravity,
so the arm's momentum observer reads no start-up torque (it read 1.2 N·m on the shoulder
when the fingers started unpowered and fell)."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from assistive_drake.drivers import ArmDriver, ControlKernelParams, HandDriver
from assistive_drake.drivers.hand import HandCascadeParams
from assistive_drake.hand.finger_loop_rest import finger_loop_rest
from assistive_drake.hand import FingerPdCascadeParams, FingerTorqueSensorParams
from assistive_drake.station import make_station


def _station(scene, cascade=None):
    drivers = dataclasses.replace(scene.drivers, arm=ArmDriver(kernel=ControlKernelParams()),
                                  hand=HandDriver(cascade=cascade or HandCascadeParams()))
    return make_station(dataclasses.replace(scene, drivers=drivers))


@pytest.fixture(scope="module")
def station(scene):
    """Sensor noise off: at rest the fingers then do not move at all."""
    return _station(scene, HandCascadeParams(sensor=FingerTorqueSensorParams(noise_std=0.0)))


def _hand_joints(plant, hand):
    return [plant.get_joint(j) for j in plant.GetJointIndices(hand)
            if plant.get_joint(j).num_velocities() == 1]


def _kp(station):
    return station.system("hand_driver")._kp


def test_the_default_posture_is_the_rest_that_carries_the_fingers_weight(station):
    plant, hand = station.plant, station.hand
    context = plant.CreateDefaultContext()
    q = plant.GetPositions(context, hand)
    v_index = [j.velocity_start() for j in _hand_joints(plant, hand)]
    tau_g = plant.CalcGravityGeneralizedForces(context)[v_index]
    drive = (1.0 + HandCascadeParams().cascade.k_t) * _kp(station) * (0.0 - q)
    lower = np.array([j.position_lower_limits()[0] for j in _hand_joints(plant, hand)])
    free = q > lower + 1e-12
    np.testing.assert_allclose((drive + tau_g)[free], 0.0, atol=1e-12)
    assert np.abs(q).max() > 0.01  # the abduction joints sag ≈ 0.05 rad in this pose
    np.testing.assert_array_equal(station.system("finger_joint_drive")
                                  .CreateDefaultContext().get_discrete_state_vector()
                                  .CopyToVector(), drive)


def _start(station, context, powered: bool):
    """The station's default context (powered), or the old start: hand at q_fd = 0 with
    every loop state zero (unpowered)."""
    d = station.diagram
    for i in range(d.num_input_ports()):
        port = d.get_input_port(i)
        if not port.HasValue(context):
            port.FixValue(context, np.zeros(port.size()))
    if not powered:
        plant = station.plant
        plant.SetPositions(plant.GetMyMutableContextFromRoot(context), station.hand,
                           np.zeros(plant.num_positions(station.hand)))
        for name in ("finger_pd_cascade", "finger_joint_drive"):
            system = station.system(name)
            sub = system.GetMyMutableContextFromRoot(context)
            sub.SetDiscreteState(np.zeros(sub.get_discrete_state_vector().size()))


@pytest.mark.parametrize("powered", [True, False])
def test_the_observer_reads_no_start_up_torque(station, powered):
    """30 ms at rest, no command: |r| < 0.01 N·m and the fingers stay put (< 1 mrad/s) when
    powered; the unpowered start (what the hand did before) gives the transient this
    removes."""
    d = station.diagram
    context = d.CreateDefaultContext()
    station.set_default_parameters(station.plant.GetMyMutableContextFromRoot(context))
    _start(station, context, powered)
    r, v = d.GetOutputPort("arm.external_torque"), d.GetOutputPort("hand5.state")
    n = station.plant.num_velocities(station.hand)
    peaks = []
    simulator = Simulator(d, context)
    simulator.set_monitor(lambda c: peaks.append((np.abs(r.Eval(c)).max(),
                                                  np.abs(v.Eval(c)[-n:]).max())))
    simulator.AdvanceTo(0.03)
    r_max, v_max = np.max(peaks, axis=0)
    if powered:
        assert r_max < 0.01 and v_max < 1e-3, (r_max, v_max)
    else:
        assert r_max > 0.5 and v_max > 0.3, (r_max, v_max)


def test_bad_rest_inputs_get_one_line_errors(station):
    plant, hand = station.plant, station.hand
    n = len(_hand_joints(plant, hand))
    context = plant.CreateDefaultContext()
    with pytest.raises(ValueError, match="15 hand joints, got 3 K_P"):
        finger_loop_rest(plant, context, hand, [1.0] * 3, 0.25, np.zeros(n), np.ones(n))
    with pytest.raises(ValueError, match=r"joint \w+_abduction needs 0\.06\d+ N·m to hold its posture, over its effort limit 0\.01 N·m"):
        finger_loop_rest(plant, context, hand, _kp(station), 0.25, np.zeros(n),
                         np.full(n, 0.01))


def test_fingers_too_weak_for_their_weight_rest_on_their_limits(scene):
    """K_P = 1e-6 N·m/rad on the abduction joints cannot carry them: they rest on the
    limit gravity pushes them to, not at a sag outside the joint's range."""
    weak = _station(scene, HandCascadeParams(cascade=FingerPdCascadeParams(
        kp=[1e-6, 0.5, 0.25])))
    plant, hand = weak.plant, weak.hand
    q = plant.GetPositions(plant.CreateDefaultContext(), hand)
    joints = _hand_joints(plant, hand)
    abduction = [i for i, j in enumerate(joints) if j.name().endswith("abduction")]
    np.testing.assert_array_equal(q[abduction],
                                  [joints[i].position_lower_limits()[0] for i in abduction])
