"""The fused kernel's compiled calls on per-context buffers (float path with numba).

One compiled call per cache entry of :class:`~.arm_control_kernel.ArmControlKernel`, writing
into a buffer that the cache value owns (one per context: Drake deep-copies it with the
context), so no arrays are made or boxed per step; on 7 joints each returned array costs
about as much as its arithmetic. The maths is :mod:`.robot_model_jit`'s and :mod:`.kernel_jit`'s
(called, not copied).
"""

import numpy as np

from .kernel_jit import AVAILABLE, _jit, impedance_step, kernel_update, state_laws

__all__ = ["AVAILABLE", "KINEMATICS_FIELDS", "impedance_into", "kernel_update_from",
           "kinematics_and_walls", "kinematics_layout"]

#: The fields of the kinematics buffer of :func:`kinematics_and_walls`, in order, with their
#: shapes for n joints and m walls.
KINEMATICS_FIELDS = (("X", (7,)), ("V", (6,)), ("f", (3,)), ("tau", ("n",)),
                     ("active", ("m",)), ("q", ("n",)), ("v", ("n",)), ("R", (3, 3)),
                     ("p", (3,)), ("J", (6, "n")), ("M", ("n", "n")), ("g", ("n",)),
                     ("Cv", ("n",)), ("Mdv", ("n",)), ("J_e", (3, "n")), ("p_e", (3,)))
_X, _V, _F, _TAU, _ACTIVE, _Q, _VEL, _R, _P, _J, _M, _G, _CV, _MDV, _JE, _PE = range(16)


def kinematics_layout(n: int, m: int) -> tuple[np.ndarray, dict]:
    """(starts, shapes): the start of each :data:`KINEMATICS_FIELDS` entry in the buffer
    (and its end, last) as int64, and name → concrete shape."""
    shapes = {name: tuple(n if d == "n" else m if d == "m" else d for d in shape)
              for name, shape in KINEMATICS_FIELDS}
    sizes = [int(np.prod(shape)) for shape in shapes.values()]
    return np.cumsum([0] + sizes).astype(np.int64), shapes


if AVAILABLE:
    from .robot_model_jit import _evaluate

    @_jit
    def kinematics_and_walls(x, payload_kg, base_torque, want_elbow, layout, parent, dof,
                             X_PF, axis, X_MB, mass, com, I_cm, payload, tcp, X_BT, elbow, X_BE,
                             gravity, reflected, normals, offsets, planes, sphere_index,
                             sphere_centers, sphere_radii, stiffness, damping, out):
        """The kinematics and dynamics of state ``x`` (:func:`robot_model_jit._evaluate`,
        g plus ``base_torque``) and :func:`state_laws`, into ``out`` (layout
        :func:`kinematics_layout`)."""
        n = base_torque.shape[0]
        q, v = x[:n].copy(), x[n:2 * n].copy()
        R, p, J, M, g, Cv, Mdv, J_e, p_e = _evaluate(
            q, v, payload_kg, True, want_elbow, parent, dof, X_PF, axis, X_MB, mass, com,
            I_cm, payload, tcp, X_BT, elbow, X_BE, gravity, reflected)
        X, V, f, tau, active = state_laws(R, p, J, v, normals, offsets, planes, sphere_index,
                                          sphere_centers, sphere_radii, stiffness, damping)
        for k, a in ((_X, X), (_V, V), (_F, f), (_TAU, tau), (_ACTIVE, active), (_Q, q),
                     (_VEL, v), (_P, p), (_G, g + base_torque), (_CV, Cv), (_MDV, Mdv),
                     (_PE, p_e)):
            out[layout[k]:layout[k + 1]] = a
        for k, a in ((_R, R), (_J, J), (_M, M), (_JE, J_e)):
            out[layout[k]:layout[k + 1]] = a.ravel()

    @_jit
    def _fields(kin, layout, n):
        """(X, v, J, M, g, τ_VE, J_e, p_e, f_V, Ṁq̇, Cq̇): views of the kinematics buffer."""
        def field(k):
            return kin[layout[k]:layout[k + 1]]
        return (field(_X), field(_VEL), field(_J).reshape((6, n)), field(_M).reshape((n, n)),
                field(_G), field(_TAU), field(_JE).reshape((3, n)), field(_PE), field(_F),
                field(_MDV), field(_CV))

    @_jit
    def impedance_into(kin, layout, xd, K, damping_ratio, elbow_on, p_e_nominal, k_e, d_e,
                       Bt, limits, out):
        """:func:`impedance_step` on the kinematics buffer ``kin`` and the desired pose
        ``xd[:7]``: ``out[:n]`` ← u, ``out[n]`` ← 1 if limited else 0."""
        n = limits.shape[0]
        X, v, J, M, g, tau_VE, J_e, p_e, _, _, _ = _fields(kin, layout, n)
        u, limited = impedance_step(X, xd[:7], v, J, M, g, tau_VE, K, damping_ratio, elbow_on,
                                    J_e, p_e, p_e_nominal, k_e, d_e, Bt, limits)
        out[:n] = u
        out[n] = 1.0 if limited else 0.0

    @_jit
    def kernel_update_from(xd, kin, layout, command, tau_m, joint_damping, integrator,
                           observer_gain, period, threshold, collision_factor, release_ratio):
        """:func:`kernel_update` on the kinematics buffer ``kin``."""
        X, v, J, M, g, _, _, _, f_V, Mdot_v, Cv = _fields(kin, layout, tau_m.shape[0])
        return kernel_update(xd, X, command, f_V, M, v, tau_m, joint_damping, Mdot_v, Cv, g, J,
                             integrator, observer_gain, period, threshold, collision_factor,
                             release_ratio)
