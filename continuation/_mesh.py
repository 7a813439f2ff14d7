"""Compiled kernels of the collocation mesh: the equidistributed mesh of AUTO-style mesh
adaptation and the phase-condition row of a reference orbit.

Both replace a dozen small numpy operations that ran once per continuation step (the numpy
forms are kept in :mod:`.collocation` as ``*_reference`` for the tests).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["equidistributed_mesh", "phase_row"]


@numba.njit(cache=True)
def equidistributed_mesh(tau: np.ndarray, U: np.ndarray, m: int,
                         scale: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Mesh points (NTST + 1,) equidistributing the local error estimate of the collocation
    polynomial with node values U (NTST m + 1, n) on the mesh ``tau``.

    The m-th derivative on each interval is the m-th forward difference of its nodes over
    (h/m)^m (scaled per component by ``scale``); the (m+1)-th is estimated from its jumps to
    both neighbours (periodic); the density is that to the power 1/(m+1), floored at 5 % of
    its mean, and the new points divide its integral into NTST equal parts.
    """
    N = tau.shape[0] - 1
    n = U.shape[1]
    h = np.empty(N)
    for j in range(N):
        h[j] = tau[j + 1] - tau[j]
    coeff = np.empty(m + 1)             # (-1)^(m-i) binomial(m, i)
    for i in range(m + 1):
        c = 1.0
        for q in range(i):
            c = c * (m - q) / (q + 1)
        coeff[i] = c if (m - i) % 2 == 0 else -c
    dm = np.empty((N, n))
    for j in range(N):
        fac = (h[j] / m) ** m
        for c in range(n):
            s = 0.0
            for i in range(m + 1):
                s += coeff[i] * U[j * m + i, c]
            dm[j, c] = s / fac / scale[c]
    dm1 = np.empty(N)
    for j in range(N):
        jp = (j + 1) % N
        jm = (j - 1) % N
        hr = 0.5 * (h[j] + h[jp])
        hl = 0.5 * (h[j] + h[jm])
        best = -1.0
        for c in range(n):
            v = 0.5 * (abs(dm[jp, c] - dm[j, c]) / hr + abs(dm[j, c] - dm[jm, c]) / hl)
            if v > best:
                best = v
        dm1[j] = best
    big = max(dm1.max(), 1e-300)
    dens = np.empty(N)
    for j in range(N):
        dens[j] = (dm1[j] + 1e-12 * big) ** (1.0 / (m + 1))
    floor = 0.05 * dens.mean()
    cum = np.empty(N + 1)
    cum[0] = 0.0
    for j in range(N):
        cum[j + 1] = cum[j] + h[j] * max(dens[j], floor)
    tot = cum[N]
    for j in range(N + 1):
        cum[j] /= tot
    new = np.empty(N + 1)
    seg = 0
    for q in range(N + 1):
        x = q / N
        while seg < N - 1 and cum[seg + 1] <= x:
            seg += 1
        new[q] = tau[seg] + (x - cum[seg]) * (tau[seg + 1] - tau[seg]) / (cum[seg + 1] - cum[seg])
    new[0] = 0.0
    new[N] = 1.0
    return new


@numba.njit(cache=True)
def phase_row(qw: np.ndarray, ref: np.ndarray, Lc: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """(wref (N m, n), row (n_nodes n,)) of the phase condition sum_jk w_jk u_jk . ref_jk:
    wref = quadrature weight x reference derivative, and its derivative with respect to the
    node values (u_jk = sum_i Lc[k, i] U_(j m + i)). qw (N, m), ref (N, m, n), Lc (m, m+1)."""
    N, m, n = ref.shape
    wref = np.empty((N * m, n))
    row = np.zeros((N * m + 1) * n)
    for j in range(N):
        for k in range(m):
            for c in range(n):
                v = qw[j, k] * ref[j, k, c]
                wref[j * m + k, c] = v
                for i in range(m + 1):
                    row[(j * m + i) * n + c] += Lc[k, i] * v
    return wref, row
