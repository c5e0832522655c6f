"""The Kalman model: the least-squares fit (D15, D16) recovers known A, H, W, Q; the DARE."""

import numpy as np
import pytest

from assistive_drake.hmi import KalmanDecoderParams, fit_kalman, steady_state_covariance
from assistive_drake.hmi.kalman_model import decode_counts

A_TRUE = np.array([[0.95, 0.03], [-0.02, 0.90]])
W_TRUE = np.array([[4e-4, 1e-4], [1e-4, 3e-4]])
BIN = 0.02


def synthetic(M=20000, N=20, seed=0, A=A_TRUE, W=W_TRUE):
    """ξ from the known AR(1) model (D12), z = Hξ + c + v (D13); counts = z·bin_s."""
    rng = np.random.default_rng(seed)
    d = A.shape[0]
    H = rng.normal(0, 300.0, (N, d))           # Hz per m/s
    c = rng.uniform(1, 30, N)                   # Hz
    Q = np.diag(rng.uniform(100, 900, N))       # Hz², as Poisson counts at 20 ms would give
    L = np.linalg.cholesky(W)
    X = np.zeros((M, d))
    for k in range(1, M):
        X[k] = A @ X[k - 1] + L @ rng.standard_normal(d)
    Z = X @ H.T + c + rng.standard_normal((M, N)) * np.sqrt(np.diag(Q))
    return X, Z * BIN, H, c, Q


def test_fit_recovers_A_H_W_Q():
    """Tolerance: 5 standard errors of each least-squares coefficient, computed from the
    true noise and the design: se(A_ij) = sqrt(W_ii [(X₁ᵀX₁)⁻¹]_jj), se(H_ij) = sqrt(Q_ii
    [(DᵀD)⁻¹]_jj), D = [X 1]. 44 coefficients: P(any beyond 5 se) ≈ 3e-5. The covariances'
    diagonals: a variance estimated from M samples has relative se sqrt(2/M) (1 %); 5 of
    those."""
    X, counts, H, c, Q = synthetic()
    fit = fit_kalman(X, counts, BIN, q_floor=0.0)
    M = X.shape[0]
    se_A = np.sqrt(np.outer(np.diag(W_TRUE), np.diag(np.linalg.inv(X[:-1].T @ X[:-1]))))
    assert np.all(np.abs(fit.A - A_TRUE) < 5 * se_A), (fit.A, A_TRUE, se_A)
    D = np.hstack([X, np.ones((M, 1))])
    se = np.sqrt(np.outer(np.diag(Q), np.diag(np.linalg.inv(D.T @ D))))
    assert np.all(np.abs(fit.H - H) < 5 * se[:, :2])
    assert np.all(np.abs(fit.c - c) < 5 * se[:, 2])
    rel = 5 * np.sqrt(2 / M)
    np.testing.assert_allclose(np.diag(fit.W), np.diag(W_TRUE), rtol=rel)
    np.testing.assert_allclose(np.diag(fit.Q), np.diag(Q), rtol=rel)
    assert np.abs(fit.W[0, 1] - W_TRUE[0, 1]) < rel * np.sqrt(W_TRUE[0, 0] * W_TRUE[1, 1])


def test_multi_step_fit_recovers_a_true_ar1():
    """For a true AR(1) the L-step regression estimates A^L and Σ AʲWAʲᵀ, so the per-bin
    model comes back. Per axis (diagonal A, independent axes) the delta method gives
    se(â) = a^(1−L)/L · se(â^L) with se(â^L) ≤ sqrt(L (1 − a^2L) / M) (the L-step residuals
    are MA(L−1): variance inflation at most L); 5 of those."""
    A = np.diag([0.97, 0.9])
    W = np.diag([2e-4, 5e-4])
    X, counts, H, c, Q = synthetic(A=A, W=W, seed=1)
    L, M = 5, X.shape[0]
    fit = fit_kalman(X, counts, BIN, step_bins=L, q_floor=0.0)
    a = np.diag(A)
    se = a ** (1 - L) / L * np.sqrt(L * (1 - a ** (2 * L)) / M)
    assert np.all(np.abs(np.diag(fit.A) - a) < 5 * se), (np.diag(fit.A), a, se)
    np.testing.assert_allclose(np.diag(fit.W), np.diag(W), rtol=0.1)


def test_lag_and_segments():
    X, counts, H, c, Q = synthetic(M=4000)
    shifted = np.vstack([np.zeros((3, counts.shape[1])), counts[:-3]])  # activity 3 bins late
    good = fit_kalman(X, shifted, BIN, lag_bins=3)
    bad = fit_kalman(X, shifted, BIN, lag_bins=0)
    assert np.linalg.norm(good.H - H) < 0.2 * np.linalg.norm(bad.H - H)
    # Two sessions glued: no transition across the seam is used.
    seg = np.repeat([0, 1], 2000)
    glued = fit_kalman(np.vstack([X[:2000], 10 * X[2000:]]), counts, BIN, segments=seg)
    assert np.all(np.isfinite(glued.A))


def test_steady_state_solves_the_riccati_recursion():
    X, counts, H, c, Q = synthetic(M=3000, N=12)
    p = fit_kalman(X, counts, BIN)
    P_prior, P_post, K = steady_state_covariance(p)
    P = np.zeros((2, 2))
    for _ in range(3000):
        Pp = p.A @ P @ p.A.T + p.W
        Kk = Pp @ p.H.T @ np.linalg.inv(p.H @ Pp @ p.H.T + p.Q)   # covariance form
        P = (np.eye(2) - Kk @ p.H) @ Pp
    np.testing.assert_allclose(P_prior, Pp, rtol=1e-8)
    np.testing.assert_allclose(P_post, P, rtol=1e-8)
    np.testing.assert_allclose(K, Kk, rtol=1e-8)


def test_full_and_steady_offline_agree_after_the_transient():
    X, counts, H, c, Q = synthetic(M=3000, N=12)
    p = fit_kalman(X, counts, BIN)
    full, steady = decode_counts(p, counts), decode_counts(p, counts, steady_state=True)
    assert np.max(np.abs(full[100:] - steady[100:])) < 1e-3 * np.max(np.abs(full))


@pytest.mark.parametrize("change,fragment", [
    (dict(A=np.eye(4)), "A must be 2×2 or 3×3"),
    (dict(H=np.zeros((5, 3))), "H must have shape"),
    (dict(Q=-np.eye(4)), "Q must be symmetric positive definite"),
    (dict(c=[np.nan] * 4), "c has non-finite"),
    (dict(bin_s=0.0), "bin_s must be > 0"),
])
def test_bad_params(change, fragment):
    args = dict(A=0.9 * np.eye(2), H=np.ones((4, 2)), W=1e-3 * np.eye(2), Q=np.eye(4),
                c=np.zeros(4), bin_s=0.02)
    args.update(change)
    with pytest.raises(ValueError, match=fragment):
        KalmanDecoderParams(**args)


def test_bad_fit_inputs():
    with pytest.raises(ValueError, match="too few"):
        fit_kalman(np.zeros((10, 2)), np.zeros((10, 20)))
    with pytest.raises(ValueError, match="finite"):
        fit_kalman(np.full((100, 2), np.nan), np.zeros((100, 3)))
    with pytest.raises(ValueError, match="velocity"):
        fit_kalman(np.zeros((100, 4)), np.zeros((100, 3)))
