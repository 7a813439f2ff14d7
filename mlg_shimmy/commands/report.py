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
    progress_enabled,
    run_guarded,
)

#: Files written into --out DIR (besides the figures).
REPORT_FILES = ("report.html", "report.md", "summary.json")


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser(
        "report", help="cross-validation report: reduced model against multibody model",
        description="Run both models on the same parameters and compare linear frequencies and "
                    "damping on a (V, Fz) grid, Hopf points in V on Fz slices and limit-cycle "
                    "amplitudes and frequencies at the paper's shimmy examples, for the "
                    "multibody model with matched and physical masses, with and without the "
                    "gyroscopic effect. Writes report.html (self-contained), report.md, "
                    "summary.json and the figures. Exit status 0 if every checked metric is "
                    "within its tolerance, 1 otherwise.")
    add_out_option(p, "report.html, report.md, summary.json and the figures", default="report")
    add_mu_list_option(p, default=(0.0, 24.0), what="side-stay angles compared")
    add_geometry_options(p, mu=False)
    p.add_argument("--diagrams", action="store_true",
                   help="add the bifurcation-diagram section: torus points and folds of cycles "
                        "of the Fig. 9b and Fig. 13 slices and the Hopf curves at mu = 0 and "
                        "24 deg in every model (about 15 min on 2 cores; docs/report.md)")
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
    settings = dataclasses.replace(_settings(mus, base), diagrams=args.diagrams,
                                   diagram_workers=args.diagram_workers)
    out = Path(args.out)
    try:
        res = run_report(args.out, settings, progress=progress_enabled(args))
    except KeyboardInterrupt:
        raise Interrupted(f"interrupted before the report was written; nothing in {out} was "
                          "changed (the run's files were staged and are removed)") from None
    if args.json:
        print(json.dumps(res.summary(), indent=2))
        return 0 if res.passed else 1
    print(f"{'PASSED' if res.passed else 'FAILED'}: {len(res.checked)} checked metrics, "
          f"{len(res.failures())} outside tolerance; "
          f"{len(res.of(kind='model-form'))} model-form differences and "
          f"{len(res.of(kind='sensitivity'))} sensitivities without a verdict "
          f"({res.timings.get('total', 0):.0f} s)")
    for m in res.failures():
        print(f"  FAIL {m.label} ({m.model}): reference {m.reference:.6g}, {m.model} "
              f"{m.value:.6g} {m.unit}, difference {m.difference:.3g} > {m.tolerance:.3g}")
    print(f"wrote {out / 'report.html'}, {out / 'report.md'}, {out / 'summary.json'}")
    return 0 if res.passed else 1
