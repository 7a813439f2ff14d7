"""The worked model variant of docs/architecture.md: the reduced model with a cubic torsional
damper (reduced_model/variants/cubic_damper.py) through two studies, the Hopf scan and the
branch diagram, beside the reduced model (mu = 0, Fz = 2e5 N, V in [1, 60] m/s, no isola
search, NTST 20).

Usage: python examples/cubic_damper_variant.py [C3]   (C3 [N m s^3/rad^3], default 5)
"""

import sys

import numpy as np

from analyses.bifurcation import bifurcation_diagram, hopf_points
from reduced_model import Parameters, ReducedModel
from reduced_model.variants import CubicDamperModel

c3 = float(sys.argv[1]) if len(sys.argv) > 1 else 5.0
p = Parameters(mu=0.0)
for model in (ReducedModel(), CubicDamperModel(c3)):
    scan = hopf_points(p, 2e5, 1.0, 60.0, model=model)
    d = bifurcation_diagram(p, 2e5, 1.0, 60.0, ntst=20, isolas=False, model=model)
    (br,) = d.branches
    k = int(np.argmin(np.abs(br.param - 40.0)))
    print(f"{model.describe()}: Hopf at V = {', '.join(f'{h.param:.4f}' for h in scan.hopf)} "
          f"m/s; at V = {br.param[k]:.2f} m/s the {br.dominant_dof[k]}-shimmy orbit has "
          f"psi amplitude {br.observable('psi', 'amp')[k]:.3f} deg, period "
          f"{1e3 * br.period[k]:.2f} ms ({d.status})")
