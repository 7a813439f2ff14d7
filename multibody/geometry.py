"""Attachment geometry of the gear for the multibody model: joint axes, points and frames.

Everything here is derived from the physical description of the gear (section 2 of the paper,
Fig. 1-3 and 5), not from the reduced model's equations:

* global axes X forward, Y to port, Z up; origin at the in-plane pivot P_delta on the strut
  axis, L_delta above the axle;
* the strut axis at rest is the vertical raked back by phi0, ``u_psi0 = R(-e_Y, phi0) e_Z``;
  the *strut frame* (x_s, y_s, z_s) = R(-e_Y, phi0) (e_X, e_Y, e_Z) has z_s along the strut;
* the side-stay attachment line (the beta hinge) has direction
  ``u_beta = (-cos rho sin mu, -cos rho cos mu, -sin rho)`` and passes through the top of the
  strut ``P_beta = L_beta - L_delta`` up the strut axis;
* the in-plane (delta) hinge passes through P_delta along the normal of the side-stay plane,
  ``u_delta0 = (u_psi0 x u_beta) / |u_psi0 x u_beta|``;
* the torsion (psi) joint turns the wheel assembly about the strut axis; the axle centre sits
  at (-e, 0, -L_delta) in the strut frame (caster e behind the axis) and the wheel centres at
  (-e, +-a, -L_delta).

Each joint of the Exudyn kinematic tree is a ``RevoluteZ`` joint, so every link frame is built
with its local z axis along its hinge. Angles enter in radians (``Parameters.mu_rad`` etc.).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gear.parameters import Parameters
from continuation.errors import ParameterError

__all__ = ["P_LIMIT_DEG", "GearGeometry", "rot", "unit"]

#: Largest accepted |p| [deg], p = asin(-u_beta . u_psi0): at 90 deg the beta hinge would lie
#: along the strut and beta and psi would be the same motion.
P_LIMIT_DEG = 80.0

E_X = np.array([1.0, 0.0, 0.0])
E_Y = np.array([0.0, 1.0, 0.0])
E_Z = np.array([0.0, 0.0, 1.0])


def unit(v: np.ndarray) -> np.ndarray:
    """``v / |v|`` (raises ``ValueError`` for a zero vector)."""
    n = float(np.linalg.norm(v))
    if n == 0.0:
        raise ValueError("zero vector has no direction")
    return np.asarray(v, dtype=float) / n


def rot(axis: np.ndarray, angle: float) -> np.ndarray:
    """Right-handed rotation matrix by ``angle`` [rad] about the unit vector ``axis``."""
    k = unit(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _frame_with_z(z: np.ndarray, x_hint: np.ndarray) -> np.ndarray:
    """Orthonormal right-handed frame (columns x, y, z) with z along ``z`` and x as close to
    ``x_hint`` as possible."""
    z = unit(z)
    x = x_hint - (x_hint @ z) * z
    if np.linalg.norm(x) < 1e-9:
        x = E_X - (E_X @ z) * z
    x = unit(x)
    return np.column_stack([x, np.cross(z, x), z])


@dataclass(frozen=True)
class GearGeometry:
    """Static geometry of the gear in the global frame [m, rad].

    Attributes
    ----------
    u_psi0, u_beta, u_delta0 : ndarray (3,)
        Unit vectors of the strut (torsion) axis, the side-stay hinge and the in-plane hinge,
        undeflected.
    sin_p : float
        ``-u_beta . u_psi0``: the component of the side-stay hinge along the strut. A beta
        rotation turns the strut bottom about the strut axis by ``beta sin_p``, so the twist of
        the wheels differs from the relative twist in the torsion joint.
    P_beta : ndarray (3,)
        Top of the strut, on the side-stay hinge [m].
    strut_frame : ndarray (3, 3)
        Columns x_s, y_s, z_s: forward along the raked strut normal, lateral (= e_Y), along
        the strut.
    axle_centre_local, wheel_left_local, wheel_right_local : ndarray (3,)
        Axle and wheel centres in the strut frame [m].
    frames : tuple of 5 ndarray (3, 3)
        Rest orientation (columns = local axes in global coordinates) of the five link
        frames: upper strut (z = u_beta), lower strut (z = u_delta0), wheel assembly (the strut
        frame, z = u_psi0), left and right wheel (z = axle).
    origins : tuple of 5 ndarray (3,)
        Rest position of the five joint origins [m].
    """

    params: Parameters
    u_psi0: np.ndarray
    u_beta: np.ndarray
    u_delta0: np.ndarray
    sin_p: float
    P_beta: np.ndarray
    strut_frame: np.ndarray
    axle_centre_local: np.ndarray
    wheel_left_local: np.ndarray
    wheel_right_local: np.ndarray
    frames: tuple[np.ndarray, ...]
    origins: tuple[np.ndarray, ...]

    @classmethod
    def from_parameters(cls, params: Parameters) -> GearGeometry:
        """Derive the geometry from Table 1 parameters.

        Raises
        ------
        ParameterError
            If the side-stay hinge is (nearly) parallel to the strut: |p| > 80 deg, naming
            mu, rho and phi0.
        """
        mu, rho, phi0 = params.mu_rad, params.rho_rad, params.phi0_rad
        S = rot(-E_Y, phi0)
        u_psi0 = S @ E_Z
        u_beta = np.array([-math.cos(rho) * math.sin(mu), -math.cos(rho) * math.cos(mu),
                           -math.sin(rho)])
        sin_p = -float(u_beta @ u_psi0)
        if abs(sin_p) > math.sin(math.radians(P_LIMIT_DEG)):
            raise ParameterError(
                f"mu = {params.mu:g} deg, rho = {params.rho:g} deg, phi0 = {params.phi0:g} deg "
                f"put the side-stay hinge at p = {math.degrees(math.asin(sin_p)):.1f} deg to the "
                f"strut normal; |p| must be <= {P_LIMIT_DEG:g} deg")
        u_delta0 = unit(np.cross(u_psi0, u_beta))
        P_beta = (params.L_beta - params.L_delta) * u_psi0
        F_upper = _frame_with_z(u_beta, u_psi0)
        F_lower = _frame_with_z(u_delta0, u_psi0)
        F_strut = S.copy()
        # wheel frames: z along the axle (y_s), x along x_s, y = z x x = -z_s
        F_wheel = np.column_stack([S[:, 0], -S[:, 2], S[:, 1]])
        axle = np.array([-params.e, 0.0, -params.L_delta])
        wl = np.array([-params.e, params.a, -params.L_delta])
        wr = np.array([-params.e, -params.a, -params.L_delta])
        origins = (P_beta, np.zeros(3), np.zeros(3), S @ wl, S @ wr)
        return cls(params=params, u_psi0=u_psi0, u_beta=u_beta, u_delta0=u_delta0,
                   sin_p=sin_p, P_beta=P_beta, strut_frame=F_strut, axle_centre_local=axle,
                   wheel_left_local=wl, wheel_right_local=wr,
                   frames=(F_upper, F_lower, F_strut, F_wheel, F_wheel.copy()),
                   origins=origins)

    @property
    def cos2_p(self) -> float:
        """cos^2 p = 1 - sin^2 p."""
        return 1.0 - self.sin_p ** 2

    def joint_transformations(self) -> list[np.ndarray]:
        """Exudyn ``jointTransformations``: each link's rest frame in its parent's frame."""
        F = self.frames
        return [F[0], F[0].T @ F[1], F[1].T @ F[2], F[2].T @ F[3], F[2].T @ F[4]]

    def joint_offsets(self) -> list[np.ndarray]:
        """Exudyn ``jointOffsets``: each joint origin relative to its parent's origin, in the
        parent's frame [m]."""
        F, O = self.frames, self.origins
        return [O[0], F[0].T @ (O[1] - O[0]), F[1].T @ (O[2] - O[1]),
                F[2].T @ (O[3] - O[2]), F[2].T @ (O[4] - O[2])]

    def to_reduced(self) -> np.ndarray:
        """Matrix C with (psi, delta, beta) = C (q_beta, q_delta, q_psi_s).

        The joint coordinates of the tree are the hinge angles beta, delta and the relative
        twist psi_s of the wheel assembly in the torsion joint. The reduced model's psi is the
        twist of the wheel assembly itself, which the beta hinge also turns by beta sin p:
        psi = psi_s - beta sin p.
        """
        return np.array([[-self.sin_p, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])

    def from_reduced(self) -> np.ndarray:
        """Inverse of :meth:`to_reduced`: (q_beta, q_delta, q_psi_s) from (psi, delta, beta)."""
        return np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, self.sin_p]])
