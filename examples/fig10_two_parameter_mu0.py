"""Fig. 10 of the paper: the (V, Fz) diagram at mu = 0 - Hopf (red), fold-of-cycles (green) and
torus (black) curves, the double-Hopf (HH) and degenerate-Hopf (DH) points, and the regions of
stable torsional (left-slanted) and in-plane (right-slanted) shimmy.

Usage: python examples/fig10_two_parameter_mu0.py [OUT.png]
"""

import sys

from analyses.diagram2d import two_parameter_diagram
from analyses.plotting import save_figure
from analyses.plotting2d import plot_diagram2d
from reduced_model import Parameters

out = sys.argv[1] if len(sys.argv) > 1 else "fig10.png"
d = two_parameter_diagram(Parameters(mu=0.0), progress=True)
for p in d.codim2:
    print(f"{p.type} at V = {p.a:.2f} m/s, Fz = {p.b:.4g} N")
print(f"{len(d.hopf_curves)} Hopf, {len(d.lpc_curves)} LPC, {len(d.tr_curves)} TR curves in "
      f"{d.timings['total']:.0f} s; region boundaries within "
      f"{d.max_boundary_distance():.3g} (window units) of a curve")
save_figure(plot_diagram2d(d).figure, out)
print(f"wrote {out}")
