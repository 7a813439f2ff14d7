"""Two-parameter continuation of Hopf points, with detection of codimension-two points.

A Hopf curve in the plane of two parameters (a, b) is followed on the standard defining system

    f(x; a, b) = 0,   J v_r + w v_i = 0,   J v_i - w v_r = 0,   c^T v_r = 1,   c^T v_i = 0

(3n + 2 equations in x, w, v_r, v_i, a, b) by pseudo-arclength continuation, the arclength
measured in the parameters scaled by their windows. The normalisation vector c is reset to the
current v_r after every step (and v rotated so the point satisfies the new normalisation
exactly), so it never degenerates.

Test functions along the curve:

* DH (degenerate Hopf / Bautin) - the first Lyapunov coefficient l1;
* HH (double Hopf)  - Re s of every other complex eigenvalue pair (tracked by continuity);
* ZH (fold-Hopf / zero-Hopf) - every real eigenvalue;
* BT (Bogdanov-Takens) - see below.

Through a Bogdanov-Takens point the frequency w goes to zero like the square root of the
distance, and on the system above the Hopf curve then meets the fold curve (w = 0, v_i = 0)
at a branch point. So where w falls below :data:`KAPPA_SWITCH` times the largest w met on the
curve, the curve is continued on the system in kappa = w^2 (MatCont's; :mod:`._kappa`)

    f(x; a, b) = 0,   (f_x^2 + kappa I) v = 0,   c1^T v = 1,   c2^T v = 0

(2n + 2 equations in x, kappa, v, a, b), which is regular at BT and goes on through it onto
the neutral-saddle part (kappa < 0: real eigenvalues +-sqrt(-kappa); those points have omega
= nan, no Lyapunov coefficient, and are flagged by ``neutral_saddle``). On it the tests are
BT - kappa, ZH - the product of the eigenvalues other than the critical pair, HH - Re s of
the other complex pairs, DH - l1 (the last three only where kappa > 0). A BT point is polished
by Newton's method on the curve system with kappa = 0; a ZH point on the curve system with
its test = 0; ``located`` says whether that converged. Far from BT nothing
changes: the curve stays on the system in w.

A curve ends when it leaves the window, closes on itself (recognised as closed), or fails
(with the message).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _kappa
from ._curve_watch import CurveWatch
from .branch import BranchMixin
from .equilibria import (_central_differences, _jac, first_lyapunov_coefficient,
                         match_eigenvalues)
from .errors import ParameterError
from .io import TRANSIENT
from .palc import PALCProblem, palc, point_counter
from .points import Codim2Point, HopfPoint
from .settings import ContinuationSettings, Status, Window

__all__ = ["Window", "Codim2Point", "HopfCurve", "hopf_curve", "KAPPA_SWITCH"]

#: A Hopf curve leaves the system in w for the one in kappa = w^2 where w falls below this
#: fraction of the largest w met on the curve so far (the approach to a BT point).
KAPPA_SWITCH = 0.1


@dataclass(frozen=True, repr=False)
class HopfCurve(BranchMixin):
    """A curve of Hopf points in two parameters.

    Attributes
    ----------
    param_names : tuple of str
        (a, b).
    p : ndarray
        Full parameter vector (others fixed).
    a, b : ndarray (M,)
        The curve.
    x : ndarray (M, n)
        Equilibria.
    omega : ndarray (M,)
        Angular frequency of the critical pair [rad per time unit of the problem]; nan on
        the neutral-saddle part.
    lyapunov : ndarray (M,)
        First Lyapunov coefficient along the curve (nan on the neutral-saddle part).
    special_points : tuple of Codim2Point
        HH, DH, BT, ZH points.
    closed : bool
        The curve closed on itself.
    status : Status
        How it ended.
    message : str
        How it ended, and where.
    settings : ContinuationSettings
        The resolved settings (window included).
    problem : ODEProblem or None
        The problem (transient: not saved).
    kappa : ndarray (M,)
        omega^2 where the pair is +-i omega; -s^2 on the neutral-saddle part, where the pair
        is real, +-s [1 / time unit^2]. (Filled from omega for files saved without it.)
    """

    _along = ("a", "b", "x", "omega", "lyapunov", "kappa")

    param_names: tuple[str, str]
    p: np.ndarray
    a: np.ndarray
    b: np.ndarray
    x: np.ndarray
    omega: np.ndarray
    lyapunov: np.ndarray
    special_points: tuple[Codim2Point, ...]
    closed: bool
    status: Status
    message: str
    settings: ContinuationSettings = field(default_factory=ContinuationSettings)
    problem: Any = field(default=None, compare=False, repr=False, metadata=TRANSIENT)
    #: how to rebuild the problem after loading (see :mod:`.registry`); set from ``problem``
    problem_spec: str = field(default="", compare=False, repr=False)
    #: floating-point warnings numpy raised inside the problem's own functions during the
    #: run (e.g. ``"overflow (49 times)"``), collected instead of printed; () for none (and
    #: for files written before the field existed)
    warnings: tuple[str, ...] = field(default=())
    kappa: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.kappa is None:
            object.__setattr__(self, "kappa", np.asarray(self.omega, float) ** 2)
        super().__post_init__()

    @property
    def freq_hz(self) -> np.ndarray:
        """Frequency of the critical pair [cycles per time unit of the problem]."""
        return self.omega / (2 * math.pi)

    @property
    def neutral_saddle(self) -> np.ndarray:
        """Per point: on the neutral-saddle part (kappa < 0: a real pair +-s, not a Hopf
        point; omega and the Lyapunov coefficient are nan there)."""
        return np.asarray(self.kappa) < 0

    def _columns(self) -> dict[str, np.ndarray]:
        a, b = self.param_names
        cols = {a: self.a, b: self.b, "freq_hz": self.freq_hz, "lyapunov": self.lyapunov}
        if np.any(self.neutral_saddle):
            cols["neutral_saddle"] = self.neutral_saddle
        return cols


def _critical_split(ev: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the critical pair (nearest +-i omega) and of the others."""
    i1 = int(np.argmin(np.abs(ev - 1j * omega)))
    i2 = int(np.argmin(np.abs(ev + 1j * omega) + (np.arange(ev.size) == i1) * 1e300))
    others = np.array([k for k in range(ev.size) if k not in (i1, i2)], dtype=int)
    return np.array([i1, i2]), others


