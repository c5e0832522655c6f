"""Linearisation: the period map of multi-group and multi-rate diagrams, a subsystem with its
inputs fixed, the errors, the pole table and map, and ``reach`` at rest against the control
kernel's own closed-loop linearisation."""

import dataclasses
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LinearSystem, Linearize
from scipy.optimize import linear_sum_assignment

from assistive_drake.analysis.linearization import (LinearizeError, find_subsystem,
                                                    hyperperiod, linearize, linearize_at)
from assistive_drake.analysis.pole_plots import format_pole_table, plot_poles, pole_modes
from assistive_drake.build import build_diagram
from assistive_drake.scenario_files import load_scenario

sys.path.insert(0, str(Path(__file__).parents[1] / "control"))
from kernel_fixtures import kernel_rig, live_robot_plant, rest_context  # noqa: E402


def _built(diagram):
    """What linearize_at needs of a BuiltDiagram."""
    return types.SimpleNamespace(diagram=diagram, create_context=diagram.CreateDefaultContext)


def _discrete(builder, name, A, B, C, period):
    A = np.atleast_2d(A)
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    C = np.asarray(C, dtype=float).reshape(-1, A.shape[0])
    D = np.zeros((C.shape[0], B.shape[1]))
    return builder.AddNamedSystem(name, LinearSystem(A, B, C, D, period))


A1 = np.array([[0.9, 0.1], [0.0, 0.8]])
B1 = np.array([[0.0], [1.0]])
C1 = np.array([[1.0, 0.0]])
A2, B2, C2 = np.array([[0.5]]), np.array([[0.2]]), np.array([[0.3]])


def _feedback_pair(period2=0.01):
    builder = DiagramBuilder()
    one = _discrete(builder, "one", A1, B1, C1, 0.01)
    two = _discrete(builder, "two", A2, B2, C2, period2)
    builder.Connect(one.get_output_port(), two.get_input_port())
    builder.Connect(two.get_output_port(), one.get_input_port())
    return builder.Build()


def test_closed_loop_of_two_discrete_systems_is_its_block_matrix():
    """Two groups: Drake's Linearize refuses the diagram; the period map is exact."""
    diagram = _feedback_pair()
    context = diagram.CreateDefaultContext()
    with pytest.raises((RuntimeError, SystemExit), match="is_discrete_system"):
        Linearize(diagram, context)  # (pydrake reports this failed condition as SystemExit)
    expected = np.block([[A1, B1 @ C2], [B2 @ C1, A2]])
    for method in ("autodiff", "fd"):
        result = linearize(diagram, context, method=method)
        assert result.period == 0.01 and result.discrete
        assert result.states == [("one", 2), ("two", 1)]
        np.testing.assert_allclose(result.A, expected, atol=1e-12 if method == "autodiff"
                                   else 1e-8)
    assert result.method == "finite-difference period map"
    assert linearize(diagram, context).method == "AutoDiffXd period map"


def test_multirate_map_is_over_the_common_period():
    assert hyperperiod([0.01, 0.02]) == pytest.approx(0.02)
    assert hyperperiod([0.001, 1 / 30]) == pytest.approx(0.1)
    assert hyperperiod([0.02, 0.005, 0.001]) == pytest.approx(0.02)
    builder = DiagramBuilder()
    _discrete(builder, "fast", A1, np.zeros((2, 0)), C1, 0.01)
    _discrete(builder, "slow", A2, np.zeros((1, 0)), C2, 0.02)
    diagram = builder.Build()
    result = linearize_at(_built(diagram))
    assert result.period == pytest.approx(0.02)
    assert any("common period 0.02 s" in note for note in result.notes)
    # Over 20 ms the 10 ms system steps twice, the 20 ms one once.
    np.testing.assert_allclose(result.A, np.block([[A1 @ A1, np.zeros((2, 1))],
                                                   [np.zeros((1, 2)), A2]]), atol=1e-12)


