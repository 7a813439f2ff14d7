"""Shimmy-damper design: the least damping for which no stable shimmy exists along a path or
over an operating box, by continuation in the damping parameter.

Let c be one damping coefficient (``c_psi`` by default; ``c_delta`` or ``c_beta`` optionally).
On a path with arc length s, the set of (s, c) where straight rolling is unstable is bounded
by Hopf curves, and the set where a stable periodic orbit exists by Hopf, fold-of-cycles
(LPC) and torus (TR) curves. The least damping without shimmy is the largest c on those
parts of the curves that bound unstable straight rolling or a stable orbit - a point where
two Hopf points (or two folds, two torus points) on the path meet and vanish, or where a
curve leaves the path through one of its ends. :func:`minimum_damping_path` finds it:

1. analyse the path at the current damping (:func:`~analyses.operations.risk.analyze_path`);
2. seed curves in (s, c): from every Hopf point of straight rolling and every LPC and torus
   point that bounds a stable orbit on the path, and from "probes" - one-parameter
   continuations in c, at the middle of every risk interval, of the stable orbit (or of
   unstable straight rolling) up to the point where it loses stability (that point lies on
   the upper boundary of the interval's region, also when the region reaches both ends of
   the path);
3. follow each curve in (s, c) in both directions; on LPC and TR curves keep the points
   whose critical orbit has no other multiplier outside the unit circle (those bound a stable
   orbit); the top of every curve is refined (Hopf: Brent's method on the Hopf point located
   in c at fixed s; LPC/TR: a parabola through the three highest points), or located on the
   path end where the curve leaves it;
4. the candidate is the highest top; the path is analysed again just above it (1 % by
   default). If shimmy remains (a region not seen before), its intervals seed new curves and
   the loop repeats.

A probe whose orbit (or unstable straight rolling) stays so up to the largest damping
considered means that this damper alone cannot remove that shimmy type: the result is then
infeasible and says which types persist.

Over an operating box (V in [v_min, v_max], Fz in [fz_min, fz_max]),
:func:`minimum_damping_box` does the same on horizontal lines at several loads and then moves
the limiting point off its line: the limiting curve is followed alternately in (Fz, c) at fixed
V and in (V, c) at fixed Fz (coordinate ascent on the bifurcation surface in (V, Fz, c)) until
its top no longer rises. The verification also runs on a line through the refined point.

No damping value is ever found by trying values on a grid: every candidate is a located
point of a continued curve; the path analyses at c* (1 + margin) only confirm it.

Every curve starts from a point a branch located and is followed with the engine's verb in
both directions. A result has a ``status`` (see :class:`DamperResult`): no verdict comes from
work that did not run to its end, and an interruption (Ctrl-C) stops the study.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from continuation import (
    ContinuationSettings,
    CyclePoint,
    HopfPoint,
    Status,
    Window,
    continuation,
    interrupt,
    locate_hopf,
)
from continuation.collocation import CollocationMesh, Discretisation
from continuation.problem import ODEProblem
from continuation.settings import worst_status
from gear.model import GearProblem, Model
from gear.parameters import Parameters
from reduced_model.errors import ConvergenceError, ParameterError
from reduced_model.io import TRANSIENT, Saved
from reduced_model.model import ReducedModel

from ..proximity import ON_CURVE_TOL, distance_to_polyline
from .paths import OperatingPath, line_path
from ..steps import DAMPING_PROBE, window_settings
from .problem import PathProblem, WithoutModeFamily
from .risk import PathRisk, _mode_dof, _stable_pieces, analyze_path

__all__ = [
    "DAMPERS",
    "DamperCheck",
    "DamperResult",
    "DamperStudy",
    "DampingCurve",
    "LimitingPoint",
    "Probe",
    "damper_study",
    "minimum_damping_box",
    "minimum_damping_path",
    "simulate_below",
]

#: The damping coefficients a study can vary [N m s/rad].
DAMPERS = ("c_psi", "c_delta", "c_beta")

_MULT_TOL = 1e-4


# ============================================================================ results
@dataclass(frozen=True)
class DampingCurve:
    """A bifurcation curve in (x, c): x the arc length s of a path, or V or Fz.

    Attributes
    ----------
    type : str
        'H' (Hopf), 'LPC' (fold of cycles) or 'TR' (torus).
    coordinate : str
        's' (arc length of path ``path_index`` [m/s]), 'V' [m/s] or 'Fz' [N].
    x, c : ndarray (M,)
        The curve: coordinate and damping [N m s/rad].
    V, Fz : ndarray (M,)
        Operating point of every curve point [m/s], [N].
    counted : ndarray (M,) of bool
        Points that bound unstable straight rolling (every Hopf point) or a stable orbit (LPC
        and TR points whose critical orbit has no other multiplier outside the unit circle).
    path_index : int
        Path (line) of an s-curve; -1 for V- and Fz-curves of the box refinement.
    seed : str
        Where the curve was started.
    message : str
        How its two halves ended.
    status : Status
        How the continuation of the curve ended (the worse of its two halves).
    c_top, x_top, V_top, Fz_top : float
        Highest counted point (refined), nan if none.
    dominant_dof : str
        Shimmy type at the top (critical mode or orbit).
    freq_hz : float
        Frequency at the top [Hz].
    top_state : ndarray (7,)
        Equilibrium at the top (Hopf curves; empty otherwise).
    top_profile : ndarray (K, 7)
        Critical orbit at the top point (LPC/TR; empty for Hopf curves).
    top_mesh : ndarray
        Its mesh.
    top_period : float
        Its period [s].
    top_theta : float
        Torus angle at the top [rad] (TR; nan otherwise).
    ncol : int
        Collocation points per interval of the stored orbit.
    top_point : HopfPoint or None
        The Hopf point located at a refined top (transient: not saved).
    top_curve : CycleCurve or None
        The engine's LPC / TR curve the top orbit is point ``top_index`` of (transient: not
        saved; what continues the curve from its top, :meth:`CycleCurve.point_at`).
    top_index : int
        That point's index (-1: none).
    """

    type: str
    coordinate: str
    x: np.ndarray
    c: np.ndarray
    V: np.ndarray
    Fz: np.ndarray
    counted: np.ndarray
    path_index: int
    seed: str
    message: str
    status: Status = Status.COMPLETED
    c_top: float = math.nan
    x_top: float = math.nan
    V_top: float = math.nan
    Fz_top: float = math.nan
    dominant_dof: str = ""
    freq_hz: float = math.nan
    top_state: np.ndarray = field(default_factory=lambda: np.zeros(0))
    top_profile: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    top_mesh: np.ndarray = field(default_factory=lambda: np.zeros(0))
    top_period: float = math.nan
    top_theta: float = math.nan
    ncol: int = 0
    top_point: Any = field(default=None, compare=False, repr=False, metadata=TRANSIENT)
    top_curve: Any = field(default=None, compare=False, repr=False, metadata=TRANSIENT)
    top_index: int = field(default=-1, compare=False, repr=False, metadata=TRANSIENT)


@dataclass(frozen=True)
class Probe:
    """A one-parameter continuation in the damping from the middle of a risk interval.

    Attributes
    ----------
    target : str
        What the probe follows: 'orbit' (a stable periodic orbit) or 'straight' (unstable
        straight rolling) (``kind`` before: read from old files, and a read-only alias for
        one release).
    path_index : int
        Path (line) of the interval.
    s, V, Fz : float
        Where [m/s], [m/s], [N].
    dominant_dof : str
        Shimmy type of the interval.
    c_start : float
        Damping the probe started from [N m s/rad].
    c_hit : float
        Damping where the orbit lost stability / straight rolling became stable (nan if it
        never did up to the largest damping considered).
    hit_type : str
        'LPC', 'TR', 'PD', 'BP', 'H' or '' (none).
    persistent : bool
        The shimmy (or instability) persisted up to the largest damping considered.
    message : str
        How the continuation ended.
    status : Status
        Its status (a probe that did not run to its end proves no persistence).
    """

    _renamed_fields: ClassVar[dict[str, str]] = {"kind": "target"}

    target: str
    path_index: int
    s: float
    V: float
    Fz: float
    dominant_dof: str
    c_start: float
    c_hit: float
    hit_type: str
    persistent: bool
    message: str
    status: Status = Status.COMPLETED

    @property
    def kind(self) -> str:
        """Deprecated alias of :attr:`target` (one release)."""
        return self.target


@dataclass(frozen=True)
class DamperCheck:
    """A path analysis at one damping value (the confirmation of a candidate).

    Attributes
    ----------
    damping : float
        The damping [N m s/rad].
    path_index : int
        Which path (line).
    shimmy_free : bool or None
        No risk interval at all on that path (None: the analysis is incomplete).
    categories : tuple of str
        The risk categories present (``kinds`` before: read from old files, and a read-only
        alias for one release).
    types : tuple of str
        The shimmy types present (stable_shimmy and hysteresis intervals).
    status : Status
        The status of the analysis.
    """

    damping: float
    path_index: int
    shimmy_free: bool | None
    categories: tuple[str, ...]
    types: tuple[str, ...]
    status: Status = Status.COMPLETED

    _renamed_fields: ClassVar[dict[str, str]] = {"kinds": "categories"}

    @property
    def kinds(self) -> tuple[str, ...]:
        """Deprecated alias of :attr:`categories` (one release)."""
        return self.categories


@dataclass(frozen=True)
class LimitingPoint:
    """The point that sets the minimum damping.

    Attributes
    ----------
    type : str
        'H', 'LPC', 'TR' (top of a curve), 'probe' (a one-parameter continuation in c only,
        for a boundary without curve continuation, e.g. period doubling), or 'none'.
    damping : float
        Damping at the point [N m s/rad].
    V, Fz : float
        Operating point [m/s], [N].
    s : float
        Arc length on path ``path_index`` [m/s] (nan after the box refinement).
    path_index : int
        Path (line) of the point (-1 after the box refinement).
    dominant_dof : str
        Shimmy type that sets the damping.
    freq_hz : float
        Its frequency [Hz].
    """

    type: str
    damping: float
    V: float
    Fz: float
    s: float
    path_index: int
    dominant_dof: str
    freq_hz: float


@dataclass(frozen=True)
class DamperResult(Saved):
    """The minimum damping of one parameter set along paths or over a box.

    Attributes
    ----------
    params : Parameters
        Baseline parameter set (its damping is where the study starts).
    damper : str
        The damping varied ('c_psi', 'c_delta' or 'c_beta').
    region : str
        'path' or 'box'.
    paths : tuple of OperatingPath
        The path, or the horizontal lines of the box (plus the line through the refined
        limiting point).
    box : tuple of float
        (v_min, v_max, fz_min, fz_max) [m/s, m/s, N, N] of a box study; empty for a path.
    c_min : float
        Minimum damping without stable shimmy [N m s/rad] (nan if infeasible or incomplete).
    feasible : bool
        Was it found below ``c_search_max``? (False if the study is incomplete.)
    confirmed : bool
        Did every path analysis at c_min (1 + margin) find no shimmy? (False if the study is
        incomplete.)
    limiting : LimitingPoint
        What sets c_min.
    persistent : tuple of str
        Shimmy types (or 'straight_rolling') that persisted up to ``c_search_max``.
    curves : tuple of DampingCurve
        Every curve followed.
    probes : tuple of Probe
        Every probe.
    checks : tuple of DamperCheck
        The confirming analyses.
    c_search_min, c_search_max : float
        Damping window of the continuation [N m s/rad].
    margin : float
        Relative margin of the confirmation.
    notes : tuple of str
        Failures and skipped seeds.
    status : Status
        The worst status of the work the verdict rests on: the analyses at c_min (1 + margin)
        for a confirmed minimum (at the smallest damping if there is no shimmy there), the
        probes that persisted for an infeasible one; ``max_steps`` if ``max_rounds`` ran out
        before a confirmation, ``failed`` if no curve could be followed, ``interrupted`` if the
        user stopped the study (which ended there). Only a complete study gives a verdict
        (``c_min``, ``feasible``, ``confirmed``). Other parts that stopped early (an analysis
        at a lower damping, a curve that ran into c = 0) are noted: they can only have hidden a
        seed, i.e. lowered a candidate, which the confirming analyses then catch.
    message : str
        What did not run to its end ('' when complete).
    model : str
        The model studied (:meth:`gear.model.Model.describe`).
    """

    params: Parameters
    damper: str
    region: str
    paths: tuple[OperatingPath, ...]
    box: tuple[float, ...]
    c_min: float
    feasible: bool
    confirmed: bool
    limiting: LimitingPoint
    persistent: tuple[str, ...]
    curves: tuple[DampingCurve, ...]
    probes: tuple[Probe, ...]
    checks: tuple[DamperCheck, ...]
    c_search_min: float
    c_search_max: float
    margin: float
    notes: tuple[str, ...] = field(default=())
    status: Status = Status.COMPLETED
    message: str = ""
    model: str = "reduced model"

    @property
    def complete(self) -> bool:
        """Did every part of the study run to its end (only then is there a verdict)?"""
        return Status(self.status).complete

    def summary(self) -> dict:
        """The record of ``mlg-shimmy damper --json``: ``mu``, ``damper``, ``status``,
        ``complete``, ``message``, ``c_min``, ``limiting_dominant_dof`` (the shimmy type of the
        limiting point; ``limiting_type``, its old name, is kept as an alias for one release),
        ``limiting_bifurcation``, ``v``, ``fz``, ``freq_hz``, ``feasible``, ``confirmed``,
        ``persistent`` and the baseline damping. The verdict (``c_min``, ``feasible``, ``confirmed``) is null for an
        incomplete study; the limiting point is then the candidate reached so far."""
        lim = self.limiting
        verdict = self.complete
        return {"mu": self.params.mu, "damper": self.damper, "region": self.region,
                "status": str(self.status), "complete": verdict, "message": self.message,
                "c_min": _num(self.c_min) if verdict else None,
                "c_baseline": getattr(self.params, self.damper),
                "limiting_dominant_dof": lim.dominant_dof, "limiting_bifurcation": lim.type,
                "v": _num(lim.V), "fz": _num(lim.Fz), "freq_hz": _num(lim.freq_hz),
                "feasible": self.feasible if verdict else None,
                "confirmed": self.confirmed if verdict else None,
                "persistent": list(self.persistent),
                "by_type": self.by_type(), "box": list(self.box),
                "c_search_max": self.c_search_max,
                "n_curves": len(self.curves), "n_probes": len(self.probes),
                "notes": list(self.notes), "model": self.model,
                "limiting_type": lim.dominant_dof}      # deprecated alias, one release

    def by_type(self) -> dict[str, float | str]:
        """Damping each shimmy type needs [N m s/rad]: the highest top of the counted curves
        of that type (the type at the top), or 'persistent' if it survives up to
        ``c_search_max``."""
        out: dict[str, float | str] = {}
        for cv in self.curves:
            if cv.dominant_dof and math.isfinite(cv.c_top):
                out[cv.dominant_dof] = max(float(out.get(cv.dominant_dof, -math.inf)),
                                           float(cv.c_top))
        for t in self.persistent:
            out[t] = "persistent"
        return out


@dataclass(frozen=True)
class DamperStudy(Saved):
    """Damper results for a list of side-stay angles mu.

    ``status`` is the worst of the results' (``interrupted``: the study stopped there and
    ``results`` holds the angles finished, the interrupted one last); ``message`` says what
    did not run to its end.
    """

    results: tuple[DamperResult, ...]
    status: Status = Status.COMPLETED
    message: str = ""

    @property
    def complete(self) -> bool:
        """Did every angle's study run to its end?"""
        return Status(self.status).complete

    def summary(self) -> list[dict]:
        """One :meth:`DamperResult.summary` per mu."""
        return [r.summary() for r in self.results]


    def to_csv(self, path: str) -> None:
        """One row per side-stay angle, atomically: mu [deg], the damper, the damping that
        suppresses shimmy c_min (empty for an incomplete study), the baseline, the limiting
        shimmy type and bifurcation, its V [m/s], Fz [N] and frequency [Hz]."""
        from continuation.branch import write_csv

        rows = self.summary()
        names = ("mu", "damper", "status", "c_min", "c_baseline", "limiting_dominant_dof",
                 "limiting_bifurcation", "v", "fz", "freq_hz", "feasible", "confirmed")
        cols = {k: np.array(["" if r.get(k) is None else r.get(k) for r in rows],
                            dtype=object) for k in names}
        unit = Parameters.unit(rows[0]["damper"]) if rows else ""
        write_csv(cols, path, {"mu": "deg", "c_min": unit, "c_baseline": unit, "v": "m/s",
                               "fz": "N", "freq_hz": "Hz"})


