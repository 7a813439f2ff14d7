"""The fold/torus/PD curves of cycles as the engine computed them before issue 11 moved them
onto the structured solvers: ``continuation/cycle_curves.py`` at commit 4a41498
(sparse matrices, SuperLU, complex arithmetic for TR), kept here unchanged but for the
imports and the name (``sparse_cycle_curve``) as the baseline of ``bench_curves.py`` and
``bench_atlas.py --runs pool_sparse``. Not used by the project.
"""


from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from continuation.collocation import CollocationMesh, Discretisation
from continuation.errors import ConvergenceError, ParameterError
from continuation.palc import PALCProblem, palc, point_counter
from continuation.points import CyclePoint
from continuation.problem import ODEProblem
from continuation.settings import ContinuationSettings, Status

from continuation.cycle_curves import CURVE_KINDS, CycleCurve  # noqa: E402

__all__ = ["sparse_cycle_curve"]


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


def _bordered_solve(Lm: sps.csr_matrix, B: np.ndarray, C: np.ndarray, hermitian: bool
                    ) -> tuple[np.ndarray, np.ndarray, complex]:
    """v, w, g of the bordered system [L B; C^H 0] (v, g) = e and its (conjugate) transpose:
    L v = -g B, C^H v = 1, and w^H L = -g C^H; g = 0 exactly when L is singular."""
    size = Lm.shape[0]
    M = sps.bmat([[Lm, sps.csr_matrix(B[:, None])],
                  [sps.csr_matrix(np.conj(C)[None, :]), None]], format="csc")
    lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A")
    e = np.zeros(size + 1, dtype=M.dtype)
    e[-1] = 1.0
    x = lu.solve(e)
    xt = lu.solve(e, trans="H" if hermitian else "T")
    return x[:-1], xt[:-1], x[-1]


