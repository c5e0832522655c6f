"""Optional numba-compiled float path of :class:`ArmControlKernel`'s laws.

The laws live in the modules of their systems as scalar-generic functions of arrays
(:func:`~.tcp_kinematics.tcp_pose_and_velocity`, :func:`~.virtual_environment.wall_forces`,
:func:`~.desired_pose_integrator.desired_pose_step`,
:func:`~.cartesian_impedance_controller.impedance_torque`,
:func:`~.momentum_observer.observer_step`, :func:`~.collision_detector.detector_step`); that is
what the modular systems and the AutoDiffXd kernel run. On 3- to 7-vectors each numpy call
costs more than its arithmetic, so the fused kernel's float instance runs this compiled
transcription of the same equations when numba is installed: three calls per step instead of
about two hundred numpy and Python-scalar operations. ``tests/control/test_arm_control_kernel.py``
checks that both paths agree to 1e-10 on random states (walls, contact, collision, reflexes);
change a law there and here together.

Without numba (or with ``ASSISTIVE_DRAKE_NO_JIT=1``) :data:`AVAILABLE` is False and the kernel
runs the generic laws.
"""

import math
import os

import numpy as np

try:  # pragma: no cover - depends on the environment
    if os.environ.get("ASSISTIVE_DRAKE_NO_JIT", "") not in ("", "0"):
        raise ImportError("disabled by ASSISTIVE_DRAKE_NO_JIT")
    import numba
except ImportError:  # pragma: no cover
    numba = None

AVAILABLE = numba is not None
"""Whether the compiled path can be used."""

__all__ = ["AVAILABLE", "impedance_step", "integrator_parameters", "kernel_update",
           "state_laws"]


def _jit(function):
    return numba.njit(cache=True)(function) if AVAILABLE else function


def integrator_parameters(p) -> np.ndarray:
    """The :class:`DesiredPoseIntegratorParams` as the array :func:`kernel_update` takes."""
    zone = [0.0, 0.0, 0.0, 0.0] if p.slow_center is None else [1.0] + list(p.slow_center)
    return np.array([p.gain, p.speed_limit, p.angular_speed_limit, p.max_command,
                     p.max_angular_command, p.max_offset, p.max_angle_offset,
                     p.retract_speed, p.retract_distance, p.period] + zone
                    + [p.slow_radius, p.slow_ramp, p.slow_speed], dtype=float)


@_jit
def _qmul(a0, a1, a2, a3, b0, b1, b2, b3):
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0)


@_jit
def _qexp(x, y, z):
    t2 = x * x + y * y + z * z
    if t2 < 1e-18:
        return 1.0 - t2 / 8.0, 0.5 * x, 0.5 * y, 0.5 * z
    t = math.sqrt(t2)
    k = math.sin(t / 2) / t
    return math.cos(t / 2), k * x, k * y, k * z


@_jit
def _rotvec(w, x, y, z):
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    s2 = x * x + y * y + z * z
    if s2 < 1e-18:
        k = 2.0 / w
    else:
        s = math.sqrt(s2)
        k = 2.0 * math.atan2(s, w) / s
    return k * x, k * y, k * z


@_jit
def _qerr(d0, d1, d2, d3, q0, q1, q2, q3):
    w, x, y, z = _qmul(d0, d1, d2, d3, q0, -q1, -q2, -q3)
    return _rotvec(w, x, y, z)


@_jit
def _quat_from_R(R):
    r00, r01, r02 = R[0, 0], R[0, 1], R[0, 2]
    r10, r11, r12 = R[1, 0], R[1, 1], R[1, 2]
    r20, r21, r22 = R[2, 0], R[2, 1], R[2, 2]
    trace = r00 + r11 + r22
    if trace >= r00 and trace >= r11 and trace >= r22:
        w = 0.5 * math.sqrt(1.0 + trace)
        k = 0.25 / w
        q = (w, (r21 - r12) * k, (r02 - r20) * k, (r10 - r01) * k)
    elif r00 >= r11 and r00 >= r22:
        x = 0.5 * math.sqrt(1.0 + r00 - r11 - r22)
        k = 0.25 / x
        q = ((r21 - r12) * k, x, (r01 + r10) * k, (r02 + r20) * k)
    elif r11 >= r22:
        y = 0.5 * math.sqrt(1.0 - r00 + r11 - r22)
        k = 0.25 / y
        q = ((r02 - r20) * k, (r01 + r10) * k, y, (r12 + r21) * k)
    else:
        z = 0.5 * math.sqrt(1.0 - r00 - r11 + r22)
        k = 0.25 / z
        q = ((r10 - r01) * k, (r02 + r20) * k, (r12 + r21) * k, z)
    if q[0] < 0.0:
        return -q[0], -q[1], -q[2], -q[3]
    return q


