"""The drinking task's timeline (paper Fig. 13): intervals, the skills' share, the figure."""

import typing

import numpy as np
import pytest

from assistive_drake.analysis import (assistive_fraction, mode_intervals, plot_task_timeline,
                                      save_figure)


class T(typing.NamedTuple):
    t: float
    source: str
    target: str
    cause: str


# One drinking run, by hand: 0–10 MOVE, 10–12 grasp, 12–14 lift, 14–30 MOVE_WITH_OBJECT,
# 30–33 drink_tilt, 33–40 drink, 40–43 drink_untilt, 43–50 MOVE_WITH_OBJECT, 50–54 release,
# 54–55 open, 55–58 retract, 58–60 MOVE.
DRINK = (
    T(10.0, "MOVE", "grasp", "user trigger"),
    T(12.0, "grasp", "lift", "sensor: grasp check VALID"),
    T(14.0, "lift", "MOVE_WITH_OBJECT", "sensor: position reached"),
    T(30.0, "MOVE_WITH_OBJECT", "drink_tilt", "user trigger near the mouth"),
    T(33.0, "drink_tilt", "drink", "sensor: position reached"),
    T(40.0, "drink", "drink_untilt", "user trigger"),
    T(43.0, "drink_untilt", "MOVE_WITH_OBJECT", "sensor: position reached"),
    T(50.0, "MOVE_WITH_OBJECT", "release", "user trigger above the table"),
    T(54.0, "release", "open", "sensor: table contact"),
    T(55.0, "open", "retract", "sensor: timeout"),
    T(58.0, "retract", "MOVE", "sensor: position reached"),
)
SKILLS = ["grasp", "lift", "drink_tilt", "drink", "drink_untilt", "release", "open", "retract"]


def _labels(fig):
    (ax,) = fig.axes
    return [t.get_text() for t in ax.get_yticklabels()]


def _marks(fig, marker):
    (ax,) = fig.axes
    lines = [ln for ln in ax.get_lines() if ln.get_marker() == marker]
    return [(x, y) for ln in lines for x, y in zip(ln.get_xdata(), ln.get_ydata())]


def test_intervals_of_a_drinking_run():
    got = mode_intervals(DRINK, 60.0)
    assert got == [("MOVE", 0.0, 10.0), ("grasp", 10.0, 12.0), ("lift", 12.0, 14.0),
                   ("MOVE_WITH_OBJECT", 14.0, 30.0), ("drink_tilt", 30.0, 33.0),
                   ("drink", 33.0, 40.0), ("drink_untilt", 40.0, 43.0),
                   ("MOVE_WITH_OBJECT", 43.0, 50.0), ("release", 50.0, 54.0),
                   ("open", 54.0, 55.0), ("retract", 55.0, 58.0), ("MOVE", 58.0, 60.0)]


def test_assistive_fraction_by_hand():
    # skills: 2 + 2 + 3 + 7 + 3 + 4 + 1 + 3 = 25 s of 60 s
    assert assistive_fraction(DRINK, 60.0) == pytest.approx(25.0 / 60.0)
    # counting only MOVE as free adds MOVE_WITH_OBJECT's 16 + 7 = 23 s
    assert assistive_fraction(DRINK, 60.0, free_modes=("MOVE",)) == pytest.approx(48.0 / 60.0)
    # a failed grasp: 0–4 MOVE, 4–5 grasp, 5–6.5 open_failed, 6.5–10 MOVE → 2.5 s of 10 s
    failed = (T(4.0, "MOVE", "grasp", "user"), T(5.0, "grasp", "open_failed", "sensor: INVALID"),
              T(6.5, "open_failed", "MOVE", "sensor: position"))
    assert assistive_fraction(failed, 10.0) == pytest.approx(0.25)


def test_zero_length_intervals_are_left_out():
    recs = (T(2.0, "MOVE", "grasp", "user"), T(2.0, "grasp", "open", "sensor: INVALID"),
            T(5.0, "open", "MOVE", "sensor: timeout"))
    assert mode_intervals(recs, 5.0) == [("MOVE", 0.0, 2.0), ("open", 2.0, 5.0)]


def test_empty_run_is_all_free_control():
    assert mode_intervals((), 12.5) == [("MOVE", 0.0, 12.5)]
    assert assistive_fraction([], 12.5) == 0.0
    fig = plot_task_timeline((), 12.5)
    assert _labels(fig) == ["free control, hand empty", "free control, with object"]
    assert _marks(fig, "*") == [] and _marks(fig, "o") == []
    assert fig.axes[0].get_xlim() == (0.0, 12.5)


