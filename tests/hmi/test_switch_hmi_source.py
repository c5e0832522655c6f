"""SwitchHmiSource (sip-and-puff): edge-triggered commands, latched axis motion."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from assistive_drake.hmi import SwitchCommand, SwitchHmiSource, SwitchParams


class Driver:
    def __init__(self, params=None):
        self.src = SwitchHmiSource(params or SwitchParams(dims=3, speed_mps=0.04))
        self.ctx = self.src.CreateDefaultContext()

    def send(self, code):
        self.src.get_input_port_command().FixValue(self.ctx, [float(code)])
        self.ctx.SetDiscreteState(self.src.EvalUniquePeriodicDiscreteUpdate(self.ctx))
        return (self.src.get_output_port_velocity().Eval(self.ctx).copy(),
                self.src.get_output_port_trigger().Eval(self.ctx)[0],
                int(self.src.get_output_port_axis().Eval(self.ctx)[0]))


def test_ports():
    src = SwitchHmiSource()
    assert src.get_input_port_command().get_name() == "command"
    assert [src.get_output_port(i).get_name() for i in range(src.num_output_ports())] == [
        "velocity", "trigger", "axis"]


def test_the_mapping():
    d = Driver()
    C = SwitchCommand
    v, trig, axis = d.send(C.HARD_PUFF)
    np.testing.assert_allclose(v, [0.04, 0, 0])            # + along x
    v, _, _ = d.send(C.HARD_PUFF)                           # held: counts once
    np.testing.assert_allclose(v, [0.04, 0, 0])
    v, _, _ = d.send(C.NONE)                                # released: still latched
    np.testing.assert_allclose(v, [0.04, 0, 0])
    v, _, _ = d.send(C.HARD_SIP)                            # opposite: stop
    np.testing.assert_allclose(v, 0.0)
    v, _, _ = d.send(C.NONE)
    v, _, _ = d.send(C.HARD_SIP)                            # − along x
    np.testing.assert_allclose(v, [-0.04, 0, 0])
    v, _, axis = d.send(C.SOFT_PUFF)                        # next axis, stop
    assert axis == 1
    np.testing.assert_allclose(v, 0.0)
    d.send(C.NONE)
    d.send(C.SOFT_PUFF)
    d.send(C.NONE)
    _, _, axis = d.send(C.SOFT_PUFF)
    assert axis == 0                                        # wraps z → x
    d.send(C.HARD_PUFF)
    v, trig, _ = d.send(C.SOFT_SIP)                         # trigger, stop
    assert trig == 1.0
    np.testing.assert_allclose(v, 0.0)
    _, trig, _ = d.send(C.SOFT_SIP)                         # one bin only
    assert trig == 0.0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                          st.integers(-5, 10).map(float)), max_size=30))
def test_hostile_codes_keep_the_output_bounded(codes):
    d = Driver()
    for code in codes:
        v, trig, axis = d.send(code)
        assert np.linalg.norm(v) <= 0.04 + 1e-12 and trig in (0.0, 1.0) and 0 <= axis < 3


def test_bad_params():
    with pytest.raises(ValueError, match="speed_mps"):
        SwitchHmiSource(SwitchParams(speed_mps=0.0))
