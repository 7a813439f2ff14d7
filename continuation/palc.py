"""Pseudo-arclength continuation (PALC): the driver shared by equilibria and periodic orbits.

A curve of solutions of F(y) = 0, F: R^(N+1) -> R^N, is followed from a point y0 along the
tangent t (the null vector of DF, oriented by the previous tangent). Each step predicts
y_pred = y + ds t and corrects with Newton's method on

    F(y) = 0,    t^T W (y - y_k) - ds = 0,

with W a diagonal weight (so that states, periods and parameters of different units enter the
arclength sensibly); a problem that also gives its residual alone is corrected by the
Newton-chord method instead (one Jacobian per step, at the prediction; see :func:`_correct`).
The step adapts to the Newton iteration count and is halved after a failure. After every
accepted step, user test functions are evaluated; a sign change is located on the step
length (inverse quadratic interpolation where it stays inside the bracket, Illinois secant
steps otherwise), re-solving the corrector from the previous point, and reported as an event.
A step that leaves the parameter window is replaced by one corrector with the parameter fixed
on the boundary.

The driver is model-agnostic: it only sees callables (residual/Jacobian, bordered linear
solve, test functions). It keeps every accepted point when it stops - at the end of the
parameter window, at the step limit, on repeated Newton failures (with a message saying where
and why) or on KeyboardInterrupt.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from . import interrupt
from ._newton_kernels import chord_rhs as _chord_rhs, chord_update as _chord_update
from .errors import ConvergenceError, ParameterError
from .interrupt import is_interrupt
from .settings import ContinuationSettings, Status

#: Exceptions of a numerical failure in a corrector (a step is retried with a smaller one):
#: ArithmeticError covers a ZeroDivisionError or OverflowError from compiled code.
_NUMERICAL = (ConvergenceError, np.linalg.LinAlgError, ValueError, RuntimeError,
              ArithmeticError)

__all__ = ["PALCProblem", "PALCPoint", "PALCEvent", "PALCResult", "palc", "point_counter"]


@dataclass
class PALCProblem:
    """The callables the driver needs.

    Attributes
    ----------
    residual_jacobian : callable
        ``y -> (F (N,), DF)``; DF is anything ``solve`` accepts.
    solve : callable
        ``(DF, t, rhs) -> z`` solving the bordered system [DF; t^T W] z = rhs (N+1).
    weights : ndarray (N+1,)
        Diagonal arclength weights W.
    param_index : int
        Position of the continuation parameter in y.
    tests : callable, optional
        ``(y, DF, t) -> (values (m,), aux)`` (t = oriented unit tangent): test functions whose
        sign changes are events, and any per-point data to store (eigenvalues, multipliers,
        ...).
    test_names : sequence of str
        Names of the test functions (event types).
    accept : callable, optional
        ``(y, DF) -> y`` called after each accepted step, after its events are located (e.g.
        update a phase reference or adapt a mesh); returns the point, or a new array for a
        re-discretised one (then its Jacobian and test functions are evaluated anew).
    describe : callable, optional
        ``y -> str``: where a point is, for messages (e.g. 'a = 12.3').
    on_accept : callable, optional
        ``point -> None`` called after a point has been appended (e.g. to update the reference
        that test functions compare against).
    reuse_jacobian : bool
        After Newton has converged, use the Jacobian of the last iterate for the tangent and
        the test functions instead of evaluating it once more (the difference is of the size
        of the last update).
    skip_event : callable, optional
        ``(name, names of all tests that change sign in the step, points so far, new point)
        -> bool``: True for an event in the step to the new point that the driver will
        certainly drop; it is not located (e.g. on cycle branches a BP in the step of a fold,
        which moves a multiplier through +1 too: its location does not converge and is the
        most expensive).
    residual : callable, optional
        ``y -> F (N,)`` alone. With it the corrector is a Newton-chord method (as AUTO-07p's
        NWTN): the Jacobian is evaluated and factorised at the prediction only, the later
        iterations reuse that factorisation (a residual and a substitution each), and the
        Jacobian is evaluated once more at the converged point for its tangent and test
        functions (see :func:`_correct` for when it falls back to Newton's method).
    transfer : callable, optional
        ``v -> v`` on the discretisation ``accept`` has just switched to (e.g. a tangent
        interpolated onto a new collocation mesh). With it a re-discretised point keeps the
        test values and auxiliary data of the converged point and its tangent is transferred,
        instead of the Jacobian being evaluated at the interpolated point, which is not a
        solution of the new discretisation (next to a fold its tangent can then point the
        other way, and the fold is never detected).
    newton_update : callable, optional
        ``(y, y_prev, t, w, ds) -> (DF, upd, rel, finite)``: one iteration of Newton's method
        in one call - DF from ``residual_jacobian(y)``, the bordered system [DF; t^T W] dy =
        (-F, ds - (W t) . (y - y_prev)) solved by ``solve``, y += dy in place - with the
        sizes of the update (those of the loop's own steps; ``finite`` False, y unchanged,
        where F is not finite). A problem whose evaluation and solve are compiled gives it to
        save the calls between them (a compiled model's equilibria); the Newton loop, its stop and
        its messages stay the driver's.
    chord : callable, optional
        ``(DF, y_pred, y_prev, t, w, ds, F, tol, max_iter, reach, strict, max_rate,
        chord_error) -> (y, iterations, last update, DF) | None | NotImplemented``: the
        whole Newton-chord iteration of :func:`_newton_chord` in one call (its updates, tests
        and iteration count, step by step: a problem whose residual and substitutions are
        compiled together with its right-hand side), with DF = ``residual_jacobian(y)``'s
        Jacobian at the converged y; None where it does not converge as it should,
        NotImplemented where it cannot run (the driver's loop then does). F may be None:
        the residual at y_pred, not yet evaluated (the call evaluates it as ``residual``
        does).
    reuse_factorisation : bool
        With ``residual``: a step whose predecessor was corrected in at most two (Newton)
        iterations is corrected first by the Newton-chord method with the predecessor's own
        Jacobian (evaluated at the accepted point for its tangent and test functions, and
        factorised with the border row of the step to it; ``solve`` and ``chord`` are given
        the predecessor's tangent as the new row), as ``_correct``'s ``chord``, instead of
        a Jacobian evaluated and factorised at the prediction; where that does not converge
        as a chord iteration should, the step is corrected as without it. One Jacobian
        evaluation and factorisation per step instead of two, for a chord iteration more
        at times; the points differ from those without it by less than the tolerance. Not
        after a re-discretisation (``accept`` returned a new array).
    """

    residual_jacobian: Callable[[np.ndarray], tuple[np.ndarray, Any]]
    solve: Callable[[Any, np.ndarray, np.ndarray], np.ndarray]
    weights: np.ndarray
    param_index: int
    tests: Callable[[np.ndarray, Any, np.ndarray], tuple[np.ndarray, Any]] | None = None
    test_names: Sequence[str] = ()
    accept: Callable[[np.ndarray, Any], np.ndarray] | None = None
    describe: Callable[[np.ndarray], str] = field(default=lambda y: "")
    on_accept: Callable[["PALCPoint"], None] | None = None
    reuse_jacobian: bool = True
    skip_event: Callable[[str, set[str], list["PALCPoint"], "PALCPoint"], bool] | None = None
    residual: Callable[[np.ndarray], np.ndarray] | None = None
    transfer: Callable[[np.ndarray], np.ndarray] | None = None
    newton_update: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float],
                            tuple[Any, float, float, bool]] | None = None
    chord: Callable[..., Any] | None = None
    reuse_factorisation: bool = False


@dataclass
class PALCPoint:
    """An accepted point: solution y, tangent t, test values and auxiliary data."""

    y: np.ndarray
    t: np.ndarray
    tests: np.ndarray
    aux: Any
    ds: float
    newton_iter: int


@dataclass
class PALCEvent:
    """A located sign change of test function ``name`` between points index-1 and index."""

    name: str
    index: int
    point: PALCPoint
    bracket: tuple[float, float]
    residual: float
    converged: bool


@dataclass
class PALCResult:
    """Points (in order), events, and why the run stopped."""

    points: list[PALCPoint]
    events: list[PALCEvent]
    status: Status
    message: str


def point_counter(enabled: bool, total: int, desc: str):
    """Progress of a curve (no fixed length: its points and where it is, see
    :mod:`.progress`; ``total``, the step limit, is not a measure of the work), and the
    callback that advances it.

    Returns ``(bar, callback)``, both None when ``enabled`` is False; close the bar when done.
    """
    if not enabled:
        return None, None
    from .progress import Progress

    bar = Progress(desc)
    return bar, bar.callback


def _wnorm(z: np.ndarray, w: np.ndarray) -> float:
    """The weighted norm sqrt(sum w z^2)."""
    return math.sqrt(_wdot(z, w, z))


@numba.njit(cache=True)
def _wdot(a: np.ndarray, w: np.ndarray, b: np.ndarray) -> float:  # pragma: no cover - compiled
    """sum_i a_i w_i b_i (one pass, no temporaries)."""
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * w[i] * b[i]
    return s


def _tangent(prob: PALCProblem, DF: Any, t_prev: np.ndarray) -> np.ndarray:
    """The unit tangent (in the weighted norm) at the point with Jacobian DF: the solution of
    [DF; t_prev^T W] t = e_(N+1), scaled and oriented along t_prev."""
    rhs = np.zeros(t_prev.size)
    rhs[-1] = 1.0
    t = prob.solve(DF, t_prev, rhs)
    _orient(t, prob.weights, t_prev)
    return t


@numba.njit(cache=True)
def _orient(t: np.ndarray, w: np.ndarray, t_prev: np.ndarray) -> None:  # pragma: no cover
    """t <- t / sqrt(t^T W t), negated where then t^T W t_prev < 0 (in place; the arithmetic
    of ``t = t / _wnorm(t, w)``, then ``t = -t``)."""
    nrm = math.sqrt(_wdot(t, w, t))
    for i in range(t.shape[0]):
        t[i] = t[i] / nrm
    if _wdot(t, w, t_prev) < 0:
        for i in range(t.shape[0]):
            t[i] = -t[i]


#: The chord iterations of the Newton-chord corrector must shrink their update by at least
#: this factor each (after a Newton update at a good prediction they shrink it by 1e-3 or so).
_CHORD_MAX_RATE = 0.25

#: The chord iterations stop when the estimated remaining error (the last update times
#: rate / (1 - rate)) is below this fraction of the Newton tolerance (and the update below 100
#: times it): their points are then as accurate as Newton's, whose error after an update below
#: the tolerance is quadratically small.
_CHORD_ERROR = 0.05


def _correct(prob: PALCProblem, y_pred: np.ndarray, y_prev: np.ndarray, t_prev: np.ndarray,
             ds: float, settings: ContinuationSettings, chord: Any = None,
             reach: float | None = None, strict: bool = False, max_iter: int | None = None
             ) -> tuple[np.ndarray, Any, int, float, bool]:
    """Correct y_pred onto [F(y); t^T W (y - y_prev) - ds] = 0.

    With ``prob.residual`` the Newton-chord method is tried first (one Jacobian, at the
    prediction; or ``chord``, a Jacobian already evaluated near y_pred, e.g. at the previous
    iterate of an event location, whose bordered factorisation with the same row t_prev is
    then reused). It is accepted only where it converges as a chord iteration should: every
    chord update smaller than the previous by ``_CHORD_MAX_RATE``, within Newton's iteration
    budget, and ending no further from the prediction than the step itself (or than
    ``reach``, for a border row that is not the arclength's); with ``strict`` the chord
    iterations go on until the update itself, not only the estimated error, is below
    ``_CHORD_ERROR`` x the tolerance (one iteration more, for a point that ends a branch).
    Otherwise - and without ``prob.residual`` - Newton's method from the prediction (reusing
    the Jacobian already evaluated there), so that a hard step is corrected exactly as before.
    ``max_iter`` replaces ``settings.newton_max_iter`` (a start or an event location allows
    more iterations than a step).

    Returns
    -------
    tuple
        ``(y, DF, iterations, last update, exact)``: ``exact`` is True when DF was evaluated
        at y itself (after the Newton-chord method, or with ``prob.reuse_jacobian`` False),
        False when it is the Jacobian of the last Newton iterate. After the Newton-chord
        method, ``iterations`` is the count Newton's method would have needed (estimated
        from the first two updates, see :func:`_newton_count`): the step control is Newton's.
    """
    first = None
    if max_iter is None:
        max_iter = settings.newton_max_iter
    if prob.residual is not None and chord is not None:
        # (F = None: the residual at y_pred is evaluated by prob.chord itself, or by
        # _newton_chord's own loop)
        out = _newton_chord(prob, y_pred, y_prev, t_prev, ds, settings, None, chord, reach,
                            strict, max_iter)
        if out is not None:
            return out
    if prob.residual is not None:
        F, DF = prob.residual_jacobian(y_pred)
        first = (F, DF)
        out = _newton_chord(prob, y_pred, y_prev, t_prev, ds, settings, F, DF, reach, strict,
                            max_iter)
        if out is not None:
            return out
    y = y_pred.copy()
    w = prob.weights
    rhs = np.empty(y.size)
    upd = math.inf
    for it in range(1, max_iter + 1):
        if first is None and prob.newton_update is not None:
            # the steps below in one call
            DF, upd, rel, finite = prob.newton_update(y, y_prev, t_prev, w, ds)
        else:
            if first is not None:
                (F, DF), first = first, None
            else:
                F, DF = prob.residual_jacobian(y)
            # rhs: (-F, ds - t W (y - y_prev))
            finite = _chord_rhs(np.asarray(F, dtype=float), w, t_prev, y, y_prev, ds, rhs)
            if finite:
                upd, rel = _chord_update(y, prob.solve(DF, t_prev, rhs), w)      # y += dy
        if not finite:
            raise ConvergenceError("non-finite residual")
        if not math.isfinite(upd):
            raise ConvergenceError("non-finite Newton update")
        if _small(upd, rel, settings.newton_tol):
            if not prob.reuse_jacobian:
                F, DF = prob.residual_jacobian(y)
                return y, DF, it, upd, True
            # else: the Jacobian of the last iterate differs from that at y by O(|dy|), far
            # below what the tangent and the test functions need - it is not re-evaluated
            return y, DF, it, upd, False
    raise ConvergenceError(f"Newton did not converge in {max_iter} iterations "
                           f"(last update {upd:.2e})")


def _small(upd: float, rel: float, tol: float) -> bool:
    """Converged: the update below the tolerance in the weighted norm (``upd``) and, component
    by component relative to 1 + |y| (``rel``, see :func:`_chord_update`), below 100 x it."""
    return upd < tol and rel < 100 * tol


def _newton_chord(prob: PALCProblem, y_pred: np.ndarray, y_prev: np.ndarray,
                  t_prev: np.ndarray, ds: float, settings: ContinuationSettings,
                  F: np.ndarray | None, DF: Any, reach: float | None = None,
                  strict: bool = False, max_iter: int | None = None
                  ) -> tuple[np.ndarray, Any, int, float, bool] | None:
    """The Newton-chord iteration of :func:`_correct` from the residual F (None: not yet
    evaluated) and Jacobian DF at the prediction (at most ``max_iter`` updates, by default
    ``settings.newton_max_iter``); None where it does not converge as it should."""
    w = prob.weights
    tol = settings.newton_tol
    if max_iter is None:
        max_iter = settings.newton_max_iter
    if prob.chord is not None:
        out = prob.chord(DF, y_pred, y_prev, t_prev, w, ds, F, tol, max_iter, reach, strict,
                         _CHORD_MAX_RATE, _CHORD_ERROR)
        if out is None:
            return None
        if out is not NotImplemented:
            y, nit, upd, DF = out
            return y, DF, nit, upd, True
    if F is None:
        F = prob.residual(y_pred)
    y = y_pred.copy()
    rhs = np.empty(y.size)
    updates: list[float] = []
    for it in range(1, max_iter + 1):
        if it > 1:
            F = prob.residual(y)
        if not _chord_rhs(F, w, t_prev, y, y_prev, ds, rhs):
            return None                         # a non-finite residual
        dy = prob.solve(DF, t_prev, rhs)
        # y += dy; upd = max |dy| sqrt(w) (inf if not finite); rel = max |dy| / (1 + |y|)
        upd, rel = _chord_update(y, dy, w)
        if not math.isfinite(upd):
            return None
        if it == 1:
            if _small(upd, rel, tol):           # Newton's own stop after one update
                return _at(prob, y, 1, upd)
        else:
            rate = upd / updates[-1]
            if rate > _CHORD_MAX_RATE:
                return None
            # the error left after this update is about rate / (1 - rate) times the update (the
            # chord iteration converges linearly; after the Newton update at the prediction its
            # rate is about K |y_pred - y|, which the first two updates estimate): below
            # _CHORD_ERROR x the tolerance, the iterate is as accurate as Newton's final one
            left = rate / (1.0 - rate)
            if (upd < (_CHORD_ERROR if strict else 100) * tol
                    and _small(upd * left, rel * left, _CHORD_ERROR * tol)):
                if _wnorm(y - y_pred, w) > (abs(ds) if reach is None else reach):
                    return None                 # converged, but far from the prediction
                return _at(prob, y, min(it, _newton_count(updates + [upd], tol)), upd)
        updates.append(upd)
    return None


def _at(prob: PALCProblem, y: np.ndarray, nit: int, upd: float
        ) -> tuple[np.ndarray, Any, int, float, bool]:
    """The corrector's result with the Jacobian evaluated at y itself."""
    _, DF = prob.residual_jacobian(y)
    return y, DF, nit, upd, True


def _newton_count(updates: list[float], tol: float) -> int:
    """The iterations Newton's method would have taken from the same prediction, for the step
    control (which is Newton's), from the updates of a Newton-chord correction with one
    Jacobian: the first update is Newton's, the second equals Newton's second to second
    order; Newton's later ones follow u_(k+1) = K u_k^2 with K = u_2 / u_1^2."""
    u1 = updates[0]
    if u1 < tol or len(updates) < 2:
        return 1
    u = updates[1]
    k = 2
    K = u / (u1 * u1)
    while u >= tol and k < 64:
        u = K * u * u
        k += 1
    return k


def palc(prob: PALCProblem, y0: np.ndarray, t0: np.ndarray, settings: ContinuationSettings,
         *, progress: Callable[[PALCPoint], None] | None = None, max_failures: int = 60,
         stop: Callable[[], str | None] | None = None,
         predict_first: bool = False, keep_start: bool = False,
         quiet_start: bool = False) -> PALCResult:
    """Continue from the solution y0 along the initial direction t0.

    Parameters
    ----------
    prob : PALCProblem
        Callables of the curve.
    y0 : ndarray (N+1,)
        A solution (F(y0) = 0 within tolerance; it is corrected once with t0 as the border).
    t0 : ndarray (N+1,)
        Initial direction (its sign sets the direction of continuation).
    settings : ContinuationSettings
        Steps, tolerances, parameter window.
    progress : callable, optional
        Called with every accepted point.
    max_failures : int
        Consecutive corrector failures (each halving the step) before giving up.
    stop : callable, optional
        Called after every accepted point; a returned string ends the run (status
        'completed') with that reason.
    predict_first : bool
        Do not correct y0 itself (it may be a singular point, e.g. a Hopf point as a trivial
        cycle): the first stored point is the corrected prediction y0 + ds t0.
    keep_start : bool
        With ``predict_first``: store y0 itself (a solution, e.g. a branch point) as the first
        point, with t0 as its tangent; no event is detected in the step off it.
    quiet_start : bool
        Without ``predict_first``: no event is detected in the step off the (corrected) first
        point (its test values are stored as nan) - a start at a special point, e.g. at a fold
        with the fold's tangent as t0, where a test function is zero and its sign noise.

    Returns
    -------
    PALCResult
        Never raises on a numerical failure after the first point: the status says what
        happened and ``points`` holds everything accepted so far. A KeyboardInterrupt (also
        one raised inside compiled code) ends the run with status ``interrupted``.
    """
    if any(getattr(settings, f) is None for f in ("ds", "ds_min", "ds_max", "max_steps",
                                                   "newton_tol", "newton_max_iter")):
        raise ValueError("palc needs resolved settings (ContinuationSettings.resolved(kind))")
    w = prob.weights
    pi = prob.param_index
    t0 = t0 / _wnorm(t0, w)
    if predict_first:
        ds0 = abs(settings.ds)
        for _ in range(12):
            try:
                y, DF, it0, _, _ = _correct(prob, y0 + ds0 * t0, y0, t0, ds0, settings)
                break
            except _NUMERICAL:
                ds0 *= 0.5
        else:
            raise ConvergenceError("the first step off the starting point did not converge",
                                   where=prob.describe(y0))
    else:
        # the start may come from another discretisation (a branch's orbit re-meshed for a
        # curve, a simulated orbit): its corrector gets three times the iterations of a step
        y, DF, it0, _, _ = _correct(prob, y0, y0, t0, 0.0, settings,
                                    max_iter=3 * settings.newton_max_iter)
    t = _tangent(prob, DF, t0)
    tv, aux = prob.tests(y, DF, t) if prob.tests else (np.zeros(0), None)
    pts = []
    if predict_first and keep_start:
        F0, DF0 = prob.residual_jacobian(y0)
        tv0, aux0 = prob.tests(y0, DF0, t0) if prob.tests else (np.zeros(0), None)
        pts.append(PALCPoint(y=np.array(y0, dtype=float), t=t0.copy(),
                             tests=np.full(np.size(tv0), np.nan), aux=aux0, ds=0.0,
                             newton_iter=0))
        _accepted(prob, pts[-1], progress)
    tv = np.asarray(tv, float)
    if quiet_start and not predict_first:
        tv = np.full(tv.size, np.nan)
    pts.append(PALCPoint(y=y, t=t, tests=tv, aux=aux,
                         ds=ds0 if keep_start else 0.0, newton_iter=it0))
    _accepted(prob, pts[-1], progress)
    events: list[PALCEvent] = []
    DF_keep = None
    ds = abs(settings.ds)
    failures = 0
    status: Status | None = None
    message = ""
    domain_exc: ParameterError | None = None
    try:
        while len(pts) <= settings.max_steps:
            interrupt.check()          # an interrupt absorbed elsewhere stops this run too
            if stop is not None:
                reason = stop()
                if reason:
                    status, message = Status.COMPLETED, reason
                    break
            prev = pts[-1]
            try:
                y_new, DF_new, nit, _, exact = _correct(prob, prev.y + ds * prev.t, prev.y,
                                                        prev.t, ds, settings, chord=DF_keep)
                # reject steps that turn back sharply (jumping onto another branch), and check
                # those that turn by more than 30 degrees by two half steps (a jump across a
                # fold onto another family can turn less than 60)
                t_new = _tangent(prob, DF_new, prev.t)
                turn = _wdot(t_new, w, prev.t)
                if turn < 0.5 and ds > settings.ds_min * 4:
                    raise ConvergenceError("tangent turned by more than 60 degrees")
                if turn < _CHECK_TURN_COS and ds > settings.ds_min * 4:
                    _check_by_half_steps(prob, prev, ds, y_new, settings)
            except _NUMERICAL as exc:
                failures += 1
                ds *= settings.shrink
                if isinstance(exc, ParameterError):
                    domain_exc = exc
                if ds < settings.ds_min or failures > max_failures:
                    if domain_exc is not None and _outside_domain(
                            prob, prev.y + (ds / settings.shrink) * prev.t):
                        # even the smallest step's prediction leaves the problem's domain: the
                        # branch has reached its edge (e.g. a damping that would become
                        # negative), not a numerical failure
                        status = Status.COMPLETED
                        message = (f"reached the edge of the problem's domain at "
                                   f"{prob.describe(prev.y)}: {domain_exc}")
                        break
                    status = Status.FAILED
                    message = (f"corrector failed at {prob.describe(prev.y)} with step "
                               f"{ds / settings.shrink:.3g}: {exc} (try a smaller ds_min, "
                               "more newton_max_iter or a finer mesh)")
                    break
                continue
            domain_exc = None
            failures = 0
            p_new = y_new[pi]
            out_of_window = p_new < settings.p_min or p_new > settings.p_max
            if out_of_window:
                bound = settings.p_max if p_new > settings.p_max else settings.p_min
                y_new, DF_new, nit, ds_used = _land(prob, prev, ds, p_new, bound, settings)
                if y_new is not None:
                    pt = _make_point(prob, y_new, DF_new, prev.t, ds_used, nit)
                    _detect(prob, settings, pts, pt, events)
                    pts.append(pt)
                    _accepted(prob, pt, progress)
                status = Status.COMPLETED
                message = (f"reached the end of the window at {prob.describe(pts[-1].y)}")
                break
            if prob.accept is not None and not exact:
                # the Jacobian at the accepted point itself (not at the last Newton iterate):
                # the tangent and the test functions (Floquet multipliers) need it
                _, DF_new = prob.residual_jacobian(y_new)
                t_new = None
            pt = _make_point(prob, y_new, DF_new, prev.t, ds, nit, t_new)
            # events are detected and located on the discretisation of the step, before
            # ``accept`` may change it (a new collocation mesh): their correctors start from
            # the previous point, which lives on that discretisation
            _detect(prob, settings, pts, pt, events)
            if prob.accept is not None:
                y_acc = prob.accept(y_new, DF_new)
                if y_acc is not y_new and prob.transfer is not None:
                    # re-discretised: the converged point's tests, its tangent transferred
                    t_acc = prob.transfer(pt.t)
                    t_acc = t_acc / _wnorm(t_acc, w)
                    pt = PALCPoint(y=y_acc, t=t_acc, tests=pt.tests, aux=pt.aux, ds=ds,
                                   newton_iter=nit)
                elif y_acc is not y_new:        # re-discretised: its Jacobian and tests anew
                    _, DF_acc = prob.residual_jacobian(y_acc)
                    pt = _make_point(prob, y_acc, DF_acc, prev.t, ds, nit)
            # the point's Jacobian for the next step's chord iterations (not after a
            # re-discretisation, nor after a harder correction: the next would be harder too)
            DF_keep = (DF_new if prob.reuse_factorisation and exact and pt.y is y_new
                       and nit <= 2 else None)
            pts.append(pt)
            _accepted(prob, pt, progress)
            if nit <= 3:
                ds = min(ds * settings.grow, settings.ds_max)
            elif nit >= 6:
                ds = max(ds * 0.7, settings.ds_min)
    except (KeyboardInterrupt, SystemError) as exc:
        if not is_interrupt(exc):
            status, message = _failed(prob, pts, exc)
        else:
            interrupt.note_interrupt()
            status = Status.INTERRUPTED
            message = f"interrupted by the user at {prob.describe(pts[-1].y)}"
    except Exception as exc:        # noqa: BLE001 - never raise after the first point
        status, message = _failed(prob, pts, exc)
    if status is None and stop is not None and (reason := stop()):
        status, message = Status.COMPLETED, reason
    if status is None:
        status = Status.MAX_STEPS
        message = (f"reached the step limit max_steps = {settings.max_steps} at "
                   f"{prob.describe(pts[-1].y)}: increase max_steps (or ds_max) to go further")
    return PALCResult(points=pts, events=events, status=status, message=message)


#: A step whose tangent turns by more than 30 degrees is checked by two half steps ...
_CHECK_TURN_COS = math.cos(math.radians(30.0))
#: ... which must end within this fraction of the step length of its point
_CHECK_TOL = 0.05


def _check_by_half_steps(prob: PALCProblem, prev: PALCPoint, ds: float, y_new: np.ndarray,
                         settings: ContinuationSettings) -> None:
    """Raise ConvergenceError where two half steps from prev, the second onto the step's own
    hyperplane, do not end at the step's point y_new (within ``_CHECK_TOL`` x ds): the step
    left its branch (jumped onto another family across a fold). A step that passes is kept
    as it is: the check changes nothing else."""
    h = 0.5 * ds
    y_h, DF_h, _, _, _ = _correct(prob, prev.y + h * prev.t, prev.y, prev.t, h, settings)
    t_h = _tangent(prob, DF_h, prev.t)
    y_2, _, _, _, _ = _correct(prob, y_h + h * t_h, prev.y, prev.t, ds, settings)
    gap = _wnorm(y_2 - y_new, prob.weights)
    if not gap <= _CHECK_TOL * abs(ds):
        raise ConvergenceError(f"the step left its branch: two half steps end {gap:.3g} from "
                               f"its point (step {ds:.3g})")


def _failed(prob: PALCProblem, pts: list[PALCPoint], exc: BaseException) -> tuple[Status, str]:
    """The status and message of a run ended by an exception after its first point."""
    try:
        where = prob.describe(pts[-1].y)
    except Exception:               # noqa: BLE001 - the message must not fail too
        where = f"point {len(pts)}"
    return Status.FAILED, (f"failed after {where} (point {len(pts)}): "
                           f"{type(exc).__name__}: {exc}")


def _land(prob: PALCProblem, prev: PALCPoint, ds: float, p_new: float, bound: float,
          settings: ContinuationSettings) -> tuple[np.ndarray | None, Any, int, float]:
    """The point of the branch on the window boundary ``bound`` of the parameter, in the step
    from ``prev`` whose full length ds would end at p_new beyond it.

    One corrector with the parameter fixed at the boundary (the arclength row replaced by
    p - bound = 0), from the tangent prediction at the interpolated step length; where that
    fails (e.g. a fold right at the boundary), a secant iteration on the arclength step
    length. Returns ``(y, DF, iterations, s)`` with s the point's arclength from prev along
    prev.t (the step length its events are located in), or ``(None, None, 0, ds)``.
    """
    w = prob.weights
    pi = prob.param_index
    s_b = ds * (bound - prev.y[pi]) / (p_new - prev.y[pi])
    y_pred = prev.y + s_b * prev.t
    e_p = np.zeros(prev.y.size)
    e_p[pi] = 1.0 / w[pi]                  # (W e_p)^T (y - prev.y) = p - prev.p
    try:
        y_b, DF_b, nit, _, _ = _correct(prob, y_pred, prev.y, e_p, bound - prev.y[pi],
                                        settings, reach=abs(s_b), strict=True)
        if abs(y_b[pi] - bound) < 1e-10 * max(1.0, abs(bound)):
            return y_b, DF_b, nit, float(np.sum(w * prev.t * (y_b - prev.y)))
    except _NUMERICAL:
        pass
    try:
        y_b, DF_b, nit, _, _ = _correct(prob, y_pred, prev.y, prev.t, s_b, settings)
        for _ in range(6):
            if abs(y_b[pi] - bound) < 1e-10 * max(1.0, abs(bound)):
                break
            t_b = _tangent(prob, DF_b, prev.t)
            s_b += (bound - y_b[pi]) / t_b[pi]
            y_b, DF_b, nit, _, _ = _correct(prob, prev.y + s_b * prev.t, prev.y, prev.t, s_b,
                                            settings)
        return y_b, DF_b, nit, s_b
    except _NUMERICAL:
        return None, None, 0, ds


def _outside_domain(prob: PALCProblem, y: np.ndarray) -> bool:
    """Whether evaluating the problem at y itself raises ParameterError (y is outside the
    problem's domain), as opposed to a Newton iterate that wandered off."""
    try:
        prob.residual_jacobian(y)
    except ParameterError:
        return True
    except _NUMERICAL:
        return False
    return False


def _accepted(prob: PALCProblem, pt: PALCPoint,
              progress: Callable[[PALCPoint], None] | None) -> None:
    if prob.on_accept is not None:
        prob.on_accept(pt)
    if progress is not None:
        progress(pt)


def _make_point(prob: PALCProblem, y: np.ndarray, DF: Any, t_prev: np.ndarray, ds: float,
                nit: int, t: np.ndarray | None = None) -> PALCPoint:
    """The accepted point y with its tangent (``t``, if already computed from DF and t_prev)
    and test functions."""
    if t is None:
        t = _tangent(prob, DF, t_prev)
    tv, aux = prob.tests(y, DF, t) if prob.tests else (np.zeros(0), None)
    return PALCPoint(y=y, t=t, tests=np.asarray(tv, float), aux=aux, ds=ds, newton_iter=nit)


def _detect(prob: PALCProblem, settings: ContinuationSettings, pts: list[PALCPoint],
            new: PALCPoint, events: list[PALCEvent]) -> None:
    prev = pts[-1]
    if prev.tests.size == 0:
        return
    m = min(len(prob.test_names), prev.tests.size, new.tests.size)
    flipped = _sign_changes(prev.tests, new.tests, m).tolist()
    if not flipped:
        return
    names = {prob.test_names[i] for i in flipped}
    for i in flipped:
        name = prob.test_names[i]
        if prob.skip_event is not None and prob.skip_event(name, names, pts, new):
            continue
        before = pts[-2] if len(pts) > 1 else None
        ev = _locate(prob, settings, prev, new, i, name, len(pts), before)
        events.append(ev)


@numba.njit(cache=True)
def _sign_changes(a: np.ndarray, b: np.ndarray, m: int) -> np.ndarray:  # pragma: no cover
    """Indices i < m where the test value changes sign from a[i] to b[i]: both finite, a[i]
    nonzero, sign(b[i]) not sign(a[i]) (b[i] = 0 counts)."""
    out = np.empty(m, dtype=np.int64)
    k = 0
    for i in range(m):
        x, y = a[i], b[i]
        if np.isfinite(x) and np.isfinite(y) and x != 0.0 and np.sign(x) != np.sign(y):
            out[k] = i
            k += 1
    return out[:k]


def _iqi(a: float, fa: float, b: float, fb: float,
         third: tuple[float, float] | None) -> float:
    """The zero of the inverse quadratic interpolant through (a, fa), (b, fb) and ``third``;
    nan without a third point or with two equal values."""
    if third is None:
        return math.nan
    c, fc = third
    if fa == fb or fa == fc or fb == fc or not math.isfinite(fc):
        return math.nan
    return (a * fb * fc / ((fa - fb) * (fa - fc)) + b * fa * fc / ((fb - fa) * (fb - fc))
            + c * fa * fb / ((fc - fa) * (fc - fb)))


def _locate(prob: PALCProblem, settings: ContinuationSettings, prev: PALCPoint, new: PALCPoint,
            i: int, name: str, index: int, before: PALCPoint | None = None) -> PALCEvent:
    """Zero of test i on the step length s in (0, new.ds): inverse quadratic interpolation
    through the bracket and a third point (the bracket end last replaced; at first the point
    ``before`` prev, at s = -prev.ds) where it falls inside the bracket, the Illinois secant
    step otherwise.

    The correctors of the location may take twice the Newton iterations of a step: they start
    from the previous point along its tangent, which can be a poorer guess than the step's own
    (e.g. across a fold of cycles, between two mesh adaptations). With the Newton-chord
    corrector, every iterate after the first starts from the Jacobian of the one before (its
    bordered factorisation with the same row prev.t is kept): one Jacobian per iterate.

    Converged when the bracket is below ``locate_tol`` x ds, or when the iterate's distance
    from the zero, estimated by the secant through the bracket's true test values, is.
    """
    max_iter = 2 * settings.newton_max_iter
    tol = settings.locate_tol * max(new.ds, 1e-300)
    s_lo, s_hi = 0.0, new.ds
    f_lo, f_hi = prev.tests[i], new.tests[i]
    g_lo, g_hi = f_lo, f_hi          # the true values at the bracket (f_* are Illinois-scaled)
    best = new
    best_val = abs(f_hi)
    side = 0
    converged = False
    DF_last = None
    third = None                     # (s, true test value) of a third point, if any
    if (before is not None and before.tests.size > i and math.isfinite(before.tests[i])
            and prev.ds > 0.0):
        third = (-prev.ds, float(before.tests[i]))
    for _ in range(settings.max_location_iter):
        s = _iqi(s_lo, g_lo, s_hi, g_hi, third)
        if not (s_lo < s < s_hi):
            s = (s_lo * f_hi - s_hi * f_lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (s_lo + s_hi)
            if not (s_lo < s < s_hi):
                s = 0.5 * (s_lo + s_hi)
        try:
            y, DF, nit, _, _ = _correct(prob, prev.y + s * prev.t, prev.y, prev.t, s, settings,
                                        chord=DF_last, max_iter=max_iter)
        except _NUMERICAL:
            # near a fold the tangent predictor can fall outside Newton's basin while the
            # chord between the two points of the step stays close to the branch
            try:
                y_chord = prev.y + (s / new.ds) * (new.y - prev.y)
                y, DF, nit, _, _ = _correct(prob, y_chord, prev.y, prev.t, s, settings,
                                            max_iter=max_iter)
            except _NUMERICAL:
                break
        pt = _make_point(prob, y, DF, prev.t, s, nit)
        DF_last = DF
        val = pt.tests[i]
        if abs(val) < best_val:
            best, best_val = pt, abs(val)
        if np.sign(val) == np.sign(f_lo):
            third = (s_lo, g_lo)
            s_lo, f_lo, g_lo = s, val, val
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            third = (s_hi, g_hi)
            s_hi, f_hi, g_hi = s, val, val
            if side == 1:
                f_lo *= 0.5
            side = 1
        if (s_hi - s_lo < tol or val == 0.0
                or abs(val) * (s_hi - s_lo) < tol * abs(g_hi - g_lo)):
            converged = True
            break
    return PALCEvent(name=name, index=index, point=best, bracket=(s_lo, s_hi),
                     residual=float(best_val), converged=converged)
