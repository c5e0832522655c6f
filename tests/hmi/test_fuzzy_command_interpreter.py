"""FuzzyCommandInterpreter: Mamdani inference, hand-computed centroids, monotone in offset."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from assistive_drake.hmi import FuzzyCommandInterpreter, FuzzyParams, VoiceCommand
from assistive_drake.hmi.fuzzy_command_interpreter import mamdani_displacement, trapezoid

# The centroid is integrated on 3001 points over 0.3 m (Δ = 1e-4 m) with the trapezoidal
# rule: exact for the linear pieces, O(Δ²) at the kinks, so 1e-6 m is ample.
TOL = 1e-6


def test_trapezoid():
    np.testing.assert_allclose(trapezoid([0, 0.5, 1, 2, 3, 3.5, 4], [0, 1, 2, 4]),
                               [0, 0.5, 1, 1, 0.5, 0.25, 0])
    assert trapezoid(0.0, [0, 0, 1, 2]) == 1.0  # left shoulder


def test_single_rule_full_strength_gives_the_triangle_centroid():
    """offset 0.02 is fully "small"; closer: small → small = triangle (0.01, 0.03, 0.06):
    centroid (a + b + c)/3."""
    p = FuzzyParams()
    assert mamdani_displacement(p, "closer", 0.02) == pytest.approx(0.1 / 3, abs=TOL)
    assert mamdani_displacement(p, "little_closer", 0.02) == pytest.approx(0.04 / 3, abs=TOL)


def test_two_clipped_rules_by_hand():
    """Two rules with disjoint output sets: each clipped set is a trapezoid whose area and
    centroid are computed by hand; the centroid of the union is the area-weighted mean.

    Output sets: A = tri(0, 0.02, 0.04), B = tri(0.10, 0.14, 0.18). Input: offset 0.1 is
    "near" = tri(0, 0, 0.2) with degree 0.5 and "far" = tri(0, 0.2, 0.2) with 0.5.
    Clipping a symmetric triangle (base w, height 1) at h leaves a symmetric trapezoid
    (bottom w, top w(1 − h), height h): area h(w + w(1 − h))/2 = w h (1 − h/2), centroid
    at the apex's abscissa.
    """
    p = FuzzyParams(offset_sets={"near": [0.0, 0.0, 0.0, 0.2], "far": [0.0, 0.2, 0.2, 0.2]},
                    position_sets={"a": [0.0, 0.02, 0.02, 0.04],
                                   "b": [0.10, 0.14, 0.14, 0.18]},
                    rules={"closer": {"near": "a", "far": "b"}}, universe=[0.0, 0.3])
    h = 0.5
    area_a, area_b = 0.04 * h * (1 - h / 2), 0.08 * h * (1 - h / 2)
    expected = (area_a * 0.02 + area_b * 0.14) / (area_a + area_b)
    assert mamdani_displacement(p, "closer", 0.1) == pytest.approx(expected, abs=TOL)
    # At 0.15: near 0.25, far 0.75 (unequal heights).
    area_a, area_b = 0.04 * 0.25 * (1 - 0.25 / 2), 0.08 * 0.75 * (1 - 0.75 / 2)
    expected = (area_a * 0.02 + area_b * 0.14) / (area_a + area_b)
    assert mamdani_displacement(p, "closer", 0.15) == pytest.approx(expected, abs=TOL)


def test_no_rule_fires():
    p = FuzzyParams(rules={"closer": {"small": "small"}})
    assert mamdani_displacement(p, "closer", 1.0) == 0.0
    assert mamdani_displacement(p, "away", 0.1) == 0.0


offsets = st.lists(st.floats(0.0, 0.8), min_size=2, max_size=2).map(sorted)


@settings(max_examples=100, deadline=None)
@given(offsets)
def test_monotone_in_the_offset(pair):
    """Closer / a little closer move farther when the object is farther; away moves less
    (the default rules); and "a little closer" never moves more than "closer"."""
    lo, hi = pair
    p = FuzzyParams()
    for command, sign in (("closer", 1), ("little_closer", 1), ("away", -1)):
        a, b = mamdani_displacement(p, command, lo), mamdani_displacement(p, command, hi)
        assert sign * (b - a) >= -1e-9, (command, lo, hi, a, b)
    assert (mamdani_displacement(p, "little_closer", hi)
            <= mamdani_displacement(p, "closer", hi) + 1e-12)


class Driver:
    def __init__(self, params=None):
        self.sys = FuzzyCommandInterpreter(params or FuzzyParams(dims=3))
        self.ctx = self.sys.CreateDefaultContext()

    def step(self, code, offset):
        self.sys.get_input_port_command().FixValue(self.ctx, [float(code)])
        self.sys.get_input_port_offset().FixValue(self.ctx, offset)
        self.ctx.SetDiscreteState(self.sys.EvalUniquePeriodicDiscreteUpdate(self.ctx))
        return (self.sys.get_output_port_velocity().Eval(self.ctx).copy(),
                self.sys.get_output_port_trigger().Eval(self.ctx)[0])


def test_ports():
    s = FuzzyCommandInterpreter()
    assert [s.get_input_port(i).get_name() for i in range(s.num_input_ports())] == [
        "command", "offset"]
    assert [s.get_output_port(i).get_name() for i in range(s.num_output_ports())] == [
        "velocity", "trigger"]


def test_move_closer_travels_the_defuzzified_distance_toward_the_object():
    d = Driver()
    offset = np.array([0.0, 0.3, 0.0])   # "large": closer → the "large" set's centroid
    s_expected = mamdani_displacement(d.sys.params, "closer", 0.3)
    travelled = np.zeros(3)
    v, _ = d.step(VoiceCommand.CLOSER, offset)
    travelled += v * 0.02
    np.testing.assert_allclose(v, [0, 0.05, 0])  # at the initial speed, toward the object
    for _ in range(200):
        v, _ = d.step(VoiceCommand.NONE, offset)
        travelled += v * 0.02
    np.testing.assert_allclose(travelled, [0, s_expected, 0], atol=1e-12)


def test_closer_never_passes_the_standoff_and_away_moves_away():
    d = Driver()
    offset = np.array([0.03, 0.0, 0.0])  # 3 cm away, standoff 2 cm: at most 1 cm
    np.testing.assert_allclose(d.sys.displacement(VoiceCommand.CLOSER, offset), [0.01, 0, 0])
    away = d.sys.displacement(VoiceCommand.AWAY, offset)
    assert away[0] < 0 and np.linalg.norm(away) == pytest.approx(
        mamdani_displacement(d.sys.params, "away", 0.03), abs=1e-15)


def test_faster_slower_stop_trigger():
    d = Driver()
    off = np.array([0.5, 0.0, 0.0])
    d.step(VoiceCommand.FASTER, off)
    d.step(VoiceCommand.NONE, off)
    v, _ = d.step(VoiceCommand.CLOSER, off)
    np.testing.assert_allclose(v, [0.075, 0, 0])
    d.step(VoiceCommand.SLOWER, off)
    v, _ = d.step(VoiceCommand.NONE, off)
    np.testing.assert_allclose(v, [0.05, 0, 0])
    v, _ = d.step(VoiceCommand.STOP, off)
    np.testing.assert_allclose(v, 0.0)
    _, trig = d.step(VoiceCommand.TRIGGER, off)
    assert trig == 1.0
    _, trig = d.step(VoiceCommand.TRIGGER, off)  # held: one pulse
    assert trig == 0.0
    for _ in range(10):
        d.step(VoiceCommand.NONE, off)
        d.step(VoiceCommand.FASTER, off)
    v, _ = d.step(VoiceCommand.CLOSER, off)
    assert np.linalg.norm(v) == pytest.approx(0.15)  # within the limits


@pytest.mark.parametrize("change,fragment", [
    (dict(offset_sets={"small": [0.2, 0.1, 0.3, 0.4]}), "trapezoid"),
    (dict(rules={"closer": {"tiny": "small"}}), "not defined"),
    (dict(rules={"hurry": {}}), "unknown command"),
    (dict(speed_limits=[0.0, 1.0]), "speed_limits"),
])
def test_bad_params(change, fragment):
    with pytest.raises(ValueError, match=fragment):
        FuzzyCommandInterpreter(FuzzyParams(**change))