# ============================================================================ helpers
def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


@dataclass
class _Ctx:
    """What the curve runners need: the damper, its window, notes."""

    damper: str
    c_lo: float
    c_hi: float
    notes: list[str]
    model: str = "reduced model"

    def part(self, what: str, result: Any) -> None:
        """Note a part that did not run to its end; an interrupted part stops the study."""
        status = Status(result.status)
        if status is Status.INTERRUPTED:
            raise KeyboardInterrupt(f"{what}: interrupted")
        if not status.complete:
            self.notes.append(f"{what} did not run to its end ({status}): {result.message}")


def _plane_problem(model: Model, params: Parameters) -> WithoutModeFamily:
    """The model's problem in (V, Fz, c) for the box refinement, without the mode-family
    label (which follows each mode to Fz = 0, about 0.1 s per Hopf point; the refinement
    locates dozens of Hopf points and needs only their dominant DoF)."""
    return WithoutModeFamily(model.problem(params))


def _operating(problem: ODEProblem, p: np.ndarray) -> tuple[float, float]:
    if isinstance(problem, PathProblem):
        return problem.operating_point(p[0])
    return float(p[0]), float(p[1])


def _with(p: np.ndarray, i: int, v: float) -> np.ndarray:
    q = np.array(p, dtype=float)
    q[i] = v
    return q


