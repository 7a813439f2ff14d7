"""Two-parameter curves of the folds of cycles (LPC) and torus points (TR) that bound the
freeplay-induced shimmy, in (V, Fz) or (V, d), and the cusps where two fold curves meet
(docs/freeplay.md, issue 26).

Each special point of a one-parameter cycle branch in V is followed by the engine
(``continuation(point, (a, b))``) in both directions inside a window, on the branch's mesh.
A curve ends on the window, at a strong resonance of a torus curve (theta -> 0: it meets a
fold curve), where it closes, or where the corrector fails.

**Cusps of folds of cycles.** Where a pair of folds of cycles is born, the two fold curves meet
tangentially: in the state space they are one smooth curve whose tangent in the parameter
plane vanishes at the meeting point and reverses there (locally (a, b) ~ (s^2, s^3) in suitable
coordinates). The engine measures its steps almost entirely in the parameters (the orbit's
weight is 1e-6), so it cannot pass such a point: its steps shrink to ``ds_min`` and the
corrector fails. :func:`special_point_curves` recognises that end: two fold curves whose
failed ends lie within ``cusp_tol`` of each other (in units of the window), whose critical
orbits there have the same period (relative ``cusp_tol``), and which arrive from the same
side along the same direction (cosine of the angle between their last chords of length
~``CHORD`` above ``CUSP_ALIGNMENT``: the tangent of the joined curve reverses). Such an end
is a *cusp*: the curves end there with that message (status completed), and the cusp is
reported at the midpoint of the two ends, its accuracy the ends' separation. A failed end
that is not one stays a failure.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from continuation import ContinuationSettings, Window, continuation
from continuation.io import Saved
from reduced_model.errors import ConvergenceError, ParameterError

__all__ = ["CURVE_KINDS", "SpecialCurve", "FoldCusp", "FreeplayCurves",
           "special_point_curves", "plot_curves", "CUSP_TOL", "CUSP_ALIGNMENT"]

#: The special points followed in two parameters.
CURVE_KINDS = ("LPC", "TR")
#: Largest separation of two fold curves' ends (units of the window) and relative difference
#: of their critical periods for a cusp.
CUSP_TOL = 1e-4
#: Least cosine of the angle between the two fold curves' arrival directions at a cusp.
CUSP_ALIGNMENT = 0.95
#: Length of the chord (units of the window) that gives a curve's arrival direction.
CHORD = 1e-4
#: Largest step of the curves (fraction of the window; with the engine's 0.03 a step of a
#: fold curve in (V, Fz) over [1, 6] m/s x [2e4, 1e6] N jumps onto a vanishing orbit).
DS_MAX_CURVES = 0.01
#: The gear JSON's keys of a point's V and Fz (``v``, ``fz``, as in ``diagram --json``).
_POINT_KEYS = {"V": "v", "Fz": "fz"}
#: Units of the parameters the curves are computed in.
UNITS = {"V": "m/s", "Fz": "N", "freeplay_psi": "deg", "mu": "deg", "c_psi": "N m s/rad"}
_END = {"window": "window", "closed": "closed", "zero_amplitude": "zero amplitude",
        "resonance": "resonance", "joined": "joined"}


@dataclass(frozen=True)
class SpecialCurve:
    """One curve of LPC or TR points in (a, b), through the special point it started from.

    Attributes
    ----------
    type : str
        'LPC' or 'TR': the type of its special points (``kind`` before: read from old files,
        and a read-only alias for one release).
    start : float
        V [m/s] (the branch's parameter) of the special point of the one-parameter branch it
        started from (at the branch's fixed b).
    a, b : ndarray
        The curve, from its first end through the start to its last end (units: UNITS).
    period : ndarray
        Period of the critical orbit [s].
    amplitude : ndarray
        psi amplitude of the critical orbit (largest psi at the collocation nodes) [deg].
    theta : ndarray
        Torus rotation angle [rad] (TR; nan for LPC).
    ends : tuple of str
        How the first and the last end end: 'window', 'cusp', 'resonance', 'closed',
        'zero amplitude', 'joined', or the engine's status ('failed', 'max_steps',
        'interrupted').
    messages : tuple of str
        The engine's message for each end (for a cusp: where, and with which curve).
    """

    type: str
    start: float
    a: np.ndarray
    b: np.ndarray
    period: np.ndarray
    amplitude: np.ndarray
    theta: np.ndarray
    ends: tuple[str, str]
    messages: tuple[str, str]

    _renamed_fields: ClassVar[dict[str, str]] = {"kind": "type"}

    @property
    def kind(self) -> str:
        """Deprecated alias of :attr:`type` (one release)."""
        return self.type

    @property
    def complete(self) -> bool:
        """Both ends are ends of the curve (not a failure or the step limit)."""
        return all(e not in ("failed", "max_steps", "interrupted") for e in self.ends)


@dataclass(frozen=True)
class FoldCusp:
    """A cusp of folds of cycles: two fold curves meeting tangentially.

    Attributes
    ----------
    a, b : float
        The cusp (midpoint of the two curves' ends) [UNITS].
    gap_a, gap_b : float
        Separation of the two ends in a and b: the location's accuracy [UNITS].
    period : float
        Period of the critical orbit there [s].
    period_gap : float
        Relative difference of the two ends' periods.
    amplitude : float
        psi amplitude of the critical orbit [deg].
    alignment : float
        Cosine of the angle between the directions the two curves arrive in (1: tangent,
        from the same side).
    curves : tuple of int
        Indices of the two curves (in :attr:`FreeplayCurves.curves`) and of their ends
        (0 first, 1 last): (i, end_i, j, end_j).
    """

    a: float
    b: float
    gap_a: float
    gap_b: float
    period: float
    period_gap: float
    amplitude: float
    alignment: float
    curves: tuple[int, int, int, int]


@dataclass(frozen=True)
class FreeplayCurves(Saved):
    """The LPC and TR curves in ``params`` = (a, b) of one freeplay gear.

    ``fixed``: the fixed values the curves were computed at (mu [deg], d and eps [deg], and
    Fz [N] or nothing); ``b_start``: b of the one-parameter branch the curves start from;
    ``window``: (a_min, a_max, b_min, b_max); ``failures``: special points whose curve could
    not start, with the reason."""

    params: tuple[str, str]
    window: tuple[float, float, float, float]
    b_start: float
    ntst: int
    fixed: dict
    curves: tuple[SpecialCurve, ...]
    cusps: tuple[FoldCusp, ...] = ()
    failures: tuple[str, ...] = ()

    @property
    def complete(self) -> bool:
        """Every curve started and ended on a window edge, cusp, resonance, ... (no failure)."""
        return not self.failures and all(c.complete for c in self.curves)

    def summary(self) -> dict:
        """JSON-ready summary (the curves' ends, no arrays)."""
        a, b = self.params
        return {"params": list(self.params), "window": list(self.window),
                "b_start": self.b_start, "ntst": self.ntst, "fixed": dict(self.fixed),
                "complete": self.complete,
                "curves": [{"type": c.type, "kind": c.type,     # "kind": old key, one release
                            "start": c.start, "n_points": int(c.a.size),
                            # "kind": the old name of "end", for one release; V and Fz also
                            # as "v", "fz" (the gear JSON's point coordinates)
                            "ends": [{"end": e, "kind": e, a: float(c.a[k]),
                                      b: float(c.b[k]),
                                      **{_POINT_KEYS[n]: float(x[k]) for n, x in
                                         ((a, c.a), (b, c.b)) if n in _POINT_KEYS},
                                      "message": m}
                                     for e, m, k in zip(c.ends, c.messages, (0, -1))]}
                           for c in self.curves],
                "cusps": [dataclasses.asdict(x) for x in self.cusps],
                "failures": list(self.failures)}

    def lines(self) -> list[str]:
        """A plain-text account, one line per curve end and cusp."""
        a, b = self.params
        ua, ub = UNITS.get(a, ""), UNITS.get(b, "")
        out = [f"curves in ({a}, {b}) from the branch at {b} = {self.b_start:g} {ub} "
               f"(window {a} [{self.window[0]:g}, {self.window[1]:g}] {ua}, {b} "
               f"[{self.window[2]:g}, {self.window[3]:g}] {ub}; NTST {self.ntst}):"]
        for c in self.curves:
            ends = "; ".join(f"{e} at ({c.a[k]:.5g}, {c.b[k]:.5g})"
                             for e, k in zip(c.ends, (0, -1)))
            out.append(f"  {c.type} curve from {a} = {c.start:.4f} {ua}: {c.a.size} points, "
                       f"ends: {ends}")
        for x in self.cusps:
            out.append(f"  cusp of folds of cycles at ({a}, {b}) = ({x.a:.6g} {ua}, "
                       f"{x.b:.6g} {ub}) (+- {x.gap_a:.1g}, {x.gap_b:.1g}), period "
                       f"{x.period:.6g} s, psi {x.amplitude:.4f} deg")
        out += [f"  not started: {f}" for f in self.failures]
        return out



# ------------------------------------------------------------------ computation
def _how_it_ends(curve) -> str:
    reason = str(curve.end_reason)
    return _END.get(reason, str(curve.status.value if hasattr(curve.status, "value")
                                 else curve.status))


def _psi_amplitude(curve) -> np.ndarray:
    return np.degrees(np.max(curve.profiles[:, :, 0], axis=1))


def special_point_curves(cycle_branches: Sequence, params: tuple[str, str], window: Window,
                         *, kinds: Sequence[str] = CURVE_KINDS, ntst: int | None = None,
                         max_steps: int = 600, ds_max: float | None = None,
                         fixed: dict | None = None, cusp_tol: float = CUSP_TOL
                         ) -> FreeplayCurves:
    """The curves in ``params`` = (a, b) (a the branches' parameter, V) of every special point
    of the given ``kinds`` of the engine CycleBranch objects ``cycle_branches`` (halves of one
    branch in a; a point found on two halves is followed once), each in both directions inside
    ``window`` on the branch's mesh (or ``ntst`` intervals), with the cusps where fold curves
    meet (module docstring). ``fixed`` is stored with the result (what the curves were
    computed at)."""
    for k in kinds:
        if k not in CURVE_KINDS:
            raise ParameterError(f"kinds: {k!r} is not one of {CURVE_KINDS}")
    if not (isinstance(max_steps, int) and max_steps >= 1):
        raise ParameterError(f"max_steps = {max_steps!r} must be an integer >= 1")
    seen: set = set()
    curves, failures = [], []
    b_start, n_used = math.nan, ntst
    for br in cycle_branches:
        for pt in br.points():
            key = (pt.type, round(float(pt.param), 7))
            if pt.type not in kinds or key in seen:
                continue
            seen.add(key)
            b_start = float(pt.p[br.problem.index(params[1])])
            st = ContinuationSettings(window=window, ntst=ntst or int(br.ntst),
                                      max_steps=max_steps, ds_max=ds_max or DS_MAX_CURVES)
            n_used = st.ntst
            try:
                halves = [continuation(pt, tuple(params), direction=s, settings=st)
                          for s in (-1, 1)]
            except ConvergenceError as exc:
                failures.append(f"{pt.type} at {params[0]} = {float(pt.param):.6g}: {exc}")
                continue
            lo, hi = halves

            def join(x, y):
                return np.concatenate([np.asarray(x)[::-1], np.asarray(y)[1:]])

            curves.append(SpecialCurve(
                pt.type, float(pt.param), join(lo.a, hi.a), join(lo.b, hi.b),
                join(lo.period, hi.period), join(_psi_amplitude(lo), _psi_amplitude(hi)),
                join(lo.theta, hi.theta), (_how_it_ends(lo), _how_it_ends(hi)),
                (str(lo.message), str(hi.message))))
    curves, cusps = find_cusps(curves, window, params, cusp_tol=cusp_tol)
    return FreeplayCurves(tuple(params), (window.a_min, window.a_max, window.b_min,
                                          window.b_max), float(b_start), int(n_used or 0),
                          dict(fixed or {}), tuple(curves), tuple(cusps), tuple(failures))


def _arrival(c: SpecialCurve, end: int, scales: tuple[float, float]) -> tuple[np.ndarray, int]:
    """The scaled end point of a curve and the unit direction it arrives in (over a chord of
    length ~CHORD)."""
    a, b = c.a / scales[0], c.b / scales[1]
    if end == 0:
        a, b = a[::-1], b[::-1]
    p = np.array([a[-1], b[-1]])
    for k in range(a.size - 2, -1, -1):
        q = np.array([a[k], b[k]])
        if np.hypot(*(p - q)) >= CHORD or k == 0:
            u = p - q
            return p, u / max(np.hypot(*u), 1e-300)
    return p, np.zeros(2)


def find_cusps(curves: Sequence[SpecialCurve], window: Window, params: tuple[str, str], *,
               cusp_tol: float = CUSP_TOL) -> tuple[list[SpecialCurve], list[FoldCusp]]:
    """Pairs of failed fold-curve ends that meet in a cusp (module docstring): the curves with
    those ends marked 'cusp' and the cusps."""
    scales = window.scales
    ends = [(i, e) for i, c in enumerate(curves) if c.type == "LPC" and c.a.size >= 3
            for e in (0, 1) if c.ends[e] == "failed"]
    out = list(curves)
    cusps = []
    used: set = set()
    for x, (i, ei) in enumerate(ends):
        for j, ej in ends[x + 1:]:
            if (i, ei) in used or (j, ej) in used or i == j:
                continue
            ci, cj = curves[i], curves[j]
            ki, kj = (0 if ei == 0 else -1), (0 if ej == 0 else -1)
            pi_, ui = _arrival(ci, ei, scales)
            pj, uj = _arrival(cj, ej, scales)
            gap = float(np.hypot(*(pi_ - pj)))
            T_gap = abs(ci.period[ki] - cj.period[kj]) / abs(ci.period[ki])
            align = float(ui @ uj)
            if not (gap < cusp_tol and T_gap < cusp_tol and align > CUSP_ALIGNMENT):
                continue
            used |= {(i, ei), (j, ej)}
            cusp = FoldCusp(float(0.5 * (ci.a[ki] + cj.a[kj])), float(0.5 * (ci.b[ki]
                                                                          + cj.b[kj])),
                            float(abs(ci.a[ki] - cj.a[kj])), float(abs(ci.b[ki] - cj.b[kj])),
                            float(0.5 * (ci.period[ki] + cj.period[kj])), float(T_gap),
                            float(0.5 * (ci.amplitude[ki] + cj.amplitude[kj])), align,
                            (i, ei, j, ej))
            cusps.append(cusp)
            a, b = params
            where = (f"({a}, {b}) = ({cusp.a:.6g}, {cusp.b:.6g}) {UNITS.get(a, '')}, "
                     f"{UNITS.get(b, '')}")
            for (k, e), (other, _) in (((i, ei), (j, ej)), ((j, ej), (i, ei))):
                c = out[k]
                ends_, msgs = list(c.ends), list(c.messages)
                ends_[e] = "cusp"
                msgs[e] = (f"met the LPC curve from {a} = {curves[other].start:.5g} in a cusp "
                           f"of folds of cycles at {where} (their tangent in ({a}, {b}) "
                           f"vanishes there; the engine's message: {c.messages[e]})")
                out[k] = dataclasses.replace(c, ends=tuple(ends_), messages=tuple(msgs))
    return out, cusps


# ------------------------------------------------------------------ figure
def plot_curves(curves: Sequence[FreeplayCurves], labels: Sequence[str] | None = None,
                ax=None):
    """The LPC (solid) and TR (dashed) curves in (a, b), cusps marked (x), the start line
    b = b_start dotted. One colour per result in ``curves`` (e.g. per d)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 4.5))
    else:
        fig = ax.figure
    for n, res in enumerate(curves):
        col = f"C{n}"
        lab = labels[n] if labels is not None else None
        for c in res.curves:
            ls = "-" if c.type == "LPC" else "--"
            ax.plot(c.a, c.b, ls, color=col, lw=1.2,
                    label=(f"{lab}: {c.type}" if lab else c.type) if c is next(
                        (d for d in res.curves if d.type == c.type), None) else None)
        for x in res.cusps:
            ax.plot(x.a, x.b, "x", color="k", ms=7)
        ax.axhline(res.b_start, color="0.5", lw=0.6, ls=":")
    a, b = curves[0].params
    ax.set_xlabel(f"{a} [{UNITS.get(a, '')}]")
    ax.set_ylabel(f"{b} [{UNITS.get(b, '')}]")
    ax.set_title("folds of cycles (LPC, solid) and torus points (TR, dashed); x: cusp",
                 fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig
