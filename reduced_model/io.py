"""Atomic file writing and (de)serialisation of result dataclasses.

The implementation lives with the continuation engine (:mod:`continuation.io`), which must
stand alone; the gear's modules use it through this name, and it names the program in its
messages about foreign or newer files ("not a result saved by mlg-shimmy").
"""

from continuation.io import *  # noqa: F401,F403
from continuation.io import __all__  # noqa: F401
from continuation.io import set_program_name

set_program_name("mlg-shimmy")
