"""Metrics of the comparison and the tolerance policy.

Every metric compares one number of the reduced model with the same number of a multibody
configuration. Metrics of the reference configuration (matched inertias, no gyroscopic effect:
the reduced model's own assumptions) have a tolerance and a verdict; metrics of the other
configurations are sensitivities - they show what an assumption the paper makes changes - and
have ``tolerance = None`` and ``passed = None``.

Tolerances (relative unless stated), with the reason:

* mu = 0: the two models are the same equations written twice (one generated, one assembled
  by Exudyn from bodies and joints), so only the finite-difference linearisation (~1e-8), the
  Hopf root finding (1e-6 m/s) and the fixed-step RK4 integration of the multibody model
  (~1e-4 on a limit cycle at the default step) separate them:
  frequencies 1e-6, growth rates 1e-4 of |s|, Hopf V 1e-5, cycle amplitude and frequency 2e-3.
* mu != 0: the paper's equations (2.1)-(2.9) treat the twist psi + beta sin p and the
  generalised force (2.9) consistently only to first order in delta; straight rolling at
  mu = 24 deg sits at delta of 1e-3 to 3e-3 rad, and the rigid-body model shows the difference
  (docs/validation.md): frequencies 1e-3, growth rates 2e-2 of |s|, Hopf V 6e-2, cycle
  amplitude and frequency 5e-2.
* passive deflections of a limit cycle (the smaller of delta~ and beta~, e.g. beta~ at twice the
  shimmy frequency for mu = 0): 5e-2 of the orbit's larger deflection, for every mu. They are
  second-order responses driven by the inertial couplings the paper neglects on purpose
  (section 2.1: centrifugal and longitudinal-momentum terms, constant inertia), which the
  rigid-body model contains; the reduced model cannot be closer than that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from reduced_model.io import load_json, save_json, to_jsonable

__all__ = ["Metric", "ComparisonResult", "tolerance", "rel_diff", "TOLERANCES"]

#: (quantity, mu == 0) -> relative tolerance; see the module docstring.
TOLERANCES = {
    ("freq", True): 1e-6, ("freq", False): 1e-3,
    ("growth", True): 1e-4, ("growth", False): 2e-2,
    ("hopf_v", True): 1e-5, ("hopf_v", False): 6e-2,
    ("hopf_freq", True): 1e-5, ("hopf_freq", False): 1e-2,
    ("cycle", True): 2e-3, ("cycle", False): 5e-2,
    ("cycle_passive", True): 5e-2, ("cycle_passive", False): 5e-2,
}


def tolerance(quantity: str, mu: float) -> float:
    """The tolerance of a quantity at side-stay angle mu [deg]."""
    return TOLERANCES[(quantity, abs(mu) < 1e-12)]


def rel_diff(a: float, b: float, scale: float | None = None) -> float:
    """|a - b| / scale (default scale max(|a|, |b|), or 1 if both vanish)."""
    s = scale if scale is not None else max(abs(a), abs(b))
    return abs(a - b) / s if s > 0 else 0.0


@dataclass(frozen=True)
class Metric:
    """One compared number.

    Attributes
    ----------
    name : str
        Unique name, e.g. 'hopf/mu=0/Fz=2e5/H1/V'.
    category : str
        'linear', 'hopf' or 'cycle'.
    configuration : str
        Multibody configuration ('matched', 'matched+gyro', ...).
    reduced, multibody : float
        The two values (units in ``unit``); nan if one model has no such point.
    unit : str
        Unit of the values.
    difference : float
        Relative difference (or the normalised difference stated in ``note``).
    tolerance : float or None
        Allowed difference (None for sensitivities).
    passed : bool or None
        ``difference <= tolerance`` (None for sensitivities).
    note : str
        What is compared and how.
    """

    name: str
    category: str
    configuration: str
    reduced: float
    multibody: float
    unit: str
    difference: float
    tolerance: float | None
    passed: bool | None
    note: str = ""

    @classmethod
    def make(cls, name: str, category: str, configuration: str, reduced: float,
             multibody: float, unit: str, checked: bool, tol: float,
             difference: float | None = None, note: str = "") -> "Metric":
        """Build a metric; the verdict is computed for checked configurations."""
        diff = rel_diff(reduced, multibody) if difference is None else difference
        if not (math.isfinite(reduced) and math.isfinite(multibody)):
            diff = math.inf
        return cls(name=name, category=category, configuration=configuration,
                   reduced=float(reduced), multibody=float(multibody), unit=unit,
                   difference=float(diff), tolerance=float(tol) if checked else None,
                   passed=(bool(diff <= tol) if checked else None), note=note)


@dataclass(frozen=True)
class ComparisonResult:
    """All metrics of a report run, with settings and timings.

    Attributes
    ----------
    metrics : tuple of Metric
        Every compared number.
    settings : dict
        What was run (mu list, grids, configurations).
    timings : dict
        Wall time per stage [s].
    figures : tuple of str
        File names of the figures (relative to the report directory).
    """

    metrics: tuple[Metric, ...]
    settings: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    figures: tuple[str, ...] = ()

    @property
    def checked(self) -> list[Metric]:
        """Metrics with a tolerance."""
        return [m for m in self.metrics if m.passed is not None]

    @property
    def passed(self) -> bool:
        """All checked metrics within tolerance."""
        return all(m.passed for m in self.checked)

    def failures(self) -> list[Metric]:
        """Checked metrics outside their tolerance."""
        return [m for m in self.checked if not m.passed]

    def summary(self) -> dict:
        """The content of summary.json: ``metrics`` and ``passed`` (plus counts, timings)."""
        return {"passed": self.passed,
                "n_metrics": len(self.metrics), "n_checked": len(self.checked),
                "n_failed": len(self.failures()),
                "metrics": [to_jsonable(m) for m in self.metrics],
                "settings": to_jsonable(self.settings), "timings": dict(self.timings),
                "figures": list(self.figures)}

    def save(self, path: str) -> None:
        """Write as JSON (atomically)."""
        save_json(self, path)

    @classmethod
    def load(cls, path: str) -> "ComparisonResult":
        """Read a file written by :meth:`save`."""
        return load_json(cls, path)
