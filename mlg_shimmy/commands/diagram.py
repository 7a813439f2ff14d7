"""``mlg-shimmy diagram`` and ``mlg-shimmy atlas``: two-parameter diagrams in (V, Fz)."""

from __future__ import annotations

import argparse
from pathlib import Path

from gear.parameters import V_MIN_DEFAULT

from .._common import (
    Incomplete,
    Interrupted,
    add_csv_option,
    add_fz_window,
    add_geometry_options,
    add_mesh_options,
    add_mu_list_option,
    add_out_option,
    add_plot_option,
    add_progress_option,
    add_v_window,
    check_fz_window,
    check_outputs,
    check_v_window,
    finish,
    int_option,
    mus_from_args,
    parameters_from_args,
    print_json,
    progress_enabled,
    result_file,
    run_guarded,
    unresolved_exit,
    was_interrupted,
    write_csv_output,
)
from ..backends import add_model_options, model_from_args

#: Default collocation mesh of the diagrams' slices (their curves use 25 intervals): a diagram
#: continues --slices whole branch diagrams, and at mu = 0 the torus points of NTST 20 and 40
#: differ by < 1e-4 relative (docs/validation.md, test_mesh_refinement_converges).
DIAGRAM_NTST = 20
PAPER_MU = (0.0, 7.0, 20.0, 22.0, 24.0, 40.0, 60.0, 90.0)
ATLAS_FIGURES = ("fig11_hopf_frequency.png", "fig12_regions.png")


def _window_options(p: argparse.ArgumentParser, slices: int = 24) -> None:
    add_v_window(p, V_MIN_DEFAULT, 350.0)
    add_fz_window(p, 0.0, 1e6)
    p.add_argument("--slices", type=int_option("--slices", 2, 200), default=slices,
                   help=f"one-parameter slices in Fz behind the regions, 2..200 (default "
                        f"{slices})")
    add_mesh_options(p, ntst=DIAGRAM_NTST, ncol=False,
                     why=" for the slices of a diagram, not the other commands' 40: it "
                         "continues --slices branch diagrams, and NTST 20 and 40 give the "
                         "torus points to < 1e-4 relative; its curves use 25")


def _kwargs(args: argparse.Namespace) -> dict:
    check_v_window(args)
    check_fz_window(args)
    return dict(v_min=args.v_min, v_max=args.v_max, fz_min=args.fz_min, fz_max=args.fz_max,
                n_slices=args.slices, ntst=args.ntst)


def _workers_option(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--workers", type=int_option("--workers", 1, 64), default=2,
                   help=f"{what}, 1..64 (default 2)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "diagram", help="two-parameter (V, Fz) diagram for one mu (Figs. 10-12)",
        description="Hopf, fold-of-cycles and torus curves in the (V, Fz) plane with their "
                    "codimension-two points, and the regions of stable psi-, delta- and "
                    "beta-shimmy from a family of one-parameter slices.")
    add_geometry_options(p)
    _window_options(p)
    _workers_option(p, "processes for the slices")
    add_model_options(p, note="multibody: the Hopf curves only, seeded on --slices slices "
                              "(its cycle branches take 20-60 s each)")
    add_out_option(p, "mu_<mu>.npz (the diagram, with its status; the atlas reads it); an "
                      "interrupted run writes mu_<mu>.partial.npz instead")
    add_plot_option(p, "plot curves and regions (and the Hopf frequency panel)")
    p.add_argument("--no-isolas", action="store_true",
                   help="skip the search for branches not born at a Hopf point (started on "
                        "the slices a fold-of-cycles curve crosses without a fold there): "
                        "faster, misses such isolas")
    add_progress_option(p)
    add_csv_option(p, "every curve (columns curve, type hopf/lpc/tr, V, Fz and the curve's "
                      "own: freq_hz, period, ...)")
    p.add_argument("--json", action="store_true",
                   help="print curves and codim2_points as JSON")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy diagram", lambda: _run_diagram(a), a))

    q = sub.add_parser(
        "atlas", help="diagrams for a list of mu (all panels of Figs. 11 and 12)",
        description="Two-parameter diagrams for several side-stay angles, in parallel (local "
                    "processes or a Dask cluster). Finished panels are saved as they complete "
                    "and a rerun skips them.")
    add_mu_list_option(q, default=PAPER_MU, what="side-stay angles of the panels")
    add_geometry_options(q, mu=False)
    _window_options(q, slices=16)
    add_out_option(q, "mu_<mu>.npz (one per panel) and " + ", ".join(ATLAS_FIGURES),
                   required=True, replaced="panels already there are loaded, not recomputed")
    q.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="Dask scheduler address (needs dask.distributed)")
    _workers_option(q, "local processes when no scheduler is given")
    add_model_options(q, note="multibody: each panel holds the Hopf curves only, seeded on "
                              "--slices slices")
    add_progress_option(q)
    add_csv_option(q, "the curves of every panel (a column mu [deg] first)")
    q.add_argument("--json", action="store_true", help="print a summary per panel as JSON")
    q.set_defaults(run=lambda a: run_guarded("mlg-shimmy atlas", lambda: _run_atlas(a), a))