def _near_existing(curves: Sequence[DampingCurve], kind: str, coordinate: str, path_index: int,
                   x: float, c: float, xscale: float, cscale: float) -> bool:
    """Does (x, c) lie on a curve of this kind already followed on this path (within the
    shared ON_CURVE_TOL in window units)?"""
    return any(cv.type == kind and cv.coordinate == coordinate and cv.path_index == path_index
               and distance_to_polyline(cv.x, cv.c, x, c, (xscale, cscale)) < ON_CURVE_TOL
               for cv in curves)


def _curve(problem: ODEProblem, start: HopfPoint | CyclePoint, coord: str,
           xwin: tuple[float, float], ctx: _Ctx, path_index: int,
           seed: str) -> DampingCurve | None:
    """Follow the Hopf, LPC or TR curve through the located point ``start`` (found in its
    ``param_name``: ``coord`` or the damper) in (coord, damper), both directions; mark the
    points that count and refine the top."""
    kind, located_in = start.type, start.param_name
    if located_in == coord:
        other, win = ctx.damper, Window(xwin[0], xwin[1], ctx.c_lo, ctx.c_hi)
    else:
        other, win = coord, Window(ctx.c_lo, ctx.c_hi, xwin[0], xwin[1])
    what = f"{'Hopf' if kind == 'H' else kind} curve ({seed})"
    try:   # the kinds' default steps; LPC/TR curves on 25 mesh intervals
        cv = continuation(start, (located_in, other), settings=ContinuationSettings(window=win),
                          direction="both", problem=problem)
    except (ConvergenceError, ParameterError, np.linalg.LinAlgError, RuntimeError) as exc:
        ctx.notes.append(f"{what}: {exc}")
        return None
    ctx.part(what, cv)
    p = np.asarray(start.p, float)
    ia, ib = problem.index(located_in), problem.index(other)
    qs = [_with(_with(p, ia, a), ib, b) for a, b in zip(cv.a, cv.b)]
    VF = np.array([_operating(problem, q) for q in qs]).reshape(-1, 2)
    xs, cs = (cv.a, cv.b) if located_in == coord else (cv.b, cv.a)
    curve = DampingCurve(type=kind, coordinate=coord, x=xs, c=cs, V=VF[:, 0], Fz=VF[:, 1],
                         counted=np.ones(xs.size, bool), path_index=path_index, seed=seed,
                         message=cv.message, status=cv.status)
    if kind == "H":
        return _hopf_top(problem, curve, cv.x, cv.omega, p, xwin, ctx)
    counted = np.array([_counted_cycle(problem, kind, q, ia, cv.mesh[k], cv.ncol,
                                       cv.profiles[k], float(cv.period[k]), float(cv.a[k]))
                        for k, q in enumerate(qs)], bool)
    return _cycle_top(problem, dataclasses.replace(curve, counted=counted, ncol=cv.ncol), cv,
                      p, xwin, ctx)


