"""How a continuation runs: one settings type for every kind of branch, and the run status.

:class:`ContinuationSettings` holds the pseudo-arclength steps and tolerances, the parameter
window, the collocation mesh of periodic orbits and the stopping rules of cycle branches. A
field left at ``None`` takes the default of the kind of branch being computed
(:data:`KIND_DEFAULTS`); :meth:`ContinuationSettings.resolved` fills them in, and the resolved
settings are saved with every branch, so a result says exactly how it was computed.

Kinds
-----
``equilibria``   equilibria in one parameter (steps in parameter units)
``cycles``       periodic orbits in one parameter (from a Hopf point, an orbit guess, a branch
                 or period-doubling point)
``hopf_curve``   Hopf points in two parameters (steps as fractions of the window)
``cycle_curve``  folds (LPC), torus (TR) and period-doubling (PD) bifurcations of cycles in two
                 parameters (steps as fractions of the window)
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass

from .checks import as_int, as_real
from .errors import ParameterError

__all__ = ["Status", "STATUS_SEVERITY", "worst_status", "ContinuationSettings",
           "KIND_DEFAULTS", "Window"]


class Status(str, enum.Enum):
    """Why a computation stopped.

    The values are plain strings, so ``status == "completed"`` works, and they are what files
    and JSON hold.
    """

    #: reached the end of the window, a terminal point (a Hopf point, a closed loop) or a
    #: stopping rule: the result is complete.
    COMPLETED = "completed"
    #: reached ``max_steps`` before the end: increase ``max_steps`` or ``ds_max``.
    MAX_STEPS = "max_steps"
    #: the corrector failed repeatedly (the message says where and why).
    FAILED = "failed"
    #: stopped by the user (KeyboardInterrupt); what was computed is kept.
    INTERRUPTED = "interrupted"

    def __str__(self) -> str:
        return self.value

    @property
    def complete(self) -> bool:
        """Whether the computation ran to its end (only then may it feed a verdict)."""
        return self is Status.COMPLETED


#: The statuses from least to most severe, the one order in which the statuses of a
#: computation's parts combine (:func:`worst_status`): an interrupted part makes the whole
#: interrupted (the user stopped it: what came after was never tried, and callers keep the
#: result as partial), a failed part makes it failed, a part at its step limit max_steps.
STATUS_SEVERITY = (Status.COMPLETED, Status.MAX_STEPS, Status.FAILED, Status.INTERRUPTED)


def worst_status(statuses) -> Status:
    """The status of a computation made of parts, the most severe of theirs in
    :data:`STATUS_SEVERITY` (interrupted > failed > max_steps > completed); completed for no
    parts. Raises ValueError for a string that is not a status."""
    return max((Status(s) for s in statuses), key=STATUS_SEVERITY.index,
               default=Status.COMPLETED)


@dataclass(frozen=True)
class Window:
    """A rectangle of two parameters: a in [a_min, a_max], b in [b_min, b_max]."""

    a_min: float
    a_max: float
    b_min: float
    b_max: float

    def __post_init__(self) -> None:
        for name in ("a_min", "a_max", "b_min", "b_max"):
            object.__setattr__(self, name, as_real(getattr(self, name), f"Window.{name}"))
        if not (self.a_min < self.a_max and self.b_min < self.b_max):
            raise ParameterError(f"window [{self.a_min}, {self.a_max}] x [{self.b_min}, "
                                 f"{self.b_max}] is empty")

    def contains(self, a: float, b: float) -> bool:
        """Inside (boundary included)?"""
        return self.a_min <= a <= self.a_max and self.b_min <= b <= self.b_max

    @property
    def scales(self) -> tuple[float, float]:
        """Widths of the window."""
        return self.a_max - self.a_min, self.b_max - self.b_min


@dataclass(frozen=True)
class ContinuationSettings:
    """Steps, tolerances, window and mesh of a continuation (``None``: the kind's default).

    Attributes
    ----------
    ds : float
        Initial step in weighted arclength (parameter units for one-parameter branches, window
        fractions for two-parameter curves).
    ds_min, ds_max : float
        Step bounds.
    max_steps : int
        Maximum number of accepted steps.
    newton_tol : float
        Newton converges when the weighted max-norm of the update is below this.
    newton_max_iter : int
        Newton iterations per corrector.
    p_min, p_max : float
        Window of the continuation parameter (one-parameter branches); the run stops on leaving
        it, with the last point placed on the boundary.
    window : Window, optional
        Window of the two parameters of a curve; the curve stops on leaving it.
    grow, shrink : float
        Step growth after an easy step (<= 3 Newton iterations) and shrink after a failure.
    locate_tol : float
        Events are located until the step-length bracket, or the iterate's distance from the
        zero estimated by the secant through the bracket, is below this fraction of ds.
    max_location_iter : int
        Iterations of the event location.
    ntst : int
        Collocation mesh intervals of periodic orbits (AUTO's NTST). For cycle curves the start
        orbit is re-discretised on this many intervals.
    ncol : int
        Collocation points per interval (AUTO's NCOL), 2..7.
    adapt_every : int
        Re-distribute the mesh every this many steps (0: never; AUTO's IAD).
    first_step : float
        Weighted size of the first step off a Hopf point or a period-doubling point.
    min_amplitude : float
        A cycle branch whose orbit shrinks below this fraction of its largest amplitude so far
        has reached a Hopf point and ends there.
    max_period : float
        A cycle branch stops when the period exceeds this (time units of the problem; the
        approach to a homoclinic orbit).
    """

    ds: float | None = None
    ds_min: float | None = None
    ds_max: float | None = None
    max_steps: int | None = None
    newton_tol: float | None = None
    newton_max_iter: int | None = None
    p_min: float | None = None
    p_max: float | None = None
    window: Window | None = None
    grow: float | None = None
    shrink: float | None = None
    locate_tol: float | None = None
    max_location_iter: int | None = None
    ntst: int | None = None
    ncol: int | None = None
    adapt_every: int | None = None
    first_step: float | None = None
    min_amplitude: float | None = None
    max_period: float | None = None

    def __post_init__(self) -> None:
        self._check()

    # ------------------------------------------------------------------ validation
    def _check(self) -> None:
        def given(name: str) -> bool:
            return getattr(self, name) is not None

        # one rule for numbers (checks.py): numpy scalars are numbers, bool and str are not
        for name in ("ds", "ds_min", "ds_max", "newton_tol", "grow", "shrink", "locate_tol",
                     "first_step", "min_amplitude", "max_period", "p_min", "p_max"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, as_real(
                    v, f"ContinuationSettings.{name}", finite=name not in ("p_min", "p_max")))
        for name in ("max_steps", "newton_max_iter", "max_location_iter", "ntst", "ncol",
                     "adapt_every"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, as_int(v, f"ContinuationSettings.{name}"))
        if self.window is not None and not isinstance(self.window, Window):
            raise ParameterError(f"ContinuationSettings.window = {self.window!r} must be a "
                                 "Window(a_min, a_max, b_min, b_max)")
        if given("ds_min") and given("ds_max") and given("ds"):
            if not (0 < self.ds_min <= abs(self.ds) <= self.ds_max):
                raise ParameterError(
                    f"continuation steps must satisfy 0 < ds_min <= |ds| <= ds_max (got "
                    f"ds_min={self.ds_min}, ds={self.ds}, ds_max={self.ds_max})")
        for name in ("ds_min", "ds_max", "first_step", "newton_tol", "locate_tol"):
            v = getattr(self, name)
            if v is not None and v <= 0:
                raise ParameterError(f"ContinuationSettings.{name} = {v!r} must be > 0")
        if given("p_min") and given("p_max") and not self.p_min < self.p_max:
            raise ParameterError(f"continuation window p_min = {self.p_min} must be below "
                                 f"p_max = {self.p_max}")
        for name in ("max_steps", "newton_max_iter"):
            v = getattr(self, name)
            if v is not None and v < 1:
                raise ParameterError(f"ContinuationSettings.{name} = {v!r} must be >= 1 "
                                     "(max_steps and newton_max_iter must be >= 1)")
        if given("ntst") and self.ntst < 4:
            raise ParameterError(f"ntst = {self.ntst} must be >= 4 (mesh intervals)")
        if given("ncol") and not 2 <= self.ncol <= 7:
            raise ParameterError(f"ncol = {self.ncol} must be in [2, 7]")
        if given("adapt_every") and self.adapt_every < 0:
            raise ParameterError(f"adapt_every = {self.adapt_every} must be >= 0")

    # ------------------------------------------------------------------ defaults
    def resolved(self, kind: str) -> "ContinuationSettings":
        """A copy with every ``None`` field replaced by the default of ``kind``."""
        try:
            defaults = KIND_DEFAULTS[kind]
        except KeyError:
            raise ParameterError(f"unknown kind of continuation {kind!r}; choose one of "
                                 f"{sorted(KIND_DEFAULTS)}") from None
        values = {f.name: (getattr(self, f.name) if getattr(self, f.name) is not None
                           else defaults.get(f.name))
                  for f in dataclasses.fields(self)}
        ds = values["ds"]
        # a step outside the bounds is brought inside (as the first step off a Hopf point is)
        values["ds"] = math.copysign(min(max(abs(ds), values["ds_min"]), values["ds_max"]), ds)
        return ContinuationSettings(**values)

    def window_or_raise(self, what: str) -> "Window":
        """The window of a two-parameter curve (``what``: e.g. 'a Hopf curve', in the error),
        or a :class:`ParameterError` saying it needs one."""
        if self.window is None:
            raise ParameterError(f"{what} needs settings.window = Window(a_min, a_max, b_min, "
                                 "b_max)")
        return self.window

    def replace(self, **changes) -> "ContinuationSettings":
        """A copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)

    def merged(self, other: "ContinuationSettings | None") -> "ContinuationSettings":
        """These settings with the fields that ``other`` sets (not None) taken from it."""
        if other is None:
            return self
        return dataclasses.replace(self, **{f.name: getattr(other, f.name)
                                            for f in dataclasses.fields(other)
                                            if getattr(other, f.name) is not None})


_COMMON = dict(ds_min=1e-7, max_steps=2000, newton_tol=1e-8, newton_max_iter=8,
               p_min=-math.inf, p_max=math.inf, grow=1.4, shrink=0.5, locate_tol=1e-7,
               max_location_iter=40, ntst=40, ncol=4, adapt_every=3, first_step=0.05,
               min_amplitude=0.03, max_period=1e3)

#: Defaults of each kind of continuation (fields not listed are the same for all kinds).
KIND_DEFAULTS: dict[str, dict] = {
    "equilibria": {**_COMMON, "ds": 1.0, "ds_max": 5.0},
    "cycles": {**_COMMON, "ds": 0.5, "ds_max": 2.0},
    "hopf_curve": {**_COMMON, "ds": 0.005, "ds_max": 0.01, "max_steps": 4000,
                   "newton_tol": 1e-9, "newton_max_iter": 10},
    "cycle_curve": {**_COMMON, "ds": 0.005, "ds_max": 0.03, "max_steps": 500,
                    "newton_tol": 1e-7, "newton_max_iter": 15, "adapt_every": 5,
                    "ntst": 25},
}