def _run_diagram(args: argparse.Namespace) -> int:
    from analyses.atlas import panel_path
    from analyses.diagram2d import two_parameter_diagram

    kwargs = _kwargs(args)
    params = parameters_from_args(args)
    target = panel_path(args.out, params.mu) if args.out else None
    check_outputs(args, (target.name,) if target is not None else ())
    # the multibody model gives its Hopf curves only (analyses.diagram2d.hopf_curve_diagram)
    d = two_parameter_diagram(params, workers=args.workers, progress=progress_enabled(args),
                              model=model_from_args(args), isolas=not args.no_isolas, **kwargs)
    if target is not None:
        # an interrupted diagram goes beside a complete one (mu_<mu>.partial.npz)
        target = result_file(target.parent, target.name, was_interrupted(d))
        d.save(str(target))
    if args.plot and getattr(d, "status", "completed") != "interrupted":
        # the figure is drawn for an incomplete diagram too: its title says so, and the
        # faces the missing parts should have bounded are drawn unresolved
        import matplotlib.pyplot as plt

        from analyses.plotting import save_figure
        from analyses.plotting2d import plot_diagram2d, plot_hopf_frequency
        fig, axes = plt.subplots(1, 2, figsize=(15, 6))
        plot_diagram2d(d, axes[0])
        plot_hopf_frequency(d, axes[1])
        fig.tight_layout()
        save_figure(fig, args.plot)
    try:
        finish(d, finished=f"{len(d.slices)} slices and {len(d.hopf_curves)} Hopf, "
                           f"{len(d.lpc_curves)} LPC, {len(d.tr_curves)} TR curves",
               saved=str(target) if target is not None else "")
    except Incomplete:
        if not args.json:
            _print_diagram(d, params, "INCOMPLETE (partial diagram, no verdict) - ")
        raise
    write_csv_output(args, d)
    items = d.open_items() if hasattr(d, "open_items") else []
    if args.json:
        print_json(d.to_json())
    else:
        _print_diagram(d, params)
    return unresolved_exit("mlg-shimmy diagram", items, "open item(s)")


def _print_diagram(d, params, head: str = "") -> None:
    print(f"{head}(V, Fz) diagram, mu = {params.mu:g} deg: {len(d.hopf_curves)} Hopf, "
          f"{len(d.lpc_curves)} LPC and {len(d.tr_curves)} TR curves; "
          f"{d.timings.get('total', 0):.1f} s")
    for pt in d.codim2:
        print(f"  {pt.type:2s} at V = {pt.a:8.3f} m/s, Fz = {pt.b:10.1f} N")
    print(f"  region boundaries: largest distance to a curve {d.max_boundary_distance():.3g} "
          "(window units)")
    chk = getattr(d, "hopf_check", {})
    if chk:
        print(f"  Hopf check: {chk['points']} Hopf points on {chk['n_slices']} slices every "
              f"{chk['dfz']:g} N; {chk['new_curves']} new curve(s), {chk['off']} off the "
              f"curves ({chk['seconds']:.1f} s)")
    for line in (d.open_items() if hasattr(d, "open_items") else []):
        print(f"  open: {line}")
    for n in d.notes[:20]:
        print(f"  note: {n}")


