"""Kinematics and dynamics of a controller plant, for float and AutoDiffXd alike.

Not a system: the control laws of this package each own a :class:`RobotModel` of their
controller plant (``station.make_robot_plant(station, hand_joints=False,
payload_frame="tcp")``: the arm with the hand welded as one body and a ``payload`` body whose
mass the controller sets from its own parameters).

Poses travel between systems as 7-vectors ``[qw, qx, qy, qz, x, y, z]`` (Drake's free-body
order: unit quaternion, then position; :mod:`assistive_drake.pose` converts them) and spatial
velocities as ``[ω; v]`` (rotational first).
"""

import math
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import atan2, cos, inv, sin, sqrt
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from . import robot_model_jit

__all__ = ["RobotModel", "RobotKinematics", "quaternion_error", "quaternion_exp", "quaternion_from_rotation_matrix",
           "quaternion_multiply", "rotation_vector", "rotation_error", "scalar_value",
           "scalar_values", "with_base_motion"]


def _scalars(a) -> list:
    """The entries of a vector as Python scalars: floats on the float path (arithmetic on
    Python floats is several times faster than on numpy scalars), AutoDiffXd otherwise."""
    return a.tolist() if isinstance(a, np.ndarray) else list(a)


def _sqrt(x):
    return math.sqrt(x) if isinstance(x, float) else sqrt(x)


def _atan2(y, x):
    return math.atan2(y, x) if isinstance(y, float) and isinstance(x, float) else atan2(y, x)


def _cos(x):
    return math.cos(x) if isinstance(x, float) else cos(x)


def _sin(x):
    return math.sin(x) if isinstance(x, float) else sin(x)


def rotation_vector(wxyz) -> np.ndarray:
    """The rotation vector θ·axis of a unit quaternion, smooth through θ = 0.

    The usual ``2·atan2(|v|, w)·v/|v|`` has no derivative at |v| = 0; there the first-order
    form ``2·v/w`` has the right value and the right derivative (both are needed by
    ``Linearize`` at a rest pose).
    """
    w, x, y, z = _scalars(wxyz)
    if _value(w) < 0:  # q and -q are the same rotation: take the short way
        w, x, y, z = -w, -x, -y, -z
    s2 = x * x + y * y + z * z
    if _value(s2) < 1e-18:
        k = 2.0 / w
    else:
        s = _sqrt(s2)
        k = 2.0 * _atan2(s, w) / s
    return np.array([k * x, k * y, k * z])


def quaternion_multiply(a, b) -> np.ndarray:
    """Hamilton product a ⊗ b of [w, x, y, z] quaternions (any scalar type)."""
    aw, ax, ay, az = _scalars(a)
    bw, bx, by, bz = _scalars(b)
    # Written out: np.cross costs ~0.1 ms per call on 3-vectors, too much at 1 kHz.
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def quaternion_exp(rotvec) -> np.ndarray:
    """The unit quaternion of the rotation vector θ·axis, smooth through θ = 0."""
    x, y, z = _scalars(rotvec)
    t2 = x * x + y * y + z * z
    if _value(t2) < 1e-18:
        return np.array([1.0 - t2 / 8.0, 0.5 * x, 0.5 * y, 0.5 * z])
    t = _sqrt(t2)
    k = _sin(t / 2) / t
    return np.array([_cos(t / 2), k * x, k * y, k * z])


def quaternion_error(q_desired, q) -> np.ndarray:
    """Rotation vector (world frame) that turns q into q_desired: log(q_d ⊗ q*)."""
    w, x, y, z = _scalars(q)
    return rotation_vector(quaternion_multiply(q_desired, [w, -x, -y, -z]))


def rotation_error(R_desired, R) -> np.ndarray:
    """Rotation vector of ``R_desired · Rᵀ`` in the world frame (what turns R into R_desired)."""
    return rotation_vector((R_desired @ R.inverse()).ToQuaternion().wxyz())


