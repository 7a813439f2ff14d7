"""Continuation of periodic orbits in one parameter by orthogonal collocation.

Branches start at a Hopf point (the first step is taken along the critical eigenvector), at a
periodic orbit found by time simulation (:class:`OrbitGuess`; needed for isolas, which no Hopf
point reaches), at a fold of cycles (:func:`cycles_from_fold`: corrected and left along the
fold's tangent, e.g. a point of an LPC curve, which reaches isolas too), at a branch point of
cycles (the step is taken along the second null vector) or at a period-doubling point (the
orbit traversed twice, left along the Floquet eigenfunction of the multiplier -1).
Along the branch, Floquet multipliers from the condensed collocation blocks give stability and
the test functions:

* LPC - the parameter component of the tangent (fold of cycles);
* TR  - |mu| - 1 for every complex multiplier pair (torus / Neimark-Sacker), tracked by
  continuity from point to point;
* PD  - mu + 1 for every real multiplier (period doubling);
* BP  - mu - 1 for every real non-trivial multiplier (branch point of cycles; dropped where an
  LPC is found in the same step, since a fold also moves one multiplier through +1).

Each sign change is located by secant iteration on the step length. A branch ends where it
returns to a Hopf point (amplitude -> 0), where it closes on itself (an isola), on leaving the
parameter window, or on a failure (the message says where and why). A branch that closes on
itself (an isola) ends on its first point exactly and is marked ``closed``; its stable
intervals are counted round the loop.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from .branch import BranchMixin, true_runs
from .collocation import (CollocationMesh, Discretisation, evaluate_piecewise,
                          evaluate_piecewise_many, extrema_piecewise_many)
from .errors import ConvergenceError, ParameterError
from .io import TRANSIENT
from .equilibria import match_eigenvalues, real_eigenvalues
from ._equilibrium_kernels import nearest_assignment, real_eigvals
from ._floquet import _EPS, _trivial_error, multiplier_check, periodic_multipliers
from ._refine import REFINE_FACTORS, REFINE_MAX_NTST, refined_multipliers
from .palc import PALCPoint, PALCProblem, PALCResult, _wnorm, palc
from .points import CyclePoint, HopfPoint, SpecialPoint
from .problem import ODEProblem
from .progress import Progress
from .settings import ContinuationSettings, Status

__all__ = ["CORRECTED", "CycleBranch", "OrbitGuess", "branch_tangent", "correct_orbit",
           "cycles_from_fold", "cycles_from_hopf", "cycles_from_orbit", "cycles_from_point",
           "orbit_guess_from_samples"]

_STABLE_TOL = 1e-6


@dataclass(frozen=True)
class OrbitGuess:
    """An approximate periodic orbit to start a cycle branch from (e.g. from a simulation).

    Attributes
    ----------
    problem : ODEProblem
        The ODE.
    period : float
        Period (time units of the problem).
    tau : ndarray (K,)
        Phases in [0, 1) of the samples.
    states : ndarray (K, n)
        States of one period at the phases tau.
    p : ndarray
        Parameter vector.
    param : str
        The continuation parameter.
    """

    problem: Any
    period: float
    tau: np.ndarray
    states: np.ndarray
    p: np.ndarray
    param: str

    @classmethod
    def from_samples(cls, problem: ODEProblem, t: np.ndarray, x: np.ndarray, p: np.ndarray,
                     param: str, *, component: int | None = None) -> "OrbitGuess":
        """One period of a settled, uniformly sampled oscillation (t (N,) in the problem's
        time units, x (N, n)); see :func:`orbit_guess_from_samples`."""
        T, tau, X = orbit_guess_from_samples(t, x, component=component)
        return cls(problem=problem, period=T, tau=tau, states=X, p=np.array(p, dtype=float),
                   param=param)


@dataclass(frozen=True, repr=False)
class CycleBranch(BranchMixin):
    """A branch of periodic orbits in one parameter.

    Attributes
    ----------
    param_name : str
        Continuation parameter.
    p : ndarray
        Full parameter vector (other parameters fixed).
    ntst, ncol : int
        Discretisation.
    param : ndarray (M,)
        Parameter along the branch.
    period : ndarray (M,)
        Period (time units of the problem).
    multipliers : ndarray (M, n) complex
        Floquet multipliers, by decreasing modulus.
    trivial_error : ndarray (M,)
        |mu_trivial - 1| of the multipliers stored: their accuracy check (the trivial
        multiplier is exactly 1 for the true orbit). Above :data:`TRIVIAL_TOL` the point's
        stability is unknown.
    multiplier_rounding : ndarray (M,)
        eps ||M|| of the explicit monodromy product (the rounding level of its eigenvalues);
        where it exceeds :data:`ROUNDING_TOL` (or the trivial error fails) the multipliers
        are those of the periodic QR iteration on the interval transfer matrices.
    n_unstable : ndarray (M,)
        Multipliers outside the unit circle (the trivial one excluded); -1 where the
        multipliers failed their check (stability unknown).
    observable_names : tuple of str
        Names of the observables (the problem's ``observables`` hook; by default the
        states), with their units where the problem gives them.
    maxima, amplitudes : ndarray (M, K)
        Maximum and half peak-to-peak of each observable over the orbit.
    dominant_dof : tuple of str
        The problem's label of each orbit (``classify_orbit`` hook), '' if the problem has
        none.
    mesh : ndarray (M, ntst + 1)
        Mesh of each orbit.
    profiles : ndarray (M, ntst ncol + 1, n)
        Node values of each orbit (tau = mesh nodes, t = T tau).
    special_points : tuple of SpecialPoint
        :class:`HopfPoint` (H) and :class:`CyclePoint` (LPC, TR, PD, BP, EP), in branch order.
    status : Status
        Why the branch ended.
    message : str
        Why the branch ended, and where.
    closed : bool
        The branch closed on itself (an isola, or a loop it ran onto): its last point is its
        first (for an isola) or an earlier point.
    settings : ContinuationSettings
        The resolved settings it was computed with.
    problem : ODEProblem or None
        The problem (transient: not saved; :meth:`with_problem` after loading).
    """

    _along = ("param", "period", "multipliers", "trivial_error", "multiplier_rounding",
              "n_unstable", "maxima",
              "amplitudes", "dominant_dof", "mesh", "profiles")

    param_name: str
    p: np.ndarray
    ntst: int
    ncol: int
    param: np.ndarray
    period: np.ndarray
    multipliers: np.ndarray
    trivial_error: np.ndarray
    multiplier_rounding: np.ndarray
    n_unstable: np.ndarray
    observable_names: tuple[str, ...]
    maxima: np.ndarray
    amplitudes: np.ndarray
    dominant_dof: tuple[str, ...]
    mesh: np.ndarray
    profiles: np.ndarray
    special_points: tuple[SpecialPoint, ...]
    status: Status
    message: str
    closed: bool = False
    settings: ContinuationSettings = field(default_factory=ContinuationSettings)
    problem: Any = field(default=None, compare=False, repr=False, metadata=TRANSIENT)
    #: how to rebuild the problem after loading (see :mod:`.registry`); set from ``problem``
    problem_spec: str = field(default="", compare=False, repr=False)
    #: floating-point warnings numpy raised inside the problem's own functions during the
    #: run (e.g. ``"overflow (49 times)"``), collected instead of printed; () for none (and
    #: for files written before the field existed)
    warnings: tuple[str, ...] = field(default=())

    @property
    def stable(self) -> np.ndarray:
        """Stability of each orbit (False where it is unknown: :attr:`stability_known`)."""
        return self.n_unstable == 0

    @property
    def stability_known(self) -> np.ndarray:
        """Whether each orbit's multipliers passed their accuracy check."""
        return self.n_unstable >= 0

    @property
    def stability(self) -> tuple[str, ...]:
        """'stable', 'unstable' or 'unknown' (multipliers that failed their check) per orbit."""
        return tuple("unknown" if k < 0 else "stable" if k == 0 else "unstable"
                     for k in self.n_unstable.tolist())

    def observable(self, name: str, kind: str = "max") -> np.ndarray:
        """Maxima (``kind='max'``) or amplitudes (``'amp'``) of one observable along the branch."""
        i = self.observable_names.index(name)
        return (self.maxima if kind == "max" else self.amplitudes)[:, i]

    def orbit(self, index: int, n_points: int = 400) -> tuple[np.ndarray, np.ndarray]:
        """Orbit ``index`` sampled uniformly in time: (t (P,) in the problem's time units,
        states (P, n))."""
        m = CollocationMesh(self.mesh[index], self.ncol)
        tau = np.linspace(0.0, 1.0, n_points, endpoint=False)
        return tau * self.period[index], evaluate_piecewise(m, self.profiles[index], tau)

    def orbit_at(self, index: int) -> CyclePoint:
        """Orbit ``index`` as a point to continue from (``continuation(br.orbit_at(k))``)."""
        return self._bind(_cycle_point("EP", index, self, self.multipliers[index]))

    def guess_at(self, index: int, *, param: str | None = None, p: np.ndarray | None = None,
                 n_points: int = 400, problem: ODEProblem | None = None) -> OrbitGuess:
        """Orbit ``index`` as a guess to restart from in another parameter (``param``, default
        the branch's) or at another parameter vector ``p`` (default the orbit's own): the
        orbit sampled at ``n_points`` uniform phases; ``continuation(guess)`` corrects it
        there and continues. ``problem`` defaults to the branch's."""
        problem = problem or self.problem
        if problem is None:
            from .errors import ParameterError
            raise ParameterError("guess_at: this branch is not bound to a problem (pass "
                                 "problem=)")
        if p is None:
            p = np.array(self.p, dtype=float)
            p[problem.index(self.param_name)] = self.param[index]
        t, X = self.orbit(index, n_points)
        T = float(self.period[index])
        return OrbitGuess(problem=problem, period=T, tau=t / T, states=X,
                          p=np.array(p, dtype=float), param=param or self.param_name)

    def stable_intervals(self) -> list[tuple[float, float, str]]:
        """Parameter intervals of stable orbits, ``(start, end, dominant_dof)``, with the ends
        at located special points where one bounds the interval. On a closed branch a stable
        run through its first (= last) point is one interval."""
        out = []
        st = self.stable
        M = st.size
        sp_by_index: dict[int, list] = {}
        for s in self.special_points:
            if s.type in ("TR", "LPC", "PD", "BP", "H"):
                sp_by_index.setdefault(s.index, []).append(s)
        runs = true_runs(st)
        wrap = (self.closed and len(runs) > 1 and runs[0][0] == 0 and runs[-1][1] == M - 1
                and self._closes_on_start())
        for k, (i, j) in enumerate(runs):
            if wrap and k == 0:
                continue
            a = self._edge(i, -1, sp_by_index)
            b = self._edge(j, +1, sp_by_index)
            idx = list(range(i, j + 1))
            if wrap and k == len(runs) - 1:
                b = self._edge(runs[0][1], +1, sp_by_index)
                idx += list(range(runs[0][0], runs[0][1] + 1))
            dofs = [self.dominant_dof[q] for q in idx if self.dominant_dof[q]]
            dom = max(set(dofs), key=dofs.count) if dofs else ""
            if wrap and k == len(runs) - 1:
                lo = min(self.param[q] for q in idx)
                hi = max(self.param[q] for q in idx)
                lo, hi = min(lo, a, b), max(hi, a, b)
            else:
                lo, hi = sorted((a, b))
            if hi > lo:
                out.append((float(lo), float(hi), dom))
        # merge overlapping runs of the same type (a loop started inside a stable run has that
        # run split at its start)
        out.sort()
        merged: list[tuple[float, float, str]] = []
        for a, b, d in out:
            for k, (a2, b2, d2) in enumerate(merged):
                if d2 == d and a <= b2 + 1e-9 * max(1.0, abs(b2)) and b >= a2:
                    merged[k] = (min(a, a2), max(b, b2), d)
                    break
            else:
                merged.append((a, b, d))
        return merged

    def _closes_on_start(self) -> bool:
        return bool(self.param[0] == self.param[-1] and self.period[0] == self.period[-1])

    def _edge(self, i: int, side: int, sp_by_index: dict) -> float:
        """Parameter of the boundary of a stable run at point i (side -1: before, +1: after)."""
        k = i if side < 0 else i + 1
        cands = sp_by_index.get(k, [])
        if not cands and side > 0 and i == self.param.size - 1:
            cands = sp_by_index.get(i, [])
        if cands:
            return cands[0].param
        if side < 0 and i == 0 or side > 0 and i == self.param.size - 1:
            return float(self.param[i])
        nb = i + side
        return float(0.5 * (self.param[i] + self.param[nb]))

    def summary(self) -> dict:
        """JSON-ready summary: special points and stable intervals."""
        return {"param_name": self.param_name, "status": str(self.status),
                "message": self.message, "closed": self.closed,
                "n_points": int(self.param.size),
                "special_points": [_sp_summary(s) for s in self.special_points],
                "stable_intervals": [[a, b, d] for a, b, d in self.stable_intervals()]}

    def _columns(self) -> dict[str, np.ndarray]:
        cols: dict[str, Any] = {self.param_name: self.param, "period": self.period,
                                "n_unstable": self.n_unstable, "stable": self.stable,
                                "dominant_dof": np.array(self.dominant_dof, dtype=object),
                                "max_abs_multiplier": np.abs(self.multipliers).max(axis=1)}
        for k, name in enumerate(self.observable_names):
            cols[f"{name}_max"] = self.maxima[:, k]
            cols[f"{name}_amplitude"] = self.amplitudes[:, k]
        return cols


