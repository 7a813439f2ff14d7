"""``mlg-shimmy branch``: all branches of periodic orbits in V (Figs. 9 and 13)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .._common import (
    Incomplete,
    add_csv_option,
    add_fz,
    add_geometry_options,
    add_max_steps_option,
    add_mesh_options,
    add_out_option,
    add_plot_option,
    add_progress_option,
    add_v_window,
    check_envelope,
    check_outputs,
    check_v_window,
    finish,
    parameters_from_args,
    print_json,
    progress_enabled,
    result_file,
    run_guarded,
    unresolved_exit,
    was_interrupted,
    write_csv_output,
    write_json,
)
from ..backends import add_model_options, model_from_args

#: Files written into --out DIR.
OUT_NPZ, OUT_JSON = "branches.npz", "branches.json"


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser(
        "branch", help="branches of periodic orbits (shimmy) in V at one Fz",
        description="Continue periodic orbits in V from every Hopf point of straight rolling, "
                    "and from orbits found by simulation (isolas); report the special points "
                    "(H, LPC, TR, PD, BP) and the V intervals of stable shimmy of each type.")
    add_geometry_options(p)
    add_fz(p)
    add_v_window(p)
    add_mesh_options(p)
    add_max_steps_option(p)
    p.add_argument("--no-isolas", action="store_true",
                   help="skip the search for isolas by simulation")
    add_out_option(p, f"{OUT_NPZ} (the diagram, with its status) and {OUT_JSON} (its summary); "
                      "an interrupted run writes branches.partial.npz/.json instead")
    add_plot_option(p, "plot max psi and max delta~ against V")
    add_model_options(p)
    add_progress_option(p)
    add_csv_option(p, "every orbit of every branch (columns branch, origin, V, period, "
                      "maxima and amplitudes, stability)")
    p.add_argument("--json", action="store_true",
                   help="print a JSON object: status, message, hopf, straight_rolling, branches "
                        "(with special_points and stable_intervals), unresolved, notes")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy branch", lambda: _run(a), a))


def _run(args: argparse.Namespace) -> int:
    check_v_window(args)
    check_envelope("--fz", fz=args.fz)
    check_outputs(args, (OUT_NPZ, OUT_JSON))
    params = parameters_from_args(args)
    from analyses.bifurcation import bifurcation_diagram

    d = bifurcation_diagram(params, args.fz, args.v_min, args.v_max, ntst=args.ntst,
                            ncol=args.ncol, isolas=not args.no_isolas,
                            max_steps=args.max_steps, progress=progress_enabled(args),
                            model=model_from_args(args))
    saved = ""
    if args.out:
        # an interrupted diagram goes beside a complete one (branches.partial.npz), never over
        out, part = Path(args.out), was_interrupted(d)
        target = result_file(out, OUT_NPZ, part)
        d.save(str(target))
        write_json(result_file(out, OUT_JSON, part), d.to_json())
        saved = str(target)
    n_pts = sum(len(b.param) for b in d.branches)
    try:
        finish(d, finished=f"{len(d.branches)} branch(es) of periodic orbits ({n_pts} "
                           "points)", saved=saved)
    except Incomplete:
        if not args.json:
            _print(d, params, args, "INCOMPLETE (partial branches, no verdict) - ")
        raise
    write_csv_output(args, d)
    if args.plot:
        from analyses.plotting import plot_bifurcation_panels, save_figure
        save_figure(plot_bifurcation_panels([d], ("psi", "delta")), args.plot)
    if args.json:
        print_json(d.to_json())
    else:
        _print(d, params, args)
    return unresolved_exit("mlg-shimmy branch", d.unresolved_lines(),
                           "open item(s) (unresolved probes, open branch ends)"
                           if d.open_ends else "unresolved probe(s)")


def _print(d, params, args: argparse.Namespace, head: str = "") -> None:
    print(f"{head}periodic orbits in V, mu = {params.mu:g} deg, Fz = {args.fz:g} N:")
    for b in d.summary():
        print(f"- branch from {b['origin']} ({b['n_points']} points; {b['message']})")
        for s in b["special_points"]:
            print(f"    {s['type']:4s} V = {s['v']:10.4f} m/s  T = {s['period']:.5f} s  "
                  f"{s['dominant_dof']}")
        if head:        # an incomplete diagram states no stability intervals
            continue
        if b["status"] != "completed":
            print("    (branch incomplete: the intervals below cover its computed part only)")
        for a, bb, dof in b["stable_intervals"]:
            print(f"    stable {dof}-shimmy for V in ({a:.4f}, {bb:.4f})")
    if not d.branches:
        print("- no branch of periodic orbits" + (" found" if args.no_isolas is False else
                                                  " from a Hopf point (isolas not searched)"))
    if not head:        # no verdict of any kind from an incomplete diagram
        print("straight rolling:")
        for line in d.hopf.rolling_lines():
            print(f"  {line}")
    for line in d.unresolved_lines():
        print(f"  unresolved: {line}")
    for note in d.notes:
        print(f"  note: {note}")
