"""Fault injection: the encoder and actuator fault systems, the ``faults:`` list in a
scenario file (one-line errors, exit 2), and the station wiring them between plant and
kernel."""

import dataclasses

import numpy as np
import pytest

from assistive_drake import load_scenario
from assistive_drake.cli import main
from assistive_drake.safety import ActuatorFaults, EncoderFaults, FaultConfig, check_faults
from assistive_drake.safety import CameraBlackout, HmiLinkFaults, TorqueSensorFaults
from assistive_drake.station import make_station
from assistive_drake.validation import ScenarioError


def _eval(system, port, value, t, held=None):
    context = system.CreateDefaultContext()
    context.SetTime(t)
    system.get_input_port(0).FixValue(context, value)
    if held is not None:
        context.SetDiscreteState(held)
    return system.GetOutputPort(port).Eval(context)


def _port_names(system):
    return ([system.get_input_port(i).get_name() for i in range(system.num_input_ports())],
            [system.get_output_port(i).get_name() for i in range(system.num_output_ports())])


def test_port_names_and_typed_accessors():
    """Each fault system's ports as its docstring's port block names them."""
    cases = [(EncoderFaults([], 2, 0.001), ["state"], ["encoder_state"]),
             (ActuatorFaults([], 2), ["commanded"], ["applied"]),
             (TorqueSensorFaults([], 2), ["applied"], ["measured"]),
             (HmiLinkFaults([], 2, 0.02), ["velocity", "trigger"],
              ["velocity", "trigger", "stale", "link_stats"]),
             (CameraBlackout([]), ["image"], ["image"])]
    for system, inputs, outputs in cases:
        assert _port_names(system) == (inputs, outputs), type(system).__name__
        for name in inputs:
            assert getattr(system, f"get_input_port_{name}")().get_name() == name
        for name in outputs:
            assert getattr(system, f"get_output_port_{name}")().get_name() == name
    assert TorqueSensorFaults.__doc__.count("- applied") == 1
    assert "- link_stats" in HmiLinkFaults.__doc__ and "- image" in CameraBlackout.__doc__


def test_torque_bias_adds_to_its_joint_while_active():
    system = TorqueSensorFaults([FaultConfig("torque_bias", joint=1, at=1.0, until=2.0,
                                             value=1.5)], 3)
    u = np.array([0.1, -0.2, 0.3])
    np.testing.assert_array_equal(_eval(system, "measured", u, 0.5), u)
    np.testing.assert_allclose(_eval(system, "measured", u, 1.5), [0.1, 1.3, 0.3])
    np.testing.assert_array_equal(_eval(system, "measured", u, 2.5), u)


def test_a_camera_blackout_is_black_and_the_same_size_only_while_active():
    from pydrake.systems.sensors import ImageRgba8U
    system = CameraBlackout([FaultConfig("camera_blackout", at=1.0, until=2.0)])
    image = ImageRgba8U(4, 3)
    image.mutable_data[:] = 200
    for t, black in ((0.5, False), (1.5, True), (2.5, False)):
        out = _eval(system, "image", image, t)
        assert (out.width(), out.height()) == (4, 3)
        rgb, alpha = out.data[:, :, :3], out.data[:, :, 3]
        assert np.all(rgb == 0) == black and np.all(rgb == 200) != black
        assert np.all(alpha == (255 if black else 200))


def test_encoder_freeze_and_offset():
    faults = [FaultConfig("encoder_freeze", joint=1, at=1.0, until=2.0),
              FaultConfig("encoder_freeze", joint=2, at=1.0, value=-1.5),
              FaultConfig("encoder_offset", joint=0, at=0.5, value=0.1)]
    system = EncoderFaults(faults, 3, 0.001)
    x = np.array([0.3, 0.4, 0.5, 1.0, 2.0, 3.0])
    np.testing.assert_array_equal(_eval(system, "encoder_state", x, 0.2), x)
    # While frozen: the held reading (what it read before `at`) or the given value, rate 0.
    out = _eval(system, "encoder_state", x, 1.5, held=[0.25, 0.0, 0.0])
    np.testing.assert_allclose(out, [0.4, 0.25, -1.5, 1.0, 0.0, 0.0])
    out = _eval(system, "encoder_state", x, 2.5, held=[0.25, 0.0, 0.0])  # joint 1 thawed
    np.testing.assert_allclose(out, [0.4, 0.4, -1.5, 1.0, 2.0, 0.0])


def test_the_frozen_value_is_the_last_reading_before_the_fault():
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Integrator, ConstantVectorSource
    builder = DiagramBuilder()
    ramp = builder.AddSystem(Integrator(2))  # q = t, q̇ = 0 (its input is [1, 0])
    one = builder.AddSystem(ConstantVectorSource([1.0, 0.0]))
    faults = builder.AddSystem(EncoderFaults([FaultConfig("encoder_freeze", 0, at=0.5)], 1,
                                             0.001))
    builder.Connect(one.get_output_port(), ramp.get_input_port())
    builder.Connect(ramp.get_output_port(), faults.get_input_port_state())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.8)
    context = faults.GetMyContextFromRoot(simulator.get_context())
    assert faults.get_output_port_encoder_state().Eval(context)[0] == pytest.approx(0.499,
                                                                                   abs=1e-9)


