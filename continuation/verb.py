"""The one verb of the engine: :func:`continuation`.

What is computed follows from what it starts from (and whether two parameters are given):

========================================  ==================  ===============================
start                                     parameters          result
========================================  ==================  ===============================
``problem, x0, p, "a"`` (an ODEProblem)   -                   :class:`EquilibriumBranch` in a
:class:`HopfPoint`                        -                   :class:`CycleBranch` born there
:class:`HopfPoint`                        ``("a", "b")``      :class:`HopfCurve`
:class:`EquilibriumPoint` LP              ``("a", "b")``      :class:`FoldCurve`
:class:`Codim2Point` BT/ZH, ``curve=``    ``("a", "b")``      ``"hopf"``: :class:`HopfCurve`,
                                                              ``"fold"``: :class:`FoldCurve`
:class:`Codim2Point` HH, ``which=1|2``    ``("a", "b")``      the :class:`HopfCurve` of pair 1/2
:class:`Codim2Point` DH, ``curve=``       ``("a", "b")``      ``"hopf"``: :class:`HopfCurve`,
                                                              ``"lpc"``: LPC :class:`CycleCurve`
:class:`CyclePoint` LPC / TR / PD         ``("a", "b")``      :class:`CycleCurve` of the kind
:class:`CyclePoint` LPC                   -                   the CycleBranch through the
                                                              fold, along its tangent
:class:`CyclePoint` PD                    -                   the period-doubled CycleBranch
:class:`CyclePoint` BP                    -                   the other CycleBranch (switch)
:class:`EquilibriumPoint` BP              -                   the other EquilibriumBranch
:class:`CyclePoint` / EP of equilibria    -                   the same kind of branch, resumed
:class:`OrbitGuess` (e.g. a simulation)   -                   the CycleBranch through it
========================================  ==================  ===============================

Each start type registers its start with :func:`start_from` (``functools.singledispatch``).

``direction`` is +1 or -1 (initial direction in the parameter, or along the switching
direction), or ``"both"``: the two halves are computed and joined here (a closed first half is
returned alone). Settings left at ``None`` take the defaults of the kind of branch
(:data:`~continuation.settings.KIND_DEFAULTS`); a restart from a special point
inherits the parameter window (``p_min``/``p_max`` for the same parameter, ``window`` for
curves) of the branch the point was found on.

Branch switching (BP): at a branch point the null space of the extended Jacobian
[f_x f_a] (of the collocation system, for cycles) is two-dimensional; the branch's own tangent t
spans one direction, and the other is the near-null vector of the bordered matrix
[DF; t^T W], found by two steps of inverse iteration. The new branch leaves along it.

Period doubling (PD): the orbit u of period T is written as an orbit of period 2T on a doubled
mesh (u traversed twice); at the PD point that doubled orbit is a branch point of the doubled
system, and the period-doubled branch leaves it along (v, -v), v the Floquet eigenfunction of
the multiplier -1 (v(1) = -v(0)).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .branch import concatenate
from .codim2 import HopfCurve, hopf_curve
from .cycle_curves import CURVE_KINDS, CycleCurve, cycle_curve, floquet_eigenfunction
from .cycles import (CycleBranch, OrbitGuess, _weights, cycles_from_fold, cycles_from_hopf,
                     cycles_from_orbit, cycles_from_point)
from .collocation import CollocationMesh, Discretisation
from .equilibria import EquilibriumBranch, equilibrium_branch
from .fold_curves import FoldCurve, fold_curve
from .errors import ParameterError
from .points import Codim2Point, CyclePoint, EquilibriumPoint, HopfPoint, SpecialPoint
from .problem import ODEProblem, parameter_pair
from .settings import ContinuationSettings, Status

__all__ = ["CODIM2_CURVES", "DH_OFFSET", "StartRequest", "continuation", "start_from",
           "switching_direction"]

Result = EquilibriumBranch | CycleBranch | HopfCurve | FoldCurve | CycleCurve


def _checked_start(problem: ODEProblem, x0: Any, p: Any, param: Any
                   ) -> tuple[np.ndarray, np.ndarray]:
    """x0 (n,) and p (one value per parameter name) as finite float arrays, and param a name
    of the problem's; a :class:`ParameterError` naming the argument otherwise."""
    n, names = int(problem.n), tuple(problem.param_names)
    out = []
    for what, v, shape in (("x0", x0, (n,)), ("p", p, (len(names),))):
        try:
            a = np.array(v, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"continuation: {what} = {v!r} is not an array of "
                                 "numbers") from None
        if a.shape != shape:
            raise ParameterError(f"continuation: {what} has shape {a.shape}, the problem "
                                 f"needs {shape}" + (f" (one value per parameter {names})"
                                                     if what == "p" else " (its state)"))
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"continuation: {what} = {a.tolist()} is not finite")
        out.append(a)
    if not isinstance(param, str):
        raise ParameterError(f"continuation: param = {param!r} must be a parameter name, one "
                             f"of {list(names)}")
    problem.index(param)
    return out[0], out[1]


