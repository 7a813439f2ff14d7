"""Compiled linear algebra of the equilibrium branch, for problems with a fast evaluator.

An equilibrium branch of an n-dimensional ODE works on (n+1)-square systems: the bordered
matrix [DF; r^T] of the corrector and the tangent (r the weighted previous tangent), and
that of the BP test function (r the new tangent). At n ~ 7 NumPy's per-call overhead is many
times the arithmetic, so these kernels do it in one compiled call each:

* :func:`bordered_solve` - solve [DF; r^T] z = rhs (Gaussian elimination with partial
  pivoting, as LAPACK's getrf/getrs);
* :func:`bordered_det` - det [DF; r^T] (the product of the pivots, as NumPy's det);
* :func:`point_tests` - the test functions (LP, BP, H per eigenvalue slot) of a point from
  the eigenvalues of f_x: sorted, matched by continuity to the previous point's (nearest
  neighbour, where that is a permutation), and the bordered determinant.

They give the numbers of the NumPy path of :mod:`.equilibria` up to rounding.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["bordered_solve", "bordered_det", "point_tests", "sort_eigenvalues", "all_finite",
           "nearest_assignment", "HOPF_IMAG_REL"]

#: An eigenvalue s is one of a complex pair where Im s > HOPF_IMAG_REL max(1, |s|).
HOPF_IMAG_REL = 1e-7


@numba.njit(cache=True)
def _bordered(DF: np.ndarray, r: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """The square matrix [DF; r^T], DF (m - 1, m), r (m,), as a new array."""
    m = r.shape[0]
    A = np.empty((m, m))
    for i in range(m - 1):
        for j in range(m):
            A[i, j] = DF[i, j]
    for j in range(m):
        A[m - 1, j] = r[j]
    return A


@numba.njit(cache=True)
def _lu_in_place(A: np.ndarray, piv: np.ndarray) -> int:  # pragma: no cover - compiled
    """LU factorisation of the square A with partial pivoting, in place (unit L below the
    diagonal, U on and above it); row k was swapped with row piv[k] at step k.

    Returns the sign of the row permutation (+1 or -1), or 0 where a pivot is exactly zero
    (a singular matrix; the factorisation is then incomplete)."""
    m = A.shape[0]
    sign = 1
    for k in range(m):
        p = k + np.argmax(np.abs(A[k:, k]))     # the first of the largest
        piv[k] = p
        if A[p, k] == 0.0:
            return 0
        if p != k:
            sign = -sign
            for j in range(m):
                A[k, j], A[p, j] = A[p, j], A[k, j]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, m):
            lik = A[i, k] * inv
            A[i, k] = lik
            for j in range(k + 1, m):
                A[i, j] -= lik * A[k, j]
    return sign


@numba.njit(cache=True)
def bordered_solve(DF: np.ndarray, r: np.ndarray,
                   rhs: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """z with [DF; r^T] z = rhs, DF (m - 1, m), r and rhs (m,).

    Raises
    ------
    numpy.linalg.LinAlgError
        If the matrix is exactly singular (as ``numpy.linalg.solve``).
    """
    A = _bordered(DF, r)
    m = r.shape[0]
    piv = np.empty(m, dtype=np.int64)
    if _lu_in_place(A, piv) == 0:
        raise np.linalg.LinAlgError("Singular matrix")
    z = rhs.astype(np.float64)              # a copy
    for k in range(m):                      # z <- P z, then L^-1 z
        p = piv[k]
        if p != k:
            z[k], z[p] = z[p], z[k]
    for i in range(1, m):
        s = z[i]
        for j in range(i):
            s -= A[i, j] * z[j]
        z[i] = s
    for i in range(m - 1, -1, -1):          # U^-1 z
        s = z[i]
        for j in range(i + 1, m):
            s -= A[i, j] * z[j]
        z[i] = s / A[i, i]
    return z


@numba.njit(cache=True)
def bordered_det(DF: np.ndarray, r: np.ndarray) -> float:  # pragma: no cover - compiled
    """det [DF; r^T] (0.0 for an exactly singular matrix)."""
    A = _bordered(DF, r)
    piv = np.empty(r.shape[0], dtype=np.int64)
    sign = _lu_in_place(A, piv)
    if sign == 0:
        return 0.0
    d = float(sign)
    for k in range(r.shape[0]):
        d *= A[k, k]
    return d


@numba.njit(cache=True)
def sort_eigenvalues(ev: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """ev sorted by decreasing real part, then decreasing imaginary part (stable; the order
    of ``numpy.lexsort((-ev.imag, -ev.real))``), as a new array."""
    out = ev.copy()
    for i in range(1, out.shape[0]):
        s = out[i]
        j = i - 1
        while j >= 0 and (out[j].real < s.real
                          or (out[j].real == s.real and out[j].imag < s.imag)):
            out[j + 1] = out[j]
            j -= 1
        out[j + 1] = s
    return out


@numba.njit(cache=True)
def nearest_assignment(ref: np.ndarray, ev: np.ndarray
                       ) -> tuple[np.ndarray, bool]:  # pragma: no cover - compiled
    """For every ref[i] the index of its nearest ev (the first of equals, as ``argmin``),
    and whether these indices are all different (a permutation)."""
    n = ref.shape[0]
    cols = np.empty(n, dtype=np.int64)
    taken = np.zeros(ev.shape[0], dtype=np.bool_)
    unique = True
    for i in range(n):
        best = 0
        dbest = abs(ref[i] - ev[0])
        for j in range(1, ev.shape[0]):
            d = abs(ref[i] - ev[j])
            if d < dbest:
                best, dbest = j, d
        cols[i] = best
        if taken[best]:
            unique = False
        taken[best] = True
    return cols, unique


@numba.njit(cache=True)
def hopf_values(ev: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """out[i] = Re ev[i] for the Im > 0 member of a complex pair, else nan."""
    for i in range(ev.shape[0]):
        s = ev[i]
        if s.imag > HOPF_IMAG_REL * max(1.0, abs(s)):
            out[i] = s.real
        else:
            out[i] = np.nan


@numba.njit(cache=True)
def point_tests(ev: np.ndarray, ref: np.ndarray, DF: np.ndarray, t: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, bool]:  # pragma: no cover - compiled
    """The test values (LP, BP, H per slot) and the eigenvalues of one branch point.

    Parameters
    ----------
    ev : ndarray (n,) complex
        Eigenvalues of f_x, in any order.
    ref : ndarray (n,) complex
        The previous point's eigenvalues (by slot), or an empty array at the first point.
    DF : ndarray (n, n + 1)
        [f_x f_p] at the point.
    t : ndarray (n + 1,)
        Its unit tangent.

    Returns
    -------
    tuple
        ``(values (n + 2,), eigenvalues (n,), matched)``: the eigenvalues sorted and, after
        the first point, each slot continued by its nearest one; ``matched`` False where the
        nearest ones are not a permutation (then the eigenvalues are only sorted, the H
        values are those of that order, and the caller assigns them).
    """
    n = ev.shape[0]
    srt = sort_eigenvalues(ev)
    matched = True
    if ref.shape[0] == n:
        cols, matched = nearest_assignment(ref, srt)
        if matched:
            srt = srt[cols]
    values = np.empty(n + 2)
    values[0] = t[n]
    values[1] = bordered_det(DF, t)
    hopf_values(srt, values[2:])
    return values, srt, matched


@numba.njit(cache=True)
def all_finite(a: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Whether every entry of the 1-d or 2-d array a is finite."""
    for v in a.flat:
        if not np.isfinite(v):
            return False
    return True
