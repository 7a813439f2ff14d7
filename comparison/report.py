"""The cross-validation report: every model on the same parameters, every difference with its
tolerance or its size estimate, written as a self-contained HTML page, a Markdown page (same
order) and ``summary.json``.

Layout (both pages): the verdict and a summary - one line per group (linear modes, Hopf points,
limit cycles, bifurcation diagrams) with its worst checked difference against its tolerance,
drawn as one chart - then one section per group, each figure beside the table it illustrates,
metrics labelled in words, long tables folded (``<details>``). The optional diagram section
(:attr:`ReportSettings.diagrams`) compares special points of cycle branches and Hopf curves
(:mod:`comparison.diagrams`); the freeplay section (:attr:`ReportSettings.freeplay`, with
the diagrams by default) the freeplay-induced torsional cycle (:mod:`comparison.freeplay`).
``interactive.html`` (:mod:`comparison.interactive`, plotly) is written beside the pages and
linked when plotly is importable; else the pages say how to get it.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from analyses.diagram2d import two_parameter_diagram
from reduced_model import Parameters
from reduced_model.io import atomic_write_bytes, atomic_write_text, to_jsonable
from analyses.workers import WorkerPool

from .configs import CONFIGURATIONS, Configuration, reference_parameters
from .answers import answer_table, quick_answer_table
from .cycles import PAPER_SAMPLES, CycleSample, compare_cycles, same_orbit
from .diagrams import (
    DIAGRAM_CURVES,
    DIAGRAM_SLICES,
    CurveSpec,
    DiagramSlice,
    collect_diagrams,
    diagram_jobs,
    diagram_metrics,
    run_diagram_job,
    special_point_table,
)
from .figures import (
    FIGURE_DPI,
    freeplay_figure,
    hopf_curve_figure,
    hopf_deviation_figure,
    linear_deviation_figure,
    min_font_pt,
    orbit_overlay_figure,
    paper_curves_figure,
    paper_slice_figure,
    summary_chart,
)
from .freeplay import FreeplaySpec, compare_freeplay
from .hopf import compare_hopf
from .interactive import write_interactive
from .linear import compare_linear
from .metrics import PAPER_MODEL, REFERENCE_MODEL, TOLERANCES, ComparisonResult, Metric

__all__ = ["FOLD_ROWS", "ReportSettings", "run_report"]

#: Tables longer than this fold (``<details>``).
FOLD_ROWS = 12


@dataclass(frozen=True)
class ReportSettings:
    """What the report compares.

    Attributes
    ----------
    mu_list : tuple of float
        Side-stay angles [deg].
    V_grid, Fz_grid : tuple of float
        Operating points of the linear comparison [m/s], [N].
    hopf_fz : tuple of float
        Fz slices [N] of the Hopf comparison (for every mu).
    samples : tuple of CycleSample
        Limit-cycle samples (those whose mu is in ``mu_list`` are used).
    configurations : tuple of Configuration
        Multibody configurations.
    cycle_t_end : float
        Simulation time of the reference at a cycle sample [s] (its orbit is corrected by
        collocation from the last 4 s; every other model's orbit from the reference's).
    hopf_curves : bool
        Draw the reference's Hopf curves under the Hopf points.
    diagrams : bool
        The bifurcation-diagram section (special points of cycle branches on the Fig. 9b
        and Fig. 13 slices, Hopf curves at mu = 0 and 24 deg, the models of
        ``diagram_configurations``), run beside the other stages; False: the linear-level
        report (``--quick``). Run time: docs/report.md.
    diagram_workers : int
        Processes of the diagram section.
    diagram_configurations : tuple of Configuration or None
        The multibody configurations of the diagram section (None: ``configurations``).
    diagram_slices : tuple of DiagramSlice
        The one-parameter slices of the diagram section.
    diagram_curves : tuple of CurveSpec
        The Hopf-curve comparisons of the diagram section.
    base : Parameters or None
        The parameters other than mu (geometry, damping, tyre; None: Table 1). A limit-cycle
        sample at which the reference has no limit cycle with these parameters is left out,
        with a note.
    freeplay : bool or None
        The freeplay section (:mod:`comparison.freeplay`: the freeplay cycle in every reduced
        model and the matched multibody model, the reference's branch in V; about 20-30 s);
        None: with the diagram section (so ``--quick`` has none).
    freeplay_spec : FreeplaySpec
        Where the freeplay section looks (default mu 0, V 3 m/s, Fz 2e5 N, d 0.5 deg, eps
        0.05 deg, branch over V in [1, 5] m/s at NTST 100).
    interactive : bool
        Write ``interactive.html`` (the diagrams and the freeplay branch, plotly) beside the
        report and link it, when plotly is importable; else the report says how to get it.
    """

    mu_list: tuple[float, ...] = (0.0, 24.0)
    V_grid: tuple[float, ...] = (10.0, 40.0, 100.0, 250.0)
    Fz_grid: tuple[float, ...] = (1e5, 3e5, 5e5)
    hopf_fz: tuple[float, ...] = (2e5, 4e5, 5e5)
    samples: tuple[CycleSample, ...] = PAPER_SAMPLES
    configurations: tuple[Configuration, ...] = CONFIGURATIONS
    cycle_t_end: float = 20.0
    hopf_curves: bool = True
    diagrams: bool = True
    diagram_workers: int = 2
    diagram_configurations: tuple[Configuration, ...] | None = None
    diagram_slices: tuple[DiagramSlice, ...] = DIAGRAM_SLICES
    diagram_curves: tuple[CurveSpec, ...] = DIAGRAM_CURVES
    base: Parameters | None = None
    freeplay: bool | None = None
    freeplay_spec: FreeplaySpec = FreeplaySpec()
    interactive: bool = True

    @property
    def with_freeplay(self) -> bool:
        """Whether the freeplay section runs (``freeplay``, or None: with the diagrams)."""
        return self.diagrams if self.freeplay is None else bool(self.freeplay)


def _fig_bytes(fig) -> tuple[bytes, float, float]:
    """PNG of ``fig`` at :data:`FIGURE_DPI`, its width [in] and its smallest font [pt]."""
    import matplotlib.pyplot as plt

    small = min_font_pt(fig)
    width = float(fig.get_size_inches()[0])
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=FIGURE_DPI)
    plt.close(fig)
    return buf.getvalue(), width, small


#: Shown size of the figures on the page: CSS px per inch of the figure (a font of n pt in
#: the figure is shown at n pt).
SHOWN_PX_PER_IN = 100


@dataclass
class _Figures:
    out: Path
    items: dict[str, tuple[str, str, bytes]] = field(default_factory=dict)  # key -> file, cap
    info: dict[str, dict] = field(default_factory=dict)                     # file -> sizes

    def add(self, key: str, fig, name: str, caption: str) -> None:
        data, width, small = _fig_bytes(fig)
        atomic_write_bytes(self.out / name, data)
        self.items[key] = (name, caption, data)
        self.info[name] = {"width_in": width, "min_font_pt": small,
                           "shown_width_px": round(width * SHOWN_PX_PER_IN)}


class _Stages:
    """One line per stage on stderr with the elapsed time (a terminal or not)."""

    def __init__(self, on: bool) -> None:
        self.on = on
        self.t0 = time.perf_counter()

    def __call__(self, label: str) -> None:
        if self.on:
            import sys
            print(f"report [{time.perf_counter() - self.t0:7.1f} s] {label}", file=sys.stderr,
                  flush=True)


def run_report(out_dir: str | Path = "report", settings: ReportSettings | None = None, *,
               progress: bool = True) -> ComparisonResult:
    """Run the comparison and write ``report.html``, ``report.md``, ``summary.json`` and the
    figures into ``out_dir``.

    The files are written into a hidden staging directory inside ``out_dir`` and moved into
    ``out_dir`` only when the report is complete (figures first, the report pages last), so an
    interrupted or failed run leaves a report already there untouched (its staging directory
    is removed).

    Parameters
    ----------
    out_dir : path
        Output directory (created).
    settings : ReportSettings, optional
        What to compare (defaults: mu = 0 and 24 deg, the paper's shimmy examples, no diagram
        section).
    progress : bool
        Show a progress bar over the stages.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".report-staging-", dir=out))
    try:
        result = _run_report(staging, settings, progress)
        last = ("summary.json", "report.md", "report.html")
        names = sorted(p.name for p in staging.iterdir() if p.name not in last)
        for name in names + [n for n in last if (staging / n).exists()]:
            os.replace(staging / name, out / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return result


def _run_report(out: Path, settings: ReportSettings | None, progress: bool
                ) -> ComparisonResult:
    """:func:`run_report` writing into ``out`` (the staging directory)."""
    import contextlib

    from multibody import MultibodyBackend

    settings = settings or ReportSettings()
    figs = _Figures(out)
    cfgs = settings.configurations
    dcfgs = settings.diagram_configurations if settings.diagram_configurations is not None \
        else cfgs
    backends = {c.name: MultibodyBackend(mass=c.mass, gyroscopic=c.gyroscopic) for c in cfgs}
    samples = [s for s in settings.samples if s.mu in settings.mu_list]
    tick = _Stages(progress)
    where = ((" (the diagram section runs beside the other stages on "
              f"{settings.diagram_workers} processes)" if settings.diagram_workers > 1
              else " (the diagram section runs last, in this process)")
             if settings.diagrams else " (quick: no diagram section)")
    tick("cross-validation report started" + where)

    t_all = time.perf_counter()
    # the diagram jobs go to the worker processes first (forked before anything else runs
    # here), then this process does the other stages while they run
    stack = contextlib.ExitStack()
    futures: dict = {}
    d_models: tuple = ()
    t_diag = time.perf_counter()
    if settings.diagrams:
        d_models, jobs = diagram_jobs(dcfgs, slices=settings.diagram_slices,
                                      curves=settings.diagram_curves, base=settings.base)
        if settings.diagram_workers > 1:
            pool = stack.enter_context(WorkerPool(settings.diagram_workers))
            futures = {pool.submit(run_diagram_job, j): k for k, j in enumerate(jobs)}
            for f in futures:     # a line as each job ends (from the pool's thread)
                f.add_done_callback(lambda f: None if f.cancelled() or f.exception() else tick(
                    f"diagram job done: {_job_words(f.result())} "
                    f"({f.result().seconds:.1f} s)"))
    with stack:
        result = _stages(out, settings, figs, cfgs, dcfgs, backends, samples, tick, futures,
                         d_models, jobs if settings.diagrams else [], t_diag, t_all)
    return result


def _stages(out, settings, figs, cfgs, dcfgs, backends, samples, tick, futures, d_models,
            jobs, t_diag, t_all) -> ComparisonResult:
    """The stages of :func:`_run_report` (the diagram jobs in ``futures`` already running)."""
    from concurrent.futures import as_completed

    metrics: list[Metric] = []
    notes: list[str] = []
    mode_pairs, hopf_pairs = [], []
    timings: dict[str, float] = {}
    tables: dict = {}
    for mu in settings.mu_list:
        t0 = time.perf_counter()
        m, pairs = compare_linear(mu, settings.V_grid, settings.Fz_grid, cfgs, backends,
                                  base=settings.base)
        metrics += m
        mode_pairs += pairs
        timings[f"linear mu={mu:g}"] = time.perf_counter() - t0
        tick(f"linear modes, mu = {mu:g} deg")
        t0 = time.perf_counter()
        for Fz in settings.hopf_fz:
            m, pairs = compare_hopf(mu, Fz, cfgs, backends, base=settings.base)
            metrics += m
            hopf_pairs += pairs
        timings[f"hopf mu={mu:g}"] = time.perf_counter() - t0
        tick(f"Hopf points, mu = {mu:g} deg")
        if settings.hopf_curves:
            t0 = time.perf_counter()
            d = two_parameter_diagram(reference_parameters(mu, settings.base),
                                      cycles=False, n_slices=16, workers=1)
            figs.add(f"hopf_curves_{mu:g}", hopf_curve_figure(d.hopf_curves, hopf_pairs, mu),
                     f"hopf_points_mu{mu:g}.png",
                     f"Hopf points at the Fz slices, mu = {mu:g} deg: the Lagrangian variant "
                     "(circles) and every other model, on the variant's Hopf curves.")
            timings[f"hopf curves mu={mu:g}"] = time.perf_counter() - t0
            tick(f"Hopf curves of the reference, mu = {mu:g} deg")
    passive_rows = []
    done: list = []
    for s in samples:
        t0 = time.perf_counter()
        m, orbit, orbits = compare_cycles(s, cfgs, backends, settings.cycle_t_end,
                                          base=settings.base)
        timings[f"cycle {s.name}"] = time.perf_counter() - t0
        tick(f"limit cycle {s.name}")
        if not orbits:
            notes.append(f"{s.name} ({s.where}): the reference has no limit cycle there "
                         "with these parameters; sample left out")
            continue
        twin = next((d for d in done if same_orbit(d, orbit)), None)
        if twin is not None:
            notes.append(f"{s.name} ({s.where}): the start {s.init} reaches the same orbit as "
                         f"{twin.sample.name} ({orbit.dominant_dof}-shimmy) with these "
                         f"parameters, so the {s.expected}-shimmy orbit of the paper is not "
                         "reached and not compared there; sample left out")
            continue
        done.append(orbit)
        if s.expected and orbit.dominant_dof != s.expected:
            notes.append(f"{s.name} ({s.where}): the start reaches a {orbit.dominant_dof}-shimmy "
                         f"orbit with these parameters, not the paper's {s.expected}-shimmy; "
                         "compared as found")
        if orbit.orbit.stable is False:
            notes.append(f"{s.name} ({s.where}): the reference's orbit there is unstable "
                         "(Floquet multipliers); every model is compared on its own orbit "
                         "near it, by collocation")
        metrics += m
        passive_rows.append((s, orbit, [x for x in m if "passive" in x.label]))
        figs.add(f"overlay_{s.name}", orbit_overlay_figure(
            [orbit.orbit, *orbits], f"{s.name}: {s.where} ({orbit.dominant_dof}-shimmy)"),
            f"overlay_{_slug(s.name)}.png",
            f"{s.name}: every model's periodic orbit (collocation), two periods, aligned in "
            "phase at the maximum of psi.")
    fp_out = None
    if settings.with_freeplay:
        t0 = time.perf_counter()
        c0 = time.process_time()
        m, fp_out = compare_freeplay(settings.freeplay_spec, cfgs, backends, base=settings.base)
        metrics += m
        tables["freeplay"] = fp_out.table()
        tables["freeplay"]["cpu_seconds"] = time.process_time() - c0
        if fp_out.message:
            notes.append(f"Freeplay ({settings.freeplay_spec.where}): {fp_out.message}")
        figs.add("freeplay", freeplay_figure(fp_out), "freeplay.png",
                 f"Freeplay ({settings.freeplay_spec.where}): psi amplitude of the "
                 "reference's freeplay cycle branch and of straight rolling against V "
                 "(stable green, unstable red dashed; right: the fold pair and torus point "
                 "enlarged); markers: every model's cycle at the compared speed.")
        timings["freeplay"] = time.perf_counter() - t0
        tick("freeplay section")
    tables["passive"] = [{"sample": s.name, "where": s.where,
                          "deflection": ps[0].label.rsplit("passive ", 1)[-1] if ps else "",
                          REFERENCE_MODEL: ps[0].reference if ps else math.nan,
                          **{x.model: x.value for x in ps}}
                         for s, _, ps in passive_rows]
    figs.add("linear_deviation", linear_deviation_figure(mode_pairs), "linear_deviation.png",
             "|s - s_ref| / |s_ref| of every oscillatory mode of straight rolling on the "
             "(V, Fz) grid, by model.")
    figs.add("hopf_deviation", hopf_deviation_figure(hopf_pairs), "hopf_deviation.png",
             "Relative difference of every Hopf velocity from the Lagrangian variant's.")
    tick("linear-level figures")
    if settings.diagrams:
        outcomes: list = [None] * len(jobs)
        if futures:
            for f in as_completed(futures):
                outcomes[futures[f]] = f.result()
        else:
            for k, j in enumerate(jobs):
                o = outcomes[k] = run_diagram_job(j)
                tick(f"diagram job done: {_job_words(o)} ({o.seconds:.1f} s)")
        res = collect_diagrams(d_models, outcomes)
        metrics += diagram_metrics(res, settings.diagram_slices)
        tables["special_points"] = special_point_table(res, settings.diagram_slices)
        tables["diagram_models"] = [m for m, _ in res.models]
        tables["diagram_seconds"] = {f"{o.model} / {o.slice}": o.seconds for o in res.slices}
        tables["diagram_seconds"].update({f"{o.model} / Hopf curves mu={o.mu:g}": o.seconds
                                          for o in res.curves})
        tables["answers"] = answer_table(res, settings.diagram_slices, hopf_pairs)
        res.save(str(out / "diagrams.json"))
        for spec in settings.diagram_slices:
            figs.add(f"slice_{spec.name}", paper_slice_figure(res, spec),
                     f"diagram_{_slug(spec.name)}.png",
                     f"{spec.name} ({spec.where}) in the paper's conventions, every model "
                     "overlaid (line style: model; colour: stability).")
        for cs in settings.diagram_curves:
            figs.add(f"curves_{cs.mu:g}", paper_curves_figure(res, cs.mu),
                     f"hopf_curves_mu{cs.mu:g}.png",
                     f"Hopf curves at mu = {cs.mu:g} deg, every model overlaid.")
        timings["diagrams"] = time.perf_counter() - t_diag
        tick("diagram figures")
    else:
        res = None
        tables["answers"] = quick_answer_table(hopf_pairs, settings.mu_list, settings.hopf_fz)
    if settings.interactive:
        tables["interactive"] = write_interactive(
            out, res, settings.diagram_slices if settings.diagrams else (), fp_out)
    timings["total"] = time.perf_counter() - t_all
    settings_rec = {"mu_list": list(settings.mu_list), "V_grid": list(settings.V_grid),
                    "Fz_grid": list(settings.Fz_grid), "hopf_fz": list(settings.hopf_fz),
                    "samples": [to_jsonable(s) for s in samples],
                    "configurations": [to_jsonable(c) for c in cfgs],
                    "diagram_configurations": [to_jsonable(c) for c in dcfgs]
                    if settings.diagrams else [],
                    "diagrams": settings.diagrams, "reference": REFERENCE_MODEL,
                    "tolerances": dict(TOLERANCES),
                    "base_changes": _base_changes(settings.base), "notes": list(notes),
                    "freeplay": to_jsonable(settings.freeplay_spec)
                    if settings.with_freeplay else None}
    result = ComparisonResult(metrics=tuple(metrics), settings=settings_rec, timings=timings,
                              figures=(), tables=tables)
    figs.add("summary", summary_chart(result.groups()), "summary.png",
             "Worst checked difference of each group divided by its tolerance.")
    tables["figures"] = dict(figs.info)
    result = ComparisonResult(metrics=result.metrics, settings=settings_rec, timings=timings,
                              figures=tuple(f for f, _, _ in figs.items.values()), tables=tables)
    atomic_write_text(out / "summary.json", json.dumps(result.summary(), indent=2))
    atomic_write_text(out / "report.md", _markdown(result, figs))
    atomic_write_text(out / "report.html", _html(result, figs))
    tick(f"written ({len(result.checked)} checked metrics, "
         f"{'PASSED' if result.passed else 'FAILED'})")
    return result


def _job_words(o) -> str:
    """'multibody matched, Fig. 13' or 'multibody matched, Hopf curves mu = 24 deg'."""
    if hasattr(o, "slice"):
        return f"{o.model}, {o.slice}"
    return f"{o.model}, Hopf curves mu = {o.mu:g} deg"


def _base_changes(base: Parameters | None) -> dict:
    """The fields of ``base`` that differ from Table 1 (mu and equations excepted)."""
    if base is None:
        return {}
    ref = Parameters().to_dict()
    return {k: v for k, v in base.to_dict().items()
            if k not in ("mu", "equations") and v != ref.get(k)}


def _parameters_text(result: ComparisonResult) -> str:
    """One sentence: on which parameters the models ran."""
    ch = result.settings.get("base_changes") or {}
    if not ch:
        return "Parameters: Table 1 of Howcroft et al. 2013."
    return "Parameters: Table 1 of Howcroft et al. 2013 with " + ", ".join(f"{k} = {v}" for k, v in ch.items()) + "."


def _slug(s: str) -> str:
    import re
    return re.sub(r"_+", "_", "".join(c if c.isalnum() else "_" for c in s.lower())).strip("_")


def _fmt(x: float | None) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "none" if math.isnan(x) else "inf"
    return f"{x:.6g}"


def _fmt2(x: float | None) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "none" if math.isnan(x) else "inf"
    return f"{x:.2g}"


# ---------------------------------------------------------------------------- text
_INTRO = (
    "Three models of the gear run on the same parameters (side-stay angle mu as listed, the "
    "others below). The reference is the Lagrangian variant of the reduced "
    "equations (Lagrange's equations of the gear's kinetic energy and springs). The multibody "
    "model with matched masses and no gyroscopic effect is the same mechanics assembled by "
    "Exudyn from bodies and joints: it is checked against the reference with tolerances "
    "derived from the numerics. The paper's equations (2.1)-(2.9) differ from the reference by "
    "terms of relative size O(delta), delta the in-plane deflection: that is a model-form "
    "difference, shown beside its O(delta) size estimate. The other multibody configurations "
    "(spinning wheels, physical masses) show what an assumption of the paper moves: "
    "sensitivities, without a verdict.")

_GROUP_TEXT = {
    "linear": "Eigenvalues of straight rolling on the (V, Fz) grid; for each model and each "
              "dominant DoF the largest relative eigenvalue difference over the grid.",
    "hopf": "Hopf points of straight rolling in V on the Fz slices: velocity, frequency and "
            "first Lyapunov coefficient of each point of the reference and the matching point "
            "of each model.",
    "cycle": "The paper's limit cycles compared as orbits: the reference's orbit (a "
             "simulation from the paper's start, corrected by collocation), and every other "
             "model's orbit corrected by collocation from it on the same mesh - each model on "
             "its own orbit near the reference's, never on another attractor. The passive "
             "strut deflection is shown as amplitudes side by side, without a verdict.",
    "diagram": "Special points of the periodic-orbit branches (torus points TR, folds of "
               "cycles LPC) on the Fig. 9b and Fig. 13 slices, the bistable and tristable "
               "intervals they bound, and the Hopf speeds of every model's Hopf curves at mu "
               "= 0 and 24 deg at the reference's Hopf points (the diagrams are on the first "
               "screen).",
    "freeplay": "A freeplay in the torsion link (the torsion spring acts only beyond the free "
                "angle d, its edges smoothed over eps; docs/freeplay.md) sustains a torsional "
                "limit cycle below the linear critical speed. The cycle at one speed in every "
                "model: the reference's orbit (a simulation corrected by collocation) and "
                "each other model's orbit corrected by collocation from it on the same mesh "
                "(60 x 4); the matched multibody model is checked (psi amplitude, frequency: "
                "1e-6), the paper's equations are a model-form difference. The reference's "
                "cycle branch in V (NTST and window below) gives the speed ranges of "
                "freeplay-induced shimmy, each end named; the multibody branch is not "
                "computed here (about 70 s: mlg-shimmy freeplay --model multibody).",
}

_KIND_TITLE = {"checked": "Checked: multibody (matched masses, no gyroscopic effect) against "
                          "the Lagrangian variant",
               "model-form": "Model form: the paper's equations against the Lagrangian variant",
               "sensitivity": "Sensitivities: the other multibody configurations"}

_HEAD = {"checked": ["metric", "reference", "multibody", "unit", "difference", "tolerance",
                     "verdict", "note"],
         "model-form": ["metric", "reference", "paper", "unit", "difference",
                        "O(delta) estimate", "note"],
         "sensitivity": ["metric", "model", "reference", "value", "unit", "difference",
                         "note"]}


def _fmt_c(re: float, im: float | None) -> str:
    """A value, complex (re, im) where the metric has an imaginary part."""
    if im is None:
        return _fmt(re)
    if not (math.isfinite(re) and math.isfinite(im)):
        return "none"
    return f"{re:.6g} {'+' if im >= 0 else '-'} {abs(im):.6g}i"


def _row(m: Metric) -> list[str]:
    ref, val = _fmt_c(m.reference, m.reference_im), _fmt_c(m.value, m.value_im)
    if m.metric_class == "checked":
        return [m.label, ref, val, m.unit, _fmt2(m.difference),
                _fmt2(m.tolerance), "pass" if m.passed else "FAIL", m.note]
    if m.metric_class == "model-form":
        return [m.label, ref, val, m.unit, _fmt2(m.difference), _fmt2(m.estimate), m.note]
    return [m.label, m.model, ref, val, m.unit, _fmt2(m.difference), m.note]


def _verdict(res: ComparisonResult) -> str:
    v = "PASSED" if res.passed else "FAILED"
    return (f"{v}: {len(res.checked)} checked metrics, {len(res.failures())} outside "
            f"tolerance; {len(res.of(metric_class='model-form'))} model-form differences and "
            f"{len(res.of(metric_class='sensitivity'))} sensitivities reported without a verdict.")


def _summary_rows(res: ComparisonResult) -> list[list[str]]:
    rows = []
    for g in res.groups():
        w = g.worst
        rows.append([g.title, str(g.n_checked),
                     w.label if w is not None else "-",
                     f"{_fmt2(w.difference)} / {_fmt2(w.tolerance)}" if w is not None else "-",
                     _fmt2(w.ratio) if w is not None else "-",
                     "pass" if g.passed else "FAIL"])
    return rows


_SUMMARY_HEAD = ["group", "checked metrics", "worst checked metric", "difference / tolerance",
                 "ratio", "verdict"]


def _passive_rows(res: ComparisonResult) -> tuple[list[str], list[list[str]]]:
    rows = res.tables.get("passive", [])
    models = [REFERENCE_MODEL, PAPER_MODEL] + [f"multibody {c['name']}"
                                               for c in res.settings.get("configurations", [])]
    head = ["orbit", "passive deflection"] + [f"{m} [mm]" for m in models]
    body = [[f"{r['sample']} ({r['where']})", r["deflection"]] + [_fmt(r.get(m)) for m in models]
            for r in rows]
    return head, body


def _special_rows(res: ComparisonResult) -> tuple[list[str], list[list[str]]]:
    rows = res.tables.get("special_points", [])
    models = res.tables.get("diagram_models", [])
    head = ["slice", "point"] + [f"{m}: V [m/s] (shift)" for m in models]
    body = []
    for r in rows:
        cells = [f"{r['slice']} ({r['where']})", r["point"]]
        for m in models:
            e = r["models"].get(m)
            if e is None or not math.isfinite(e["V"]):
                cells.append("none")
            elif m == REFERENCE_MODEL:
                cells.append(f"{e['V']:.6g}")
            else:
                cells.append(f"{e['V']:.6g} ({e['shift']:+.2g})")
        body.append(cells)
    return head, body


#: Figures of each group: keys of :class:`_Figures` (by prefix), in order.
_GROUP_FIGURES = {"linear": ("linear_deviation",), "hopf": ("hopf_deviation", "hopf_curves_"),
                  "cycle": ("overlay_",), "diagram": (), "freeplay": ("freeplay",)}
#: Figures of the first screen (the answer), by prefix.
_ANSWER_FIGURES = ("slice_", "curves_")


def _iv(ab) -> str:
    return f"({ab[0]:.5g}, {ab[1]:.5g})"


def _answer_blocks(res: ComparisonResult) -> list[tuple[str, list[str], list[list[str]], str]]:
    """The answer tables: (title, head, rows, id) per slice, then the Hopf speeds."""
    ans = res.tables.get("answers") or {}
    out = []
    for sl in ans.get("slices", []):
        head = ["model", "Hopf speeds [m/s]"] + [f"stable {t}-shimmy, V [m/s]"
                                                for t in ("psi", "delta", "beta")] + [
            f"{sl['interval_name']} interval ({', '.join(sl['interval_types'])} stable), "
            "V [m/s]"]
        rows = []
        for r in sl["models"]:
            rows.append([r["model"] + ("" if r["kind"] in ("reference", "checked") else
                                       f" ({r['kind']})"),
                         ", ".join(f"{v:.5g}" for v in r["hopf"]) or "none in the window"]
                        + [", ".join(_iv(ab) for ab in r["stable"][t]) or "none"
                           for t in ("psi", "delta", "beta")]
                        + [_iv(r["interval"]) if r["interval"] else "none"])
        pap = sl["paper"]
        if pap.get("interval"):
            rows.append(["published (Howcroft et al. 2013)", pap["hopf"], "-", "-", "-",
                         f"({pap['printed'][0]}, {pap['printed'][1]}), {pap['where']}"])
        v0, v1 = sl["v_window"]
        out.append((f"{sl['slice']}: {sl['where']}, V in ({v0:g}, {v1:g}) m/s", head, rows,
                    "answers-" + _slug(sl["slice"])))
    hop = ans.get("hopf", [])
    if hop:
        models = []
        for r in hop:
            models += [m for m in r["models"] if m not in models]
        head = ["slice"] + [f"{m}: Hopf speeds [m/s]" for m in models]
        rows = [[r["where"]] + [", ".join(f"{v:.5g}" for v in r["models"].get(m, [])) or "none"
                                for m in models] for r in hop]
        out.append(("Hopf speeds of straight rolling on the Fz slices (V in (0.05, 350) m/s; "
                    "the paper shows them only in its figures)", head, rows, "answers-hopf"))
    return out


def _freeplay_block(res: ComparisonResult) -> tuple[str, list[str], list[list[str]], str] | None:
    """The freeplay answer table: the cycle at the compared speed in every model."""
    fp = res.tables.get("freeplay")
    if not fp or not fp.get("orbits"):
        return None
    stab = {True: "stable", False: "unstable", None: "unknown"}
    head = ["model", "psi amplitude [deg]", "frequency [Hz]", "period [s]", "stability"]
    rows = []
    for o in fp["orbits"]:
        cls = o.get("metric_class", o.get("kind"))
        name = o["model"] + ("" if cls in ("reference", "checked") else f" ({cls})")
        if not o["converged"]:
            rows.append([name, "none", "none", "none", o["message"]])
            continue
        rows.append([name, f"{o['psi_amplitude_deg']:.7g}", f"{o['frequency_hz']:.7g}",
                     f"{o['period_s']:.7g}", stab[o["stable"]]])
    return (f"Freeplay: the torsional limit cycle at {fp['where']} (collocation, each model "
            "on its own orbit)", head, rows, "answers-freeplay")


def _freeplay_answer(res: ComparisonResult) -> str:
    fp = res.tables.get("freeplay")
    if fp:
        return fp.get("answer", "")
    if not res.settings.get("diagrams"):
        return ("Freeplay: no section in the quick report (--quick); the default report has "
                "it.")
    return ""


def _freeplay_tables(res: ComparisonResult) -> list[tuple[str, list[str], list[list[str]], str]]:
    """The freeplay section's tables: the reference branch's special points and its speed
    ranges of freeplay-induced shimmy (no verdict)."""
    fp = res.tables.get("freeplay") or {}
    b = fp.get("branch")
    if not b:
        return []
    sec = fp.get("seconds", {})
    what = (f"{b['n_orbits']} orbits, NTST {fp['ntst_branch']}, V in ({fp['v_window'][0]:g}, "
            f"{fp['v_window'][1]:g}) m/s, {b['status']}; start: {b['start']}; "
            f"{sec.get('branch', math.nan):.1f} s")
    sp = [[p["type"], f"{p['V']:.6f}", f"{p['psi_amplitude_deg']:.5f}"] for p in b["special"]]
    sp = sp or [["none in the window", "-", "-"]]
    rg = [[f"{r['v_lo']:.4f} ({r.get('lo_end', r.get('lo_kind'))})",
           f"{r['v_hi']:.4f} ({r.get('hi_end', r.get('hi_kind'))})",
           f"{r['psi_min_deg']:.4g}", f"{r['psi_max_deg']:.4g}"] for r in b["ranges"]]
    rg = rg or [["none", "-", "-", "-"]]
    vh = fp.get("v_linear_hopf", math.nan)
    return [(f"Special points of the Lagrangian variant's freeplay branch ({what})",
             ["point", "V [m/s]", "psi amplitude [deg]"], sp, "freeplay-special"),
            (f"Freeplay-induced shimmy: stable cycles below the linear critical speed "
             f"{_fmt(vh)} m/s (Lagrangian variant)",
             ["from V [m/s]", "to V [m/s]", "psi min [deg]", "psi max [deg]"], rg,
             "freeplay-ranges")]


def _interactive_text(res: ComparisonResult) -> tuple[str, str | None]:
    """(sentence, file or None) of the interactive page."""
    it = res.tables.get("interactive") or {}
    if it.get("file"):
        return ("Interactive page of the diagrams (hover: V, amplitude, stability, type; "
                "click a model in the legend to hide it): ", it["file"])
    return (it.get("hint", ""), None)


def _answer_note(res: ComparisonResult) -> str:
    if res.settings.get("diagrams"):
        return ("Stable-shimmy intervals: V ranges of stable periodic orbits of each type on "
                "every cycle branch found in the window (from each Hopf point, and the isola "
                "search of Fig. 13); ends at located torus points, folds or Hopf points.")
    return ("Quick report (--quick): Hopf speeds only; the stable-shimmy intervals and the "
            "paper's diagrams need the diagram section (the default report).")


def _answer_figures(figs: _Figures) -> list[tuple[str, str, bytes]]:
    return [figs.items[k] for pre in _ANSWER_FIGURES for k in figs.items if k.startswith(pre)]


def _group_figures(group: str, figs: _Figures) -> list[tuple[str, str, bytes]]:
    return [figs.items[k] for pre in _GROUP_FIGURES.get(group, ()) for k in figs.items
            if k.startswith(pre)]


# ---------------------------------------------------------------------------- Markdown
def _md_table(head: list[str], rows: list[list[str]], fold: str | None = None) -> list[str]:
    def esc(c: str) -> str:
        return c.replace("|", "\\|")

    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(esc(c) for c in r) + " |" for r in rows]
    if fold and len(rows) > FOLD_ROWS:
        return ["<details>", f"<summary>{fold} ({len(rows)} rows)</summary>", ""] + out + [
            "", "</details>"]
    return out


