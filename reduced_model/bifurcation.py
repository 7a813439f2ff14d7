"""One-parameter bifurcation analysis of the gear in the forward velocity V (Figs. 9 and 13).

* :func:`hopf_points` - straight rolling continued in V, every Hopf point located, with its
  frequency, first Lyapunov coefficient and the DoF that dominates its critical eigenvector.
* :func:`bifurcation_diagram` - all branches of periodic orbits in V: one from every Hopf point
  (a branch that ends at another Hopf point is not started again from there), plus isolas found
  by time simulation from a set of initial conditions at a grid of V values and continued from
  the simulated orbit (the psi-shimmy loop of Fig. 13 is reached no other way).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .continuation.cycles import (CycleBranch, CycleSettings, continue_cycles_from_hopf,
                                  continue_cycles_from_orbit, orbit_guess_from_samples)
from .continuation.equilibria import EquilibriumBranch, HopfPoint, continue_equilibria, locate_hopf
from .continuation.palc import ContinuationSettings
from .problem import MLGProblem
from .errors import ConvergenceError, ParameterError
from .io import load_dataclass, save_dataclass, to_jsonable
from .linear import modal_participation, mode_families
from .parameters import V_MIN_DEFAULT, Parameters

__all__ = ["HopfRecord", "HopfScan", "BifurcationDiagram", "hopf_points", "bifurcation_diagram",
           "DEFAULT_ISOLA_STARTS"]

#: Initial offsets (from straight rolling) tried by the isola search: large torsion, large and
#: moderate in-plane, and out-of-plane starts (deg).
DEFAULT_ISOLA_STARTS: tuple[dict[str, float], ...] = (
    {"psi": 10.0}, {"psi": 2.0}, {"delta": 3.0}, {"delta": 1.0}, {"beta": 1.0})


@dataclass(frozen=True)
class HopfRecord:
    """A Hopf point of straight rolling in V.

    Attributes
    ----------
    v : float
        Forward velocity [m/s].
    freq_hz : float
        Frequency of the critical pair [Hz].
    lyapunov : float
        First Lyapunov coefficient (< 0 supercritical).
    kind : str
        'supercritical' or 'subcritical'.
    dominant_dof : str
        DoF with the largest energy share in the critical eigenvector.
    mode_family : str
        The uncoupled DoF the critical mode descends from (followed to Fz = 0, see
        :func:`reduced_model.linear.mode_families`) - the paper's frequency colouring.
    x : ndarray (7,)
        The equilibrium.
    """

    v: float
    freq_hz: float
    lyapunov: float
    kind: str
    dominant_dof: str
    mode_family: str
    x: np.ndarray

    def summary(self) -> dict:
        """The CLI record ``{"v", "freq_hz", "lyapunov", "dominant_dof", "mode_family",
        "kind"}``."""
        return {"v": self.v, "freq_hz": self.freq_hz, "lyapunov": self.lyapunov,
                "dominant_dof": self.dominant_dof, "mode_family": self.mode_family,
                "kind": self.kind}


@dataclass(frozen=True)
class HopfScan:
    """Straight rolling in V and its Hopf points."""

    params: Parameters
    Fz: float
    equilibria: EquilibriumBranch
    hopf: tuple[HopfRecord, ...]

    def save(self, path: str) -> None:
        """Write to ``.npz`` atomically."""
        save_dataclass(self, path)

    @classmethod
    def load(cls, path: str) -> "HopfScan":
        """Read a file written by :meth:`save`."""
        return load_dataclass(cls, path)


def _check_window(v_min: float, v_max: float) -> None:
    if not (math.isfinite(v_min) and math.isfinite(v_max)) or not 0 < v_min < v_max:
        raise ParameterError(f"V window [{v_min!r}, {v_max!r}] m/s must satisfy "
                             "0 < v_min < v_max")


def hopf_points(params: Parameters, Fz: float, v_min: float = V_MIN_DEFAULT,
                v_max: float = 350.0, *, progress: bool = False) -> HopfScan:
    """Continue straight rolling in V over [v_min, v_max] at vertical force Fz [N] and locate
    its Hopf points.

    Raises
    ------
    ParameterError
        For an invalid window or Fz.
    """
    _check_window(v_min, v_max)
    if not (math.isfinite(Fz) and Fz >= 0):
        raise ParameterError(f"Fz = {Fz!r} N is outside the allowed range [0, inf) N")
    prob = MLGProblem(params)
    p = prob.with_values(V=v_min, Fz=Fz)
    span = v_max - v_min
    settings = ContinuationSettings(ds=min(0.5, span / 20), ds_min=1e-9 * span,
                                    ds_max=min(5.0, span / 10), p_min=v_min, p_max=v_max,
                                    max_steps=5000)
    eq = continue_equilibria(prob, np.zeros(7), p, "V", settings=settings, progress=progress)
    recs = []
    for s in eq.hopf_points():
        q = s.data.get("eigenvector")
        dom = family = ""
        if q is not None and "omega" in s.data:
            part = modal_participation(1j * s.data["omega"], q, params)
            dom = max(part, key=part.get)
            try:
                family = mode_families(params, s.param, Fz, np.array([1j * s.data["omega"]]))[0]
            except ConvergenceError:
                family = ""
        recs.append(HopfRecord(v=s.param, freq_hz=float(s.data.get("freq_hz", math.nan)),
                               lyapunov=float(s.data.get("lyapunov", math.nan)),
                               kind=str(s.data.get("kind", "unknown")), dominant_dof=dom,
                               mode_family=family, x=s.x))
    return HopfScan(params=params, Fz=float(Fz), equilibria=eq, hopf=tuple(recs))


@dataclass(frozen=True)
class BifurcationDiagram:
    """All branches in V at one (mu, Fz): straight rolling and periodic orbits.

    Attributes
    ----------
    params : Parameters
        Parameter set.
    Fz : float
        Vertical force [N].
    v_min, v_max : float
        Window [m/s].
    hopf : HopfScan
        Straight rolling and its Hopf points.
    branches : tuple of CycleBranch
        Periodic-orbit branches (from Hopf points, then isolas).
    origins : tuple of str
        How each branch was started ('hopf V=...' or 'simulation V=... init=...').
    notes : tuple of str
        Failures and skipped starts, for the record.
    """

    params: Parameters
    Fz: float
    v_min: float
    v_max: float
    hopf: HopfScan
    branches: tuple[CycleBranch, ...]
    origins: tuple[str, ...]
    notes: tuple[str, ...] = field(default=())

    def summary(self) -> list[dict]:
        """The CLI's JSON: one object per branch (special points, stable intervals)."""
        out = []
        for br, origin in zip(self.branches, self.origins):
            d = br.summary()
            d["origin"] = origin
            d["special_points"] = [{"type": s["type"], "v": s["param"], "period": s["period"],
                                    "dominant_dof": s.get("dominant_dof", "")}
                                   for s in d["special_points"] if s["type"] != "EP"]
            out.append(d)
        return out

    def stable_intervals(self) -> list[tuple[float, float, str]]:
        """Stable intervals of all branches, sorted."""
        return sorted(iv for br in self.branches for iv in br.stable_intervals())

    def save(self, path: str) -> None:
        """Write to ``.npz`` atomically."""
        save_dataclass(self, path)

    @classmethod
    def load(cls, path: str) -> "BifurcationDiagram":
        """Read a file written by :meth:`save`."""
        return load_dataclass(cls, path)

    def to_json(self) -> dict:
        """Summary plus Hopf points, JSON-ready."""
        return {"mu": self.params.mu, "Fz": self.Fz,
                "hopf": [h.summary() for h in self.hopf.hopf],
                "branches": to_jsonable(self.summary()), "notes": list(self.notes)}