def hopf_curve(hopf: HopfPoint | Codim2Point, params: tuple[str, str], *,
               settings: ContinuationSettings | None = None, direction: int = 1,
               progress: bool = False, problem=None) -> HopfCurve:
    """Follow the Hopf curve through ``hopf`` in the parameters ``params = (a, b)`` in one
    direction (the worker of :func:`~continuation.continuation` for
    ``continuation(hopf_point, (a, b))``).

    Parameters
    ----------
    hopf : HopfPoint or Codim2Point
        A located Hopf point (bound to its problem, or pass ``problem``), or a BT point of a
        fold or Hopf curve (then the curve starts on the system in kappa, ``direction`` +1
        towards the Hopf part, kappa > 0, -1 towards the neutral-saddle part).
    params : (str, str)
        The two free parameters.
    settings : ContinuationSettings
        Must give ``window`` (the rectangle in (a, b)); steps are fractions of it (kind
        ``hopf_curve``: ds = 0.005, ds_max = 0.01, max_steps = 4000).
    direction : {+1, -1}
        Initial direction (in b; from a BT point: in kappa).
    progress : bool
        Show a progress bar.
    """
    problem = problem or hopf.problem
    if isinstance(hopf, Codim2Point):
        return _hopf_curve_from_bt(hopf, params, settings=settings, direction=direction,
                                   progress=progress, problem=problem)
    settings = (settings or ContinuationSettings()).resolved("hopf_curve")
    window = settings.window_or_raise("a Hopf curve")
    ds_max, max_steps = settings.ds_max, settings.max_steps
    n = problem.n
    ia, ib = problem.index(params[0]), problem.index(params[1])
    p = np.array(hopf.p, dtype=float)
    sa, sb = window.scales
    q0 = hopf.q * np.exp(-1j * np.angle(hopf.q[np.argmax(np.abs(hopf.q))]))
    state = {"c": q0.real / float(q0.real @ q0.real), "ref_ev": None, "start": None,
             "left": False, "stop": None, "prev_side": None, "steps": 0, "om_max": 0.0,
             "handover": None}
    # unknowns z = (x, w, vr, vi, a, b); weights: parameters in window units
    w = np.concatenate([np.full(n, 1e-10), [1e-10], np.full(2 * n, 1e-10),
                        [1.0 / sa ** 2, 1.0 / sb ** 2]])
    N = 3 * n + 3

    def unpack(z: np.ndarray):
        q = p.copy()
        q[ia], q[ib] = z[-2], z[-1]
        return z[:n], z[n], z[n + 1:2 * n + 1], z[2 * n + 1:3 * n + 1], q

    def residual_jacobian(z: np.ndarray):
        x, om, vr, vi, q = unpack(z)
        problem.check_parameters(q)
        c = state["c"]
        F, Jb = problem.f_fx(x[None, :], q)
        J = Jb[0]
        G = np.concatenate([F[0], J @ vr + om * vi, J @ vi - om * vr, [c @ vr - 1.0, c @ vi]])
        M = np.zeros((3 * n + 2, N))
        M[:n, :n] = J
        scale_x = 1e-6 * max(1e-3, float(np.max(np.abs(x))))
        # f_x at x +- scale_x e_k for every k from one model call
        eye = np.eye(n)
        dJx = _central_differences(
            problem.fx(np.concatenate([x + scale_x * eye, x - scale_x * eye]), q), scale_x)
        for k in range(n):
            M[n:2 * n, k] = dJx[k] @ vr
            M[2 * n:3 * n, k] = dJx[k] @ vi
        M[n:2 * n, n] = vi
        M[2 * n:3 * n, n] = -vr
        M[n:2 * n, n + 1:2 * n + 1] = J
        M[n:2 * n, 2 * n + 1:3 * n + 1] = om * np.eye(n)
        M[2 * n:3 * n, n + 1:2 * n + 1] = -om * np.eye(n)
        M[2 * n:3 * n, 2 * n + 1:3 * n + 1] = J
        M[3 * n, n + 1:2 * n + 1] = c
        M[3 * n + 1, 2 * n + 1:3 * n + 1] = c
        for col, ip in ((N - 2, ia), (N - 1, ib)):
            M[:n, col] = problem.fp(x[None, :], q, ip)[0]
            h = 1e-6 * max(1.0, abs(q[ip]))
            qp, qm = q.copy(), q.copy()
            qp[ip] += h
            qm[ip] -= h
            dJp = (_jac(problem, x, qp) - _jac(problem, x, qm)) / (2 * h)
            M[n:2 * n, col] = dJp @ vr
            M[2 * n:3 * n, col] = dJp @ vi
        return G, M

    def solve(DF, t, rhs):
        return np.linalg.solve(np.vstack([DF, w * t]), rhs)

    def tests(z, DF, t):
        x, om, vr, vi, q = unpack(z)
        J = DF[:n, :n]
        ev = np.linalg.eigvals(J)
        if state["ref_ev"] is not None:
            ev = match_eigenvalues(state["ref_ev"], ev)
        _, others = _critical_split(ev, abs(om))
        hh = np.full(n, np.nan)
        zh = np.full(n, np.nan)
        for k in others:
            s = ev[k]
            if abs(s.imag) > 1e-7 * max(1.0, abs(s)):
                if s.imag > 0:
                    hh[k] = s.real
            else:
                zh[k] = s.real
        qv = vr + 1j * vi
        qv = qv / np.linalg.norm(qv)
        try:
            l1 = first_lyapunov_coefficient(problem, x, q, abs(om), qv) if abs(om) > 1e-9 \
                else math.nan
        except np.linalg.LinAlgError:
            l1 = math.nan
        # BT is not tested here: w only touches zero there (the curve goes over to the system
        # in kappa before, see on_accept)
        vals = np.concatenate([[l1, math.nan], hh, zh])
        return vals, {"ev": ev, "l1": l1}

    def accept(z, DF):
        # renormalise with c = current v_r
        x, om, vr, vi, q = unpack(z)
        c_new = vr / float(vr @ vr)
        v = vr + 1j * vi
        alpha = c_new @ v
        v = v / alpha
        state["c"] = c_new
        z = z.copy()
        z[n + 1:2 * n + 1] = v.real
        z[2 * n + 1:3 * n + 1] = v.imag
        state["steps"] += 1
        return z

    def on_accept(pt):
        state["ref_ev"] = pt.aux["ev"]
        a, b = pt.y[-2], pt.y[-1]
        om = float(pt.y[n])
        om_prev = state.get("om_last", om)
        state["om_last"] = om
        state["om_max"] = max(state["om_max"], abs(om))
        first = state["start"] is None
        if first:
            state["start"] = (a, b)
        watch(a, b, pt.t)
        if first:
            return
        if state["stop"] is None and om < KAPPA_SWITCH * state["om_max"]:
            # approaching omega = 0 (a BT point): go on with the system in kappa, from this
            # point if it still is one of the Hopf curve, else (a step onto the fold curve,
            # omega ~ 0, or onto its mirror image, omega < 0) from the one before
            state["handover"] = "this" if om > 0.25 * om_prev else "previous"
            state["stop"] = "handover"

    watch = _watcher(window, params, ds_max, state)

    z0 = np.concatenate([hopf.x, [hopf.omega], q0.real / (state["c"] @ q0.real),
                         q0.imag / (state["c"] @ q0.real), [p[ia], p[ib]]])
    # direction: along b
    t0 = np.zeros(N)
    t0[-1] = (1.0 if direction >= 0 else -1.0) * sb
    prob = PALCProblem(residual_jacobian=residual_jacobian, solve=solve, weights=w,
                       param_index=N - 1, tests=tests,
                       test_names=("DH", "BT") + ("HH",) * n + ("ZH",) * n, accept=accept,
                       describe=lambda z: f"({params[0]}, {params[1]}) = ({z[-2]:.6g}, "
                                          f"{z[-1]:.6g})",
                       on_accept=on_accept)
    bar, cb = point_counter(progress, max_steps, f"Hopf curve in ({params[0]}, {params[1]})")
    try:
        res = palc(prob, z0, t0, settings, progress=cb, stop=lambda: state["stop"])
    finally:
        if bar is not None:
            bar.close()
    pts = res.points
    events = list(res.events)
    status, msg = res.status, res.message
    rows = [(pt.y[-2], pt.y[-1], pt.y[:n], abs(pt.y[n]), pt.aux["l1"], pt.y[n] ** 2)
            for pt in pts]
    specials = [s for s in (_omega_special(e, unpack, params, window) for e in events)
                if s is not None]
    if state["handover"] is not None:
        h = len(pts) - 1 if state["handover"] == "this" else len(pts) - 2
        state["stop"] = None
        x, om, vr, vi, q = unpack(pts[h].y)
        sys = _kappa.KappaSystem(problem, p, ia, ib, c1=np.zeros(n), c2=np.zeros(n))
        zk = sys.renormalise(sys.pack(x, om * om, vr, q[ia], q[ib]), _jac(problem, x, q))
        tk = np.zeros(sys.size)
        tk[-2:] = pts[h].t[-2:]
        rows, specials = rows[:h], [s for s in specials if s.index < h]
        left = max_steps - h
        res2 = _kappa_phase(sys, zk, tk, settings.replace(max_steps=max(left, 1)), params,
                            window, w[-2:], watch, state, progress)
        krows, kspecials = _kappa_rows(sys, res2, params, window, problem)
        rows += krows
        specials += [dataclasses.replace(s, index=s.index + h) for s in kspecials]
        status, msg = res2.status, res2.message
        a_h, b_h = pts[h].y[-2], pts[h].y[-1]
        msg = (f"{msg} (on the system in kappa = omega^2 from ({params[0]}, {params[1]}) = "
               f"({a_h:.6g}, {b_h:.6g}), where omega fell below {KAPPA_SWITCH:g} x its "
               "largest value)")
    # drop a last point outside the window (kept only to know where it left)
    if len(rows) > 1 and not window.contains(rows[-1][0], rows[-1][1]):
        rows = rows[:-1]
    specials = [dataclasses.replace(s, index=min(s.index, len(rows) - 1)) for s in specials]
    if state["stop"] and state["stop"] != "handover" and status is not Status.INTERRUPTED:
        status, msg = Status.COMPLETED, state["stop"]
    return _curve(params, p, rows, specials, bool(state.get("closed", False)), status, msg,
                  settings, problem)


