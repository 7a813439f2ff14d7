"""Exception types of the continuation engine (a model may re-export them).

Every error names the quantity at fault.
"""

from __future__ import annotations

__all__ = ["ParameterError", "ConvergenceError", "OtherModeError"]


class ParameterError(ValueError):
    """A parameter, state or option is outside its allowed range."""


class ConvergenceError(RuntimeError):
    """A Newton iteration, root solve or integration did not converge.

    Attributes
    ----------
    where : str
        Where it failed (e.g. ``'a = 12.3'``, the problem's :meth:`describe`).
    partial : object or None
        What was computed before the failure, if anything.
    """

    def __init__(self, message: str, *, where: str = "", partial: object | None = None):
        super().__init__(message if not where else f"{message} (at {where})")
        self.where = where
        self.partial = partial


class OtherModeError(ConvergenceError):
    """A Hopf point was located, but of another mode than the one asked for (its frequency
    differs by more than the tolerance given to :func:`~continuation.equilibria.locate_hopf`).

    Attributes
    ----------
    omega, asked : float
        The located and the asked angular frequency [rad per time unit of the problem].
    """

    def __init__(self, omega: float, asked: float):
        super().__init__("located a Hopf point of another mode")
        self.omega, self.asked = float(omega), float(asked)
