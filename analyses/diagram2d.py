"""Two-parameter bifurcation diagrams in (V, Fz) for one side-stay angle (Figs. 10-12).

:func:`two_parameter_diagram` assembles, for one parameter set:

1. a dense family of one-parameter slices: straight rolling and every periodic-orbit branch in V
   at Fz values every few per cent of the Fz window (run on a local process pool);
2. the Hopf curves through the Hopf points of the slices (each curve once), with their
   double-Hopf, degenerate-Hopf, fold-Hopf and Bogdanov-Takens points;
3. the fold-of-cycles (LPC) and torus (TR) curves through the LPC and TR points of the slices;
   and the period-doubling (PD) curves through their PD points (a PD point bounds a stable
   interval as a fold or torus point does);
4. branches the slices missed - isolas not connected to any Hopf point - started on every slice
   that an LPC curve crosses without a matching fold on that slice;
5. the stability regions: the faces of the arrangement of the curves, each classified by the
   stable states the slices find inside it (:mod:`analyses.regions`), plus a check that
   every interval end of a slice lies on a curve of the right type.

Results are a :class:`Diagram2D`, saved as one ``.npz``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from continuation import (
    Codim2Point,
    ContinuationSettings,
    CycleCurve,
    CyclePoint,
    HopfCurve,
    HopfPoint,
    OrbitGuess,
    Status,
    Window,
    continuation,
    interrupt,
    locate_cycle_point,
)
from continuation.branch import stacked_columns, to_frame, true_runs, write_csv
from continuation.collocation import CollocationMesh
from continuation.settings import worst_status
from gear.model import Model
from gear.observables import table_units
from gear.parameters import V_MIN_DEFAULT, Parameters
from reduced_model.errors import ConvergenceError, ParameterError
from reduced_model.io import Saved, to_jsonable
from reduced_model.model import ReducedModel
from reduced_model.problem import MLGProblem

from .bifurcation import BifurcationDiagram, bifurcation_diagram, hopf_points
from .discovery import both_ways, on_branch, repeats
from .proximity import (
    ON_CURVE_TOL,
    distance_to_curves,
    hopf_on_curves,
    on_any_curve,
    same_curve,
    same_point,
)
from .regions import Region, regions_from_curves
from .steps import FILL_CYCLES, SLICE_CYCLES, window_settings
from .workers import WorkerPool, guarded

__all__ = ["SliceResult", "Diagram2D", "two_parameter_diagram", "BoundaryCheck",
           "hopf_curves", "merge_codim2", "diagram_settings", "check_hopf_coverage",
           "HOPF_CHECK_DFZ", "HOPF_CHECK_ROUNDS", "curve_defects", "BOUNDARY_OPEN_TOL",
           "cut_at_jumps"]


#: A slice's interval end at a special point farther than this (window units) from every
#: curve of its type is an open item (:meth:`Diagram2D.open_items`): the curve through it
#: was not followed. The boundaries of the followed curves lie within 4e-3 (mu = 0, 20).
BOUNDARY_OPEN_TOL = 0.01
#: Rounds of the Hopf-curve check: each starts curves from the Hopf points still off the
#: curves (:func:`check_hopf_coverage`).
HOPF_CHECK_ROUNDS = 2
#: Spacing of the check slices of straight rolling [N] (40 slices on the 1e6 N window).
HOPF_CHECK_DFZ = 2.5e4


@dataclass(frozen=True)
class SliceResult:
    """What one Fz slice contributes to the regions.

    Attributes
    ----------
    Fz : float
        Vertical force [N].
    straight_stable : tuple of (float, float)
        V intervals where straight rolling is stable [m/s].
    stable : tuple of (float, float, str)
        V intervals of stable shimmy and its type.
    special : tuple of (str, float)
        (type, V) of the H, LPC, TR and PD points on the slice.
    n_branches : int
        Periodic-orbit branches on the slice.
    unknown : tuple of (float, float)
        V spans [m/s] of orbits whose multipliers failed their accuracy check (stability
        unknown), each from the last checked orbit before to the first after: a face's
        sample there is not evidence of either state (:func:`analyses.regions.states_at`).
    morphs : tuple of (float, str, str)
        (V [m/s], type before, type after) where a run of stable orbits of one branch changes
        its dominant DoF between two orbits with no special point between them: one stable
        shimmy whose type changes continuously, so that the faces it crosses may hold
        samples of both types without a curve between them.
    pieces : tuple of (float, float, str, int)
        Each run of stable orbits of each branch, not merged with others (``stable`` merges
        overlapping runs of one type, as across the two folds of an S-shaped branch), cut
        where its orbits change dominant DoF: (V start, V end [m/s], the dominant DoF of
        its orbits there, the id of the run). A run whose orbits keep one type is one
        piece; the pieces of one run are one stable shimmy whose type changes continuously.
        The face samples read these (:func:`analyses.regions.states_at`). Empty in slices
        saved before they were recorded (each interval of ``stable`` then stands for
        itself).
    """

    Fz: float
    straight_stable: tuple[tuple[float, float], ...]
    stable: tuple[tuple[float, float, str], ...]
    special: tuple[tuple[str, float], ...]
    n_branches: int
    unknown: tuple[tuple[float, float], ...] = ()
    morphs: tuple[tuple[float, str, str], ...] = ()
    pieces: tuple[tuple[float, float, str, int], ...] = ()


@dataclass(frozen=True)
class BoundaryCheck:
    """Distance of a region boundary (a slice's interval end) to the nearest curve.

    Attributes
    ----------
    Fz, V : float
        The boundary point.
    type : str
        The special point that bounds the interval there (H, LPC, TR, ...).
    curve_type : str
        The curve family it should lie on ('hopf', 'lpc', 'tr').
    distance : float
        Distance to the nearest curve of that family, in window units (V / V-range, Fz /
        Fz-range); nan if no curve of that family was computed.
    """

    Fz: float
    V: float
    type: str
    curve_type: str
    distance: float


@dataclass(frozen=True)
class Diagram2D(Saved):
    """The two-parameter diagram of one parameter set.

    Attributes
    ----------
    params : Parameters
        Geometry and Table 1 values.
    window : Window
        V [m/s] by Fz [N].
    hopf_curves, lpc_curves, tr_curves : tuple
        The Hopf, fold-of-cycles and torus curves.
    pd_curves : tuple
        The period-doubling curves (empty in diagrams saved before they were followed).
    codim2 : tuple of Codim2Point
        HH, DH, BT, ZH points (duplicates on intersecting curves merged).
    slices : tuple of SliceResult
        The one-parameter family behind the regions.
    boundary : tuple of BoundaryCheck
        Every interval end of a slice and its distance to the curves.
    regions : tuple of Region
        The faces of the arrangement of the curves with their stable states (empty without
        cycles or curves).
    notes : tuple of str
        Failures and skipped seeds.
    timings : dict
        Wall time of each stage [s].
    status : Status
        ``completed`` when every slice ran to its end; otherwise the worst status of the
        slices (``interrupted`` if the user stopped the run: the stages not reached are
        empty). A curve that stopped early is named in ``notes`` (each curve has its own
        ``status``), and the faces it should have bounded come out unresolved.
    message : str
        What stopped early, if anything.
    settings : dict
        The settings it was computed with besides ``params`` and ``window`` (``n_slices``,
        ``ntst``, ``curves``, ``cycles``, ``slice_v_factor``), so that a saved diagram is
        never reused for other settings (empty in diagrams saved before they were recorded).
    unstarted_crossings : tuple of str
        The LPC-curve crossings of a slice at which no branch could be started, one
        sentence each with why (:func:`_fill_job`): open items (empty in diagrams saved
        before they were recorded).
    """

    params: Parameters
    window: Window
    hopf_curves: tuple[HopfCurve, ...]
    lpc_curves: tuple[CycleCurve, ...]
    tr_curves: tuple[CycleCurve, ...]
    codim2: tuple[Codim2Point, ...]
    slices: tuple[SliceResult, ...]
    boundary: tuple[BoundaryCheck, ...]
    regions: tuple[Region, ...] = ()
    notes: tuple[str, ...] = field(default=())
    timings: dict = field(default_factory=dict)
    status: Status = Status.COMPLETED
    message: str = ""
    settings: dict = field(default_factory=dict)
    hopf_off_curves: tuple[tuple[float, float, float], ...] = ()
    hopf_check: dict = field(default_factory=dict)
    pd_curves: tuple[CycleCurve, ...] = ()
    unstarted_crossings: tuple[str, ...] = ()

    def open_items(self) -> list[str]:
        """What the diagram does not cover, one sentence each: Hopf points of the check
        slices off every Hopf curve (:func:`check_hopf_coverage`), special points bounding
        a slice's stable interval farther than :data:`BOUNDARY_OPEN_TOL` from every curve of
        their type, LPC-curve crossings of a slice that start no branch, and unresolved
        faces."""
        out = [f"a Hopf point at (V, Fz) = ({v:.4g} m/s, {fz:.4g} N), {f:.4g} Hz, lies on no "
               "Hopf curve computed" for v, fz, f in self.hopf_off_curves]
        names = {"hopf": "Hopf", "lpc": "fold-of-cycles (LPC)", "tr": "torus (TR)",
                 "pd": "period-doubling (PD)"}
        for b in self.boundary:
            if math.isfinite(b.distance) and b.distance > BOUNDARY_OPEN_TOL:
                out.append(f"the {b.type} point at (V, Fz) = ({b.V:.4g} m/s, {b.Fz:.4g} N) "
                           f"that bounds a stable interval of its slice lies "
                           f"{b.distance:.3g} window units from every {names[b.curve_type]} "
                           "curve: the curve through it was not followed, and the faces "
                           "next to it may be classified across it")
        out.extend(f"{c}: a fold or isola of that slice is not computed there, and the LPC "
                   "curve there is checked by no branch (the faces beside it are bounded by "
                   "the curve as computed)" for c in self.unstarted_crossings)
        for r in self.regions:
            if r.status == "unresolved":
                why = face_reasons(self, r)
                votes = ", ".join(f"{n} x {lab}" for lab, n in getattr(r, "votes", ()))
                out.append(f"the face around (V, Fz) = ({r.sample[0]:.4g} m/s, "
                           f"{r.sample[1]:.4g} N) ({r.area:.1%} of the window) is unresolved: "
                           f"its slice samples disagree ({votes + ': ' if votes else ''}"
                           f"the majority {r.agreement:.0%} < 60 %; " + ("; ".join(why) if why else
                                       "a curve bounding a region inside it was not "
                                       "followed") + ")")
        return out

    def to_json(self) -> dict:
        """``curves`` (type hopf | lpc | tr | pd, points [{v, fz, freq_hz?}], closed) and
        ``codim2_points`` ([{type, v, fz}]), plus the slices and the boundary check."""
        curves = []
        for c in self.hopf_curves:
            curves.append({"type": "hopf", "closed": c.closed,
                           "points": [{"v": float(a), "fz": float(b), "freq_hz": float(f)}
                                      for a, b, f in zip(c.a, c.b, c.freq_hz)]})
        for kind, group in (("lpc", self.lpc_curves), ("tr", self.tr_curves),
                            ("pd", self.pd_curves)):
            for c in group:
                curves.append({"type": kind, "closed": c.closed, "end": c.end_reason,
                               "points": [{"v": float(a), "fz": float(b), "period": float(T)}
                                          for a, b, T in zip(c.a, c.b, c.period)]})
        return {"mu": self.params.mu, "window": to_jsonable(self.window), "curves": curves,
                "codim2_points": [{"type": p.type, "v": p.a, "fz": p.b,
                                   **{k: getattr(p, k) for k in ("freq_hz", "freq2_hz",
                                                                  "lyapunov")
                                      if math.isfinite(getattr(p, k))}}
                                  for p in self.codim2],
                "slices": to_jsonable(self.slices),
                "regions": [{"label": r.label, "status": r.status,
                             "straight_stable": r.straight_stable, "shimmy": list(r.shimmy),
                             "sample": {"v": float(r.sample[0]), "fz": float(r.sample[1])},
                             "area": r.area, "n_samples": r.n_samples,
                             "agreement": r.agreement,
                             "votes": [{"label": lab, "samples": n}
                                       for lab, n in getattr(r, "votes", ())]}
                            for r in self.regions],
                "boundary_max_distance": self.max_boundary_distance(),
                "hopf_check": dict(self.hopf_check),
                "hopf_off_curves": [{"v": v, "fz": fz, "freq_hz": f}
                                    for v, fz, f in self.hopf_off_curves],
                "open_items": self.open_items(),
                "status": str(self.status), "message": self.message,
                "notes": list(self.notes), "timings": dict(self.timings)}

    def max_boundary_distance(self) -> float:
        """Largest distance of a region boundary to its curve (window units; nan if none)."""
        d = [b.distance for b in self.boundary if math.isfinite(b.distance)]
        return max(d) if d else math.nan

    def check_loaded(self) -> None:
        """Consistency of a loaded diagram (raises ValueError naming the fault)."""
        if not isinstance(self.params, Parameters):
            raise ValueError(f"params = {self.params!r:.60} is not a Parameters")
        for name in ("hopf_curves", "lpc_curves", "tr_curves", "pd_curves"):
            for k, c in enumerate(getattr(self, name)):
                try:
                    c.check_loaded()
                except ValueError as exc:
                    raise ValueError(f"{name}[{k}]: {exc}") from None
        for r in self.regions:
            if r.exterior.ndim != 2 or r.exterior.shape[1] != 2 or not np.all(
                    np.isfinite(r.exterior)):
                raise ValueError("a region's boundary is not a finite (K, 2) polygon")

    def table(self) -> dict[str, np.ndarray]:
        """All curves one under the other: columns ``curve`` (index), ``type`` (hopf, lpc,
        tr), V, Fz and the curve's own columns (freq_hz, period, ...)."""
        parts = [({"curve": k, "type": t}, c) for k, (t, c) in enumerate(
            [("hopf", c) for c in self.hopf_curves] + [("lpc", c) for c in self.lpc_curves]
            + [("tr", c) for c in self.tr_curves] + [("pd", c) for c in self.pd_curves])]
        return stacked_columns(parts)

    def to_dataframe(self):
        """:meth:`table` as a pandas DataFrame (pandas is optional)."""
        table = self.table()
        return to_frame(table, table_units(table))

    def to_csv(self, path: str) -> None:
        """Write :meth:`table` as CSV, atomically."""
        table = self.table()
        write_csv(table, path, table_units(table))


# ----------------------------------------------------------------------------- processes
class _Pool:
    """The worker processes of one diagram, started at the first parallel stage and kept for
    the others (the compiled kernels are loaded once per process, not once per stage)."""

    def __init__(self, workers: int) -> None:
        self.workers = int(workers)
        self._ex: WorkerPool | None = None

    def map(self, fn, jobs: Sequence):
        """fn over jobs, in order (an iterator): in the worker processes when there are
        more than one of each, else here."""
        if self.workers > 1 and len(jobs) > 1:
            if self._ex is None:
                self._ex = WorkerPool(self.workers)
            return guarded(self._ex.map(fn, jobs))
        return map(fn, jobs)

    def close(self, exc: BaseException | None = None, *, terminate: bool = False) -> None:
        """Wait for the workers; after an exception (``exc``: an interrupt, a failure) or
        with ``terminate`` (an interrupted diagram) end them at once instead
        (:meth:`WorkerPool.terminate`)."""
        if self._ex is not None:
            ex, self._ex = self._ex, None
            if exc is not None:
                ex.__exit__(type(exc), exc, None)
            elif terminate:
                ex.terminate()
            else:
                ex.shutdown(wait=True, cancel_futures=True)


# ----------------------------------------------------------------------------- slices
def _slice_job(args: tuple) -> BifurcationDiagram:
    """One Fz slice (the Hopf points' mode labels are not needed by the diagram: skipped)."""
    params_dict, Fz, v_min, v_max, v_scan, ntst, cycles = args
    params = Parameters(**params_dict)
    if not cycles:
        from .bifurcation import hopf_points
        scan = hopf_points(params, Fz, v_min, v_max, labels=False)
        return BifurcationDiagram(params=params, Fz=float(Fz), v_min=v_min, v_max=v_max,
                                  hopf=scan, branches=(), origins=(), status=scan.status,
                                  message=scan.message)
    return bifurcation_diagram(params, Fz, v_min, v_max, ntst=ntst, ncol=4, isolas=False,
                               v_scan_max=v_scan, labels=False,
                               ds_max=window_settings(SLICE_CYCLES, v_min, v_max).ds_max,
                               open_ends=False)


def _run_slices(params: Parameters, fzs: Sequence[float], v_min: float, v_max: float,
                v_scan: float, ntst: int, pool: _Pool, progress: bool,
                cycles: bool = True, out: list | None = None) -> list[BifurcationDiagram]:
    """The slices, in order of Fz (appended to ``out`` as they finish, so that an interrupted
    run keeps the finished ones)."""
    jobs = [(params.to_dict(), float(fz), v_min, v_max, v_scan, ntst, cycles) for fz in fzs]
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(jobs), desc=f"slices mu={params.mu:g}", unit="slice")
    out = [] if out is None else out
    try:
        for d in pool.map(_slice_job, jobs):
            out.append(d)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return out


