"""``mlg-shimmy freeplay``: the torsion link's freeplay study (docs/freeplay.md)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .._common import (
    CliError,
    add_fz,
    add_geometry_options,
    add_max_steps_option,
    add_mesh_options,
    add_out_option,
    add_plot_option,
    add_v_window,
    check_envelope,
    check_output_file,
    check_outputs,
    check_v_window,
    finish,
    parameters_from_args,
    positive_float,
    print_json,
    run_guarded,
    write_json,
)
from ..backends import add_model_options

#: Files written into --out DIR.
OUT_NPZ, OUT_JSON = "freeplay.npz", "freeplay.json"


def _d_list(text: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(x) for x in text.replace(" ", "").split(",") if x)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of "
                                         "numbers [deg]") from None
    if not vals or not all(math.isfinite(v) and v > 0 for v in vals):
        raise argparse.ArgumentTypeError(f"{text}: every freeplay d must be > 0 deg")
    return vals


def _fz_window(text: str) -> tuple[float, float]:
    try:
        vals = tuple(float(x) for x in text.replace(" ", "").split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not FZMIN,FZMAX [N]") from None
    if len(vals) != 2 or not all(math.isfinite(v) for v in vals) or not 0 <= vals[0] < vals[1]:
        raise argparse.ArgumentTypeError(f"{text}: give FZMIN,FZMAX [N] with 0 <= FZMIN < FZMAX")
    return vals


def register(sub: "argparse._SubParsersAction") -> None:
    from analyses.freeplay_study import NTST_FREEPLAY, SMOOTHING_DEFAULT

    p = sub.add_parser(
        "freeplay", help="freeplay of the torsion link: shimmy below the linear critical speed",
        description="For each freeplay half-width d: the limit-cycle branch in V (from a "
                    "simulated cycle at --v-start, else from the Hopf point the smoothing "
                    "creates), its psi amplitude against V, and the speed ranges of "
                    "freeplay-induced shimmy (stable cycles below the linear gear's first "
                    "Hopf point) with their ends (LPC, TR, H, ...); optionally the torsional "
                    "damping c_psi that brings the cycle at --v-start to --amplitude-bound.")
    add_geometry_options(p)
    add_fz(p)
    p.add_argument("--freeplay", type=_d_list, required=True, metavar="D[,D...]",
                   help="freeplay half-widths d [deg], comma-separated, e.g. 0.25,0.5,1")
    p.add_argument("--smoothing", type=positive_float("--smoothing", "(fraction of d)"),
                   default=SMOOTHING_DEFAULT,
                   help="smoothing eps of the stops as a fraction of d, in (0, 1] (default "
                        f"{SMOOTHING_DEFAULT:g}: eps = 0.05 deg at d = 0.5 deg); continuation "
                        "needs eps > 0")
    add_v_window(p, v_min=1.0, v_max=6.0)
    p.add_argument("--v-start", type=positive_float("--v-start", "m/s"), default=None,
                   help="speed of the simulated cycle each branch starts from [m/s] (default "
                        "2/3 of the linear critical speed)")
    p.add_argument("--amplitude-bound", type=positive_float("--amplitude-bound", "deg"),
                   default=None, help="also find the c_psi [N m s/rad] at which the cycle at "
                                      "--v-start has this psi amplitude [deg], for each d")
    p.add_argument("--curves", type=_fz_window, default=None, metavar="FZMIN,FZMAX",
                   help="also the curves in (V, Fz) of each branch's folds of cycles (LPC) and "
                        "torus points (TR), over the V window and Fz in [FZMIN, FZMAX] N, with "
                        "the cusps where two fold curves meet (must contain --fz)")
    p.add_argument("--curves-plot", metavar="FILE", default=None,
                   help="plot the (V, Fz) curves of --curves (one colour per d)")
    add_mesh_options(p, ntst=NTST_FREEPLAY, ncol=False,
                     why="; the project's default 40 misses the fold pair at low V: the "
                         "orbit has sharp corners at the stops")
    add_max_steps_option(p, default=4000)
    add_model_options(p, variants=False)
    add_out_option(p, f"{OUT_NPZ} (the study) and {OUT_JSON} (its summary)")
    add_plot_option(p, "plot psi amplitude against V for each d")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy freeplay", lambda: _run(a), a))


def _run(args: argparse.Namespace) -> int:
    from analyses.freeplay_study import freeplay_study, plot_amplitude

    check_v_window(args)
    check_envelope("--fz", fz=args.fz)
    if args.smoothing > 1.0:
        raise CliError(f"--smoothing {args.smoothing:g} must be in (0, 1] (a fraction of d)")
    if args.v_start is not None and not args.v_min <= args.v_start <= args.v_max:
        raise CliError(f"--v-start {args.v_start:g} m/s must lie in [--v-min, --v-max] = "
                       f"[{args.v_min:g}, {args.v_max:g}] m/s")
    if args.curves is not None and not args.curves[0] < args.fz < args.curves[1]:
        raise CliError(f"--curves {args.curves[0]:g},{args.curves[1]:g}: the Fz window must "
                       f"contain --fz {args.fz:g} N")
    if args.curves_plot is not None and args.curves is None:
        raise CliError("--curves-plot needs --curves FZMIN,FZMAX")
    check_outputs(args, (OUT_NPZ, OUT_JSON))
    if args.curves_plot:
        check_output_file("--curves-plot", args.curves_plot)
    params = parameters_from_args(args)
    study = freeplay_study(params, args.freeplay, Fz=args.fz, v_min=args.v_min,
                           v_max=args.v_max, v_start=args.v_start, smoothing=args.smoothing,
                           ntst=args.ntst, max_steps=args.max_steps, model=args.model,
                           mass=args.mass, gyroscopic=args.gyroscopic,
                           amplitude_bound=args.amplitude_bound, curves=args.curves)
    saved = ""
    if args.out is not None:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        study.save(str(out / OUT_NPZ))
        write_json(out / OUT_JSON, study.summary())
        saved = str(out)
    if args.plot:
        from analyses.plotting import save_figure
        save_figure(plot_amplitude(study), args.plot)
    if args.curves_plot:
        from analyses.freeplay_curves import plot_curves
        from analyses.plotting import save_figure
        save_figure(plot_curves(study.curves, [f"d = {b.d:g} deg" for b in study.branches]),
                    args.curves_plot)
    finish(study, finished=f"{len(study.branches)} branch(es)", saved=saved)
    if args.json:
        print_json(study.summary())
        return 0
    for line in study.lines():
        print(line)
    return 0