# ---------------------------------------------------------------------------- Hopf curves
def _locate_in_c(problem: ODEProblem, x0: np.ndarray, p: np.ndarray, ix: int, xval: float,
                 cval: float, ctx: _Ctx, omega: float) -> HopfPoint:
    """The Hopf point of the mode of frequency omega at coordinate xval, located in the
    damping from (x0, cval) (regular at the top of a curve, where locating in x is not)."""
    return locate_hopf(problem, x0, _with(_with(p, ix, xval), problem.index(ctx.damper), cval),
                       ctx.damper, omega=omega, omega_rtol=0.03)


def _hopf_top(problem: ODEProblem, curve: DampingCurve, X: np.ndarray, om: np.ndarray,
              p: np.ndarray, xwin: tuple[float, float], ctx: _Ctx) -> DampingCurve:
    """Refine the top of a Hopf curve: Brent's method on c_H(x) (the Hopf point located in c at
    fixed x) around the highest point, or the Hopf point on the window edge the curve left
    through."""
    from scipy.optimize import minimize_scalar

    xs, cs = curve.x, curve.c
    ix, ic = problem.index(curve.coordinate), problem.index(ctx.damper)
    k = int(np.argmax(cs))
    x_top, c_top, state, w = float(xs[k]), float(cs[k]), X[k], float(om[k])
    top: HopfPoint | None = None
    span = xwin[1] - xwin[0]
    try:
        if 0 < k < xs.size - 1:
            lo, hi = sorted((float(xs[k - 1]), float(xs[k + 1])))
            cache: dict[float, HopfPoint] = {}

            def g(xv: float) -> float:
                cg = float(np.interp(xv, *_sorted_pair(xs[k - 1:k + 2], cs[k - 1:k + 2])))
                h = _locate_in_c(problem, state, p, ix, xv, cg, ctx, w)
                cache[xv] = h
                return -h.param

            if hi - lo > 1e-12 * max(1.0, span):
                res = minimize_scalar(g, bounds=(lo, hi), method="bounded",
                                      options={"xatol": 1e-9 * max(1.0, span)})
                h = cache.get(float(res.x)) or _locate_in_c(problem, state, p, ix,
                                                            float(res.x), c_top, ctx, w)
                if h.param >= c_top - 1e-6 * max(1.0, c_top):
                    x_top, top = float(res.x), h
        else:
            # the curve left the window: if through an x-edge, locate the Hopf point there
            for edge in xwin:
                if abs(xs[k] - edge) < 0.03 * span:
                    h = _locate_in_c(problem, state, p, ix, edge, c_top, ctx, w)
                    if h.param > c_top:
                        x_top, top = float(edge), h
                    break
    except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
        ctx.notes.append(f"Hopf top refinement ({curve.seed}): {exc}")
    if top is not None:
        c_top, state, w = float(top.param), top.x, top.omega
    q = _with(_with(p, ix, x_top), ic, c_top)
    V, Fz = _operating(problem, q)
    dof = top.dominant_dof if top is not None else _mode_dof(problem, state, q, w)
    return dataclasses.replace(curve, c_top=c_top, x_top=x_top, V_top=V, Fz_top=Fz,
                               dominant_dof=dof, freq_hz=w / (2 * math.pi),
                               top_state=np.asarray(state, float), top_point=top)


def _sorted_pair(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    o = np.argsort(a)
    return np.asarray(a)[o], np.asarray(b)[o]


def _counted_cycle(problem: ODEProblem, kind: str, q: np.ndarray, ia: int, mesh: np.ndarray,
                   ncol: int, U: np.ndarray, T: float, a: float) -> bool:
    """Does the critical orbit of an LPC / TR point bound a stable orbit (no multiplier outside
    the unit circle besides the trivial and the critical ones)? False where that cannot be
    computed."""
    try:
        disc = Discretisation(problem, q, ia, CollocationMesh(np.asarray(mesh, float), ncol))
        y = np.concatenate([np.asarray(U, float).ravel(), [T, a]])
        disc.set_reference(y)
        _, DF = disc.residual_jacobian(y)
        mu = np.linalg.eigvals(disc.monodromy(DF))
    except (ConvergenceError, ParameterError, np.linalg.LinAlgError, ValueError):
        return False
    drop = [int(np.argmin(np.abs(mu - 1.0)))]
    if kind == "LPC":
        rest = [k for k in range(mu.size) if k not in drop]
        drop.append(rest[int(np.argmin(np.abs(mu[rest] - 1.0)))])
    else:
        cplx = [k for k in range(mu.size) if k not in drop and abs(mu[k].imag) > 1e-9]
        if cplx:
            k1 = cplx[int(np.argmin(np.abs(np.abs(mu[cplx]) - 1.0)))]
            k2 = int(np.argmin(np.abs(mu - np.conj(mu[k1])) + 1e9 * (np.arange(mu.size) == k1)))
            drop += [k1, k2]
    rest = np.delete(mu, drop)
    return bool(np.all(np.abs(rest) < 1.0 + _MULT_TOL))


def _parabola_top(t: np.ndarray, x: np.ndarray, c: np.ndarray, k: int
                  ) -> tuple[float, float, float]:
    """Top of c through points k-1, k, k+1 (quadratics in the curve parameter t): (x, c, w)
    with w the fraction of the way to the neighbour (for interpolating other quantities)."""
    if k <= 0 or k >= c.size - 1:
        return float(x[k]), float(c[k]), 0.0
    tt = t[k - 1:k + 2] - t[k]
    A = np.vander(tt, 3)
    try:
        cc = np.linalg.solve(A, c[k - 1:k + 2])
        xx = np.linalg.solve(A, x[k - 1:k + 2])
    except np.linalg.LinAlgError:
        return float(x[k]), float(c[k]), 0.0
    if cc[0] >= 0:
        return float(x[k]), float(c[k]), 0.0
    ts = float(np.clip(-cc[1] / (2 * cc[0]), tt[0], tt[2]))
    return float(np.polyval(xx, ts)), float(np.polyval(cc, ts)), ts


# ---------------------------------------------------------------------------- LPC / TR curves
def _cycle_top(problem: ODEProblem, curve: DampingCurve, c, p: np.ndarray,
               xwin: tuple[float, float], ctx: _Ctx) -> DampingCurve:
    """Refine the top of an LPC or TR curve ``c`` (the engine's): a parabola through the three
    highest counted points, or the linear extrapolation to the x-edge the curve left through."""
    xs, cs, counted, M = curve.x, curve.c, curve.counted, curve.x.size
    ix, ic = problem.index(curve.coordinate), problem.index(ctx.damper)
    if not np.any(counted):
        return curve
    cm = np.where(counted, cs, -np.inf)
    k = int(np.argmax(cm))
    span = xwin[1] - xwin[0]
    cspan = ctx.c_hi - ctx.c_lo
    t = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs) / span, np.diff(cs) / cspan))])
    if 0 < k < M - 1 and counted[k - 1] and counted[k + 1]:
        x_top, c_top, _ = _parabola_top(t, xs, cs, k)
    else:
        x_top, c_top = float(xs[k]), float(cs[k])
        # leaving the window through an x-edge: extrapolate linearly to the edge
        nb = k - 1 if k == M - 1 else (k + 1 if k == 0 else None)
        if nb is not None and counted[nb]:
            for edge in xwin:
                if abs(xs[k] - edge) < 0.03 * span and xs[k] != xs[nb]:
                    c_e = cs[k] + (edge - xs[k]) * (cs[k] - cs[nb]) / (xs[k] - xs[nb])
                    if c_e > c_top and (edge - xs[k]) * (xs[k] - xs[nb]) > 0:
                        x_top, c_top = float(edge), float(c_e)
                    break
    q = _with(_with(p, ix, x_top), ic, c_top)
    Vt, Ft = _operating(problem, q)
    U = np.asarray(c.profiles[k])
    return dataclasses.replace(curve, c_top=c_top, x_top=x_top, V_top=Vt, Fz_top=Ft,
                               dominant_dof=problem.classify_orbit(U, q),
                               freq_hz=1.0 / float(c.period[k]), top_profile=U,
                               top_mesh=np.asarray(c.mesh[k]), top_period=float(c.period[k]),
                               top_theta=float(c.theta[k]), top_curve=c, top_index=k)


