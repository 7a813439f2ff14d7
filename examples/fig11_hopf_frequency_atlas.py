"""Fig. 11 of the paper: the Hopf curves in (V, Fz) for mu = 0, 7, 20, 22, 24, 40, 60 and 90 deg,
coloured by the frequency of the bifurcating orbit (uncoupled frequencies of psi, beta and delta
marked on the colour bar). Hopf curves only, so it runs in about a minute.

Usage: python examples/fig11_hopf_frequency_atlas.py [OUT.png]
"""

import sys

from analyses.atlas import PAPER_MU_LIST
from analyses.diagram2d import two_parameter_diagram
from analyses.plotting import save_figure
from analyses.plotting2d import plot_atlas
from reduced_model import Parameters

out = sys.argv[1] if len(sys.argv) > 1 else "fig11.png"
diagrams = [two_parameter_diagram(Parameters(mu=mu), cycles=False, workers=1)
            for mu in PAPER_MU_LIST]
for d in diagrams:
    hh = [f"({p.a:.0f}, {p.b:.3g})" for p in d.codim2 if p.type == "HH"]
    print(f"mu = {d.params.mu:4g} deg: {len(d.hopf_curves)} Hopf curves, HH at {', '.join(hh)}")
save_figure(plot_atlas(diagrams, "frequency"), out)
print(f"wrote {out}")
