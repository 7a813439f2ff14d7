"""The multibody configurations the report compares with the reduced model."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Configuration", "CONFIGURATIONS", "REFERENCE"]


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
        True for the configuration that represents the reduced model's assumptions (matched
        inertias, no gyroscopic effect): its metrics carry tolerances. The others show what a
        modelling assumption changes and are reported without a pass/fail.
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


REFERENCE = Configuration("matched", "matched", False, True)
CONFIGURATIONS: tuple[Configuration, ...] = (
    REFERENCE,
    Configuration("matched+gyro", "matched", True, False),
    Configuration("physical", "physical", False, False),
    Configuration("physical+gyro", "physical", True, False),
)
