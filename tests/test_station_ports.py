"""The station's exported ports per ``drivers:`` choice, and one-line errors."""

import copy
import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from assistive_drake.drivers import ArmDriver, ControlKernelParams, HandDriver, HandHoldParams
from assistive_drake.drivers.arm import JointHoldParams
from assistive_drake.drivers.hand import HandCascadeParams
from assistive_drake.scenario import ScenarioError
from assistive_drake.station import make_station

PLANT_OUTPUTS = {"state", "body_poses", "body_spatial_velocities", "contact_results",
                 "query_object", "arm7.state", "hand5.state", "bottle.state",
                 "bottle.generalized_contact_forces"}


def _with_drivers(scenario, **roles):
    return dataclasses.replace(scenario, drivers=dataclasses.replace(scenario.drivers, **roles))


@pytest.fixture(scope="module")
def kernel_station(scene):
    return make_station(_with_drivers(
        scene, arm=ArmDriver(kernel=ControlKernelParams()),
        hand=HandDriver(cascade=HandCascadeParams())))


def _sizes(station, kind):
    d = station.diagram
    ports = [d.get_input_port(i) for i in range(d.num_input_ports())] if kind == "in" else \
        [d.get_output_port(i) for i in range(d.num_output_ports())]
    return {p.get_name(): p.size() for p in ports}


def test_hold_drivers_export_state_and_tcp(scene):
    station = make_station(scene)  # arm: hold, hand: hold
    outputs = _sizes(station, "out")
    assert PLANT_OUTPUTS <= set(outputs)
    assert {"arm.X_WT": 7, "arm.V_WT": 6, "arm.actuation": 7, "arm.state": 14,
            "hand.state": 30}.items() <= outputs.items()
    assert not any(name.startswith("arm.contact") for name in outputs)
    assert set(_sizes(station, "in")) == {"applied_spatial_force"}


def test_kernel_and_cascade_drivers_export_their_ports(kernel_station):
    outputs = _sizes(kernel_station, "out")
    assert {"arm.X_WT": 7, "arm.V_WT": 6, "arm.X_WT_desired": 7, "arm.contact": 1,
            "arm.collision": 4, "arm.external_torque": 7, "arm.wall_wrench": 6,
            "arm.rejected_inputs": 1, "arm.actuation": 7, "arm.state": 14,
            "hand.grasp_state": 1, "hand.state": 30, "hand.measured_torque": 15
            }.items() <= outputs.items()
    assert PLANT_OUTPUTS <= set(outputs)
    inputs = _sizes(kernel_station, "in")
    assert inputs["arm.V_WT_commanded"] == 6 and inputs["hand.command"] == 2
    # The hand and arm are driven: their raw actuation inputs are not exported.
    assert "arm7.actuation" not in inputs and "hand5.actuation" not in inputs


def test_undriven_actuated_instance_exports_its_actuation(scene):
    station = make_station(_with_drivers(scene, hand=None))
    assert "hand5.actuation" in _sizes(station, "in")
    assert _sizes(station, "in")["hand5.actuation"] == 15


def test_unknown_port_names_the_ports_that_exist(kernel_station):
    with pytest.raises(ScenarioError) as info:
        kernel_station.output("arm.X_WE")
    message = str(info.value)
    assert "\n" not in message
    assert "no output port 'arm.X_WE'" in message and "arm.X_WT" in message
    with pytest.raises(ScenarioError, match="no input port 'hand.comand'.*hand.command"):
        kernel_station.input("hand.comand")


def test_hand_without_arm_is_an_error(scene):
    with pytest.raises(ScenarioError, match="drivers.hand: a hand driver needs the arm"):
        make_station(_with_drivers(scene, arm=None))


def test_wrong_hold_size_is_an_error(scene):
    arm = ArmDriver(hold=JointHoldParams(damping=[1.0, 1.0]))
    with pytest.raises(ScenarioError, match="drivers.arm.hold.damping: expected 7 numbers"):
        make_station(_with_drivers(scene, arm=arm))


def test_too_stiff_hand_hold_is_refused(scene):
    hand = HandDriver(hold=HandHoldParams(stiffness=1e6))
    with pytest.raises(ScenarioError, match="drivers.hand.hold: gains .* too stiff"):
        make_station(_with_drivers(scene, hand=hand))


def test_hooks_run_before_finalize_and_build(scene):
    from pydrake.systems.primitives import ConstantVectorSource

    from assistive_drake.drivers import DriverPorts
    calls = []

    def pre_finalize(plant, parser):
        calls.append(("finalize", plant.is_finalized()))

    def pre_build(builder, station):
        calls.append(("build", station.plant.is_finalized()))
        source = builder.AddNamedSystem("extra", ConstantVectorSource([1.0, 2.0]))
        return DriverPorts(outputs={"extra.value": source.get_output_port()})

    station = make_station(scene, pre_finalize=pre_finalize, pre_build=pre_build)
    assert calls == [("finalize", False), ("build", True)]
    assert _sizes(station, "out")["extra.value"] == 2


@pytest.mark.parametrize("sampled", [True, False])
def test_the_kernel_reads_the_torque_of_the_step_that_just_ended(scene, sampled):
    """``arm.motor_torque`` (the observer's τ) at t_k is what the plant applied over
    [t_(k−1), t_k]: its sampled net actuation at t_k, or, with ports computed when read, the
    net actuation read at t_(k−1) (a one-step hold)."""
    config = copy.copy(scene.plant_config)
    config.use_sampled_output_ports = sampled
    station = make_station(_with_drivers(
        dataclasses.replace(scene, plant_config=config),
        arm=ArmDriver(kernel=ControlKernelParams()), hand=HandDriver(hold=HandHoldParams())))
    d = station.diagram
    context = d.CreateDefaultContext()
    station.set_default_parameters(station.plant.GetMyMutableContextFromRoot(context))
    for i in range(d.num_input_ports()):
        port = d.get_input_port(i)
        if not port.HasValue(context):
            port.FixValue(context, np.zeros(port.size()))
    d.GetInputPort("arm.V_WT_commanded").FixValue(context, [0, 0, 0, 0.05, 0, 0])
    net, motor = d.GetOutputPort("arm7.net_actuation"), d.GetOutputPort("arm.motor_torque")
    read = []
    simulator = Simulator(d, context)
    simulator.set_monitor(lambda c: read.append((net.Eval(c).copy(), motor.Eval(c).copy())))
    simulator.AdvanceTo(0.05)
    nets, motors = (np.array(x) for x in zip(*read))
    assert np.ptp(nets[5:], axis=0).max() > 1e-3  # the torque changes step to step
    if sampled:
        np.testing.assert_array_equal(motors, nets)
    else:
        np.testing.assert_array_equal(motors[1:], nets[:-1])
        assert np.abs(motors[1:] - nets[1:]).max() > 1e-6
