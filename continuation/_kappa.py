"""The Hopf-curve system in kappa = omega^2 (MatCont's), regular through Bogdanov-Takens points.

Unknowns z = (x (n), kappa, v (n), a, b); equations (2n + 2)

    f(x; a, b) = 0,   (A^2 + kappa I) v = 0,   c1^T v = 1,   c2^T v = 0,     A = f_x(x; a, b).

Where kappa = omega^2 > 0, the null space of A^2 + kappa I is the real invariant plane of the
pair +-i omega; where kappa = -s^2 < 0 it is spanned by the eigenvectors of the real pair +-s
(a neutral saddle); at kappa = 0 it is the generalised null space of A, two-dimensional at a
Bogdanov-Takens point, where the system stays regular (the system in omega does not: there
the Hopf curve meets the fold curve at a branch point). c1, c2 are an orthonormal basis of
that null space at the last accepted point (c1 along v), reset after every step.

Derivatives: f_x exactly from the problem; the derivatives of f_x along states and
parameters by central differences (steps 1e-6 relative), as for the system in omega.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .equilibria import _central_differences, first_lyapunov_coefficient, match_eigenvalues

__all__ = ["KappaSystem", "critical_pair", "null_plane"]


def critical_pair(ev: np.ndarray, kappa: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the two eigenvalues s with s^2 nearest -kappa (the critical pair: +-i omega
    for kappa = omega^2 > 0, +-s for kappa = -s^2 < 0) and of the others."""
    score = np.abs(ev * ev + kappa)
    order = np.argsort(score, kind="stable")
    crit = np.sort(order[:2])
    others = np.array([k for k in range(ev.size) if k not in crit], dtype=int)
    return crit, others