def test_what_drake_linearizes_goes_through_drake():
    builder = DiagramBuilder()
    _discrete(builder, "one", A1, np.zeros((2, 0)), C1, 0.01)
    diagram = builder.Build()
    result = linearize(diagram, diagram.CreateDefaultContext())
    assert result.method == "FirstOrderTaylorApproximation" and result.period == 0.01
    np.testing.assert_allclose(result.A, A1, atol=0)
    assert result.residual == 0.0


class _Gain(LeafSystem):
    """y = −k u, a Python system without AutoDiffXd support."""

    def __init__(self, k):
        super().__init__()
        self._k = k
        self.DeclareVectorInputPort("u", 1)
        self.DeclareVectorOutputPort(
            "y", 1, lambda c, out: out.SetAtIndex(0, -self._k * self.get_input_port().Eval(c)[0]))


class _Mode(LeafSystem):
    """A mode in abstract state, counted up every 10 ms; outputs it as a number."""

    def __init__(self):
        super().__init__()
        self.DeclareAbstractState(AbstractValue.Make(0))
        self.DeclareVectorOutputPort(
            "mode", 1,
            lambda c, out: out.SetAtIndex(0, float(c.get_abstract_state(0).get_value())))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=0.01, offset_sec=0.0,
                                                    update=self._step)

    def _step(self, context, state):
        state.get_mutable_abstract_state(0).set_value(context.get_abstract_state(0).get_value()
                                                      + 1)


def test_closed_loop_with_a_python_system_falls_back_to_finite_differences():
    """Continuous plant ẍ = −4x − 0.4ẋ + u under u = −k x from a non-AutoDiff system."""
    k = 5.0
    builder = DiagramBuilder()
    A, B, C = np.array([[0.0, 1.0], [-4.0, -0.4]]), np.array([[0.0], [1.0]]), np.eye(1, 2)
    plant = builder.AddNamedSystem("plant", LinearSystem(A, B, C, np.zeros((1, 1))))
    gain = builder.AddNamedSystem("gain", _Gain(k))
    builder.Connect(plant.get_output_port(), gain.get_input_port())
    builder.Connect(gain.get_output_port(), plant.get_input_port())
    built = _built(builder.Build())
    result = linearize_at(built)
    assert "gain does not support AutoDiffXd" in result.notes[0]
    assert result.method == "time derivatives by finite differences" and result.period == 0
    np.testing.assert_allclose(result.A, A - k * B @ C, atol=1e-7)
    (mode, _) = pole_modes(result.poles)
    w = np.sqrt(4.0 + k)
    assert mode.natural_frequency_hz == pytest.approx(w / (2 * np.pi), rel=1e-6)
    assert mode.damping_ratio == pytest.approx(0.4 / (2 * w), rel=1e-6)
    with pytest.raises(LinearizeError, match="gain does not support AutoDiffXd"):
        linearize_at(built, method="autodiff")


def test_a_system_that_cannot_be_linearised_is_named():
    builder = DiagramBuilder()
    mode = builder.AddNamedSystem("mode", _Mode())
    filt = _discrete(builder, "filter", A2, B2, C2, 0.01)
    builder.Connect(mode.get_output_port(), filt.get_input_port())
    built = _built(builder.Build())
    with pytest.raises(LinearizeError) as info:
        linearize_at(built, system="mode")
    assert str(info.value).startswith("mode cannot be linearised: mode does not support "
                                      "AutoDiffXd") and "\n" not in str(info.value)
    # The closed loop: the abstract mode is held, the filter's pole is what is left.
    result = linearize_at(built)
    assert any("abstract state of mode held" in note for note in result.notes)
    np.testing.assert_allclose(result.poles, [0.5], atol=1e-9)


def _nested():
    inner_builder = DiagramBuilder()
    a = _discrete(inner_builder, "a", A1, B1, C1, 0.01)
    b = _discrete(inner_builder, "b", A2, B2, C2, 0.01)
    inner_builder.Connect(a.get_output_port(), b.get_input_port())
    inner_builder.ExportInput(a.get_input_port(), "u")
    inner = inner_builder.Build()
    inner.set_name("inner")
    builder = DiagramBuilder()
    builder.AddSystem(inner)
    source = builder.AddNamedSystem("u", ConstantVectorSource([2.0]))
    builder.Connect(source.get_output_port(), inner.get_input_port(0))
    _discrete(builder, "a", A2, np.zeros((1, 0)), C2, 0.01)
    diagram = builder.Build()
    diagram.set_name("root")
    return diagram


