"""Orthogonal collocation of periodic orbits (the discretisation AUTO-07p uses).

A periodic orbit x(t) of period T is written u(tau) = x(T tau), tau in [0, 1]. The interval
[0, 1] is split into NTST mesh intervals; on each, u is a polynomial of degree NCOL given by
its values at NCOL + 1 equally spaced nodes (the end nodes shared with the neighbours). The
ODE u' = T f(u, a) is imposed at the NCOL Gauss-Legendre points of every interval; u(0) =
u(1) closes the orbit, and the integral phase condition int_0^1 u . u_ref' dtau = 0 (u_ref:
the previous orbit) fixes the phase.

Unknowns: the (NTST NCOL + 1) node values (n each), T and the parameter a; equations:
NTST NCOL n collocation, n periodicity, 1 phase - one fewer than unknowns, the curve that the
pseudo-arclength driver follows. The Jacobian is kept in blocks (block bidiagonal plus the
dense phase row) and solved by the compiled structured elimination of :mod:`._babd`; a
:class:`CollocationJacobian` keeps its factorisation, so the Newton update, the tangent and the
Floquet multipliers of one point share a single elimination.

Floquet multipliers come from the same blocks: on each interval the collocation equations of
the variational problem are condensed onto the end nodes, giving the interval's transfer matrix
G_j; the monodromy matrix is G_{NTST-1} ... G_0.

Mesh adaptation equidistributes the estimated local error h_j^(NCOL+1) |u^(NCOL+1)| (the
(NCOL+1)-th derivative estimated from the jumps of the piecewise-constant NCOL-th derivative
between intervals), as in AUTO.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numba
import numpy as np
import scipy.sparse as sps

from ._babd import (BABDFactors, babd_condense, babd_factor_monodromy, babd_monodromy,
                    babd_solve, blocks_of, border_periodic, colloc_interp, collocation_blocks,
                    collocation_residual, collocation_system, collocation_system_arranged,
                    factor_blocks, factor_border_periodic, factor_border_tangent_periodic,
                    periodic_coupling, piecewise_extrema_many, piecewise_values,
                    piecewise_values_many)
from ._floquet import transfer_matrices
from ._kinematic import KinematicLayout, ReducedJacobian, reduced_system
from ._mesh import equidistributed_mesh, phase_row

__all__ = ["CollocationMesh", "Discretisation", "CollocationJacobian", "evaluate_piecewise"]


@lru_cache(maxsize=None)
def _gauss(m: int) -> tuple[np.ndarray, np.ndarray]:
    z, w = np.polynomial.legendre.leggauss(m)
    g = (0.5 * (z + 1.0), 0.5 * w)
    for a in g:
        a.setflags(write=False)
    return g


@lru_cache(maxsize=None)
def _basis(m: int) -> tuple[np.ndarray, np.ndarray]:
    L, D = _lagrange_matrices(m, _gauss(m)[0])
    for a in (L, D):
        a.setflags(write=False)
    return L, D


def _lagrange_matrices(m: int, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values and derivatives at points sigma of the Lagrange basis on nodes i/m, i = 0..m."""
    nodes = np.arange(m + 1) / m
    L = np.ones((sigma.size, m + 1))
    D = np.zeros((sigma.size, m + 1))
    for i in range(m + 1):
        others = [j for j in range(m + 1) if j != i]
        denom = np.prod([nodes[i] - nodes[j] for j in others])
        for s_idx, s in enumerate(sigma):
            terms = [s - nodes[j] for j in others]
            L[s_idx, i] = np.prod(terms) / denom
            d = 0.0
            for a in range(len(others)):
                d += np.prod([terms[b] for b in range(len(others)) if b != a])
            D[s_idx, i] = d / denom
    return L, D


@dataclass(frozen=True)
class CollocationMesh:
    """Mesh of [0, 1] with NTST intervals and NCOL collocation points per interval.

    Attributes
    ----------
    tau : ndarray (NTST + 1,)
        Mesh points, 0 = tau_0 < ... < tau_NTST = 1.
    ncol : int
        Collocation points per interval (polynomial degree).
    """

    tau: np.ndarray
    ncol: int

    @classmethod
    def uniform(cls, ntst: int, ncol: int) -> "CollocationMesh":
        """A uniform mesh."""
        if ntst < 2 or not 2 <= ncol <= 7:
            from .errors import ParameterError
            raise ParameterError(f"ntst = {ntst} must be >= 2 and ncol = {ncol} in [2, 7]")
        return cls(np.linspace(0.0, 1.0, ntst + 1), ncol)

    @property
    def ntst(self) -> int:
        """Number of mesh intervals."""
        return self.tau.size - 1

    @cached_property
    def _arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(h, nodes, quadrature weights, node weights) in one compiled call
        (:func:`_mesh_arrays`; the arithmetic of the numpy expressions in
        :meth:`_arrays_reference`)."""
        m = self.ncol
        return _mesh_arrays(np.ascontiguousarray(self.tau, dtype=float), m, _gauss(m)[1],
                            _node_integrals(m))

    def _arrays_reference(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:attr:`_arrays` in numpy (the previous implementation, kept for tests)."""
        m = self.ncol
        h = np.diff(self.tau)
        t = (self.tau[:-1, None] + h[:, None] * (np.arange(m) / m)[None, :]).ravel()
        nodes = np.append(t, 1.0)
        qw = h[:, None] * self.gauss[1][None, :]
        Lc, _ = self.basis
        wq = self.gauss[1] @ Lc  # integral of each basis polynomial over [0, 1]
        w = np.zeros(nodes.size)
        w[:-1].reshape(self.ntst, m)[:] = h[:, None] * wq[None, :m]
        w[m::m] += h * wq[m]
        return h, nodes, qw, w

    @cached_property
    def h(self) -> np.ndarray:
        """Interval lengths (NTST,) (the mesh is not changed after it is made)."""
        return self._arrays[0]

    @cached_property
    def nodes(self) -> np.ndarray:
        """All node positions (NTST NCOL + 1,)."""
        return self._arrays[1]

    @cached_property
    def gauss(self) -> tuple[np.ndarray, np.ndarray]:
        """Gauss-Legendre points and weights on [0, 1] (read-only, shared by all meshes)."""
        return _gauss(self.ncol)

    @cached_property
    def basis(self) -> tuple[np.ndarray, np.ndarray]:
        """(Lc, Dc): Lagrange values and d/dsigma at the Gauss points, (NCOL, NCOL + 1)
        (read-only, shared by all meshes)."""
        return _basis(self.ncol)

    @cached_property
    def colloc_points(self) -> np.ndarray:
        """Collocation points tau_{j,k} (NTST, NCOL)."""
        return self.tau[:-1, None] + self.h[:, None] * self.gauss[0][None, :]

    @cached_property
    def quadrature_weights(self) -> np.ndarray:
        """Weights of the Gauss quadrature over [0, 1] at the collocation points (NTST, NCOL)."""
        return self._arrays[2]

    @cached_property
    def node_weights(self) -> np.ndarray:
        """Quadrature weights of the node values (Newton-Cotes by interval), (NTST NCOL + 1,)."""
        return self._arrays[3]


