"""``mlg-shimmy report``: the cross-validation report (reduced model against multibody)."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from gear.parameters import Parameters

from .._common import (
    Interrupted,
    add_geometry_options,
    add_mu_list_option,
    add_out_option,
    add_progress_option,
    check_outputs,
    int_option,
    mus_from_args,
    parameters_from_args,
    run_guarded,
)

#: Files written into --out DIR (besides the figures).
REPORT_FILES = ("report.html", "report.md", "summary.json")


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser(
        "report", help="cross-validation report: reduced model against multibody model",
        description="Run both models on the same parameters and compare linear frequencies and "
                    "damping on a (V, Fz) grid, Hopf points in V on Fz slices, the paper's "
                    "limit cycles (as orbits, by collocation) and the bifurcation diagrams of "
                    "Figs. 9b and 13 with the Hopf curves at mu = 0 and 24 deg, for the "
                    "multibody model with matched and physical masses, with and without the "
                    "gyroscopic effect; first the answer (Hopf speeds, stable-shimmy "
                    "intervals, the paper's numbers). A line per stage on stderr. Writes "
                    "report.html (self-contained), report.md, "
                    "summary.json and the figures. Exit status 0 if every checked metric is "
                    "within its tolerance, 1 otherwise.")
    add_out_option(p, "report.html, report.md, summary.json and the figures", default="report")
    add_mu_list_option(p, default=(0.0, 24.0), what="side-stay angles compared")
    add_geometry_options(p, mu=False)
    p.add_argument("--quick", action="store_true",
                   help="the linear-level report only (eigenvalues, Hopf points, limit "
                        "cycles): no diagram section (torus points and folds of the Fig. 9b "
                        "and Fig. 13 slices, Hopf curves at mu = 0 and 24 deg), no "
                        "stable-shimmy intervals in the answer, no freeplay section")
    p.add_argument("--diagrams", action="store_true",
                   help=argparse.SUPPRESS)   # the default since the diagram section is fast
    p.add_argument("--diagram-workers", type=int_option("--diagram-workers", 1, 64), default=2,
                   help="processes of the diagram section, 1..64 (default 2)")
    add_progress_option(p)
    p.add_argument("--quiet", dest="progress", action="store_false", help=argparse.SUPPRESS)
    p.add_argument("--json", action="store_true", help="print summary.json on stdout")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy report", lambda: _run(a), a))


def _settings(mus: tuple[float, ...], base: Parameters):
    """ReportSettings for these angles, on ``base`` (None for Table 1)."""
    from comparison import ReportSettings

    return ReportSettings(mu_list=mus, base=None if base == Parameters() else base)


def _run(args: argparse.Namespace) -> int:
    import json

    from comparison import run_report

    mus = tuple(mus_from_args(args))
    base = parameters_from_args(args)
    check_outputs(args, REPORT_FILES)
    settings = dataclasses.replace(_settings(mus, base), diagrams=not args.quick,
                                   diagram_workers=args.diagram_workers)
    out = Path(args.out)
    # a line per stage on stderr, on a terminal or not (--no-progress: none)
    stages = args.progress is not False
    try:
        res = run_report(args.out, settings, progress=stages)
    except KeyboardInterrupt:
        raise Interrupted(f"interrupted before the report was written; nothing in {out} was "
                          "changed (the run's files were staged and are removed)") from None
    if args.json:
        print(json.dumps(res.summary(), indent=2))
        return 0 if res.passed else 1
    print(f"{'PASSED' if res.passed else 'FAILED'}: {len(res.checked)} checked metrics, "
          f"{len(res.failures())} outside tolerance; "
          f"{len(res.of(metric_class='model-form'))} model-form differences and "
          f"{len(res.of(metric_class='sensitivity'))} sensitivities without a verdict "
          f"({res.timings.get('total', 0):.0f} s)")
    for m in res.failures():
        print(f"  FAIL {m.label} ({m.model}): reference {m.reference:.6g}, {m.model} "
              f"{m.value:.6g} {m.unit}, difference {m.difference:.3g} > {m.tolerance:.3g}")
    print(f"wrote {out / 'report.html'}, {out / 'report.md'}, {out / 'summary.json'}")
    inter = res.tables.get("interactive") or {}
    if inter.get("file"):
        print(f"wrote {out / inter['file']} (interactive diagrams, linked from report.html)")
    elif inter.get("hint"):
        print(inter["hint"])
    return 0 if res.passed else 1
