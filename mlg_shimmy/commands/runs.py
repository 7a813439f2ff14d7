"""``mlg-shimmy show | continue | plot``: reopen saved runs, restart from a labelled special
point, overlay runs (:mod:`analyses.runs`)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .._common import (
    CliError,
    Incomplete,
    add_csv_option,
    add_out_option,
    add_progress_option,
    check_output_dir,
    check_output_file,
    check_outputs,
    finish,
    int_option,
    nonneg_float,
    positive_float,
    print_json,
    progress_enabled,
    result_file,
    run_guarded,
    was_interrupted,
    write_csv_output,
    write_json,
)

#: Files ``continue --out DIR`` writes.
OUT_NPZ, OUT_JSON, OUT_CSV = "run.npz", "run.json", "run.csv"
_Y = ("psi", "delta", "beta", "lambda", "period")


def register(sub: "argparse._SubParsersAction") -> None:
    _register_show(sub)
    _register_continue(sub)
    _register_plot(sub)


# ---------------------------------------------------------------------------- show
def _register_show(sub) -> None:
    p = sub.add_parser(
        "show", help="the special-point table of a saved run",
        description="Print the numbered special points of a saved run (a directory written by "
                    "branch/diagram/continue --out, or the .npz file itself): label, type, V "
                    "[m/s], Fz [N], period [s], amplitudes (half peak-to-peak: psi [deg], "
                    "delta~, beta~, lambda [mm]) and stability. The labels are what "
                    "'mlg-shimmy continue RUN LABEL' takes.")
    p.add_argument("run_path", metavar="RUN", help="a run directory or .npz file")
    p.add_argument("--json", action="store_true",
                   help="print a JSON list of objects: label, type, v [m/s], fz [N], period "
                        "[s], psi_amplitude [deg], delta_amplitude, beta_amplitude, "
                        "lambda_amplitude [mm], stability, dominant_dof, where")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy show", lambda: _show(a), a))


def _fmt(v: float, spec: str, width: int) -> str:
    return f"{v:{width}{spec}}" if isinstance(v, float) and math.isfinite(v) else \
        f"{'-':>{width}}"


def _show(args: argparse.Namespace) -> int:
    from analyses.runs import load_run

    run = load_run(args.run_path)
    rows = run.table()
    if args.json:
        print_json(rows)
        return 0
    res = run.result
    status = getattr(res, "status", None)
    print(f"run {run.name!r} ({type(res).__name__}, {run.path}"
          + (f", {status}" if status is not None else "") + f"): {len(rows)} special point(s)")
    print(f"{'LAB':>4} {'TY':4} {'V [m/s]':>10} {'Fz [N]':>10} {'T [s]':>9} "
          f"{'psi [deg]':>9} {'delta [mm]':>10} {'beta [mm]':>9}  stability      where")
    for r in rows:
        print(f"{r['label']:4d} {r['type']:4} {_fmt(r['v'], '.4f', 10)} {_fmt(r['fz'], '.6g', 10)} "
              f"{_fmt(r['period'], '.5f', 9)} {_fmt(r['psi_amplitude'], '.3f', 9)} "
              f"{_fmt(r['delta_amplitude'], '.3f', 10)} {_fmt(r['beta_amplitude'], '.3f', 9)}  "
              f"{r['stability'] or '-':14s} {r['where']}")
    return 0


# ---------------------------------------------------------------------------- continue
def _pair(text: str) -> tuple[str, str]:
    parts = tuple(t.strip() for t in text.split(","))
    if len(parts) != 2 or not all(parts) or parts[0] == parts[1]:
        raise argparse.ArgumentTypeError(f"--in {text!r}: give two different parameters, e.g. "
                                         f"V,Fz")
    return parts  # type: ignore[return-value]


def _register_continue(sub) -> None:
    p = sub.add_parser(
        "continue", help="continue from a labelled special point of a saved run",
        description="Start the next run from special point LABEL of a saved run (see "
                    "'mlg-shimmy show RUN'): from a Hopf point the branch of periodic orbits "
                    "(or, with --in V,Fz, the Hopf curve); from an LPC, TR or PD point with "
                    "--in V,Fz its two-parameter curve; from a PD point without --in the "
                    "period-doubled branch. The window and mesh are inherited from the run "
                    "unless given.")
    p.add_argument("run_path", metavar="RUN", help="a run directory or .npz file")
    p.add_argument("label", metavar="LABEL", type=int_option("LABEL", 1, 10 ** 6),
                   help="the special point's label")
    p.add_argument("--in", dest="pair", type=_pair, metavar="A,B",
                   help="two parameters (e.g. V,Fz): continue the point as a curve")
    p.add_argument("--v-min", type=positive_float("--v-min", "m/s"),
                   help="lower end of V [m/s] (> 0; curves; default: the run's window)")
    p.add_argument("--v-max", type=positive_float("--v-max", "m/s"),
                   help="upper end of V [m/s] (> 0; curves; default: the run's window)")
    p.add_argument("--fz-min", type=nonneg_float("--fz-min", "N"), default=0.0,
                   help="lower end of Fz [N] (>= 0; curves; default 0)")
    p.add_argument("--fz-max", type=nonneg_float("--fz-max", "N"), default=1e6,
                   help="upper end of Fz [N] (>= 0; curves; default 1e6)")
    p.add_argument("--max-steps", type=int_option("--max-steps", 1, 100000), default=None,
                   help="step limit (default: the kind's)")
    add_out_option(p, f"{OUT_NPZ} (the new run), {OUT_JSON} (its summary) and {OUT_CSV}")
    add_progress_option(p)
    add_csv_option(p, "the new run (one row per point)")
    p.add_argument("--json", action="store_true",
                   help="print the new run's special points as a JSON list (as 'show --json')")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy continue", lambda: _continue(a), a))


def _continue(args: argparse.Namespace) -> int:
    from analyses.runs import Run, labelled_points, load_run
    from continuation import ContinuationSettings, Window, continuation

    if args.out is not None:
        check_output_dir("--out", args.out, (OUT_NPZ, OUT_JSON, OUT_CSV))
    check_outputs(args)
    run = load_run(args.run_path)
    lp = run.point(args.label)
    start = lp.point
    if getattr(start, "problem", None) is None:
        from continuation.registry import unbound_message
        raise CliError(unbound_message(getattr(lp.branch, "problem_spec", ""),
                                       f"label {args.label} of run {run.name!r}"))
    changes: dict = {}
    if args.max_steps is not None:
        changes["max_steps"] = args.max_steps
    if args.pair is not None:
        parent = start.settings
        lo = args.v_min if args.v_min is not None else getattr(parent, "p_min", None)
        hi = args.v_max if args.v_max is not None else getattr(parent, "p_max", None)
        if lo is None or hi is None:
            raise CliError("--v-min/--v-max: the run has no window to inherit; give both")
        if not (lo < hi and args.fz_min < args.fz_max):
            raise CliError(f"the curve's window needs v-min < v-max and fz-min < fz-max, got "
                           f"V in [{lo:g}, {hi:g}], Fz in [{args.fz_min:g}, {args.fz_max:g}]")
        a, b = args.pair
        bounds = {"V": (lo, hi), "Fz": (args.fz_min, args.fz_max)}
        if a not in bounds or b not in bounds:
            raise CliError(f"--in {a},{b}: the command line continues curves in V,Fz (other "
                           f"pairs from Python: continuation(point, (a, b)))")
        wa, wb = bounds[a], bounds[b]
        changes["window"] = Window(wa[0], wa[1], wb[0], wb[1])
        settings = ContinuationSettings(**changes)
        result = continuation(start, (a, b), settings=settings, direction="both",
                              progress=progress_enabled(args))
    else:
        settings = ContinuationSettings(**changes) if changes else None
        result = continuation(start, settings=settings, progress=progress_enabled(args))
    new = Run(path=Path(args.out or "continued") / OUT_NPZ, result=result,
              points=labelled_points(result))
    saved = ""
    if args.out is not None:
        # an interrupted run goes beside a complete one (run.partial.npz), never over it
        out, part = Path(args.out), was_interrupted(result)
        out.mkdir(parents=True, exist_ok=True)
        target = result_file(out, OUT_NPZ, part)
        result.save(str(target))
        write_json(result_file(out, OUT_JSON, part), {"from": {"run": str(run.path), "label": args.label,
                                             "type": lp.type},
                                    "status": str(result.status), "message": result.message,
                                    "special_points": new.table()})
        result.to_csv(str(result_file(out, OUT_CSV, part)))
        saved = str(target)
    try:
        finish(result, finished=f"{len(result)} point(s) from label {args.label}", saved=saved)
    except Incomplete:
        if not args.json:
            print(f"INCOMPLETE - {type(result).__name__} from label {args.label} "
                  f"({lp.type}): {result.message}")
        raise
    write_csv_output(args, result)
    if args.json:
        print_json(new.table())
        return 0
    print(f"{type(result).__name__} from label {args.label} ({lp.type} of run "
          f"{run.name!r}): {len(result)} points; {result.message}")
    for r in new.table():
        where = f"V = {r['v']:.4f} m/s" if math.isfinite(r["v"]) else ""
        if math.isfinite(r.get("fz", math.nan)):
            where += f", Fz = {r['fz']:.6g} N"
        print(f"  {r['label']:3d} {r['type']:4} {where}")
    if saved:
        print(f"saved to {saved}")
    return 0


# ---------------------------------------------------------------------------- plot
def _register_plot(sub) -> None:
    p = sub.add_parser(
        "plot", help="overlay saved runs",
        description="Overlay saved runs in the paper's conventions (stable solid, unstable "
                    "dashed; Hopf points red, torus points black, folds green), one colour per "
                    "run and a legend naming what differs between them (parameters, model, "
                    "Fz); the title states what they share. A single run is drawn in the "
                    "paper's green/red with its stable parts labelled by shimmy type and the "
                    "multistable V intervals shaded.")
    p.add_argument("run_paths", metavar="RUN", nargs="+", help="run directories or .npz files")
    p.add_argument("--y", choices=_Y, default="psi",
                   help="maximum of psi [deg], delta~, beta~, lambda [mm], or the period [s] "
                        "(one-parameter runs; default psi)")
    p.add_argument("--x", choices=("V", "Fz"), default="V",
                   help="the runs' continuation parameter (default V)")
    p.add_argument("--log-x", action="store_true", help="logarithmic x axis")
    p.add_argument("--out", metavar="FILE",
                   help="the figure (png, pdf, svg, ...; default runs.png unless --html is "
                        "given)")
    p.add_argument("--html", metavar="FILE",
                   help="also (or only) a self-contained interactive page: hover shows V, the "
                        "period, the largest multiplier and the type; click a run in the "
                        "legend to hide it (needs plotly: pip install "
                        "'mlg-shimmy[interactive]')")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy plot", lambda: _plot(a), a))


def _plot(args: argparse.Namespace) -> int:
    from analyses.plotting import plot_runs, save_figure
    from analyses.runs import load_run

    out = args.out if args.out is not None or args.html is not None else "runs.png"
    target = check_output_file("--out", out) if out is not None else None
    page = check_output_file("--html", args.html, (".html", ".htm")) if args.html else None
    if page is not None:
        from analyses.interactive import _plotly
        _plotly()                       # plotly missing: say so before any work
    runs = [load_run(r) for r in args.run_paths]
    if target is not None:
        ax = plot_runs(runs, args.y, args.x, log_x=args.log_x)
        save_figure(ax.figure, target)
        print(f"{len(runs)} run(s) plotted to {target}")
    if page is not None:
        from analyses.interactive import runs_html
        runs_html(runs, page, args.y, args.x, log_x=args.log_x)
        print(f"interactive page of {len(runs)} run(s): {page}")
    return 0
