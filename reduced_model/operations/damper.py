"""Shimmy-damper design: the least damping for which no stable shimmy exists along a path or
over an operating box, by continuation in the damping parameter.

Let c be one damping coefficient (``c_psi`` by default; ``c_delta`` or ``c_beta`` optionally).
On a path with arc length s, the set of (s, c) where straight rolling is unstable is bounded
by Hopf curves, and the set where a stable periodic orbit exists by Hopf, fold-of-cycles
(LPC) and torus (NS) curves. The least damping without shimmy is the largest c on those
parts of the curves that bound unstable straight rolling or a stable orbit - a point where
two Hopf points (or two folds, two torus points) on the path meet and vanish, or where a
curve leaves the path through one of its ends. :func:`minimum_damping_path` finds it:

1. analyse the path at the current damping (:func:`~reduced_model.operations.risk.analyze_path`);
2. seed curves in (s, c): from every Hopf point of straight rolling and every LPC and torus
   point that bounds a stable orbit on the path, and from "probes" - one-parameter
   continuations in c, at the middle of every risk interval, of the stable orbit (or of
   unstable straight rolling) up to the point where it loses stability (that point lies on
   the upper boundary of the interval's region, also when the region reaches both ends of
   the path);
3. follow each curve in (s, c) in both directions; on LPC and NS curves keep the points
   whose critical orbit has no other multiplier outside the unit circle (those bound a stable
   orbit); the top of every curve is refined (Hopf: Brent's method on the Hopf point located
   in c at fixed s; LPC/NS: a parabola through the three highest points), or located on the
   path end where the curve leaves it;
4. the candidate is the highest top; the path is analysed again just above it (1 % by
   default). If shimmy remains (a region not seen before), its intervals seed new curves and
   the loop repeats.

A probe whose orbit (or unstable straight rolling) stays so up to the largest damping
considered means that this damper alone cannot remove that shimmy type: the result is then
infeasible and says which types persist.

Over an operating box (V in [v_min, v_max], Fz in [fz_min, fz_max]),
:func:`minimum_damping_box` does the same on horizontal lines at several loads and then moves
the limiting point off its line: the limiting curve is followed alternately in (Fz, c) at fixed
V and in (V, c) at fixed Fz (coordinate ascent on the bifurcation surface in (V, Fz, c)) until
its top no longer rises. The verification also runs on a line through the refined point.

No damping value is ever found by trying values on a grid: every candidate is a located
point of a continued curve; the path analyses at c* (1 + margin) only confirm it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..continuation.codim2 import Window, continue_hopf_curve
from ..continuation.collocation import CollocationMesh, Discretisation
from ..continuation.cycle_curves import StartOrbit, continue_lpc_curve, continue_ns_curve
from ..continuation.cycles import CycleBranch, continue_cycles_from_orbit
from ..continuation.equilibria import HopfPoint, continue_equilibria, locate_hopf
from ..continuation.palc import ContinuationSettings
from ..continuation.problem import ODEProblem
from ..problem import MLGProblem
from ..errors import ConvergenceError, ParameterError
from ..io import load_dataclass, save_dataclass, save_json
from ..linear import modal_participation
from ..parameters import Parameters
from .paths import OperatingPath, line_path
from .problem import PathProblem
from .risk import PathRisk, _stable_pieces, analyze_path

__all__ = [
    "DAMPERS",
    "DamperCheck",
    "DamperResult",
    "DamperStudy",
    "DampingCurve",
    "LimitingPoint",
    "Probe",
    "damper_study",
    "minimum_damping_box",
    "minimum_damping_path",
    "simulate_below",
]

#: The damping coefficients a study can vary [N m s/rad].
DAMPERS = ("c_psi", "c_delta", "c_beta")

_MULT_TOL = 1e-4


# ============================================================================ results
@dataclass(frozen=True)
class DampingCurve:
    """A bifurcation curve in (x, c): x the arc length s of a path, or V or Fz.

    Attributes
    ----------
    type : str
        'H' (Hopf), 'LPC' (fold of cycles) or 'NS' (torus).
    coordinate : str
        's' (arc length of path ``path_index`` [m/s]), 'V' [m/s] or 'Fz' [N].
    x, c : ndarray (M,)
        The curve: coordinate and damping [N m s/rad].
    V, Fz : ndarray (M,)
        Operating point of every curve point [m/s], [N].
    counted : ndarray (M,) of bool
        Points that bound unstable straight rolling (every Hopf point) or a stable orbit (LPC
        and NS points whose critical orbit has no other multiplier outside the unit circle).
    c_top, x_top, V_top, Fz_top : float
        Highest counted point (refined), nan if none.
    dominant_dof : str
        Shimmy type at the top (critical mode or orbit).
    freq_hz : float
        Frequency at the top [Hz].
    path_index : int
        Path (line) of an s-curve; -1 for V- and Fz-curves of the box refinement.
    seed : str
        Where the curve was started.
    message : str
        How its two halves ended.
    top_state : ndarray (7,)
        Equilibrium at the top (Hopf curves; zeros otherwise).
    top_profile : ndarray (K, 7)
        Critical orbit at the top point (LPC/NS; empty for Hopf curves).
    top_mesh : ndarray
        Its mesh.
    top_period : float
        Its period [s].
    top_theta : float
        Torus angle at the top [rad] (NS; nan otherwise).
    ncol : int
        Collocation points per interval of the stored orbit.
    """

    type: str
    coordinate: str
    x: np.ndarray
    c: np.ndarray
    V: np.ndarray
    Fz: np.ndarray
    counted: np.ndarray
    c_top: float
    x_top: float
    V_top: float
    Fz_top: float
    dominant_dof: str
    freq_hz: float
    path_index: int
    seed: str
    message: str
    top_state: np.ndarray
    top_profile: np.ndarray
    top_mesh: np.ndarray
    top_period: float
    top_theta: float
    ncol: int


@dataclass(frozen=True)
class Probe:
    """A one-parameter continuation in the damping from the middle of a risk interval.

    Attributes
    ----------
    kind : str
        'orbit' (a stable periodic orbit) or 'straight' (unstable straight rolling).
    path_index : int
        Path (line) of the interval.
    s, V, Fz : float
        Where [m/s], [m/s], [N].
    dominant_dof : str
        Shimmy type of the interval.
    c_start : float
        Damping the probe started from [N m s/rad].
    c_hit : float
        Damping where the orbit lost stability / straight rolling became stable (nan if it
        never did up to the largest damping considered).
    hit_type : str
        'LPC', 'TR', 'PD', 'BP', 'H' or '' (none).
    persistent : bool
        The shimmy (or instability) persisted up to the largest damping considered.
    message : str
        How the continuation ended.
    """

    kind: str
    path_index: int
    s: float
    V: float
    Fz: float
    dominant_dof: str
    c_start: float
    c_hit: float
    hit_type: str
    persistent: bool
    message: str


@dataclass(frozen=True)
class DamperCheck:
    """A path analysis at one damping value (the confirmation of a candidate).

    Attributes
    ----------
    damping : float
        The damping [N m s/rad].
    path_index : int
        Which path (line).
    shimmy_free : bool
        No risk interval at all on that path.
    kinds : tuple of str
        The risk kinds present.
    types : tuple of str
        The shimmy types present (stable_shimmy and hysteresis intervals).
    """

    damping: float
    path_index: int
    shimmy_free: bool
    kinds: tuple[str, ...]
    types: tuple[str, ...]


@dataclass(frozen=True)
class LimitingPoint:
    """The point that sets the minimum damping.

    Attributes
    ----------
    type : str
        'H', 'LPC', 'NS' (top of a curve), 'probe' (a one-parameter continuation in c only,
        for a boundary without curve continuation, e.g. period doubling), or 'none'.
    damping : float
        Damping at the point [N m s/rad].
    V, Fz : float
        Operating point [m/s], [N].
    s : float
        Arc length on path ``path_index`` [m/s] (nan after the box refinement).
    path_index : int
        Path (line) of the point (-1 after the box refinement).
    dominant_dof : str
        Shimmy type that sets the damping.
    freq_hz : float
        Its frequency [Hz].
    """

    type: str
    damping: float
    V: float
    Fz: float
    s: float
    path_index: int
    dominant_dof: str
    freq_hz: float


@dataclass(frozen=True)
class DamperResult:
    """The minimum damping of one parameter set along paths or over a box.

    Attributes
    ----------
    params : Parameters
        Baseline parameter set (its damping is where the study starts).
    damper : str
        The damping varied ('c_psi', 'c_delta' or 'c_beta').
    region : str
        'path' or 'box'.
    paths : tuple of OperatingPath
        The path, or the horizontal lines of the box (plus the line through the refined
        limiting point).
    box : tuple of float
        (v_min, v_max, fz_min, fz_max) [m/s, m/s, N, N] of a box study; empty for a path.
    c_min : float
        Minimum damping without stable shimmy [N m s/rad] (nan if infeasible).
    feasible : bool
        Was it found below ``c_search_max``?
    confirmed : bool
        Did every path analysis at c_min (1 + margin) find no shimmy?
    limiting : LimitingPoint
        What sets c_min.
    persistent : tuple of str
        Shimmy types (or 'straight_rolling') that persisted up to ``c_search_max``.
    curves : tuple of DampingCurve
        Every curve followed.
    probes : tuple of Probe
        Every probe.
    checks : tuple of DamperCheck
        The confirming analyses.
    c_search_min, c_search_max : float
        Damping window of the continuation [N m s/rad].
    margin : float
        Relative margin of the confirmation.
    notes : tuple of str
        Failures and skipped seeds.
    """

    params: Parameters
    damper: str
    region: str
    paths: tuple[OperatingPath, ...]
    box: tuple[float, ...]
    c_min: float
    feasible: bool
    confirmed: bool
    limiting: LimitingPoint
    persistent: tuple[str, ...]
    curves: tuple[DampingCurve, ...]
    probes: tuple[Probe, ...]
    checks: tuple[DamperCheck, ...]
    c_search_min: float
    c_search_max: float
    margin: float
    notes: tuple[str, ...] = field(default=())

    def summary(self) -> dict:
        """The record of ``mlg-shimmy damper --json``: ``mu``, ``damper``, ``c_min``,
        ``limiting_type``, ``limiting_bifurcation``, ``v``, ``fz``, ``freq_hz``, ``feasible``,
        ``confirmed``, ``persistent`` and the baseline damping."""
        lim = self.limiting
        return {"mu": self.params.mu, "damper": self.damper, "region": self.region,
                "c_min": None if not math.isfinite(self.c_min) else self.c_min,
                "c_baseline": getattr(self.params, self.damper),
                "limiting_type": lim.dominant_dof, "limiting_bifurcation": lim.type,
                "v": _num(lim.V), "fz": _num(lim.Fz), "freq_hz": _num(lim.freq_hz),
                "feasible": self.feasible,
                "confirmed": self.confirmed, "persistent": list(self.persistent),
                "by_type": self.by_type(), "box": list(self.box),
                "c_search_max": self.c_search_max,
                "n_curves": len(self.curves), "n_probes": len(self.probes),
                "notes": list(self.notes)}

    def by_type(self) -> dict[str, float | str]:
        """Damping each shimmy type needs [N m s/rad]: the highest top of the counted curves
        of that type (the type at the top), or 'persistent' if it survives up to
        ``c_search_max``."""
        out: dict[str, float | str] = {}
        for cv in self.curves:
            if cv.dominant_dof and math.isfinite(cv.c_top):
                out[cv.dominant_dof] = max(float(out.get(cv.dominant_dof, -math.inf)),
                                           float(cv.c_top))
        for t in self.persistent:
            out[t] = "persistent"
        return out

    def save(self, path: str) -> None:
        """Write to ``.npz`` atomically."""
        save_dataclass(self, path)

    @classmethod
    def load(cls, path: str) -> DamperResult:
        """Read a file written by :meth:`save`."""
        return load_dataclass(cls, path)


@dataclass(frozen=True)
class DamperStudy:
    """Damper results for a list of side-stay angles mu."""

    results: tuple[DamperResult, ...]

    def summary(self) -> list[dict]:
        """One :meth:`DamperResult.summary` per mu."""
        return [r.summary() for r in self.results]

    def save(self, path: str) -> None:
        """Write to ``.npz`` atomically."""
        save_dataclass(self, path)

    @classmethod
    def load(cls, path: str) -> DamperStudy:
        """Read a file written by :meth:`save`."""
        return load_dataclass(cls, path)

    def save_json(self, path: str) -> None:
        """Write :meth:`summary` as JSON."""
        save_json(self.summary(), path)


# ============================================================================ helpers
def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


@dataclass
class _Ctx:
    """What the curve runners need: the damper, its window, notes."""

    damper: str
    c_lo: float
    c_hi: float
    notes: list[str]
    ntst: int = 25


def _hopf_dof(problem: ODEProblem, x: np.ndarray, p: np.ndarray, omega: float,
              params: Parameters) -> str:
    J = problem.fx(x[None, :], p)[0]
    ev, W = np.linalg.eig(J)
    i = int(np.argmin(np.abs(ev - 1j * omega)))
    part = modal_participation(ev[i], W[:, i], params)
    return max(part, key=part.get)


def _orbit_dof(problem: ODEProblem, U: np.ndarray, p: np.ndarray) -> str:
    return problem.classify_orbit(U, p)


def _operating(problem: ODEProblem, p: np.ndarray) -> tuple[float, float]:
    if isinstance(problem, PathProblem):
        return problem.operating_point(p[0])
    return float(p[0]), float(p[1])


def _counted_cycle(problem: ODEProblem, kind: str, q: np.ndarray, ia: int, mesh: np.ndarray,
                   ncol: int, U: np.ndarray, T: float, a: float) -> bool:
    """Does the critical orbit of an LPC / NS point bound a stable orbit (no multiplier outside
    the unit circle besides the trivial and the critical ones)?"""
    disc = Discretisation(problem, q, ia, CollocationMesh(np.asarray(mesh, float), ncol))
    y = np.concatenate([np.asarray(U, float).ravel(), [T, a]])
    disc.set_reference(y)
    _, DF = disc.residual_jacobian(y)
    mu = np.linalg.eigvals(disc.monodromy(DF))
    drop = [int(np.argmin(np.abs(mu - 1.0)))]
    if kind == "LPC":
        rest = [k for k in range(mu.size) if k not in drop]
        drop.append(rest[int(np.argmin(np.abs(mu[rest] - 1.0)))])
    else:
        cplx = [k for k in range(mu.size) if k not in drop and abs(mu[k].imag) > 1e-9]
        if cplx:
            k1 = cplx[int(np.argmin(np.abs(np.abs(mu[cplx]) - 1.0)))]
            k2 = int(np.argmin(np.abs(mu - np.conj(mu[k1])) + 1e9 * (np.arange(mu.size) == k1)))
            drop += [k1, k2]
    rest = np.delete(mu, drop)
    return bool(np.all(np.abs(rest) < 1.0 + _MULT_TOL))


def _parabola_top(t: np.ndarray, x: np.ndarray, c: np.ndarray, k: int
                  ) -> tuple[float, float, float]:
    """Top of c through points k-1, k, k+1 (quadratics in the curve parameter t): (x, c, w)
    with w the fraction of the way to the neighbour (for interpolating other quantities)."""
    if k <= 0 or k >= c.size - 1:
        return float(x[k]), float(c[k]), 0.0
    tt = t[k - 1:k + 2] - t[k]
    A = np.vander(tt, 3)
    try:
        cc = np.linalg.solve(A, c[k - 1:k + 2])
        xx = np.linalg.solve(A, x[k - 1:k + 2])
    except np.linalg.LinAlgError:
        return float(x[k]), float(c[k]), 0.0
    if cc[0] >= 0:
        return float(x[k]), float(c[k]), 0.0
    ts = float(np.clip(-cc[1] / (2 * cc[0]), tt[0], tt[2]))
    return float(np.polyval(xx, ts)), float(np.polyval(cc, ts)), ts


def _join_halves(h1, h2, fields: Sequence[str]) -> dict:
    """Arrays of two halves of a curve continued from one point, h1 reversed then h2."""
    return {f: np.concatenate([np.asarray(getattr(h1, f))[::-1],
                               np.asarray(getattr(h2, f))[1:]], axis=0) for f in fields}


def _near_existing(curves: Sequence[DampingCurve], kind: str, coordinate: str, path_index: int,
                   x: float, c: float, xscale: float, cscale: float) -> bool:
    for cv in curves:
        if cv.type != kind or cv.coordinate != coordinate or cv.path_index != path_index:
            continue
        if cv.x.size == 0:
            continue
        P = np.column_stack([cv.x / xscale, cv.c / cscale])
        q = np.array([x / xscale, c / cscale])
        if P.shape[0] == 1:
            d = float(np.linalg.norm(P[0] - q))
        else:
            A, B = P[:-1], P[1:]
            AB = B - A
            w = np.clip(np.einsum("ij,ij->i", q - A, AB)
                        / np.maximum(np.einsum("ij,ij->i", AB, AB), 1e-300), 0.0, 1.0)
            d = float(np.min(np.linalg.norm(A + w[:, None] * AB - q, axis=1)))
        if d < 2e-3:
            return True
    return False


# ---------------------------------------------------------------------------- Hopf curves
def _hopf_curve(problem: ODEProblem, hp: HopfPoint, p: np.ndarray, located_in: str,
                coord: str, xwin: tuple[float, float], ctx: _Ctx, params: Parameters,
                path_index: int, seed: str) -> DampingCurve | None:
    """Follow the Hopf curve through hp (located in ``located_in``, either ``coord`` or the
    damper) in (coord, damper), both directions; refine its top."""
    other = ctx.damper if located_in == coord else coord
    if located_in == coord:
        win = Window(xwin[0], xwin[1], ctx.c_lo, ctx.c_hi)
    else:
        win = Window(ctx.c_lo, ctx.c_hi, xwin[0], xwin[1])
    halves = []
    msgs = []
    for d in (-1, 1):
        try:
            h = continue_hopf_curve(problem, hp, p, (located_in, other), win, direction=d)
        except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
            ctx.notes.append(f"Hopf curve ({seed}, direction {d}): {exc}")
            continue
        halves.append(h)
        msgs.append(h.message)
    if not halves:
        return None
    if len(halves) == 2:
        arr = _join_halves(halves[0], halves[1], ("a", "b", "x", "omega"))
    else:
        h = halves[0]
        arr = {"a": h.a, "b": h.b, "x": h.x, "omega": h.omega}
    if located_in == coord:
        xs, cs = arr["a"], arr["b"]
    else:
        xs, cs = arr["b"], arr["a"]
    ix, ic = problem.index(coord), problem.index(ctx.damper)
    V = np.empty(xs.size)
    Fz = np.empty(xs.size)
    for k in range(xs.size):
        q = p.copy()
        q[ix], q[ic] = xs[k], cs[k]
        V[k], Fz[k] = _operating(problem, q)
    counted = np.ones(xs.size, bool)
    curve = DampingCurve(type="H", coordinate=coord, x=xs, c=cs, V=V, Fz=Fz, counted=counted,
                         c_top=math.nan, x_top=math.nan, V_top=math.nan, Fz_top=math.nan,
                         dominant_dof="", freq_hz=math.nan, path_index=path_index, seed=seed,
                         message="; ".join(msgs), top_state=np.zeros(problem.n),
                         top_profile=np.zeros((0, problem.n)), top_mesh=np.zeros(0),
                         top_period=math.nan, top_theta=math.nan, ncol=0)
    return _hopf_top(problem, curve, arr["x"], arr["omega"], p, xwin, ctx, params)


def _locate_in_c(problem: ODEProblem, x0: np.ndarray, p: np.ndarray, ix: int, xval: float,
                 cval: float, ctx: _Ctx, omega: float) -> HopfPoint:
    q = p.copy()
    q[ix] = xval
    q[problem.index(ctx.damper)] = cval
    h = locate_hopf(problem, x0, q, ctx.damper)
    if abs(h.omega - omega) > 0.03 * omega:
        raise ConvergenceError("located a Hopf point of another mode")
    return h


def _hopf_top(problem: ODEProblem, curve: DampingCurve, X: np.ndarray, om: np.ndarray,
              p: np.ndarray, xwin: tuple[float, float], ctx: _Ctx,
              params: Parameters) -> DampingCurve:
    """Refine the top of a Hopf curve: Brent's method on c_H(x) (the Hopf point located in c at
    fixed x) around the highest point, or the Hopf point on the window edge the curve left
    through."""
    from scipy.optimize import minimize_scalar

    xs, cs = curve.x, curve.c
    ix, ic = problem.index(curve.coordinate), problem.index(ctx.damper)
    k = int(np.argmax(cs))
    x_top, c_top, state, w = float(xs[k]), float(cs[k]), X[k], float(om[k])
    span = xwin[1] - xwin[0]
    try:
        if 0 < k < xs.size - 1:
            lo, hi = sorted((float(xs[k - 1]), float(xs[k + 1])))
            cache: dict[float, HopfPoint] = {}

            def g(xv: float) -> float:
                cg = float(np.interp(xv, *_sorted_pair(xs[k - 1:k + 2], cs[k - 1:k + 2])))
                h = _locate_in_c(problem, state, p, ix, xv, cg, ctx, w)
                cache[xv] = h
                return -h.param

            if hi - lo > 1e-12 * max(1.0, span):
                res = minimize_scalar(g, bounds=(lo, hi), method="bounded",
                                      options={"xatol": 1e-9 * max(1.0, span)})
                h = cache.get(float(res.x)) or _locate_in_c(problem, state, p, ix,
                                                            float(res.x), c_top, ctx, w)
                if h.param >= c_top - 1e-6 * max(1.0, c_top):
                    x_top, c_top, state, w = float(res.x), float(h.param), h.x, h.omega
        else:
            # the curve left the window: if through an x-edge, locate the Hopf point there
            for edge in xwin:
                if abs(xs[k] - edge) < 0.03 * span:
                    h = _locate_in_c(problem, state, p, ix, edge, c_top, ctx, w)
                    if h.param > c_top:
                        x_top, c_top, state, w = float(edge), float(h.param), h.x, h.omega
                    break
    except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
        ctx.notes.append(f"Hopf top refinement ({curve.seed}): {exc}")
    q = p.copy()
    q[ix], q[ic] = x_top, c_top
    V, Fz = _operating(problem, q)
    return dataclasses.replace(curve, c_top=c_top, x_top=x_top, V_top=V, Fz_top=Fz,
                               dominant_dof=_hopf_dof(problem, state, q, w, params),
                               freq_hz=w / (2 * math.pi), top_state=np.asarray(state, float))


def _sorted_pair(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    o = np.argsort(a)
    return np.asarray(a)[o], np.asarray(b)[o]


# ---------------------------------------------------------------------------- LPC / NS curves
def _cycle_curve(problem: ODEProblem, kind: str, start: StartOrbit, p: np.ndarray,
                 located_in: str, coord: str, xwin: tuple[float, float], ctx: _Ctx,
                 path_index: int, seed: str) -> DampingCurve | None:
    """Follow the LPC or NS curve through ``start`` in (coord, damper), both directions; mark
    the points bounding a stable orbit and refine the top."""
    fn = continue_lpc_curve if kind == "LPC" else continue_ns_curve
    other = ctx.damper if located_in == coord else coord
    if located_in == coord:
        win = Window(xwin[0], xwin[1], ctx.c_lo, ctx.c_hi)
    else:
        win = Window(ctx.c_lo, ctx.c_hi, xwin[0], xwin[1])
    halves = []
    msgs = []
    for d in (-1, 1):
        try:
            c = fn(problem, start, p, (located_in, other), win, direction=d, ntst=ctx.ntst)
        except (ConvergenceError, ParameterError, np.linalg.LinAlgError, RuntimeError) as exc:
            ctx.notes.append(f"{kind} curve ({seed}, direction {d}): {exc}")
            continue
        if c.a.size:
            halves.append(c)
            msgs.append(c.message)
    if not halves:
        return None
    flds = ("a", "b", "period", "theta", "mesh", "profiles")
    if len(halves) == 2 and halves[0].mesh.shape[1:] == halves[1].mesh.shape[1:] \
            and halves[0].profiles.shape[1:] == halves[1].profiles.shape[1:]:
        arr = _join_halves(halves[0], halves[1], flds)
    else:
        h = max(halves, key=lambda h: float(np.max(h.b if located_in == coord else h.a)))
        arr = {f: np.asarray(getattr(h, f)) for f in flds}
    ncol = halves[0].ncol
    ia = problem.index(located_in)
    ib = problem.index(other)
    if located_in == coord:
        xs, cs = arr["a"], arr["b"]
    else:
        xs, cs = arr["b"], arr["a"]
    M = xs.size
    V = np.empty(M)
    Fz = np.empty(M)
    counted = np.zeros(M, bool)
    ix, ic = problem.index(coord), problem.index(ctx.damper)
    for k in range(M):
        q = p.copy()
        q[ia], q[ib] = arr["a"][k], arr["b"][k]
        V[k], Fz[k] = _operating(problem, q)
        try:
            counted[k] = _counted_cycle(problem, kind, q, ia, arr["mesh"][k], ncol,
                                        arr["profiles"][k], float(arr["period"][k]),
                                        float(arr["a"][k]))
        except (ConvergenceError, ParameterError, np.linalg.LinAlgError, ValueError):
            counted[k] = False
    curve = DampingCurve(type=kind, coordinate=coord, x=xs, c=cs, V=V, Fz=Fz, counted=counted,
                         c_top=math.nan, x_top=math.nan, V_top=math.nan, Fz_top=math.nan,
                         dominant_dof="", freq_hz=math.nan, path_index=path_index, seed=seed,
                         message="; ".join(msgs), top_state=np.zeros(problem.n),
                         top_profile=np.zeros((0, problem.n)), top_mesh=np.zeros(0),
                         top_period=math.nan, top_theta=math.nan, ncol=ncol)
    if not np.any(counted):
        return curve
    cm = np.where(counted, cs, -np.inf)
    k = int(np.argmax(cm))
    span = xwin[1] - xwin[0]
    cspan = ctx.c_hi - ctx.c_lo
    t = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs) / span, np.diff(cs) / cspan))])
    if 0 < k < M - 1 and counted[k - 1] and counted[k + 1]:
        x_top, c_top, _ = _parabola_top(t, xs, cs, k)
    else:
        x_top, c_top = float(xs[k]), float(cs[k])
        # leaving the window through an x-edge: extrapolate linearly to the edge
        nb = k - 1 if k == M - 1 else (k + 1 if k == 0 else None)
        if nb is not None and counted[nb]:
            for edge in xwin:
                if abs(xs[k] - edge) < 0.03 * span and xs[k] != xs[nb]:
                    c_e = cs[k] + (edge - xs[k]) * (cs[k] - cs[nb]) / (xs[k] - xs[nb])
                    if c_e > c_top and (edge - xs[k]) * (xs[k] - xs[nb]) > 0:
                        x_top, c_top = float(edge), float(c_e)
                    break
    q = p.copy()
    q[ix], q[ic] = x_top, c_top
    Vt, Ft = _operating(problem, q)
    U = np.asarray(arr["profiles"][k])
    return dataclasses.replace(curve, c_top=c_top, x_top=x_top, V_top=Vt, Fz_top=Ft,
                               dominant_dof=_orbit_dof(problem, U, q),
                               freq_hz=1.0 / float(arr["period"][k]), top_profile=U,
                               top_mesh=np.asarray(arr["mesh"][k]),
                               top_period=float(arr["period"][k]),
                               top_theta=float(arr["theta"][k]))


# ============================================================================ seeds
def _start_orbit(sp, br: CycleBranch, a: float) -> StartOrbit:
    return StartOrbit(tau=np.asarray(sp.data["mesh"]), ncol=br.ncol,
                      profile=np.asarray(sp.data["profile"]), period=sp.period, a=a,
                      theta=float(sp.data.get("torus_angle", math.nan)))


def _path_seeds(risk: PathRisk, prob: PathProblem, p: np.ndarray, k_path: int, ctx: _Ctx,
                curves: list[DampingCurve], params: Parameters) -> None:
    """Curves in (s, c) from the Hopf points of straight rolling and from the LPC and torus
    points that bound a stable orbit on the path."""
    L = prob.path.length
    cscale = ctx.c_hi - ctx.c_lo
    c_now = float(p[prob.index(ctx.damper)])
    for sp in risk.equilibria.hopf_points():
        if _near_existing(curves, "H", "s", k_path, sp.param, c_now, L, cscale):
            continue
        try:
            hp = locate_hopf(prob, sp.x, _with(p, 0, sp.param), "s")
        except (ConvergenceError, ParameterError) as exc:
            ctx.notes.append(f"path {k_path}: Hopf point at s = {sp.param:.6g}: {exc}")
            continue
        cv = _hopf_curve(prob, hp, _with(p, 0, hp.param), "s", "s", (0.0, L), ctx, params,
                         k_path, f"path {k_path} H s={hp.param:.6g} c={c_now:g}")
        if cv is not None:
            curves.append(cv)
    for kb, br in enumerate(risk.branches):
        pieces = _stable_pieces(br, kb, L)
        bounding = [(pc.bound_lo, pc.lo) for pc in pieces] + [(pc.bound_hi, pc.hi)
                                                                for pc in pieces]
        for sp in br.special_points:
            if sp.type not in ("LPC", "TR") or "profile" not in sp.data:
                continue
            if not any(t == sp.type and abs(v - sp.param) < 1e-9 * max(1.0, L)
                       for t, v in bounding):
                continue
            kind = "LPC" if sp.type == "LPC" else "NS"
            if _near_existing(curves, kind, "s", k_path, sp.param, c_now, L, cscale):
                continue
            cv = _cycle_curve(prob, kind, _start_orbit(sp, br, sp.param),
                              _with(p, 0, sp.param), "s", "s", (0.0, L), ctx, k_path,
                              f"path {k_path} {sp.type} s={sp.param:.6g} c={c_now:g}")
            if cv is not None:
                curves.append(cv)


def _with(p: np.ndarray, i: int, v: float) -> np.ndarray:
    q = np.array(p, dtype=float)
    q[i] = v
    return q


def _probe_settings(ctx: _Ctx, c0: float) -> ContinuationSettings:
    span = ctx.c_hi - ctx.c_lo
    return ContinuationSettings(ds=min(5.0, span / 500), ds_min=1e-7 * span,
                                ds_max=span / 200, p_min=ctx.c_lo, p_max=ctx.c_hi,
                                max_steps=800)


def _probes(risk: PathRisk, prob: PathProblem, p: np.ndarray, k_path: int, ctx: _Ctx,
            curves: list[DampingCurve], probes: list[Probe], params: Parameters) -> None:
    """Continue in the damping from the middle of every risk interval of the path."""
    L = prob.path.length
    c0 = float(p[prob.index(ctx.damper)])
    cscale = ctx.c_hi - ctx.c_lo
    eq = risk.equilibria
    for iv in risk.intervals:
        s_mid = 0.5 * (iv.s_start + iv.s_end)
        V, Fz = prob.operating_point(s_mid)
        if iv.kind in ("straight_rolling_unstable",):
            k = int(np.argmin(np.abs(eq.param - s_mid)))
            q = _with(p, 0, float(eq.param[k]))
            try:
                br = continue_equilibria(prob, eq.x[k], q, ctx.damper,
                                         settings=_probe_settings(ctx, c0))
            except (ConvergenceError, ParameterError) as exc:
                ctx.notes.append(f"path {k_path}: straight-rolling probe at s = {s_mid:.4g}: "
                                 f"{exc}")
                continue
            hs = [sp for sp in br.hopf_points() if sp.param > c0]
            persistent = bool(br.n_unstable[-1] > 0 and br.param[-1] >= ctx.c_hi * (1 - 1e-9))
            dof = iv.dominant_dof
            if persistent:
                # the mode still unstable at the largest damping
                qe = _with(q, prob.index(ctx.damper), float(br.param[-1]))
                J = prob.fx(br.x[-1][None, :], qe)[0]
                ev, W = np.linalg.eig(J)
                m = int(np.argmax(ev.real))
                part = modal_participation(ev[m], W[:, m], params)
                dof = max(part, key=part.get)
            probes.append(Probe(kind="straight", path_index=k_path, s=float(q[0]), V=V, Fz=Fz,
                                dominant_dof=dof, c_start=c0,
                                c_hit=float(hs[-1].param) if hs else math.nan,
                                hit_type="H" if hs else "", persistent=persistent,
                                message=br.message))
            for sp in hs:
                if _near_existing(curves, "H", "s", k_path, float(q[0]), sp.param, L, cscale):
                    continue
                try:
                    hp = locate_hopf(prob, sp.x, _with(q, prob.index(ctx.damper), sp.param),
                                     ctx.damper)
                except (ConvergenceError, ParameterError) as exc:
                    ctx.notes.append(f"path {k_path}: Hopf point in {ctx.damper} at s = "
                                     f"{q[0]:.4g}: {exc}")
                    continue
                cv = _hopf_curve(prob, hp, _with(q, prob.index(ctx.damper), hp.param),
                                 ctx.damper, "s", (0.0, L), ctx, params, k_path,
                                 f"path {k_path} probe s={q[0]:.6g} H c={hp.param:.6g}")
                if cv is not None:
                    curves.append(cv)
        elif iv.kind in ("stable_shimmy", "hysteresis") and iv.branch >= 0:
            br0 = risk.branches[iv.branch]
            inside = np.where((br0.param >= iv.s_start) & (br0.param <= iv.s_end)
                              & br0.stable)[0]
            if inside.size == 0:
                continue
            m = int(inside[np.argmin(np.abs(br0.param[inside] - s_mid))])
            s_m = float(br0.param[m])
            t, X = br0.orbit(m, 300)
            T = float(br0.period[m])
            q = _with(p, 0, s_m)
            try:
                br = continue_cycles_from_orbit(prob, T, t / T, X, q, ctx.damper,
                                                settings=_probe_settings(ctx, c0),
                                                direction=1)
            except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
                ctx.notes.append(f"path {k_path}: orbit probe at s = {s_m:.4g}: {exc}")
                continue
            hit = None
            for sp in br.special_points:
                if sp.index == 0 and sp.type != "H":
                    continue
                if sp.type in ("LPC", "TR", "PD", "BP") or (sp.type == "H" and sp.index > 0):
                    hit = sp
                    break
            first_unstable = np.where(~br.stable)[0]
            persistent = (hit is None and first_unstable.size == 0
                          and br.param[-1] >= ctx.c_hi * (1 - 1e-9))
            V_m, Fz_m = prob.operating_point(s_m)
            probes.append(Probe(kind="orbit", path_index=k_path, s=s_m, V=V_m, Fz=Fz_m,
                                dominant_dof=iv.dominant_dof, c_start=c0,
                                c_hit=float(hit.param) if hit is not None else math.nan,
                                hit_type=hit.type if hit is not None else "",
                                persistent=bool(persistent), message=br.message))
            if hit is None:
                continue
            if hit.type in ("LPC", "TR") and "profile" in hit.data:
                kind = "LPC" if hit.type == "LPC" else "NS"
                if _near_existing(curves, kind, "s", k_path, s_m, hit.param, L, cscale):
                    continue
                cv = _cycle_curve(prob, kind, _start_orbit(hit, br, hit.param),
                                  _with(q, prob.index(ctx.damper), hit.param), ctx.damper,
                                  "s", (0.0, L), ctx, k_path,
                                  f"path {k_path} probe s={s_m:.6g} {hit.type} "
                                  f"c={hit.param:.6g}")
                if cv is not None:
                    curves.append(cv)
            elif hit.type == "H":
                if _near_existing(curves, "H", "s", k_path, s_m, hit.param, L, cscale):
                    continue
                try:
                    hp = locate_hopf(prob, hit.x, _with(q, prob.index(ctx.damper), hit.param),
                                     ctx.damper)
                except (ConvergenceError, ParameterError) as exc:
                    ctx.notes.append(f"path {k_path}: Hopf point ending the orbit probe at "
                                     f"s = {s_m:.4g}: {exc}")
                    continue
                cv = _hopf_curve(prob, hp, _with(q, prob.index(ctx.damper), hp.param),
                                 ctx.damper, "s", (0.0, L), ctx, params, k_path,
                                 f"path {k_path} probe s={s_m:.6g} H c={hp.param:.6g}")
                if cv is not None:
                    curves.append(cv)


# ============================================================================ main loop
def _check(damper: str, c: float, risks: Sequence[PathRisk]) -> list[DamperCheck]:
    return [DamperCheck(damping=float(c), path_index=k, shimmy_free=r.shimmy_free,
                        kinds=tuple(sorted({iv.kind for iv in r.intervals})),
                        types=r.stable_shimmy_types) for k, r in enumerate(risks)]


def _best(curves: Sequence[DampingCurve], probes: Sequence[Probe]) -> LimitingPoint | None:
    best: LimitingPoint | None = None
    for cv in curves:
        if math.isfinite(cv.c_top) and (best is None or cv.c_top > best.damping):
            best = LimitingPoint(type=cv.type, damping=float(cv.c_top), V=float(cv.V_top),
                                 Fz=float(cv.Fz_top),
                                 s=float(cv.x_top) if cv.coordinate == "s" else math.nan,
                                 path_index=cv.path_index, dominant_dof=cv.dominant_dof,
                                 freq_hz=float(cv.freq_hz))
    # a probe that hit a boundary no curve was followed from (period doubling, branch point)
    for pr in probes:
        if pr.hit_type in ("PD", "BP") and math.isfinite(pr.c_hit) and (
                best is None or pr.c_hit > best.damping):
            best = LimitingPoint(type="probe", damping=pr.c_hit, V=pr.V, Fz=pr.Fz, s=pr.s,
                                 path_index=pr.path_index, dominant_dof=pr.dominant_dof,
                                 freq_hz=math.nan)
    return best


def _none_point() -> LimitingPoint:
    return LimitingPoint(type="none", damping=math.nan, V=math.nan, Fz=math.nan, s=math.nan,
                         path_index=-1, dominant_dof="", freq_hz=math.nan)


def _solve(params: Parameters, paths: list[OperatingPath], damper: str, *, c_min: float,
           c_max: float, margin: float, max_rounds: int, analysis: dict,
           refine: Callable | None, progress: bool) -> dict:
    """The loop shared by the path and box studies."""
    if damper not in DAMPERS:
        raise ParameterError(f"damper {damper!r}: choose one of {list(DAMPERS)}")
    if not (math.isfinite(c_min) and math.isfinite(c_max) and 0 <= c_min < c_max):
        raise ParameterError(f"damping window [{c_min!r}, {c_max!r}] N m s/rad must satisfy "
                             "0 <= c_min < c_max")
    if not 0 < margin < 0.5:
        raise ParameterError(f"margin = {margin!r} must be in (0, 0.5)")
    notes: list[str] = []
    ctx = _Ctx(damper=damper, c_lo=c_min, c_hi=c_max, notes=notes)
    c_now = float(getattr(params, damper))
    if not c_min <= c_now <= c_max:
        c_now = min(max(c_now, c_min), c_max)
    curves: list[DampingCurve] = []
    probes: list[Probe] = []
    checks: list[DamperCheck] = []

    def run(c: float) -> list[PathRisk]:
        pr = params.replace(**{damper: c})
        out = []
        for k, path in enumerate(paths):
            if progress:
                print(f"  analysing path {k} ({path.description}) at {damper} = {c:.6g}")
            out.append(analyze_path(pr, path, **analysis))
        return out

    risks = run(c_now)
    checks += _check(damper, c_now, risks)
    if all(r.shimmy_free for r in risks):
        if c_now > c_min:
            c_now = c_min
            risks = run(c_now)
            checks += _check(damper, c_now, risks)
        if all(r.shimmy_free for r in risks):
            notes.append(f"no shimmy at the smallest damping considered, {damper} = "
                         f"{c_min:g} N m s/rad")
            return dict(c_min=c_min, feasible=True, confirmed=True, limiting=_none_point(),
                        persistent=(), curves=curves, probes=probes, checks=checks,
                        notes=notes, paths=paths)
    best: LimitingPoint | None = None
    confirmed = False
    persistent: set[str] = set()
    for rnd in range(max_rounds):
        pr = params.replace(**{damper: c_now})
        for k, (path, risk) in enumerate(zip(paths, risks)):
            prob = PathProblem(path, pr)
            p = prob.with_values(s=0.0)
            _path_seeds(risk, prob, p, k, ctx, curves, pr)
            _probes(risk, prob, p, k, ctx, curves, probes, pr)
        for pb in probes:
            if pb.persistent:
                persistent.add(pb.dominant_dof if pb.kind == "orbit"
                               else f"straight_rolling({pb.dominant_dof})")
        if persistent:
            break
        best = _best(curves, probes)
        if best is None:
            notes.append("no bifurcation curve could be followed from the shimmy found")
            break
        if refine is not None:
            best, extra = refine(best, curves, ctx, pr)
            if extra is not None and all(extra.description != q.description for q in paths):
                paths.append(extra)
        if best.damping >= c_max * (1 - 1e-6):
            persistent.add(best.dominant_dof or best.type)
            break
        c_next = best.damping * (1.0 + margin)
        if c_next > c_max:
            persistent.add(best.dominant_dof or best.type)
            break
        risks = run(c_next)
        checks += _check(damper, c_next, risks)
        if all(r.shimmy_free for r in risks):
            confirmed = True
            break
        left = sorted({f"{iv.kind}:{iv.dominant_dof}" for r in risks for iv in r.intervals})
        notes.append(f"round {rnd}: shimmy remains at {damper} = {c_next:.6g} N m s/rad "
                     f"({left}); seeding again")
        c_now = c_next
    feasible = not persistent and best is not None and confirmed
    if persistent:
        notes.append(f"{damper} alone does not remove {sorted(persistent)} up to "
                     f"{c_max:g} N m s/rad")
    elif not confirmed:
        notes.append(f"not confirmed after {max_rounds} rounds")
    return dict(c_min=best.damping if feasible else math.nan, feasible=feasible,
                confirmed=confirmed, limiting=best or _none_point(),
                persistent=tuple(sorted(persistent)), curves=curves, probes=probes,
                checks=checks, notes=notes, paths=paths)


def minimum_damping_path(params: Parameters, path: OperatingPath, *, damper: str = "c_psi",
                         c_min: float = 0.0, c_max: float = 5000.0, margin: float = 0.01,
                         max_rounds: int = 4, isolas: bool = True, ntst: int = 40,
                         progress: bool = False) -> DamperResult:
    """The least damping for which no stable shimmy exists along a path.

    Parameters
    ----------
    params : Parameters
        Baseline parameter set; the study starts from its damping.
    path : OperatingPath
        The path (take-off, landing, CSV table, line).
    damper : str
        'c_psi' (torsional, default), 'c_delta' or 'c_beta' [N m s/rad].
    c_min, c_max : float
        Damping window of the continuation [N m s/rad] (default 0 to 5000).
    margin : float
        The candidate is confirmed by path analyses at c* (1 + margin) (default 1 %).
    max_rounds : int
        Rounds of seeding and confirmation.
    isolas : bool
        Search for isolas by simulation in every path analysis.
    ntst : int
        Collocation mesh of the path analyses (the curves use 25 intervals).
    progress : bool
        Print what is being analysed.

    Returns
    -------
    DamperResult
        ``c_min`` and what sets it, or ``feasible = False`` with the persistent shimmy types.
    """
    out = _solve(params, [path], damper, c_min=c_min, c_max=c_max, margin=margin,
                 max_rounds=max_rounds, analysis={"isolas": isolas, "ntst": ntst},
                 refine=None, progress=progress)
    return DamperResult(params=params, damper=damper, region="path",
                        paths=tuple(out["paths"]), box=(), c_min=out["c_min"],
                        feasible=out["feasible"], confirmed=out["confirmed"],
                        limiting=out["limiting"], persistent=out["persistent"],
                        curves=tuple(out["curves"]), probes=tuple(out["probes"]),
                        checks=tuple(out["checks"]), c_search_min=float(c_min),
                        c_search_max=float(c_max), margin=float(margin),
                        notes=tuple(out["notes"]))


def box_lines(v_min: float, v_max: float, fz_min: float, fz_max: float,
              n_levels: int) -> list[OperatingPath]:
    """Horizontal lines of an operating box: n_levels loads evenly spaced up to fz_max (from
    fz_min if it is > 0, else the first level is fz_max / n_levels)."""
    if fz_min > 0:
        levels = np.linspace(fz_min, fz_max, max(n_levels, 1))
    else:
        levels = np.linspace(0.0, fz_max, max(n_levels, 1) + 1)[1:]
    return [line_path(v_min, v_max, float(f)) for f in levels]


def _ascend(best: LimitingPoint, curves: list[DampingCurve], ctx: _Ctx, params: Parameters,
            box: tuple[float, float, float, float], max_iter: int = 6
            ) -> tuple[LimitingPoint, OperatingPath | None]:
    """Move the limiting point of a box study off its line: follow its curve in (Fz, c) at
    fixed V, then in (V, c) at fixed Fz, ... while its top rises."""
    v_min, v_max, fz_min, fz_max = box
    if best.type not in ("H", "LPC", "NS"):
        return best, None
    src = [cv for cv in curves if cv.type == best.type and cv.c_top == best.damping]
    if not src:
        return best, None
    cv = src[0]
    mlg = MLGProblem(params)
    ic = mlg.index(ctx.damper)
    V, Fz, c = best.V, best.Fz, best.damping
    state = cv.top_state
    orbit = (cv.top_profile, cv.top_mesh, cv.top_period, cv.top_theta, cv.ncol)
    cur = cv
    moved = False
    for _ in range(max_iter):
        improved = False
        for coord in ("Fz", "V"):
            p = mlg.with_values(V=V, Fz=Fz)
            p[ic] = c
            xwin = (fz_min, fz_max) if coord == "Fz" else (v_min, v_max)
            seed = f"box refinement {coord} at (V, Fz) = ({V:.5g}, {Fz:.5g})"
            # located in the damping at fixed (V, Fz): regular at a top, where locating in
            # the coordinate of the previous curve would be singular
            try:
                if best.type == "H":
                    hp = locate_hopf(mlg, state, p, ctx.damper)
                    new = _hopf_curve(mlg, hp, _with(p, ic, hp.param), ctx.damper, coord, xwin,
                                      ctx, params, -1, seed)
                else:
                    prof, mesh, T, theta, ncol = orbit
                    start = StartOrbit(tau=mesh, ncol=ncol, profile=prof, period=T, a=c,
                                       theta=theta)
                    new = _cycle_curve(mlg, best.type, start, p, ctx.damper, coord, xwin, ctx,
                                       -1, seed)
            except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
                ctx.notes.append(f"{seed}: {exc}")
                new = None
            if new is None or not math.isfinite(new.c_top):
                continue
            curves.append(new)
            if new.c_top > c * (1 + 1e-7):
                V, Fz, c = float(new.V_top), float(new.Fz_top), float(new.c_top)
                state = new.top_state
                if new.top_profile.size:
                    orbit = (new.top_profile, new.top_mesh, new.top_period, new.top_theta,
                             new.ncol)
                cur = new
                improved = moved = True
        if not improved:
            break
    if not moved:
        return best, None
    lim = LimitingPoint(type=best.type, damping=c, V=V, Fz=Fz, s=math.nan, path_index=-1,
                        dominant_dof=cur.dominant_dof or best.dominant_dof,
                        freq_hz=float(cur.freq_hz))
    extra = line_path(v_min, v_max, Fz) if fz_min <= Fz <= fz_max else None
    return lim, extra


def minimum_damping_box(params: Parameters, *, v_min: float = 1.0, v_max: float = 80.0,
                        fz_min: float = 0.0, fz_max: float = 4e5, n_levels: int = 5,
                        damper: str = "c_psi", c_min: float = 0.0, c_max: float = 5000.0,
                        margin: float = 0.01, max_rounds: int = 4, isolas: bool = True,
                        ntst: int = 40, progress: bool = False) -> DamperResult:
    """The least damping for which no stable shimmy exists anywhere in an operating box.

    Parameters
    ----------
    params : Parameters
        Baseline parameter set.
    v_min, v_max : float
        Speed range [m/s] (default 1 to 80: the paper's realistic range [0, 80] m/s, starting
        at 1 m/s because the model is singular at V = 0).
    fz_min, fz_max : float
        Load range [N] (default up to 4e5).
    n_levels : int
        Horizontal lines the box is analysed on (default 5, evenly spaced up to fz_max).
    damper, c_min, c_max, margin, max_rounds, isolas, ntst, progress
        As for :func:`minimum_damping_path`.
    """
    for name, v in (("v_min", v_min), ("v_max", v_max), ("fz_min", fz_min),
                    ("fz_max", fz_max)):
        if not math.isfinite(v):
            raise ParameterError(f"{name} = {v!r} must be finite")
    if not (0 < v_min < v_max):
        raise ParameterError(f"speed range [{v_min:g}, {v_max:g}] m/s must satisfy "
                             "0 < v_min < v_max")
    if not (0 <= fz_min < fz_max):
        raise ParameterError(f"load range [{fz_min:g}, {fz_max:g}] N must satisfy "
                             "0 <= fz_min < fz_max")
    if n_levels < 1:
        raise ParameterError(f"n_levels = {n_levels} must be >= 1")
    box = (float(v_min), float(v_max), float(fz_min), float(fz_max))
    lines = box_lines(v_min, v_max, fz_min, fz_max, n_levels)

    def refine(best, curves, ctx, pr):
        return _ascend(best, curves, ctx, pr, box)

    out = _solve(params, lines, damper, c_min=c_min, c_max=c_max, margin=margin,
                 max_rounds=max_rounds, analysis={"isolas": isolas, "ntst": ntst},
                 refine=refine, progress=progress)
    return DamperResult(params=params, damper=damper, region="box", paths=tuple(out["paths"]),
                        box=box, c_min=out["c_min"], feasible=out["feasible"],
                        confirmed=out["confirmed"], limiting=out["limiting"],
                        persistent=out["persistent"], curves=tuple(out["curves"]),
                        probes=tuple(out["probes"]), checks=tuple(out["checks"]),
                        c_search_min=float(c_min), c_search_max=float(c_max),
                        margin=float(margin), notes=tuple(out["notes"]))


def _study_job(args: tuple) -> DamperResult:
    params_dict, kind, kw = args
    params = Parameters(**params_dict)
    if kind == "box":
        return minimum_damping_box(params, **kw)
    path = kw.pop("path")
    return minimum_damping_path(params, path, **kw)


def damper_study(params: Parameters, mus: Sequence[float], *,
                 path: OperatingPath | None = None, workers: int = 1,
                 **kwargs) -> DamperStudy:
    """:func:`minimum_damping_path` (if ``path`` is given) or :func:`minimum_damping_box` for
    every side-stay angle in ``mus`` [deg] (other parameters from ``params``), optionally on a
    process pool of ``workers`` processes."""
    jobs = []
    for mu in mus:
        pm = params.replace(mu=float(mu))
        kw = dict(kwargs)
        if path is not None:
            kw["path"] = path
            jobs.append((pm.to_dict(), "path", kw))
        else:
            jobs.append((pm.to_dict(), "box", kw))
    if workers > 1 and len(jobs) > 1:
        from concurrent.futures import ProcessPoolExecutor
        with ProcessPoolExecutor(max_workers=workers) as ex:
            results = list(ex.map(_study_job, jobs))
    else:
        results = [_study_job(j) for j in jobs]
    return DamperStudy(results=tuple(results))


def simulate_below(result: DamperResult, factor: float = 0.9, *, t_end: float = 40.0,
                   init: dict[str, float] | None = None):
    """Simulate at the limiting point with the damping ``factor`` times the minimum (default
    10 % below): the shimmy it sets should be there.

    Starts from the critical orbit of an LPC/NS limit (a point of it, so that the stable orbit
    nearby is reached), or from straight rolling plus psi = 2 deg for a Hopf limit (straight
    rolling is unstable there below c_min). Returns the
    :class:`~reduced_model.timeseries.SteadyState` of the last 3 s.
    """
    from ..simulate import simulate

    if not result.feasible:
        raise ParameterError("the result is infeasible: there is no minimum damping to go "
                             "below")
    lim = result.limiting
    c = factor * result.c_min
    pr = result.params.replace(**{result.damper: c})
    x0 = None
    if init is None:
        src = [cv for cv in result.curves if cv.type == lim.type and cv.c_top == lim.damping]
        if src and src[0].top_profile.size:
            x0 = np.asarray(src[0].top_profile[0], float)
        else:
            init = {"psi": 2.0}
    run = simulate(pr, lim.V, lim.Fz, t_end, init=init, x0=x0, sample_rate=1000.0)
    return run.window(t_end - 3.0, t_end)

