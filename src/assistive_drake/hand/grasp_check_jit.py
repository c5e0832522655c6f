"""Optional numba-compiled float path of :class:`FrictionConeGraspCheck`'s estimate and
classification (the 200 Hz part of the hand's loop).

:meth:`FrictionConeGraspCheck.estimate_forces` and :meth:`~FrictionConeGraspCheck.classify`
are the laws, written with numpy; on five 3-vectors each numpy call costs more than its
arithmetic, so the check runs this transcription of the same equations in one compiled call
when numba is installed (the kernel's :mod:`~assistive_drake.control.kernel_jit` switch:
``ASSISTIVE_DRAKE_NO_JIT=1`` turns both off). ``tests/hand/test_friction_cone_grasp_check.py``
checks that both agree to 1e-10 on random postures, torques and desired forces, non-finite
ones included; change a law there and here together.
"""

import math

import numpy as np

from ..control.kernel_jit import AVAILABLE, _jit

__all__ = ["AVAILABLE", "estimate_and_classify"]


@_jit
def _solve_spd3(A, b):
    """x with A x = b for a symmetric positive-definite 3×3 A (Cholesky)."""
    l00 = math.sqrt(A[0, 0])
    l10 = A[1, 0] / l00
    l20 = A[2, 0] / l00
    l11 = math.sqrt(A[1, 1] - l10 * l10)
    l21 = (A[2, 1] - l20 * l10) / l11
    l22 = math.sqrt(A[2, 2] - l20 * l20 - l21 * l21)
    y0 = b[0] / l00
    y1 = (b[1] - l10 * y0) / l11
    y2 = (b[2] - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    x0 = (y0 - l10 * x1 - l20 * x2) / l00
    return x0, x1, x2


@_jit
def estimate_and_classify(Js, t, f_fd, lam2, contact_force, f_lim_low, f_lim_high,
                          gamma_lim, gamma_out, thumb, min_valid):
    """(state code, γ̃, f̃, f_ext) from the fingertip Jacobians ``Js`` (5 × 3 × 3), the
    fingers' joint torques ``t`` (5 × 3) and the desired forces ``f_fd`` (5 × 3); angles in
    rad. The codes are :class:`GraspState`'s values."""
    m = Js.shape[0]
    f_ext = np.empty((m, 3))
    A = np.empty((3, 3))
    b = np.empty(3)
    for i in range(m):
        J = Js[i]
        for r in range(3):
            for c in range(3):
                A[r, c] = J[r, 0] * J[c, 0] + J[r, 1] * J[c, 1] + J[r, 2] * J[c, 2]
            A[r, r] += lam2
            b[r] = J[r, 0] * t[i, 0] + J[r, 1] * t[i, 1] + J[r, 2] * t[i, 2]
        f_ext[i, 0], f_ext[i, 1], f_ext[i, 2] = _solve_spd3(A, b)
    gamma = np.full(m, math.pi)
    f_tilde = np.empty(m)
    contact = np.zeros(m, dtype=np.bool_)
    valid = np.zeros(m, dtype=np.bool_)
    pushing = np.zeros(m, dtype=np.bool_)
    any_contact = False
    for i in range(m):
        ne = math.sqrt(f_ext[i, 0] ** 2 + f_ext[i, 1] ** 2 + f_ext[i, 2] ** 2)
        nd = math.sqrt(f_fd[i, 0] ** 2 + f_fd[i, 1] ** 2 + f_fd[i, 2] ** 2)
        if ne > 0 and nd > 0:
            cosine = (f_ext[i, 0] * f_fd[i, 0] + f_ext[i, 1] * f_fd[i, 1]
                      + f_ext[i, 2] * f_fd[i, 2]) / (ne * nd)
            gamma[i] = math.acos(min(1.0, max(-1.0, cosine))) if cosine == cosine \
                else math.nan
        f_tilde[i] = ne - nd
        contact[i] = ne > contact_force
        any_contact = any_contact or contact[i]
        low, high = f_lim_low * nd, f_lim_high * nd
        valid[i] = (contact[i] and nd > 0 and gamma[i] < gamma_lim and f_tilde[i] > low
                    and f_tilde[i] < high)
        pushing[i] = contact[i] and gamma[i] >= gamma_out and f_tilde[i] <= low
    if not any_contact:
        return 0, gamma, f_tilde, f_ext
    others = 0
    for i in range(m):
        if i != thumb and valid[i]:
            others += 1
    if valid[thumb] and others >= min_valid:
        return 1, gamma, f_tilde, f_ext
    if 2 * np.count_nonzero(pushing) >= np.count_nonzero(contact):
        return 3, gamma, f_tilde, f_ext
    return 2, gamma, f_tilde, f_ext