# ============================================================================ seeds
def _path_seeds(risk: PathRisk, prob: PathProblem, p: np.ndarray, k_path: int, ctx: _Ctx,
                curves: list[DampingCurve]) -> None:
    """Curves in (s, c) from the Hopf points of straight rolling and from the LPC and torus
    points that bound a stable orbit on the path."""
    L = prob.path.length
    cscale = ctx.c_hi - ctx.c_lo
    c_now = float(p[prob.index(ctx.damper)])
    for hp in risk.equilibria.points("H"):
        interrupt.check()
        if _near_existing(curves, "H", "s", k_path, hp.param, c_now, L, cscale):
            continue
        if not hp.located:
            ctx.notes.append(f"path {k_path}: Hopf point at s = {hp.param:.6g} not located")
            continue
        cv = _curve(prob, hp, "s", (0.0, L), ctx, k_path,
                    f"path {k_path} H s={hp.param:.6g} c={c_now:g}")
        if cv is not None:
            curves.append(cv)
    for kb, br in enumerate(risk.branches):
        pieces = _stable_pieces(br, kb, L)
        bounding = [(pc.bound_lo, pc.lo) for pc in pieces] + [(pc.bound_hi, pc.hi)
                                                                for pc in pieces]
        for sp in br.special_points:
            if sp.type not in ("LPC", "TR"):
                continue
            if not any(t == sp.type and abs(v - sp.param) < 1e-9 * max(1.0, L)
                       for t, v in bounding):
                continue
            interrupt.check()
            if _near_existing(curves, sp.type, "s", k_path, sp.param, c_now, L, cscale):
                continue
            cv = _curve(prob, sp, "s", (0.0, L), ctx, k_path,
                        f"path {k_path} {sp.type} s={sp.param:.6g} c={c_now:g}")
            if cv is not None:
                curves.append(cv)


def _probe_settings(ctx: _Ctx) -> ContinuationSettings:
    return window_settings(DAMPING_PROBE, ctx.c_lo, ctx.c_hi)


def _probes(risk: PathRisk, prob: PathProblem, p: np.ndarray, k_path: int, ctx: _Ctx,
            curves: list[DampingCurve], probes: list[Probe]) -> None:
    """Continue in the damping from the middle of every risk interval of the path; follow the
    curve through the point where the probe's shimmy (or instability) ends."""
    L = prob.path.length
    ic = prob.index(ctx.damper)
    c0 = float(p[ic])
    cscale = ctx.c_hi - ctx.c_lo
    eq = risk.equilibria
    for iv in risk.intervals:
        interrupt.check()
        s_mid = 0.5 * (iv.s_start + iv.s_end)
        V, Fz = prob.operating_point(s_mid)
        if iv.category == "straight_rolling_unstable":
            k = int(np.argmin(np.abs(eq.param - s_mid)))
            q = _with(p, 0, float(eq.param[k]))
            try:
                br = continuation(prob, eq.x[k], q, ctx.damper, settings=_probe_settings(ctx))
            except (ConvergenceError, ParameterError) as exc:
                ctx.notes.append(f"path {k_path}: straight-rolling probe at s = {s_mid:.4g}: "
                                 f"{exc}")
                continue
            ctx.part(f"path {k_path}: straight-rolling probe at s = {s_mid:.4g}", br)
            hs = [h for h in br.points("H") if h.param > c0]
            persistent = bool(br.n_unstable[-1] > 0 and br.param[-1] >= ctx.c_hi * (1 - 1e-9))
            # the mode still unstable at the largest damping
            dof = (_mode_dof(prob, br.x[-1], _with(q, ic, float(br.param[-1]))) if persistent
                   else iv.dominant_dof)
            probes.append(Probe(target="straight", path_index=k_path, s=float(q[0]), V=V, Fz=Fz,
                                dominant_dof=dof, c_start=c0,
                                c_hit=float(hs[-1].param) if hs else math.nan,
                                hit_type="H" if hs else "", persistent=persistent,
                                message=br.message, status=br.status))
            for hp in hs:
                if _near_existing(curves, "H", "s", k_path, float(q[0]), hp.param, L, cscale):
                    continue
                if not hp.located:
                    ctx.notes.append(f"path {k_path}: Hopf point in {ctx.damper} at s = "
                                     f"{q[0]:.4g} not located")
                    continue
                cv = _curve(prob, hp, "s", (0.0, L), ctx, k_path,
                            f"path {k_path} probe s={q[0]:.6g} H c={hp.param:.6g}")
                if cv is not None:
                    curves.append(cv)
        elif iv.category in ("stable_shimmy", "hysteresis") and iv.branch >= 0:
            br0 = risk.branches[iv.branch]
            inside = np.where((br0.param >= iv.s_start) & (br0.param <= iv.s_end)
                              & br0.stable)[0]
            if inside.size == 0:
                continue
            m = int(inside[np.argmin(np.abs(br0.param[inside] - s_mid))])
            s_m = float(br0.param[m])
            guess = br0.guess_at(m, param=ctx.damper, p=_with(p, 0, s_m), n_points=300,
                                 problem=prob)
            try:
                br = continuation(guess, settings=_probe_settings(ctx), direction=1)
            except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
                ctx.notes.append(f"path {k_path}: orbit probe at s = {s_m:.4g}: {exc}")
                continue
            ctx.part(f"path {k_path}: orbit probe at s = {s_m:.4g}", br)
            hit = None
            for sp in br.special_points:
                if sp.index == 0 and sp.type != "H":
                    continue
                if sp.type in ("LPC", "TR", "PD", "BP") or (sp.type == "H" and sp.index > 0):
                    hit = sp
                    break
            first_unstable = np.where(~br.stable)[0]
            persistent = (hit is None and first_unstable.size == 0
                          and br.param[-1] >= ctx.c_hi * (1 - 1e-9))
            V_m, Fz_m = prob.operating_point(s_m)
            probes.append(Probe(target="orbit", path_index=k_path, s=s_m, V=V_m, Fz=Fz_m,
                                dominant_dof=iv.dominant_dof, c_start=c0,
                                c_hit=float(hit.param) if hit is not None else math.nan,
                                hit_type=hit.type if hit is not None else "",
                                persistent=bool(persistent), message=br.message,
                                status=br.status))
            if hit is None or hit.type not in ("LPC", "TR", "H"):
                continue
            if _near_existing(curves, hit.type, "s", k_path, s_m, hit.param, L, cscale):
                continue
            seed = f"path {k_path} probe s={s_m:.6g} {hit.type} c={hit.param:.6g}"
            cv = _curve(prob, hit, "s", (0.0, L), ctx, k_path, seed)
            if cv is not None:
                curves.append(cv)