def _markdown(res: ComparisonResult, figs: _Figures) -> str:
    lines = ["# Cross-validation: reduced models against the multibody model", "",
             f"**Verdict: {_verdict(res)}** Run time {res.timings.get('total', 0):.0f} s.", "",
             "## Answer: shimmy speeds and stable-shimmy intervals", "",
             _answer_note(res), ""]
    for title, head, rows, _ in _answer_blocks(res):
        lines += [f"### {title}", ""] + _md_table(head, rows) + [""]
    for name, cap, _ in _answer_figures(figs):
        lines += [f"![{cap}]({name})", "", f"*{cap}*", ""]
    fb = _freeplay_block(res)
    if fb:
        lines += [f"### {fb[0]}", ""] + _md_table(fb[1], fb[2]) + [""]
    fa = _freeplay_answer(res)
    if fa:
        lines += [f"**{fa}**" if res.tables.get("freeplay") else fa, ""]
    txt, link = _interactive_text(res)
    if txt:
        lines += [txt + (f"[{link}]({link})" if link else ""), ""]
    lines += ["## Summary of the verification", ""]
    lines += _md_table(_SUMMARY_HEAD, _summary_rows(res))
    s = figs.items.get("summary")
    if s:
        lines += ["", f"![{s[1]}]({s[0]})", ""]
    lines += ["", _INTRO + " " + _parameters_text(res), ""]
    lines += [f"* {n}" for n in res.settings.get("notes", [])]
    for g in res.groups():
        lines += [f"## {g.title}", "", _GROUP_TEXT[g.group], ""]
        for name, cap, _ in _group_figures(g.group, figs):
            lines += [f"![{cap}]({name})", "", f"*{cap}*", ""]
        if g.group == "cycle" and res.tables.get("passive"):
            head, body = _passive_rows(res)
            lines += ["### Passive deflection, side by side (no verdict)", ""]
            lines += _md_table(head, body) + [""]
        if g.group == "diagram" and res.tables.get("special_points"):
            head, body = _special_rows(res)
            lines += ["### How far each special point moves (V, and shift relative to the "
                      "Lagrangian variant)", ""]
            lines += _md_table(head, body) + [""]
        if g.group == "freeplay":
            for title, head, body, _ in _freeplay_tables(res):
                lines += [f"### {title}", ""] + _md_table(head, body) + [""]
        for kind in ("checked", "model-form", "sensitivity"):
            sel = res.of(g.group, kind)
            if sel:
                lines += [f"### {_KIND_TITLE[kind]}", ""]
                lines += _md_table(_HEAD[kind], [_row(m) for m in sel], fold=_KIND_TITLE[kind])
                lines.append("")
    lines += ["## Timings", "", "| stage | seconds |", "|---|---|"]
    lines += [f"| {k} | {v:.1f} |" for k, v in res.timings.items()]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------- HTML