def test_actuator_limp_and_torque_loss():
    system = ActuatorFaults([FaultConfig("actuator_limp", joint=0, at=1.0),
                             FaultConfig("torque_loss", joint=2, at=1.0, value=0.25)], 3)
    u = np.array([2.0, -3.0, 4.0])
    np.testing.assert_array_equal(_eval(system, "applied", u, 0.5), u)
    np.testing.assert_allclose(_eval(system, "applied", u, 1.0), [0.0, -3.0, 3.0])


@pytest.mark.parametrize("fault, fragment", [
    (FaultConfig("encoder_melt", at=1.0), "faults[0].kind: expected one of"),
    (FaultConfig("encoder_offset", joint=0, at=1.0), "faults[0].value: encoder_offset needs a value"),
    (FaultConfig("torque_loss", joint=0, at=1.0, value=1.5), "faults[0].value: expected"),
    (FaultConfig("actuator_limp", joint=0, at=1.0, value=1.0), "actuator_limp takes no value"),
    (FaultConfig("actuator_limp", joint=0, at=2.0, until=1.0), "faults[0].until: expected"),
    (FaultConfig("actuator_limp", joint=-1, at=1.0), "faults[0].joint: expected a joint index"),
    (FaultConfig("actuator_limp", joint=True, at=1.0), "faults[0].joint: expected a joint index"),
    (FaultConfig("actuator_limp", joint=0, at=float("nan")), "faults[0].at: expected"),
    # An entry that does not say when or where is not a fault at t = 0 on joint 0.
    (FaultConfig("actuator_limp", joint=2), "faults[0].at: actuator_limp needs the time"),
    (FaultConfig("hmi_loss"), "faults[0].at: hmi_loss needs the time"),
    (FaultConfig("encoder_freeze", at=1.0), "faults[0].joint: encoder_freeze needs the arm joint"),
    (FaultConfig("torque_bias", at=1.0, value=1.0), "faults[0].joint: torque_bias needs"),
    (FaultConfig("hmi_loss", joint=1, at=1.0), "faults[0].joint: hmi_loss breaks no arm joint"),
])
def test_malformed_faults_are_one_line_errors(fault, fragment):
    with pytest.raises(ScenarioError) as info:
        check_faults([fault], "s.yaml")
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_a_joint_the_arm_does_not_have_is_refused_by_the_station():
    s = load_scenario("reach")
    s = dataclasses.replace(s, faults=[FaultConfig("actuator_limp", joint=7, at=1.0)])
    with pytest.raises(ScenarioError, match=r"faults\[0\]\.joint: expected 0\.\.6"):
        make_station(s)


def test_the_station_puts_the_faults_between_plant_and_kernel():
    s = dataclasses.replace(load_scenario("reach"), faults=[
        FaultConfig("encoder_freeze", joint=1, at=1.0),
        FaultConfig("actuator_limp", joint=3, at=2.0)])
    station = make_station(s)
    fed = {(system.get_name(), system.get_input_port(i).get_name()): source.get_name()
           for (system, i), (source, _) in station.diagram.connection_map().items()}
    assert fed[("arm_control_kernel", "estimated_state")] == "encoder_faults"
    assert fed[("actuator_faults", "commanded")] == "arm_control_kernel"
    assert fed[("encoder_faults", "state")] == station.plant.get_name()
    assert "arm.encoder_state" in station.output_names()
    clean = make_station(load_scenario("reach"))
    assert not clean.diagram.HasSubsystemNamed("encoder_faults")


def test_a_malformed_faults_file_exits_2(tmp_path, capsys):
    path = tmp_path / "bad.scenario.yaml"
    path.write_text("base: reach\nfaults:\n- {kind: encoder_freeze, joint: 1, at: -1.0}\n")
    assert main(["run", str(path), "--no-html", "--no-progress", "--duration", "0.1",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "faults[0].at: expected" in err[0]


def test_faults_are_a_context_parameter_another_context_may_set():
    """The fault matrix runs other faults of a family on one diagram: set_faults changes
    what one context applies, the constructor's faults stay the default of the others."""
    system = ActuatorFaults([FaultConfig("actuator_limp", joint=0, at=1.0)], 3)
    u = np.array([2.0, -3.0, 4.0])
    context = system.CreateDefaultContext()
    system.set_faults(context, [FaultConfig("torque_loss", joint=2, at=1.0, value=0.5),
                                FaultConfig("encoder_offset", joint=1, at=0.0, value=0.1)])
    assert [f.kind for f in system.faults(context)] == ["torque_loss"]  # its kinds only
    context.SetTime(1.5)
    system.get_input_port_commanded().FixValue(context, u)
    np.testing.assert_allclose(system.get_output_port_applied().Eval(context), [2.0, -3.0, 2.0])
    np.testing.assert_allclose(_eval(system, "applied", u, 1.5), [0.0, -3.0, 4.0])
    encoders = EncoderFaults([FaultConfig("encoder_offset", joint=0, at=1.0, value=0.1)], 2,
                             0.001)
    with pytest.raises(ValueError, match="built for 1 encoder faults, got 2"):
        encoders.set_faults(encoders.CreateDefaultContext(), [
            FaultConfig("encoder_offset", joint=0, at=1.0, value=0.1),
            FaultConfig("encoder_freeze", joint=1, at=1.0)])
