"""EventLevelGovernor: object-proximity speed cap (UCF §4.3.2), levels B and C on sideways
motion into an object (UCF §4), suggestions (A), NaN objects, nearest object, AutoDiff,
hostile input, bad parameters."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff
from pydrake.common.yaml import yaml_load
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (ConstantVectorSource, Demultiplexer, Integrator,
                                        Linearize, Multiplexer)

from assistive_drake.control.event_level_governor import (
    EventLevelGovernor, EventLevelGovernor_, EventLevelParams, ProhibitedZoneParams,
    ProximitySpeedParams, RestrictedZoneParams, event_level_law)
from assistive_drake.typed_yaml import load_typed
from assistive_drake.validation import ScenarioError, check_schema

NAN = float("nan")
P_T = np.array([0.5, 0.0, 0.9])
# The hand turned 90° about world y: its approach axis (TCP z) is world +x.
Q_X = [math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0]
X_WT = np.r_[Q_X, P_T]
DEFAULT = EventLevelParams()
NO_CAP = dataclasses.replace(DEFAULT, proximity=ProximitySpeedParams(enabled=False))


def evaluate(objects, v, params=DEFAULT, pose=X_WT, omega=(0.0, 0.0, 0.0), suggestion=None):
    """(V_WT, event_level, speed_limit) of a governor over ``objects`` (a list of 3-vectors,
    world) for the command [ω; v]."""
    gov = EventLevelGovernor(len(objects), params)
    ctx = gov.CreateDefaultContext()
    gov.get_input_port_V_WT_commanded().FixValue(ctx, np.r_[omega, v])
    gov.get_input_port_X_WT().FixValue(ctx, np.asarray(pose, float))
    gov.get_input_port_p_WObjects().FixValue(ctx, np.concatenate(objects).astype(float))
    if suggestion is not None:
        gov.get_input_port_suggestion_active().FixValue(ctx, [suggestion])
    return (gov.get_output_port_V_WT().Eval(ctx), gov.get_output_port_event_level().Eval(ctx)[0],
            gov.get_output_port_speed_limit().Eval(ctx)[0])


def test_ports():
    gov = EventLevelGovernor(3)
    assert gov.n_objects == 3
    for port, name, size in [(gov.get_input_port_V_WT_commanded(), "V_WT_commanded", 6),
                             (gov.get_input_port_X_WT(), "X_WT", 7),
                             (gov.get_input_port_p_WObjects(), "p_WObjects", 9),
                             (gov.get_input_port_suggestion_active(), "suggestion_active", 1),
                             (gov.get_output_port_V_WT(), "V_WT", 6),
                             (gov.get_output_port_event_level(), "event_level", 1),
                             (gov.get_output_port_speed_limit(), "speed_limit", 1)]:
        assert (port.get_name(), port.size()) == (name, size)


def test_default_radii_are_the_bottle_and_the_hand():
    assert DEFAULT.prohibited.radius_m == pytest.approx(0.036 + 0.056)
    assert DEFAULT.restricted.radius_m == pytest.approx(0.092 + 0.25 * 0.2)
    assert DEFAULT.proximity.free_speed == 0.25


# --- object-proximity velocity reduction ---------------------------------------------------

AHEAD = [1.0, 0.0, 0.0]  # along the approach axis: the levels never act on it


@pytest.mark.parametrize("direction", [[1.0, 0.0, 0.0], [-0.6, 0.0, 0.8], [0.0, -1.0, 0.0]])
def test_speed_in_the_zone_is_the_configured_cap(direction):
    """Object 0.1 m ahead (inside radius_m = 0.142): a 0.2 m/s command in any direction (along
    the axis, away, sideways past it) leaves at exactly proximity.speed, same direction."""
    params = dataclasses.replace(DEFAULT, proximity=ProximitySpeedParams(speed=0.07))
    v = 0.2 * np.array(direction)
    V, level, cap = evaluate([P_T + 0.1 * np.array(AHEAD)], v, params, omega=[0.3, 0, 0])
    assert cap == pytest.approx(0.07)
    assert np.linalg.norm(V[3:]) == pytest.approx(0.07, rel=1e-12)
    np.testing.assert_allclose(V[3:], v * 0.07 / 0.2, rtol=1e-12)
    np.testing.assert_array_equal(V[:3], [0.3, 0, 0])  # rotation unaffected
    assert level == 2  # inside the restricted zone too (reported, not acting on this motion)


def test_untouched_outside_the_ramp_and_linear_within():
    v = np.array([0.2, 0.0, 0.0])
    V, level, cap = evaluate([P_T + [0.3, 0.0, 0.0]], v)  # beyond outer_radius_m 0.242
    np.testing.assert_array_equal(V, np.r_[0, 0, 0, v])
    assert (level, cap) == (0, 0.25)
    # Half way along the ramp (d = 0.192): c = 0.05 + (0.25 − 0.05)·0.5 = 0.15.
    V, level, cap = evaluate([P_T + [0.192, 0.0, 0.0]], v)
    assert cap == pytest.approx(0.15)
    np.testing.assert_allclose(V[3:], [0.15, 0, 0], rtol=1e-12)
    assert level == 0
    # Slow commands pass the ramp unchanged.
    V, _, _ = evaluate([P_T + [0.192, 0.0, 0.0]], [0.1, 0.0, 0.0])
    np.testing.assert_array_equal(V[3:], [0.1, 0, 0])


def test_ramp_is_continuous_at_both_radii():
    p = DEFAULT.proximity
    for d, expected in ((p.radius_m, p.speed), (p.outer_radius_m, p.free_speed)):
        for side in (-1e-9, 1e-9):
            _, _, cap = evaluate([P_T + [d + side, 0, 0]], [0.3, 0, 0])
            assert cap == pytest.approx(expected, abs=1e-7)


def test_proximity_disabled():
    V, _, cap = evaluate([P_T + [0.1, 0.0, 0.0]], [0.2, 0.0, 0.0], NO_CAP)
    np.testing.assert_array_equal(V[3:], [0.2, 0, 0])
    assert cap == 0.25


# --- levels B and C -------------------------------------------------------------------------

# 5 cm ahead and 3 cm to the side (+y): d = 0.058 m < r_C = 0.092.
NEAR = P_T + [0.05, 0.03, 0.0]
# 10 cm ahead and 6 cm to the side: d = 0.117 m, between r_C and r_B = 0.142.
MID = P_T + [0.10, 0.06, 0.0]


def test_prohibited_sideways_motion_is_removed_but_the_approach_passes():
    V, level, _ = evaluate([NEAR], [0.0, 0.04, 0.0])
    np.testing.assert_allclose(V[3:], [0, 0, 0], atol=1e-15)
    assert level == 3
    V, level, _ = evaluate([NEAR], [0.04, 0.0, 0.0])  # along the approach axis: enveloping
    np.testing.assert_array_equal(V[3:], [0.04, 0, 0])
    assert level == 3
    # A mixed command keeps its approach and tangential parts; only +y goes.
    V, _, _ = evaluate([NEAR], [0.03, 0.02, 0.01])
    np.testing.assert_allclose(V[3:], [0.03, 0.0, 0.01], atol=1e-15)


def test_prohibited_with_the_axis_not_along_a_world_axis():
    """Hand axis a = Rz(30°)·x; object 5 cm along a and 3 cm along the hand's lateral n:
    a command along n loses exactly that part, a command along a passes."""
    c, s = math.cos(math.pi / 12), math.sin(math.pi / 12)  # half-angles of 30°
    # Rz(30°)·Ry(90°): z → a = (cos30, sin30, 0).
    qz, qy = np.array([c, 0, 0, s]), np.array(Q_X)
    w1, v1, w2, v2 = qz[0], qz[1:], qy[0], qy[1:]
    q = np.r_[w1 * w2 - v1 @ v2, w1 * v2 + w2 * v1 + np.cross(v1, v2)]
    a = np.array([math.cos(math.pi / 6), math.sin(math.pi / 6), 0.0])
    n = np.array([-a[1], a[0], 0.0])
    obj = P_T + 0.05 * a + 0.03 * n
    V, level, _ = evaluate([obj], 0.04 * n + 0.01 * a, NO_CAP, pose=np.r_[q, P_T])
    np.testing.assert_allclose(V[3:], 0.01 * a, atol=1e-12)
    assert level == 3


@pytest.mark.parametrize("resistance", [0.3, 0.5, 0.0])
def test_restricted_sideways_motion_is_reduced_by_exactly_the_resistance(resistance):
    params = dataclasses.replace(NO_CAP, restricted=RestrictedZoneParams(resistance=resistance))
    V, level, _ = evaluate([MID], [0.01, 0.04, 0.02], params)
    np.testing.assert_allclose(V[3:], [0.01, 0.04 * (1 - resistance), 0.02], atol=1e-15)
    assert level == 2


def test_restricted_with_the_cap_on():
    """The default cap (0.05 m/s inside radius_m) applies after the resistance."""
    V, _, cap = evaluate([MID], [0.0, 0.04, 0.0])
    np.testing.assert_allclose(V[3:], [0.0, 0.02, 0.0], atol=1e-15)
    V, _, _ = evaluate([MID], [0.0, 0.2, 0.0])
    np.testing.assert_allclose(V[3:], [0.0, 0.05, 0.0], atol=1e-15)  # 0.1 → capped at 0.05
    assert cap == 0.05


@pytest.mark.parametrize("obj", [NEAR, MID])
@pytest.mark.parametrize("v", [[0.0, -0.04, 0.0], [-0.04, 0.0, 0.0], [0.0, 0.0, 0.04],
                               [-0.02, -0.02, 0.03]])
def test_motion_away_or_past_is_never_reduced(obj, v):
    V, level, _ = evaluate([obj], v)
    np.testing.assert_array_equal(V[3:], v)
    assert level in (2, 3)


def test_object_on_the_axis_has_no_sideways_direction():
    V, level, _ = evaluate([P_T + [0.05, 0, 0]], [0.0, 0.04, 0.0])
    np.testing.assert_array_equal(V[3:], [0, 0.04, 0])
    assert level == 3


def test_nan_object_is_ignored():
    # Object 0 would be prohibited, but a coordinate is NaN (or inf): unknown, ignored.
    for bad in (NAN, math.inf):
        V, level, cap = evaluate([np.r_[NEAR[:2], bad], P_T + [0.5, 0, 0]], [0.0, 0.2, 0.0])
        np.testing.assert_array_equal(V[3:], [0, 0.2, 0])
        assert (level, cap) == (0, 0.25)
    V, level, cap = evaluate([[NAN] * 3], [0.0, 0.2, 0.0])  # no known object at all
    np.testing.assert_array_equal(V[3:], [0, 0.2, 0])
    assert (level, cap) == (0, 0.25)


def test_nearest_of_three_governs():
    """A restricted object on +y, a prohibited one on −y, one far away; in any order the
    nearest (prohibited, −y) decides: +y moves away from it and passes, −y is removed."""
    toward_plus = P_T + [0.10, 0.06, 0.0]
    toward_minus = P_T + [0.05, -0.03, 0.0]
    far = P_T + [0.0, 0.0, 0.6]
    for objects in ([toward_plus, toward_minus, far], [far, toward_plus, toward_minus]):
        V, level, _ = evaluate(objects, [0.0, 0.04, 0.0], NO_CAP)
        np.testing.assert_array_equal(V[3:], [0, 0.04, 0])  # not halved by the +y one
        assert level == 3
        V, _, _ = evaluate(objects, [0.0, -0.04, 0.0], NO_CAP)
        np.testing.assert_allclose(V[3:], [0, 0, 0], atol=1e-15)
    law = event_level_law(np.r_[0, 0, 0, 0, 0.04, 0], X_WT,
                          np.concatenate([far, toward_plus, toward_minus]), None, NO_CAP)
    assert law.nearest == 2


# --- level A --------------------------------------------------------------------------------

def test_suggestion_gives_level_one_when_nothing_higher_holds():
    far = [P_T + [0.5, 0, 0]]
    assert evaluate(far, [0, 0, 0])[1] == 0  # unconnected
    assert evaluate(far, [0, 0, 0], suggestion=0.0)[1] == 0
    assert evaluate(far, [0, 0, 0], suggestion=1.0)[1] == 1
    assert evaluate(far, [0, 0, 0], suggestion=NAN)[1] == 0
    assert evaluate([MID], [0, 0, 0], suggestion=1.0)[1] == 2
    assert evaluate([NEAR], [0, 0, 0], suggestion=1.0)[1] == 3


# --- hostile input ----------------------------------------------------------------------------

@pytest.mark.parametrize("V", [[NAN, 0, 0, 0.01, 0, 0], [0, 0, 0, math.inf, 0, 0],
                               [0, 0, 0, 0, 0, -math.inf], [0, 0, 0, 5.0, 0, 0],
                               [10.0, 0, 0, 0.01, 0, 0]])
def test_non_finite_or_absurd_command_gives_zero(V):
    V_out, level, cap = evaluate([MID], V[3:], omega=V[:3])
    np.testing.assert_array_equal(V_out, np.zeros(6))
    assert (level, cap) == (2, 0.05)  # the zone is still reported


@pytest.mark.parametrize("pose", [np.r_[Q_X, NAN, 0, 0.9], np.r_[0, 0, 0, 0, P_T],
                                  np.r_[math.inf, 0, 0, 0, P_T]])
def test_non_finite_pose_gives_zero_and_level_three(pose):
    V, level, cap = evaluate([MID], [0.01, 0.0, 0.0], pose=pose)
    np.testing.assert_array_equal(V, np.zeros(6))
    assert (level, cap) == (3, 0.0)


finite = st.floats(-1.0, 1.0)


@settings(max_examples=300, deadline=None)
@given(v=st.lists(finite, min_size=3, max_size=3), q=st.lists(finite, min_size=4, max_size=4),
       offset=st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3))
def test_never_faster_never_more_toward_and_finite(v, q, offset):
    """For any command, orientation and object: the output is finite, never faster than the
    command or the cap, and its sideways-toward component never exceeds the command's."""
    if sum(c * c for c in q) < 1e-6:
        q = [1.0, 0.0, 0.0, 0.0]
    v = np.array(v)
    law = event_level_law(np.r_[0.1, 0, 0, v], np.r_[q, P_T], P_T + offset, None, DEFAULT)
    out = np.array(law.V_WT)
    assert np.all(np.isfinite(out)) and out[0] == 0.1
    assert np.linalg.norm(out[3:]) <= min(np.linalg.norm(v), law.speed_limit) * (1 + 1e-12)
    w, x, y, z = np.array(q) / np.linalg.norm(q)
    a = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    r = np.array(offset)
    lateral = r - (r @ a) * a
    if np.linalg.norm(lateral) > 1e-6:
        u = lateral / np.linalg.norm(lateral)
        assert out[3:] @ u <= max(v @ u, 0.0) + 1e-12
        if law.event_level == 3:
            assert out[3:] @ u <= 1e-12