def _html_table(head: list[str], rows: list[list[str]], *, cls: str = "", tid: str = "",
                row_classes: list[str] | None = None) -> str:
    th = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    body = []
    for k, r in enumerate(rows):
        rc = row_classes[k] if row_classes else ""
        body.append(f"<tr class='{rc}'>" + "".join(f"<td>{html.escape(c)}</td>" for c in r)
                    + "</tr>")
    idattr = f" id='{tid}'" if tid else ""
    return (f"<table class='{cls}'{idattr}><thead><tr>{th}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table>")


def _fold(title: str, inner: str, n: int, open_: bool = False) -> str:
    if n <= FOLD_ROWS:
        return f"<h4>{html.escape(title)}</h4>{inner}"
    return (f"<details{' open' if open_ else ''}><summary>{html.escape(title)} ({n} rows)"
            f"</summary>{inner}</details>")


def _img(name: str, cap: str, data: bytes, info: dict | None = None) -> str:
    w = (info or {}).get("shown_width_px")
    wattr = f" width='{w}'" if w else ""
    return (f"<figure><img class='fig' data-file='{html.escape(name)}'{wattr} "
            f"title='click: full size' alt='{html.escape(cap)}' "
            f"src='data:image/png;base64,{base64.b64encode(data).decode()}'>"
            f"<figcaption>{html.escape(cap)}</figcaption></figure>")


