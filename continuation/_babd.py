"""Compiled structured linear algebra of the collocation Jacobian.

The collocation Jacobian of a periodic orbit is a bordered almost-block-diagonal (BABD)
matrix: per mesh interval a block coupling its left mesh point, its NCOL-1 interior nodes and
its right mesh point (plus two dense columns for T and the parameter), the periodicity rows,
and two dense rows (phase condition and pseudo-arclength). It is solved in O(NTST n^3):

1. condensation - on every interval, Gaussian elimination with partial pivoting removes the
   interior nodes, leaving n equations in the two mesh points;
2. sequential elimination of the mesh points U_1 .. U_(NTST-1), each by partial pivoting over
   the 2n rows that contain it (the stable "local" elimination of BABD solvers), with U_NTST
   replaced by U_0 through the periodicity rows;
3. a dense (n + 2) system for U_0 and (T, a); back-substitution in reverse order.

The border rows are reduced by every elimination step (as extra rows that are never pivots).
Everything runs inside numba. The transfer matrices of the condensed interval equations give
the monodromy matrix.

Factorisation kept for several solves
-------------------------------------
:func:`babd_solve` eliminates and solves in one pass. :func:`babd_factor` performs the same
elimination once and keeps every multiplier - the blocks first (:func:`factor_blocks`, which
does not depend on the border rows and can work in place on blocks assembled in its column
order, :func:`arranged_blocks`), then the border rows (:func:`border_factors`, which can border
the same factorised blocks again for other rows) - so that :func:`babd_factor_solve` (x = M^-1 b),
:func:`babd_factor_solve_transpose` (x = M^-T b) and :func:`babd_factor_monodromy` cost
O(NTST NCOL^2 n^2) each afterwards. It handles a more general structured matrix M, of which
the periodic-orbit Jacobian is the case ``nc = 1, R = I, Pz = 0``:

* ``nc`` copies X^0 .. X^(nc-1) of the node values (each (NTST NCOL + 1) x n) that share the
  interval blocks C_j (e.g. the real and imaginary parts of a complex Floquet eigenfunction),
  plus ``nz`` dense unknowns z;
* rows, per copy c: the collocation rows C_j [X^c_left, X^c_interior, X^c_right] + Cz[c, j] z
  and the boundary rows X^c_N - sum_c' R[c, c'] X^c'_0 + Pz[c] z (R an (nc n) x (nc n)
  matrix, read in n x n blocks R[c, c']); then ``nb = nz`` dense border rows
  sum_c Brd[:, c] . X^c + Bz z.

Vector layouts: an unknown vector is ``(X^0 nodes (flattened), ..., X^(nc-1) nodes, z)``; a
right-hand side is ``(copy 0: collocation rows, boundary rows, ..., copy nc-1: ..., border
rows)``. The elimination is the one above: interior nodes condensed interval by interval,
mesh points U_1 .. U_(N-1) eliminated in sequence by partial pivoting over 2n rows (the same
multipliers for every copy), then X_N = R X_0 - Pz z + r substituted and a dense
(nc n + nz) system solved in (X^c_0, z). The transposed solve runs the adjoint of every step
in reverse order with the same factors.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

__all__ = ["babd_solve", "babd_monodromy", "collocation_blocks", "collocation_system",
           "collocation_system_arranged", "collocation_residual", "arranged_blocks",
           "factor_blocks", "border_factors", "border_factors_flat",
           "colloc_interp", "piecewise_extrema_many", "babd_factor", "babd_factor_solve",
           "babd_factor_solve_transpose",
           "babd_factor_monodromy", "periodic_coupling"]


@numba.njit(cache=True)
def collocation_blocks(Dc: np.ndarray, Lc: np.ndarray, h: np.ndarray, T: float, J: np.ndarray,
                       f: np.ndarray, fa: np.ndarray, C: np.ndarray,
                       Cz: np.ndarray) -> None:  # pragma: no cover - compiled
    """Fill the interval blocks C[j] = Dc (x) I - h_j T Lc (x) J_jk and the (T, a) columns
    Cz[j] = (-h_j f_jk, -h_j T f_a,jk) of the collocation Jacobian.

    Shapes: Dc, Lc (m, m+1); h (N,); J (N, m, n, n); f, fa (N, m, n); C (N, m n, (m+1) n);
    Cz (N, m n, 2).
    """
    N = J.shape[0]
    m = J.shape[1]
    n = J.shape[2]
    for j in range(N):
        hT = h[j] * T
        for k in range(m):
            for r in range(n):
                row = k * n + r
                for i in range(m + 1):
                    lc = hT * Lc[k, i]
                    dc = Dc[k, i]
                    base = i * n
                    for c in range(n):
                        C[j, row, base + c] = -lc * J[j, k, r, c]
                    C[j, row, base + r] += dc
                Cz[j, row, 0] = -h[j] * f[j, k, r]
                Cz[j, row, 1] = -hT * fa[j, k, r]


@numba.njit(cache=True, fastmath=True)
def _eliminate(A: np.ndarray, k: int) -> None:  # pragma: no cover - compiled
    """In-place Gaussian elimination with partial pivoting on the first k columns of A."""
    r, c = A.shape
    for col in range(k):
        p = col
        best = abs(A[col, col])
        for i in range(col + 1, r):
            v = abs(A[i, col])
            if v > best:
                best = v
                p = i
        if p != col:
            for jj in range(c):
                tmp = A[col, jj]
                A[col, jj] = A[p, jj]
                A[p, jj] = tmp
        piv = A[col, col]
        if piv == 0.0:
            continue
        for i in range(col + 1, r):
            fct = A[i, col] / piv
            if fct != 0.0:
                for jj in range(col, c):
                    A[i, jj] -= fct * A[col, jj]


@numba.njit(cache=True)
def _reduce_rows(B: np.ndarray, P: np.ndarray, cols: np.ndarray, k: int,
                 pcols: np.ndarray) -> None:  # pragma: no cover - compiled
    """Eliminate the unknowns ``cols[0..k-1]`` from rows B using upper-triangular pivot rows P.

    P has its unknowns laid out in ``pcols`` (column index of B for every column of P); the
    first k columns of P are upper triangular in the unknowns ``cols``.
    """
    nb = B.shape[0]
    for col in range(k):
        piv = P[col, col]
        if piv == 0.0:
            continue
        bc = cols[col]
        for r in range(nb):
            fct = B[r, bc] / piv
            if fct != 0.0:
                for jj in range(P.shape[1]):
                    B[r, pcols[jj]] -= fct * P[col, jj]


@numba.njit(cache=True)
def _back(P: np.ndarray, k: int, known: np.ndarray) -> np.ndarray:  # pragma: no cover
    """Solve the k pivot rows P (upper triangular in their first k columns) for those
    unknowns; ``known`` holds the values of the remaining columns (last column = rhs)."""
    x = np.zeros(k)
    ncol = P.shape[1]
    for i in range(k - 1, -1, -1):
        s = P[i, ncol - 1]
        for jj in range(k, ncol - 1):
            s -= P[i, jj] * known[jj - k]
        for jj in range(i + 1, k):
            s -= P[i, jj] * x[jj]
        x[i] = s / P[i, i]
    return x


@numba.njit(cache=True)
def babd_solve(C: np.ndarray, Cz: np.ndarray, phase: np.ndarray, brow: np.ndarray,
               rhs: np.ndarray, n: int, N: int, m: int) -> np.ndarray:  # pragma: no cover
    """Solve [J; brow^T] x = rhs for the collocation Jacobian J.

    Parameters
    ----------
    C : (N, m n, (m+1) n)
        Interval blocks (columns: left mesh point, interior nodes, right mesh point).
    Cz : (N, m n, 2)
        Columns of (T, a).
    phase : (n_nodes n,)
        Phase row over the node values.
    brow : (n_nodes n + 2,)
        Extra border row (e.g. the weighted tangent).
    rhs : (n_nodes n + 2,)
        Right-hand side: collocation (N m n), periodicity (n), phase, border.
    """
    nodes = N * m + 1
    nu = nodes * n
    k = (m - 1) * n
    # ---- border rows (2) over all unknowns + rhs: layout [u nodes (nu) | z (2) | rhs]
    B = np.zeros((2, nu + 3))
    for jj in range(nu):
        B[0, jj] = phase[jj]
        B[1, jj] = brow[jj]
    B[1, nu] = brow[nu]
    B[1, nu + 1] = brow[nu + 1]
    B[0, nu + 2] = rhs[N * m * n + n]
    B[1, nu + 2] = rhs[N * m * n + n + 1]
    # ---- 1. condensation of every interval
    # augmented: [interior k | left n | right n | z 2 | rhs 1]
    width = k + 2 * n + 3
    piv_int = np.zeros((N, k, width))
    red = np.zeros((N, n, 2 * n + 3))      # [left | right | z | rhs]
    cols_int = np.zeros(k, dtype=np.int64)
    pcols = np.zeros(width, dtype=np.int64)
    for j in range(N):
        A = np.zeros((m * n, width))
        for r in range(m * n):
            for c in range(k):
                A[r, c] = C[j, r, n + c]
            for c in range(n):
                A[r, k + c] = C[j, r, c]
                A[r, k + n + c] = C[j, r, m * n + c]
            A[r, k + 2 * n] = Cz[j, r, 0]
            A[r, k + 2 * n + 1] = Cz[j, r, 1]
            A[r, k + 2 * n + 2] = rhs[j * m * n + r]
        _eliminate(A, k)
        piv_int[j] = A[:k]
        for r in range(n):
            for c in range(2 * n + 3):
                red[j, r, c] = A[k + r, k + c]
        # border rows: eliminate the interior nodes of interval j
        base = j * m * n
        for c in range(k):
            cols_int[c] = base + n + c
        for c in range(n):
            pcols[k + c] = base + c
            pcols[k + n + c] = base + m * n + c
        for c in range(k):
            pcols[c] = base + n + c
        pcols[k + 2 * n] = nu
        pcols[k + 2 * n + 1] = nu + 1
        pcols[k + 2 * n + 2] = nu + 2
        _reduce_rows(B, piv_int[j], cols_int, k, pcols)
    # ---- periodicity: U_N = U_0 + r_per; substitute in the last interval and the border
    rper = rhs[N * m * n:N * m * n + n]
    last = N - 1
    for r in range(n):
        s = 0.0
        for c in range(n):
            s += red[last, r, n + c] * rper[c]
        red[last, r, 2 * n + 2] -= s
    for r in range(2):
        s = 0.0
        for c in range(n):
            a = B[r, N * m * n + c]
            B[r, c] += a
            s += a * rper[c]
            B[r, N * m * n + c] = 0.0
        B[r, nu + 2] -= s
    # ---- 2. sequential elimination of U_1 .. U_{N-1}
    # S: n rows over [U_0 | U_j | z | rhs]
    S = np.zeros((n, 3 * n + 3))
    for r in range(n):
        for c in range(n):
            S[r, c] = red[0, r, c]          # U_0
            S[r, n + c] = red[0, r, n + c]  # U_1
        S[r, 2 * n] = red[0, r, 2 * n]
        S[r, 2 * n + 1] = red[0, r, 2 * n + 1]
        S[r, 2 * n + 2] = red[0, r, 2 * n + 2]
    if N == 1:
        for r in range(n):
            for c in range(n):
                S[r, c] += S[r, n + c]
                S[r, n + c] = 0.0
    piv_mesh = np.zeros((max(N - 1, 1), n, 3 * n + 3))  # [U_j | U_0 | U_j+1 | z | rhs]
    cols_m = np.zeros(n, dtype=np.int64)
    pc = np.zeros(3 * n + 3, dtype=np.int64)
    for j in range(1, N):
        M2 = np.zeros((2 * n, 3 * n + 3))
        for r in range(n):
            for c in range(n):
                M2[r, c] = S[r, n + c]          # U_j
                M2[r, n + c] = S[r, c]          # U_0
            M2[r, 3 * n] = S[r, 2 * n]
            M2[r, 3 * n + 1] = S[r, 2 * n + 1]
            M2[r, 3 * n + 2] = S[r, 2 * n + 2]
        for r in range(n):
            for c in range(n):
                M2[n + r, c] = red[j, r, c]              # U_j
                if j == N - 1:
                    M2[n + r, n + c] += red[j, r, n + c]  # U_N -> U_0
                else:
                    M2[n + r, 2 * n + c] = red[j, r, n + c]  # U_j+1
            M2[n + r, 3 * n] = red[j, r, 2 * n]
            M2[n + r, 3 * n + 1] = red[j, r, 2 * n + 1]
            M2[n + r, 3 * n + 2] = red[j, r, 2 * n + 2]
        _eliminate(M2, n)
        piv_mesh[j - 1] = M2[:n]
        # new S over [U_0 | U_j+1 | z | rhs]
        for r in range(n):
            for c in range(n):
                S[r, c] = M2[n + r, n + c]
                S[r, n + c] = M2[n + r, 2 * n + c]
            S[r, 2 * n] = M2[n + r, 3 * n]
            S[r, 2 * n + 1] = M2[n + r, 3 * n + 1]
            S[r, 2 * n + 2] = M2[n + r, 3 * n + 2]
        # border rows: eliminate U_j (node index j*m)
        for c in range(n):
            cols_m[c] = j * m * n + c
            pc[c] = j * m * n + c
            pc[n + c] = c
            pc[2 * n + c] = (j + 1) * m * n + c if j < N - 1 else c
        pc[3 * n] = nu
        pc[3 * n + 1] = nu + 1
        pc[3 * n + 2] = nu + 2
        if j == N - 1:
            # the U_j+1 = U_N columns are zero in M2 (moved to U_0); map them to a harmless
            # column: the U_0 columns again with zero coefficients
            for c in range(n):
                pc[2 * n + c] = c
        _reduce_rows(B, piv_mesh[j - 1], cols_m, n, pc)
    # ---- 3. final (n + 2) system in U_0 and z
    F = np.zeros((n + 2, n + 2))
    g = np.zeros(n + 2)
    for r in range(n):
        for c in range(n):
            F[r, c] = S[r, c]
        F[r, n] = S[r, 2 * n]
        F[r, n + 1] = S[r, 2 * n + 1]
        g[r] = S[r, 2 * n + 2]
    for r in range(2):
        for c in range(n):
            F[n + r, c] = B[r, c]
        F[n + r, n] = B[r, nu]
        F[n + r, n + 1] = B[r, nu + 1]
        g[n + r] = B[r, nu + 2]
    sol = np.linalg.solve(F, g)
    x = np.zeros(nu + 2)
    for c in range(n):
        x[c] = sol[c]
    x[nu] = sol[n]
    x[nu + 1] = sol[n + 1]
    # back-substitute U_{N-1} .. U_1
    known = np.zeros(2 * n + 3)
    for j in range(N - 1, 0, -1):
        for c in range(n):
            known[c] = x[c]                                     # U_0
            known[n + c] = x[(j + 1) * m * n + c] if j < N - 1 else 0.0
        known[2 * n] = x[nu]
        known[2 * n + 1] = x[nu + 1]
        uj = _back(piv_mesh[j - 1], n, known)
        for c in range(n):
            x[j * m * n + c] = uj[c]
    for c in range(n):
        x[N * m * n + c] = x[c] + rper[c]
    # interior nodes of every interval
    known2 = np.zeros(2 * n + 2)
    for j in range(N):
        for c in range(n):
            known2[c] = x[j * m * n + c]
            known2[n + c] = x[(j + 1) * m * n + c]
        known2[2 * n] = x[nu]
        known2[2 * n + 1] = x[nu + 1]
        w = _back(piv_int[j], k, known2)
        for c in range(k):
            x[j * m * n + n + c] = w[c]
    return x


@numba.njit(cache=True)
def babd_monodromy(C: np.ndarray, n: int, N: int, m: int) -> np.ndarray:  # pragma: no cover
    """Monodromy matrix: product of the condensed interval transfer matrices."""
    k = (m - 1) * n
    M = np.eye(n)
    width = k + 2 * n
    for j in range(N):
        A = np.zeros((m * n, width))
        for r in range(m * n):
            for c in range(k):
                A[r, c] = C[j, r, n + c]
            for c in range(n):
                A[r, k + c] = C[j, r, c]
                A[r, k + n + c] = C[j, r, m * n + c]
        _eliminate(A, k)
        CL = np.ascontiguousarray(A[k:, k:k + n])
        CR = np.ascontiguousarray(A[k:, k + n:k + 2 * n])
        G = -np.linalg.solve(CR, CL)
        M = G @ M
    return M


# ============================================================================ sampling

@numba.njit(cache=True)
def piecewise_values(mesh_tau: np.ndarray, U: np.ndarray, tau: np.ndarray,
                     m: int) -> np.ndarray:  # pragma: no cover - compiled
    """The collocation polynomial with node values U (N m + 1, n) on the mesh ``mesh_tau``
    (N + 1,) at the points tau (P,) in [0, 1] (taken modulo 1): (P, n)."""
    out = np.zeros((tau.shape[0], U.shape[1]))
    _piecewise_into(mesh_tau, U, tau, m, out)
    return out


@numba.njit(cache=True)
def _same_mesh_as_before(mesh_tau: np.ndarray, i: int) -> bool:  # pragma: no cover - compiled
    """Whether orbit i's mesh (row i of mesh_tau) is orbit i - 1's, point for point."""
    if i == 0:
        return False
    for r in range(mesh_tau.shape[1]):
        if mesh_tau[i, r] != mesh_tau[i - 1, r]:
            return False
    return True


@numba.njit(cache=True)
def piecewise_values_many(mesh_tau: np.ndarray, U: np.ndarray, tau: np.ndarray,
                          m: int) -> np.ndarray:  # pragma: no cover - compiled
    """:func:`piecewise_values` of M orbits on meshes of the same NTST: mesh_tau (M, N + 1),
    U (M, N m + 1, n) -> (M, P, n). The interval and basis values of every point are
    computed once for a run of orbits on the same mesh (a branch adapts its mesh every few
    steps) and applied to each (the same numbers as computing them per orbit)."""
    M = U.shape[0]
    P = tau.shape[0]
    out = np.zeros((M, P, U.shape[2]))
    js = np.empty(P, dtype=np.int64)
    Ls = np.empty((m + 1, P))
    for i in range(M):
        if not _same_mesh_as_before(mesh_tau, i):
            _piecewise_basis(mesh_tau[i], tau, m, js, Ls)
        _piecewise_apply(U[i], js, Ls, m, out[i])
    return out


@numba.njit(cache=True)
def piecewise_extrema_many(mesh_tau: np.ndarray, U: np.ndarray, tau: np.ndarray,
                           m: int):  # pragma: no cover - compiled
    """The largest and smallest value of each component over the points tau of M orbits on
    meshes of the same NTST: ``(hi, lo)``, each (M, n) - the maximum and minimum over axis 1
    of :func:`piecewise_values_many` (the same values: each the sum over the basis in the
    order of :func:`_piecewise_apply`; nan where a value is nan), without the (M, P, n)
    array: one component of one orbit at a time, over all points at once, scanned as it is
    summed."""
    M = U.shape[0]
    P = tau.shape[0]
    n = U.shape[2]
    hi = np.empty((M, n))
    lo = np.empty((M, n))
    js = np.empty(P, dtype=np.int64)
    Ls = np.empty((m + 1, P))
    a = np.empty(P)
    for i in range(M):
        if not _same_mesh_as_before(mesh_tau, i):
            _piecewise_basis(mesh_tau[i], tau, m, js, Ls)
            for q in range(P):
                js[q] *= m                  # the first node of the point's interval
        for c in range(n):
            for q in range(P):
                a[q] = 0.0
            for ii in range(m + 1):
                li = Ls[ii]
                for q in range(P):
                    a[q] += li[q] * U[i, js[q] + ii, c]
            big = a[0]
            small = big
            bad = big != big
            for q in range(1, P):
                v = a[q]
                if v != v:
                    bad = True
                elif v > big:
                    big = v
                elif v < small:
                    small = v
            hi[i, c] = np.nan if bad else big
            lo[i, c] = np.nan if bad else small
    return hi, lo


@numba.njit(cache=True)
def _piecewise_into(mesh_tau: np.ndarray, U: np.ndarray, tau: np.ndarray, m: int,
                    out: np.ndarray) -> None:  # pragma: no cover - compiled
    """out += the collocation polynomial of U on the mesh at the points tau."""
    P = tau.shape[0]
    js = np.empty(P, dtype=np.int64)
    Ls = np.empty((m + 1, P))
    _piecewise_basis(mesh_tau, tau, m, js, Ls)
    _piecewise_apply(U, js, Ls, m, out)


@numba.njit(cache=True)
def _piecewise_basis(mesh_tau: np.ndarray, tau: np.ndarray, m: int, js: np.ndarray,
                     Ls: np.ndarray) -> None:  # pragma: no cover - compiled
    """The interval js[q] of every point tau[q] (modulo 1) on the mesh and the values
    Ls[i, q] of the m + 1 Lagrange basis polynomials of its nodes there, each the product
    over jj != i of (s - jj/m) / (i/m - jj/m) in the order of jj (the loop over the points
    innermost, vectorised; every value as a point-by-point product gives it)."""
    N = mesh_tau.shape[0] - 1
    P = tau.shape[0]
    inv = np.empty((m + 1, m + 1))      # 1 / (node_i - node_jj) on the reference interval
    node = np.empty(m + 1)              # jj / m (once, not per point and factor)
    for i in range(m + 1):
        node[i] = i / m
        for jj in range(m + 1):
            inv[i, jj] = 1.0 / (i / m - jj / m) if jj != i else 0.0
    sv = np.empty(P)
    lo = 0
    for q in range(P):
        t = tau[q]
        if not 0.0 < t < 1.0:
            t = t % 1.0                     # (a t inside (0, 1) is its own remainder)
        # the last mesh point <= t (searchsorted side='right' - 1), clipped to an interval:
        # lo, the number of mesh points <= t (unique: the mesh is sorted), found from the
        # previous point's by a few steps forward for sorted points (a branch's samples),
        # else by bisection
        while lo <= N and mesh_tau[lo] <= t:
            lo += 1
        if lo > 0 and not mesh_tau[lo - 1] <= t:
            lo, hi = 0, N + 1
            while lo < hi:
                mid = (lo + hi) // 2
                if mesh_tau[mid] <= t:
                    lo = mid + 1
                else:
                    hi = mid
        j = min(max(lo - 1, 0), N - 1)
        js[q] = j
        sv[q] = (t - mesh_tau[j]) / (mesh_tau[j + 1] - mesh_tau[j])
    for i in range(m + 1):
        Li = Ls[i]
        for q in range(P):
            Li[q] = 1.0
        for jj in range(m + 1):
            if jj != i:
                nj = node[jj]
                w = inv[i, jj]
                for q in range(P):
                    Li[q] *= (sv[q] - nj) * w


@numba.njit(cache=True)
def _piecewise_apply(U: np.ndarray, js: np.ndarray, Ls: np.ndarray, m: int,
                     out: np.ndarray) -> None:  # pragma: no cover - compiled
    """out[q] += sum_i Ls[i, q] U[js[q] m + i] (see :func:`_piecewise_basis`).

    Points of one interval are taken together (a run of equal js: a branch's sorted
    samples), the sum over i in the same order for every point, so the loop over the points
    is contiguous (vectorised) and the values are those of a point-by-point sum."""
    n = U.shape[1]
    P = js.shape[0]
    acc = np.empty((n, P))
    for c in range(n):
        for q in range(P):
            acc[c, q] = out[q, c]
    q0 = 0
    while q0 < P:
        j = js[q0]
        q1 = q0 + 1
        while q1 < P and js[q1] == j:
            q1 += 1
        for i in range(m + 1):
            row = j * m + i
            li = Ls[i]
            for c in range(n):
                u = U[row, c]
                a = acc[c]
                for q in range(q0, q1):
                    a[q] += li[q] * u
        q0 = q1
    for q in range(P):
        for c in range(n):
            out[q, c] = acc[c, q]


# ============================================================================ fused assembly

@numba.njit(cache=True)
def colloc_interp(U: np.ndarray, Lc: np.ndarray, Dc: np.ndarray, N: int, m: int,
                  n: int) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """u and du/dsigma at the collocation points from the node values U (nodes, n): two
    (N m, n) arrays (row j m + k: interval j, Gauss point k)."""
    uc = np.empty((N * m, n))
    duc = np.empty((N * m, n))
    for j in range(N):
        for k in range(m):
            row = j * m + k
            for c in range(n):
                # (the sums in local variables, node by node from 0.0: the arithmetic of
                # adding into zeroed arrays, without a store and load per term)
                su = 0.0
                sd = 0.0
                for i in range(m + 1):
                    x = U[j * m + i, c]
                    su += Lc[k, i] * x
                    sd += Dc[k, i] * x
                uc[row, c] = su
                duc[row, c] = sd
    return uc, duc


@numba.njit(cache=True)
def collocation_system(Dc: np.ndarray, Lc: np.ndarray, h: np.ndarray, T: float, U: np.ndarray,
                       duc: np.ndarray, f: np.ndarray, J: np.ndarray, fa: np.ndarray,
                       uc: np.ndarray, wref: np.ndarray, F: np.ndarray, C: np.ndarray,
                       Cz: np.ndarray) -> None:  # pragma: no cover - compiled
    """Residual and blocks of the collocation system in one pass.

    Fills F (N m n + n + 1,) with the collocation residuals du/dsigma - h_j T f, the
    periodicity residual U_N - U_0 and the phase residual sum_jk wref_jk . u_jk (wref = the
    quadrature weight times the reference derivative, (N m, n)), and the blocks C, Cz as
    :func:`collocation_blocks` does. Shapes: U (N m + 1, n); duc, f, fa, uc (N m, n);
    J (N m, n, n).
    """
    m = Lc.shape[0]
    n = U.shape[1]
    _collocation_into(Dc, Lc, h, T, U, duc, f, J, fa, uc, wref, F, C, Cz,
                      np.arange(m + 1) * n)


@numba.njit(cache=True)
def collocation_system_arranged(Dc: np.ndarray, Lc: np.ndarray, h: np.ndarray, T: float,
                                U: np.ndarray, duc: np.ndarray, f: np.ndarray, J: np.ndarray,
                                fa: np.ndarray, uc: np.ndarray, wref: np.ndarray,
                                F: np.ndarray, A: np.ndarray) -> None:  # pragma: no cover
    """:func:`collocation_system` with the blocks and their two z columns written straight
    into A (N, m n, (m + 1) n + 2) in the column order of the condensation (see
    :func:`arranged_blocks`), ready to be factorised in place (:func:`factor_blocks`)."""
    m = Lc.shape[0]
    n = U.shape[1]
    k = (m - 1) * n
    off = np.empty(m + 1, dtype=np.int64)      # first column of node i of the interval
    off[0] = k
    for i in range(1, m):
        off[i] = (i - 1) * n
    off[m] = k + n
    _collocation_into(Dc, Lc, h, T, U, duc, f, J, fa, uc, wref, F, A, A[:, :, k + 2 * n:],
                      off)


@numba.njit(cache=True)
def _collocation_into(Dc: np.ndarray, Lc: np.ndarray, h: np.ndarray, T: float, U: np.ndarray,
                      duc: np.ndarray, f: np.ndarray, J: np.ndarray, fa: np.ndarray,
                      uc: np.ndarray, wref: np.ndarray, F: np.ndarray, C: np.ndarray,
                      Cz: np.ndarray, off: np.ndarray) -> None:  # pragma: no cover - compiled
    """The pass of :func:`collocation_system`, node i of an interval at columns off[i]..
    of C."""
    N = h.shape[0]
    m = Lc.shape[0]
    n = U.shape[1]
    collocation_residual(h, T, U, duc, f, uc, wref, F)
    # (the blocks, rows and Jacobians indexed in place, no view of them per row: a view
    # costs two atomic reference counts; 10 % of the pass)
    for j in range(N):
        hT = h[j] * T
        for k in range(m):
            p = j * m + k
            for r in range(n):
                row = k * n + r
                for i in range(m + 1):
                    lc = hT * Lc[k, i]
                    base = off[i]
                    for c in range(n):
                        C[j, row, base + c] = -lc * J[p, r, c]
                    C[j, row, base + r] += Dc[k, i]
                Cz[j, row, 0] = -h[j] * f[p, r]
                Cz[j, row, 1] = -hT * fa[p, r]


@numba.njit(cache=True)
def collocation_residual(h: np.ndarray, T: float, U: np.ndarray, duc: np.ndarray,
                         f: np.ndarray, uc: np.ndarray, wref: np.ndarray,
                         F: np.ndarray) -> None:  # pragma: no cover - compiled
    """The residual part of :func:`collocation_system` (which calls it: the residual of a
    chord iteration is that of a Jacobian evaluation at the same point)."""
    N = h.shape[0]
    n = U.shape[1]
    m = duc.shape[0] // N
    ph = 0.0
    for j in range(N):
        hT = h[j] * T
        for k in range(m):
            p = j * m + k
            for r in range(n):
                F[p * n + r] = duc[p, r] - hT * f[p, r]
                ph += wref[p, r] * uc[p, r]
    nc = N * m * n
    last = N * m
    for r in range(n):
        F[nc + r] = U[last, r] - U[0, r]
    F[nc + n] = ph


# ============================================================================ factorisation

@numba.njit(cache=True, fastmath=True)
def _lu_partial(A: np.ndarray, k: int, piv: np.ndarray) -> None:  # pragma: no cover
    """:func:`_lu_partial_buf` with a buffer of its own."""
    _lu_partial_buf(A, k, piv, np.empty(A.shape[1]))


@numba.njit(cache=True, fastmath=True)
def _lu_partial_buf(A: np.ndarray, k: int, piv: np.ndarray,
                    buf: np.ndarray) -> None:  # pragma: no cover
    """In-place LU with partial (row) pivoting of the first k columns of A (r x c, r >= k).

    At step col the rows col and piv[col] are exchanged in columns col.. only, so the stored
    multipliers (below the diagonal of the first k columns) are applied interleaved with the
    exchanges (see :func:`_apply_e`). Afterwards rows 0..k-1 hold U (upper triangular in the
    first k columns) and rows k.. the eliminated rows (zero in the first k columns, which hold
    multipliers instead). Row col is final once step col is done (later steps exchange and
    update only rows below it): :func:`_eliminate_rows` replays the elimination on other rows.
    (``buf``, at least c long: the pivot row, apart from A - no aliasing, so the update
    vectorises; a caller factorising many blocks passes one buffer for all.)
    """
    r, c = A.shape
    for col in range(k):
        p = col
        best = abs(A[col, col])
        for i in range(col + 1, r):
            v = abs(A[i, col])
            if v > best:
                best = v
                p = i
        piv[col] = p
        if p != col:
            for jj in range(col, c):
                tmp = A[col, jj]
                A[col, jj] = A[p, jj]
                A[p, jj] = tmp
        d = A[col, col]
        if d == 0.0:
            continue
        w = c - col - 1
        for jj in range(w):
            buf[jj] = A[col, col + 1 + jj]
        # (the multipliers times 1 / d: what the compiler makes of a division by d in the
        # loop; two rows per pass share the loads of the pivot row; no test for fct == 0:
        # it stops the vectorisation)
        rd = 1.0 / d
        c1 = col + 1
        i = col + 1
        while i + 1 < r:
            f0 = A[i, col] * rd
            f1 = A[i + 1, col] * rd
            A[i, col] = f0
            A[i + 1, col] = f1
            for jj in range(w):
                b = buf[jj]
                A[i, c1 + jj] -= f0 * b
                A[i + 1, c1 + jj] -= f1 * b
            i += 2
        if i < r:
            fct = A[i, col] * rd
            A[i, col] = fct
            for jj in range(w):
                A[i, c1 + jj] -= fct * buf[jj]


@numba.njit(cache=True, fastmath=True)
def _eliminate_rows(A: np.ndarray, k: int, X: np.ndarray) -> None:  # pragma: no cover
    """The rows X (same columns as A) eliminated by the steps of :func:`_lu_partial` that left
    its factors in A, as extra rows that are never pivots (border rows): afterwards the first
    k columns of X hold x U^-1 and the others x's reduced entries. The same numbers as
    eliminating them along with A, step by step (U's rows are final when their step is
    done). (The row update of :func:`_lu_partial` on rows that are not A's, reading U's row
    in place; one helper for both made the factorisation 10 % slower, inlined or not.)"""
    c = A.shape[1]
    for col in range(k):
        d = A[col, col]
        if d == 0.0:
            continue
        w = c - col - 1
        c1 = col + 1
        for i in range(X.shape[0]):
            fct = X[i, col] / d
            X[i, col] = fct
            for jj in range(w):
                X[i, c1 + jj] -= fct * A[col, c1 + jj]


@numba.njit(cache=True, fastmath=True)
def _apply_e(A: np.ndarray, piv: np.ndarray, k: int, y: np.ndarray) -> None:  # pragma: no cover
    """y <- E y with E = L_(k-1)^-1 P_(k-1) ... L_0^-1 P_0 the elimination of _lu_partial
    (:func:`_apply_e_of` of the one block)."""
    _apply_e_of(A.reshape((1, A.shape[0], A.shape[1])), piv.reshape((1, piv.shape[0])), 0, k,
                y)


@numba.njit(cache=True, fastmath=True)
def _apply_e_of(A: np.ndarray, piv: np.ndarray, j: int, k: int,
                y: np.ndarray) -> None:  # pragma: no cover - compiled
    """:func:`_apply_e` with the j-th factors of stacked A (J, r, c) and piv (J, k), indexed
    in place (no view of them per call: a view costs two atomic reference counts)."""
    r = y.shape[0]
    for col in range(k):
        p = piv[j, col]
        if p != col:
            tmp = y[col]
            y[col] = y[p]
            y[p] = tmp
        yc = y[col]
        if yc != 0.0:
            for i in range(col + 1, r):
                y[i] -= A[j, i, col] * yc


@numba.njit(cache=True, fastmath=True)
def _usolve_of(A: np.ndarray, j: int, k: int, y: np.ndarray) -> None:  # pragma: no cover
    """:func:`_usolve` with the j-th block of stacked A (J, r, c), indexed in place."""
    for i in range(k - 1, -1, -1):
        yi = y[i] / A[j, i, i]
        y[i] = yi
        for r in range(i):
            y[r] -= A[j, r, i] * yi


@numba.njit(cache=True, fastmath=True)
def _apply_et(A: np.ndarray, piv: np.ndarray, k: int, y: np.ndarray) -> None:  # pragma: no cover
    """y <- E^T y (the transpose of :func:`_apply_e`)."""
    r = y.shape[0]
    for col in range(k - 1, -1, -1):
        s = y[col]
        for i in range(col + 1, r):
            s -= A[i, col] * y[i]
        y[col] = s
        p = piv[col]
        if p != col:
            tmp = y[col]
            y[col] = y[p]
            y[p] = tmp


@numba.njit(cache=True, fastmath=True)
def _usolve(A: np.ndarray, k: int, y: np.ndarray) -> None:  # pragma: no cover - compiled
    """y <- U^-1 y, U the upper triangle of A[:k, :k] (column by column: the updates of one
    column are independent of each other, no chain of dependent additions)."""
    for i in range(k - 1, -1, -1):
        yi = y[i] / A[i, i]
        y[i] = yi
        for r in range(i):
            y[r] -= A[r, i] * yi


@numba.njit(cache=True, fastmath=True)
def _utsolve(A: np.ndarray, k: int, y: np.ndarray) -> None:  # pragma: no cover - compiled
    """y <- U^-T y, U the upper triangle of A[:k, :k]."""
    for i in range(k):
        yi = y[i] / A[i, i]
        y[i] = yi
        row = A[i]
        for jj in range(i + 1, k):
            y[jj] -= row[jj] * yi


@numba.njit(cache=True)
def babd_factor(C: np.ndarray, Cz: np.ndarray, R: np.ndarray, Pz: np.ndarray, Brd: np.ndarray,
                Bz: np.ndarray):  # pragma: no cover - compiled
    """Factorise the structured matrix described in the module docstring.

    Parameters
    ----------
    C : (N, m n, (m+1) n)
        Interval blocks (columns: left mesh point, interior nodes, right mesh point), shared by
        all copies.
    Cz : (nc, N, m n, nz)
        z columns of the collocation rows of each copy.
    R : (nc n, nc n)
        Boundary coupling: the boundary rows of copy c are X^c_N - sum_c' R[c, c'] X^c'_0.
    Pz : (nc, n, nz)
        z columns of the boundary rows.
    Brd : (nb, nc, N m + 1, n)
        Border rows over the node values of each copy (nb = nz).
    Bz : (nb, nz)
        Border rows over z.

    Returns
    -------
    tuple
        ``(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf)``, the factors used by
        :func:`babd_factor_solve`, :func:`babd_factor_solve_transpose` and
        :func:`babd_factor_monodromy`.
    """
    nc = Cz.shape[0]
    nz = Cz.shape[3]
    n = Brd.shape[3]
    LU1 = arranged_blocks(C, Cz, n)
    return border_factors(factor_blocks(LU1, n, nc, nz), R, Pz, Brd, Bz)


@numba.njit(cache=True)
def arranged_blocks(C: np.ndarray, Cz: np.ndarray, n: int) -> np.ndarray:  # pragma: no cover
    """The interval blocks in the column order of the condensation, (N, m n, w1): [interior
    nodes | left mesh point | right mesh point | z columns of every copy]."""
    N = C.shape[0]
    mn = C.shape[1]
    nc = Cz.shape[0]
    nz = Cz.shape[3]
    m = mn // n
    k = (m - 1) * n
    LU1 = np.empty((N, mn, k + 2 * n + nc * nz))
    for j in range(N):
        A = LU1[j]
        for r in range(mn):
            for cc in range(k):
                A[r, cc] = C[j, r, n + cc]
            for cc in range(n):
                A[r, k + cc] = C[j, r, cc]
                A[r, k + n + cc] = C[j, r, m * n + cc]
            for c in range(nc):
                for t in range(nz):
                    A[r, k + 2 * n + c * nz + t] = Cz[c, j, r, t]
    return LU1


@numba.njit(cache=True)
def factor_blocks(LU1: np.ndarray, n: int, nc: int, nz: int):  # pragma: no cover - compiled
    """Stages 1 and 2 of the elimination without the border rows, LU1 (see
    :func:`arranged_blocks`) factorised in place.

    Returns
    -------
    tuple
        ``(LU1, piv1, Zs, LU2, piv2, S0, SN, Szz)``: the interval condensations, the z columns
        of every copy after them, the mesh-point eliminations, and the equations left in
        (X_0, X_N, z) - everything of the factorisation that does not depend on the border
        rows (:func:`border_factors` adds those).
    """
    N = LU1.shape[0]
    mn = LU1.shape[1]
    k = mn - n               # the interior unknowns of an interval ((m - 1) n for collocation)
    ncz = nc * nz
    # ---- 1. condensation of every interval: columns [interior | left | right | z of copies]
    piv1 = np.zeros((N, k), dtype=np.int64)
    Zs = np.empty((nc, N, mn, nz))
    buf = np.empty(LU1.shape[2])
    for j in range(N):
        A = LU1[j]
        _lu_partial_buf(A, k, piv1[j], buf)
        for c in range(nc):
            for r in range(mn):
                for t in range(nz):
                    Zs[c, j, r, t] = A[r, k + 2 * n + c * nz + t]
    # ---- 2. sequential elimination of U_1 .. U_(N-1)
    w2 = 3 * n + ncz
    nm = max(N - 1, 1)
    LU2 = np.zeros((nm, 2 * n, w2))
    piv2 = np.zeros((nm, n), dtype=np.int64)
    S0 = np.empty((n, n))     # coefficient of U_0
    Sj = np.empty((n, n))     # coefficient of U_j
    Szz = np.empty((n, ncz))  # z columns of every copy
    for r in range(n):
        for cc in range(n):
            S0[r, cc] = LU1[0, k + r, k + cc]
            Sj[r, cc] = LU1[0, k + r, k + n + cc]
        for c in range(nc):
            for t in range(nz):
                Szz[r, c * nz + t] = Zs[c, 0, k + r, t]
    for j in range(1, N):
        M2 = LU2[j - 1]
        for r in range(n):
            for cc in range(n):
                M2[r, cc] = Sj[r, cc]
                M2[r, n + cc] = S0[r, cc]
                M2[r, 2 * n + cc] = 0.0
                M2[n + r, cc] = LU1[j, k + r, k + cc]
                M2[n + r, n + cc] = 0.0
                M2[n + r, 2 * n + cc] = LU1[j, k + r, k + n + cc]
            for t in range(ncz):
                M2[r, 3 * n + t] = Szz[r, t]
            for c in range(nc):
                for t in range(nz):
                    M2[n + r, 3 * n + c * nz + t] = Zs[c, j, k + r, t]
        _lu_partial_buf(M2, n, piv2[j - 1], buf)
        for r in range(n):
            for cc in range(n):
                S0[r, cc] = M2[n + r, n + cc]
                Sj[r, cc] = M2[n + r, 2 * n + cc]
            for t in range(ncz):
                Szz[r, t] = M2[n + r, 3 * n + t]
    return LU1, piv1, Zs, LU2, piv2, S0, Sj, Szz


@numba.njit(cache=True)
def border_factors(blocks, R: np.ndarray, Pz: np.ndarray, Brd: np.ndarray,
                   Bz: np.ndarray):  # pragma: no cover - compiled
    """The factorisation of :func:`babd_factor` from the factorised blocks of
    :func:`factor_blocks` (not changed) and the border rows Brd, Bz: the border rows
    eliminated by the steps of stages 1 and 2 as extra, never-pivot rows, then the dense
    system of stage 3. The blocks can be bordered anew for other rows at this cost only
    (``nb`` row eliminations per interval and mesh point, and an (nc n + nz) LU).

    Brd is (nb, nc, N m + 1, n), over the node values of each copy; see
    :func:`border_factors_flat` for the border rows over any interval layout.

    Returns
    -------
    tuple
        ``(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf)``, as
        :func:`babd_factor`.
    """
    nb, nc = Brd.shape[0], Brd.shape[1]
    return border_factors_flat(blocks, R, Pz,
                               Brd.reshape((nb, nc, Brd.shape[2] * Brd.shape[3])), Bz)


@numba.njit(cache=True)
def border_periodic(blocks, phase: np.ndarray, brow: np.ndarray, R: np.ndarray,
                    Pz: np.ndarray):  # pragma: no cover - compiled
    """:func:`border_factors` of a periodic orbit's collocation Jacobian (one copy, z = (T,
    a)) for its two border rows, the phase row ``phase`` (over the node values) and ``brow``
    (over the node values, then T and a), built here: the factors of
    ``CollocationJacobian.factorise`` in one call."""
    nu = phase.shape[0]
    n = R.shape[0]
    Brd = np.empty((2, 1, nu // n, n))
    Bf = Brd.reshape((2, nu))
    for i in range(nu):
        Bf[0, i] = phase[i]
        Bf[1, i] = brow[i]
    Bz = np.zeros((2, 2))
    Bz[1, 0] = brow[nu]
    Bz[1, 1] = brow[nu + 1]
    return border_factors(blocks, R, Pz, Brd, Bz)


@numba.njit(cache=True)
def factor_border_periodic(LU1: np.ndarray, n: int, phase: np.ndarray, brow: np.ndarray,
                           R: np.ndarray, Pz: np.ndarray):  # pragma: no cover - compiled
    """:func:`factor_blocks` of the arranged blocks LU1 (in place), then
    :func:`border_periodic`, in one call: (the factors, then S0, SN and Szz of the blocks;
    :func:`blocks_of` makes the blocks' tuple of them without returning the arrays they
    share twice)."""
    blocks = factor_blocks(LU1, n, 1, 2)
    return border_periodic(blocks, phase, brow, R, Pz), blocks[5], blocks[6], blocks[7]


@numba.njit(cache=True)
def factor_border_tangent_periodic(LU1: np.ndarray, n: int, phase: np.ndarray,
                                   brow: np.ndarray, R: np.ndarray,
                                   Pz: np.ndarray):  # pragma: no cover - compiled
    """:func:`factor_border_periodic`, then with the factors the solution x of M x = e_N
    (:func:`_fsolve`; the tangent, unscaled) and the monodromy matrix
    (:func:`babd_factor_monodromy`), in one call - the numbers of the three calls:
    (factors, S0, SN, Szz, x, monodromy)."""
    blocks = factor_blocks(LU1, n, 1, 2)
    fac = border_periodic(blocks, phase, brow, R, Pz)
    LU1f, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf = fac
    size = phase.shape[0] + 2
    X = _fsolve_unit_last(LU1f, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf, R, Pz,
                          size)
    x = np.empty(size)
    for i in range(size):
        x[i] = X[i, 0]
    M = babd_factor_monodromy(LU1f, n)
    return fac, blocks[5], blocks[6], blocks[7], x, M


def blocks_of(fac: tuple, S0: np.ndarray, SN: np.ndarray, Szz: np.ndarray) -> tuple:
    """The tuple of :func:`factor_blocks` from the factors of :func:`factor_border_periodic`
    (which hold its LU1, piv1, Zs, LU2 and piv2) and its S0, SN and Szz."""
    return fac[0], fac[1], fac[2], fac[4], fac[5], S0, SN, Szz


@numba.njit(cache=True)
def border_factors_flat(blocks, R: np.ndarray, Pz: np.ndarray, Brd: np.ndarray,
                        Bz: np.ndarray):  # pragma: no cover - compiled
    """:func:`border_factors` with the border rows Brd (nb, nc, N s + n) over the unknowns of
    each copy in the interval layout of the blocks: per interval its left mesh point (n) and
    its k = s - n interior unknowns, then the last mesh point (for collocation s = m n and
    this is the node values flattened)."""
    LU1, piv1, Zs, LU2, piv2, S0, SN, Szz = blocks
    N = LU1.shape[0]
    mn = LU1.shape[1]
    w1 = LU1.shape[2]
    nc = Zs.shape[0]
    nz = Zs.shape[3]
    nb = Brd.shape[0]
    n = S0.shape[0]
    k = mn - n
    ncz = nc * nz
    # ---- 1. the border rows of every copy through the interval condensations: their first
    # k columns end as beta = b U11^-1, the others as the reductions of the mesh-point and z
    # columns
    beta = np.zeros((nc, N, nb, k))
    Bm = np.zeros((nb, nc, N + 1, n))   # border rows over the mesh points
    Bzw = Bz.copy()
    for i in range(nb):
        for c in range(nc):
            for q in range(N + 1):
                for r in range(n):
                    Bm[i, c, q, r] = Brd[i, c, q * mn + r]
    nbr = nc * nb
    X = np.empty((nbr, w1))
    # (the rows, blocks and border entries indexed in place, no view of them per interval:
    # a view costs two atomic reference counts)
    for j in range(N):
        for c in range(nc):
            for i in range(nb):
                q = c * nb + i
                for cc in range(k):
                    X[q, cc] = Brd[i, c, j * mn + n + cc]
                for cc in range(k, w1):
                    X[q, cc] = 0.0
        _eliminate_rows(LU1[j], k, X)
        for c in range(nc):
            for i in range(nb):
                q = c * nb + i
                for cc in range(k):
                    beta[c, j, i, cc] = X[q, cc]
                for cc in range(n):
                    Bm[i, c, j, cc] += X[q, k + cc]
                    Bm[i, c, j + 1, cc] += X[q, k + n + cc]
                for t2 in range(nz):
                    Bzw[i, t2] += X[q, k + 2 * n + c * nz + t2]
    # ---- 2. ... and through the mesh-point eliminations
    w2 = 3 * n + ncz
    nm = max(N - 1, 1)
    gamma = np.zeros((nc, nm, nb, n))
    X2 = np.empty((nbr, w2))
    for j in range(1, N):
        for c in range(nc):
            for i in range(nb):
                q = c * nb + i
                for cc in range(n):
                    X2[q, cc] = Bm[i, c, j, cc]
                for cc in range(n, w2):
                    X2[q, cc] = 0.0
        _eliminate_rows(LU2[j - 1], n, X2)
        for c in range(nc):
            for i in range(nb):
                q = c * nb + i
                for cc in range(n):
                    gamma[c, j - 1, i, cc] = X2[q, cc]
                for cc in range(n):
                    Bm[i, c, 0, cc] += X2[q, n + cc]
                    Bm[i, c, j + 1, cc] += X2[q, 2 * n + cc]
                for t2 in range(nz):
                    Bzw[i, t2] += X2[q, 3 * n + c * nz + t2]
    # ---- 3. X_N = R X_0 - Pz z + r: the dense system in (X^c_0, z)
    nf = nc * n + nz
    LUf = np.zeros((nf, nf))
    BmN = np.empty((nb, nc, n))
    for i in range(nb):
        for c in range(nc):
            for r in range(n):
                BmN[i, c, r] = Bm[i, c, N, r]
    for c in range(nc):
        for r in range(n):
            row = c * n + r
            for cc in range(n):
                LUf[row, c * n + cc] += S0[r, cc]
            for c2 in range(nc):
                for cc in range(n):
                    s = 0.0
                    for t in range(n):
                        s += SN[r, t] * R[c * n + t, c2 * n + cc]
                    LUf[row, c2 * n + cc] += s
            for t2 in range(nz):
                s = Szz[r, c * nz + t2]
                for t in range(n):
                    s -= SN[r, t] * Pz[c, t, t2]
                LUf[row, nc * n + t2] = s
    for i in range(nb):
        row = nc * n + i
        for c2 in range(nc):
            for cc in range(n):
                s = Bm[i, c2, 0, cc]
                for c in range(nc):
                    for t in range(n):
                        s += BmN[i, c, t] * R[c * n + t, c2 * n + cc]
                LUf[row, c2 * n + cc] = s
        for t2 in range(nz):
            s = Bzw[i, t2]
            for c in range(nc):
                for t in range(n):
                    s -= BmN[i, c, t] * Pz[c, t, t2]
            LUf[row, nc * n + t2] = s
    pivf = np.zeros(nf, dtype=np.int64)
    _lu_partial(LUf, nf, pivf)
    return LU1, piv1, Zs, beta, LU2, piv2, gamma, SN.copy(), BmN, LUf, pivf


def babd_factor_solve(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf, R, Pz,
                      b: np.ndarray) -> np.ndarray:
    """x = M^-1 b with the factors of :func:`babd_factor` (layouts in the module docstring).
    ``b`` may hold several right-hand sides as columns, shape (size,) or (size, p)."""
    b = np.asarray(b, dtype=float)
    B = np.ascontiguousarray(b.reshape(b.shape[0], -1))
    X = _fsolve(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf, R, Pz, B)
    return X[:, 0] if b.ndim == 1 else X


@numba.njit(cache=True)
def _solve_sizes(LU1, Zs, SN, BmN):  # pragma: no cover - compiled
    """The sizes of a factorisation (see :func:`babd_factor`): (N, m n, n, k = m n - n, nc,
    nz, nb, the unknowns of a copy N m n + n, the dense system's nc n + nz)."""
    N = LU1.shape[0]
    mn = LU1.shape[1]
    n = SN.shape[0]
    nc = Zs.shape[0]
    nz = Zs.shape[3]
    return N, mn, n, mn - n, nc, nz, BmN.shape[0], N * mn + n, nc * n + nz


@numba.njit(cache=True)
def _fsolve(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf, R, Pz,
            B):  # pragma: no cover - compiled
    N, mn, n, k, nc, nz, nb, nu, nf = _solve_sizes(LU1, Zs, SN, BmN)
    P = B.shape[1]
    X = np.zeros((nc * nu + nz, P))
    top = np.empty((nc, N, mn))
    t2 = np.empty((nc, max(N - 1, 1), n))
    y = np.empty(mn)
    v = np.empty(2 * n)
    s = np.empty((nc, n))
    g = np.empty(nf)
    bB = np.empty(nb)
    rhs = np.empty(max(k, n))
    for col in range(P):
        _fsolve_forward(LU1, piv1, beta, LU2, piv2, gamma, B, col, top, t2, s, bB, y, v)
        _fsolve_back(LU1, Zs, LU2, SN, BmN, LUf, pivf, R, Pz, B, col, top, t2, s, bB, g, rhs, X)
    return X


@numba.njit(cache=True)
def _fsolve_unit_last(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf, R, Pz,
                      size):  # pragma: no cover - compiled
    """:func:`_fsolve` of the last unit vector e_N (size,) alone, (size, 1): its forward
    eliminations (stages 1 and 2) leave zeros throughout (they subtract multiples of zeros)
    and only the last border row's 1, so they are not run; the same numbers wherever the
    factors are finite (the solve of the tangent)."""
    N, mn, n, k, nc, nz, nb, nu, nf = _solve_sizes(LU1, Zs, SN, BmN)
    B = np.zeros((size, 1))
    B[size - 1, 0] = 1.0
    X = np.zeros((size, 1))
    top = np.zeros((nc, N, mn))
    t2 = np.zeros((nc, max(N - 1, 1), n))
    s = np.zeros((nc, n))
    g = np.empty(nf)
    bB = np.zeros(nb)
    bB[nb - 1] = 1.0
    rhs = np.empty(max(k, n))
    _fsolve_back(LU1, Zs, LU2, SN, BmN, LUf, pivf, R, Pz, B, 0, top, t2, s, bB, g, rhs, X)
    return X


@numba.njit(cache=True)
def _fsolve_forward(LU1, piv1, beta, LU2, piv2, gamma, B, col, top, t2, s, bB, y,
                    v):  # pragma: no cover - compiled
    """Stages 1 and 2 of :func:`_fsolve` for column col of B: the interval eliminations and
    the chain, into top, t2, s and the border rows' bB."""
    N = LU1.shape[0]
    mn = LU1.shape[1]
    n = s.shape[1]
    k = mn - n
    nc = top.shape[0]
    nb = bB.shape[0]
    nu = N * mn + n
    for i in range(nb):
        bB[i] = B[nc * nu + i, col]
    # 1. interval eliminations
    for c in range(nc):
        off = c * nu
        for j in range(N):
            for r in range(mn):
                y[r] = B[off + j * mn + r, col]
            _apply_e_of(LU1, piv1, j, k, y)
            for r in range(mn):
                top[c, j, r] = y[r]
            for i in range(nb):
                acc = 0.0
                for t in range(k):
                    acc += beta[c, j, i, t] * y[t]
                bB[i] -= acc
    # 2. chain
    for c in range(nc):
        for r in range(n):
            s[c, r] = top[c, 0, k + r]
        for j in range(1, N):
            for r in range(n):
                v[r] = s[c, r]
                v[n + r] = top[c, j, k + r]
            _apply_e_of(LU2, piv2, j - 1, n, v)
            for r in range(n):
                t2[c, j - 1, r] = v[r]
                s[c, r] = v[n + r]
            for i in range(nb):
                acc = 0.0
                for t in range(n):
                    acc += gamma[c, j - 1, i, t] * v[t]
                bB[i] -= acc


@numba.njit(cache=True)
def _fsolve_back(LU1, Zs, LU2, SN, BmN, LUf, pivf, R, Pz, B, col, top, t2, s, bB, g, rhs,
                 X):  # pragma: no cover - compiled
    """Stages 3 to 5 of :func:`_fsolve` for column col of B from the forward eliminations'
    top, t2, s and bB: the closure, the dense system and the back-substitutions into X."""
    N, mn, n, k, nc, nz, nb, nu, nf = _solve_sizes(LU1, Zs, SN, BmN)
    # 3. closure and the dense system
    for c in range(nc):
        off = c * nu + N * mn
        for r in range(n):
            acc = s[c, r]
            for t in range(n):
                acc -= SN[r, t] * B[off + t, col]
            g[c * n + r] = acc
    for i in range(nb):
        acc = bB[i]
        for c in range(nc):
            off = c * nu + N * mn
            for t in range(n):
                acc -= BmN[i, c, t] * B[off + t, col]
        g[nc * n + i] = acc
    _apply_e(LUf, pivf, nf, g)
    _usolve(LUf, nf, g)
    for i in range(nz):
        X[nc * nu + i, col] = g[nc * n + i]
    # 4. back-substitution: X_N, then U_(N-1) .. U_1
    for c in range(nc):
        off = c * nu
        for r in range(n):
            X[off + r, col] = g[c * n + r]
        for r in range(n):
            acc = B[off + N * mn + r, col]
            for c2 in range(nc):
                for t in range(n):
                    acc += R[c * n + r, c2 * n + t] * g[c2 * n + t]
            for t in range(nz):
                acc -= Pz[c, r, t] * g[nc * n + t]
            X[off + N * mn + r, col] = acc
        for j in range(N - 1, 0, -1):
            jm = j - 1
            for r in range(n):
                acc = t2[c, jm, r]
                for t in range(n):
                    acc -= LU2[jm, r, n + t] * X[off + t, col]
                    acc -= LU2[jm, r, 2 * n + t] * X[off + (j + 1) * mn + t, col]
                for t in range(nz):
                    acc -= LU2[jm, r, 3 * n + c * nz + t] * g[nc * n + t]
                rhs[r] = acc
            _usolve_of(LU2, jm, n, rhs)
            for r in range(n):
                X[off + j * mn + r, col] = rhs[r]
        # 5. interior nodes
        for j in range(N):
            # column by column (independent updates, as in _usolve)
            for r in range(k):
                rhs[r] = top[c, j, r]
            for t in range(n):
                xl = X[off + j * mn + t, col]
                xr = X[off + (j + 1) * mn + t, col]
                for r in range(k):
                    rhs[r] -= LU1[j, r, k + t] * xl + LU1[j, r, k + n + t] * xr
            for t in range(nz):
                zt = g[nc * n + t]
                for r in range(k):
                    rhs[r] -= Zs[c, j, r, t] * zt
            _usolve_of(LU1, j, k, rhs)
            for r in range(k):
                X[off + j * mn + n + r, col] = rhs[r]


def babd_factor_solve_transpose(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf, R,
                                Pz, b: np.ndarray) -> np.ndarray:
    """x = M^-T b with the factors of :func:`babd_factor`: ``b`` in the layout of an unknown
    vector, ``x`` in the layout of a right-hand side. ``b`` is (size,) or (size, p)."""
    b = np.asarray(b, dtype=float)
    B = np.ascontiguousarray(b.reshape(b.shape[0], -1))
    X = _tsolve(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf, R, Pz, B)
    return X[:, 0] if b.ndim == 1 else X


@numba.njit(cache=True)
def _tsolve(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf, R, Pz,
            B):  # pragma: no cover - compiled
    # The adjoint of every step of _fsolve, in reverse order.
    N, mn, n, k, nc, nz, nb, nu, nf = _solve_sizes(LU1, Zs, SN, BmN)
    P = B.shape[1]
    Y = np.zeros((nc * nu + nb, P))
    Xb = np.empty(nc * nu)
    zb = np.empty(nz)
    top = np.zeros((nc, N, mn))
    t2 = np.zeros((nc, max(N - 1, 1), n))
    q = np.empty(max(k, n))
    v = np.empty(2 * n)
    y = np.empty(mn)
    g = np.empty(nf)
    sb = np.empty((nc, n))
    for col in range(P):
        for i in range(nc * nu):
            Xb[i] = B[i, col]
        for i in range(nz):
            zb[i] = B[nc * nu + i, col]
        for c in range(nc):
            off = c * nu
            # 5'. interior nodes
            for j in range(N):
                A = LU1[j]
                for r in range(k):
                    q[r] = Xb[off + j * mn + n + r]
                _utsolve(A, k, q)
                for r in range(k):
                    top[c, j, r] = q[r]
                for t in range(n):
                    aL = 0.0
                    aR = 0.0
                    for r in range(k):
                        aL += A[r, k + t] * q[r]
                        aR += A[r, k + n + t] * q[r]
                    Xb[off + j * mn + t] -= aL
                    Xb[off + (j + 1) * mn + t] -= aR
                for t in range(nz):
                    acc = 0.0
                    for r in range(k):
                        acc += Zs[c, j, r, t] * q[r]
                    zb[t] -= acc
            # 4'. mesh points U_1 .. U_(N-1) (reverse of the back-substitution order)
            for j in range(1, N):
                M2 = LU2[j - 1]
                for r in range(n):
                    q[r] = Xb[off + j * mn + r]
                _utsolve(M2, n, q)
                for r in range(n):
                    t2[c, j - 1, r] = q[r]
                for t in range(n):
                    a0 = 0.0
                    a1 = 0.0
                    for r in range(n):
                        a0 += M2[r, n + t] * q[r]
                        a1 += M2[r, 2 * n + t] * q[r]
                    Xb[off + t] -= a0
                    Xb[off + (j + 1) * mn + t] -= a1
                for t in range(nz):
                    acc = 0.0
                    for r in range(n):
                        acc += M2[r, 3 * n + c * nz + t] * q[r]
                    zb[t] -= acc
        # X_N = R X_0 - Pz z + b_bc
        for c in range(nc):
            offN = c * nu + N * mn
            for r in range(n):
                Y[c * nu + N * mn + r, col] = Xb[offN + r]
        for c2 in range(nc):
            for t in range(n):
                acc = 0.0
                for c in range(nc):
                    for r in range(n):
                        acc += R[c * n + r, c2 * n + t] * Xb[c * nu + N * mn + r]
                g[c2 * n + t] = Xb[c2 * nu + t] + acc
        for t in range(nz):
            acc = 0.0
            for c in range(nc):
                for r in range(n):
                    acc += Pz[c, r, t] * Xb[c * nu + N * mn + r]
            g[nc * n + t] = zb[t] - acc
        # 3'. dense system (transposed) and closure
        _utsolve(LUf, nf, g)
        _apply_et(LUf, pivf, nf, g)
        for i in range(nb):
            Y[nc * nu + i, col] = g[nc * n + i]
        for c in range(nc):
            rb = c * nu + N * mn
            for t in range(n):
                acc = 0.0
                for r in range(n):
                    acc += SN[r, t] * g[c * n + r]
                for i in range(nb):
                    acc += BmN[i, c, t] * g[nc * n + i]
                Y[rb + t, col] -= acc
            for r in range(n):
                sb[c, r] = g[c * n + r]
        # 2'. chain, in reverse
        for c in range(nc):
            for j in range(1, N):
                for r in range(n):
                    acc = 0.0
                    for i in range(nb):
                        acc += gamma[c, j - 1, i, r] * g[nc * n + i]
                    t2[c, j - 1, r] -= acc
            for j in range(N - 1, 0, -1):
                for r in range(n):
                    v[r] = t2[c, j - 1, r]
                    v[n + r] = sb[c, r]
                _apply_et(LU2[j - 1], piv2[j - 1], n, v)
                for r in range(n):
                    sb[c, r] = v[r]
                    top[c, j, k + r] = v[n + r]
            for r in range(n):
                top[c, 0, k + r] = sb[c, r]
            # 1'. interval eliminations
            off = c * nu
            for j in range(N):
                for r in range(k):
                    acc = 0.0
                    for i in range(nb):
                        acc += beta[c, j, i, r] * g[nc * n + i]
                    y[r] = top[c, j, r] - acc
                for r in range(k, mn):
                    y[r] = top[c, j, r]
                _apply_et(LU1[j], piv1[j], k, y)
                for r in range(mn):
                    Y[off + j * mn + r, col] = y[r]
    return Y


@numba.njit(cache=True, fastmath=True)
def babd_factor_monodromy(LU1: np.ndarray, n: int) -> np.ndarray:  # pragma: no cover
    """Monodromy matrix G_(N-1) ... G_0 from the condensed interval equations of the
    factorisation, G_j = -S_R,j^-1 S_L,j (the same transfer matrices as
    :func:`babd_monodromy`)."""
    N = LU1.shape[0]
    k = LU1.shape[1] - n
    M = np.eye(n)
    Mn = np.empty((n, n))
    A = np.empty((n, 2 * n))       # [S_R | S_L M]: G M = -S_R^-1 (S_L M)
    piv = np.zeros(n, dtype=np.int64)
    for j in range(N):
        L = LU1[j]
        for r in range(n):
            row = L[k + r]
            for c in range(n):
                A[r, c] = row[k + n + c]
                A[r, n + c] = 0.0
            for t in range(n):      # S_L M row by row: independent updates, no chains
                lt = row[k + t]
                Mt = M[t]
                for c in range(n):
                    A[r, n + c] += lt * Mt[c]
        _lu_partial(A, n, piv)
        for i in range(n - 1, -1, -1):
            inv = 1.0 / A[i, i]
            for c in range(n):
                s = A[i, n + c]
                for t in range(i + 1, n):
                    s -= A[i, t] * Mn[t, c]
                Mn[i, c] = s * inv
        for r in range(n):
            for c in range(n):
                M[r, c] = -Mn[r, c]
    return M


@numba.njit(cache=True)
def babd_condense(C: np.ndarray, n: int):  # pragma: no cover - compiled
    """Only stage 1 of :func:`babd_factor` (the interval condensation), for the monodromy
    matrix of a Jacobian that is not solved with."""
    N = C.shape[0]
    mn = C.shape[1]
    k = (mn // n - 1) * n
    LU1 = arranged_blocks(C, np.empty((0, N, mn, 0)), n)     # (no z columns)
    piv = np.zeros(k, dtype=np.int64)
    for j in range(N):
        _lu_partial(LU1[j], k, piv)
    return LU1


@functools.lru_cache(maxsize=32)
def periodic_coupling(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The boundary coupling of a periodic orbit in the structured solver's form: X_N - X_0
    (R = I) with no (T, a) columns (read-only, shared: one pair per n)."""
    R, Pz = np.eye(n), np.zeros((1, n, 2))
    R.flags.writeable = False
    Pz.flags.writeable = False
    return R, Pz


class BABDFactors:
    """A factorised structured matrix (see the module docstring): solve, transposed solve
    and monodromy matrix.

    Parameters are those of :func:`babd_factor`; they are not kept (only the factors and
    ``R``, ``Pz``). With ``blocks`` - blocks already factorised by :func:`factor_blocks`,
    which are kept unchanged and can be bordered again for other rows at the cost of the
    border rows' elimination only - C and Cz are not used (None).
    """

    __slots__ = ("f", "R", "Pz", "n", "N", "nc", "nz", "size")

    def __init__(self, C: np.ndarray | None, Cz: np.ndarray | None, R: np.ndarray,
                 Pz: np.ndarray, Brd: np.ndarray, Bz: np.ndarray, blocks: tuple | None = None):
        self.R = np.ascontiguousarray(R, dtype=float)
        self.Pz = np.ascontiguousarray(Pz, dtype=float)
        Brd = np.ascontiguousarray(Brd, dtype=float)
        Bz = np.ascontiguousarray(Bz, dtype=float)
        if blocks is None:
            C = np.ascontiguousarray(C, dtype=float)
            Cz = np.ascontiguousarray(Cz, dtype=float)
            self.N, mn = C.shape[0], C.shape[1]
            self.nc, self.nz = Cz.shape[0], Cz.shape[3]
            self.n = Brd.shape[3]
        else:
            self.N, mn = blocks[0].shape[0], blocks[0].shape[1]
            self.nc, self.nz = blocks[2].shape[0], blocks[2].shape[3]
            self.n = blocks[5].shape[0]
        if Brd.shape[0] != self.nz or Bz.shape != (self.nz, self.nz):
            raise ValueError("the bordered system must be square: nb = nz border rows")
        self.size = self.nc * (self.N * mn + self.n) + self.nz
        if blocks is None:
            self.f = babd_factor(C, Cz, self.R, self.Pz, Brd, Bz)
        elif Brd.ndim == 3:         # border rows over the blocks' interval layout
            self.f = border_factors_flat(blocks, self.R, self.Pz, Brd, Bz)
        else:
            self.f = border_factors(blocks, self.R, self.Pz, Brd, Bz)

    @classmethod
    def of_factors(cls, f: tuple, R: np.ndarray, Pz: np.ndarray) -> "BABDFactors":
        """The object of factors ``f`` already computed (e.g. by :func:`border_periodic`)
        with the boundary coupling R, Pz (contiguous float arrays)."""
        self = cls.__new__(cls)
        self.f, self.R, self.Pz = f, R, Pz
        self.N, mn = f[0].shape[0], f[0].shape[1]
        self.nc, self.nz = f[2].shape[0], f[2].shape[3]
        self.n = f[7].shape[0]
        self.size = self.nc * (self.N * mn + self.n) + self.nz
        return self

    def solve(self, b: np.ndarray) -> np.ndarray:
        """x = M^-1 b; b (size,) or (size, p)."""
        return babd_factor_solve(*self.f, self.R, self.Pz, b)

    def solve_transpose(self, b: np.ndarray) -> np.ndarray:
        """x = M^-T b; b (size,) or (size, p)."""
        return babd_factor_solve_transpose(*self.f, self.R, self.Pz, b)

    def monodromy(self) -> np.ndarray:
        """Product of the interval transfer matrices (n x n)."""
        return babd_factor_monodromy(self.f[0], self.n)
