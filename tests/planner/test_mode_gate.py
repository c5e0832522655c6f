"""ModeGate: the active input in the given modes, the passive one otherwise."""

import numpy as np
import pytest

from assistive_drake.planner.mode_gate import ModeGate
from assistive_drake.validation import ScenarioError


@pytest.mark.parametrize("mode, expected, inactive", [(0.0, [1.0, 2.0], 0.0),
                                                      (1.0, [3.0, 4.0], 1.0),
                                                      (2.0, [1.0, 2.0], 0.0),
                                                      (float("nan"), [3.0, 4.0], 1.0)])
def test_gate(mode, expected, inactive):
    gate = ModeGate(2, [0, 2])
    c = gate.CreateDefaultContext()
    gate.get_input_port_active().FixValue(c, [1.0, 2.0])
    gate.get_input_port_passive().FixValue(c, [3.0, 4.0])
    gate.get_input_port_mode().FixValue(c, [mode])
    np.testing.assert_array_equal(gate.get_output_port_output().Eval(c), expected)
    assert gate.get_output_port_inactive().Eval(c)[0] == inactive


def test_only_the_selected_input_is_needed():
    gate = ModeGate(1, [0])
    c = gate.CreateDefaultContext()
    gate.get_input_port_passive().FixValue(c, [5.0])
    gate.get_input_port_mode().FixValue(c, [3.0])
    assert gate.get_output_port_output().Eval(c)[0] == 5.0


def test_errors():
    with pytest.raises(ScenarioError, match="size"):
        ModeGate(0, [0])
    with pytest.raises(ScenarioError, match="modes"):
        ModeGate(2, [])