# --- AutoDiff --------------------------------------------------------------------------------

def test_autodiff_matches_finite_differences_inside_the_ramp():
    """Object 0.17 m ahead and 0.05 m aside (d = 0.177: on the ramp, outside the levels);
    a 0.2 m/s command above the cap there: the capped output is non-linear in v."""
    gov = EventLevelGovernor(1)
    assert isinstance(gov.ToAutoDiffXd(), EventLevelGovernor_[AutoDiffXd])
    obj = P_T + [0.17, 0.05, 0.0]
    V0 = np.array([0.1, -0.2, 0.05, 0.12, 0.1, -0.11])
    ctx = gov.CreateDefaultContext()
    gov.get_input_port_V_WT_commanded().FixValue(ctx, V0)
    gov.get_input_port_X_WT().FixValue(ctx, X_WT)
    gov.get_input_port_p_WObjects().FixValue(ctx, obj)
    cap = gov.get_output_port_speed_limit().Eval(ctx)[0]
    assert DEFAULT.proximity.speed < cap < DEFAULT.proximity.free_speed
    assert np.linalg.norm(V0[3:]) > cap
    lin = Linearize(gov, ctx, input_port_index=gov.get_input_port_V_WT_commanded().get_index(),
                    output_port_index=gov.get_output_port_V_WT().get_index())
    h = 1e-6
    fd = np.zeros((6, 6))
    for j in range(6):
        for sign in (1.0, -1.0):
            V = V0.copy()
            V[j] += sign * h
            gov.get_input_port_V_WT_commanded().FixValue(ctx, V)
            fd[:, j] += sign * gov.get_output_port_V_WT().Eval(ctx) / (2 * h)
    np.testing.assert_allclose(lin.D(), fd, atol=1e-8)
    assert not np.allclose(lin.D()[3:, 3:], np.eye(3))  # the cap acts
    np.testing.assert_allclose(lin.D()[:3, :3], np.eye(3))  # rotation passes