def _summarise(d: BifurcationDiagram) -> SliceResult:
    eq = d.hopf.equilibria
    st = eq.stable
    eq_runs = true_runs(st)
    ss = [(float(eq.param[i]), float(eq.param[j])) for i, j in eq_runs]
    # snap straight-rolling interval ends to the Hopf points: an end is the last stable
    # point of a run, and the Hopf point that ends it lies in the step to the next point
    hv = [h.param for h in d.hopf.hopf]
    P = np.asarray(eq.param, dtype=float)

    def snap(k: int, other: int) -> float:
        v = float(P[k])
        if not hv or not 0 <= other < P.size:
            return v
        lo, hi = sorted((v, float(P[other])))
        pad = 1e-9 * max(1.0, abs(hi))
        inside = [h for h in hv if lo - pad <= h <= hi + pad]
        return min(inside, key=lambda h: abs(h - v)) if inside else v

    ss = [(snap(i, i - 1) if a > d.v_min + 1e-9 else a, snap(j, j + 1) if b < d.v_max - 1e-9
           else b) for (i, j), (a, b) in zip(eq_runs, ss)]
    special = []
    for br in d.branches:
        for s in br.special_points:
            if s.type in ("H", "LPC", "TR", "PD"):
                special.append((s.type, float(s.param)))
    runs = [run for br in d.branches for run in _stable_runs(br)]
    return SliceResult(Fz=d.Fz, straight_stable=tuple(ss),
                       stable=tuple((a, b, dof) for a, b, dof in d.stable_intervals()),
                       pieces=tuple((a, b, t, k) for k, run in enumerate(runs)
                                    for a, b, t in run),
                       special=tuple(sorted(set(special), key=lambda t: t[1])),
                       n_branches=len(d.branches),
                       unknown=tuple(s for br in d.branches for s in _unknown_spans(br)),
                       morphs=tuple(m for br in d.branches for m in _morphs(br)))


