"""Floquet multipliers of one collocation orbit on a finer mesh, "on the spot".

Where a point's multipliers fail their accuracy check (the trivial one far from 1), or a
located fold of cycles does not show the double multiplier +1 of a fold, the orbit is solved
again on its own mesh with every interval split into ``factor`` equal parts (2, 4, then 8, up
to :data:`REFINE_MAX_NTST` intervals), and
the multipliers of that solution are taken instead. The corrector is Newton's method on the
collocation system of the finer mesh bordered by the row t^T W (y - y_0) = 0 (t the point's
unit tangent, y_0 the orbit interpolated onto the finer mesh): regular at a fold of cycles,
where the system at a fixed parameter is singular. The branch itself stays on its own mesh;
only the multipliers (and what is read off them) come from the finer one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .collocation import CollocationMesh, Discretisation, _onto_mesh
from .errors import ConvergenceError, ParameterError
from .settings import ContinuationSettings

__all__ = ["split_mesh", "refined_multipliers", "REFINE_FACTORS", "REFINE_MAX_NTST"]

#: The finer meshes tried, as multiples of the point's NTST. Every one is tried in turn (the
#: error of the trivial multiplier need not fall from one to the next: an orbit through the
#: kink of a piecewise-smooth vector field converges unevenly, e.g. 2.6e-2, 2.2e-2, 9.7e-3 on
#: 20, 40 and 80 intervals, or 1.2e-1, 2.3e-2, 4.5e-2, 4.7e-3 on 20 to 160).
REFINE_FACTORS = (2, 4, 8)
#: No finer mesh beyond this many intervals is tried.
REFINE_MAX_NTST = 160

_NUMERICAL = (ConvergenceError, ParameterError, np.linalg.LinAlgError, ValueError,
              RuntimeError, ArithmeticError)


def split_mesh(tau: np.ndarray, factor: int) -> np.ndarray:
    """The mesh ``tau`` (NTST + 1,) with every interval split into ``factor`` equal parts."""
    tau = np.asarray(tau, dtype=float)
    s = np.arange(factor) / factor
    inner = (tau[:-1, None] + np.diff(tau)[:, None] * s[None, :]).ravel()
    return np.append(inner, 1.0)


def refined_multipliers(problem: Any, p: np.ndarray, ip: int, y: np.ndarray, t: np.ndarray,
                        tau: np.ndarray, ncol: int, factor: int,
                        settings: ContinuationSettings, checked: Any
                        ) -> tuple[np.ndarray, float, float] | None:
    """The multipliers of the orbit ``y`` (unknowns (nodes, T, a) on mesh ``tau``) solved
    again on the mesh split ``factor`` times.

    Parameters
    ----------
    problem : ODEProblem
        The ODE.
    p : ndarray
        Parameter vector (the continuation parameter's entry is taken from y).
    ip : int
        Index of the continuation parameter in p.
    y, t : ndarray
        The orbit and its tangent on mesh ``tau``.
    tau : ndarray
        The orbit's mesh.
    ncol : int
        Collocation points per interval.
    factor : int
        Each interval is split into this many.
    settings : ContinuationSettings
        ``newton_tol`` and ``newton_max_iter`` of the corrector.
    checked : callable
        ``(disc, DF) -> (mu, trivial error, rounding)``, the branch's checked multipliers.

    Returns
    -------
    (mu, trivial error, rounding) or None
        None where the corrector on the finer mesh fails.
    """
    from .palc import PALCProblem, _correct, _wnorm

    old = CollocationMesh(np.asarray(tau, dtype=float), int(ncol))
    new = CollocationMesh(split_mesh(tau, factor), int(ncol))
    disc = Discretisation(problem, np.asarray(p, dtype=float), ip, new)
    n = disc.n
    y0 = _onto_mesh(np.asarray(y, dtype=float), old, new, n)
    t0 = _onto_mesh(np.asarray(t, dtype=float), old, new, n)
    disc.set_reference(y0)
    w = np.concatenate([np.repeat(new.node_weights, n), [1.0, 1.0]])
    norm = _wnorm(t0, w)
    if not (math.isfinite(norm) and norm > 0.0):
        return None
    t0 = t0 / norm
    prob = PALCProblem(residual_jacobian=disc.residual_jacobian_reduced,
                       solve=lambda DF, tt, rhs: disc.solve_bordered(DF, tt, w, rhs),
                       weights=w, param_index=disc.size - 1)
    try:
        with np.errstate(all="ignore"):
            _, DF, _, _, _ = _correct(prob, y0, y0, t0, 0.0, settings,
                                      max_iter=max(settings.newton_max_iter, 12))
            return checked(disc, DF)
    except _NUMERICAL:
        return None
