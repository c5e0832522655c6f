"""SharedControlPolicy: the ports, one evaluation of the law per input change, the errors."""

import dataclasses

import numpy as np
import pytest

from assistive_drake.planner.shared_control_policy import SharedControlPolicy
from assistive_drake.validation import ScenarioError


@dataclasses.dataclass(frozen=True)
class Params:
    dims: int = 2

    def check(self, where, key):
        if self.dims not in (2, 3):
            raise ScenarioError(f"{where}: {key}.dims: expected 2 or 3")


def test_outputs_are_the_laws_and_it_runs_once_per_input_change():
    calls = []

    def law(u, p, goals, b, params):
        calls.append(1)
        return u * 2.0, 0.25, 0.5, -u

    policy = SharedControlPolicy("Test", 2, Params(), law)
    c = policy.CreateDefaultContext()
    policy.get_input_port_velocity().FixValue(c, [0.1, -0.2])
    policy.get_input_port_p_WT().FixValue(c, np.zeros(3))
    policy.get_input_port_p_WGoals().FixValue(c, np.zeros(6))
    policy.get_input_port_posterior().FixValue(c, [0.5, 0.5])
    np.testing.assert_allclose(policy.get_output_port_velocity().Eval(c), [0.2, -0.4])
    assert policy.get_output_port_alpha().Eval(c)[0] == 0.25
    assert policy.get_output_port_user_share().Eval(c)[0] == 0.5
    np.testing.assert_allclose(policy.get_output_port_robot_velocity().Eval(c), [-0.1, 0.2])
    assert len(calls) == 1
    policy.get_input_port_velocity().FixValue(c, [0.0, 0.0])
    policy.get_output_port_alpha().Eval(c)
    assert len(calls) == 2


@pytest.mark.parametrize("n", [0, -1, 1.5, True])
def test_bad_goal_counts(n):
    with pytest.raises(ScenarioError, match="Test: n_goals: expected an integer >= 1"):
        SharedControlPolicy("Test", n, Params(), lambda *a: None)


def test_params_are_checked_under_the_systems_name():
    with pytest.raises(ScenarioError, match="Test: params.dims"):
        SharedControlPolicy("Test", 1, Params(dims=4), lambda *a: None)