def _watcher(window: Window, params: tuple[str, str], ds_max: float, state: dict):
    """watch(a, b, t): the curve's stop rules (:class:`._curve_watch.CurveWatch`), its verdict
    copied into ``state`` ("stop", "closed") - the same rules in both systems."""
    cw = CurveWatch(window, params, ds_max)

    def watch(a: float, b: float, t: np.ndarray | None = None) -> None:
        cw(a, b, t)
        if cw.stop is not None:
            state["stop"] = cw.stop
            state["closed"] = cw.closed
    return watch


def _omega_special(e, unpack, params: tuple[str, str], window: Window) -> Codim2Point | None:
    """The Codim2Point of an event on the system in omega (None outside the window)."""
    z = e.point.y
    x, om, vr, vi, q = unpack(z)
    if not window.contains(z[-2], z[-1]):
        return None
    freq2 = math.nan
    if e.name == "HH":
        ev = e.point.aux["ev"]
        _, others = _critical_split(ev, abs(om))
        sec = ev[others]
        sec = sec[sec.imag > 0]
        k2 = int(np.argmin(np.abs(sec.real))) if sec.size else None
        if k2 is not None:
            freq2 = float(abs(sec[k2].imag) / (2 * math.pi))
    return Codim2Point(type=e.name, a=float(z[-2]), b=float(z[-1]), index=e.index,
                       freq_hz=abs(om) / (2 * math.pi), freq2_hz=freq2,
                       lyapunov=float(e.point.aux["l1"]), located=e.converged,
                       x=np.array(x, float), p=q.copy(), param_names=tuple(params))