def _morphs(br) -> list[tuple[float, str, str]]:
    """Where a branch's stable orbits change their dominant DoF from one orbit to the next
    (both stable: no change of stability between them): (V midway [m/s], type before,
    type after), in the order of V."""
    stable = np.asarray(br.n_unstable) == 0
    v = np.asarray(br.param, float)
    dof = list(br.dominant_dof)
    out = []
    for k in range(v.size - 1):
        if not (stable[k] and stable[k + 1]):
            continue
        if dof[k] and dof[k + 1] and dof[k] != dof[k + 1]:
            lo, hi = (dof[k], dof[k + 1]) if v[k + 1] >= v[k] else (dof[k + 1], dof[k])
            out.append((float(0.5 * (v[k] + v[k + 1])), lo, hi))
    return sorted(out)


def _stable_runs(br) -> list[list[tuple[float, float, str]]]:
    """The runs of stable orbits of branch ``br``, each as its pieces of one dominant DoF:
    ``[(a, v1, t0), (v1, v2, t1), ..., (vk, b, tk)]`` (V [m/s], in the order of V), cut
    midway between two consecutive orbits of different types. A run's ends ``a``, ``b`` are
    those of :meth:`CycleBranch.stable_intervals` (the special point that bounds it, else
    midway to the next orbit), but runs are not merged: stable runs of one type that
    overlap in V across a pair of folds (an S-shaped branch) are separate orbits, each with
    its own types. A run that turns back in V is one piece of the type of most of its
    orbits."""
    st = np.asarray(br.stable, bool)
    v = np.asarray(br.param, float)
    dof = list(br.dominant_dof)
    M = st.size
    bounds: dict[int, float] = {}
    for s in br.special_points:
        if s.type in ("TR", "LPC", "PD", "BP", "H"):
            bounds.setdefault(int(s.index), float(s.param))

    def edge(i: int, side: int) -> float:
        k = i if side < 0 else i + 1
        if k in bounds:
            return bounds[k]
        if side > 0 and i == M - 1 and i in bounds:
            return bounds[i]
        if side < 0 and i == 0 or side > 0 and i == M - 1:
            return float(v[i])
        return float(0.5 * (v[i] + v[i + side]))

    runs = [(list(range(i, j + 1)), edge(i, -1), edge(j, +1)) for i, j in true_runs(st)]
    if (getattr(br, "closed", False) and len(runs) > 1 and runs[0][0][0] == 0
            and runs[-1][0][-1] == M - 1 and v[0] == v[-1]
            and np.asarray(br.period)[0] == np.asarray(br.period)[-1]):
        # a run through a closed branch's first (= last) point is one run
        last, first = runs[-1], runs[0]
        runs = runs[1:-1] + [(last[0] + first[0], last[1], first[2])]
    out = []
    for idx, a, b in runs:
        lo, hi = sorted((a, b))
        if not hi > lo:
            continue
        typed = [q for q in idx if dof[q]]
        dofs = [dof[q] for q in typed]
        dom = max(sorted(set(dofs)), key=dofs.count) if dofs else ""
        path = np.concatenate([[a], v[idx], [b]])
        step = np.diff(path)
        if len(set(dofs)) < 2 or not (np.all(step >= 0) or np.all(step <= 0)):
            out.append([(float(lo), float(hi), dom)])
            continue
        typed.sort(key=lambda q: v[q])
        cuts = [(float(0.5 * (v[p] + v[q])), dof[q]) for p, q in zip(typed[:-1], typed[1:])
                if dof[p] != dof[q]]
        ends = [lo] + [c for c, _ in cuts] + [hi]
        types = [dof[typed[0]]] + [t for _, t in cuts]
        out.append([(float(x), float(y), t) for x, y, t in zip(ends[:-1], ends[1:], types)
                    if y > x])
    return out


def _unknown_spans(br) -> list[tuple[float, float]]:
    """The V spans [m/s] of a branch's runs of orbits with unknown stability
    (``n_unstable < 0``), each widened to the checked orbits on either side."""
    known = np.asarray(br.n_unstable) >= 0
    v = np.asarray(br.param, float)
    out = []
    i = 0
    while i < v.size:
        if known[i]:
            i += 1
            continue
        j = i
        while j + 1 < v.size and not known[j + 1]:
            j += 1
        lo, hi = v[max(i - 1, 0)], v[min(j + 1, v.size - 1)]
        out.append((float(min(lo, hi, *v[i:j + 1])), float(max(lo, hi, *v[i:j + 1]))))
        i = j + 1
    return out


def _clip(sl: SliceResult, window: Window) -> SliceResult:
    """Restrict a slice's intervals and special points to the V window."""
    import dataclasses

    lo, hi = window.a_min, window.a_max

    def cut(a: float, b: float) -> tuple[float, float] | None:
        a2, b2 = max(a, lo), min(b, hi)
        return (a2, b2) if b2 > a2 else None

    ss = tuple(c for c in (cut(a, b) for a, b in sl.straight_stable) if c)
    st = tuple((*c, t) for a, b, t in sl.stable if (c := cut(a, b)))
    sp = tuple((t, v) for t, v in sl.special if lo <= v <= hi)
    un = tuple(c for c in (cut(a, b) for a, b in sl.unknown) if c)
    mo = tuple(m for m in getattr(sl, "morphs", ()) if lo <= m[0] <= hi)
    pc = tuple((*c, t, k) for a, b, t, k in getattr(sl, "pieces", ()) if (c := cut(a, b)))
    return dataclasses.replace(sl, straight_stable=ss, stable=st, special=sp, unknown=un,
                               morphs=mo, pieces=pc)


# ----------------------------------------------------------------------------- curves
def merge_codim2(points: Sequence[Codim2Point], window: Window) -> list[Codim2Point]:
    """Codimension-two points, each once: points of one type closer than
    :data:`analyses.proximity.SAME_POINT_TOL` (window units) are one point (a curve
    continued both ways from a seed, or two curves through one point, list it twice)."""
    out: list[Codim2Point] = []
    for p in sorted(points, key=lambda p: (p.type, p.a)):
        if any(q.type == p.type and same_point((q.a, q.b), (p.a, p.b), window.scales)
               for q in out):
            continue
        out.append(p)
    return out


# ----------------------------------------------------------------------------- main
def two_parameter_diagram(params: Parameters, *, v_min: float = V_MIN_DEFAULT,
                          v_max: float = 350.0, fz_min: float = 0.0, fz_max: float = 1e6,
                          n_slices: int = 24, ntst: int = 20, workers: int = 2,
                          curves: bool = True, cycles: bool = True,
                          slice_v_factor: float = 3.0, progress: bool = False,
                          model: Model | None = None,
                          hopf_check_dfz: float = HOPF_CHECK_DFZ,
                          isolas: bool = True) -> Diagram2D:
    """The (V, Fz) diagram of one parameter set.

    Parameters
    ----------
    params : Parameters
        Geometry (mu, rho, ...) and Table 1 values.
    v_min, v_max : float
        V window [m/s] (v_min > 0).
    fz_min, fz_max : float
        Fz window [N].
    n_slices : int
        One-parameter slices, at the centres of n_slices equal Fz cells.
    ntst : int
        Collocation mesh of the slices (curves use 25 intervals).
    workers : int
        Processes for the slices, the three families of curves and the isola starts (1: all
        in this process; the results are the same).
    slice_v_factor : float
        The slices are continued up to ``slice_v_factor * v_max``, so that branches born at
        Hopf points beyond the window (the delta-shimmy of high loads) are found; regions and
        curves are clipped to the window.
    curves : bool
        Compute the two-parameter curves (False: slices and regions only).
    cycles : bool
        Compute periodic orbits (slices' branches, LPC and NS curves, regions); False gives
        the Hopf curves alone (Fig. 11), much faster.
    progress : bool
        Show progress bars.
    model : Model, optional
        The model (default: the reduced model). For any other model (the multibody gear)
        the diagram holds the Hopf curves with their codimension-two points only, seeded by
        the Hopf points of ``n_slices`` Fz slices (``ntst``, ``workers``, ``curves``,
        ``cycles`` and ``slice_v_factor`` unused; a note says so): each multibody cycle
        branch takes 20-60 s, a full diagram hours (docs/multibody.md).
    hopf_check_dfz : float
        Spacing [N] of the slices of straight rolling whose Hopf points must lie on the Hopf
        curves (:func:`check_hopf_coverage`; those off start curves, those still off are
        :attr:`Diagram2D.hopf_off_curves`); 0: no check.
    isolas : bool
        Start branches on the slices an LPC curve crosses without a fold there (step 4 of
        the module docstring); False skips that search (faster; misses such isolas).
    """
    if not (0 < v_min < v_max and 0 <= fz_min < fz_max) or not all(
            map(math.isfinite, (v_min, v_max, fz_min, fz_max))):
        raise ParameterError(f"window V in [{v_min}, {v_max}] m/s, Fz in [{fz_min}, {fz_max}] N "
                             "must satisfy 0 < v_min < v_max and 0 <= fz_min < fz_max")
    if n_slices < 2:
        raise ParameterError(f"n_slices = {n_slices} must be >= 2")
    window = Window(v_min, v_max, fz_min, fz_max)
    if model is not None and not isinstance(model, ReducedModel):
        return hopf_curve_diagram(model, params, window, n_slices, progress=progress)
    pool = _Pool(workers)
    try:
        d = _diagram(params, window, n_slices, ntst, pool, curves, cycles, slice_v_factor,
                     progress, hopf_check_dfz, isolas)
    except BaseException as exc:
        pool.close(exc)
        raise
    pool.close(terminate=d.status is Status.INTERRUPTED)
    return dataclasses.replace(d, settings=diagram_settings(
        n_slices=n_slices, ntst=ntst, curves=curves, cycles=cycles,
        slice_v_factor=slice_v_factor, hopf_check_dfz=hopf_check_dfz, isolas=isolas))


