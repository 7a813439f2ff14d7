"""The reduced landing-gear model as a problem of the continuation engine.

:class:`MLGProblem` puts the compiled kernels of :mod:`reduced_model.equations` behind the
engine's :class:`~continuation.problem.ODEProblem` interface: the parameter
vector is ``(V, Fz, <every numeric Parameters field>)``, derivatives in V and Fz are exact,
and the optional hooks label orbits and modes by the paper's degrees of freedom (psi, delta,
beta).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from continuation import register_problem
from continuation.io import from_jsonable, to_jsonable
from continuation.problem import ODEProblem
from gear.dof import dominant_dof_of_mode, dominant_dof_of_orbit, dominant_dofs_of_orbits
from gear.observables import gear_units, observables
from gear.parameters import Parameters

from .equations import (
    MLGSystem,
    augmented_newton_update,
    hopf_jacobians_kernel,
    rhs_jac_augmented_kernel,
    rhs_jac_many_kernel,
    rhs_many_kernel,
)
from .errors import ParameterError, VariantError
from gear.freeplay import require_smooth_freeplay

__all__ = ["MLGProblem"]


#: The numeric fields of :class:`Parameters`, in order: the continuation parameters after V, Fz.
_MLG_FIELDS = tuple(f.name for f in dataclasses.fields(Parameters)
                    if f.type in (float, "float"))

#: Units of the parameters, for messages.
_UNITS = {"V": "m/s", "Fz": "N"}

#: the kind of the reduced model's problem in saved results (:meth:`MLGProblem.spec`)
SPEC_KIND = "mlg-shimmy/reduced"


@dataclass
class _KCache:
    """The kernel vector, Parameters and MLGSystem of the last Table 1 part of p."""

    key: bytes | None = None
    k: np.ndarray | None = None
    params: Parameters | None = None
    system: MLGSystem | None = None


def _operating_value_allowed(i: int, value: float) -> bool:
    """Whether V (i = 0) may take ``value`` (finite, > 0), or Fz (i = 1) (finite, >= 0)."""
    if i == 0:
        return math.isfinite(value) and value > 0.0
    return math.isfinite(value) and value >= 0.0


def _same_gear(P: np.ndarray) -> bool:
    """Whether parameter vectors (M, np) differ in V and Fz only."""
    P = np.asarray(P, dtype=float)
    return bool(P.shape[0] == 0 or np.all(P[:, 2:] == P[0, 2:]))


class _EquilibriumEvaluator:
    """The compiled evaluations of an equilibrium branch of the gear in V (i = 0) or Fz (i = 1)
    at fixed other parameters p: ``evaluator(y)`` gives f and [f_x | f_p_i] at y = (x, p_i)
    (:meth:`MLGProblem.equilibrium_evaluator`), :meth:`newton_update` one Newton iteration of
    the continuation. The kernel vector of p is built and validated once."""

    def __init__(self, problem: "MLGProblem", p: np.ndarray, i: int) -> None:
        self._problem = problem
        self._p = np.array(p, dtype=float)
        self._i = i
        self._k = problem._k(self._p)
        self._rhs = np.empty(8)

    def __call__(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self._problem._check_operating_value(self._p, self._i, float(y[-1]))
        out = np.empty(7)
        aug = np.empty((7, 8))
        rhs_jac_augmented_kernel(y, self._k, self._i, out, aug)
        return out, aug

    def newton_update(self, y: np.ndarray, y_prev: np.ndarray, t: np.ndarray, w: np.ndarray,
                      ds: float) -> tuple[np.ndarray, float, float, bool]:
        """One Newton iteration of the pseudo-arclength continuation in one compiled call
        (:func:`reduced_model.equations.augmented_newton_update`: the evaluation at y, the
        bordered system [DF; t^T] dy = (-f, ds - (w t) . (y - y_prev)) solved, y += dy in
        place), the arithmetic of palc's loop over ``__call__`` and the bordered solve, with
        unit weights w. Returns ``(DF, upd, rel, finite)`` (see
        :class:`continuation.palc.PALCProblem`); raises ParameterError where
        y[-1] is outside its range, numpy.linalg.LinAlgError for a singular bordered matrix."""
        self._problem._check_operating_value(self._p, self._i, float(y[-1]))
        out = np.empty(7)
        aug = np.empty((7, 8))
        upd, rel, finite = augmented_newton_update(y, y_prev, t, w, float(ds), self._k, self._i,
                                                   out, aug, self._rhs)
        return aug, upd, rel, finite


#: The evaluations of :class:`MLGProblem` a subclass may override to change the equations.
_EVALUATIONS = ("f", "_all", "f_fx", "fx", "f_fx_fp", "f_fx_fp2", "fp")

#: The probe state of :meth:`MLGProblem._check_inherited` (every angle, rate and lambda
#: non-zero: rad, rad/s, m).
_PROBE_STATE = np.array([[0.03, 0.01, 0.01, 2.0, 1.0, 1.0, 0.005]])


class MLGProblem(ODEProblem):
    """The reduced MLG model as a continuation problem.

    The parameter vector is ``(V, Fz, <every numeric Parameters field>)`` with the units of
    :class:`Parameters` (mu, rho, phi0 in degrees). Derivatives with respect to V and Fz are
    exact (generated kernels); with respect to other parameters, central differences.
    Non-numeric fields (choices of model form) are taken from ``params`` and fixed. The
    exact deadzone of the torsion link's freeplay (freeplay_psi > 0, freeplay_smoothing = 0) is
    refused with a ParameterError (continuation needs a smooth right-hand side).

    Parameters
    ----------
    params : Parameters
        Base parameter set (its values fill ``p0``).
    V, Fz : float
        Default operating point [m/s], [N].
    """

    #: time in seconds: periods [s], frequencies [Hz]
    time_unit = "s"
    #: a subclass that overrides only ``f`` sets this to take every derivative by central
    #: differences of its ``f`` (otherwise it must override ``_all``, see
    #: :meth:`_check_inherited`)
    finite_difference_derivatives = False

    def __init__(self, params: Parameters | None = None, V: float = 40.0, Fz: float = 2e5):
        self.params = params or Parameters()
        require_smooth_freeplay(self.params)
        self.n = 7
        self.param_names = ("V", "Fz") + _MLG_FIELDS
        self.p0 = np.array([V, Fz] + [getattr(self.params, f) for f in _MLG_FIELDS])
        self._cache = _KCache()
        # psi' = psi_rate, delta' = delta_rate, beta' = beta_rate (eqs. 2.1-2.3)
        self.kinematic = ((0, 3), (1, 4), (2, 5))

    # --------------------------------------------------------------- parameters
    def _cached(self, p: np.ndarray) -> _KCache:
        # keyed by the bytes of the Table 1 part (a -0.0 for 0.0 only costs a rebuild)
        key = np.ascontiguousarray(p[2:], dtype=float).tobytes()
        c = self._cache
        if c.key != key:
            vals = np.frombuffer(key, dtype=float)
            params = dataclasses.replace(self.params,
                                         **{f: float(v) for f, v in zip(_MLG_FIELDS, vals)})
            require_smooth_freeplay(params)
            system = MLGSystem(params)
            c.key, c.params, c.system = key, params, system
            c.k = system.k(1.0, 0.0)
        return c

    def parameters_at(self, p: np.ndarray) -> Parameters:
        """The :class:`Parameters` of a parameter vector (validated; cached for the last
        Table 1 part seen)."""
        return self._cached(p).params

    def system_at(self, p: np.ndarray) -> MLGSystem:
        """The :class:`MLGSystem` of the Table 1 part of a parameter vector (cached)."""
        return self._cached(p).system

    def with_values(self, **values: float) -> np.ndarray:
        """p0 with some entries replaced by name."""
        p = self.p0.copy()
        for name, v in values.items():
            p[self.index(name)] = v
        return p

    def straight_rolling(self, p: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
        """The straight-rolling equilibrium (7,) at p (Newton from x0, default x = 0)."""
        from gear.parameters import operating_envelope

        from .equilibrium import straight_rolling

        with operating_envelope(None):      # the model's domain, not the user envelope
            x = straight_rolling(self.system_at(p), float(p[0]), float(p[1]), x0).x
        if type(self).f is not MLGProblem.f:
            self._check_inherited(p, "straight_rolling", x)
        return x

    def check_parameters(self, p: np.ndarray) -> None:
        self._k(p)

    def _k(self, p: np.ndarray) -> np.ndarray:
        k = self._cached(p).k.copy()
        v, fz = float(p[0]), float(p[1])
        if not _operating_value_allowed(0, v):
            raise ParameterError(f"V = {v!r} m/s is outside the allowed range (0, inf) m/s")
        if not _operating_value_allowed(1, fz):
            raise ParameterError(f"Fz = {fz!r} N is outside the allowed range [0, inf) N")
        k[0], k[1] = v, fz
        return k

    def _check_operating_value(self, p: np.ndarray, i: int, a: float) -> None:
        """Raise the ParameterError of :meth:`check_parameters` where V (i = 0) or Fz (i = 1)
        = a is outside its range, the other parameters those of p (a cheap test first)."""
        if not _operating_value_allowed(i, a):
            q = np.array(p, dtype=float)
            q[i] = a
            self.check_parameters(q)

    # --------------------------------------------------------------- evaluations
    def f(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        out = np.empty_like(X)
        rhs_many_kernel(X, self._k(p), out)
        return out

    def _all(self, X: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One kernel call: f, df/dx and df/d(V, Fz) at states X (for a subclass that
        overrides only ``f``: checked against it, or central differences of it, see
        :meth:`_check_inherited`)."""
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        if type(self).f is not MLGProblem.f:
            if self.finite_difference_derivatives:
                return (self.f(X, p), ODEProblem.fx(self, X, p),
                        np.stack([ODEProblem.fp(self, X, p, i) for i in (0, 1)], axis=-1))
        N = X.shape[0]
        out = np.empty((N, 7))
        J = np.empty((N, 7, 7))
        Jp = np.empty((N, 7, 2))
        rhs_jac_many_kernel(X, self._k(p), out, J, Jp)
        return out, J, Jp

    def f_fx(self, X: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._inherits_compiled("f_fx"):
            self._check_inherited(p, "f_fx")
        out, J, _ = self._all(X, p)
        return out, J

    def fx(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        if self._inherits_compiled("fx"):
            self._check_inherited(p, "fx")
        return self._all(X, p)[1]

    def f_fx_fp(self, X: np.ndarray, p: np.ndarray, i: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if i > 1:
            return super().f_fx_fp(X, p, i)
        if self._inherits_compiled("f_fx_fp"):
            self._check_inherited(p, "f_fx_fp")
        out, J, Jp = self._all(X, p)
        return out, J, Jp[:, :, i]

    def fp(self, X: np.ndarray, p: np.ndarray, i: int) -> np.ndarray:
        if i > 1:
            return super().fp(X, p, i)
        if self._inherits_compiled("fp"):
            self._check_inherited(p, "fp")
        return self._all(X, p)[2][:, :, i]

    def f_fx_fp2(self, X: np.ndarray, p: np.ndarray, i: int, j: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        # V and Fz: both derivatives from the one kernel call (for a subclass with its own
        # equations, or another parameter, the generic path through its methods)
        if i > 1 or j > 1 or not self._own_equations():
            return super().f_fx_fp2(X, p, i, j)
        out, J, Jp = self._all(X, p)
        return out, J, Jp[:, :, i], Jp[:, :, j]

    def _inherits_compiled(self, name: str) -> bool:
        """Whether the evaluation ``name``, inherited by a subclass with its own ``f``, still
        computes the compiled reduced model (``_all`` inherited, no finite differences)."""
        cls = type(self)
        return (cls.f is not MLGProblem.f and cls._all is MLGProblem._all
                and getattr(cls, name) is getattr(MLGProblem, name)
                and not self.finite_difference_derivatives)

    def _check_inherited(self, p: np.ndarray, name: str, X: np.ndarray | None = None) -> None:
        """Raise a VariantError where a subclass's ``f`` disagrees with the compiled equations
        that its inherited ``name`` computes: at the probe state :data:`_PROBE_STATE`, df/dx and
        df/d(V, Fz) by central differences of its f against the compiled ones (each column to
        1e-5 of its largest entry), and for the evaluations that return f (``name`` with
        ``f``) and straight rolling (the states X) the values (1e-9 relative, 1e-12
        absolute); once per Table 1 part of p. A probe cannot see a change confined to
        elsewhere in the state space: a variant overrides ``_all`` (f, df/dx, df/d(V, Fz)),
        and ``straight_rolling`` where its equilibrium moves, or sets
        :attr:`finite_difference_derivatives`."""
        key = (np.ascontiguousarray(p[2:], dtype=float).tobytes(), name, X is None)
        if key in getattr(self, "_checked", set()):
            return
        Y = _PROBE_STATE if X is None else np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        f, J, Jp = MLGProblem._all(self, Y, p)
        err, what = 0.0, ""
        if X is None:
            fd = (ODEProblem.fx(self, Y, p),
                  np.stack([ODEProblem.fp(self, Y, p, i) for i in (0, 1)], axis=-1))
            for a, b, label in ((fd[0], J, "df/dx"), (fd[1], Jp, "df/d(V, Fz)")):
                scale = np.maximum(np.abs(a).max(axis=1, keepdims=True),
                                   np.abs(b).max(axis=1, keepdims=True))
                rel = np.max(np.abs(a - b) / np.maximum(scale, 1e-300))
                if rel > 1e-5 and rel > err:
                    err, what = rel, f"{label} (relative {rel:.3g})"
        if name.startswith("f_") or X is not None:
            d = np.abs(self.f(Y, p) - f)
            if not np.all(d <= 1e-9 * np.abs(f) + 1e-12):
                err, what = 1.0, f"f (by up to {d.max():.3g})"
        if what:
            raise VariantError(
                f"{type(self).__name__} overrides f, but its inherited {name} computes the "
                f"reduced model's equations, whose {what} differ from its f at a probe state: "
                "override _all (f, df/dx, df/d(V, Fz)) and straight_rolling if the equilibrium "
                "moves, or set finite_difference_derivatives = True")
        self._checked = getattr(self, "_checked", set()) | {key}

    def _own_equations(self) -> bool:
        """Whether the evaluations (f and its derivatives) are this class's own: a subclass
        that overrides one changes the equations, and the compiled shortcuts that call the
        kernels directly (:meth:`equilibrium_evaluator`, :meth:`hopf_jacobians`) must then not
        be taken."""
        cls = type(self)
        return all(getattr(cls, name) is getattr(MLGProblem, name) for name in _EVALUATIONS)

    def equilibrium_evaluator(self, p: np.ndarray, i: int
                              ) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None:
        """f and [f_x | f_p_i] at y = (x, p_i) in one compiled call, for the continuation in
        V (i = 0) or Fz (i = 1); None for the other parameters (the generic path).

        The kernel vector of p is built and validated once; each call only sets the
        continuation parameter in it (and checks its range, raising the ParameterError of
        :meth:`check_parameters`). The evaluator also does a whole Newton iteration of the
        continuation in one compiled call (``newton_update``, see
        :class:`_EquilibriumEvaluator`). A subclass that overrides one of the evaluations (it
        changes the model's equations, which this call bypasses) gets None: the generic path
        through its own methods.
        """
        if i > 1 or not self._own_equations():
            return None
        return _EquilibriumEvaluator(self, p, i)

    def hopf_jacobians(self, x: np.ndarray, q: np.ndarray, i: int, hx: float, ha: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The derivatives of a Newton iteration on the Hopf system (see
        :meth:`ODEProblem.hopf_jacobians`) in one compiled call for a Hopf point in V (i = 0)
        or Fz (i = 1): the same numbers as the default's three calls."""
        if i > 1 or not self._own_equations():
            return super().hopf_jacobians(x, q, i, hx, ha)
        k = self._k(q)
        for a in (float(q[i]) + ha, float(q[i]) - ha):
            self._check_operating_value(q, i, a)
        f, fa = np.empty(7), np.empty(7)
        Js = np.empty((15, 7, 7))
        J_plus, J_minus = np.empty((7, 7)), np.empty((7, 7))
        hopf_jacobians_kernel(np.ascontiguousarray(x, dtype=float), k, i, float(hx), float(ha),
                              f, Js, fa, J_plus, J_minus)
        return f, Js, fa, J_plus, J_minus

    def observables(self, X: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
        """psi [deg], delta~ and beta~ [mm] (strut-bottom deflections), lambda [mm]."""
        return observables(X, self.system_at(p).geometry)

    def observables_many(self, X: np.ndarray, P: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`observables` of M orbits X (M, N, 7) in one pass where they share the gear
        (every parameter but V and Fz); otherwise one call per orbit."""
        if not _same_gear(P) or X.shape[0] == 0:
            return super().observables_many(X, P)
        obs = self.observables(X.reshape(-1, X.shape[-1]), P[0])
        return {k: v.reshape(X.shape[:2]) for k, v in obs.items()}

    # --------------------------------------------------------------- hooks
    def classify_orbit(self, X: np.ndarray, p: np.ndarray) -> str:
        """The shimmy type of an orbit: the DoF with the largest oscillation-energy share."""
        return dominant_dof_of_orbit(X, self.parameters_at(p))

    def classify_orbits(self, X: np.ndarray, P: np.ndarray) -> list[str]:
        """:meth:`classify_orbit` of M orbits X (M, N, 7) sharing the gear, vectorised (the
        same energy shares, see :func:`gear.dof.energy_shares`)."""
        if not _same_gear(P) or X.shape[0] == 0:
            return super().classify_orbits(X, P)
        return dominant_dofs_of_orbits(X, self.parameters_at(P[0]))

    def classify_mode(self, eigenvalue: complex, eigenvector: np.ndarray, x: np.ndarray,
                      p: np.ndarray) -> str:
        """The DoF with the largest share in a critical eigenvector
        (:func:`gear.dof.modal_participation`, at Fz = p[1])."""
        return dominant_dof_of_mode(eigenvalue, eigenvector, self.parameters_at(p), float(p[1]))

    def mode_family(self, eigenvalue: complex, x: np.ndarray, p: np.ndarray) -> str:
        """The uncoupled DoF the mode descends from (followed to Fz = 0, see
        :func:`reduced_model.linear.mode_families`); '' if that cannot be followed."""
        from gear.parameters import operating_envelope

        from .errors import ConvergenceError
        from .linear import mode_families

        try:
            # an internal step of an analysis (e.g. slices continued beyond the window): the
            # operating envelope guards user input, not the model's domain (V > 0, Fz >= 0)
            with operating_envelope(None):
                return mode_families(self.system_at(p), float(p[0]), float(p[1]),
                                     np.array([eigenvalue]))[0]
        except ConvergenceError:
            return ""

    def describe(self, name: str, value: float) -> str:
        unit = _UNITS.get(name) or Parameters.unit(name) if name in _MLG_FIELDS else \
            _UNITS.get(name, "")
        return f"{name} = {value:.6g}" + (f" {unit}" if unit else "")

    def units(self) -> dict[str, str]:
        """V [m/s], Fz [N], every Table 1 field's unit, and the observables: psi [deg],
        delta, beta and lambda [mm], frequencies [Hz] (:func:`gear_units`)."""
        return gear_units()

    def spec(self) -> dict | None:
        """Rebuilds the same problem after a saved result is loaded (``reduced_model`` imported;
        see :mod:`continuation.registry`). A subclass has none unless it defines its own."""
        if type(self) is not MLGProblem:
            return None
        return {"kind": SPEC_KIND, "module": __name__,
                "args": {"params": to_jsonable(self.params), "V": float(self.p0[0]),
                         "Fz": float(self.p0[1])}}


def _rebuild(args: dict) -> MLGProblem:
    """:class:`MLGProblem` from the ``args`` of its spec (ValueError for damaged ones)."""
    params = from_jsonable(Parameters, args["params"])
    return MLGProblem(params, V=float(args["V"]), Fz=float(args["Fz"]))


register_problem(SPEC_KIND, _rebuild)
