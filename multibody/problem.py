"""The Exudyn gear as a problem of the continuation engine.

:class:`MultibodyProblem` puts the assembled multibody system of :mod:`multibody.build`
behind the engine's :class:`~continuation.problem.ODEProblem` interface, in the
reduced model's coordinates and with the reduced model's parameter vector, so that every
analysis the engine runs on :class:`reduced_model.problem.MLGProblem` (straight rolling, Hopf
points with first Lyapunov coefficients, periodic orbits with Floquet multipliers, Hopf, fold
and torus curves) runs unchanged on the rigid-body gear:

* states ``y = (psi, delta, beta [rad], psi', delta', beta' [rad/s], lambda [m])`` (the wheel
  spin angles are cyclic and the absolute spin rates conserved: see :mod:`multibody.rhs`);
* parameters ``(V [m/s], Fz [N], <every numeric Parameters field>)``, in the order of
  :class:`~reduced_model.problem.MLGProblem`;
* the right-hand side from the assembled Exudyn system (:class:`multibody.rhs.ReducedRHS`:
  Exudyn's ODE1/ODE2 right-hand sides and mass matrix), always;
* the Jacobian and the derivatives in V and Fz by one of two methods (``jacobian``):
  ``'tree'`` (default) differences the same kinematic tree compiled
  (:class:`multibody.jacobian.TreeJacobian`, about 1/20 of the cost), after checking at the
  states of the call that its right-hand side is Exudyn's to 1e-10 (else it falls back to
  ``'exudyn'``); ``'exudyn'`` differences Exudyn evaluations (:meth:`ReducedRHS.f_fx`).
  Both use the same stencils (a fourth-order stencil along angles and lambda, exact central
  differences along the rates; ~1e-11 relative) and agree to ~1e-11 of each row;
* the same observables (psi [deg], strut-bottom deflections delta~ and beta~ [mm], lambda
  [mm]) and hooks (shimmy type of an orbit, dominant DoF and family of a critical mode).

The mass configuration, the gyroscopic effect and where the aligning moment acts are choices
of the problem (fixed for its lifetime). Parameters that change the bodies or axes
(:data:`multibody.build.GEOMETRIC_FIELDS`) select a separately built Exudyn system (built on
first use and cached); all others are set on the built system in place.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from continuation import register_problem
from continuation.io import from_jsonable, to_jsonable
from continuation.problem import ODEProblem
from gear.dof import dominant_dof_of_mode, dominant_dof_of_orbit
from gear.geometry import Geometry
from gear.observables import gear_units, observables
from gear.parameters import Parameters
from continuation.errors import ConvergenceError, ParameterError
from gear.freeplay import require_smooth_freeplay

from .build import GearModel, geometry_key
from .jacobian import TreeJacobian
from .masses import MASS_CONFIGURATIONS
from .rhs import PARAM_REL_STEP, ReducedRHS

__all__ = ["JACOBIAN_METHODS", "PARAMETER_FIELDS", "MultibodyProblem"]

#: How :class:`MultibodyProblem` computes Jacobians (the residual is Exudyn's in both):
#: 'tree' (compiled kinematic tree, default) or 'exudyn' (differences of Exudyn evaluations).
JACOBIAN_METHODS = ("tree", "exudyn")


def check_configuration(mass: str, gyroscopic: bool, jacobian: str) -> None:
    """Refuse a multibody configuration outside its choices, naming the argument: ``mass``
    (:data:`multibody.masses.MASS_CONFIGURATIONS`), ``gyroscopic`` (True or False),
    ``jacobian`` (:data:`JACOBIAN_METHODS`)."""
    if jacobian not in JACOBIAN_METHODS:
        raise ParameterError(f"jacobian = {jacobian!r}: choose one of {JACOBIAN_METHODS}")
    if mass not in MASS_CONFIGURATIONS:
        raise ParameterError(f"mass = {mass!r}: choose one of {MASS_CONFIGURATIONS}")
    if not isinstance(gyroscopic, bool):
        raise ParameterError(f"gyroscopic = {gyroscopic!r} must be True or False")

#: The numeric fields of :class:`Parameters`, in declaration order: the entries of the
#: parameter vector after V and Fz (the same rule, and so the same order, as
#: :class:`reduced_model.problem.MLGProblem`).
PARAMETER_FIELDS = tuple(f.name for f in dataclasses.fields(Parameters)
                         if f.type in (float, "float"))

_UNITS = {"V": "m/s", "Fz": "N"}

#: Relative step of the one-sided difference in Fz (the right-hand side is affine in Fz, so any
#: step is exact up to rounding) and its floor [N].
_FZ_STEP, _FZ_STEP_MIN = 0.1, 1e4


class MultibodyProblem(ODEProblem):
    """The multibody gear as a continuation problem (see the module docstring).

    Parameters
    ----------
    params : Parameters, optional
        Base parameter set (its numeric values fill ``p0``; Table 1 if omitted).
    mass : str
        'matched' or 'physical' (:mod:`multibody.masses`).
    gyroscopic : bool
        Wheels spinning at V / r (True) or not (False, the paper's assumption).
    aligning : str
        'torsional' (paper) or 'assembly' (:mod:`multibody.tyre`).
    V, Fz : float
        Default operating point [m/s], [N].
    models : dict, optional
        A cache of built models by geometry key to share (e.g. a
        :class:`~multibody.MultibodyBackend`'s); must hold models of the same configuration.
    jacobian : str
        'tree' (default) or 'exudyn' (:data:`JACOBIAN_METHODS`; see the module docstring).

    Attributes
    ----------
    n_fallbacks : int
        Calls in which the 'tree' method's right-hand side did not match Exudyn's (or the
        tree did not apply) and the Jacobian was taken by differencing Exudyn instead.

    Raises
    ------
    ParameterError
        For an unknown configuration or Jacobian method.
    """

    #: time in seconds: periods [s], frequencies [Hz]
    time_unit = "s"

    def __init__(self, params: Parameters | None = None, *, mass: str = "matched",
                 gyroscopic: bool = False, aligning: str = "torsional", V: float = 40.0,
                 Fz: float = 2e5, models: dict | None = None, jacobian: str = "tree") -> None:
        check_configuration(mass, gyroscopic, jacobian)
        self.params = params or Parameters()
        self.mass = mass
        self.gyroscopic = gyroscopic
        self.aligning = aligning
        self.jacobian = jacobian
        self.n_fallbacks = 0
        self.n = 7
        self.param_names = ("V", "Fz") + PARAMETER_FIELDS
        self.p0 = np.array([V, Fz] + [getattr(self.params, f) for f in PARAMETER_FIELDS],
                           dtype=float)
        self._models: dict[tuple[float, ...], GearModel] = {} if models is None else models
        self._rhs: dict[int, ReducedRHS] = {}
        self._tree: dict[int, TreeJacobian] = {}
        self._params_cache: tuple[tuple[float, ...] | None, Parameters | None] = (None, None)
        self._weights: dict[tuple, Parameters] = {}
        self._geom: dict[tuple, Geometry] = {}

    @property
    def label(self) -> str:
        """'multibody/<mass>' plus '+gyro' (as :attr:`SimulationResult.model`)."""
        return f"multibody/{self.mass}" + ("+gyro" if self.gyroscopic else "")

    # --------------------------------------------------------------- parameters
    def with_values(self, **values: float) -> np.ndarray:
        """p0 with some entries replaced by name."""
        p = self.p0.copy()
        for name, v in values.items():
            p[self.index(name)] = v
        return p

    def parameters_at(self, p: np.ndarray) -> Parameters:
        """The :class:`Parameters` of a parameter vector (validated)."""
        key = tuple(float(v) for v in p[2:])
        if self._params_cache[0] != key:
            prm = dataclasses.replace(self.params, **dict(zip(PARAMETER_FIELDS, key)))
            require_smooth_freeplay(prm)
            self._params_cache = (key, prm)
        return self._params_cache[1]

    def check_parameters(self, p: np.ndarray) -> None:
        """Raise :class:`ParameterError` outside the domain (V > 0, Fz >= 0, valid Table 1
        values and geometry)."""
        if not (np.isfinite(p[0]) and p[0] > 0.0):
            raise ParameterError(f"V = {p[0]!r} m/s is outside the allowed range (0, inf) m/s")
        if not (np.isfinite(p[1]) and p[1] >= 0.0):
            raise ParameterError(f"Fz = {p[1]!r} N is outside the allowed range [0, inf) N")
        self.model_at(p)

    def model_at(self, p: np.ndarray) -> GearModel:
        """The built Exudyn model for the parameter vector, with its parameters and operating
        point set (built on first use of a geometry)."""
        prm = self.parameters_at(p)
        key = geometry_key(prm)
        m = self._models.get(key)
        if m is None:
            m = GearModel(prm, mass=self.mass, gyroscopic=self.gyroscopic,
                          aligning=self.aligning)
            self._models[key] = m
        elif m.params is not prm and m.params != prm:
            m.set_parameters(prm)
        V, Fz = float(p[0]), float(p[1])
        if not (math.isfinite(V) and V > 0.0 and math.isfinite(Fz) and Fz >= 0.0):
            raise ParameterError(f"(V, Fz) = ({V!r} m/s, {Fz!r} N) is outside the domain "
                                 "V > 0, Fz >= 0")
        # set directly: the difference stencils step slightly outside the CLI's operating
        # envelope at its edges, which the model itself does not mind
        m.tyre.V, m.tyre.Fz = V, Fz
        return m

    def _evaluator(self, p: np.ndarray) -> ReducedRHS:
        m = self.model_at(p)
        r = self._rhs.get(id(m))
        if r is None or r.model is not m:
            r = self._rhs[id(m)] = ReducedRHS(m)
        return r

    def _tree_at(self, p: np.ndarray) -> TreeJacobian:
        m = self.model_at(p)
        t = self._tree.get(id(m))
        if t is None or t.model is not m:
            t = self._tree[id(m)] = TreeJacobian(m)
        return t

    def _tree_checked(self, X: np.ndarray, p: np.ndarray, F: np.ndarray | None = None
                      ) -> tuple[TreeJacobian | None, np.ndarray]:
        """The compiled tree for p if the 'tree' method applies at the states X (its
        right-hand side equal to Exudyn's F there), else None; and Exudyn's F."""
        if F is None:
            F = self.f(X, p)
        if self.jacobian != "tree":
            return None, F
        t = self._tree_at(p)
        if not (t.applicable and t.agrees(t.f(X), F, X)):
            self._fell_back()
            return None, F
        return t, F

    def _fell_back(self) -> None:
        if self.n_fallbacks == 0:
            warnings.warn("the compiled kinematic tree's right-hand side differs from "
                          "Exudyn's (or the ground is off): Jacobians by differencing Exudyn "
                          "(MultibodyProblem.jacobian = 'exudyn' speed)", RuntimeWarning,
                          stacklevel=3)
        self.n_fallbacks += 1

    # --------------------------------------------------------------- evaluations
    def f(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        """dy/dt at states X (N, 7) (Exudyn's, whatever the Jacobian method)."""
        return self._evaluator(p).f(X)

    def f_fx(self, X: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """dy/dt (N, 7; Exudyn's) and df/dy (N, 7, 7; by :attr:`jacobian`)."""
        if self.jacobian == "exudyn":
            return self._evaluator(p).f_fx(X)
        X = np.atleast_2d(np.asarray(X, dtype=float))
        F = self.f(X, p)
        t = self._tree_at(p)
        if t.applicable:
            Ft, J = t.f_fx(X)
            if t.agrees(Ft, F, X):
                return F, J
        self._fell_back()
        return self._evaluator(p).f_fx(X)

    def fx(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        """df/dy (N, 7, 7)."""
        return self.f_fx(X, p)[1]

    def fp(self, X: np.ndarray, p: np.ndarray, i: int) -> np.ndarray:
        """df/dp_i (N, 7): exact (one-sided) in Fz, a fourth-order stencil otherwise; in V
        and Fz by the compiled tree with the 'tree' method (the same stencils)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        p = np.asarray(p, dtype=float)
        if i in (0, 1) and self.jacobian == "tree":
            t, _ = self._tree_checked(X, p)
            if t is not None:
                return self._tree_fp(t, X, p, i)
        return self._fp_exudyn(X, p, i)

    def _tree_fp(self, t: TreeJacobian, X: np.ndarray, p: np.ndarray, i: int) -> np.ndarray:
        if i == 1:
            return t.fp(X, 1, _FZ_STEP * max(abs(float(p[1])), _FZ_STEP_MIN))
        return t.fp(X, 0, PARAM_REL_STEP * max(abs(float(p[0])), 1e-3))

    def _fp_exudyn(self, X: np.ndarray, p: np.ndarray, i: int) -> np.ndarray:
        if i == 1:
            h = _FZ_STEP * max(abs(float(p[1])), _FZ_STEP_MIN)
            q = p.copy()
            q[1] += h
            return (self.f(X, q) - self.f(X, p)) / h
        h = PARAM_REL_STEP * max(abs(float(p[i])), 1e-3 if i == 0 else 1.0)
        vals = []
        for s in (h, -h, 2 * h, -2 * h):
            q = p.copy()
            q[i] += s
            vals.append(self.f(X, q))
        return (8.0 * (vals[0] - vals[1]) - (vals[2] - vals[3])) / (12.0 * h)

    def f_fx_fp(self, X: np.ndarray, p: np.ndarray, i: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """f (Exudyn's), df/dy and df/dp_i at the states X (N, 7), the right-hand side and
        the tree check done once."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        p = np.asarray(p, dtype=float)
        if self.jacobian == "tree" and i in (0, 1):
            F = self.f(X, p)
            t = self._tree_at(p)
            if t.applicable:
                Ft, J = t.f_fx(X)
                if t.agrees(Ft, F, X):
                    return F, J, self._tree_fp(t, X, p, i)
            self._fell_back()
            F, J = self._evaluator(p).f_fx(X)
            return F, J, self._fp_exudyn(X, p, i)
        f, J = self.f_fx(X, p)
        return f, J, self.fp(X, p, i)

    def f_fx_fp2(self, X: np.ndarray, p: np.ndarray, i: int, j: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`f_fx_fp` and df/dp_j (the second along the compiled tree, without a
        second check, when the first was taken there)."""
        n0 = self.n_fallbacks
        f, J, fi = self.f_fx_fp(X, p, i)
        X = np.atleast_2d(np.asarray(X, dtype=float))
        p = np.asarray(p, dtype=float)
        if (self.jacobian == "tree" and j in (0, 1) and i in (0, 1)
                and self.n_fallbacks == n0):
            return f, J, fi, self._tree_fp(self._tree_at(p), X, p, j)
        return f, J, fi, self.fp(X, p, j)

    # --------------------------------------------------------------- hooks
    def _geometry(self, prm: Parameters) -> Geometry:
        key = geometry_key(prm)
        g = self._geom.get(key)
        if g is None:
            g = self._geom[key] = Geometry.from_parameters(prm)
        return g

    def dof_weights(self, p: np.ndarray) -> Parameters:
        """The parameters with I_psi, I_delta, I_beta replaced by the configuration's
        effective inertias at the undeflected state (the weights of the energy shares behind
        every dominant-DoF label, as in :func:`multibody.linear.modes_of`)."""
        from .linear import effective_inertia

        prm = self.parameters_at(p)
        key = (geometry_key(prm), prm.k_psi, prm.k_delta, prm.k_beta)
        w = self._weights.get(key)
        if w is None:
            m = self.model_at(p)
            inertia = effective_inertia(m, m.full_state(np.zeros(7)))
            w = prm.replace(I_psi=float(max(inertia[0], 1e-12)),
                            I_delta=float(max(inertia[1], 1e-12)),
                            I_beta=float(max(inertia[2], 1e-12)))
            self._weights[key] = w
        return w

    def observables(self, X: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
        """psi [deg], delta~ and beta~ [mm] (strut-bottom deflections, the reduced model's
        definition), lambda [mm]."""
        return observables(X, self._geometry(self.parameters_at(p)))

    def classify_orbit(self, X: np.ndarray, p: np.ndarray) -> str:
        """The shimmy type of an orbit: the DoF with the largest oscillation-energy share
        (:func:`gear.dof.dominant_dof_of_orbit`, effective inertias)."""
        return dominant_dof_of_orbit(X, self.dof_weights(p))

    def classify_mode(self, eigenvalue: complex, eigenvector: np.ndarray, x: np.ndarray,
                      p: np.ndarray) -> str:
        """The DoF with the largest share in a critical eigenvector
        (:func:`gear.dof.modal_participation`, at Fz = p[1])."""
        return dominant_dof_of_mode(eigenvalue, eigenvector, self.dof_weights(p), float(p[1]))

    def mode_family(self, eigenvalue: complex, x: np.ndarray, p: np.ndarray) -> str:
        """The uncoupled DoF the mode descends from, followed to Fz = 0 on the multibody
        model (:func:`multibody.linear.mode_families`); '' if that cannot be followed."""
        from .linear import mode_families

        try:
            return mode_families(self.model_at(p), float(p[0]), float(p[1]),
                                 np.array([eigenvalue]))[0]
        except (ConvergenceError, ParameterError):
            return ""

    def describe(self, name: str, value: float) -> str:
        unit = _UNITS.get(name, "")
        return f"{name} = {value:.6g}" + (f" {unit}" if unit else "")

    def units(self) -> dict[str, str]:
        """The reduced model's units (:func:`gear.observables.gear_units`)."""
        return gear_units()

    def spec(self) -> dict | None:
        """Rebuilds the same configuration after a saved result is loaded (``multibody``
        imported; see :mod:`continuation.registry`); a subclass has none of its own."""
        if type(self) is not MultibodyProblem:
            return None
        return {"kind": SPEC_KIND, "module": __name__,
                "args": {"params": to_jsonable(self.params), "mass": self.mass,
                         "gyroscopic": self.gyroscopic, "aligning": self.aligning,
                         "V": float(self.p0[0]), "Fz": float(self.p0[1])}}

    # --------------------------------------------------------------- helpers
    def straight_rolling(self, p: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
        """Straight rolling (7,) at the parameter vector (Newton on :meth:`f`)."""
        from .linear import straight_rolling

        m = self.model_at(p)
        return straight_rolling(m, float(p[0]), float(p[1]), x0).x

    def __repr__(self) -> str:
        return (f"MultibodyProblem(mass={self.mass!r}, gyroscopic={self.gyroscopic}, "
                f"aligning={self.aligning!r}, mu={self.params.mu:g})")


#: the kind of the multibody model's problem in saved results (:meth:`MultibodyProblem.spec`)
SPEC_KIND = "mlg-shimmy/multibody"


def _rebuild(args: dict) -> MultibodyProblem:
    """:class:`MultibodyProblem` from the ``args`` of its spec (ValueError for damaged ones)."""
    return MultibodyProblem(from_jsonable(Parameters, args["params"]), mass=str(args["mass"]),
                            gyroscopic=bool(args["gyroscopic"]),
                            aligning=str(args["aligning"]), V=float(args["V"]),
                            Fz=float(args["Fz"]))


register_problem(SPEC_KIND, _rebuild)
