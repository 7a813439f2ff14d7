"""Exception types of the project. Every error names the quantity at fault.

:class:`ParameterError` and :class:`ConvergenceError` are the continuation engine's own
(:mod:`continuation.errors`), so that an error raised inside the engine and one
raised by the gear are the same type.
"""

from __future__ import annotations

from continuation.errors import ConvergenceError, ParameterError

__all__ = ["ParameterError", "ConvergenceError", "ModelError", "VariantError"]


class ModelError(RuntimeError):
    """The model was evaluated where it is not defined (e.g. a non-finite state)."""


class VariantError(TypeError):
    """A variant of a model (a subclass of its continuation problem) changed the equations but
    inherits evaluations (derivatives, straight rolling) that still compute the base model's."""