def test_subsystems_are_found_at_any_depth_and_linearised_with_inputs_fixed():
    diagram = _nested()
    system, path = find_subsystem(diagram, "b")
    assert path == "inner/b" and system.get_name() == "b"
    with pytest.raises(LinearizeError, match=r"'a' is ambiguous in diagram 'root': inner/a, a"):
        find_subsystem(diagram, "a")
    with pytest.raises(LinearizeError) as info:
        find_subsystem(diagram, "zz")
    assert str(info.value) == ("no system named 'zz' in diagram 'root'; systems: inner, "
                               "inner/a, inner/b, u, a")
    built = _built(diagram)
    result = linearize_at(built, system="inner/a", at=0.05)
    assert result.name == "inner/a" and result.time == pytest.approx(0.05)
    np.testing.assert_allclose(result.A, A1, atol=1e-12)  # its input fixed, not a state
    # b's input is a's output, fixed at its value after 50 ms: b alone drifts toward
    # its equilibrium under it, and its A is its own.
    result = linearize_at(built, system="b", at=0.05)
    np.testing.assert_allclose(result.A, A2, atol=1e-12)
    inner = linearize_at(built, system="inner", at=0.05)
    np.testing.assert_allclose(inner.A, np.block([[A1, np.zeros((2, 1))], [B2 @ C1, A2]]),
                               atol=1e-12)


def test_pole_modes_table_and_map():
    w, zeta, dt = 2 * np.pi * 3.0, 0.2, 0.001
    s = -zeta * w + 1j * w * np.sqrt(1 - zeta**2)
    for poles, period in (([s, s.conjugate(), 0.0, -50.0], 0.0),
                          (np.exp(np.array([s, s.conjugate(), 0.0, -50.0]) * dt).tolist()
                           + [0.0], dt)):
        modes = pole_modes(poles, period)
        assert modes[0].integrator and not modes[0].stable  # s = 0 (z = 1)
        assert [m.natural_frequency_hz for m in modes[1:3]] == pytest.approx([3.0, 3.0])
        assert [m.damping_ratio for m in modes[1:3]] == pytest.approx([zeta, zeta])
        assert modes[1].s.imag < 0 < modes[2].s.imag  # a pair, side by side
        assert modes[3].natural_frequency_hz == pytest.approx(50 / (2 * np.pi))
        assert modes[3].damping_ratio == pytest.approx(1.0)
        assert all(m.stable for m in modes[1:])
        table = format_pole_table(modes, period).splitlines()
        assert len(table) == 2 + len(modes) and "integrator" in table[2]
        assert ("|z|" in table[0]) == (period > 0)
    dead_beat = modes[-1]  # z = 0: s = −∞
    assert dead_beat.z == 0 and np.isnan(dead_beat.natural_frequency_hz)
    assert "-inf" in table[-1]
    figure = plot_poles([0.5, 0.9 + 0.1j, 0.9 - 0.1j, 1.2, 1.0, 0.0], dt)
    z_plane, s_plane = figure.axes
    assert z_plane.get_title() == "z-plane (dt = 0.001 s)"
    lines = {line.get_label(): line for line in z_plane.get_lines()}
    assert list(lines) == ["unit circle", "stable", "integrator", "unstable"]
    assert sorted(lines["stable"].get_xdata()) == pytest.approx([0.0, 0.5, 0.9, 0.9])
    assert list(lines["unstable"].get_xdata()) == [1.2]
    # s = ln(z)/dt: the dead-beat pole has none.
    assert sum(len(line.get_xdata()) for line in s_plane.get_lines()[2:]) == 5


