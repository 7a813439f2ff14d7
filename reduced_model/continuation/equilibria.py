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
from dataclasses import dataclass

import numpy as np

from .errors import ConvergenceError, ParameterError
from .io import load_dataclass, save_dataclass
from .palc import ContinuationSettings, PALCProblem, PALCResult, palc
from .problem import ODEProblem

__all__ = ["SpecialPoint", "EquilibriumBranch", "HopfPoint", "continue_equilibria",
           "locate_hopf", "first_lyapunov_coefficient", "solve_equilibrium"]


@dataclass(frozen=True)
class SpecialPoint:
    """A labelled point of a branch.

    Attributes
    ----------
    type : str
        'H' (Hopf), 'LP' (fold), 'BP' (branch point), 'LPC' (fold of cycles), 'TR' (torus /
        Neimark-Sacker), 'PD' (period doubling), 'EP' (end point).
    index : int
        Index of the nearest stored point of the branch.
    param : float
        Continuation parameter at the point.
    x : ndarray
        State (equilibria) or a point of the orbit (cycles).
    period : float
        Period [s] (cycles; 2 pi / omega for Hopf points; nan otherwise).
    data : dict
        Type-specific numbers (freq_hz, lyapunov, multipliers, dominant_dof, ...).
    """

    type: str
    index: int
    param: float
    x: np.ndarray
    period: float
    data: dict

    def summary(self) -> dict:
        """JSON-ready record."""
        from .io import to_jsonable
        return {"type": self.type, "param": self.param, "period": self.period,
                **to_jsonable(self.data)}


@dataclass(frozen=True)
class HopfPoint:
    """A Hopf point located on its defining system.

    Attributes
    ----------
    param : float
        Parameter value.
    x : ndarray (n,)
        Equilibrium.
    omega : float
        Angular frequency of the critical pair [rad/s] (freq = omega / 2 pi).
    q : ndarray (n,) complex
        Critical eigenvector (A q = i omega q, q^H q = 1).
    lyapunov : float
        First Lyapunov coefficient (Kuznetsov's normalisation, q^H q = 1, p^H q = 1); < 0 means
        supercritical (stable cycles born), > 0 subcritical.
    residual : float
        Max-norm of the defining system at the solution.
    """

    param: float
    x: np.ndarray
    omega: float
    q: np.ndarray
    lyapunov: float
    residual: float

    @property
    def freq_hz(self) -> float:
        """omega / (2 pi) [Hz]."""
        return self.omega / (2 * math.pi)

    @property
    def period(self) -> float:
        """2 pi / omega [s]."""
        return 2 * math.pi / self.omega

    @property
    def kind(self) -> str:
        """'supercritical', 'subcritical' or 'degenerate' (|l1| tiny)."""
        if not math.isfinite(self.lyapunov) or self.lyapunov == 0.0:
            return "degenerate"
        return "supercritical" if self.lyapunov < 0 else "subcritical"