def _run_atlas(args: argparse.Namespace) -> int:
    from analyses.atlas import atlas, panel_path
    from continuation.interrupt import is_interrupt

    mus = mus_from_args(args)
    kwargs = _kwargs(args)
    base = parameters_from_args(args)
    out = Path(args.out)
    check_outputs(args, [panel_path(out, m).name for m in mus] + list(ATLAS_FIGURES))

    def kept() -> str:
        n = sum(panel_path(out, m).is_file() for m in mus)
        return (f"{n} of {len(mus)} panels finished and kept in {out} (a rerun computes only "
                "the missing ones)")

    try:
        diags = atlas(mus, out, base=base, scheduler=args.scheduler, workers=args.workers,
                      progress=progress_enabled(args), model=model_from_args(args), **kwargs)
    except (KeyboardInterrupt, SystemError) as exc:
        if not is_interrupt(exc):
            raise
        raise Interrupted(f"interrupted: {kept()}") from None
    summary = [{"mu": d.params.mu, "status": str(getattr(d, "status", "completed")),
                "hopf_curves": len(d.hopf_curves), "lpc_curves": len(d.lpc_curves),
                "tr_curves": len(d.tr_curves),
                "codim2_points": [{"type": p.type, "v": p.a, "fz": p.b} for p in d.codim2],
                "seconds": d.timings.get("total"),
                "hopf_check": dict(getattr(d, "hopf_check", {})),
                "open_items": d.open_items()} for d in diags]
    from analyses.plotting import save_figure
    from analyses.plotting2d import plot_atlas
    if all(getattr(d, "status", "completed") != "interrupted" for d in diags):
        # incomplete panels are drawn too, with their status in the panel's title
        save_figure(plot_atlas(diags, "frequency"), out / ATLAS_FIGURES[0])
        save_figure(plot_atlas(diags, "regions"), out / ATLAS_FIGURES[1])
    try:
        for d in diags:
            finish(d, finished=kept())
    except Incomplete:
        if not args.json:
            print("INCOMPLETE (some panels stopped early; their titles in the figures say "
                  "so):")
            _print_atlas(summary)
        raise
    if getattr(args, "csv_out", None):
        from analyses.atlas import atlas_csv
        atlas_csv(diags, args.csv_out)
    items = [f"mu = {s['mu']:g} deg: {line}" for s in summary for line in s["open_items"]]
    if args.json:
        print_json(summary)
    else:
        _print_atlas(summary)
        print(f"wrote {out / ATLAS_FIGURES[0]} and {out / ATLAS_FIGURES[1]}")
    return unresolved_exit("mlg-shimmy atlas", items, "open item(s)")


def _print_atlas(summary: list[dict]) -> None:
    for s in summary:
        print(f"mu = {s['mu']:5g} deg: {s['hopf_curves']} Hopf, {s['lpc_curves']} LPC, "
              f"{s['tr_curves']} TR curves, {len(s['codim2_points'])} codim-2 points"
              + ("" if s["status"] == "completed" else f" ({s['status']})"))
        chk = s.get("hopf_check") or {}
        if chk:
            print(f"  Hopf check: {chk['points']} Hopf points on {chk['n_slices']} slices "
                  f"every {chk['dfz']:g} N; {chk['new_curves']} new curve(s), {chk['off']} "
                  "off the curves")
        for line in s.get("open_items", []):
            print(f"  open: {line}")