@_jit
def state_laws(R, p, J, v, normals, offsets, planes, sphere_index, sphere_centers,
               sphere_radii, stiffness, damping):
    """:func:`tcp_pose_and_velocity` and :func:`wall_forces` (τ_VE generalized)."""
    X = np.empty(7)
    X[0], X[1], X[2], X[3] = _quat_from_R(R)
    X[4:7] = p
    V = J @ v
    m = stiffness.shape[0]
    distance = np.empty(m)
    n_all = np.zeros((m, 3))
    for k in range(planes.shape[0]):
        i = planes[k]
        distance[i] = normals[k, 0] * p[0] + normals[k, 1] * p[1] + normals[k, 2] * p[2] \
            - offsets[k]
        n_all[i] = normals[k]
    for k in range(sphere_index.shape[0]):
        i = sphere_index[k]
        o = p - sphere_centers[k]
        dist = math.sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2])
        distance[i] = dist - sphere_radii[k]
        if dist > 1e-9:
            n_all[i] = o / dist
        else:
            n_all[i, 0] = 1.0
    active = np.zeros(m)
    f = np.zeros(3)
    xdot = V[3:6]
    for i in range(m):
        if distance[i] < 0.0:
            active[i] = 1.0
            n = n_all[i]
            magnitude = stiffness[i] * (-distance[i]) - damping[i] * (
                xdot[0] * n[0] + xdot[1] * n[1] + xdot[2] * n[2])
            if magnitude > 0.0:
                f = f + magnitude * n
    tau = np.ascontiguousarray(J[3:6]).T @ f
    return X, V, f, tau, active


@_jit
def impedance_step(X, X_d, v, J, M, g, tau_ff, K, damping_ratio, elbow_on, J_e, p_e,
                   p_e_nominal, k_e, d_e, Bt, limits):
    """:func:`impedance_torque` then :func:`limit_torque`: (u, limited); M⁻¹ here."""
    M_inv = np.linalg.inv(M)
    norm = math.sqrt(X_d[0] * X_d[0] + X_d[1] * X_d[1] + X_d[2] * X_d[2] + X_d[3] * X_d[3])
    error = np.empty(6)
    error[0], error[1], error[2] = _qerr(X_d[0] / norm, X_d[1] / norm, X_d[2] / norm,
                                         X_d[3] / norm, X[0], X[1], X[2], X[3])
    error[3:6] = X_d[4:7] - X[4:7]
    JM = J @ M_inv
    Lambda = np.linalg.inv(JM @ J.T)
    D = (2.0 * damping_ratio) * np.sqrt(K * np.diag(Lambda))
    F = K * error - D * (J @ v)
    tau = g + tau_ff
    if elbow_on:
        y = J_e.T @ (k_e * (p_e_nominal - p_e) - d_e * (J_e @ v))
        F = F - Lambda @ (JM @ y)
        tau = tau + y
    tau = Bt @ (J.T @ F + tau)
    u = np.minimum(np.maximum(tau, -limits), limits)
    limited = False
    for i in range(tau.shape[0]):
        if abs(tau[i]) > limits[i]:
            limited = True
    return u, limited