# ============================================================================ main loop
def _check(c: float, risks: Sequence[PathRisk]) -> list[DamperCheck]:
    return [DamperCheck(damping=float(c), path_index=k, shimmy_free=r.shimmy_free,
                        categories=tuple(sorted({iv.category for iv in r.intervals})),
                        types=r.stable_shimmy_types, status=r.status)
            for k, r in enumerate(risks)]


def _no_shimmy(risks: Sequence[PathRisk]) -> bool:
    """No risk interval on any path (the loop's test; the verdict also needs every analysis
    complete, which the result's status records)."""
    return all(not r.intervals for r in risks)


def _best(curves: Sequence[DampingCurve], probes: Sequence[Probe]) -> LimitingPoint | None:
    best: LimitingPoint | None = None
    for cv in curves:
        if math.isfinite(cv.c_top) and (best is None or cv.c_top > best.damping):
            best = LimitingPoint(type=cv.type, damping=float(cv.c_top), V=float(cv.V_top),
                                 Fz=float(cv.Fz_top),
                                 s=float(cv.x_top) if cv.coordinate == "s" else math.nan,
                                 path_index=cv.path_index, dominant_dof=cv.dominant_dof,
                                 freq_hz=float(cv.freq_hz))
    # a probe that hit a boundary no curve was followed from (period doubling, branch point)
    for pr in probes:
        if pr.hit_type in ("PD", "BP") and math.isfinite(pr.c_hit) and (
                best is None or pr.c_hit > best.damping):
            best = LimitingPoint(type="probe", damping=pr.c_hit, V=pr.V, Fz=pr.Fz, s=pr.s,
                                 path_index=pr.path_index, dominant_dof=pr.dominant_dof,
                                 freq_hz=math.nan)
    return best


def _none_point() -> LimitingPoint:
    return LimitingPoint(type="none", damping=math.nan, V=math.nan, Fz=math.nan, s=math.nan,
                         path_index=-1, dominant_dof="", freq_hz=math.nan)


def _solve(params: Parameters, paths: list[OperatingPath], damper: str, *, c_min: float,
           c_max: float, margin: float, max_rounds: int, analysis: dict,
           refine: Callable | None, progress: bool, model: Model) -> dict:
    """The loop shared by the path and box studies."""
    if damper not in DAMPERS:
        raise ParameterError(f"damper {damper!r}: choose one of {list(DAMPERS)}")
    if not (math.isfinite(c_min) and math.isfinite(c_max) and 0 <= c_min < c_max):
        raise ParameterError(f"damping window [{c_min!r}, {c_max!r}] N m s/rad must satisfy "
                             "0 <= c_min < c_max")
    if not 0 < margin < 0.5:
        raise ParameterError(f"margin = {margin!r} must be in (0, 0.5)")
    notes: list[str] = []
    ctx = _Ctx(damper=damper, c_lo=c_min, c_hi=c_max, notes=notes, model=model.describe())
    c_now = min(max(float(getattr(params, damper)), c_min), c_max)
    curves: list[DampingCurve] = []
    probes: list[Probe] = []
    checks: list[DamperCheck] = []
    best: LimitingPoint | None = None
    confirmed = False
    persistent: set[str] = set()

    def run(c: float) -> list[PathRisk]:
        pr = params.replace(**{damper: c})
        out = []
        for k, path in enumerate(paths):
            interrupt.check()
            if progress:
                print(f"  analysing path {k} ({path.description}) at {damper} = {c:.6g}")
            out.append(analyze_path(pr, path, model=model, **analysis))
            ctx.part(f"path {k} at {damper} = {c:.6g}", out[-1])
        checks.extend(_check(c, out))
        return out

    try:
        risks = run(c_now)
        if _no_shimmy(risks) and c_now > c_min:
            c_now = c_min
            risks = run(c_now)
        if _no_shimmy(risks):
            notes.append(f"no shimmy at the smallest damping considered, {damper} = "
                         f"{c_min:g} N m s/rad")
            return _outcome(ctx, _basis(risks, damper, c_now), c_min, True, True, _none_point(),
                            persistent, curves, probes, checks, paths)
        for rnd in range(max_rounds):
            pr = params.replace(**{damper: c_now})
            for k, (path, risk) in enumerate(zip(paths, risks)):
                prob = PathProblem(path, pr, model=model)
                p = prob.with_values(s=0.0)
                _path_seeds(risk, prob, p, k, ctx, curves)
                _probes(risk, prob, p, k, ctx, curves, probes)
            for pb in probes:
                if pb.persistent:
                    persistent.add(pb.dominant_dof if pb.target == "orbit"
                                   else f"straight_rolling({pb.dominant_dof})")
            if persistent:
                break
            best = _best(curves, probes)
            if best is None:
                notes.append("no bifurcation curve could be followed from the shimmy found")
                break
            if refine is not None:
                best, extra = refine(best, curves, ctx, pr)
                if extra is not None and all(extra.description != q.description
                                             for q in paths):
                    paths.append(extra)
            c_next = best.damping * (1.0 + margin)
            if best.damping >= c_max * (1 - 1e-6) or c_next > c_max:
                persistent.add(best.dominant_dof or best.type)
                break
            risks = run(c_next)
            if _no_shimmy(risks):
                confirmed = True
                break
            left = sorted({f"{iv.category}:{iv.dominant_dof}" for r in risks for iv in r.intervals})
            notes.append(f"round {rnd}: shimmy remains at {damper} = {c_next:.6g} N m s/rad "
                         f"({left}); seeding again")
            c_now = c_next
    except (KeyboardInterrupt, SystemError) as exc:
        if not interrupt.is_interrupt(exc):
            raise
        interrupt.note_interrupt()
        return _outcome(ctx, [(Status.INTERRUPTED, "interrupted by the user")], math.nan, False,
                        False, best or _none_point(), persistent, curves, probes, checks, paths)
    feasible = not persistent and best is not None and confirmed
    if persistent:
        notes.append(f"{damper} alone does not remove {sorted(persistent)} up to "
                     f"{c_max:g} N m s/rad")
        basis = [(pb.status, f"probe at s = {pb.s:.4g} of path {pb.path_index}: {pb.message}")
                 for pb in probes if pb.persistent]
    elif confirmed:
        basis = _basis(risks, damper, checks[-1].damping)
    elif best is None:
        basis = [(Status.FAILED, notes[-1])]
    else:
        notes.append(f"not confirmed after {max_rounds} rounds")
        basis = [(Status.MAX_STEPS, f"{notes[-1]} (raise max_rounds)")]
    return _outcome(ctx, basis, best.damping if feasible else math.nan, feasible, confirmed,
                    best or _none_point(), persistent, curves, probes, checks, paths)


