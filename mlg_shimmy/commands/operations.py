"""``mlg-shimmy path`` and ``mlg-shimmy damper``: shimmy risk along take-off and landing runs,
and the least damping that removes stable shimmy (section 5 of the paper)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .._common import (
    CliError,
    Incomplete,
    Interrupted,
    add_fz_window,
    add_geometry_options,
    add_max_steps_option,
    add_mesh_options,
    add_csv_option,
    add_mu_list_option,
    add_out_option,
    add_plot_option,
    add_progress_option,
    add_v_window,
    check_envelope,
    check_fz_window,
    check_outputs,
    check_v_window,
    finish,
    int_option,
    mus_from_args,
    parameters_from_args,
    positive_float,
    print_json,
    progress_enabled,
    run_guarded,
    status_of,
    write_csv_output,
    write_json,
)
from ..backends import add_model_options, model_from_args

#: Files written into --out DIR.
PATH_FILES = ("risk.npz", "risk.json", "path.csv", "curves.npz")
DAMPER_FILES = ("damper.npz", "damper.json")


def _path_options(p: argparse.ArgumentParser, *, required: bool) -> None:
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--csv", metavar="FILE",
                   help="path as a CSV table of (V, Fz) rows in the order travelled; a header "
                        "names the columns with units (V_mps or 'V [km/h]' or V_kt, Fz_N or "
                        "Fz_kN), without one the columns are V [m/s], Fz [N]; every point must "
                        "lie in the operating envelope; at most 10000 rows")
    g.add_argument("--takeoff", action="store_true",
                   help="take-off run Fz = static load (1 - (V / V_R)^2) from --v-start to "
                        "--vr (needs --static-load and --vr)")
    g.add_argument("--landing", action="store_true",
                   help="landing run Fz = static load (1 - (V / V_TD)^2) from --vtd down to "
                        "--v-taxi (needs --static-load and --vtd)")
    p.add_argument("--static-load", type=positive_float("--static-load", "N"), default=None,
                   help="vertical force on the gear at rest [N] (take-off, landing)")
    p.add_argument("--vr", type=positive_float("--vr", "m/s"), default=None,
                   help="rotation (take-off) speed V_R [m/s]: the gear is unloaded there")
    p.add_argument("--vtd", type=positive_float("--vtd", "m/s"), default=None,
                   help="touchdown speed V_TD [m/s] of a landing")
    p.add_argument("--v-start", type=positive_float("--v-start", "m/s"), default=None,
                   help="speed where a take-off run starts [m/s] (default 1)")
    p.add_argument("--v-taxi", type=positive_float("--v-taxi", "m/s"), default=None,
                   help="speed where a landing run ends [m/s] (default 10)")
    p.add_argument("--interpolation", choices=("pchip", "linear"), default="pchip",
                   help="interpolation between CSV points: shape-preserving cubic (default) "
                        "or linear")


def _build_path(args: argparse.Namespace):
    from analyses.operations.paths import (
        V_START_DEFAULT,
        V_TAXI_DEFAULT,
        landing_path,
        load_path_csv,
        takeoff_path,
    )

    for opt, kind in (("static_load", "fz"), ("vr", "v"), ("vtd", "v"), ("v_start", "v"),
                      ("v_taxi", "v")):
        if getattr(args, opt) is not None:
            check_envelope(f"--{opt.replace('_', '-')}", **{kind: getattr(args, opt)})
    if args.csv:
        for opt in ("static_load", "vr", "vtd", "v_start", "v_taxi"):
            if getattr(args, opt) is not None:
                raise CliError(f"--{opt.replace('_', '-')} applies to --takeoff / --landing, "
                               "not to --csv")
        return load_path_csv(args.csv, interpolation=args.interpolation)
    if args.takeoff:
        if args.static_load is None or args.vr is None:
            raise CliError("--takeoff needs --static-load N and --vr MPS")
        if args.vtd is not None or args.v_taxi is not None:
            raise CliError("--vtd and --v-taxi apply to --landing, not to --takeoff")
        v0 = V_START_DEFAULT if args.v_start is None else args.v_start
        if v0 >= args.vr:
            raise CliError(f"--v-start {v0:g} m/s must be below --vr {args.vr:g} m/s")
        return takeoff_path(args.static_load, args.vr, v_start=v0)
    if args.landing:
        if args.static_load is None or args.vtd is None:
            raise CliError("--landing needs --static-load N and --vtd MPS")
        if args.vr is not None or args.v_start is not None:
            raise CliError("--vr and --v-start apply to --takeoff, not to --landing")
        vt = V_TAXI_DEFAULT if args.v_taxi is None else args.v_taxi
        if vt >= args.vtd:
            raise CliError(f"--v-taxi {vt:g} m/s must be below --vtd {args.vtd:g} m/s")
        return landing_path(args.static_load, args.vtd, v_taxi=vt)
    return None


def _analysis_options(p: argparse.ArgumentParser, *, ncol: bool) -> None:
    add_mesh_options(p, ncol=ncol)
    p.add_argument("--no-isolas", action="store_true",
                   help="skip the search by simulation for branches not born at a Hopf point "
                        "on the path (faster; misses isolas and shimmy born before the start "
                        "of the path)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "path", help="shimmy risk along a take-off or landing run in (V, Fz)",
        description="Continue straight rolling and all periodic orbits along a path in the "
                    "(V, Fz) plane as a one-parameter problem in its arc length, so Hopf, "
                    "fold and torus points are located where the path crosses their curves; "
                    "print the risk table: V intervals where straight rolling is unstable, "
                    "where stable shimmy of each type exists (also hysteresis zones where "
                    "straight rolling is stable too), with frequency and amplitude ranges.")
    add_geometry_options(p)
    add_model_options(p)
    _path_options(p, required=True)
    _analysis_options(p, ncol=True)
    add_max_steps_option(p)
    add_out_option(p, "risk.npz (everything), risk.json (status, table and events), path.csv "
                      "(the path nodes) and, with --plot, curves.npz")
    add_plot_option(p, "plot the path over the (V, Fz) diagram, coloured by risk, with the "
                       "branches along it")
    p.add_argument("--diagram", metavar="FILE",
                   help="a two-parameter diagram (.npz from `mlg-shimmy diagram --out`) to "
                        "draw under the path instead of the curves through its crossings "
                        "(checked before the analysis)")
    p.add_argument("--no-curves", action="store_true",
                   help="with --plot: do not continue the (V, Fz) curves through the path's "
                        "bifurcation points (faster)")
    add_progress_option(p)
    add_csv_option(p, "the risk table (one row per interval: kind, type, V [m/s], Fz [N], "
                      "frequency [Hz], psi [deg] and delta~ [mm] amplitude ranges)",
                   flag="--csv-out")
    p.add_argument("--json", action="store_true",
                   help="print the risk intervals as a JSON list of {v_start, v_end [m/s], "
                        "kind, dominant_dof, freq_hz [Hz, min and max], fz_start, fz_end [N], "
                        "s_start, s_end [m/s], psi_amp_deg, delta_amp_mm, beta_amp_mm, "
                        "branch, bounded_by}")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy path", lambda: _run_path(a), a))

    q = sub.add_parser(
        "damper", help="least damping without stable shimmy along a path or over a box",
        description="Find, by continuation in the damping parameter, the least torsional "
                    "damping c_psi (or c_delta, c_beta) for which no stable shimmy exists "
                    "along a path or anywhere in an operating box, and the shimmy type that "
                    "sets it; for one or more side-stay angles mu.")
    add_mu_list_option(q, default=None)
    add_geometry_options(q, mu=False)
    add_model_options(q)
    q.add_argument("--damper", choices=("c_psi", "c_delta", "c_beta"), default="c_psi",
                   help="damping coefficient to size [N m s/rad] (default c_psi, torsional)")
    add_v_window(q, 1.0, 80.0, what="box: ")
    add_fz_window(q, 0.0, 4e5, what="box: ")
    q.add_argument("--levels", type=int_option("--levels", 1, 100), default=5,
                   help="box: load lines the box is analysed on, 1..100 (default 5)")
    _path_options(q, required=False)
    q.add_argument("--c-max", type=positive_float("--c-max", "N m s/rad"), default=5000.0,
                   help="largest damping considered [N m s/rad] (default 5000)")
    q.add_argument("--margin", type=positive_float("--margin", "1"), default=0.01,
                   help="relative margin of the confirming analyses at c_min (1 + margin) "
                        "(default 0.01)")
    _analysis_options(q, ncol=False)
    q.add_argument("--workers", type=int_option("--workers", 1, 64), default=1,
                   help="processes over the mu values, 1..64 (default 1)")
    add_out_option(q, "damper.npz (all results) and damper.json (status and summaries)")
    add_plot_option(q, "plot the damping curves (one mu) or c_min against mu (several)")
    add_progress_option(q)
    add_csv_option(q, "one row per side-stay angle (c_min, the limiting type and point)",
                   flag="--csv-out")
    q.add_argument("--json", action="store_true",
                   help="print a JSON list, one object per mu: mu [deg], damper, c_min "
                        "[N m s/rad] (null if infeasible), limiting_dominant_dof (psi, delta, "
                        "beta; limiting_type: its old name, kept for one release), "
                        "limiting_bifurcation (H, LPC, TR), v [m/s], fz [N], freq_hz [Hz], "
                        "feasible, confirmed, persistent, by_type")
    q.set_defaults(run=lambda a: run_guarded("mlg-shimmy damper", lambda: _run_damper(a), a))


def _has_status(obj) -> bool:
    """Does a saved ``obj`` say itself whether it is complete?"""
    return getattr(obj, "status", None) is not None


def _save(obj, path: Path, complete: bool, notes: list[str]) -> str:
    """Save a result if it is complete or says its own status; else note why not."""
    if complete or _has_status(obj):
        obj.save(str(path))
        return str(path)
    notes.append(f"{path.name} not written: the partial result does not record its status")
    return ""


def _check_diagram(path: str, diagram, params) -> None:
    """Refuse a ``--diagram`` that is not complete or was computed with other parameters
    (every field of Parameters: mu, rho, every Table 1 value, the model forms)."""
    import dataclasses
    import math

    where = f"--diagram {path!r}"
    if str(diagram.status) != "completed":
        raise CliError(f"{where} holds an incomplete diagram (status {diagram.status}: "
                       f"{diagram.message or 'stopped early'}); recompute it with "
                       "`mlg-shimmy diagram --out`")
    diffs = []
    for f in dataclasses.fields(params):
        a, b = getattr(diagram.params, f.name, None), getattr(params, f.name)
        same = (math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
                if isinstance(a, float) and isinstance(b, float) else a == b)
        if not same:
            diffs.append(f"{f.name} = {a!r} in the diagram, {b!r} here")
    if diffs:
        raise CliError(f"{where} was computed with other parameters: " + "; ".join(diffs))


def _run_path(args: argparse.Namespace) -> int:
    from analyses.operations.risk import analyze_path, crossing_curves

    params = parameters_from_args(args)
    path = _build_path(args)
    check_outputs(args, PATH_FILES)
    diagram = None
    if args.diagram:
        from analyses.diagram2d import Diagram2D
        diagram = Diagram2D.load(args.diagram)     # ResultFileError names file and fault
        _check_diagram(args.diagram, diagram, params)
    model = model_from_args(args)
    risk = analyze_path(params, path, ntst=args.ntst, ncol=args.ncol,
                        isolas=not args.no_isolas, max_steps=args.max_steps,
                        progress=progress_enabled(args), model=model)
    status, message = status_of(risk)
    complete = status == "completed"
    out = Path(args.out) if args.out else None
    saved, notes = "", []
    if out is not None:
        saved = _save(risk, out / "risk.npz", complete, notes)
        write_json(out / "risk.json", {"status": status, "message": message, **risk.summary()})
        path.to_csv(out / "path.csv")
    try:
        finish(risk, finished=f"{len(risk.branches)} branch(es) along the path, "
                              f"{len(risk.events)} event(s) located", saved=saved)
    except Incomplete:
        if not args.json:
            _print_path(risk, params, path, head="INCOMPLETE (partial analysis, no verdict) - ")
        raise
    try:
        if args.plot:
            from analyses.operations.plotting import plot_path_risk
            from analyses.plotting import save_figure
            curves = None
            if diagram is None and not args.no_curves:
                curves = crossing_curves(risk, progress=progress_enabled(args), model=model)
                if out is not None:
                    curves.save(str(out / "curves.npz"))
            save_figure(plot_path_risk(risk, diagram=diagram, curves=curves), args.plot)
    except KeyboardInterrupt:
        raise Interrupted("interrupted after the analysis was finished, while plotting; "
                          + (f"the analysis is saved to {saved}" if saved else
                             "nothing saved")) from None
    write_csv_output(args, risk)
    if args.json:
        print_json([iv.to_dict() for iv in risk.intervals])
        return 0
    _print_path(risk, params, path, searched=not args.no_isolas)
    return 0


def _print_path(risk, params, path, head: str = "", searched: bool = True) -> None:
    print(f"{head}mu = {params.mu:g} deg, {path.description} (arc length {path.length:.4g} "
          "m/s)")
    print("bifurcation points on the path:")
    for e in risk.events:
        extra = f" {e.detail}" if e.detail else ""
        print(f"  {e.type:4s} V = {e.V:9.4f} m/s  Fz = {e.Fz:11.6g} N  f = {e.freq_hz:7.3f} Hz"
              f"  {e.dominant_dof}{extra}")
    if head:            # an incomplete analysis states no risk table
        pass
    elif not risk.intervals:
        print("no shimmy risk: straight rolling is stable along the whole path and no stable "
              "periodic orbit was found" + ("" if searched else
                                            " on the branches from Hopf points (isolas not "
                                            "searched)"))
    else:
        print("risk table (in the order travelled):")
        print("  " + risk.table().replace("\n", "\n  "))
    for note in risk.notes:
        print(f"  note: {note}")


def _run_damper(args: argparse.Namespace) -> int:
    from analyses.operations.damper import damper_study

    if not args.margin < 0.5:
        raise CliError(f"--margin {args.margin:g} must be below 0.5")
    mus = mus_from_args(args)
    base = parameters_from_args(args)
    if not getattr(base, args.damper) <= args.c_max:
        raise CliError(f"--c-max {args.c_max:g} N m s/rad must be at least the baseline "
                       f"{args.damper} = {getattr(base, args.damper):g} N m s/rad")
    path = _build_path(args)
    kw = dict(damper=args.damper, c_max=args.c_max, margin=args.margin,
              isolas=not args.no_isolas, ntst=args.ntst, progress=progress_enabled(args),
              model=model_from_args(args))
    if path is None:
        check_v_window(args)
        check_fz_window(args)
        kw.update(v_min=args.v_min, v_max=args.v_max, fz_min=args.fz_min, fz_max=args.fz_max,
                  n_levels=args.levels)
    check_outputs(args, DAMPER_FILES)
    study = damper_study(base, mus, path=path, workers=args.workers, **kw)
    status, message = status_of(study)
    complete = status == "completed"
    saved, notes = "", []
    if args.out:
        out = Path(args.out)
        saved = _save(study, out / "damper.npz", complete, notes)
        write_json(out / "damper.json", {"status": status, "message": message,
                                         "results": [r.summary() for r in study.results]})
    finish(study, finished=f"{len(study.results)} of {len(mus)} damper studies",
           saved=saved)
    write_csv_output(args, study)
    if args.plot:
        from analyses.operations.plotting import plot_damper, plot_damper_study
        from analyses.plotting import save_figure
        fig = (plot_damper(study.results[0]) if len(study.results) == 1
               else plot_damper_study(study))
        save_figure(fig, args.plot)
    rows = []
    for r in study.results:
        d = r.summary()
        d[f"{r.damper}_min"] = d["c_min"]
        rows.append(d)
    if args.json:
        print_json(rows)
        return 0
    where = (study.results[0].paths[0].description if path is not None else
             f"box V in [{args.v_min:g}, {args.v_max:g}] m/s, Fz in [{args.fz_min:g}, "
             f"{args.fz_max:g}] N")
    print(f"least {args.damper} without stable shimmy, {where}:")
    for r in study.results:
        lim = r.limiting
        if r.feasible:
            print(f"  mu = {r.params.mu:5g} deg: {args.damper} = {r.c_min:9.2f} N m s/rad, set by "
                  f"{lim.dominant_dof}-shimmy ({lim.type} at V = {lim.V:.3f} m/s, "
                  f"Fz = {lim.Fz:.5g} N, f = {lim.freq_hz:.2f} Hz)"
                  + ("" if r.confirmed else " [not confirmed]"))
        else:
            need = ", ".join(f"{k}: {v if isinstance(v, str) else f'{v:.1f}'}"
                             for k, v in r.by_type().items())
            print(f"  mu = {r.params.mu:5g} deg: not removable by {args.damper} up to "
                  f"{args.c_max:g} N m s/rad (persistent: {', '.join(r.persistent)}; "
                  f"needs by type: {need})")
        for note in r.notes:
            print(f"      note: {note}")
    return 0
