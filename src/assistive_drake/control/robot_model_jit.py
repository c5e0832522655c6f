"""Optional numba-compiled kinematics and dynamics of a controller plant (float only).

:class:`~.robot_model.RobotModel` computes the TCP pose and Jacobian, M, g, C(q, q̇)q̇, Ṁq̇
and the elbow's Jacobian with Drake's multibody calls: about ten binding calls, ~70 µs of
the 1 kHz kernel's step. On its float path it runs this transcription instead when the
controller plant is a tree of revolute and weld joints (the arm with its hand as one body and
the ``payload`` point mass; anything else keeps Drake's calls): one compiled call.

The equations, all quantities in world, for body ``b`` with centre of mass ``c_b``, mass
``m_b``, rotational inertia ``I_b`` about ``c_b``, and the revolute joints ``j`` between it
and the world (axis ``a_j`` through the point ``o_j``):

    Jω_b[:, j] = a_j,   Jv_b[:, j] = a_j × (c_b − o_j)
    M  = Σ_b m_b Jv_bᵀ Jv_b + Jω_bᵀ I_b Jω_b (+ the actuators' reflected inertia)
    g  = −Σ_b m_b Jv_bᵀ g_W                       (the torque gravity needs)
    Cq̇ = Σ_b m_b Jv_bᵀ ā_b + Jω_bᵀ (I_b ᾱ_b + ω_b × I_b ω_b)
    Ṁq̇ = Σ_b m_b (J̇v_bᵀ v_b + Jv_bᵀ ā_b) + J̇ω_bᵀ I_b ω_b + Jω_bᵀ (ω_b × I_b ω_b + I_b ᾱ_b)

with ā, ᾱ the accelerations at q̈ = 0 (propagated outward: ᾱ_b = ᾱ_p + ω_p × a_j q̇_j),
ȧ_j = ω_p × a_j and J̇v[:, j] = ȧ_j × (c − o_j) + a_j × (v_c − v_o_j). Ṁq̇ is exact here;
the Drake path takes a one-sided difference of M along q̇ (its error ~1e-6 N·m at arm
speeds). ``tests/control/test_robot_model_jit.py`` checks every output against Drake's
(Ṁq̇ against AutoDiffXd) to 1e-10 on random states.
"""

import numpy as np
from pydrake.multibody.tree import JointIndex, RevoluteJoint, WeldJoint

from . import kernel_jit

__all__ = ["AVAILABLE", "ChainModel", "chain_model"]

AVAILABLE = kernel_jit.AVAILABLE
"""Whether numba is there (and not disabled by ``ASSISTIVE_DRAKE_NO_JIT``)."""


class ChainModel:
    """The plant's tree as arrays, and the compiled evaluation of it."""

    def __init__(self, parent, dof, X_PF, axis, X_MB, mass, com, I_cm, payload, tcp, X_BT,
                 elbow, X_BE, gravity, reflected, positions):
        self.args = (parent, dof, X_PF, axis, X_MB, mass, com, I_cm, payload, tcp, X_BT,
                     elbow, X_BE, gravity, reflected)
        self.nv = int(reflected.shape[0])
        self._positions = positions

    def frame_points(self, plant, names) -> tuple:
        """(bodies, points) of frames of ``plant`` (the plant this model was made of), for
        :meth:`point_jacobians`."""
        frames = [plant.GetFrameByName(name) for name in names]
        bodies = np.array([self._positions[f.body().index()] for f in frames], dtype=np.int64)
        points = np.array([f.GetFixedPoseInBodyFrame().translation() for f in frames])
        return bodies, points

    def point_jacobians(self, q, frame_points: tuple) -> np.ndarray:
        """(frames × 3 × nv): the translational Jacobians, in world, of the frames' origins
        (:meth:`frame_points`) at positions ``q``."""
        parent, dof, X_PF, axis, X_MB = self.args[:5]
        return _point_jacobians(np.ascontiguousarray(q, dtype=float), parent, dof, X_PF, axis,
                                X_MB, *frame_points)

    def evaluate(self, q, v, payload_kg: float, dynamics: bool, elbow: bool):
        """(R_WT, p_WT, J_WT, M, g, Cq̇, Ṁq̇, J_elbow, p_elbow); M ... Ṁq̇ are zeros without
        ``dynamics``, the elbow's without ``elbow``."""
        return _evaluate(np.ascontiguousarray(q, dtype=float),
                         np.ascontiguousarray(v, dtype=float), float(payload_kg), dynamics,
                         elbow, *self.args)


