"""Two-parameter continuation of folds (LPC), torus bifurcations (TR) and period doublings
(PD) of periodic orbits.

Both use minimally augmented systems on the collocation discretisation (as MatCont and
BifurcationKit do): the periodic orbit (u, T) at parameters (a, b) satisfies the collocation
system F(u, T, a, b) = 0 (with periodicity and the integral phase condition), and one or two
scalar functions g, defined by a bordered linear system, vanish at the bifurcation.

* LPC (fold of cycles): A = dF/d(u, T) is singular at a fold. With border vectors B, C,

      [A  B] [v]   [0]          [A  B]^T [w]   [0]
      [C' 0] [g] = [1],         [C' 0]   [g] = [1],

  g = 0 on the fold curve, and dg/dz = -w' (dA/dz) v.
* TR (torus, Neimark-Sacker): the variational operator with a Floquet boundary condition,
  L_theta v = (v' - T f_x(u) v on the mesh, v(1) - exp(i theta) v(0)), has a complex kernel
  when exp(i theta) is a multiplier. With complex borders, g(u, T, a, b, theta) is complex and
  Re g = Im g = 0 (one extra unknown theta, the torus rotation angle).
* PD (period doubling): the same operator at theta = pi, v(1) + v(0) = 0, which is real, so g
  is one real function as for the fold.

The derivatives of w' A(z) v are second derivatives of F; they are computed without any tensor
as central differences, along v, of w' times the collocation blocks: grad (w' A(z) v) ~=
[w' F_z(z + e v) - w' F_z(z - e v)] / (2 e). The border vectors are reset to the current null
vectors after every step. Every linear system - the bordered systems of g and their
transposes, and the curve's Newton system - is solved by the structured (bordered
almost-block-diagonal) elimination of :mod:`._babd_curves`, in real arithmetic (the complex
Floquet operator of the torus curve in a real two-copy form), as the one-parameter cycles are.

A curve ends when it leaves the window, closes on itself, when its orbits shrink to zero
amplitude (it has reached a degenerate Hopf point, for LPC, or a double Hopf point, for TR),
when theta reaches 0 or pi (strong resonances, TR), or on a failure.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ._babd_curves import (CurveJacobian, collocation_vecmat, floquet_bordered,
                           floquet_null_vectors, fold_bordered, fold_null_vectors)
from ._curve_watch import CurveWatch
from .branch import BranchMixin
from .collocation import CollocationMesh, Discretisation
from .errors import ConvergenceError, ParameterError
from .io import TRANSIENT
from .palc import PALCProblem, palc, point_counter
from .points import Codim2Point, CyclePoint
from .problem import ODEProblem, parameter_pair
from .settings import ContinuationSettings, Status, Window

__all__ = ["CycleCurve", "cycle_curve", "CURVE_KINDS", "CORRECTED_ON_CURVE", "locate_cycle_point"]

#: The kinds of cycle curves, by the special point they continue.
CURVE_KINDS = ("LPC", "TR", "PD")

#: The message of the one-point curve of ``cycle_curve(..., correct_only=True)``.
CORRECTED_ON_CURVE = "the start orbit corrected on the curve's defining system (no step)"


@dataclass(frozen=True, repr=False)
class CycleCurve(BranchMixin):
    """A curve of LPC, TR or PD points in two parameters.

    Attributes
    ----------
    type : str
        'LPC' (fold of cycles), 'TR' (torus) or 'PD' (period doubling): the type of the
        special points it continues (``kind`` before: read from old files, and a read-only
        alias for one release).
    param_names : tuple of str
        (a, b).
    p : ndarray
        Full parameter vector (others fixed).
    a, b : ndarray (M,)
        The curve.
    period : ndarray (M,)
        Period of the critical orbit (time units of the problem).
    theta : ndarray (M,)
        Torus rotation angle [rad] (TR; pi for PD; nan for LPC).
    amplitude : ndarray (M,)
        RMS amplitude of the critical orbit (same units as the state).
    mesh : ndarray (M, NTST + 1)
        Mesh of each critical orbit.
    profiles : ndarray (M, NTST NCOL + 1, n)
        Node values of each critical orbit (to restart one-parameter continuation from).
    ncol : int
        Collocation points per interval.
    closed : bool
        The curve closed on itself.
    end_reason : str
        Why it ended (window, closed, zero_amplitude, resonance, joined, or the driver status).
    status : Status
        Driver status.
    message : str
        How it ended, and where.
    special_points : tuple of Codim2Point
        Codimension-two points found on the curve (none are detected on cycle curves yet).
    settings : ContinuationSettings
        The resolved settings (window included).
    problem : ODEProblem or None
        The problem (transient: not saved).
    """

    _along = ("a", "b", "period", "theta", "amplitude", "mesh", "profiles")
    _joined = ("end_reason",)
    _renamed_fields: ClassVar[dict[str, str]] = {"kind": "type"}

    type: str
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
    status: Status
    message: str
    special_points: tuple[Codim2Point, ...] = ()
    settings: ContinuationSettings = field(default_factory=ContinuationSettings)
    problem: Any = field(default=None, compare=False, repr=False, metadata=TRANSIENT)
    #: how to rebuild the problem after loading (see :mod:`.registry`); set from ``problem``
    problem_spec: str = field(default="", compare=False, repr=False)
    #: floating-point warnings numpy raised inside the problem's own functions during the
    #: run (e.g. ``"overflow (49 times)"``), collected instead of printed; () for none (and
    #: for files written before the field existed)
    warnings: tuple[str, ...] = field(default=())

    @property
    def kind(self) -> str:
        """Deprecated alias of :attr:`type` (one release)."""
        return self.type

    def point_at(self, index: int, *, param: str | None = None, p: np.ndarray | None = None,
                 problem: ODEProblem | None = None) -> CyclePoint:
        """The critical orbit ``index`` of the curve as a special point of the curve's type
        ('LPC', 'TR' or 'PD', with its torus angle) to continue from:
        ``continuation(curve.point_at(k), (a, b))`` restarts the curve there, in any pair of
        parameters.

        Parameters
        ----------
        index : int
            The curve point.
        param : str, optional
            The parameter the point is taken as found in (default the curve's a).
        p : ndarray, optional
            Full parameter vector of the point (default the curve's at ``index``: its p with
            a[index], b[index]); another one (e.g. a refined point between two computed ones,
            or the same point in another problem's parameters) takes the orbit as it is.
        problem : ODEProblem, optional
            The problem the point is bound to (default the curve's; another one must have the
            same state).
        """
        problem = problem or self.problem
        if problem is None:
            raise ParameterError("point_at: this curve is not bound to a problem (pass "
                                 "problem=)")
        k = int(index)
        if not -self.a.size <= k < self.a.size:
            raise ParameterError(f"point_at: index = {index!r} must be in [0, {self.a.size})")
        if p is None:
            p = np.array(self.p, dtype=float)
            p[problem.index(self.param_names[0])] = self.a[k]
            p[problem.index(self.param_names[1])] = self.b[k]
        p = np.asarray(p, dtype=float)
        name = param or self.param_names[0]
        profile = np.asarray(self.profiles[k])
        pt = CyclePoint(type=self.type, index=k, param_name=name,
                        param=float(p[problem.index(name)]), p=p,
                        x=np.asarray(profile[0], float), period=float(self.period[k]),
                        ncol=int(self.ncol), mesh=np.asarray(self.mesh[k]), profile=profile,
                        torus_angle=float(self.theta[k]))
        pt = self._bind(pt)
        if problem is not self.problem:     # bound to another problem: not the curve's spec
            pt = dataclasses.replace(pt, problem=problem, problem_spec="")
        return pt

    def point_where(self, name: str, value: float, *, near: float | None = None,
                    param: str | None = None, ntst: int | None = None,
                    problem: ODEProblem | None = None) -> CyclePoint:
        """The critical orbit where the curve crosses ``name = value``, corrected there on the
        curve's own defining system (the collocation system and the fold, torus or
        period-doubling condition) with ``name`` fixed at ``value`` and the curve's other
        parameter free: a point of the curve's type exactly on that line (to the Newton
        tolerance), not an interpolation between two computed points.

        ``continuation(curve.point_where("b", b0, param="a"))`` then starts the
        one-parameter branch in ``a`` at ``b = b0`` through it - at an LPC point, along the
        fold's tangent (:func:`~continuation.cycles.cycles_from_fold`).

        Parameters
        ----------
        name : str
            One of the curve's two parameters (``param_names``).
        value : float
            Its value on the line (parameter units).
        near : float, optional
            Where the curve crosses the line more than once: the crossing whose other
            parameter (by linear interpolation between the computed points) is nearest to
            ``near`` (required then).
        param : str, optional
            The parameter the point is taken as found in (default: the curve's other one).
        ntst : int, optional
            Mesh intervals of the corrected orbit (default: those of the computed point next
            to the crossing); another number re-discretises it first on an
            error-equidistributing mesh (as :func:`cycle_curve` does).
        problem : ODEProblem, optional
            The problem (default the curve's).

        Raises
        ------
        ParameterError
            If ``name`` is not one of the curve's parameters, the curve does not cross the
            line, or crosses it more than once and ``near`` is not given.
        ConvergenceError
            If the corrector does not converge (the curve's points next to the line are too
            far from it).
        """
        problem = problem or self.problem
        if problem is None:
            raise ParameterError("point_where: this curve is not bound to a problem (pass "
                                 "problem=)")
        if name not in self.param_names:
            raise ParameterError(f"point_where: name = {name!r} must be one of the curve's "
                                 f"parameters {self.param_names}")
        value = float(value)
        first = name == self.param_names[0]
        other = self.param_names[1] if first else self.param_names[0]
        along, across = (self.a, self.b) if first else (self.b, self.a)
        hits = []       # (the other parameter there, the computed point nearer to it)
        for j in range(along.size):
            if along[j] == value:
                hits.append((float(across[j]), j))
            elif j + 1 < along.size and (along[j] - value) * (along[j + 1] - value) < 0:
                s = (value - along[j]) / (along[j + 1] - along[j])
                hits.append((float(across[j] + s * (across[j + 1] - across[j])),
                             j if s < 0.5 else j + 1))
        if not hits:
            raise ParameterError(f"point_where: the curve does not cross {name} = {value:g} "
                                 f"(its {name} runs over [{np.min(along):g}, "
                                 f"{np.max(along):g}])")
        if len(hits) > 1 and near is None:
            at = ", ".join(f"{h[0]:.6g}" for h in hits)
            raise ParameterError(f"point_where: the curve crosses {name} = {value:g} "
                                 f"{len(hits)} times (at {other} = {at}): choose one with "
                                 "near=")
        _, k = min(hits, key=lambda h: abs(h[0] - near)) if near is not None else hits[0]
        q = np.array(self.p, dtype=float)
        q[problem.index(self.param_names[0])] = self.a[k]
        q[problem.index(self.param_names[1])] = self.b[k]
        q[problem.index(name)] = value
        start = self.point_at(k, param=other, p=q, problem=problem)
        w = self.settings.window
        if w is not None and first:     # in (other, name): the window's sides swapped
            w = Window(w.b_min, w.b_max, w.a_min, w.a_max)
        st = ContinuationSettings(window=w, ntst=ntst, newton_tol=self.settings.newton_tol,
                                  newton_max_iter=self.settings.newton_max_iter)
        pt = locate_cycle_point(start, (other, name), settings=st, problem=problem)
        return pt if param in (None, other) else dataclasses.replace(
            pt, param_name=param, param=float(pt.p[problem.index(param)]))

    def _columns(self) -> dict[str, np.ndarray]:
        a, b = self.param_names
        return {a: self.a, b: self.b, "period": self.period, "theta": self.theta,
                "amplitude": self.amplitude}


class _TwoParamBlocks:
    """Collocation system F(u, T, a, b) in blocks: F, the cycle Jacobian in (u, T, a), the
    b column Cb (NTST, NCOL n) and Cz3 = [dF/dT, dF/da, dF/db] (NTST, NCOL n, 3)."""

    def __init__(self, problem: ODEProblem, p: np.ndarray, ia: int, ib: int,
                 mesh: CollocationMesh):
        self.problem, self.ia, self.ib = problem, ia, ib
        self.disc = Discretisation(problem, p, ia, mesh)
        self.n = problem.n

    @property
    def nu(self) -> int:
        return self.disc.n_u

    @property
    def size(self) -> int:
        return self.disc.n_u + 3

    def set_mesh(self, mesh: CollocationMesh) -> None:
        self.disc.set_mesh(mesh)

    def params_of(self, y: np.ndarray) -> np.ndarray:
        q = self.disc.p.copy()
        q[self.ia], q[self.ib] = y[-2], y[-1]
        return q

    def evaluate(self, y: np.ndarray):
        d = self.disc
        d.p[self.ib] = y[-1]
        yy = y[:-1]
        F, CJ, fb = d.residual_jacobian_fp(yy, self.ib)
        mesh = d.mesh
        N, m, n = mesh.ntst, mesh.ncol, self.n
        Cb = -(mesh.h * y[-3])[:, None] * fb.reshape(N, m * n)
        return F, CJ, Cb, np.concatenate([CJ.Cz, Cb[:, :, None]], axis=2)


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
    v, _ = floquet_null_vectors(CJ, theta, np.random.default_rng(11))
    return v.reshape(-1, problem.n)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _amplitude(disc: Discretisation, U: np.ndarray) -> float:
    w = disc.mesh.node_weights
    dev = U - w @ U
    return float(np.sqrt(np.sum(w[:, None] * dev * dev)))


def locate_cycle_point(point: CyclePoint, params: tuple[str, str], *,
                       settings: ContinuationSettings | None = None,
                       problem: ODEProblem | None = None) -> CyclePoint:
    """The fold (LPC), torus (TR) or period-doubling (PD) point of cycles next to the orbit of
    ``point`` at b fixed at its value: Newton on the curve's defining system (the collocation
    system and the condition g = 0 of :func:`cycle_curve`) in the unknowns (orbit, period,
    a[, torus angle]), with ``params = (a, b)`` - the point of that curve on the line b =
    p[b]. The analogue of :func:`~continuation.locate_hopf` for cycles: e.g. an LPC curve's
    computed point next to a line of b taken onto the line, from which
    ``continuation(point)`` starts the branch in a through the fold
    (:func:`~continuation.cycles.cycles_from_fold`).

    Parameters
    ----------
    point : CyclePoint
        Its type (LPC, TR or PD) is the condition; its orbit, period, torus angle (TR) and
        parameter vector ``p`` (b at the line's value, a the first guess) are the start.
    params : (str, str)
        (a, b): a is freed, b fixed.
    settings : ContinuationSettings, optional
        ``ntst``: re-discretise the orbit on that many intervals of an error-equidistributing
        mesh first (default: the point's own mesh); ``newton_tol``, ``newton_max_iter``;
        ``window`` (only its sides scale the unknowns; default one of width 2 max(1, |a|)
        by 2 max(1, |b|) about the point).
    problem : ODEProblem, optional
        The problem (default the point's).

    Returns
    -------
    CyclePoint
        Of the point's type, in parameter a, with ``p`` at the located a and b unchanged.

    Raises
    ------
    ConvergenceError
        If Newton does not converge (no such point near the orbit at this b).
    ParameterError
        For a point of another type, or parameters the problem does not have.
    """
    problem = problem or point.problem
    if problem is None:
        raise ParameterError("locate_cycle_point: the point is not bound to a problem (pass "
                             "problem=)")
    if point.type not in CURVE_KINDS:
        raise ParameterError(f"locate_cycle_point: an LPC, TR or PD point, not a "
                             f"{point.type!r} point")
    a, b = parameter_pair(params, "locate_cycle_point")
    p = np.asarray(point.p, dtype=float)
    va, vb = float(p[problem.index(a)]), float(p[problem.index(b)])
    user = settings or ContinuationSettings()
    window = user.window
    if window is None:
        sa, sb = max(1.0, abs(va)), max(1.0, abs(vb))
        window = Window(va - sa, va + sa, vb - sb, vb + sb)
    own = int(np.asarray(point.mesh).size) - 1
    st = user.replace(window=window, ntst=user.ntst or own)
    c = cycle_curve(point, (a, b), settings=st, problem=problem, correct_only=True)
    return c.point_at(0, param=a, problem=problem)


def cycle_curve(point: CyclePoint, params: tuple[str, str], *,
                settings: ContinuationSettings | None = None, direction: int = 1,
                progress: bool = False, known: Callable[[float, float], bool] | None = None,
                problem: ODEProblem | None = None, correct_only: bool = False) -> CycleCurve:
    """Follow the fold (LPC), torus (TR) or period-doubling (PD) curve through the orbit of
    ``point`` in ``params = (a, b)``, in one direction (the worker of
    :func:`~continuation.continuation` for ``continuation(cycle_point, (a,
    b))``).

    The kind of curve is the point's type. The start orbit is re-discretised on
    ``settings.ntst`` intervals of an error-equidistributing mesh (kind ``cycle_curve``: 25;
    set it to the point's NTST to keep its mesh); steps are fractions of ``settings.window``.
    ``known(a, b)`` (optional) says whether a point lies on a curve already computed; the
    continuation stops when it has run along one for three steps.

    The first point is the start orbit corrected on the curve's defining system at the
    point's b, a free (the arclength row of the first correction fixes b). ``correct_only``:
    that point alone, no step (:meth:`CycleCurve.point_where`).
    """
    problem = problem or point.problem
    kind = point.type
    if kind not in CURVE_KINDS:
        raise ParameterError(f"a two-parameter curve of cycles starts at an LPC, TR or PD "
                             f"point, not at a {kind!r} point")
    settings = (settings or ContinuationSettings()).resolved("cycle_curve")
    window = settings.window_or_raise("a curve")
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
    sysm = _TwoParamBlocks(problem, p, ia, ib, mesh)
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
    watch = CurveWatch(window, params, ds_max, chords=True)
    st = {"B": None, "C": None, "stop": None, "closed": False,
          "max_amp": 0.0, "steps": 0, "reason": "", "cache": {}}

    def weights() -> np.ndarray:
        w_u = np.repeat(disc.mesh.node_weights, n) * 1e-6
        tail = [1e-6, 1.0 / sa ** 2, 1.0 / sb ** 2] + ([1e-6] if is_ns else [])
        return np.concatenate([w_u, tail])

    w = weights()

    # ------------------------------------------------------------ bordered systems
    def bordered(y: np.ndarray, CJ):
        """v, w, g of the bordered system of the curve's singular operator (structured)."""
        if not floquet:
            return fold_bordered(CJ, st["B"], st["C"])
        return floquet_bordered(CJ, y[-1] if is_ns else math.pi, st["B"], st["C"])

    def init_borders(y: np.ndarray) -> None:
        F, CJ, Cb, Cz3 = sysm.evaluate(y[:sysm.size])
        if not floquet:
            st["C"], st["B"] = fold_null_vectors(CJ, rng)
        else:
            st["C"], st["B"] = floquet_null_vectors(CJ, y[-1] if is_ns else math.pi, rng)

    # ------------------------------------------------------------ residual / Jacobian
    def residual_jacobian(y: np.ndarray):
        nu = sysm.nu
        yy = y[:sysm.size]
        F, CJ, Cb, Cz3 = sysm.evaluate(yy)
        v, wv, g = bordered(y, CJ)
        ncoll = CJ.N * CJ.m * n

        def grad_along(comp: np.ndarray, k: int, w_coll: np.ndarray) -> np.ndarray:
            # w_coll^T d/dy (F_coll,y) along comp, by central differences of the blocks
            vv = np.zeros(sysm.size)
            vv[:k] = comp
            eps = 1e-6 * (1.0 + np.linalg.norm(yy[:nu])) / max(np.linalg.norm(comp), 1e-300)
            _, CJp, _, Czp = sysm.evaluate(yy + eps * vv)
            _, CJm, _, Czm = sysm.evaluate(yy - eps * vv)
            return (collocation_vecmat(CJp.C, Czp, w_coll)
                    - collocation_vecmat(CJm.C, Czm, w_coll)) / (2 * eps)

        if is_ns:
            w_coll = np.conj(wv[:ncoll])
            dg = -(grad_along(v.real, nu, w_coll) + 1j * grad_along(v.imag, nu, w_coll))
            wb = np.conj(wv[nu - n:nu])                 # boundary rows of L
            dtheta = -(wb @ (-1j * np.exp(1j * y[-1]) * v[:n]))
            dg_full = np.concatenate([dg, [dtheta]])
            G = np.concatenate([F, [g.real, g.imag]])
            J = CurveJacobian(CJ, Cb, np.vstack([dg_full.real, dg_full.imag]), n_extra=1)
        elif floquet:
            dg = -grad_along(v, nu, wv[:ncoll])
            G = np.concatenate([F, [g]])
            J = CurveJacobian(CJ, Cb, dg[None, :])
        else:
            dg = -grad_along(v, nu + 1, wv[:ncoll])
            G = np.concatenate([F, [g]])
            J = CurveJacobian(CJ, Cb, dg[None, :])
        st["cache"]["vw"] = (v, wv)
        return G, J

    def solve(DF, t, rhs):
        return DF.solve_bordered(w * t, rhs)

    def accept(y, DF):
        st["steps"] += 1
        if adapt_every and st["steps"] % adapt_every == 0:
            U = disc.nodes_of(y[:sysm.nu + 2])
            scale = np.maximum(np.max(np.abs(U), axis=0), 1e-12)
            new_mesh = disc.adapted_mesh(U, scale)
            y_uTa = disc.remesh(y[:sysm.nu + 2], new_mesh)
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
        if watch.begin(a, b):
            st["T0"] = float(y[sysm.nu])
            return
        if watch.outside(a, b):
            st["stop"], st["reason"] = watch.stop, "window"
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
        # closed (the chord rule of :class:`._curve_watch.CurveWatch`): the same orbit (the
        # start's period within 2 %), passed the same way
        watch.check_closed(a, b, same=abs(float(y[sysm.nu]) - st["T0"]) < 0.02 * st["T0"])
        if watch.closed:
            st["stop"], st["reason"], st["closed"] = watch.stop, "closed", True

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
        res = palc(prob, y0, t0, settings, progress=cb,
                   stop=(lambda: CORRECTED_ON_CURVE) if correct_only else (lambda: st["stop"]))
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
