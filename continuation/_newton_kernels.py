"""The vector steps of palc's Newton and Newton-chord iterations, compiled: the right-hand
side of the bordered system and the update of the iterate with its two sizes.

They live apart from palc.py so that compiled code elsewhere (a problem's one-call Newton
iteration, :meth:`reduced_model.problem.MLGProblem.equilibrium_evaluator`) compiles in the
very same arithmetic, and numba's cache of those callers can watch this file alone.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["chord_rhs", "chord_update"]


@numba.njit(cache=True)
def chord_rhs(F: np.ndarray, w: np.ndarray, t: np.ndarray, y: np.ndarray, y_prev: np.ndarray,
              ds: float, rhs: np.ndarray) -> bool:  # pragma: no cover - compiled
    """rhs = (-F, ds - (w t) . (y - y_prev)), w the arclength weights and t the border's
    tangent; False if F is not finite."""
    n = F.shape[0]
    ok = True
    for i in range(n):
        v = F[i]
        if not np.isfinite(v):
            ok = False
        rhs[i] = -v
    s = 0.0
    for i in range(y.shape[0]):
        s += (w[i] * t[i]) * (y[i] - y_prev[i])
    rhs[n] = ds - s
    return ok


@numba.njit(cache=True)
def chord_update(y: np.ndarray, dy: np.ndarray,
                 w: np.ndarray) -> tuple[float, float]:  # pragma: no cover - compiled
    """y += dy in place; returns (max |dy| sqrt(w), max |dy| / (1 + |y|)) - the weighted
    update (w the arclength weights; inf if dy is not finite) and the componentwise relative
    one of palc's convergence test."""
    upd = 0.0
    rel = 0.0
    for i in range(y.shape[0]):
        d = dy[i]
        if not np.isfinite(d):
            return np.inf, np.inf
        yi = y[i] + d
        y[i] = yi
        a = abs(d)
        u = a * math.sqrt(w[i])
        if u > upd:
            upd = u
        r = a / (1.0 + abs(yi))
        if r > rel:
            rel = r
    return upd, rel
