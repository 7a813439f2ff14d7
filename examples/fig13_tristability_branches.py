"""Fig. 13 of the paper: mu = 24 deg, Fz = 5e5 N, max psi against V. The psi-shimmy loop is an
isola bounded by two folds (found by simulation, then continued); psi-, delta- and beta-shimmy
are stable together between the delta-shimmy torus point and the right fold of the loop.

Usage: python examples/fig13_tristability_branches.py [OUT.png]
"""

import sys

from analyses.bifurcation import bifurcation_diagram
from analyses.plotting import plot_bifurcation_diagram, save_figure
from reduced_model import Parameters

out = sys.argv[1] if len(sys.argv) > 1 else "fig13.png"
d = bifurcation_diagram(Parameters(mu=24.0), 5e5, progress=True)
for br, origin in zip(d.branches, d.origins):
    sp = ", ".join(f"{s.type} {s.param:.2f}" for s in br.special_points if s.type != "EP")
    print(f"{origin}: {sp}")
around30 = [iv for iv in d.stable_intervals() if iv[0] < 30.0 < iv[1]]
lo, hi = max(a for a, _, _ in around30), min(b for _, b, _ in around30)
print(f"stable together at V = 30 m/s: {sorted({dof for *_, dof in around30})}; "
      f"for V in ({lo:.2f}, {hi:.2f}) m/s (paper: (14.6, 44.2))")
ax = plot_bifurcation_diagram(d, "psi", v_range=(0.0, 350.0))
save_figure(ax.figure, out)
print(f"wrote {out}")
