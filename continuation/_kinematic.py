"""The collocation system of a periodic orbit with its kinematic equations eliminated first.

Many mechanical models are second order written as first: equations x_r' = x_s(r) whose
right-hand side is another state (q' = q_rate for a mechanical model: e.g. three of seven
equations). On an interval of the collocation mesh the rows of such a component r are

    sum_i Dc[k, i] x_(i, r) - h T sum_i Lc[k, i] x_(i, s(r)) - h f_r(z_k) dT = b_(k, r),
    k = 0 .. m-1,

with coefficients that do not depend on the orbit: the position x_r at the m - 1 interior
nodes follows from them in closed form. With E the fixed m x m matrix for which
E Dc[:, 1:m] = [I; 0] (the pseudo-inverse of the interior columns and their left null
vector), the first m - 1 rows of E times these rows give

    x_(I q, r) = (E b_r)_q - (E Dc_0)_q x_(0, r) - (E Dc_m)_q x_(m, r)
                 + h T sum_i (E Lc)_(q, i) x_(i, s(r)) - (E c_r)_q dT,          (*)

and the last row one equation in the mesh points and the rates only. Substituting (*) into the
rows of the other ("dynamic") components removes the interior positions from the interval:
what is left is an interval system of m nd + nk rows (nd dynamic and nk kinematic components)
in (m - 1) nd interior unknowns and the two mesh points - the same almost-block-diagonal form,
solved by the same elimination (:mod:`._babd`, whose interval layout is read from the blocks),
with the border rows (phase, arclength) transformed the same way. For a model with seven
states and three such pairs (n = 7, m = 4): 19 x 28 interval blocks with 12 pivots instead of
28 x 37 with 21, about a third of the elimination's arithmetic. The positions are recovered from (*) after each solve;
the condensed equations of an interval, and so the monodromy matrix, are those of the full
system.

This is exact algebra, not an approximation: the reduced system has the solution of the full
one. It relies on the kinematic rows being exactly what they claim (the state Jacobian's row
r the unit vector e_s(r) and df_r/dp = 0 at every collocation point); the assembly checks that
and reports a violation, and the caller then uses the full system.

Layouts (one interval, nd = n - nk): unknowns [left mesh point (n) | interior (m - 1) x nd,
node-major over the dynamic components]; rows [the m nd dynamic rows (k, d) | the nk condensed
kinematic rows]; the arranged block's columns [interior | left | right | T | a].
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from ._babd import (BABDFactors, _fsolve, babd_factor_monodromy, collocation_residual,
                    factor_blocks, periodic_coupling)
from .problem import kinematic_pairs

__all__ = ["KinematicLayout", "ReducedJacobian", "reduced_system", "reduce_rhs",
           "expand_solution", "reduce_border"]


@dataclass(frozen=True)
class KinematicLayout:
    """The fixed data of the reduction for one (n, NCOL) and a set of kinematic pairs.

    Attributes
    ----------
    kin, rate, dyn : (nk,), (nk,), (nd,) int arrays
        Kinematic components r, the states s(r) they equal, the other components.
    colmap : (m + 1, n) int array
        Column of node i, component c in the reduced arranged block (-1: an interior position,
        eliminated).
    E, a0, am, G : arrays (m, m), (m,), (m,), (m, m + 1)
        E Dc[:, 1:m] = [I; 0]; E Dc[:, 0], E Dc[:, m], E Lc.
    alphaL, alphaR, B : arrays (m,), (m,), (m, m + 1)
        The interior interpolation weights w_k = Lc[k, 1:m] against (E Dc_0)_(:m-1),
        (E Dc_m)_(:m-1) and (E Lc)_(:m-1): the coefficients that (*) brings into row k.
    """

    n: int
    m: int
    Lc: np.ndarray
    kin: np.ndarray
    rate: np.ndarray
    dyn: np.ndarray
    colmap: np.ndarray
    E: np.ndarray
    a0: np.ndarray
    am: np.ndarray
    G: np.ndarray
    alphaL: np.ndarray
    alphaR: np.ndarray
    B: np.ndarray

    @property
    def k_red(self) -> int:
        """Interior unknowns of a reduced interval, (m - 1) nd."""
        return (self.m - 1) * self.dyn.size

    @property
    def rows(self) -> int:
        """Rows (and stride of the unknowns) of a reduced interval, k_red + n."""
        return self.k_red + self.n

    @classmethod
    def make(cls, n: int, pairs: tuple[tuple[int, int], ...], Lc: np.ndarray,
             Dc: np.ndarray) -> "KinematicLayout":
        """The layout for states of dimension n, kinematic ``pairs`` (r, s(r)) and the
        collocation basis (Lc, Dc) of NCOL = m points ((m, m + 1) each)."""
        m = Dc.shape[0]
        pairs = kinematic_pairs(pairs, n)
        kin = np.array([r for r, _ in pairs], dtype=np.int64)
        rate = np.array([s for _, s in pairs], dtype=np.int64)
        dyn = np.array([c for c in range(n) if c not in set(kin.tolist())], dtype=np.int64)
        nd = dyn.size
        kr = (m - 1) * nd
        colmap = np.full((m + 1, n), -1, dtype=np.int64)
        colmap[0] = kr + np.arange(n)
        colmap[m] = kr + n + np.arange(n)
        for i in range(1, m):
            colmap[i, dyn] = (i - 1) * nd + np.arange(nd)
        DI = Dc[:, 1:m]
        left, _, _ = np.linalg.svd(DI)
        E = np.vstack([np.linalg.pinv(DI), left[:, -1]])
        a0, am, G = E @ Dc[:, 0], E @ Dc[:, m], E @ Lc
        w = Lc[:, 1:m]
        return cls(n=n, m=m, Lc=np.ascontiguousarray(Lc, dtype=float), kin=kin, rate=rate,
                   dyn=dyn, colmap=colmap, E=E, a0=a0, am=am, G=G, alphaL=w @ a0[:m - 1],
                   alphaR=w @ am[:m - 1], B=w @ G[:m - 1])


@numba.njit(cache=True)
def reduced_system(Dc: np.ndarray, Lc: np.ndarray, h: np.ndarray, T: float, U: np.ndarray,
                   duc: np.ndarray, f: np.ndarray, J: np.ndarray, fa: np.ndarray,
                   uc: np.ndarray, wref: np.ndarray, F: np.ndarray, A: np.ndarray,
                   sig: np.ndarray, Ec: np.ndarray, kin: np.ndarray, rate: np.ndarray,
                   dyn: np.ndarray, colmap: np.ndarray, E: np.ndarray, a0: np.ndarray,
                   am: np.ndarray, G: np.ndarray, alphaL: np.ndarray, alphaR: np.ndarray,
                   B: np.ndarray) -> bool:  # pragma: no cover - compiled
    """The residual F of the full collocation system and the reduced interval blocks A
    (N, m nd + nk, (m - 1) nd + 2 n + 2), with what the solves need again: sig (N, m, nd, nk)
    = -h T df_d/dx_r and Ec (N, nk, m) = E c_r (c_r the T column of the kinematic rows).

    Returns False, with A not filled, where a kinematic row is not what it claims (J[r] not
    e_s(r) or df_r/dp not 0 at some collocation point)."""
    N = h.shape[0]
    m = Lc.shape[0]
    n = U.shape[1]
    nk = kin.shape[0]
    nd = dyn.shape[0]
    kr = (m - 1) * nd
    collocation_residual(h, T, U, duc, f, uc, wref, F)
    for p in range(N * m):
        for t in range(nk):
            r = kin[t]
            if fa[p, r] != 0.0:
                return False
            for c in range(n):
                if J[p, r, c] != (1.0 if c == rate[t] else 0.0):
                    return False
    scol = np.empty((nk, m + 1), dtype=np.int64)     # the columns of the rates s(r)
    for t in range(nk):
        for i in range(m + 1):
            scol[t, i] = colmap[i, rate[t]]
    wk = np.empty(nk)
    for j in range(N):
        hT = h[j] * T
        Aj = A[j]
        for t in range(nk):
            r = kin[t]
            for q in range(m):
                acc = 0.0
                for kk in range(m):
                    acc += E[q, kk] * (-h[j] * f[j * m + kk, r])
                Ec[j, t, q] = acc
        for k in range(m):
            p = j * m + k
            for t in range(nk):          # w_k . (E c_r)_(:m-1), the same for every row of k
                acc = 0.0
                for q in range(m - 1):
                    acc += Lc[k, 1 + q] * Ec[j, t, q]
                wk[t] = acc
            for td in range(nd):         # (every column of a dynamic row is written)
                d = dyn[td]
                row = Aj[k * nd + td]
                Jd = J[p, d]
                for i in range(m + 1):
                    lc = hT * Lc[k, i]
                    if i == 0 or i == m:        # a mesh point: every component
                        base = kr if i == 0 else kr + n
                        for c in range(n):
                            row[base + c] = -lc * Jd[c]
                        row[base + d] += Dc[k, i]
                    else:                       # an interior node: the dynamic components
                        base = (i - 1) * nd
                        for t2 in range(nd):
                            row[base + t2] = -lc * Jd[dyn[t2]]
                        row[base + td] += Dc[k, i]
                tcol = -h[j] * f[p, d]
                for t in range(nk):
                    r = kin[t]
                    sg = -hT * Jd[r]
                    sig[j, k, td, t] = sg
                    row[kr + r] -= sg * alphaL[k]
                    row[kr + n + r] -= sg * alphaR[k]
                    sh = sg * hT
                    for i in range(m + 1):
                        row[scol[t, i]] += sh * B[k, i]
                    tcol -= sg * wk[t]
                row[kr + 2 * n] = tcol
                row[kr + 2 * n + 1] = -hT * fa[p, d]
        for t in range(nk):
            r = kin[t]
            row = Aj[m * nd + t]
            row[:] = 0.0
            row[kr + r] = a0[m - 1]
            row[kr + n + r] = am[m - 1]
            for i in range(m + 1):
                row[scol[t, i]] -= hT * G[m - 1, i]
            row[kr + 2 * n] = Ec[j, t, m - 1]
    return True


@numba.njit(cache=True)
def reduce_rhs(b: np.ndarray, n: int, m: int, sig: np.ndarray, gam: np.ndarray,
               kin: np.ndarray, dyn: np.ndarray, E: np.ndarray, Lc: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """Right-hand sides b (size, P) of the full bordered system -> those of the reduced one,
    and Eb (N, nk, m, P) = E b_r per interval (for :func:`expand_solution`). gam
    (nb, N, nk, m - 1): the border rows' coefficients of the interior positions."""
    N = sig.shape[0]
    nk = kin.shape[0]
    nd = dyn.shape[0]
    nb = gam.shape[0]
    P = b.shape[1]
    sf = m * n
    sr = m * nd + nk
    out = np.empty((N * sr + n + nb, P))
    Eb = np.empty((N, nk, m, P))
    wk = np.empty(nk)
    for col in range(P):
        for i in range(nb):
            out[N * sr + n + i, col] = b[N * sf + n + i, col]
        for j in range(N):
            for t in range(nk):
                r = kin[t]
                for q in range(m):
                    acc = 0.0
                    for kk in range(m):
                        acc += E[q, kk] * b[j * sf + kk * n + r, col]
                    Eb[j, t, q, col] = acc
                out[j * sr + m * nd + t, col] = Eb[j, t, m - 1, col]
                for i in range(nb):
                    acc = 0.0
                    for q in range(m - 1):
                        acc += gam[i, j, t, q] * Eb[j, t, q, col]
                    out[N * sr + n + i, col] -= acc
            for k in range(m):
                for t in range(nk):
                    acc = 0.0
                    for q in range(m - 1):
                        acc += Lc[k, 1 + q] * Eb[j, t, q, col]
                    wk[t] = acc
                for td in range(nd):
                    acc = b[j * sf + k * n + dyn[td], col]
                    sg = sig[j, k, td]
                    for t in range(nk):
                        acc -= sg[t] * wk[t]
                    out[j * sr + k * nd + td, col] = acc
        for r in range(n):
            out[N * sr + r, col] = b[N * sf + r, col]
    return out, Eb


