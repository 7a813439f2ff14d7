"""Smooth ODE problems x' = f(x, p) as the continuation engine sees them.

The engine needs, at many states at once, the right-hand side, its state Jacobian and its
derivative with respect to one named parameter. :class:`ODEProblem` is that interface;
:class:`FunctionProblem` wraps plain Python callables (any smooth ODE, e.g. the Hopf normal
form of the tests), and :class:`MLGProblem` is the reduced landing-gear model on its compiled
kernels, with every field of :class:`Parameters` plus V and Fz available as a parameter.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..equations import MLGSystem, rhs_jac_many_kernel, rhs_many_kernel
from ..errors import ParameterError
from ..parameters import Parameters
from ..signals import energy_shares

__all__ = ["ODEProblem", "FunctionProblem", "MLGProblem"]


class ODEProblem:
    """Interface of a parameter-dependent autonomous ODE x' = f(x, p).

    Subclasses set ``n`` (state dimension), ``param_names`` and ``p0`` (default parameter
    vector) and implement :meth:`f`; :meth:`fx` and :meth:`fp` default to central differences.
    All methods take states of shape (N, n) and one parameter vector p.
    """

    n: int
    param_names: tuple[str, ...]
    p0: np.ndarray

    def index(self, name: str) -> int:
        """Position of a named parameter in the parameter vector."""
        try:
            return self.param_names.index(name)
        except ValueError:
            raise ParameterError(f"unknown continuation parameter {name!r}; choose one of "
                                 f"{list(self.param_names)}") from None

    def f(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        """Right-hand side at states X (N, n)."""
        raise NotImplementedError

    def fx(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        """State Jacobians (N, n, n) (default: central differences)."""
        X = np.atleast_2d(X)
        N, n = X.shape
        J = np.empty((N, n, n))
        for j in range(n):
            h = 1e-6 * np.maximum(1.0, np.abs(X[:, j]))
            Xp, Xm = X.copy(), X.copy()
            Xp[:, j] += h
            Xm[:, j] -= h
            J[:, :, j] = (self.f(Xp, p) - self.f(Xm, p)) / (2 * h)[:, None]
        return J

    def f_fx(self, X: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Right-hand side and state Jacobians together."""
        return self.f(X, p), self.fx(X, p)

    def f_fx_fp(self, X: np.ndarray, p: np.ndarray, i: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Right-hand side, state Jacobians and the derivative along parameter i together."""
        f, J = self.f_fx(X, p)
        return f, J, self.fp(X, p, i)

    def fp(self, X: np.ndarray, p: np.ndarray, i: int) -> np.ndarray:
        """Derivative of f with respect to parameter i, (N, n) (default: central differences)."""
        h = 1e-6 * max(1.0, abs(float(p[i])))
        pp, pm = np.array(p, float), np.array(p, float)
        pp[i] += h
        pm[i] -= h
        return (self.f(X, pp) - self.f(X, pm)) / (2 * h)

    def check_parameters(self, p: np.ndarray) -> None:
        """Raise :class:`ParameterError` if p is outside the problem's domain."""

    def observables(self, X: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
        """Named quantities along an orbit or at an equilibrium (default: the states)."""
        return {f"x{i}": X[:, i] for i in range(X.shape[1])}


class FunctionProblem(ODEProblem):
    """An ODE given by Python callables.

    Parameters
    ----------
    f : callable
        ``f(x, p) -> (n,)`` for one state, or ``f(X, p) -> (N, n)`` if ``vectorized``.
    n : int
        State dimension.
    param_names : sequence of str
        Names of the entries of p.
    p0 : array_like
        Default parameter values.
    jac : callable, optional
        ``jac(x, p) -> (n, n)`` (or (N, n, n) if vectorized); central differences otherwise.
    vectorized : bool
        Whether the callables accept (N, n) arrays.
    """

    def __init__(self, f: Callable, n: int, param_names: Sequence[str], p0: Sequence[float],
                 jac: Callable | None = None, vectorized: bool = False) -> None:
        self._f, self._jac, self._vec = f, jac, vectorized
        self.n = int(n)
        self.param_names = tuple(param_names)
        self.p0 = np.asarray(p0, dtype=float)

    def f(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        if self._vec:
            return np.asarray(self._f(X, p), dtype=float)
        return np.array([self._f(x, p) for x in X], dtype=float)

    def fx(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        if self._jac is None:
            return super().fx(X, p)
        X = np.atleast_2d(X)
        if self._vec:
            return np.asarray(self._jac(X, p), dtype=float)
        return np.array([self._jac(x, p) for x in X], dtype=float)


_MLG_FIELDS = tuple(f.name for f in Parameters.__dataclass_fields__.values())


@dataclass
class _KCache:
    key: tuple | None = None
    k: np.ndarray | None = None


class MLGProblem(ODEProblem):
    """The reduced MLG model as a continuation problem.

    The parameter vector is ``(V, Fz, <every Parameters field>)`` with the units of
    :class:`Parameters` (mu, rho, phi0 in degrees). Derivatives with respect to V and Fz are
    exact (generated kernels); with respect to other parameters, central differences.

    Parameters
    ----------
    params : Parameters
        Base parameter set (its values fill ``p0``).
    V, Fz : float
        Default operating point [m/s], [N].
    """

    def __init__(self, params: Parameters | None = None, V: float = 40.0, Fz: float = 2e5):
        self.params = params or Parameters()
        self.n = 7
        self.param_names = ("V", "Fz") + _MLG_FIELDS
        self.p0 = np.array([V, Fz] + [getattr(self.params, f) for f in _MLG_FIELDS])
        self._cache = _KCache()

    # --------------------------------------------------------------- parameters
    def parameters_at(self, p: np.ndarray) -> Parameters:
        """The :class:`Parameters` of a parameter vector (validated)."""
        return Parameters(**{f: float(v) for f, v in zip(_MLG_FIELDS, p[2:])})

    def system_at(self, p: np.ndarray) -> MLGSystem:
        """An :class:`MLGSystem` for the Table 1 part of a parameter vector."""
        return MLGSystem(self.parameters_at(p))

    def with_values(self, **values: float) -> np.ndarray:
        """p0 with some entries replaced by name."""
        p = self.p0.copy()
        for name, v in values.items():
            p[self.index(name)] = v
        return p

    def check_parameters(self, p: np.ndarray) -> None:
        self._k(p)

    def _k(self, p: np.ndarray) -> np.ndarray:
        key = tuple(p[2:].tolist())
        if self._cache.key != key:
            self._cache.k = self.system_at(p).k(1.0, 0.0)
            self._cache.key = key
        k = self._cache.k.copy()
        if not (np.isfinite(p[0]) and p[0] > 0.0):
            raise ParameterError(f"V = {p[0]!r} m/s is outside the allowed range (0, inf) m/s")
        if not (np.isfinite(p[1]) and p[1] >= 0.0):
            raise ParameterError(f"Fz = {p[1]!r} N is outside the allowed range [0, inf) N")
        k[0], k[1] = p[0], p[1]
        return k

    # --------------------------------------------------------------- evaluations
    def f(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        out = np.empty_like(X)
        rhs_many_kernel(X, self._k(p), out)
        return out

    def _all(self, X: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One kernel call: f, df/dx and df/d(V, Fz) at states X."""
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        N = X.shape[0]
        out = np.empty((N, 7))
        J = np.empty((N, 7, 7))
        Jp = np.empty((N, 7, 2))
        rhs_jac_many_kernel(X, self._k(p), out, J, Jp)
        return out, J, Jp

    def f_fx(self, X: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out, J, _ = self._all(X, p)
        return out, J

    def fx(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        return self._all(X, p)[1]

    def f_fx_fp(self, X: np.ndarray, p: np.ndarray, i: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if i > 1:
            return super().f_fx_fp(X, p, i)
        out, J, Jp = self._all(X, p)
        return out, J, Jp[:, :, i]

    def fp(self, X: np.ndarray, p: np.ndarray, i: int) -> np.ndarray:
        if i > 1:
            return super().fp(X, p, i)
        return self._all(X, p)[2][:, :, i]

    def observables(self, X: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
        """psi [deg], delta~ and beta~ [mm] (strut-bottom deflections), lambda [mm]."""
        geom = self.system_at(p).geometry
        d, b = geom.deflections(X[:, 1], X[:, 2])
        return {"psi": np.degrees(X[:, 0]), "delta": 1e3 * d, "beta": 1e3 * b,
                "lambda": 1e3 * X[:, 6]}

    def energy_shares(self, X: np.ndarray, p: np.ndarray, weights: np.ndarray | None = None
                      ) -> dict[str, float]:
        """Oscillation-energy shares of psi, delta, beta along an orbit (see signals)."""
        return energy_shares(X, self.parameters_at(p), weights)
