"""Fig. 9 of the paper: one-parameter bifurcation diagrams in V at mu = 0 for Fz = 2e5 N
(row a) and Fz = 4e5 N (row b): maxima of psi (left) and of delta~ (right).

Usage: python examples/fig09_one_parameter_mu0.py [OUT.png]
"""

import sys

from analyses.bifurcation import bifurcation_diagram
from analyses.plotting import plot_bifurcation_panels, save_figure
from reduced_model import Parameters

out = sys.argv[1] if len(sys.argv) > 1 else "fig09.png"
diagrams = [bifurcation_diagram(Parameters(mu=0.0), Fz, isolas=False, progress=True)
            for Fz in (2e5, 4e5)]
for d in diagrams:
    print(f"Fz = {d.Fz:g} N: Hopf points at V = " + ", ".join(f"{h.param:.4g}" for h in d.hopf.hopf))
    for a, b, dof in d.stable_intervals():
        print(f"  stable {dof}-shimmy for V in ({a:.2f}, {b:.2f}) m/s")
save_figure(plot_bifurcation_panels(diagrams, ("psi", "delta")), out)
print(f"wrote {out}")
