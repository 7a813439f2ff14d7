"""All periodic-orbit branches of the gear along one parameter: from every Hopf point, and
from orbits found by time simulation (isolas).

This is the one home of the steps that every one-parameter analysis of the gear needs - the
bifurcation diagram in V (:mod:`analyses.bifurcation`), the risk along an operating path
(:mod:`analyses.operations.risk`) and the damper study:

* :func:`periodic_branches` - a cycle branch from every Hopf point of an equilibrium branch
  (a Hopf point that an earlier branch ended at is not started again), then, optionally, the
  orbit search by simulation;
* :func:`on_branch` / :func:`repeats` - whether an orbit, or most of a branch, lies on a known
  branch (the de-duplication of orbits);
* :class:`OrbitSearch` - where and how the simulations run; a run is used only once it has
  settled (:func:`probe_settled`, continued up to ``max_t_end`` if not), and an orbit that is
  on no known branch and cannot be corrected is an :class:`UnresolvedProbe` of the result (it
  does not change the status, which covers the branches from Hopf points).

Tolerances (each stated once, here)
-----------------------------------
* :data:`ORBIT_PERIOD_TOL` - an orbit lies on a branch if its period is within 1 % of the
  branch's (interpolated) period, plus half the period change between the two neighbouring
  stored orbits,
* :data:`ORBIT_PSI_TOL` - and its maximum of psi within 3 % of itself (at least 0.1 deg), plus
  half the change of that maximum between the neighbours (near a Hopf point the amplitude grows
  like a square root, which linear interpolation between stored orbits does not follow);
* :data:`HOPF_REACHED_TOL` - a Hopf point is the end of an earlier branch if their parameter
  values agree to 1e-6 relative (both are solutions of the same defining system).

An interruption (Ctrl-C, in Python or compiled code) stops the whole search: the result keeps
the branches finished so far and has status ``interrupted``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from continuation import (
    ContinuationSettings,
    CycleBranch,
    HopfPoint,
    OrbitGuess,
    Status,
    concatenate,
    continuation,
    interrupt,
)
from continuation.interrupt import is_interrupt
from continuation.settings import worst_status
from reduced_model.errors import ConvergenceError, ParameterError

__all__ = ["ORBIT_PERIOD_TOL", "ORBIT_PSI_TOL", "HOPF_REACHED_TOL", "OrbitSearch", "OpenEnd",
           "PeriodicBranches", "UnresolvedProbe", "periodic_branches", "on_branch", "repeats",
           "probe_settled"]

ORBIT_PERIOD_TOL = 0.01
ORBIT_PSI_TOL = 0.03
HOPF_REACHED_TOL = 1e-6


def _psi_column(br: CycleBranch) -> int:
    return br.observable_names.index("psi") if "psi" in br.observable_names else 0


def on_branch(br: CycleBranch, value: float, period: float, psi_max: float) -> bool:
    """Does the orbit (parameter ``value``, ``period`` [s], max psi [deg]) lie on ``br``?

    See the module docstring for the tolerances.
    """
    par = br.param
    ipsi = _psi_column(br)
    for i in range(par.size - 1):
        a, b = par[i], par[i + 1]
        if min(a, b) - 1e-9 <= value <= max(a, b) + 1e-9:
            w = 0.0 if b == a else (value - a) / (b - a)
            Ti = br.period[i] + w * (br.period[i + 1] - br.period[i])
            m0, m1 = br.maxima[i, ipsi], br.maxima[i + 1, ipsi]
            mi = m0 + w * (m1 - m0)
            tol = ORBIT_PSI_TOL * max(abs(psi_max), 0.1) + 0.5 * abs(m1 - m0)
            if abs(Ti - period) < ORBIT_PERIOD_TOL * period + 0.5 * abs(
                    br.period[i + 1] - br.period[i]) and abs(mi - psi_max) < tol:
                return True
    return False


def repeats(new: CycleBranch, branches: Sequence[CycleBranch]) -> bool:
    """Do most (2/3, at least 2) of seven orbits spread along ``new`` lie on one known
    branch?"""
    k = np.unique(np.linspace(0, new.param.size - 1, 7).astype(int))
    psi = new.maxima[:, _psi_column(new)]
    for b in branches:
        hits = sum(on_branch(b, float(new.param[i]), float(new.period[i]), float(psi[i]))
                   for i in k)
        if hits >= max(2, (2 * k.size) // 3):
            return True
    return False


@dataclass(frozen=True)
class OrbitSearch:
    """Where the orbit search by simulation runs.

    Attributes
    ----------
    values : sequence of float
        Values of the continuation parameter at which to simulate.
    starts : sequence of dict
        Initial offsets from straight rolling (deg, see ``reduced_model.simulate``).
    simulate_at : callable
        ``simulate_at(value, init) -> SimulationResult``: a run of ``t_end`` seconds at that
        parameter value.
    t_end : float
        Duration of each first run [s].
    extend_at : callable, optional
        ``extend_at(value, x0, duration) -> SimulationResult``: a run of ``duration`` seconds
        from the state ``x0`` (7,). A run that has not settled (:func:`probe_settled`) is
        continued with it, doubling the simulated time, up to ``max_t_end``. Without it an
        unsettled run is recorded as unresolved.
    max_t_end : float
        Largest simulated time of one probe [s] (default 240).
    """

    values: Sequence[float]
    starts: Sequence[dict[str, float]]
    simulate_at: Callable
    t_end: float = 15.0
    extend_at: Callable | None = None
    max_t_end: float = 240.0


@dataclass(frozen=True)
class UnresolvedProbe:
    """An orbit found by simulation that was neither on a known branch nor continued.

    Attributes
    ----------
    value : float
        Parameter value of the simulation (V [m/s] for a diagram in V).
    start : str
        The initial offsets of the run, e.g. ``"psi=10"``.
    dominant_dof : str
        The shimmy type, 'psi', 'delta' or 'beta': the DoF with the largest energy share over
        the last window (``shimmy_type`` before: still read from old files, and a read-only
        alias for one release).
    amplitude : float
        Maximum of that DoF's signal over the last window (psi [deg], delta~/beta~ [mm]).
    unit : str
        Unit of ``amplitude``.
    period : float
        Period of the motion over the last window [s] (1 / dominant frequency).
    settled : bool
        Whether the run had settled (then it is a stable orbit of the flow).
    t_simulated : float
        Simulated time of the run [s].
    why : str
        Why it was not continued.
    """

    value: float
    start: str
    dominant_dof: str
    amplitude: float
    unit: str
    period: float
    settled: bool
    t_simulated: float
    why: str

    _renamed_fields: ClassVar[dict[str, str]] = {"shimmy_type": "dominant_dof"}

    @property
    def shimmy_type(self) -> str:
        """Deprecated alias of :attr:`dominant_dof` (one release)."""
        return self.dominant_dof

    def describe(self, describe: Callable[[float], str] = lambda v: f"{v:.6g}") -> str:
        """One sentence: what the probe leaves open."""
        what = ("a stable orbit" if self.settled else
                f"a motion that had not settled after {self.t_simulated:g} s")
        return (f"{what} of {self.amplitude:.3g} {self.unit} ({self.dominant_dof}, period "
                f"{self.period:.5g} s) near {describe(self.value)}, simulated from "
                f"{self.start}, was not continued: {self.why}")


@dataclass(frozen=True)
class PeriodicBranches:
    """The periodic-orbit branches found, how each was started, notes, and the status."""

    branches: tuple[CycleBranch, ...]
    origins: tuple[str, ...]
    notes: tuple[str, ...] = ()
    status: Status = Status.COMPLETED
    message: str = ""
    unresolved: tuple[UnresolvedProbe, ...] = ()
    open_ends: tuple[OpenEnd, ...] = ()


#: A cycle branch whose corrector failed is recomputed once on a mesh this many times finer
#: (up to :data:`REFINE_MAX_NTST` intervals) with the same largest step: on the coarse meshes
#: of the diagrams' slices (NTST = 20) an orbit can outgrow its mesh between two adaptations
#: (mu = 20 deg, Fz = 781 kN: the corrector fails at V = 172.7 m/s on NTST = 20, not on 30 or
#: 40). The mesh is what fails there, not the step (the step control already shortens steps
#: the corrector cannot take), and keeping the step keeps the retry's special points those of
#: a run on the finer mesh from the start (``tests/test_continuation.py``).
REFINE_FACTOR = 2
REFINE_MAX_NTST = 80


@dataclass(frozen=True)
class OpenEnd:
    """A branch from a Hopf point whose corrector failed inside the window, also on the finer
    retry: it keeps its points and special points up to there; beyond that orbit the branch
    is not known.

    Attributes
    ----------
    origin : float
        Parameter value of the Hopf point the branch started at (V [m/s] in a diagram in V).
    value : float
        Parameter value of the last orbit computed.
    period : float
        Period of that orbit [s].
    n_special : int
        Special points found on the branch (the Hopf point and the end not counted).
    why : str
        How the continuation ended (the corrector's message, on the finest mesh tried).
    """

    origin: float
    value: float
    period: float
    n_special: int
    why: str

    def describe(self, describe: Callable[[float], str] = lambda v: f"{v:.6g}") -> str:
        """One sentence: what the open end leaves open."""
        return (f"the branch from the Hopf point at {describe(self.origin)} ends at "
                f"{describe(self.value)} (period {self.period:.5g} s, after "
                f"{self.n_special} special point(s)): {self.why}; it is not followed beyond")


def _reach(br) -> float:
    """How far a branch ran: the length of its path in the parameter."""
    return float(np.sum(np.abs(np.diff(np.asarray(br.param, float))))) if br.param.size else 0.0


def _refined_if_failed(br, h, st: ContinuationSettings, notes: list[str], describe,
                       progress: bool):
    """``br`` (computed with settings ``st``), or the branch from the same Hopf point on a
    finer mesh if ``br`` failed: the finer one if it does not fail, or if
    it fails too but runs further (the note says so)."""
    if br.status is not Status.FAILED:
        return br
    ntst = int(st.ntst if st.ntst is not None else br.settings.ntst)
    if REFINE_FACTOR * ntst > REFINE_MAX_NTST:
        return br
    finer_st = st.replace(ntst=REFINE_FACTOR * ntst)
    finer = continuation(h, settings=finer_st, progress=progress)
    if finer.status is Status.INTERRUPTED:
        return finer
    if finer.status is Status.FAILED and _reach(finer) <= _reach(br):
        return br
    notes.append(f"branch from the Hopf point at {describe(h.param)}: on NTST = {ntst} "
                 f"{br.message}; recomputed on NTST = {REFINE_FACTOR * ntst}")
    return finer


def _open_end(br, h) -> OpenEnd | None:
    """The :class:`OpenEnd` of a failed branch that computed at least one orbit past its
    Hopf point, else None (a branch that could not leave its Hopf point is a failure)."""
    if br.status is not Status.FAILED or br.param.size < 3:
        return None
    n_sp = sum(s.type not in ("EP",) for s in br.special_points) - 1
    return OpenEnd(origin=float(h.param), value=float(br.param[-1]),
                   period=float(br.period[-1]), n_special=max(n_sp, 0), why=br.message)


def periodic_branches(hopf_points: Sequence[HopfPoint], *, settings: ContinuationSettings,
                      settings_for: Callable[[HopfPoint], ContinuationSettings] | None = None,
                      search: OrbitSearch | None = None, problem=None, p=None,
                      param: str | None = None, drop_repeats: bool = False,
                      describe: Callable[[float], str] = lambda v: f"{v:.6g}",
                      progress: bool = False, open_ends: bool = False) -> PeriodicBranches:
    """Every cycle branch from ``hopf_points``, then (with ``search``) from simulated orbits.

    Parameters
    ----------
    hopf_points : sequence of HopfPoint
        Located Hopf points (bound to their problem), in branch order.
    settings : ContinuationSettings
        Settings of the cycle branches (and of the search's branches, with ds = 0.5).
    settings_for : callable, optional
        Settings for the branch of one Hopf point (default: ``settings``).
    search : OrbitSearch, optional
        The orbit search by simulation; needs ``problem``, ``p`` and ``param``.
    problem, p, param
        The problem, parameter vector and continuation parameter of the search.
    drop_repeats : bool
        Drop branches that mostly repeat an earlier one (:func:`repeats`).
    describe : callable
        ``value -> text`` for notes and origins (e.g. 'V=12.3').
    progress : bool
        Progress bars.
    open_ends : bool
        A branch from a Hopf point whose corrector fails inside the window, on the finer
        retry too (:func:`_refined_if_failed`), after at least two orbits: kept with its
        points and recorded as an :class:`OpenEnd` of the result instead of making the result
        ``failed`` (the open end is named; it does not change the status). Without it such a
        branch makes the result ``failed``.
    """
    branches: list[CycleBranch] = []
    origins: list[str] = []
    notes: list[str] = []
    statuses: list[Status] = []
    unresolved: list[UnresolvedProbe] = []
    ends: list[OpenEnd] = []
    reached: list[float] = []
    try:
        for h in hopf_points:
            interrupt.check()
            if any(abs(h.param - r) < HOPF_REACHED_TOL * max(1.0, abs(r)) for r in reached):
                continue
            if not h.located:
                notes.append(f"Hopf point at {describe(h.param)} was not located; no branch "
                             "started there")
                continue
            st = settings_for(h) if settings_for is not None else settings
            try:
                br = continuation(h, settings=st, progress=progress)
                br = _refined_if_failed(br, h, st, notes, describe, progress)
            except (ConvergenceError, ParameterError) as exc:
                notes.append(f"branch from the Hopf point at {describe(h.param)}: {exc}")
                continue
            end = br.special_points[-1]
            if br.status is Status.INTERRUPTED:
                branches.append(br)
                origins.append(f"hopf {describe(h.param)}")
                return _done(branches, origins, notes, [Status.INTERRUPTED], br.message,
                             open_ends=ends)
            if drop_repeats and repeats(br, branches):
                notes.append(f"branch from the Hopf point at {describe(h.param)} repeats an "
                             "earlier branch; dropped")
                continue
            branches.append(br)
            origins.append(f"hopf {describe(h.param)}")
            oe = _open_end(br, h) if open_ends else None
            if oe is not None:
                ends.append(oe)
                notes.append(f"open end: {oe.describe(describe)}")
            else:
                statuses.append(br.status)
            if end.type == "H":
                reached.append(end.param)
            if br.status is not Status.COMPLETED and oe is None:
                notes.append(f"branch from the Hopf point at {describe(h.param)}: "
                             f"{br.message}")
        if search is not None:
            status = _search(search, problem, p, param, settings, branches, origins, notes,
                             unresolved, drop_repeats, describe, progress)
            if status is Status.INTERRUPTED:
                return _done(branches, origins, notes, [Status.INTERRUPTED],
                             "interrupted by the user during the orbit search", unresolved,
                             ends)
    except (KeyboardInterrupt, SystemError) as exc:
        if not is_interrupt(exc):
            raise
        interrupt.note_interrupt()
        return _done(branches, origins, notes, [Status.INTERRUPTED], "interrupted by the user",
                     unresolved, ends)
    return _done(branches, origins, notes, statuses, "", unresolved, ends)


def _done(branches, origins, notes, statuses, message: str,
          unresolved: Sequence[UnresolvedProbe] = (),
          open_ends: Sequence[OpenEnd] = ()) -> PeriodicBranches:
    status = worst_status(statuses)
    if not message:
        message = ((f"{len(open_ends)} branch(es) from Hopf points end inside the window "
                    "(open ends); every other branch ended at its end point" if open_ends else
                    "every branch ended at its end point") if status is Status.COMPLETED else
                   "; ".join(n for n in notes if n.startswith("branch from"))
                   or str(status))
    return PeriodicBranches(branches=tuple(branches), origins=tuple(origins),
                            notes=tuple(notes), status=status, message=message,
                            unresolved=tuple(unresolved), open_ends=tuple(open_ends))


#: A probe is settled when, over each of the last two windows of :data:`SETTLE_PERIODS`
#: periods (at least 3 s), the summed amplitude of psi, delta~ and beta~ changes by less than
#: :data:`SETTLE_AMPLITUDE_TOL` (relative) from its first to its second half, the two windows'
#: amplitudes and dominant frequencies agree to that tolerance and :data:`SETTLE_FREQ_TOL`,
#: and every DoF with more than :data:`SETTLE_SHARE` of the energy oscillates at a harmonic of
#: the dominant DoF's frequency (a beating of two frequencies is not a periodic orbit).
SETTLE_PERIODS = 30
SETTLE_AMPLITUDE_TOL = 2e-3
SETTLE_FREQ_TOL = 2e-3
SETTLE_SHARE = 0.05


def _amp(ss) -> float:
    return ss.psi_amplitude_deg + ss.delta_tilde_amplitude_mm + ss.beta_tilde_amplitude_mm


def probe_settled(run, t_min: float = 0.0) -> tuple[bool, object, str]:
    """Has the simulated motion ``run`` settled onto a periodic orbit (rules above)?

    Returns
    -------
    (settled, steady, why)
        ``steady`` is the :class:`~gear.timeseries.SteadyState` of the last window;
        ``why`` says what is not settled ('' if settled).
    """
    t_end = float(run.t[-1])
    span = t_end - max(float(run.t[0]), t_min)
    last = run.window(t_end - min(3.0, 0.5 * span), t_end)
    if last.dominant_dof == "none":
        return False, last, "the motion died out"
    f = last.dominant_freq_hz[last.dominant_dof]
    w = max(3.0, SETTLE_PERIODS / f) if f > 0 else 3.0
    if 2 * w > span:
        return False, last, f"{span:g} s simulated is shorter than two windows of {w:g} s"
    a = run.window(t_end - 2 * w, t_end - w)
    b = run.window(t_end - w, t_end)
    if b.dominant_dof == "none":
        return False, b, "the motion died out"
    for ss in (a, b):
        if abs(ss.amplitude_trend - 1.0) > SETTLE_AMPLITUDE_TOL:
            return False, b, f"its amplitude still changes ({ss.amplitude_trend - 1:+.2%} " \
                             f"over {w / 2:g} s)"
    if abs(_amp(b) - _amp(a)) > SETTLE_AMPLITUDE_TOL * _amp(b):
        return False, b, "its amplitude still changes"
    fa, fb = a.dominant_freq_hz[b.dominant_dof], b.dominant_freq_hz[b.dominant_dof]
    if fb <= 0 or abs(fa - fb) > SETTLE_FREQ_TOL * fb:
        return False, b, f"its frequency still changes ({fa:.5g} -> {fb:.5g} Hz)"
    for dof, share in b.energy_shares.items():
        fd = b.dominant_freq_hz.get(dof, fb)
        if share > SETTLE_SHARE and fd > 0:
            ratio = max(fd, fb) / min(fd, fb)
            if abs(ratio - round(ratio)) > 0.01 * ratio:
                return False, b, (f"{dof} oscillates at {fd:.5g} Hz and {b.dominant_dof} at "
                                  f"{fb:.5g} Hz (not one periodic orbit)")
    return True, b, ""


def _settle(search: OrbitSearch, value: float, run):
    """Continue ``run`` until it settles or reaches ``search.max_t_end``.

    Returns (run of the last segment, steady state, settled, why, simulated time, interrupted).
    """
    total = float(run.t[-1])
    while True:
        ok, ss, why = probe_settled(run)
        if ok or ss.dominant_dof == "none" or search.extend_at is None \
                or total >= search.max_t_end * (1 - 1e-12):
            return run, ss, ok, why, total, False
        duration = min(total, search.max_t_end - total)
        interrupt.check()
        run = search.extend_at(value, np.asarray(run.x[-1], float), duration)
        total += float(run.t[-1] - run.t[0])
        if getattr(run.stats, "status", "success") == "interrupted":
            return run, ss, False, why, total, True


def _start_text(init: dict) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in init.items()) or "straight rolling"


def _probe_record(value: float, init: dict, ss, settled: bool, total: float,
                  why: str) -> UnresolvedProbe:
    signal = {"psi": (ss.psi_max_deg, "deg"), "delta": (ss.delta_tilde_max_mm, "mm"),
              "beta": (ss.beta_tilde_max_mm, "mm")}
    kind = ss.dominant_dof if ss.dominant_dof in signal else "psi"
    amp, unit = signal[kind]
    f = ss.dominant_freq_hz.get(kind, 0.0)
    return UnresolvedProbe(value=float(value), start=_start_text(init), dominant_dof=kind,
                           amplitude=float(amp), unit=unit,
                           period=float(1.0 / f) if f > 0 else float("nan"),
                           settled=bool(settled), t_simulated=float(total), why=why)


def _correct(guess, settings: ContinuationSettings, direction: int, progress: bool,
             refine: bool = True):
    """The branch from ``guess``; a corrector that fails at the first orbit is retried (with
    ``refine``) on a mesh :data:`REFINE_FACTOR` finer with a tenth of the step (the orbit may
    have been too coarse for its mesh). Returns (branch or None, why)."""
    tries = [settings]
    finer = settings.replace(ntst=min(REFINE_FACTOR * int(settings.ntst), REFINE_MAX_NTST),
                             ds=0.1 * settings.ds)
    if refine and int(finer.ntst) > int(settings.ntst):
        tries.append(finer)
    why = ""
    br = None
    for st in tries:
        try:
            br = continuation(guess, settings=st, direction=direction, progress=progress)
        except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
            why = f"the corrector did not converge on NTST = {st.ntst}: {exc}"
            br = None
            continue
        if br.status is Status.INTERRUPTED or br.param.size > 1:
            return br, ""
        why = f"on NTST = {st.ntst}: {br.message}"
        br = None
    return br, why


def both_ways(forward, guess, settings: ContinuationSettings, progress: bool = False):
    """The branch through ``guess`` both ways: ``forward`` (continued from ``guess`` in the
    direction +1) joined to the backward half, on ``forward``'s mesh (NTST), so that the two
    halves join; the one home of this join for the isola search and the diagrams' isola
    starts. A closed ``forward`` is returned as it is.

    Returns
    -------
    (branch, why)
        The joined branch (``forward`` alone if the backward half failed, with ``why`` saying
        how; an interrupted backward half is returned as it is).
    """
    if forward.closed:
        return forward, ""
    st = settings.replace(ntst=int(forward.settings.ntst)) if getattr(
        forward, "settings", None) is not None and forward.settings.ntst else settings
    backward, why = _correct(guess, st, -1, progress, refine=False)
    if backward is None:
        return forward, why
    if backward.status is Status.INTERRUPTED:
        return backward, ""
    return concatenate(backward.reversed(), forward,
                       message=f"backward: {backward.message}; forward: {forward.message}"), ""


def _search(search: OrbitSearch, problem, p, param: str, settings: ContinuationSettings,
            branches: list[CycleBranch], origins: list[str], notes: list[str],
            unresolved: list[UnresolvedProbe], drop_repeats: bool, describe,
            progress: bool) -> Status:
    """The orbit search by simulation (appends to branches/origins/notes/unresolved).

    A probe is used only once it has settled (:func:`probe_settled`; the run is continued up
    to ``search.max_t_end``); a settled orbit on a known branch is skipped; one that cannot be
    corrected, or whose branch does not run to its end, is recorded in ``unresolved``. The
    probes never change the status of the branches from Hopf points.
    """
    jobs = [(float(v), dict(init)) for v in search.values for init in search.starts]
    if progress:
        from tqdm.auto import tqdm
        jobs = tqdm(jobs, desc="isola search", unit="run")
    iset = settings.replace(ds=0.5)
    ip = problem.index(param)
    for value, init in jobs:
        interrupt.check()
        try:
            run = search.simulate_at(value, init)
        except (ConvergenceError, ParameterError) as exc:
            notes.append(f"isola search at {describe(value)} ({_start_text(init)}): {exc}")
            continue
        if getattr(run.stats, "status", "success") == "interrupted":
            return Status.INTERRUPTED
        try:
            run, ss, settled, why, total, stopped = _settle(search, value, run)
        except (ConvergenceError, ParameterError) as exc:
            notes.append(f"isola search at {describe(value)} ({_start_text(init)}): {exc}")
            continue
        if stopped:
            return Status.INTERRUPTED
        if ss.dominant_dof == "none":
            continue
        if not settled:
            if ss.amplitude_trend < 1.0 and _decaying(ss):
                notes.append(f"isola search at {describe(value)} ({_start_text(init)}): still "
                             f"decaying after {total:g} s ({why}); no orbit")
                continue
            f = ss.dominant_freq_hz.get(ss.dominant_dof, 0.0)
            if any(f > 0 and on_branch(b, value, 1.0 / f, ss.psi_max_deg) for b in branches):
                continue
            target = next((t for b in branches if f > 0
                           for t in [_approached(b, value, 1.0 / f, ss)] if t), "")
            if target:
                notes.append(f"isola search at {describe(value)} ({_start_text(init)}): not "
                             f"settled after {total:g} s, {target}; no new orbit")
                continue
            unresolved.append(_probe_record(value, init, ss, False, total,
                                            f"not settled within {total:g} s: {why}"))
            continue
        t_an = float(run.t[-1]) - max(3.0, SETTLE_PERIODS /
                                      ss.dominant_freq_hz[ss.dominant_dof])
        m = run.t >= t_an
        try:
            guess = OrbitGuess.from_samples(problem, run.t[m], run.x[m], _at(p, ip, value),
                                            param)
        except ConvergenceError as exc:
            unresolved.append(_probe_record(value, init, ss, True, total,
                                            f"no period could be read from the run ({exc})"))
            continue
        if any(on_branch(b, value, guess.period, ss.psi_max_deg) for b in branches):
            continue
        fwd, why = _correct(guess, iset, 1, progress)
        if fwd is None:
            unresolved.append(_probe_record(value, init, ss, True, total, why))
            continue
        if fwd.status is Status.INTERRUPTED:
            return Status.INTERRUPTED
        # the simulated orbit may have been near (not on) a known branch: compare the
        # corrected orbit
        if any(on_branch(b, float(fwd.param[0]), float(fwd.period[0]),
                         float(fwd.maxima[0, _psi_column(fwd)])) for b in branches):
            continue
        half = ""
        br, why = both_ways(fwd, guess, iset, progress)
        if br.status is Status.INTERRUPTED:
            return Status.INTERRUPTED
        if why:
            half = f"; its backward half failed: {why}"
            notes.append(f"backward half of the orbit from {describe(value)}: {why}")
        if drop_repeats and repeats(br, branches):
            continue
        branches.append(br)
        origins.append(f"simulation {describe(value)} init={init}")
        if br.status is not Status.COMPLETED or half:
            lo, hi = float(np.min(br.param)), float(np.max(br.param))
            unresolved.append(_probe_record(
                value, init, ss, True, total,
                f"its branch was continued over [{describe(lo)}, {describe(hi)}] only "
                f"({br.message}{half})"))
            notes.append(f"branch through the orbit simulated at {describe(value)} "
                         f"({_start_text(init)}): {br.message}")
    return Status.COMPLETED


def _approached(br: CycleBranch, value: float, period: float, ss) -> str:
    """The stable orbit of ``br`` that an unsettled motion ``ss`` (steady state of its last
    window, dominant ``period`` [s]) at parameter ``value`` is moving towards, described
    ('' if none): an orbit of the same period (:data:`ORBIT_PERIOD_TOL`, plus half the change
    between neighbours), stable on both neighbouring stored orbits, whose maximum of the
    motion's dominant DoF is above the motion's if its amplitude grows, below it if it
    decays (the motion is being attracted by a known stable orbit: no new branch)."""
    kind = ss.dominant_dof
    names = br.observable_names
    if kind not in names or br.param.size < 2:
        return ""
    col = names.index(kind)
    amp = {"psi": ss.psi_max_deg, "delta": ss.delta_tilde_max_mm,
           "beta": ss.beta_tilde_max_mm}.get(kind)
    trend = ss.amplitude_trend - 1.0
    if amp is None or abs(trend) <= 0.0:
        return ""
    par = br.param
    for i in range(par.size - 1):
        a, b = par[i], par[i + 1]
        if not (min(a, b) - 1e-9 <= value <= max(a, b) + 1e-9):
            continue
        if not (br.stable[i] and br.stable[i + 1]):
            continue
        w = 0.0 if b == a else (value - a) / (b - a)
        Ti = br.period[i] + w * (br.period[i + 1] - br.period[i])
        if abs(Ti - period) >= ORBIT_PERIOD_TOL * period + 0.5 * abs(
                br.period[i + 1] - br.period[i]):
            continue
        mi = br.maxima[i, col] + w * (br.maxima[i + 1, col] - br.maxima[i, col])
        if (trend > 0 and mi > amp) or (trend < 0 and mi < amp):
            return (f"its {kind} amplitude {amp:.3g} {'grows' if trend > 0 else 'decays'} "
                    f"towards the stable orbit of {mi:.3g} (period {Ti:.5g} s) of a branch "
                    "found")
    return ""


def _decaying(ss) -> bool:
    """A motion whose amplitude falls over the window by more than the settling tolerance."""
    return ss.amplitude_trend < 1.0 - 0.5 * SETTLE_AMPLITUDE_TOL


def _at(p, ip: int, value: float) -> np.ndarray:
    q = np.array(p, dtype=float)
    q[ip] = value
    return q
