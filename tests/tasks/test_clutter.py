"""The clutter placement: a row across the approach, its order and gaps from the seed; the
drinking_clutter scene builds with the seed's layout and the hand aimed at none of the
objects."""

import dataclasses

import numpy as np
import pytest

from assistive_drake.scenario_files import load_scenario
from assistive_drake.tasks.assisted_task import check, with_clutter
from assistive_drake.tasks.clutter import (ClutterObject, clutter_directives,
                                           clutter_layout, min_spacing)
from assistive_drake.validation import ScenarioError

SCENARIO = load_scenario("drinking_clutter")
CLUTTER = SCENARIO.task.clutter


def test_layout_is_the_seeds():
    a, b = clutter_layout(CLUTTER, 4), clutter_layout(CLUTTER, 4)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert any(not np.array_equal(a[k], clutter_layout(CLUTTER, 5)[k]) for k in a)


def test_rows_over_seeds():
    """Seeds 0..29: gaps within spacing_m (depth jitter aside), every object in every slot,
    the row across the configured direction and centred."""
    u = np.asarray(CLUTTER.direction) / np.linalg.norm(CLUTTER.direction)
    slots = {name: set() for name in CLUTTER.names}
    low, high = CLUTTER.spacing_m
    for seed in range(30):
        layout = clutter_layout(CLUTTER, seed)
        along = {k: float((p - CLUTTER.center) @ u) for k, p in layout.items()}
        order = sorted(along, key=along.get)
        for i, name in enumerate(order):
            slots[name].add(i)
        gaps = np.diff(sorted(along.values()))
        assert np.all(gaps >= low - 1e-9) and np.all(gaps <= high + 1e-9)
        assert abs(np.mean(list(along.values()))) < 1e-9
        assert min_spacing(layout) >= low - 1e-9
    assert all(s == {0, 1, 2} for s in slots.values())


def test_directives_put_the_objects_there():
    scenario = with_clutter(SCENARIO)
    added = scenario.directives[len(SCENARIO.directives):]
    assert [d.add_model.name for d in added] == CLUTTER.names
    layout = clutter_layout(CLUTTER, SCENARIO.simulation.seed)
    for d in added:
        pose = next(iter(d.add_model.default_free_body_pose.values()))
        np.testing.assert_allclose(pose.translation[:2], layout[d.add_model.name], atol=1e-6)
    assert len(clutter_directives(CLUTTER, 0)) == 3


def test_without_clutter_nothing_changes():
    drinking = load_scenario("drinking")
    assert with_clutter(drinking) is drinking


@pytest.mark.parametrize("change, message", [
    (dict(spacing_m=[0.2, 0.1]), r"task.clutter.spacing_m: expected \[low, high\]"),
    (dict(spacing_m=[0.01, 0.1]), r"task.clutter.spacing_m"),
    (dict(direction=[0.0, 0.0]), r"task.clutter.direction: expected a non-zero"),
    (dict(depth_jitter_m=-1.0), r"task.clutter.depth_jitter_m"),
    (dict(objects=[ClutterObject("a", "f", "l"), ClutterObject("a", "f", "l")]),
     r"task.clutter.objects: names repeat"),
    (dict(objects=[ClutterObject("a", "", "l")]), r"task.clutter.objects\[0\].file"),
])
def test_bad_clutter(change, message):
    s = dataclasses.replace(SCENARIO, task=dataclasses.replace(
        SCENARIO.task, clutter=dataclasses.replace(CLUTTER, **change)))
    with pytest.raises(ScenarioError, match=message):
        check(s, "x.yaml")


def test_the_object_must_be_a_candidate():
    s = dataclasses.replace(SCENARIO, task=dataclasses.replace(SCENARIO.task, object="mug"))
    with pytest.raises(ScenarioError, match=r"task.object: 'mug' is not one of "
                                            r"task.clutter.objects \(bottle, glass, cup\)"):
        check(s, "x.yaml")
