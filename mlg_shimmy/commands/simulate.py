"""``mlg-shimmy simulate``: a time simulation with initial offsets and impulses."""

from __future__ import annotations

import argparse

from reduced_model.simulate import INIT_UNITS
from reduced_model.timeseries import parse_impulse

from .._common import (CliError, add_geometry_options, add_operating_point,
                       parameters_from_args, print_json, positive_float, run_guarded)
from ..backends import add_model_options, backend_from_args


def register(sub: "argparse._SubParsersAction") -> None:
    units = ", ".join(f"{n} [{u}]" for n, u in INIT_UNITS.items())
    p = sub.add_parser(
        "simulate", help="time simulation from straight rolling plus a perturbation",
        description="Integrate the gear at (V, Fz) from straight rolling plus offsets and "
                    "report steady-state amplitudes, dominant frequencies and the shimmy type "
                    "over the last part of the run.")
    add_geometry_options(p)
    add_operating_point(p)
    p.add_argument("--t-end", type=positive_float("--t-end", "s"), required=True,
                   help="duration of the run [s]")
    p.add_argument("--init", action="append", default=[], metavar="NAME=VALUE",
                   help=f"offset from straight rolling (repeatable): {units}; default psi=1")
    p.add_argument("--impulse", action="append", default=[], metavar="DOF:T:KNMS[:DUR]",
                   help="angular impulse KNMS [kN m s] on DOF (psi, delta, beta) starting at "
                        "T [s], spread over DUR [s] (default 0.05); repeatable")
    p.add_argument("--out", metavar="FILE", help="save the run (.npz)")
    p.add_argument("--plot", metavar="PNG", help="write a Fig. 7-style plot")
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    add_model_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy simulate", lambda: _run(a)))


def _parse_init(items: list[str]) -> dict[str, float] | None:
    if not items:
        return None
    out: dict[str, float] = {}
    for item in items:
        if "=" not in item:
            raise CliError(f"--init {item!r}: expected NAME=VALUE, e.g. psi=5")
        name, value = item.split("=", 1)
        name = name.strip()
        if name not in INIT_UNITS:
            raise CliError(f"--init {item!r}: NAME must be one of {', '.join(INIT_UNITS)}")
        try:
            out[name] = out.get(name, 0.0) + float(value)
        except ValueError:
            raise CliError(f"--init {item!r}: {value!r} is not a number "
                           f"[{INIT_UNITS[name]}]") from None
    return out


def _run(args: argparse.Namespace) -> int:
    params = parameters_from_args(args)
    init = _parse_init(args.init)
    try:
        impulses = [parse_impulse(s) for s in args.impulse]
    except Exception as exc:  # ParameterError with the format
        raise CliError(str(exc)) from None
    for imp in impulses:
        if imp.t >= args.t_end:
            raise CliError(f"--impulse {imp.dof}:{imp.t:g}: starts after --t-end {args.t_end:g} s")
    res = backend_from_args(args).simulate(params, args.v, args.fz, args.t_end, init, impulses,
                                           args.progress)
    if args.out:
        res.save(args.out)
    if args.plot:
        from reduced_model.plotting import plot_time_series, save_figure
        windows = [(max(0.0, i.t - 5.0), i.t) for i in impulses]
        if impulses:
            windows.append((max(0.0, args.t_end - 5.0), args.t_end))
        save_figure(plot_time_series(res, windows=windows), args.plot)
    summary = res.summary()
    if args.json:
        print_json(summary)
        return 0
    print(f"{res.model} model, mu = {params.mu:g} deg, V = {args.v:g} m/s, Fz = {args.fz:g} N, "
          f"t = 0..{args.t_end:g} s ({res.stats.status}, {res.stats.wall_time_s:.2f} s wall)")
    print(f"  analysis window        {summary['t_start']:.2f} .. {summary['t_end']:.2f} s")
    print(f"  shimmy type            {summary['shimmy_type']}")
    print(f"  psi amplitude          {summary['psi_amplitude_deg']:.4f} deg")
    print(f"  delta~ amplitude       {summary['delta_tilde_amplitude_mm']:.4f} mm")
    print(f"  beta~ amplitude        {summary['beta_tilde_amplitude_mm']:.4f} mm")
    print(f"  lambda amplitude       {summary['lambda_amplitude_mm']:.4f} mm")
    fr = summary["dominant_freq_hz"]
    print(f"  dominant frequencies   psi {fr['psi']:.3f}, delta {fr['delta']:.3f}, "
          f"beta {fr['beta']:.3f}, lambda {fr['lambda']:.3f} Hz")
    if not summary["settled"]:
        print(f"  note: not settled (amplitude trend {summary['amplitude_trend']:.3f}); "
              "run longer for a steady state")
    return 0
