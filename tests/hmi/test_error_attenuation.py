"""ErrorAttenuation (D17, D18): hand-computed outputs, Linearize."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.primitives import Linearize

from assistive_drake.hmi import ErrorAttenuation, ErrorAttenuation_


def evaluate(v, r, alpha):
    ea = ErrorAttenuation(len(v))
    ctx = ea.CreateDefaultContext()
    ea.get_input_port_velocity().FixValue(ctx, v)
    ea.get_input_port_target_direction().FixValue(ctx, r)
    ea.get_input_port_alpha().FixValue(ctx, [alpha])
    return ea.get_output_port_velocity_attenuated().Eval(ctx)


def test_ports():
    ea = ErrorAttenuation(3)
    for name, size in (("velocity", 3), ("target_direction", 3), ("alpha", 1)):
        port = getattr(ea, f"get_input_port_{name}")()
        assert port.get_name() == name and port.size() == size
    assert ea.get_output_port_velocity_attenuated().size() == 3
    with pytest.raises(ValueError, match="dims"):
        ErrorAttenuation(4)


def test_hand_computed():
    # r along x (any length); v = (0.1, 0.05): r' = (0.1, 0); ẋ_ea = r' + α (0, 0.05).
    np.testing.assert_allclose(evaluate([0.1, 0.05], [3.0, 0.0], 0.0), [0.1, 0.0])
    np.testing.assert_allclose(evaluate([0.1, 0.05], [3.0, 0.0], 0.4), [0.1, 0.02])
    np.testing.assert_allclose(evaluate([0.1, 0.05], [3.0, 0.0], 1.0), [0.1, 0.05])
    # r diagonal in 3-D: r' = (v·r / r·r) r.
    v, r = np.array([0.02, -0.01, 0.04]), np.array([1.0, 1.0, 0.0])
    rp = v.dot(r) / r.dot(r) * r
    np.testing.assert_allclose(evaluate(v, r, 0.25), rp + 0.25 * (v - rp))
    # No target direction: r' = 0, the output is α ẋ.
    np.testing.assert_allclose(evaluate(v, np.zeros(3), 0.5), 0.5 * v)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3),
       st.lists(st.floats(-1, 1), min_size=3, max_size=3), st.floats(0, 1))
def test_alpha_zero_removes_the_perpendicular_part(v, r, alpha):
    v, r = np.array(v), np.array(r)
    out = evaluate(v, r, alpha)
    if r.dot(r) > 1e-6:
        perp_in = v - v.dot(r) / r.dot(r) * r
        perp_out = out - out.dot(r) / r.dot(r) * r
        np.testing.assert_allclose(perp_out, alpha * perp_in, atol=1e-9)
        assert abs(out.dot(r) - v.dot(r)) < 1e-9  # the part along r is kept


def test_autodiff_and_linearize():
    ea = ErrorAttenuation(2)
    assert isinstance(ea.ToAutoDiffXd(), ErrorAttenuation_[AutoDiffXd])
    ctx = ea.CreateDefaultContext()
    ea.get_input_port_velocity().FixValue(ctx, [0.0, 0.0])
    ea.get_input_port_target_direction().FixValue(ctx, [0.0, 2.0])
    ea.get_input_port_alpha().FixValue(ctx, [0.3])
    lin = Linearize(ea, ctx, input_port_index=ea.get_input_port_velocity().get_index(),
                    output_port_index=ea.get_output_port_velocity_attenuated().get_index())
    # d ẋ_ea / d ẋ = (1 − α) r rᵀ/(r·r) + α I.
    np.testing.assert_allclose(lin.D(), [[0.3, 0.0], [0.0, 1.0]], atol=1e-12)
