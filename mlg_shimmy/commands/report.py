"""``mlg-shimmy report``: the cross-validation report (reduced model against multibody)."""

from __future__ import annotations

import argparse

from .._common import CliError, run_guarded


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser(
        "report", help="cross-validation report: reduced model against multibody model",
        description="Run both models on the same parameters and compare linear frequencies and "
                    "damping on a (V, Fz) grid, Hopf points in V on Fz slices and limit-cycle "
                    "amplitudes and frequencies at the paper's shimmy examples, for the "
                    "multibody model with matched and physical masses, with and without the "
                    "gyroscopic effect. Writes report.html (self-contained), report.md, "
                    "summary.json and the figures.")
    p.add_argument("--out", metavar="DIR", default="report",
                   help="output directory (default ./report)")
    p.add_argument("--mu-list", default="0,24",
                   help="comma-separated side-stay angles [deg] (default 0,24)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print summary.json on stdout")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy report", lambda: _run(a)))


def _run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from comparison import ReportSettings, run_report

    try:
        mus = tuple(float(m) for m in args.mu_list.split(",") if m.strip())
    except ValueError:
        raise CliError(f"--mu-list {args.mu_list!r}: expected comma-separated numbers [deg]")
    if not mus or any(not -90 <= m <= 90 for m in mus):
        raise CliError(f"--mu-list {args.mu_list!r}: angles must lie in [-90, 90] deg")
    res = run_report(args.out, ReportSettings(mu_list=mus), progress=not args.quiet)
    if args.json:
        print(json.dumps(res.summary(), indent=2))
        return 0 if res.passed else 1
    out = Path(args.out)
    print(f"{'PASSED' if res.passed else 'FAILED'}: {len(res.checked)} checked metrics, "
          f"{len(res.failures())} outside tolerance, "
          f"{len(res.metrics) - len(res.checked)} sensitivities "
          f"({res.timings.get('total', 0):.0f} s)")
    for m in res.failures():
        print(f"  FAIL {m.name} ({m.configuration}): reduced {m.reduced:.6g}, multibody "
              f"{m.multibody:.6g} {m.unit}, difference {m.difference:.3g} > {m.tolerance:.3g}")
    print(f"wrote {out / 'report.html'}, {out / 'report.md'}, {out / 'summary.json'}")
    return 0 if res.passed else 1