@lru_cache(maxsize=None)
def _node_integrals(m: int) -> np.ndarray:
    """The integral over [0, 1] of each Lagrange basis polynomial on the nodes i/m (m + 1,),
    by the Gauss quadrature (read-only, shared by all meshes)."""
    wq = _gauss(m)[1] @ _basis(m)[0]
    wq.setflags(write=False)
    return wq


@numba.njit(cache=True)
def _mesh_arrays(tau: np.ndarray, m: int, wg: np.ndarray,
                 wq: np.ndarray):  # pragma: no cover - compiled
    """(h, nodes, quadrature weights, node weights) of the mesh tau with m collocation points
    per interval (Gauss weights wg, basis integrals wq): h_j = tau_(j+1) - tau_j, the nodes
    tau_j + h_j i / m and 1, h_j wg_k, and h_j wq_i summed over the intervals that share a
    node."""
    N = tau.shape[0] - 1
    h = np.empty(N)
    for j in range(N):
        h[j] = tau[j + 1] - tau[j]
    nodes = np.empty(N * m + 1)
    qw = np.empty((N, wg.shape[0]))
    w = np.zeros(N * m + 1)
    for j in range(N):
        for i in range(m):
            nodes[j * m + i] = tau[j] + h[j] * (i / m)
            w[j * m + i] = h[j] * wq[i]
        for k in range(wg.shape[0]):
            qw[j, k] = h[j] * wg[k]
    nodes[N * m] = 1.0
    for j in range(N):
        w[(j + 1) * m] += h[j] * wq[m]
    return h, nodes, qw, w


