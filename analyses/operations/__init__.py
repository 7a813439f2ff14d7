"""Operational analysis of the gear: shimmy risk along take-off and landing runs, and the
shimmy-damper design study (section 5 of Howcroft et al. 2013).

* :mod:`.paths` - operating paths in the (V, Fz) plane: take-off and landing models, lines,
  CSV tables; parameterised by arc length.
* :mod:`.problem` - :class:`PathProblem`, the gear on a path as a continuation problem in s.
* :mod:`.risk` - :func:`analyze_path`: straight rolling and periodic orbits continued along the
  path, and the risk table.
* :mod:`.damper` - the minimum damping for no stable shimmy along a path or over an operating
  box, by continuation in the damping parameter.
* :mod:`.plotting` - figures of both.
"""

from .paths import (
                    FZ_SCALE,
                    OperatingPath,
                    landing_path,
                    line_path,
                    load_path_csv,
                    table_path,
                    takeoff_path,
)
from .problem import PathProblem
from .risk import RISK_KINDS, PathEvent, PathRisk, RiskInterval, analyze_path

__all__ = [
                    "FZ_SCALE",
                    "RISK_KINDS",
                    "OperatingPath",
                    "PathEvent",
                    "PathProblem",
                    "PathRisk",
                    "RiskInterval",
                    "analyze_path",
                    "landing_path",
                    "line_path",
                    "load_path_csv",
                    "table_path",
                    "takeoff_path",
]
