"""The engineer's freeplay study: for a list of freeplay half-widths d, the limit-cycle branch in
V, amplitude against V, the speed range of freeplay-induced shimmy below the linear critical
speed with its ends located, the branch in d at fixed V, the two-parameter curves (V, d) of the
folds of cycles, and the torsional damping that keeps the amplitude below a bound
(docs/freeplay.md, issue 26).

Conventions
-----------
* d [deg] is ``Parameters.freeplay_psi``; the smoothing is given as a fraction of d
  (``smoothing``; eps = smoothing d, so the contact model has the same shape at every d and
  the piecewise-linear scaling of the small-amplitude regime holds); eps = 0 (the exact
  deadzone) is refused: continuation needs a smooth right-hand side.
* Amplitudes are the largest psi over the orbit [deg] (at mu = 0 the cycle is symmetric).
* The *linear critical speed* is the first Hopf point of straight rolling of the gear without
  freeplay in the window; *freeplay-induced shimmy* is a stable cycle of the freeplay gear
  below it. Each such speed interval is reported with its ends and what they are: a located
  fold of cycles (LPC), torus point (TR), period doubling (PD), Hopf point (H), the linear
  critical speed, or the window / the branch's end (then it says so: the interval may go on).
* Each branch starts from a simulated cycle at ``v_start`` (settled from psi = 2.5 d; a cycle
  whose amplitude does not exceed d, or that has not settled, is not used) and otherwise from
  the lowest Hopf point of straight rolling that the smoothing creates (eps > 0 leaves a small
  torsional stiffness inside the free angle); ``start`` says which.
* Steps: arclength steps of at most :data:`DS_MAX_FREEPLAY` (0.005; 0.02 steps over a tiny
  fold pair at d 1 deg, the engine's cycle default 2.0 over the fold pair at low V).
* Mesh: NTST 100 by default (:data:`NTST_FREEPLAY`). At small eps the orbit has sharp corners
  where psi_s crosses the edges of the free angle; the project's default NTST 40 then misses
  the fold pair that bounds the shimmy range at low speed (docs/freeplay.md).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from continuation import ContinuationSettings, OrbitGuess, Window, continuation
from continuation.io import Saved
from continuation.branch import true_runs
from continuation.settings import worst_status
from gear.parameters import Parameters
from reduced_model.errors import ConvergenceError, ParameterError
from .freeplay_curves import FreeplayCurves
from .steps import fixed_steps, window_settings
from reduced_model.freeplay_cycles import _crossing_period, orbit_measures, simulated_cycle

__all__ = ["NTST_FREEPLAY", "SMOOTHING_DEFAULT", "SpecialSummary", "ShimmyRange",
           "FreeplayBranch", "DampingBound", "FreeplayStudy", "freeplay_problem",
           "freeplay_branch", "freeplay_study", "branch_in_freeplay", "fold_curves_v_d",
           "damping_for_amplitude", "shimmy_ranges", "plot_amplitude",
           "linear_critical_speed"]

#: Collocation intervals of the freeplay cycles (NTST 40 misses the low-speed fold pair).
NTST_FREEPLAY = 100
#: Largest arclength step of the cycle branches in V and d. At d 1 deg (eps 0.1 d) a second,
#: tiny fold pair at V 2.1393 / 2.1424 m/s (a hysteresis of 0.003 m/s, confirmed by
#: simulation) is stepped over at 0.02 (and, at d 0.25 deg, the low-speed pair at 0.1; the
#: engine's cycle default is 2.0); 0.005 and 0.0025 find the same special points at d 0.25,
#: 0.5 and 1 deg over V in [1, 6] m/s (docs/freeplay.md).
DS_MAX_FREEPLAY = 0.005
#: Largest step of the continuation in c_psi [N m s/rad].
DS_MAX_DAMPING = 20.0
#: eps / d of the study (0.1: d 0.5 deg, eps 0.05 deg as in docs/freeplay.md).
SMOOTHING_DEFAULT = 0.1
MODELS = ("reduced", "multibody")


# ------------------------------------------------------------------ results
@dataclass(frozen=True)
class SpecialSummary:
    """A located special point of a cycle branch: type ('LPC', 'TR', 'PD', 'H', 'BP'),
    parameter value (V [m/s] or the branch's parameter) and psi amplitude [deg] (0 at H)."""

    type: str
    param: float
    amplitude: float


@dataclass(frozen=True)
class ShimmyRange:
    """One speed interval [m/s] of stable freeplay-induced cycles (below the linear critical
    speed), what ends it at each side (``lo_end``, ``hi_end``: a special point's
    :data:`SpecialSummary.type`, 'H' (the linear critical speed), 'window', 'branch end' or
    'step') and the psi amplitudes [deg] over it. ``inside_free_angle``: the largest
    amplitude is below d - a small cycle of the smoothing's residual stiffness, not contact
    shimmy (see docs/freeplay.md)."""

    v_lo: float
    v_hi: float
    lo_end: str
    hi_end: str
    amplitude_min: float
    amplitude_max: float
    inside_free_angle: bool

    _renamed_fields: ClassVar[dict[str, str]] = {"lo_kind": "lo_end", "hi_kind": "hi_end"}

    @property
    def lo_kind(self) -> str:
        """Deprecated alias of :attr:`lo_end` (one release)."""
        return self.lo_end

    @property
    def hi_kind(self) -> str:
        """Deprecated alias of :attr:`hi_end` (one release)."""
        return self.hi_end


def _range_json(r: ShimmyRange) -> dict:
    """A range as JSON: its fields, and the old keys ``lo_kind``, ``hi_kind`` beside
    ``lo_end``, ``hi_end`` (one release)."""
    out = dataclasses.asdict(r)
    out["lo_kind"], out["hi_kind"] = r.lo_end, r.hi_end
    return out


@dataclass(frozen=True)
class FreeplayBranch:
    """The limit-cycle branch in V of one freeplay d [deg] (smoothing eps [deg]).

    Attributes
    ----------
    V, amplitude, period : ndarray
        Along the branch, in branch order (increasing V at its start): V [m/s], psi amplitude
        (largest psi at the collocation nodes) [deg], period [s].
    n_unstable : ndarray of int
        Floquet multipliers outside the unit circle (-1: unknown).
    special : tuple of SpecialSummary
        Located special points (amplitudes refined on the orbit, 20000 phases).
    ranges : tuple of ShimmyRange
        Freeplay-induced shimmy (stable cycles below the linear critical speed).
    start : str
        Where the branch started (the simulated cycle at V, or a Hopf point).
    status, message : str
        How the continuation ended: the engine's status ('completed' only if both halves
        ran to their ends), and each half's message.
    """

    d: float
    eps: float
    V: np.ndarray
    amplitude: np.ndarray
    period: np.ndarray
    n_unstable: np.ndarray
    special: tuple[SpecialSummary, ...]
    ranges: tuple[ShimmyRange, ...]
    start: str
    status: str
    message: str

    @property
    def stable(self) -> np.ndarray:
        """Stability of each orbit (False where unknown)."""
        return self.n_unstable == 0


@dataclass(frozen=True)
class DampingBound:
    """The least torsional damping c_psi [N m s/rad] at which the freeplay cycle at (V, d)
    has psi amplitude ``bound`` [deg] (continuation of the cycle in c_psi; ``found`` False
    if the amplitude stayed above the bound up to ``c_max``, or the branch ended first)."""

    V: float
    d: float
    bound: float
    c_psi: float
    amplitude: float
    c_psi_start: float
    amplitude_start: float
    found: bool
    message: str

    def line(self) -> str:
        """One line: the damping that meets the bound, that the cycle is already within it at
        the given damping, or why the bound was not reached."""
        head = f"d = {self.d:g} deg, V = {self.V:g} m/s:"
        if self.found and self.c_psi == self.c_psi_start and self.amplitude <= self.bound:
            return (f"{head} psi amplitude {self.amplitude:.4f} deg at c_psi = {self.c_psi:g} "
                    f"N m s/rad, already within the bound {self.bound:g} deg: no more "
                    "torsional damping needed")
        if self.found:
            return (f"{head} psi amplitude {self.bound:g} deg at c_psi = {self.c_psi:.2f} "
                    f"N m s/rad (first crossing along the cycle in c_psi; psi "
                    f"{self.amplitude_start:.4f} deg at c_psi = {self.c_psi_start:g})")
        return f"{head} bound {self.bound:g} deg not reached: {self.message}"


@dataclass(frozen=True)
class FreeplayStudy(Saved):
    """:func:`freeplay_study`'s result (save/load as .npz through continuation.io)."""

    model: str
    mu: float
    Fz: float
    v_min: float
    v_max: float
    v_start: float
    smoothing: float
    ntst: int
    v_linear_hopf: float
    branches: tuple[FreeplayBranch, ...]
    damping: tuple[DampingBound, ...] = ()
    params: dict = field(default_factory=dict)
    curves: tuple[FreeplayCurves, ...] = ()

    @property
    def complete(self) -> bool:
        """Every branch ran to both ends (window, a Hopf point or closed), and every curve
        (if computed) to both of its ends."""
        return (all(b.status == "completed" for b in self.branches)
                and all(c.complete for c in self.curves))

    def summary(self) -> dict:
        """JSON-ready summary (no arrays)."""
        return {"model": self.model, "mu": self.mu, "Fz": self.Fz,
                "v_window": [self.v_min, self.v_max], "v_start": self.v_start,
                "smoothing_fraction_of_d": self.smoothing, "ntst": self.ntst,
                "v_linear_hopf": None if math.isnan(self.v_linear_hopf) else
                self.v_linear_hopf,
                "branches": [{"d_deg": b.d, "eps_deg": b.eps, "start": b.start,
                              "status": b.status, "message": b.message,
                              "n_points": int(b.V.size),
                              "special": [dataclasses.asdict(s) for s in b.special],
                              "shimmy_ranges": [_range_json(r) for r in b.ranges]}
                             for b in self.branches],
                "damping": [dataclasses.asdict(x) for x in self.damping],
                "curves": [c.summary() for c in self.curves],
                "complete": self.complete}

    def lines(self) -> list[str]:
        """The study as text (one item a line)."""
        vh = ("none in the window" if math.isnan(self.v_linear_hopf)
              else f"{self.v_linear_hopf:.4f} m/s")
        out = [f"Freeplay study ({self.model} model), mu = {self.mu:g} deg, Fz = {self.Fz:g} N, "
               f"V in [{self.v_min:g}, {self.v_max:g}] m/s, eps = {self.smoothing:g} d, "
               f"NTST {self.ntst}",
               f"linear critical speed (first Hopf point without freeplay): {vh}"]
        for b in self.branches:
            out.append(f"d = {b.d:g} deg (eps {b.eps:g} deg): branch from the {b.start}, "
                       f"{b.V.size} orbits, {b.status}")
            for sp in b.special:
                amp = "" if sp.type == "H" else f", psi {sp.amplitude:.4f} deg"
                out.append(f"  {sp.type:3s} at V = {sp.param:.4f} m/s{amp}")
            if (b.n_unstable < 0).any():
                out.append(f"  stability unknown at {int((b.n_unstable < 0).sum())} orbit(s) "
                           "(multipliers failed their check): refine the mesh (--ntst)")
            if not b.ranges:
                out.append("  no stable cycle below the linear critical speed on this branch")
            for r in b.ranges:
                note = " (inside the free angle: the smoothing's)" if r.inside_free_angle else ""
                out.append(f"  freeplay-induced shimmy: V in [{r.v_lo:.4f} ({r.lo_end}), "
                           f"{r.v_hi:.4f} ({r.hi_end})] m/s, psi {r.amplitude_min:.3f}-"
                           f"{r.amplitude_max:.3f} deg{note}")
        out += [x.line() for x in self.damping]
        for b, c in zip(self.branches, self.curves):
            out.append(f"d = {b.d:g} deg: " + c.lines()[0])
            out += c.lines()[1:]
        return out



# ------------------------------------------------------------------ pieces
def _check_d(d: float, smoothing: float) -> None:
    if not (math.isfinite(d) and d > 0.0):
        raise ParameterError(f"freeplay d = {d!r} deg must be > 0")
    if not (math.isfinite(smoothing) and 0.0 < smoothing <= 1.0):
        raise ParameterError(f"smoothing = {smoothing!r} (eps as a fraction of d) must be in "
                             "(0, 1]: continuation needs eps > 0 (the exact deadzone is for "
                             "simulations only)")


def freeplay_problem(params: Parameters, model: str = "reduced", *, mass: str = "matched",
                     gyroscopic: bool = False):
    """The continuation problem of ``model`` ('reduced' or 'multibody') at ``params``."""
    if model == "reduced":
        from reduced_model.problem import MLGProblem
        return MLGProblem(params)
    if model == "multibody":
        from multibody import MultibodyProblem
        return MultibodyProblem(params, mass=mass, gyroscopic=gyroscopic)
    raise ParameterError(f"model = {model!r}: choose one of {MODELS}")


def _settings(ntst: int, p_min: float, p_max: float, max_steps: int,
              ds_max: float = DS_MAX_FREEPLAY) -> ContinuationSettings:
    return window_settings(fixed_steps(ds_max), p_min, p_max, ntst=ntst, max_steps=max_steps)


def _simulated_guess(problem, params: Parameters, V: float, Fz: float, d: float, param: str,
                     model: str) -> tuple[OrbitGuess | None, str]:
    """An orbit guess from a settled simulation at V (None and why if there is no cycle
    whose amplitude exceeds d). The multibody model takes the reduced Lagrangian model's
    orbit (the same equations with matched masses; its own collocation corrects it)."""
    sim_params = params.replace(equations="lagrangian") if model == "multibody" else params
    try:
        m, run = simulated_cycle(sim_params, V, Fz, t_settle=30.0, t_measure=1.0,
                                 init={"psi": 2.5 * d}, sample_rate=5000.0, rtol=1e-9,
                                 atol=1e-12)
    except ConvergenceError as exc:
        return None, f"no cycle in a simulation at V = {V:g} m/s ({exc})"
    if m.amplitude <= d or m.drift > 1e-3:
        return None, (f"the simulation at V = {V:g} m/s settles to psi amplitude "
                      f"{m.amplitude:.4g} deg (drift {m.drift:.1e}), not a cycle beyond d")
    t, x = run.t, run.x
    T = _crossing_period(t, x[:, 0])
    keep = t >= t[-1] - 6.0 * T
    p = problem.with_values(V=V, Fz=Fz)
    return (OrbitGuess.from_samples(problem, t[keep], x[keep], p, param, component=0),
            f"simulated cycle at V = {V:g} m/s (psi {m.amplitude:.4f} deg)")


def _specials(br, index_map=lambda i: i) -> tuple[tuple[int, SpecialSummary], ...]:
    """The branch's located special points with their (mapped) index along the branch."""
    out = []
    for s in br.special_points:
        if s.type not in ("LPC", "TR", "PD", "H", "BP"):
            continue
        amp = 0.0
        if s.type != "H":
            try:
                amp = orbit_measures(br, int(s.index)).amplitude
            except (IndexError, ValueError):
                amp = float("nan")
        out.append((int(index_map(int(s.index))), SpecialSummary(s.type, float(s.param),
                                                                  float(amp))))
    return tuple(out)


def shimmy_ranges(V: np.ndarray, amplitude: np.ndarray, stable: np.ndarray,
                  special: Sequence[tuple[int, SpecialSummary]], v_linear_hopf: float,
                  d: float, end_kinds: tuple[str, str], unknown: np.ndarray | None = None
                  ) -> tuple[ShimmyRange, ...]:
    """Speed intervals of stable cycles below ``v_linear_hopf`` [m/s]: runs of stable orbits
    in branch order (a fold region has several sheets over one V), each end at the located
    special point (``special``: (index along the branch, point)) between the run's last
    stable and the next unstable orbit (else the middle of that step, kind 'step'), the
    linear critical speed, or the branch's end (``end_kinds``: its first and last point);
    'unknown' where the next orbit's stability is unknown (its multipliers failed their
    accuracy check: refine the mesh), so the range may go on."""
    out: list[ShimmyRange] = []
    M = V.size
    vh = v_linear_hopf if math.isfinite(v_linear_hopf) else math.inf
    by_index: dict[int, SpecialSummary] = {}
    for k, s in special:
        if s.type != "BP":
            by_index.setdefault(int(k), s)

    def edge(k: int, nb: int) -> tuple[float, str]:
        if nb < 0 or nb >= M:
            if k in by_index and by_index[k].type == "H":
                return by_index[k].param, "H"      # the orbit shrank to a Hopf point
            return float(V[k]), end_kinds[0 if nb < 0 else 1]
        for j in (k, nb):
            if j in by_index:
                return by_index[j].param, by_index[j].type
        if unknown is not None and unknown[nb]:
            return float(V[k]), "unknown"
        return float(0.5 * (V[k] + V[nb])), "step"

    for i, j in true_runs(stable):
        (a, ka), (b, kb) = sorted([edge(i, i - 1), edge(j, j + 1)])
        if a < vh:
            if b >= vh:
                b, kb = vh, "linear Hopf"
            sel = (V[i:j + 1] <= b)
            amps = amplitude[i:j + 1][sel] if sel.any() else amplitude[i:j + 1]
            out.append(ShimmyRange(a, b, ka, kb, float(np.min(amps)), float(np.max(amps)),
                                   bool(np.max(amps) < d)))
    return tuple(sorted(out, key=lambda r: r.v_lo))


def _end_kind(br, window: tuple[float, float]) -> str:
    """What the last point of a branch half is."""
    v = float(br.param[-1])
    if any(s.type == "H" and s.index == br.param.size - 1 for s in br.special_points):
        return "H"
    if abs(v - window[0]) < 1e-9 * max(1, abs(v)) or abs(v - window[1]) < 1e-9 * max(1, abs(v)):
        return "window"
    return "branch end"


def freeplay_branch(params: Parameters, d: float, *, Fz: float, v_min: float, v_max: float,
                    v_start: float, smoothing: float = SMOOTHING_DEFAULT,
                    ntst: int = NTST_FREEPLAY, max_steps: int = 4000, model: str = "reduced",
                    v_linear_hopf: float = math.nan, mass: str = "matched",
                    gyroscopic: bool = False, keep_branches: list | None = None
                    ) -> FreeplayBranch:
    """The limit-cycle branch in V over [v_min, v_max] [m/s] of the gear with freeplay d
    [deg] and eps = smoothing d, at Fz [N] (``params`` gives mu and the rest), started from a
    simulated cycle at ``v_start`` or, failing that, from the lowest Hopf point of straight
    rolling in the window (module docstring). ``keep_branches``: a list that receives the
    engine's CycleBranch halves (for restarts from their special points)."""
    _check_d(d, smoothing)
    prm = params.replace(freeplay_psi=float(d), freeplay_smoothing=float(smoothing * d))
    prob = freeplay_problem(prm, model, mass=mass, gyroscopic=gyroscopic)
    st = _settings(ntst, v_min, v_max, max_steps)
    guess, start = _simulated_guess(prob, prm, v_start, Fz, d, "V", model)
    if guess is not None:
        up = continuation(guess, settings=st, direction=1)
        down = continuation(guess, settings=st, direction=-1)
        halves = (down, up)
    else:
        from .bifurcation import hopf_points
        scan = hopf_points(prm, Fz, v_min, v_max, problem=prob, labels=False)
        if not scan.hopf:
            raise ConvergenceError(f"d = {d:g} deg: {start}, and straight rolling has no Hopf "
                                   f"point in [{v_min:g}, {v_max:g}] m/s: no cycle branch to "
                                   "follow")
        h = scan.hopf[0]
        start = f"Hopf point at V = {h.param:.4f} m/s ({start})"
        halves = (None, continuation(h, settings=st))
    if keep_branches is not None:
        keep_branches.extend(b for b in halves if b is not None)
    down, up = halves
    parts = [up] if down is None else [down, up]
    if down is None:
        V, amp, T, nu = (up.param, up.observable("psi"), up.period, up.n_unstable)
        sp = _specials(up)
        kinds = ("H", _end_kind(up, (v_min, v_max)))
    else:
        def col(a, b):
            return np.concatenate([a[::-1], b[1:]])
        V = col(down.param, up.param)
        amp = col(down.observable("psi"), up.observable("psi"))
        T = col(down.period, up.period)
        nu = col(down.n_unstable, up.n_unstable)
        n_down = down.param.size
        sp = (_specials(down, lambda i: n_down - 1 - i)
              + _specials(up, lambda i: n_down - 1 + i))
        kinds = (_end_kind(down, (v_min, v_max)), _end_kind(up, (v_min, v_max)))
    status = str(worst_status([b.status for b in parts]))
    message = "; ".join(f"{'down' if b is down else 'up'}: {b.message}" for b in parts)
    ranges = shimmy_ranges(np.asarray(V), np.asarray(amp), np.asarray(nu) == 0, sp,
                           v_linear_hopf, d, kinds, unknown=np.asarray(nu) < 0)
    specials = tuple(s for _, s in sorted(sp, key=lambda t: t[0]))
    return FreeplayBranch(float(d), float(smoothing * d), np.asarray(V, dtype=float),
                          np.asarray(amp, dtype=float), np.asarray(T, dtype=float),
                          np.asarray(nu, dtype=np.int64), specials, ranges, start, status,
                          message)


def linear_critical_speed(params: Parameters, Fz: float, v_min: float, v_max: float,
                          model: str = "reduced", **kw) -> float:
    """The first Hopf point [m/s] of straight rolling of the gear without freeplay in
    [v_min, v_max] (nan if none)."""
    from .bifurcation import hopf_points
    lin = params.replace(freeplay_psi=0.0, freeplay_smoothing=0.0)
    scan = hopf_points(lin, Fz, v_min, v_max, problem=freeplay_problem(lin, model, **kw),
                       labels=False)
    return float(scan.hopf[0].param) if scan.hopf else math.nan


def freeplay_study(params: Parameters, ds: Sequence[float], *, Fz: float, v_min: float = 1.0,
                   v_max: float = 6.0, v_start: float | None = None,
                   smoothing: float = SMOOTHING_DEFAULT, ntst: int = NTST_FREEPLAY,
                   max_steps: int = 4000, model: str = "reduced", mass: str = "matched",
                   gyroscopic: bool = False, amplitude_bound: float | None = None,
                   c_max: float = 1e4, curves: tuple[float, float] | None = None
                   ) -> FreeplayStudy:
    """Cycle branches in V for each freeplay d in ``ds`` [deg] at Fz [N] (``params.mu`` etc.),
    their freeplay-induced shimmy ranges, and optionally (``amplitude_bound`` [deg]) the
    torsional damping that brings the cycle at ``v_start`` down to that amplitude for each d.

    A range ending at 'unknown' (stability unknown at the next orbit) asks for a finer mesh.

    ``v_start`` [m/s] (default: 2/3 of the linear critical speed, inside the window) is
    where each branch starts from a simulated cycle.

    ``curves = (fz_min, fz_max)`` [N]: also the curves in (V, Fz) of each branch's folds of
    cycles and torus points in the window [v_min, v_max] x [fz_min, fz_max], with their
    cusps (:func:`analyses.freeplay_curves.special_point_curves`)."""
    if model not in MODELS:
        raise ParameterError(f"model = {model!r}: choose one of {MODELS}")
    if not (0.0 < v_min < v_max and math.isfinite(v_max)):
        raise ParameterError(f"V window [{v_min!r}, {v_max!r}] m/s: need 0 < v_min < v_max")
    if not ds:
        raise ParameterError("ds: give at least one freeplay d [deg]")
    for d in ds:
        _check_d(d, smoothing)
    if not (isinstance(ntst, int) and 10 <= ntst <= 1000):
        raise ParameterError(f"ntst = {ntst!r} must be an integer in [10, 1000]")
    if curves is not None:
        fz_lo, fz_hi = (float(x) for x in curves)
        if not (0.0 <= fz_lo < Fz < fz_hi and math.isfinite(fz_hi)):
            raise ParameterError(f"curves: the Fz window [{fz_lo!r}, {fz_hi!r}] N must "
                                 f"contain Fz = {Fz:g} N (0 <= fz_min < Fz < fz_max)")
    kw = dict(mass=mass, gyroscopic=gyroscopic)
    vh = linear_critical_speed(params, Fz, v_min, v_max, model, **kw)
    if v_start is None:
        v_start = (2.0 / 3.0) * vh if math.isfinite(vh) else 0.5 * (v_min + v_max)
        v_start = min(max(v_start, v_min + 0.05 * (v_max - v_min)), v_max)
    if not (v_min <= v_start <= v_max):
        raise ParameterError(f"v_start = {v_start!r} m/s must lie in the window "
                             f"[{v_min:g}, {v_max:g}] m/s")
    branches, damping, curve_sets = [], [], []
    for d in ds:
        keep: list = []
        b = freeplay_branch(params, float(d), Fz=Fz, v_min=v_min, v_max=v_max,
                            v_start=v_start, smoothing=smoothing, ntst=ntst,
                            max_steps=max_steps, model=model, v_linear_hopf=vh,
                            keep_branches=keep, **kw)
        branches.append(b)
        if curves is not None:
            from .freeplay_curves import special_point_curves
            curve_sets.append(special_point_curves(
                keep, ("V", "Fz"), Window(v_min, v_max, fz_lo, fz_hi),
                fixed={"mu": float(params.mu), "d": float(d), "eps": float(smoothing * d)}))
        if amplitude_bound is not None:
            damping.append(damping_for_amplitude(params, float(d), V=v_start, Fz=Fz,
                                                 bound=amplitude_bound, smoothing=smoothing,
                                                 ntst=ntst, c_max=c_max, model=model, **kw))
    return FreeplayStudy(model, float(params.mu), float(Fz), float(v_min), float(v_max),
                         float(v_start), float(smoothing), int(ntst), float(vh),
                         tuple(branches), tuple(damping), params.to_dict(),
                         tuple(curve_sets))


# ------------------------------------------------------------------ in d, (V, d), c_psi
def branch_in_freeplay(params: Parameters, *, V: float, Fz: float, d_start: float,
                       d_min: float, d_max: float, eps: float, ntst: int = NTST_FREEPLAY,
                       max_steps: int = 300, model: str = "reduced"):
    """The cycle branch in d = ``freeplay_psi`` over [d_min, d_max] [deg] at fixed V [m/s],
    Fz [N] and fixed smoothing eps [deg] (so eps / d varies along it; d -> 0 at eps > 0 is
    the linear spring), from a simulated cycle at d_start. Returns the engine's branches
    (towards larger d, towards smaller d)."""
    _check_d(d_start, eps / d_start if d_start > 0 else 0.0)
    if not (0.0 <= d_min < d_start < d_max):
        raise ParameterError(f"need 0 <= d_min < d_start < d_max, got {d_min!r}, "
                             f"{d_start!r}, {d_max!r} deg")
    prm = params.replace(freeplay_psi=float(d_start), freeplay_smoothing=float(eps))
    prob = freeplay_problem(prm, model)
    guess, why = _simulated_guess(prob, prm, V, Fz, d_start, "freeplay_psi", model)
    if guess is None:
        raise ConvergenceError(f"branch in d at V = {V:g} m/s: {why}")
    st = _settings(ntst, d_min, d_max, max_steps)
    return (continuation(guess, settings=st, direction=1),
            continuation(guess, settings=st, direction=-1))


def fold_curves_v_d(cycle_branches: Sequence, *, v_window: tuple[float, float],
                    d_window: tuple[float, float], max_steps: int = 600) -> FreeplayCurves:
    """The curves in (V, d) of every fold of cycles (LPC) of the given V-branches (engine
    CycleBranch objects; eps fixed at each branch's value [deg], so eps / d varies along a
    curve), each followed in both directions inside the window (V [m/s], d [deg]) on the
    branch's mesh (NTST), with the cusps where two of them meet
    (:func:`analyses.freeplay_curves.special_point_curves`)."""
    from .freeplay_curves import special_point_curves
    win = Window(a_min=v_window[0], a_max=v_window[1], b_min=d_window[0], b_max=d_window[1])
    return special_point_curves(cycle_branches, ("V", "freeplay_psi"), win, kinds=("LPC",),
                                max_steps=max_steps)


def damping_for_amplitude(params: Parameters, d: float, *, V: float, Fz: float, bound: float,
                          smoothing: float = SMOOTHING_DEFAULT, ntst: int = NTST_FREEPLAY,
                          c_max: float = 1e4, max_steps: int = 200, model: str = "reduced",
                          mass: str = "matched", gyroscopic: bool = False) -> DampingBound:
    """The torsional damping c_psi [N m s/rad] at which the freeplay cycle at (V, d) has psi
    amplitude ``bound`` [deg]: the cycle (simulated at the given c_psi) continued in c_psi
    upwards until its amplitude crosses the bound, the crossing then solved by the secant
    method on orbits corrected at fixed c_psi (the branch ended on the window c_psi = c)
    to 1e-8 deg. (The reduced model's damper study, :mod:`analyses.operations.damper`,
    removes every stable shimmy; a bound on the amplitude is a different question.)"""
    _check_d(d, smoothing)
    if not (math.isfinite(bound) and bound > 0.0):
        raise ParameterError(f"amplitude bound = {bound!r} deg must be > 0")
    prm = params.replace(freeplay_psi=float(d), freeplay_smoothing=float(smoothing * d))
    c0 = float(prm.c_psi)
    if not c_max > c0:
        raise ParameterError(f"c_max = {c_max!r} N m s/rad must exceed c_psi = {c0:g}")
    prob = freeplay_problem(prm, model, mass=mass, gyroscopic=gyroscopic)
    guess, why = _simulated_guess(prob, prm, V, Fz, d, "c_psi", model)
    if guess is None:
        return DampingBound(V, d, bound, math.nan, math.nan, c0, math.nan, False,
                            f"no freeplay cycle at c_psi = {c0:g}: {why}")
    br = continuation(guess, settings=_settings(ntst, c0, c_max, max_steps, DS_MAX_DAMPING),
                      direction=1)
    a0 = orbit_measures(br, 0).amplitude
    if a0 <= bound:
        return DampingBound(V, d, bound, c0, a0, c0, a0, True,
                            f"the amplitude {a0:.4f} deg is within the bound at c_psi = {c0:g}")
    amp = br.observable("psi")
    below = np.nonzero(amp <= bound)[0]
    if below.size == 0:
        return DampingBound(V, d, bound, math.nan, float(amp[-1]), c0, a0, False,
                            f"amplitude {amp[-1]:.4f} deg > bound up to c_psi = "
                            f"{br.param[-1]:g} N m s/rad ({br.message})")
    k = int(below[0])

    def amp_at(c: float) -> float:
        sub = continuation(br.orbit_at(k - 1), settings=_settings(
            ntst, min(c, float(br.param[k - 1])), max(c, float(br.param[k - 1])), 50,
            DS_MAX_DAMPING),
            direction=1 if c > br.param[k - 1] else -1)
        if abs(sub.param[-1] - c) > 1e-9 * c:
            raise ConvergenceError(f"the cycle could not be corrected at c_psi = {c:g}")
        return orbit_measures(sub, sub.param.size - 1).amplitude

    ca, cb = float(br.param[k - 1]), float(br.param[k])
    fa, fb = orbit_measures(br, k - 1).amplitude - bound, orbit_measures(br, k).amplitude - bound
    for _ in range(30):
        c = cb - fb * (cb - ca) / (fb - fa)
        if not (min(ca, cb) < c < max(ca, cb)):
            c = 0.5 * (ca + cb)
        fc = amp_at(c) - bound
        if abs(fc) < 1e-8:
            return DampingBound(V, d, bound, c, fc + bound, c0, a0, True,
                                f"amplitude {bound:g} deg at c_psi = {c:.6g} N m s/rad")
        if (fc > 0) == (fa > 0):
            ca, fa = c, fc
        else:
            cb, fb = c, fc
    return DampingBound(V, d, bound, c, fc + bound, c0, a0, False,
                        "the secant iteration did not reach 1e-8 deg in 30 steps")


def plot_amplitude(study: FreeplayStudy):
    """psi amplitude [deg] against V [m/s] for each d (solid: stable, dotted: unstable), the
    special points marked and the linear critical speed as a vertical line."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, b in enumerate(study.branches):
        col = f"C{k}"
        st = b.stable
        for mask, ls in ((st, "-"), (~st, ":")):
            y = np.where(mask, b.amplitude, np.nan)
            ax.plot(b.V, y, ls, color=col, label=f"d = {b.d:g} deg" if ls == "-" else None)
        for sp in b.special:
            if sp.type in ("LPC", "TR", "PD"):
                ax.plot(sp.param, sp.amplitude, "o" if sp.type == "LPC" else "s", color=col,
                        ms=4)
    if math.isfinite(study.v_linear_hopf):
        ax.axvline(study.v_linear_hopf, color="k", lw=0.8, ls="--",
                   label=f"linear Hopf {study.v_linear_hopf:.3f} m/s")
    ax.set_xlabel("V [m/s]")
    ax.set_ylabel("psi amplitude [deg]")
    ax.set_title(f"freeplay cycles ({study.model}), mu {study.mu:g} deg, Fz {study.Fz:g} N, "
                 f"eps = {study.smoothing:g} d", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig
