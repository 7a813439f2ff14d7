"""When a two-parameter curve of equilibria stops: it left the window, or it closed on itself.

One rule for the Hopf curves (both systems) and the fold curves. A curve has closed when it
comes back to within 1.5 ds_max (window units) of its first point, after having been more than
5 ds_max away, *travelling the way it started* (the cosine of the angle between its direction
in (a, b) there and at the start above 0.5). The direction matters: near a Bogdanov-Takens
point that is also a cusp of the fold curve, a Hopf curve runs back past its start on another
leg, in the opposite direction, and was taken for closed there (issue 24, demo ``ab`` at
(e^-2, 1)).
"""

from __future__ import annotations

import math

import numpy as np

from .settings import Window

__all__ = ["CurveWatch"]


class CurveWatch:
    """Watches the accepted points of a curve in ``params`` inside ``window``.

    Attributes
    ----------
    stop : str or None
        Why the curve stops (None while it goes on).
    closed : bool
        Whether it closed on itself.
    """

    def __init__(self, window: Window, params: tuple[str, str], ds_max: float) -> None:
        self.window, self.params, self.ds_max = window, params, float(ds_max)
        self.scales = window.scales
        self.start: tuple[float, float] | None = None
        self.start_dir: np.ndarray | None = None
        self.left = False
        self.stop: str | None = None
        self.closed = False

    def _direction(self, t_ab: np.ndarray | None) -> np.ndarray | None:
        if t_ab is None:
            return None
        d = np.asarray(t_ab, float)[-2:] / np.asarray(self.scales, float)
        nd = float(np.linalg.norm(d))
        return d / nd if nd > 0 and math.isfinite(nd) else None

    def __call__(self, a: float, b: float, t_ab: np.ndarray | None = None) -> None:
        """Take the accepted point (a, b) with the curve's tangent ``t_ab`` there (its last two
        entries are the components in a and b; None if unknown)."""
        if self.start is None:
            self.start, self.start_dir = (a, b), self._direction(t_ab)
            return
        if not self.window.contains(a, b):
            self.stop = (f"left the window at ({self.params[0]}, {self.params[1]}) = "
                         f"({a:.6g}, {b:.6g})")
            return
        sa, sb = self.scales
        dist = math.hypot((a - self.start[0]) / sa, (b - self.start[1]) / sb)
        if dist > 5 * self.ds_max:
            self.left = True
        elif self.left and dist < 1.5 * self.ds_max:
            here = self._direction(t_ab)
            if here is not None and self.start_dir is not None \
                    and float(here @ self.start_dir) <= 0.5:
                return          # passing its start on another leg, not closing
            self.stop = "the curve closed on itself"
            self.closed = True
