"""The autonomy study's rows, table and figure from result lines."""

import pytest

from assistive_drake.analysis.autonomy_summary import (autonomy_markdown, autonomy_rows,
                                                       is_autonomy_study, plot_autonomy)


def line(mode, scene, success, **metrics):
    return {"status": "ok", "cell": {"assistance": mode, "scenario": scene},
            "metrics": {"success": success, "task_time_s": 90.0 if success else None,
                        "reach_s": 8.0, "grasp_lift_s": 3.4, "triggers": 4,
                        "wrong_object_grasps": 0, "target_pushed_while_aligning": False,
                        "objects_pushed": 0, "failed_grasps": 0,
                        "user_dominant_fraction": 1.0, "path_length_m": 2.0, **metrics}}


LINES = [line("skills", "drinking_clutter", True),
         line("skills", "drinking_clutter", False, target_pushed_while_aligning=True,
              objects_pushed=2, reach_s=None),
         line("blend", "drinking_clutter", True, user_dominant_fraction=0.7, reach_s=6.0),
         line("blend", "drinking_clutter", True, user_dominant_fraction=0.5, reach_s=7.0,
              wrong_object_grasps=1),
         {"status": "failed", "cell": {"assistance": "blend", "scenario": "drinking_clutter"},
          "error": "x"}]


def test_rows():
    rows = {r["assistance"]: r for r in autonomy_rows(LINES)}
    assert list(rows) == ["skills", "blend"]  # the spectrum's order, not the lines'
    s, b = rows["skills"], rows["blend"]
    assert (s["trials"], s["successes"], s["pushed_while_aligning"], s["objects_pushed"]) \
        == (2, 1, 1, 2)
    assert s["reach_s"] == 8.0 and s["task_time_s"] == 90.0   # medians over known values
    assert b["trials"] == 2 and b["wrong_object_grasps"] == 1  # the failed line is left out
    assert b["user_dominant"] == pytest.approx(0.6) and b["reach_s"] == pytest.approx(6.5)
    assert 0.0 < s["success_low"] < 0.5 < s["success_high"] < 1.0


def test_table_and_figure():
    text = autonomy_markdown(LINES, "t")
    assert "| drinking_clutter | skills | 1/2 |" in text
    assert "| drinking_clutter | blend | 2/2 |" in text and "| 60% |" in text
    assert "| manual | 24.2 | 3.9 | 28.1 | 10.6 |" in text  # UCF-MANUS Table 2
    fig = plot_autonomy(autonomy_rows(LINES), "t")
    assert len(fig.axes) == 4


def test_which_studies():
    assert is_autonomy_study(LINES)
    assert not is_autonomy_study([{"cell": {"assistance": "on"}}])
