"""The models the report compares: two forms of the reduced equations and four multibody
configurations.

* the **reference**: the Lagrangian variant of the reduced equations
  (``Parameters(equations="lagrangian")``);
* the **paper's equations** (2.1)-(2.9) as printed (``Parameters()``): a model-form
  comparison against the reference;
* the multibody configurations (:data:`CONFIGURATIONS`): ``matched`` (Table 1 inertias, no
  gyroscopic effect - the reduced model's assumptions) is *checked* against the reference; the
  others (spinning wheels, physical masses) are sensitivities.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from reduced_model import Parameters

__all__ = [
    "CONFIGURATIONS",
    "REFERENCE",
    "Configuration",
    "paper_parameters",
    "reference_parameters",
]


@dataclass(frozen=True)
class Configuration:
    """A multibody configuration.

    Attributes
    ----------
    name : str
        Short label, e.g. 'matched' or 'physical+gyro'.
    mass : str
        'matched' (Table 1 inertias) or 'physical' (component masses).
    gyroscopic : bool
        Wheels spinning at V / r.
    checked : bool
        True for the configuration with the reduced model's assumptions (matched inertias,
        no gyroscopic effect): its metrics against the Lagrangian variant carry tolerances.
        The others show what a modelling assumption changes (sensitivities, no verdict).
    """

    name: str
    mass: str
    gyroscopic: bool
    checked: bool

    @property
    def label(self) -> str:
        """Human-readable description."""
        g = "with" if self.gyroscopic else "without"
        return f"{self.mass} masses, {g} gyroscopic effect"

    @property
    def model(self) -> str:
        """The name of the model in metrics and tables: 'multibody <name>'."""
        return f"multibody {self.name}"

    @property
    def metric_class(self) -> str:
        """The class of this configuration's metrics: 'checked' or 'sensitivity'."""
        return "checked" if self.checked else "sensitivity"

    @property
    def kind(self) -> str:
        """Deprecated alias of :attr:`metric_class` (one release)."""
        return self.metric_class


REFERENCE = Configuration("matched", "matched", False, True)
CONFIGURATIONS: tuple[Configuration, ...] = (
    REFERENCE,
    Configuration("matched+gyro", "matched", True, False),
    Configuration("physical", "physical", False, False),
    Configuration("physical+gyro", "physical", True, False),
)


def reference_parameters(mu: float, base: Parameters | None = None, **fields: float
                         ) -> Parameters:
    """``base`` (default Table 1) at side-stay angle mu [deg] with the Lagrangian equations
    (the reference)."""
    return dataclasses.replace(base or Parameters(), mu=mu, equations="lagrangian", **fields)


def paper_parameters(mu: float, base: Parameters | None = None, **fields: float) -> Parameters:
    """``base`` (default Table 1) at side-stay angle mu [deg] with the paper's equations."""
    return dataclasses.replace(base or Parameters(), mu=mu, equations="paper", **fields)
