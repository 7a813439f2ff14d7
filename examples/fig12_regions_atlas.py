"""Fig. 12 of the paper: (V, Fz) diagrams with regions of stable psi-, delta- and beta-shimmy for
mu = 0, 7, 20, 22, 24, 40, 60 and 90 deg. Panels are computed in parallel and saved to
``atlas/``; a rerun reuses them.

Usage: python examples/fig12_regions_atlas.py [OUT_DIR]
"""

import sys

from analyses.atlas import PAPER_MU_LIST, atlas
from analyses.plotting import save_figure
from analyses.plotting2d import plot_atlas

out = sys.argv[1] if len(sys.argv) > 1 else "atlas"
diagrams = atlas(PAPER_MU_LIST, out, progress=True)
save_figure(plot_atlas(diagrams, "regions"), f"{out}/fig12_regions.png")
save_figure(plot_atlas(diagrams, "frequency"), f"{out}/fig11_hopf_frequency.png")
print(f"wrote {out}/fig12_regions.png and {out}/fig11_hopf_frequency.png")