def evaluate_piecewise(mesh: CollocationMesh, U: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """The collocation polynomial with node values U (n_nodes, n) on ``mesh`` at points tau
    in [0, 1] (taken modulo 1), shape (P, n)."""
    return piecewise_values(np.ascontiguousarray(mesh.tau, dtype=float),
                            np.ascontiguousarray(U, dtype=float),
                            np.ascontiguousarray(np.atleast_1d(tau), dtype=float).ravel(),
                            mesh.ncol)


def evaluate_piecewise_many(meshes: np.ndarray, U: np.ndarray, ncol: int,
                            tau: np.ndarray) -> np.ndarray:
    """:func:`evaluate_piecewise` of M orbits on meshes of the same NTST: meshes (M, NTST + 1),
    node values U (M, n_nodes, n) -> (M, P, n)."""
    return piecewise_values_many(np.ascontiguousarray(meshes, dtype=float),
                                 np.ascontiguousarray(U, dtype=float),
                                 np.ascontiguousarray(np.atleast_1d(tau), dtype=float).ravel(),
                                 int(ncol))


def extrema_piecewise_many(meshes: np.ndarray, U: np.ndarray, ncol: int,
                           tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The largest and smallest value of each state over the points tau of M orbits (as
    :func:`evaluate_piecewise_many`): ``(hi, lo)``, each (M, n); the maximum and minimum of
    its samples over the points, nan where one is nan."""
    return piecewise_extrema_many(np.ascontiguousarray(meshes, dtype=float),
                                  np.ascontiguousarray(U, dtype=float),
                                  np.ascontiguousarray(np.atleast_1d(tau), dtype=float).ravel(),
                                  int(ncol))


def evaluate_piecewise_reference(mesh: CollocationMesh, U: np.ndarray,
                                 tau: np.ndarray) -> np.ndarray:
    """:func:`evaluate_piecewise` in numpy (the previous implementation, kept for tests)."""
    m = mesh.ncol
    tau = np.mod(np.asarray(tau, float), 1.0)
    j = np.clip(np.searchsorted(mesh.tau, tau, side="right") - 1, 0, mesh.ntst - 1)
    s = (tau - mesh.tau[j]) / mesh.h[j]
    nodes = np.arange(m + 1) / m
    L = np.ones((tau.size, m + 1))
    for i in range(m + 1):
        for jj in range(m + 1):
            if jj != i:
                L[:, i] *= (s - nodes[jj]) / (nodes[i] - nodes[jj])
    idx = np.arange(mesh.ntst)[:, None] * m + np.arange(m + 1)[None, :]
    G = np.asarray(U)[idx][j]                         # (P, m+1, n)
    return np.einsum("pi,pic->pc", L, G)


class Discretisation:
    """Collocation system of an :class:`~continuation.problem.ODEProblem` for
    periodic orbits in one parameter.

    The unknown vector is ``y = (u nodes (flattened), T, a)``.
    """

    def __init__(self, problem, p: np.ndarray, param_index: int, mesh: CollocationMesh):
        self.problem = problem
        self.p = np.array(p, dtype=float)
        self.ip = param_index
        self.n = problem.n
        self._ref_deriv: np.ndarray | None = None
        self._kin_layout: KinematicLayout | None = None
        #: the problem's compiled kernels, once it has them (see compiled_kernels)
        self._kernels = None
        self.set_mesh(mesh)

    # ------------------------------------------------------------------ structure
    def set_mesh(self, mesh: CollocationMesh) -> None:
        """Use a new mesh (the phase reference must be set again for it)."""
        self.mesh = mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        self.n_nodes = N * m + 1
        self.n_u = self.n_nodes * n
        self.size = self.n_u + 2
        self._phase = None
        self._ref_of = None
        pairs = tuple(getattr(self.problem, "kinematic", ()))
        if pairs and (self._kin_layout is None or self._kin_layout.m != mesh.ncol):
            # (made here, not at the first Jacobian: a bad declaration is an error of the
            # problem, raised before any continuation step could mistake it for a failure)
            Lc, Dc = mesh.basis
            self._kin_layout = KinematicLayout.make(n, pairs, Lc, Dc)

    @property
    def ref_deriv(self) -> np.ndarray | None:
        """u_ref'(tau_jk) of the phase reference, (NTST, NCOL, n)."""
        return self._ref_deriv

    @ref_deriv.setter
    def ref_deriv(self, value: np.ndarray | None) -> None:
        self._ref_deriv = value
        self._phase = None
        self._ref_of = None

    def _phase_data(self) -> tuple[np.ndarray, np.ndarray]:
        """(quadrature weight x reference derivative (N m, n), phase row (n_u,)), cached until
        the reference or the mesh changes (compiled: :func:`._mesh.phase_row`)."""
        if self._phase is None:
            if self._ref_deriv is None:
                raise RuntimeError("phase reference not set")
            mesh = self.mesh
            N, m, n = mesh.ntst, mesh.ncol, self.n
            ref = np.ascontiguousarray(self._ref_deriv, dtype=float)
            if ref.shape != (N, m, n):
                raise RuntimeError("phase reference does not match the mesh")
            self._phase = phase_row(mesh.quadrature_weights, ref, mesh.basis[0])
        return self._phase

    def _phase_data_reference(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_phase_data` in numpy (the previous implementation, kept for tests)."""
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        wref = mesh.quadrature_weights[:, :, None] * np.asarray(self._ref_deriv, float)
        coef = np.einsum("ki,jkc->jic", mesh.basis[0], wref)            # (N, m+1, n)
        prow = np.zeros((self.n_nodes, n))
        prow[:-1].reshape(N, m, n)[:] = coef[:, :m]
        prow[m::m] += coef[:, m]
        return np.ascontiguousarray(wref.reshape(N * m, n)), prow.ravel()

    def params_of(self, y: np.ndarray) -> np.ndarray:
        """Parameter vector of an unknown vector."""
        q = self.p.copy()
        q[self.ip] = y[-1]
        return q

    def nodes_of(self, y: np.ndarray) -> np.ndarray:
        """Node values (NTST NCOL + 1, n)."""
        return y[:self.n_u].reshape(self.n_nodes, self.n)

    def interval_nodes(self, U: np.ndarray) -> np.ndarray:
        """Nodes grouped by interval (NTST, NCOL + 1, n) (end nodes repeated)."""
        N, m = self.mesh.ntst, self.mesh.ncol
        idx = np.arange(N)[:, None] * m + np.arange(m + 1)[None, :]
        return U[idx]

    def colloc_values(self, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """u and du/dtau at the collocation points, each (NTST, NCOL, n)."""
        Lc, Dc = self.mesh.basis
        G = self.interval_nodes(U)
        u = np.einsum("ki,jic->jkc", Lc, G)
        du = np.einsum("ki,jic->jkc", Dc, G) / self.mesh.h[:, None, None]
        return u, du

    def set_reference(self, y: np.ndarray) -> None:
        """Use the orbit of y as the phase reference (its du/dtau at the collocation points,
        by the compiled interpolation of the residual); nothing to do for the very array
        the reference was last set from on this mesh."""
        if y is self._ref_of:
            return
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        Lc, Dc = mesh.basis
        U = np.ascontiguousarray(np.asarray(y, dtype=float)[:self.n_u]).reshape(self.n_nodes, n)
        # the reference derivative and the phase data of :meth:`_phase_data` from it, in one
        # compiled call (the next corrector needs them)
        ref, wref, prow = _reference_phase(U, Lc, Dc, mesh.h, N, m, n,
                                           mesh.quadrature_weights)
        self.ref_deriv = ref
        self._phase = (wref, prow)
        self._ref_of = y

    # ------------------------------------------------------------------ residual, Jacobian
    def residual_jacobian(self, y: np.ndarray, arranged: bool = False
                          ) -> tuple[np.ndarray, "CollocationJacobian"]:
        """F(y) (size - 1,) and the structured Jacobian ((size - 1) x size).

        One call of the problem's ``f_fx_fp`` at the N m collocation points between two
        compiled passes (interpolation; residual and blocks); the phase row is cached per
        reference. ``arranged``: the blocks written in the condensation's column order and
        factorised in place (:meth:`CollocationJacobian.arranged`; for a caller that only
        solves with the Jacobian and takes its monodromy matrix).
        """
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        if arranged:
            K = self.compiled_kernels()
            if K is not None:
                return self._compiled_jacobian(K, y)
        U, T, wref, prow, uc, duc, f, J, fa = self._evaluated(y)
        F = np.empty(N * m * n + n + 1)
        if arranged:
            return F, self._arranged_jacobian(U, T, duc, f, J, fa, uc, wref, prow, F)
        return F, self._block_jacobian(U, T, duc, f, J, fa, uc, wref, prow, F)

    def compiled_kernels(self):
        """The problem's compiled collocation kernels (``problem.collocation_kernels()``,
        :mod:`._jit_collocation`) once they are known to give this discretisation's values:
        their first residual and Jacobian are compared with those of the problem's own
        evaluations (:meth:`_evaluated`) at the same point, to 1e-13 of their size, and the
        kernels are used only where they agree. None without kernels (the default) and for
        problems with kinematic equations (:meth:`residual_jacobian_reduced`). Before that
        check (at the first Jacobian) the residual alone is not taken from them."""
        K = self._kernels
        if K is None:
            if self._kin_layout is not None:
                return None
            get = getattr(self.problem, "collocation_kernels", None)
            K = get() if get is not None else None
            if K is None:
                return None
            self._kernels = K
        return K if K.usable else None

    def _compiled_jacobian(self, K, y: np.ndarray) -> tuple[np.ndarray, "CollocationJacobian"]:
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        Lc, Dc = mesh.basis
        y = np.ascontiguousarray(y, dtype=float)
        wref, prow = self._phase_data()
        F = np.empty(N * m * n + n + 1)
        A = np.empty((N, m * n, (m + 1) * n + 2))
        try:
            K.jacobian(y, self.p, self.ip, Lc, Dc, mesh.h, wref, n, F, A)
        except Exception as exc:         # noqa: BLE001 - errors inside the compiled callables
            if not K.checked:
                K.usable = False         # never compiled or never ran: the problem's path
                return self.residual_jacobian(y, arranged=True)
            from .errors import ParameterError
            raise ParameterError(f"jit=True: the compiled callables failed in the collocation "
                                 f"system: {type(exc).__name__}: {exc}") from None
        if not K.checked:
            U, T, wref, prow, uc, duc, f, J, fa = self._evaluated(y)
            F0 = np.empty_like(F)
            A0 = np.empty_like(A)
            collocation_system_arranged(Dc, Lc, mesh.h, T, U, duc, f, J, fa, uc, wref, F0, A0)
            R0 = np.empty_like(F)
            K.residual(y, self.p, self.ip, Lc, Dc, mesh.h, wref, n, R0)
            if not (_agree(F, F0) and _agree(A, A0) and _agree(R0, F0)):
                K.usable = False
                return F0, CollocationJacobian.arranged(A0, prow, n, N, m)
            K.checked = True
        return F, CollocationJacobian.arranged(A, prow, n, N, m)

    def residual_jacobian_reduced(self, y: np.ndarray
                                  ) -> tuple[np.ndarray, "CollocationJacobian | ReducedJacobian"]:
        """:meth:`residual_jacobian` (``arranged``) with the problem's kinematic equations
        eliminated first (:mod:`._kinematic`; ``problem.kinematic`` names them): the same
        residual, and a Jacobian with the same solves and monodromy matrix from interval
        blocks about a third the size. Without kinematic equations, or where the problem's
        Jacobian at a collocation point does not have their form, the full system."""
        L = self._kin_layout
        if L is None:
            return self.residual_jacobian(y, arranged=True)
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        Lc, Dc = mesh.basis
        U, T, wref, prow, uc, duc, f, J, fa = self._evaluated(y)
        F = np.empty(N * m * n + n + 1)
        nk, nd = L.kin.size, L.dyn.size
        A = np.empty((N, L.rows, L.k_red + 2 * n + 2))
        sig = np.empty((N, m, nd, nk))
        Ec = np.empty((N, nk, m))
        if reduced_system(Dc, Lc, mesh.h, T, U, duc, f, J, fa, uc, wref, F, A, sig, Ec, L.kin,
                          L.rate, L.dyn, L.colmap, L.E, L.a0, L.am, L.G, L.alphaL, L.alphaR,
                          L.B):
            return F, ReducedJacobian(A, sig, Ec, mesh.h * T, prow, L, N)
        return F, self._arranged_jacobian(U, T, duc, f, J, fa, uc, wref, prow, F)

    def residual_jacobian_fp(self, y: np.ndarray, j: int
                             ) -> tuple[np.ndarray, "CollocationJacobian", np.ndarray]:
        """:meth:`residual_jacobian` and the derivative of f along a second parameter j at
        the collocation points, (N m, n), from the same model call (``f_fx_fp2``: for the
        compiled model one kernel call where f_fx_fp and fp would be two)."""
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        U, T, wref, prow, uc, duc, f, J, fa, fb = self._evaluated(y, j)
        F = np.empty(N * m * n + n + 1)
        return F, self._block_jacobian(U, T, duc, f, J, fa, uc, wref, prow, F), fb

    def _evaluated(self, y: np.ndarray, second: int | None = None) -> tuple:
        """What a Jacobian evaluation at y starts from: ``(U, T, wref, prow, uc, duc, f, J,
        fa)`` - the node values (n_nodes, n), the period, the phase data, the values and
        derivatives at the collocation points (N m, n), and the problem's f, f_x and f_p
        there (one ``f_fx_fp`` call); with ``second``, also the derivative along that
        parameter (``f_fx_fp2``), last."""
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        Lc, Dc = mesh.basis
        y = np.asarray(y, dtype=float)
        U = np.ascontiguousarray(y[:self.n_u]).reshape(self.n_nodes, n)
        T = float(y[-2])
        q = self.params_of(y)
        wref, prow = self._phase_data()
        uc, duc = colloc_interp(U, Lc, Dc, N, m, n)
        if second is None:
            f, J, fa = self.problem.f_fx_fp(uc, q, self.ip)
        else:
            f, J, fa, fb = self.problem.f_fx_fp2(uc, q, self.ip, second)
        f = np.ascontiguousarray(f, dtype=float).reshape(N * m, n)
        J = np.ascontiguousarray(J, dtype=float).reshape(N * m, n, n)
        fa = np.ascontiguousarray(fa, dtype=float).reshape(N * m, n)
        if second is None:
            return U, T, wref, prow, uc, duc, f, J, fa
        return (U, T, wref, prow, uc, duc, f, J, fa,
                np.ascontiguousarray(fb, dtype=float).reshape(N * m, n))

    def _block_jacobian(self, U, T, duc, f, J, fa, uc, wref, prow,
                        F) -> "CollocationJacobian":
        """The residual into F and the Jacobian in blocks C, Cz from :meth:`_evaluated`'s
        data."""
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        Lc, Dc = mesh.basis
        C = np.empty((N, m * n, (m + 1) * n))
        Cz = np.empty((N, m * n, 2))
        collocation_system(Dc, Lc, mesh.h, T, U, duc, f, J, fa, uc, wref, F, C, Cz)
        return CollocationJacobian(C=C, Cz=Cz, phase=prow, n=n, ntst=N, ncol=m)

    def _arranged_jacobian(self, U, T, duc, f, J, fa, uc, wref, prow,
                           F) -> "CollocationJacobian":
        """The residual into F and the Jacobian in the condensation's column order
        (:meth:`CollocationJacobian.arranged`) from :meth:`_evaluated`'s data."""
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        Lc, Dc = mesh.basis
        A = np.empty((N, m * n, (m + 1) * n + 2))
        collocation_system_arranged(Dc, Lc, mesh.h, T, U, duc, f, J, fa, uc, wref, F, A)
        return CollocationJacobian.arranged(A, prow, n, N, m)

    def residual(self, y: np.ndarray) -> np.ndarray:
        """F(y) alone (size - 1,): the problem's right-hand side ``f`` at the N m collocation
        points, no Jacobian (the chord iterations of the corrector)."""
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        Lc, Dc = mesh.basis
        K = self.compiled_kernels()
        if K is not None and K.checked:
            wref, _ = self._phase_data()
            F = np.empty(N * m * n + n + 1)
            try:
                K.residual(np.ascontiguousarray(y, dtype=float), self.p, self.ip, Lc, Dc,
                           mesh.h, wref, n, F)
            except Exception as exc:     # noqa: BLE001 - errors inside the compiled callables
                from .errors import ParameterError
                raise ParameterError(f"jit=True: the compiled callables failed in the "
                                     f"collocation residual: {type(exc).__name__}: "
                                     f"{exc}") from None
            return F
        y = np.asarray(y, dtype=float)
        U = np.ascontiguousarray(y[:self.n_u]).reshape(self.n_nodes, n)
        wref, _ = self._phase_data()
        uc, duc = colloc_interp(U, Lc, Dc, N, m, n)
        f = self.problem.f(uc, self.params_of(y))
        F = np.empty(N * m * n + n + 1)
        collocation_residual(mesh.h, float(y[-2]), U, duc,
                             np.ascontiguousarray(f, dtype=float).reshape(N * m, n), uc, wref, F)
        return F

    def chord(self, DF: "CollocationJacobian", y_pred: np.ndarray, y_prev: np.ndarray,
              t: np.ndarray, w: np.ndarray, ds: float, F: np.ndarray | None, tol: float,
              max_iter: int, reach: float | None, strict: bool, max_rate: float,
              chord_error: float):
        """The Newton-chord iteration of :func:`.palc._newton_chord` in one compiled call
        (:mod:`._jit_collocation`) from the residual F (None: evaluated in that call, the
        same numbers as :meth:`residual`) and Jacobian DF at y_pred, the border
        row w t; None where it does not converge as it
        should, NotImplemented without checked compiled kernels or for a Jacobian that is
        not this discretisation's arranged one (the caller's loop then runs). On
        convergence also the Jacobian at y, factorised with the same border row
        (:meth:`_jacobian_bordered`): ``(y, iterations, last update, DF)``."""
        K = self.compiled_kernels()
        if K is None or not K.checked or not isinstance(DF, CollocationJacobian) or (
                DF._arranged is None):
            return NotImplemented
        if DF.unit_solution_of(t, w):
            # DF factorised with another border row a = DF._brow, t its tangent (J t = 0):
            # [J; b^T] with b = w t is [J; a^T] + e_N (b - a)^T, whose solution is x - t
            # (b - a) . x / (b . t) with x that of [J; a^T] (Sherman-Morrison; J t = 0) -
            # the blocks are not bordered anew
            fac = DF._fac
            sm_d = w * t - DF._brow
            sm = True
        else:
            fac = DF.factors_weighted_row(t, w)
            sm_d = _NO_CORRECTION
            sm = False
        mesh = self.mesh
        Lc, Dc = mesh.basis
        wref, _ = self._phase_data()
        y = np.array(y_pred, dtype=float)
        N, m, n = mesh.ntst, mesh.ncol, self.n
        # (the residual and blocks at the converged y, filled by the same call)
        F_at = np.empty(N * m * n + n + 1)
        A_at = np.empty((N, m * n, (m + 1) * n + 2))
        try:
            status, nit, upd = K.chord(
                y, np.ascontiguousarray(y_pred, dtype=float),
                np.ascontiguousarray(y_prev, dtype=float), np.ascontiguousarray(t, dtype=float),
                w, float(ds), _NO_CORRECTION if F is None else np.ascontiguousarray(
                    F, dtype=float), F is not None, fac.f, fac.R, fac.Pz,
                self.p, self.ip, Lc, Dc, mesh.h, wref, self.n, float(tol), int(max_iter),
                math.nan if reach is None else float(reach), bool(strict), float(max_rate),
                float(chord_error), sm, sm_d, F_at, A_at)
        except Exception as exc:         # noqa: BLE001 - errors inside the compiled callables
            from .errors import ParameterError
            raise ParameterError(f"jit=True: the compiled callables failed in the "
                                 f"collocation residual or system: {type(exc).__name__}: "
                                 f"{exc}") from None
        if status != 1:
            return None
        return y, int(nit), float(upd), self._jacobian_bordered(A_at, t, w)

    def _jacobian_bordered(self, A: np.ndarray, t: np.ndarray,
                           w: np.ndarray) -> "CollocationJacobian":
        """The arranged Jacobian of the blocks A (evaluated at the converged point by the
        chord iteration's call), factorised with the border row w t (and the kept factors
        as :meth:`CollocationJacobian.factors_weighted_row` keeps them), with its solution
        for e_N (the tangent the driver solves for next) and its monodromy matrix, from one
        compiled call."""
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        _, prow = self._phase_data()
        brow = w * t
        R, Pz = periodic_coupling(n)
        try:
            # (the cached generic kernel: a kernel with the user's callables that did this
            # too would compile several times longer for a call less)
            fac, S0, SN, Szz, z, mono = factor_border_tangent_periodic(A, n, prow, brow, R,
                                                                       Pz)
        except ArithmeticError as exc:
            # no user callable runs here (the blocks A were evaluated by the chord's call): a
            # failure is the factorisation's own, a numerical one the driver retries
            from .errors import ConvergenceError
            raise ConvergenceError(f"the factorisation of the collocation system at the "
                                   f"converged point failed: {type(exc).__name__}: "
                                   f"{exc}") from None
        blocks = blocks_of(fac, S0, SN, Szz)
        CJ = CollocationJacobian.arranged(A, prow, n, N, m)
        CJ._blocks = blocks
        CJ._fac = BABDFactors.of_factors(fac, R, Pz)
        CJ._brow = brow
        CJ._row_of = (t, w)
        CJ._unit_z = z
        CJ._mono = mono
        return CJ

    def residual_jacobian_reference(self, y: np.ndarray
                                    ) -> tuple[np.ndarray, "CollocationJacobian"]:
        """The same as :meth:`residual_jacobian`, assembled with numpy (the previous
        implementation, kept for tests)."""
        mesh = self.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        Lc, Dc = mesh.basis
        U = self.nodes_of(y)
        T = y[-2]
        q = self.params_of(y)
        G = self.interval_nodes(U)
        uc = np.einsum("ki,jic->jkc", Lc, G)
        duc = np.einsum("ki,jic->jkc", Dc, G)          # d/dsigma (= h d/dtau)
        X = uc.reshape(N * m, n)
        f, J, fa = self.problem.f_fx_fp(X, q, self.ip)
        h = mesh.h
        f = f.reshape(N, m, n)
        J = J.reshape(N, m, n, n)
        fa = fa.reshape(N, m, n)
        hT = (h * T)[:, None, None]
        r_col = duc - hT * f
        r_per = U[-1] - U[0]
        if self.ref_deriv is None:
            raise RuntimeError("phase reference not set")
        wq = mesh.quadrature_weights
        r_phase = np.einsum("jk,jkc,jkc->", wq, uc, self.ref_deriv)
        F = np.concatenate([r_col.ravel(), r_per, [r_phase]])
        # collocation blocks Dc[k,i] I - h T Lc[k,i] J_jk, as (N, m n, (m+1) n)
        C = np.empty((N, m * n, (m + 1) * n))
        Cz = np.empty((N, m * n, 2))
        collocation_blocks(Dc, Lc, h, float(T), np.ascontiguousarray(J), np.ascontiguousarray(f),
                           np.ascontiguousarray(fa), C, Cz)
        # phase row: d/dU of sum_jk w_jk (Lc u)_jk . ref_jk
        coef = np.einsum("jk,ki,jkc->jic", wq, Lc, self.ref_deriv)  # (N, m+1, n)
        prow = np.zeros((self.n_nodes, n))
        np.add.at(prow, (np.arange(N)[:, None] * m + np.arange(m + 1)[None, :]), coef)
        return F, CollocationJacobian(C=C, Cz=Cz, phase=prow.ravel(), n=n, ntst=N, ncol=m)

    def solve_bordered(self, DF: "CollocationJacobian", t: np.ndarray, w: np.ndarray,
                       rhs: np.ndarray) -> np.ndarray:
        """Solve [DF; (w t)^T] z = rhs.

        When t and w are the very arrays of DF's last factorisation (the chord iterations of
        one corrector, the tangent after it), the kept factors are used without forming and
        comparing the row again; the engine does not change them in place while it keeps a
        Jacobian (the weights change only when the mesh is adapted, after which every
        Jacobian is evaluated anew)."""
        return DF.solve_weighted_row(t, w, rhs)

    def monodromy(self, DF: "CollocationJacobian") -> np.ndarray:
        """Monodromy matrix of the orbit at which DF was evaluated."""
        return DF.monodromy()

    # ------------------------------------------------------------------ mesh adaptation
    def evaluate(self, U: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The piecewise polynomial of node values U at points tau in [0, 1] (periodic)."""
        return evaluate_piecewise(self.mesh, U, tau)

    def adapted_mesh(self, U: np.ndarray, scale: np.ndarray | None = None) -> CollocationMesh:
        """A mesh with the same NTST equidistributing the local error estimate of U (compiled:
        :func:`._mesh.equidistributed_mesh`; ``scale`` divides each component)."""
        mesh = self.mesh
        sc = np.ones(self.n) if scale is None else np.ascontiguousarray(scale, dtype=float)
        return CollocationMesh(equidistributed_mesh(np.ascontiguousarray(mesh.tau, dtype=float),
                                                    np.ascontiguousarray(U, dtype=float),
                                                    mesh.ncol, sc), mesh.ncol)

    def adapted_mesh_reference(self, U: np.ndarray,
                               scale: np.ndarray | None = None) -> CollocationMesh:
        """:meth:`adapted_mesh` in numpy (the previous implementation, kept for tests)."""
        mesh = self.mesh
        N, m = mesh.ntst, mesh.ncol
        h = mesh.h
        G = self.interval_nodes(U)                     # (N, m+1, n)
        # m-th derivative (constant per interval): m-th forward difference / (h/m)^m
        coeff = np.array([(-1) ** (m - i) * math.comb(m, i) for i in range(m + 1)], float)
        dm = np.einsum("i,jic->jc", coeff, G) / (h[:, None] / m) ** m
        if scale is not None:
            dm = dm / scale
        # (m+1)-th derivative from jumps to both neighbours (periodic)
        right = np.abs(np.roll(dm, -1, axis=0) - dm) / (0.5 * (h + np.roll(h, -1)))[:, None]
        left = np.abs(dm - np.roll(dm, 1, axis=0)) / (0.5 * (h + np.roll(h, 1)))[:, None]
        dm1 = np.max(0.5 * (right + left), axis=1)
        dens = (dm1 + 1e-12 * max(float(np.max(dm1)), 1e-300)) ** (1.0 / (m + 1))
        # equidistribute sum_j h_j dens_j, with a floor so no interval collapses
        dens = np.maximum(dens, 0.05 * float(np.mean(dens)))
        cum = np.concatenate([[0.0], np.cumsum(h * dens)])
        cum /= cum[-1]
        new_tau = np.interp(np.linspace(0.0, 1.0, N + 1), cum, mesh.tau)
        new_tau[0], new_tau[-1] = 0.0, 1.0
        return CollocationMesh(new_tau, m)

    def remesh(self, y: np.ndarray, mesh: CollocationMesh) -> np.ndarray:
        """Interpolate the orbit of y onto ``mesh``, switch to it, and make the interpolated
        orbit the phase reference; returns the new unknown vector."""
        y_new = _onto_mesh(y, self.mesh, mesh, self.n)
        self.set_mesh(mesh)
        self.set_reference(y_new)
        return y_new


    def transferred(self, v: np.ndarray, old_mesh: CollocationMesh) -> np.ndarray:
        """A vector (node values, then T and a) of ``old_mesh`` - a tangent - interpolated
        onto the current mesh as :meth:`remesh` does an orbit."""
        return _onto_mesh(v, old_mesh, self.mesh, self.n)


@numba.njit(cache=True)
def _is_unit_last(v: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Whether v is e_N: its last entry 1, every other 0 (``v[-1] == 1.0 and not
    v[:-1].any()``, without numpy's per-call cost)."""
    last = v.shape[0] - 1
    if not v[last] == 1.0:
        return False
    for i in range(last):
        if v[i] != 0.0:
            return False
    return True


@numba.njit(cache=True)
def _reference_derivative(U: np.ndarray, Lc: np.ndarray, Dc: np.ndarray, h: np.ndarray, N: int,
                          m: int, n: int) -> np.ndarray:  # pragma: no cover - compiled
    """du/dtau at the collocation points (N, m, n): ``colloc_interp``'s du/dsigma divided by
    the interval lengths h (its sums, node by node from 0.0, without the values u it also
    computes)."""
    out = np.empty((N, m, n))
    for j in range(N):
        for k in range(m):
            for c in range(n):
                sd = 0.0
                for i in range(m + 1):
                    sd += Dc[k, i] * U[j * m + i, c]
                out[j, k, c] = sd / h[j]
    return out


@numba.njit(cache=True)
def _reference_phase(U: np.ndarray, Lc: np.ndarray, Dc: np.ndarray, h: np.ndarray, N: int,
                     m: int, n: int, qw: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
    """:func:`_reference_derivative`, then :func:`._mesh.phase_row` of it (quadrature
    weights qw (N, m)), in one call: (reference derivative (N, m, n), wref, phase row)."""
    ref = _reference_derivative(U, Lc, Dc, h, N, m, n)
    wref, row = phase_row(qw, ref, Lc)
    return ref, wref, row


#: (no Sherman-Morrison correction in the compiled chord iteration)
_NO_CORRECTION = np.zeros(0)


def _agree(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether a and b are equal to 1e-13 of the largest |b| (both finite where b is)."""
    scale = float(np.max(np.abs(b))) if b.size else 0.0
    return bool(np.all(np.isfinite(a) == np.isfinite(b))) and bool(
        np.all(np.abs(np.nan_to_num(a - b)) <= 1e-13 * max(scale, 1e-300)))


def _onto_mesh(v: np.ndarray, old: CollocationMesh, new: CollocationMesh, n: int) -> np.ndarray:
    """The vector v (node values on ``old``, then T and a) with its node values interpolated
    onto the nodes of ``new`` (the last node set to the first: periodic)."""
    new_U = evaluate_piecewise(old, v[:-2].reshape(-1, n), new.nodes)
    new_U[-1] = new_U[0]
    return np.concatenate([new_U.ravel(), v[-2:]])


class CollocationJacobian:
    """The Jacobian of the collocation system, kept in blocks, with AUTO-style condensation.

    Rows: NTST NCOL n collocation equations, n periodicity equations, 1 phase equation.
    Columns: the node values, then (T, a).

    Parameters
    ----------
    C : ndarray (NTST, NCOL n, (NCOL + 1) n)
        Collocation blocks of each interval with respect to its nodes (left, interior, right).
    Cz : ndarray (NTST, NCOL n, 2)
        Collocation derivatives with respect to (T, a).
    phase : ndarray (n_nodes n,)
        Phase-condition row (no (T, a) dependence).

    Notes
    -----
    Solved by the compiled structured elimination of :mod:`._babd` (condensation of the
    interior nodes, then stable local elimination of the mesh points). The condensed interval
    equations Chat_L U_j + Chat_R U_(j+1) + Chat_z z give the transfer matrices
    -Chat_R^-1 Chat_L whose product is the monodromy matrix.

    The factorisation of [J; brow^T] is kept for the last border row ``brow``: a second
    :meth:`solve_bordered` with the same row (the tangent after a Newton step: the same
    matrix) costs only the forward and back substitutions, and :meth:`monodromy` reuses the
    condensed interval blocks. The blocks must not be changed after the first solve.

    Made by :meth:`arranged` (the branch of periodic orbits), the Jacobian holds its blocks
    in the column order of the condensation and factorises them in place: no copy of the
    blocks, and a new border row costs only the border rows' elimination (the factorised
    blocks are kept). ``C`` and ``Cz`` are then rebuilt from that array on request - before
    the first solve or monodromy matrix only; afterwards the blocks are factors, and asking
    for them is an error.
    """

    def __init__(self, C: np.ndarray | None, Cz: np.ndarray | None, phase: np.ndarray, n: int,
                 ntst: int, ncol: int):
        self._C, self._Cz, self.phase = C, Cz, phase
        self.n, self.N, self.m = n, ntst, ncol
        self.n_nodes = ntst * ncol + 1
        self.shape = (self.n_nodes * n + 1, self.n_nodes * n + 2)
        self._brow: np.ndarray | None = None
        self._fac: BABDFactors | None = None
        self._row_of: tuple[np.ndarray, np.ndarray] | None = None   # (t, w) of w t = _brow
        #: the array returned by the last solve with the kept factors for the right-hand
        #: side e_N (the tangent; scaled in place by the driver, not otherwise changed)
        self._unit_solution: np.ndarray | None = None
        #: the solution for e_N with the kept factors, computed with them and not yet
        #: handed out (:meth:`Discretisation._jacobian_bordered`)
        self._unit_z: np.ndarray | None = None
        self._condensed: np.ndarray | None = None
        self._mono: np.ndarray | None = None
        self._arranged: np.ndarray | None = None    # blocks in the condensation's order
        self._blocks: tuple | None = None           # ... factorised in place

    @classmethod
    def arranged(cls, A: np.ndarray, phase: np.ndarray, n: int, ntst: int,
                 ncol: int) -> "CollocationJacobian":
        """The Jacobian from blocks A (NTST, NCOL n, (NCOL + 1) n + 2) in the column order of
        the condensation (``collocation_system_arranged``), factorised in place when first
        solved."""
        CJ = cls(None, None, phase, n, ntst, ncol)
        CJ._arranged = A
        return CJ

    @property
    def C(self) -> np.ndarray:
        """Collocation blocks (NTST, NCOL n, (NCOL + 1) n): left, interior, right nodes."""
        if self._C is None:
            A = self._unfactorised()
            n, k = self.n, (self.m - 1) * self.n
            self._C = np.concatenate([A[:, :, k:k + n], A[:, :, :k], A[:, :, k + n:k + 2 * n]],
                                     axis=2)
        return self._C

    @property
    def Cz(self) -> np.ndarray:
        """Collocation derivatives with respect to (T, a), (NTST, NCOL n, 2)."""
        if self._Cz is None:
            k = (self.m - 1) * self.n
            self._Cz = self._unfactorised()[:, :, k + 2 * self.n:].copy()
        return self._Cz

    def _unfactorised(self) -> np.ndarray:
        if self._blocks is not None:
            raise RuntimeError("the collocation blocks were factorised in place (a Jacobian "
                               "made by CollocationJacobian.arranged): they are no longer "
                               "available; build the Jacobian with residual_jacobian(y)")
        return self._arranged

    def _factorised_blocks(self) -> tuple:
        """The blocks of an arranged Jacobian factorised in place (once)."""
        if self._blocks is None:
            self._blocks = factor_blocks(self._arranged, self.n, 1, 2)
        return self._blocks

    def monodromy(self) -> np.ndarray:
        """Product of the interval transfer matrices (from the kept factorisation, if any)."""
        if self._mono is None:
            self._mono = babd_factor_monodromy(self._condensed_blocks(), self.n)
        return self._mono.copy()

    def _condensed_blocks(self) -> np.ndarray:
        """The condensed interval blocks (from the kept factorisation, if any)."""
        if self._fac is not None:
            return self._fac.f[0]
        if self._arranged is not None:
            return self._factorised_blocks()[0]
        if self._condensed is None:
            self._condensed = babd_condense(np.ascontiguousarray(self.C), self.n)
        return self._condensed

    def transfer_matrices(self) -> np.ndarray:
        """The interval transfer matrices G_j (NTST, n, n), G_0 first: the factors of the
        monodromy matrix G_(NTST-1) ... G_0."""
        return transfer_matrices(self._condensed_blocks(), self.n)

    def factorise(self, brow: np.ndarray) -> BABDFactors:
        """The factorisation of [J; brow^T] (kept; refactorised only for a different row)."""
        brow = np.asarray(brow, dtype=float)
        if self._fac is None and self._arranged is not None and self.phase.dtype == float:
            # the blocks factorised in place, then the border rows, in two compiled calls
            R, Pz = periodic_coupling(self.n)
            phase, brow_c = np.ascontiguousarray(self.phase), np.ascontiguousarray(brow)
            if self._blocks is None:
                fac, S0, SN, Szz = factor_border_periodic(self._arranged, self.n, phase,
                                                          brow_c, R, Pz)
                self._blocks = blocks_of(fac, S0, SN, Szz)
            else:
                fac = border_periodic(self._blocks, phase, brow_c, R, Pz)
            self._fac = BABDFactors.of_factors(fac, R, Pz)
            self._brow = brow.copy()
            self._row_of = None
            self._unit_solution = None
            self._unit_z = None
        elif self._fac is None or not np.array_equal(brow, self._brow):
            n, N, m = self.n, self.N, self.m
            nu = self.n_nodes * n
            Brd = np.empty((2, 1, self.n_nodes, n))
            Bf = Brd.reshape(2, nu)
            Bf[0] = self.phase
            Bf[1] = brow[:nu]
            Bz = np.zeros((2, 2))
            Bz[1, 0] = brow[nu]
            Bz[1, 1] = brow[nu + 1]
            R, Pz = periodic_coupling(n)
            if self._arranged is not None:
                self._fac = BABDFactors(None, None, R, Pz, Brd, Bz,
                                        blocks=self._factorised_blocks())
            else:
                self._fac = BABDFactors(self.C, self.Cz.reshape(1, N, m * n, 2), R, Pz, Brd,
                                        Bz)
            self._brow = brow.copy()
            self._row_of = None
            self._unit_solution = None
            self._unit_z = None
        return self._fac

    def solve_bordered(self, brow: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve [J; brow^T] z = rhs (brow: an extra full row, e.g. the arclength row);
        rhs (size,) or (size, p)."""
        return self.factorise(brow).solve(rhs)

    def solve_weighted_row(self, t: np.ndarray, w: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve [J; (w t)^T] z = rhs; the kept factors are used without forming and comparing
        the row again when t and w are the very arrays of the last such solve (see
        :meth:`Discretisation.solve_bordered`)."""
        row = self._row_of
        if not (row is not None and row[0] is t and row[1] is w and self._fac is not None):
            self.factorise(w * t)
            self._row_of = (t, w)
        unit = rhs.ndim == 1 and _is_unit_last(rhs)
        if unit and self._unit_z is not None:
            out, self._unit_z = self._unit_z, None     # (solved with the factors, once)
        else:
            out = self._fac.solve(rhs)
        if unit:
            self._unit_solution = out
        return out

    def unit_solution_of(self, t: np.ndarray, w: np.ndarray) -> bool:
        """Whether the kept factors are those of [J; (w r)^T] for a row r other than t (and
        the very weights w) and t is the array of their solution for e_N, scaled (the
        tangent solved with them): then [J; (w t)^T] is solved with them and one
        Sherman-Morrison correction along t (:meth:`Discretisation.chord`)."""
        row = self._row_of
        return (row is not None and row[1] is w and row[0] is not t and self._fac is not None
                and self._unit_solution is t)

    def factors_weighted_row(self, t: np.ndarray, w: np.ndarray) -> BABDFactors:
        """The factorisation of [J; (w t)^T], kept as :meth:`solve_weighted_row` keeps it (a
        later solve with the very arrays t and w reuses it)."""
        row = self._row_of
        if not (row is not None and row[0] is t and row[1] is w and self._fac is not None):
            self.factorise(w * t)
            self._row_of = (t, w)
        return self._fac

    def solve_bordered_transpose(self, brow: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve [J; brow^T]^T z = rhs."""
        return self.factorise(brow).solve_transpose(rhs)

    def solve_bordered_once(self, brow: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """The one-pass elimination of :func:`._babd.babd_solve` (no factorisation kept; the
        previous implementation, for tests and benchmarks)."""
        return babd_solve(self.C, self.Cz, self.phase, np.ascontiguousarray(brow, dtype=float),
                          np.ascontiguousarray(rhs, dtype=float), self.n, self.N, self.m)

    def monodromy_once(self) -> np.ndarray:
        """The monodromy matrix by :func:`._babd.babd_monodromy` (previous implementation)."""
        return babd_monodromy(np.ascontiguousarray(self.C), self.n, self.N, self.m)

    def to_sparse(self) -> sps.csr_matrix:
        """The Jacobian as a sparse matrix (for tests and diagnostics)."""
        n, m, N = self.n, self.m, self.N
        nu = self.n_nodes * n
        A = sps.lil_matrix(self.shape)
        for j in range(N):
            r0 = j * m * n
            c0 = j * m * n
            A[r0:r0 + m * n, c0:c0 + (m + 1) * n] = self.C[j]
            A[r0:r0 + m * n, nu:nu + 2] = self.Cz[j]
        rp = N * m * n
        A[rp:rp + n, nu - n:nu] = np.eye(n)
        A[rp:rp + n, 0:n] = -np.eye(n)
        A[rp + n, :nu] = self.phase
        return A.tocsr()
