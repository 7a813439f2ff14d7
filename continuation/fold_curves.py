"""Two-parameter continuation of folds of equilibria, with cusp, Bogdanov-Takens and zero-Hopf
points.

A fold curve in the plane of two parameters (a, b) is followed on the standard extended system

    f(x; a, b) = 0,   A v = 0,   c^T v = 1,        A = f_x(x; a, b)

(2n + 1 equations in x, v, a, b) by pseudo-arclength continuation. The arclength is measured
in the parameters scaled by their window and in the state scaled by its size at the start (so
that the curve passes a cusp, where its projection on (a, b) turns back with zero speed);
c is reset to v / |v| after every step. Derivatives of f_x along states and parameters are
central differences of the problem's f_x (steps 1e-6 relative).

Test functions along the curve, with w the left null vector of A (unit, oriented by
continuity from the start):

* CP (cusp) - w^T B(v, v), B the second derivative of f (the quadratic normal-form coefficient
  a = w^T B(v, v) / (2 w^T v) vanishes; B(v, v) by central differences of f_x along v);
* BT (Bogdanov-Takens) - w^T v (zero where the zero eigenvalue becomes double: left and right
  null vectors of a Jordan block are orthogonal);
* ZH (zero-Hopf) - the product of lambda_i + lambda_j over the pairs of the eigenvalues other
  than the fold's zero (the determinant of the bialternate product of the rest): zero where a
  pair +-i omega appears; a zero from a real pair +-s (a neutral saddle, not a bifurcation) is
  not reported. Only for n >= 3.

Every located point is polished by Newton's method on the fold system with its test = 0;
``located`` says whether that converged. A curve ends when it leaves the window, closes on
itself, or fails (with the message). Settings: those of the kind ``hopf_curve`` (steps as
fractions of the window).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._curve_watch import CurveWatch
from ._kappa import polish_with_test
from .branch import BranchMixin
from .equilibria import _central_differences, _jac, match_eigenvalues
from .errors import ParameterError
from .io import TRANSIENT
from .palc import PALCProblem, palc, point_counter
from .points import Codim2Point, EquilibriumPoint
from .settings import ContinuationSettings, Status

__all__ = ["FoldCurve", "fold_curve"]


@dataclass(frozen=True, repr=False)
class FoldCurve(BranchMixin):
    """A curve of folds of equilibria in two parameters.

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
    eigenvalues : ndarray (M, n) complex
        Eigenvalues of f_x (one is zero).
    normal_form_a : ndarray (M,)
        The quadratic coefficient a = w^T B(v, v) / (2 w^T v) of the fold's normal form
        x' = beta + a x^2 (|v| = 1); zero at a cusp, infinite at a BT point.
    special_points : tuple of Codim2Point
        CP, BT, ZH points.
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

    _along = ("a", "b", "x", "eigenvalues", "normal_form_a")

    param_names: tuple[str, str]
    p: np.ndarray
    a: np.ndarray
    b: np.ndarray
    x: np.ndarray
    eigenvalues: np.ndarray
    normal_form_a: np.ndarray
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

    def _columns(self) -> dict[str, np.ndarray]:
        a, b = self.param_names
        return {a: self.a, b: self.b, "normal_form_a": self.normal_form_a}


