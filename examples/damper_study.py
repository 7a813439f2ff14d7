"""Shimmy-damper design study: the least torsional damping c_psi for which no stable shimmy
exists anywhere in the operating box V in [1, 80] m/s, Fz <= FZ_MAX, for a list of side-stay
angles mu, found by continuation in c_psi (Hopf, fold and torus curves in (V, c_psi) on load
lines, their tops refined, the box maximum followed off the lines, each candidate confirmed
by path analyses just above it).

Usage: python examples/damper_study.py [OUT.png] [--mu 0 7 20 24 40 60 90] [--fz-max N]
                                       [--workers 2] [--quick]

Writes OUT.png (c_psi_min against mu, default damper_study.png) and OUT_mu<first>.png (the
curves of the first mu). --quick: 3 load lines and no isola search.
"""

import argparse
from pathlib import Path

from analyses.operations.damper import damper_study
from analyses.operations.plotting import plot_damper, plot_damper_study
from analyses.plotting import save_figure
from reduced_model import Parameters

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("out", nargs="?", default="damper_study.png")
ap.add_argument("--mu", type=float, nargs="+", default=[0.0, 7.0, 20.0, 24.0, 40.0, 60.0, 90.0])
ap.add_argument("--fz-max", type=float, default=2e5, help="highest load [N]")
ap.add_argument("--workers", type=int, default=1, help="processes over mu")
ap.add_argument("--quick", action="store_true", help="3 load lines, no isola search")
args = ap.parse_args()

study = damper_study(Parameters(), args.mu, v_min=1.0, v_max=80.0, fz_max=args.fz_max,
                     n_levels=3 if args.quick else 5, isolas=not args.quick,
                     workers=args.workers)
print(f"least c_psi without stable shimmy, V in [1, 80] m/s, Fz <= {args.fz_max:g} N "
      f"(baseline c_psi = {Parameters().c_psi:g} N m s/rad):")
for r in study.results:
    lim = r.limiting
    if not r.complete:
        print(f"  mu = {r.params.mu:4g} deg: incomplete ({r.status}), no verdict: {r.message}")
    elif r.feasible:
        print(f"  mu = {r.params.mu:4g} deg: c_psi = {r.c_min:8.2f} N m s/rad, set by "
              f"{lim.dominant_dof}-shimmy ({lim.type} at V = {lim.V:.2f} m/s, Fz = {lim.Fz:.4g} "
              f"N, {lim.freq_hz:.2f} Hz)")
    else:
        print(f"  mu = {r.params.mu:4g} deg: c_psi alone does not remove "
              f"{', '.join(r.persistent)} (needs by type: {r.by_type()})")
out = Path(args.out)
save_figure(plot_damper_study(study), out)
first = out.with_name(f"{out.stem}_mu{study.results[0].params.mu:g}{out.suffix}")
save_figure(plot_damper(study.results[0]), first)
print(f"wrote {out} and {first}")
