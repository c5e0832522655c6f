"""pose: the round trip, Drake's quaternion convention (qw ≥ 0), AutoDiffXd values and
derivatives through both directions, and a non-unit quaternion divided by its norm exactly as
``Quaternion(q / np.linalg.norm(q))`` does."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RigidTransform_, RollPitchYaw

from assistive_drake.pose import pose_from_vector, pose_vector

X = RigidTransform(RollPitchYaw(0.3, -0.2, 2.9), [0.1, -0.2, 0.9])


def test_pose_vector_is_quaternion_then_position():
    x = pose_vector(X)
    assert x.shape == (7,)
    np.testing.assert_array_equal(x[:4], X.rotation().ToQuaternion().wxyz())
    np.testing.assert_array_equal(x[4:], [0.1, -0.2, 0.9])
    assert x[0] >= 0.0 and np.linalg.norm(x[:4]) == pytest.approx(1.0, abs=1e-15)


def test_round_trip():
    assert pose_from_vector(pose_vector(X)).IsNearlyEqualTo(X, 1e-15)
    x = pose_vector(X)
    np.testing.assert_allclose(pose_vector(pose_from_vector(x)), x, rtol=0, atol=1e-15)


def test_negated_quaternion_is_the_same_pose_and_comes_back_with_qw_positive():
    x = pose_vector(X)
    flipped = np.r_[-x[:4], x[4:]]
    assert pose_from_vector(flipped).IsNearlyEqualTo(X, 1e-15)
    np.testing.assert_allclose(pose_vector(pose_from_vector(flipped)), x, atol=1e-15)


@pytest.mark.parametrize("scale", [1e-3, 0.7, 3.0, 1e4])
def test_non_unit_quaternion_is_divided_by_its_norm(scale):
    x = pose_vector(X)
    x[:4] *= scale
    X_read = pose_from_vector(x)
    assert X_read.IsNearlyEqualTo(X, 1e-14)
    # The very numbers of the copies this function replaced (no rounding moved).
    q = x[:4]
    expected = RigidTransform(Quaternion(q / np.linalg.norm(q)), x[4:7])
    np.testing.assert_array_equal(X_read.GetAsMatrix34(), expected.GetAsMatrix34())


def test_autodiff_values_and_derivatives():
    x = pose_vector(X)
    x[:4] *= 2.0  # the derivative of the normalisation is exercised too
    x_ad = InitializeAutoDiff(x).reshape(-1)
    X_ad = pose_from_vector(x_ad, AutoDiffXd)
    assert isinstance(X_ad, RigidTransform_[AutoDiffXd])
    np.testing.assert_allclose(ExtractValue(X_ad.GetAsMatrix34()), X.GetAsMatrix34(),
                               atol=1e-15)
    # ∂p/∂x: the identity on the position entries, nothing from the quaternion.
    p_grad = ExtractGradient(X_ad.translation())
    np.testing.assert_array_equal(p_grad, np.c_[np.zeros((3, 4)), np.eye(3)])
    # Scaling the quaternion does not rotate: R's derivative along q itself is zero.
    R_grad = ExtractGradient(X_ad.rotation().matrix().reshape(-1))
    np.testing.assert_allclose(R_grad[:, :4] @ x[:4], 0.0, atol=1e-12)
    back = pose_vector(X_ad)
    assert back.dtype == object and back.shape == (7,)
    np.testing.assert_allclose(ExtractValue(back).reshape(-1), pose_vector(X), atol=1e-15)
    # Back through pose_vector, the unit quaternion moves only across q (its norm stays 1).
    q_grad = ExtractGradient(back[:4])
    np.testing.assert_allclose(pose_vector(X)[:4] @ q_grad, 0.0, atol=1e-12)
