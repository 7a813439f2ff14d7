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
* BT (Bogdanov-Takens) - w.

A curve ends when it leaves the window, closes on itself (recognised as closed), or fails
(with the message).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .branch import BranchMixin
from .equilibria import (_central_differences, _jac, first_lyapunov_coefficient,
                         match_eigenvalues)
from .errors import ParameterError
from .io import TRANSIENT
from .palc import PALCProblem, palc, point_counter
from .points import Codim2Point, HopfPoint
from .settings import ContinuationSettings, Status, Window

__all__ = ["Window", "Codim2Point", "HopfCurve", "hopf_curve"]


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
        Angular frequency of the critical pair [rad per time unit of the problem].
    lyapunov : ndarray (M,)
        First Lyapunov coefficient along the curve.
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
    """

    _along = ("a", "b", "x", "omega", "lyapunov")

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

    @property
    def freq_hz(self) -> np.ndarray:
        """Frequency of the critical pair [cycles per time unit of the problem]."""
        return self.omega / (2 * math.pi)

    def _columns(self) -> dict[str, np.ndarray]:
        a, b = self.param_names
        return {a: self.a, b: self.b, "freq_hz": self.freq_hz, "lyapunov": self.lyapunov}


def _critical_split(ev: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the critical pair (nearest +-i omega) and of the others."""
    i1 = int(np.argmin(np.abs(ev - 1j * omega)))
    i2 = int(np.argmin(np.abs(ev + 1j * omega) + (np.arange(ev.size) == i1) * 1e300))
    others = np.array([k for k in range(ev.size) if k not in (i1, i2)], dtype=int)
    return np.array([i1, i2]), others


def hopf_curve(hopf: HopfPoint, params: tuple[str, str], *,
               settings: ContinuationSettings | None = None, direction: int = 1,
               progress: bool = False, problem=None) -> HopfCurve:
    """Follow the Hopf curve through ``hopf`` in the parameters ``params = (a, b)`` in one
    direction (the worker of :func:`~continuation.continuation` for
    ``continuation(hopf_point, (a, b))``).

    Parameters
    ----------
    hopf : HopfPoint
        A located Hopf point (bound to its problem, or pass ``problem``).
    params : (str, str)
        The two free parameters.
    settings : ContinuationSettings
        Must give ``window`` (the rectangle in (a, b)); steps are fractions of it (kind
        ``hopf_curve``: ds = 0.005, ds_max = 0.01, max_steps = 4000).
    direction : {+1, -1}
        Initial direction (in b).
    progress : bool
        Show a progress bar.
    """
    problem = problem or hopf.problem
    settings = (settings or ContinuationSettings()).resolved("hopf_curve")
    window = settings.window
    if window is None:
        raise ParameterError("a Hopf curve needs settings.window = Window(a_min, a_max, b_min, "
                             "b_max)")
    ds_max, max_steps = settings.ds_max, settings.max_steps
    n = problem.n
    ia, ib = problem.index(params[0]), problem.index(params[1])
    p = np.array(hopf.p, dtype=float)
    sa, sb = window.scales
    q0 = hopf.q * np.exp(-1j * np.angle(hopf.q[np.argmax(np.abs(hopf.q))]))
    state = {"c": q0.real / float(q0.real @ q0.real), "ref_ev": None, "start": None,
             "left": False, "stop": None, "prev_side": None, "steps": 0}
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
        vals = np.concatenate([[l1, abs(om)], hh, zh])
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
        if state["start"] is None:
            state["start"] = (a, b)
            return
        if not window.contains(a, b):
            state["stop"] = f"left the window at ({params[0]}, {params[1]}) = ({a:.6g}, {b:.6g})"
            return
        da = (a - state["start"][0]) / sa
        db = (b - state["start"][1]) / sb
        dist = math.hypot(da, db)
        if dist > 5 * ds_max:
            state["left"] = True
        elif state["left"] and dist < 1.5 * ds_max:
            state["stop"] = "the curve closed on itself"
            state["closed"] = True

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
    # drop a last point outside the window (kept only to know where it left)
    if pts and not window.contains(pts[-1].y[-2], pts[-1].y[-1]) and len(pts) > 1:
        last_out = pts[-1]
        pts = pts[:-1]
    else:
        last_out = None
    Z = np.array([pt.y for pt in pts])
    specials = []
    for e in res.events:
        if e.index >= len(pts) + (1 if last_out is not None else 0):
            continue
        z = e.point.y
        x, om, vr, vi, q = unpack(z)
        if not window.contains(z[-2], z[-1]):
            continue
        freq2 = math.nan
        if e.name == "HH":
            ev = e.point.aux["ev"]
            _, others = _critical_split(ev, abs(om))
            sec = ev[others]
            sec = sec[sec.imag > 0]
            k2 = int(np.argmin(np.abs(sec.real))) if sec.size else None
            if k2 is not None:
                freq2 = float(abs(sec[k2].imag) / (2 * math.pi))
        specials.append(Codim2Point(type=e.name, a=float(z[-2]), b=float(z[-1]),
                                    index=min(e.index, len(pts) - 1),
                                    freq_hz=abs(om) / (2 * math.pi), freq2_hz=freq2,
                                    lyapunov=float(e.point.aux["l1"]), located=e.converged))
    msg = res.message
    status = res.status
    if state["stop"] and status is not Status.INTERRUPTED:
        status, msg = Status.COMPLETED, state["stop"]
    return HopfCurve(param_names=tuple(params), p=p, a=Z[:, -2], b=Z[:, -1], x=Z[:, :n],
                     omega=np.abs(Z[:, n]), lyapunov=np.array([pt.aux["l1"] for pt in pts]),
                     special_points=tuple(specials), closed=bool(state.get("closed", False)),
                     status=status, message=msg, settings=settings, problem=problem)