def _with_warnings(result: Any, problem: Any) -> Any:
    """The result with the floating-point warnings of the problem's own functions (a
    :class:`FunctionProblem`'s) in its ``warnings`` field (``"overflow (49 times)"``, ...) and
    named at the end of its message, instead of printed."""
    take = getattr(problem, "take_warnings", None)
    seen = take() if callable(take) else {}
    if not seen or not hasattr(result, "message"):
        return result
    found = tuple(f"{k} ({v} times)" for k, v in sorted(seen.items()))
    changes: dict[str, Any] = {"message": f"{result.message}; floating-point warnings "
                                          f"inside the problem's functions: "
                                          f"{', '.join(found)}"}
    if hasattr(result, "warnings"):
        from .branch import _merged_warnings
        changes["warnings"] = _merged_warnings(result.warnings, found)
    return dataclasses.replace(result, **changes)


@dataclasses.dataclass(frozen=True)
class StartRequest:
    """What :func:`continuation` was asked, besides the start (the verb's keyword arguments,
    ``direction`` split into ``both`` and ``sign``)."""

    args: tuple
    settings: ContinuationSettings | None
    both: bool
    sign: int
    progress: bool
    problem: ODEProblem | None
    locate: bool
    labels: bool
    known: Callable[[float, float], bool] | None
    curve: str | None
    which: int | None

    def directions(self, run: Callable[[int], Result]) -> Result:
        """``run(direction)`` once, or both ways joined."""
        return _directions(run, self.both, self.sign)


@functools.singledispatch
def start_from(start: Any, req: StartRequest) -> Result:
    """Continue from ``start``: each start type registers how it starts
    (``@start_from.register``); this default refuses what no type claims."""
    raise ParameterError(f"cannot continue from a {type(start).__name__}: give a problem "
                         "with an initial point, a special point of a branch, a "
                         "codimension-two point of a curve, or an OrbitGuess")