def _html(res: ComparisonResult, figs: _Figures) -> str:
    ok = res.passed
    summ = _html_table(_SUMMARY_HEAD, _summary_rows(res), cls="summary", tid="summary",
                       row_classes=["pass" if g.passed else "fail" for g in res.groups()])
    chart = figs.items.get("summary")
    intro = html.escape(_INTRO + " " + _parameters_text(res))
    notes_html = "".join(f"<p class='note'>{html.escape(n)}</p>"
                         for n in res.settings.get("notes", []))
    info = res.tables.get("figures", {})
    ans = "".join(f"<h3>{html.escape(t)}</h3>" + _html_table(h, r, cls="answers", tid=i)
                  for t, h, r, i in _answer_blocks(res))
    ans_figs = "".join(_img(*f, info.get(f[0])) for f in _answer_figures(figs))
    fb = _freeplay_block(res)
    if fb:
        ans += f"<h3>{html.escape(fb[0])}</h3>" + _html_table(fb[1], fb[2], cls="answers",
                                                               tid=fb[3])
    fa = _freeplay_answer(res)
    if fa:
        ans += f"<p class='freeplay-answer' id='freeplay-answer'><b>{html.escape(fa)}</b></p>"
    txt, link = _interactive_text(res)
    inter = ""
    if txt:
        inter = (f"<p class='interactive' id='interactive'>{html.escape(txt)}"
                 + (f"<a href='{html.escape(link)}'>{html.escape(link)}</a>" if link else "")
                 + "</p>")
    parts = [f"<section id='answer'><h2>Answer: shimmy speeds and stable-shimmy intervals</h2>"
             f"<p class='intro'>{html.escape(_answer_note(res))}</p>{ans}"
             f"<div class='row answer-figs'>{ans_figs}</div>{inter}</section>"]
    parts += [f"<section id='summary-section'><h2>Summary of the verification</h2>"
              f"<div class='row'>"
             f"<div class='tables'>{summ}<p class='intro'>{intro}</p>{notes_html}</div>"
             + (f"<div class='figs'>{_img(*chart, info.get(chart[0]))}</div>" if chart else "")
             + "</div></section>"]
    for g in res.groups():
        fig_html = "".join(_img(*f, info.get(f[0])) for f in _group_figures(g.group, figs))
        tabs = []
        if g.group == "cycle" and res.tables.get("passive"):
            head, body = _passive_rows(res)
            tabs.append("<h4>Passive deflection, side by side (no verdict)</h4>"
                        + _html_table(head, body, tid="passive"))
        if g.group == "diagram" and res.tables.get("special_points"):
            head, body = _special_rows(res)
            tabs.append("<h4>How far each special point moves (V, and shift relative to the "
                        "Lagrangian variant)</h4>"
                        + _html_table(head, body, tid="special-points"))
        if g.group == "freeplay":
            for title, head, body, tid in _freeplay_tables(res):
                tabs.append(f"<h4>{html.escape(title)}</h4>"
                            + _html_table(head, body, tid=tid))
        for kind in ("checked", "model-form", "sensitivity"):
            sel = res.of(g.group, kind)
            if not sel:
                continue
            rc = [("pass" if m.passed else "fail") if m.metric_class == "checked" else ""
                  for m in sel]
            t = _html_table(_HEAD[kind], [_row(m) for m in sel], cls=f"metrics {kind}",
                            row_classes=rc)
            tabs.append(_fold(_KIND_TITLE[kind], t, len(sel),
                              open_=(kind == "checked" and not g.passed)))
        parts.append(f"<section id='group-{g.group}'><h2>{html.escape(g.title)}</h2>"
                     f"<p>{html.escape(_GROUP_TEXT[g.group])}</p><div class='row'>"
                     f"<div class='figs'>{fig_html}</div><div class='tables'>{''.join(tabs)}"
                     "</div></div></section>")
    timing_rows = [[k, f"{v:.1f}"] for k, v in res.timings.items()]
    parts.append(_fold("Timings [s]", _html_table(["stage", "seconds"], timing_rows),
                       len(timing_rows)))
    n_fig = len(figs.items)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>mlg-shimmy cross-validation report</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em; max-width: 1500px; }}