def diagram_settings(*, n_slices: int, ntst: int, curves: bool = True, cycles: bool = True,
                     slice_v_factor: float = 3.0, hopf_check_dfz: float = HOPF_CHECK_DFZ,
                     isolas: bool = True) -> dict:
    """The settings a :class:`Diagram2D` records (:attr:`Diagram2D.settings`), in the form
    saved files hold them (``isolas`` only when off, so that panels saved before it match)."""
    return {"n_slices": int(n_slices), "ntst": int(ntst), "curves": bool(curves),
            "cycles": bool(cycles), "slice_v_factor": float(slice_v_factor),
            "hopf_check_dfz": float(hopf_check_dfz), **({} if isolas else {"isolas": False})}


def _diagram(params: Parameters, window: Window, n_slices: int, ntst: int, pool: _Pool,
             curves: bool, cycles: bool, slice_v_factor: float, progress: bool,
             hopf_check_dfz: float = 0.0, isolas: bool = True) -> Diagram2D:
    """:func:`two_parameter_diagram` on a pool of processes."""
    v_min, v_max, fz_min, fz_max = window.a_min, window.a_max, window.b_min, window.b_max
    timings: dict[str, float] = {}
    notes: list[str] = []
    unstarted: list[str] = []
    t0 = time.perf_counter()
    dz = (fz_max - fz_min) / n_slices
    fzs = [fz_min + (k + 0.5) * dz for k in range(n_slices)]
    diags: list[BifurcationDiagram] = []
    sliced_ok = True
    try:
        _run_slices(params, fzs, v_min, v_max, max(v_max, slice_v_factor * v_max), ntst,
                    pool, progress, cycles, out=diags)
    except KeyboardInterrupt:
        sliced_ok = False
    timings["slices"] = time.perf_counter() - t0
    prob = MLGProblem(params)
    hopf_list: list[HopfCurve] = []
    hopf_off: tuple = ()
    hopf_record: dict = {}
    lpc_curves: list[CycleCurve] = []
    tr_curves: list[CycleCurve] = []
    pd_curves: list[CycleCurve] = []
    statuses = [d.status for d in diags]
    interrupted = Status.INTERRUPTED in statuses or not sliced_ok
    try:
        if curves and not interrupted:
            t1 = time.perf_counter()
            pd_ = params.to_dict()
            jobs = [("H", pd_, [h for d in diags for h in d.hopf.hopf], window, (), set(),
                     progress)]
            if cycles:
                jobs += [(kind, pd_, _cycle_seeds(diags, kind), window, (), set(), progress)
                         for kind in ("TR", "LPC", "PD")]
            results: dict = {}
            try:
                # families as they finish, in order: an interrupt keeps those finished
                for kind, r in zip([job[0] for job in jobs], pool.map(_curves_job, jobs)):
                    results[kind] = r
            except KeyboardInterrupt:
                interrupted = True
            tried: set = set()
            for kind, name in (("H", "hopf_curves"), ("LPC", "lpc_curves"),
                               ("TR", "tr_curves"), ("PD", "pd_curves")):
                if kind in results:
                    notes.extend(results[kind][1])
                    tried |= results[kind][2]
                    timings[name] = results[kind][3]
            hopf_list = results["H"][0] if "H" in results else []
            if hopf_check_dfz > 0 and "H" in results:
                t2 = time.perf_counter()
                hopf_list, off, hopf_record = check_hopf_coverage(
                    params, window, hopf_list, hopf_check_dfz, pool, notes, progress)
                hopf_off = tuple((float(h.param), float(h.p[prob.index("Fz")]),
                                  float(h.freq_hz)) for h in off)
                timings["hopf_check"] = time.perf_counter() - t2
            lpc_curves = results["LPC"][0] if "LPC" in results else []
            tr_curves = results["TR"][0] if "TR" in results else []
            pd_curves = results["PD"][0] if "PD" in results else []
            # the three families side by side (workers > 1): the wall time of the three
            timings["curves"] = time.perf_counter() - t1
        if curves and cycles and isolas and not interrupted:
            t1 = time.perf_counter()
            n_before = sum(len(d.branches) for d in diags)
            diags = _fill_missing_branches(prob, diags, lpc_curves, window, ntst, notes,
                                           pool, unstarted)
            if sum(len(d.branches) for d in diags) > n_before:
                # the new branches may carry folds and torus points of curves not yet followed
                tr_curves, lpc_curves, pd_curves = _more_cycle_curves(
                    pool, params, diags, window, (tr_curves, lpc_curves, pd_curves), tried,
                    notes, progress)
            timings["isolas"] = time.perf_counter() - t1
    except KeyboardInterrupt:
        interrupted = True
    # a curve that stopped early (a corrector failure inside the window) is reported in the
    # notes and on the figure (the faces it should have bounded are unresolved), but it does
    # not make the diagram incomplete: the slices are the diagram's computation of record
    curve_statuses = [c.status for group in (hopf_list, lpc_curves, tr_curves, pd_curves)
                      for c in group]
    for name, group in (("Hopf", hopf_list), ("LPC", lpc_curves), ("TR", tr_curves),
                        ("PD", pd_curves)):
        for c in group:
            if c.status is not Status.COMPLETED:
                notes.append(f"{name} curve from ({c.a[0]:.4g}, {c.b[0]:.4g}) stopped early: "
                             f"{c.message}")
    status = Status.INTERRUPTED if interrupted or Status.INTERRUPTED in curve_statuses \
        else worst_status(statuses)
    slices = [_clip(_summarise(d), window) for d in diags]
    codim2 = merge_codim2([p for c in hopf_list for p in c.special_points], window)
    boundary = _boundary_checks(slices, hopf_list, lpc_curves, tr_curves, window,
                                pd_curves) if curves else []
    regions: list[Region] = []
    if curves and cycles and not interrupted:
        t1 = time.perf_counter()

        extra: dict[float, SliceResult | None] = {}

        def extra_slice(Fz: float):
            # a face no slice crosses: one more slice through it (computed once: the faces
            # are classified again after each round of bridging)
            if float(Fz) in extra:
                return extra[float(Fz)]
            try:
                d = _slice_job((params.to_dict(), float(Fz), v_min, v_max,
                                max(v_max, slice_v_factor * v_max), ntst, True))
                extra[float(Fz)] = _clip(_summarise(d), window)
            except (ConvergenceError, ParameterError) as exc:
                notes.append(f"extra slice at Fz = {Fz:g} N: {exc}")
                extra[float(Fz)] = None
            return extra[float(Fz)]

        try:
            regions, more = regions_from_curves(
                list(hopf_list) + list(lpc_curves) + list(tr_curves) + list(pd_curves),
                slices, window,
                extra_slice=extra_slice)
            done: set = set()
            for _ in range(BRIDGE_ROUNDS if isolas else 0):
                if not any(r.status == "unresolved" for r in regions):
                    break
                # a stable orbit one slice of a face has and another lacks: continued in Fz
                # to the other slice, where a branch is started if it gets there stable, and
                # the curve through the point that bounds it on the way is followed
                found: list = []
                diags, bridged = _bridge_faces(prob, diags, regions, slices, window, ntst,
                                               notes, done=done, seeds=found)
                if not bridged and not found:
                    break
                tr_curves, lpc_curves, pd_curves = _more_cycle_curves(
                    pool, params, diags, window, (tr_curves, lpc_curves, pd_curves), tried,
                    notes, progress, found)
                slices = [_clip(_summarise(d), window) for d in diags]
                boundary = _boundary_checks(slices, hopf_list, lpc_curves, tr_curves,
                                            window, pd_curves)
                regions, more = regions_from_curves(
                    list(hopf_list) + list(lpc_curves) + list(tr_curves)
                    + list(pd_curves), slices, window, extra_slice=extra_slice)
            slices = sorted(slices + more, key=lambda sl: sl.Fz)
        except KeyboardInterrupt:
            interrupted, status = True, Status.INTERRUPTED
        timings["regions"] = time.perf_counter() - t1
    timings["total"] = time.perf_counter() - t0
    for d in diags:
        notes.extend(f"Fz = {d.Fz:g} N: {n}" for n in d.notes)
    message = ("interrupted by the user" if status is Status.INTERRUPTED else
               "" if status is Status.COMPLETED else
               f"{sum(s is not Status.COMPLETED for s in statuses)} of {len(statuses)} slices "
               "did not run to their ends (see notes)")
    return Diagram2D(params=params, window=window, hopf_curves=tuple(hopf_list),
                     lpc_curves=tuple(lpc_curves), tr_curves=tuple(tr_curves),
                     codim2=tuple(codim2), slices=tuple(slices), boundary=tuple(boundary),
                     regions=tuple(regions), notes=tuple(notes), timings=timings,
                     status=status, message=message, hopf_off_curves=hopf_off,
                     hopf_check=hopf_record, pd_curves=tuple(pd_curves),
                     unstarted_crossings=tuple(unstarted))


