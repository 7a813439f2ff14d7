"""Cross-validation of the reduced model against the multibody model.

* :mod:`.metrics`  - the Metric record and the tolerance policy;
* :mod:`.configs`  - the multibody configurations compared (mass, gyroscopic effect);
* :mod:`.linear`   - linear frequencies and damping of straight rolling on a (V, Fz) grid;
* :mod:`.hopf`     - Hopf points in V on (mu, Fz) slices;
* :mod:`.cycles`   - limit-cycle amplitude and frequency inside the shimmy regions;
* :mod:`.figures`  - overlays, Hopf points on the Hopf curve, deviation plots;
* :mod:`.report`   - the whole run, written as HTML, Markdown and summary.json.
"""

from .configs import CONFIGURATIONS, Configuration
from .metrics import ComparisonResult, Metric
from .report import ReportSettings, run_report

__all__ = ["Configuration", "CONFIGURATIONS", "Metric", "ComparisonResult", "ReportSettings",
           "run_report"]