def _continuation(start: Any, *args: Any, settings: ContinuationSettings | None = None,
                 direction: int | str = 1, progress: bool = False,
                 problem: ODEProblem | None = None, locate: bool = True,
                 labels: bool = True,
                 known: Callable[[float, float], bool] | None = None,
                 curve: str | None = None, which: int | None = None) -> Result:
    """Continue from ``start`` (see the module docstring for what each start gives).

    Parameters
    ----------
    start : ODEProblem, HopfPoint, CyclePoint, EquilibriumPoint, Codim2Point or OrbitGuess
        Where to start. With a problem, the next three positional arguments are the initial
        state guess x0 (n,), the parameter vector p and the name of the continuation
        parameter.
    *args
        ``x0, p, param`` after a problem; optionally ``(a, b)``, the two parameters of a curve,
        after a Hopf, LP, LPC, TR or PD point; ``(a, b)`` after a codimension-two point.
    settings : ContinuationSettings, optional
        Steps, tolerances, window, mesh; ``None`` fields take the kind's defaults.
    direction : {1, -1, "both"}
        Initial direction (in the parameter; in b for curves; along the switching direction at a
        BP or PD point), or both directions joined into one branch.
    progress : bool
        Show a progress bar.
    problem : ODEProblem, optional
        The problem of a special point that is not bound to one (e.g. taken from a loaded
        branch).
    locate : bool
        Equilibria: locate Hopf points on their defining system (with l1).
    labels : bool
        Equilibria: run the problem's ``classify_mode`` and ``mode_family`` hooks on the Hopf
        points (their ``dominant_dof`` and ``mode_family``; the family can cost more than the
        location).
    known : callable, optional
        Cycle curves: ``known(a, b)`` says whether (a, b) lies on a curve already computed; the
        curve stops after running along one for three steps.
    curve : {"hopf", "fold", "lpc"}, optional
        From a :class:`Codim2Point`: which curve through it to follow (required there, refused
        elsewhere; :data:`CODIM2_CURVES`). BT and ZH points: ``"hopf"`` or ``"fold"``; HH
        points: ``"hopf"``; DH points: ``"hopf"`` or ``"lpc"`` (the fold-of-cycles curve
        that emanates from it). From a BT point the Hopf curve's ``direction`` +1 leaves
        towards its Hopf part (kappa = omega^2 > 0), -1 along the neutral saddles; every other
        curve's is in b.
    which : {1, 2}, optional
        At an HH (double-Hopf) point: the Hopf curve of the pair of frequency ``freq_hz`` (1,
        the curve the point was found on) or ``freq2_hz`` (2, the other). Refused elsewhere.

    Returns
    -------
    EquilibriumBranch, CycleBranch, HopfCurve, FoldCurve or CycleCurve
        Never raises on a numerical failure after the first point: ``status`` and ``message``
        say how it ended; everything computed is kept.

    Raises
    ------
    ParameterError
        For a start or arguments that do not fit together (the message says what does).
    ConvergenceError
        If not even the first point converges.
    """
    both = direction == "both"
    if not both and direction not in (1, -1):
        raise ParameterError(f"direction = {direction!r} must be 1, -1 or 'both'")
    if not isinstance(start, Codim2Point):
        if curve is not None:
            raise ParameterError(f"curve = {curve!r} chooses the curve through a "
                                 f"codimension-two point; a {type(start).__name__} starts "
                                 "one kind of curve only")
        if which is not None:
            raise ParameterError(f"which = {which!r} chooses one of the two Hopf curves "
                                 f"through an HH point; not for a {type(start).__name__}")
    req = StartRequest(args=tuple(args), settings=settings, both=both,
                       sign=1 if both else int(direction), progress=progress,
                       problem=problem, locate=locate, labels=labels, known=known,
                       curve=curve, which=which)
    return start_from(start, req)


@functools.wraps(_continuation)
def continuation(start: Any, *args: Any, **kwargs: Any) -> Result:
    # (the floating-point warnings of a FunctionProblem's callables: collected on the
    # result's message, not printed)
    problem = kwargs.get("problem") or (start if isinstance(start, ODEProblem)
                                        else getattr(start, "problem", None))
    take = getattr(problem, "take_warnings", None)
    if callable(take):
        take()
    return _with_warnings(_continuation(start, *args, **kwargs), problem)


# ---------------------------------------------------------------------------- the starts
@start_from.register
def _from_problem(start: ODEProblem, req: StartRequest) -> EquilibriumBranch:
    """A problem with an initial point: the equilibrium branch through it."""
    if len(req.args) != 3:
        raise ParameterError("continuation(problem, x0, p, param): give the initial state, "
                             "the parameter vector and the continuation parameter's name")
    x0, p, param = req.args
    x0, p = _checked_start(start, x0, p, param)
    settings = req.settings or ContinuationSettings()
    return req.directions(lambda d: equilibrium_branch(
        start, x0, p, param, settings=settings, direction=d, locate=req.locate,
        labels=req.labels, progress=req.progress))