class _FoldSystem:
    """The fold system of ``problem`` at parameters ``p`` with free ``ia``, ``ib``."""

    def __init__(self, problem, p: np.ndarray, ia: int, ib: int, c: np.ndarray) -> None:
        self.problem, self.p, self.ia, self.ib, self.c = problem, p, ia, ib, c
        self.n = problem.n
        self.size = 2 * self.n + 2
        self.w_ref: np.ndarray | None = None
        self.ev_ref: np.ndarray | None = None

    def unpack(self, z: np.ndarray):
        n = self.n
        q = self.p.copy()
        q[self.ia], q[self.ib] = z[-2], z[-1]
        return z[:n], z[n:2 * n], q

    def residual_jacobian(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        problem, n = self.problem, self.n
        x, v, q = self.unpack(z)
        problem.check_parameters(q)
        F, Jb = problem.f_fx(x[None, :], q)
        A = Jb[0]
        G = np.concatenate([F[0], A @ v, [self.c @ v - 1.0]])
        M = np.zeros((2 * n + 1, self.size))
        M[:n, :n] = A
        hx = 1e-6 * max(1e-3, float(np.max(np.abs(x))))
        eye = np.eye(n)
        dJx = _central_differences(
            problem.fx(np.concatenate([x + hx * eye, x - hx * eye]), q), hx)
        for k in range(n):
            M[n:2 * n, k] = dJx[k] @ v
        M[n:2 * n, n:2 * n] = A
        M[2 * n, n:2 * n] = self.c
        for col, ip in ((self.size - 2, self.ia), (self.size - 1, self.ib)):
            M[:n, col] = problem.fp(x[None, :], q, ip)[0]
            h = 1e-6 * max(1.0, abs(q[ip]))
            qp, qm = q.copy(), q.copy()
            qp[ip] += h
            qm[ip] -= h
            M[n:2 * n, col] = (problem.fx(x[None, :], qp)[0]
                               - problem.fx(x[None, :], qm)[0]) @ v / (2 * h)
        return G, M

    def left_vector(self, A: np.ndarray) -> np.ndarray:
        """The unit left null vector of A, oriented along the reference."""
        U, _, _ = np.linalg.svd(A)
        w = U[:, -1]
        if self.w_ref is not None and w @ self.w_ref < 0:
            w = -w
        return w

    def quantities(self, z: np.ndarray, A: np.ndarray | None = None) -> dict:
        """Eigenvalues, w, the three test values and the normal-form coefficient at z."""
        n = self.n
        x, v, q = self.unpack(z)
        if A is None:
            A = _jac(self.problem, x, q)
        w = self.left_vector(A)
        vn = v / np.linalg.norm(v)
        h = 1e-4 * max(1.0, float(np.max(np.abs(x))))
        Jp = self.problem.fx(np.stack([x + h * vn, x - h * vn]), q)
        Bvv = (Jp[0] - Jp[1]) @ vn / (2 * h)
        wBvv = float(w @ Bvv)
        wv = float(w @ vn)
        ev = np.linalg.eigvals(A)
        if self.ev_ref is not None and self.ev_ref.size == ev.size:
            ev = match_eigenvalues(self.ev_ref, ev)
        zh = math.nan
        if n >= 3:
            k0 = int(np.argmin(np.abs(ev)))
            rest = np.delete(ev, k0)
            i, j = np.triu_indices(rest.size, 1)
            zh = float(np.prod(rest[i] + rest[j]).real)
        a_nf = 0.5 * wBvv / wv if wv != 0.0 else math.inf
        return {"ev": ev, "w": w, "cp": wBvv, "bt": wv, "zh": zh, "a": a_nf}

    def tests(self, z: np.ndarray, DF: np.ndarray, t: np.ndarray):
        d = self.quantities(z, DF[:self.n, :self.n])
        return np.array([d["cp"], d["bt"], d["zh"]]), d

    def accept(self, z: np.ndarray, DF: np.ndarray) -> np.ndarray:
        n = self.n
        v = z[n:2 * n]
        self.c = v / np.linalg.norm(v)
        z = z.copy()
        z[n:2 * n] = self.c
        return z

    def polish(self, z: np.ndarray, key: str, tol: float = 1e-12,
               max_iter: int = 12) -> tuple[np.ndarray, bool]:
        """Newton's method on the fold system with test ``key`` = 0 (gradient by central
        differences). Returns (z, converged)."""
        return polish_with_test(self.residual_jacobian, z,
                                lambda y: self.quantities(y)[key], None, tol, max_iter)


def fold_curve(start: EquilibriumPoint | Codim2Point, params: tuple[str, str], *,
               settings: ContinuationSettings | None = None, direction: int = 1,
               progress: bool = False, problem=None) -> FoldCurve:
    """Follow the fold curve through ``start`` in the parameters ``params = (a, b)`` in one
    direction (the worker of :func:`~continuation.continuation` for
    ``continuation(lp_point, (a, b))`` and ``continuation(bt_point, (a, b), curve="fold")``).

    Parameters
    ----------
    start : EquilibriumPoint or Codim2Point
        An LP point of an equilibrium branch, or a BT point of a curve (bound to its problem,
        or pass ``problem``).
    params : (str, str)
        The two free parameters.
    settings : ContinuationSettings
        Must give ``window`` (the rectangle in (a, b)); steps are fractions of it (the kind
        ``hopf_curve``'s defaults).
    direction : {+1, -1}
        Initial direction (in b).
    progress : bool
        Show a progress bar.
    """
    problem = problem or start.problem
    if isinstance(start, EquilibriumPoint):
        if start.type != "LP":
            raise ParameterError(f"a fold curve starts at an 'LP' point (or a BT point), not at "
                                 f"a {start.type!r} point")
    elif isinstance(start, Codim2Point):
        if start.type != "BT":
            raise ParameterError(f"a fold curve starts at an 'LP' or a 'BT' point, not at a "
                                 f"{start.type!r} point")
        if np.asarray(start.x).size != problem.n:
            raise ParameterError("this BT point carries no state and parameter vector")
    else:
        raise ParameterError(f"a fold curve cannot start at a {type(start).__name__}")
    settings = (settings or ContinuationSettings()).resolved("hopf_curve")
    window = settings.window_or_raise("a fold curve")
    ds_max = settings.ds_max
    n = problem.n
    ia, ib = problem.index(params[0]), problem.index(params[1])
    p = np.array(start.p, dtype=float)
    x0 = np.array(start.x, dtype=float)
    A0 = _jac(problem, x0, p)
    _, _, Vt = np.linalg.svd(A0)
    v0 = Vt[-1]
    sysf = _FoldSystem(problem, p, ia, ib, c=v0.copy())
    sa, sb = window.scales
    xs = max(1.0, float(np.max(np.abs(x0))))
    w = np.concatenate([np.full(n, 1.0 / (n * xs * xs)), np.full(n, 1e-10),
                        [1.0 / sa ** 2, 1.0 / sb ** 2]])
    N = sysf.size
    z0 = np.concatenate([x0, v0, [p[ia], p[ib]]])
    t0 = np.zeros(N)
    t0[-1] = (1.0 if direction >= 0 else -1.0) * sb
    watch = CurveWatch(window, params, ds_max)
    sysf.w_ref = sysf.left_vector(A0)

    def on_accept(pt) -> None:
        sysf.w_ref = pt.aux["w"]
        sysf.ev_ref = pt.aux["ev"]
        watch(pt.y[-2], pt.y[-1], pt.t)

    def solve(DF, t, rhs):
        return np.linalg.solve(np.vstack([DF, w * t]), rhs)

    prob = PALCProblem(residual_jacobian=sysf.residual_jacobian, solve=solve, weights=w,
                       param_index=N - 1, tests=sysf.tests, test_names=("CP", "BT", "ZH"),
                       accept=sysf.accept,
                       describe=lambda z: f"({params[0]}, {params[1]}) = ({z[-2]:.6g}, "
                                          f"{z[-1]:.6g})",
                       on_accept=on_accept)
    bar, cb = point_counter(progress, settings.max_steps,
                            f"fold curve in ({params[0]}, {params[1]})")
    try:
        res = palc(prob, z0, t0, settings, progress=cb, stop=lambda: watch.stop)
    finally:
        if bar is not None:
            bar.close()
    pts = res.points
    if len(pts) > 1 and not window.contains(pts[-1].y[-2], pts[-1].y[-1]):
        pts = pts[:-1]
    specials = []
    key = {"CP": "cp", "BT": "bt", "ZH": "zh"}
    for e in res.events:
        z = e.point.y
        if not window.contains(z[-2], z[-1]):
            continue
        sysf.w_ref, sysf.ev_ref = e.point.aux["w"], e.point.aux["ev"]
        zz, ok = sysf.polish(z, key[e.name])
        if ok and np.max(np.abs(zz[-2:] - z[-2:]) / np.array([sa, sb])) < 1e-3:
            z = zz
        located = bool(ok)
        x, v, q = sysf.unpack(z)
        d = sysf.quantities(z)
        if (isinstance(start, Codim2Point) and e.name == "BT" and e.index <= 1
                and math.hypot((z[-2] - start.a) / sa, (z[-1] - start.b) / sb) < 1e-6):
            continue                    # the start itself
        freq = 0.0
        if e.name == "ZH":
            ev = d["ev"]
            k0 = int(np.argmin(np.abs(ev)))
            rest = np.delete(ev, k0)
            i, j = np.triu_indices(rest.size, 1)
            k = int(np.argmin(np.abs(rest[i] + rest[j])))
            pair = rest[[i[k], j[k]]]
            if np.max(np.abs(pair.imag)) <= 1e-7 * max(1.0, float(np.max(np.abs(pair)))):
                continue                # a neutral saddle: a real pair +-s, no bifurcation
            freq = float(np.max(np.abs(pair.imag)) / (2 * math.pi))
        specials.append(Codim2Point(type=e.name, a=float(z[-2]), b=float(z[-1]),
                                    index=min(e.index, len(pts) - 1), freq_hz=freq,
                                    located=located, x=x.copy(), p=q.copy(),
                                    param_names=tuple(params)))
    status, msg = res.status, res.message
    if watch.stop and status is not Status.INTERRUPTED:
        status, msg = Status.COMPLETED, watch.stop
    Z = np.array([pt.y for pt in pts])
    return FoldCurve(param_names=tuple(params), p=p, a=Z[:, -2], b=Z[:, -1], x=Z[:, :n],
                     eigenvalues=np.array([pt.aux["ev"] for pt in pts]),
                     normal_form_a=np.array([pt.aux["a"] for pt in pts], float),
                     special_points=tuple(specials), closed=watch.closed,
                     status=status, message=msg, settings=settings, problem=problem)
