"""Atomic file writing and (de)serialisation of result dataclasses.

The implementation lives with the continuation engine (:mod:`continuation.io`),
which must stand alone; the gear's modules use it through this name.
"""

from continuation.io import *  # noqa: F401,F403
from continuation.io import __all__  # noqa: F401
