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

The border rows are carried along and reduced at every elimination. Everything runs inside
numba. The transfer matrices of the condensed interval equations give the monodromy matrix.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["babd_solve", "babd_monodromy", "collocation_blocks"]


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
