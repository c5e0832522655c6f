"""Kinematics and dynamics of a controller plant, for float and AutoDiffXd alike.

Not a system: the control laws of this package each own a :class:`RobotModel` of their
controller plant (``station.make_robot_plant(station, hand_joints=False,
payload_frame="tcp")``: the arm with the hand welded as one body and a ``payload`` body whose
mass the controller sets from its own parameters).

Poses travel between systems as 7-vectors ``[qw, qx, qy, qz, x, y, z]`` (Drake's free-body
order: unit quaternion, then position) and spatial velocities as ``[ω; v]`` (rotational first).
"""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.eigen_geometry import Quaternion_
from pydrake.math import RigidTransform_, atan2, cos, sin, sqrt
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

__all__ = ["RobotModel", "pose_vector", "pose_from_vector", "quaternion_error",
           "quaternion_exp", "quaternion_multiply", "rotation_vector", "rotation_error"]


def pose_vector(X) -> np.ndarray:
    """RigidTransform (any scalar) → ``[qw, qx, qy, qz, x, y, z]``."""
    return np.concatenate([X.rotation().ToQuaternion().wxyz(), X.translation()])


def pose_from_vector(x, T=float):
    """``[qw, qx, qy, qz, x, y, z]`` → RigidTransform_[T]; the quaternion is normalised."""
    x = np.asarray(x)
    q = x[:4]
    norm = sqrt(q @ q)
    quaternion = Quaternion_[T](wxyz=q / norm)
    return RigidTransform_[T](quaternion, x[4:7])


def rotation_vector(wxyz) -> np.ndarray:
    """The rotation vector θ·axis of a unit quaternion, smooth through θ = 0.

    The usual ``2·atan2(|v|, w)·v/|v|`` has no derivative at |v| = 0; there the first-order
    form ``2·v/w`` has the right value and the right derivative (both are needed by
    ``Linearize`` at a rest pose).
    """
    w, v = wxyz[0], np.asarray(wxyz[1:])
    if _value(w) < 0:  # q and -q are the same rotation: take the short way
        w, v = -w, -v
    s2 = v @ v
    if _value(s2) < 1e-18:
        return 2.0 * v / w
    s = sqrt(s2)
    return (2.0 * atan2(s, w) / s) * v


def quaternion_multiply(a, b) -> np.ndarray:
    """Hamilton product a ⊗ b of [w, x, y, z] quaternions (any scalar type)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    # Written out: np.cross costs ~0.1 ms per call on 3-vectors, too much at 1 kHz.
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def quaternion_exp(rotvec) -> np.ndarray:
    """The unit quaternion of the rotation vector θ·axis, smooth through θ = 0."""
    rotvec = np.asarray(rotvec)
    t2 = rotvec @ rotvec
    if _value(t2) < 1e-18:
        return np.concatenate([[1.0 - t2 / 8.0], 0.5 * rotvec])
    t = sqrt(t2)
    return np.concatenate([[cos(t / 2)], (sin(t / 2) / t) * rotvec])


def quaternion_error(q_desired, q) -> np.ndarray:
    """Rotation vector (world frame) that turns q into q_desired: log(q_d ⊗ q*)."""
    conjugate = np.concatenate([[q[0]], -np.asarray(q[1:])])
    return rotation_vector(quaternion_multiply(q_desired, conjugate))


def rotation_error(R_desired, R) -> np.ndarray:
    """Rotation vector of ``R_desired · Rᵀ`` in the world frame (what turns R into R_desired)."""
    return rotation_vector((R_desired @ R.inverse()).ToQuaternion().wxyz())


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


class RobotModel:
    """Scalar-typed access to one controller plant: state in, kinematics and dynamics out.

    Args:
        plant_float: the finalized float controller plant (converted for AutoDiffXd).
        T: float or AutoDiffXd.
        tcp_frame: the frame whose pose and Jacobian the laws use (``tcp``).
        elbow_frame: an optional frame for the null-space elbow term.
    """

    def __init__(self, plant_float: MultibodyPlant, T, tcp_frame: str = "tcp",
                 elbow_frame: str = ""):
        self.T = T
        self.plant = plant_float if T == float else plant_float.ToAutoDiffXd()
        self.context = self.plant.CreateDefaultContext()
        self.nq = self.plant.num_positions()
        self.nv = self.plant.num_velocities()
        self.tcp = self.plant.GetFrameByName(tcp_frame)
        self.elbow = self.plant.GetFrameByName(elbow_frame) if elbow_frame else None
        self.world = self.plant.world_frame()
        self.payload = (self.plant.GetBodyByName("payload")
                        if self.plant.HasBodyNamed("payload") else None)
        self.effort_limits = np.array([
            self.plant.get_joint_actuator(i).effort_limit()
            for i in self.plant.GetJointActuatorIndices()])
        self.joint_damping = np.concatenate([
            self.plant.get_joint(j).default_damping_vector()
            for j in self.plant.GetJointIndices() if self.plant.get_joint(j).num_velocities()])
        self.Bt = plant_float.MakeActuationMatrix().T  # a permutation: Bᵀ = B⁻¹

    def set_state(self, x) -> None:
        self.plant.SetPositionsAndVelocities(self.context, x)

    def set_payload_mass(self, mass) -> None:
        if self.payload is not None:
            self.payload.SetMass(self.context, mass)

    def X_WT(self):
        return self.tcp.CalcPoseInWorld(self.context)

    def J_WT(self) -> np.ndarray:
        """6×nv spatial-velocity Jacobian of the TCP origin, rows [ω; v], in world."""
        return self.plant.CalcJacobianSpatialVelocity(
            self.context, JacobianWrtVariable.kV, self.tcp, np.zeros(3), self.world, self.world)

    def Jv_point(self, frame) -> np.ndarray:
        """3×nv translational Jacobian of a frame's origin, in world."""
        return self.plant.CalcJacobianTranslationalVelocity(
            self.context, JacobianWrtVariable.kV, frame, np.zeros(3), self.world, self.world)

    def mass_matrix(self) -> np.ndarray:
        return self.plant.CalcMassMatrix(self.context)

    def gravity(self) -> np.ndarray:
        """g(q) of the paper's convention (M q̈ + C q̇ + g = τ): the torque gravity needs."""
        return -self.plant.CalcGravityGeneralizedForces(self.context)

    def coriolis(self) -> np.ndarray:
        """C(q, q̇) q̇."""
        return self.plant.CalcBiasTerm(self.context)

    def generalized_to_actuation(self, tau) -> np.ndarray:
        return self.Bt @ tau
