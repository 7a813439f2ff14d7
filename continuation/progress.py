"""Progress of a continuation run that tracks the work: the fraction of the parameter window
covered, not a count towards the step limit.

A branch in one parameter reports how much of its window ``[p_min, p_max]`` it has covered
(the distance travelled in the parameter, capped at the window's width: a branch that turns
at a fold covers ground twice, and one that ends early stops short of 100 %). A curve in two
parameters has no fixed length; it reports its points and where it is.

On a terminal the progress is a tqdm bar; otherwise (output redirected to a file or a pipe)
it is a plain line on stderr at the first point, then at most once per ``interval`` of
wall-clock time, and at the end, so a redirected run is never silent for minutes::

    cycles in a: 42% of [0.05, 350] (a = 147.2), 96 points, 12.4 s
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

__all__ = ["Progress"]


class Progress:
    """Progress of one run (see the module docstring).

    Parameters
    ----------
    desc : str
        What runs, e.g. ``'cycles in V'``.
    lo, hi : float, optional
        The window of the continuation parameter; ``None`` (or not finite) for a run without
        one (a curve), which then counts points.
    describe : callable, optional
        ``value -> str`` for the current position (default ``'value'``).
    stream : file, optional
        Where the lines go (default ``sys.stderr``).
    interval : float
        Wall-clock time between two lines when not on a terminal (in s, as time.monotonic).
    """

    def __init__(self, desc: str, lo: float | None = None, hi: float | None = None, *,
                 describe: Callable[[float], str] | None = None, stream: TextIO | None = None,
                 interval: float = 5.0) -> None:
        self.desc = desc
        finite = lo is not None and hi is not None and math.isfinite(lo) and math.isfinite(hi)
        self.lo, self.hi = (float(lo), float(hi)) if finite else (None, None)
        self.width = (self.hi - self.lo) if finite and self.hi > self.lo else None
        self.describe = describe or (lambda v: f"{v:.6g}")
        self.stream = stream if stream is not None else sys.stderr
        self.interval = float(interval)
        self.points = 0
        self.covered = 0.0
        self.last: float | None = None
        self.t0 = time.monotonic()
        self._t_line = self.t0
        self._bar: Any = None
        try:
            tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            tty = False
        if tty:
            from tqdm.auto import tqdm

            self._bar = tqdm(total=100.0 if self.width else None, desc=desc,
                             unit="%" if self.width else "pt", file=self.stream,
                             bar_format=("{l_bar}{bar}| {n:.0f}% [{elapsed}<{remaining}{postfix}]"
                                         if self.width else None))

    # ------------------------------------------------------------------ updates
    @property
    def fraction(self) -> float:
        """Covered fraction of the window in [0, 1] (nan without a window)."""
        if not self.width:
            return math.nan
        return min(1.0, self.covered / self.width)

    def update(self, value: float) -> None:
        """One accepted point at parameter ``value``."""
        self.points += 1
        value = float(value)
        if self.last is not None and math.isfinite(value) and math.isfinite(self.last):
            self.covered += abs(value - self.last)
        self.last = value
        if self._bar is not None:
            if self.width:
                self._bar.n = 100.0 * self.fraction
            else:
                self._bar.n = self.points
            self._bar.set_postfix_str(self.describe(value), refresh=False)
            self._bar.refresh()
            return
        now = time.monotonic()
        if self.points == 1 or now - self._t_line >= self.interval:   # a line at the start
            self._t_line = now
            self._line()

    def _line(self, tail: str = "") -> None:
        where = f" ({self.describe(self.last)})" if self.last is not None else ""
        share = (f": {100.0 * self.fraction:.0f}% of [{self.lo:.6g}, {self.hi:.6g}]"
                 if self.width else ":")
        try:
            self.stream.write(f"{self.desc}{share}{where}, {self.points} points, "
                              f"{time.monotonic() - self.t0:.1f} s{tail}\n")
            self.stream.flush()
        except (OSError, ValueError):
            pass            # a closed stream: progress is never worth failing a run for

    def callback(self, pt: Any) -> None:
        """For :func:`~.palc.palc`'s ``progress``: the point's last component is the
        parameter."""
        self.update(float(pt.y[-1]))

    def close(self, status: str = "") -> None:
        """End the progress (a last line when not on a terminal)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
            return
        self._line(f" - {status}" if status else " - done")