def _null_vectors(Lm: sps.csr_matrix, rng: np.random.Generator, complex_: bool
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Approximate right and left null vectors of a (nearly) singular L, unit norm: four
    rounds of the bordered system from random borders."""
    size = Lm.shape[0]
    if complex_:
        B = _unit(rng.normal(size=size) + 1j * rng.normal(size=size))
        C = _unit(rng.normal(size=size) + 1j * rng.normal(size=size))
    else:
        B = _unit(rng.normal(size=size))
        C = _unit(rng.normal(size=size))
    for _ in range(4):
        v, wv, _ = _bordered_solve(Lm, B, C, complex_)
        C, B = _unit(v), _unit(wv)
    return C, B


def floquet_eigenfunction(point: CyclePoint, theta: float, *,
                          problem: ODEProblem | None = None) -> np.ndarray:
    """The Floquet eigenfunction of the orbit of ``point`` for the multiplier exp(i theta):
    node values v (NTST NCOL + 1, n) of v' = T f_x(u) v with v(1) = exp(i theta) v(0), unit
    norm (real for theta = 0 or pi). At a PD point, theta = pi gives the direction in which the
    period-doubled orbit leaves."""
    problem = problem or point.problem
    mesh = CollocationMesh(np.asarray(point.mesh, float), int(point.ncol))
    ip = problem.index(point.param_name)
    disc = Discretisation(problem, np.asarray(point.p, float), ip, mesh)
    y = np.concatenate([np.asarray(point.profile, float).ravel(), [point.period, point.param]])
    disc.set_reference(y)
    _, CJ = disc.residual_jacobian(y)
    n = problem.n
    sp = _Sparse(mesh.ntst, mesh.ncol, n, 0)
    Cz0 = np.zeros((CJ.C.shape[0], CJ.C.shape[1], 0))
    real = abs(math.sin(theta)) < 1e-12
    per = 1.0 if real and math.cos(theta) < 0 else (-1.0 if real else -np.exp(1j * theta))
    Lm = sp.coll_rows(CJ.C, Cz0, (sp.nu, sp.nu), per_left=per)
    v, _ = _null_vectors(Lm, np.random.default_rng(11), not real)
    return v.reshape(-1, n)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _amplitude(disc: Discretisation, U: np.ndarray) -> float:
    w = disc.mesh.node_weights
    dev = U - w @ U
    return float(np.sqrt(np.sum(w[:, None] * dev * dev)))


def sparse_cycle_curve(point: CyclePoint, params: tuple[str, str], *,
                settings: ContinuationSettings | None = None, direction: int = 1,
                progress: bool = False, known: Callable[[float, float], bool] | None = None,
                problem: ODEProblem | None = None) -> CycleCurve:
    """Follow the fold (LPC), torus (TR) or period-doubling (PD) curve through the orbit of
    ``point`` in ``params = (a, b)``, in one direction (the worker of
    :func:`~continuation.continuation` for ``continuation(cycle_point, (a,
    b))``).

    The kind of curve is the point's type. The start orbit is re-discretised on
    ``settings.ntst`` intervals of an error-equidistributing mesh (kind ``cycle_curve``: 25;
    set it to the point's NTST to keep its mesh); steps are fractions of ``settings.window``.
    ``known(a, b)`` (optional) says whether a point lies on a curve already computed; the
    continuation stops when it has run along one for three steps.
    """
    problem = problem or point.problem
    kind = point.type
    if kind not in CURVE_KINDS:
        raise ParameterError(f"a two-parameter curve of cycles starts at an LPC, TR or PD "
                             f"point, not at a {kind!r} point")
    settings = (settings or ContinuationSettings()).resolved("cycle_curve")
    window = settings.window
    if window is None:
        raise ParameterError("a curve needs settings.window = Window(a_min, a_max, b_min, "
                             "b_max)")
    ds_max, max_steps = settings.ds_max, settings.max_steps
    adapt_every, ntst = settings.adapt_every, settings.ntst
    theta0 = float(point.torus_angle) if kind == "TR" else math.pi
    if kind == "TR" and not math.isfinite(theta0):
        raise ParameterError("a torus curve needs the torus angle of the start orbit")
    n = problem.n
    ia, ib = problem.index(params[0]), problem.index(params[1])
    p = np.array(point.p, dtype=float)
    tau0, ncol = np.asarray(point.mesh, float), int(point.ncol)
    profile = np.asarray(point.profile, float)
    mesh = CollocationMesh(tau0, ncol)
    sysm = _TwoParamSystem(problem, p, ia, ib, mesh)
    disc = sysm.disc
    if ntst != mesh.ntst:
        # re-discretise the start orbit on an error-equidistributing mesh of ntst intervals
        tmp = Discretisation(problem, p, ia, mesh)
        fine = tmp.adapted_mesh(profile, np.maximum(np.max(np.abs(profile), axis=0), 1e-12))
        tau_new = np.interp(np.linspace(0, 1, ntst + 1), np.linspace(0, 1, fine.ntst + 1),
                            fine.tau)
        coarse = CollocationMesh(tau_new, ncol)
        profile = tmp.evaluate(profile, coarse.nodes)
        profile[-1] = profile[0]
        sysm.set_mesh(coarse)
    is_ns = kind == "TR"              # complex Floquet operator, theta an unknown
    floquet = kind in ("TR", "PD")    # the operator with a Floquet boundary condition
    sa, sb = window.scales
    y0 = np.concatenate([profile.ravel(), [point.period, p[ia], p[ib]]])
    if is_ns:
        y0 = np.append(y0, theta0)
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
        if not floquet:
            F, Fy, _ = st["cache"]["eval"]
            return Fy[:, :nu + 1]
        Cz0 = np.zeros((CJ.C.shape[0], CJ.C.shape[1], 0))
        sp = _Sparse(disc.mesh.ntst, disc.mesh.ncol, n, 0)
        if not is_ns:
            return sp.coll_rows(CJ.C, Cz0, (nu, nu), per_left=1.0)    # v(1) + v(0) = 0
        theta = y[-1]
        return sp.coll_rows(CJ.C, Cz0, (nu, nu), per_left=-np.exp(1j * theta))

    def bordered(Lm: sps.csr_matrix):
        return _bordered_solve(Lm, st["B"], st["C"], is_ns)

    def init_borders(y: np.ndarray) -> None:
        F, Fy, CJ = sysm.evaluate(y[:sysm.size])
        st["cache"]["eval"] = (F, Fy, CJ)
        st["C"], st["B"] = _null_vectors(L_matrix(y, CJ), rng, is_ns)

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
        elif floquet:
            # PD: the real operator at theta = pi; the collocation rows of L are those of F_y
            ncoll = sysm.sp.N * sysm.sp.m * n
            w_rows = np.zeros(nu + 1)
            w_rows[:ncoll] = wv[:ncoll]
            vv = np.zeros(sysm.size)
            vv[:nu] = v
            eps = 1e-6 * (1.0 + np.linalg.norm(yy[:nu])) / max(np.linalg.norm(v), 1e-300)
            _, Fp, _ = sysm.evaluate(yy + eps * vv)
            _, Fm, _ = sysm.evaluate(yy - eps * vv)
            dg = -((Fp - Fm).T @ w_rows) / (2 * eps)
            G = np.concatenate([F, [g]])
            J = sps.vstack([Fy, sps.csr_matrix(dg[None, :])], format="csr")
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
            st["stop"] = {"LPC": "the orbits shrank to zero amplitude (a degenerate Hopf "
                                 "point)",
                          "TR": "the orbits shrank to zero amplitude (a double Hopf point)"
                          }.get(kind, "the orbits shrank to zero amplitude")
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
    bar, cb = point_counter(progress, max_steps, f"{kind} curve")
    try:
        res = palc(prob, y0, t0, settings, progress=cb, stop=lambda: st["stop"])
    except ConvergenceError as exc:
        raise ConvergenceError(f"{kind} curve could not start: {exc}",
                               where=problem.describe(params[0], float(p[ia]))) from None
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
    reason = st["reason"] or str(res.status)
    status, msg = res.status, res.message
    if st["stop"] and status is not Status.INTERRUPTED:
        status, msg = Status.COMPLETED, st["stop"]
    if kind == "PD":
        th = np.full(a.size, math.pi)
    return CycleCurve(type=kind, param_names=tuple(params), p=p, a=a, b=b, period=T, theta=th,
                      amplitude=np.array(amps), mesh=np.array(meshes), profiles=np.array(profs),
                      ncol=disc.mesh.ncol, closed=st["closed"], end_reason=reason,
                      status=status, message=msg, settings=settings, problem=problem)



