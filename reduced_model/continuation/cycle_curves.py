"""Two-parameter continuation of folds (LPC) and torus bifurcations (NS) of periodic orbits.

Both use minimally augmented systems on the collocation discretisation (as MatCont and
BifurcationKit do): the periodic orbit (u, T) at parameters (a, b) satisfies the collocation
system F(u, T, a, b) = 0 (with periodicity and the integral phase condition), and one or two
scalar functions g, defined by a bordered linear system, vanish at the bifurcation.

* LPC (fold of cycles): A = dF/d(u, T) is singular at a fold. With border vectors B, C,

      [A  B] [v]   [0]          [A  B]^T [w]   [0]
      [C' 0] [g] = [1],         [C' 0]   [g] = [1],

  g = 0 on the fold curve, and dg/dz = -w' (dA/dz) v.
* NS (torus): the variational operator with a Floquet boundary condition,
  L_theta v = (v' - T f_x(u) v on the mesh, v(1) - exp(i theta) v(0)), has a complex kernel
  when exp(i theta) is a multiplier. With complex borders, g(u, T, a, b, theta) is complex and
  Re g = Im g = 0 (one extra unknown theta, the torus rotation angle).

The derivatives of w' A(z) v are second derivatives of F; they are computed without any tensor
as central differences of the sparse Jacobian along v: grad (w' A(z) v) ~= [F_z(z + e v)' w -
F_z(z - e v)' w] / (2 e). The border vectors are reset to the current null vectors after every
step. Linear systems are solved with SuperLU (complex for NS).

A curve ends when it leaves the window, closes on itself, when its orbits shrink to zero
amplitude (it has reached a degenerate Hopf point, for LPC, or a double Hopf point, for NS),
when theta reaches 0 or pi (strong resonances, NS), or on a failure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from .errors import ConvergenceError
from .io import load_dataclass, save_dataclass
from .codim2 import Window
from .collocation import CollocationMesh, Discretisation
from .palc import ContinuationSettings, PALCProblem, palc, point_counter
from .problem import ODEProblem

__all__ = ["CycleCurve", "continue_lpc_curve", "continue_ns_curve", "StartOrbit"]


@dataclass(frozen=True)
class StartOrbit:
    """A periodic orbit to start a curve from (e.g. an LPC or TR point of a branch).

    Attributes
    ----------
    tau : ndarray (NTST + 1,)
        Mesh.
    ncol : int
        Collocation points per interval.
    profile : ndarray (NTST NCOL + 1, n)
        Node values.
    period : float
        Period [s].
    a : float
        Value of the first free parameter (the other is read from the parameter vector).
    theta : float
        Torus rotation angle [rad] (NS curves only).
    """

    tau: np.ndarray
    ncol: int
    profile: np.ndarray
    period: float
    a: float
    theta: float = math.nan


@dataclass(frozen=True)
class CycleCurve:
    """A curve of LPC or NS points in two parameters.

    Attributes
    ----------
    kind : str
        'lpc' or 'ns'.
    param_names : tuple of str
        (a, b).
    p : ndarray
        Full parameter vector (others fixed).
    a, b : ndarray (M,)
        The curve.
    period : ndarray (M,)
        Period of the critical orbit [s].
    theta : ndarray (M,)
        Torus rotation angle [rad] (NS; nan for LPC).
    amplitude : ndarray (M,)
        RMS amplitude of the critical orbit (same units as the state).
    mesh : ndarray (M, NTST + 1)
        Mesh of each critical orbit.
    profiles : ndarray (M, NTST NCOL + 1, n)
        Node values of each critical orbit (to restart one-parameter continuation from).
    closed : bool
        The curve closed on itself.
    end_reason : str
        Why it ended (window, closed, zero amplitude, resonance, failure).
    status, message : str
        Driver status and message.
    """

    kind: str
    param_names: tuple[str, str]
    p: np.ndarray
    a: np.ndarray
    b: np.ndarray
    period: np.ndarray
    theta: np.ndarray
    amplitude: np.ndarray
    mesh: np.ndarray
    profiles: np.ndarray
    ncol: int
    closed: bool
    end_reason: str
    status: str
    message: str

    def save(self, path: str) -> None:
        """Write to ``.npz`` atomically."""
        save_dataclass(self, path)

    @classmethod
    def load(cls, path: str) -> "CycleCurve":
        """Read a file written by :meth:`save`."""
        return load_dataclass(cls, path)


class _Sparse:
    """Fast assembly of the collocation Jacobian as a sparse matrix (pattern cached)."""

    def __init__(self, N: int, m: int, n: int, nz: int):
        self.N, self.m, self.n, self.nz = N, m, n, nz
        nodes = N * m + 1
        self.nu = nodes * n
        j, k, r, i, c = np.meshgrid(np.arange(N), np.arange(m), np.arange(n), np.arange(m + 1),
                                    np.arange(n), indexing="ij")
        # C is (N, m n, (m+1) n) with rows (k, r) and columns (i, c)
        self.r_blk = ((j * m + k) * n + r).ravel()
        self.c_blk = ((j * m + i) * n + c).ravel()
        jj, kk, rr, zz = np.meshgrid(np.arange(N), np.arange(m), np.arange(n), np.arange(nz),
                                     indexing="ij")
        self.r_z = ((jj * m + kk) * n + rr).ravel()
        self.c_z = (self.nu + zz).ravel()
        self.r_per = N * m * n + np.arange(n)

    def coll_rows(self, C: np.ndarray, Cz: np.ndarray, shape: tuple[int, int],
                  per_left: np.ndarray | complex = -1.0) -> sps.csr_matrix:
        """Collocation rows + periodicity-type rows ``v_N + per_left v_0``."""
        n = self.n
        rows = [self.r_blk, self.r_z, self.r_per, self.r_per]
        cols = [self.c_blk, self.c_z, (self.nu - n) + np.arange(n), np.arange(n)]
        dtype = complex if np.iscomplexobj(per_left) else float
        vals = [C.ravel().astype(dtype), Cz.ravel().astype(dtype), np.ones(n, dtype),
                np.full(n, per_left, dtype)]
        return sps.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                      np.concatenate(cols))), shape=shape)


class _TwoParamSystem:
    """Collocation system F(u, T, a, b) with a sparse Jacobian in all unknowns."""

    def __init__(self, problem: ODEProblem, p: np.ndarray, ia: int, ib: int,
                 mesh: CollocationMesh):
        self.problem, self.ia, self.ib = problem, ia, ib
        self.disc = Discretisation(problem, p, ia, mesh)
        self.n = problem.n
        self._pattern()

    def _pattern(self) -> None:
        mesh = self.disc.mesh
        self.sp = _Sparse(mesh.ntst, mesh.ncol, self.n, 3)
        self.nu = self.sp.nu
        self.size = self.nu + 3              # u, T, a, b

    def set_mesh(self, mesh: CollocationMesh) -> None:
        self.disc.set_mesh(mesh)
        self._pattern()

    def params_of(self, y: np.ndarray) -> np.ndarray:
        q = self.disc.p.copy()
        q[self.ia], q[self.ib] = y[-2], y[-1]
        return q

    def evaluate(self, y: np.ndarray):
        """F (nu + 1,), sparse F_y ((nu + 1) x (nu + 3)) and the collocation blocks."""
        d = self.disc
        d.p[self.ib] = y[-1]
        yy = y[:-1]                                   # (u, T, a) for the 1-parameter system
        F, CJ = d.residual_jacobian(yy)
        mesh = d.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        # derivative with respect to b at the collocation points
        Lc, _ = mesh.basis
        U = d.nodes_of(yy)
        G = d.interval_nodes(U)
        uc = np.einsum("ki,jic->jkc", Lc, G).reshape(N * m, n)
        q = self.params_of(y)
        fb = self.problem.fp(uc, q, self.ib).reshape(N, m, n)
        hT = (mesh.h * y[-3])[:, None, None]
        Cz = np.concatenate([CJ.Cz, (-hT * fb).reshape(N, m * n, 1)], axis=2)
        A = self.sp.coll_rows(CJ.C, Cz, (self.nu + 1, self.size))
        phase = sps.csr_matrix((CJ.phase, (np.full(self.nu, self.nu), np.arange(self.nu))),
                               shape=(self.nu + 1, self.size))
        return F, (A + phase).tocsr(), CJ


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _amplitude(disc: Discretisation, U: np.ndarray) -> float:
    w = disc.mesh.node_weights
    dev = U - w @ U
    return float(np.sqrt(np.sum(w[:, None] * dev * dev)))


def _run_curve(kind: str, problem: ODEProblem, start: StartOrbit, p: np.ndarray,
               params: tuple[str, str], window: Window, direction: int, ds: float,
               ds_max: float, max_steps: int, adapt_every: int, progress: bool,
               ntst: int | None, known=None) -> CycleCurve:
    n = problem.n
    ia, ib = problem.index(params[0]), problem.index(params[1])
    p = np.array(p, dtype=float)
    p[ia] = start.a
    mesh = CollocationMesh(np.asarray(start.tau, float), start.ncol)
    sysm = _TwoParamSystem(problem, p, ia, ib, mesh)
    disc = sysm.disc
    if ntst is not None and ntst != mesh.ntst:
        # re-discretise the start orbit on an error-equidistributing mesh of ntst intervals
        U = np.asarray(start.profile, float)
        coarse = CollocationMesh.uniform(ntst, start.ncol)
        tmp = Discretisation(problem, p, ia, mesh)
        fine = tmp.adapted_mesh(U, np.maximum(np.max(np.abs(U), axis=0), 1e-12))
        tau_new = np.interp(np.linspace(0, 1, ntst + 1), np.linspace(0, 1, fine.ntst + 1),
                            fine.tau)
        coarse = CollocationMesh(tau_new, start.ncol)
        U_new = tmp.evaluate(U, coarse.nodes)
        U_new[-1] = U_new[0]
        start = StartOrbit(tau=coarse.tau, ncol=start.ncol, profile=U_new, period=start.period,
                           a=start.a, theta=start.theta)
        sysm.set_mesh(coarse)
    is_ns = kind == "ns"
    sa, sb = window.scales
    y0 = np.concatenate([np.asarray(start.profile, float).ravel(), [start.period, start.a,
                                                                     p[ib]]])
    if is_ns:
        y0 = np.append(y0, start.theta)
    disc.set_reference(y0[:sysm.nu + 2])
    rng = np.random.default_rng(7)
    st = {"B": None, "C": None, "start": None, "left": False, "stop": None, "closed": False,
          "max_amp": 0.0, "steps": 0, "reason": "", "cache": {}}

    def weights() -> np.ndarray:
        w_u = np.repeat(disc.mesh.node_weights, n) * 1e-6
        tail = [1e-6, 1.0 / sa ** 2, 1.0 / sb ** 2] + ([1e-6] if is_ns else [])
        return np.concatenate([w_u, tail])

    w = weights()

    # ------------------------------------------------------------ bordered systems
    def L_matrix(y: np.ndarray, CJ) -> sps.csr_matrix:
        """The operator whose singularity defines the curve (without borders)."""
        nu = sysm.nu
        if not is_ns:
            F, Fy, _ = st["cache"]["eval"]
            return Fy[:, :nu + 1]
        theta = y[-1]
        Cz0 = np.zeros((CJ.C.shape[0], CJ.C.shape[1], 0))
        sp = _Sparse(disc.mesh.ntst, disc.mesh.ncol, n, 0)
        return sp.coll_rows(CJ.C, Cz0, (nu, nu), per_left=-np.exp(1j * theta))

    def bordered(Lm: sps.csr_matrix):
        B, C = st["B"], st["C"]
        size = Lm.shape[0]
        M = sps.bmat([[Lm, sps.csr_matrix(B[:, None])],
                      [sps.csr_matrix(np.conj(C)[None, :]), None]], format="csc")
        lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A")
        e = np.zeros(size + 1, dtype=M.dtype)
        e[-1] = 1.0
        x = lu.solve(e)
        xt = lu.solve(e, trans="H" if is_ns else "T")
        v, g = x[:-1], x[-1]
        wv = xt[:-1]
        return v, wv, g

    def init_borders(y: np.ndarray) -> None:
        F, Fy, CJ = sysm.evaluate(y[:sysm.size])
        st["cache"]["eval"] = (F, Fy, CJ)
        Lm = L_matrix(y, CJ)
        size = Lm.shape[0]
        if is_ns:
            st["B"] = _unit(rng.normal(size=size) + 1j * rng.normal(size=size))
            st["C"] = _unit(rng.normal(size=size) + 1j * rng.normal(size=size))
        else:
            st["B"] = _unit(rng.normal(size=size))
            st["C"] = _unit(rng.normal(size=size))
        for _ in range(4):
            v, wv, g = bordered(Lm)
            st["C"], st["B"] = _unit(v), _unit(wv)

    # ------------------------------------------------------------ residual / Jacobian
    def residual_jacobian(y: np.ndarray):
        nu = sysm.nu
        yy = y[:sysm.size]
        F, Fy, CJ = sysm.evaluate(yy)
        st["cache"]["eval"] = (F, Fy, CJ)
        Lm = L_matrix(y, CJ)
        v, wv, g = bordered(Lm)
        # gradient of g over (u, T, a, b) by differences of F_y along v
        if is_ns:
            w_rows = np.zeros(nu + 1, dtype=complex)
            w_rows[:sysm.sp.N * sysm.sp.m * n] = np.conj(wv[:sysm.sp.N * sysm.sp.m * n])
            grad = np.zeros(sysm.size, dtype=complex)
            for comp, fac in ((v.real, 1.0), (v.imag, 1j)):
                vv = np.zeros(sysm.size)
                vv[:nu] = comp
                eps = 1e-6 * (1.0 + np.linalg.norm(yy[:nu])) / max(np.linalg.norm(comp), 1e-300)
                _, Fp, _ = sysm.evaluate(yy + eps * vv)
                _, Fm, _ = sysm.evaluate(yy - eps * vv)
                grad += fac * ((Fp - Fm).T @ w_rows) / (2 * eps)
            dg = -grad
            wb = np.conj(wv[nu - n:nu])                 # boundary rows of L
            dtheta = -(wb @ (-1j * np.exp(1j * y[-1]) * v[:n]))
            # w^H (d/dtheta L) v with L rows v_N - e^{i theta} v_0
            dg_full = np.concatenate([dg, [dtheta]])
            G = np.concatenate([F, [g.real, g.imag]])
            rows = np.vstack([dg_full.real, dg_full.imag])
            Fy_ext = sps.hstack([Fy, sps.csr_matrix((nu + 1, 1))])
            J = sps.vstack([Fy_ext, sps.csr_matrix(rows)], format="csr")
        else:
            vv = np.zeros(sysm.size)
            vv[:nu + 1] = v
            eps = 1e-6 * (1.0 + np.linalg.norm(yy[:nu])) / max(np.linalg.norm(v), 1e-300)
            _, Fp, _ = sysm.evaluate(yy + eps * vv)
            _, Fm, _ = sysm.evaluate(yy - eps * vv)
            dg = -((Fp - Fm).T @ wv) / (2 * eps)
            G = np.concatenate([F, [g]])
            J = sps.vstack([Fy, sps.csr_matrix(dg[None, :])], format="csr")
        st["cache"]["vw"] = (v, wv)
        return G, J

    def solve(DF, t, rhs):
        A = sps.vstack([DF, sps.csr_matrix((w * t)[None, :])], format="csc")
        return spla.splu(A, permc_spec="MMD_AT_PLUS_A").solve(rhs)

    def accept(y, DF):
        st["steps"] += 1
        if adapt_every and st["steps"] % adapt_every == 0:
            U = disc.nodes_of(y[:sysm.nu + 2])
            scale = np.maximum(np.max(np.abs(U), axis=0), 1e-12)
            new_mesh = disc.adapted_mesh(U, scale)
            y_uTa = disc.remesh(y[:sysm.nu + 2], new_mesh)
            sysm._pattern()
            y = np.concatenate([y_uTa, y[sysm.nu + 2:]])
            w[:] = weights()
            init_borders(y)
        return y

    def on_accept(pt):
        y = pt.y
        disc.set_reference(y[:sysm.nu + 2])
        v, wv = st["cache"].get("vw", (None, None))
        if v is not None and v.size == st["C"].size:
            st["C"], st["B"] = _unit(v), _unit(wv)
        a, b = y[sysm.nu + 1], y[sysm.nu + 2]
        amp = _amplitude(disc, disc.nodes_of(y[:sysm.nu + 2]))
        st["max_amp"] = max(st["max_amp"], amp)
        if st["start"] is None:
            st["start"] = (a, b)
            return
        if not window.contains(a, b):
            st["stop"] = f"left the window at ({params[0]}, {params[1]}) = ({a:.6g}, {b:.6g})"
            st["reason"] = "window"
            return
        if amp < 0.03 * st["max_amp"]:
            st["stop"] = ("the orbits shrank to zero amplitude (a degenerate Hopf point)"
                          if not is_ns else
                          "the orbits shrank to zero amplitude (a double Hopf point)")
            st["reason"] = "zero_amplitude"
            return
        if is_ns and not (0.02 < y[-1] % (2 * math.pi) < math.pi - 0.02
                          or math.pi + 0.02 < y[-1] % (2 * math.pi) < 2 * math.pi - 0.02):
            st["stop"] = f"the torus angle reached a strong resonance (theta = {y[-1]:.4f})"
            st["reason"] = "resonance"
            return
        if known is not None and known(a, b):
            st["near_known"] = st.get("near_known", 0) + 1
            if st["near_known"] >= 3 and st["steps"] >= 3:
                st["stop"] = "the curve ran onto a curve already computed"
                st["reason"] = "joined"
                return
        else:
            st["near_known"] = 0
        dist = math.hypot((a - st["start"][0]) / sa, (b - st["start"][1]) / sb)
        if dist > 5 * ds_max:
            st["left"] = True
        elif st["left"] and dist < 1.5 * ds_max:
            st["stop"] = "the curve closed on itself"
            st["reason"] = "closed"
            st["closed"] = True

    init_borders(y0)
    N_y = y0.size
    t0 = np.zeros(N_y)
    t0[sysm.nu + 2] = (1.0 if direction >= 0 else -1.0) * sb
    def tests(y, DF, t):
        return np.zeros(0), {"tau": disc.mesh.tau.copy()}

    prob = PALCProblem(residual_jacobian=residual_jacobian, solve=solve, weights=w,
                       param_index=sysm.nu + 2, accept=accept, tests=tests,
                       describe=lambda y: f"({params[0]}, {params[1]}) = "
                                          f"({y[sysm.nu + 1]:.6g}, {y[sysm.nu + 2]:.6g})",
                       on_accept=on_accept)
    settings = ContinuationSettings(ds=ds, ds_min=1e-7, ds_max=ds_max, max_steps=max_steps,
                                    newton_tol=1e-7, newton_max_iter=15)
    bar, cb = point_counter(progress, max_steps, f"{kind.upper()} curve")
    try:
        res = palc(prob, y0, t0, settings, progress=cb, stop=lambda: st["stop"])
    except ConvergenceError as exc:
        raise ConvergenceError(f"{kind.upper()} curve could not start: {exc}",
                               where=f"{params[0]} = {start.a:g}") from None
    finally:
        if bar is not None:
            bar.close()
    pts = res.points
    if st["reason"] == "window" and len(pts) > 1:
        pts = pts[:-1]
    a = np.array([pt.y[sysm.nu + 1] for pt in pts])
    b = np.array([pt.y[sysm.nu + 2] for pt in pts])
    T = np.array([pt.y[sysm.nu] for pt in pts])
    th = np.array([pt.y[-1] for pt in pts]) if is_ns else np.full(a.size, math.nan)
    amps, profs, meshes = [], [], []
    for pt in pts:
        U = pt.y[:sysm.nu].reshape(-1, n)
        dev = U - U.mean(axis=0)
        amps.append(float(np.sqrt(np.mean(dev * dev) * n)))
        profs.append(U)
        meshes.append(pt.aux["tau"])
    reason = st["reason"] or res.status
    status, msg = res.status, res.message
    if st["stop"]:
        status, msg = "completed", st["stop"]
    return CycleCurve(kind=kind, param_names=tuple(params), p=p, a=a, b=b, period=T, theta=th,
                      amplitude=np.array(amps), mesh=np.array(meshes), profiles=np.array(profs),
                      ncol=disc.mesh.ncol, closed=st["closed"], end_reason=reason,
                      status=status, message=msg)


def continue_lpc_curve(problem: ODEProblem, start: StartOrbit, p: np.ndarray,
                       params: tuple[str, str], window: Window, *, direction: int = 1,
                       ds: float = 0.005, ds_max: float = 0.03, max_steps: int = 500,
                       adapt_every: int = 5, ntst: int | None = 25,
                       progress: bool = False, known=None) -> CycleCurve:
    """Follow a curve of folds of cycles through the orbit ``start`` in ``params = (a, b)``.

    Steps are fractions of the window (scaled arclength in the two parameters); the start
    orbit is re-discretised on ``ntst`` mesh intervals (None: keep its mesh). ``known(a, b)``
    (optional) says whether a point lies on a curve already computed; the continuation stops
    when it has run along one for three steps.
    """
    return _run_curve("lpc", problem, start, p, params, window, direction, ds, ds_max,
                      max_steps, adapt_every, progress, ntst, known)


def continue_ns_curve(problem: ODEProblem, start: StartOrbit, p: np.ndarray,
                      params: tuple[str, str], window: Window, *, direction: int = 1,
                      ds: float = 0.005, ds_max: float = 0.03, max_steps: int = 500,
                      adapt_every: int = 5, ntst: int | None = 25,
                      progress: bool = False, known=None) -> CycleCurve:
    """Follow a curve of torus (Neimark-Sacker) bifurcations through ``start`` (which must
    carry the rotation angle ``theta`` of its critical multipliers) in ``params = (a, b)``."""
    if not math.isfinite(start.theta):
        from .errors import ParameterError
        raise ParameterError("an NS curve needs the torus angle theta of the start orbit")
    return _run_curve("ns", problem, start, p, params, window, direction, ds, ds_max,
                      max_steps, adapt_every, progress, ntst, known)