def _on_branch(br: CycleBranch, V: float, T: float, psi_max: float) -> bool:
    """Does the orbit (V, period T, max psi) lie on a branch (within a few per cent)?"""
    par = br.param
    for i in range(par.size - 1):
        a, b = par[i], par[i + 1]
        if min(a, b) - 1e-9 <= V <= max(a, b) + 1e-9:
            s = 0.0 if b == a else (V - a) / (b - a)
            Ti = br.period[i] + s * (br.period[i + 1] - br.period[i])
            ampi = br.maxima[i, 0] + s * (br.maxima[i + 1, 0] - br.maxima[i, 0])
            if abs(Ti - T) < 0.01 * T and abs(ampi - psi_max) < 0.03 * max(abs(psi_max), 0.1):
                return True
    return False


def bifurcation_diagram(params: Parameters, Fz: float, v_min: float = V_MIN_DEFAULT,
                        v_max: float = 350.0, *, ntst: int = 40, ncol: int = 4,
                        isolas: bool = True, isola_v: Sequence[float] | None = None,
                        isola_starts: Sequence[dict[str, float]] = DEFAULT_ISOLA_STARTS,
                        max_steps: int = 800, v_scan_max: float | None = None,
                        ds_max: float | None = None,
                        progress: bool = False) -> BifurcationDiagram:
    """All periodic-orbit branches in V over [v_min, v_max] at Fz [N].

    Parameters
    ----------
    params : Parameters
        Geometry and Table 1 values.
    Fz : float
        Vertical force [N].
    v_min, v_max : float
        Velocity window [m/s] (v_min > 0; default 0.05 to 350).
    ntst, ncol : int
        Collocation mesh.
    isolas : bool
        Search for branches not connected to a Hopf point by simulation.
    isola_v : sequence of float, optional
        Velocities of the isola search (default: 12 values spread over the window).
    isola_starts : sequence of dict
        Initial offsets of the isola search (see :data:`DEFAULT_ISOLA_STARTS`).
    max_steps : int
        Step limit per branch.
    v_scan_max : float, optional
        Also look for Hopf points in (v_max, v_scan_max] [m/s] and continue their branches
        over [v_min, v_scan_max]: branches born beyond the window that come into it (the
        delta-shimmy of high loads). Hopf points and branch parts beyond v_max are kept.
    ds_max : float, optional
        Largest continuation step in V [m/s] (default: 3, at most a 20th of the window).
    progress : bool
        Show progress bars.
    """
    from .simulate import simulate

    v_scan = max(v_max, v_scan_max or v_max)
    scan = hopf_points(params, Fz, v_min, v_scan, progress=progress)
    prob = MLGProblem(params)
    p = prob.with_values(V=v_min, Fz=Fz)
    cyc = CycleSettings(ntst=ntst, ncol=ncol)
    span = v_max - v_min
    settings = ContinuationSettings(ds=0.05, ds_min=1e-8,
                                    ds_max=ds_max if ds_max else min(3.0, span / 20),
                                    p_min=v_min, p_max=v_max, max_steps=max_steps)
    import dataclasses
    settings_ext = dataclasses.replace(settings, p_max=v_scan)
    branches: list[CycleBranch] = []
    origins: list[str] = []
    notes: list[str] = []
    reached: list[float] = []
    for rec in scan.hopf:
        if any(abs(rec.v - v) < 1e-4 * max(1.0, rec.v) for v in reached):
            continue
        try:
            h = locate_hopf(prob, rec.x, prob.with_values(V=rec.v, Fz=Fz), "V")
        except ConvergenceError as exc:
            notes.append(f"Hopf point at V = {rec.v:.6g}: {exc}")
            continue
        br = continue_cycles_from_hopf(prob, h, p, "V",
                                       settings=settings if rec.v <= v_max else settings_ext,
                                       cycle_settings=cyc, progress=progress)
        branches.append(br)
        origins.append(f"hopf V={rec.v:.6g}")
        end = br.special_points[-1]
        if end.type == "H":
            reached.append(end.param)
        if br.status == "failed":
            notes.append(f"branch from the Hopf point at V = {rec.v:.6g}: {br.message}")
    if isolas:
        vs = (np.asarray(isola_v, float) if isola_v is not None
              else np.linspace(v_min + 0.04 * span, v_max - 0.04 * span, 12))
        iterator = [(float(V), dict(init)) for V in vs for init in isola_starts]
        if progress:
            from tqdm.auto import tqdm
            iterator = tqdm(iterator, desc="isola search", unit="run")
        for V, init in iterator:
            try:
                run = simulate(params, V, Fz, 15.0, init=init, sample_rate=2000.0)
            except (ConvergenceError, ParameterError) as exc:
                notes.append(f"isola search at V = {V:g} ({init}): {exc}")
                continue
            ss = run.window(12.0, 15.0)
            if ss.shimmy_type == "none" or not ss.settled:
                continue
            m = run.t >= 12.0
            try:
                T, tau, X = orbit_guess_from_samples(run.t[m], run.x[m])
            except ConvergenceError:
                continue
            if any(_on_branch(br, V, T, ss.psi_max_deg) for br in branches):
                continue
            q = prob.with_values(V=V, Fz=Fz)
            try:
                br = continue_cycles_from_orbit(prob, T, tau, X, q, "V", settings=_isola_settings(
                    settings), cycle_settings=cyc, direction=1, progress=progress)
            except ConvergenceError as exc:
                notes.append(f"orbit from simulation at V = {V:g} ({init}) did not converge: "
                             f"{exc}")
                continue
            # the simulated orbit may have been near (not on) a known branch: compare the
            # corrected orbit
            if any(_on_branch(b, float(br.param[0]), float(br.period[0]),
                              float(br.maxima[0, 0])) for b in branches):
                continue
            closed = br.special_points[-1].data.get("closed", False)
            if not closed:
                br2 = continue_cycles_from_orbit(prob, T, tau, X, q, "V",
                                                 settings=_isola_settings(settings),
                                                 cycle_settings=cyc, direction=-1,
                                                 progress=progress)
                br = _join(br2, br)
            branches.append(br)
            origins.append(f"simulation V={V:g} init={init}")
    return BifurcationDiagram(params=params, Fz=float(Fz), v_min=float(v_min),
                              v_max=float(v_max), hopf=scan, branches=tuple(branches),
                              origins=tuple(origins), notes=tuple(notes))


