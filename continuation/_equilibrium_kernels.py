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

from ._lapack import eig_work, eigenpairs, eigenvalues, eigvals_work
from ._qr_eigenvalues import qr_eigenvalues

__all__ = ["bordered_solve", "bordered_det", "point_tests", "branch_point_tests",
           "real_eigvals", "real_eig", "jacobian_eigvals", "sort_eigenvalues",
           "hopf_step", "hopf_system", "hopf_residual", "all_finite",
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


@numba.njit(cache=True)
def lyapunov_from_jacobians(Js: np.ndarray, q: np.ndarray, omega: float, h: float,
                            coef: np.ndarray) -> float:  # pragma: no cover - compiled
    """The first Lyapunov coefficient of :func:`.equilibria.first_lyapunov_coefficient` from
    its Jacobians, in one compiled call.

    Parameters
    ----------
    Js : ndarray (9 + 4 P, n, n)
        f_x at x; at x + h u_k and at x - h u_k for u = (Re q, Im q, Re qb, Im qb); then,
        for each of the P pairs (u, v) of C, at x + hu + hv, x + hu - hv, x - hu + hv,
        x - hu - hv.
    q : ndarray (n,) complex
        Critical eigenvector (A q = i omega q, |q| = 1).
    omega : float
        Hopf frequency [rad per time unit of the problem].
    h : float
        Difference step.
    coef : ndarray (P,) complex
        The factor of each pair in C(q, q, qb) (1, i or -1).
    """
    n = q.shape[0]
    A = Js[0]
    dJ = np.empty((4, n, n))                # along Re q, Im q, Re qb, Im qb
    for k in range(4):
        for r in range(n):
            for c in range(n):
                dJ[k, r, c] = (Js[1 + k, r, c] - Js[5 + k, r, c]) / (2 * h)
    ev, W = np.linalg.eig(A.T.astype(np.complex128))
    best = 0
    for i in range(1, n):
        if abs(ev[i] + 1j * omega) < abs(ev[best] + 1j * omega):
            best = i
    pv = W[:, best].copy()
    s = 0.0j
    for i in range(n):
        s += np.conj(pv[i]) * q[i]
    pv = pv / np.conj(s)                    # p^H q = 1
    qb = np.conj(q)
    Ac = A.astype(np.complex128)
    h11 = np.linalg.solve(Ac, _bilinear(dJ[0], dJ[1], qb))
    M = -Ac
    for i in range(n):
        M[i, i] += 2j * omega
    h20 = np.linalg.solve(M, _bilinear(dJ[0], dJ[1], q))
    cq = np.zeros(n, dtype=np.complex128)   # C(q, q, qb)
    for m in range(coef.shape[0]):
        J4 = Js[9 + 4 * m:13 + 4 * m]
        for r in range(n):
            acc = 0.0j
            for c in range(n):
                acc += ((J4[0, r, c] - J4[1, r, c] - J4[2, r, c] + J4[3, r, c])
                        / (4 * h * h)) * qb[c]
            cq[r] += coef[m] * acc
    val = (_inner(pv, cq) - 2 * _inner(pv, _bilinear(dJ[0], dJ[1], h11))
           + _inner(pv, _bilinear(dJ[2], dJ[3], h20)))
    return val.real / (2 * omega)


@numba.njit(cache=True)
def _bilinear(d_re: np.ndarray, d_im: np.ndarray,
              v: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """d_re v + i d_im v: B(u, v) from the real directional derivatives of f_x along Re u
    and Im u."""
    n = v.shape[0]
    out = np.empty(n, dtype=np.complex128)
    for r in range(n):
        a = 0.0j
        b = 0.0j
        for c in range(n):
            a += d_re[r, c] * v[c]
            b += d_im[r, c] * v[c]
        out[r] = a + 1j * b
    return out


@numba.njit(cache=True)
def _inner(a: np.ndarray, b: np.ndarray) -> complex:  # pragma: no cover - compiled
    """a^H b."""
    s = 0.0j
    for i in range(a.shape[0]):
        s += np.conj(a[i]) * b[i]
    return s


@numba.njit(cache=True)
def lyapunov_states(x: np.ndarray, q: np.ndarray,
                    h: float) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """The states at which :func:`lyapunov_from_jacobians` needs f_x, and its ``coef``: x;
    x + h u_k and x - h u_k for u = (Re q, Im q, Re qb, Im qb); for each pair (u, v) of
    nonzero directions among (Re q, Im q), x + hu + hv, x + hu - hv, x - hu + hv, x - hu - hv.
    """
    n = x.shape[0]
    dirs = np.empty((4, n))
    for i in range(n):
        dirs[0, i] = q[i].real
        dirs[1, i] = q[i].imag
        dirs[2, i] = q[i].real
        dirs[3, i] = -q[i].imag
    nonzero = np.zeros(2, dtype=np.bool_)
    for d in range(2):
        for i in range(n):
            if dirs[d, i] != 0.0:
                nonzero[d] = True
    factor = np.array([1.0 + 0.0j, 1j])
    P = int(nonzero[0]) + int(nonzero[1])
    P = P * P
    X = np.empty((9 + 4 * P, n))
    coef = np.empty(P, dtype=np.complex128)
    for i in range(n):
        X[0, i] = x[i]
        for k in range(4):
            X[1 + k, i] = x[i] + h * dirs[k, i]
            X[5 + k, i] = x[i] - h * dirs[k, i]
    m = 0
    for a in range(2):
        if not nonzero[a]:
            continue
        for b in range(2):
            if not nonzero[b]:
                continue
            coef[m] = factor[a] * factor[b]
            for i in range(n):
                u, v = h * dirs[a, i], h * dirs[b, i]
                X[9 + 4 * m, i] = x[i] + u + v
                X[10 + 4 * m, i] = x[i] + u - v
                X[11 + 4 * m, i] = x[i] - u + v
                X[12 + 4 * m, i] = x[i] - u - v
            m += 1
    return X, coef


@numba.njit(cache=True)
def hopf_newton_update(z: np.ndarray, c: np.ndarray, f: np.ndarray, Js: np.ndarray,
                       fa: np.ndarray, J_plus: np.ndarray, J_minus: np.ndarray, hx: float,
                       ha: float) -> np.ndarray:  # pragma: no cover - compiled
    """The Newton update of the Hopf system of :func:`.equilibria.locate_hopf` at
    z = (x, a, omega, v_r, v_i), in one compiled call.

    Parameters
    ----------
    z : ndarray (3 n + 2,)
        The iterate.
    c : ndarray (n,)
        Normalisation vector (c^T v_r = 1, c^T v_i = 0).
    f : ndarray (n,)
        f at (x, a).
    Js : ndarray (2 n + 1, n, n)
        f_x at x, then at x + hx e_k and at x - hx e_k (k = 0..n-1).
    fa : ndarray (n,)
        df/da at (x, a).
    J_plus, J_minus : ndarray (n, n)
        f_x at (x, a + ha) and (x, a - ha).
    hx, ha : float
        The difference steps in the states and in the parameter.

    Returns
    -------
    ndarray (3 n + 2,)
        dz solving M dz = -G (M the Jacobian of the system, second derivatives of f by
        central differences of f_x).
    """
    n = c.shape[0]
    om = z[n + 1]
    vr = z[n + 2:2 * n + 2]
    vi = z[2 * n + 2:]
    Jx = Js[0]
    N = 3 * n + 2
    M = np.zeros((N, N))
    G = np.empty(N)
    for r in range(n):
        for k in range(n):
            M[r, k] = Jx[r, k]
            # column k of the v-rows: (d f_x / d x_k) v
            sr = 0.0
            si = 0.0
            for cc in range(n):
                d = (Js[1 + k, r, cc] - Js[1 + n + k, r, cc]) / (2 * hx)
                sr += d * vr[cc]
                si += d * vi[cc]
            M[n + r, k] = sr
            M[2 * n + r, k] = si
        M[r, n] = fa[r]
        sr = 0.0
        si = 0.0
        for cc in range(n):
            d = (J_plus[r, cc] - J_minus[r, cc]) / (2 * ha)
            sr += d * vr[cc]
            si += d * vi[cc]
        M[n + r, n] = sr
        M[2 * n + r, n] = si
        M[n + r, n + 1] = vi[r]
        M[2 * n + r, n + 1] = -vr[r]
        for cc in range(n):
            M[n + r, n + 2 + cc] = Jx[r, cc]
            M[2 * n + r, 2 * n + 2 + cc] = Jx[r, cc]
        M[n + r, 2 * n + 2 + r] = om
        M[2 * n + r, n + 2 + r] = -om
    for cc in range(n):
        M[3 * n, n + 2 + cc] = c[cc]
        M[3 * n + 1, 2 * n + 2 + cc] = c[cc]
    hopf_system(f, Jx, z, c, G)
    for i in range(N):
        G[i] = -G[i]
    return np.linalg.solve(M, G)


@numba.njit(cache=True)
def hopf_system(f: np.ndarray, J: np.ndarray, z: np.ndarray, c: np.ndarray,
                G: np.ndarray) -> None:  # pragma: no cover - compiled
    """The Hopf system of :func:`.equilibria.locate_hopf` at z = (x, a, omega, v_r, v_i) into
    G (3 n + 2,): (f, J v_r + omega v_i, J v_i - omega v_r, c^T v_r - 1, c^T v_i), from f
    and J = f_x at (x, a)."""
    n = f.shape[0]
    om = z[n + 1]
    for r in range(n):
        gr = 0.0
        gi = 0.0
        for cc in range(n):
            gr += J[r, cc] * z[n + 2 + cc]
            gi += J[r, cc] * z[2 * n + 2 + cc]
        G[r] = f[r]
        G[n + r] = gr + om * z[2 * n + 2 + r]
        G[2 * n + r] = gi - om * z[n + 2 + r]
    cr = 0.0
    ci = 0.0
    for cc in range(n):
        cr += c[cc] * z[n + 2 + cc]
        ci += c[cc] * z[2 * n + 2 + cc]
    G[3 * n] = cr - 1.0
    G[3 * n + 1] = ci


@numba.njit(cache=True)
def hopf_step(z: np.ndarray, dz: np.ndarray,
              n: int) -> tuple[np.ndarray, float]:  # pragma: no cover - compiled
    """The next iterate of the Hopf Newton iteration: z + dz, the parameter's step (dz[n])
    limited to 20 % of max(1, |z[n]|) (dz scaled in place where it is larger), and the
    largest relative update max |dz_i| / (1 + |z_i + dz_i|) over x, the parameter and omega
    (i < n + 2; nan if an update is nan)."""
    lim = 0.2 * max(1.0, abs(z[n]))
    if abs(dz[n]) > lim:
        scale = lim / abs(dz[n])
        for i in range(dz.shape[0]):
            dz[i] *= scale
    out = np.empty(z.shape[0])
    for i in range(z.shape[0]):
        out[i] = z[i] + dz[i]
    rel = 0.0
    for i in range(n + 2):
        r = abs(dz[i]) / (1.0 + abs(out[i]))
        if np.isnan(r):
            return out, np.nan
        rel = max(rel, r)
    return out, rel


@numba.njit(cache=True)
def hopf_residual(f: np.ndarray, J: np.ndarray, z: np.ndarray,
                  c: np.ndarray) -> float:  # pragma: no cover - compiled
    """max |G| of the Hopf system (:func:`hopf_system`) at z, from f and J = f_x at (x, a);
    nan if G has a nan."""
    G = np.empty(3 * f.shape[0] + 2)
    hopf_system(f, J, z, c, G)
    worst = 0.0
    for g in G:
        if np.isnan(g):
            return np.nan
        worst = max(worst, abs(g))
    return worst


@numba.njit(cache=True)
def real_eigvals(J: np.ndarray) -> tuple[np.ndarray, bool]:  # pragma: no cover - compiled
    """The eigenvalues of the real square matrix J (LAPACK's dgeev, as
    ``numpy.linalg.eigvals``) and whether they are valid (J finite, dgeev converged, the
    eigenvalues finite); the caller falls back to NumPy (and its error) where not."""
    n = J.shape[0]
    vals = np.zeros(n, dtype=np.complex128)
    if not all_finite(J):
        return vals, False
    info = eigenvalues(J, vals, eigvals_work(n))
    return vals, info == 0 and all_finite(vals)


@numba.njit(cache=True)
def real_eig(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:  # pragma: no cover
    """Eigenvalues and unit right eigenvectors of the real square matrix J, as
    ``numpy.linalg.eig`` (dgeev, :func:`._lapack.eigenpairs`): ``(vals, vecs, valid)`` with
    ``vecs[:, i]`` the eigenvector of ``vals[i]`` (NumPy's layout); ``valid`` False where J
    is not finite or dgeev did not converge (the caller then falls back to NumPy)."""
    n = J.shape[0]
    vals = np.zeros(n, dtype=np.complex128)
    rows = np.zeros((n, n), dtype=np.complex128)
    if not all_finite(J):
        return vals, rows.T, False
    info = eigenpairs(J, vals, rows, eig_work(n))
    return vals, rows.T, info == 0


@numba.njit(cache=True)
def jacobian_eigvals(J: np.ndarray) -> tuple[np.ndarray, bool]:  # pragma: no cover - compiled
    """The eigenvalues of the real square matrix J (a small Jacobian [1/s]) by the compiled
    Francis QR of :mod:`._qr_eigenvalues` (about 4 us at n = 7, dgeev 9-11 us), by dgeev
    (:func:`real_eigvals`) where that does not converge; and whether they are valid, as
    :func:`real_eigvals`. The same eigenvalues as NumPy's to rounding (eps times the norm of
    the balanced J), in another order."""
    n = J.shape[0]
    vals = np.zeros(n, dtype=np.complex128)
    info = qr_eigenvalues(J, vals, np.empty((n, n)), np.empty(max(n, 3)))
    if info == 1:                           # a non-finite entry
        return vals, False
    if info != 0:
        return real_eigvals(J)
    return vals, all_finite(vals)


@numba.njit(cache=True)
def branch_point_tests(DF: np.ndarray, ref: np.ndarray, t: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, bool, bool]:  # pragma: no cover
    """:func:`point_tests` of the point with Jacobian DF = [f_x f_p], its eigenvalues from
    :func:`jacobian_eigvals` in the same call: ``(values, eigenvalues, matched, valid)``;
    where ``valid`` is False (no valid eigenvalues) the rest means nothing."""
    n = DF.shape[0]
    ev, ok = jacobian_eigvals(np.ascontiguousarray(DF[:, :n]))
    if not ok:
        return np.empty(n + 2), ev, False, False
    values, srt, matched = point_tests(ev, ref, DF, t)
    return values, srt, matched, True
