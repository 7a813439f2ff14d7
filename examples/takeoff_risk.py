"""Shimmy risk along a take-off run (section 5 of the paper): the path
Fz = Fz_static (1 - (V / V_R)^2) from 1 m/s to the rotation speed V_R, continued in its arc
length for mu = 0 and mu = 24 deg; prints the risk tables and draws each path over the
(V, Fz) curves it crosses, with the branches along it.

Usage: python examples/takeoff_risk.py [OUT_PREFIX] [--static-load N] [--vr MPS] [--quick]

Writes OUT_PREFIX_mu0.png and OUT_PREFIX_mu24.png (default prefix: takeoff_risk). --quick
skips the isola search and the (V, Fz) curves (a few seconds instead of a few minutes).
"""

import argparse

from analyses.operations import analyze_path, takeoff_path
from analyses.operations.plotting import plot_path_risk
from analyses.operations.risk import crossing_curves
from analyses.plotting import save_figure
from reduced_model import Parameters

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("prefix", nargs="?", default="takeoff_risk")
ap.add_argument("--static-load", type=float, default=4e5, help="static load on the gear [N]")
ap.add_argument("--vr", type=float, default=80.0, help="rotation speed V_R [m/s]")
ap.add_argument("--quick", action="store_true", help="no isola search, no (V, Fz) curves")
args = ap.parse_args()

path = takeoff_path(args.static_load, args.vr)
for mu in (0.0, 24.0):
    risk = analyze_path(Parameters(mu=mu), path, isolas=not args.quick)
    print(f"\nmu = {mu:g} deg, {path.description}")
    for e in risk.events:
        print(f"  {e.type:4s} at V = {e.V:8.3f} m/s, Fz = {e.Fz:9.4g} N  "
              f"({e.dominant_dof}, {e.freq_hz:.2f} Hz) {e.detail}")
    print("  " + risk.table().replace("\n", "\n  "))   # its last line says if incomplete
    curves = None if args.quick else crossing_curves(risk)
    out = f"{args.prefix}_mu{mu:g}.png"
    save_figure(plot_path_risk(risk, curves=curves), out)
    print(f"wrote {out}")