def _more_cycle_curves(pool: _Pool, params: Parameters, diags: list[BifurcationDiagram],
                       window: Window, curves: tuple[list, list, list], tried: set,
                       notes: list[str], progress: bool, found: Sequence = ()
                       ) -> tuple[list, list, list]:
    """The TR, LPC and PD curves (``curves``, in that order) with those through the slices'
    special points not yet on one (and through ``found``: (Fz [N], special point) pairs
    met by a bridging continuation) followed, the three families on the pool side by side;
    their notes appended to ``notes``."""
    more = list(pool.map(_curves_job, [
        (kind, params.to_dict(), _cycle_seeds(diags, kind)
         + [(fz, sp) for fz, sp in found if sp.type == kind], window, existing,
         {k for k in tried if k[0] == kind}, progress)
        for kind, existing in zip(("TR", "LPC", "PD"), curves)]))
    notes.extend(more[1][1] + more[0][1] + more[2][1])
    return more[0][0], more[1][0], more[2][0]


def check_hopf_coverage(params: Parameters, window: Window, curves: Sequence[HopfCurve],
                        dfz: float, pool: _Pool, notes: list[str], progress: bool = False
                        ) -> tuple[list[HopfCurve], list[HopfPoint], dict]:
    """Check that every Hopf point of straight rolling on slices every ``dfz`` [N] (at the
    centres of equal cells of the Fz window) lies on one of ``curves``
    (:func:`analyses.proximity.hopf_on_curves`); the points that do not start new curves, for
    up to :data:`HOPF_CHECK_ROUNDS` rounds (a seed whose curve repeats one already there is
    on it).

    Returns
    -------
    (curves, off, record)
        The curves (``curves`` and the new ones), the Hopf points still off them, and
        ``{"dfz", "n_slices", "points", "new_curves", "off", "seconds"}``.
    """
    t0 = time.perf_counter()
    n = max(2, int(math.ceil((window.b_max - window.b_min) / dfz - 1e-9)))
    dz = (window.b_max - window.b_min) / n
    fzs = [window.b_min + (k + 0.5) * dz for k in range(n)]
    scans = _run_slices(params, fzs, window.a_min, window.a_max, window.a_max, 0, pool,
                        progress, cycles=False)
    ifz = MLGProblem(params).index("Fz")
    points = [h for d in scans for h in d.hopf.hopf
              if h.located and window.contains(h.param, float(h.p[ifz]))]
    out = list(curves)

    def off_of(pts: Sequence[HopfPoint]) -> list[HopfPoint]:
        return [h for h in pts if not hopf_on_curves(out, h.param, float(h.p[ifz]),
                                                      h.freq_hz, window.scales)]

    off = off_of(points)
    for _ in range(HOPF_CHECK_ROUNDS):
        if not off:
            break
        repeated: list[HopfPoint] = []
        out = hopf_curves(MLGProblem(params), off, window, notes=notes, progress=progress,
                          existing=out, repeated=repeated)
        seen = {id(h) for h in repeated}
        off = off_of([h for h in off if id(h) not in seen])
    for d in scans:
        if d.status is not Status.COMPLETED:
            notes.append(f"Hopf check slice at Fz = {d.Fz:g} N: {d.message}")
    record = {"dfz": float(dfz), "n_slices": n, "points": len(points),
              "new_curves": len(out) - len(curves), "off": len(off),
              "seconds": time.perf_counter() - t0}
    return out, off, record


def hopf_curve_diagram(model: Model, params: Parameters, window: Window, n_slices: int, *,
                       progress: bool = False) -> Diagram2D:
    """The Hopf curves of ``model`` in ``window`` with their codimension-two points, seeded by
    the Hopf points of ``n_slices`` Fz slices at the centres of equal cells (a
    :class:`Diagram2D` without cycles: no LPC or torus curves, no regions)."""
    t0 = time.perf_counter()
    prob = model.problem(params)
    dz = (window.b_max - window.b_min) / n_slices
    seeds = [h for k in range(n_slices)
             for h in hopf_points(params, window.b_min + (k + 0.5) * dz, window.a_min,
                                  window.a_max, problem=prob).hopf]
    curves = tuple(hopf_curves(prob, seeds, window, progress=progress))
    status = worst_status([c.status for c in curves])
    return Diagram2D(params=params, window=window, hopf_curves=curves, lpc_curves=(),
                     tr_curves=(), codim2=tuple(merge_codim2(
                         [p for c in curves for p in c.special_points], window)),
                     slices=(), boundary=(), notes=(f"{model.describe()}: Hopf curves only",),
                     timings={"total": time.perf_counter() - t0}, status=status,
                     message="" if status == "completed" else "a Hopf curve stopped early")


def hopf_curves(problem, seeds: Sequence[HopfPoint], window: Window, *,
                settings: ContinuationSettings | None = None, notes: list[str] | None = None,
                progress: bool = False, existing: Sequence[HopfCurve] = (),
                repeated: list | None = None) -> list[HopfCurve]:
    """The Hopf curves in (V, Fz) through ``seeds`` (Hopf points in V, e.g. of Fz slices),
    each curve once, for any gear problem (reduced or multibody).

    A seed already on a computed curve (within :data:`analyses.proximity.ON_CURVE_TOL`,
    with a frequency within 3 %) starts none; a curve that repeats another is dropped.
    ``settings`` (e.g. ``max_steps``, ``ds_max`` in window units) override the engine's
    defaults; the window is ``window``. Failures are appended to ``notes``. An interruption
    raises KeyboardInterrupt. ``existing`` curves are kept first (seeds on them start none);
    seeds whose curve repeats a curve already there are appended to ``repeated`` (a curve
    through the seed exists: the seed is on it, though maybe off its polyline where it
    bends).
    """
    notes = [] if notes is None else notes
    out: list[HopfCurve] = list(existing)
    ifz = problem.index("Fz")
    settings = (settings or ContinuationSettings()).replace(window=window)
    for h in seeds:
        Fz = float(h.p[ifz])
        if not window.contains(h.param, Fz):
            continue
        if hopf_on_curves(out, h.param, Fz, h.freq_hz, window.scales):
            continue
        try:
            c = continuation(h, ("V", "Fz"), settings=settings, direction="both",
                             progress=progress, problem=problem)
        except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
            notes.append(f"Hopf curve from (V, Fz) = ({h.param:.4g}, {Fz:.4g}): {exc}")
            continue
        if c.status is Status.INTERRUPTED:
            raise KeyboardInterrupt
        if not any(same_curve(c, o, window.scales) for o in out):
            out.append(c)
        elif repeated is not None:
            repeated.append(h)
    return out


def _cycle_seeds(diags: Sequence[BifurcationDiagram], kind: str) -> list[tuple[float, object]]:
    """The slices' special points of one kind, as (Fz, point), in order of the slices."""
    return [(float(d.Fz), sp) for d in diags for br in d.branches for sp in br.special_points
            if sp.type == kind]


#: Largest step of the LPC and TR curves [window units] (the engine's default for curves).
CURVE_DS_MAX = 0.03
#: Collocation intervals of the last attempt at an LPC, TR or PD curve that stopped with a
#: corrector failure on 25 (a PD curve at mu = 24 deg: on 25 intervals it fails within
#: 0.05 window units of its seed at (98.5 m/s, 9.06e5 N) both ways; on 60 it reaches the
#: window's top edge).
CURVE_FINE_NTST = 60
#: A chord of a curve longer than this [window units] (a corrector that went far from its
#: prediction) or a turn sharper than :data:`CURVE_KINK_DEG` between chords longer than
#: :data:`CURVE_KINK_MIN` makes the curve computed again with steps :data:`CURVE_REFINE`
#: times smaller.
CURVE_CHORD_MAX = 0.045
CURVE_KINK_DEG = 30.0
CURVE_KINK_MIN = 0.004
CURVE_REFINE = 4


#: A chord longer than this [window units], several times the largest step, is a jump of
#: the corrector onto another curve: the curve is cut there (:func:`cut_at_jumps`).
CURVE_JUMP = 0.1