def _basis(risks: Sequence[PathRisk], damper: str, c: float) -> list[tuple[Status, str]]:
    return [(r.status, f"path {k} at {damper} = {c:.6g}: {r.message}")
            for k, r in enumerate(risks)]


def _outcome(ctx: _Ctx, basis: list[tuple[Status, str]], c_min: float, feasible: bool,
             confirmed: bool, limiting: LimitingPoint, persistent: set[str], curves: list,
             probes: list, checks: list, paths: list) -> dict:
    """The fields of a DamperResult; the verdict is withheld unless every part it rests on
    (``basis``: statuses and what they are) ran to its end."""
    status = worst_status([st for st, _ in basis])
    message = "; ".join(m for st, m in basis if not Status(st).complete)
    if not status.complete:
        ctx.notes.append(f"incomplete ({status}): no verdict; {message}")
        c_min, feasible, confirmed = math.nan, False, False
    return {"c_min": c_min, "feasible": feasible, "confirmed": confirmed, "limiting": limiting,
            "persistent": tuple(sorted(persistent)), "curves": tuple(curves),
            "probes": tuple(probes), "checks": tuple(checks), "notes": tuple(ctx.notes),
            "paths": tuple(paths), "status": status, "message": message,
            "model": ctx.model}


def minimum_damping_path(params: Parameters, path: OperatingPath, *, damper: str = "c_psi",
                         c_min: float = 0.0, c_max: float = 5000.0, margin: float = 0.01,
                         max_rounds: int = 4, isolas: bool = True, ntst: int = 40,
                         progress: bool = False, model: Model | None = None) -> DamperResult:
    """The least damping for which no stable shimmy exists along a path.

    Parameters
    ----------
    params : Parameters
        Baseline parameter set; the study starts from its damping.
    path : OperatingPath
        The path (take-off, landing, CSV table, line).
    damper : str
        'c_psi' (torsional, default), 'c_delta' or 'c_beta' [N m s/rad].
    c_min, c_max : float
        Damping window of the continuation [N m s/rad] (default 0 to 5000).
    margin : float
        The candidate is confirmed by path analyses at c* (1 + margin) (default 1 %).
    max_rounds : int
        Rounds of seeding and confirmation.
    isolas : bool
        Search for isolas by simulation in every path analysis.
    ntst : int
        Collocation mesh of the path analyses (the curves use 25 intervals).
    progress : bool
        Print what is being analysed.
    model : Model, optional
        The model (:class:`gear.model.Model`; default the reduced model).

    Returns
    -------
    DamperResult
        ``c_min`` and what sets it, or ``feasible = False`` with the persistent shimmy types;
        its ``status`` says whether every part ran to its end (only then is there a verdict).
    """
    out = _solve(params, [path], damper, c_min=c_min, c_max=c_max, margin=margin,
                 max_rounds=max_rounds, analysis={"isolas": isolas, "ntst": ntst},
                 refine=None, progress=progress, model=model or ReducedModel())
    return DamperResult(params=params, damper=damper, region="path", box=(),
                        c_search_min=float(c_min), c_search_max=float(c_max),
                        margin=float(margin), **out)


def box_lines(v_min: float, v_max: float, fz_min: float, fz_max: float,
              n_levels: int) -> list[OperatingPath]:
    """Horizontal lines of an operating box: n_levels loads evenly spaced up to fz_max (from
    fz_min if it is > 0, else the first level is fz_max / n_levels)."""
    if fz_min > 0:
        levels = np.linspace(fz_min, fz_max, max(n_levels, 1))
    else:
        levels = np.linspace(0.0, fz_max, max(n_levels, 1) + 1)[1:]
    return [line_path(v_min, v_max, float(f)) for f in levels]


def _top_start(cv: DampingCurve, kind: str, mlg: GearProblem, p: np.ndarray, damper: str):
    """What continues the curve through the top of ``cv`` in the plane problem: its located
    Hopf point (mapped from the path, nothing located again), a Hopf point located in the
    damping at a top that was not refined, or the critical orbit at the top (LPC, TR)."""
    if kind != "H":
        if cv.top_curve is None:
            raise ParameterError(f"the {kind} curve's top orbit is not known in this run (a "
                                 "curve loaded from a file)")
        return cv.top_curve.point_at(cv.top_index, param=damper, p=p, problem=mlg)
    h = cv.top_point
    if h is None:       # the mode of the curve's top (3 % in frequency, as in the refinement)
        w = 2 * math.pi * cv.freq_hz
        return locate_hopf(mlg, cv.top_state, p, damper,
                           omega=w if math.isfinite(w) and w > 0 else None)
    return dataclasses.replace(h.problem.plane_point(h) if isinstance(h.problem, PathProblem)
                               else h, problem=mlg)


def _ascend(best: LimitingPoint, curves: list[DampingCurve], ctx: _Ctx, params: Parameters,
            box: tuple[float, float, float, float], model: Model, max_iter: int = 6
            ) -> tuple[LimitingPoint, OperatingPath | None]:
    """Move the limiting point of a box study off its line: follow its curve in (Fz, c) at
    fixed V, then in (V, c) at fixed Fz, ... while its top rises."""
    v_min, v_max, fz_min, fz_max = box
    if best.type not in ("H", "LPC", "TR"):
        return best, None
    src = [cv for cv in curves if cv.type == best.type and cv.c_top == best.damping]
    if not src:
        return best, None
    mlg = _plane_problem(model, params)
    ic = mlg.index(ctx.damper)
    V, Fz, c = best.V, best.Fz, best.damping
    cur = src[0]
    moved = False
    for _ in range(max_iter):
        improved = False
        for coord in ("Fz", "V"):
            interrupt.check()
            p = _with(mlg.with_values(V=V, Fz=Fz), ic, c)
            xwin = (fz_min, fz_max) if coord == "Fz" else (v_min, v_max)
            seed = f"box refinement {coord} at (V, Fz) = ({V:.5g}, {Fz:.5g})"
            # continued from the top located in the damping at fixed (V, Fz): regular at a
            # top, where locating in the coordinate of the previous curve would be singular
            try:
                start = _top_start(cur, best.type, mlg, p, ctx.damper)
                new = _curve(mlg, start, coord, xwin, ctx, -1, seed)
            except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
                ctx.notes.append(f"{seed}: {exc}")
                new = None
            if new is None or not math.isfinite(new.c_top):
                continue
            curves.append(new)
            if new.c_top > c * (1 + 1e-7):
                V, Fz, c = float(new.V_top), float(new.Fz_top), float(new.c_top)
                cur = new
                improved = moved = True
        if not improved:
            break
    if not moved:
        return best, None
    lim = LimitingPoint(type=best.type, damping=c, V=V, Fz=Fz, s=math.nan, path_index=-1,
                        dominant_dof=cur.dominant_dof or best.dominant_dof,
                        freq_hz=float(cur.freq_hz))
    extra = line_path(v_min, v_max, Fz) if fz_min <= Fz <= fz_max else None
    return lim, extra


