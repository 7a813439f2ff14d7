"""Cross-validation at the level of bifurcation diagrams (issue 12): special points of cycle
branches and Hopf curves in every model.

What is compared
----------------
* **Fig. 9b** (mu = 0, Fz = 4e5 N): the cycle branches from every Hopf point; the interval
  where psi- and delta-shimmy are both stable (the bistable interval, bounded by torus
  points) and every TR / LPC / PD point;
* **Fig. 13** (mu = 24 deg, Fz = 5e5 N): the same, plus the psi-shimmy isola (found by
  simulation at V = 30 m/s from psi + 10 deg, the start of Fig. 14); the interval where psi-,
  delta- and beta-shimmy are all stable (the tristable interval: a torus point and a fold of
  cycles);
* **Hopf curves** in (V, Fz) at mu = 0 and 24 deg, seeded the same way in every model (the
  Hopf points of :data:`SEED_FZ`, then of :data:`CHECK_FZ` not yet on a curve); the distance
  of each Hopf point of the reference on the :data:`CHECK_FZ` slices to each model's curves.

Models: the reference (Lagrangian variant), the paper's equations and each multibody
configuration. Each (model, slice) or (model, mu) is one job; jobs run on a process pool and
return plain records (:class:`SliceOutcome`, :class:`CurveOutcome`), so nothing of Exudyn
crosses a process boundary. Run time: docs/report.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from analyses.bifurcation import bifurcation_diagram, hopf_points
from analyses.diagram2d import hopf_curves, merge_codim2
from analyses.proximity import distance_to_curves, nearest_on_polyline, on_any_curve
from analyses.workers import WorkerPool
from continuation import ContinuationSettings, Window, worst_status
from gear.model import Model
from reduced_model import Parameters, ReducedModel
from reduced_model.errors import ConvergenceError, ParameterError
from reduced_model.io import Saved
from reduced_model.problem import MLGProblem

from .configs import CONFIGURATIONS, Configuration, paper_parameters, reference_parameters
from .metrics import PAPER_MODEL, REFERENCE_MODEL, Metric
from .words import fz_words, mu_words

__all__ = [
    "CHECK_FZ",
    "DIAGRAM_CURVES",
    "DIAGRAM_SLICES",
    "HOPF_CURVE_MU",
    "SEED_FZ",
    "WINDOW",
    "BranchTrace",
    "CurveCheck",
    "CurveOutcome",
    "CurveSpec",
    "DiagramResults",
    "DiagramSlice",
    "SliceOutcome",
    "SpecialRecord",
    "collect_diagrams",
    "compute_diagrams",
    "curve_outcome",
    "diagram_jobs",
    "diagram_metrics",
    "run_diagram_job",
    "slice_outcome",
    "special_point_table",
]

#: The (V, Fz) window of the Hopf curves [m/s, N].
WINDOW = Window(0.05, 350.0, 0.0, 1e6)
#: Side-stay angles of the Hopf-curve comparison [deg].
HOPF_CURVE_MU = (0.0, 24.0)
#: Fz slices whose Hopf points seed the curves first [N].
SEED_FZ = (2e5, 5e5, 8e5)
#: Fz slices whose Hopf points (of the reference) are checked against every model's curves;
#: points not yet on a curve also seed one [N].
CHECK_FZ = (1e5, 3e5, 4e5, 6e5, 7e5, 9e5)
#: Largest distance (window units) at which a reference Hopf point is corrected onto a curve.
_CORRECT_WITHIN = 0.05


@dataclass(frozen=True)
class DiagramSlice:
    """A one-parameter slice of the diagram section.

    Attributes
    ----------
    name : str
        'Fig. 9b' or 'Fig. 13'.
    mu, Fz : float
        Side-stay angle [deg], vertical force [N].
    interval : tuple of str
        The shimmy types whose common stable interval is the slice's feature.
    interval_name : str
        What that interval is called ('bistable', 'tristable').
    isola_v : tuple of float
        Velocities of the isola search by simulation [m/s] (empty: none).
    isola_starts : tuple of dict
        Initial offsets of the isola search (deg).
    """

    name: str
    mu: float
    Fz: float
    interval: tuple[str, ...]
    interval_name: str
    isola_v: tuple[float, ...] = ()
    isola_starts: tuple[dict, ...] = ()
    v_min: float = 0.05
    v_max: float = 350.0

    @property
    def where(self) -> str:
        """'mu 0 deg, Fz 4e5 N'."""
        return f"{mu_words(self.mu)}, {fz_words(self.Fz)}"


@dataclass(frozen=True)
class CurveSpec:
    """The Hopf curves of one side-stay angle.

    Attributes
    ----------
    mu : float
        Side-stay angle [deg].
    window : Window
        (V [m/s], Fz [N]) window.
    seed_fz : tuple of float
        Fz slices whose Hopf points seed the curves first [N].
    check_fz : tuple of float
        Fz slices whose Hopf points (of the reference) are checked against every model's
        curves; points not yet on a curve also seed one [N].
    ds_max : float, optional
        Largest step along a curve, in window units (default: the engine's, 0.01).
    """

    mu: float
    window: Window
    seed_fz: tuple[float, ...]
    check_fz: tuple[float, ...]
    ds_max: float | None = None


DIAGRAM_SLICES: tuple[DiagramSlice, ...] = (
    DiagramSlice("Fig. 9b", 0.0, 4e5, ("psi", "delta"), "bistable"),
    DiagramSlice("Fig. 13", 24.0, 5e5, ("psi", "delta", "beta"), "tristable",
                 isola_v=(30.0,), isola_starts=({"psi": 10.0},)),
)
DIAGRAM_CURVES: tuple[CurveSpec, ...] = tuple(CurveSpec(mu, WINDOW, SEED_FZ, CHECK_FZ)
                                              for mu in HOPF_CURVE_MU)


@dataclass(frozen=True)
class SpecialRecord:
    """A special point of a cycle branch.

    Attributes
    ----------
    type : str
        'TR', 'LPC', 'PD' or 'BP'.
    V : float
        Velocity [m/s].
    dominant_dof : str
        Shimmy type of the orbit there (``dof`` in files written before: still read).
    period : float
        Period [s].
    delta_max : float
        Largest |delta| over the orbit [rad] (the model-form difference's small parameter).
    branch : int
        Index of the branch in :attr:`SliceOutcome.branches`.
    """

    type: str
    V: float
    dominant_dof: str
    period: float
    delta_max: float
    branch: int

    _renamed_fields: ClassVar[dict[str, str]] = {"dof": "dominant_dof"}


@dataclass(frozen=True)
class BranchTrace:
    """What the figures need of a cycle branch.

    Attributes
    ----------
    V : ndarray (M,)
        Velocity [m/s].
    psi_max : ndarray (M,)
        Maximum of psi over each orbit [deg].
    stable : ndarray (M,)
        Stability of each orbit.
    dominant_dof : tuple of str
        Shimmy type of each orbit (``dof`` in files written before: still read).
    origin : str
        How the branch was started.
    """

    V: np.ndarray
    psi_max: np.ndarray
    stable: np.ndarray
    dominant_dof: tuple[str, ...]
    origin: str

    _renamed_fields: ClassVar[dict[str, str]] = {"dof": "dominant_dof"}


@dataclass(frozen=True)
class SliceOutcome(Saved):
    """One model's branches on one slice.

    Attributes
    ----------
    model : str
        Model name.
    slice : str
        :attr:`DiagramSlice.name`.
    hopf : tuple of float
        Hopf points in V [m/s].
    special : tuple of SpecialRecord
        TR, LPC, PD and BP points of all branches, in order of V.
    stable : tuple of (float, float, str)
        Stable intervals (start, end, shimmy type) [m/s].
    branches : tuple of BranchTrace
        The branches.
    status : str
        Worst status of the computation.
    message : str
        What stopped early, if anything.
    seconds : float
        Wall time [s].
    rolling : BranchTrace or None
        Straight rolling along the slice (``psi_max``: its psi [deg]).
    """

    _saved_as = "json"

    model: str
    slice: str
    hopf: tuple[float, ...]
    special: tuple[SpecialRecord, ...]
    stable: tuple[tuple[float, float, str], ...]
    branches: tuple[BranchTrace, ...]
    status: str
    message: str
    seconds: float
    rolling: BranchTrace | None = None

    def common_interval(self, types: Sequence[str]) -> tuple[float, float] | None:
        """The longest V interval in which every shimmy type of ``types`` is stable."""
        runs = [[(a, b) for a, b, d in self.stable if d == t] for t in types]
        if any(not r for r in runs):
            return None
        cur = runs[0]
        for r in runs[1:]:
            cur = [(max(a, c), min(b, d)) for a, b in cur for c, d in r if min(b, d) > max(a, c)]
        return max(cur, key=lambda ab: ab[1] - ab[0]) if cur else None

    def point_at(self, V: float) -> SpecialRecord | None:
        """The special point at V (relative 1e-9), if any: the end of a stable interval."""
        c = [s for s in self.special if abs(s.V - V) <= 1e-9 * max(1.0, abs(V))]
        return c[0] if c else None


@dataclass(frozen=True)
class CurveCheck:
    """A Hopf point of the reference and a model's Hopf curves.

    Attributes
    ----------
    Fz, V : float
        The reference's Hopf point [N], [m/s].
    freq_hz : float
        Its frequency [Hz].
    polyline : float
        Distance to the nearest curve as stored (polyline), window units (inf: no curve).
    corrected : float
        Distance |V_curve - V| / V-range to the curve's point at the same Fz, found by
        correcting the nearest stored point on the Hopf defining system (nan if the nearest
        point is further than 0.05 or the correction failed or found another mode).
    seeded : bool
        Whether this point seeded a curve of the model itself (then the curve passes through
        the model's own Hopf point at this Fz by construction).
    V_curve : float
        The Hopf speed of the model's curve at this Fz [m/s] (the corrected point; nan as for
        ``corrected``).
    """

    Fz: float
    V: float
    freq_hz: float
    polyline: float
    corrected: float
    seeded: bool
    V_curve: float = math.nan


@dataclass(frozen=True)
class CurveOutcome:
    """One model's Hopf curves at one mu.

    Attributes
    ----------
    model : str
        Model name.
    mu : float
        Side-stay angle [deg].
    curves : tuple of ndarray (M, 2)
        (V [m/s], Fz [N]) of each curve.
    codim2 : tuple of (str, float, float)
        Codimension-two points (type, V, Fz).
    checks : tuple of CurveCheck
        The reference's Hopf points of :data:`CHECK_FZ` against these curves.
    status, message : str
        Worst status of the curves, and the notes.
    seconds : float
        Wall time [s].
    """

    model: str
    mu: float
    curves: tuple[np.ndarray, ...]
    codim2: tuple[tuple[str, float, float], ...]
    checks: tuple[CurveCheck, ...]
    status: str
    message: str
    seconds: float


@dataclass(frozen=True)
class DiagramResults(Saved):
    """Every model's slices and Hopf curves.

    Attributes
    ----------
    slices : tuple of SliceOutcome
    curves : tuple of CurveOutcome
    models : tuple of (str, str)
        (model name, kind) in report order: the reference, the paper's equations, each
        multibody configuration.
    """

    _saved_as = "json"

    slices: tuple[SliceOutcome, ...]
    curves: tuple[CurveOutcome, ...]
    models: tuple[tuple[str, str], ...] = field(default=())

    def slice_of(self, model: str, name: str) -> SliceOutcome | None:
        """One model's outcome on one slice."""
        return next((s for s in self.slices if s.model == model and s.slice == name), None)

    def curves_of(self, model: str, mu: float) -> CurveOutcome | None:
        """One model's Hopf curves at one mu."""
        return next((c for c in self.curves if c.model == model and c.mu == mu), None)


# ---------------------------------------------------------------------------- jobs
def _model(model: str, mu: float, base: Parameters | None = None) -> tuple[Model, Parameters]:
    """The model (:class:`gear.model.Model`) and parameters of a compared model at mu on
    ``base`` (default Table 1; built in the process that runs the job)."""
    if model == REFERENCE_MODEL:
        return ReducedModel(), reference_parameters(mu, base)
    if model == PAPER_MODEL:
        return ReducedModel(), paper_parameters(mu, base)
    from multibody import MultibodyModel

    cfg = next(c for c in CONFIGURATIONS if c.model == model)
    return (MultibodyModel(mass=cfg.mass, gyroscopic=cfg.gyroscopic),
            paper_parameters(mu, base))


def slice_outcome(model: str, spec: DiagramSlice, *, ntst: int = 40,
                  max_steps: int = 800, base: Parameters | None = None) -> SliceOutcome:
    """All cycle branches of ``model`` on the slice ``spec`` (same settings in every model)."""
    t0 = time.perf_counter()
    m, params = _model(model, spec.mu, base)
    d = bifurcation_diagram(params, spec.Fz, spec.v_min, spec.v_max, ntst=ntst, ncol=4,
                            isolas=bool(spec.isola_v), max_steps=max_steps,
                            isola_v=list(spec.isola_v) or None,
                            isola_starts=tuple(spec.isola_starts), model=m)
    special, traces = [], []
    for k, (br, origin) in enumerate(zip(d.branches, d.origins)):
        ipsi = br.observable_names.index("psi")
        traces.append(BranchTrace(V=np.asarray(br.param), psi_max=np.asarray(br.maxima[:, ipsi]),
                                  stable=np.asarray(br.stable), dominant_dof=tuple(br.dominant_dof),
                                  origin=origin))
        for s in br.special_points:
            if s.type not in ("TR", "LPC", "PD", "BP"):
                continue
            dmax = float(np.max(np.abs(np.asarray(s.profile)[:, 1]))) if np.size(
                s.profile) else math.nan
            special.append(SpecialRecord(type=s.type, V=float(s.param), dominant_dof=s.dominant_dof,
                                         period=float(s.period), delta_max=dmax, branch=k))
    special.sort(key=lambda r: r.V)
    eq = d.hopf.equilibria
    rolling = BranchTrace(V=np.asarray(eq.param, float),
                          psi_max=np.degrees(np.asarray(eq.x, float)[:, 0]),
                          stable=np.asarray(eq.stable, bool), dominant_dof=("",) * len(eq.param),
                          origin="straight rolling")
    return SliceOutcome(model=model, slice=spec.name, hopf=tuple(h.param for h in d.hopf.hopf),
                        special=tuple(special),
                        stable=tuple((float(a), float(b), t) for a, b, t in d.stable_intervals()),
                        branches=tuple(traces), status=str(d.status), message=d.message,
                        seconds=time.perf_counter() - t0, rolling=rolling)


def curve_outcome(model: str, spec: CurveSpec, *, max_steps: int = 2000,
                  base: Parameters | None = None) -> CurveOutcome:
    """The Hopf curves of ``model`` at ``spec.mu`` in ``spec.window``, and the reference's
    Hopf points of ``spec.check_fz`` against them."""
    from continuation import OtherModeError, locate_hopf

    t0 = time.perf_counter()
    mu, window = spec.mu, spec.window
    m, params = _model(model, mu, base)
    prob = m.problem(params)
    notes: list[str] = []
    settings = ContinuationSettings(max_steps=max_steps, ds_max=spec.ds_max)

    def points(fz: float):
        return list(hopf_points(params, fz, window.a_min, window.a_max, problem=prob).hopf)

    seeds = [h for fz in spec.seed_fz for h in points(fz)]
    check_own = {fz: points(fz) for fz in spec.check_fz}
    curves = hopf_curves(prob, seeds, window, settings=settings, notes=notes)
    seeded: set[tuple[float, float]] = set()
    for fz in spec.check_fz:
        for h in check_own[fz]:
            if on_any_curve(curves, h.param, fz, window.scales):
                continue
            n_before = len(curves)
            curves = hopf_curves(prob, [h], window, settings=settings, notes=notes,
                                 existing=curves)
            if len(curves) > n_before:
                seeded.add((fz, round(h.param, 6)))
    ref = MLGProblem(reference_parameters(mu, base))
    checks = []
    for fz in spec.check_fz:
        for h in hopf_points(ref.params, fz, window.a_min, window.a_max).hopf:
            dpoly = distance_to_curves(curves, h.param, fz, window.scales)
            corr = v_curve = math.nan
            if dpoly < _CORRECT_WITHIN:
                v0, x0 = _nearest(curves, h.param, fz, window)
                q = prob.p0.copy()
                q[prob.index("V")], q[prob.index("Fz")] = v0, fz
                try:
                    hh = locate_hopf(prob, x0, q, "V", omega=h.omega, omega_rtol=0.01)
                    corr = abs(hh.param - h.param) / window.scales[0]
                    v_curve = float(hh.param)
                except OtherModeError:
                    pass            # the curve's nearest point is of another mode
                except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
                    notes.append(f"correcting onto the curve at Fz = {fz:g}: {exc}")
            own = any(abs(o.param - h.param) < 1e-3 * max(1.0, h.param) and
                      (fz, round(o.param, 6)) in seeded for o in check_own[fz])
            checks.append(CurveCheck(Fz=fz, V=float(h.param), freq_hz=float(h.freq_hz),
                                     polyline=float(dpoly), corrected=float(corr),
                                     seeded=bool(own), V_curve=v_curve))
    status = str(worst_status(c.status for c in curves))
    return CurveOutcome(model=model, mu=mu,
                        curves=tuple(np.column_stack([c.a, c.b]) for c in curves),
                        codim2=tuple((p.type, float(p.a), float(p.b))
                                     for p in merge_codim2(
                                         [q for c in curves for q in c.special_points],
                                         window)),
                        checks=tuple(checks), status=status, message="; ".join(notes),
                        seconds=time.perf_counter() - t0)


def _nearest(curves, V: float, Fz: float, window: Window) -> tuple[float, np.ndarray]:
    """The point of ``curves`` nearest to (V, Fz) in window units, on their polylines (not
    only at their computed points: a curve nearly along a line of constant Fz has its points
    far apart in V there): its V [m/s] and its equilibrium, both interpolated linearly along
    the nearest segment."""
    _, k, t, c = min(((*nearest_on_polyline(c.a, c.b, V, Fz, window.scales), c)
                      for c in curves if len(c.a)), key=lambda r: r[0])
    k1 = min(k + 1, len(c.a) - 1)
    return (float((1 - t) * c.a[k] + t * c.a[k1]),
            (1 - t) * np.asarray(c.x[k]) + t * np.asarray(c.x[k1]))


def _job(args: tuple) -> SliceOutcome | CurveOutcome:
    kind, model, what, base = args
    base = None if base is None else Parameters(**base)
    if kind == "slice":
        return slice_outcome(model, what, base=base)
    return curve_outcome(model, what, base=base)


def diagram_jobs(configurations: Sequence[Configuration] = CONFIGURATIONS, *,
                 slices: Sequence[DiagramSlice] = DIAGRAM_SLICES,
                 curves: Sequence[CurveSpec] = DIAGRAM_CURVES,
                 base: Parameters | None = None) -> tuple[tuple, list[tuple]]:
    """The models of the diagram section and its jobs (multibody jobs first: the long ones).

    Returns
    -------
    (models: (name, kind) in report order, jobs for :func:`run_diagram_job`)
    """
    models = ((REFERENCE_MODEL, "reference"), (PAPER_MODEL, "model-form")) + tuple(
        (c.model, c.metric_class) for c in configurations)
    bd = None if base is None else base.to_dict()
    jobs = [("slice", m, s, bd) for m, _ in models for s in slices]
    jobs += [("curves", m, c, bd) for m, _ in models for c in curves]
    jobs.sort(key=lambda j: not j[1].startswith("multibody"))
    return models, jobs


def run_diagram_job(job: tuple) -> SliceOutcome | CurveOutcome:
    """Run one job of :func:`diagram_jobs` (in a worker process or here)."""
    return _job(job)


def collect_diagrams(models: tuple, outcomes: Sequence) -> DiagramResults:
    """The :class:`DiagramResults` of the finished jobs."""
    return DiagramResults(slices=tuple(r for r in outcomes if isinstance(r, SliceOutcome)),
                          curves=tuple(r for r in outcomes if isinstance(r, CurveOutcome)),
                          models=models)


def compute_diagrams(configurations: Sequence[Configuration] = CONFIGURATIONS, *,
                     slices: Sequence[DiagramSlice] = DIAGRAM_SLICES,
                     curves: Sequence[CurveSpec] = DIAGRAM_CURVES, workers: int = 2,
                     progress: bool = False, base: Parameters | None = None,
                     on_job=None) -> DiagramResults:
    """Every model's slices and Hopf curves (``workers`` processes; 1: in this process), on
    ``base`` (the parameters other than mu; default Table 1). ``on_job``: called with each
    finished job's outcome (progress lines)."""
    models, jobs = diagram_jobs(configurations, slices=slices, curves=curves, base=base)
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(jobs), desc="diagram section", unit="job")
    out: list = []
    try:
        if workers > 1:
            with WorkerPool(workers) as ex:
                for r in ex.map(_job, jobs):
                    out.append(r)
                    if bar is not None:
                        bar.update(1)
                    if on_job is not None:
                        on_job(r)
        else:
            for j in jobs:
                out.append(_job(j))
                if bar is not None:
                    bar.update(1)
                if on_job is not None:
                    on_job(out[-1])
    finally:
        if bar is not None:
            bar.close()
    return collect_diagrams(models, out)


# ---------------------------------------------------------------------------- metrics
def _matching(ref: Sequence[SpecialRecord], cand: Sequence[SpecialRecord]
              ) -> dict[int, SpecialRecord]:
    """One-to-one matching of special points: within each (type, shimmy type) group, the
    assignment of least total |log(V / V_ref)|, pairs more than a factor 2 apart left out.
    Returns {index in ref: matched point of cand}."""
    from scipy.optimize import linear_sum_assignment

    out: dict[int, SpecialRecord] = {}
    for key in {(r.type, r.dominant_dof) for r in ref}:
        ri = [i for i, r in enumerate(ref) if (r.type, r.dominant_dof) == key]
        cj = [s for s in cand if (s.type, s.dominant_dof) == key and s.V > 0]
        if not cj:
            continue
        cost = np.array([[abs(math.log(c.V / ref[i].V)) for c in cj] for i in ri])
        rows, cols = linear_sum_assignment(cost)
        for a, b in zip(rows, cols):
            if cost[a, b] <= math.log(2.0):
                out[ri[a]] = cj[b]
    return out


def diagram_metrics(res: DiagramResults, slices: Sequence[DiagramSlice] = DIAGRAM_SLICES
                    ) -> list[Metric]:
    """The metrics of the diagram section: interval ends, every TR / LPC / PD point of the
    reference and the Hopf-curve checks, for every model."""
    metrics: list[Metric] = []
    compared = [(m, k) for m, k in res.models if m != REFERENCE_MODEL]
    for spec in slices:
        ref = res.slice_of(REFERENCE_MODEL, spec.name)
        if ref is None:
            continue
        ri = ref.common_interval(spec.interval)
        types = "-, ".join(spec.interval[:-1]) + f"- and {spec.interval[-1]}-shimmy"
        for model, kind in compared:
            o = res.slice_of(model, spec.name)
            if o is None:
                continue
            oi = o.common_interval(spec.interval)
            if ri is not None:
                for end, k in (("lower", 0), ("upper", 1)):
                    rp = ref.point_at(ri[k])
                    what = rp.type if rp is not None else "end"
                    v = oi[k] if oi is not None else math.nan
                    op = o.point_at(v) if oi is not None else None
                    est = rp.delta_max if (kind == "model-form" and rp is not None) else None
                    metrics.append(Metric.make(
                        f"diagram/{spec.name}/{spec.interval_name}/{end}/{model}",
                        f"{spec.name} {spec.interval_name} interval ({types} stable, "
                        f"{spec.where}): {end} end ({what}), V", "diagram", kind, model,
                        ri[k], v, "m/s", quantity="special_v", estimate=est,
                        note=f"{model}: "
                             + (f"{op.type if op else 'end'} at V = {v:.6g} m/s"
                                if oi is not None else f"no {spec.interval_name} interval")
                             + (f"; estimate max |delta| on the orbit = {est:.3g} rad"
                                if est is not None else "")))
            matched = _matching(ref.special, o.special)
            for i, rp in enumerate(ref.special):
                if rp.type not in ("TR", "LPC", "PD"):
                    continue
                op = matched.get(i)
                est = rp.delta_max if kind == "model-form" else None
                metrics.append(Metric.make(
                    f"diagram/{spec.name}/{rp.type}{i + 1}/{model}",
                    f"{spec.name} {_type_words(rp.type)} ({rp.dominant_dof}-shimmy branch) near V "
                    f"{rp.V:.4g} m/s, {spec.where}: V", "diagram", kind, model, rp.V,
                    op.V if op is not None else math.nan, "m/s", quantity="special_v",
                    estimate=est,
                    note=("matched one to one by type, shimmy type and V" if op is not None else
                          f"no {rp.type} point of a {rp.dominant_dof}-shimmy branch in the {model}")
                         + (f"; estimate max |delta| on the orbit = {est:.3g} rad"
                            if est is not None else "")))
    for mu in sorted({c.mu for c in res.curves}):
        refc = res.curves_of(REFERENCE_MODEL, mu)
        for model, kind in compared:
            o = res.curves_of(model, mu)
            if o is None:
                continue
            for j, ck in enumerate(o.checks):
                # the Hopf speed of the model's curve at the point's Fz (the nearest curve
                # point corrected on the Hopf defining system) against the reference's;
                # nan - a failure if checked - where the correction did not find the point
                metrics.append(Metric.make(
                    f"diagram/hopf_curves/mu={mu:g}/{j + 1}/{model}",
                    f"Hopf curves, {mu_words(mu)}: Hopf speed at {fz_words(ck.Fz)} near V "
                    f"{ck.V:.4g} m/s", "diagram", kind, model, ck.V, ck.V_curve, "m/s",
                    quantity="hopf_curve_v",
                    note=("V of the model's curve at the point's Fz (nearest curve point "
                          "corrected on the Hopf defining system), relative to the "
                          "reference's Hopf point"
                          if math.isfinite(ck.V_curve) else
                          f"no point of the model's curves corrected onto this Hopf point "
                          f"(distance to the nearest curve as stored: {ck.polyline:.2g} "
                          "window units)")
                         + ("; this point seeded one of the model's curves" if ck.seeded
                            else "")
                         + (f"; reference: {len(refc.curves)} curves" if refc else "")))
    return metrics


def _type_words(t: str) -> str:
    return {"TR": "torus point", "LPC": "fold of cycles", "PD": "period doubling"}.get(t, t)


def special_point_table(res: DiagramResults, slices: Sequence[DiagramSlice] = DIAGRAM_SLICES
                        ) -> list[dict]:
    """Rows of the table 'how far each special point moves': each TR / LPC / PD point of the
    reference (and each interval end), its V in every model and the relative shift."""
    rows = []
    models = [m for m, _ in res.models]
    for spec in slices:
        ref = res.slice_of(REFERENCE_MODEL, spec.name)
        if ref is None:
            continue
        items = []
        ri = ref.common_interval(spec.interval)
        if ri is not None:
            for end, k in (("lower", 0), ("upper", 1)):
                rp = ref.point_at(ri[k])
                items.append((f"{spec.interval_name} interval, {end} end"
                              + (f" ({rp.type})" if rp else ""), ri[k], ("end", k)))
        for i, rp in enumerate(ref.special):
            if rp.type in ("TR", "LPC", "PD"):
                items.append((f"{_type_words(rp.type)}, {rp.dominant_dof}-shimmy branch", rp.V, i))
        matchings = {m: _matching(ref.special, o.special) for m in models
                     if (o := res.slice_of(m, spec.name)) is not None}
        for what, v_ref, key in items:
            row = {"slice": spec.name, "where": spec.where, "point": what, "V_reference": v_ref,
                   "models": {}}
            for m in models:
                o = res.slice_of(m, spec.name)
                if o is None:
                    continue
                if isinstance(key, tuple):
                    oi = o.common_interval(spec.interval)
                    v = oi[key[1]] if oi is not None else math.nan
                else:
                    op = matchings[m].get(key)
                    v = op.V if op is not None else math.nan
                row["models"][m] = {"V": v, "shift": (v - v_ref) / v_ref if math.isfinite(v)
                                    else math.nan}
            rows.append(row)
    return rows