@start_from.register
def _from_orbit_guess(start: OrbitGuess, req: StartRequest) -> CycleBranch:
    """An orbit guess (e.g. from a simulation): the cycle branch through its corrected orbit."""
    _no_params(req.args, "an orbit guess")
    return req.directions(lambda d: cycles_from_orbit(start, settings=req.settings,
                                                      direction=d, progress=req.progress))


def _bound(start: SpecialPoint, req: StartRequest) -> ODEProblem:
    """The problem of a special point (``problem=`` or its binding)."""
    problem = req.problem or start.problem
    if problem is None:
        from .registry import unbound_message
        raise ParameterError(unbound_message(getattr(start, "problem_spec", ""),
                                             "this special point"))
    return problem


@start_from.register
def _from_special_point(start: SpecialPoint, req: StartRequest) -> Result:
    """A special point of a type without a start of its own."""
    _bound(start, req)
    raise ParameterError(f"cannot continue from a {type(start).__name__}")


@start_from.register
def _from_hopf(start: HopfPoint, req: StartRequest) -> CycleBranch | HopfCurve:
    """A Hopf point: the cycles born there, or (with two parameters) the Hopf curve."""
    problem = _bound(start, req)
    params = _two_params(req.args)
    if params is None:
        st = _inherit(start, req.settings, "cycles")
        return cycles_from_hopf(start, settings=st, progress=req.progress, problem=problem)
    st = _inherit(start, req.settings, "hopf_curve")
    return req.directions(lambda d: hopf_curve(start, params, settings=st, direction=d,
                                               progress=req.progress, problem=problem))


@start_from.register
def _from_cycle_point(start: CyclePoint, req: StartRequest) -> CycleBranch | CycleCurve:
    """A point of a cycle branch: its curve (LPC, TR, PD with two parameters), the branch
    through the fold (LPC: :func:`~continuation.cycles.cycles_from_fold`, e.g. from a point
    of an LPC curve), the period-doubled branch (PD), the other branch (BP), or the branch
    resumed."""
    problem = _bound(start, req)
    params = _two_params(req.args)
    settings, progress = req.settings, req.progress
    if params is not None:
        if start.type not in CURVE_KINDS:
            raise ParameterError(f"a curve in {params} starts at an LPC, TR or PD point, "
                                 f"not at a {start.type!r} point")
        st = _inherit(start, settings, "cycle_curve")
        return req.directions(lambda d: cycle_curve(start, params, settings=st, direction=d,
                                                    progress=progress, known=req.known,
                                                    problem=problem))
    st = _inherit(start, settings, "cycles")
    if start.type == "PD":
        # the doubled orbit on the user's ntst where the settings give one, else on the
        # parent's mesh traversed twice (2 x its ntst)
        doubled, tangent = _period_doubled(start, problem, settings.ntst if settings else None)
        st = st.replace(ntst=np.asarray(doubled.mesh).size - 1)
        return req.directions(lambda d: cycles_from_point(doubled, settings=st, direction=d,
                                                          tangent=tangent, progress=progress,
                                                          problem=problem))
    if start.type == "LPC":
        # through the fold along its tangent (a restart at the fixed parameter is singular)
        return req.directions(lambda d: cycles_from_fold(start, settings=st, direction=d,
                                                         progress=progress, problem=problem))
    if start.type == "BP":
        tangent = switching_direction(start, problem)
        return req.directions(lambda d: cycles_from_point(start, settings=st, direction=d,
                                                          tangent=tangent, progress=progress,
                                                          problem=problem))
    return req.directions(lambda d: cycles_from_point(start, settings=st, direction=d,
                                                      progress=progress, problem=problem))