def minimum_damping_box(params: Parameters, *, v_min: float = 1.0, v_max: float = 80.0,
                        fz_min: float = 0.0, fz_max: float = 4e5, n_levels: int = 5,
                        damper: str = "c_psi", c_min: float = 0.0, c_max: float = 5000.0,
                        margin: float = 0.01, max_rounds: int = 4, isolas: bool = True,
                        ntst: int = 40, progress: bool = False, model: Model | None = None
                        ) -> DamperResult:
    """The least damping for which no stable shimmy exists anywhere in an operating box.

    Parameters
    ----------
    params : Parameters
        Baseline parameter set.
    v_min, v_max : float
        Speed range [m/s] (default 1 to 80: the paper's realistic range [0, 80] m/s, starting
        at 1 m/s because the model is singular at V = 0).
    fz_min, fz_max : float
        Load range [N] (default up to 4e5).
    n_levels : int
        Horizontal lines the box is analysed on (default 5, evenly spaced up to fz_max).
    damper, c_min, c_max, margin, max_rounds, isolas, ntst, progress, model
        As for :func:`minimum_damping_path`.
    """
    for name, v in (("v_min", v_min), ("v_max", v_max), ("fz_min", fz_min),
                    ("fz_max", fz_max)):
        if not math.isfinite(v):
            raise ParameterError(f"{name} = {v!r} must be finite")
    if not (0 < v_min < v_max):
        raise ParameterError(f"speed range [{v_min:g}, {v_max:g}] m/s must satisfy "
                             "0 < v_min < v_max")
    if not (0 <= fz_min < fz_max):
        raise ParameterError(f"load range [{fz_min:g}, {fz_max:g}] N must satisfy "
                             "0 <= fz_min < fz_max")
    if n_levels < 1:
        raise ParameterError(f"n_levels = {n_levels} must be >= 1")
    box = (float(v_min), float(v_max), float(fz_min), float(fz_max))
    lines = box_lines(v_min, v_max, fz_min, fz_max, n_levels)
    model = model or ReducedModel()

    def refine(best, curves, ctx, pr):
        return _ascend(best, curves, ctx, pr, box, model)

    out = _solve(params, lines, damper, c_min=c_min, c_max=c_max, margin=margin,
                 max_rounds=max_rounds, analysis={"isolas": isolas, "ntst": ntst},
                 refine=refine, progress=progress, model=model)
    return DamperResult(params=params, damper=damper, region="box", box=box,
                        c_search_min=float(c_min), c_search_max=float(c_max),
                        margin=float(margin), **out)


def _study_job(args: tuple) -> DamperResult:
    params_dict, kind, kw = args
    params = Parameters(**params_dict)
    if kind == "box":
        return minimum_damping_box(params, **kw)
    path = kw.pop("path")
    return minimum_damping_path(params, path, **kw)


def damper_study(params: Parameters, mus: Sequence[float], *,
                 path: OperatingPath | None = None, workers: int = 1,
                 **kwargs) -> DamperStudy:
    """:func:`minimum_damping_path` (if ``path`` is given) or :func:`minimum_damping_box` for
    every side-stay angle in ``mus`` [deg] (other parameters from ``params``), optionally on a
    process pool of ``workers`` processes. An interruption stops the study: the result holds
    the angles finished and has status ``interrupted``."""
    kind = "box" if path is None else "path"
    extra = {} if path is None else {"path": path}
    jobs = [(params.replace(mu=float(mu)).to_dict(), kind, {**kwargs, **extra}) for mu in mus]
    results: list[DamperResult] = []
    try:
        if workers > 1 and len(jobs) > 1:
            from ..workers import WorkerPool
            with WorkerPool(workers) as ex:
                results.extend(ex.map(_study_job, jobs))
        else:
            for job in jobs:
                interrupt.check()
                results.append(_study_job(job))
                if results[-1].status is Status.INTERRUPTED:
                    break
    except (KeyboardInterrupt, SystemError) as exc:
        if not interrupt.is_interrupt(exc):
            raise
        interrupt.note_interrupt()
    parts = [f"mu = {r.params.mu:g}: {r.message}" for r in results if not r.complete]
    statuses = [r.status for r in results]
    if len(results) < len(jobs):
        parts.insert(0, f"interrupted by the user after {len(results)} of {len(jobs)} angles")
        statuses.append(Status.INTERRUPTED)
    return DamperStudy(results=tuple(results), status=worst_status(statuses),
                       message="; ".join(parts))


def simulate_below(result: DamperResult, factor: float = 0.9, *, t_end: float = 40.0,
                   init: dict[str, float] | None = None, model: Model | None = None):
    """Simulate at the limiting point with the damping ``factor`` times the minimum (default
    10 % below): the shimmy it sets should be there.

    Starts from the critical orbit of an LPC/TR limit (a point of it, so that the stable orbit
    nearby is reached), or from straight rolling plus psi = 2 deg for a Hopf limit (straight
    rolling is unstable there below c_min). Returns the
    :class:`~gear.timeseries.SteadyState` of the last 3 s. ``model``: the model
    the study ran on (default the reduced model).
    """
    model = model or ReducedModel()

    if not result.complete:
        raise ParameterError(f"the study is incomplete ({result.status}: {result.message}): "
                             "there is no minimum damping to go below")
    if not result.feasible:
        raise ParameterError("the result is infeasible: there is no minimum damping to go "
                             "below")
    lim = result.limiting
    c = factor * result.c_min
    pr = result.params.replace(**{result.damper: c})
    x0 = None
    if init is None:
        src = [cv for cv in result.curves if cv.type == lim.type and cv.c_top == lim.damping]
        if src and src[0].top_profile.size:
            x0 = np.asarray(src[0].top_profile[0], float)
        else:
            init = {"psi": 2.0}
    run = model.simulate(pr, lim.V, lim.Fz, t_end, init=init, x0=x0, sample_rate=1000.0)
    return run.window(t_end - 3.0, t_end)
