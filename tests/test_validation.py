"""The one home of the value checks: check_number and check_numbers say, in one line, which
key was wrong and what was expected."""

import math

import pytest

from assistive_drake.validation import ScenarioError, check_number, check_numbers


def test_check_numbers_accepts_the_right_count_of_numbers_in_range():
    check_numbers("f.yaml", "walls.box_min", [0.0, -1.0, 2.5], 3)
    check_numbers("f.yaml", "gains", [0.0, 1.0], 2, low=0.0, high=1.0)


@pytest.mark.parametrize("values,kwargs,message", [
    ([1.0, 2.0], {}, "f.yaml: k: expected 3 numbers, got 2"),
    ([1.0, 2.0, 3.0, 4.0], {"what": " [x, y, θ]"}, "f.yaml: k: expected 3 numbers [x, y, θ], got 4"),
    ([1.0, math.nan, 3.0], {}, "f.yaml: k[1]: expected a finite number"),
    ([1.0, 2.0, -0.5], {"low": 0.0}, "f.yaml: k[2]: expected a finite number >= 0"),
    ([0.0, 1.0, 1.0], {"low": 0.0, "low_open": True}, "f.yaml: k[0]: expected a finite number > 0"),
    ([0.0, 7.0, 1.0], {"high": 5.0}, "f.yaml: k[1]: expected a finite number <= 5"),
])
def test_check_numbers_names_the_key_and_the_element(values, kwargs, message):
    with pytest.raises(ScenarioError) as e:
        check_numbers("f.yaml", "k", values, 3, **kwargs)
    assert str(e.value).startswith(message) and "\n" not in str(e.value)


def test_check_number_and_check_numbers_say_the_same_of_one_element():
    with pytest.raises(ScenarioError) as one:
        check_number("f.yaml", "k[0]", -1.0, low=0.0)
    with pytest.raises(ScenarioError) as many:
        check_numbers("f.yaml", "k", [-1.0], 1, low=0.0)
    assert str(one.value) == str(many.value)
