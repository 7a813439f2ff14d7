"""Continuation of periodic orbits in one parameter by orthogonal collocation.

Branches start at a Hopf point (the first step is taken along the critical eigenvector) or at
a periodic orbit found by time simulation (needed for isolas, which no Hopf point reaches).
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
parameter window, or on a failure (the message says where and why).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import ConvergenceError, ParameterError
from .io import load_dataclass, save_dataclass, to_jsonable
from .collocation import CollocationMesh, Discretisation, evaluate_piecewise
from .equilibria import HopfPoint, SpecialPoint, match_eigenvalues
from .palc import ContinuationSettings, PALCProblem, PALCResult, palc
from .problem import ODEProblem

__all__ = ["CycleBranch", "CycleSettings", "continue_cycles_from_hopf",
           "continue_cycles_from_orbit", "orbit_guess_from_samples"]

_STABLE_TOL = 1e-6


@dataclass(frozen=True)
class CycleSettings:
    """Discretisation and stopping of a periodic-orbit continuation.

    Attributes
    ----------
    ntst : int
        Mesh intervals (AUTO's NTST).
    ncol : int
        Collocation points per interval (AUTO's NCOL).
    adapt_every : int
        Re-distribute the mesh every this many steps (0 = never; AUTO's IAD).
    first_step : float
        Weighted-norm size of the first step off a Hopf point.
    min_amplitude : float
        A branch whose orbit shrinks below this fraction of its largest amplitude so far has
        reached a Hopf point, and ends there.
    max_period : float
        Stop if the period exceeds this [s] (approach to a homoclinic orbit).
    """

    ntst: int = 40
    ncol: int = 4
    adapt_every: int = 3
    first_step: float = 0.05
    min_amplitude: float = 0.03
    max_period: float = 1e3

    def __post_init__(self) -> None:
        if self.ntst < 4 or not 2 <= self.ncol <= 7:
            raise ParameterError(f"ntst = {self.ntst} must be >= 4 and ncol = {self.ncol} in "
                                 "[2, 7]")


@dataclass(frozen=True)
class CycleBranch:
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
        Period [s].
    multipliers : ndarray (M, n) complex
        Floquet multipliers, by decreasing modulus.
    trivial_error : ndarray (M,)
        |mu_trivial - 1|: an accuracy check of the multipliers (should be ~1e-8 or less).
    n_unstable : ndarray (M,)
        Multipliers outside the unit circle (the trivial one excluded).
    observable_names : tuple of str
        Names of the observables (for the MLG: psi [deg], delta, beta (strut-bottom
        deflections, mm), lambda [mm]).
    maxima, amplitudes : ndarray (M, K)
        Maximum and half peak-to-peak of each observable over the orbit.
    dominant_dof : tuple of str
        Shimmy type of each orbit (largest oscillation-energy share), or '' if the problem has
        no such notion.
    mesh : ndarray (M, ntst + 1)
        Mesh of each orbit.
    profiles : ndarray (M, ntst ncol + 1, n)
        Node values of each orbit (tau = mesh nodes, t = T tau).
    special_points : tuple of SpecialPoint
        H, LPC, TR, PD, BP and EP points.
    status, message : str
        Why the branch ended, and where.
    """

    param_name: str
    p: np.ndarray
    ntst: int
    ncol: int
    param: np.ndarray
    period: np.ndarray
    multipliers: np.ndarray
    trivial_error: np.ndarray
    n_unstable: np.ndarray
    observable_names: tuple[str, ...]
    maxima: np.ndarray
    amplitudes: np.ndarray
    dominant_dof: tuple[str, ...]
    mesh: np.ndarray
    profiles: np.ndarray
    special_points: tuple[SpecialPoint, ...]
    status: str
    message: str

    @property
    def stable(self) -> np.ndarray:
        """Stability of each orbit."""
        return self.n_unstable == 0

    def observable(self, name: str, kind: str = "max") -> np.ndarray:
        """Maxima (``kind='max'``) or amplitudes (``'amp'``) of one observable along the branch."""
        i = self.observable_names.index(name)
        return (self.maxima if kind == "max" else self.amplitudes)[:, i]

    def orbit(self, index: int, n_points: int = 400) -> tuple[np.ndarray, np.ndarray]:
        """Orbit ``index`` sampled uniformly in time: (t [s] (P,), states (P, n))."""
        m = CollocationMesh(self.mesh[index], self.ncol)
        tau = np.linspace(0.0, 1.0, n_points, endpoint=False)
        return tau * self.period[index], evaluate_piecewise(m, self.profiles[index], tau)

    def stable_intervals(self) -> list[tuple[float, float, str]]:
        """Parameter intervals of stable orbits, ``(start, end, dominant_dof)``, with the ends
        at located special points where one bounds the interval."""
        out = []
        st = self.stable
        M = st.size
        i = 0
        sp_by_index = {}
        for s in self.special_points:
            if s.type in ("TR", "LPC", "PD", "BP", "H"):
                sp_by_index.setdefault(s.index, []).append(s)
        while i < M:
            if not st[i]:
                i += 1
                continue
            j = i
            while j + 1 < M and st[j + 1]:
                j += 1
            a = self._edge(i, -1, sp_by_index)
            b = self._edge(j, +1, sp_by_index)
            dofs = [d for d in self.dominant_dof[i:j + 1] if d]
            dom = max(set(dofs), key=dofs.count) if dofs else ""
            lo, hi = sorted((a, b))
            if hi > lo:
                out.append((float(lo), float(hi), dom))
            i = j + 1
        # merge overlapping runs of the same type (a closed loop started inside a stable run
        # has that run split at its start)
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
        return {"param_name": self.param_name, "status": self.status, "message": self.message,
                "n_points": int(self.param.size),
                "special_points": [_sp_summary(self, s) for s in self.special_points],
                "stable_intervals": [[a, b, d] for a, b, d in self.stable_intervals()]}

    def save(self, path: str) -> None:
        """Write to ``.npz`` atomically."""
        save_dataclass(self, path)

    @classmethod
    def load(cls, path: str) -> "CycleBranch":
        """Read a file written by :meth:`save`."""
        return load_dataclass(cls, path)


def _sp_summary(br: CycleBranch, s: SpecialPoint) -> dict:
    d = {"type": s.type, br.param_name.lower() if br.param_name == "V" else br.param_name:
         s.param, "param": s.param, "period": s.period}
    d["dominant_dof"] = s.data.get("dominant_dof", "")
    for key in ("multipliers", "freq_hz", "lyapunov", "located", "amplitude_max"):
        if key in s.data:
            d[key] = to_jsonable(s.data[key])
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


def _weights(disc: Discretisation) -> np.ndarray:
    n = disc.n
    w = np.concatenate([np.repeat(disc.mesh.node_weights, n), [1.0, 1.0]])
    return w


def _amplitude(disc: Discretisation, y: np.ndarray) -> float:
    U = disc.nodes_of(y)
    dev = U - disc.mesh.node_weights @ U
    return float(np.sqrt(np.sum(disc.mesh.node_weights[:, None] * dev * dev)))


def _multipliers(disc: Discretisation, DF) -> np.ndarray:
    M = disc.monodromy(DF)
    return np.linalg.eigvals(M)


def _trivial_index(mu: np.ndarray) -> int:
    return int(np.argmin(np.abs(mu - 1.0)))


_EVENT_TOL = 1e-4


def _event_is_genuine(name: str, mu: np.ndarray) -> bool:
    """At a located TR, PD or BP point some non-trivial multiplier must sit on the unit
    circle, at -1 or at +1 (within _EVENT_TOL)."""
    if name == "LPC":
        return True
    others = np.delete(mu, _trivial_index(mu))
    cplx = np.abs(others.imag) > 1e-7 * np.maximum(1.0, np.abs(others))
    if name == "TR":
        d = np.abs(np.abs(others[cplx]) - 1.0)
    elif name == "PD":
        d = np.abs(others[~cplx].real + 1.0)
    else:
        d = np.abs(others[~cplx].real - 1.0)
    return bool(d.size and float(np.min(d)) < _EVENT_TOL)


def _cycle_tests(mu: np.ndarray, t_param: float) -> np.ndarray:
    """(LPC, TR, PD, BP) test functions from the multipliers.

    TR, PD and BP are products over the relevant non-trivial multipliers - of tanh((|mu| - 1)
    / 0.01) over the complex pairs, of tanh((mu + 1) / 0.01) and tanh((mu - 1) / 0.01) over the
    real ones - so that they change sign only when a multiplier crosses, not when two pairs
    exchange their order.
    """
    others = np.delete(mu, _trivial_index(mu))
    cplx = np.abs(others.imag) > 1e-7 * np.maximum(1.0, np.abs(others))
    pairs = others[cplx & (others.imag > 0)]
    real = others[~cplx].real
    tr = float(np.prod(np.tanh((np.abs(pairs) - 1.0) / 0.01))) if pairs.size else 1.0
    pd = float(np.prod(np.tanh((real + 1.0) / 0.01))) if real.size else 1.0
    bp = float(np.prod(np.tanh((real - 1.0) / 0.01))) if real.size else 1.0
    return np.array([t_param, tr, pd, bp])


def _run(problem: ODEProblem, disc: Discretisation, y0: np.ndarray, t0: np.ndarray,
         settings: ContinuationSettings, cyc: CycleSettings, *, from_hopf: bool,
         progress: bool, label: str) -> tuple[PALCResult, _State]:
    n = problem.n
    st = _State(disc=disc, start_y=None)
    w = _weights(disc)

    def residual_jacobian(y):
        return disc.residual_jacobian(y)

    def solve(DF, t, rhs):
        return disc.solve_bordered(DF, t, w, rhs)

    def tests(y, DF, t):
        mu = _multipliers(disc, DF)
        if st.ref_mult is not None:
            mu = match_eigenvalues(st.ref_mult, mu)
        return _cycle_tests(mu, t[-1]), {"mu": mu, "tau": disc.mesh.tau.copy()}

    def accept(y, DF):
        st.steps += 1
        if cyc.adapt_every and st.steps % cyc.adapt_every == 0:
            U = disc.nodes_of(y)
            scale = np.maximum(np.max(np.abs(U), axis=0), 1e-12)
            new_mesh = disc.adapted_mesh(U, scale)
            y = disc.remesh(y, new_mesh)
            w[:] = _weights(disc)
        return y

    def on_accept(pt):
        st.ref_mult = pt.aux["mu"]
        disc.set_reference(pt.y)
        amp = _amplitude(disc, pt.y)
        if st.start_y is None:
            st.start_y = pt.y.copy()
            st.extra["start_amp"] = amp
            st.extra["start_T"] = pt.y[-2]
        st.max_amp = max(st.max_amp, amp)
        if pt.y[-2] > cyc.max_period:
            st.stop_reason = f"the period exceeds max_period = {cyc.max_period:g} s"
        prev_amp = st.extra.get("prev_amp")
        falling = st.extra.get("falling", False)
        st.extra["prev_amp"] = amp
        if prev_amp is not None:
            st.extra["falling"] = amp < prev_amp
        if st.steps > 2 and amp < cyc.min_amplitude * st.max_amp:
            st.stop_reason = "the orbit shrank to a Hopf point"
            st.hopf_end = True
        elif (st.steps > 2 and falling and prev_amp is not None and amp > prev_amp
              and prev_amp < 0.15 * st.max_amp):
            # a large step went through the Hopf point and the branch is running back along
            # itself (the amplitude has a minimum at a small value): it ended there
            st.stop_reason = "the orbit shrank to a Hopf point (stepped through it)"
            st.hopf_end = True
        # closed loop: the branch passes a point it has already visited (the start, for an
        # isola continued from a simulated orbit; any earlier point, for a branch that has
        # jumped onto a loop) - same parameter, period and amplitude within 0.5 %
        # (moving in the same direction: the two sides of a fold also come close)
        trace = st.extra.setdefault("trace", [])
        t_par = float(pt.t[-1] / max(np.sqrt(np.sum(w * pt.t * pt.t)), 1e-300))
        cur = (float(pt.y[-1]), float(pt.y[-2]), amp, t_par)
        if len(trace) > 8:
            old = np.array(trace[:-6])
            d_par = np.abs(old[:, 0] - cur[0]) / max(1.0, abs(cur[0]))
            d_T = np.abs(old[:, 1] - cur[1]) / cur[1]
            d_amp = np.abs(old[:, 2] - cur[2]) / max(st.max_amp, 1e-300)
            same_way = (old[:, 3] * cur[3] > 0) & (np.abs(cur[3]) > 0.05)
            hit = np.where((d_par < 5e-3) & (d_T < 5e-3) & (d_amp < 5e-3) & same_way)[0]
            # ... and only if the branch went far from that point in between
            arr = np.array(trace)
            far = []
            for i in hit:
                later = arr[i + 1:]
                exc = np.max(np.maximum.reduce([
                    np.abs(later[:, 0] - arr[i, 0]) / max(1.0, abs(arr[i, 0])),
                    np.abs(later[:, 1] - arr[i, 1]) / arr[i, 1],
                    np.abs(later[:, 2] - arr[i, 2]) / max(st.max_amp, 1e-300)]))
                if exc > 0.05:
                    far.append(i)
            hit = np.array(far, dtype=int)
            if hit.size and not st.hopf_end:
                st.stop_reason = ("the branch closed on itself (isola)" if hit[0] == 0 and
                                  not from_hopf else
                                  f"the branch returned to an earlier point (at {label} = "
                                  f"{old[hit[0], 0]:.6g}): a closed loop")
                st.closed = True
        trace.append(cur)

    prob = PALCProblem(residual_jacobian=residual_jacobian, solve=solve, weights=w,
                       param_index=disc.size - 1, tests=tests,
                       test_names=("LPC", "TR", "PD", "BP"),
                       accept=accept, describe=lambda y: f"{label} = {y[-1]:.6g}",
                       on_accept=on_accept)
    bar = None
    cb = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=settings.max_steps, desc=f"cycles in {label}", unit="pt")

        def cb(pt):
            bar.update(1)
            bar.set_postfix_str(f"{label}={pt.y[-1]:.4g} T={pt.y[-2]:.4g}")
    try:
        res = palc(prob, y0, t0, settings, progress=cb, stop=lambda: st.stop_reason,
                   predict_first=from_hopf)
    finally:
        if bar is not None:
            bar.close()
    return res, st


def _assemble(problem: ODEProblem, disc: Discretisation, res: PALCResult, st: _State,
              p: np.ndarray, param: str, cyc: CycleSettings,
              start: SpecialPoint | None) -> CycleBranch:
    ip = problem.index(param)
    n = problem.n
    pts = res.points
    M = len(pts)
    params, periods, mults, triv, nun = [], [], [], [], []
    maxima, amps, dom, meshes, profs = [], [], [], [], []
    names: tuple[str, ...] = ()
    for pt in pts:
        y = pt.y
        q = p.copy()
        q[ip] = y[-1]
        mesh = CollocationMesh(pt.aux["tau"], cyc.ncol)
        U = y[:-2].reshape(-1, n)
        tau = np.linspace(0.0, 1.0, 512, endpoint=False)
        X = evaluate_piecewise(mesh, U, tau)
        obs = problem.observables(X, q)
        names = tuple(obs)
        maxima.append([float(np.max(v)) for v in obs.values()])
        amps.append([0.5 * float(np.ptp(v)) for v in obs.values()])
        dom.append(problem.classify_orbit(X, q))
        mu = pt.aux["mu"]
        order = np.argsort(-np.abs(mu))
        mu_sorted = mu[order]
        it = _trivial_index(mu)
        triv.append(float(abs(mu[it] - 1.0)))
        others = np.delete(mu, it)
        nun.append(int(np.sum(np.abs(others) > 1.0 + _STABLE_TOL)))
        params.append(float(y[-1]))
        periods.append(float(y[-2]))
        mults.append(mu_sorted)
        meshes.append(mesh.tau)
        profs.append(U)
    specials: list[SpecialPoint] = []
    if start is not None:
        specials.append(start)
    # orbit size along the branch (each observable relative to its largest amplitude)
    amp_norm = (np.max(np.array(amps) / np.maximum(np.max(np.abs(np.array(amps)), axis=0),
                                                    1e-300), axis=1) if amps else np.ones(1))
    max_size = float(np.max(amp_norm))
    lpc_steps = {e.index for e in res.events if e.name == "LPC"}
    for e in res.events:
        if e.name == "BP" and e.index in lpc_steps:
            continue
        size = float(amp_norm[min(e.index, amp_norm.size - 1)])
        if e.name in ("BP", "PD", "TR") and size < 0.05 * max_size:
            # next to a Hopf end point the radial multiplier tends to 1: not a bifurcation
            continue
        if not _event_is_genuine(e.name, e.point.aux["mu"]):
            # a sign change of a tracked multiplier that is not a crossing: two pairs whose
            # arguments pass each other can swap slots in the matching (no multiplier is on
            # the unit circle / at -1 / at +1 at the located point)
            continue
        y = e.point.y
        mu = e.point.aux["mu"]
        idx = e.index
        data = {"located": e.converged, "multipliers": mu[np.argsort(-np.abs(mu))],
                "dominant_dof": dom[min(idx, M - 1)],
                "profile": y[:-2].reshape(-1, n).copy(), "mesh": e.point.aux["tau"].copy()}
        if e.name == "TR":
            crit = mu[np.argmin(np.abs(np.abs(mu) - 1.0) + 10 * (np.abs(mu.imag) < 1e-9))]
            data["torus_angle"] = float(abs(np.angle(crit)))
        specials.append(SpecialPoint(type=e.name, index=idx, param=float(y[-1]),
                                     x=y[:n].copy(), period=float(y[-2]), data=data))
    last = pts[-1]
    end = SpecialPoint(type="EP", index=M - 1, param=float(last.y[-1]), x=last.y[:n].copy(),
                       period=float(last.y[-2]),
                       data={"status": res.status, "message": res.message,
                             "dominant_dof": dom[-1], "closed": st.closed})
    if st.hopf_end:
        end = _terminal_hopf(problem, p, param, last, cyc, n, dom[-1], M - 1) or end
    specials.append(end)
    status = res.status
    message = res.message
    if st.stop_reason:
        status = "completed"
        message = f"stopped at {param} = {last.y[-1]:.6g}: {st.stop_reason}"
    specials.sort(key=lambda s: s.index)
    return CycleBranch(param_name=param, p=p.copy(), ntst=cyc.ntst, ncol=cyc.ncol,
                       param=np.array(params), period=np.array(periods),
                       multipliers=np.array(mults), trivial_error=np.array(triv),
                       n_unstable=np.array(nun), observable_names=names,
                       maxima=np.array(maxima), amplitudes=np.array(amps),
                       dominant_dof=tuple(dom), mesh=np.array(meshes),
                       profiles=np.array(profs), special_points=tuple(specials),
                       status=status, message=message)


def _terminal_hopf(problem: ODEProblem, p: np.ndarray, param: str, last, cyc: CycleSettings,
                   n: int, dom: str, index: int) -> SpecialPoint | None:
    """Locate the Hopf point a shrinking branch ends at, from its last (small) orbit."""
    from .equilibria import locate_hopf

    ip = problem.index(param)
    q = p.copy()
    q[ip] = last.y[-1]
    mesh = CollocationMesh(last.aux["tau"], cyc.ncol)
    x_mean = mesh.node_weights @ last.y[:-2].reshape(-1, n)
    try:
        h = locate_hopf(problem, x_mean, q, param)
    except ConvergenceError:
        return None
    if abs(h.param - last.y[-1]) > 0.15 * max(1.0, abs(last.y[-1])):
        return None
    return SpecialPoint(type="H", index=index, param=h.param, x=h.x, period=h.period,
                        data={"freq_hz": h.freq_hz, "lyapunov": h.lyapunov, "kind": h.kind,
                              "located": True, "dominant_dof": dom})


def continue_cycles_from_hopf(problem: ODEProblem, hopf: HopfPoint, p: np.ndarray, param: str,
                              *, settings: ContinuationSettings | None = None,
                              cycle_settings: CycleSettings | None = None,
                              progress: bool = False) -> CycleBranch:
    """The branch of periodic orbits born at a Hopf point.

    Parameters
    ----------
    problem : ODEProblem
        The ODE.
    hopf : HopfPoint
        A located Hopf point (:func:`locate_hopf`).
    p : ndarray
        Parameter vector (the continuation parameter is taken from ``hopf``).
    param : str
        Continuation parameter.
    settings : ContinuationSettings, optional
        Steps and parameter window.
    cycle_settings : CycleSettings, optional
        Mesh and stopping.
    progress : bool
        Show a progress bar.
    """
    settings = settings or ContinuationSettings(ds=0.05, ds_max=2.0)
    cyc = cycle_settings or CycleSettings()
    ip = problem.index(param)
    p = np.array(p, dtype=float)
    p[ip] = hopf.param
    n = problem.n
    mesh = CollocationMesh.uniform(cyc.ntst, cyc.ncol)
    disc = Discretisation(problem, p, ip, mesh)
    tau = mesh.nodes
    shape = np.real(hopf.q[None, :] * np.exp(2j * math.pi * tau)[:, None])
    y0 = np.concatenate([np.tile(hopf.x, tau.size), [hopf.period, hopf.param]])
    t0 = np.concatenate([shape.ravel(), [0.0, 0.0]])
    w = _weights(disc)
    t0 /= math.sqrt(np.sum(w * t0 * t0))
    disc.set_reference(np.concatenate([shape.ravel(), [hopf.period, hopf.param]]))
    settings = _with_ds(settings, cyc.first_step)
    res, st = _run(problem, disc, y0, t0, settings, cyc, from_hopf=True, progress=progress,
                   label=param)
    start = SpecialPoint(type="H", index=0, param=float(hopf.param), x=hopf.x.copy(),
                         period=hopf.period,
                         data={"freq_hz": hopf.freq_hz, "lyapunov": hopf.lyapunov,
                               "kind": hopf.kind, "located": True,
                               "dominant_dof": ""})
    br = _assemble(problem, disc, res, st, p, param, cyc, start)
    # the Hopf point's shimmy type: that of the first orbits
    sp = list(br.special_points)
    sp[0] = SpecialPoint(type="H", index=0, param=start.param, x=start.x, period=start.period,
                         data={**start.data, "dominant_dof": br.dominant_dof[0]})
    return _replace_specials(br, sp)


def _replace_specials(br: CycleBranch, sp: list[SpecialPoint]) -> CycleBranch:
    import dataclasses
    return dataclasses.replace(br, special_points=tuple(sp))


def _with_ds(settings: ContinuationSettings, ds: float) -> ContinuationSettings:
    import dataclasses
    ds = min(max(ds, settings.ds_min), settings.ds_max)
    return dataclasses.replace(settings, ds=math.copysign(ds, settings.ds))


def orbit_guess_from_samples(t: np.ndarray, x: np.ndarray, *, component: int | None = None
                             ) -> tuple[float, np.ndarray, np.ndarray]:
    """One period of a (nearly) periodic sampled signal.

    Parameters
    ----------
    t : ndarray (N,)
        Uniform sample times [s], covering several periods of a settled oscillation.
    x : ndarray (N, n)
        Samples.
    component : int, optional
        Component used for the section (default: the one with the largest normalised
        variance).

    Returns
    -------
    (T, tau, X)
        Period [s], phases in [0, 1) and states of one period.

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


def continue_cycles_from_orbit(problem: ODEProblem, T: float, tau: np.ndarray, X: np.ndarray,
                               p: np.ndarray, param: str, *,
                               settings: ContinuationSettings | None = None,
                               cycle_settings: CycleSettings | None = None, direction: int = 1,
                               progress: bool = False) -> CycleBranch:
    """A branch of periodic orbits started from an approximate orbit (e.g. from simulation).

    The guess (period T [s], one period of states X sampled at phases tau) is interpolated onto
    the mesh and corrected at the fixed parameter value, then continued in ``direction``.
    """
    settings = settings or ContinuationSettings(ds=0.5, ds_max=2.0)
    cyc = cycle_settings or CycleSettings()
    ip = problem.index(param)
    p = np.array(p, dtype=float)
    n = problem.n
    mesh = CollocationMesh.uniform(cyc.ntst, cyc.ncol)
    disc = Discretisation(problem, p, ip, mesh)
    tt = np.append(tau, 1.0)
    XX = np.vstack([X, X[:1]])
    U = np.array([np.interp(mesh.nodes, tt, XX[:, i]) for i in range(n)]).T
    y0 = np.concatenate([U.ravel(), [T, p[ip]]])
    disc.set_reference(y0)
    t0 = np.zeros(y0.size)
    t0[-1] = 1.0 if direction >= 0 else -1.0
    res, st = _run(problem, disc, y0, t0, settings, cyc, from_hopf=False, progress=progress,
                   label=param)
    return _assemble(problem, disc, res, st, p, param, cyc, None)