def _sp_summary(s: SpecialPoint) -> dict:
    d = s.summary()
    d.setdefault("dominant_dof", "")
    return d


# ---------------------------------------------------------------------------- driver
@dataclass
class _State:
    disc: Discretisation
    ref_mult: np.ndarray | None = None
    steps: int = 0
    start_y: np.ndarray | None = None
    left_start: bool = False
    max_amp: float = 0.0
    stop_reason: str | None = None
    hopf_end: bool = False
    closed: bool = False
    extra: dict = field(default_factory=dict)


def _unit_suffix(problem: ODEProblem) -> str:
    """`` <unit>`` of the problem's time (``""`` for dimensionless time), for messages."""
    unit = getattr(problem, "time_unit", "")
    return f" {unit}" if unit else ""


def _weights(disc: Discretisation) -> np.ndarray:
    w = np.empty(disc.size)
    _fill_weights(disc.mesh.node_weights, disc.n, w)
    return w


@numba.njit(cache=True)
def _fill_weights(node_w: np.ndarray, n: int, w: np.ndarray) -> None:  # pragma: no cover
    """w <- (each node weight n times, then 1, 1): the arclength weights of a cycle's
    unknowns (node values, T, parameter), in place."""
    k = 0
    for i in range(node_w.shape[0]):
        for _ in range(n):
            w[k] = node_w[i]
            k += 1
    w[k] = 1.0
    w[k + 1] = 1.0


