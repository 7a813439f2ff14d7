"""Freeplay of the torsion link: the deadzone law shared by both models.

The torsion link's restoring moment k_psi psi_s becomes k_psi s(psi_s), with

    s(x) = ((x - d) + sqrt((x - d)^2 + eps^2)) / 2 - ((-x - d) + sqrt((-x - d)^2 + eps^2)) / 2

d = ``Parameters.freeplay_psi`` (half-width of the free angle) and eps =
``Parameters.freeplay_smoothing`` (smoothing of its edges), both in degrees at the interface and
radians here. eps = 0 is the exact deadzone: s = 0 for |x| <= d, x - d sign(x) outside. The
damping c_psi is unchanged. The terms (a + sqrt(a^2 + eps^2)) / 2 are evaluated without
cancellation for a < 0 (as eps^2 / (2 (sqrt(a^2 + eps^2) - a)), the same number in exact
arithmetic). See docs/freeplay.md.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from continuation.errors import ParameterError

from .parameters import Parameters

__all__ = ["deadzone", "deadzone_derivative", "deadzone_energy", "deadzone_scalar",
           "spring_moment", "require_smooth_freeplay", "freeplay_edges"]


def _half(a: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    a = np.asarray(a, dtype=float)
    r = np.hypot(a, eps)
    pos = a >= 0.0
    q = np.where(pos, 1.0, r - a)
    rr = np.where(r == 0.0, 1.0, r)
    h = np.where(pos, 0.5 * (a + r), 0.5 * eps * eps / q)
    dh = np.where(r == 0.0, 0.5, np.where(pos, 0.5 * (1.0 + a / rr), 0.5 * eps * eps / (rr * q)))
    return h, dh


def deadzone(x: np.ndarray, d: float, eps: float) -> np.ndarray:
    """s(x) of the freeplay law [rad] for deflections x [rad], half-width d >= 0 and
    smoothing eps >= 0 [rad] (numpy; broadcasts over x)."""
    _check(d, eps)
    hp, _ = _half(np.asarray(x, dtype=float) - d, eps)
    hm, _ = _half(-np.asarray(x, dtype=float) - d, eps)
    return hp - hm


def deadzone_derivative(x: np.ndarray, d: float, eps: float) -> np.ndarray:
    """ds/dx of :func:`deadzone` (in [0, 1]; 1/2 at the kinks |x| = d of eps = 0)."""
    _check(d, eps)
    _, dp = _half(np.asarray(x, dtype=float) - d, eps)
    _, dm = _half(-np.asarray(x, dtype=float) - d, eps)
    return dp + dm


def _primitive(a: np.ndarray, eps: float) -> np.ndarray:
    """H(a) = integral of h from -inf: a^2/4 + (a sqrt(a^2 + eps^2) + eps^2 asinh(a/eps))/4
    (+ a constant that cancels in :func:`deadzone_energy`)."""
    a = np.asarray(a, dtype=float)
    if eps == 0.0:
        return 0.5 * np.maximum(a, 0.0) ** 2
    return 0.25 * (a * a + a * np.hypot(a, eps) + eps * eps * np.arcsinh(a / eps))


def deadzone_energy(x: np.ndarray, d: float, eps: float) -> np.ndarray:
    """The integral of s from 0 to x [rad^2]: the torsion spring's energy over k_psi."""
    _check(d, eps)
    x = np.asarray(x, dtype=float)
    return (_primitive(x - d, eps) - _primitive(-d, eps)
            + _primitive(-x - d, eps) - _primitive(-d, eps))


def spring_moment(psi_s: np.ndarray, params: Parameters) -> np.ndarray:
    """The torsion link's restoring moment k_psi s(psi_s) [N m] at deflection psi_s [rad]
    (k_psi psi_s exactly when the gear has no freeplay)."""
    if not params.has_freeplay:
        return params.k_psi * np.asarray(psi_s, dtype=float)
    return params.k_psi * deadzone(psi_s, params.freeplay_psi_rad,
                                   params.freeplay_smoothing_rad)


def freeplay_edges(params: Parameters) -> tuple[float, float]:
    """(d, eps) [rad] of ``params``."""
    return params.freeplay_psi_rad, params.freeplay_smoothing_rad


def require_smooth_freeplay(params: Parameters, what: str = "continuation") -> None:
    """Raise :class:`ParameterError` for the exact deadzone (d > 0, eps = 0): its restoring
    moment has kinks at |psi_s| = d, where the Jacobian jumps, and Newton's method and
    collocation need a smooth right-hand side."""
    if params.freeplay_psi > 0.0 and params.freeplay_smoothing == 0.0:
        raise ParameterError(
            f"Parameters.freeplay_smoothing = 0 deg with freeplay_psi = "
            f"{params.freeplay_psi:g} deg is the exact deadzone, whose spring moment has kinks "
            f"at |psi_s| = d; {what} needs a smooth right-hand side: give freeplay_smoothing "
            "> 0 deg (e.g. 0.1 d), or simulate the exact deadzone (event-located switching)")


def _check(d: float, eps: float) -> None:
    if not (np.isfinite(d) and d >= 0.0):
        raise ParameterError(f"freeplay half-width d = {d!r} rad must be finite and >= 0")
    if not (np.isfinite(eps) and eps >= 0.0):
        raise ParameterError(f"freeplay smoothing eps = {eps!r} rad must be finite and >= 0")


# ---------------------------------------------------------------- exact deadzone: events


_OPTS = dict(cache=True, fastmath=False, error_model="numpy")


@numba.njit(**_OPTS)
def _half_scalar(a: float, eps: float) -> tuple[float, float]:  # pragma: no cover - compiled
    """(a + sqrt(a^2 + eps^2)) / 2 and its derivative in a, without cancellation for a < 0."""
    r = math.hypot(a, eps)
    if r == 0.0:
        return 0.0, 0.5
    if a >= 0.0:
        return 0.5 * (a + r), 0.5 * (1.0 + a / r)
    q = r - a                      # > 0: |a| + r
    e2 = eps * eps
    return 0.5 * e2 / q, 0.5 * e2 / (r * q)


@numba.njit(**_OPTS)
def deadzone_scalar(x: float, d: float, eps: float) -> tuple[float, float]:  # pragma: no cover
    """s(x) = h(x - d) - h(-x - d), h(a) = (a + sqrt(a^2 + eps^2)) / 2, and ds/dx [rad, 1],
    compiled (for the models' kernels).

    For eps = 0, s is the exact deadzone (0 inside |x| <= d, x - d sign(x) outside; the
    derivative at |x| = d is taken as 1/2)."""
    hp, dhp = _half_scalar(x - d, eps)
    hm, dhm = _half_scalar(-x - d, eps)
    return hp - hm, dhp + dhm
