"""Special points of branches: typed records that carry what a restart needs.

Every special point knows where it is (``index`` on its branch, the continuation parameter
``param_name`` = ``param``, the full parameter vector ``p``) and, by type, what continuing from
it takes, so that no analysis locates a point twice or builds a restart by hand:

* :class:`EquilibriumPoint` - a fold (``LP``), branch point (``BP``) or end (``EP``) of an
  equilibrium branch: the state, the eigenvalues and the unit tangent of the branch there (the
  tangent is what branch switching at a BP turns away from).
* :class:`HopfPoint` - a Hopf point (``H``) located on its defining system: the equilibrium,
  omega, the critical eigenvector q (A q = i omega q, |q| = 1), the first Lyapunov
  coefficient; what starts a cycle branch or a Hopf curve. The same type serves every model.
* :class:`CyclePoint` - a point of a cycle branch (``LPC`` fold of cycles, ``TR`` torus,
  ``PD`` period doubling, ``BP`` branch point of cycles, ``EP`` end): the collocation mesh and
  profile of the orbit, its period and Floquet multipliers (and the torus angle at a TR point);
  what starts a two-parameter curve, a period-doubled branch or a switched branch.
* :class:`Codim2Point` - a codimension-two point on a curve (``HH``, ``DH``, ``ZH``, ``BT``,
  ``CP``): where it is (both parameters, the state, the parameter vector); a BT point starts
  the Hopf and the fold curve through it.

A point taken from a branch with ``branch.point(type, k)`` is bound to the branch's problem
(a transient field, not saved); :func:`~continuation.continuation` needs that
binding (or ``problem=``) to continue from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .io import TRANSIENT, to_jsonable

__all__ = ["SpecialPoint", "EquilibriumPoint", "HopfPoint", "CyclePoint", "Codim2Point",
           "POINT_TYPES", "TORUS"]

#: The label of the torus (Neimark-Sacker) bifurcation, everywhere (branches, curves, JSON).
TORUS = "TR"

#: Labels of special points and what they mean.
POINT_TYPES: dict[str, str] = {
    "H": "Hopf point", "LP": "fold of equilibria", "BP": "branch point",
    "LPC": "fold of cycles", "TR": "torus bifurcation", "PD": "period doubling",
    "EP": "end point",
}

_SUMMARY_SKIP = ("x", "p", "q", "mesh", "profile", "tangent", "eigenvalues", "problem",
                 "settings", "problem_spec")


@dataclass(frozen=True, kw_only=True, repr=False)
class SpecialPoint:
    """Common part of every special point of a one-parameter branch.

    Attributes
    ----------
    type : str
        One of :data:`POINT_TYPES`.
    index : int
        Index of the nearest stored point of the branch.
    param_name : str
        The continuation parameter.
    param : float
        Its value at the point.
    p : ndarray
        The full parameter vector at the point.
    x : ndarray (n,)
        The equilibrium (equilibrium and Hopf points) or the orbit's first node (cycles).
    located : bool
        Whether the event location converged.
    problem : ODEProblem or None
        The problem the point belongs to (transient: not saved; set by ``branch.point``,
        also on a loaded branch whose problem could be rebuilt, see :mod:`.registry`).
    settings : ContinuationSettings or None
        The settings of the branch it was found on (transient; restarts inherit its window).
    """

    type: str
    index: int
    param_name: str
    param: float
    p: np.ndarray
    x: np.ndarray
    located: bool = True
    problem: Any = field(default=None, compare=False, repr=False, metadata=TRANSIENT)
    settings: Any = field(default=None, compare=False, repr=False, metadata=TRANSIENT)
    #: the spec of the branch's problem (transient; set by ``branch.point`` for messages)
    problem_spec: str = field(default="", compare=False, repr=False, metadata=TRANSIENT)

    def summary(self) -> dict:
        """JSON-ready record of the scalar attributes (no states, meshes or vectors)."""
        out: dict[str, Any] = {"type": self.type, self.param_name: self.param,
                               "param": self.param}
        for name in self.__dataclass_fields__:
            if name in _SUMMARY_SKIP or name in ("type", "param", "param_name", "index"):
                continue
            out[name] = to_jsonable(getattr(self, name))
        out["period"] = to_jsonable(getattr(self, "period", math.nan))
        return out

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.type} at {self._where()}{self._details()})"

    def _where(self) -> str:
        prob = self.problem
        try:
            return prob.describe(self.param_name, float(self.param)) if prob is not None \
                else f"{self.param_name} = {self.param:.6g}"
        except Exception:  # noqa: BLE001 - a repr never raises
            return f"{self.param_name} = {self.param:.6g}"

    def _unit(self, name: str) -> str:
        prob = self.problem
        try:
            unit = dict(prob.units()).get(name, "") if prob is not None else ""
        except Exception:  # noqa: BLE001 - a repr never raises
            unit = ""
        return f" {unit}" if unit else ""

    def _time_unit(self) -> str:
        unit = getattr(self.problem, "time_unit", "") if self.problem is not None else ""
        return f" {unit}" if unit else ""

    def _details(self) -> str:
        return "" if self.located else ", not located"

    def value(self, name: str) -> float:
        """The value of any parameter at the point (needs the bound problem)."""
        if self.problem is None:
            from .errors import ParameterError
            from .registry import unbound_message
            raise ParameterError(unbound_message(self.problem_spec, "this point"))
        return float(self.p[self.problem.index(name)])


@dataclass(frozen=True, kw_only=True, repr=False)
class EquilibriumPoint(SpecialPoint):
    """A fold (LP), branch point (BP) or end point (EP) of an equilibrium branch.

    Attributes
    ----------
    eigenvalues : ndarray (n,) complex
        Eigenvalues of f_x at the point.
    tangent : ndarray (n + 1,)
        Unit tangent of the branch (state, parameter) there.
    """

    eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    tangent: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def period(self) -> float:
        """nan: an equilibrium has no period."""
        return math.nan


@dataclass(frozen=True, kw_only=True, repr=False)
class HopfPoint(SpecialPoint):
    """A Hopf point: equilibrium with a pair of eigenvalues +-i omega.

    Attributes
    ----------
    omega : float
        Angular frequency of the critical pair [rad per time unit of the problem].
    q : ndarray (n,) complex
        Critical eigenvector (A q = i omega q, q^H q = 1).
    lyapunov : float
        First Lyapunov coefficient (Kuznetsov's normalisation q^H q = 1, p^H q = 1); < 0
        supercritical (stable cycles born), > 0 subcritical; nan if not computed.
    residual : float
        Max-norm of the defining system at the solution (nan if not located).
    dominant_dof : str
        The problem's label of the critical mode (``classify_mode`` hook; '' if none).
    mode_family : str
        The problem's second label of the mode (``mode_family`` hook; '' if none).
    """

    omega: float = math.nan
    q: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    lyapunov: float = math.nan
    residual: float = math.nan
    dominant_dof: str = ""
    mode_family: str = ""

    @property
    def freq_hz(self) -> float:
        """omega / (2 pi) [cycles per time unit of the problem]."""
        return self.omega / (2 * math.pi)

    @property
    def period(self) -> float:
        """2 pi / omega (time units of the problem)."""
        return 2 * math.pi / self.omega if self.omega else math.inf

    @property
    def criticality(self) -> str:
        """'supercritical', 'subcritical' or 'degenerate' (l1 zero or not computed)."""
        if not math.isfinite(self.lyapunov) or self.lyapunov == 0.0:
            return "degenerate"
        return "supercritical" if self.lyapunov < 0 else "subcritical"

    @property
    def kind(self) -> str:
        """Deprecated alias of :attr:`criticality` (one release)."""
        return self.criticality

    def summary(self) -> dict:
        out = super().summary()
        out.update(freq_hz=self.freq_hz, criticality=self.criticality,
                   kind=self.criticality)          # "kind": the old key, one release
        return out

    def _details(self) -> str:
        out = f", f = {self.freq_hz:.6g}{self._unit('freq_hz')}, {self.criticality}"
        if math.isfinite(self.lyapunov):
            out += f" (l1 = {self.lyapunov:.3g})"
        if self.dominant_dof:
            out += f", {self.dominant_dof}"
        return out + super()._details()


@dataclass(frozen=True, kw_only=True, repr=False)
class CyclePoint(SpecialPoint):
    """A special point of a cycle branch, with the orbit it sits on.

    Attributes
    ----------
    period : float
        Period (time units of the problem).
    ncol : int
        Collocation points per mesh interval.
    mesh : ndarray (NTST + 1,)
        Mesh of the orbit on [0, 1].
    profile : ndarray (NTST NCOL + 1, n)
        Node values of the orbit.
    multipliers : ndarray (n,) complex
        Floquet multipliers, by decreasing modulus.
    dominant_dof : str
        The problem's label of the orbit (``classify_orbit`` hook).
    torus_angle : float
        |arg| of the critical multipliers at a TR point [rad] (nan otherwise).
    tangent : ndarray (NTST NCOL n + 2,)
        Unit tangent of the branch at the point, on the point's mesh (unknowns: nodes, period,
        parameter); empty where not known. Branch switching at a BP turns away from it.
    """

    period: float = math.nan
    ncol: int = 4
    mesh: np.ndarray = field(default_factory=lambda: np.zeros(0))
    profile: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    dominant_dof: str = ""
    torus_angle: float = math.nan
    tangent: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def _details(self) -> str:
        out = f", T = {self.period:.6g}{self._time_unit()}"
        if self.multipliers.size:
            mods = np.sort(np.abs(self.multipliers))
            trivial = int(np.argmin(np.abs(mods - 1.0)))
            n_out = int(np.sum(np.delete(mods, trivial) > 1.0 + 1e-9))
            out += ", stable" if n_out == 0 else f", {n_out} multiplier(s) outside"
        if math.isfinite(self.torus_angle):
            out += f", torus angle {self.torus_angle:.4g} rad"
        if self.dominant_dof:
            out += f", {self.dominant_dof}"
        return out + super()._details()


@dataclass(frozen=True, kw_only=True, repr=False)
class Codim2Point:
    """A codimension-two point on a two-parameter curve.

    Attributes
    ----------
    type : str
        'HH' (double Hopf), 'DH' (degenerate Hopf / Bautin), 'ZH' (fold-Hopf / zero-Hopf),
        'BT' (Bogdanov-Takens), 'CP' (cusp).
    a, b : float
        Values of the two parameters.
    index : int
        Index of the nearest stored curve point.
    freq_hz : float
        Frequency of the critical pair [cycles per time unit].
    freq2_hz : float
        Frequency of the second critical pair at an HH point [cycles per time unit]
        (nan otherwise).
    lyapunov : float
        First Lyapunov coefficient there.
    located : bool
        Whether the location converged.
    x : ndarray (n,)
        The equilibrium there (empty for points from older files).
    p : ndarray
        The full parameter vector there (empty for points from older files).
    param_names : (str, str)
        The names of a and b (empty for points from older files).
    problem, settings
        The curve's problem and settings (transient; set by ``curve.point``).
    """

    type: str
    a: float
    b: float
    index: int
    freq_hz: float = math.nan
    freq2_hz: float = math.nan
    lyapunov: float = math.nan
    located: bool = True
    x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    p: np.ndarray = field(default_factory=lambda: np.zeros(0))
    param_names: tuple[str, ...] = ()
    problem: Any = field(default=None, compare=False, repr=False, metadata=TRANSIENT)
    settings: Any = field(default=None, compare=False, repr=False, metadata=TRANSIENT)

    def __repr__(self) -> str:
        out = f"Codim2Point({self.type} at ({self.a:.6g}, {self.b:.6g})"
        if math.isfinite(self.freq_hz):
            out += f", f = {self.freq_hz:.6g}"
        if math.isfinite(self.freq2_hz):
            out += f" and {self.freq2_hz:.6g}"
        return out + ("" if self.located else ", not located") + ")"

    def summary(self) -> dict:
        """JSON-ready record of the scalar attributes (no state or parameter vector)."""
        return {k: v for k, v in to_jsonable(self).items() if k not in ("x", "p")}