@numba.njit(cache=True)
def _node_scale(U: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """max(max_i |U_i,c|, 1e-12) per component c (nan where a column holds a nan, as
    ``np.maximum(np.max(np.abs(U), axis=0), 1e-12)``)."""
    nn, n = U.shape
    out = np.empty(n)
    for c in range(n):
        best = abs(U[0, c])
        for i in range(1, nn):
            v = abs(U[i, c])
            if v > best or math.isnan(v):
                best = v
                if math.isnan(v):
                    break
        out[c] = best if (math.isnan(best) or best > 1e-12) else 1e-12
    return out


@numba.njit(cache=True)
def _returns_to(trace: np.ndarray, k: int, par: float, T: float, amp: float, t_par: float,
                max_amp: float) -> np.ndarray:  # pragma: no cover - compiled
    """Indices i < k - 6 of the earlier points (trace rows: parameter, period, amplitude,
    parameter component of the unit tangent) that the current point (par, T, amp, t_par)
    revisits: parameter, period and amplitude within 0.5 % (of max(1, |par|), T and the
    largest amplitude), moving the same way (|t_par| > 0.05), after the branch went more
    than 5 % away from that point in between."""
    out = np.empty(max(k - 6, 0), dtype=np.int64)
    nh = 0
    if abs(t_par) <= 0.05:
        return out[:0]
    ap = max(1.0, abs(par))
    am = max(max_amp, 1e-300)
    for i in range(k - 6):
        if (abs(trace[i, 0] - par) / ap < 5e-3 and abs(trace[i, 1] - T) / T < 5e-3
                and abs(trace[i, 2] - amp) / am < 5e-3 and trace[i, 3] * t_par > 0):
            pi = max(1.0, abs(trace[i, 0]))
            exc = 0.0
            for j in range(i + 1, k):
                e = max(abs(trace[j, 0] - trace[i, 0]) / pi,
                        abs(trace[j, 1] - trace[i, 1]) / trace[i, 1],
                        abs(trace[j, 2] - trace[i, 2]) / am)
                if e > exc:
                    exc = e
            if exc > 0.05:
                out[nh] = i
                nh += 1
    return out[:nh]


def _within_a_step_of_start(st: "_State", trace: np.ndarray, k: int, cur: tuple,
                            far_key: str) -> np.ndarray | None:
    """The previous point's trace row if the current point ``cur`` is back at the start
    (trace row 0) after the branch went more than 5 % away from it (parameter, period,
    amplitude relative to max(1, |par|), the start's period and the largest amplitude; the
    largest distance so far kept in ``st.extra[far_key]``): less than a step's change from
    it in each of them (or within 0.5 %), so that the next step would reach it; else
    None."""
    s0 = trace[0]
    scale = (max(1.0, abs(s0[0])), abs(s0[1]), max(st.max_amp, 1e-300))
    dev = max(abs(cur[q] - s0[q]) / scale[q] for q in range(3))
    st.extra[far_key] = max(st.extra.get(far_key, 0.0), dev)
    if k < 3 or st.extra[far_key] <= 0.05:
        return None
    prev = trace[k - 1]
    if any(abs(cur[q] - s0[q]) > max(5e-3 * scale[q], abs(cur[q] - prev[q]))
           for q in range(3)):
        return None
    return prev


def _close_on_start(st: "_State", key: str, mode: str) -> bool:
    st.closed = True
    st.extra["closed_on"] = 0
    st.extra[key] = mode
    st.stop_reason = "the branch closed on itself (isola)"
    return True


def _back_at_fold(st: "_State", trace: np.ndarray, k: int, cur: tuple) -> bool:
    """Whether a branch started at a fold (:func:`cycles_from_fold`) is back at it
    (:func:`_within_a_step_of_start`). The steps are too long for the 0.5 % box of
    :func:`_returns_to` to catch the return next to the fold, where the orbit changes
    fastest. Sets the closure (on the first point) and ``fold_close``: ``"append"`` (the
    start is the next point of the loop) or ``"replace"`` (this step passed the fold - the
    parameter component of the tangent changed sign - and the start replaces the point
    beyond it)."""
    prev = _within_a_step_of_start(st, trace, k, cur, "fold_far")
    if prev is None:
        return False
    return _close_on_start(st, "fold_close", "replace" if cur[3] * prev[3] < 0 else "append")


def _back_at_start(st: "_State", trace: np.ndarray, k: int, cur: tuple) -> bool:
    """Whether a branch started from an orbit that is not a fold (a simulated orbit, a
    guess, a point of another branch) is back at its start, moving the same way
    (:func:`_within_a_step_of_start`). The 0.5 % box of :func:`_returns_to` alone misses a
    return that the steps straddle, and the branch runs round its loop again (an isola of
    circles continued from a circle: four folds for two). Sets the closure on the first
    point and ``start_close``: ``"replace"`` where this step passed the start (its parameter
    lies between the last two points), else ``"append"``."""
    prev = _within_a_step_of_start(st, trace, k, cur, "start_far")
    if prev is None or not cur[3] * trace[0][3] > 0:
        return False
    s0 = trace[0]
    return _close_on_start(st, "start_close", "replace" if (cur[0] - s0[0]) * (prev[0] - s0[0])
                           <= 0 else "append")


def _note_history(st: "_State", par: float, T: float) -> None:
    """Keep (parameter, period) of every point, for :func:`_homoclinic_note`."""
    st.extra.setdefault("history", []).append((par, T))


def _homoclinic_note(problem: ODEProblem, param: str, st: "_State") -> str:
    """'approaches a homoclinic orbit near p = ..., T = ...' where the branch's last points
    show the period growing at a nearly constant parameter: over the last points whose
    period at least tripled, the parameter moved by less than 1e-3 of max(1, |p|) and the
    period grew monotonically; '' otherwise."""
    hist = st.extra.get("history", [])
    if len(hist) < 6:
        return ""
    P = np.array(hist)
    a, T = P[:, 0], P[:, 1]
    k = len(T) - 1
    j = k
    while j > 0 and T[j - 1] < T[j]:
        j -= 1
    # the last run of growing periods; within it, the points with T >= T_end / 3
    seg = np.arange(j, k + 1)
    seg = seg[T[seg] >= T[k] / 3.0]
    if seg.size < 4 or T[k] < 3.0 * T[j]:
        return ""
    spread = float(np.ptp(a[seg]))
    if spread > 1e-3 * max(1.0, abs(a[k])):
        return ""
    unit = _unit_suffix(problem)
    return (f"; the branch approaches a homoclinic orbit near "
            f"{problem.describe(param, float(a[k]))}, T = {T[k]:.4g}{unit} (the period grew "
            f"from {T[seg[0]]:.4g} while {param} moved by {spread:.1e})")


@numba.njit(cache=True)
def _orbit_sizes(U: np.ndarray, w: np.ndarray) -> tuple[float, float]:  # pragma: no cover
    """The orbit's L2 size about its mean, sqrt(sum_i w_i |U_i - m|^2), and its largest
    excursion from it, max_i |U_i - m|, with m = sum_j w_j U_j, of node values U (nodes, n)
    and weights w, in one call (one mean for both)."""
    nn, n = U.shape
    mean = np.zeros(n)
    for i in range(nn):
        for c in range(n):
            mean[c] += w[i] * U[i, c]
    s = 0.0
    best = 0.0
    for i in range(nn):
        si = 0.0
        for c in range(n):
            d = U[i, c] - mean[c]
            s += w[i] * d * d
            si += d * d
        if si > best:
            best = si
    return math.sqrt(s), math.sqrt(best)


@numba.njit(cache=True)
def _all_finite(M: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Whether every entry of the matrix M is finite."""
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            if not math.isfinite(M[i, j]):
                return False
    return True


def _multipliers(disc: Discretisation, DF) -> np.ndarray:
    """The Floquet multipliers: eigenvalues of the monodromy matrix (LAPACK's dgeev, as
    numpy.linalg.eigvals calls it, without numpy's per-call checks)."""
    return real_eigenvalues(disc.monodromy(DF))


#: The multipliers are trusted where the trivial one is within this distance of 1 (branches
#: of a seven-state model at their meshes reach 4e-3; where the check fails - long orbits
#: near a saddle - the trivial multiplier is lost altogether, an error of order 1).
TRIVIAL_TOL = 1e-2
#: The explicit monodromy product's eigenvalues are recomputed from its factors (periodic QR)
#: where their rounding level eps ||M|| exceeds this, or the trivial one misses TRIVIAL_TOL.
ROUNDING_TOL = 1e-9


def _checked_multipliers(disc: Discretisation, DF) -> tuple[np.ndarray, float, float]:
    """The Floquet multipliers with their accuracy check: ``(mu, trivial error, rounding)``.

    The eigenvalues of the explicit monodromy product where they pass the check (the trivial
    multiplier within :data:`TRIVIAL_TOL` of 1, eps ||M|| below :data:`ROUNDING_TOL`);
    otherwise those of the periodic QR iteration on the interval transfer matrices
    (:func:`._floquet.periodic_multipliers`), accurate to rounding relative to each
    multiplier whatever their spread. ``rounding`` is eps ||M|| of the explicit product; the
    trivial error is that of the multipliers returned.
    """
    M = disc.monodromy(DF)
    # (finiteness, dgeev and the trivial multiplier's distance from 1 in one compiled call)
    mu, state, triv = _explicit_multipliers(M)
    if state == 1:                  # dgeev failed on a finite M: numpy's eigvals (and error)
        mu = real_eigenvalues(M)
        triv = multiplier_check(mu, 0.0)[0]
    if state != 2:
        # eps ||M||_F, as np.linalg.norm(M) computes it (the dot product of the flattened
        # matrix with itself, its square root), without norm's per-call checks
        Mr = M.ravel(order="K")
        rounding = _EPS * math.sqrt(float(Mr.dot(Mr)))
    else:
        rounding = math.inf
    if triv <= TRIVIAL_TOL and rounding <= ROUNDING_TOL:
        return mu, triv, rounding
    G = DF.transfer_matrices()
    if not np.all(np.isfinite(G)):
        return mu, math.inf, rounding
    mu_p = periodic_multipliers(G)
    triv_p, _ = multiplier_check(mu_p, 0.0)
    if triv_p <= triv or not math.isfinite(triv):
        return mu_p, triv_p, rounding
    return mu, triv, rounding


@numba.njit(cache=True)
def _explicit_multipliers(M: np.ndarray) -> tuple[np.ndarray, int, float]:  # pragma: no cover
    """The eigenvalues of the monodromy matrix M by dgeev (:func:`.equilibria.
    real_eigenvalues`) and the distance of the one nearest 1 from 1
    (:func:`._floquet.multiplier_check`), in one call: ``(mu, state, trivial error)``,
    state 0 where they are valid, 1 where dgeev failed on a finite M (the caller falls back
    to numpy), 2 where M is not finite (mu all nan, the error inf)."""
    n = M.shape[0]
    if not _all_finite(M):
        mu = np.empty(n, dtype=np.complex128)
        for i in range(n):
            mu[i] = complex(np.nan, 0.0)
        return mu, 2, math.inf
    vals, ok = real_eigvals(M)
    if not ok:
        return vals, 1, math.inf
    return vals, 0, _trivial_error(vals)


@numba.njit(cache=True)
def _matched_tests(ref: np.ndarray, mu: np.ndarray, t_param: float
                   ) -> tuple[np.ndarray, bool, np.ndarray]:  # pragma: no cover - compiled
    """:func:`.equilibria.match_eigenvalues` of mu against ref where both are finite and the
    nearest values are a permutation (its compiled case), then :func:`_cycle_tests`, in one
    call: ``(mu matched, done, tests)``; done False where the caller's path must run (a
    non-finite multiplier or reference, or an assignment that needs the Hungarian method)."""
    n = mu.shape[0]
    tv = np.empty(4)
    for i in range(n):
        if not (math.isfinite(mu[i].real) and math.isfinite(mu[i].imag)):
            return mu, False, tv
    for i in range(ref.shape[0]):
        if not (math.isfinite(ref[i].real) and math.isfinite(ref[i].imag)):
            return mu, False, tv
    cols, unique = nearest_assignment(ref, mu)
    if not unique:
        return mu, False, tv
    out = np.empty(cols.shape[0], dtype=np.complex128)
    for i in range(cols.shape[0]):
        out[i] = mu[cols[i]]
    _cycle_tests_into(out, t_param, tv)
    return out, True, tv


@numba.njit(cache=True)
def _cycle_tests_into(mu: np.ndarray, t_param: float,
                      tv: np.ndarray) -> None:  # pragma: no cover - compiled
    """:func:`_cycle_tests` compiled (the same operations in the same order), into tv."""
    it = 0
    dbest = abs(mu[0] - 1.0)
    for j in range(1, mu.shape[0]):
        d = abs(mu[j] - 1.0)
        if d < dbest:
            it, dbest = j, d
    tr = pd = bp = 1.0
    for j in range(mu.shape[0]):
        if j == it:
            continue
        z = mu[j]
        if abs(z.imag) > _COMPLEX_TOL * max(1.0, abs(z)):
            if z.imag > 0:
                tr *= math.tanh((z.real * z.real + z.imag * z.imag - 1.0) / 0.02)
        else:
            pd *= math.tanh((z.real + 1.0) / 0.01)
            bp *= math.tanh((z.real - 1.0) / 0.01)
            for i in range(j):
                w = mu[i]
                if i != it and not abs(w.imag) > _COMPLEX_TOL * max(1.0, abs(w)):
                    tr *= math.tanh((w.real * z.real - 1.0) / 0.02)
    tv[0] = t_param
    tv[1] = tr
    tv[2] = pd
    tv[3] = bp


def _trivial_index(mu: np.ndarray) -> int:
    return int(np.abs(mu - 1.0).argmin())


#: A multiplier is complex when its imaginary part exceeds this fraction of max(1, |mu|).
_COMPLEX_TOL = 1e-7


def _is_complex(z: complex) -> bool:
    return abs(z.imag) > _COMPLEX_TOL * max(1.0, abs(z))


_EVENT_TOL = 1e-4


def _event_is_genuine(name: str, mu: np.ndarray) -> bool:
    """At a located TR, PD or BP point some non-trivial multiplier must sit on the unit
    circle, at -1 or at +1 (within _EVENT_TOL)."""
    if name == "LPC":
        return True
    others = np.delete(mu, _trivial_index(mu))
    cplx = np.abs(others.imag) > _COMPLEX_TOL * np.maximum(1.0, np.abs(others))
    if name == "TR":
        d = np.abs(np.abs(others[cplx]) - 1.0)
    elif name == "PD":
        d = np.abs(others[~cplx].real + 1.0)
    else:
        d = np.abs(others[~cplx].real - 1.0)
    return bool(d.size and float(np.min(d)) < _EVENT_TOL)


#: At a fold of cycles the multiplier +1 is double (a Jordan block); on a discretised
#: branch the pair splits by about the square root of the discretisation's error, so both
#: are required within this distance of 1 (the trivial error's own test does not apply).
_FOLD_TOL = 0.1
#: Points on each side of a located fold of cycles within which the branch's stability is
#: read to confirm it where its double multiplier cannot be (:func:`_fold_by_stability`).
_FOLD_SIDE = 3


def _fold_by_stability(MU: np.ndarray, outside: np.ndarray, it: np.ndarray,
                       known: np.ndarray, index: int) -> bool:
    """Whether the branch's own stability confirms a fold of cycles located in the step
    ending at point ``index``: the nearest points on each side (within :data:`_FOLD_SIDE`)
    whose multipliers passed their check differ by exactly one multiplier outside the unit
    circle, and that multiplier is real and positive (it passed through +1, as at a fold; a
    period doubling moves one through -1, a torus point a pair).

    Where the orbit is ill-conditioned (long periods with strong contraction) the
    multipliers of the fold itself cannot show the double +1 on any affordable mesh, while
    those a few points away pass their check: demo ``ab`` at B = 16, NTST 40, the fold at
    D = 0.13063732 (period 13.8) keeps its two multipliers nearest 1 at (0.02, 0.1) from 1
    on 160 and on 320 intervals, and one real multiplier leaves the unit circle between the
    points next to it (1 and 0 outside, both checked).

    Parameters
    ----------
    MU : ndarray (M, n)
        The multipliers of the branch's points (as computed at each point).
    outside : ndarray of bool (M, n)
        Which of them lie outside the unit circle.
    it : ndarray of int (M,)
        The index of each point's trivial multiplier.
    known : ndarray of bool (M,)
        Which points' multipliers passed their check.
    index : int
        The point after the located fold."""
    M = MU.shape[0]
    before = [k for k in range(index - 1, max(index - 1 - _FOLD_SIDE, -1), -1) if known[k]]
    after = [k for k in range(index, min(index + _FOLD_SIDE, M)) if known[k]]
    if not before or not after:
        return False
    a, b = before[0], after[0]

    def real_positive_outside(k: int) -> int:
        others = np.delete(np.arange(MU.shape[1]), it[k])
        m = MU[k, others]
        real = np.abs(m.imag) <= _COMPLEX_TOL * np.maximum(1.0, np.abs(m))
        return int(np.sum(outside[k, others] & real & (m.real > 0)))

    n_a = int(np.sum(outside[a]) - outside[a, it[a]])
    n_b = int(np.sum(outside[b]) - outside[b, it[b]])
    return abs(n_a - n_b) == 1 and abs(real_positive_outside(a) - real_positive_outside(b)) == 1


def _fold_confirmed(mu: np.ndarray) -> bool:
    """Whether the two multipliers nearest +1 are both within :data:`_FOLD_TOL` of it."""
    if mu.size < 2 or not np.all(np.isfinite(mu)):
        return False
    d = np.sort(np.abs(mu - 1.0))
    return bool(d[1] < _FOLD_TOL)


#: Failing points in a row that the finer meshes did not rescue, after which a branch stops
#: trying them (until a point passes its check on its own mesh again).
_REFINE_GIVE_UP = 3


def _finer_multipliers(problem: ODEProblem, p: np.ndarray, ip: int, y: np.ndarray,
                       t: np.ndarray, tau: np.ndarray, settings: ContinuationSettings,
                       mu: np.ndarray, triv: float, rounding: float, *,
                       accept=None, every_factor: bool = False
                       ) -> tuple[np.ndarray, float, float, int]:
    """The multipliers of an orbit whose own failed their check, from the orbit solved again
    on its mesh split 2, 4 (and 8) times (:func:`._refine.refined_multipliers`):
    ``(mu, trivial error, rounding, factor)`` of the first finer mesh whose multipliers pass
    ``accept`` (default: the trivial error within :data:`TRIVIAL_TOL`), else of the mesh with
    the smallest trivial error (``factor`` 1: the orbit's own).

    With ``every_factor`` every mesh of :data:`._refine.REFINE_FACTORS` up to
    :data:`._refine.REFINE_MAX_NTST` intervals is tried in turn (the trivial multiplier's
    error need not fall from one mesh to the next); otherwise the factors 2 and 4, stopping
    at a mesh no better than the one before by half."""
    if accept is None:
        def accept(m, tr):
            return tr <= TRIVIAL_TOL
    ntst = max(int(np.size(tau)) - 1, 1)
    factors = ([f for f in REFINE_FACTORS if f == REFINE_FACTORS[0]
                or ntst * f <= REFINE_MAX_NTST] if every_factor else [2, 4])
    best = (mu, triv, rounding, 1)
    for factor in factors:
        out = refined_multipliers(problem, p, ip, y, t, tau, settings.ncol, factor, settings,
                                  _checked_multipliers)
        if out is None:
            if every_factor:
                continue
            break
        if accept(out[0], out[1]):
            return out[0], out[1], out[2], factor
        if every_factor:
            if not out[1] >= best[1]:
                best = (out[0], out[1], out[2], factor)
            continue
        if not out[1] < 0.5 * best[1] and math.isfinite(best[1]):
            # no better on the finer mesh: a still finer one will not rescue it either
            break
        best = (out[0], out[1], out[2], factor)
    return best


def _unknown_stability_note(problem: ODEProblem, param: str, params: np.ndarray,
                            triv: np.ndarray, rounding: np.ndarray) -> str:
    """The sentence of a branch's message on the points whose multipliers failed their check
    ('' where none did)."""
    bad = ~(triv <= TRIVIAL_TOL)
    if not np.any(bad):
        return ""
    i = int(np.argmax(bad))
    why = (f"the trivial multiplier is {triv[i]:.1e} from 1" if math.isfinite(triv[i])
           else "the monodromy matrix is not finite")
    if math.isfinite(rounding[i]) and rounding[i] > ROUNDING_TOL:
        why += (f" (the monodromy product spans {rounding[i] / np.finfo(float).eps:.1e}: "
                "recomputed by periodic QR)")
    return (f"; stability unknown on {int(bad.sum())} of {bad.size} orbits, from "
            f"{problem.describe(param, float(params[i]))} on: {why} (no LPC, TR, PD or BP "
            "is read off them; try a larger ntst)")


def _circle_crossed(mu_prev: np.ndarray, mu_new: np.ndarray) -> bool:
    """Whether some multiplier (matched from point to point), complex at either end of a step,
    moves across the unit circle in it. The TR test is a product over the complex pairs inside
    and outside the circle: it also changes sign where a pair inside the circle meets on the
    real axis (or two real multipliers inside become a pair), which no torus point explains -
    and whose 'location' bisects a jump."""
    for a, b in zip(mu_prev.tolist(), mu_new.tolist()):
        if (_is_complex(a) or _is_complex(b)) and (abs(a) - 1.0) * (abs(b) - 1.0) <= 0.0:
            return True
    return False


def _cycle_tests(mu: np.ndarray, t_param: float) -> np.ndarray:
    """(LPC, TR, PD, BP) test functions from the multipliers.

    PD and BP are products over the real non-trivial multipliers of tanh((mu + 1) / 0.01) and
    tanh((mu - 1) / 0.01), so that they change sign only when a multiplier crosses, not when
    two multipliers exchange their order. TR is the product, over the pairs of non-trivial
    multipliers i < j whose product mu_i mu_j is real - a complex pair (|mu|^2) or two real
    multipliers - of tanh((mu_i mu_j - 1) / 0.02) (the other pairs' factors come in conjugate
    pairs, |mu_i mu_j - 1|^2 > 0): the sign of the eigenvalues mu_i mu_j - 1 of the bialternate
    product, as MatCont's Neimark-Sacker test. It changes sign where a complex pair crosses
    the unit circle or two real multipliers are reciprocal (a neutral saddle, no bifurcation:
    :func:`_circle_crossed` and :func:`_event_is_genuine` tell them apart), and, unlike a
    product over the complex pairs alone, not where two real multipliers become a pair (their
    product is the pair's |mu|^2: continuous), so such a change cannot cancel a crossing in
    the same step. (Plain Python over the n multipliers: numpy's per-call cost is larger than
    the arithmetic.)
    """
    it = _trivial_index(mu)
    tr = pd = bp = 1.0
    zs = mu.tolist()
    for j, z in enumerate(zs):
        if j == it:
            continue
        if _is_complex(z):
            if z.imag > 0:
                tr *= math.tanh((z.real * z.real + z.imag * z.imag - 1.0) / 0.02)
        else:
            pd *= math.tanh((z.real + 1.0) / 0.01)
            bp *= math.tanh((z.real - 1.0) / 0.01)
            for i in range(j):
                w = zs[i]
                if i != it and not _is_complex(w):
                    tr *= math.tanh((w.real * z.real - 1.0) / 0.02)
    return np.array([t_param, tr, pd, bp])


def _run(problem: ODEProblem, disc: Discretisation, y0: np.ndarray, t0: np.ndarray,
         settings: ContinuationSettings, *, from_hopf: bool, predict_first: bool,
         progress: bool, label: str, p: np.ndarray, keep_start: bool = False,
         no_step: bool = False, fold_start: bool = False) -> tuple[PALCResult, _State]:
    cyc = settings
    st = _State(disc=disc, start_y=None)
    if fold_start:
        st.extra["fold_start"] = True
    w = _weights(disc)

    def residual_jacobian(y):
        # (the driver only solves with it and takes its monodromy matrix: blocks factorised
        # in place, the kinematic equations eliminated first)
        return disc.residual_jacobian_reduced(y)

    def solve(DF, t, rhs):
        return disc.solve_bordered(DF, t, w, rhs)

    ip = problem.index(label)

    def skip_event(name, flipped, pts, new):
        # not located: an event _assemble drops for certain - a BP in the step of a fold, a TR
        # sign change with no complex multiplier crossing the unit circle, or a BP, PD or TR
        # next to a Hopf end
        if name == "BP" and "LPC" in flipped:
            return True
        if name == "TR" and not _circle_crossed(pts[-1].aux["multipliers"],
                                                new.aux["multipliers"]):
            return True
        return name in ("BP", "PD", "TR") and _surely_dropped_near_hopf_end(
            problem, pts, new, cyc.ncol, p, ip)

    planar = problem.n == 2

    def tests(y, DF, t):
        mu, triv, rounding = _checked_multipliers(disc, DF)
        factor = 1
        if triv <= TRIVIAL_TOL:
            st.extra["refine_failed"] = 0
        elif st.extra.get("refine_failed", 0) < _REFINE_GIVE_UP:
            # multipliers that failed their check: the orbit solved again on finer meshes
            # (given up after a few points in a row that it did not rescue: next to a
            # saddle's homoclinic orbit the discretisation error is amplified by the large
            # multiplier, and no affordable mesh brings the trivial one back)
            mu, triv, rounding, factor = _finer_multipliers(problem, p, ip, y, t,
                                                            disc.mesh.tau, cyc, mu, triv,
                                                            rounding, every_factor=True)
            st.extra["refine_failed"] = (0 if triv <= TRIVIAL_TOL else
                                         st.extra.get("refine_failed", 0) + 1)
        done = False
        if st.ref_mult is not None and mu.dtype == np.complex128 and (
                st.ref_mult.dtype == np.complex128):
            # the matching's compiled case and the test functions in one call
            mu_m, done, tv = _matched_tests(st.ref_mult, mu, float(t[-1]))
            if done:
                mu = mu_m
        if not done:
            if st.ref_mult is not None and np.all(np.isfinite(mu)) and np.all(
                    np.isfinite(st.ref_mult)):
                mu = match_eigenvalues(st.ref_mult, mu)
            tv = _cycle_tests(mu, t[-1])
        if not triv <= TRIVIAL_TOL:
            # multipliers that failed their check: no TR, PD or BP read off them
            tv[1:] = math.nan
        if planar:
            # the non-trivial multiplier of a planar orbit is exp(int div f) > 0: never a
            # torus or period doubling
            tv[1:3] = 1.0
        # (the mesh's own array: a mesh is never changed after it is made)
        return tv, {"multipliers": mu, "tau": disc.mesh.tau, "triv": triv, "rounding": rounding,
                    "refined": factor}

    def accept(y, DF):
        st.steps += 1
        if cyc.adapt_every and st.steps % cyc.adapt_every == 0:
            U = disc.nodes_of(y)
            new_mesh = disc.adapted_mesh(U, _node_scale(U))
            st.extra["old_mesh"] = disc.mesh
            y = disc.remesh(y, new_mesh)
            _fill_weights(disc.mesh.node_weights, disc.n, w)
        return y

    def transfer(v):
        # a vector of the mesh before the last adaptation (the tangent) onto the new mesh
        return disc.transferred(v, st.extra["old_mesh"])

    def on_accept(pt):
        if pt.aux.get("tau") is not disc.mesh.tau:
            pt.aux.pop("amps", None)             # of the orbit before its re-meshing
        pt.aux["tau"] = disc.mesh.tau          # the mesh of pt.y (adapted in accept)
        st.ref_mult = pt.aux["multipliers"]
        disc.set_reference(pt.y)
        # (the L2 size about the mean, _amplitude, and the largest excursion, _excursion, in
        # one compiled call)
        amp, size = _orbit_sizes(np.ascontiguousarray(disc.nodes_of(pt.y)),
                                 disc.mesh.node_weights)
        if st.start_y is None:
            st.start_y = pt.y.copy()
            st.extra["start_amp"] = amp
            st.extra["start_T"] = pt.y[-2]
        st.max_amp = max(st.max_amp, amp)
        # the Hopf-end test on the orbit's largest excursion from its mean: an orbit near a
        # homoclinic orbit spends most of its period at the saddle, and its mean-square
        # size shrinks while its excursion does not
        max_size = st.extra["max_size"] = max(st.extra.get("max_size", 0.0), size)
        _note_history(st, float(pt.y[-1]), float(pt.y[-2]))
        if pt.y[-2] > cyc.max_period:
            st.stop_reason = (f"the period exceeds max_period = {cyc.max_period:g}"
                              f"{_unit_suffix(problem)}")
        prev_amp = st.extra.get("prev_amp")
        falling = st.extra.get("falling", False)
        st.extra["prev_amp"] = size
        if prev_amp is not None:
            st.extra["falling"] = size < prev_amp
        if st.steps > 2 and size < cyc.min_amplitude * max_size:
            st.stop_reason = "the orbit shrank to a Hopf point"
            st.hopf_end = True
        elif (st.steps > 2 and falling and prev_amp is not None and size > prev_amp
              and prev_amp < 0.15 * max_size):
            # a large step went through the Hopf point and the branch is running back along
            # itself (the amplitude has a minimum at a small value): it ended there
            st.stop_reason = "the orbit shrank to a Hopf point (stepped through it)"
            st.hopf_end = True
        # closed loop: the branch passes a point it has already visited (the start, for an
        # isola continued from a simulated orbit; any earlier point, for a branch that has
        # jumped onto a loop) - same parameter, period and amplitude within 0.5 %
        # (moving in the same direction: the two sides of a fold also come close)
        # (parameter, period, amplitude, parameter component of the unit tangent) of every
        # point so far, in a buffer that doubles when full
        trace, k = st.extra.get("trace"), st.extra.get("trace_n", 0)
        if trace is None or k == trace.shape[0]:
            grown = np.empty((max(64, 2 * k), 4))
            if trace is not None:
                grown[:k] = trace[:k]
            trace = st.extra["trace"] = grown
        t_par = float(pt.t[-1] / max(_wnorm(pt.t, w), 1e-300))
        cur = (float(pt.y[-1]), float(pt.y[-2]), amp, t_par)
        if k > 8:
            hit = _returns_to(trace, k, cur[0], cur[1], cur[2], cur[3], st.max_amp)
            if st.extra.get("fold_start") and not st.hopf_end and _back_at_fold(st, trace, k,
                                                                                 cur):
                hit = np.zeros(0, dtype=np.int64)
            elif (not st.extra.get("fold_start") and not from_hopf and not st.hopf_end
                  and not (hit.size and hit[0] == 0) and _back_at_start(st, trace, k, cur)):
                hit = np.zeros(0, dtype=np.int64)
            if hit.size and not st.hopf_end:
                st.stop_reason = ("the branch closed on itself (isola)" if hit[0] == 0 and
                                  not from_hopf else
                                  f"the branch returned to an earlier point (at {label} = "
                                  f"{trace[hit[0], 0]:.6g}): a closed loop")
                st.closed = True
                st.extra["closed_on"] = int(hit[0])
        if k == 0 and st.extra.get("fold_start"):
            # the start is a fold (t_par = 0 up to rounding): the closure test of
            # _returns_to, which needs a direction, never takes it; _back_at_fold does
            cur = (cur[0], cur[1], cur[2], 0.0)
        trace[k] = cur
        st.extra["trace_n"] = k + 1

    prob = PALCProblem(residual_jacobian=residual_jacobian, solve=solve, weights=w,
                       param_index=disc.size - 1, tests=tests,
                       test_names=("LPC", "TR", "PD", "BP"),
                       accept=accept, describe=lambda y: problem.describe(label, float(y[-1])),
                       on_accept=on_accept, skip_event=skip_event, residual=disc.residual,
                       transfer=transfer, chord=disc.chord,
                       # (the step's one Jacobian is the previous point's where that
                       # converges; the factorised blocks of a system with kinematic
                       # equations eliminated are not bordered anew)
                       reuse_factorisation=disc._kin_layout is None)
    bar = cb = None
    if progress:
        # the window's fraction covered, not the step limit (continuation.progress)
        bar = Progress(f"cycles in {label}", settings.p_min, settings.p_max,
                       describe=lambda v: problem.describe(label, v))
        cb = bar.callback
    res = None
    try:
        res = palc(prob, y0, t0, settings, progress=cb, stop=(lambda: CORRECTED) if no_step else (lambda: st.stop_reason),
                   predict_first=predict_first, keep_start=keep_start,
                   quiet_start=fold_start)
    finally:
        if bar is not None:
            bar.close(str(res.status) if res is not None else "stopped")
    return res, st


def _cycle_point(type_: str, index: int, br_or_none, mu: np.ndarray, *,
                 y: np.ndarray | None = None, tau: np.ndarray | None = None, ncol: int = 4,
                 param_name: str = "", p: np.ndarray | None = None, dom: str = "",
                 located: bool = True, problem: Any = None,
                 tangent: np.ndarray | None = None) -> CyclePoint:
    """A :class:`CyclePoint` from a solution vector (y, mesh tau) or from orbit ``index`` of a
    branch."""
    if br_or_none is not None:
        br = br_or_none
        U = br.profiles[index]
        tau, ncol, T, a = br.mesh[index], br.ncol, float(br.period[index]), float(
            br.param[index])
        param_name, p, dom = br.param_name, br.p, br.dominant_dof[index]
    else:
        n = problem.n
        U = y[:-2].reshape(-1, n)
        T, a = float(y[-2]), float(y[-1])
    q = np.array(p, dtype=float)
    q[_index_of(br_or_none, problem, param_name)] = a
    mu_sorted = mu[np.argsort(-np.abs(mu))]
    angle = math.nan
    if type_ == "TR":
        crit = mu[np.argmin(np.abs(np.abs(mu) - 1.0) + 10 * (np.abs(mu.imag) < 1e-9))]
        angle = float(abs(np.angle(crit)))
    return CyclePoint(type=type_, index=int(index), param_name=param_name, param=a, p=q,
                      x=np.array(U[0], dtype=float), located=located, period=T,
                      ncol=int(ncol), mesh=np.array(tau, dtype=float),
                      profile=np.array(U, dtype=float), multipliers=mu_sorted,
                      dominant_dof=dom, torus_angle=angle, problem=problem,
                      tangent=np.zeros(0) if tangent is None else np.array(tangent, float))


def _index_of(br, problem, param_name: str) -> int:
    prob = problem if problem is not None else getattr(br, "problem", None)
    if prob is None:
        from .registry import unbound_message
        raise ParameterError(unbound_message(getattr(br, "problem_spec", ""), "this branch"))
    return prob.index(param_name)


#: Events (BP, PD, TR) on orbits smaller than this fraction of the branch's largest (each
#: observable relative to its largest amplitude) are dropped: next to a Hopf end point the
#: radial multiplier tends to 1, which is not a bifurcation.
_HOPF_END_SIZE = 0.05


def _amplitudes(problem: ODEProblem, pt: PALCPoint, ncol: int, p: np.ndarray,
                ip: int) -> np.ndarray:
    """Half the peak-to-peak range of each observable of a stored point's orbit (sampled at
    512 phases, as ``_assemble`` samples the branch); kept in ``pt.aux["amps"]`` (dropped by
    ``on_accept`` when the point is re-meshed)."""
    amps = pt.aux.get("amps")
    if amps is None:
        q = p.copy()
        q[ip] = pt.y[-1]
        X = evaluate_piecewise(CollocationMesh(pt.aux["tau"], ncol),
                               pt.y[:-2].reshape(-1, problem.n),
                               np.linspace(0.0, 1.0, 512, endpoint=False))
        amps = np.array([0.5 * float(np.ptp(v)) for v in problem.observables(X, q).values()])
        pt.aux["amps"] = amps
    return amps


def _relative_size(amp: np.ndarray, largest: np.ndarray) -> np.ndarray:
    """The size of orbits with amplitudes ``amp`` (..., K): the largest observable amplitude
    relative to that observable's largest ``largest`` (K,) along the branch."""
    return np.max(amp / np.maximum(largest, 1e-300), axis=-1)


def _surely_dropped_near_hopf_end(problem: ODEProblem, pts: list[PALCPoint], new: PALCPoint,
                                  ncol: int, p: np.ndarray, ip: int) -> bool:
    """Whether an event at ``new`` will certainly be dropped by :func:`_assemble` as one on
    an orbit within :data:`_HOPF_END_SIZE` of a Hopf end: its size relative to the largest
    amplitudes among up to 6 of the points so far (a lower bound of the branch's largest)
    is below the threshold, with a margin for the re-meshing of the accepted point."""
    amp_new = _amplitudes(problem, new, ncol, p, ip)
    pick = np.unique(np.linspace(0, len(pts) - 1, min(len(pts), 6)).astype(int))
    known = np.vstack([amp_new] + [_amplitudes(problem, pts[i], ncol, p, ip) for i in pick])
    largest = np.max(np.abs(known), axis=0)
    if not np.any(largest > 0.0):
        return False
    return float(_relative_size(amp_new, largest)) < _HOPF_END_SIZE * (1.0 - 1e-6)


def _default_observed(problem: ODEProblem) -> bool:
    """Whether the problem observes its orbits by the states themselves and labels none
    (:class:`ODEProblem`'s own observables and classification)."""
    cls = type(problem)
    return (cls.observables is ODEProblem.observables
            and cls.observables_many is ODEProblem.observables_many
            and cls.classify_orbit is ODEProblem.classify_orbit
            and cls.classify_orbits is ODEProblem.classify_orbits)


def _assemble(problem: ODEProblem, disc: Discretisation, res: PALCResult, st: _State,
              p: np.ndarray, param: str, settings: ContinuationSettings,
              start: SpecialPoint | None) -> CycleBranch:
    n = problem.n
    pts = list(res.points)
    if st.closed and st.extra.get("closed_on") == 0 and len(pts) > 2:
        # an isola: end exactly on the first point, so the loop is closed (after the last
        # point, for a loop from a fold that stopped a step before it: _back_at_fold)
        if "append" in (st.extra.get("fold_close"), st.extra.get("start_close")):
            pts.append(pts[0])
        else:
            pts[-1] = pts[0]
    M = len(pts)
    params, periods, mults, triv, nun = [], [], [], [], []
    maxima, amps, dom = [], [], []
    names: tuple[str, ...] = ()
    ip = problem.index(param)
    # every orbit sampled at 512 phases, observed and labelled in one call each
    samples = np.linspace(0.0, 1.0, 512, endpoint=False)
    Q = np.tile(np.asarray(p, dtype=float), (M, 1))
    Q[:, ip] = [pt.y[-1] for pt in pts]
    mesh_all = np.stack([pt.aux["tau"] for pt in pts]).astype(float, copy=False)
    prof_all = np.stack([pt.y[:-2].reshape(-1, n) for pt in pts])
    if _default_observed(problem):
        # the states themselves, no labels: their largest and smallest sampled values in
        # one compiled call, without the (M, 512, n) samples (the same numbers)
        hi, lo = extrema_piecewise_many(mesh_all, prof_all, settings.ncol, samples)
        names = tuple(f"x{i}" for i in range(n))
        maxima = hi.tolist()
        amps = (0.5 * (hi - lo)).tolist()
        dom = [""] * M
    else:
        X = evaluate_piecewise_many(mesh_all, prof_all, settings.ncol, samples)
        obs = problem.observables_many(X, Q)
        names = tuple(obs)
        if names:
            stacked = np.stack([obs[k] for k in names], axis=1)         # (M, K, 512)
            maxima = np.max(stacked, axis=2).tolist()
            amps = (0.5 * np.ptp(stacked, axis=2)).tolist()
        dom = list(problem.classify_orbits(X, Q))
    # multipliers of all points at once: by decreasing modulus, the trivial one (nearest 1)
    # apart, those outside the unit circle counted
    MU = np.array([pt.aux["multipliers"] for pt in pts])
    rows = np.arange(M)
    with np.errstate(invalid="ignore"):
        it = np.argmin(np.nan_to_num(np.abs(MU - 1.0), nan=np.inf), axis=1)
        triv = np.array([pt.aux.get("triv", math.nan) for pt in pts], dtype=float)
        known = triv <= TRIVIAL_TOL
        outside = np.abs(MU) > 1.0 + _STABLE_TOL
    nun = np.where(known, np.sum(outside, axis=1) - outside[rows, it], -1)
    rounding = np.array([pt.aux.get("rounding", math.nan) for pt in pts], dtype=float)
    mults = np.take_along_axis(MU, np.argsort(-np.abs(MU), axis=1), axis=1)
    params = [float(pt.y[-1]) for pt in pts]
    periods = [float(pt.y[-2]) for pt in pts]
    specials: list[SpecialPoint] = []
    if start is not None:
        specials.append(start)
    # orbit size along the branch (each observable relative to its largest amplitude)
    largest = np.max(np.abs(np.array(amps)), axis=0) if amps else None
    amp_norm = _relative_size(np.array(amps), largest) if amps else np.ones(1)
    max_size = float(np.max(amp_norm))
    lpc_steps = {e.index for e in res.events if e.name == "LPC"}
    fold_loop = st.extra.get("fold_close") == "replace"
    for e in res.events:
        if e.index >= M + (0 if not st.closed else 1):
            continue
        if fold_loop and e.name == "LPC" and e.index >= M - 1:
            # a loop from a fold closes on it: a fold in its closing step is the start's
            continue
        if e.name == "BP" and e.index in lpc_steps:
            continue
        size = float(amp_norm[min(e.index, amp_norm.size - 1)])
        if e.name in ("BP", "PD", "TR") and size < _HOPF_END_SIZE * max_size:
            # next to a Hopf end point the radial multiplier tends to 1: not a bifurcation
            continue
        if e.name == "LPC" and st.hopf_end and e.index >= M - 2 and float(_relative_size(
                _amplitudes(problem, e.point, settings.ncol, p, ip), largest)
        ) < _HOPF_END_SIZE * max_size:
            # a branch that stepped through its Hopf end point turns back there (in one of
            # its last two steps: the stop is seen one point after the smallest orbit): its
            # parameter passes an extremum at the Hopf point itself (V - V_H ~ amplitude^2),
            # not at a fold of cycles (continued in two parameters, such a point follows the
            # Hopf curve with vanishing orbits)
            continue
        if e.name == "LPC" and not _fold_confirmed(e.point.aux["multipliers"]):
            # the parameter turns, but not two multipliers are at +1: at a fold of cycles
            # the trivial multiplier is double (a parameter that wiggles by rounding or
            # discretisation error turns without a fold). The located orbit solved again on
            # finer meshes decides: a fold's double multiplier is there.
            aux = e.point.aux
            mu_f, _, _, factor = _finer_multipliers(
                problem, p, ip, e.point.y, e.point.t, aux["tau"], settings, aux["multipliers"],
                aux.get("triv", math.inf), aux.get("rounding", math.nan),
                accept=lambda m, tr: _fold_confirmed(m))
            if not (factor > 1 and _fold_confirmed(mu_f)) and not _fold_by_stability(
                    MU, outside, it, known, e.index):
                # nor does the branch's stability change there by one multiplier through
                # +1: a turning of rounding or discretisation error, not a fold
                continue
            if factor > 1:
                # the finer mesh's multipliers (the best of them, if none showed the pair)
                aux["multipliers"], aux["refined"] = mu_f, factor
        if e.name != "LPC" and not e.point.aux.get("triv", math.inf) <= TRIVIAL_TOL:
            # the located point's multipliers failed their check: nothing is read off them
            continue
        if not _event_is_genuine(e.name, e.point.aux["multipliers"]):
            # a sign change of a tracked multiplier that is not a crossing: two pairs whose
            # arguments pass each other can swap slots in the matching (no multiplier is on
            # the unit circle / at -1 / at +1 at the located point)
            continue
        idx = min(e.index, M - 1)
        specials.append(_cycle_point(e.name, idx, None, e.point.aux["multipliers"],
                                     y=e.point.y,
                                     tau=e.point.aux["tau"], ncol=settings.ncol,
                                     param_name=param, p=p, dom=dom[idx],
                                     located=e.converged, problem=problem, tangent=e.point.t))
    homoclinic = _homoclinic_note(problem, param, st)
    if homoclinic and st.hopf_end:
        # not a Hopf end: the period grows at a nearly constant parameter
        st.hopf_end = False
        st.stop_reason = "the period grows at a nearly constant parameter"
    last = pts[-1]
    end = _cycle_point("EP", M - 1, None, last.aux["multipliers"], y=last.y,
                       tau=last.aux["tau"],
                       ncol=settings.ncol, param_name=param, p=p, dom=dom[-1],
                       problem=problem, tangent=last.t)
    if st.hopf_end:
        end = _terminal_hopf(problem, p, param, last, settings, n, M - 1, dom[-1]) or end
    specials.append(end)
    status = res.status
    message = res.message
    if st.stop_reason and status is not Status.INTERRUPTED:
        status = Status.COMPLETED
        message = f"stopped at {problem.describe(param, float(last.y[-1]))}: {st.stop_reason}"
    message += homoclinic
    message += _unknown_stability_note(problem, param, np.array(params), triv, rounding)
    specials.sort(key=lambda s: s.index)
    return CycleBranch(param_name=param, p=p.copy(), ntst=int(settings.ntst),
                       ncol=int(settings.ncol), param=np.array(params),
                       period=np.array(periods), multipliers=np.array(mults),
                       trivial_error=np.array(triv), multiplier_rounding=rounding,
                       n_unstable=np.array(nun),
                       observable_names=names, maxima=np.array(maxima),
                       amplitudes=np.array(amps), dominant_dof=tuple(dom),
                       mesh=mesh_all, profiles=prof_all,
                       special_points=tuple(specials), status=status, message=message,
                       closed=bool(st.closed), settings=settings, problem=problem)


def _terminal_hopf(problem: ODEProblem, p: np.ndarray, param: str, last,
                   settings: ContinuationSettings, n: int, index: int,
                   dom: str = "") -> HopfPoint | None:
    """Locate the Hopf point a shrinking branch ends at, from its last (small) orbit; it is
    labelled by that orbit (the problem's mode hooks are not run: the branch's own Hopf points
    carry them)."""
    from .equilibria import locate_hopf

    ip = problem.index(param)
    q = p.copy()
    q[ip] = last.y[-1]
    mesh = CollocationMesh(last.aux["tau"], settings.ncol)
    x_mean = mesh.node_weights @ last.y[:-2].reshape(-1, n)
    try:
        h = locate_hopf(problem, x_mean, q, param, index=index, labels=False)
    except ConvergenceError:
        return None
    if abs(h.param - last.y[-1]) > 0.15 * max(1.0, abs(last.y[-1])):
        return None
    return dataclasses.replace(h, dominant_dof=dom)


def _start_disc(problem: ODEProblem, p: np.ndarray, param: str,
                mesh: CollocationMesh) -> tuple[Discretisation, int]:
    ip = problem.index(param)
    return Discretisation(problem, np.array(p, dtype=float), ip, mesh), ip


def cycles_from_hopf(hopf: HopfPoint, *, settings: ContinuationSettings | None = None,
                     progress: bool = False, problem: ODEProblem | None = None) -> CycleBranch:
    """The branch of periodic orbits born at a located Hopf point (one-direction worker of
    :func:`~continuation.continuation`).

    The first step (``first_step``, weighted norm) is taken along the critical eigenvector;
    the branch is continued in the Hopf point's parameter. The mesh (``ntst``, ``ncol``) is
    that of ``settings``, else that of the settings of the branch the point was found on (a
    mesh given for the equilibria is the one their cycles are computed on), else the default.
    """
    problem = problem or hopf.problem
    settings = settings or ContinuationSettings()
    parent = getattr(hopf, "settings", None)
    if parent is not None:
        settings = settings.replace(**{k: getattr(parent, k) for k in ("ntst", "ncol")
                                       if getattr(settings, k) is None
                                       and getattr(parent, k) is not None})
    settings = settings.resolved("cycles")
    param = hopf.param_name
    p = np.array(hopf.p, dtype=float)
    mesh = CollocationMesh.uniform(settings.ntst, settings.ncol)
    disc, ip = _start_disc(problem, p, param, mesh)
    tau = mesh.nodes
    shape = np.real(hopf.q[None, :] * np.exp(2j * math.pi * tau)[:, None])
    y0 = np.concatenate([np.tile(hopf.x, tau.size), [hopf.period, hopf.param]])
    t0 = np.concatenate([shape.ravel(), [0.0, 0.0]])
    w = _weights(disc)
    t0 /= math.sqrt(np.sum(w * t0 * t0))
    disc.set_reference(np.concatenate([shape.ravel(), [hopf.period, hopf.param]]))
    run_settings = settings.replace(ds=math.copysign(
        min(max(settings.first_step, settings.ds_min), settings.ds_max), settings.ds))
    res, st = _run(problem, disc, y0, t0, run_settings, from_hopf=True, predict_first=True,
                   progress=progress, label=param, p=np.asarray(p, dtype=float))
    start = dataclasses.replace(hopf, index=0, problem=None, settings=None)
    br = _assemble(problem, disc, res, st, p, param, settings, start)
    # the Hopf point's label: that of the first orbits where the problem labels none
    sp = list(br.special_points)
    if not sp[0].dominant_dof and br.dominant_dof[0]:
        sp[0] = dataclasses.replace(sp[0], dominant_dof=br.dominant_dof[0])
    return dataclasses.replace(br, special_points=tuple(sp))


def orbit_guess_from_samples(t: np.ndarray, x: np.ndarray, *, component: int | None = None
                             ) -> tuple[float, np.ndarray, np.ndarray]:
    """One period of a (nearly) periodic sampled signal.

    Parameters
    ----------
    t : ndarray (N,)
        Uniform sample times (time units of the problem), covering several periods of a
        settled oscillation.
    x : ndarray (N, n)
        Samples.
    component : int, optional
        Component used for the section (default: the one with the largest normalised
        variance).

    Returns
    -------
    (T, tau, X)
        Period (time units of the problem), phases in [0, 1) and states of one period.

    Raises
    ------
    ConvergenceError
        If fewer than three upward crossings of the mean are found.
    """
    if component is None:
        component = int(np.argmax(np.var(x, axis=0)))
    s = x[:, component] - np.mean(x[:, component])
    up = np.where((s[:-1] < 0) & (s[1:] >= 0))[0]
    if up.size < 3:
        raise ConvergenceError("fewer than three upward crossings: no periodic orbit found")
    # sub-sample crossing times
    tc = t[up] - s[up] * (t[up + 1] - t[up]) / (s[up + 1] - s[up])
    T = float(np.median(np.diff(tc[-6:])))
    t_start = tc[-1] - T
    tau = np.linspace(0.0, 1.0, 200, endpoint=False)
    X = np.array([np.interp(t_start + tau * T, t, x[:, i]) for i in range(x.shape[1])]).T
    return T, tau, X


def cycles_from_orbit(guess: OrbitGuess, *, settings: ContinuationSettings | None = None,
                      direction: int = 1, progress: bool = False) -> CycleBranch:
    """A branch of periodic orbits started from an approximate orbit (one-direction worker of
    :func:`~continuation.continuation`).

    The guess (period T, one period of states sampled at phases tau) is interpolated onto
    a uniform mesh and corrected at the fixed parameter value, then continued in
    ``direction``.
    """
    return _from_guess(guess, settings, direction, progress, no_step=False)


#: The message of :func:`correct_orbit`'s one-orbit branch.
CORRECTED = "the orbit guess corrected at its parameter (no continuation step)"


def correct_orbit(guess: OrbitGuess, *, settings: ContinuationSettings | None = None
                  ) -> CycleBranch:
    """The orbit guess corrected by collocation at its fixed parameter value, with its Floquet
    multipliers: a :class:`CycleBranch` of that one orbit (status completed, message
    :data:`CORRECTED`), or a :class:`ConvergenceError` if the corrector does not converge.

    The same corrector as the first point of ``continuation(guess)`` (the guess interpolated
    onto a uniform mesh of ``settings.ntst`` intervals, three times ``newton_max_iter``
    Newton iterations); no step is taken, so nothing else is computed.
    """
    return _from_guess(guess, settings, 1, False, no_step=True)


def _from_guess(guess: OrbitGuess, settings: ContinuationSettings | None, direction: int,
                progress: bool, *, no_step: bool) -> CycleBranch:
    """The guess interpolated onto a uniform mesh of ``settings.ntst`` intervals, corrected at
    its parameter, then continued in ``direction`` (``no_step``: the corrected orbit only):
    the one start from an orbit guess, of :func:`cycles_from_orbit` and
    :func:`correct_orbit`."""
    problem = guess.problem
    settings = (settings or ContinuationSettings()).resolved("cycles")
    param = guess.param
    n = problem.n
    mesh = CollocationMesh.uniform(settings.ntst, settings.ncol)
    disc, ip = _start_disc(problem, guess.p, param, mesh)
    y0 = _guess_on_mesh(guess, mesh, n, ip)
    disc.set_reference(y0)
    t0 = np.zeros(y0.size)
    t0[-1] = 1.0 if direction >= 0 else -1.0
    res, st = _run(problem, disc, y0, t0, settings, from_hopf=False, predict_first=False,
                   progress=progress, label=param, p=np.array(guess.p, dtype=float),
                   no_step=no_step)
    if res.points and res.points[0].y.size == y0.size:
        osc0, osc = _oscillation(y0, n), _oscillation(res.points[0].y, n)
        if osc0 > 0.0 and osc < COLLAPSE_FRACTION * osc0:
            raise ConvergenceError(
                f"the orbit guess collapsed onto an equilibrium at {param} = "
                f"{res.points[0].y[-1]:.6g} (oscillation {osc:.2g} against the guess's "
                f"{osc0:.2g}): no periodic orbit was found there")
    return _assemble(problem, disc, res, st, np.array(guess.p, dtype=float), param, settings,
                     None)


#: A corrected orbit guess whose oscillation (the largest peak-to-peak range of a state over
#: the mesh) is below this fraction of the guess's has collapsed onto an equilibrium: a
#: constant solves the collocation equations at any period, so the corrector can converge to
#: it where no periodic orbit exists (a guess beyond a fold of cycles).
COLLAPSE_FRACTION = 1e-6


def _oscillation(y: np.ndarray, n: int) -> float:
    """The largest peak-to-peak range of a state over the mesh nodes of the unknowns y
    (nodes, then T and the parameter)."""
    U = np.asarray(y[:-2], float).reshape(-1, n)
    return float(np.max(np.ptp(U, axis=0)))


def _guess_on_mesh(guess: OrbitGuess, mesh: CollocationMesh, n: int, ip: int) -> np.ndarray:
    """The unknowns (nodes, T, a) of an orbit guess interpolated onto ``mesh``."""
    tt = np.append(guess.tau, 1.0)
    XX = np.vstack([guess.states, guess.states[:1]])
    U = np.array([np.interp(mesh.nodes, tt, XX[:, i]) for i in range(n)]).T
    return np.concatenate([U.ravel(), [guess.period, guess.p[ip]]])


def branch_tangent(point: CyclePoint, problem: ODEProblem | None = None) -> np.ndarray:
    """The unit tangent (weighted norm of the cycle branches) of the branch of cycles in the
    point's parameter through its orbit: the null vector z of the collocation Jacobian
    DF = [F_(u,T) F_a] at (u, T, a), on the point's mesh (unknowns: nodes, period, parameter),
    from the bordered system [DF; (W r)^T] z = (0, 1) with a random border r and once more with
    r = z. Oriented so that the period grows along it.

    At a fold of cycles F_(u,T) is singular and z = (v, 0), v its null vector: the direction
    in which the branch passes the fold, with no component in the parameter - the direction
    a start at fixed parameter (Newton on F at fixed a, singular there) cannot take, and
    along which the pseudo-arclength system [DF; z^T W] is regular.
    """
    problem = problem or point.problem
    mesh = CollocationMesh(np.asarray(point.mesh, float), int(point.ncol))
    disc, _ = _start_disc(problem, np.asarray(point.p, float), point.param_name, mesh)
    y = np.concatenate([np.asarray(point.profile, float).ravel(), [point.period, point.param]])
    disc.set_reference(y)
    _, DF = disc.residual_jacobian(y)
    w = _weights(disc)
    rhs = np.zeros(y.size)
    rhs[-1] = 1.0
    z = np.random.default_rng(5).normal(size=y.size)
    for _ in range(2):
        z = disc.solve_bordered(DF, z, w, rhs)
        z = z / math.sqrt(np.sum(w * z * z))
    if not np.all(np.isfinite(z)):
        raise ConvergenceError("the tangent of the branch at this orbit is not finite (the "
                               "collocation Jacobian has a null space of dimension > 1?)")
    return -z if z[-2] < 0 else z


#: A start of :func:`cycles_from_fold` is at the fold where, corrected, the parameter
#: component of its unit tangent (weighted norm) is below this: its first point is then the
#: branch's LPC point (and no event is detected in the step off it); farther from the fold
#: it is an ordinary first point, and the fold is found where the branch passes it.
FOLD_TANGENT_TOL = 1e-5


def _point_start(point: CyclePoint, settings: ContinuationSettings | None,
                 problem: ODEProblem | None):
    """What a branch from the orbit of a cycle point starts with: (problem, the settings
    resolved for cycles on the point's mesh and ncol, the parameter's name, the
    discretisation with the orbit as its phase reference, the parameter's index, the
    unknowns (nodes, T, a) of the orbit)."""
    problem = problem or point.problem
    settings = (settings or ContinuationSettings()).resolved("cycles")
    mesh = CollocationMesh(np.asarray(point.mesh, float), point.ncol)
    if settings.ncol != point.ncol:
        settings = settings.replace(ncol=point.ncol)
    if settings.ntst != mesh.ntst:
        settings = settings.replace(ntst=mesh.ntst)
    disc, ip = _start_disc(problem, point.p, point.param_name, mesh)
    y0 = np.concatenate([np.asarray(point.profile, float).ravel(), [point.period,
                                                                     point.param]])
    disc.set_reference(y0)
    return problem, settings, point.param_name, disc, ip, y0


def cycles_from_fold(point: CyclePoint, *, settings: ContinuationSettings | None = None,
                     direction: int = 1, progress: bool = False,
                     problem: ODEProblem | None = None) -> CycleBranch:
    """The branch of cycles in the point's parameter through a fold of cycles (one-direction
    worker of :func:`~continuation.continuation` for an LPC point), e.g. a point of an LPC
    curve on a line of its other parameter (:meth:`CycleCurve.point_where`).

    The orbit is corrected by pseudo-arclength Newton with the fold's tangent t
    (:func:`branch_tangent`) as the border, [F; t^T W (y - y0)] = 0, which is regular at the
    fold (a correction at the fixed parameter is singular there), and the branch leaves it
    along t (``direction`` +1: the side of growing period), the first step ``first_step``
    long. A start at the fold (:data:`FOLD_TANGENT_TOL`) is listed as the LPC point of the
    branch (index 0; no event is detected in the step off it), and a branch that runs round
    an isola back to it ends on it (``closed``). A start next to a fold (a guess) is an
    ordinary first point, and the fold is detected where one of the two directions passes
    it. The mesh is the point's (its ``ncol`` and intervals).
    """
    problem, settings, param, disc, ip, y0 = _point_start(point, settings, problem)
    t0 = (1.0 if direction >= 0 else -1.0) * branch_tangent(point, problem)
    p = np.array(point.p, dtype=float)
    # the start corrected along the tangent (no step), to see whether it is at the fold
    pre, _ = _run(problem, disc, y0, t0, settings, from_hopf=False, predict_first=False,
                  progress=False, label=param, p=p, no_step=True)
    first = pre.points[0]
    at_fold = abs(first.t[-1]) / max(_wnorm(first.t, _weights(disc)), 1e-300) \
        < FOLD_TANGENT_TOL
    disc.set_reference(first.y)
    run_settings = settings.replace(ds=min(max(settings.first_step, settings.ds_min),
                                           settings.ds_max))
    res, st = _run(problem, disc, first.y, first.t, run_settings, from_hopf=False,
                   predict_first=False, progress=progress, label=param, p=p,
                   fold_start=at_fold)
    br = _assemble(problem, disc, res, st, p, param, settings, None)
    if not at_fold:
        return br
    fold = _cycle_point("LPC", 0, br, np.asarray(br.multipliers[0]), problem=problem,
                        tangent=res.points[0].t)
    sp = sorted([fold] + list(br.special_points), key=lambda s: s.index)
    return dataclasses.replace(br, special_points=tuple(sp))


def cycles_from_point(point: CyclePoint, *, settings: ContinuationSettings | None = None,
                      direction: int = 1, progress: bool = False, tangent: np.ndarray | None
                      = None, problem: ODEProblem | None = None) -> CycleBranch:
    """Continue cycles from the orbit of a special point (one-direction worker of
    :func:`~continuation.continuation`).

    Without ``tangent`` the orbit is corrected and continued in ``direction`` of the
    parameter (a restart, e.g. from an end point). With ``tangent`` (unknowns (nodes, T, a) on
    the point's mesh) the branch leaves the point along it without correcting the point itself
    - the step off a branch point of cycles or off a period-doubling point.
    """
    problem, settings, param, disc, ip, y0 = _point_start(point, settings, problem)
    w = _weights(disc)
    if tangent is None:
        t0 = np.zeros(y0.size)
        t0[-1] = 1.0 if direction >= 0 else -1.0
        run_settings = settings
    else:
        t0 = (1.0 if direction >= 0 else -1.0) * np.asarray(tangent, float)
        t0 = t0 / math.sqrt(np.sum(w * t0 * t0))
        run_settings = settings.replace(ds=math.copysign(
            min(max(settings.first_step, settings.ds_min), settings.ds_max), settings.ds))
    res, st = _run(problem, disc, y0, t0, run_settings, from_hopf=False,
                   predict_first=tangent is not None, keep_start=tangent is not None,
                   progress=progress, label=param, p=np.array(point.p, dtype=float))
    start = None
    if tangent is not None:
        # the start of a switched branch is its first end point (EP), not a special point of
        # its own kind: ``point("PD", 1)`` of a period-doubled branch is its own first PD
        start = dataclasses.replace(point, type="EP", index=0, problem=None, settings=None)
    return _assemble(problem, disc, res, st, np.array(point.p, dtype=float), param, settings,
                     start)
