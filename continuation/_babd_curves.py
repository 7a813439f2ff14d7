"""Structured solvers for the bordered systems of fold (LPC), torus (TR) and period-doubling
(PD) curves of periodic orbits.

Every system here is one case of the structured matrix that :mod:`._babd` factorises (see its
docstring): NTST x NCOL collocation blocks C_j shared by ``nc`` copies of the node values, a
boundary condition X_N - R X_0 + Pz z, ``nz`` dense unknowns z and ``nz`` dense border rows.
The factorisation is the bordered almost-block-diagonal (BABD) elimination of the
one-parameter cycles - condensation of the interior nodes, stable local elimination of the
mesh points, a small dense system in (X_0, z) - in real arithmetic, O(NTST NCOL^2 n^3) work
and O(NTST NCOL^2 n^2) memory, where a general sparse LU of the same matrix fills in. One
factorisation serves the solve and the transposed solve.

Notation: the orbit u has node values U (NTST NCOL + 1 = n_nodes, n), nu = n_nodes n; a
:class:`~.collocation.CollocationJacobian` ``CJ`` of the cycle system at (u, T, a) holds the
blocks C (NTST, NCOL n, (NCOL+1) n), the columns Cz = dF/d(T, a) of the collocation rows and
the phase row. "coll" are the NTST NCOL n collocation rows, "bc" the n boundary rows.

Fold of cycles (LPC): :func:`fold_bordered`
    A = dF/d(u, T) ((nu + 1) x (nu + 1): collocation, periodicity U_N - U_0 and phase rows;
    columns u and T) is singular at a fold. With borders B, C in R^(nu+1),

        [A   B] [v]   [0]        [A   B]^T [w]   [0]
        [C^T 0] [g] = [1],       [C^T 0]   [h] = [1],

    g = 0 on the fold curve; v and w approximate the right and left null vectors. As a
    structured system: nc = 1, z = (v_T, g), R = I, Cz = [dF_coll/dT, B_coll], Pz = [0,
    B_bc], border rows (phase row, 0, B_phase) and (C_u, C_T, 0).

Period doubling (PD): :func:`floquet_bordered` with theta = pi
    L v = (collocation rows of the variational equation, v_N + v_0) (nu x nu) is singular when
    -1 is a Floquet multiplier. Bordered as above with B, C in R^nu: nc = 1, z = (g,),
    R = -I, Cz = B_coll, Pz = B_bc, border row C. theta = 0 (v_N - v_0, R = I: the trivial
    multiplier) is real in the same way.

Torus (TR): :func:`floquet_bordered` with 0 < theta < pi
    L_theta v = (collocation rows, v_N - e^(i theta) v_0) is singular when e^(i theta) is a
    multiplier; v, B, C and g are complex and

        [L_theta  B] [v]   [0]        [L_theta  B]^H [w]   [0]
        [C^H      0] [g] = [1],       [C^H      0]   [h] = [1].

    The blocks C_j are real, so the system is solved in a real form without complex
    arithmetic: v = v_r + i v_i are two copies (nc = 2) of the node values that share every
    C_j, z = (g_r, g_i), and the boundary rows couple the copies by the rotation

        R = [[cos theta I, -sin theta I], [sin theta I, cos theta I]],

    (Re and Im of v_N - e^(i theta) v_0), Cz = [[B_r, -B_i], [B_i, B_r]] on the collocation
    rows of the two copies (likewise Pz on the boundary rows), and the two border rows
    Re(C^H v) = C_r.v_r + C_i.v_i, Im(C^H v) = C_r.v_i - C_i.v_r. The interval condensation
    and the mesh-point elimination are those of the real problem (the same multipliers act
    on both copies); only the final dense system, of size 2n + 2, couples them. The real form
    of M^H is the transpose of the real form of M, so the adjoint system is the transposed
    solve of the same factors.

Newton system of the curve: :class:`CurveJacobian`
    The curve's unknowns are (u, T, a, b) (and theta for TR); its Jacobian is the collocation
    Jacobian in (u, T, a, b), the phase row, the 1 (LPC, PD) or 2 (TR) gradient rows of g,
    and the pseudo-arclength row: nc = 1, z = (T, a, b[, theta]), R = I, Cz = [dF/dT, dF/da,
    dF/db, 0], border rows (phase, gradient rows, arclength row).

The gradient rows -w^T (dA/dz) v are second derivatives of F; :func:`collocation_vecmat` gives
w^T dF_coll/d(u, T, a, b) from the blocks, so that central differences of it along v,

    grad_z g ~= -[vecmat(blocks at y + e v) - vecmat(blocks at y - e v)] . w_coll / (2 e),

need no sparse matrix (the periodicity and phase rows do not depend on y and drop out).

API
---
``fold_bordered(CJ, B, C) -> (v, w, g)``
    v, w (nu + 1,), g float.
``floquet_bordered(CJ, theta, B, C) -> (v, w, g)``
    theta = pi (or 0) with real B, C (nu,): v, w real, g float; otherwise (complex borders,
    or any other theta) complex v, w, g.
    ``w`` is laid out as the rows of L (coll, then bc rows).
``floquet_null_vectors(CJ, theta, rng, rounds=4) -> (v, w)``, ``fold_null_vectors``
    Unit right and left null vector approximations from random borders (the starting borders
    of a curve).
``CurveJacobian(CJ, Cb, grad_rows, n_extra=0)``
    ``.solve_bordered(brow, rhs)`` solves [J; brow^T] x = rhs (factorisation kept for the last
    ``brow``), ``.to_sparse()`` for checks.
``collocation_vecmat(C, Cz, wc) -> (nu + nz,)``
    w_coll^T [dF_coll/du, dF_coll/dz] from the blocks.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import scipy.sparse as sps

from ._babd import BABDFactors

__all__ = ["fold_bordered", "floquet_bordered", "fold_null_vectors", "floquet_null_vectors",
           "CurveJacobian", "collocation_vecmat", "fold_factors", "floquet_factors"]


def _shape(CJ) -> tuple[int, int, int, int]:
    n, N, m = CJ.n, CJ.N, CJ.m
    return n, N, m, (N * m + 1) * n


# ---------------------------------------------------------------------------- LPC
def fold_factors(CJ, B: np.ndarray, C: np.ndarray) -> BABDFactors:
    """Factors of [A B; C^T 0], A = dF/d(u, T) of the cycle system (see the module
    docstring). Unknown layout (v_u, v_T, g); row layout (coll, bc, phase, C row)."""
    n, N, m, nu = _shape(CJ)
    B = np.asarray(B, dtype=float)
    C = np.asarray(C, dtype=float)
    ncoll = N * m * n
    Cz = np.empty((1, N, m * n, 2))
    Cz[0, :, :, 0] = CJ.Cz[:, :, 0]
    Cz[0, :, :, 1] = B[:ncoll].reshape(N, m * n)
    Pz = np.zeros((1, n, 2))
    Pz[0, :, 1] = B[ncoll:ncoll + n]
    Brd = np.empty((2, 1, N * m + 1, n))
    Brd[0, 0] = CJ.phase.reshape(-1, n)
    Brd[1, 0] = C[:nu].reshape(-1, n)
    Bz = np.array([[0.0, B[nu]], [C[nu], 0.0]])
    return BABDFactors(CJ.C, Cz, np.eye(n), Pz, Brd, Bz)


def fold_bordered(CJ, B: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """v, w and g of the fold's bordered system and its transpose (module docstring)."""
    _, _, _, nu = _shape(CJ)
    f = fold_factors(CJ, B, C)
    e = np.zeros(nu + 2)
    e[-1] = 1.0
    x = f.solve(e)
    xt = f.solve_transpose(e)
    return x[:-1], xt[:-1], float(x[-1])