def _curve(params, p, rows, specials, closed, status, msg, settings, problem) -> HopfCurve:
    """The HopfCurve of rows (a, b, x, omega, l1, kappa)."""
    a = np.array([r[0] for r in rows], float)
    b = np.array([r[1] for r in rows], float)
    x = np.array([r[2] for r in rows], float)
    om = np.array([r[3] for r in rows], float)
    l1 = np.array([r[4] for r in rows], float)
    kappa = np.array([r[5] for r in rows], float)
    return HopfCurve(param_names=tuple(params), p=p, a=a, b=b, x=x, omega=om, lyapunov=l1,
                     special_points=tuple(specials), closed=closed, status=status,
                     message=msg, settings=settings, problem=problem, kappa=kappa)


def _kappa_phase(sys: _kappa.KappaSystem, z0: np.ndarray, t0: np.ndarray,
                 settings: ContinuationSettings, params: tuple[str, str], window: Window,
                 w_ab: np.ndarray, watch, state: dict, progress: bool, keep_t0: bool = False):
    """Continue the Hopf curve on the system in kappa from z0 along t0 (PALC; the same
    arclength weights, window and closure rules as the system in omega)."""
    n = sys.n
    N = sys.size
    w = np.concatenate([np.full(2 * n + 1, 1e-10), w_ab])
    ref = {"ev": state.get("ref_ev")}

    def tests(z, DF, t):
        return sys.point_tests(z, DF[:n, :n], ref["ev"])

    def accept(z, DF):
        return sys.renormalise(z, DF[:n, :n])

    def on_accept(pt):
        ref["ev"] = pt.aux["ev"]
        a, b = pt.y[-2], pt.y[-1]
        if state["start"] is None:
            state["start"] = (a, b)
        watch(a, b, pt.t)

    def solve(DF, t, rhs):
        return np.linalg.solve(np.vstack([DF, w * t]), rhs)

    prob = PALCProblem(residual_jacobian=sys.residual_jacobian, solve=solve, weights=w,
                       param_index=N - 1, tests=tests, test_names=sys.test_names(),
                       accept=accept,
                       describe=lambda z: f"({params[0]}, {params[1]}) = ({z[-2]:.6g}, "
                                          f"{z[-1]:.6g})",
                       on_accept=on_accept)
    bar, cb = point_counter(progress, settings.max_steps,
                            f"Hopf curve (kappa) in ({params[0]}, {params[1]})")
    try:
        return palc(prob, z0, t0, settings, progress=cb, stop=lambda: state["stop"])
    finally:
        if bar is not None:
            bar.close()