def test_figure_rows_markers_and_png(tmp_path):
    triggers = np.array([9.8, 20.0, 29.9, 39.7, 49.9])  # 20.0: ignored by the planner
    fig = plot_task_timeline(iter(DRINK), 60.0, triggers=triggers, title="trial 1")
    labels = _labels(fig)
    assert labels == ["free control, hand empty", "free control, with object", *SKILLS,
                      "trigger"]
    (ax,) = fig.axes
    assert ax.get_xlim() == (0.0, 60.0)
    assert ax.get_xlabel() == "time (s)"
    stars, circles = _marks(fig, "*"), _marks(fig, "o")
    assert len(stars) == 4 and len(circles) == 7
    # a marker sits on the entered row at the transition's time
    row = {name: i for i, name in enumerate(labels)}
    assert (10.0, row["grasp"]) in stars
    assert (58.0, row["free control, hand empty"]) in circles
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["user command", "sensor decision", "decoded trigger"]
    assert "trial 1" in fig.get_suptitle() and "42 %" in fig.get_suptitle()
    assert tuple(fig.get_size_inches()) == pytest.approx((10.0, 4.3))
    path = save_figure(fig, tmp_path / "timeline.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_skill_order_and_unseen_skills():
    recs = (T(1.0, "MOVE", "grasp", "user"), T(2.0, "grasp", "open_failed", "sensor: INVALID"),
            T(3.0, "open_failed", "back_off", "sensor: timeout"),
            T(4.0, "back_off", "MOVE", "sensor: position"))
    fig = plot_task_timeline(recs, 5.0, skill_order=["back_off", "lift", "grasp"])
    # skill_order first (an unseen one keeps its row), then the others by first appearance
    assert _labels(fig)[2:] == ["back_off", "lift", "grasp", "open_failed"]
    with pytest.raises(ValueError, match="free-control"):
        plot_task_timeline(recs, 5.0, skill_order=["MOVE", "grasp"])


@pytest.mark.parametrize("recs, t_end, match", [
    ((), 0.0, "t_end"),
    ((), -1.0, "t_end"),
    ((), float("nan"), "t_end"),
    ((T(7.0, "MOVE", "grasp", "user"),), 6.0, "after t_end"),
    ((T(3.0, "MOVE", "grasp", "user"), T(2.0, "grasp", "MOVE", "sensor")), 6.0, "time order"),
    ((T(-1.0, "MOVE", "grasp", "user"),), 6.0, ">= 0"),
    ((T(1.0, "MOVE_WITH_OBJECT", "drink", "user"),), 6.0, "leaves 'MOVE_WITH_OBJECT'"),
    ((T(1.0, "MOVE", "grasp", "the investigator"),), 6.0, "cause"),
    (((1.0, "MOVE", "grasp", "user"),), 6.0, "lacks"),
])
def test_bad_input_is_one_line(recs, t_end, match):
    for call in (mode_intervals, assistive_fraction, plot_task_timeline):
        with pytest.raises(ValueError, match=match) as err:
            call(recs, t_end)
        assert "\n" not in str(err.value)


def test_bad_triggers():
    with pytest.raises(ValueError, match="within"):
        plot_task_timeline(DRINK, 60.0, triggers=[1.0, 61.0])
    with pytest.raises(ValueError, match="1-D"):
        plot_task_timeline(DRINK, 60.0, triggers=[[1.0]])


def test_a_fault_and_its_stop():
    """A fault at 13 s (a red band and label) stops the lift: SAFE_STOP is a row with a
    bar, and no assistive skill (the share counts grasp and lift only)."""
    stop = DRINK[:2] + (T(13.0, "lift", "SAFE_STOP", "sensor: actuator failure"),)
    fig = plot_task_timeline(iter(stop), 20.0, faults=[(12.9, None, "actuator_limp joint 3")])
    (ax,) = fig.axes
    assert _labels(fig)[-1] == "SAFE_STOP"
    assert "actuator_limp joint 3" in [t.get_text().strip() for t in ax.texts]
    assert [t.get_text() for t in ax.get_legend().get_texts()][-1] == "injected fault"
    assert "15 %" in fig.get_suptitle()  # grasp 2 s + lift 1 s of 20: SAFE_STOP's 7 do not
    assert assistive_fraction(stop, 20.0) == pytest.approx(0.15)