def cut_at_jumps(c: CycleCurve, seed: tuple[float, float], window: Window
                 ) -> tuple[CycleCurve, list[str]]:
    """The part of curve ``c`` through its point nearest to ``seed`` (V [m/s], Fz [N])
    between chords longer than :data:`CURVE_JUMP` window units (the corrector jumped onto
    another curve there: what follows a jump is not this curve), and one sentence per cut."""
    sa, sb = window.scales
    a, b = np.asarray(c.a, float), np.asarray(c.b, float)
    h = np.hypot(np.diff(a) / sa, np.diff(b) / sb)
    jumps = np.flatnonzero(h > CURVE_JUMP)
    if jumps.size == 0:
        return c, []
    k0 = int(np.argmin(np.hypot((a - seed[0]) / sa, (b - seed[1]) / sb)))
    lo = int(max([j + 1 for j in jumps if j < k0], default=0))
    hi = int(min([j for j in jumps if j >= k0], default=a.size - 1))
    cuts = [f"cut at a jump of {h[j]:.3g} window units from (V, Fz) = ({a[j]:.4g} m/s, "
            f"{b[j]:.4g} N) to ({a[j + 1]:.4g}, {b[j + 1]:.4g}) (the corrector converged "
            "onto another curve)" for j in jumps if j == lo - 1 or j == hi]
    changes = {name: getattr(c, name)[lo:hi + 1] for name in c._along}
    changes["special_points"] = tuple(dataclasses.replace(p, index=p.index - lo)
                                      for p in c.special_points
                                      if lo <= getattr(p, "index", lo) <= hi)
    changes["message"] = f"{c.message}; " + "; ".join(cuts)
    return dataclasses.replace(c, **changes), cuts


def curve_defects(a: np.ndarray, b: np.ndarray, window: Window) -> list[str]:
    """Where a polyline in (V, Fz) is not a faithful curve: chords longer than
    :data:`CURVE_CHORD_MAX` and turns sharper than :data:`CURVE_KINK_DEG` (between chords
    longer than :data:`CURVE_KINK_MIN`), in the window's scales; one sentence each."""
    sa, sb = window.scales
    x = np.column_stack([np.asarray(a, float) / sa, np.asarray(b, float) / sb])
    d = np.diff(x, axis=0)
    h = np.hypot(d[:, 0], d[:, 1])
    out = [f"a chord of {h[k]:.3g} window units from (V, Fz) = ({a[k]:.4g} m/s, "
           f"{b[k]:.4g} N) to ({a[k + 1]:.4g}, {b[k + 1]:.4g})"
           for k in np.flatnonzero(h > CURVE_CHORD_MAX)]
    for k in range(h.size - 1):
        if h[k] > CURVE_KINK_MIN and h[k + 1] > CURVE_KINK_MIN:
            cos = float(d[k] @ d[k + 1]) / (h[k] * h[k + 1])
            turn = math.degrees(math.acos(min(1.0, max(-1.0, cos))))
            if turn > CURVE_KINK_DEG:
                out.append(f"a turn of {turn:.0f} deg at (V, Fz) = ({a[k + 1]:.4g} m/s, "
                           f"{b[k + 1]:.4g} N)")
    return out


def _cycle_curves(kind: str, prob: MLGProblem, seeds: Sequence[tuple[float, object]],
                  window: Window, notes: list[str], progress: bool,
                  existing: Sequence[CycleCurve] = (),
                  tried: set | None = None) -> list[CycleCurve]:
    """The LPC or TR curves through the seeds (see :func:`_cycle_seeds`), each once.

    A curve whose continuation raised is computed again on the seed's own mesh where that
    is finer than the curves' 25 intervals (a seed from an isola on :data:`FILL_NTST`
    intervals, whose orbit on 25 does not converge). A curve with a long chord or a sharp
    turn (:func:`curve_defects`), or that raised, is computed again with steps
    :data:`CURVE_REFINE` times smaller (and as many more of them); one that still stopped
    early (a corrector failure) once more on :data:`CURVE_FINE_NTST` intervals; the curve
    with the fewest defects is kept, and a defect left is noted."""
    out: list[CycleCurve] = list(existing)
    tried = set() if tried is None else tried
    settings = ContinuationSettings(window=window, ds_max=CURVE_DS_MAX)
    fine = settings.replace(ds=0.005 / CURVE_REFINE, ds_max=CURVE_DS_MAX / CURVE_REFINE,
                            max_steps=500 * CURVE_REFINE)
    for Fz, s in seeds:
        if not window.contains(s.param, Fz):
            continue
        key = (kind, round(s.param, 6), round(Fz, 3))
        if key in tried or on_any_curve(out, s.param, Fz, window.scales):
            continue
        tried.add(key)
        done = list(out)

        def known(a: float, b: float, done=done) -> bool:
            return on_any_curve(done, a, b, window.scales)

        c, error, defects = None, "", []

        def attempt(st: ContinuationSettings, s=s, Fz=Fz, known=known) -> None:
            nonlocal c, error, defects
            try:
                ck = continuation(s, ("V", "Fz"), settings=st, direction="both",
                                  progress=progress, known=known, problem=prob)
            except (ConvergenceError, ParameterError, np.linalg.LinAlgError,
                    RuntimeError) as exc:
                error = error or str(exc)
                return
            if ck.status is Status.INTERRUPTED:
                raise KeyboardInterrupt
            ck, cuts = cut_at_jumps(ck, (s.param, Fz), window)
            dk = curve_defects(ck.a, ck.b, window) + [f"it was {c_}" for c_ in cuts]
            if ck.status is not Status.COMPLETED:
                dk.append(f"it stopped early ({ck.message})")
            if c is None or len(dk) < len(defects):
                c, defects = ck, dk

        own = max(int(np.size(getattr(s, "mesh", ()))) - 1, 0)
        attempt(settings)
        mesh_change = {}
        if c is None and own > 25:      # the seed's own, finer mesh
            mesh_change = {"ntst": own}
            attempt(settings.replace(**mesh_change))
        if c is None or defects:
            attempt(fine.replace(**mesh_change))
        if c is None or c.status is not Status.COMPLETED:
            # a corrector failure: again on a finer mesh (an orbit through the tyre kink that
            # 25 intervals do not resolve), with steps a third as long
            attempt(settings.replace(ntst=max(CURVE_FINE_NTST, own),
                                     ds_max=CURVE_DS_MAX / 3, max_steps=1500))
        if c is None:
            notes.append(f"{kind} curve from (V, Fz) = ({s.param:.4g}, {Fz:.4g}): {error}")
            continue
        if defects:
            notes.append(f"{kind} curve from (V, Fz) = ({s.param:.4g}, {Fz:.4g}) keeps "
                         f"{len(defects)} defect(s) on steps {CURVE_REFINE} times smaller: "
                         + "; ".join(defects[:3]))
        if c.a.size >= 2 and not any(same_curve(c, o, window.scales) for o in out):
            out.append(c)
    return out


def _curves_job(args: tuple) -> tuple[list, list[str], set, float]:
    """One family of curves of a panel (Hopf curves through Hopf points, or LPC or TR curves
    through the slices' points), e.g. in a worker process: (curves, notes, seeds tried,
    seconds)."""
    kind, params_dict, seeds, window, existing, tried, progress = args
    t0 = time.perf_counter()
    prob = MLGProblem(Parameters(**params_dict))
    notes: list[str] = []
    tried = set(tried)
    if kind == "H":
        curves = hopf_curves(prob, seeds, window, notes=notes, progress=progress)
    else:
        curves = _cycle_curves(kind, prob, seeds, window, notes, progress, existing, tried)
    return curves, notes, tried, time.perf_counter() - t0


def _lpc_crossings(d: BifurcationDiagram, lpc_curves: list[CycleCurve]) -> list[tuple]:
    """Where LPC curves cross the slice d: (V of the crossing, and the curve's nearest point:
    V, period, mesh, ncol, profile), the start from which :func:`_fill_job` locates the
    fold on the slice."""
    out = []
    for c in lpc_curves:
        for j in range(c.b.size - 1):
            lo, hi = sorted((c.b[j], c.b[j + 1]))
            if not lo <= d.Fz < hi:
                continue
            s = (d.Fz - c.b[j]) / (c.b[j + 1] - c.b[j])
            k = j if abs(s) < 0.5 else j + 1
            out.append((float(c.a[j] + s * (c.a[j + 1] - c.a[j])), float(c.a[k]),
                        float(c.period[k]), np.asarray(c.mesh[k]), int(c.ncol),
                        np.asarray(c.profiles[k])))
    return out