def _kappa_rows(sys: _kappa.KappaSystem, res, params: tuple[str, str], window: Window,
                problem) -> tuple[list, list]:
    """The curve's rows (a, b, x, omega, l1, kappa) and Codim2Points of a run on the system
    in kappa; BT and ZH points polished by Newton's method (``located`` = it converged)."""
    n = sys.n
    rows = []
    for pt in res.points:
        x, kappa, v, q = sys.unpack(pt.y)
        om = math.sqrt(kappa) if kappa >= 0 else math.nan
        rows.append((pt.y[-2], pt.y[-1], x.copy(), om, pt.aux["l1"], kappa))
    specials = []
    for e in res.events:
        z = e.point.y
        if not window.contains(z[-2], z[-1]):
            continue
        located = e.converged
        aux = e.point.aux
        if e.name in ("BT", "ZH"):
            if e.name == "BT":
                e_k = np.zeros(sys.size)
                e_k[n] = 1.0
                zz, ok = sys.polish(z, lambda y: y[n], grad=lambda y: e_k)
            else:
                zz, ok = sys.polish(z, lambda y: _zh_value(sys, y))
            close = np.max(np.abs(zz[-2:] - z[-2:]) / np.asarray(window.scales)) < 1e-3
            if ok and close:
                z, located = zz, True
                _, M = sys.residual_jacobian(z)
                _, aux = sys.point_tests(z, M[:n, :n], e.point.aux["ev"])
            else:
                located = False
        x, kappa, v, q = sys.unpack(z)
        om = math.sqrt(kappa) if kappa > 0 else 0.0
        freq2 = math.nan
        ev = aux["ev"]
        if e.name == "HH":
            _, others = _kappa.critical_pair(ev, kappa)
            sec = ev[others]
            sec = sec[sec.imag > 0]
            if sec.size:
                freq2 = float(abs(sec[int(np.argmin(np.abs(sec.real)))].imag) / (2 * math.pi))
        specials.append(Codim2Point(type=e.name, a=float(z[-2]), b=float(z[-1]),
                                    index=e.index, freq_hz=om / (2 * math.pi),
                                    freq2_hz=freq2,
                                    lyapunov=float(aux["l1"]) if e.name != "BT" else math.nan,
                                    located=bool(located), x=np.array(x, float), p=q.copy(),
                                    param_names=tuple(params)))
    return rows, specials