def quaternion_from_rotation_matrix(R) -> np.ndarray:
    """[w, x, y, z] (w ≥ 0) of a rotation matrix given as a 3×3 array (any scalar type).

    Shepperd's method, the largest of w, x, y, z first (as Drake's ``ToQuaternion``); one
    array in, no binding call (``X.rotation().ToQuaternion().wxyz()`` is three).
    """
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = (
        R.tolist() if isinstance(R, np.ndarray) else R)
    trace = r00 + r11 + r22
    t, a, b, c = _value(trace), _value(r00), _value(r11), _value(r22)
    if t >= a and t >= b and t >= c:
        w = 0.5 * _sqrt(1.0 + trace)
        k = 0.25 / w
        q = [w, (r21 - r12) * k, (r02 - r20) * k, (r10 - r01) * k]
    elif a >= b and a >= c:
        x = 0.5 * _sqrt(1.0 + r00 - r11 - r22)
        k = 0.25 / x
        q = [(r21 - r12) * k, x, (r01 + r10) * k, (r02 + r20) * k]
    elif b >= c:
        y = 0.5 * _sqrt(1.0 - r00 + r11 - r22)
        k = 0.25 / y
        q = [(r02 - r20) * k, (r01 + r10) * k, y, (r12 + r21) * k]
    else:
        z = 0.5 * _sqrt(1.0 - r00 - r11 + r22)
        k = 0.25 / z
        q = [(r10 - r01) * k, (r02 + r20) * k, (r12 + r21) * k, z]
    if _value(q[0]) < 0.0:
        q = [-e for e in q]
    return np.array(q)


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def scalar_value(x) -> float:
    """The float value of a float or AutoDiffXd scalar."""
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def scalar_values(a) -> np.ndarray:
    """The float values of an array of floats or AutoDiffXd (a float array is returned as
    is: no copy, no Python loop, on the float path)."""
    a = np.asarray(a)
    if a.dtype != object:
        return a
    return np.array([_value(x) for x in a.flat]).reshape(a.shape)