def _matrix(X) -> np.ndarray:
    return np.asarray(X.GetAsMatrix4())


def chain_model(plant, tcp_frame: str = "", elbow_frame: str = "") -> "ChainModel | None":
    """The compiled model of a finalized float plant (its TCP: ``tcp_frame``, or the last
    body's frame without one), or None where it does not apply (numba
    missing or disabled, a joint other than revolute or weld, q ≠ v, a payload body that is
    not a point mass)."""
    if not AVAILABLE or plant.num_positions() != plant.num_velocities():
        return None
    context = plant.CreateDefaultContext()
    world = plant.world_body().index()
    inboard = {}
    for j in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(j))
        if not isinstance(joint, (RevoluteJoint, WeldJoint)):
            return None
        inboard[joint.child_body().index()] = joint
    order, depth = [], {world: 0}
    pending = sorted(inboard, key=int)
    while pending:  # parents before children
        ready = [b for b in pending if inboard[b].parent_body().index() in depth]
        if not ready:
            return None
        for b in ready:
            depth[b] = depth[inboard[b].parent_body().index()] + 1
            order.append(b)
        pending = [b for b in pending if b not in depth]
    position = {b: k for k, b in enumerate(order)}
    n = len(order)
    parent = np.full(n, -1, dtype=np.int64)
    dof = np.full(n, -1, dtype=np.int64)
    X_PF, X_MB = np.zeros((n, 4, 4)), np.zeros((n, 4, 4))
    axis, com, mass, I_cm = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), np.zeros((n, 3, 3))
    payload = -1
    for k, b in enumerate(order):
        joint, body = inboard[b], plant.get_body(b)
        p = joint.parent_body().index()
        parent[k] = -1 if p == world else position[p]
        X_PF[k] = _matrix(joint.frame_on_parent().GetFixedPoseInBodyFrame())
        if isinstance(joint, WeldJoint):  # F and M are X_FM apart: fold it into X_PF
            X_PF[k] = X_PF[k] @ _matrix(joint.X_FM())
        X_MB[k] = _matrix(joint.frame_on_child().GetFixedPoseInBodyFrame().inverse())
        if isinstance(joint, RevoluteJoint):
            dof[k] = joint.velocity_start()
            axis[k] = joint.revolute_axis()
        M_BBo = body.CalcSpatialInertiaInBodyFrame(context)
        mass[k] = M_BBo.get_mass()
        com[k] = M_BBo.get_com()
        I_cm[k] = M_BBo.Shift(com[k]).CalcRotationalInertia().CopyToFullMatrix3()
        if body.name() == "payload":
            if np.any(com[k]) or np.any(I_cm[k]):
                return None
            payload = k
    reflected = np.zeros(plant.num_velocities())
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        reflected[actuator.joint().velocity_start()] += actuator.default_reflected_inertia()

    def frame(name):
        if not name:
            return -1, np.eye(4)
        f = plant.GetFrameByName(name)
        if f.body().index() == world:
            raise ValueError(f"chain_model: frame {name!r} is on the world")
        return position[f.body().index()], _matrix(f.GetFixedPoseInBodyFrame())

    tcp, X_BT = frame(tcp_frame) if tcp_frame else (n - 1, np.eye(4))  # none: the last body
    elbow, X_BE = frame(elbow_frame)
    gravity = np.asarray(plant.gravity_field().gravity_vector(), dtype=float)
    return ChainModel(parent, dof, X_PF, axis, X_MB, mass, com, I_cm, payload, tcp, X_BT,
                      elbow, X_BE, gravity, reflected, position)


def _jit(function):
    import numba
    return numba.njit(cache=True)(function)