def _zh_value(sys: _kappa.KappaSystem, z: np.ndarray) -> float:
    """The ZH test (product of the eigenvalues off the critical pair) at z."""
    x, kappa, v, q = sys.unpack(z)
    ev = np.linalg.eigvals(_jac(sys.problem, x, q))
    _, others = _kappa.critical_pair(ev, kappa)
    return float(np.prod(ev[others]).real)


def _hopf_curve_from_bt(bt: Codim2Point, params: tuple[str, str], *,
                        settings: ContinuationSettings | None, direction: int,
                        progress: bool, problem) -> HopfCurve:
    """The Hopf curve (with its neutral-saddle part) from a Bogdanov-Takens point, on the
    system in kappa, towards kappa > 0 for direction +1."""
    if bt.type != "BT":
        raise ParameterError(f"a Hopf curve starts at a Hopf point or a 'BT' point, not at a "
                             f"{bt.type!r} point")
    settings = (settings or ContinuationSettings()).resolved("hopf_curve")
    window = settings.window_or_raise("a Hopf curve")
    n = problem.n
    ia, ib = problem.index(params[0]), problem.index(params[1])
    p = np.array(bt.p, dtype=float)
    if p.size != len(problem.param_names) or np.asarray(bt.x).size != n:
        raise ParameterError("this BT point carries no state and parameter vector (it was "
                             "not found on a curve of this engine's kind)")
    x = np.array(bt.x, float)
    A = _jac(problem, x, p)
    # v: half way between the eigenvector e1 of the double zero and the other direction of
    # the generalised null plane - not e1 itself: with c2^T e1 = 0 a second solution curve
    # of the system (kappa = -s^2 for a simple real eigenvalue s) would pass through the start
    _, _, Vt = np.linalg.svd(A)
    e1 = Vt[-1]
    _, e2 = _kappa.null_plane(A @ A, e1)
    v = (e1 + e2) / math.sqrt(2.0)
    sys = _kappa.KappaSystem(problem, p, ia, ib, c1=np.zeros(n), c2=np.zeros(n))
    z0 = sys.renormalise(sys.pack(x, 0.0, v, p[ia], p[ib]), A)
    sa, sb = window.scales
    _, M = sys.residual_jacobian(z0)
    # the tangent: the null vector of the curve system's Jacobian, kappa increasing for +1
    _, _, Vt = np.linalg.svd(M)
    t0 = Vt[-1]
    if t0[n] * (1.0 if direction >= 0 else -1.0) < 0:
        t0 = -t0
    state = {"start": None, "left": False, "stop": None, "ref_ev": None}
    watch = _watcher(window, params, settings.ds_max, state)

    res = _kappa_phase(sys, z0, t0, settings, params, window,
                       np.array([1.0 / sa ** 2, 1.0 / sb ** 2]), watch, state, progress)
    rows, specials = _kappa_rows(sys, res, params, window, problem)
    # the start is the BT point itself: not reported again as a point of the curve
    specials = [s for s in specials if not (s.type == "BT" and s.index <= 1 and math.hypot(
        (s.a - bt.a) / sa, (s.b - bt.b) / sb) < 1e-6)]
    if len(rows) > 1 and not window.contains(rows[-1][0], rows[-1][1]):
        rows = rows[:-1]
    specials = [dataclasses.replace(s, index=min(s.index, len(rows) - 1)) for s in specials]
    status, msg = res.status, res.message
    if state["stop"] and status is not Status.INTERRUPTED:
        status, msg = Status.COMPLETED, state["stop"]
    return _curve(params, p, rows, specials, bool(state.get("closed", False)), status, msg,
                  settings, problem)
