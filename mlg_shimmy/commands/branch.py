"""``mlg-shimmy branch``: all branches of periodic orbits in V (Figs. 9 and 13)."""

from __future__ import annotations

import argparse

from .._common import (CliError, add_geometry_options, add_v_window, check_v_window,
                       nonneg_float, parameters_from_args, print_json, run_guarded)


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser(
        "branch", help="branches of periodic orbits (shimmy) in V at one Fz",
        description="Continue periodic orbits in V from every Hopf point of straight rolling, "
                    "and from orbits found by simulation (isolas); report the special points "
                    "(H, LPC, TR, PD, BP) and the V intervals of stable shimmy of each type.")
    add_geometry_options(p)
    p.add_argument("--fz", type=nonneg_float("--fz", "N"), required=True,
                   help="vertical force Fz [N] (>= 0)")
    add_v_window(p)
    p.add_argument("--ntst", type=int, default=40, help="collocation mesh intervals (default 40)")
    p.add_argument("--ncol", type=int, default=4,
                   help="collocation points per interval (default 4)")
    p.add_argument("--no-isolas", action="store_true",
                   help="skip the search for isolas by simulation")
    p.add_argument("--out", metavar="FILE", help="save the diagram (.npz)")
    p.add_argument("--plot", metavar="PNG", help="plot max psi and max delta~ against V")
    p.add_argument("--progress", action="store_true", help="show progress bars")
    p.add_argument("--json", action="store_true",
                   help="print a JSON list of branches with special_points and stable_intervals")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy branch", lambda: _run(a)))


def _run(args: argparse.Namespace) -> int:
    from reduced_model.bifurcation import bifurcation_diagram

    check_v_window(args)
    if args.ntst < 4 or not 2 <= args.ncol <= 7:
        raise CliError(f"--ntst {args.ntst} must be >= 4 and --ncol {args.ncol} in [2, 7]")
    params = parameters_from_args(args)
    d = bifurcation_diagram(params, args.fz, args.v_min, args.v_max, ntst=args.ntst,
                            ncol=args.ncol, isolas=not args.no_isolas, progress=args.progress)
    if args.out:
        d.save(args.out)
    if args.plot:
        from reduced_model.plotting import plot_bifurcation_panels, save_figure
        save_figure(plot_bifurcation_panels([d], ("psi", "delta")), args.plot)
    if args.json:
        print_json(d.summary())
        return 0
    print(f"periodic orbits in V, mu = {params.mu:g} deg, Fz = {args.fz:g} N:")
    for b in d.summary():
        print(f"- branch from {b['origin']} ({b['n_points']} points; {b['message']})")
        for s in b["special_points"]:
            print(f"    {s['type']:4s} V = {s['v']:10.4f} m/s  T = {s['period']:.5f} s  "
                  f"{s['dominant_dof']}")
        for a, bb, dof in b["stable_intervals"]:
            print(f"    stable {dof}-shimmy for V in ({a:.4f}, {bb:.4f})")
    for note in d.notes:
        print(f"  note: {note}")
    return 0