if AVAILABLE:
    @_jit
    def _cross(a0, a1, a2, b0, b1, b2):
        return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0

    @_jit
    def _mv(A, x0, x1, x2):
        return (A[0, 0] * x0 + A[0, 1] * x1 + A[0, 2] * x2,
                A[1, 0] * x0 + A[1, 1] * x1 + A[1, 2] * x2,
                A[2, 0] * x0 + A[2, 1] * x1 + A[2, 2] * x2)

    @_jit
    def _mm(A, B, out):
        for i in range(3):
            for j in range(3):
                out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]

    @_jit
    def _rotation(axis, angle, out):
        x, y, z = axis[0], axis[1], axis[2]
        c, s = np.cos(angle), np.sin(angle)
        t = 1.0 - c
        out[0, 0], out[0, 1], out[0, 2] = t * x * x + c, t * x * y - s * z, t * x * z + s * y
        out[1, 0], out[1, 1], out[1, 2] = t * x * y + s * z, t * y * y + c, t * y * z - s * x
        out[2, 0], out[2, 1], out[2, 2] = t * x * z - s * y, t * y * z + s * x, t * z * z + c

    @_jit
    def _tree(q, v, parent, dof, X_PF, axis, X_MB):
        """Poses, velocities and q̈ = 0 accelerations of every body, and the joints' axes,
        origins, ȧ and origin velocities, in world; anc[k, j]: joint j is between body k and
        the world."""
        nb, nv = parent.shape[0], v.shape[0]
        R = np.empty((nb, 3, 3))
        p, w, vo = np.empty((nb, 3)), np.empty((nb, 3)), np.empty((nb, 3))
        al, ac = np.empty((nb, 3)), np.empty((nb, 3))  # ᾱ and the origin's ā (q̈ = 0)
        aj, oj = np.zeros((nv, 3)), np.zeros((nv, 3))  # joint axes and origins, world
        adj, voj = np.zeros((nv, 3)), np.zeros((nv, 3))  # ȧ_j, velocity of o_j
        anc = np.zeros((nb, nv), dtype=np.bool_)
        RF, RM, Rq = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
        eye = np.eye(3)
        for k in range(nb):
            P = parent[k]
            if P >= 0:
                RP = R[P]
                p0, p1, p2 = p[P, 0], p[P, 1], p[P, 2]
                w0, w1, w2 = w[P, 0], w[P, 1], w[P, 2]
                v0, v1, v2 = vo[P, 0], vo[P, 1], vo[P, 2]
                l0, l1, l2 = al[P, 0], al[P, 1], al[P, 2]
                c0, c1, c2 = ac[P, 0], ac[P, 1], ac[P, 2]
                anc[k] = anc[P]
            else:
                RP = eye
                p0 = p1 = p2 = w0 = w1 = w2 = v0 = v1 = v2 = 0.0
                l0 = l1 = l2 = c0 = c1 = c2 = 0.0
            _mm(RP, X_PF[k], RF)
            r0, r1, r2 = _mv(RP, X_PF[k, 0, 3], X_PF[k, 1, 3], X_PF[k, 2, 3])
            o0, o1, o2 = p0 + r0, p1 + r1, p2 + r2
            x0, x1, x2 = _cross(w0, w1, w2, r0, r1, r2)
            u0, u1, u2 = v0 + x0, v1 + x1, v2 + x2  # velocity of the joint origin
            y0, y1, y2 = _cross(l0, l1, l2, r0, r1, r2)
            z0, z1, z2 = _cross(w0, w1, w2, x0, x1, x2)
            b0, b1, b2 = c0 + y0 + z0, c1 + y1 + z1, c2 + y2 + z2  # its ā
            i = dof[k]
            if i >= 0:
                _rotation(axis[k], q[i], Rq)
                _mm(RF, Rq, RM)
                a0, a1, a2 = _mv(RF, axis[k, 0], axis[k, 1], axis[k, 2])
                d0, d1, d2 = _cross(w0, w1, w2, a0, a1, a2)
                aj[i, 0], aj[i, 1], aj[i, 2] = a0, a1, a2
                oj[i, 0], oj[i, 1], oj[i, 2] = o0, o1, o2
                voj[i, 0], voj[i, 1], voj[i, 2] = u0, u1, u2
                adj[i, 0], adj[i, 1], adj[i, 2] = d0, d1, d2
                anc[k, i] = True
                w0, w1, w2 = w0 + a0 * v[i], w1 + a1 * v[i], w2 + a2 * v[i]
                l0, l1, l2 = l0 + d0 * v[i], l1 + d1 * v[i], l2 + d2 * v[i]
            else:
                RM[:, :] = RF
            _mm(RM, X_MB[k], R[k])
            r0, r1, r2 = _mv(RM, X_MB[k, 0, 3], X_MB[k, 1, 3], X_MB[k, 2, 3])
            p[k, 0], p[k, 1], p[k, 2] = o0 + r0, o1 + r1, o2 + r2
            w[k, 0], w[k, 1], w[k, 2] = w0, w1, w2
            al[k, 0], al[k, 1], al[k, 2] = l0, l1, l2
            x0, x1, x2 = _cross(w0, w1, w2, r0, r1, r2)
            vo[k, 0], vo[k, 1], vo[k, 2] = u0 + x0, u1 + x1, u2 + x2
            y0, y1, y2 = _cross(l0, l1, l2, r0, r1, r2)
            z0, z1, z2 = _cross(w0, w1, w2, x0, x1, x2)
            ac[k, 0], ac[k, 1], ac[k, 2] = b0 + y0 + z0, b1 + y1 + z1, b2 + y2 + z2
        return R, p, w, vo, al, ac, aj, oj, adj, voj, anc

    @_jit
    def _point_jacobian(anc, aj, oj, k, x0, x1, x2, out):
        """out (3×nv) ← the translational Jacobian of the world point x on body k."""
        for j in range(aj.shape[0]):
            if anc[k, j]:
                out[0, j], out[1, j], out[2, j] = _cross(
                    aj[j, 0], aj[j, 1], aj[j, 2], x0 - oj[j, 0], x1 - oj[j, 1], x2 - oj[j, 2])

    @_jit
    def _point_jacobians(q, parent, dof, X_PF, axis, X_MB, bodies, points):
        R, p, _, _, _, _, aj, oj, _, _, anc = _tree(q, np.zeros(q.shape[0]), parent, dof,
                                                   X_PF, axis, X_MB)
        out = np.zeros((bodies.shape[0], 3, q.shape[0]))
        for f in range(bodies.shape[0]):
            k = bodies[f]
            t0, t1, t2 = _mv(R[k], points[f, 0], points[f, 1], points[f, 2])
            _point_jacobian(anc, aj, oj, k, p[k, 0] + t0, p[k, 1] + t1, p[k, 2] + t2, out[f])
        return out

    @_jit
    def _evaluate(q, v, payload_kg, dynamics, want_elbow, parent, dof, X_PF, axis, X_MB,
                  mass, com, I_cm, payload, tcp, X_BT, elbow, X_BE, gravity, reflected):
        nv = reflected.shape[0]
        R, p, w, vo, al, ac, aj, oj, adj, voj, anc = _tree(q, v, parent, dof, X_PF, axis,
                                                           X_MB)
        nb = parent.shape[0]
        R_WT = np.empty((3, 3))
        _mm(R[tcp], X_BT, R_WT)
        t0, t1, t2 = _mv(R[tcp], X_BT[0, 3], X_BT[1, 3], X_BT[2, 3])
        p_WT = np.array([p[tcp, 0] + t0, p[tcp, 1] + t1, p[tcp, 2] + t2])
        J = np.zeros((6, nv))
        for j in range(nv):
            if anc[tcp, j]:
                J[0, j], J[1, j], J[2, j] = aj[j, 0], aj[j, 1], aj[j, 2]
        _point_jacobian(anc, aj, oj, tcp, p_WT[0], p_WT[1], p_WT[2], J[3:])
        J_e, p_e = np.zeros((3, nv)), np.zeros(3)
        if want_elbow and elbow >= 0:
            t0, t1, t2 = _mv(R[elbow], X_BE[0, 3], X_BE[1, 3], X_BE[2, 3])
            p_e[0], p_e[1], p_e[2] = p[elbow, 0] + t0, p[elbow, 1] + t1, p[elbow, 2] + t2
            _point_jacobian(anc, aj, oj, elbow, p_e[0], p_e[1], p_e[2], J_e)
        M, g, Cv, Mdv = np.zeros((nv, nv)), np.zeros(nv), np.zeros(nv), np.zeros(nv)
        if not dynamics:
            return R_WT, p_WT, J, M, g, Cv, Mdv, J_e, p_e
        for j in range(nv):
            M[j, j] = reflected[j]
        Jv, IJw = np.zeros((nv, 3)), np.zeros((nv, 3))
        RI, IW = np.empty((3, 3)), np.empty((3, 3))
        for k in range(nb):
            m = payload_kg if k == payload else mass[k]
            Rk = R[k]
            r0, r1, r2 = _mv(Rk, com[k, 0], com[k, 1], com[k, 2])
            e0, e1, e2 = p[k, 0] + r0, p[k, 1] + r1, p[k, 2] + r2  # the centre of mass
            _mm(Rk, I_cm[k], RI)
            for i in range(3):
                for j in range(3):
                    IW[i, j] = RI[i, 0] * Rk[j, 0] + RI[i, 1] * Rk[j, 1] + RI[i, 2] * Rk[j, 2]
            w0, w1, w2 = w[k, 0], w[k, 1], w[k, 2]
            l0, l1, l2 = al[k, 0], al[k, 1], al[k, 2]
            x0, x1, x2 = _cross(w0, w1, w2, r0, r1, r2)
            vc0, vc1, vc2 = vo[k, 0] + x0, vo[k, 1] + x1, vo[k, 2] + x2
            y0, y1, y2 = _cross(l0, l1, l2, r0, r1, r2)
            z0, z1, z2 = _cross(w0, w1, w2, x0, x1, x2)
            ac0, ac1, ac2 = ac[k, 0] + y0 + z0, ac[k, 1] + y1 + z1, ac[k, 2] + y2 + z2
            h0, h1, h2 = _mv(IW, w0, w1, w2)  # I ω
            s0, s1, s2 = _cross(w0, w1, w2, h0, h1, h2)
            n0, n1, n2 = _mv(IW, l0, l1, l2)
            n0, n1, n2 = n0 + s0, n1 + s1, n2 + s2  # I ᾱ + ω × I ω
            for j in range(nv):
                if not anc[k, j]:
                    continue
                a0, a1, a2 = aj[j, 0], aj[j, 1], aj[j, 2]
                d0, d1, d2 = e0 - oj[j, 0], e1 - oj[j, 1], e2 - oj[j, 2]
                Jv[j, 0], Jv[j, 1], Jv[j, 2] = _cross(a0, a1, a2, d0, d1, d2)
                IJw[j, 0], IJw[j, 1], IJw[j, 2] = _mv(IW, a0, a1, a2)
                g[j] -= m * (Jv[j, 0] * gravity[0] + Jv[j, 1] * gravity[1]
                             + Jv[j, 2] * gravity[2])
                bias = m * (Jv[j, 0] * ac0 + Jv[j, 1] * ac1 + Jv[j, 2] * ac2) \
                    + a0 * n0 + a1 * n1 + a2 * n2
                Cv[j] += bias
                # J̇v[:, j] = ȧ_j × (c − o_j) + a_j × (v_c − v_oj)
                f0, f1, f2 = _cross(adj[j, 0], adj[j, 1], adj[j, 2], d0, d1, d2)
                t0, t1, t2 = _cross(a0, a1, a2, vc0 - voj[j, 0], vc1 - voj[j, 1],
                                    vc2 - voj[j, 2])
                Mdv[j] += bias + m * ((f0 + t0) * vc0 + (f1 + t1) * vc1 + (f2 + t2) * vc2) \
                    + adj[j, 0] * h0 + adj[j, 1] * h1 + adj[j, 2] * h2
                for i in range(j + 1):
                    if anc[k, i]:
                        M[i, j] += m * (Jv[i, 0] * Jv[j, 0] + Jv[i, 1] * Jv[j, 1]
                                        + Jv[i, 2] * Jv[j, 2]) \
                            + aj[i, 0] * IJw[j, 0] + aj[i, 1] * IJw[j, 1] + aj[i, 2] * IJw[j, 2]
        for j in range(nv):
            for i in range(j):
                M[j, i] = M[i, j]
        return R_WT, p_WT, J, M, g, Cv, Mdv, J_e, p_e