def test_autodiff_gradient_of_the_cap_wrt_the_hand_position():
    """∂c/∂p_T = −(v_free − v_near)/(R_p − r_p) · r/d on the ramp."""
    gov = EventLevelGovernor(1).ToAutoDiffXd()
    ctx = gov.CreateDefaultContext()
    obj = P_T + [0.17, 0.05, 0.0]
    gov.get_input_port_V_WT_commanded().FixValue(ctx, constant(np.zeros(6)))
    gov.get_input_port_X_WT().FixValue(
        ctx, np.r_[constant(Q_X), InitializeAutoDiff(P_T).ravel()])
    gov.get_input_port_p_WObjects().FixValue(ctx, constant(obj))
    grad = ExtractGradient(gov.get_output_port_speed_limit().Eval(ctx))
    r = obj - P_T
    p = DEFAULT.proximity
    expected = -(p.free_speed - p.speed) / (p.outer_radius_m - p.radius_m) * r / np.linalg.norm(r)
    np.testing.assert_allclose(grad.ravel(), expected, rtol=1e-12)


def constant(values):
    """AutoDiffXd entries with 3 zero derivatives."""
    return np.array([AutoDiffXd(x, np.zeros(3)) for x in values])


# --- closed loop ----------------------------------------------------------------------------

