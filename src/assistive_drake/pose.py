"""Pose vectors ``[qw, qx, qy, qz, x, y, z]`` ↔ ``RigidTransform``, for float and AutoDiffXd.

The pose ports of every system carry this 7-vector (DESIGN §3; Drake's free-body order: the
quaternion, then the position). These two functions are the one place the convention is
written, so a system reading a pose port and one writing it cannot disagree.
"""

import numpy as np
from pydrake.common.eigen_geometry import Quaternion_
from pydrake.math import RigidTransform_, sqrt

__all__ = ["pose_vector", "pose_from_vector"]


def pose_vector(X) -> np.ndarray:
    """RigidTransform_[T] → ``[qw, qx, qy, qz, x, y, z]`` (entries of type T).

    The quaternion is Drake's ``RotationMatrix.ToQuaternion()``: unit norm, qw ≥ 0."""
    return np.concatenate([X.rotation().ToQuaternion().wxyz(), X.translation()])


def pose_from_vector(x, T=float):
    """``[qw, qx, qy, qz, x, y, z]`` → RigidTransform_[T].

    The quaternion is divided by its norm first (a pose read from a port or a state may be
    off unit length by rounding, or by an integrator's step); its sign is kept (q and −q are
    the same rotation). ``T`` is the scalar type of the entries (``float`` or
    ``AutoDiffXd``)."""
    x = np.asarray(x)
    q = x[:4]
    # sqrt(q·q) rather than np.linalg.norm, which does not take AutoDiffXd; for floats the
    # two are the same number.
    norm = sqrt(q @ q)
    return RigidTransform_[T](Quaternion_[T](wxyz=q / norm), x[4:7])
