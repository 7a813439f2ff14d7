"""Floquet multipliers of a collocation orbit from its interval transfer matrices, and their
accuracy check.

The monodromy matrix of a collocation orbit is the product M = G_(N-1) ... G_0 of the
transfer matrices G_j = -S_R,j^-1 S_L,j of the condensed interval equations
S_L,j U_j + S_R,j U_(j+1) = 0 (:mod:`._babd`). Each G_j is close to the identity on a short
interval and is formed to rounding; their explicit product is not: its eigenvalues carry
absolute errors of about eps ||M||, so where the multipliers spread over many orders of
magnitude (an orbit near a saddle's homoclinic orbit: one multiplier 1e20, the trivial one 1)
every multiplier much smaller than the largest is lost, the trivial one among them.

:func:`periodic_multipliers` computes them from the factors instead, by orthogonal
iteration on the periodic sequence (the periodic QR iteration without shifts): with Q_0 = I
and G_j Q_j = Q_(j+1) R_j (QR decompositions, diag(R_j) > 0), one sweep through the N factors
gives M Q_0 = Q_N R_(N-1) ... R_0, an upper-triangular product in the basis Q_0 up to the
orthogonal Z = Q_0^T Q_N, which tends to a block-diagonal matrix (blocks of multipliers of
equal modulus) at the rate of the moduli's ratios. The multipliers are then those of the
diagonal blocks Z_gg (R_(N-1) ... R_0)_gg - for a block of one multiplier the product of the
R_j's diagonal entries, its modulus summed in logarithms: backward stable (each to about N
eps relative where the factors determine it well, whatever the spread; where the multipliers
are ill-conditioned in the factors - next to a homoclinic orbit - their forward error is that
condition times the rounding). A split between two groups is accepted once the coupling Z
leaves below it is at rounding level (100 n eps: a backward error of that size in one factor, the
deflation rule of the periodic QR algorithm).

:func:`multiplier_check` is the per-point accuracy measure the branches store: the trivial
multiplier's distance from 1 (exactly 1 for the true monodromy matrix: f(u(0)) is its
eigenvector) and eps ||M|| (the rounding level of the explicit product's eigenvalues).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["transfer_matrices", "periodic_multipliers", "multiplier_check"]

_EPS = float(np.finfo(float).eps)


@numba.njit(cache=True)
def transfer_matrices(LU1: np.ndarray, n: int) -> np.ndarray:  # pragma: no cover - compiled
    """The transfer matrices G_j = -S_R,j^-1 S_L,j (N, n, n) of the condensed interval
    equations held in rows k.. of the condensed blocks LU1 (as
    :func:`._babd.babd_factor_monodromy` reads them)."""
    N = LU1.shape[0]
    k = LU1.shape[1] - n
    G = np.empty((N, n, n))
    for j in range(N):
        SL = np.ascontiguousarray(LU1[j, k:k + n, k:k + n])
        SR = np.ascontiguousarray(LU1[j, k:k + n, k + n:k + 2 * n])
        G[j] = -np.linalg.solve(SR, SL)
    return G


@numba.njit(cache=True)
def _householder_qr(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
    """Q R = A (n x n) by Householder reflections, with diag(R) >= 0."""
    n = A.shape[0]
    R = A.copy()
    Q = np.empty((n, n))
    _householder_qr_into(R, Q, np.empty(n))
    return Q, R


@numba.njit(cache=True)
def _householder_qr_into(R: np.ndarray, Q: np.ndarray,
                         v: np.ndarray) -> None:  # pragma: no cover - compiled
    """:func:`_householder_qr` in place: R (n x n, the matrix A on entry) becomes R, Q is
    overwritten with Q (v: a buffer of n)."""
    n = R.shape[0]
    for i in range(n):
        for c in range(n):
            Q[i, c] = 1.0 if i == c else 0.0
    for c in range(n - 1):
        s = 0.0
        for i in range(c, n):
            s += R[i, c] * R[i, c]
        nrm = math.sqrt(s)
        if nrm == 0.0:
            continue
        alpha = -nrm if R[c, c] >= 0.0 else nrm
        for i in range(n):
            v[i] = 0.0
        for i in range(c, n):
            v[i] = R[i, c]
        v[c] -= alpha
        vv = 0.0
        for i in range(c, n):
            vv += v[i] * v[i]
        if vv == 0.0:
            continue
        for col in range(c, n):             # R <- (I - 2 v v^T / vv) R
            d = 0.0
            for i in range(c, n):
                d += v[i] * R[i, col]
            d *= 2.0 / vv
            for i in range(c, n):
                R[i, col] -= d * v[i]
        for row in range(n):                # Q <- Q (I - 2 v v^T / vv)
            d = 0.0
            for i in range(c, n):
                d += Q[row, i] * v[i]
            d *= 2.0 / vv
            for i in range(c, n):
                Q[row, i] -= d * v[i]
        for i in range(c + 1, n):
            R[i, c] = 0.0
    for c in range(n):                      # positive diagonal
        if R[c, c] < 0.0:
            for col in range(n):
                R[c, col] = -R[c, col]
            for row in range(n):
                Q[row, c] = -Q[row, c]


@numba.njit(cache=True)
def _sweep(G: np.ndarray, Q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
    """One sweep G_j Q_j = Q_(j+1) R_j, j = 0 .. N-1: (Q_N, R (N, n, n)) (the
    decompositions in place, into the output: no factors allocated per interval; the
    products by BLAS, as before: next to a homoclinic orbit the multipliers are so
    ill-conditioned in the factors that a change of the products' rounding moves them far
    beyond it, see docs/engine.md)."""
    N, n = G.shape[0], G.shape[1]
    Rs = np.empty((N, n, n))
    Q = Q0.copy()
    v = np.empty(n)
    for j in range(N):
        Rs[j] = G[j] @ Q
        _householder_qr_into(Rs[j], Q, v)
    return Q, Rs


@numba.njit(cache=True)
def _orthogonal_iteration(G: np.ndarray, max_sweeps: int
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                     np.ndarray]:  # pragma: no cover - compiled
    """The sweeps of :func:`periodic_multipliers` until its groups are settled: (Z, R
    factors, the log moduli ell (n,), splits (n - 1,)) of the last sweep."""
    N, n = G.shape[0], G.shape[1]
    Q0 = np.eye(n)
    splits = np.zeros(max(n - 1, 0), dtype=np.bool_)
    Z = np.eye(n)
    ell = np.empty(n)
    Rs = np.empty((N, n, n))
    for sweep in range(max_sweeps):
        QN, Rs = _sweep(G, Q0)
        Z = Q0.T @ QN
        for i in range(n):                  # log |diag R| summed over the factors
            s = 0.0
            for j in range(N):
                s += math.log(abs(Rs[j, i, i])) if Rs[j, i, i] != 0.0 else -math.inf
            ell[i] = s
        # a split after i: the coupling below it under eps x the ratio of the moduli
        for i in range(n - 1):
            low = 0.0
            for r in range(i + 1, n):
                for c in range(i + 1):
                    z = abs(Z[r, c])
                    if math.isnan(z) or math.isnan(low):
                        low = math.nan
                    elif z > low:
                        low = z
            gap = ell[i + 1] - ell[i]           # log of (lower group / upper group), < 0
            splits[i] = gap < 0.0 and low <= 100.0 * n * _EPS
        Q0 = QN
        # settled when every pair of neighbours is split or of nearly equal modulus (their
        # split needs more sweeps than it is worth: solved as one block)
        settled = True
        for i in range(n - 1):
            if not (splits[i] or abs(ell[i + 1] - ell[i]) < 0.05 * (sweep + 1)):
                settled = False
                break
        if settled:
            break
    return Z, Rs, ell, splits


def periodic_multipliers(G: np.ndarray, max_sweeps: int = 60) -> np.ndarray:
    """The eigenvalues of G_(N-1) ... G_0 from the factors (module docstring).

    Parameters
    ----------
    G : ndarray (N, n, n)
        The factors, G_0 first.
    max_sweeps : int
        Sweeps of the orbit's factors at most; groups not yet split after them are solved as
        one block (moduli within a few per cent of each other: their product is well
        conditioned).

    Returns
    -------
    ndarray (n,) complex
        The multipliers (by decreasing modulus; inf where one overflows).

    Raises
    ------
    ValueError
        ``max_sweeps`` below 1.
    """
    if max_sweeps < 1:
        raise ValueError(f"max_sweeps = {max_sweeps} must be >= 1")
    G = np.ascontiguousarray(G, dtype=float)
    N, n = G.shape[0], G.shape[1]
    # (the sweeps and their split tests in one compiled call)
    Z, Rs, ell, splits = _orthogonal_iteration(G, int(max_sweeps))
    out = np.empty(n, dtype=complex)
    a = 0
    for b in range(1, n + 1):
        if b < n and not splits[b - 1]:
            continue
        if b - a == 1:
            with np.errstate(over="ignore"):
                out[a] = Z[a, a] * math.exp(min(ell[a], 709.0)) if ell[a] < 709.0 else (
                    math.copysign(math.inf, Z[a, a]))
        else:
            P = np.eye(b - a)
            log_scale = 0.0
            for j in range(N):
                P = Rs[j, a:b, a:b] @ P
                s = np.max(np.abs(P))
                if s > 0.0 and np.isfinite(s):
                    P /= s
                    log_scale += math.log(s)
            vals = np.linalg.eigvals(Z[a:b, a:b] @ P).astype(complex)
            with np.errstate(over="ignore"):
                out[a:b] = vals * math.exp(min(log_scale, 709.0))
        a = b
    return out[np.argsort(-np.abs(out), kind="stable")]


def multiplier_check(mu: np.ndarray, monodromy_norm: float) -> tuple[float, float]:
    """(|mu_trivial - 1|, eps ||M||): the distance of the multiplier nearest 1 from 1, and the
    rounding level of the eigenvalues of the explicit monodromy product."""
    return _trivial_error(np.ascontiguousarray(mu, dtype=complex)), _EPS * float(monodromy_norm)


@numba.njit(cache=True)
def _trivial_error(mu: np.ndarray) -> float:  # pragma: no cover - compiled
    """min_i |mu_i - 1| (inf where some mu_i is not finite), in one pass."""
    best = math.inf
    for i in range(mu.shape[0]):
        z = mu[i]
        if not (math.isfinite(z.real) and math.isfinite(z.imag)):
            return math.inf
        d = abs(z - 1.0)
        if d < best:
            best = d
    return best
