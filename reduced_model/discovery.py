"""All periodic-orbit branches of the gear along one parameter: from every Hopf point, and
from orbits found by time simulation (isolas).

This is the one home of the steps that every one-parameter analysis of the gear needs - the
bifurcation diagram in V (:mod:`reduced_model.bifurcation`), the risk along an operating path
(:mod:`reduced_model.operations.risk`) and the damper study:

* :func:`periodic_branches` - a cycle branch from every Hopf point of an equilibrium branch
  (a Hopf point that an earlier branch ended at is not started again), then, optionally, the
  orbit search by simulation;
* :func:`on_branch` / :func:`repeats` - whether an orbit, or most of a branch, lies on a known
  branch (the de-duplication of orbits);
* :class:`OrbitSearch` - where and how the simulations run.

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

import numpy as np

from continuation import (ContinuationSettings, CycleBranch, HopfPoint, OrbitGuess, Status,
                           concatenate, continuation)
from continuation import interrupt
from continuation.interrupt import is_interrupt
from continuation.settings import worst_status
from .errors import ConvergenceError, ParameterError

__all__ = ["ORBIT_PERIOD_TOL", "ORBIT_PSI_TOL", "HOPF_REACHED_TOL", "OrbitSearch",
           "PeriodicBranches", "periodic_branches", "on_branch", "repeats"]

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
        Duration of each run [s]; the last 3 s (at most the second half) are analysed.
    """

    values: Sequence[float]
    starts: Sequence[dict[str, float]]
    simulate_at: Callable
    t_end: float = 15.0


@dataclass(frozen=True)
class PeriodicBranches:
    """The periodic-orbit branches found, how each was started, notes, and the status."""

    branches: tuple[CycleBranch, ...]
    origins: tuple[str, ...]
    notes: tuple[str, ...] = ()
    status: Status = Status.COMPLETED
    message: str = ""


#: A cycle branch whose corrector failed is recomputed once on a mesh this many times finer
#: (up to :data:`REFINE_MAX_NTST` intervals): on the coarse meshes of the diagrams' slices
#: (NTST = 20) an orbit can outgrow its mesh between two adaptations (mu = 20 deg,
#: Fz = 781 kN: the corrector fails at V = 172.7 m/s on NTST = 20, not on 30 or 40).
REFINE_FACTOR = 2
REFINE_MAX_NTST = 80


def _refined_if_failed(br, h, notes: list[str], describe, progress: bool):
    """``br``, or the branch from the same Hopf point on a finer mesh if ``br`` failed and
    the finer one does not (the note says so)."""
    if br.status is not Status.FAILED:
        return br
    ntst = int(br.settings.ntst)
    if REFINE_FACTOR * ntst > REFINE_MAX_NTST:
        return br
    finer = continuation(h, settings=br.settings.replace(ntst=REFINE_FACTOR * ntst),
                         progress=progress)
    if finer.status is Status.FAILED or finer.status is Status.INTERRUPTED:
        return br if finer.status is Status.FAILED else finer
    notes.append(f"branch from the Hopf point at {describe(h.param)}: on NTST = {ntst} "
                 f"{br.message}; recomputed on NTST = {REFINE_FACTOR * ntst}")
    return finer