@numba.njit(cache=True)
def expand_solution(x: np.ndarray, Eb: np.ndarray, n: int, m: int, hT: np.ndarray,
                    Ec: np.ndarray, kin: np.ndarray, rate: np.ndarray, dyn: np.ndarray,
                    a0: np.ndarray, am: np.ndarray, G: np.ndarray
                    ) -> np.ndarray:  # pragma: no cover - compiled
    """Solutions x (size_red, P) of the reduced system -> those of the full one: the interior
    positions from (*) (module docstring)."""
    N = Ec.shape[0]
    nk = kin.shape[0]
    nd = dyn.shape[0]
    P = x.shape[1]
    sf = m * n
    sr = (m - 1) * nd + n
    nz = x.shape[0] - (N * sr + n)
    out = np.empty((N * sf + n + nz, P))
    for col in range(P):
        dT = x[N * sr + n, col]
        for j in range(N):
            for c in range(n):
                out[j * sf + c, col] = x[j * sr + c, col]
            for q in range(m - 1):
                for td in range(nd):
                    out[j * sf + n + q * n + dyn[td], col] = x[j * sr + n + q * nd + td, col]
            for t in range(nk):
                r = kin[t]
                s = rate[t]
                xl = x[j * sr + r, col]
                xr = x[(j + 1) * sr + r, col]
                for q in range(m - 1):
                    acc = 0.0
                    for i in range(m + 1):
                        if i == 0:
                            v = x[j * sr + s, col]
                        elif i == m:
                            v = x[(j + 1) * sr + s, col]
                        else:
                            v = out[j * sf + n + (i - 1) * n + s, col]
                        acc += G[q, i] * v
                    out[j * sf + n + q * n + r, col] = (Eb[j, t, q, col] - a0[q] * xl
                                                        - am[q] * xr + hT[j] * acc
                                                        - Ec[j, t, q] * dT)
        for c in range(n + nz):
            out[N * sf + c, col] = x[N * sr + c, col]
    return out


