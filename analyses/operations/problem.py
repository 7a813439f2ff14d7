"""The landing gear along an operating path, as a continuation problem in the arc length s.

:class:`PathProblem` wraps :class:`~continuation.problem.MLGProblem`: its
parameter vector is ``(s, <every numeric Parameters field>)`` and the operating point is
(V, Fz) = (V(s), Fz(s)) of an :class:`~analyses.operations.paths.OperatingPath`. The
derivative in s is exact (chain rule on the exact V and Fz derivatives of the generated
kernels, with the exact derivatives of the path interpolant); derivatives in the other
parameters (e.g. the damping c_psi) are central differences, as in ``MLGProblem``.

Every continuation tool of the engine works on it unchanged: equilibria and periodic orbits in
s (Hopf, fold and torus points are then located exactly where the path crosses the curves),
and curves in (s, c_psi) for the damper study.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from continuation.problem import ODEProblem
from gear.parameters import Parameters
from reduced_model.equations import rhs_jac_many_kernel
from reduced_model.problem import MLGProblem

from .paths import OperatingPath

__all__ = ["PathProblem"]

class PathProblem(ODEProblem):
    """The reduced MLG model on an operating path.

    Parameters
    ----------
    path : OperatingPath
        The path (V(s) [m/s], Fz(s) [N]) with s in [0, path.length] [m/s].
    params : Parameters
        Geometry and Table 1 values (their values fill ``p0``, with s = 0).

    Notes
    -----
    The parameter vector is ``(s, rho, mu, e, ...)`` (the numeric fields) with the units of
    :class:`Parameters`
    (mu, rho, phi0 in degrees; damping in N m s/rad).
    """

    def __init__(self, path: OperatingPath, params: Parameters | None = None) -> None:
        self.path = path
        self.params = params or Parameters()
        self.base = MLGProblem(self.params)
        self.n = 7
        # MLGProblem's parameters with (V, Fz) replaced by s (non-numeric fields, choices of
        # model form, are fixed by ``params``)
        self.param_names = ("s",) + self.base.param_names[2:]
        self.p0 = np.concatenate([[0.0], self.base.p0[2:]])

    # --------------------------------------------------------------- parameters
    def mlg_parameters(self, p: np.ndarray) -> np.ndarray:
        """The ``MLGProblem`` parameter vector (V, Fz, fields...) of a path parameter vector."""
        V, Fz, _, _ = self.path.at(p[0])
        return np.concatenate([[V, Fz], p[1:]])

    def plane_point(self, point):
        """A special point of a branch on the path (a Hopf point, an LPC or TR point of a cycle
        branch) as the same point of ``MLGProblem`` (parameters V, Fz, fields...), ready to be
        continued in the (V, Fz) plane or, if it was found in a damping, at its operating
        point: the parameter vector is mapped, the state, eigenvector or orbit are the same
        (nothing is located again). A point found in s is labelled as found in V."""
        p = self.mlg_parameters(point.p)
        name = "V" if point.param_name == "s" else point.param_name
        changes = {"tangent": np.zeros(0)} if hasattr(point, "tangent") else {}
        return dataclasses.replace(point, param_name=name, param=float(p[self.base.index(name)]),
                                   p=p, problem=self.base, settings=None, **changes)

    def operating_point(self, s: float) -> tuple[float, float]:
        """(V [m/s], Fz [N]) at arc length s."""
        V, Fz, _, _ = self.path.at(s)
        return V, Fz

    def parameters_at(self, p: np.ndarray) -> Parameters:
        """The :class:`Parameters` of a parameter vector (validated)."""
        return self.base.parameters_at(self.mlg_parameters(p))

    def with_values(self, **values: float) -> np.ndarray:
        """p0 with some entries replaced by name (``s`` or any Parameters field)."""
        p = self.p0.copy()
        for name, v in values.items():
            p[self.index(name)] = v
        return p

    def check_parameters(self, p: np.ndarray) -> None:
        """Raise :class:`ParameterError` if s is off the path or (V(s), Fz(s)) or a field is
        outside its range."""
        self.base.check_parameters(self.mlg_parameters(p))

    # --------------------------------------------------------------- evaluations
    def f(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        return self.base.f(X, self.mlg_parameters(p))

    def f_fx(self, X: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.base.f_fx(X, self.mlg_parameters(p))

    def fx(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        return self.f_fx(X, p)[1]

    def _f_fx_fs(self, X: np.ndarray, p: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        V, Fz, dV, dFz = self.path.at(p[0])
        q = np.concatenate([[V, Fz], p[1:]])
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        N = X.shape[0]
        out = np.empty((N, 7))
        J = np.empty((N, 7, 7))
        Jp = np.empty((N, 7, 2))
        rhs_jac_many_kernel(X, self.base._k(q), out, J, Jp)
        return out, J, Jp[:, :, 0] * dV + Jp[:, :, 1] * dFz

    def f_fx_fp(self, X: np.ndarray, p: np.ndarray, i: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if i == 0:
            return self._f_fx_fs(X, p)
        f, J = self.f_fx(X, p)
        return f, J, self.fp(X, p, i)

    def fp(self, X: np.ndarray, p: np.ndarray, i: int) -> np.ndarray:
        if i == 0:
            return self._f_fx_fs(X, p)[2]
        # a Parameters field: MLGProblem's index is one more (V, Fz replace s)
        return self.base.fp(X, self.mlg_parameters(p), i + 1)

    def observables(self, X: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
        """psi [deg], delta~ and beta~ [mm] (strut-bottom deflections), lambda [mm]."""
        return self.base.observables(X, self.mlg_parameters(p))

    def classify_orbit(self, X: np.ndarray, p: np.ndarray) -> str:
        """The shimmy type of an orbit (see :meth:`MLGProblem.classify_orbit`)."""
        return self.base.classify_orbit(X, self.mlg_parameters(p))

    def classify_mode(self, eigenvalue: complex, eigenvector: np.ndarray, x: np.ndarray,
                      p: np.ndarray) -> str:
        """The dominant DoF of a critical mode (see :meth:`MLGProblem.classify_mode`)."""
        return self.base.classify_mode(eigenvalue, eigenvector, x, self.mlg_parameters(p))
