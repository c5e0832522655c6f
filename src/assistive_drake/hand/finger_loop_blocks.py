"""The hand's 1 kHz finger loop as state-space matrices for Drake's C++ blocks.

Pure functions of the parameters of :class:`FingerPdCascade` (D8, D9),
:class:`FingerJointDrive` (first-order lag), :class:`FingerTorqueSensor` and the grasp check's
torque low-pass: each returns the (A, B, C, D) of a discrete ``LinearSystem`` at the loop's
period that computes exactly what the Python system's update computes (the drive's effort
limit is a ``Saturation`` in front of its lag). The hand driver
(:mod:`assistive_drake.drivers.hand`, ``cascade: {loop: linear}``) wires them; the Python
systems stay the reference (``tests/hand/test_finger_loop_blocks.py``: equal to 1e-9).
"""

import numpy as np

__all__ = ["cascade_state_space", "drive_state_space", "sensor_state_space",
           "torque_filter_state_space"]


def cascade_state_space(kp, kd, k_t: float, k_j: float, period: float):
    """(A, B, C, D) of the finger PD cascade, state [τ_fm; τ_f(k−1)], input
    [q; q̇; q_fd; τ_f], output τ_fm (the state, as ``FingerPdCascade``'s
    ``commanded_torque``)::

        τ_fd = K_P (q_fd − q) − K_D q̇                                      (D8)
        τ_fm[k+1] = τ_fd + K_T (τ_fd − τ_f) − K_J (τ_f − τ_f[k−1]) / h       (D9)
    """
    kp, kd = (np.asarray(x, dtype=float).reshape(-1) for x in (kp, kd))
    n = kp.size
    I, Z = np.eye(n), np.zeros((n, n))
    g = 1.0 + k_t
    A = np.block([[Z, (k_j / period) * I], [Z, Z]])
    B = np.block([[-g * np.diag(kp), -g * np.diag(kd), g * np.diag(kp),
                   -(k_t + k_j / period) * I],
                  [Z, Z, Z, I]])
    C = np.block([[I, Z]])
    D = np.zeros((n, 4 * n))
    return A, B, C, D


def drive_state_space(num_joints: int, time_constant: float, period: float):
    """(A, B, C, D) of the drive lag τ[k+1] = τ + α (u − τ), α = 1 − exp(−h/T), output τ
    (u: the saturated command)."""
    alpha = 1.0 if time_constant == 0 else 1.0 - float(np.exp(-period / time_constant))
    I = np.eye(num_joints)
    return (1.0 - alpha) * I, alpha * I, I, np.zeros((num_joints, num_joints))


def sensor_state_space(num_joints: int, noise_std: float = 0.0):
    """(A, B, C, D) of the torque sensor τ_f[k+1] = −τ_c[k] + σ w[k], output τ_f; input
    τ_c, or [τ_c; w] (w unit white noise) when ``noise_std`` > 0."""
    n = num_joints
    I, Z = np.eye(n), np.zeros((n, n))
    B = -I if noise_std == 0 else np.hstack([-I, noise_std * I])
    return Z, B, I, np.zeros((n, B.shape[1]))


def torque_filter_state_space(num_joints: int, beta: float):
    """(A, B, C, D) of the grasp check's low-pass f[k+1] = f + β (τ − f) whose output is the
    *new* value f[k+1] (direct feedthrough of τ, the sensor's state output: no loop), as
    ``FrictionConeGraspCheck`` uses it at step k."""
    I = np.eye(num_joints)
    return (1.0 - beta) * I, beta * I, (1.0 - beta) * I, beta * I