@start_from.register
def _from_equilibrium_point(start: EquilibriumPoint, req: StartRequest
                            ) -> EquilibriumBranch | FoldCurve:
    """A point of an equilibrium branch: the fold curve (LP, two parameters), the other
    branch (BP), or the branch resumed."""
    problem = _bound(start, req)
    params = _two_params(req.args)
    if params is not None:
        if start.type != "LP":
            raise ParameterError(f"two-parameter curves of {start.type!r} points of "
                                 "equilibria are not available; fold curves start at an "
                                 "'LP' point, Hopf curves at an 'H' point")
        st = _inherit(start, req.settings, "hopf_curve")
        return req.directions(lambda d: fold_curve(start, params, settings=st, direction=d,
                                                   progress=req.progress, problem=problem))
    st = _inherit(start, req.settings, "equilibria")
    tangent = switching_direction(start, problem) if start.type == "BP" else None
    return req.directions(lambda d: equilibrium_branch(
        problem, start.x, start.p, start.param_name, settings=st, direction=d,
        locate=req.locate, labels=req.labels, progress=req.progress, tangent=tangent))


#: The curves that start at a codimension-two point, by its type (the ``curve=`` choices).
CODIM2_CURVES: dict[str, tuple[str, ...]] = {
    "BT": ("hopf", "fold"), "ZH": ("hopf", "fold"), "HH": ("hopf",), "DH": ("hopf", "lpc"),
}

#: How far along the Hopf curve from a DH point the cycles are started that fold into the
#: LPC curve (window units; the fold is quadratically closer to the Hopf curve than that).
DH_OFFSET = 0.05



@start_from.register
def _from_codim2(start: Codim2Point, req: StartRequest) -> HopfCurve | FoldCurve:
    """A codimension-two point of a curve: one of the curves through it
    (:data:`CODIM2_CURVES`), the start not listed again as a point of its own type."""
    problem = req.problem or start.problem
    if problem is None:
        raise ParameterError("this codimension-two point is not bound to a problem (take it "
                             "with curve.point(...), or pass problem=)")
    offers = CODIM2_CURVES.get(start.type)
    if not offers:
        where = ", ".join(f"{k} ({' or '.join(v)})" for k, v in CODIM2_CURVES.items())
        raise ParameterError(f"no curve starts at a {start.type!r} codimension-two point "
                             f"(curves start at {where})")
    params = _two_params(req.args)
    curve = req.curve
    if curve not in offers:
        choices = " or ".join(f"curve={c!r}" for c in offers)
        raise ParameterError(f"curve = {curve!r}: from a {start.type} point choose {choices}")
    if params is None:
        raise ParameterError(f"continuation({start.type.lower()}_point, ('a', 'b'), "
                             f"curve={curve!r}): give the two parameters")
    if start.type == "HH":
        if req.which not in (1, 2):
            raise ParameterError(f"which = {req.which!r}: at an HH point choose which=1 (the "
                                 "Hopf curve of the pair of frequency freq_hz, the one the "
                                 "point was found on) or which=2 (that of freq2_hz)")
    elif req.which is not None:
        raise ParameterError(f"which = {req.which!r} chooses one of the two Hopf curves "
                             f"through an HH point, not through a {start.type} point")
    if start.type != "BT" and (np.asarray(start.x).size != problem.n
                               or np.asarray(start.p).size != len(problem.param_names)):
        raise ParameterError(f"this {start.type} point carries no state and parameter vector "
                             "(it was not found on a curve of this engine's kind)")
    if curve == "lpc":
        return _lpc_from_dh(start, params, problem, req)
    st = _inherit(start, req.settings, "hopf_curve")
    seed: Codim2Point | HopfPoint | EquilibriumPoint
    if start.type == "BT":
        seed = start
    elif curve == "fold":
        seed = _fold_seed(start, params, problem)
    else:
        seed = _hopf_seed(start, params, problem, req.which or 1)
    work = hopf_curve if curve == "hopf" else fold_curve
    out = req.directions(lambda d: work(seed, params, settings=st, direction=d,
                                        progress=req.progress, problem=problem))
    return _without_start(out, start)