#: Collocation intervals of the branches started at LPC-curve crossings (at least; the
#: slices' ``ntst`` if larger): those isolas carry large psi-shimmy orbits whose tyre moment
#: has a kink (|alpha| = alpha_m), where on 20 intervals the trivial multiplier misses its
#: check on a fifth of the orbits at Fz = 8.1e5 N, mu = 0 (unknown stability, and the torus
#: points between them unread); on 80, on 2 of 111.
FILL_NTST = 80
def _fill_job(args: tuple) -> tuple[list, list[str], list[str]]:
    """The branches through one slice's LPC-curve crossings that its branches have no fold
    at (the crossings in turn; a new branch's folds cover later crossings): (branches,
    origins, notes).

    Each crossing's fold orbit (the curve's computed point next to the slice) is located on
    the slice on the LPC curve's defining system with Fz fixed at the slice's value and V
    free (:func:`continuation.locate_cycle_point`, on :data:`FILL_NTST` intervals), and the
    branch in V is continued from that fold both ways along its tangent
    (``continuation(fold)``: the pseudo-arclength system is regular there, where a
    correction at fixed V is singular). A crossing whose fold cannot be located or continued
    is a note saying which.

    This start replaced orbit guesses at fixed V offsets from the curve's point and a start
    from a Hopf point next to the crossing: in the atlas's eight angles (mu = 0, 7, 20, 22,
    24, 40, 60, 90 deg, 24 slices) every crossing those started is started from its fold,
    also the three (mu = 0, 40, 24) that only the Hopf point started and the two (mu = 22,
    24) that neither did; of the two it does not start (mu = 20, Fz = 854167 N, two curves
    crossing at V = 142.6 m/s, where the guesses had landed on the slice's own branch, with
    its fold at 175.87 m/s) one is a fold of its curve's 25-interval orbits only, the other
    is not located on those either (:func:`_unlocated`)."""
    params_dict, Fz, have, crossings, window, ntst = args[:6]
    prob = MLGProblem(Parameters(**params_dict))
    have = list(have)
    settings = window_settings(FILL_CYCLES, window.a_min, window.a_max,
                               ntst=max(int(ntst), FILL_NTST), ncol=4)
    branches, origins, notes = [], [], []
    for V_cross, a_k, period, mesh_k, ncol, profile in crossings:
        interrupt.check()
        if any(same_point((v, Fz), (V_cross, Fz), window.scales, tol=ON_CURVE_TOL)
               for v in have):
            # a fold of the slice lies on the LPC curve at its crossing: it is covered
            continue
        profile = np.asarray(profile, dtype=float)
        near = CyclePoint(type="LPC", index=0, param_name="V", param=float(a_k),
                          p=prob.with_values(V=float(a_k), Fz=Fz), x=profile[0].copy(),
                          period=float(period), ncol=int(ncol),
                          mesh=np.asarray(mesh_k, dtype=float), profile=profile,
                          problem=prob)
        br, located = None, True
        try:
            fold = locate_cycle_point(near, ("V", "Fz"), settings=ContinuationSettings(
                window=window, ntst=int(settings.ntst)))
        except (ConvergenceError, ParameterError, np.linalg.LinAlgError):
            located = False
        if located:
            try:
                br = continuation(fold, settings=settings, direction="both")
                if br.param.size <= 5:
                    br = None
            except (ConvergenceError, ParameterError, np.linalg.LinAlgError):
                br = None
        if br is None:
            why = "could not be continued" if located else _unlocated(near, window,
                                                                      settings.ntst)
            notes.append(f"Fz = {Fz:g} N: LPC curve crosses at V = {V_cross:.4g} but no "
                         f"branch could be started there (its fold on the slice {why})")
            continue
        branches.append(br)
        origins.append(f"LPC curve crossing V={V_cross:.4g}")
        have.extend(s.param for s in br.special_points if s.type == "LPC")
    return branches, origins, notes


def _unlocated(near: CyclePoint, window: Window, ntst: int) -> str:
    """Why the fold orbit ``near`` (a point of an LPC curve, on the curve's mesh, at the
    slice's Fz) was not located on the slice on ``ntst`` intervals: located on the curve's
    own mesh it is a fold of that discretisation only (at mu = 20 deg, Fz = 854167 N, V =
    142.59 m/s on 25 intervals, where the orbits of 80 intervals pass without a fold and
    fold at 175.87 m/s), or not even there."""
    own = int(np.asarray(near.mesh).size) - 1
    try:
        coarse = locate_cycle_point(near, ("V", "Fz"),
                                    settings=ContinuationSettings(window=window))
    except (ConvergenceError, ParameterError, np.linalg.LinAlgError):
        coarse = None
    if coarse is None or not same_point((coarse.param, 0.0), (near.param, 0.0), window.scales,
                                        tol=ON_CURVE_TOL):
        return f"could not be located, on {int(ntst)} intervals nor on the curve's {own}"
    return (f"is a fold of the curve's {own}-interval orbits only (at V = {coarse.param:.4g} "
            f"m/s): on {int(ntst)} intervals none was located next to it")


def _fill_missing_branches(prob: MLGProblem, diags: list[BifurcationDiagram],
                           lpc_curves: list[CycleCurve], window: Window, ntst: int,
                           notes: list[str], pool: _Pool,
                           unstarted: list[str] | None = None) -> list[BifurcationDiagram]:
    """Start branches on slices that an LPC curve crosses without a fold there (isolas); the
    slices in parallel on the pool's processes (each slice's result does not depend on the
    others'). The crossings that start none (:func:`_fill_job`'s notes) are appended to
    ``notes`` and to ``unstarted``."""
    import dataclasses

    jobs, which = [], []
    for i, d in enumerate(diags):
        crossings = _lpc_crossings(d, lpc_curves)
        if not crossings:
            continue
        have = [s.param for br in d.branches for s in br.special_points if s.type == "LPC"]
        jobs.append((prob.params.to_dict(), float(d.Fz), have, crossings, window, ntst))
        which.append(i)
    results = list(pool.map(_fill_job, jobs))
    out = list(diags)
    for i, (branches, origins, job_notes) in zip(which, results):
        d = diags[i]
        notes.extend(job_notes)
        if unstarted is not None:
            unstarted.extend(job_notes)
        if branches:
            out[i] = dataclasses.replace(d, branches=tuple(d.branches) + tuple(branches),
                                         origins=tuple(d.origins) + tuple(origins))
    return out


def face_reasons(d: Diagram2D, r: Region) -> list[str]:
    """Why the face ``r`` of ``d`` may be unresolved, as far as the diagram shows it, one
    clause each: curves that end inside it (not on its boundary, the frame or another
    curve: the region they bound is not closed), with why they ended, and the places where
    a stable orbit of a slice changes its dominant DoF inside it with no bifurcation between
    (one stable shimmy whose type changes across the face: its samples name either type),
    and the stable orbits at its samples whose runs turn type along them (inside the face
    or past it). Empty if none is found."""
    from shapely.geometry import Point, Polygon

    w = d.window
    sa, sb = w.scales

    def unit(a: float, b: float) -> tuple[float, float]:
        return ((a - w.a_min) / sa, (b - w.b_min) / sb)

    ext = [unit(a, b) for a, b in np.asarray(r.exterior)]
    holes = [[unit(a, b) for a, b in np.asarray(h)] for h in r.interiors]
    face = Polygon(ext, holes)
    if not face.is_valid or face.is_empty:
        return []
    out = []
    from .regions import MORPH_MARGIN, SNAP_TOL
    for name, group in (("Hopf", d.hopf_curves), ("LPC", d.lpc_curves),
                        ("TR", d.tr_curves), ("PD", d.pd_curves)):
        for c in group:
            if getattr(c, "closed", False) or np.size(c.a) < 2:
                continue
            for k in (0, -1):
                pt = Point(*unit(float(c.a[k]), float(c.b[k])))
                if face.contains(pt) and face.exterior.distance(pt) > SNAP_TOL:
                    failed = "corrector failed" in str(getattr(c, "message", ""))
                    out.append(f"the {name} curve through ({float(c.a[k]):.4g} m/s, "
                               f"{float(c.b[k]):.4g} N) ends inside it"
                               + (" (a corrector failure there)" if failed else ""))
    morphs: dict[tuple[str, str], list[tuple[float, float]]] = {}
    near = face.buffer(MORPH_MARGIN)
    for sl in d.slices:
        for v, lo, hi in getattr(sl, "morphs", ()):
            if near.contains(Point(*unit(v, sl.Fz))):
                morphs.setdefault((lo, hi), []).append((v, sl.Fz))
    for (lo, hi), where in morphs.items():
        v, fz = where[0]
        out.append(f"a stable orbit turns from {lo}- to {hi}-shimmy (its dominant DoF) "
                   f"inside it with no bifurcation between, on {len(where)} slice(s), e.g. "
                   f"at ({v:.4g} m/s, {fz:.4g} N): one stable shimmy whose type is not one "
                   "over the face")
    from .regions import _sample_orbits
    turning: dict[tuple[str, ...], tuple[float, float, str]] = {}
    for smp in _sample_orbits(face, d.slices, w):
        for t, types in smp[4]:
            if len(types) > 1:
                turning.setdefault(tuple(sorted(types)), (smp[0], smp[1], t))
    for types, (v, fz, t) in turning.items():
        out.append(f"the stable {t}-shimmy at its sample ({v:.4g} m/s, {fz:.4g} N) lies on a "
                   f"run of its slice whose orbits turn between {' and '.join(types)} along it")
    return out


#: Largest number of orbits :func:`_bridge_faces` continues in Fz for one diagram.
BRIDGE_MAX = 12
#: Rounds of :func:`_bridge_faces`: a branch bridged onto a slice changes that slice's
#: samples, which may disagree with a third slice's (mu = 22 deg: beta-shimmy bridged from
#: 4.6875e5 to 4.0625e5 N, then missing on 3.4375e5 N).
BRIDGE_ROUNDS = 3


