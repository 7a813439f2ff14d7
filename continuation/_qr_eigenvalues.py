"""Eigenvalues of small real matrices by the Francis double-shift QR algorithm, compiled.

LAPACK's dgeev spends about 12 us on a 7 x 7 Jacobian, most of it outside the arithmetic
(workspace handling, machine-constant and block-size queries, the general-size code paths);
the equilibrium branch needs the eigenvalues of f_x at every point and every location
iterate, where they are a third of the cost of a step. :func:`qr_eigenvalues` does the same
mathematics for small n in one pass over a kept work matrix:

1. **Balancing** (Parlett & Reinsch): row i and column i are scaled by a power of 2 (exact)
   until their off-diagonal 1-norms are within a factor of 2 - the Jacobian's entries span
   many orders of magnitude (stiffnesses and inertias in SI units), and the eigenvalues of
   the balanced matrix are computed with an error relative to its much smaller norm.
2. **Reduction to upper Hessenberg form** by Householder reflections (orthogonal, backward
   stable).
3. **Francis double-shift QR sweeps** on the active diagonal block, the shifts the
   eigenvalues of its trailing 2 x 2 block (exceptional shifts after 10 and 20 sweeps
   without deflation), the bulge chased by 3 x 3 reflections. Only the active block is
   updated (no Schur vectors are wanted: the eigenvalues of a block triangular matrix are
   those of its diagonal blocks). A subdiagonal entry is set to zero when it is negligible
   by the classical test |h_k,k-1| <= eps (|h_k-1,k-1| + |h_kk|) and the refinement of
   Ahues & Tisseur (1997), which keeps small eigenvalues accurate relative to themselves.
4. A 1 x 1 block is a real eigenvalue; a 2 x 2 block gives a real pair or a complex
   conjugate pair (its real parts equal and its imaginary parts opposite, exactly).

The eigenvalues agree with NumPy's (dgeev) to rounding, |ev - ev_numpy| of order eps times
the norm of the balanced matrix (tests/test_qr_eigenvalues.py); their order is not dgeev's
(callers sort them). A matrix with a non-finite entry, or one whose QR iteration does not
converge within 30 sweeps per eigenvalue, returns a nonzero code and the caller falls back
to LAPACK.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["qr_eigenvalues", "MAX_SWEEPS_PER_EIGENVALUE"]

#: QR sweeps allowed per eigenvalue before the iteration is declared not converged (as LAPACK).
MAX_SWEEPS_PER_EIGENVALUE = 30

_EPS = np.finfo(float).eps
_TINY = np.finfo(float).tiny


@numba.njit(cache=True)
def _balance(H: np.ndarray) -> None:  # pragma: no cover - compiled
    """Scale row i of H by 1/f and column i by f (f a power of 2) until the off-diagonal
    row and column 1-norms of every i are balanced (Parlett & Reinsch; no permutations)."""
    n = H.shape[0]
    done = False
    while not done:
        done = True
        for i in range(n):
            c = 0.0
            r = 0.0
            for j in range(n):
                if j != i:
                    c += abs(H[j, i])
                    r += abs(H[i, j])
            if c == 0.0 or r == 0.0:
                continue
            total = c + r
            f = 1.0
            g = r / 2.0
            while c < g:
                f *= 2.0
                c *= 4.0
            g = r * 2.0
            while c >= g:
                f /= 2.0
                c /= 4.0
            if (c + r) / f < 0.95 * total:
                done = False
                for j in range(n):
                    H[i, j] /= f
                    H[j, i] *= f


@numba.njit(cache=True)
def _hessenberg(H: np.ndarray, v: np.ndarray) -> None:  # pragma: no cover - compiled
    """Reduce H to upper Hessenberg form in place by Householder reflections (v: work of
    length n)."""
    n = H.shape[0]
    for k in range(n - 2):
        m = n - k - 1                       # rows k+1 .. n-1
        big = 0.0
        for i in range(m):
            big = max(big, abs(H[k + 1 + i, k]))
        if big == 0.0:
            continue
        s = 0.0
        for i in range(m):
            v[i] = H[k + 1 + i, k] / big
            s += v[i] * v[i]
        alpha = math.sqrt(s)
        if v[0] > 0.0:
            alpha = -alpha
        # v = x - alpha e1 (scaled by 1/big); |v|^2 = 2 alpha (alpha - x0)
        x0 = v[0]
        v[0] = x0 - alpha
        vv = 2.0 * alpha * (alpha - x0)
        if vv == 0.0:
            continue
        beta = 2.0 / vv
        # from the left: rows k+1.., columns k+1.. (column k becomes alpha e1)
        for j in range(k + 1, n):
            d = 0.0
            for i in range(m):
                d += v[i] * H[k + 1 + i, j]
            d *= beta
            for i in range(m):
                H[k + 1 + i, j] -= d * v[i]
        # from the right: every row, columns k+1..
        for i in range(n):
            d = 0.0
            for j in range(m):
                d += H[i, k + 1 + j] * v[j]
            d *= beta
            for j in range(m):
                H[i, k + 1 + j] -= d * v[j]
        H[k + 1, k] = alpha * big
        for i in range(1, m):
            H[k + 1 + i, k] = 0.0


@numba.njit(cache=True)
def _pair(a: float, b: float, c: float, d: float, vals: np.ndarray,
          j: int) -> None:  # pragma: no cover - compiled
    """The two eigenvalues of [[a, b], [c, d]] into vals[j], vals[j + 1] (a complex pair
    with the positive imaginary part first)."""
    s = max(max(abs(a), abs(b)), max(abs(c), abs(d)))
    if s == 0.0:
        vals[j] = 0.0
        vals[j + 1] = 0.0
        return
    a /= s
    b /= s
    c /= s
    d /= s
    p = 0.5 * (a - d)
    disc = p * p + b * c
    if disc >= 0.0:
        z = p + math.copysign(math.sqrt(disc), p)
        e1 = d + z
        e2 = d - (b / z) * c if z != 0.0 else d
        vals[j] = complex(s * e1, 0.0)
        vals[j + 1] = complex(s * e2, 0.0)
    else:
        re = s * (d + p)
        im = s * math.sqrt(-disc)
        vals[j] = complex(re, im)
        vals[j + 1] = complex(re, -im)


@numba.njit(cache=True)
def _negligible(H: np.ndarray, k: int, lo: int, hi: int) -> bool:  # pragma: no cover
    """Whether the subdiagonal H[k, k-1] (lo < k <= hi) may be set to zero."""
    h = abs(H[k, k - 1])
    if h <= _TINY:
        return True
    tst = abs(H[k - 1, k - 1]) + abs(H[k, k])
    if tst == 0.0:
        if k - 2 >= lo:
            tst += abs(H[k - 1, k - 2])
        if k + 1 <= hi:
            tst += abs(H[k + 1, k])
    if h > _EPS * tst:
        return False
    # Ahues & Tisseur: the product of the off-diagonal pair small against the diagonal's
    ab = max(h, abs(H[k - 1, k]))
    ba = min(h, abs(H[k - 1, k]))
    dd = abs(H[k - 1, k - 1] - H[k, k])
    aa = max(abs(H[k, k]), dd)
    bb = min(abs(H[k, k]), dd)
    s = aa + ab
    return ba * (ab / s) <= max(_TINY, _EPS * (bb * (aa / s)))


@numba.njit(cache=True)
def _reflector(x: np.ndarray, m: int) -> tuple[float, float]:  # pragma: no cover
    """Householder reflector I - tau u u^T (u = (1, x[1]/..., ...)) taking x[:m] to
    (beta, 0, ...); on return x[1:m] holds u[1:m]. Returns (beta, tau); tau = 0 where
    x[1:m] is already zero."""
    s = 0.0
    for i in range(1, m):
        s += x[i] * x[i]
    if s == 0.0:
        return x[0], 0.0
    beta = -math.copysign(math.hypot(x[0], math.sqrt(s)), x[0])
    tau = (beta - x[0]) / beta
    scale = 1.0 / (x[0] - beta)
    for i in range(1, m):
        x[i] *= scale
    return beta, tau


@numba.njit(cache=True)
def _sweep(H: np.ndarray, lo: int, hi: int, sweeps: int,
           u: np.ndarray) -> None:  # pragma: no cover - compiled
    """One Francis double-shift QR sweep on the unreduced block H[lo:hi+1, lo:hi+1]
    (hi - lo >= 2), in place."""
    a = H[hi - 1, hi - 1]
    b = H[hi - 1, hi]
    c = H[hi, hi - 1]
    d = H[hi, hi]
    if sweeps % 10 == 0:
        # exceptional shifts: break a cycle the standard shifts can fall into
        # (those of [[0.75 s, .], [., 0.75 s]] with off-diagonal product -0.4375 s^2)
        s = abs(H[hi, hi - 1]) + abs(H[hi - 1, hi - 2])
        tr = 1.5 * s
        det = s * s
    else:
        tr = a + d
        det = a * d - b * c
    # first column of (H - s1)(H - s2) = H^2 - tr H + det, scaled
    h00 = H[lo, lo]
    h10 = H[lo + 1, lo]
    x = h00 * h00 + H[lo, lo + 1] * h10 - tr * h00 + det
    y = h10 * (h00 + H[lo + 1, lo + 1] - tr)
    z = h10 * H[lo + 2, lo + 1]
    sc = abs(x) + abs(y) + abs(z)
    if sc == 0.0:
        return
    u[0] = x / sc
    u[1] = y / sc
    u[2] = z / sc
    for k in range(lo, hi):
        m = 3 if k + 2 <= hi else 2
        if k > lo:
            u[0] = H[k, k - 1]
            u[1] = H[k + 1, k - 1]
            u[2] = H[k + 2, k - 1] if m == 3 else 0.0
        beta, tau = _reflector(u, m)
        if k > lo:
            H[k, k - 1] = beta
            H[k + 1, k - 1] = 0.0
            if m == 3:
                H[k + 2, k - 1] = 0.0
        if tau == 0.0:
            continue
        u1 = u[1]
        u2 = u[2] if m == 3 else 0.0
        # from the left: rows k..k+m-1, columns k..hi
        for j in range(k, hi + 1):
            s = H[k, j] + u1 * H[k + 1, j]
            if m == 3:
                s += u2 * H[k + 2, j]
            s *= tau
            H[k, j] -= s
            H[k + 1, j] -= s * u1
            if m == 3:
                H[k + 2, j] -= s * u2
        # from the right: rows lo..min(k+3, hi), columns k..k+m-1
        top = min(k + 3, hi)
        for i in range(lo, top + 1):
            s = H[i, k] + u1 * H[i, k + 1]
            if m == 3:
                s += u2 * H[i, k + 2]
            s *= tau
            H[i, k] -= s
            H[i, k + 1] -= s * u1
            if m == 3:
                H[i, k + 2] -= s * u2


@numba.njit(cache=True)
def qr_eigenvalues(A: np.ndarray, vals: np.ndarray, H: np.ndarray, v: np.ndarray,
                   max_sweeps: int = MAX_SWEEPS_PER_EIGENVALUE) -> int:  # pragma: no cover
    """The eigenvalues of the real square matrix A into vals.

    Parameters
    ----------
    A : ndarray (n, n) float64
        The matrix (left unchanged; any unit, e.g. a Jacobian [1/s]).
    vals : ndarray (n,) complex128
        Out: the eigenvalues, a complex pair adjacent (Im > 0 first); the order is not
        NumPy's.
    H : ndarray (n, n) float64
        Work matrix (overwritten).
    v : ndarray (max(n, 3),) float64
        Work vector (overwritten).
    max_sweeps : int
        QR sweeps allowed per eigenvalue (in all, ``max_sweeps * n``).

    Returns
    -------
    int
        0 on success; 1 if A has a non-finite entry; 2 if the QR iteration did not converge
        (vals then means nothing: use LAPACK).
    """
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            a = A[i, j]
            if not math.isfinite(a):
                return 1
            H[i, j] = a
    if n == 0:
        return 0
    _balance(H)
    _hessenberg(H, v)
    hi = n - 1
    sweeps = 0
    total = 0
    while hi >= 0:
        lo = hi
        while lo > 0 and not _negligible(H, lo, 0, hi):
            lo -= 1
        if lo > 0:
            H[lo, lo - 1] = 0.0
        if lo == hi:
            vals[hi] = complex(H[hi, hi], 0.0)
            hi -= 1
            sweeps = 0
            continue
        if lo == hi - 1:
            _pair(H[lo, lo], H[lo, hi], H[hi, lo], H[hi, hi], vals, lo)
            hi -= 2
            sweeps = 0
            continue
        if total >= max_sweeps * n:
            return 2
        sweeps += 1
        total += 1
        _sweep(H, lo, hi, sweeps, v)
    return 0
