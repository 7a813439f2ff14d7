"""Model variants of the reduced model, each behind the model protocol (docs/architecture.md)."""

from .cubic_damper import CubicDamperModel, CubicDamperProblem

__all__ = ["CubicDamperModel", "CubicDamperProblem"]
