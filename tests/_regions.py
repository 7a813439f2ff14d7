"""Shared pieces of the synthetic region tests: the (V, Fz) window of the atlas and a
straight curve across it."""

from __future__ import annotations

import numpy as np

from continuation import Window

WINDOW = Window(0.05, 350.0, 0.0, 1e6)


class VerticalLine:
    """A curve of the arrangement: V = v0 [m/s] across the whole Fz window."""

    def __init__(self, v0: float) -> None:
        self.a = np.array([v0, v0])
        self.b = np.array([0.0, 1e6])
        self.closed = False
