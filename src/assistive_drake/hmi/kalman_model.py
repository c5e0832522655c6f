"""The Kalman velocity-decoding model (D12–D16): parameters, least-squares fit, steady state.

Not a system: :class:`~assistive_drake.hmi.KalmanVelocityDecoder` runs this model in a
diagram; :func:`decode_counts` runs it offline over recorded counts, with the same arithmetic.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg
from pydrake.math import DiscreteAlgebraicRiccatiEquation

__all__ = ["KalmanDecoderParams", "fit_kalman", "steady_state_covariance", "decode_counts",
           "kalman_step", "steady_state_step"]


@dataclasses.dataclass(frozen=True)
class KalmanDecoderParams:
    """ξ_{k+1} = A ξ_k + w, z_k = H ξ_k + c + v; w ~ N(0, W), v ~ N(0, Q) (D12–D14).

    ξ is the decoded TCP velocity (``dims`` = 2: x, y; 3: x, y, z; m/s), z the firing rates
    of the ``n_units`` channels in Hz (spike counts / ``bin_s``), c their baseline (the
    intercept of the fit).
    """
    A: np.ndarray
    H: np.ndarray
    W: np.ndarray
    Q: np.ndarray
    c: np.ndarray
    bin_s: float = 0.02

    def __post_init__(self):
        A, H, W, Q, c = (np.array(x, dtype=float) for x in (self.A, self.H, self.W, self.Q,
                                                            self.c))
        if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] not in (2, 3):
            raise ValueError(f"KalmanDecoderParams: A must be 2×2 or 3×3, got shape {A.shape}")
        d = A.shape[0]
        n = H.shape[0] if H.ndim == 2 else -1
        for name, x, shape in (("H", H, (n, d)), ("W", W, (d, d)), ("Q", Q, (n, n)),
                               ("c", c, (n,))):
            if n < 1 or x.shape != shape:
                raise ValueError(f"KalmanDecoderParams: {name} must have shape {shape} "
                                 f"for dims={d}, got {x.shape}")
            if not np.all(np.isfinite(x)):
                raise ValueError(f"KalmanDecoderParams: {name} has non-finite entries")
        if not (np.isfinite(self.bin_s) and self.bin_s > 0):
            raise ValueError(f"KalmanDecoderParams: bin_s must be > 0, got {self.bin_s!r}")
        for name, x in (("W", W), ("Q", Q)):
            if not np.allclose(x, x.T, rtol=1e-9, atol=1e-12) or np.linalg.eigvalsh(
                    0.5 * (x + x.T)).min() <= 0:
                raise ValueError(f"KalmanDecoderParams: {name} must be symmetric positive "
                                 "definite")
        for name, x in (("A", A), ("H", H), ("W", 0.5 * (W + W.T)), ("Q", 0.5 * (Q + Q.T)),
                        ("c", c)):
            x.setflags(write=False)
            object.__setattr__(self, name, x)
        object.__setattr__(self, "bin_s", float(self.bin_s))

    @property
    def dims(self) -> int:
        return self.A.shape[0]

    @property
    def n_units(self) -> int:
        return self.H.shape[0]

    def information(self):
        """(Hᵀ Q⁻¹, Hᵀ Q⁻¹ H): what the information-form update needs."""
        HtQi = np.linalg.solve(self.Q, self.H).T
        return HtQi, HtQi @ self.H


def _per_bin_dynamics(A_L: np.ndarray, W_L: np.ndarray, L: int):
    """(A, W) of one bin whose L-step transition is (A_L, W_L): A = A_L^(1/L) and
    Σ_{j<L} Aʲ W Aʲᵀ = W_L (solved as a linear system in vec W)."""
    if L == 1:
        return A_L, W_L
    # The principal root of a real matrix is real unless an eigenvalue is on (−∞, 0].
    eig = np.linalg.eigvals(A_L)
    if np.any((np.abs(eig.imag) <= 1e-12 * max(1.0, np.abs(eig).max())) & (eig.real <= 0)):
        raise ValueError(f"fit_kalman: the {L}-bin transition has eigenvalues {eig} (one "
                         "on the negative real axis has no real root): use a smaller "
                         "step_bins")
    root = scipy.linalg.fractional_matrix_power(A_L, 1.0 / L)
    if np.abs(np.imag(root)).max() > 1e-9 * max(1.0, np.abs(root).max()):
        raise ValueError(f"fit_kalman: no real {L}-th root of the transition: use a smaller "
                         "step_bins")
    A = np.real(root)
    d = A.shape[0]
    S = sum(np.kron(np.linalg.matrix_power(A, j), np.linalg.matrix_power(A, j))
            for j in range(L))
    W = np.linalg.solve(S, W_L.reshape(-1)).reshape(d, d)
    return A, 0.5 * (W + W.T)


def fit_kalman(velocity, counts, bin_s: float = 0.02, *, lag_bins: int = 0,
               step_bins: int = 1, segments=None, q_floor: float = 1e-6
               ) -> KalmanDecoderParams:
    """Fits A, H (least squares, D15, D16), c, and W, Q from the residuals (Wu et al. 2006).

    Args:
        velocity: (M, dims) training states ξ_k (the kinematics of the calibration), m/s.
        counts: (M, N) spike counts of the same bins.
        lag_bins: pair ξ_k with the counts of bin k + lag_bins (neural activity lags what the
            participant is shown; 0 = as recorded).
        step_bins: L. D15 as written (L = 1) regresses ξ_{k+1} on ξ_k; for smooth training
            kinematics at 20 ms bins that gives A ≈ I and a tiny W, i.e. a filter that
            averages over tens of seconds. With L > 1 the regression is ξ_{k+L} on ξ_k
            (A_L, W_L), converted to one bin by A = A_L^(1/L) and Σ_{j<L} AʲWAʲᵀ = W_L: the
            same model, fitted at the time scale on which the intention changes.
        segments: optional (M,) labels; transitions ξ_k → ξ_{k+1} are only used inside a
            segment (so separately recorded sessions can be concatenated).
        q_floor: Q gets ``q_floor · mean(diag Q)`` added to its diagonal, W likewise, so
            a silent channel cannot make them singular.

    ``A = argmin Σ‖ξ_{k+1} − Aξ_k‖²``, ``[H c] = argmin Σ‖z_k − Hξ_k − c‖²`` with z = counts /
    bin_s (Hz); ``W``, ``Q`` are the residual covariances.
    """
    X = np.asarray(velocity, dtype=float)
    Z = np.asarray(counts, dtype=float) / float(bin_s)
    if X.ndim != 2 or X.shape[1] not in (2, 3) or Z.ndim != 2 or Z.shape[0] != X.shape[0]:
        raise ValueError(f"fit_kalman: need velocity (M, 2|3) and counts (M, N) of the same M; "
                         f"got {X.shape} and {Z.shape}")
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Z))):
        raise ValueError("fit_kalman: velocity and counts must be finite")
    seg = np.zeros(X.shape[0]) if segments is None else np.asarray(segments).reshape(-1)
    if seg.size != X.shape[0]:
        raise ValueError("fit_kalman: segments must have one label per bin")
    if lag_bins < 0:
        raise ValueError(f"fit_kalman: lag_bins must be >= 0, got {lag_bins}")
    if lag_bins:
        keep = seg[:-lag_bins] == seg[lag_bins:]
        X, Z, seg = X[:-lag_bins][keep], Z[lag_bins:][keep], seg[:-lag_bins][keep]
    M, d = X.shape
    N = Z.shape[1]
    if M <= N + d + 1:
        raise ValueError(f"fit_kalman: {M} bins are too few for {N} units (need > {N + d + 1})")
    L = int(step_bins)
    if L < 1 or L != step_bins or L >= M:
        raise ValueError(f"fit_kalman: step_bins must be an integer in 1..{M - 1}, "
                         f"got {step_bins!r}")
    same = seg[L:] == seg[:-L]
    X1, X2 = X[:-L][same], X[L:][same]
    A_L = np.linalg.lstsq(X1, X2, rcond=None)[0].T
    R = X2 - X1 @ A_L.T
    A, W = _per_bin_dynamics(A_L, R.T @ R / max(R.shape[0] - d, 1), L)
    design = np.hstack([X, np.ones((M, 1))])
    coef = np.linalg.lstsq(design, Z, rcond=None)[0]
    H, c = coef[:d].T, coef[d]
    E = Z - design @ coef
    Q = E.T @ E / (M - d - 1)
    Q += q_floor * np.mean(np.diag(Q)) * np.eye(N)
    W += q_floor * np.mean(np.diag(W)) * np.eye(d)
    return KalmanDecoderParams(A=A, H=H, W=W, Q=Q, c=c, bin_s=bin_s)


def steady_state_covariance(params: KalmanDecoderParams):
    """(P⁻∞, P∞, K∞): the prior and posterior covariance and gain of the steady state.

    P⁻∞ solves the filter's discrete algebraic Riccati equation (Drake's
    ``DiscreteAlgebraicRiccatiEquation`` on the dual pair Aᵀ, Hᵀ with W, Q); then
    P∞ = (P⁻∞⁻¹ + HᵀQ⁻¹H)⁻¹ and K∞ = P∞ HᵀQ⁻¹ (= P⁻∞Hᵀ(HP⁻∞Hᵀ + Q)⁻¹).
    """
    A, H = params.A, params.H
    try:
        P_prior = DiscreteAlgebraicRiccatiEquation(A.T, H.T, params.W, params.Q)
    except RuntimeError as e:
        raise ValueError(f"steady_state_covariance: no steady state ({e})") from None
    P_prior = 0.5 * (P_prior + P_prior.T)
    HtQi, HtQiH = params.information()
    P_post = np.linalg.inv(np.linalg.inv(P_prior) + HtQiH)
    P_post = 0.5 * (P_post + P_post.T)
    return P_prior, P_post, P_post @ HtQi


def kalman_step(params: KalmanDecoderParams, info, xi, P, counts, inv=np.linalg.inv):
    """One full Kalman step in information form: (ξ_k, P_k) from (ξ_{k−1}, P_{k−1}), counts_k.

    ξ⁻ = Aξ, P⁻ = APAᵀ + W; P = (P⁻⁻¹ + HᵀQ⁻¹H)⁻¹; ξ = ξ⁻ + P HᵀQ⁻¹ (z − c − Hξ⁻). The same
    gain as K = P⁻Hᵀ(HP⁻Hᵀ + Q)⁻¹ with dims×dims inverses only. ``info`` =
    ``params.information()``; ``inv`` inverts a small matrix of the scalar type of ξ, P.
    """
    A, H = params.A, params.H
    HtQi, HtQiH = info
    xi_prior = A @ xi
    P_prior = A @ P @ A.T + params.W
    P_new = inv(inv(P_prior) + HtQiH)
    innovation = counts / params.bin_s - params.c - H @ xi_prior
    return xi_prior + P_new @ (HtQi @ innovation), P_new


def steady_state_step(params: KalmanDecoderParams, F, K, xi, counts):
    """One steady-state step: ξ_k = F ξ_{k−1} + K∞ (z_k − c), F = (I − K∞H)A."""
    return F @ xi + K @ (counts / params.bin_s - params.c)


def decode_counts(params: KalmanDecoderParams, counts, *, steady_state: bool = False,
                  xi0=None, P0=None) -> np.ndarray:
    """Runs the decoder over recorded counts (offline): (K, dims) decoded velocities.

    Row k is the estimate after the counts of row k, i.e. what
    :class:`~assistive_drake.hmi.KalmanVelocityDecoder` outputs one bin after it reads them;
    the arithmetic is the system's (:func:`kalman_step`, :func:`steady_state_step`).
    """
    Z = np.asarray(counts, dtype=float)
    if Z.ndim != 2 or Z.shape[1] != params.n_units:
        raise ValueError(f"decode_counts: counts must be (K, {params.n_units}), got {Z.shape}")
    d = params.dims
    xi = np.zeros(d) if xi0 is None else np.asarray(xi0, dtype=float).copy()
    out = np.empty((Z.shape[0], d))
    if steady_state:
        K = steady_state_covariance(params)[2]
        F = params.A - K @ params.H @ params.A
        for k in range(Z.shape[0]):
            xi = steady_state_step(params, F, K, xi, Z[k])
            out[k] = xi
        return out
    info = params.information()
    P = np.zeros((d, d)) if P0 is None else np.asarray(P0, dtype=float).copy()
    for k in range(Z.shape[0]):
        xi, P = kalman_step(params, info, xi, P, Z[k])
        out[k] = xi
    return out