@dataclass(frozen=True)
class EquilibriumBranch:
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
        H, LP, BP and end points.
    status : str
        'completed', 'max_steps', 'failed' or 'interrupted'.
    message : str
        Why it stopped, and where.
    """

    param_name: str
    p: np.ndarray
    param: np.ndarray
    x: np.ndarray
    eigenvalues: np.ndarray
    n_unstable: np.ndarray
    special_points: tuple[SpecialPoint, ...]
    status: str
    message: str

    @property
    def stable(self) -> np.ndarray:
        """Boolean stability of each point."""
        return self.n_unstable == 0

    def hopf_points(self) -> list[SpecialPoint]:
        """The special points of type 'H', in branch order."""
        return [s for s in self.special_points if s.type == "H"]

    def save(self, path: str) -> None:
        """Write to ``.npz`` (atomically)."""
        save_dataclass(self, path)

    @classmethod
    def load(cls, path: str) -> "EquilibriumBranch":
        """Read a file written by :meth:`save`."""
        return load_dataclass(cls, path)


# ---------------------------------------------------------------------------- helpers
def _sorted_eigs(J: np.ndarray) -> np.ndarray:
    return _sorted_eigs_of(np.linalg.eigvals(J))


def match_eigenvalues(ref: np.ndarray, ev: np.ndarray) -> np.ndarray:
    """Reorder ``ev`` so that ev[i] continues ref[i] (minimum total distance assignment)."""
    from scipy.optimize import linear_sum_assignment

    cost = np.abs(ref[:, None] - ev[None, :])
    _, cols = linear_sum_assignment(cost)
    return ev[cols]


def _hopf_tests(ev: np.ndarray) -> np.ndarray:
    """Per eigenvalue slot: Re(s) for the Im > 0 member of a complex pair, else nan."""
    out = np.full(ev.size, np.nan)
    cplx = ev.imag > 1e-7 * np.maximum(1.0, np.abs(ev))
    out[cplx] = ev.real[cplx]
    return out


def _sorted_eigs_of(ev: np.ndarray) -> np.ndarray:
    return ev[np.lexsort((-ev.imag, -ev.real))]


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
def continue_equilibria(problem: ODEProblem, x0: np.ndarray, p: np.ndarray, param: str, *,
                        settings: ContinuationSettings | None = None, direction: int = 1,
                        locate: bool = True, progress: bool = False) -> EquilibriumBranch:
    """Follow equilibria of ``problem`` in parameter ``param`` from (x0, p).

    Parameters
    ----------
    problem : ODEProblem
        The ODE.
    x0 : ndarray (n,)
        An equilibrium or a guess (corrected first).
    p : ndarray
        Parameter vector (``param`` at its start value).
    param : str
        Continuation parameter.
    settings : ContinuationSettings, optional
        Steps and window (defaults: ds = 1, ds_max = 5 in parameter units).
    direction : {+1, -1}
        Initial direction in the parameter.
    locate : bool
        Locate Hopf points on the Hopf defining system (and compute their l1).
    progress : bool
        Show a tqdm bar over the parameter window.

    Returns
    -------
    EquilibriumBranch
        Whatever was computed; see ``status`` and ``message``.
    """
    settings = settings or ContinuationSettings()
    ip = problem.index(param)
    p = np.array(p, dtype=float)
    problem.check_parameters(p)
    n = problem.n
    x0 = solve_equilibrium(problem, x0, p)

    def unpack(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = p.copy()
        q[ip] = y[n]
        return y[:n], q

    def residual_jacobian(y: np.ndarray):
        x, q = unpack(y)
        problem.check_parameters(q)
        F, J = problem.f_fx(x[None, :], q)
        Fp = problem.fp(x[None, :], q, ip)
        return F[0], np.hstack([J[0], Fp[0][:, None]])

    w = np.ones(n + 1)

    def solve(DF, t, rhs):
        return np.linalg.solve(np.vstack([DF, w * t]), rhs)

    ref: dict = {"ev": None}

    def tests(y, DF, t):
        # eigenvalues are tracked by continuity from the last accepted point, so that every
        # complex pair has its own Hopf test (two crossings in one step are both seen)
        ev = _sorted_eigs(DF[:, :n])
        if ref["ev"] is not None:
            ev = match_eigenvalues(ref["ev"], ev)
        det = np.linalg.det(np.vstack([DF, t]))
        return np.concatenate([[t[n], det], _hopf_tests(ev)]), ev

    def on_accept(pt) -> None:
        ref["ev"] = pt.aux

    prob = PALCProblem(residual_jacobian=residual_jacobian, solve=solve, weights=w,
                       param_index=n, tests=tests, test_names=("LP", "BP") + ("H",) * n,
                       describe=lambda y: f"{param} = {y[n]:.6g}", on_accept=on_accept)
    y0 = np.append(x0, p[ip])
    t0 = np.zeros(n + 1)
    t0[n] = 1.0 if direction >= 0 else -1.0
    bar, cb = _progress_bar(progress, settings, param)
    try:
        res = palc(prob, y0, t0, settings, progress=cb)
    finally:
        if bar is not None:
            bar.close()
    return _branch_from_result(problem, res, p, param, ip, n, locate)


def _progress_bar(progress: bool, settings: ContinuationSettings, param: str):
    if not progress or not (math.isfinite(settings.p_min) and math.isfinite(settings.p_max)):
        return None, None
    from tqdm.auto import tqdm

    bar = tqdm(total=settings.p_max - settings.p_min, desc=f"equilibria in {param}", unit="")
    state = {"last": None}

    def cb(pt) -> None:
        v = float(pt.y[-1])
        if state["last"] is not None:
            bar.update(abs(v - state["last"]))
        state["last"] = v

    return bar, cb


def _branch_from_result(problem: ODEProblem, res: PALCResult, p: np.ndarray, param: str,
                        ip: int, n: int, locate: bool) -> EquilibriumBranch:
    ys = np.array([pt.y for pt in res.points])
    ev = np.array([_sorted_eigs_of(pt.aux) for pt in res.points])
    specials: list[SpecialPoint] = []
    for e in res.events:
        y = e.point.y
        q = p.copy()
        q[ip] = y[n]
        data: dict = {"located": e.converged}
        if e.name == "H":
            x = y[:n]
            evs = e.point.aux
            if locate:
                try:
                    h = locate_hopf(problem, x, q, param)
                    data.update({"freq_hz": h.freq_hz, "omega": h.omega, "lyapunov": h.lyapunov,
                                 "kind": h.kind, "residual": h.residual,
                                 "eigenvector": h.q})
                    x, q = h.x, q.copy()
                    q[ip] = h.param
                except ConvergenceError as exc:
                    data["error"] = str(exc)
            if "omega" not in data:
                crit = evs[np.argmin(np.abs(evs.real) + 1e9 * (evs.imag <= 0))]
                data.update({"freq_hz": abs(crit.imag) / (2 * math.pi), "omega": abs(crit.imag)})
            period = 2 * math.pi / data["omega"]
            specials.append(SpecialPoint(type="H", index=e.index, param=float(q[ip]), x=x,
                                         period=period, data=data))
        else:
            specials.append(SpecialPoint(type=e.name, index=e.index, param=float(y[n]),
                                         x=y[:n], period=math.nan, data=data))
    for idx in (0, len(res.points) - 1):
        specials.append(SpecialPoint(type="EP", index=idx, param=float(ys[idx, n]),
                                     x=ys[idx, :n], period=math.nan,
                                     data={"status": res.status} if idx else {}))
    specials.sort(key=lambda s: (s.index, s.type != "EP"))
    return EquilibriumBranch(param_name=param, p=p, param=ys[:, n], x=ys[:, :n],
                             eigenvalues=ev, n_unstable=np.sum(ev.real > 0, axis=1),
                             special_points=tuple(specials), status=res.status,
                             message=res.message)


# ---------------------------------------------------------------------------- Hopf points
def _jac(problem: ODEProblem, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    return problem.fx(x[None, :], p)[0]


def _dJ(problem: ODEProblem, x: np.ndarray, p: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """Directional derivative of the Jacobian along real u: (J(x+hu) - J(x-hu)) / 2h."""
    return (_jac(problem, x + h * u, p) - _jac(problem, x - h * u, p)) / (2 * h)


def locate_hopf(problem: ODEProblem, x0: np.ndarray, p: np.ndarray, param: str, *,
                tol: float = 1e-10, max_iter: int = 25) -> HopfPoint:
    """Newton's method on the Hopf system from an approximate Hopf point.

    Unknowns (x, a, omega, v_r, v_i) with a the parameter; equations

        f(x, a) = 0,  J v_r + omega v_i = 0,  J v_i - omega v_r = 0,  c^T v_r = 1,  c^T v_i = 0,

    with c the initial real part of the critical eigenvector. Second derivatives of f enter
    through central differences of the exact Jacobian.
    """
    ip = problem.index(param)
    n = problem.n
    p = np.array(p, dtype=float)
    J = _jac(problem, x0, p)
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

    def system(z: np.ndarray) -> np.ndarray:
        x, q, om, vr, vi = unpack(z)
        f = problem.f(x[None, :], q)[0]
        Jx = _jac(problem, x, q)
        return np.concatenate([f, Jx @ vr + om * vi, Jx @ vi - om * vr, [c @ vr - 1.0, c @ vi]])

    res = math.inf
    try:
        z = _hopf_newton(problem, z, unpack, system, n, ip, c, scale_x, tol, max_iter)
    except ParameterError as exc:
        raise ConvergenceError(f"Hopf iteration left the parameter domain: {exc}",
                               where=f"{param} near {p[ip]:.6g}") from None
    res = float(np.max(np.abs(system(z))))
    x, q, om, vr, vi = unpack(z)
    try:
        problem.check_parameters(q)
    except ParameterError as exc:
        raise ConvergenceError(f"Hopf iteration left the parameter domain: {exc}") from None
    if om < 0:
        om, vi = -om, -vi
    qv = vr + 1j * vi
    qv = qv / np.linalg.norm(qv)
    l1 = first_lyapunov_coefficient(problem, x, q, om, qv)
    return HopfPoint(param=float(q[ip]), x=x, omega=float(om), q=qv, lyapunov=l1, residual=res)


def _hopf_newton(problem: ODEProblem, z: np.ndarray, unpack, system, n: int, ip: int,
                 c: np.ndarray, scale_x: float, tol: float, max_iter: int) -> np.ndarray:
    """Newton iterations on the Hopf system (steps in the parameter limited to 20 %)."""
    for _ in range(max_iter):
        x, q, om, vr, vi = unpack(z)
        Jx = _jac(problem, x, q)
        fa = problem.fp(x[None, :], q, ip)[0]
        hx = 1e-6 * max(scale_x, 1e-3)
        ha = 1e-6 * max(1.0, abs(q[ip]))
        qp, qm = q.copy(), q.copy()
        qp[ip] += ha
        qm[ip] -= ha
        dJa = (_jac(problem, x, qp) - _jac(problem, x, qm)) / (2 * ha)
        M = np.zeros((3 * n + 2, 3 * n + 2))
        M[:n, :n] = Jx
        M[:n, n] = fa
        for k in range(n):
            e = np.zeros(n)
            e[k] = 1.0
            dJk = _dJ(problem, x, q, e, hx)
            M[n:2 * n, k] = dJk @ vr
            M[2 * n:3 * n, k] = dJk @ vi
        M[n:2 * n, n] = dJa @ vr
        M[2 * n:3 * n, n] = dJa @ vi
        M[n:2 * n, n + 1] = vi
        M[2 * n:3 * n, n + 1] = -vr
        M[n:2 * n, n + 2:2 * n + 2] = Jx
        M[n:2 * n, 2 * n + 2:] = om * np.eye(n)
        M[2 * n:3 * n, n + 2:2 * n + 2] = -om * np.eye(n)
        M[2 * n:3 * n, 2 * n + 2:] = Jx
        M[3 * n, n + 2:2 * n + 2] = c
        M[3 * n + 1, 2 * n + 2:] = c
        G = system(z)
        dz = np.linalg.solve(M, -G)
        lim = 0.2 * max(1.0, abs(z[n]))
        if abs(dz[n]) > lim:
            dz *= lim / abs(dz[n])
        z = z + dz
        if np.max(np.abs(dz[:n + 2]) / (1.0 + np.abs(z[:n + 2]))) < tol:
            return z
    res = float(np.max(np.abs(system(z))))
    raise ConvergenceError(f"Hopf system did not converge (residual {res:.2e})",
                           where=f"parameter near {z[n]:.6g}")


def first_lyapunov_coefficient(problem: ODEProblem, x: np.ndarray, p: np.ndarray, omega: float,
                               q: np.ndarray, lyapunov_step_scale: float = 1.0) -> float:
    """First Lyapunov coefficient l1 at a Hopf point (Kuznetsov, Elements of Applied
    Bifurcation Theory, eq. (3.20)):

        l1 = Re[ <p, C(q,q,qb)> - 2 <p, B(q, A^-1 B(q,qb))> + <p, B(qb, (2 i w - A)^-1 B(q,q))> ]
             / (2 w),

    with A q = i w q, A^T p = -i w p, q^H q = 1, p^H q = 1. The multilinear forms B and C are
    central differences of the exact Jacobian (second and mixed third derivatives).
    """
    n = problem.n
    A = _jac(problem, x, p)
    ev, W = np.linalg.eig(A.T)
    pv = W[:, np.argmin(np.abs(ev + 1j * omega))]
    pv = pv / np.conj(np.conj(pv) @ q)          # p^H q = 1
    # steps along the unit-norm directions Re q, Im q: truncation O(h^2), round-off
    # O(eps / h^2) for the mixed second differences of J -> h ~ 1e-3 balances both
    h = 1e-3 * lyapunov_step_scale

    def B(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        # bilinear in u through the (real) directional derivative of J, linear in v
        return _dJ(problem, x, p, u.real, h) @ v + 1j * (_dJ(problem, x, p, u.imag, h) @ v)

    def d2J(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return (_jac(problem, x + h * u + h * v, p) - _jac(problem, x + h * u - h * v, p)
                - _jac(problem, x - h * u + h * v, p)
                + _jac(problem, x - h * u - h * v, p)) / (4 * h * h)

    def C(u: np.ndarray, v: np.ndarray, wv: np.ndarray) -> np.ndarray:
        out = np.zeros(n, dtype=complex)
        for cu, ur in ((1.0, u.real), (1j, u.imag)):
            if not np.any(ur):
                continue
            for cv, vr in ((1.0, v.real), (1j, v.imag)):
                if not np.any(vr):
                    continue
                out += cu * cv * (d2J(ur, vr) @ wv)
        return out

    qb = np.conj(q)
    inner = lambda a, b: np.conj(a) @ b  # noqa: E731
    h11 = np.linalg.solve(A, B(q, qb))
    h20 = np.linalg.solve(2j * omega * np.eye(n) - A, B(q, q))
    val = inner(pv, C(q, q, qb)) - 2 * inner(pv, B(q, h11)) + inner(pv, B(qb, h20))
    return float(val.real / (2 * omega))