def _lpc_from_dh(start: Codim2Point, params: tuple[str, str], problem: ODEProblem,
                 req: StartRequest) -> CycleCurve:
    """The fold-of-cycles curve that emanates from a DH (Bautin) point: on each side of it in
    turn, the Hopf point :data:`DH_OFFSET` along the Hopf curve, its cycles (in ``a``, inside
    the window, on the settings' mesh), and the first fold of them; the LPC curve through it.

    Raises
    ------
    ParameterError
        Without a window, or if neither side's small cycles fold inside the window.
    """
    st = _inherit(start, req.settings, "cycle_curve")
    window = st.window_or_raise("a curve")
    sa, sb = window.scales
    seed = _hopf_seed(start, params, problem, 1)
    user = req.settings or ContinuationSettings()
    short = ContinuationSettings(window=window, max_steps=int(4 * DH_OFFSET / 0.01) + 2)
    cyc_st = ContinuationSettings(p_min=window.a_min, p_max=window.a_max, ntst=user.ntst,
                                  ncol=user.ncol, max_steps=200)
    tried = []
    for side in (1, -1):
        hc = hopf_curve(seed, params, settings=short, direction=side, problem=problem)
        far = np.hypot((hc.a - start.a) / sa, (hc.b - start.b) / sb)
        ks = np.nonzero((far >= DH_OFFSET) & np.isfinite(hc.omega))[0]
        if ks.size == 0:
            tried.append(f"the Hopf curve towards {side:+d} stops within {DH_OFFSET:g} of the "
                         f"window ({hc.message})")
            continue
        k = int(ks[0])
        q = np.asarray(start.p, float).copy()
        q[problem.index(params[0])], q[problem.index(params[1])] = hc.a[k], hc.b[k]
        h = _hopf_seed(dataclasses.replace(start, x=np.asarray(hc.x[k], float), p=q,
                                           a=float(hc.a[k]), b=float(hc.b[k]),
                                           freq_hz=float(hc.omega[k]) / (2 * math.pi)),
                       params, problem, 1)
        branch = cycles_from_hopf(h, settings=cyc_st, problem=problem)
        lpcs = [pt for pt in branch.points("LPC") if pt.located]
        if lpcs:
            return req.directions(lambda d, lpc=lpcs[0]: cycle_curve(
                lpc, params, settings=st, direction=d, progress=req.progress, known=req.known,
                problem=problem))
        tried.append(f"the cycles from the Hopf point at ({params[0]}, {params[1]}) = "
                     f"({hc.a[k]:.6g}, {hc.b[k]:.6g}) do not fold ({branch.message})")
    raise ParameterError("no fold of cycles next to this DH point: " + "; ".join(tried))


def _hopf_seed(start: Codim2Point, params: tuple[str, str], problem: ODEProblem,
               which: int) -> HopfPoint:
    """The Hopf point at a codimension-two point: its pair of frequency ``freq_hz`` (or
    ``freq2_hz`` for which=2), the eigenvector from the Jacobian there."""
    from .equilibria import _jac
    name = "freq2_hz" if which == 2 else "freq_hz"
    freq = start.freq2_hz if which == 2 else start.freq_hz
    if not (math.isfinite(freq) and freq > 0):
        raise ParameterError(f"this {start.type} point has {name} = {freq!r}: no Hopf curve "
                             "of that pair starts there")
    x, p = np.asarray(start.x, float), np.asarray(start.p, float)
    omega = 2 * math.pi * freq
    ev, vecs = np.linalg.eig(_jac(problem, x, p))
    k = int(np.argmin(np.abs(ev - 1j * omega)))
    if abs(ev[k] - 1j * omega) > 1e-4 * max(1.0, omega):
        raise ParameterError(f"at this {start.type} point f_x has no eigenvalue near i omega "
                             f"= {1j * omega:.6g} (the nearest is {ev[k]:.6g}): it is not a "
                             "Hopf point of this problem")
    q = vecs[:, k] / np.linalg.norm(vecs[:, k])
    return HopfPoint(type="H", index=start.index, param_name=params[0],
                     param=float(p[problem.index(params[0])]), p=p.copy(), x=x.copy(),
                     located=start.located, omega=float(abs(ev[k].imag)), q=q,
                     problem=problem, settings=start.settings)


