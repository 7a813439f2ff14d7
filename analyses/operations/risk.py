"""Shimmy risk along an operating path: continuation in the path's arc length and a risk table.

:func:`analyze_path` treats a take-off or landing run (or any path in the (V, Fz) plane) as a
one-parameter problem in its arc length s (:class:`~analyses.operations.problem.PathProblem`):

1. straight rolling is continued along the whole path; every Hopf point is located on the Hopf
   defining system in s, i.e. exactly where the path crosses a Hopf curve of the (V, Fz) plane;
2. periodic orbits are continued in s from every Hopf point (folds LPC, torus points TR and
   period doublings PD are located in s, i.e. where the path crosses those curves);
3. branches not connected to a Hopf point on the path (isolas, branches born beyond its ends)
   are found by simulation from several initial conditions at points along the path and
   continued from the simulated orbit in both directions.

Steps 2 and 3 are :func:`analyses.discovery.periodic_branches`. The result,
:class:`PathRisk`, holds the branches and a table of :class:`RiskInterval`\\ s in the order the
path is travelled:

* ``straight_rolling_unstable`` - straight rolling is unstable (any perturbation grows); the
  dominant DoF and frequencies are those of the growing modes;
* ``stable_shimmy`` - a stable periodic orbit (shimmy of the interval's type) exists while
  straight rolling is unstable: the gear shimmies;
* ``hysteresis`` - a stable periodic orbit coexists with stable straight rolling: a large
  enough perturbation (a bump, heavy braking, a hard landing) starts shimmy that persists;
* ``no_stable_orbit`` - straight rolling is unstable and no stable periodic orbit was found
  (quasi-periodic motion past a torus bifurcation, or an attractor the search missed);
* ``not_searched`` - straight rolling is unstable, no branch from a Hopf point has a stable
  orbit there, and the orbit search by simulation (isolas) was not run: whether a stable orbit
  exists is not known.

Each shimmy interval has its frequency and amplitude ranges (psi [deg], strut-bottom
deflections delta~ and beta~ [mm]) from the orbits of the branch.

Every result has a ``status`` (:class:`~continuation.Status`): ``completed`` only
when straight rolling, every branch and the orbit search ran to their ends. An interruption
(Ctrl-C) stops the analysis; the partial result has status ``interrupted``. The verdicts
(:attr:`PathRisk.shimmy_free`, :attr:`PathRisk.straight_rolling_stable`) are None for a result
that is not complete.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from continuation import (
    ContinuationSettings,
    CycleBranch,
    EquilibriumBranch,
    HopfPoint,
    Status,
    Window,
    continuation,
    interrupt,
)
from continuation.branch import true_runs
from continuation.settings import worst_status
from gear.model import Model
from gear.parameters import Parameters
from reduced_model.errors import ConvergenceError, ParameterError
from reduced_model.io import Saved, to_jsonable
from reduced_model.model import ReducedModel

from ..discovery import OrbitSearch, periodic_branches
from ..proximity import ON_CURVE_TOL, distance_to_polyline
from .paths import OperatingPath
from ..steps import PATH_CYCLES, PATH_EQUILIBRIA, window_settings
from .problem import PathProblem

__all__ = [
    "ISOLA_STARTS",
    "RISK_KINDS",
    "CrossingCurves",
    "PathEvent",
    "PathRisk",
    "PlaneCurve",
    "RiskInterval",
    "analyze_path",
    "crossing_curves",
    "status_along",
]

#: Initial offsets from straight rolling tried by the isola search [deg].
ISOLA_STARTS: tuple[dict[str, float], ...] = (
    {"psi": 10.0}, {"psi": 2.0}, {"delta": 3.0}, {"delta": 1.0}, {"beta": 1.0})

#: The kinds of risk interval, in the order they are listed at one s.
RISK_KINDS = ("straight_rolling_unstable", "stable_shimmy", "hysteresis", "no_stable_orbit",
              "not_searched")

_BOUND_TYPES = ("H", "LPC", "TR", "PD", "BP")


@dataclass(frozen=True)
class PathEvent:
    """A bifurcation point on the path.

    Attributes
    ----------
    type : str
        'H' (Hopf of straight rolling), 'LPC' (fold of cycles), 'TR' (torus), 'PD' (period
        doubling), 'BP' (branch point of cycles).
    s : float
        Arc length [m/s].
    V, Fz : float
        Operating point [m/s], [N].
    freq_hz : float
        Frequency of the critical mode or orbit [Hz].
    dominant_dof : str
        Shimmy type at the point (energy share of the mode / orbit).
    branch : int
        Index of the periodic-orbit branch (-1 for a Hopf point of straight rolling).
    detail : str
        'supercritical' / 'subcritical' for Hopf points, '' otherwise.
    psi_amp_deg : float
        Half peak-to-peak psi of the orbit at the point [deg] (0 for a Hopf point).
    """

    type: str
    s: float
    V: float
    Fz: float
    freq_hz: float
    dominant_dof: str
    branch: int
    detail: str = ""
    psi_amp_deg: float = 0.0

    def to_dict(self) -> dict:
        """JSON-ready record."""
        return {"type": self.type, "s": self.s, "v": self.V, "fz": self.Fz,
                "freq_hz": _json_num(self.freq_hz), "dominant_dof": self.dominant_dof,
                "branch": self.branch, "detail": self.detail,
                "psi_amp_deg": _json_num(self.psi_amp_deg)}


@dataclass(frozen=True)
class RiskInterval:
    """One row of the risk table: a stretch of the path and what can happen on it.

    Attributes
    ----------
    category : str
        One of :data:`RISK_KINDS` (``kind`` before: read from old files, and a read-only
        alias for one release).
    dominant_dof : str
        'psi', 'delta' or 'beta': type of the shimmy (or of the fastest-growing mode, for
        ``straight_rolling_unstable``); '' for ``no_stable_orbit`` and ``not_searched``.
    s_start, s_end : float
        Arc length where the interval starts and ends along the path [m/s] (s_start < s_end).
    v_start, v_end : float
        Forward velocity at the start and end [m/s] (v_start > v_end on a landing).
    fz_start, fz_end : float
        Vertical force at the start and end [N].
    freq_hz : (float, float)
        Smallest and largest frequency over the interval [Hz] (orbit frequencies 1/T, or the
        imaginary parts of the unstable eigenvalues / 2 pi).
    psi_amp_deg, delta_amp_mm, beta_amp_mm : (float, float)
        Ranges of the half peak-to-peak amplitude of psi [deg] and of the strut-bottom
        deflections delta~, beta~ [mm] (nan for intervals without an orbit).
    branch : int
        Periodic-orbit branch the interval belongs to (-1: straight rolling or none).
    bounded_by : (str, str)
        What ends the interval at each side: 'H', 'LPC', 'TR', 'PD', 'BP' (located
        bifurcation points), 'path' (an end of the path), 'type' (the dominant DoF changes)
        or 'stability' (straight rolling changes stability at a Hopf point of another mode).
    """

    _renamed_fields: ClassVar[dict[str, str]] = {"kind": "category"}

    category: str
    dominant_dof: str
    s_start: float
    s_end: float
    v_start: float
    v_end: float
    fz_start: float
    fz_end: float
    freq_hz: tuple[float, float]
    psi_amp_deg: tuple[float, float]
    delta_amp_mm: tuple[float, float]
    beta_amp_mm: tuple[float, float]
    branch: int
    bounded_by: tuple[str, str]

    @property
    def kind(self) -> str:
        """Deprecated alias of :attr:`category` (one release)."""
        return self.category

    def to_dict(self) -> dict:
        """The record of ``mlg-shimmy path --json``: ``v_start``, ``v_end``, ``category``,
        ``dominant_dof``, ``freq_hz`` ([min, max]) and the other fields (``kind``, the old
        name of ``category``, kept for one release)."""
        return {"v_start": self.v_start, "v_end": self.v_end, "category": self.category,
                "kind": self.category,
                "dominant_dof": self.dominant_dof, "freq_hz": _json_pair(self.freq_hz),
                "fz_start": self.fz_start, "fz_end": self.fz_end, "s_start": self.s_start,
                "s_end": self.s_end, "psi_amp_deg": _json_pair(self.psi_amp_deg),
                "delta_amp_mm": _json_pair(self.delta_amp_mm),
                "beta_amp_mm": _json_pair(self.beta_amp_mm),
                "branch": self.branch, "bounded_by": list(self.bounded_by)}


def _json_num(x: float) -> float | None:
    """A float for JSON: None for nan / inf (JSON has no NaN)."""
    return float(x) if math.isfinite(x) else None


def _json_pair(a: tuple[float, float]) -> list[float | None] | None:
    """A (min, max) range for JSON, or None if it is undefined (no orbit)."""
    return [float(a[0]), float(a[1])] if all(map(math.isfinite, a)) else None


@dataclass(frozen=True)
class PathRisk(Saved):
    """Straight rolling, periodic orbits and the risk table along one path.

    Attributes
    ----------
    params : Parameters
        Parameter set.
    path : OperatingPath
        The path.
    equilibria : EquilibriumBranch
        Straight rolling continued in s.
    branches : tuple of CycleBranch
        Periodic-orbit branches in s.
    origins : tuple of str
        How each branch was started ('hopf s=...' or 'simulation s=... init=...').
    events : tuple of PathEvent
        Located bifurcation points on the path, in path order.
    intervals : tuple of RiskInterval
        The risk table, by s_start (of the work finished, if the status is not
        ``completed``).
    notes : tuple of str
        Failures and skipped starts.
    status : Status
        ``completed`` when straight rolling, every branch and the orbit search ran to their
        ends; otherwise the worst status of the parts (``interrupted`` if the user stopped the
        analysis, which then ended there).
    message : str
        What stopped early ('' when complete).
    model : str
        The model analysed (:meth:`gear.model.Model.describe`).
    isolas_searched : bool or None
        Whether the orbit search by simulation (isolas, branches born beyond the path's ends)
        ran: without it a stable orbit on no branch from a Hopf point is not known, so a run
        with no risk found is no verdict (:attr:`shimmy_free` None), an unstable stretch
        with no stable orbit is ``not_searched`` and a stable one ``stable_rolling``. None:
        not recorded (a file saved before the field existed), treated as not searched.
    """

    params: Parameters
    path: OperatingPath
    equilibria: EquilibriumBranch
    branches: tuple[CycleBranch, ...]
    origins: tuple[str, ...]
    events: tuple[PathEvent, ...]
    intervals: tuple[RiskInterval, ...]
    notes: tuple[str, ...] = field(default=())
    status: Status = Status.COMPLETED
    message: str = ""
    model: str = "reduced model"
    isolas_searched: bool | None = None

    # ------------------------------------------------------------------ queries
    @property
    def complete(self) -> bool:
        """Did every part of the analysis run to its end (only then is there a verdict)?"""
        return Status(self.status).complete

    def intervals_of(self, category: str) -> list[RiskInterval]:
        """The intervals of one kind."""
        return [iv for iv in self.intervals if iv.category == category]

    @property
    def straight_rolling_stable(self) -> bool | None:
        """Is straight rolling stable along the whole path? None if the analysis is incomplete
        (no verdict)."""
        if not self.complete:
            return None
        return not self.intervals_of("straight_rolling_unstable")

    @property
    def stable_shimmy_types(self) -> tuple[str, ...]:
        """Types of stable shimmy found somewhere on the path (with or without stable straight
        rolling); of the work finished if the analysis is incomplete."""
        return tuple(sorted({iv.dominant_dof for iv in self.intervals
                             if iv.category in ("stable_shimmy", "hysteresis")}))

    @property
    def shimmy_free(self) -> bool | None:
        """No risk at all: straight rolling stable everywhere and no stable periodic orbit.
        None if the analysis is incomplete, or if it found no risk without the isola search
        (a stable orbit coexisting with stable straight rolling on no branch from a Hopf
        point is not looked for then): no verdict."""
        if not self.complete:
            return None
        if self.intervals:
            return False
        return True if self.isolas_searched else None

    def summary(self) -> dict:
        """JSON-ready: the status, the verdict (null when incomplete), the path, the events and
        the risk table."""
        return {"mu": self.params.mu, "status": str(self.status), "complete": self.complete,
                "message": self.message, "shimmy_free": self.shimmy_free,
                "isolas_searched": self.isolas_searched,
                "straight_rolling_stable": self.straight_rolling_stable,
                "path": {"origin": self.path.origin, "kind": self.path.origin,
                         "description": self.path.description,
                         "inputs": to_jsonable(self.path.inputs),
                         "length": self.path.length},
                "events": [e.to_dict() for e in self.events],
                "intervals": [iv.to_dict() for iv in self.intervals],
                "notes": list(self.notes)}

    def to_csv(self, path: str) -> None:
        """The risk table as CSV, one row per interval, atomically: kind (the category; the
        column keeps its name), type, s, V [m/s],
        Fz [N], frequency [Hz], psi amplitude [deg] and delta~ amplitude [mm] ranges."""
        from continuation.branch import write_csv

        cols: dict[str, list] = {k: [] for k in (
            "kind", "dominant_dof", "s_start", "s_end", "V_start", "V_end", "Fz_start",
            "Fz_end", "freq_min", "freq_max", "psi_amp_min", "psi_amp_max", "delta_amp_min",
            "delta_amp_max")}
        for iv in self.intervals:
            row = (iv.category, iv.dominant_dof, iv.s_start, iv.s_end, iv.v_start, iv.v_end,
                   iv.fz_start, iv.fz_end, *iv.freq_hz, *iv.psi_amp_deg, *iv.delta_amp_mm)
            for k, v in zip(cols, row):
                cols[k].append(v)
        units = {"V_start": "m/s", "V_end": "m/s", "Fz_start": "N", "Fz_end": "N",
                 "freq_min": "Hz", "freq_max": "Hz", "psi_amp_min": "deg",
                 "psi_amp_max": "deg", "delta_amp_min": "mm", "delta_amp_max": "mm"}
        write_csv({k: np.array(v, dtype=object) for k, v in cols.items()}, path, units)

    def table(self) -> str:
        """The risk table as plain text (one row per interval; a last line says so if the
        analysis is incomplete)."""
        rows = [f"{'category':26s} {'type':6s} {'V from':>8s} {'V to':>8s} {'Fz from':>10s} "
                f"{'Fz to':>10s} {'f [Hz]':>13s} {'psi [deg]':>13s} {'delta~ [mm]':>13s}"]
        for iv in self.intervals:
            def rng(a: tuple[float, float], fmt: str = ".2f") -> str:
                if not all(map(math.isfinite, a)):
                    return "-"
                return f"{a[0]:{fmt}}-{a[1]:{fmt}}"
            rows.append(f"{iv.category:26s} {iv.dominant_dof or '-':6s} {iv.v_start:8.3f} "
                        f"{iv.v_end:8.3f} {iv.fz_start:10.4g} {iv.fz_end:10.4g} "
                        f"{rng(iv.freq_hz):>13s} {rng(iv.psi_amp_deg):>13s} "
                        f"{rng(iv.delta_amp_mm, '.3f'):>13s}")
        if not self.complete:
            rows.append(f"INCOMPLETE ({self.status}): {self.message}; the table holds only "
                        "the work finished")
        return "\n".join(rows)



# ============================================================================ analysis
def _eq_settings(L: float) -> ContinuationSettings:
    return window_settings(PATH_EQUILIBRIA, 0.0, L)


def _cycle_settings(L: float, ntst: int, ncol: int, max_steps: int) -> ContinuationSettings:
    # a branch ends at a Hopf point once its orbit has shrunk below 6 % of its largest size
    # (the engine's 3 % lets a coarse step pass through the Hopf point and run back)
    return window_settings(PATH_CYCLES, 0.0, L, max_steps=max_steps, ntst=ntst, ncol=ncol,
                           min_amplitude=0.06)


def analyze_path(params: Parameters, path: OperatingPath, *, ntst: int = 40, ncol: int = 4,
                 isolas: bool = True, isola_points: int = 8,
                 isola_starts: Sequence[dict[str, float]] = ISOLA_STARTS,
                 isola_t_end: float | None = None, max_steps: int = 800,
                 progress: bool = False, model: Model | None = None) -> PathRisk:
    """Continue straight rolling and all periodic orbits along a path; build the risk table.

    Parameters
    ----------
    params : Parameters
        Geometry and Table 1 values (mu, damping, ...).
    path : OperatingPath
        The path; see :mod:`analyses.operations.paths`.
    ntst, ncol : int
        Collocation mesh of the periodic orbits.
    isolas : bool
        Search for branches not born at a Hopf point on the path, by simulation.
    isola_points : int
        Points along the path (evenly spaced in s, away from its ends) where the search runs.
    isola_starts : sequence of dict
        Initial offsets of the search runs (see :data:`ISOLA_STARTS`).
    isola_t_end : float, optional
        Duration of each search run [s] (the last 3 s are analysed; default the model's
        ``isola_t_end``, 15 s); a run that has not settled is continued up to the model's
        ``isola_max_t_end``.
    max_steps : int
        Step limit per branch.
    progress : bool
        Show progress bars.
    model : Model, optional
        The model (:class:`gear.model.Model`; default the reduced model): its continuation
        problem on the path (:class:`PathProblem`) and its isola-search simulations
        (:meth:`~gear.model.Model.probe`).

    Returns
    -------
    PathRisk
        With ``status`` ``completed``, or the partial result of an analysis that stopped early
        (``interrupted``: the user stopped it, and nothing after the interrupt was started).

    Raises
    ------
    ConvergenceError
        If straight rolling cannot be continued from the start of the path.
    """
    model = model or ReducedModel()
    isola_t_end = model.isola_t_end if isola_t_end is None else isola_t_end
    prob = PathProblem(path, params, model=model)
    L = path.length
    p = prob.with_values(s=0.0)
    notes: list[str] = []
    eq = continuation(prob, np.zeros(prob.n), p, "s", settings=_eq_settings(L),
                      progress=progress)
    if eq.param[-1] < L * (1 - 1e-9):
        notes.append(f"straight rolling: {eq.message}")
    if eq.status is Status.INTERRUPTED:
        return _path_risk(prob, eq, (), (), notes, Status.INTERRUPTED, eq.message,
                          searched=bool(isolas and isola_points > 0))

    def simulate_at(s: float, init: dict[str, float]):
        V, Fz = prob.operating_point(s)
        return model.probe(params, V, Fz, isola_t_end, init=init)

    def extend_at(s: float, x0: np.ndarray, duration: float):
        V, Fz = prob.operating_point(s)
        return model.probe(params, V, Fz, duration, x0=x0)

    search = None
    if isolas and isola_points > 0:
        search = OrbitSearch(values=[float(s) for s in np.linspace(0.04 * L, 0.96 * L,
                                                                   int(isola_points))],
                             starts=tuple(isola_starts), simulate_at=simulate_at,
                             t_end=isola_t_end, extend_at=extend_at,
                             max_t_end=model.isola_max_t_end)
    try:
        found = periodic_branches(eq.points("H"), settings=_cycle_settings(L, ntst, ncol,
                                                                           max_steps),
                                  search=search, problem=prob, p=p, param="s",
                                  drop_repeats=True, describe=lambda v: f"s={v:.6g}",
                                  progress=progress)
    except (KeyboardInterrupt, SystemError) as exc:
        if not interrupt.is_interrupt(exc):
            raise
        interrupt.note_interrupt()
        return _path_risk(prob, eq, (), (), notes, Status.INTERRUPTED, "interrupted by the user",
                          searched=search is not None)
    notes += found.notes
    notes += [f"unresolved: {u.describe(lambda v: f's={v:.6g}')}" for u in found.unresolved]
    status = worst_status([eq.status, found.status])
    parts = [] if eq.status.complete else [f"straight rolling: {eq.message}"]
    parts += [f"branch from {o}: {b.message}" for b, o in zip(found.branches, found.origins)
              if not Status(b.status).complete]
    message = "; ".join(parts) or ("" if status.complete else found.message)
    return _path_risk(prob, eq, found.branches, found.origins, notes, status, message,
                      searched=search is not None)


def _path_risk(prob: PathProblem, eq: EquilibriumBranch, branches: Sequence[CycleBranch],
               origins: Sequence[str], notes: list[str], status: Status,
               message: str, searched: bool = True) -> PathRisk:
    """The result, with its events and risk table; an interrupt while they are built leaves
    them empty and the status ``interrupted``."""
    try:
        events = _events(prob, eq, branches)
        intervals = _risk_intervals(prob, eq, branches, searched=searched)
    except (KeyboardInterrupt, SystemError) as exc:
        if not interrupt.is_interrupt(exc):
            raise
        interrupt.note_interrupt()
        events, intervals = [], []
        status, message = Status.INTERRUPTED, "interrupted by the user"
    return PathRisk(params=prob.params, path=prob.path, equilibria=eq, branches=tuple(branches),
                    origins=tuple(origins), events=tuple(events), intervals=tuple(intervals),
                    notes=tuple(notes), status=status, message=message,
                    model=prob.model.describe(), isolas_searched=bool(searched))


# ============================================================================ events
def _events(prob: PathProblem, eq: EquilibriumBranch,
            branches: Sequence[CycleBranch]) -> list[PathEvent]:
    out: list[PathEvent] = []
    for sp in eq.special_points:
        if sp.type not in ("H", "LP", "BP"):
            continue
        V, Fz = prob.operating_point(sp.param)
        hopf = isinstance(sp, HopfPoint)
        out.append(PathEvent(type="H" if hopf else f"{sp.type}(eq)", s=float(sp.param), V=V,
                             Fz=Fz, freq_hz=sp.freq_hz if hopf else math.nan,
                             dominant_dof=sp.dominant_dof if hopf else "", branch=-1,
                             detail=sp.criticality if hopf and sp.located else ""))
    for k, br in enumerate(branches):
        for sp in br.special_points:
            if sp.type not in ("LPC", "TR", "PD", "BP"):
                continue
            if sp.type == "LPC" and not _genuine_fold(br, sp):
                continue
            V, Fz = prob.operating_point(sp.param)
            i = min(sp.index, br.param.size - 1)
            out.append(PathEvent(type=sp.type, s=float(sp.param), V=V, Fz=Fz,
                                 freq_hz=1.0 / sp.period if sp.period > 0 else math.nan,
                                 dominant_dof=sp.dominant_dof, branch=k,
                                 psi_amp_deg=float(br.observable("psi", "amp")[i])))
    out.sort(key=lambda e: (e.s, e.branch))
    return out


def _genuine_fold(br: CycleBranch, sp) -> bool:
    """Does a fold of cycles change the number of unstable multipliers (a bifurcation), or is
    it the turn of a branch that passed through a Hopf point and runs back along itself?"""
    i = sp.index
    if 0 < i < br.n_unstable.size:
        return bool(br.n_unstable[i - 1] != br.n_unstable[i])
    return True


# ============================================================================ risk table
@dataclass
class _Piece:
    """A stretch of stable orbits of one type on one branch (indices i..j, s in [lo, hi])."""

    branch: int
    i: int
    j: int
    lo: float
    hi: float
    dof: str
    bound_lo: str
    bound_hi: str


def _stable_pieces(br: CycleBranch, k: int, L: float,
                   hopf_s: Sequence[float] = ()) -> list[_Piece]:
    """Stretches of stable orbits of one type on branch br (number k); ``hopf_s`` are the Hopf
    points of straight rolling on the path, where a branch that turns back ends."""
    st = br.stable
    M = st.size
    by_index: dict[int, list] = {}
    for sp in br.special_points:
        if sp.type in _BOUND_TYPES:
            by_index.setdefault(sp.index, []).append(sp)
    out: list[_Piece] = []
    for i, j in true_runs(st):
        # edges of the run at located special points, else midway / the branch end
        lo_sp = by_index.get(i, [])
        if lo_sp:
            a, ta = lo_sp[0].param, lo_sp[0].type
        elif i == 0:
            a, ta = float(br.param[0]), "end"
        else:
            a, ta = 0.5 * float(br.param[i - 1] + br.param[i]), "stability"
        hi_sp = by_index.get(j + 1, []) or (by_index.get(j, []) if j == M - 1 else [])
        if hi_sp:
            b, tb = hi_sp[0].param, hi_sp[0].type
        elif j == M - 1:
            b, tb = float(br.param[-1]), "end"
        else:
            b, tb = 0.5 * float(br.param[j] + br.param[j + 1]), "stability"
        # split at changes of the dominant DoF, and where the branch turns back inside a
        # stable run (a fold with stable orbits on both sides is no bifurcation: the branch
        # has passed through a Hopf point and runs back along itself)
        start, s_a, t_a = i, a, ta
        direction = 0.0
        for m in range(i, j):
            step = float(br.param[m + 1] - br.param[m])
            if direction and step * direction < 0:
                lpc = [sp for sp in by_index.get(m + 1, []) + by_index.get(m, [])
                       if sp.type == "LPC"]
                s_t = lpc[0].param if lpc else float(br.param[m])
                t_t = "turn"
                # a Hopf point the branch turns at lies in the steps around the turn
                span = br.param[max(m - 1, 0):m + 2]
                pad = 1e-9 * max(L, 1.0)
                near = [h for h in hopf_s
                        if float(np.min(span)) - pad <= h <= float(np.max(span)) + pad]
                if near:
                    s_t, t_t = min(near, key=lambda h: abs(h - s_t)), "H"
                out.append(_mk_piece(k, start, m, s_a, s_t, br.dominant_dof[m], t_a, t_t))
                start, s_a, t_a = m, s_t, t_t
            if step != 0.0:
                direction = step
            if br.dominant_dof[m + 1] != br.dominant_dof[m]:
                s_mid = 0.5 * float(br.param[m] + br.param[m + 1])
                out.append(_mk_piece(k, start, m, s_a, s_mid, br.dominant_dof[m], t_a, "type"))
                start, s_a, t_a = m + 1, s_mid, "type"
        out.append(_mk_piece(k, start, j, s_a, b, br.dominant_dof[start], t_a, tb))
    # the window ends are path ends
    fixed = []
    for pc in out:
        # a branch may step a little past an end of the path before landing on it
        if pc.lo < 0.0:
            pc.lo, pc.bound_lo = 0.0, "path"
        if pc.hi > L:
            pc.hi, pc.bound_hi = L, "path"
        if pc.bound_lo == "end" and min(abs(pc.lo), abs(pc.lo - L)) < 1e-7 * max(L, 1.0):
            pc.bound_lo = "path"
        if pc.bound_hi == "end" and min(abs(pc.hi), abs(pc.hi - L)) < 1e-7 * max(L, 1.0):
            pc.bound_hi = "path"
        if pc.hi - pc.lo > 1e-9 * max(L, 1.0):
            fixed.append(pc)
    return fixed


def _mk_piece(k: int, i: int, j: int, a: float, b: float, dof: str, ta: str, tb: str) -> _Piece:
    if a <= b:
        return _Piece(k, i, j, a, b, dof, ta, tb)
    return _Piece(k, i, j, b, a, dof, tb, ta)


def _straight_runs(eq: EquilibriumBranch, L: float) -> list[tuple[float, float, str, str, int]]:
    """Sub-runs of unstable straight rolling: (lo, hi, bound_lo, bound_hi, index of a point
    inside), split where the number of unstable eigenvalues changes."""
    nun = eq.n_unstable
    M = nun.size
    hs = {}
    for sp in eq.special_points:
        if sp.type in ("H", "LP", "BP"):
            hs.setdefault(sp.index, []).append(sp)
    out = []
    i = 0
    while i < M:
        if nun[i] == 0:
            i += 1
            continue
        j = i
        while j + 1 < M and nun[j + 1] == nun[i]:
            j += 1
        if i == 0:
            a, ta = float(eq.param[0]), "path"
        elif hs.get(i):
            a, ta = hs[i][0].param, hs[i][0].type
        else:
            a, ta = 0.5 * float(eq.param[i - 1] + eq.param[i]), "stability"
        if j == M - 1:
            b, tb = float(eq.param[-1]), "path"
        elif hs.get(j + 1):
            b, tb = hs[j + 1][0].param, hs[j + 1][0].type
        else:
            b, tb = 0.5 * float(eq.param[j] + eq.param[j + 1]), "stability"
        if b - a > 1e-9 * max(L, 1.0):
            out.append((a, b, ta, tb, (i + j) // 2))
        i = j + 1
    return out


def _merge_runs(prob: PathProblem, eq: EquilibriumBranch, runs: list
                ) -> list[tuple[float, float, str, str, str, tuple[float, float]]]:
    """Join adjacent unstable sub-runs whose fastest-growing mode has the same DoF:
    (lo, hi, bound_lo, bound_hi, dof, frequency range)."""
    out: list = []
    for a, b, ta, tb, k in runs:
        dof, fr = _eigen_info(prob, eq, k, a, b)
        if out and abs(out[-1][1] - a) < 1e-9 * max(1.0, abs(a)) and out[-1][4] == dof:
            a0, _, ta0, _, _, fr0 = out[-1]
            out[-1] = (a0, b, ta0, tb, dof, _range([*fr0, *fr]))
        else:
            out.append((a, b, ta, tb, dof, fr))
    return out


def _nan2() -> tuple[float, float]:
    return (math.nan, math.nan)


def _range(v: Sequence[float]) -> tuple[float, float]:
    v = [x for x in v if math.isfinite(x)]
    return (float(min(v)), float(max(v))) if v else _nan2()


def _piece_values(br: CycleBranch, pc: _Piece, lo: float, hi: float) -> dict:
    """Frequency and amplitude ranges of the orbits of a piece with s in [lo, hi]."""
    i0, j0 = max(pc.i - 1, 0), min(pc.j + 1, br.param.size - 1)
    idx = np.arange(i0, j0 + 1)
    s = br.param[idx]
    order = np.argsort(s)
    s = s[order]
    idx = idx[order]
    vals = {"freq": 1.0 / br.period[idx], "psi": br.observable("psi", "amp")[idx],
            "delta": br.observable("delta", "amp")[idx],
            "beta": br.observable("beta", "amp")[idx]}
    inside = (s >= lo - 1e-12) & (s <= hi + 1e-12)
    # an end at a Hopf point: the orbit shrinks to zero amplitude at the Hopf frequency
    hopf_ends = [sp for sp in br.special_points if sp.type == "H" and sp.period > 0
                 and min(abs(sp.param - lo), abs(sp.param - hi)) < 1e-9 * max(1.0, abs(hi))]
    out = {}
    for key, v in vals.items():
        pts = list(v[inside]) + [float(np.interp(lo, s, v)), float(np.interp(hi, s, v))]
        for sp in hopf_ends:
            pts.append(1.0 / sp.period if key == "freq" else 0.0)
        out[key] = _range(pts)
    return out


def _mode_dof(problem, x: np.ndarray, p: np.ndarray, omega: float | None = None) -> str:
    """The problem's label (its ``classify_mode`` hook: the dominant DoF) of the
    fastest-growing mode of f_x at (x, p), or of the mode nearest i omega."""
    ev, W = np.linalg.eig(problem.fx(x[None, :], p)[0])
    m = int(np.argmax(ev.real)) if omega is None else int(np.argmin(np.abs(ev - 1j * omega)))
    return problem.classify_mode(ev[m], W[:, m], x, p)


def _eigen_info(prob: PathProblem, eq: EquilibriumBranch, k: int, lo: float,
                hi: float) -> tuple[str, tuple[float, float]]:
    """Dominant DoF of the fastest-growing mode at eq point k, and the frequency range of the
    unstable complex eigenvalues over the eq points in [lo, hi] [Hz]."""
    p = eq.p.copy()
    p[0] = eq.param[k]
    dof = _mode_dof(prob, eq.x[k], p)
    sel = (eq.param >= lo - 1e-12) & (eq.param <= hi + 1e-12)
    freqs = []
    for evs in eq.eigenvalues[sel]:
        u = evs[(evs.real > 0) & (evs.imag > 1e-9)]
        freqs.extend(np.abs(u.imag) / (2 * math.pi))
    # at the Hopf ends the critical pair has its located frequency
    for sp in eq.special_points:
        if isinstance(sp, HopfPoint) and lo - 1e-9 <= sp.param <= hi + 1e-9:
            freqs.append(float(sp.freq_hz))
    return dof, _range(freqs)


def _risk_intervals(prob: PathProblem, eq: EquilibriumBranch,
                    branches: Sequence[CycleBranch], searched: bool = True
                    ) -> list[RiskInterval]:
    L = prob.path.length
    tol = 1e-9 * max(L, 1.0)
    runs = _straight_runs(eq, L)
    hopf_s = [sp.param for sp in eq.special_points if sp.type == "H"]
    pieces = [pc for k, br in enumerate(branches) for pc in _stable_pieces(br, k, L, hopf_s)]

    def unstable_at(s: float) -> bool:
        return any(a - tol <= s <= b + tol for a, b, *_ in runs)

    def row(kind: str, dof: str, lo: float, hi: float, vals: dict, branch: int,
            bounds: tuple[str, str]) -> RiskInterval:
        V0, F0 = prob.operating_point(lo)
        V1, F1 = prob.operating_point(hi)
        return RiskInterval(category=kind, dominant_dof=dof, s_start=float(lo), s_end=float(hi),
                            v_start=V0, v_end=V1, fz_start=F0, fz_end=F1,
                            freq_hz=vals.get("freq", _nan2()),
                            psi_amp_deg=vals.get("psi", _nan2()),
                            delta_amp_mm=vals.get("delta", _nan2()),
                            beta_amp_mm=vals.get("beta", _nan2()), branch=branch,
                            bounded_by=bounds)

    out: list[RiskInterval] = []
    # 1. straight rolling unstable
    for a, b, ta, tb, dof, fr in _merge_runs(prob, eq, runs):
        out.append(row("straight_rolling_unstable", dof, a, b, {"freq": fr}, -1, (ta, tb)))
    # 2. stable orbits, split where straight rolling changes stability
    cuts = sorted({x for a, b, *_ in runs for x in (a, b)})
    for pc in pieces:
        inner = [c for c in cuts if pc.lo + tol < c < pc.hi - tol]
        edges = [pc.lo] + inner + [pc.hi]
        for m, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
            kind = "stable_shimmy" if unstable_at(0.5 * (a + b)) else "hysteresis"
            ba = pc.bound_lo if m == 0 else "stability"
            bb = pc.bound_hi if m == len(edges) - 2 else "stability"
            vals = _piece_values(branches[pc.branch], pc, a, b)
            out.append(row(kind, pc.dof, a, b, vals, pc.branch, (ba, bb)))
    # 3. unstable straight rolling with no stable orbit (or none known: isolas not searched)
    none = "no_stable_orbit" if searched else "not_searched"
    for a, b, ta, tb, _ in runs:
        covered = sorted((max(pc.lo, a), min(pc.hi, b)) for pc in pieces
                         if pc.hi > a + tol and pc.lo < b - tol)
        x = a
        bound = ta
        for c0, c1 in covered:
            if c0 > x + tol:
                out.append(row(none, "", x, c0, {}, -1, (bound, "orbit")))
            if c1 > x:
                x, bound = c1, "orbit"
        if b > x + tol:
            out.append(row(none, "", x, b, {}, -1, (bound, tb)))
    out = _merge_rows(out, tol)
    out.sort(key=lambda r: (round(r.s_start / max(L, 1.0), 9), RISK_KINDS.index(r.category)))
    return out


def _merge_rows(rows: list[RiskInterval], tol: float) -> list[RiskInterval]:
    """Merge overlapping or touching rows of the same kind, type and branch (a closed branch
    passes its stable part twice; the two stable parts of an S-shaped branch overlap)."""
    out: list[RiskInterval] = []
    for r in sorted(rows, key=lambda r: r.s_start):
        for k, o in enumerate(out):
            if (o.category, o.dominant_dof, o.branch) != (r.category, r.dominant_dof, r.branch) \
                    or (r.branch < 0 and r.category not in ("no_stable_orbit", "not_searched")):
                continue
            if r.s_start <= o.s_end + tol and r.s_end >= o.s_start - tol:
                first = o if o.s_start <= r.s_start else r
                last = o if o.s_end >= r.s_end else r

                def union(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
                    return _range([*a, *b])

                out[k] = dataclasses.replace(
                    o, s_start=first.s_start, v_start=first.v_start, fz_start=first.fz_start,
                    s_end=last.s_end, v_end=last.v_end, fz_end=last.fz_end,
                    freq_hz=union(o.freq_hz, r.freq_hz),
                    psi_amp_deg=union(o.psi_amp_deg, r.psi_amp_deg),
                    delta_amp_mm=union(o.delta_amp_mm, r.delta_amp_mm),
                    beta_amp_mm=union(o.beta_amp_mm, r.beta_amp_mm),
                    bounded_by=(first.bounded_by[0], last.bounded_by[1]))
                break
        else:
            out.append(r)
    return out


# ============================================================================ curves crossed
@dataclass(frozen=True)
class PlaneCurve:
    """A bifurcation curve in the (V, Fz) plane through a point where the path crosses it.

    Attributes
    ----------
    type : str
        'H', 'LPC' or 'TR'.
    V, Fz : ndarray
        The curve [m/s], [N].
    freq_hz : ndarray
        Frequency along it [Hz] (Hopf: of the critical pair; LPC/TR: 1 / period).
    dominant_dof : str
        Type at the crossing.
    message : str
        How its halves ended.
    status : Status
        How the continuation ended (the worse of its two halves).
    """

    type: str
    V: np.ndarray
    Fz: np.ndarray
    freq_hz: np.ndarray
    dominant_dof: str
    message: str
    status: Status = Status.COMPLETED


@dataclass(frozen=True)
class CrossingCurves(Saved):
    """The (V, Fz) curves through the bifurcation points of a path (for the path plot).

    ``status`` is the worst of the curves' statuses (``interrupted`` if the user stopped the
    computation, which then ended there); ``message`` says what stopped early.
    """

    window: tuple[float, float, float, float]
    curves: tuple[PlaneCurve, ...]
    notes: tuple[str, ...] = ()
    status: Status = Status.COMPLETED
    message: str = ""

    @property
    def complete(self) -> bool:
        """Did every curve run to its end?"""
        return Status(self.status).complete


def crossing_curves(risk: PathRisk, window: tuple[float, float, float, float] | None = None,
                    *, cycles: bool = True, progress: bool = False,
                    model: Model | None = None) -> CrossingCurves:
    """Continue, in the (V, Fz) plane, the Hopf curve through every Hopf point of the path and
    (if ``cycles``) the fold and torus curves through its LPC and TR points.

    Parameters
    ----------
    risk : PathRisk
        A path analysis.
    window : (v_min, v_max, fz_min, fz_max), optional
        Where to follow the curves [m/s, m/s, N, N] (default: 0.05 m/s to 1.3 times the
        largest V of the path, 0 to 1.3 times its largest Fz).
    cycles : bool
        Also follow LPC and TR curves (slower).
    progress : bool
        Show progress bars.
    model : Model, optional
        The model the risk was analysed on (default: the analysis's own problem's, for a
        result of this session; else the reduced model).
    """
    path = risk.path
    if window is None:
        window = (0.05, 1.3 * path.v_range[1], 0.0, 1.3 * max(path.fz_range[1], 1e4))
    settings = ContinuationSettings(window=Window(*window))
    scales = settings.window.scales
    if model is None and isinstance(getattr(risk.equilibria, "problem", None), PathProblem):
        model = risk.equilibria.problem.model
    prob = PathProblem(path, risk.params, model=model)
    out: list[PlaneCurve] = []
    notes: list[str] = []

    def near(kind: str, e: PathEvent) -> bool:
        return any(c.type == kind and distance_to_polyline(c.V, c.Fz, e.V, e.Fz, scales)
                   < ON_CURVE_TOL for c in out)

    def follow(kind: str, point, e: PathEvent) -> bool:
        """Add the curve through ``point`` (of the path, taken to the plane); False once the
        user has interrupted."""
        try:
            cv = continuation(prob.plane_point(point), ("V", "Fz"), settings=settings,
                              direction="both", progress=progress)
        except (ConvergenceError, ParameterError, np.linalg.LinAlgError, RuntimeError) as exc:
            notes.append(f"{kind} curve from (V, Fz) = ({e.V:.5g}, {e.Fz:.5g}): {exc}")
            return True
        freq = cv.freq_hz if kind == "H" else 1.0 / cv.period
        out.append(PlaneCurve(type=kind, V=cv.a, Fz=cv.b, freq_hz=freq,
                              dominant_dof=e.dominant_dof, message=cv.message,
                              status=cv.status))
        return cv.status is not Status.INTERRUPTED

    hopf = risk.equilibria.points("H")
    try:
        for e in risk.events:
            if e.type != "H" or near("H", e):
                continue
            if not follow("H", min(hopf, key=lambda q: abs(q.param - e.s)), e):
                break
        else:
            for e in risk.events if cycles else ():
                if e.type not in ("LPC", "TR") or e.branch < 0 or near(e.type, e):
                    continue
                cand = [q for q in risk.branches[e.branch].special_points if q.type == e.type]
                if cand and not follow(e.type, min(cand, key=lambda q: abs(q.param - e.s)), e):
                    break
    except (KeyboardInterrupt, SystemError) as exc:
        if not interrupt.is_interrupt(exc):
            raise
        interrupt.note_interrupt()
        notes.append("interrupted by the user")
        status = Status.INTERRUPTED
    else:
        status = worst_status([c.status for c in out])
    message = "; ".join(f"{c.type} curve: {c.message}" for c in out
                        if c.status is not Status.COMPLETED)
    return CrossingCurves(window=tuple(float(x) for x in window), curves=tuple(out),
                          notes=tuple(notes), status=status,
                          message=message or ("interrupted by the user"
                                              if status is Status.INTERRUPTED else ""))


#: Status of a point of the path, from the risk table (see :func:`status_along`).
STATUSES = ("safe", "hysteresis", "shimmy", "no_stable_orbit", "not_searched", "stable_rolling")


def status_along(risk: PathRisk, s: Sequence[float] | np.ndarray) -> np.ndarray:
    """What can happen at arc lengths s [m/s]: 'safe' (straight rolling stable, no stable
    orbit), 'hysteresis' (stable shimmy coexists with stable straight rolling), 'shimmy'
    (straight rolling unstable, stable shimmy), 'no_stable_orbit' (straight rolling
    unstable, no stable periodic orbit), 'not_searched' (straight rolling unstable, no
    stable orbit on the branches from Hopf points, isolas not searched) or 'stable_rolling'
    (straight rolling stable and no stable orbit on the branches from Hopf points, isolas
    not searched: a stable isola may coexist, so not 'safe')."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    out = np.full(s.size, "safe" if risk.isolas_searched else "stable_rolling", dtype=object)
    tol = 1e-9 * max(risk.path.length, 1.0)

    def covered(kind: str) -> np.ndarray:
        m = np.zeros(s.size, bool)
        for iv in risk.intervals_of(kind):
            m |= (s >= iv.s_start - tol) & (s <= iv.s_end + tol)
        return m

    out[covered("hysteresis")] = "hysteresis"
    uns = covered("straight_rolling_unstable")
    out[uns] = "no_stable_orbit"
    out[uns & covered("not_searched")] = "not_searched"
    out[uns & covered("stable_shimmy")] = "shimmy"
    return out.astype(str)
