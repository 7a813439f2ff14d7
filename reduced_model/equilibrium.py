"""Straight rolling: the equilibrium of the reduced model at a given (V, Fz).

Straight rolling is not x = 0 in general: the vertical reactions have moment arms about the
beta (and, under rake and for mu != 0, the psi and delta) axes, so the gear settles at small
static deflections and a small static tyre deflection. It is found by Newton's method on
f(x) = 0 with the exact Jacobian, started from x = 0 (or a given guess).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .equations import MLGSystem, rhs_jac_kernel
from .errors import ConvergenceError
from .io import load_json, save_json, to_jsonable
from .parameters import Parameters

__all__ = ["Equilibrium", "straight_rolling"]

#: Newton's method for straight rolling: tolerance on the scaled step and on max |f|, and
#: the iteration limit (the defaults of :func:`straight_rolling`).
NEWTON_TOL = 1e-12
NEWTON_MAX_ITER = 50


@dataclass(frozen=True)
class Equilibrium:
    """An equilibrium (straight rolling) of the reduced model.

    Attributes
    ----------
    x : ndarray (7,)
        State (psi, delta, beta [rad], rates [rad/s] (all zero), lambda [m]).
    V : float
        Forward velocity [m/s].
    Fz : float
        Vertical force [N].
    residual : float
        max |f(x)| at the solution.
    iterations : int
        Newton iterations used.
    params : Parameters
        The parameter set.
    """

    x: np.ndarray
    V: float
    Fz: float
    residual: float
    iterations: int
    params: Parameters

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return to_jsonable(self)

    def save(self, path: str) -> None:
        """Write as JSON (atomically)."""
        save_json(self, path)

    @classmethod
    def load(cls, path: str) -> "Equilibrium":
        """Read a file written by :meth:`save`."""
        return load_json(cls, path)


def straight_rolling(system: MLGSystem | Parameters, V: float, Fz: float,
                     x0: np.ndarray | None = None, *, tol: float = NEWTON_TOL,
                     max_iter: int = NEWTON_MAX_ITER) -> Equilibrium:
    """Solve f(x; V, Fz) = 0 for straight rolling.

    Parameters
    ----------
    system : MLGSystem or Parameters
        The model.
    V : float
        Forward velocity [m/s] (> 0).
    Fz : float
        Vertical force [N] (>= 0).
    x0 : ndarray (7,), optional
        Initial guess (default: the undeflected gear, x = 0).
    tol : float
        Convergence tolerance on the Newton step (scaled) and on max |f|.
    max_iter : int
        Iteration limit.

    Raises
    ------
    ConvergenceError
        If Newton's method does not converge; the message says where.
    """
    sys_ = system if isinstance(system, MLGSystem) else MLGSystem(system)
    k = sys_.k(V, Fz)
    x = np.zeros(7) if x0 is None else np.array(x0, dtype=float)

    f = np.empty(7)
    J = np.empty((7, 7))
    Jp = np.empty((7, 2))
    for it in range(1, max_iter + 1):
        rhs_jac_kernel(x, k, f, J, Jp)
        try:
            dx = np.linalg.solve(J, -f)
        except np.linalg.LinAlgError:
            raise singular_jacobian_error(V, Fz) from None
        # damp very large steps (angles beyond ~0.3 rad are not a static deflection)
        scale = max(1.0, float(np.max(np.abs(dx[:3]))) / 0.3)
        x = x + dx / scale
        if np.max(np.abs(dx)) < tol * (1.0 + np.max(np.abs(x))) and scale == 1.0:
            rhs_jac_kernel(x, k, f, J, Jp)
            res = float(np.max(np.abs(f)))
            return Equilibrium(x=x, V=float(V), Fz=float(Fz), residual=res, iterations=it,
                               params=sys_.params)
    raise not_converged_error(V, Fz, max_iter, float(np.max(np.abs(f))))


def singular_jacobian_error(V: float, Fz: float) -> ConvergenceError:
    """The error of a singular Jacobian in Newton's method for straight rolling at
    (V [m/s], Fz [N])."""
    return ConvergenceError("singular Jacobian while solving for straight rolling",
                            where=f"V = {V:g} m/s, Fz = {Fz:g} N")


def not_converged_error(V: float, Fz: float, max_iter: int,
                        residual: float) -> ConvergenceError:
    """The error of Newton's method for straight rolling at (V [m/s], Fz [N]) that did not
    converge in ``max_iter`` iterations (residual: the last max |f|)."""
    return ConvergenceError(f"Newton's method did not converge in {max_iter} iterations "
                            f"(last max|f| = {residual:.3g})",
                            where=f"V = {V:g} m/s, Fz = {Fz:g} N")