def _fold_seed(start: Codim2Point, params: tuple[str, str], problem: ODEProblem
               ) -> EquilibriumPoint:
    """The fold point at a codimension-two point (its state and parameters)."""
    p = np.asarray(start.p, float)
    return EquilibriumPoint(type="LP", index=start.index, param_name=params[0],
                            param=float(p[problem.index(params[0])]), p=p.copy(),
                            x=np.asarray(start.x, float).copy(), located=start.located,
                            problem=problem, settings=start.settings)


def _without_start(curve: Result, start: Codim2Point) -> Result:
    """The curve without its start listed again as a special point of the start's type (within
    1e-6 of the window's size)."""
    sps = getattr(curve, "special_points", ())
    settings = getattr(curve, "settings", None)
    window = getattr(settings, "window", None)
    if not sps or window is None:
        return curve
    sa, sb = window.scales
    keep = tuple(s for s in sps if not (
        s.type == start.type and math.hypot((s.a - start.a) / sa, (s.b - start.b) / sb) < 1e-6))
    if len(keep) == len(sps):
        return curve
    return dataclasses.replace(curve, special_points=keep)


# ---------------------------------------------------------------------------- helpers
def _no_params(args: Sequence, what: str) -> None:
    if args:
        raise ParameterError(f"continuation from {what} takes no positional parameters")


def _two_params(args: Sequence) -> tuple[str, str] | None:
    if not args:
        return None
    if len(args) != 1:
        raise ParameterError(f"continuation: expected the two parameters of a curve as a pair "
                             f"of names, e.g. ('a', 'b'), got {args!r}")
    return parameter_pair(args[0], "continuation")


def _inherit(start: SpecialPoint | Codim2Point, settings: ContinuationSettings | None,
             kind: str) -> ContinuationSettings:
    """The user's settings, with the window of the branch the point came from where the user
    set none."""
    user = settings or ContinuationSettings()
    parent = start.settings
    if parent is None:
        return user
    changes: dict = {}
    if kind in ("equilibria", "cycles"):
        if user.p_min is None and user.p_max is None and parent.p_min is not None:
            changes.update(p_min=parent.p_min, p_max=parent.p_max)
        if kind == "cycles" and user.ncol is None and isinstance(start, CyclePoint):
            changes["ncol"] = start.ncol
    elif user.window is None and parent.window is not None:
        changes["window"] = parent.window
    return user.replace(**changes) if changes else user


def _directions(run: Callable[[int], Result], both: bool, sign: int) -> Result:
    """One direction, or both joined (backward reversed, then forward). If the second half
    cannot start, the first is returned with a message saying so."""
    import dataclasses

    from .errors import ConvergenceError

    first = run(sign)
    if not both or getattr(first, "closed", False) or first.status is Status.INTERRUPTED:
        return first
    try:
        second = run(-sign)
    except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
        return dataclasses.replace(first, message=f"{first.message}; the other direction "
                                                  f"could not start: {exc}")
    backward, forward = (second, first) if sign > 0 else (first, second)
    return concatenate(backward.reversed(), forward,
                       message=f"backward: {backward.message}; forward: {forward.message}")