def _bridge_faces(prob: MLGProblem, diags: list[BifurcationDiagram], regions: Sequence,
                  slices: Sequence[SliceResult], window: Window, ntst: int,
                  notes: list[str], done: set | None = None,
                  seeds: list | None = None) -> tuple[list[BifurcationDiagram], int]:
    """Branches the slices of unresolved faces missed: where one sample of a face has a
    stable shimmy type that another sample's slice lacks, the stable orbit of that type
    nearest the first sample, and the one nearest the second sample's V, is continued in Fz
    at its V to the other slice; if it arrives there stable (no special point on the way:
    nothing bounds the region between), the branch through it in V is started on that
    slice and added to it (at most :data:`BRIDGE_MAX` continuations, counted over the
    rounds in ``done``). If it meets a fold, torus or period-doubling point on the way, that
    point bounds the stable orbit between the two samples: it is appended to ``seeds`` as
    (Fz [N], point with V as its parameter), to start the curve through it. Returns
    (diagrams, branches added)."""
    from shapely.geometry import Polygon

    from .regions import _samples

    sa, sb = window.scales
    by_fz = {float(d.Fz): i for i, d in enumerate(diags)}
    out = list(diags)
    added = 0
    done = set() if done is None else done
    settings = window_settings(FILL_CYCLES, window.a_min, window.a_max,
                               ntst=max(int(ntst), FILL_NTST), ncol=4)
    for r in regions:
        if r.status != "unresolved":
            continue
        face = Polygon([((a - window.a_min) / sa, (b - window.b_min) / sb)
                        for a, b in np.asarray(r.exterior)])
        smp = _samples(face, slices, window)
        for V1, F1, _, sh1 in smp:
            for V2, F2, _, sh2 in smp:
                for t in sorted(set(sh1) - set(sh2)):
                    if F1 == F2 or F1 not in by_fz or F2 not in by_fz:
                        continue
                    for Vs in dict.fromkeys((V1, V2)):
                        key = (round(F2, 3), t, round(Vs / sa, 2))
                        if key in done or len(done) >= BRIDGE_MAX:
                            continue
                        done.add(key)
                        found: list = []
                        already: list = []
                        br = _bridge(prob, out[by_fz[F1]], Vs, F1, F2, t, settings,
                                     seeds=found, target=out[by_fz[F2]], already=already)
                        for origin, Va in already:
                            notes.append(f"Fz = {F2:g} N: a stable {t}-shimmy orbit continued "
                                         f"in Fz from the slice at {F1:g} N (V = {Vs:.4g} "
                                         f"m/s) arrives at V = {Va:.4g} m/s on the slice's "
                                         f"branch from {origin}: not missed, not started "
                                         "again")
                        for Fz_s, sp in found:
                            notes.append(f"a stable {t}-shimmy orbit continued in Fz from "
                                         f"({sp.param:.4g} m/s, {F1:g} N) towards {F2:g} N "
                                         f"meets a {sp.type} point at Fz = {Fz_s:.6g} N, "
                                         "which bounds it: the curve through it is followed "
                                         "if not computed yet")
                        if seeds is not None:
                            seeds.extend(found)
                        if br is None:
                            continue
                        i = by_fz[F2]
                        out[i] = dataclasses.replace(
                            out[i], branches=tuple(out[i].branches) + (br,),
                            origins=tuple(out[i].origins) + (
                                (f"stable {t}-shimmy continued in Fz from ({Vs:.4g} m/s, "
                                 f"{F1:.4g} N)"),))
                        added += 1
                        notes.append(f"Fz = {F2:g} N: a stable {t}-shimmy orbit continued "
                                     f"in Fz from the slice at {F1:g} N (V = {Vs:.4g} m/s) "
                                     "arrives stable: its branch, missed by the slice, was "
                                     "started")
                        break
    return out, added


def _as_v_point(sp, prob: MLGProblem):
    """A special point of a branch in Fz as one of a branch in V at its (V, Fz): the
    two-parameter curves are seeded by points whose ``param`` is V; its tangent (in Fz) is
    dropped."""
    iv = prob.index("V")
    return dataclasses.replace(sp, param=float(np.asarray(sp.p)[iv]), param_name="V",
                               tangent=np.zeros(0))


def _bridge(prob: MLGProblem, d: BifurcationDiagram, V: float, F1: float, F2: float,
            dof: str, settings: ContinuationSettings, seeds: list | None = None,
            target: BifurcationDiagram | None = None, already: list | None = None):
    """The branch in V on the slice Fz = F2 [N] through the stable orbit of type ``dof``
    of slice ``d`` (Fz = F1) nearest V [m/s], continued in Fz at its V (None if it does not
    arrive at F2 stable, or the branch fails). The LPC, TR and PD points the continuation in
    Fz meets between F1 and F2 are appended to ``seeds`` as (Fz [N], point in V).

    With ``target`` (the slice at F2), an orbit that arrives on one of its branches
    (:func:`.discovery.on_branch`), or a branch that repeats one (:func:`.discovery.repeats`),
    is not a branch the slice missed: None, and (the branch's origin, V [m/s]) is appended
    to ``already``."""
    best = None
    for br in d.branches:
        for k in np.flatnonzero(np.asarray(br.n_unstable) == 0):
            if br.dominant_dof[k] == dof and (best is None or abs(br.param[k] - V)
                                              < abs(best[0].param[best[1]] - V)):
                best = (br, int(k))
    if best is None:
        return None
    br, k = best
    mesh = CollocationMesh(np.asarray(br.mesh[k]), int(br.ncol))
    V0 = float(br.param[k])
    guess = OrbitGuess(problem=prob, period=float(br.period[k]), tau=mesh.nodes[:-1],
                       states=np.asarray(br.profiles[k])[:-1],
                       p=prob.with_values(V=V0, Fz=F1), param="Fz")
    span = abs(F2 - F1)
    st = ContinuationSettings(ntst=int(br.ntst), ncol=int(br.ncol), p_min=min(F1, F2),
                              p_max=max(F1, F2), ds=span / 50, ds_max=span / 20,
                              max_steps=300)
    try:
        c = continuation(guess, settings=st, problem=prob, direction="both")
    except (ConvergenceError, ParameterError, np.linalg.LinAlgError):
        return None
    bounds = [s for s in c.special_points if s.type in ("LPC", "TR", "PD")]
    if bounds and seeds is not None:
        # the special point nearest F1 on the way bounds the stable run that starts there
        s = min(bounds, key=lambda s: abs(s.param - F1))
        seeds.append((float(s.param), _as_v_point(s, prob)))
    j = int(np.argmin(np.abs(np.asarray(c.param) - F2)))
    if abs(c.param[j] - F2) > 1e-6 * span or c.n_unstable[j] != 0:
        return None
    if bounds or any(s.type == "BP" for s in c.special_points):
        return None
    if target is not None:
        psi_col = c.observable_names.index("psi") if "psi" in c.observable_names else 0
        for b, origin in zip(target.branches, target.origins):
            if on_branch(b, V0, float(c.period[j]), float(c.maxima[j, psi_col])):
                if already is not None:
                    already.append((origin, V0))
                return None
    m2 = CollocationMesh(np.asarray(c.mesh[j]), int(c.ncol))
    guess2 = OrbitGuess(problem=prob, period=float(c.period[j]), tau=m2.nodes[:-1],
                        states=np.asarray(c.profiles[j])[:-1],
                        p=prob.with_values(V=V0, Fz=F2), param="V")
    try:
        b = continuation(guess2, settings=settings)
    except (ConvergenceError, ParameterError, np.linalg.LinAlgError):
        return None
    if b.param.size <= 5:
        return None
    b, _ = both_ways(b, guess2, settings)
    if target is not None:
        for other, origin in zip(target.branches, target.origins):
            if repeats(b, [other]):
                if already is not None:
                    already.append((origin, V0))
                return None
    return b


def _boundary_checks(slices: list[SliceResult], hopf_curves: list[HopfCurve],
                     lpc_curves: list[CycleCurve], tr_curves: list[CycleCurve],
                     window: Window, pd_curves: Sequence[CycleCurve] | None = None
                     ) -> list[BoundaryCheck]:
    fam = {"H": ("hopf", hopf_curves), "LPC": ("lpc", lpc_curves), "TR": ("tr", tr_curves)}
    if pd_curves is not None:
        fam["PD"] = ("pd", list(pd_curves))
    out = []
    for sl in slices:
        specials = list(sl.special)
        ends = [(a, "start") for a, _, _ in sl.stable] + [(b, "end") for _, b, _ in sl.stable]
        ends += [(a, "start") for a, _ in sl.straight_stable] + [
            (b, "end") for _, b in sl.straight_stable]
        for V, _ in ends:
            if V <= window.a_min + 1e-9 or V >= window.a_max - 1e-9:
                continue  # the window edge bounds it
            cand = [(t, v) for t, v in specials if abs(v - V) < 1e-6 * max(1.0, V)]
            if not cand:
                continue
            t = cand[0][0]
            if t not in fam:
                continue
            ctype, group = fam[t]
            dist = distance_to_curves(group, V, sl.Fz, window.scales) if group else math.nan
            out.append(BoundaryCheck(Fz=sl.Fz, V=float(V), type=t, curve_type=ctype,
                                     distance=float(dist) if math.isfinite(dist) else math.nan))
    return out