@_jit
def _integrator(state, X, command, f_V, level, direction, p):
    gain, speed_limit, angular_speed_limit, max_command, max_angular_command = p[:5]
    max_offset, max_angle_offset, retract_speed, retract_distance, dt = p[5:10]
    book = state[7:13].copy()
    q, x = X[:4], X[4:7]
    q_d, p_d = state[:4].copy(), state[4:7].copy()
    w, vv = command[:3].copy(), command[3:6].copy()
    w2, v2 = w @ w, vv @ vv
    if (not (math.isfinite(w2) and math.isfinite(v2)) or v2 > max_command ** 2
            or w2 > max_angular_command ** 2):
        w, vv = np.zeros(3), np.zeros(3)
        w2 = v2 = 0.0
        book[0] += 1.0
    if p[10] > 0.5:  # the slow zone (speed_limit_at)
        d = math.sqrt((x[0] - p[11]) ** 2 + (x[1] - p[12]) ** 2 + (x[2] - p[13]) ** 2)
        rise = min(1.0, max(0.0, (d - p[14]) / p[15]))
        speed_limit = p[16] + (speed_limit - p[16]) * rise
    if v2 > speed_limit ** 2:
        vv = vv * (speed_limit / math.sqrt(vv @ vv))
    if w2 > angular_speed_limit ** 2:
        w = w * (angular_speed_limit / math.sqrt(w @ w))
    vv, w = vv * gain, w * gain
    blocked = book[3:6].copy()
    if level >= 1.0:
        if book[1] == 0.0:
            q_d, p_d = q.copy(), x.copy()
            book[1] = 1.0
        book[3:6] = direction
        blocked = direction.copy()
        if level >= 2.0:
            w = w * 0.0
            if book[2] < retract_distance:
                vv = direction * retract_speed
                book[2] += retract_speed * dt
            else:
                vv = vv * 0.0
    else:
        book[1] = 0.0
        book[2] = 0.0
    if level < 2.0 and blocked @ blocked > 0.0:
        if vv @ blocked < 0.0:
            vv, w = vv * 0.0, w * 0.0
        elif level < 1.0 and vv @ blocked > 0.0:
            book[3:6] = 0.0
    f2 = f_V @ f_V
    if f2 > 0.0 and f_V @ vv < 0.0:
        n = f_V * (1.0 / math.sqrt(f2))
        vv = vv - n * (vv @ n)
    p_d = p_d + vv * dt
    e0, e1, e2, e3 = _qexp(w[0] * dt, w[1] * dt, w[2] * dt)
    q0, q1, q2, q3 = _qmul(e0, e1, e2, e3, q_d[0], q_d[1], q_d[2], q_d[3])
    offset = p_d - x
    d2 = offset @ offset
    if d2 > max_offset ** 2:
        p_d = x + offset * (max_offset / math.sqrt(d2))
    r0, r1, r2 = _qerr(q0, q1, q2, q3, q[0], q[1], q[2], q[3])
    er2 = r0 * r0 + r1 * r1 + r2 * r2
    if er2 > max_angle_offset ** 2:
        k = max_angle_offset / math.sqrt(er2)
        e0, e1, e2, e3 = _qexp(r0 * k, r1 * k, r2 * k)
        q0, q1, q2, q3 = _qmul(e0, e1, e2, e3, q[0], q[1], q[2], q[3])
    norm = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    if q0 < 0:
        norm = -norm
    out = np.empty(13)
    out[0], out[1], out[2], out[3] = q0 / norm, q1 / norm, q2 / norm, q3 / norm
    out[4:7] = p_d
    out[7:13] = book
    return out


@_jit
def kernel_update(xd, X, command, f_V, M, v, tau_m, joint_damping, Mdot_v, Cv, g, J,
                  integrator, observer_gain, period, threshold, collision_factor,
                  release_ratio):
    """One period of the kernel: :func:`desired_pose_step`, :func:`observer_step` and
    :func:`detector_step`, each from the current state (layout of ArmControlKernel)."""
    n = v.shape[0]
    o, d = 13, 13 + 2 * n + 1
    out = np.empty(xd.shape[0])
    collision = xd[d:d + 4]
    out[:13] = _integrator(xd[:13], X, command, f_V, collision[0], collision[1:4].copy(),
                           integrator)
    # Observer.
    p = M @ v
    s, r, started = xd[o:o + n], xd[o + n:o + 2 * n], xd[o + 2 * n]
    if started == 0.0:
        out[o:o + n] = p
        out[o + n:o + 2 * n] = 0.0
        out[o + 2 * n] = 1.0
    else:
        s_next = s + period * (tau_m - joint_damping * v + (Mdot_v - Cv) - g + r)
        out[o:o + n] = s_next
        out[o + n:o + 2 * n] = observer_gain * (p - s_next)
        out[o + 2 * n] = started
    # Detector, on the observer's current output r.
    tau = r
    rho = 0.0
    finite = True
    for i in range(n):
        if not math.isfinite(tau[i]):
            finite = False
        else:
            rho = max(rho, abs(tau[i]) / threshold[i])
    level = collision[0]
    if not finite:
        level = max(level, 1.0)
    elif rho >= collision_factor:
        level = 2.0
    elif level == 2.0 and rho >= release_ratio * collision_factor:
        level = 2.0
    elif rho >= 1.0:
        level = 1.0
    elif level >= 1.0 and rho >= release_ratio:
        level = 1.0
    else:
        level = 0.0
    direction = collision[1:4].copy()
    if level >= 1.0 and finite:
        f = (np.linalg.inv(J @ J.T) @ (J @ tau))[3:6]
        norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
        if norm > 1e-9:
            direction = f / norm
    elif level == 0.0:
        direction = direction * 0.0
    out[d] = level
    out[d + 1:d + 4] = direction
    return out

