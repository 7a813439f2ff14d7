"""Straight rolling: the equilibrium of the reduced model at a given (V, Fz).

Straight rolling is not x = 0 in general: the vertical reactions have moment arms about the
beta (and, under rake and for mu != 0, the psi and delta) axes, so the gear settles at small
static deflections and a small static tyre deflection. It is found by Newton's method on
f(x) = 0 with the exact Jacobian, started from x = 0 (or a given guess).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from continuation.kernels import solve, solve_work
from gear.parameters import Parameters

from .equations import MLGSystem, rhs_jac_kernel
from .errors import ConvergenceError
from .io import Saved, to_jsonable

__all__ = ["Equilibrium", "straight_rolling", "straight_rolling_newton"]

#: Newton's method for straight rolling: tolerance on the scaled step and on max |f|, and
#: the iteration limit (the defaults of :func:`straight_rolling`).
NEWTON_TOL = 1e-12
NEWTON_MAX_ITER = 50
#: Status codes of :func:`straight_rolling_newton`.
OK, SINGULAR, NO_CONVERGENCE = 0, 1, 2
#: Newton's damping: no angle step beyond this [rad].
_MAX_ANGLE_STEP = 0.3


@dataclass(frozen=True)
class Equilibrium(Saved):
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

    _saved_as = "json"

    x: np.ndarray
    V: float
    Fz: float
    residual: float
    iterations: int
    params: Parameters

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return to_jsonable(self)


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
    n = x.shape[0]
    ws = (np.empty(n), np.empty((n, n)), np.empty((n, 2)), np.empty(n), solve_work(n))
    status, res, it = straight_rolling_newton(x, k, tol, max_iter, ws)
    if status != OK and x0 is None and Fz > 0:
        # the undeflected gear is too far from straight rolling under a large load (seen at
        # V = 1 m/s, Fz = 2.2e6 N): follow the load up from zero, each solution the next guess
        x, status, res, it = _load_homotopy(sys_, V, Fz, tol, max_iter, ws, status, res, it)
    if status == SINGULAR:
        raise singular_jacobian_error(V, Fz)
    if status == NO_CONVERGENCE:
        raise not_converged_error(V, Fz, max_iter, res)
    return Equilibrium(x=x, V=float(V), Fz=float(Fz), residual=res, iterations=it,
                       params=sys_.params)


def _load_homotopy(sys_: MLGSystem, V: float, Fz: float, tol: float, max_iter: int,
                   ws: tuple, status: int, res: float, it: int) -> tuple:
    """Straight rolling at (V, Fz) reached from Fz = 0 in 4, 16 or 64 equal load steps, each
    step's solution the guess of the next; ``(x, status, residual, iterations)`` of the first
    path that arrives, else the failure given."""
    for n_steps in (4, 16, 64):
        x = np.zeros(7)
        total = 0
        for j in range(1, n_steps + 1):
            st, r, i = straight_rolling_newton(x, sys_.k(V, Fz * j / n_steps), tol, max_iter,
                                               ws)
            total += i
            if st != OK:
                break
        else:
            return x, st, r, total
    return np.zeros(7), status, res, it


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


@numba.njit(cache=True)
def _max_abs(v: np.ndarray, n: int) -> float:  # pragma: no cover - compiled
    """max |v[:n]|, nan if any entry is nan (as np.max)."""
    m = 0.0
    for i in range(n):
        a = abs(v[i])
        if a != a:
            return a
        if a > m:
            m = a
    return m


@numba.njit(cache=True)
def straight_rolling_newton(x: np.ndarray, k: np.ndarray, tol: float, max_iter: int,
                            ws: tuple) -> tuple[int, float, int]:  # pragma: no cover
    """Newton's method for straight rolling from x (updated in place), kernel vector k: steps
    damped so that no angle moves by more than 0.3 rad; converged when the step is below
    tol (1 + max |x|) undamped. ``ws`` = (f, J, df/d(V, Fz), step, LU work of
    :func:`continuation.kernels.solve_work`).

    Returns
    -------
    tuple
        (status OK, SINGULAR or NO_CONVERGENCE, max |f| of the last evaluation [model
        units], iterations); on success f and J of the workspace hold f and df/dx at the
        solution.
    """
    f, J, Jp, dx, lu = ws[0], ws[1], ws[2], ws[3], ws[4]
    n = x.shape[0]
    for it in range(1, max_iter + 1):
        rhs_jac_kernel(x, k, f, J, Jp)
        for i in range(n):
            dx[i] = -f[i]
        if solve(J, dx, lu) != 0:
            return SINGULAR, _max_abs(f, n), it
        scale = _max_abs(dx, 3) / _MAX_ANGLE_STEP
        if not scale > 1.0:
            scale = 1.0
        for i in range(n):
            x[i] = x[i] + dx[i] / scale
        if _max_abs(dx, n) < tol * (1.0 + _max_abs(x, n)) and scale == 1.0:
            rhs_jac_kernel(x, k, f, J, Jp)
            return OK, _max_abs(f, n), it
    return NO_CONVERGENCE, _max_abs(f, n), max_iter
