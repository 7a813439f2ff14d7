"""``mlg-shimmy simulate``: a time simulation with initial offsets and impulses."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from reduced_model.errors import ConvergenceError
from reduced_model.simulate import INIT_UNITS, MEMORY_LIMIT, memory_estimate
from gear.timeseries import WINDOW_MIN_DURATION, parse_impulse

from .._common import (
    CliError,
    Incomplete,
    add_geometry_options,
    add_operating_point,
    add_out_option,
    add_plot_option,
    add_progress_option,
    check_envelope,
    check_outputs,
    finish,
    parameters_from_args,
    positive_float,
    print_json,
    progress_enabled,
    result_file,
    run_guarded,
    was_interrupted,
    write_json,
)
from ..backends import add_model_options, model_from_args

#: Files written into --out DIR.
OUT_NPZ, OUT_JSON = "simulation.npz", "simulation.json"


def register(sub: "argparse._SubParsersAction") -> None:
    units = ", ".join(f"{n} [{u}]" for n, u in INIT_UNITS.items())
    p = sub.add_parser(
        "simulate", help="time simulation from straight rolling plus a perturbation",
        description="Integrate the gear at (V, Fz) from straight rolling plus offsets and "
                    "report steady-state amplitudes, dominant frequencies and the shimmy type "
                    "over the last part of the run (the last 20 %, at least "
                    f"{WINDOW_MIN_DURATION:g} s, after the last impulse).")
    add_geometry_options(p)
    add_operating_point(p)
    p.add_argument("--t-end", type=positive_float("--t-end", "s"), required=True,
                   help=f"duration of the run [s] (at least {WINDOW_MIN_DURATION:g} s, and "
                        f"{WINDOW_MIN_DURATION:g} s beyond the last impulse)")
    p.add_argument("--init", action="append", default=[], metavar="NAME=VALUE",
                   help=f"offset from straight rolling (repeatable, each name once): {units}; "
                        "default psi=1")
    p.add_argument("--impulse", action="append", default=[], metavar="DOF:T:KNMS[:DUR]",
                   help="angular impulse KNMS [kN m s] on DOF (psi, delta, beta) starting at "
                        "T [s], spread over DUR [s] (default 0.05, at least 1e-6); repeatable")
    add_out_option(p, f"{OUT_NPZ} (the run) and {OUT_JSON} (its summary and status)")
    add_plot_option(p, "write a Fig. 7-style plot")
    p.add_argument("--max-memory", type=positive_float("--max-memory", "GB"),
                   default=MEMORY_LIMIT / 1e9,
                   help=f"refuse runs whose samples need more memory [GB] (default "
                        f"{MEMORY_LIMIT / 1e9:g}; 1000 samples per s of simulated time)")
    add_progress_option(p)
    add_model_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy simulate", lambda: _run(a), a))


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
        if name in out:
            raise CliError(f"--init {item!r}: {name} is given twice; give each offset once")
        try:
            out[name] = float(value)
        except ValueError:
            raise CliError(f"--init {item!r}: {value!r} is not a number "
                           f"[{INIT_UNITS[name]}]") from None
    return out


def _check(args: argparse.Namespace, impulses: list) -> None:
    """Everything that can be refused before the run."""
    check_envelope("--v", v=args.v)
    check_envelope("--fz", fz=args.fz)
    if args.t_end < WINDOW_MIN_DURATION:
        raise CliError(f"--t-end {args.t_end:g} s is shorter than the analysis window of "
                       f"{WINDOW_MIN_DURATION:g} s; give at least {WINDOW_MIN_DURATION:g} s")
    for imp in impulses:
        if imp.t >= args.t_end:
            raise CliError(f"--impulse {imp.dof}:{imp.t:g}: starts at or after --t-end "
                           f"{args.t_end:g} s")
    if impulses:
        last = max(i.t_end for i in impulses)
        if args.t_end - last < WINDOW_MIN_DURATION:
            raise CliError(f"--t-end {args.t_end:g} s leaves {max(args.t_end - last, 0):g} s "
                           f"after the last impulse (it ends at {last:g} s), less than the "
                           f"analysis window of {WINDOW_MIN_DURATION:g} s; give --t-end of at "
                           f"least {last + WINDOW_MIN_DURATION:g} s")
    need = memory_estimate(args.t_end)
    if need > args.max_memory * 1e9:
        raise CliError(f"--t-end {args.t_end:g} s needs about {need / 1e9:.3g} GB for its "
                       f"samples, above --max-memory {args.max_memory:g} GB; shorten the run "
                       "or raise --max-memory")
    check_outputs(args, (OUT_NPZ, OUT_JSON))


def _run(args: argparse.Namespace) -> int:
    params = parameters_from_args(args)
    init = _parse_init(args.init)
    impulses = []
    for s in args.impulse:
        try:
            impulses.append(parse_impulse(s))
        except Exception as exc:  # ParameterError with the format
            raise CliError(str(exc)) from None
    _check(args, impulses)
    progress = progress_enabled(args)
    need = memory_estimate(args.t_end)
    if progress and need > 5e7:
        sys.stderr.write(f"simulate: {need / 128:.3g} samples, about {need / 1e6:.0f} MB\n")
    out = Path(args.out) if args.out else None
    try:
        res = model_from_args(args).simulate(params, args.v, args.fz, args.t_end, init,
                                               impulses, progress)
    except ConvergenceError as exc:
        saved = _save(out, exc.partial, {}) if exc.partial is not None else ""
        raise Incomplete(f"the integration failed: {exc}"
                         + (f"; partial run saved to {saved}" if saved else "")) from None
    complete = res.status == "completed" and not was_interrupted(res)
    saved = _save(out, res, None if complete else {})
    reached = float(res.t[-1]) if res.t.size else 0.0
    finish(res, finished=f"integrated t = 0..{reached:g} s of {args.t_end:g} s",
           saved=saved)
    summary = res.summary()
    if out is not None:
        write_json(result_file(out, OUT_JSON, False), {"status": str(res.status),
                                                       "message": res.message, **summary})
    if args.plot:
        from analyses.plotting import plot_time_series, save_figure
        windows = [(max(0.0, i.t - 5.0), i.t) for i in impulses]
        if impulses:
            windows.append((max(0.0, args.t_end - 5.0), args.t_end))
        save_figure(plot_time_series(res, windows=windows), args.plot)
    if args.json:
        print_json({"status": str(res.status), **summary})
        return 0
    print(f"{res.model} model, mu = {params.mu:g} deg, V = {args.v:g} m/s, Fz = {args.fz:g} N, "
          f"t = 0..{args.t_end:g} s ({res.stats.status}, {res.stats.wall_time_s:.2f} s wall)")
    print(f"  analysis window        {summary['t_start']:.2f} .. {summary['t_end']:.2f} s")
    print(f"  shimmy type            {summary['dominant_dof']}")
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


def _save(out: Path | None, res, summary: dict | None = None) -> str:
    """Save the run into ``out`` (if given). An interrupted run is saved beside a complete one
    (simulation.partial.npz, with a JSON of its status only, ``summary`` = {}), never over
    it."""
    if out is None:
        return ""
    part = res.status == "interrupted" or was_interrupted(res)
    target = result_file(out, OUT_NPZ, part)
    res.save(str(target))
    if summary is not None:
        write_json(result_file(out, OUT_JSON, part),
                   {"status": str(res.status), "message": res.message, **summary})
    return str(target)