def _kernel_reference(params=None):
    """The kernel tests' closed loop (arm, hand welded, on the 1 ms plant with live output
    ports, + the fused kernel) at rest after its start, linearised their way: AutoDiffXd
    through the diagram's unique periodic discrete update. Returns (poles, A, diagram,
    context)."""
    diagram, plant, _, _ = kernel_rig(params, fused=True, plant=live_robot_plant(0.001))
    context = rest_context(diagram, plant)
    Simulator(diagram, context).AdvanceTo(0.002)  # initialised and started
    groups = [context.get_discrete_state(i).CopyToVector()
              for i in range(context.num_discrete_state_groups())]
    autodiff = diagram.ToAutoDiffXd()
    ad_context = autodiff.CreateDefaultContext()
    ad_context.SetTimeStateAndParametersFrom(context)
    x = InitializeAutoDiff(np.concatenate(groups)).ravel()
    start = 0
    for i, group in enumerate(groups):
        ad_context.SetDiscreteState(i, x[start:start + len(group)])
        start += len(group)
    update = autodiff.EvalUniquePeriodicDiscreteUpdate(ad_context)
    A = ExtractGradient(np.concatenate([update.get_vector(i).CopyToVector()
                                        for i in range(update.num_groups())]))
    return np.linalg.eigvals(A), A, diagram, context


def _match(reference, poles):
    """Pairs each reference pole with its own pole of ``poles`` (an assignment, so repeated
    poles count); returns (largest distance, the poles left over)."""
    cost = np.abs(reference[:, None] - poles[None, :])
    rows, cols = linear_sum_assignment(cost)
    return cost[rows, cols].max(), np.delete(poles, cols)


@pytest.mark.slow
def test_period_map_of_the_kernel_rig_is_the_kernel_tests_linearisation():
    poles, A, diagram, context = _kernel_reference()
    ours = linearize(diagram, context)
    assert ours.method == "AutoDiffXd period map"  # two groups: Linearize cannot
    np.testing.assert_allclose(ours.A, A, rtol=0, atol=1e-12)
    assert ours.residual < 1e-9  # at rest
    fd = linearize(diagram, context, method="fd")
    assert _match(poles, fd.poles)[0] < 1e-6
    # The observer's seven poles are 1 − K_O·h (K_O = 150/s, h = 1 ms).
    assert np.sum(np.abs(poles - (1 - 150.0 * 0.001)) < 1e-9) == 7


def _reach_at_rest():
    scenario = load_scenario("reach")
    scenario = dataclasses.replace(scenario, profile=[  # at rest: no commanded motion
        dataclasses.replace(segment, velocity=[0.0] * 3, angular_velocity=[0.0] * 3)
        for segment in scenario.profile])
    return scenario, build_diagram(scenario)


@pytest.mark.slow
def test_reach_at_rest_has_the_kernel_poles():
    """``linearize reach --at 0`` with the hand's joints locked (the kernel tests weld the
    hand to the arm): every pole of the kernel tests' closed loop, to 1e-6; the poles left
    are the locked hand's (one per locked state) and the contact force meter's (force, peak,
    pressure, peak pressure)."""
    scenario, built = _reach_at_rest()
    station = built.station
    plant = station.plant

    def lock_hand(root_context):
        plant_context = plant.GetMyMutableContextFromRoot(root_context)
        for index in plant.GetJointIndices(station.hand):
            joint = plant.get_joint(index)
            if joint.num_velocities():
                joint.Lock(plant_context)

    result = linearize_at(built, at=0.0, prepare=lock_hand)
    assert result.discrete and result.period == 0.001 and result.residual < 1e-9
    reference = _kernel_reference(scenario.drivers.arm.kernel)[0]
    distance, left = _match(reference, result.poles)
    assert distance < 1e-6
    hand_states = 2 * plant.num_velocities(station.hand)
    assert len(left) == len(result.poles) - len(reference) == hand_states + 4
    assert np.all(np.abs(left.imag) < 1e-9) and np.all((left.real > -1e-9)
                                                       & (left.real < 1 + 1e-9))
