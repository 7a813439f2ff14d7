"""Continuation of equilibria in one parameter, with fold (LP), branch-point (BP) and Hopf (H)
detection; Hopf points located by Newton's method on the Hopf defining system and classified
by their first Lyapunov coefficient.

Test functions along the branch (evaluated from the eigenvalues of f_x at every point):

* LP - the parameter component of the unit tangent (changes sign at a fold);
* BP - det [f_x f_p; t^T] (changes sign at a branch point, not at a fold);
* H  - the product of Re(s) over the complex eigenvalues with Im s > 0, scaled, i.e. a sign
  change whenever one complex pair crosses the imaginary axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import interrupt
from ._equilibrium_kernels import (HOPF_IMAG_REL, bordered_solve, branch_point_tests,
                                   hopf_newton_update, hopf_residual, hopf_step,
                                   lyapunov_from_jacobians, lyapunov_states,
                                   nearest_assignment, point_tests, real_eig, real_eigvals)
from .branch import BranchMixin
from .errors import ConvergenceError, OtherModeError, ParameterError
from .interrupt import is_interrupt
from .io import TRANSIENT
from .palc import PALCProblem, PALCResult, palc
from .points import EquilibriumPoint, HopfPoint, SpecialPoint
from .problem import ODEProblem
from .progress import Progress
from .settings import ContinuationSettings, Status

__all__ = ["EquilibriumBranch", "equilibrium_branch", "locate_hopf",
           "first_lyapunov_coefficient", "solve_equilibrium", "make_hopf_point"]


@dataclass(frozen=True, repr=False)
class EquilibriumBranch(BranchMixin):
    """A branch of equilibria in one parameter.

    Attributes
    ----------
    param_name : str
        Name of the continuation parameter.
    p : ndarray
        The full parameter vector (continuation parameter at its start value).
    param : ndarray (M,)
        Continuation parameter along the branch.
    x : ndarray (M, n)
        Equilibria.
    eigenvalues : ndarray (M, n) complex
        Eigenvalues of f_x (sorted by decreasing real part).
    n_unstable : ndarray (M,)
        Number of eigenvalues with positive real part.
    special_points : tuple of SpecialPoint
        :class:`HopfPoint` (H) and :class:`EquilibriumPoint` (LP, BP, EP), in branch order.
    status : Status
        Why it stopped (``completed``, ``max_steps``, ``failed``, ``interrupted``).
    message : str
        Why it stopped, and where (and what to change when it stopped early).
    settings : ContinuationSettings
        The resolved settings it was computed with.
    problem : ODEProblem or None
        The problem (transient: not saved; :meth:`with_problem` after loading).
    """

    _along = ("param", "x", "eigenvalues", "n_unstable")

    param_name: str
    p: np.ndarray
    param: np.ndarray
    x: np.ndarray
    eigenvalues: np.ndarray
    n_unstable: np.ndarray
    special_points: tuple[SpecialPoint, ...]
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

    @property
    def stable(self) -> np.ndarray:
        """Boolean stability of each point."""
        return self.n_unstable == 0

    def hopf_points(self) -> list[HopfPoint]:
        """The Hopf points, in branch order (``points("H")``)."""
        return self.points("H")

    def _columns(self) -> dict[str, np.ndarray]:
        cols = {self.param_name: self.param}
        for i in range(self.x.shape[1]):
            cols[f"x{i}"] = self.x[:, i]
        cols["n_unstable"] = self.n_unstable
        cols["max_re_eigenvalue"] = self.eigenvalues.real.max(axis=1)
        return cols


# ---------------------------------------------------------------------------- helpers
def _sorted_eigs(J: np.ndarray) -> np.ndarray:
    return _sorted_eigs_of(np.linalg.eigvals(J))


def match_eigenvalues(ref: np.ndarray, ev: np.ndarray) -> np.ndarray:
    """Reorder ``ev`` so that ev[i] continues ref[i] (minimum total distance assignment).

    Where the nearest value of every ref[i] is a different one, that is the assignment (its
    cost, the sum of the row minima, is a lower bound of every assignment's; compiled:
    :func:`._equilibrium_kernels.nearest_assignment`); otherwise the Hungarian method (scipy's
    linear_sum_assignment)."""
    ref = np.ascontiguousarray(ref, dtype=complex)
    ev = np.ascontiguousarray(ev, dtype=complex)
    cols, unique = nearest_assignment(ref, ev)
    if unique:
        return ev[cols]
    from scipy.optimize import linear_sum_assignment

    _, cols = linear_sum_assignment(np.abs(ref[:, None] - ev[None, :]))
    return ev[cols]


def _hopf_tests(ev: np.ndarray) -> np.ndarray:
    """Per eigenvalue slot: Re(s) for the Im > 0 member of a complex pair, else nan."""
    out = np.full(ev.size, np.nan)
    cplx = ev.imag > HOPF_IMAG_REL * np.maximum(1.0, np.abs(ev))
    out[cplx] = ev.real[cplx]
    return out


def _sorted_eigs_of(ev: np.ndarray) -> np.ndarray:
    """ev (n,) - or each row of ev (M, n) - by decreasing real, then imaginary part."""
    return np.take_along_axis(ev, np.lexsort((-ev.imag, -ev.real), axis=-1), axis=-1)


def solve_equilibrium(problem: ODEProblem, x0: np.ndarray, p: np.ndarray, *, tol: float = 1e-11,
                      max_iter: int = 30) -> np.ndarray:
    """Newton's method for f(x, p) = 0 from x0.

    Raises
    ------
    ConvergenceError
        If it does not converge.
    """
    x = np.array(x0, dtype=float)
    for _ in range(max_iter):
        F, J = problem.f_fx(x[None, :], p)
        dx = np.linalg.solve(J[0], -F[0])
        x = x + dx
        if np.max(np.abs(dx)) < tol * (1 + np.max(np.abs(x))):
            return x
    raise ConvergenceError("Newton's method for the equilibrium did not converge")


# ---------------------------------------------------------------------------- continuation
def equilibrium_branch(problem: ODEProblem, x0: np.ndarray, p: np.ndarray, param: str, *,
                       settings: ContinuationSettings | None = None, direction: int = 1,
                       locate: bool = True, progress: bool = False,
                       tangent: np.ndarray | None = None,
                       labels: bool = True) -> EquilibriumBranch:
    """Follow equilibria of ``problem`` in parameter ``param`` from (x0, p) in one direction.

    Use :func:`~continuation.continuation` (``continuation(problem, x0, p,
    param)``); this is its one-direction worker.

    Parameters
    ----------
    problem : ODEProblem
        The ODE.
    x0 : ndarray (n,)
        An equilibrium or a guess (corrected first; not with ``tangent``).
    p : ndarray
        Parameter vector (``param`` at its start value).
    param : str
        Continuation parameter.
    settings : ContinuationSettings, optional
        Steps and window (kind ``equilibria``: ds = 1, ds_max = 5 in parameter units).
    direction : {+1, -1}
        Initial direction in the parameter (or along ``tangent``).
    locate : bool
        Locate Hopf points on the Hopf defining system (and compute their l1).
    progress : bool
        Show a tqdm bar over the parameter window.
    tangent : ndarray (n + 1,), optional
        Leave (x0, p[param]) - a branch point - along this direction instead (branch
        switching): the first stored point is the corrected prediction.
    labels : bool
        Run the problem's mode hooks on the Hopf points.

    Returns
    -------
    EquilibriumBranch
        Whatever was computed; see ``status`` and ``message``.
    """
    settings = (settings or ContinuationSettings()).resolved("equilibria")
    ip = problem.index(param)
    p = np.array(p, dtype=float)
    problem.check_parameters(p)
    n = problem.n
    if tangent is None:
        x0 = solve_equilibrium(problem, x0, p)

    # eigenvalues are tracked by continuity from the last accepted point, so that every
    # complex pair has its own Hopf test (two crossings in one step are both seen)
    ref: dict = {"ev": None}
    evaluate = problem.equilibrium_evaluator(p, ip)
    if evaluate is None:
        residual_jacobian, solve, tests = _numpy_callables(problem, p, ip, ref)
    else:
        residual_jacobian, solve, tests = _compiled_callables(evaluate, n, ref)

    def on_accept(pt) -> None:
        ref["ev"] = pt.aux

    prob = PALCProblem(residual_jacobian=residual_jacobian, solve=solve, weights=np.ones(n + 1),
                       param_index=n, tests=tests, test_names=("LP", "BP") + ("H",) * n,
                       describe=lambda y: problem.describe(param, float(y[n])),
                       on_accept=on_accept,
                       newton_update=getattr(evaluate, "newton_update", None))
    y0 = np.append(x0, p[ip])
    sign = 1.0 if direction >= 0 else -1.0
    if tangent is None:
        t0 = np.zeros(n + 1)
        t0[n] = sign
    else:
        t0 = sign * np.asarray(tangent, dtype=float)
    bar = cb = None
    if progress:
        bar = Progress(f"equilibria in {param}", settings.p_min, settings.p_max,
                       describe=lambda v: problem.describe(param, v))
        cb = bar.callback
    res = None
    try:
        res = palc(prob, y0, t0, settings, progress=cb, predict_first=tangent is not None,
                   keep_start=tangent is not None)
    finally:
        if bar is not None:
            bar.close(str(res.status) if res is not None else "stopped")
    try:
        return _branch_from_result(problem, res, p, param, ip, n, locate, settings, labels)
    except (KeyboardInterrupt, SystemError) as exc:
        if not is_interrupt(exc):
            raise
        # interrupted while locating the Hopf points: keep the branch, points unlocated
        interrupt.note_interrupt()
        res.status = Status.INTERRUPTED
        res.message = "interrupted by the user while locating the special points"
        return _branch_from_result(problem, res, p, param, ip, n, False, settings,
                                   labels=False)


def _numpy_callables(problem: ODEProblem, p: np.ndarray, ip: int, ref: dict):
    """The corrector's residual/Jacobian, bordered solve and test functions of a branch in
    parameter ``ip`` through the problem's ``f_fx_fp`` and NumPy (the generic path; arclength
    weights 1); ``ref["ev"]`` holds the last accepted point's eigenvalues."""
    n = problem.n

    def residual_jacobian(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = p.copy()
        q[ip] = y[n]
        problem.check_parameters(q)
        F, J, Fp = problem.f_fx_fp(y[None, :n], q, ip)      # (one model call where it can)
        return F[0], np.hstack([J[0], Fp[0][:, None]])

    def solve(DF: np.ndarray, t: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        return np.linalg.solve(np.vstack([DF, t]), rhs)

    def tests(y: np.ndarray, DF: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ev = _sorted_eigs(DF[:, :n])
        if ref["ev"] is not None:
            ev = match_eigenvalues(ref["ev"], ev)
        det = np.linalg.det(np.vstack([DF, t]))
        return np.concatenate([[t[n], det], _hopf_tests(ev)]), ev

    return residual_jacobian, solve, tests


def _compiled_callables(evaluate, n: int, ref: dict):
    """The callables of :func:`_numpy_callables` for a problem with an
    :meth:`~ODEProblem.equilibrium_evaluator`: its evaluations, and the compiled bordered
    solve, determinant and test functions of :mod:`._equilibrium_kernels` (one call each)."""
    no_ref = np.empty(0, dtype=complex)

    def tests(y: np.ndarray, DF: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        prev = ref["ev"]
        prev_ev = no_ref if prev is None else prev
        values, ev, matched, valid = branch_point_tests(DF, prev_ev, t)
        if not valid:                       # NumPy's eigenvalues, or its error
            values, ev, matched = point_tests(np.linalg.eigvals(DF[:, :n]).astype(complex),
                                              prev_ev, DF, t)
        if not matched:                     # the nearest ones are not a permutation
            ev = match_eigenvalues(prev, ev)
            values[2:] = _hopf_tests(ev)
        return values, ev

    return evaluate, bordered_solve, tests


def real_eigenvalues(J: np.ndarray) -> np.ndarray:
    """The eigenvalues (complex) of the real square matrix J by LAPACK's dgeev (the routine
    of ``np.linalg.eigvals``), called from compiled code (:func:`._equilibrium_kernels.
    real_eigvals`) where J is finite and dgeev converges; otherwise ``np.linalg.eigvals``
    itself (and the error it raises)."""
    vals, ok = real_eigvals(np.ascontiguousarray(J, dtype=float))
    if ok:
        return vals
    return np.linalg.eigvals(J).astype(complex)


def _branch_from_result(problem: ODEProblem, res: PALCResult, p: np.ndarray, param: str,
                        ip: int, n: int, locate: bool, settings: ContinuationSettings,
                        labels: bool = True) -> EquilibriumBranch:
    ys = np.array([pt.y for pt in res.points])
    ev = _sorted_eigs_of(np.array([pt.aux for pt in res.points]))
    specials: list[SpecialPoint] = []
    for e in res.events:
        y = e.point.y
        q = p.copy()
        q[ip] = y[n]
        if e.name == "H":
            h = None
            if locate:
                try:
                    h = locate_hopf(problem, y[:n], q, param, index=e.index, labels=labels)
                except ConvergenceError:
                    h = None
            if h is None:
                h = _unlocated_hopf(problem, y[:n], q, param, e.point.aux, e.index, labels)
            specials.append(h)
        else:
            specials.append(EquilibriumPoint(
                type=e.name, index=e.index, param_name=param, param=float(y[n]), p=q,
                x=y[:n].copy(), located=e.converged,
                eigenvalues=_sorted_eigs_of(e.point.aux), tangent=e.point.t.copy()))
    for idx in (0, len(res.points) - 1):
        q = p.copy()
        q[ip] = ys[idx, n]
        specials.append(EquilibriumPoint(
            type="EP", index=idx, param_name=param, param=float(ys[idx, n]), p=q,
            x=ys[idx, :n].copy(), eigenvalues=ev[idx], tangent=res.points[idx].t.copy()))
    specials.sort(key=lambda s: (s.index, s.type != "EP"))
    return EquilibriumBranch(param_name=param, p=p, param=ys[:, n], x=ys[:, :n],
                             eigenvalues=ev, n_unstable=np.sum(ev.real > 0, axis=1),
                             special_points=tuple(specials), status=res.status,
                             message=res.message, settings=settings, problem=problem)


def _unlocated_hopf(problem: ODEProblem, x: np.ndarray, q: np.ndarray, param: str,
                    evs: np.ndarray, index: int, labels: bool = True) -> HopfPoint:
    """A Hopf point known only from the eigenvalues of the step where a pair crossed."""
    crit = evs[np.argmin(np.abs(evs.real) + 1e9 * (evs.imag <= 0))]
    ev, V = np.linalg.eig(_jac(problem, x, q))
    k = int(np.argmin(np.abs(ev - crit)))
    vec = V[:, k] / np.linalg.norm(V[:, k])
    return make_hopf_point(problem, x, q, param, omega=abs(float(crit.imag)), q=vec,
                           lyapunov=math.nan, residual=math.nan, index=index, located=False,
                           labels=labels)


def make_hopf_point(problem: ODEProblem, x: np.ndarray, p: np.ndarray, param: str, *,
                    omega: float, q: np.ndarray, lyapunov: float, residual: float,
                    index: int = 0, located: bool = True, labels: bool = True) -> HopfPoint:
    """A :class:`HopfPoint` with the problem's labels of its critical mode (``classify_mode``
    and ``mode_family`` hooks; skipped with ``labels=False``)."""
    ip = problem.index(param)
    s = 1j * omega
    return HopfPoint(type="H", index=index, param_name=param, param=float(p[ip]),
                     p=np.array(p, dtype=float), x=np.array(x, dtype=float), located=located,
                     omega=float(omega), q=np.asarray(q, dtype=complex),
                     lyapunov=float(lyapunov), residual=float(residual),
                     dominant_dof=problem.classify_mode(s, q, x, p) if labels else "",
                     mode_family=problem.mode_family(s, x, p) if labels else "",
                     problem=problem)


# ---------------------------------------------------------------------------- Hopf points
def _jac(problem: ODEProblem, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    return problem.fx(x[None, :], p)[0]


def _central_differences(J: np.ndarray, h: float) -> np.ndarray:
    """(J(x + h u_k) - J(x - h u_k)) / 2h for k < K from the Jacobians (2K, n, n) at x + h u_k
    (first K) and x - h u_k (last K)."""
    k = J.shape[0] // 2
    return (J[:k] - J[k:]) / (2 * h)


def locate_hopf(problem: ODEProblem, x0: np.ndarray, p: np.ndarray, param: str, *,
                tol: float = 1e-10, max_iter: int = 25, index: int = 0,
                labels: bool = True, omega: float | None = None,
                omega_rtol: float = 0.03) -> HopfPoint:
    """Newton's method on the Hopf system from an approximate Hopf point: the one way of the
    engine to (re)locate a Hopf point from a guess (a point of a curve, a moved parameter).

    Unknowns (x, a, omega, v_r, v_i) with a the parameter; equations

        f(x, a) = 0,  J v_r + omega v_i = 0,  J v_i - omega v_r = 0,  c^T v_r = 1,  c^T v_i = 0,

    with c the initial real part of the critical eigenvector. Second derivatives of f enter
    through central differences of the exact Jacobian. ``labels=False`` skips the problem's
    ``classify_mode`` and ``mode_family`` hooks (which can cost more than the location).

    With ``omega`` (the angular frequency of the mode meant), a point whose frequency differs
    from it by more than ``omega_rtol * omega`` is refused: :class:`OtherModeError` (a
    :class:`ConvergenceError`), before its Lyapunov coefficient is computed.
    """
    asked = None if omega is None else float(omega)
    ip = problem.index(param)
    n = problem.n
    p = np.array(p, dtype=float)
    J = np.ascontiguousarray(_jac(problem, x0, p), dtype=float)
    ev, V, valid = real_eig(J)
    if not valid:
        ev, V = np.linalg.eig(J)
    cand = np.where(ev.imag > 0)[0]
    if cand.size == 0:
        raise ConvergenceError("no complex eigenvalue pair near the Hopf point",
                               where=f"{param} = {p[ip]:.6g}")
    i = cand[np.argmin(np.abs(ev[cand].real))]
    omega = float(ev[i].imag)
    v = V[:, i]
    v = v / v[np.argmax(np.abs(v))]
    c = v.real / np.dot(v.real, v.real)
    z = np.concatenate([x0, [p[ip], omega], v.real, v.imag])
    scale_x = max(1e-8, float(np.max(np.abs(x0))))

    def unpack(z: np.ndarray):
        q = p.copy()
        q[ip] = z[n]
        return z[:n], q, z[n + 1], z[n + 2:2 * n + 2], z[2 * n + 2:]

    def residual(z: np.ndarray) -> float:
        """max |G| of the Hopf system at z."""
        x, q = unpack(z)[:2]
        F, J = problem.f_fx(x[None, :], q)
        return hopf_residual(np.ascontiguousarray(F[0], dtype=float),
                             np.ascontiguousarray(J[0], dtype=float), z, c)

    res = math.inf
    try:
        z = _hopf_newton(problem, z, unpack, residual, n, ip, c, scale_x, tol, max_iter)
    except ParameterError as exc:
        raise ConvergenceError(f"Hopf iteration left the parameter domain: {exc}",
                               where=f"{param} near {p[ip]:.6g}") from None
    res = residual(z)
    x, q, om, vr, vi = unpack(z)
    try:
        problem.check_parameters(q)
    except ParameterError as exc:
        raise ConvergenceError(f"Hopf iteration left the parameter domain: {exc}") from None
    if om < 0:
        om, vi = -om, -vi
    if asked is not None and abs(om - asked) > omega_rtol * asked:
        raise OtherModeError(om, asked)
    qv = vr + 1j * vi
    qv = qv / np.linalg.norm(qv)
    l1 = first_lyapunov_coefficient(problem, x, q, om, qv)
    return make_hopf_point(problem, x, q, param, omega=float(om), q=qv, lyapunov=l1,
                           residual=res, index=index, labels=labels)


def _hopf_newton(problem: ODEProblem, z: np.ndarray, unpack, residual, n: int, ip: int,
                 c: np.ndarray, scale_x: float, tol: float, max_iter: int) -> np.ndarray:
    """Newton iterations on the Hopf system (steps in the parameter limited to 20 %).

    The Jacobians of an iteration come from :meth:`ODEProblem.hopf_jacobians` - f, f_x and
    f_p at x, f_x at x +- hx e_k for the derivatives of f_x along each state and at the
    parameter +- ha for that along the parameter (one compiled call for a model with the
    hook) - and the
    update from one compiled call (:func:`._equilibrium_kernels.hopf_newton_update`), the
    step and its size from another (:func:`._equilibrium_kernels.hopf_step`);
    ``residual(z)`` is max |G| at z (for the message of a failure)."""
    hx = 1e-6 * max(scale_x, 1e-3)
    for _ in range(max_iter):
        x, q, om, vr, vi = unpack(z)
        ha = 1e-6 * max(1.0, abs(q[ip]))
        f, Js, fa, J_plus, J_minus = problem.hopf_jacobians(x, q, ip, hx, ha)
        dz = hopf_newton_update(z, c, np.ascontiguousarray(f, dtype=float),
                                np.ascontiguousarray(Js, dtype=float),
                                np.ascontiguousarray(fa, dtype=float),
                                np.ascontiguousarray(J_plus, dtype=float),
                                np.ascontiguousarray(J_minus, dtype=float), hx, ha)
        z, rel = hopf_step(z, dz, n)
        if rel < tol:
            return z
    res = residual(z)
    raise ConvergenceError(f"Hopf system did not converge (residual {res:.2e})",
                           where=f"parameter near {z[n]:.6g}")


def first_lyapunov_coefficient(problem: ODEProblem, x: np.ndarray, p: np.ndarray, omega: float,
                               q: np.ndarray, lyapunov_step_scale: float = 1.0) -> float:
    """First Lyapunov coefficient l1 at a Hopf point (Kuznetsov, Elements of Applied
    Bifurcation Theory, eq. (3.20)):

        l1 = Re[ <p, C(q,q,qb)> - 2 <p, B(q, A^-1 B(q,qb))> + <p, B(qb, (2 i w - A)^-1 B(q,q))> ]
             / (2 w),

    with A q = i w q, A^T p = -i w p, q^H q = 1, p^H q = 1. The multilinear forms B and C are
    central differences of the exact Jacobian (second and mixed third derivatives), all from
    one model call; the linear algebra is compiled
    (:func:`._equilibrium_kernels.lyapunov_from_jacobians`).
    """
    q = np.ascontiguousarray(q, dtype=complex)
    # steps along the unit-norm directions Re q, Im q: truncation O(h^2), round-off
    # O(eps / h^2) for the mixed second differences of J -> h ~ 1e-3 balances both
    h = 1e-3 * lyapunov_step_scale
    # every Jacobian of the formula from one model call: at x; at x +- h u for u = Re q, Im q,
    # Re qb, Im qb (B); at x +- h u +- h v for the pairs (u, v) of nonzero directions (C)
    X, coef = lyapunov_states(np.ascontiguousarray(x, dtype=float), q, h)
    Js = problem.fx(X, p)
    return float(lyapunov_from_jacobians(np.ascontiguousarray(Js, dtype=float), q,
                                         float(omega), h, coef))