class RobotKinematics(typing.NamedTuple):
    """What the control laws need of the arm at one state, computed once (one step).

    Generalized coordinates throughout (``RobotModel.Bt`` maps to actuation order). Fields a
    caller did not ask for are None.
    """
    q: np.ndarray
    v: np.ndarray
    R_WT: np.ndarray
    """3×3 rotation of the TCP in world."""
    p_WT: np.ndarray
    J_WT: np.ndarray
    """6×nv spatial-velocity Jacobian of the TCP origin, rows [ω; v], world frame."""
    M: typing.Optional[np.ndarray] = None
    M_inv: typing.Optional[np.ndarray] = None
    g: typing.Optional[np.ndarray] = None
    """g(q): the torque gravity needs (M q̈ + C q̇ + g = τ)."""
    Cv: typing.Optional[np.ndarray] = None
    """C(q, q̇) q̇."""
    Mdot_v: typing.Optional[np.ndarray] = None
    """Ṁ(q, q̇) q̇, a difference of M along q̇ (for the observer's Cᵀq̇ = Ṁq̇ − Cq̇)."""
    J_elbow: typing.Optional[np.ndarray] = None
    """3×nv translational Jacobian of the elbow frame's origin."""
    p_elbow: typing.Optional[np.ndarray] = None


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
        self._zero3 = np.zeros(3)
        self._axes = np.hstack([np.zeros((3, 1)), np.eye(3)])
        self._payload_mass = None
        # The compiled float path (robot_model_jit), where numba is there and the plant is a
        # tree of revolute and weld joints; it does not touch self.context.
        self._chain = (robot_model_jit.chain_model(plant_float, tcp_frame, elbow_frame)
                       if T == float else None)
        self._chain_payload = 0.0

    @property
    def compiled_chain(self):
        """The compiled model of the float path (:class:`.robot_model_jit.ChainModel`), or
        None (AutoDiffXd, numba missing, or a plant it does not apply to)."""
        return self._chain

    def set_state(self, x) -> None:
        self.plant.SetPositionsAndVelocities(self.context, x)

    def set_payload_mass(self, mass) -> None:
        """Sets the payload body's mass in the model's own (scratch) context; a float mass
        equal to the one already set costs no binding call."""
        if self.payload is None:
            return
        self._chain_payload = float(scalar_value(mass))
        if isinstance(mass, float) and self._payload_mass == mass:
            return
        self.payload.SetMass(self.context, mass)
        self._payload_mass = mass if isinstance(mass, float) else None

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

    MDOT_EPS = 1e-6
    """Step of the difference of M along q̇ (Ṁq̇)."""

    def mass_matrix_rate_times_v(self, q, v, M) -> np.ndarray:
        """Ṁ(q, q̇) q̇ ≈ (M(q + εq̇) − M(q)) q̇ / ε, given M = M(q); leaves the context at
        q + εq̇. (One-sided: one mass matrix less per step; its truncation error,
        ~ε|q̇|²|∂²M|, is below 1e-6 N·m at arm speeds.)"""
        eps = self.MDOT_EPS
        self.plant.SetPositions(self.context, q + eps * v)
        return (self.plant.CalcMassMatrix(self.context) - M) @ v / eps

    def kinematics(self, x, payload_kg=None, *, dynamics: bool = False,
                   mass_rate: bool = False, elbow: bool = False,
                   inverse: bool = True) -> RobotKinematics:
        """The TCP's pose and Jacobian at state ``x`` = [q; q̇] and, on request, the dynamics
        (M, M⁻¹, g, Cq̇), Ṁq̇ and the elbow's Jacobian and position, each from one binding call
        (the fused kernel's one cache entry per step). ``payload_kg``: the mass at the TCP
        (None: keep what the context has). ``inverse=False``: no M⁻¹ (a caller that
        inverts M itself). On the float path with numba, one compiled call
        (:mod:`.robot_model_jit`; Ṁq̇ exact there) that leaves ``self.context`` as it was."""
        plant, context = self.plant, self.context
        n = self.nq
        x = np.asarray(x)
        q, v = x[:n], x[n:]
        if self._chain is not None:
            return self._compiled_kinematics(q, v, payload_kg, dynamics or mass_rate,
                                             mass_rate, elbow and self.elbow is not None,
                                             inverse)
        plant.SetPositionsAndVelocities(context, x)
        if payload_kg is not None:
            self.set_payload_mass(payload_kg)
        # The TCP's origin and unit axes in world, one call: R = [p(e_x), p(e_y), p(e_z)] − p.
        P = plant.CalcPointsPositions(context, self.tcp, self._axes, self.world)
        p_WT = P[:, 0]
        R_WT = P[:, 1:] - p_WT[:, None]
        J = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, self.tcp, self._zero3, self.world, self.world)
        M = M_inv = g = Cv = Mdot_v = J_e = p_e = None
        if elbow and self.elbow is not None:
            J_e = plant.CalcJacobianTranslationalVelocity(
                context, JacobianWrtVariable.kV, self.elbow, self._zero3, self.world,
                self.world)
            p_e = plant.CalcPointsPositions(context, self.elbow, self._zero3,
                                            self.world)[:, 0]
        if dynamics or mass_rate:
            M = plant.CalcMassMatrix(context)
            M_inv = inv(M) if inverse else None
            g = -plant.CalcGravityGeneralizedForces(context)
            Cv = plant.CalcBiasTerm(context)
        if mass_rate:
            Mdot_v = self.mass_matrix_rate_times_v(q, v, M)
        return RobotKinematics(q, v, R_WT, p_WT, J, M, M_inv, g, Cv, Mdot_v, J_e, p_e)

    def _compiled_kinematics(self, q, v, payload_kg, dynamics, mass_rate, elbow, inverse):
        if payload_kg is not None and self.payload is not None:
            self._chain_payload = float(payload_kg)
        R_WT, p_WT, J, M, g, Cv, Mdot_v, J_e, p_e = self._chain.evaluate(
            q, v, self._chain_payload, dynamics, elbow)
        if not dynamics:
            M = g = Cv = None
        return RobotKinematics(q, v, R_WT, p_WT, J, M,
                               inv(M) if dynamics and inverse else None, g, Cv,
                               Mdot_v if mass_rate else None,
                               J_e if elbow else None, p_e if elbow else None)


def with_base_motion(k: RobotKinematics, port, context) -> RobotKinematics:
    """``k`` with the torque on an optional ``base_motion_torque`` input port added to g(q)
    (the arm's model on a moving base: :class:`~assistive_drake.base.BaseMotionTorque`);
    ``k`` itself while the port is not connected."""
    if not port.HasValue(context):
        return k
    return k._replace(g=k.g + port.Eval(context))