def test_closed_loop_sideways_push_stops_at_the_prohibited_radius():
    """The TCP (integrated from V_WT) pushed sideways toward an object 5 cm ahead slows in the
    restricted zone and stops where the prohibited zone begins."""
    builder = DiagramBuilder()
    obj = P_T + [0.05, 0.15, 0.0]
    gov = builder.AddSystem(EventLevelGovernor(1, NO_CAP))
    command = builder.AddSystem(ConstantVectorSource(np.r_[0, 0, 0, 0, 0.05, 0]))
    objects = builder.AddSystem(ConstantVectorSource(obj))
    quaternion = builder.AddSystem(ConstantVectorSource(np.array(Q_X)))
    position = builder.AddSystem(Integrator(3))
    pose = builder.AddSystem(Multiplexer([4, 3]))
    split = builder.AddSystem(Demultiplexer([3, 3]))
    builder.Connect(command.get_output_port(), gov.get_input_port_V_WT_commanded())
    builder.Connect(objects.get_output_port(), gov.get_input_port_p_WObjects())
    builder.Connect(quaternion.get_output_port(), pose.get_input_port(0))
    builder.Connect(position.get_output_port(), pose.get_input_port(1))
    builder.Connect(pose.get_output_port(), gov.get_input_port_X_WT())
    builder.Connect(gov.get_output_port_V_WT(), split.get_input_port())
    builder.Connect(split.get_output_port(1), position.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    position.set_integral_value(position.GetMyContextFromRoot(context), P_T)
    simulator.AdvanceTo(4.0)  # 0.2 m at 0.05 m/s if nothing resisted
    p = position.get_output_port().Eval(position.GetMyContextFromRoot(context))
    d = np.linalg.norm(obj - p)
    assert d == pytest.approx(DEFAULT.prohibited.radius_m, abs=1e-4)
    # Stopped with the object still sqrt(r_C² − 0.05²) = 7.7 cm to the side (0.2 m commanded).
    assert 0.15 - (p[1] - P_T[1]) == pytest.approx(math.sqrt(0.092 ** 2 - 0.05 ** 2), abs=1e-4)
    np.testing.assert_allclose(p[[0, 2]], P_T[[0, 2]], atol=1e-12)


# --- parameters -------------------------------------------------------------------------------

def test_params_load_from_yaml():
    text = """
proximity: {enabled: false, speed: 0.04}
restricted: {resistance: 0.25}
prohibited: {radius_m: 0.08}
"""
    check_schema(EventLevelParams, yaml_load(data=text), "f.yaml", "governor")
    p = load_typed(EventLevelParams, yaml_load(data=text))
    assert p.proximity == ProximitySpeedParams(enabled=False, speed=0.04)
    assert p.restricted == RestrictedZoneParams(resistance=0.25)
    assert p.prohibited == ProhibitedZoneParams(radius_m=0.08)
    p.check("f.yaml", "governor")
    with pytest.raises(ScenarioError, match=r"governor\.restricted\.resistence: unknown key"):
        check_schema(EventLevelParams, yaml_load(data="restricted: {resistence: 1}"),
                     "f.yaml", "governor")


@pytest.mark.parametrize("params,message", [
    (EventLevelParams(restricted=RestrictedZoneParams(resistance=2)),
     "params.restricted.resistance: expected a finite number >= 0 and <= 1, got 2"),
    (EventLevelParams(prohibited=ProhibitedZoneParams(radius_m=0.142)),
     "params.prohibited.radius_m: expected less than restricted.radius_m (0.142), got 0.142"),
    (EventLevelParams(prohibited=ProhibitedZoneParams(radius_m=-0.01)),
     "params.prohibited.radius_m: expected a finite number >= 0, got -0.01"),
    (EventLevelParams(restricted=RestrictedZoneParams(radius_m=NAN)),
     "params.restricted.radius_m: expected a finite number > 0, got nan"),
    (EventLevelParams(proximity=ProximitySpeedParams(outer_radius_m=0.1)),
     "params.proximity.outer_radius_m: expected more than radius_m (0.142), got 0.1"),
    (EventLevelParams(proximity=ProximitySpeedParams(speed=0.3)),
     "params.proximity.speed: expected at most free_speed (0.25), got 0.3"),
    (EventLevelParams(proximity=ProximitySpeedParams(speed=0.0)),
     "params.proximity.speed: expected a finite number > 0, got 0.0"),
    (EventLevelParams(proximity=ProximitySpeedParams(enabled="yes")),
     "params.proximity.enabled: expected true or false, got 'yes'"),
    (EventLevelParams(max_command=-1.0),
     "params.max_command: expected a finite number > 0, got -1.0"),
])
def test_bad_params(params, message):
    with pytest.raises(ScenarioError) as info:
        EventLevelGovernor(1, params)
    assert str(info.value) == f"EventLevelGovernor: {message}"
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("n", [0, -1, 1.5, True])
def test_bad_object_count(n):
    with pytest.raises(ScenarioError, match=r"^EventLevelGovernor: n_objects: expected an "
                                            r"integer >= 1, got"):
        EventLevelGovernor(n)
