"""The vector model of section 2.3: attachment geometry, points and unit vectors.

Frames and conventions
----------------------
Global axes: X forward (direction of travel), Y to port, Z vertically up. The origin is the
in-plane pivot P_delta, L_delta above the axle on the strut axis. Rotations R(v, theta) are
right-handed rotations by theta [rad] about the unit vector v through the origin; all moment
arms are differences of points, so the choice of origin does not matter.

The strut axis at rest is ``u_psi0 = R(-e_Y, phi0) e_Z`` (raked back at the top by phi0). The
side-stay attachment line is ``u_beta`` (angles mu and rho, eq. in section 2.3). The in-plane
axis ``u_delta0`` is the normal of the side-stay plane spanned by ``u_psi0`` and ``u_beta``.
The angles p and m are the polar angles of ``u_beta`` in the strut frame (x', Y, z') with
z' = u_psi0, x' = R(-e_Y, phi0) e_X, so that ``u_beta = (-cos p sin m, -cos p cos m, -sin p)``
in that frame: the same formula as in the global frame with (rho, mu) -> (p, m). Without rake
p = rho and m = mu, as the paper states. See docs/model.md for the evidence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from continuation import ParameterError

from .parameters import Parameters

__all__ = ["Geometry", "rotation_matrix", "rotate", "Configuration", "P_MAX_DEG"]

#: Largest |p| accepted [deg]: at |p| = 90 deg the beta axis lies along the strut and the
#: beta equation (2.3) degenerates (its inertia I_beta cos^2 p vanishes).
P_MAX_DEG = 80.0

E_X = np.array([1.0, 0.0, 0.0])
E_Y = np.array([0.0, 1.0, 0.0])
E_Z = np.array([0.0, 0.0, 1.0])


def rotation_matrix(axis: np.ndarray, theta: float) -> np.ndarray:
    """Rotation matrix of a right-handed rotation by ``theta`` [rad] about unit ``axis``."""
    v = np.asarray(axis, dtype=float)
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    c, s = math.cos(theta), math.sin(theta)
    return c * np.eye(3) + s * K + (1.0 - c) * np.outer(v, v)


def rotate(axis: np.ndarray, theta: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Rotate vectors ``x`` (shape (..., 3)) by angles ``theta`` (shape (...)) about ``axis``.

    Rodrigues' formula, vectorised over the leading dimensions (compiled: the numpy form cost
    60 ns a vector, most of a branch's post-processing).
    """
    v = np.ascontiguousarray(axis, dtype=float)
    th = np.asarray(theta, dtype=float)
    x = np.asarray(x, dtype=float)
    shape = np.broadcast_shapes(th.shape, x.shape[:-1])
    th_f = np.ascontiguousarray(np.broadcast_to(th, shape)).ravel()
    x_f = np.ascontiguousarray(np.broadcast_to(x, shape + (3,))).reshape(-1, 3)
    return _rodrigues(v, th_f, x_f).reshape(shape + (3,))


