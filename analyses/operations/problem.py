"""The landing gear along an operating path, as a continuation problem in the arc length s.

:class:`PathProblem` wraps the continuation problem of any model (:meth:`gear.model.Model.problem`:
an engine ``ODEProblem`` with parameters ``(V, Fz, <the model's others>)``): its parameter
vector is ``(s, <the model's others>)`` and the operating point is (V, Fz) = (V(s), Fz(s)) of
an :class:`~analyses.operations.paths.OperatingPath`. The derivative in s is the chain rule
df/ds = df/dV V'(s) + df/dFz Fz'(s) on the model's own V and Fz derivatives (the reduced
model's: exact, from the generated kernels; the multibody model's: its difference stencils)
with the exact derivatives of the path interpolant; derivatives in the other parameters (e.g.
the damping c_psi) are the model's.

Every continuation tool of the engine works on it unchanged: equilibria and periodic orbits in
s (Hopf, fold and torus points are then located exactly where the path crosses the curves),
and curves in (s, c_psi) for the damper study.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from continuation.problem import ODEProblem
from gear.model import GearProblem, Model
from gear.parameters import Parameters
from reduced_model.errors import ParameterError
from reduced_model.model import ReducedModel

from .paths import OperatingPath

__all__ = ["PathProblem", "WithoutModeFamily"]

#: The evaluations and hooks of the engine's problem interface a wrapper forwards.
_FORWARDED = ("f", "fx", "f_fx", "f_fx_fp", "f_fx_fp2", "fp", "check_parameters",
              "equilibrium_evaluator", "hopf_jacobians", "observables", "observables_many",
              "classify_orbit", "classify_orbits", "classify_mode", "describe", "units")


class WithoutModeFamily(ODEProblem):
    """A model's continuation problem without the mode-family label (which follows each
    critical mode to Fz = 0, about 0.1 s per Hopf point on the reduced model): the same
    evaluations, the same numbers (every method of the engine's interface is the wrapped
    problem's), ``mode_family`` ``''``. Other attributes (``with_values``,
    ``parameters_at``, ``straight_rolling``, ...) are the wrapped problem's.

    Parameters
    ----------
    base : ODEProblem
        The problem (e.g. ``model.problem(params)``).
    """

    def __init__(self, base: ODEProblem) -> None:
        self.base = base
        self.n, self.param_names, self.p0 = base.n, base.param_names, base.p0
        self.kinematic, self.time_unit = base.kinematic, base.time_unit

    def mode_family(self, eigenvalue: complex, x: np.ndarray, p: np.ndarray) -> str:
        return ""

    def spec(self) -> dict | None:
        return None

    def __getattr__(self, name: str):
        if name == "base":          # not yet set (unpickling)
            raise AttributeError(name)
        return getattr(self.base, name)


def _forward(name: str):
    def method(self, *args, **kwargs):
        return getattr(self.base, name)(*args, **kwargs)
    method.__name__ = name
    method.__doc__ = f"The wrapped problem's ``{name}``."
    return method


for _name in _FORWARDED:
    setattr(WithoutModeFamily, _name, _forward(_name))

class PathProblem(ODEProblem):
    """A gear model on an operating path.

    Parameters
    ----------
    path : OperatingPath
        The path (V(s) [m/s], Fz(s) [N]) with s in [0, path.length] [m/s].
    params : Parameters
        Geometry and Table 1 values (their values fill ``p0``, with s = 0).
    model : Model, optional
        The model (:class:`gear.model.Model`; default the reduced model).
    base : GearProblem, optional
        The model's continuation problem to wrap (default ``model.problem(params)``), with
        parameters ``("V", "Fz", ...)``.

    Notes
    -----
    The parameter vector is ``(s, <the base's parameters after V and Fz>)``: for both models
    ``(s, rho, mu, e, ...)`` (the numeric fields) with the units of :class:`Parameters`
    (mu, rho, phi0 in degrees; damping in N m s/rad).
    """

    def __init__(self, path: OperatingPath, params: Parameters | None = None, *,
                 model: Model | None = None, base: GearProblem | None = None) -> None:
        self.path = path
        self.params = params or Parameters()
        self.model = model or ReducedModel()
        self.base = base if base is not None else self.model.problem(self.params)
        if tuple(self.base.param_names[:2]) != ("V", "Fz"):
            raise ParameterError(f"a path needs a problem with parameters (V, Fz, ...), not "
                                 f"{tuple(self.base.param_names[:2])}")
        self.n = self.base.n
        # the base's parameters with (V, Fz) replaced by s (non-numeric fields, choices of
        # model form, are fixed by ``params``)
        self.param_names = ("s",) + tuple(self.base.param_names[2:])
        self.p0 = np.concatenate([[0.0], self.base.p0[2:]])

    # --------------------------------------------------------------- parameters
    def mlg_parameters(self, p: np.ndarray) -> np.ndarray:
        """The base problem's parameter vector (V, Fz, fields...) of a path parameter vector."""
        V, Fz, _, _ = self.path.at(p[0])
        return np.concatenate([[V, Fz], p[1:]])

    def plane_point(self, point):
        """A special point of a branch on the path (a Hopf point, an LPC or TR point of a cycle
        branch) as the same point of the base problem (parameters V, Fz, fields...), ready to be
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
        # the reduced model gives f, f_x, df/dV and df/dFz from one kernel call
        out, J, fV, fFz = self.base.f_fx_fp2(X, q, 0, 1)
        return out, J, fV * dV + fFz * dFz

    def f_fx_fp(self, X: np.ndarray, p: np.ndarray, i: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if i == 0:
            return self._f_fx_fs(X, p)
        f, J = self.f_fx(X, p)
        return f, J, self.fp(X, p, i)

    def fp(self, X: np.ndarray, p: np.ndarray, i: int) -> np.ndarray:
        if i == 0:
            return self._f_fx_fs(X, p)[2]
        # a Parameters field: the base's index is one more (V, Fz replace s)
        return self.base.fp(X, self.mlg_parameters(p), i + 1)

    def observables(self, X: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
        """psi [deg], delta~ and beta~ [mm] (strut-bottom deflections), lambda [mm]."""
        return self.base.observables(X, self.mlg_parameters(p))

    def classify_orbit(self, X: np.ndarray, p: np.ndarray) -> str:
        """The shimmy type of an orbit (the base problem's)."""
        return self.base.classify_orbit(X, self.mlg_parameters(p))

    def classify_mode(self, eigenvalue: complex, eigenvector: np.ndarray, x: np.ndarray,
                      p: np.ndarray) -> str:
        """The dominant DoF of a critical mode (the base problem's)."""
        return self.base.classify_mode(eigenvalue, eigenvector, x, self.mlg_parameters(p))
