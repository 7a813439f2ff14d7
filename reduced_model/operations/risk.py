"""Shimmy risk along an operating path: continuation in the path's arc length and a risk table.

:func:`analyze_path` treats a take-off or landing run (or any path in the (V, Fz) plane) as a
one-parameter problem in its arc length s (:class:`~reduced_model.operations.problem.PathProblem`):

1. straight rolling is continued along the whole path; every Hopf point is located on the Hopf
   defining system in s, i.e. exactly where the path crosses a Hopf curve of the (V, Fz) plane;
2. periodic orbits are continued in s from every Hopf point (folds LPC, torus points TR and
   period doublings PD are located in s, i.e. where the path crosses those curves);
3. branches not connected to a Hopf point on the path (isolas, branches born beyond its ends)
   are found by simulation from several initial conditions at points along the path and
   continued from the simulated orbit in both directions.

The result, :class:`PathRisk`, holds the branches and a table of :class:`RiskInterval`\\ s in
the order the path is travelled:

* ``straight_rolling_unstable`` - straight rolling is unstable (any perturbation grows); the
  dominant DoF and frequencies are those of the growing modes;
* ``stable_shimmy`` - a stable periodic orbit (shimmy of the interval's type) exists while
  straight rolling is unstable: the gear shimmies;
* ``hysteresis`` - a stable periodic orbit coexists with stable straight rolling: a large
  enough perturbation (a bump, heavy braking, a hard landing) starts shimmy that persists;
* ``no_stable_orbit`` - straight rolling is unstable and no stable periodic orbit was found
  (quasi-periodic motion past a torus bifurcation, or an attractor the search missed).

Each shimmy interval has its frequency and amplitude ranges (psi [deg], strut-bottom
deflections delta~ and beta~ [mm]) from the orbits of the branch.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..continuation.cycles import (
    CycleBranch,
    CycleSettings,
    continue_cycles_from_hopf,
    continue_cycles_from_orbit,
    orbit_guess_from_samples,
)
from ..continuation.equilibria import EquilibriumBranch, continue_equilibria, locate_hopf
from ..continuation.palc import ContinuationSettings
from ..errors import ConvergenceError, ParameterError
from ..io import load_dataclass, save_dataclass, save_json, to_jsonable
from ..linear import modal_participation
from ..parameters import Parameters
from .paths import OperatingPath
from .problem import PathProblem

__all__ = [
    "ISOLA_STARTS",
    "RISK_KINDS",
    "CrossingCurves",
    "PathEvent",
    "PathRisk",
    "PlaneCurve",
    "RiskInterval",
    "analyze_path",
    "crossing_curves",
    "status_along",
]

#: Initial offsets from straight rolling tried by the isola search [deg].
ISOLA_STARTS: tuple[dict[str, float], ...] = (
    {"psi": 10.0}, {"psi": 2.0}, {"delta": 3.0}, {"delta": 1.0}, {"beta": 1.0})

#: The kinds of risk interval, in the order they are listed at one s.
RISK_KINDS = ("straight_rolling_unstable", "stable_shimmy", "hysteresis", "no_stable_orbit")

_BOUND_TYPES = ("H", "LPC", "TR", "PD", "BP")


@dataclass(frozen=True)
class PathEvent:
    """A bifurcation point on the path.

    Attributes
    ----------
    type : str
        'H' (Hopf of straight rolling), 'LPC' (fold of cycles), 'TR' (torus), 'PD' (period
        doubling), 'BP' (branch point of cycles).
    s : float
        Arc length [m/s].
    V, Fz : float
        Operating point [m/s], [N].
    freq_hz : float
        Frequency of the critical mode or orbit [Hz].
    dominant_dof : str
        Shimmy type at the point (energy share of the mode / orbit).
    branch : int
        Index of the periodic-orbit branch (-1 for a Hopf point of straight rolling).
    detail : str
        'supercritical' / 'subcritical' for Hopf points, '' otherwise.
    psi_amp_deg : float
        Half peak-to-peak psi of the orbit at the point [deg] (0 for a Hopf point).
    """

    type: str
    s: float
    V: float
    Fz: float
    freq_hz: float
    dominant_dof: str
    branch: int
    detail: str = ""
    psi_amp_deg: float = 0.0

    def to_dict(self) -> dict:
        """JSON-ready record."""
        return {"type": self.type, "s": self.s, "v": self.V, "fz": self.Fz,
                "freq_hz": _json_num(self.freq_hz), "dominant_dof": self.dominant_dof,
                "branch": self.branch, "detail": self.detail,
                "psi_amp_deg": _json_num(self.psi_amp_deg)}


@dataclass(frozen=True)
class RiskInterval:
    """One row of the risk table: a stretch of the path and what can happen on it.

    Attributes
    ----------
    kind : str
        One of :data:`RISK_KINDS`.
    dominant_dof : str
        'psi', 'delta' or 'beta': type of the shimmy (or of the fastest-growing mode, for
        ``straight_rolling_unstable``); '' for ``no_stable_orbit``.
    s_start, s_end : float
        Arc length where the interval starts and ends along the path [m/s] (s_start < s_end).
    v_start, v_end : float
        Forward velocity at the start and end [m/s] (v_start > v_end on a landing).
    fz_start, fz_end : float
        Vertical force at the start and end [N].
    freq_hz : (float, float)
        Smallest and largest frequency over the interval [Hz] (orbit frequencies 1/T, or the
        imaginary parts of the unstable eigenvalues / 2 pi).
    psi_amp_deg, delta_amp_mm, beta_amp_mm : (float, float)
        Ranges of the half peak-to-peak amplitude of psi [deg] and of the strut-bottom
        deflections delta~, beta~ [mm] (nan for intervals without an orbit).
    branch : int
        Periodic-orbit branch the interval belongs to (-1: straight rolling or none).
    bounded_by : (str, str)
        What ends the interval at each side: 'H', 'LPC', 'TR', 'PD', 'BP' (located
        bifurcation points), 'path' (an end of the path), 'type' (the dominant DoF changes)
        or 'stability' (straight rolling changes stability at a Hopf point of another mode).
    """

    kind: str
    dominant_dof: str
    s_start: float
    s_end: float
    v_start: float
    v_end: float
    fz_start: float
    fz_end: float
    freq_hz: tuple[float, float]
    psi_amp_deg: tuple[float, float]
    delta_amp_mm: tuple[float, float]
    beta_amp_mm: tuple[float, float]
    branch: int
    bounded_by: tuple[str, str]

    def to_dict(self) -> dict:
        """The record of ``mlg-shimmy path --json``: ``v_start``, ``v_end``, ``kind``,
        ``dominant_dof``, ``freq_hz`` ([min, max]) and the other fields."""
        return {"v_start": self.v_start, "v_end": self.v_end, "kind": self.kind,
                "dominant_dof": self.dominant_dof, "freq_hz": _json_pair(self.freq_hz),
                "fz_start": self.fz_start, "fz_end": self.fz_end, "s_start": self.s_start,
                "s_end": self.s_end, "psi_amp_deg": _json_pair(self.psi_amp_deg),
                "delta_amp_mm": _json_pair(self.delta_amp_mm),
                "beta_amp_mm": _json_pair(self.beta_amp_mm),
                "branch": self.branch, "bounded_by": list(self.bounded_by)}


def _json_num(x: float) -> float | None:
    """A float for JSON: None for nan / inf (JSON has no NaN)."""
    return float(x) if math.isfinite(x) else None


def _json_pair(a: tuple[float, float]) -> list[float | None] | None:
    """A (min, max) range for JSON, or None if it is undefined (no orbit)."""
    return [float(a[0]), float(a[1])] if all(map(math.isfinite, a)) else None


@dataclass(frozen=True)
class PathRisk:
    """Straight rolling, periodic orbits and the risk table along one path.

    Attributes
    ----------
    params : Parameters
        Parameter set.
    path : OperatingPath
        The path.
    equilibria : EquilibriumBranch
        Straight rolling continued in s.
    branches : tuple of CycleBranch
        Periodic-orbit branches in s.
    origins : tuple of str
        How each branch was started ('hopf s=...' or 'simulation s=... init=...').
    events : tuple of PathEvent
        Located bifurcation points on the path, in path order.
    intervals : tuple of RiskInterval
        The risk table, by s_start.
    notes : tuple of str
        Failures and skipped starts.
    """

    params: Parameters
    path: OperatingPath
    equilibria: EquilibriumBranch
    branches: tuple[CycleBranch, ...]
    origins: tuple[str, ...]
    events: tuple[PathEvent, ...]
    intervals: tuple[RiskInterval, ...]
    notes: tuple[str, ...] = field(default=())

    # ------------------------------------------------------------------ queries
    def intervals_of(self, kind: str) -> list[RiskInterval]:
        """The intervals of one kind."""
        return [iv for iv in self.intervals if iv.kind == kind]

    @property
    def straight_rolling_stable(self) -> bool:
        """Is straight rolling stable along the whole path?"""
        return not self.intervals_of("straight_rolling_unstable")

    @property
    def stable_shimmy_types(self) -> tuple[str, ...]:
        """Types of stable shimmy that exist somewhere on the path (with or without stable
        straight rolling)."""
        return tuple(sorted({iv.dominant_dof for iv in self.intervals
                             if iv.kind in ("stable_shimmy", "hysteresis")}))

    @property
    def shimmy_free(self) -> bool:
        """No risk at all: straight rolling stable everywhere and no stable periodic orbit."""
        return not self.intervals

    def summary(self) -> dict:
        """JSON-ready: the path, the events and the risk table."""
        return {"mu": self.params.mu, "path": {"kind": self.path.kind,
                                               "description": self.path.description,
                                               "inputs": to_jsonable(self.path.inputs),
                                               "length": self.path.length},
                "events": [e.to_dict() for e in self.events],
                "intervals": [iv.to_dict() for iv in self.intervals],
                "notes": list(self.notes)}

    def table(self) -> str:
        """The risk table as plain text (one row per interval)."""
        rows = [f"{'kind':26s} {'type':6s} {'V from':>8s} {'V to':>8s} {'Fz from':>10s} "
                f"{'Fz to':>10s} {'f [Hz]':>13s} {'psi [deg]':>13s} {'delta~ [mm]':>13s}"]
        for iv in self.intervals:
            def rng(a: tuple[float, float], fmt: str = ".2f") -> str:
                if not all(map(math.isfinite, a)):
                    return "-"
                return f"{a[0]:{fmt}}-{a[1]:{fmt}}"
            rows.append(f"{iv.kind:26s} {iv.dominant_dof or '-':6s} {iv.v_start:8.3f} "
                        f"{iv.v_end:8.3f} {iv.fz_start:10.4g} {iv.fz_end:10.4g} "
                        f"{rng(iv.freq_hz):>13s} {rng(iv.psi_amp_deg):>13s} "
                        f"{rng(iv.delta_amp_mm, '.3f'):>13s}")
        return "\n".join(rows)

    # ------------------------------------------------------------------ files
    def save(self, path: str) -> None:
        """Write to ``.npz`` atomically."""
        save_dataclass(self, path)

    @classmethod
    def load(cls, path: str) -> PathRisk:
        """Read a file written by :meth:`save`."""
        return load_dataclass(cls, path)

    def save_json(self, path: str) -> None:
        """Write :meth:`summary` as JSON (atomically)."""
        save_json(self.summary(), path)


# ============================================================================ analysis
def _eq_settings(L: float) -> ContinuationSettings:
    return ContinuationSettings(ds=min(0.5, L / 20), ds_min=1e-9 * L, ds_max=min(3.0, L / 20),
                                p_min=0.0, p_max=L, max_steps=5000)


def _cycle_settings(L: float, max_steps: int, ds: float = 0.05) -> ContinuationSettings:
    return ContinuationSettings(ds=ds, ds_min=1e-8, ds_max=min(3.0, L / 20), p_min=0.0,
                                p_max=L, max_steps=max_steps)


def _on_branch(br: CycleBranch, s: float, T: float, psi_max: float) -> bool:
    """Is the orbit (s, period T [s], max psi [deg]) on branch br?

    Period within 1 %, max psi within 3 % of itself plus 3 % of the two neighbouring orbits'
    difference (near a Hopf point the amplitude grows like a square root, which linear
    interpolation between stored orbits does not follow)."""
    par = br.param
    ipsi = br.observable_names.index("psi") if "psi" in br.observable_names else 0
    for i in range(par.size - 1):
        a, b = par[i], par[i + 1]
        if min(a, b) - 1e-9 <= s <= max(a, b) + 1e-9:
            w = 0.0 if b == a else (s - a) / (b - a)
            Ti = br.period[i] + w * (br.period[i + 1] - br.period[i])
            m0, m1 = br.maxima[i, ipsi], br.maxima[i + 1, ipsi]
            mi = m0 + w * (m1 - m0)
            tol = 0.03 * max(abs(psi_max), 0.1) + 0.5 * abs(m1 - m0)
            if abs(Ti - T) < 0.01 * T + 0.5 * abs(br.period[i + 1] - br.period[i]) \
                    and abs(mi - psi_max) < tol:
                return True
    return False


def _duplicate(new: CycleBranch, branches: Sequence[CycleBranch]) -> bool:
    """Do most of seven orbits spread along ``new`` lie on one known branch?"""
    k = np.unique(np.linspace(0, new.param.size - 1, 7).astype(int))
    psi = new.observable("psi")
    for b in branches:
        hits = sum(_on_branch(b, float(new.param[i]), float(new.period[i]), float(psi[i]))
                   for i in k)
        if hits >= max(2, (2 * k.size) // 3):
            return True
    return False


def _join(backward: CycleBranch, forward: CycleBranch) -> CycleBranch:
    """One branch from two continued from the same orbit in opposite directions."""
    nb = backward.param.size
    arrays = {}
    for name in ("param", "period", "multipliers", "trivial_error", "n_unstable", "maxima",
                 "amplitudes", "mesh", "profiles"):
        a, b = getattr(backward, name), getattr(forward, name)
        arrays[name] = np.concatenate([a[::-1], b[1:]], axis=0)
    dom = tuple(reversed(backward.dominant_dof)) + forward.dominant_dof[1:]
    sps = [dataclasses.replace(sp, index=nb - 1 - sp.index) for sp in backward.special_points]
    sps += [dataclasses.replace(sp, index=nb - 1 + sp.index) for sp in forward.special_points
            if sp.index > 0]
    sps.sort(key=lambda sp: sp.index)
    status = "failed" if "failed" in (backward.status, forward.status) else "completed"
    return dataclasses.replace(forward, dominant_dof=dom, special_points=tuple(sps),
                               status=status,
                               message=f"backward: {backward.message}; forward: "
                                       f"{forward.message}", **arrays)


def _hopf_dof(sp, params: Parameters) -> str:
    q = sp.data.get("eigenvector")
    om = sp.data.get("omega")
    if q is None or om is None:
        return ""
    part = modal_participation(1j * om, np.asarray(q), params)
    return max(part, key=part.get)


def analyze_path(params: Parameters, path: OperatingPath, *, ntst: int = 40, ncol: int = 4,
                 isolas: bool = True, isola_points: int = 8,
                 isola_starts: Sequence[dict[str, float]] = ISOLA_STARTS,
                 isola_t_end: float = 15.0, max_steps: int = 800,
                 progress: bool = False) -> PathRisk:
    """Continue straight rolling and all periodic orbits along a path; build the risk table.

    Parameters
    ----------
    params : Parameters
        Geometry and Table 1 values (mu, damping, ...).
    path : OperatingPath
        The path; see :mod:`reduced_model.operations.paths`.
    ntst, ncol : int
        Collocation mesh of the periodic orbits.
    isolas : bool
        Search for branches not born at a Hopf point on the path, by simulation.
    isola_points : int
        Points along the path (evenly spaced in s, away from its ends) where the search runs.
    isola_starts : sequence of dict
        Initial offsets of the search runs (see :data:`ISOLA_STARTS`).
    isola_t_end : float
        Duration of each search run [s] (the last 3 s are analysed).
    max_steps : int
        Step limit per branch.
    progress : bool
        Show progress bars.

    Returns
    -------
    PathRisk

    Raises
    ------
    ConvergenceError
        If straight rolling cannot be continued from the start of the path.
    """
    from ..simulate import simulate

    prob = PathProblem(path, params)
    L = path.length
    p = prob.with_values(s=0.0)
    notes: list[str] = []
    eq = continue_equilibria(prob, np.zeros(7), p, "s", settings=_eq_settings(L),
                             progress=progress)
    if eq.param[-1] < L * (1 - 1e-9):
        notes.append(f"straight rolling: {eq.message}")
    # a branch ends at a Hopf point once its orbit has shrunk below 6 % of its largest size
    # (the engine's 3 % lets a coarse step pass through the Hopf point and run back)
    cyc = CycleSettings(ntst=ntst, ncol=ncol, min_amplitude=0.06)
    settings = _cycle_settings(L, max_steps)
    branches: list[CycleBranch] = []
    origins: list[str] = []
    reached: list[float] = []
    for sp in eq.hopf_points():
        if any(abs(sp.param - r) < 1e-6 * max(1.0, L) for r in reached):
            continue
        try:
            h = locate_hopf(prob, sp.x, prob.with_values(s=sp.param), "s")
        except ConvergenceError as exc:
            notes.append(f"Hopf point at s = {sp.param:.6g}: {exc}")
            continue
        try:
            br = continue_cycles_from_hopf(prob, h, p, "s", settings=settings,
                                           cycle_settings=cyc, progress=progress)
        except (ConvergenceError, ParameterError) as exc:
            notes.append(f"branch from the Hopf point at s = {h.param:.6g}: {exc}")
            continue
        end = br.special_points[-1]
        if _duplicate(br, branches):
            # the branch of an earlier Hopf point that ended elsewhere than at this one
            notes.append(f"branch from the Hopf point at s = {h.param:.6g} repeats an "
                         "earlier branch; dropped")
            continue
        branches.append(br)
        origins.append(f"hopf s={h.param:.6g}")
        if end.type == "H":
            reached.append(end.param)
        if br.status == "failed":
            notes.append(f"branch from the Hopf point at s = {h.param:.6g}: {br.message}")
    if isolas and isola_points > 0:
        _isola_search(prob, params, path, branches, origins, notes, cyc, settings,
                      isola_points, isola_starts, isola_t_end, progress, simulate)
    events = _events(prob, eq, branches, params)
    intervals = _risk_intervals(prob, eq, branches, params)
    return PathRisk(params=params, path=path, equilibria=eq, branches=tuple(branches),
                    origins=tuple(origins), events=tuple(events), intervals=tuple(intervals),
                    notes=tuple(notes))


def _isola_search(prob: PathProblem, params: Parameters, path: OperatingPath,
                  branches: list[CycleBranch], origins: list[str], notes: list[str],
                  cyc: CycleSettings, settings: ContinuationSettings, n_points: int,
                  starts: Sequence[dict[str, float]], t_end: float, progress: bool,
                  simulate) -> None:
    L = path.length
    ss = np.linspace(0.04 * L, 0.96 * L, int(n_points))
    jobs = [(float(s), dict(init)) for s in ss for init in starts]
    if progress:
        from tqdm.auto import tqdm
        jobs = tqdm(jobs, desc="isola search", unit="run")
    t_an = max(t_end - 3.0, 0.5 * t_end)
    iset = dataclasses.replace(settings, ds=0.5)
    for s, init in jobs:
        V, Fz = prob.operating_point(s)
        try:
            run = simulate(params, V, Fz, t_end, init=init, sample_rate=2000.0)
        except (ConvergenceError, ParameterError) as exc:
            notes.append(f"isola search at s = {s:.4g} ({init}): {exc}")
            continue
        st = run.window(t_an, t_end)
        if st.shimmy_type == "none" or not st.settled:
            continue
        m = run.t >= t_an
        try:
            T, tau, X = orbit_guess_from_samples(run.t[m], run.x[m])
        except ConvergenceError:
            continue
        if any(_on_branch(b, s, T, st.psi_max_deg) for b in branches):
            continue
        q = prob.with_values(s=s)
        try:
            fwd = continue_cycles_from_orbit(prob, T, tau, X, q, "s", settings=iset,
                                             cycle_settings=cyc, direction=1)
        except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
            notes.append(f"orbit simulated at s = {s:.4g} ({init}) did not converge: {exc}")
            continue
        if any(_on_branch(b, float(fwd.param[0]), float(fwd.period[0]),
                          float(fwd.observable("psi")[0])) for b in branches):
            continue
        br = fwd
        if not fwd.special_points[-1].data.get("closed", False):
            try:
                bwd = continue_cycles_from_orbit(prob, T, tau, X, q, "s", settings=iset,
                                                 cycle_settings=cyc, direction=-1)
                br = _join(bwd, fwd)
            except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
                notes.append(f"backward half of the orbit from s = {s:.4g}: {exc}")
        if _duplicate(br, branches):
            continue
        branches.append(br)
        origins.append(f"simulation s={s:.6g} init={init}")


# ============================================================================ events
def _events(prob: PathProblem, eq: EquilibriumBranch, branches: Sequence[CycleBranch],
            params: Parameters) -> list[PathEvent]:
    out: list[PathEvent] = []
    for sp in eq.special_points:
        if sp.type not in ("H", "LP", "BP"):
            continue
        V, Fz = prob.operating_point(sp.param)
        out.append(PathEvent(type=sp.type if sp.type == "H" else f"{sp.type}(eq)",
                             s=float(sp.param), V=V, Fz=Fz,
                             freq_hz=float(sp.data.get("freq_hz", math.nan)),
                             dominant_dof=_hopf_dof(sp, params) if sp.type == "H" else "",
                             branch=-1, detail=str(sp.data.get("kind", ""))))
    for k, br in enumerate(branches):
        for sp in br.special_points:
            if sp.type not in ("LPC", "TR", "PD", "BP"):
                continue
            if sp.type == "LPC" and not _genuine_fold(br, sp):
                continue
            V, Fz = prob.operating_point(sp.param)
            i = min(sp.index, br.param.size - 1)
            out.append(PathEvent(type=sp.type, s=float(sp.param), V=V, Fz=Fz,
                                 freq_hz=1.0 / sp.period if sp.period > 0 else math.nan,
                                 dominant_dof=str(sp.data.get("dominant_dof", "")), branch=k,
                                 psi_amp_deg=float(br.observable("psi", "amp")[i])))
    out.sort(key=lambda e: (e.s, e.branch))
    return out


def _genuine_fold(br: CycleBranch, sp) -> bool:
    """Does a fold of cycles change the number of unstable multipliers (a bifurcation), or is
    it the turn of a branch that passed through a Hopf point and runs back along itself?"""
    i = sp.index
    if 0 < i < br.n_unstable.size:
        return bool(br.n_unstable[i - 1] != br.n_unstable[i])
    return True


# ============================================================================ risk table
@dataclass
class _Piece:
    """A stretch of stable orbits of one type on one branch (indices i..j, s in [lo, hi])."""

    branch: int
    i: int
    j: int
    lo: float
    hi: float
    dof: str
    bound_lo: str
    bound_hi: str


def _stable_pieces(br: CycleBranch, k: int, L: float,
                   hopf_s: Sequence[float] = ()) -> list[_Piece]:
    """Stretches of stable orbits of one type on branch br (number k); ``hopf_s`` are the Hopf
    points of straight rolling on the path, where a branch that turns back ends."""
    st = br.stable
    M = st.size
    by_index: dict[int, list] = {}
    for sp in br.special_points:
        if sp.type in _BOUND_TYPES:
            by_index.setdefault(sp.index, []).append(sp)
    out: list[_Piece] = []
    i = 0
    while i < M:
        if not st[i]:
            i += 1
            continue
        j = i
        while j + 1 < M and st[j + 1]:
            j += 1
        # edges of the run at located special points, else midway / the branch end
        lo_sp = by_index.get(i, [])
        if lo_sp:
            a, ta = lo_sp[0].param, lo_sp[0].type
        elif i == 0:
            a, ta = float(br.param[0]), "end"
        else:
            a, ta = 0.5 * float(br.param[i - 1] + br.param[i]), "stability"
        hi_sp = by_index.get(j + 1, []) or (by_index.get(j, []) if j == M - 1 else [])
        if hi_sp:
            b, tb = hi_sp[0].param, hi_sp[0].type
        elif j == M - 1:
            b, tb = float(br.param[-1]), "end"
        else:
            b, tb = 0.5 * float(br.param[j] + br.param[j + 1]), "stability"
        # split at changes of the dominant DoF, and where the branch turns back inside a
        # stable run (a fold with stable orbits on both sides is no bifurcation: the branch
        # has passed through a Hopf point and runs back along itself)
        start, s_a, t_a = i, a, ta
        direction = 0.0
        for m in range(i, j):
            step = float(br.param[m + 1] - br.param[m])
            if direction and step * direction < 0:
                lpc = [sp for sp in by_index.get(m + 1, []) + by_index.get(m, [])
                       if sp.type == "LPC"]
                s_t = lpc[0].param if lpc else float(br.param[m])
                t_t = "turn"
                near = [h for h in hopf_s if abs(h - s_t) < 0.01 * max(L, 1.0)]
                if near:
                    s_t, t_t = min(near, key=lambda h: abs(h - s_t)), "H"
                out.append(_mk_piece(k, start, m, s_a, s_t, br.dominant_dof[m], t_a, t_t))
                start, s_a, t_a = m, s_t, t_t
            if step != 0.0:
                direction = step
            if br.dominant_dof[m + 1] != br.dominant_dof[m]:
                s_mid = 0.5 * float(br.param[m] + br.param[m + 1])
                out.append(_mk_piece(k, start, m, s_a, s_mid, br.dominant_dof[m], t_a, "type"))
                start, s_a, t_a = m + 1, s_mid, "type"
        out.append(_mk_piece(k, start, j, s_a, b, br.dominant_dof[start], t_a, tb))
        i = j + 1
    # the window ends are path ends
    fixed = []
    for pc in out:
        # a branch may step a little past an end of the path before landing on it
        if pc.lo < 0.0:
            pc.lo, pc.bound_lo = 0.0, "path"
        if pc.hi > L:
            pc.hi, pc.bound_hi = L, "path"
        if pc.bound_lo == "end" and min(abs(pc.lo), abs(pc.lo - L)) < 1e-7 * max(L, 1.0):
            pc.bound_lo = "path"
        if pc.bound_hi == "end" and min(abs(pc.hi), abs(pc.hi - L)) < 1e-7 * max(L, 1.0):
            pc.bound_hi = "path"
        if pc.hi - pc.lo > 1e-9 * max(L, 1.0):
            fixed.append(pc)
    return fixed


def _mk_piece(k: int, i: int, j: int, a: float, b: float, dof: str, ta: str, tb: str) -> _Piece:
    if a <= b:
        return _Piece(k, i, j, a, b, dof, ta, tb)
    return _Piece(k, i, j, b, a, dof, tb, ta)


def _straight_runs(eq: EquilibriumBranch, L: float) -> list[tuple[float, float, str, str, int]]:
    """Sub-runs of unstable straight rolling: (lo, hi, bound_lo, bound_hi, index of a point
    inside), split where the number of unstable eigenvalues changes."""
    nun = eq.n_unstable
    M = nun.size
    hs = {}
    for sp in eq.special_points:
        if sp.type in ("H", "LP", "BP"):
            hs.setdefault(sp.index, []).append(sp)
    out = []
    i = 0
    while i < M:
        if nun[i] == 0:
            i += 1
            continue
        j = i
        while j + 1 < M and nun[j + 1] == nun[i]:
            j += 1
        if i == 0:
            a, ta = float(eq.param[0]), "path"
        elif hs.get(i):
            a, ta = hs[i][0].param, hs[i][0].type
        else:
            a, ta = 0.5 * float(eq.param[i - 1] + eq.param[i]), "stability"
        if j == M - 1:
            b, tb = float(eq.param[-1]), "path"
        elif hs.get(j + 1):
            b, tb = hs[j + 1][0].param, hs[j + 1][0].type
        else:
            b, tb = 0.5 * float(eq.param[j] + eq.param[j + 1]), "stability"
        if b - a > 1e-9 * max(L, 1.0):
            out.append((a, b, ta, tb, (i + j) // 2))
        i = j + 1
    return out


def _merge_runs(prob: PathProblem, eq: EquilibriumBranch, runs: list, params: Parameters
                ) -> list[tuple[float, float, str, str, str, tuple[float, float]]]:
    """Join adjacent unstable sub-runs whose fastest-growing mode has the same DoF:
    (lo, hi, bound_lo, bound_hi, dof, frequency range)."""
    out: list = []
    for a, b, ta, tb, k in runs:
        dof, fr = _eigen_info(prob, eq, k, a, b, params)
        if out and abs(out[-1][1] - a) < 1e-9 * max(1.0, abs(a)) and out[-1][4] == dof:
            a0, _, ta0, _, _, fr0 = out[-1]
            out[-1] = (a0, b, ta0, tb, dof, _range([*fr0, *fr]))
        else:
            out.append((a, b, ta, tb, dof, fr))
    return out


def _nan2() -> tuple[float, float]:
    return (math.nan, math.nan)


def _range(v: Sequence[float]) -> tuple[float, float]:
    v = [x for x in v if math.isfinite(x)]
    return (float(min(v)), float(max(v))) if v else _nan2()


def _piece_values(br: CycleBranch, pc: _Piece, lo: float, hi: float) -> dict:
    """Frequency and amplitude ranges of the orbits of a piece with s in [lo, hi]."""
    i0, j0 = max(pc.i - 1, 0), min(pc.j + 1, br.param.size - 1)
    idx = np.arange(i0, j0 + 1)
    s = br.param[idx]
    order = np.argsort(s)
    s = s[order]
    idx = idx[order]
    vals = {"freq": 1.0 / br.period[idx], "psi": br.observable("psi", "amp")[idx],
            "delta": br.observable("delta", "amp")[idx],
            "beta": br.observable("beta", "amp")[idx]}
    inside = (s >= lo - 1e-12) & (s <= hi + 1e-12)
    # an end at a Hopf point: the orbit shrinks to zero amplitude at the Hopf frequency
    hopf_ends = [sp for sp in br.special_points if sp.type == "H" and sp.period > 0
                 and min(abs(sp.param - lo), abs(sp.param - hi)) < 1e-9 * max(1.0, abs(hi))]
    out = {}
    for key, v in vals.items():
        pts = list(v[inside]) + [float(np.interp(lo, s, v)), float(np.interp(hi, s, v))]
        for sp in hopf_ends:
            pts.append(1.0 / sp.period if key == "freq" else 0.0)
        out[key] = _range(pts)
    return out


def _eigen_info(prob: PathProblem, eq: EquilibriumBranch, k: int, lo: float, hi: float,
                params: Parameters) -> tuple[str, tuple[float, float]]:
    """Dominant DoF of the fastest-growing mode at eq point k, and the frequency range of the
    unstable complex eigenvalues over the eq points in [lo, hi] [Hz]."""
    x = eq.x[k]
    p = eq.p.copy()
    p[0] = eq.param[k]
    J = prob.fx(x[None, :], p)[0]
    ev, W = np.linalg.eig(J)
    m = int(np.argmax(ev.real))
    part = modal_participation(ev[m], W[:, m], params)
    dof = max(part, key=part.get)
    sel = (eq.param >= lo - 1e-12) & (eq.param <= hi + 1e-12)
    freqs = []
    for evs in eq.eigenvalues[sel]:
        u = evs[(evs.real > 0) & (evs.imag > 1e-9)]
        freqs.extend(np.abs(u.imag) / (2 * math.pi))
    # at the Hopf ends the critical pair has its located frequency
    for sp in eq.special_points:
        if sp.type == "H" and lo - 1e-9 <= sp.param <= hi + 1e-9 and "freq_hz" in sp.data:
            freqs.append(float(sp.data["freq_hz"]))
    return dof, _range(freqs)


def _risk_intervals(prob: PathProblem, eq: EquilibriumBranch,
                    branches: Sequence[CycleBranch], params: Parameters) -> list[RiskInterval]:
    L = prob.path.length
    tol = 1e-9 * max(L, 1.0)
    runs = _straight_runs(eq, L)
    hopf_s = [sp.param for sp in eq.special_points if sp.type == "H"]
    pieces = [pc for k, br in enumerate(branches) for pc in _stable_pieces(br, k, L, hopf_s)]

    def unstable_at(s: float) -> bool:
        return any(a - tol <= s <= b + tol for a, b, *_ in runs)

    def row(kind: str, dof: str, lo: float, hi: float, vals: dict, branch: int,
            bounds: tuple[str, str]) -> RiskInterval:
        V0, F0 = prob.operating_point(lo)
        V1, F1 = prob.operating_point(hi)
        return RiskInterval(kind=kind, dominant_dof=dof, s_start=float(lo), s_end=float(hi),
                            v_start=V0, v_end=V1, fz_start=F0, fz_end=F1,
                            freq_hz=vals.get("freq", _nan2()),
                            psi_amp_deg=vals.get("psi", _nan2()),
                            delta_amp_mm=vals.get("delta", _nan2()),
                            beta_amp_mm=vals.get("beta", _nan2()), branch=branch,
                            bounded_by=bounds)

    out: list[RiskInterval] = []
    # 1. straight rolling unstable
    for a, b, ta, tb, dof, fr in _merge_runs(prob, eq, runs, params):
        out.append(row("straight_rolling_unstable", dof, a, b, {"freq": fr}, -1, (ta, tb)))
    # 2. stable orbits, split where straight rolling changes stability
    cuts = sorted({x for a, b, *_ in runs for x in (a, b)})
    for pc in pieces:
        inner = [c for c in cuts if pc.lo + tol < c < pc.hi - tol]
        edges = [pc.lo] + inner + [pc.hi]
        for m, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
            kind = "stable_shimmy" if unstable_at(0.5 * (a + b)) else "hysteresis"
            ba = pc.bound_lo if m == 0 else "stability"
            bb = pc.bound_hi if m == len(edges) - 2 else "stability"
            vals = _piece_values(branches[pc.branch], pc, a, b)
            out.append(row(kind, pc.dof, a, b, vals, pc.branch, (ba, bb)))
    # 3. unstable straight rolling with no stable orbit
    for a, b, ta, tb, _ in runs:
        covered = sorted((max(pc.lo, a), min(pc.hi, b)) for pc in pieces
                         if pc.hi > a + tol and pc.lo < b - tol)
        x = a
        bound = ta
        for c0, c1 in covered:
            if c0 > x + tol:
                out.append(row("no_stable_orbit", "", x, c0, {}, -1, (bound, "orbit")))
            if c1 > x:
                x, bound = c1, "orbit"
        if b > x + tol:
            out.append(row("no_stable_orbit", "", x, b, {}, -1, (bound, tb)))
    out = _merge_rows(out, tol)
    out.sort(key=lambda r: (round(r.s_start / max(L, 1.0), 9), RISK_KINDS.index(r.kind)))
    return out


def _merge_rows(rows: list[RiskInterval], tol: float) -> list[RiskInterval]:
    """Merge overlapping or touching rows of the same kind, type and branch (a closed branch
    passes its stable part twice; the two stable parts of an S-shaped branch overlap)."""
    out: list[RiskInterval] = []
    for r in sorted(rows, key=lambda r: r.s_start):
        for k, o in enumerate(out):
            if (o.kind, o.dominant_dof, o.branch) != (r.kind, r.dominant_dof, r.branch) \
                    or (r.branch < 0 and r.kind != "no_stable_orbit"):
                continue
            if r.s_start <= o.s_end + tol and r.s_end >= o.s_start - tol:
                first = o if o.s_start <= r.s_start else r
                last = o if o.s_end >= r.s_end else r

                def union(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
                    return _range([*a, *b])

                out[k] = dataclasses.replace(
                    o, s_start=first.s_start, v_start=first.v_start, fz_start=first.fz_start,
                    s_end=last.s_end, v_end=last.v_end, fz_end=last.fz_end,
                    freq_hz=union(o.freq_hz, r.freq_hz),
                    psi_amp_deg=union(o.psi_amp_deg, r.psi_amp_deg),
                    delta_amp_mm=union(o.delta_amp_mm, r.delta_amp_mm),
                    beta_amp_mm=union(o.beta_amp_mm, r.beta_amp_mm),
                    bounded_by=(first.bounded_by[0], last.bounded_by[1]))
                break
        else:
            out.append(r)
    return out


# ============================================================================ curves crossed
@dataclass(frozen=True)
class PlaneCurve:
    """A bifurcation curve in the (V, Fz) plane through a point where the path crosses it.

    Attributes
    ----------
    type : str
        'H', 'LPC' or 'NS'.
    V, Fz : ndarray
        The curve [m/s], [N].
    freq_hz : ndarray
        Frequency along it [Hz] (Hopf: of the critical pair; LPC/NS: 1 / period).
    dominant_dof : str
        Type at the crossing.
    message : str
        How its halves ended.
    """

    type: str
    V: np.ndarray
    Fz: np.ndarray
    freq_hz: np.ndarray
    dominant_dof: str
    message: str


@dataclass(frozen=True)
class CrossingCurves:
    """The (V, Fz) curves through the bifurcation points of a path (for the path plot)."""

    window: tuple[float, float, float, float]
    curves: tuple[PlaneCurve, ...]
    notes: tuple[str, ...] = ()

    def save(self, path: str) -> None:
        """Write to ``.npz`` atomically."""
        save_dataclass(self, path)

    @classmethod
    def load(cls, path: str) -> CrossingCurves:
        """Read a file written by :meth:`save`."""
        return load_dataclass(cls, path)


def _near_plane(curves: Sequence[PlaneCurve], kind: str, V: float, Fz: float,
                sv: float, sf: float) -> bool:
    for c in curves:
        if c.type != kind or c.V.size < 2:
            continue
        P = np.column_stack([c.V / sv, c.Fz / sf])
        q = np.array([V / sv, Fz / sf])
        A, B = P[:-1], P[1:]
        AB = B - A
        w = np.clip(np.einsum("ij,ij->i", q - A, AB)
                    / np.maximum(np.einsum("ij,ij->i", AB, AB), 1e-300), 0.0, 1.0)
        if float(np.min(np.linalg.norm(A + w[:, None] * AB - q, axis=1))) < 4e-3:
            return True
    return False


def crossing_curves(risk: PathRisk, window: tuple[float, float, float, float] | None = None,
                    *, cycles: bool = True, progress: bool = False) -> CrossingCurves:
    """Continue, in the (V, Fz) plane, the Hopf curve through every Hopf point of the path and
    (if ``cycles``) the fold and torus curves through its LPC and TR points.

    Parameters
    ----------
    risk : PathRisk
        A path analysis.
    window : (v_min, v_max, fz_min, fz_max), optional
        Where to follow the curves [m/s, m/s, N, N] (default: 0.05 m/s to 1.3 times the
        largest V of the path, 0 to 1.3 times its largest Fz).
    cycles : bool
        Also follow LPC and NS curves (slower).
    progress : bool
        Show progress bars.
    """
    from ..continuation.codim2 import Window, continue_hopf_curve
    from ..continuation.cycle_curves import StartOrbit, continue_lpc_curve, continue_ns_curve
    from ..problem import MLGProblem

    path = risk.path
    if window is None:
        window = (0.05, 1.3 * path.v_range[1], 0.0, 1.3 * max(path.fz_range[1], 1e4))
    win = Window(*window)
    sv, sf = win.scales
    mlg = MLGProblem(risk.params)
    out: list[PlaneCurve] = []
    notes: list[str] = []

    def both(fn, *args) -> list:
        halves = []
        for d in (-1, 1):
            try:
                halves.append(fn(*args, direction=d, progress=progress))
            except (ConvergenceError, ParameterError, np.linalg.LinAlgError,
                    RuntimeError) as exc:
                notes.append(f"curve from {args[1] if len(args) > 1 else ''}: {exc}")
        return halves

    for e in risk.events:
        if e.type != "H" or _near_plane(out, "H", e.V, e.Fz, sv, sf):
            continue
        sp = min((q for q in risk.equilibria.special_points if q.type == "H"),
                 key=lambda q: abs(q.param - e.s))
        p = mlg.with_values(V=e.V, Fz=e.Fz)
        hp = None
        for name in ("V", "Fz"):
            try:
                hp = locate_hopf(mlg, sp.x, p, name)
                first = name
                break
            except ConvergenceError:
                continue
        if hp is None:
            notes.append(f"Hopf point at (V, Fz) = ({e.V:.5g}, {e.Fz:.5g}) not located")
            continue
        pair = ("V", "Fz") if first == "V" else ("Fz", "V")
        w = win if first == "V" else Window(window[2], window[3], window[0], window[1])
        halves = both(continue_hopf_curve, mlg, hp, mlg.with_values(V=e.V, Fz=e.Fz), pair, w)
        if not halves:
            continue
        a = np.concatenate([halves[0].a[::-1]] + [h.a for h in halves[1:]])
        b = np.concatenate([halves[0].b[::-1]] + [h.b for h in halves[1:]])
        f = np.concatenate([halves[0].freq_hz[::-1]] + [h.freq_hz for h in halves[1:]])
        V, Fz = (a, b) if first == "V" else (b, a)
        out.append(PlaneCurve(type="H", V=V, Fz=Fz, freq_hz=f, dominant_dof=e.dominant_dof,
                              message="; ".join(h.message for h in halves)))
    if cycles:
        for e in risk.events:
            if e.type not in ("LPC", "TR") or e.branch < 0:
                continue
            kind = "LPC" if e.type == "LPC" else "NS"
            if _near_plane(out, kind, e.V, e.Fz, sv, sf):
                continue
            br = risk.branches[e.branch]
            cand = [q for q in br.special_points if q.type == e.type and "profile" in q.data]
            if not cand:
                continue
            sp = min(cand, key=lambda q: abs(q.param - e.s))
            start = StartOrbit(tau=np.asarray(sp.data["mesh"]), ncol=br.ncol,
                               profile=np.asarray(sp.data["profile"]), period=sp.period,
                               a=e.V, theta=float(sp.data.get("torus_angle", math.nan)))
            fn = continue_lpc_curve if kind == "LPC" else continue_ns_curve
            halves = [h for h in both(fn, mlg, start, mlg.with_values(V=e.V, Fz=e.Fz),
                                      ("V", "Fz"), win) if h.a.size]
            if not halves:
                continue
            V = np.concatenate([halves[0].a[::-1]] + [h.a for h in halves[1:]])
            Fz = np.concatenate([halves[0].b[::-1]] + [h.b for h in halves[1:]])
            T = np.concatenate([halves[0].period[::-1]] + [h.period for h in halves[1:]])
            out.append(PlaneCurve(type=kind, V=V, Fz=Fz, freq_hz=1.0 / T,
                                  dominant_dof=e.dominant_dof,
                                  message="; ".join(h.message for h in halves)))
    return CrossingCurves(window=tuple(float(x) for x in window), curves=tuple(out),
                          notes=tuple(notes))


#: Status of a point of the path, from the risk table (see :func:`status_along`).
STATUSES = ("safe", "hysteresis", "shimmy", "no_stable_orbit")


def status_along(risk: PathRisk, s: Sequence[float] | np.ndarray) -> np.ndarray:
    """What can happen at arc lengths s [m/s]: 'safe' (straight rolling stable, no stable
    orbit), 'hysteresis' (stable shimmy coexists with stable straight rolling), 'shimmy'
    (straight rolling unstable, stable shimmy) or 'no_stable_orbit' (straight rolling
    unstable, no stable periodic orbit)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    out = np.full(s.size, "safe", dtype=object)
    tol = 1e-9 * max(risk.path.length, 1.0)

    def covered(kind: str) -> np.ndarray:
        m = np.zeros(s.size, bool)
        for iv in risk.intervals_of(kind):
            m |= (s >= iv.s_start - tol) & (s <= iv.s_end + tol)
        return m

    out[covered("hysteresis")] = "hysteresis"
    uns = covered("straight_rolling_unstable")
    out[uns] = "no_stable_orbit"
    out[uns & covered("stable_shimmy")] = "shimmy"
    return out.astype(str)