@numba.njit(cache=True)
def reduce_border(Brd: np.ndarray, Bz: np.ndarray, n: int, m: int, hT: np.ndarray,
                  Ec: np.ndarray, kin: np.ndarray, rate: np.ndarray, dyn: np.ndarray,
                  colmap: np.ndarray, a0: np.ndarray, am: np.ndarray, G: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
    """Border rows Brd (nb, N m n + n) over the full unknowns and Bz (nb, nz) -> the rows over
    the reduced unknowns (nb, 1, N s + n), their z part, and gam (nb, N, nk, m - 1), the rows'
    coefficients of the interior positions (for :func:`reduce_rhs`)."""
    nb = Brd.shape[0]
    N = Ec.shape[0]
    nk = kin.shape[0]
    nd = dyn.shape[0]
    sf = m * n
    kr = (m - 1) * nd
    sr = kr + n
    red = np.zeros((nb, 1, N * sr + n))
    Bzr = Bz.copy()
    gam = np.empty((nb, N, nk, m - 1))
    for i in range(nb):
        row = red[i, 0]
        for j in range(N):
            for c in range(n):
                row[j * sr + c] += Brd[i, j * sf + c]
            for q in range(m - 1):
                for td in range(nd):
                    row[j * sr + n + q * nd + td] += Brd[i, j * sf + n + q * n + dyn[td]]
            for t in range(nk):
                r = kin[t]
                s = rate[t]
                for q in range(m - 1):
                    g = Brd[i, j * sf + n + q * n + r]
                    gam[i, j, t, q] = g
                    if g == 0.0:
                        continue
                    row[j * sr + r] -= g * a0[q]
                    row[(j + 1) * sr + r] -= g * am[q]
                    for nd_i in range(m + 1):
                        cidx = colmap[nd_i, s]
                        # colmap's columns are of the arranged block: back to the unknowns
                        if nd_i == 0:
                            pos = j * sr + s
                        elif nd_i == m:
                            pos = (j + 1) * sr + s
                        else:
                            pos = j * sr + n + cidx
                        row[pos] += g * hT[j] * G[q, nd_i]
                    Bzr[i, 0] -= g * Ec[j, t, q]
        for c in range(n):
            row[N * sr + c] += Brd[i, N * sf + c]
    return red, Bzr, gam


@numba.njit(cache=True)
def reduced_solve(fac, R: np.ndarray, Pz: np.ndarray, B: np.ndarray, m: int,
                  sig: np.ndarray, gam: np.ndarray, hT: np.ndarray, Ec: np.ndarray,
                  kin: np.ndarray, rate: np.ndarray, dyn: np.ndarray, E: np.ndarray,
                  Lc: np.ndarray, a0: np.ndarray, am: np.ndarray,
                  G: np.ndarray) -> np.ndarray:  # pragma: no cover
    """Solutions (size, P) of the full bordered system for right-hand sides B (size, P), from
    the factors ``fac`` (with their coupling R, Pz) of the reduced blocks bordered with the
    rows of :func:`reduce_border`: :func:`reduce_rhs`, the structured solve and
    :func:`expand_solution` in one call."""
    LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf = fac
    n = SN.shape[0]
    Bred, Eb = reduce_rhs(B, n, m, sig, gam, kin, dyn, E, Lc)
    X = _fsolve(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf, R, Pz, Bred)
    return expand_solution(X, Eb, n, m, hT, Ec, kin, rate, dyn, a0, am, G)


class ReducedJacobian:
    """The Jacobian of a periodic orbit's collocation system held as its kinematic reduction
    (module docstring): the reduced interval blocks, factorised in place when first solved,
    and what the solves need to reduce a right-hand side and to recover the eliminated
    positions. Solves and monodromy matrices are those of the full Jacobian
    (:class:`.collocation.CollocationJacobian`), whose interface for the branch of periodic
    orbits it has: :meth:`solve_bordered`, :meth:`solve_weighted_row`, :meth:`monodromy`.

    The factorisation of [J; brow^T] is kept for the last border row, as there.
    """

    def __init__(self, A: np.ndarray, sig: np.ndarray, Ec: np.ndarray, hT: np.ndarray,
                 phase: np.ndarray, layout: KinematicLayout, ntst: int):
        self._A, self._sig, self._Ec, self._hT = A, sig, Ec, hT
        self.phase = phase
        self.layout = layout
        self.n, self.N, self.m = layout.n, ntst, layout.m
        self.n_nodes = ntst * layout.m + 1
        self.shape = (self.n_nodes * self.n + 1, self.n_nodes * self.n + 2)
        self._blocks: tuple | None = None
        self._fac: BABDFactors | None = None
        self._gam: np.ndarray | None = None
        self._brow: np.ndarray | None = None
        self._row_of: tuple[np.ndarray, np.ndarray] | None = None
        self._mono: np.ndarray | None = None

    def _factorised_blocks(self) -> tuple:
        if self._blocks is None:
            self._blocks = factor_blocks(self._A, self.n, 1, 2)
        return self._blocks

    def factorise(self, brow: np.ndarray) -> BABDFactors:
        """The factorisation of the reduced [J; brow^T] (kept; refactorised only for a
        different row)."""
        brow = np.asarray(brow, dtype=float)
        if self._fac is None or not np.array_equal(brow, self._brow):
            L = self.layout
            nu = self.n_nodes * self.n
            Brd = np.empty((2, nu))
            Brd[0] = self.phase
            Brd[1] = brow[:nu]
            Bz = np.array([[0.0, 0.0], [brow[nu], brow[nu + 1]]])
            red, Bzr, self._gam = reduce_border(Brd, Bz, self.n, self.m, self._hT, self._Ec,
                                                L.kin, L.rate, L.dyn, L.colmap, L.a0, L.am,
                                                L.G)
            R, Pz = periodic_coupling(self.n)
            self._fac = BABDFactors(None, None, R, Pz, red, Bzr,
                                    blocks=self._factorised_blocks())
            self._brow = brow.copy()
            self._row_of = None
        return self._fac

    def _solve(self, rhs: np.ndarray) -> np.ndarray:
        L = self.layout
        b = np.asarray(rhs, dtype=float)
        B = np.ascontiguousarray(b.reshape(b.shape[0], -1))
        fac = self._fac
        X = reduced_solve(fac.f, fac.R, fac.Pz, B, self.m, self._sig, self._gam, self._hT,
                          self._Ec, L.kin, L.rate, L.dyn, L.E, L.Lc, L.a0, L.am, L.G)
        return X[:, 0] if b.ndim == 1 else X

    def solve_bordered(self, brow: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve [J; brow^T] z = rhs (brow: an extra full row); rhs (size,) or (size, p)."""
        self.factorise(brow)
        return self._solve(rhs)

    def solve_weighted_row(self, t: np.ndarray, w: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve [J; (w t)^T] z = rhs, the kept factors used without forming the row again
        when t and w are the very arrays of the last such solve (as
        :meth:`.collocation.CollocationJacobian.solve_weighted_row`)."""
        row = self._row_of
        if row is not None and row[0] is t and row[1] is w and self._fac is not None:
            return self._solve(rhs)
        out = self.solve_bordered(w * t, rhs)
        self._row_of = (t, w)
        return out

    def monodromy(self) -> np.ndarray:
        """Product of the interval transfer matrices, from the reduced condensation (the
        condensed interval equations are those of the full system)."""
        if self._mono is None:
            self._mono = babd_factor_monodromy(self._factorised_blocks()[0], self.n)
        return self._mono.copy()

    def transfer_matrices(self) -> np.ndarray:
        """The interval transfer matrices G_j (NTST, n, n), G_0 first, from the reduced
        condensation (those of the full system)."""
        from ._floquet import transfer_matrices
        return transfer_matrices(self._factorised_blocks()[0], self.n)