def _isola_settings(settings: ContinuationSettings) -> ContinuationSettings:
    import dataclasses
    return dataclasses.replace(settings, ds=0.5)


def _join(backward: CycleBranch, forward: CycleBranch) -> CycleBranch:
    """One branch from two halves continued from the same orbit in opposite directions."""
    import dataclasses

    def rev(a: np.ndarray) -> np.ndarray:
        return a[::-1]

    nb = backward.param.size
    fields = {}
    for name in ("param", "period", "multipliers", "trivial_error", "n_unstable", "maxima",
                 "amplitudes", "mesh", "profiles"):
        a, b = getattr(backward, name), getattr(forward, name)
        fields[name] = np.concatenate([rev(a), b[1:]], axis=0)
    fields["dominant_dof"] = tuple(reversed(backward.dominant_dof)) + forward.dominant_dof[1:]
    sps = []
    for s in backward.special_points:
        sps.append(dataclasses.replace(s, index=nb - 1 - s.index))
    for s in forward.special_points:
        if s.index == 0:
            continue
        sps.append(dataclasses.replace(s, index=nb - 1 + s.index))
    sps.sort(key=lambda s: s.index)
    msg = f"backward: {backward.message}; forward: {forward.message}"
    status = "failed" if "failed" in (backward.status, forward.status) else "completed"
    return dataclasses.replace(forward, special_points=tuple(sps), status=status, message=msg,
                               **fields)
