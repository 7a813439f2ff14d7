"""``mlg-shimmy hopf``: Hopf points of straight rolling in V."""

from __future__ import annotations

import argparse

from .._common import (
    add_csv_option,
    add_fz,
    add_geometry_options,
    add_progress_option,
    add_v_window,
    check_envelope,
    check_outputs,
    check_v_window,
    finish,
    parameters_from_args,
    print_json,
    progress_enabled,
    run_guarded,
    write_csv_output,
)
from ..backends import add_model_options, model_from_args


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser(
        "hopf", help="Hopf points of straight rolling in V at one Fz",
        description="Continue straight rolling in V and locate every Hopf point: velocity "
                    "[m/s], frequency [Hz], first Lyapunov coefficient (< 0: supercritical) and "
                    "the DoF that dominates the critical mode.")
    add_geometry_options(p)
    add_fz(p)
    add_v_window(p)
    add_model_options(p)
    add_progress_option(p)
    add_csv_option(p, "straight rolling along V (states, unstable count; H rows marked)")
    p.add_argument("--json", action="store_true",
                   help='print a JSON object: "mu" [deg], "Fz" [N], "status", "message", '
                        '"hopf" (a list of {"v" [m/s], "freq_hz", "lyapunov", "dominant_dof", '
                        '"mode_family", "criticality" (and its old name "kind", kept for one '
                        'release)}) and "straight_rolling" ({"v_min", "v_max" '
                        '(the V reached), "intervals": its stable and unstable intervals of V, '
                        'with the unstable modes})')
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy hopf", lambda: _run(a), a))


def _run(args: argparse.Namespace) -> int:
    check_v_window(args)
    check_envelope("--fz", fz=args.fz)
    check_outputs(args)
    params = parameters_from_args(args)
    from analyses.bifurcation import hopf_points

    model = model_from_args(args)
    scan = hopf_points(params, args.fz, args.v_min, args.v_max,
                       progress=progress_enabled(args), model=model)
    records = scan.summary()          # one record per HopfPoint, the same keys for both models
    finish(scan, finished=f"straight rolling in V up to the point reached, "
                          f"{len(records)} Hopf point(s) so far")
    write_csv_output(args, scan)
    if args.json:
        print_json(scan.to_json())
        return 0
    print("  (dominant: DoF with the largest energy share of the critical mode; family: the "
          "uncoupled DoF it descends from as Fz -> 0)")
    print(f"Hopf points of straight rolling ({model.name} model), mu = {params.mu:g} deg, "
          f"Fz = {args.fz:g} N, V in [{args.v_min:g}, {args.v_max:g}] m/s:")
    if not records:
        print("  none in the window (the stability of straight rolling is stated below)")
    for r in records:
        l1 = r.get("lyapunov")
        l1s = f"{l1: .3e}" if isinstance(l1, float) else "      n/a"
        print(f"  V = {r['v']:10.4f} m/s  f = {r['freq_hz']:8.4f} Hz  l1 = {l1s}  "
              f"{r.get('criticality', ''):13s} {r['dominant_dof']:6s} (family {r.get('mode_family') or 'unknown'})")
    print("straight rolling:")
    for line in scan.rolling_lines():
        print(f"  {line}")
    return 0
