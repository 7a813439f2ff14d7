"""``mlg-shimmy linear``: straight rolling and the eigenvalues of its linearisation."""

from __future__ import annotations

import argparse

from .._common import (
    add_geometry_options,
    add_operating_point,
    check_envelope,
    finish,
    parameters_from_args,
    print_json,
    run_guarded,
)
from ..backends import add_model_options, model_from_args


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser(
        "linear", help="straight-rolling equilibrium and eigenvalues at one (V, Fz)",
        description="Solve for straight rolling at (V, Fz) and list the eigenvalues of the "
                    "linearisation with growth rate [1/s], frequency [Hz] and dominant DoF, "
                    "sorted by decreasing real part.")
    add_geometry_options(p)
    add_operating_point(p)
    add_model_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy linear", lambda: _run(a), a))


def _run(args: argparse.Namespace) -> int:
    check_envelope("--v", v=args.v)
    check_envelope("--fz", fz=args.fz)
    params = parameters_from_args(args)
    la = model_from_args(args).linear(params, args.v, args.fz)
    finish(la, finished="nothing (the eigenvalues were not finished)")
    d = la.to_dict()
    if args.json:
        print_json(d)
        return 0
    print(f"straight rolling at V = {args.v:g} m/s, Fz = {args.fz:g} N, mu = {params.mu:g} deg"
          f" ({'stable' if d['stable'] else 'UNSTABLE'})")
    names = ("psi [rad]", "delta [rad]", "beta [rad]", "psi' [rad/s]", "delta' [rad/s]",
             "beta' [rad/s]", "lambda [m]")
    for n, v in zip(names, d["equilibrium"]):
        print(f"  {n:15s} {v: .6e}")
    print(f"  {'Re [1/s]':>12s} {'Im [1/s]':>12s} {'f [Hz]':>9s} {'zeta':>9s}  dominant")
    for e in d["eigenvalues"]:
        print(f"  {e['re']:12.5f} {e['im']:12.5f} {e['freq_hz']:9.4f} {e['damping_ratio']:9.5f}"
              f"  {e['dominant_dof']}")
    return 0
