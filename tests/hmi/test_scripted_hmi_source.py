"""ScriptedHmiSource: held velocities, one-bin trigger pulses."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from assistive_drake.hmi import ScriptedHmiSource


def test_ports():
    src = ScriptedHmiSource([0.0], [[0.1, 0.0]])
    assert src.get_output_port_velocity().get_name() == "velocity"
    assert src.get_output_port_velocity().size() == 2
    assert src.get_output_port_trigger().get_name() == "trigger"


def test_plays_the_script():
    src = ScriptedHmiSource([0.1, 0.5, 0.5, 1.0],
                            [[0.1, 0, 0], [0, 0.2, 0], [0, 0.3, 0], [0, 0, 0]],
                            [False, True, False, True])
    builder = DiagramBuilder()
    builder.AddSystem(src)
    v = LogVectorOutput(src.get_output_port_velocity(), builder, 0.02)
    g = LogVectorOutput(src.get_output_port_trigger(), builder, 0.02)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(1.2)
    vt = v.FindLog(sim.get_context())
    t, vel = vt.sample_times(), vt.data().T
    trig = g.FindLog(sim.get_context()).data()[0]
    t_update = t - 0.02  # row j holds the update at t_{j−1}
    for k in range(1, len(t)):
        tu = t_update[k]
        expected = ([0, 0, 0] if tu < 0.1 - 1e-9 else [0.1, 0, 0] if tu < 0.5 - 1e-9
                    else [0, 0.3, 0] if tu < 1.0 - 1e-9 else [0, 0, 0])
        np.testing.assert_allclose(vel[k], expected)
    # Two one-bin pulses: the updates at 0.5 s and 1.0 s.
    np.testing.assert_allclose(t_update[trig == 1.0], [0.5, 1.0], atol=1e-9)


@pytest.mark.parametrize("args,fragment", [
    (([0.0, 1.0], [[0.1, 0.0]]), "velocities must be"),
    (([1.0, 0.0], [[0, 0], [0, 0]]), "non-decreasing"),
    (([0.0], [[np.nan, 0]]), "finite"),
    (([0.0], [[0, 0]], [True, False]), "one entry per time"),
])
def test_bad_scripts(args, fragment):
    with pytest.raises(ValueError, match=fragment):
        ScriptedHmiSource(*args)