def null_plane(B: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An orthonormal basis (u1, u2) of the two-dimensional near-null space of B (its right
    singular vectors of the two smallest singular values), u1 along the projection of v."""
    _, _, Vt = np.linalg.svd(B)
    U = Vt[-2:].T
    u1 = U @ (U.T @ v)
    u1 = u1 / np.linalg.norm(u1)
    r = U - np.outer(u1, u1 @ U)
    k = int(np.argmax(np.linalg.norm(r, axis=0)))
    u2 = r[:, k] / np.linalg.norm(r[:, k])
    return u1, u2


@dataclass
class KappaSystem:
    """The system above for ``problem`` at the parameter vector ``p`` with free parameters
    ``ia``, ``ib`` (indices); ``c1``, ``c2`` the current normalisation."""

    problem: object
    p: np.ndarray
    ia: int
    ib: int
    c1: np.ndarray
    c2: np.ndarray

    @property
    def n(self) -> int:
        return self.problem.n

    @property
    def size(self) -> int:
        """Number of unknowns (2n + 3)."""
        return 2 * self.n + 3

    def unpack(self, z: np.ndarray):
        """(x, kappa, v, q) of z, q the full parameter vector."""
        n = self.n
        q = self.p.copy()
        q[self.ia], q[self.ib] = z[-2], z[-1]
        return z[:n], float(z[n]), z[n + 1:2 * n + 1], q

    def pack(self, x: np.ndarray, kappa: float, v: np.ndarray, a: float, b: float
             ) -> np.ndarray:
        return np.concatenate([x, [kappa], v, [a, b]])

    def residual_jacobian(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """G (2n + 2,) and its Jacobian (2n + 2, 2n + 3) at z."""
        problem, n = self.problem, self.n
        x, kappa, v, q = self.unpack(z)
        problem.check_parameters(q)
        F, Jb = problem.f_fx(x[None, :], q)
        A = Jb[0]
        Av = A @ v
        G = np.concatenate([F[0], A @ Av + kappa * v, [self.c1 @ v - 1.0, self.c2 @ v]])
        N = self.size
        M = np.zeros((2 * n + 2, N))
        M[:n, :n] = A
        hx = 1e-6 * max(1e-3, float(np.max(np.abs(x))))
        eye = np.eye(n)
        dJx = _central_differences(
            problem.fx(np.concatenate([x + hx * eye, x - hx * eye]), q), hx)
        for k in range(n):
            # d/dx_k of A^2 v = A_k (A v) + A (A_k v)
            M[n:2 * n, k] = dJx[k] @ Av + A @ (dJx[k] @ v)
        M[n:2 * n, n] = v
        M[n:2 * n, n + 1:2 * n + 1] = A @ A + kappa * eye
        M[2 * n, n + 1:2 * n + 1] = self.c1
        M[2 * n + 1, n + 1:2 * n + 1] = self.c2
        for col, ip in ((N - 2, self.ia), (N - 1, self.ib)):
            M[:n, col] = problem.fp(x[None, :], q, ip)[0]
            h = 1e-6 * max(1.0, abs(q[ip]))
            qp, qm = q.copy(), q.copy()
            qp[ip] += h
            qm[ip] -= h
            dJp = (problem.fx(x[None, :], qp)[0] - problem.fx(x[None, :], qm)[0]) / (2 * h)
            M[n:2 * n, col] = dJp @ Av + A @ (dJp @ v)
        return G, M

    def renormalise(self, z: np.ndarray, A: np.ndarray) -> np.ndarray:
        """z with v scaled to unit length and (c1, c2) reset to an orthonormal basis of the
        null plane of A^2 + kappa I, c1 = v (so z satisfies the new normalisation)."""
        n = self.n
        x, kappa, v, q = self.unpack(z)
        u1, u2 = null_plane(A @ A + kappa * np.eye(n), v)
        if u1 @ v < 0:
            u1 = -u1
        self.c1, self.c2 = u1, u2
        z = z.copy()
        z[n + 1:2 * n + 1] = v / np.linalg.norm(v)
        return z

    def point_tests(self, z: np.ndarray, A: np.ndarray, ref_ev: np.ndarray | None
                    ) -> tuple[np.ndarray, dict]:
        """Test functions (DH, BT, HH x n, ZH) at z and the per-point data (eigenvalues
        matched to ``ref_ev``, l1).

        BT is kappa; ZH the real part of the product of the eigenvalues other than the
        critical pair; HH Re s of the other complex pairs (per slot); DH l1. Where kappa <= 0
        (the neutral-saddle part and BT itself) DH, HH and ZH are nan: none of them exists
        there.
        """
        n = self.n
        x, kappa, v, q = self.unpack(z)
        ev = np.linalg.eigvals(A)
        if ref_ev is not None and ref_ev.size == ev.size:
            ev = match_eigenvalues(ref_ev, ev)
        crit, others = critical_pair(ev, kappa)
        hh = np.full(n, np.nan)
        zh = math.nan
        l1 = math.nan
        if kappa > 0:
            for k in others:
                s = ev[k]
                if s.imag > 1e-7 * max(1.0, abs(s)):
                    hh[k] = s.real
            zh = float(np.prod(ev[others]).real) if others.size else math.nan
            om = math.sqrt(kappa)
            if om > 1e-9:
                qv = A @ v + 1j * om * v         # A qv = i om qv for v in the plane
                qv = qv / np.linalg.norm(qv)
                try:
                    l1 = first_lyapunov_coefficient(self.problem, x, q, om, qv)
                except np.linalg.LinAlgError:
                    l1 = math.nan
        vals = np.concatenate([[l1, kappa], hh, [zh]])
        return vals, {"ev": ev, "l1": l1}

    def test_names(self) -> tuple[str, ...]:
        return ("DH", "BT") + ("HH",) * self.n + ("ZH",)

    def polish(self, z: np.ndarray, extra, grad=None, tol: float = 1e-12,
               max_iter: int = 12) -> tuple[np.ndarray, bool]:
        """Newton's method on the curve system with one more equation ``extra(z) = 0`` (a
        square system: kappa = 0 at BT, the ZH test at ZH); ``grad(z)`` its gradient (central
        differences by default). Returns (z, converged)."""
        return polish_with_test(self.residual_jacobian, z, extra, grad, tol, max_iter)


def _fd_gradient(fun, z: np.ndarray) -> np.ndarray:
    """Central-difference gradient of the scalar fun at z (steps 1e-6 relative)."""
    g = np.empty(z.size)
    for k in range(z.size):
        h = 1e-6 * max(1.0, abs(z[k]))
        zp, zm = z.copy(), z.copy()
        zp[k] += h
        zm[k] -= h
        g[k] = (fun(zp) - fun(zm)) / (2 * h)
    return g


def polish_with_test(residual_jacobian, z: np.ndarray, extra, grad=None, tol: float = 1e-12,
                     max_iter: int = 12) -> tuple[np.ndarray, bool]:
    """Newton's method on a curve's defining system ``residual_jacobian(z) -> (G (m,), M
    (m, m + 1))`` with one more equation ``extra(z) = 0`` (a codimension-two test), its
    gradient ``grad(z)`` or central differences. Converged when the step is below ``tol`` of
    the iterate and the curve system's residual below 1e-8. Returns (z, converged)."""
    z = np.array(z, float)
    for _ in range(max_iter):
        try:
            G, M = residual_jacobian(z)
            g = float(extra(z))
            row = grad(z) if grad is not None else _fd_gradient(extra, z)
            dz = np.linalg.solve(np.vstack([M, row]), -np.append(G, g))
        except (np.linalg.LinAlgError, ValueError):
            return z, False
        if not np.all(np.isfinite(dz)):
            return z, False
        z = z + dz
        if np.max(np.abs(dz)) < tol * (1.0 + np.max(np.abs(z))):
            G, _ = residual_jacobian(z)
            return z, bool(np.max(np.abs(G)) < 1e-8)
    return z, False
