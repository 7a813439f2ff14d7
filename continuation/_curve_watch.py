"""When a two-parameter curve stops: it left the window, or it closed on itself.

The one home of these rules, for the Hopf curves (both systems), the fold curves and the curves
of cycles (LPC, TR, PD). A curve has closed when it comes back to its first point *travelling
the way it started*, after having been away from it. "Back" and "away" are measured in window
units against a length of the curve's own steps:

* curves of equilibria (the default): back within 1.5 ds_max after having been more than
  5 ds_max away, and the way it started means the cosine of the angle between its direction in
  (a, b) there and at the start above 0.5. The direction matters: near a Bogdanov-Takens point
  that is also a cusp of the fold curve, a Hopf curve runs back past its start on another leg,
  in the opposite direction, and was taken for closed there (issue 24, demo ``ab`` at
  (e^-2, 1)).
* curves of cycles (``chords=True``): their steps are in the weighted norm of the whole orbit,
  so in (a, b) they can be far shorter than ds_max (a loop as small as the torus curve's at
  mu = 90 deg is a dozen chords round), and the rule compares with the last chord h itself:
  closed when the last chord passes within 0.25 h of the start after the curve went more than
  2 h away and more than 4 h along, its direction having a positive component along the
  first chord's, and ``same`` (the caller's check that the orbit is the start's, e.g. its
  period within 2 %) holds: not a crossing of the projection, nor a second branch leaving a
  cusp of the projection back past the start (at mu = 0 deg a torus curve does so within
  1e-4 of the window).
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

    def __init__(self, window: Window, params: tuple[str, str], ds_max: float, *,
                 chords: bool = False) -> None:
        self.window, self.params, self.ds_max = window, params, float(ds_max)
        self.scales = window.scales
        self.chords = bool(chords)
        self.start: tuple[float, float] | None = None
        self.start_dir: np.ndarray | None = None
        self.left = False
        self.stop: str | None = None
        self.closed = False
        # the chord rule's state: the previous point and the first step (window units, from
        # the start), the farthest distance from the start and the length travelled
        self._prev, self._d0 = (0.0, 0.0), None
        self._far = self._path = 0.0

    def _direction(self, t_ab: np.ndarray | None) -> np.ndarray | None:
        if t_ab is None:
            return None
        d = np.asarray(t_ab, float)[-2:] / np.asarray(self.scales, float)
        nd = float(np.linalg.norm(d))
        return d / nd if nd > 0 and math.isfinite(nd) else None

    def __call__(self, a: float, b: float, t_ab: np.ndarray | None = None) -> None:
        """Take the accepted point (a, b) with the curve's tangent ``t_ab`` there (its last two
        entries are the components in a and b; None if unknown)."""
        if self.begin(a, b, t_ab) or self.outside(a, b):
            return
        self.check_closed(a, b, t_ab)

    def begin(self, a: float, b: float, t_ab: np.ndarray | None = None) -> bool:
        """Take (a, b) as the first point if there is none yet (True then)."""
        if self.start is not None:
            return False
        self.start, self.start_dir = (a, b), self._direction(t_ab)
        return True

    def outside(self, a: float, b: float) -> bool:
        """Whether (a, b) has left the window (the curve then stops there)."""
        if self.window.contains(a, b):
            return False
        self.stop = (f"left the window at ({self.params[0]}, {self.params[1]}) = "
                     f"({a:.6g}, {b:.6g})")
        return True

    def check_closed(self, a: float, b: float, t_ab: np.ndarray | None = None,
                     same: bool = True) -> None:
        """The closure rule at the accepted point (a, b) (after :meth:`begin` and
        :meth:`outside`); ``same``: whether the point's state is the start's, for the chord
        rule (ignored by the default rule)."""
        if self.chords:
            self._check_closed_by_chords(a, b, same)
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

    def _check_closed_by_chords(self, a: float, b: float, same: bool) -> None:
        sa, sb = self.scales
        cur = ((a - self.start[0]) / sa, (b - self.start[1]) / sb)
        prev, self._prev = self._prev, cur
        h = math.hypot(cur[0] - prev[0], cur[1] - prev[1])
        self._far = max(self._far, math.hypot(*cur))
        self._path += h
        if self._d0 is None:
            self._d0 = cur
        if self._far > 2.0 * h and self._path > 4.0 * h and h > 0.0:
            d0 = self._d0
            same_way = (cur[0] - prev[0]) * d0[0] + (cur[1] - prev[1]) * d0[1] > 0.0
            if same and same_way and _segment_distance(prev, cur) < 0.25 * h:
                self.stop = "the curve closed on itself"
                self.closed = True


def _segment_distance(p: tuple[float, float], q: tuple[float, float]) -> float:
    """Distance from the origin to the segment from p to q."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    d2 = dx * dx + dy * dy
    t = 0.0 if d2 == 0.0 else min(1.0, max(0.0, -(p[0] * dx + p[1] * dy) / d2))
    return math.hypot(p[0] + t * dx, p[1] + t * dy)
