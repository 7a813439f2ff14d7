"""How the report names numbers in words (labels of metrics, table headings)."""

from __future__ import annotations

import math

__all__ = ["fz_words", "mu_words", "sci"]


def sci(x: float) -> str:
    """A round number the way the paper writes it: 200000 -> '2e5', 350 -> '350'."""
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    e = int(math.floor(math.log10(abs(x))))
    m = x / 10 ** e
    if e >= 4 and abs(m - round(m, 2)) < 1e-9:
        return f"{round(m, 2):g}e{e}"
    return f"{x:g}"


def fz_words(Fz: float) -> str:
    """'Fz 2e5 N'."""
    return f"Fz {sci(Fz)} N"


def mu_words(mu: float) -> str:
    """'mu 24 deg'."""
    return f"mu {mu:g} deg"
