"""MoveSuggestion (UCF-MANUS §4.2): the Fig. 16 case — a start where the straight path loses the
object, the FSM's single-axis suggestions, followed by a scripted kinematic follower, keep it in
view and reach the desired position; the programmed delay; no detection; the failure after
max_cycles (an unreachable goal, an oscillating follower); the configured group order; the
pixel projection against hand-computed numbers; bad parameters. All its memory is in the
context (a second simulation of the same system records the same suggestions)."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from assistive_drake.perception.camera import PinholeCamera, look_at_rotation
from assistive_drake.planner.move_suggestion import (AXES, MoveSuggestion,
                                                     MoveSuggestionParams, SuggestionState,
                                                     in_image, moved_camera, project_pixel)
from assistive_drake.pose import pose_vector
from assistive_drake.typed_yaml import load_typed
from assistive_drake.validation import ScenarioError, check_schema

P_OBJ = np.array([0.8, 0.0, 0.75])
P_DES = np.array([0.6, 0.0, 0.75])  # 0.2 m behind the object (world x forward, y left, z up)
X_TC = RigidTransform([0.0, -0.04, 0.0])  # the camera 4 cm above the TCP (TCP y is down)
#: The Fig. 16 start: low, to the right and back, the hand turned left to look at the object.
P_START = np.array([0.45, -0.25, 0.65])
YAW_START = math.atan2(0.25, 0.35)
SPEED, TURN = 0.1, math.radians(20.0)  # the follower's m/s, rad/s
PARAMS = MoveSuggestionParams()
TOL = PARAMS.position_tolerance


def tcp_pose(p, yaw) -> RigidTransform:
    """The TCP at p, its approach axis z horizontal at heading ``yaw``, its y down."""
    p = np.asarray(p, dtype=float)
    return RigidTransform(look_at_rotation(p, p + [math.cos(yaw), math.sin(yaw), 0.0]), p)


def camera_pose(X_WT) -> RigidTransform:
    return X_WT.multiply(X_TC)


def sees(X_WC, params=PARAMS) -> bool:
    """The object inside the image with the margin, projected by camera.py (not the system's
    projection)."""
    cam = PinholeCamera(params.width, params.height, math.radians(params.fov_y_deg), X_WC)
    return in_image(cam.project(P_OBJ), params.width, params.height, params.margin_px)


def follow(params=PARAMS, p0=P_START, yaw0=YAW_START, p_des=P_DES, yaw_desired=None,
           detected=lambda t: True, overshoot=1.0, T=80.0, system=None):
    """The system alone and a scripted follower, one period at a time: every period the poses
    are fixed on the inputs, the update runs, and the follower moves the TCP (and the camera
    with it, rigidly) along the suggested axis at SPEED / TURN. ``overshoot`` > 1: the
    follower goes on to ``overshoot`` times each suggested step (a user who overshoots).
    Returns (system, context, trace: one dict per period)."""
    ms = system if system is not None else MoveSuggestion(params)
    sim = Simulator(ms)
    ctx = sim.get_mutable_context()
    p, yaw = np.array(p0, dtype=float), float(yaw0)
    goal = None  # the overshooting follower's own goal: (axis, value)
    trace = []
    dt, k = params.period, 0
    while k * dt < T:
        t = k * dt
        X_WT = tcp_pose(p, yaw)
        X_WC = camera_pose(X_WT)
        ms.get_input_port_X_WT().FixValue(ctx, pose_vector(X_WT))
        ms.get_input_port_X_WC().FixValue(ctx, pose_vector(X_WC))
        ms.get_input_port_p_WObject().FixValue(ctx, P_OBJ if detected(t) else np.full(3, np.nan))
        ms.get_input_port_p_WDesired().FixValue(ctx, p_des)
        if yaw_desired is not None:
            ms.get_input_port_yaw_desired().FixValue(ctx, [yaw_desired])
        sim.AdvanceTo(t + 1e-6)  # the update at t
        axis, direction, state = ms.get_output_port_suggestion().Eval(ctx)
        trace.append(dict(t=t, p=p.copy(), yaw=yaw, sees=sees(X_WC, params), axis=int(axis),
                          direction=int(direction), state=int(state),
                          v=ms.get_output_port_suggested_velocity().Eval(ctx).copy(),
                          in_view=ms.get_output_port_in_view().Eval(ctx)[0]))
        if state in (SuggestionState.DONE, SuggestionState.FAILED):
            break
        a, d = int(axis), float(direction)
        if state == SuggestionState.SUGGESTING and overshoot > 1.0 and goal is None:
            step = ms.records(ctx)[-1].step
            goal = (a, (p[a] if a < 3 else yaw) + overshoot * step, d)
        if goal is not None:  # the overshooting follower: on to its own goal
            a, value, d = goal
            now = p[a] if a < 3 else yaw
            if d * (value - now) <= 0.0:
                goal = None
        elif state != SuggestionState.SUGGESTING:
            a = None
        if a is not None:
            if a < 3:
                p[a] += d * SPEED * dt
            else:
                yaw += d * TURN * dt
        k += 1
    return ms, ctx, trace


def suggestions(ms, ctx):
    return [r for r in ms.records(ctx) if r.state == "SUGGESTING"]


@pytest.fixture(scope="module")
def fig16():
    return follow()


def test_fig16_straight_path_loses_the_object():
    """The premise: driving straight to the desired position (all translation axes at once,
    the start orientation kept) loses the object from the view; the start sees it."""
    assert sees(camera_pose(tcp_pose(P_START, YAW_START)))
    path = [sees(camera_pose(tcp_pose(P_START + s * (P_DES - P_START), YAW_START)))
            for s in np.linspace(0.0, 1.0, 101)]
    assert not all(path)
    assert not path[-1]  # at the desired position itself the object is out of view


def test_fig16_suggestions_keep_the_object_in_view_and_reach(fig16):
    ms, ctx, trace = fig16
    seq = [(r.axis, r.direction) for r in suggestions(ms, ctx)]
    # Fig. 16 (c)–(g): up, left, pan right (the left motion broken down), left again, forward.
    assert seq == [("z", 1), ("y", 1), ("yaw", -1), ("y", 1), ("x", 1)]
    first_left = suggestions(ms, ctx)[1]
    assert first_left.shrinks == 1 and first_left.step == pytest.approx(0.125, abs=TOL)
    # The shrink was needed: the full left step there would have lost the object.
    at = next(s for s in trace if s["t"] >= first_left.t)
    X_WT = tcp_pose(at["p"], at["yaw"])
    full = X_WT.translation() + [0.0, P_DES[1] - at["p"][1], 0.0]
    assert not sees(camera_pose(tcp_pose(full, at["yaw"])))
    # In view at every step (camera.py's projection and the system's output agree).
    assert all(s["sees"] for s in trace)
    assert all(s["in_view"] == 1.0 for s in trace)
    final = trace[-1]
    assert final["state"] == SuggestionState.DONE and ms.state(ctx) == SuggestionState.DONE
    assert np.all(np.abs(final["p"] - P_DES) <= TOL + 1e-9)
    assert abs(final["yaw"]) <= math.radians(PARAMS.yaw_tolerance_deg)
    assert ms.cycles(ctx) == 0
    # suggested_velocity: the unit world axis of a translation, zeros for the pan.
    for s in trace:
        expected = np.zeros(3)
        if s["state"] == SuggestionState.SUGGESTING and s["axis"] < 3:
            expected[s["axis"]] = s["direction"]
        np.testing.assert_array_equal(s["v"], expected)
    assert any(s["axis"] == AXES.index("yaw") for s in trace)


def test_delay_before_and_between_suggestions(fig16):
    ms, ctx, trace = fig16
    delay = PARAMS.delay_s
    assert delay == 2.5
    assert all(s["axis"] == -1 and s["state"] == SuggestionState.WAITING
               for s in trace if s["t"] < delay - 1e-9)
    starts = [r.t for r in suggestions(ms, ctx)]
    assert starts[0] == pytest.approx(delay, abs=1e-9)
    reached = [r.t for r in ms.records(ctx) if r.cause == "sensor: position reached"]
    assert len(reached) == len(starts)
    for previous, nxt in zip(reached, starts[1:]):
        assert nxt - previous >= delay - 1e-9
        assert nxt - previous <= delay + PARAMS.period + 1e-9
    assert all(b - a >= delay for a, b in zip(starts, starts[1:]))
    done = ms.records(ctx)[-1]
    assert done.state == "DONE" and done.t - reached[-1] >= delay - 1e-9
    # A shorter delay is obeyed too (and 0 turns it off).
    ms1, ctx1, _ = follow(dataclasses.replace(PARAMS, delay_s=1.0), T=1.5)
    assert suggestions(ms1, ctx1)[0].t == pytest.approx(1.0, abs=1e-9)
    ms0, ctx0, _ = follow(dataclasses.replace(PARAMS, delay_s=0.0), T=0.1)
    assert suggestions(ms0, ctx0)[0].t == 0.0


def test_same_diagram_twice_records_the_same(fig16):
    ms, ctx, _ = fig16
    again = follow(system=ms)
    assert ms.records(again[1]) == ms.records(ctx)


def test_no_detection_no_suggestion():
    ms, ctx, trace = follow(detected=lambda t: False, T=4.0)
    assert all(s["axis"] == -1 and s["state"] == SuggestionState.WAITING and s["in_view"] == 0
               and not np.any(s["v"]) for s in trace)
    assert ms.records(ctx) == ()
    # Detected at 1 s, lost at 4 s (during the first suggestion), back at 5 s: the suggestion
    # is withdrawn and the delay starts again.
    eps = 1e-9
    ms, ctx, trace = follow(detected=lambda t: t >= 1.0 - eps and not 4.0 - eps <= t < 5.0 - eps,
                            T=8.0)
    causes = [(round(r.t, 6), r.state, r.cause.split(";")[0]) for r in ms.records(ctx)]
    assert causes[:5] == [(1.0, "WAITING", "sensor: object detected"),
                          (3.5, "SUGGESTING", "delay: 2.5 s over"),
                          (4.0, "WAITING", "sensor: object lost"),
                          (5.0, "WAITING", "sensor: object detected"),
                          (7.5, "SUGGESTING", "delay: 2.5 s over")]
    assert all(s["axis"] == -1 for s in trace if 4.0 <= s["t"] < 7.5 - 1e-9)


def test_unreachable_goal_fails_after_max_cycles():
    """A desired pose from which the object cannot be seen (beside it, heading away): the FSM
    moves as far as the view allows, then fails after max_cycles passes, the object in view
    all along."""
    params = dataclasses.replace(PARAMS, max_cycles=2)
    p_des = np.array([0.7, -0.3, 0.75])
    cam_des = camera_pose(tcp_pose(p_des, 0.0))
    assert not sees(cam_des)
    ms, ctx, trace = follow(params, p_des=p_des, yaw_desired=0.0, T=120.0)
    assert trace[-1]["state"] == SuggestionState.FAILED
    assert ms.state(ctx) == SuggestionState.FAILED and ms.cycles(ctx) == 2
    assert all(s["sees"] for s in trace)
    last = ms.records(ctx)[-1]
    assert last.state == "FAILED" and "not reached after 2 passes" in last.cause
    # The view limits the steps: shrunk ones, at most max_pieces per axis and pass.
    steps = suggestions(ms, ctx)
    assert any(r.shrinks > 0 for r in steps)
    for r in steps:
        assert sum((q.cycle, q.axis) == (r.cycle, r.axis) for q in steps) <= params.max_pieces


def test_oscillating_follower_fails_after_max_cycles():
    """A follower who goes twice as far as suggested: the error changes sign, never shrinks;
    failed after max_cycles passes."""
    params = dataclasses.replace(PARAMS, max_cycles=2, delay_s=1.0)
    p0 = P_DES + [-0.05, 0.03, -0.04]
    ms, ctx, trace = follow(params, p0=p0, yaw0=0.0, overshoot=2.0, T=120.0)
    assert ms.state(ctx) == SuggestionState.FAILED and ms.cycles(ctx) == 2
    # Each full step closes its axis for the pass: one suggestion per axis and pass.
    assert [(r.cycle, r.axis) for r in suggestions(ms, ctx)] == [
        (0, "z"), (0, "y"), (0, "x"), (1, "z"), (1, "y"), (1, "x")]


def test_group_order_is_as_configured():
    p0 = P_DES + [-0.05, -0.04, -0.03]  # small errors: every full step keeps the view
    for groups, expected in (([["x"], ["y"], ["z"]], ["x", "y", "z"]),
                             ([["z", "y"], ["x"]], ["z", "y", "x"]),
                             ([["y", "x", "z"]], ["y", "x", "z"])):
        params = dataclasses.replace(PARAMS, groups=groups, delay_s=0.2)
        ms, ctx, trace = follow(params, p0=p0, yaw0=0.0, T=20.0)
        assert [r.axis for r in suggestions(ms, ctx)] == expected, groups
        assert ms.state(ctx) == SuggestionState.DONE
    # A 2-D participant: z is in no group, never suggested nor checked.
    params = dataclasses.replace(PARAMS, groups=[["y"], ["x"]], delay_s=0.2)
    ms, ctx, trace = follow(params, p0=p0, yaw0=0.0, T=20.0)
    assert [r.axis for r in suggestions(ms, ctx)] == ["y", "x"]
    assert ms.state(ctx) == SuggestionState.DONE
    assert trace[-1]["p"][2] == pytest.approx(p0[2])


def test_pixel_projection_matches_hand_computed():
    ms = MoveSuggestion()
    f_x, f_y, o_r, o_c = ms.intrinsics
    # 640 x 480, 45° vertical FOV: f = 240 / tan(22.5°); the rendered principal point
    # (w/2 − 1, h/2 − 1) of camera.py.
    assert (f_x, f_y, o_r, o_c) == pytest.approx((579.4112549695428, 579.4112549695428,
                                                  319.0, 239.0))
    # Camera axes = world axes, at (0.1, 0.2, 0.3); the point at (0.2, 0.15, 0.8):
    # p_C = (0.1, −0.05, 0.5), r = 579.41·0.2 + 319 = 434.882, c = 579.41·(−0.1) + 239.
    rc = project_pixel([0.2, 0.15, 0.8], np.eye(3), [0.1, 0.2, 0.3], f_x, f_y, o_r, o_c)
    np.testing.assert_allclose(rc, [434.8822510, 181.0588745], atol=1e-6)
    np.testing.assert_allclose(ms.project([0.2, 0.15, 0.8], [1, 0, 0, 0, 0.1, 0.2, 0.3]), rc)
    assert np.all(np.isnan(project_pixel([0.2, 0.15, 0.2], np.eye(3), [0.1, 0.2, 0.3],
                                         f_x, f_y, o_r, o_c)))  # behind the camera
    assert in_image(rc, 640, 480, 40.0) and not in_image(rc, 640, 480, 200.0)
    # The rigid move of the camera with the TCP: a pan of +90° about world z through the TCP.
    R, p = moved_camera([1.0, 0.0, 0.0], np.eye(3), [1.0, -0.1, 0.2], AXES.index("yaw"),
                        math.pi / 2)
    np.testing.assert_allclose(p, [1.1, 0.0, 0.2], atol=1e-12)
    np.testing.assert_allclose(R, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    R, p = moved_camera([1.0, 0.0, 0.0], np.eye(3), [1.0, -0.1, 0.2], 1, 0.3)
    np.testing.assert_allclose(p, [1.0, 0.2, 0.2])


def test_params_load_from_yaml():
    node = yaml_load(data="groups: [[z], [y, yaw], [x]]\ndelay_s: 1.5\nk_c: 3\n")
    check_schema(MoveSuggestionParams, node, "suggestion.yaml", "suggestion")
    p = load_typed(MoveSuggestionParams, node)
    p.check("suggestion.yaml", "suggestion")
    assert (p.delay_s, p.k_c, p.max_cycles) == (1.5, 3, 3)
    assert MoveSuggestion(p).groups == (("z",), ("y", "yaw"), ("x",))


@pytest.mark.parametrize("change, key", [
    (dict(groups=[]), "groups"),
    (dict(groups=[["z"], []]), "groups[1]"),
    (dict(groups=[["z"], "y"]), "groups[1]"),
    (dict(groups=[["z"], ["y", "up"]]), "groups[1]"),
    (dict(groups=[["z"], ["y", "pitch"]]), "groups[1]"),
    (dict(groups=[["z", "y"], ["y"]]), "groups[1]"),
    (dict(delay_s=-1.0), "delay_s"),
    (dict(delay_s=math.nan), "delay_s"),
    (dict(k_c=1), "k_c"),
    (dict(k_c=2.5), "k_c"),
    (dict(max_shrinks=-1), "max_shrinks"),
    (dict(max_pieces=0), "max_pieces"),
    (dict(max_cycles=0), "max_cycles"),
    (dict(position_tolerance=0.0), "position_tolerance"),
    (dict(yaw_tolerance_deg=-5.0), "yaw_tolerance_deg"),
    (dict(width=8), "width"),
    (dict(fov_y_deg=180.0), "fov_y_deg"),
    (dict(margin_px=300.0), "margin_px"),
    (dict(heading_axis=[0.0, 0.0]), "heading_axis"),
    (dict(heading_axis=[0.0, 0.0, 0.0]), "heading_axis"),
    (dict(period=0.0), "period"),
])
def test_bad_params_one_line_error_naming_the_key(change, key):
    params = dataclasses.replace(PARAMS, **change)
    with pytest.raises(ScenarioError) as e:
        params.check("suggestion.yaml", "suggestion")
    message = str(e.value)
    assert "\n" not in message and message.startswith(f"suggestion.yaml: suggestion.{key}:")
    with pytest.raises(ScenarioError):
        MoveSuggestion(params)