table {{ border-collapse: collapse; font-size: 12px; margin-bottom: 1em; }}
td, th {{ border: 1px solid #ccc; padding: 2px 6px; vertical-align: top; }}
th {{ background: #f3f3f3; }}
tr.pass td:nth-last-child(2), table.summary tr.pass td:last-child
  {{ color: #1a7f37; font-weight: bold; }}
tr.fail td {{ background: #ffe5e5; }}
.row {{ display: flex; flex-wrap: wrap; gap: 1.5em; align-items: flex-start; }}
.figs {{ flex: 0 0 auto; }} .tables {{ flex: 2 1 560px; min-width: 0;
  overflow-x: auto; }}
figure {{ margin: 0 0 1em 0; }} img.fig {{ max-width: none; cursor: zoom-in; }}
img.fig.full {{ cursor: zoom-out; }}
figcaption {{ font-size: 11px; color: #555; }}
details summary {{ cursor: pointer; font-weight: bold; margin: 0.6em 0; }}
.verdict {{ font-size: 1.25em; font-weight: bold; color: {'#1a7f37' if ok else '#c00'}; }}
.intro {{ font-size: 13px; }}
</style></head><body>
<h1>Cross-validation: reduced models against the multibody model</h1>
<p class="verdict" id="verdict" data-passed="{str(ok).lower()}"
 data-n-checked="{len(res.checked)}">{html.escape(_verdict(res))}
Run time {res.timings.get('total', 0):.0f} s.</p>
{''.join(parts)}
<div id="figure-check" hidden data-expected="{n_fig}">figures not checked</div>
<script>
window.addEventListener('load', function () {{
  var imgs = document.querySelectorAll('img.fig'), ok = 0;
  imgs.forEach(function (i) {{ if (i.complete && i.naturalWidth > 0) ok++; }});
  document.getElementById('figure-check').textContent =
      'figures-loaded:' + ok + '/' + imgs.length;
  imgs.forEach(function (i) {{
    var shown = i.getAttribute('width');
    i.addEventListener('click', function () {{
      if (i.classList.toggle('full')) {{ i.removeAttribute('width'); }}
      else if (shown) {{ i.setAttribute('width', shown); }}
    }});
  }});
}});
</script>
</body></html>
"""