def periodic_branches(hopf_points: Sequence[HopfPoint], *, settings: ContinuationSettings,
                      settings_for: Callable[[HopfPoint], ContinuationSettings] | None = None,
                      search: OrbitSearch | None = None, problem=None, p=None,
                      param: str | None = None, drop_repeats: bool = False,
                      describe: Callable[[float], str] = lambda v: f"{v:.6g}",
                      progress: bool = False) -> PeriodicBranches:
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
    """
    branches: list[CycleBranch] = []
    origins: list[str] = []
    notes: list[str] = []
    statuses: list[Status] = []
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
                br = _refined_if_failed(br, h, notes, describe, progress)
            except (ConvergenceError, ParameterError) as exc:
                notes.append(f"branch from the Hopf point at {describe(h.param)}: {exc}")
                continue
            end = br.special_points[-1]
            if br.status is Status.INTERRUPTED:
                branches.append(br)
                origins.append(f"hopf {describe(h.param)}")
                return _done(branches, origins, notes, [Status.INTERRUPTED], br.message)
            if drop_repeats and repeats(br, branches):
                notes.append(f"branch from the Hopf point at {describe(h.param)} repeats an "
                             "earlier branch; dropped")
                continue
            branches.append(br)
            origins.append(f"hopf {describe(h.param)}")
            statuses.append(br.status)
            if end.type == "H":
                reached.append(end.param)
            if br.status is not Status.COMPLETED:
                notes.append(f"branch from the Hopf point at {describe(h.param)}: "
                             f"{br.message}")
        if search is not None:
            status = _search(search, problem, p, param, settings, branches, origins, notes,
                             statuses, drop_repeats, describe, progress)
            if status is Status.INTERRUPTED:
                return _done(branches, origins, notes, [Status.INTERRUPTED],
                             "interrupted by the user during the orbit search")
    except (KeyboardInterrupt, SystemError) as exc:
        if not is_interrupt(exc):
            raise
        interrupt.note_interrupt()
        return _done(branches, origins, notes, [Status.INTERRUPTED], "interrupted by the user")
    return _done(branches, origins, notes, statuses, "")


def _done(branches, origins, notes, statuses, message: str) -> PeriodicBranches:
    status = worst_status(statuses)
    if not message:
        message = ("every branch ended at its end point" if status is Status.COMPLETED else
                   "; ".join(n for n in notes if "branch" in n) or str(status))
    return PeriodicBranches(branches=tuple(branches), origins=tuple(origins),
                            notes=tuple(notes), status=status, message=message)


def _search(search: OrbitSearch, problem, p, param: str, settings: ContinuationSettings,
            branches: list[CycleBranch], origins: list[str], notes: list[str],
            statuses: list[Status], drop_repeats: bool, describe, progress: bool) -> Status:
    """The orbit search by simulation (appends to branches/origins/notes)."""
    jobs = [(float(v), dict(init)) for v in search.values for init in search.starts]
    if progress:
        from tqdm.auto import tqdm
        jobs = tqdm(jobs, desc="isola search", unit="run")
    t_end = search.t_end
    t_an = max(t_end - 3.0, 0.5 * t_end)
    iset = settings.replace(ds=0.5)
    ip = problem.index(param)
    for value, init in jobs:
        interrupt.check()
        try:
            run = search.simulate_at(value, init)
        except (ConvergenceError, ParameterError) as exc:
            notes.append(f"isola search at {describe(value)} ({init}): {exc}")
            continue
        if getattr(run.stats, "status", "success") == "interrupted":
            return Status.INTERRUPTED
        ss = run.window(t_an, t_end)
        if ss.shimmy_type == "none" or not ss.settled:
            continue
        m = run.t >= t_an
        try:
            guess = OrbitGuess.from_samples(problem, run.t[m], run.x[m], _at(p, ip, value),
                                            param)
        except ConvergenceError:
            continue
        if any(on_branch(b, value, guess.period, ss.psi_max_deg) for b in branches):
            continue
        try:
            fwd = continuation(guess, settings=iset, direction=1, progress=progress)
        except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
            notes.append(f"orbit simulated at {describe(value)} ({init}) did not converge: "
                         f"{exc}")
            continue
        if fwd.status is Status.INTERRUPTED:
            return Status.INTERRUPTED
        # the simulated orbit may have been near (not on) a known branch: compare the
        # corrected orbit
        if any(on_branch(b, float(fwd.param[0]), float(fwd.period[0]),
                         float(fwd.maxima[0, _psi_column(fwd)])) for b in branches):
            continue
        br = fwd
        if not fwd.closed:
            try:
                bwd = continuation(guess, settings=iset, direction=-1, progress=progress)
            except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
                notes.append(f"backward half of the orbit from {describe(value)}: {exc}")
                bwd = None
            if bwd is not None:
                if bwd.status is Status.INTERRUPTED:
                    return Status.INTERRUPTED
                br = concatenate(bwd.reversed(), fwd,
                                 message=f"backward: {bwd.message}; forward: {fwd.message}")
        if drop_repeats and repeats(br, branches):
            continue
        branches.append(br)
        origins.append(f"simulation {describe(value)} init={init}")
        statuses.append(br.status)
        if br.status is not Status.COMPLETED:
            notes.append(f"branch through the orbit simulated at {describe(value)} ({init}): "
                         f"{br.message}")
    return Status.COMPLETED


def _at(p, ip: int, value: float) -> np.ndarray:
    q = np.array(p, dtype=float)
    q[ip] = value
    return q