@numba.njit(cache=True)
def _rodrigues(v: np.ndarray, th: np.ndarray, x: np.ndarray) -> np.ndarray:  # pragma: no cover
    """x c + (v x x) s + v (v . x) (1 - c) for each row of x (P, 3) and angle th (P,)."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        _rotate3(v, th[i], x[i], out[i])
    return out


@numba.njit(cache=True)
def _deflections(q0: np.ndarray, qb: np.ndarray, ud: np.ndarray, ub: np.ndarray,
                 nin: np.ndarray, delta: np.ndarray, beta: np.ndarray,
                 origin: bool) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
    """:meth:`Geometry.deflections` of P states (delta, beta each (P,)): P_0 by the two
    rotations of :meth:`Geometry.strut_bottom`, its displacement resolved along n_inplane
    and u_delta0."""
    P = delta.shape[0]
    d_out = np.empty(P)
    b_out = np.empty(P)
    x = np.empty(3)
    r = np.empty(3)
    for i in range(P):
        _rotate3(ud, delta[i], q0, x)
        if not origin:
            for c in range(3):
                x[c] -= qb[c]
        _rotate3(ub, beta[i], x, r)
        if not origin:
            for c in range(3):
                r[c] += qb[c]
        d0 = r[0] - q0[0]
        d1 = r[1] - q0[1]
        d2 = r[2] - q0[2]
        d_out[i] = d0 * nin[0] + d1 * nin[1] + d2 * nin[2]
        b_out[i] = d0 * ud[0] + d1 * ud[1] + d2 * ud[2]
    return d_out, b_out


@numba.njit(cache=True)
def _rotate3(v: np.ndarray, th: float, x: np.ndarray,
             out: np.ndarray) -> None:  # pragma: no cover - compiled
    """out = x rotated by th about the unit vector v (Rodrigues' formula)."""
    c = math.cos(th)
    s = math.sin(th)
    x0, x1, x2 = x[0], x[1], x[2]
    d = (v[0] * x0 + v[1] * x1 + v[2] * x2) * (1.0 - c)
    out[0] = x0 * c + (v[1] * x2 - v[2] * x1) * s + v[0] * d
    out[1] = x1 * c + (v[2] * x0 - v[0] * x2) * s + v[1] * d
    out[2] = x2 * c + (v[0] * x1 - v[1] * x0) * s + v[2] * d


@dataclass(frozen=True)
class Configuration:
    """Points [m] and unit vectors of the gear in one state (section 2.3, Fig. 5)."""

    P_delta: np.ndarray
    P_beta: np.ndarray
    P_0: np.ndarray
    P_L: np.ndarray
    P_R: np.ndarray
    P_LC: np.ndarray
    P_RC: np.ndarray
    P_LCF: np.ndarray
    P_RCF: np.ndarray
    P_C: np.ndarray
    u_psi: np.ndarray
    u_delta: np.ndarray
    u_beta: np.ndarray
    u_a: np.ndarray
    u_lambda: np.ndarray
    u_f: np.ndarray
    u_r: np.ndarray


@dataclass(frozen=True)
class Geometry:
    """Static geometry of the gear derived from :class:`Parameters`.

    Attributes
    ----------
    u_psi0, u_beta, u_delta0 : ndarray (3,)
        Unit vectors of the strut (psi) axis, the side-stay attachment (beta) axis and the
        in-plane (delta) axis at rest, global frame.
    p, m : float
        Angles of ``u_beta`` relative to the strut [rad]; p = rho, m = mu without rake.
    q_beta, q_0, q_L, q_R : ndarray (3,)
        The undeflected points P_beta (top of strut), P_0 (strut bottom), P_L and P_R (wheel
        centres), i.e. ``R(-e_Y, phi0)`` applied to (0, 0, L_beta - L_delta), (0, 0, -L_delta)
        and (-e, +-a, -L_delta) [m].
    """

    params: Parameters
    u_psi0: np.ndarray
    u_beta: np.ndarray
    u_delta0: np.ndarray
    p: float
    m: float
    q_beta: np.ndarray
    q_0: np.ndarray
    q_L: np.ndarray
    q_R: np.ndarray

    @classmethod
    def from_parameters(cls, params: Parameters) -> "Geometry":
        """Derive the geometry; raises :class:`ParameterError` if the beta axis is (nearly)
        parallel to the strut (|p| > 80 deg)."""
        mu, rho, phi0 = params.mu_rad, params.rho_rad, params.phi0_rad
        R_phi = rotation_matrix(-E_Y, phi0)
        u_psi0 = R_phi @ E_Z
        x_strut = R_phi @ E_X
        u_beta = np.array([-math.cos(rho) * math.sin(mu), -math.cos(rho) * math.cos(mu),
                           -math.sin(rho)])
        sin_p = -float(u_beta @ u_psi0)
        p = math.asin(max(-1.0, min(1.0, sin_p)))
        if abs(math.degrees(p)) > P_MAX_DEG:
            raise ParameterError(
                f"the side-stay angles mu = {params.mu:g} deg, rho = {params.rho:g} deg and "
                f"rake phi0 = {params.phi0:g} deg give p = {math.degrees(p):.1f} deg; |p| must "
                f"be <= {P_MAX_DEG:g} deg (the beta axis must not lie along the strut)")
        m = math.atan2(-float(u_beta @ x_strut), -float(u_beta @ E_Y))
        u_delta0 = np.array([math.cos(m) * math.cos(phi0), -math.sin(m),
                             math.cos(m) * math.sin(phi0)])
        q_beta = R_phi @ np.array([0.0, 0.0, params.L_beta - params.L_delta])
        q_0 = R_phi @ np.array([0.0, 0.0, -params.L_delta])
        q_L = R_phi @ np.array([-params.e, params.a, -params.L_delta])
        q_R = R_phi @ np.array([-params.e, -params.a, -params.L_delta])
        return cls(params, u_psi0, u_beta, u_delta0, p, m, q_beta, q_0, q_L, q_R)

    # ------------------------------------------------------------------ derived vectors
    @property
    def sin_p(self) -> float:
        """sin p: coupling of beta into the torsion spring, eqs. (2.1) and (2.3)."""
        return math.sin(self.p)

    @property
    def n_inplane(self) -> np.ndarray:
        """Unit vector of the in-plane (delta) motion of the strut bottom: u_psi0 x u_delta0."""
        return np.cross(self.u_psi0, self.u_delta0)

    @property
    def psi_s_factor(self) -> float:
        """Coefficient of beta in psi_s: sin p for ``psi_s = 'twist'``, 0 for ``'torsion'``."""
        return self.sin_p if self.params.psi_s == "twist" else 0.0

    def psi_s(self, psi: np.ndarray, beta: np.ndarray) -> np.ndarray:
        """Angle of the wheel rotation about the strut axis [rad] (docs/model.md, reading 2).

        ``psi_s = 'twist'`` (default): psi + beta sin p, the twist of the lower strut relative
        to the upper strut (the deflection of the torsion spring); ``'torsion'``: psi as
        printed.
        """
        return np.asarray(psi) + np.asarray(beta) * self.psi_s_factor

    def strut_bottom(self, delta: np.ndarray, beta: np.ndarray) -> np.ndarray:
        """Position of the strut bottom P_0 [m], shape (..., 3), for the deflections.

        ``beta_pivot = 'P_beta'`` (default): the airframe holds the top of the strut P_beta, so
        beta rotates about the line through P_beta; delta rotates about P_delta, which moves
        with beta: ``P_0 = q_beta + R(u_beta, beta) (R(u_delta0, delta) q_0 - q_beta)``.
        ``'origin'``: the printed ``P_0 = R(u_beta, beta) R(u_delta0, delta) q_0``, beta about
        the line through the origin P_delta. (The two differ by a translation of the whole gear,
        which the equations of motion do not see: they use differences of points only.)
        """
        delta = np.asarray(delta, dtype=float)
        q = np.broadcast_to(self.q_0, delta.shape + (3,))
        if self.params.beta_pivot == "origin":
            return rotate(self.u_beta, beta, rotate(self.u_delta0, delta, q))
        rel = rotate(self.u_delta0, delta, q) - self.q_beta
        return self.q_beta + rotate(self.u_beta, beta, rel)

    def deflections(self, delta: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Deflections (delta~, beta~) of the strut bottom P_0 [m].

        The displacement of P_0 from its undeflected position (:meth:`strut_bottom`, with the
        pivot of ``params.beta_pivot``) is resolved along the in-plane direction ``n_inplane``
        (delta~) and the side-stay-plane normal ``u_delta0`` (beta~). For small angles
        delta~ = L_delta delta, and beta~ = L_beta cos p beta ('P_beta') or L_delta cos p beta
        ('origin').
        """
        delta = np.asarray(delta, dtype=float)
        beta = np.asarray(beta, dtype=float)
        if delta.ndim == 1 and beta.shape == delta.shape:
            # one compiled pass for a series of states (the strut_bottom arithmetic)
            return _deflections(self.q_0, self.q_beta, self.u_delta0, self.u_beta,
                                self.n_inplane, np.ascontiguousarray(delta),
                                np.ascontiguousarray(beta), self.params.beta_pivot == "origin")
        dP = self.strut_bottom(delta, beta) - self.q_0
        return dP @ self.n_inplane, dP @ self.u_delta0

    def configuration(self, psi: float, delta: float, beta: float) -> Configuration:
        """All points and unit vectors of section 2.3 in the state (psi, delta, beta) [rad]."""
        prm = self.params
        R_b = rotation_matrix(self.u_beta, beta)
        R_bd = R_b @ rotation_matrix(self.u_delta0, delta)
        R_bdp = R_bd @ rotation_matrix(self.u_psi0, float(self.psi_s(psi, beta)))
        P_beta = R_b @ self.q_beta
        P_0 = R_bd @ self.q_0
        P_L = R_bdp @ self.q_L
        P_R = R_bdp @ self.q_R
        u_psi = R_bd @ self.u_psi0
        u_delta = R_b @ self.u_delta0
        u_a = R_bdp @ E_Y
        nh = math.hypot(u_a[0], u_a[1])
        u_lambda = np.array([u_a[0], u_a[1], 0.0]) / nh
        u_f = np.array([u_a[1], -u_a[0], 0.0]) / nh
        u_r = rotation_matrix(u_f, -math.pi / 2) @ u_a
        P_LC = P_L + prm.r * u_r
        P_RC = P_R + prm.r * u_r
        return Configuration(
            P_delta=np.zeros(3), P_beta=P_beta, P_0=P_0, P_L=P_L, P_R=P_R, P_LC=P_LC,
            P_RC=P_RC, P_LCF=P_LC + 0.5 * prm.h * u_f, P_RCF=P_RC + 0.5 * prm.h * u_f,
            P_C=0.5 * (P_LC + P_RC), u_psi=u_psi, u_delta=u_delta, u_beta=self.u_beta.copy(),
            u_a=u_a, u_lambda=u_lambda, u_f=u_f, u_r=u_r)