# ---------------------------------------------------------------------------- PD / TR
def _is_real(theta: float) -> bool:
    """theta = 0 or pi (within 1e-12): the Floquet operator is real."""
    return abs(math.sin(theta)) < 1e-12


def floquet_factors(CJ, theta: float, B: np.ndarray, C: np.ndarray) -> BABDFactors:
    """Factors of [L_theta B; C^H 0] (module docstring): real (nc = 1, R = -I or I) for
    theta = pi or 0, otherwise the real form of the complex system (nc = 2).

    Unknown layout: (v nodes, g) when real; (Re v nodes, Im v nodes, Re g, Im g) otherwise.
    Row layout: (coll, bc, C row) when real; (Re coll, Re bc, Im coll, Im bc, Re C row,
    Im C row) otherwise.
    """
    n, N, m, nu = _shape(CJ)
    ncoll = N * m * n
    if _is_real(theta) and not (np.iscomplexobj(B) or np.iscomplexobj(C)):
        B = np.asarray(B, dtype=float)
        C = np.asarray(C, dtype=float)
        Cz = B[:ncoll].reshape(1, N, m * n, 1)
        Pz = B[ncoll:nu].reshape(1, n, 1)
        Brd = C.reshape(1, 1, N * m + 1, n)
        R = np.eye(n) * (1.0 if math.cos(theta) > 0 else -1.0)
        return BABDFactors(CJ.C, Cz, R, Pz, Brd, np.zeros((1, 1)))
    B = np.asarray(B, dtype=complex)
    C = np.asarray(C, dtype=complex)
    Br, Bi = B.real, B.imag
    Cr, Ci = C.real, C.imag
    c, s = math.cos(theta), math.sin(theta)
    eye = np.eye(n)
    R = np.block([[c * eye, -s * eye], [s * eye, c * eye]])
    Cz = np.empty((2, N, m * n, 2))
    Cz[0, :, :, 0] = Br[:ncoll].reshape(N, m * n)
    Cz[0, :, :, 1] = -Bi[:ncoll].reshape(N, m * n)
    Cz[1, :, :, 0] = Bi[:ncoll].reshape(N, m * n)
    Cz[1, :, :, 1] = Br[:ncoll].reshape(N, m * n)
    Pz = np.empty((2, n, 2))
    Pz[0, :, 0], Pz[0, :, 1] = Br[ncoll:nu], -Bi[ncoll:nu]
    Pz[1, :, 0], Pz[1, :, 1] = Bi[ncoll:nu], Br[ncoll:nu]
    Brd = np.empty((2, 2, N * m + 1, n))
    Brd[0, 0], Brd[0, 1] = Cr.reshape(-1, n), Ci.reshape(-1, n)
    Brd[1, 0], Brd[1, 1] = -Ci.reshape(-1, n), Cr.reshape(-1, n)
    return BABDFactors(CJ.C, Cz, R, Pz, Brd, np.zeros((2, 2)))


