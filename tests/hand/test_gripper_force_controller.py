"""GripperForceController: the fixed-force and squeeze baselines."""

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.primitives import Linearize

from assistive_drake.hand import (GripperForceController, GripperForceController_,
                                  GripperForceParams)

P = GripperForceParams()


def update(c, force):
    ctx = c.CreateDefaultContext()
    c.get_input_port_applied_force().FixValue(ctx, [force])
    ctx.SetDiscreteState(c.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).CopyToVector())
    return c.get_output_port_finger_velocity().Eval(ctx)[0], \
        c.get_output_port_desired_force().Eval(ctx)[0]


def test_ports():
    c = GripperForceController(1.05, P)
    assert c.get_input_port_applied_force().get_name() == "applied_force"
    assert c.get_output_port_finger_velocity().get_name() == "finger_velocity"
    assert c.get_output_port_desired_force().get_name() == "desired_force"
    assert not c.HasAnyDirectFeedthrough()


@pytest.mark.parametrize("F_ref,F_a", [(1.05, 0.0), (1.05, 1.05), (1.05, 2.0), (20.0, 3.0)])
def test_by_hand(F_ref, F_a):
    v_g, F_d = update(GripperForceController(F_ref, P), F_a)
    assert v_g == pytest.approx(P.k2 * (F_ref - F_a) / P.stiffness)
    assert F_d == F_ref


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_missing_force_reading_holds(bad):
    assert update(GripperForceController(1.05, P), bad)[0] == 0.0


def test_bad_arguments():
    for force in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="force_N"):
            GripperForceController(force, P)


def test_linearize():
    c = GripperForceController(1.05, P)
    assert isinstance(c.ToAutoDiffXd(), GripperForceController_[AutoDiffXd])
    ctx = c.CreateDefaultContext()
    c.get_input_port_applied_force().FixValue(ctx, [1.05])
    lin = Linearize(c, ctx, output_port_index=c.get_output_port_finger_velocity().get_index())
    np.testing.assert_allclose(lin.A(), [[0.0]])
    np.testing.assert_allclose(lin.B(), [[-P.k2 / P.stiffness]])
