"""Cross-validation of the reduced models against the multibody model.

* :mod:`.configs`  - the models compared: the Lagrangian variant (reference), the paper's
  equations, the multibody configurations (mass, gyroscopic effect);
* :mod:`.metrics`  - the Metric record, its kinds (checked, model-form, sensitivity) and the
  tolerance policy;
* :mod:`.linear`   - eigenvalues of straight rolling on a (V, Fz) grid;
* :mod:`.hopf`     - Hopf points in V on (mu, Fz) slices;
* :mod:`.cycles`   - limit cycles at the paper's shimmy examples;
* :mod:`.diagrams` - special points of cycle branches and Hopf curves (the diagram section);
* :mod:`.freeplay` - the freeplay-induced torsional cycle in every model (the freeplay section);
* :mod:`.interactive` - the report's interactive page of its diagrams (plotly, optional);
* :mod:`.figures`  - the report's figures;
* :mod:`.report`   - the whole run, written as HTML, Markdown and summary.json.
"""

from .configs import CONFIGURATIONS, Configuration
from .freeplay import FreeplaySpec
from .metrics import ComparisonResult, Metric
from .report import ReportSettings, run_report

__all__ = [
           "CONFIGURATIONS",
           "ComparisonResult",
           "Configuration",
           "FreeplaySpec",
           "Metric",
           "ReportSettings",
           "run_report",
]
