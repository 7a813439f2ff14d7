"""``mlg-shimmy diagram`` and ``mlg-shimmy atlas``: two-parameter diagrams in (V, Fz)."""

from __future__ import annotations

import argparse
from pathlib import Path

from reduced_model.parameters import V_MIN_DEFAULT

from .._common import (CliError, add_geometry_options, finite_float, nonneg_float,
                       parameters_from_args, print_json, positive_float, run_guarded)


def _window_options(p: argparse.ArgumentParser, slices: int = 24) -> None:
    p.add_argument("--v-min", type=positive_float("--v-min", "m/s"), default=V_MIN_DEFAULT,
                   help=f"lower end of V [m/s] (default {V_MIN_DEFAULT})")
    p.add_argument("--v-max", type=positive_float("--v-max", "m/s"), default=350.0,
                   help="upper end of V [m/s] (default 350)")
    p.add_argument("--fz-min", type=nonneg_float("--fz-min", "N"), default=0.0,
                   help="lower end of Fz [N] (default 0)")
    p.add_argument("--fz-max", type=positive_float("--fz-max", "N"), default=1e6,
                   help="upper end of Fz [N] (default 1e6)")
    p.add_argument("--slices", type=int, default=slices,
                   help=f"one-parameter slices in Fz behind the regions (default {slices})")
    p.add_argument("--ntst", type=int, default=20, help="collocation intervals (default 20)")


def _kwargs(args: argparse.Namespace) -> dict:
    if args.v_min >= args.v_max or args.fz_min >= args.fz_max:
        raise CliError("the window needs --v-min < --v-max and --fz-min < --fz-max")
    if args.slices < 2 or args.ntst < 4:
        raise CliError(f"--slices {args.slices} must be >= 2 and --ntst {args.ntst} >= 4")
    return dict(v_min=args.v_min, v_max=args.v_max, fz_min=args.fz_min, fz_max=args.fz_max,
                n_slices=args.slices, ntst=args.ntst)


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser(
        "diagram", help="two-parameter (V, Fz) diagram for one mu (Figs. 10-12)",
        description="Hopf, fold-of-cycles and torus curves in the (V, Fz) plane with their "
                    "codimension-two points, and the regions of stable psi-, delta- and "
                    "beta-shimmy from a family of one-parameter slices.")
    add_geometry_options(p)
    _window_options(p)
    p.add_argument("--workers", type=int, default=2, help="processes for the slices (default 2)")
    p.add_argument("--out", metavar="DIR", help="save the diagram as DIR/mu_<mu>.npz")
    p.add_argument("--plot", metavar="PNG", help="plot curves and regions (and the Hopf "
                                                  "frequency panel)")
    p.add_argument("--progress", action="store_true", help="show progress bars")
    p.add_argument("--json", action="store_true",
                   help="print curves and codim2_points as JSON")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy diagram", lambda: _run_diagram(a)))

    q = sub.add_parser(
        "atlas", help="diagrams for a list of mu (all panels of Figs. 11 and 12)",
        description="Two-parameter diagrams for several side-stay angles, in parallel (local "
                    "processes or a Dask cluster). Finished panels are saved as they complete "
                    "and a rerun skips them.")
    q.add_argument("--mu-list", default="0,7,20,22,24,40,60,90",
                   help="comma-separated side-stay angles [deg] (default: the paper's)")
    q.add_argument("--rho", type=finite_float("--rho", "deg", -80, 80), default=None,
                   help="attachment-point inclination rho [deg] (default 0)")
    q.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="override a Table 1 field (units as in Parameters); repeatable")
    q.add_argument("--params", metavar="FILE", default=None, help="JSON parameter file")
    _window_options(q, slices=16)
    q.add_argument("--out", metavar="DIR", required=True, help="directory of the panels")
    q.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="Dask scheduler address (needs dask.distributed)")
    q.add_argument("--workers", type=int, default=2,
                   help="local processes when no scheduler is given (default 2)")
    q.add_argument("--progress", action="store_true", help="show a progress bar")
    q.add_argument("--json", action="store_true", help="print a summary per panel as JSON")
    q.set_defaults(run=lambda a: run_guarded("mlg-shimmy atlas", lambda: _run_atlas(a)))


def _run_diagram(args: argparse.Namespace) -> int:
    from reduced_model.diagram2d import two_parameter_diagram

    params = parameters_from_args(args)
    d = two_parameter_diagram(params, workers=max(1, args.workers), progress=args.progress,
                              **_kwargs(args))
    if args.out:
        from reduced_model.atlas import panel_path
        d.save(str(panel_path(args.out, params.mu)))
    if args.plot:
        import matplotlib.pyplot as plt

        from reduced_model.plotting import save_figure
        from reduced_model.plotting2d import plot_diagram2d, plot_hopf_frequency
        fig, axes = plt.subplots(1, 2, figsize=(15, 6))
        plot_diagram2d(d, axes[0])
        plot_hopf_frequency(d, axes[1])
        fig.tight_layout()
        save_figure(fig, args.plot)
    if args.json:
        print_json(d.to_json())
        return 0
    print(f"(V, Fz) diagram, mu = {params.mu:g} deg: {len(d.hopf_curves)} Hopf, "
          f"{len(d.lpc_curves)} LPC and {len(d.tr_curves)} TR curves; "
          f"{d.timings.get('total', 0):.1f} s")
    for pt in d.codim2:
        print(f"  {pt.type:2s} at V = {pt.a:8.3f} m/s, Fz = {pt.b:10.1f} N")
    print(f"  region boundaries: largest distance to a curve {d.max_boundary_distance():.3g} "
          "(window units)")
    for n in d.notes[:20]:
        print(f"  note: {n}")
    return 0


def _run_atlas(args: argparse.Namespace) -> int:
    from reduced_model.atlas import atlas
    from reduced_model.plotting import save_figure
    from reduced_model.plotting2d import plot_atlas

    try:
        mus = [float(m) for m in args.mu_list.split(",") if m.strip()]
    except ValueError:
        raise CliError(f"--mu-list {args.mu_list!r}: expected comma-separated numbers [deg]")
    for m in mus:
        if not -90 <= m <= 90:
            raise CliError(f"--mu-list: {m:g} deg is outside [-90, 90] deg")
    args.mu = None
    base = parameters_from_args(args)
    diags = atlas(mus, args.out, base=base, scheduler=args.scheduler,
                  workers=max(1, args.workers), progress=args.progress, **_kwargs(args))
    out = Path(args.out)
    save_figure(plot_atlas(diags, "frequency"), out / "fig11_hopf_frequency.png")
    save_figure(plot_atlas(diags, "regions"), out / "fig12_regions.png")
    summary = [{"mu": d.params.mu, "hopf_curves": len(d.hopf_curves),
                "lpc_curves": len(d.lpc_curves), "tr_curves": len(d.tr_curves),
                "codim2_points": [{"type": p.type, "v": p.a, "fz": p.b} for p in d.codim2],
                "seconds": d.timings.get("total")} for d in diags]
    if args.json:
        print_json(summary)
        return 0
    for s in summary:
        print(f"mu = {s['mu']:5g} deg: {s['hopf_curves']} Hopf, {s['lpc_curves']} LPC, "
              f"{s['tr_curves']} TR curves, {len(s['codim2_points'])} codim-2 points")
    print(f"wrote {out / 'fig11_hopf_frequency.png'} and {out / 'fig12_regions.png'}")
    return 0