def switching_direction(point: EquilibriumPoint | CyclePoint,
                        problem: ODEProblem | None = None) -> np.ndarray:
    """The direction of the other branch through a branch point (unit, weighted norm for
    cycles): the near-null vector of [DF; t^T W] by two steps of inverse iteration, t the
    tangent of the branch the point was found on.

    Raises
    ------
    ParameterError
        If the point carries no tangent (it was not found as a BP of a branch).
    """
    problem = problem or point.problem
    t = np.asarray(point.tangent, float)
    if t.size == 0:
        raise ParameterError("branch switching needs the tangent of the branch at the point; "
                             "take the BP point from the branch it was found on")
    rng = np.random.default_rng(3)
    if isinstance(point, EquilibriumPoint):
        n = problem.n
        ip = problem.index(point.param_name)
        F, J = problem.f_fx(point.x[None, :], point.p)
        Fa = problem.fp(point.x[None, :], point.p, ip)
        DF = np.hstack([J[0], Fa[0][:, None]])
        A = np.vstack([DF, t])
        w = np.ones(n + 1)

        def solve(rhs: np.ndarray) -> np.ndarray:
            try:
                return np.linalg.solve(A, rhs)
            except np.linalg.LinAlgError:
                return np.linalg.lstsq(A + 1e-12 * np.eye(n + 1), rhs, rcond=None)[0]
    else:
        mesh = CollocationMesh(np.asarray(point.mesh, float), int(point.ncol))
        disc = Discretisation(problem, np.asarray(point.p, float),
                              problem.index(point.param_name), mesh)
        y = np.concatenate([np.asarray(point.profile, float).ravel(), [point.period,
                                                                         point.param]])
        disc.set_reference(y)
        _, DF = disc.residual_jacobian(y)
        w = _weights(disc)

        def solve(rhs: np.ndarray) -> np.ndarray:
            return disc.solve_bordered(DF, t, w, rhs)
    z = rng.normal(size=t.size)
    for _ in range(2):
        z = solve(z)
        z = z - (np.sum(w * z * t) / np.sum(w * t * t)) * t
        z = z / math.sqrt(np.sum(w * z * z))
    return z


def _period_doubled(point: CyclePoint, problem: ODEProblem, ntst: int | None = None
                    ) -> tuple[CyclePoint, np.ndarray]:
    """The orbit of a PD point traversed twice (period 2T, doubled mesh) and the direction
    (v, -v) in which the period-doubled branch leaves it; with ``ntst``, both moved onto an
    adapted mesh of ntst intervals (else 2 x the point's)."""
    tau = np.asarray(point.mesh, float)
    U = np.asarray(point.profile, float)
    v = floquet_eigenfunction(point, math.pi, problem=problem)
    v = np.real(v)
    tau2 = np.concatenate([0.5 * tau, 0.5 + 0.5 * tau[1:]])
    U2 = np.vstack([U, U[1:]])
    V2 = np.vstack([v, -v[1:]])
    tangent = np.concatenate([V2.ravel(), [0.0, 0.0]])
    if ntst is not None and int(ntst) != tau2.size - 1:
        from .collocation import _onto_mesh
        old = CollocationMesh(tau2, point.ncol)
        n = U2.shape[1]
        y2 = np.concatenate([U2.ravel(), [2.0 * point.period, point.param]])
        # the parent's mesh density (its intervals, traversed twice) with ntst intervals
        k = tau2.size - 1
        new = CollocationMesh(np.interp(np.linspace(0.0, k, int(ntst) + 1),
                                        np.arange(k + 1.0), tau2), point.ncol)
        y2 = _onto_mesh(y2, old, new, n)
        tangent = _onto_mesh(tangent, old, new, n)
        tau2, U2 = new.tau, y2[:-2].reshape(-1, n)
    doubled = dataclasses.replace(point, mesh=tau2, profile=U2, period=2.0 * point.period,
                                  x=U2[0].copy(), tangent=np.zeros(0), index=0)
    return doubled, tangent
