"""One rule for numbers at the API: what counts as a real number or an integer.

A real number is a Python ``int`` or ``float``, a numpy integer or floating scalar (or a 0-d
numeric array); ``bool`` (and ``numpy.bool_``) is not a number, and neither is a string, even
one that spells a number. Everything else is refused with the same message,
``<what> = <value!r> is not a number`` plus the allowed range when the caller states it, as a
:class:`ParameterError`.

This module imports nothing outside the engine.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from .errors import ParameterError

__all__ = ["is_real", "as_real", "as_int"]


def is_real(value: Any) -> bool:
    """Is ``value`` a real number by the rule above (finite or not)?"""
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, numbers.Real):
        return True
    return isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"


def as_real(value: Any, what: str, allowed: str = "", *, finite: bool = True) -> float:
    """``float(value)`` for a real number, else :class:`ParameterError`.

    Parameters
    ----------
    value : object
        The value given.
    what : str
        Its name in the message (e.g. ``'t_end'`` or ``'Parameters.mu'``).
    allowed : str
        The allowed range with unit, appended to the message (e.g. ``'(0, inf) s'``).
    finite : bool
        Also refuse NaN and infinities.

    Raises
    ------
    ParameterError
        ``<what> = <value!r> is not a number[; allowed range <allowed>]``, or for a
        non-finite value ``... is outside the allowed range ...`` / ``... must be finite``.
    """
    tail = f"; allowed range {allowed}" if allowed else ""
    if not is_real(value):
        raise ParameterError(f"{what} = {value!r} is not a number{tail}")
    try:
        v = float(value)
    except (OverflowError, TypeError, ValueError):
        raise ParameterError(f"{what} = {value!r} is not a representable number{tail}") from None
    if finite and not math.isfinite(v):
        if allowed:
            raise ParameterError(f"{what} = {value!r} is outside the allowed range {allowed}")
        raise ParameterError(f"{what} = {value!r} must be finite")
    return v


def as_int(value: Any, what: str, lo: int | None = None, hi: int | None = None) -> int:
    """``int(value)`` for a Python or numpy integer within [lo, hi], else
    :class:`ParameterError` (a float, even 40.0, is not an integer here)."""
    allowed = f"[{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}]"
    if isinstance(value, (bool, np.bool_)) or not (
            isinstance(value, numbers.Integral)
            or (isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iu")):
        raise ParameterError(f"{what} = {value!r} is not an integer; allowed range {allowed}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ParameterError(f"{what} = {value!r} is outside the allowed range {allowed}")
    return v
