"""VelocityProfileSource: piecewise-constant playback, hostile values passed through."""

import numpy as np
import pytest

from assistive_drake.control import VelocityProfileSource


def value_at(source, t):
    ctx = source.CreateDefaultContext()
    ctx.SetTime(t)
    return source.get_output_port_V_WT_commanded().Eval(ctx)


def test_playback():
    v1, v2 = np.arange(6.0), [0, 0, 0, np.nan, np.inf, -1.0]
    s = VelocityProfileSource([1.0, 2.0], [v1, v2], hold=0.5)
    assert s.get_output_port_V_WT_commanded().get_name() == "V_WT_commanded"
    np.testing.assert_array_equal(value_at(s, 0.5), np.zeros(6))
    np.testing.assert_array_equal(value_at(s, 1.0), v1)
    np.testing.assert_array_equal(value_at(s, 1.99), v1)
    np.testing.assert_array_equal(value_at(s, 2.2), v2)
    np.testing.assert_array_equal(value_at(s, 2.5), np.zeros(6))


def test_bad_times():
    with pytest.raises(ValueError, match="times must be finite and increasing"):
        VelocityProfileSource([1.0, 1.0], np.zeros((2, 6)))