def floquet_bordered(CJ, theta: float, B: np.ndarray, C: np.ndarray):
    """v, w and g of the Floquet operator's bordered system and its (conjugate) transpose:
    L v = -g B, C^H v = 1, w^H L = -g' C^H (module docstring). Real for theta = 0, pi."""
    _, _, _, nu = _shape(CJ)
    f = floquet_factors(CJ, theta, B, C)
    if _is_real(theta) and not (np.iscomplexobj(B) or np.iscomplexobj(C)):
        e = np.zeros(nu + 1)
        e[-1] = 1.0
        x = f.solve(e)
        xt = f.solve_transpose(e)
        return x[:-1], xt[:-1], float(x[-1])
    e = np.zeros(2 * nu + 2)
    e[2 * nu] = 1.0                 # Re of the last component (the g column / the C row)
    x = f.solve(e)
    xt = f.solve_transpose(e)
    v = x[:nu] + 1j * x[nu:2 * nu]
    g = complex(x[2 * nu], x[2 * nu + 1])
    w = xt[:nu] + 1j * xt[nu:2 * nu]
    return v, w, g


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def floquet_null_vectors(CJ, theta: float, rng: np.random.Generator, rounds: int = 4
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Unit approximations (v, w) of the right and left null vectors of L_theta: ``rounds``
    bordered solves from random borders, each taking the last solutions as new borders."""
    _, _, _, nu = _shape(CJ)
    if _is_real(theta):
        B, C = _unit(rng.normal(size=nu)), _unit(rng.normal(size=nu))
    else:
        B = _unit(rng.normal(size=nu) + 1j * rng.normal(size=nu))
        C = _unit(rng.normal(size=nu) + 1j * rng.normal(size=nu))
    for _ in range(rounds):
        v, w, _ = floquet_bordered(CJ, theta, B, C)
        C, B = _unit(v), _unit(w)
    return C, B


def fold_null_vectors(CJ, rng: np.random.Generator, rounds: int = 4
                      ) -> tuple[np.ndarray, np.ndarray]:
    """As :func:`floquet_null_vectors`, for A = dF/d(u, T) (vectors of size nu + 1)."""
    _, _, _, nu = _shape(CJ)
    B, C = _unit(rng.normal(size=nu + 1)), _unit(rng.normal(size=nu + 1))
    for _ in range(rounds):
        v, w, _ = fold_bordered(CJ, B, C)
        C, B = _unit(v), _unit(w)
    return C, B


# ---------------------------------------------------------------------------- Newton system
class CurveJacobian:
    """The Jacobian of a cycle curve's extended system in blocks.

    Parameters
    ----------
    CJ : CollocationJacobian
        The cycle system at (u, T, a) (its Cz columns are d/dT and d/da).
    Cb : ndarray (NTST, NCOL n)
        d(collocation rows)/db.
    grad_rows : ndarray (k, nu + 3 + n_extra)
        The gradient rows of g over (u, T, a, b[, theta]) (k = 1 for LPC and PD, 2 for TR).
    n_extra : int
        Unknowns after b that appear only in the gradient rows (1: theta of a TR curve).

    Rows: coll, bc (U_N - U_0), phase, the gradient rows; columns: u, T, a, b, extras. The
    shape without the arclength row is (nu + 1 + k, nu + 3 + n_extra), square once the
    border row is added (k = 1 + n_extra).
    """

    def __init__(self, CJ, Cb: np.ndarray, grad_rows: np.ndarray, n_extra: int = 0):
        n, N, m, nu = _shape(CJ)
        grad_rows = np.atleast_2d(np.asarray(grad_rows, dtype=float))
        self.CJ, self.n_extra = CJ, int(n_extra)
        self.nz = 3 + self.n_extra
        if grad_rows.shape != (self.nz - 2, nu + self.nz):
            raise ValueError(f"grad_rows must be ({self.nz - 2}, {nu + self.nz}), got "
                             f"{grad_rows.shape}")
        self.grad_rows = grad_rows
        Cz = np.zeros((1, N, m * n, self.nz))
        Cz[0, :, :, :2] = CJ.Cz
        Cz[0, :, :, 2] = np.asarray(Cb, dtype=float).reshape(N, m * n)
        self.Cz = Cz
        self.shape = (nu + self.nz - 1, nu + self.nz)
        self._brow: np.ndarray | None = None
        self._fac: BABDFactors | None = None

    def factorise(self, brow: np.ndarray) -> BABDFactors:
        """Factors of [J; brow^T] (kept for the last ``brow``)."""
        brow = np.asarray(brow, dtype=float)
        if self._fac is None or not np.array_equal(brow, self._brow):
            CJ = self.CJ
            n, N, m, nu = _shape(CJ)
            nz = self.nz
            Brd = np.empty((nz, 1, N * m + 1, n))
            Bz = np.zeros((nz, nz))
            Brd[0, 0] = CJ.phase.reshape(-1, n)
            for i, row in enumerate(self.grad_rows):
                Brd[1 + i, 0] = row[:nu].reshape(-1, n)
                Bz[1 + i] = row[nu:]
            Brd[nz - 1, 0] = brow[:nu].reshape(-1, n)
            Bz[nz - 1] = brow[nu:]
            self._fac = BABDFactors(CJ.C, self.Cz, np.eye(n), np.zeros((1, n, nz)), Brd, Bz)
            self._brow = brow.copy()
        return self._fac

    def solve_bordered(self, brow: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve [J; brow^T] x = rhs (rhs: (size,) or (size, p))."""
        return self.factorise(brow).solve(rhs)

    def to_sparse(self) -> sps.csr_matrix:
        """J as a sparse matrix (rows as in the class docstring, no arclength row)."""
        CJ = self.CJ
        n, N, m, nu = _shape(CJ)
        top = CJ.to_sparse().tolil()                 # (nu + 1, nu + 2): coll, bc, phase
        A = sps.lil_matrix(self.shape)
        A[:nu + 1, :nu + 2] = top
        ncoll = N * m * n
        A[:ncoll, nu + 2] = self.Cz[0, :, :, 2].reshape(-1, 1)
        A[nu + 1:, :] = self.grad_rows
        return A.tocsr()


@numba.njit(cache=True)
def _vecmat(C: np.ndarray, Cz: np.ndarray, wc: np.ndarray, out: np.ndarray) -> None:
    N = C.shape[0]
    mn = C.shape[1]
    w1 = C.shape[2]
    nz = Cz.shape[2]
    nu_end = out.shape[0] - nz
    for j in range(N):
        base = j * mn            # first node of interval j, times n (= j m n)
        for r in range(mn):
            wr = wc[j * mn + r]
            if wr != 0.0:
                for c in range(w1):
                    out[base + c] += wr * C[j, r, c]
                for t in range(nz):
                    out[nu_end + t] += wr * Cz[j, r, t]


def collocation_vecmat(C: np.ndarray, Cz: np.ndarray, wc: np.ndarray) -> np.ndarray:
    """wc^T [dF_coll/du, dF_coll/dz] for the collocation rows: C (NTST, NCOL n, (NCOL+1) n),
    Cz (NTST, NCOL n, nz), wc (NTST NCOL n,); returns (nu + nz,). Real or complex wc."""
    N, mn, w1 = C.shape
    n = w1 - mn
    nu = (N * (mn // n) + 1) * n
    C = np.ascontiguousarray(C, dtype=float)
    Cz = np.ascontiguousarray(Cz, dtype=float)
    wc = np.asarray(wc)
    if np.iscomplexobj(wc):
        return (collocation_vecmat(C, Cz, wc.real)
                + 1j * collocation_vecmat(C, Cz, wc.imag))
    out = np.zeros(nu + Cz.shape[2])
    _vecmat(C, Cz, np.ascontiguousarray(wc, dtype=float), out)
    return out
