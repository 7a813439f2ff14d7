"""Constitutive laws of the tyre: von Schlippe slip angle, lateral force (2.5) and
self-aligning moment (2.6).

These functions are shared with the multibody model (they are material laws, not geometry).
They accept numpy arrays and broadcast.
"""

from __future__ import annotations

import numpy as np

from gear.parameters import Parameters

__all__ = ["slip_angle", "lateral_force", "aligning_moment", "MAGIC_B", "MAGIC_C"]

#: Shape factors of the lateral-force law (2.5): F = k_lambda atan(B tan a) cos(C atan(B tan a)) Fz
MAGIC_B = 7.0
MAGIC_C = 0.95


def slip_angle(lam: np.ndarray, params: Parameters) -> np.ndarray:
    """Slip angle alpha = atan(lambda / L) of the contact region [rad].

    Parameters
    ----------
    lam : array_like
        Lateral tyre deflection lambda [m] (positive along u_lambda, i.e. to port for a wheel
        heading straight).
    params : Parameters
        Uses the relaxation length ``L`` [m].
    """
    return np.arctan(np.asarray(lam, dtype=float) / params.L)


def lateral_force(lam: np.ndarray, Fz: float | np.ndarray, params: Parameters) -> np.ndarray:
    """Combined lateral force F_klambda of both tyres, eq. (2.5) [N].

    ``k_lambda atan(7 tan alpha) cos(0.95 atan(7 tan alpha)) Fz`` with tan alpha = lambda / L.
    It acts along u_lambda at the contact centre P_C (positive lambda gives a positive force).
    """
    g = np.arctan(MAGIC_B * np.asarray(lam, dtype=float) / params.L)
    return params.k_lambda * g * np.cos(MAGIC_C * g) * np.asarray(Fz, dtype=float)


def aligning_moment(lam: np.ndarray, Fz: float | np.ndarray, params: Parameters) -> np.ndarray:
    """Self-aligning moment M_kalpha of eq. (2.6) [N m].

    ``k_alpha alpha_m / pi sin(pi alpha / alpha_m) Fz`` for |alpha| <= alpha_m, else 0. It acts
    about e_Z and is subtracted in the torsional moment (2.7), so it turns the wheels back.
    """
    alpha = slip_angle(lam, params)
    m = params.k_alpha * params.alpha_m / np.pi * np.sin(np.pi * alpha / params.alpha_m)
    return np.where(np.abs(alpha) <= params.alpha_m, m, 0.0) * np.asarray(Fz, dtype=float)
