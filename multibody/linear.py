"""Straight rolling, linearisation and eigenvalues of the multibody model.

Method
------
Exudyn's own ``ComputeODE2Eigenvalues`` / ``ComputeLinearizedSystem`` ignore ODE1 coordinates
(the tyre deflection) and the stiffness of the tyre loads, so the Jacobian is taken from the
assembled system's right-hand side (Exudyn's ``ComputeODE1RHS``, ``ComputeODE2RHS`` and
``ComputeMassMatrix``), which contains every coupling: joint springs and dampers, tyre user
functions, inertia and gyroscopic terms. Two routes compute it:

* :func:`linear_analysis` and :func:`straight_rolling` use :class:`multibody.rhs.ReducedRHS`
  (the right-hand side directly in reduced coordinates on the set where the absolute wheel
  spin rates keep their conserved value; fourth-order stencils, ~1e-11 relative);
* :func:`full_jacobian` / :func:`linearise` / :func:`reduced_jacobian` difference the 11 full
  states (``GearModel.rhs``, steps :data:`FD_STEPS`) and reduce them afterwards - an
  independent check of the first route (they agree to ~1e-11, tests/test_multibody.py).

The reduction from 11 to 7 states: the wheel spin angles are cyclic (axisymmetric wheels) and
dropped; the absolute spin rate of each wheel, relative spin rate + omega_assembly . u_a, is
conserved (free bearings, no torque about the axle), so perturbations keep it fixed, which
expresses the relative spin-rate perturbations through the strut rates and removes the two
zero eigenvalues of the conserved spin momenta without changing any other eigenvalue. The
remaining states are the reduced model's (psi, delta, beta, psi', delta', beta', lambda) with
psi = psi_s - beta sin p, so that eigenvectors, participation and the equilibrium are reported
in the same coordinates as the reduced model.

Straight rolling is a root of the right-hand side with all rates zero (and the wheels
spinning at V / r when gyroscopic): Newton's method on (psi, delta, beta, lambda). (Exudyn's
static solver does not handle the ODE1 tyre state.) Hopf points, periodic orbits and curves
come from the continuation engine (:mod:`multibody.problem`, :mod:`multibody.bifurcation`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, linear_sum_assignment

from gear.parameters import Parameters
from continuation.errors import ConvergenceError
from gear.modal import (ModalAnalysisMixin, Mode, families_unknown, follow_modes_to_zero_load,
                        modes_of_jacobian)

from .build import IDX_LAMBDA, N_FULL, N_JOINTS, GearModel
from .rhs import ReducedRHS

__all__ = [
    "FD_STEPS",
    "MultibodyEquilibrium",
    "MultibodyLinearAnalysis",
    "effective_inertia",
    "full_jacobian",
    "hopf_crossings",
    "linear_analysis",
    "linearise",
    "mode_families",
    "modes_of",
    "reduced_jacobian",
    "reduced_rhs",
    "straight_rolling",
]

#: Central-difference steps for angles [rad], angular rates [rad/s] and lambda [m]. The
#: truncation error (step^2 times third derivatives) and the rounding error (1e-16 |f| / step)
#: balance near these values; eigenvalues are reproduced to about 1e-8 relative.
FD_STEPS = (1e-6, 1e-4, 1e-7)

_REDUCED_ROWS = [0, 1, 2, N_JOINTS, N_JOINTS + 1, N_JOINTS + 2, IDX_LAMBDA]


@dataclass(frozen=True)
class MultibodyEquilibrium:
    """Straight rolling of the multibody model.

    Attributes
    ----------
    x : ndarray (7,)
        Reduced coordinates (psi, delta, beta [rad], rates [rad/s] = 0, lambda [m]).
    x_full : ndarray (11,)
        Full Exudyn state (joint angles, joint rates, lambda).
    V, Fz : float
        Operating point [m/s], [N].
    residual : float
        max |dx/dt| at the solution (accelerations [rad/s^2], lambda' [m/s]).
    iterations : int
        Newton iterations.
    params : Parameters
        The parameter set.
    """

    x: np.ndarray
    x_full: np.ndarray
    V: float
    Fz: float
    residual: float
    iterations: int
    params: Parameters


@dataclass(frozen=True)
class MultibodyLinearAnalysis(ModalAnalysisMixin):
    """Eigen-analysis of straight rolling of the multibody model.

    Attributes
    ----------
    equilibrium : MultibodyEquilibrium
        Straight rolling.
    modes : tuple of Mode
        Sorted by decreasing real part (conjugate pairs adjacent, Im >= 0 first); the
        eigenvectors are in reduced coordinates.
    jacobian : ndarray (7, 7)
        Reduced Jacobian in the reduced model's coordinates.
    mass : str
        Mass configuration.
    gyroscopic : bool
        Whether the wheels spin at V / r.
    effective_inertia : ndarray (3,)
        Diagonal of the mass matrix in (psi, delta, beta) at straight rolling with the spin
        momenta fixed [kg m^2] (used to weight the modal participation).
    """

    equilibrium: MultibodyEquilibrium
    modes: tuple[Mode, ...]
    jacobian: np.ndarray
    mass: str
    gyroscopic: bool
    effective_inertia: np.ndarray


# ---------------------------------------------------------------------- Jacobians
def _steps(n: int) -> np.ndarray:
    hq, hv, hl = FD_STEPS
    h = np.empty(n)
    h[:N_JOINTS] = hq
    h[N_JOINTS:2 * N_JOINTS] = hv
    h[IDX_LAMBDA] = hl
    return h


def full_jacobian(model: GearModel, x: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian d(dx/dt)/dx (11, 11) of the full Exudyn system at x."""
    h = _steps(N_FULL)
    J = np.empty((N_FULL, N_FULL))
    for j in range(N_FULL):
        e = np.zeros(N_FULL)
        e[j] = h[j]
        J[:, j] = (model.rhs(x + e) - model.rhs(x - e)) / (2.0 * h[j])
    return J


def spin_constraint(model: GearModel, x: np.ndarray) -> np.ndarray:
    """Row vector c (3,) with omega_assembly . u_a = c . (beta', delta', psi_s') at x (exact:
    the rate is linear in the joint rates)."""
    base = x.copy()
    base[N_JOINTS:2 * N_JOINTS] = 0.0
    c = np.empty(3)
    for j in range(3):
        xv = base.copy()
        xv[N_JOINTS + j] = 1.0
        c[j] = model.assembly_rate_along_axle(xv)
    return c


def _reduction(model: GearModel, x: np.ndarray) -> np.ndarray:
    """T (11, 7): full-state perturbation from (beta, delta, psi_s, rates, lambda) at
    constant absolute spin rates and spin angles."""
    c = spin_constraint(model, x)
    T = np.zeros((N_FULL, 7))
    for i in range(3):
        T[i, i] = 1.0
        T[N_JOINTS + i, 3 + i] = 1.0
    T[N_JOINTS + 3, 3:6] = -c
    T[N_JOINTS + 4, 3:6] = -c
    T[IDX_LAMBDA, 6] = 1.0
    return T


def linearise(model: GearModel, x: np.ndarray) -> np.ndarray:
    """Jacobian (7, 7) in joint order (beta, delta, psi_s, rates, lambda) with the spin
    angles dropped and the spin momenta fixed (see module)."""
    J = full_jacobian(model, x)
    return J[_REDUCED_ROWS] @ _reduction(model, x)


def _to_reduced_matrix(model: GearModel) -> np.ndarray:
    C = model.geometry.to_reduced()
    S = np.zeros((7, 7))
    S[:3, :3] = C
    S[3:6, 3:6] = C
    S[6, 6] = 1.0
    return S


def reduced_jacobian(model: GearModel, x: np.ndarray) -> np.ndarray:
    """Jacobian (7, 7) in the reduced model's coordinates (psi, delta, beta, rates,
    lambda)."""
    S = _to_reduced_matrix(model)
    return S @ linearise(model, x) @ np.linalg.inv(S)


def effective_inertia(model: GearModel, x: np.ndarray) -> np.ndarray:
    """Diagonal (3,) of the mass matrix in (psi, delta, beta) with the spin momenta fixed
    [kg m^2]: for 'matched' it equals (I_psi, I_delta, I_beta cos^2 p) at the undeflected
    state."""
    M = model.mass_matrix(x)
    T = _reduction(model, x)[N_JOINTS:2 * N_JOINTS, 3:6]
    Mr = T.T @ M @ T  # joint rates (beta, delta, psi_s)
    Binv = model.geometry.from_reduced()
    Mq = Binv.T @ Mr @ Binv
    return np.diag(Mq).copy()


# ---------------------------------------------------------------------- equilibrium
def reduced_rhs(model: GearModel) -> ReducedRHS:
    """The fast reduced-coordinate evaluator of a model (:class:`multibody.rhs.ReducedRHS`,
    created on first use and kept with the model)."""
    r = model.__dict__.get("_reduced_rhs")
    if r is None:
        r = model.__dict__["_reduced_rhs"] = ReducedRHS(model)
    return r


def straight_rolling(model: GearModel, V: float, Fz: float, x0: np.ndarray | None = None,
                     *, tol: float = 1e-11, max_iter: int = 30) -> MultibodyEquilibrium:
    """Straight rolling at (V [m/s], Fz [N]): Newton on the multibody right-hand side.

    The unknowns are (psi, delta, beta, lambda) with all rates zero (and the wheels spinning
    at V / r if gyroscopic); the equations are the three accelerations and lambda' of
    :class:`multibody.rhs.ReducedRHS`, with its Jacobian.

    Parameters
    ----------
    model : GearModel
        The built model (its operating point is set to (V, Fz)).
    V, Fz : float
        Forward velocity (> 0) and vertical force (>= 0).
    x0 : ndarray (7,), optional
        Initial guess in reduced coordinates (default: undeflected).
    tol : float
        Convergence tolerance on the scaled Newton step.
    max_iter : int
        Iteration limit.

    Raises
    ------
    ConvergenceError
        If Newton's method fails.
    """
    model.set_operating_point(V, Fz)
    V, Fz = model.V, model.Fz
    y = np.zeros(7) if x0 is None else np.array(x0, dtype=float)
    y[3:6] = 0.0
    ev = reduced_rhs(model)
    idx = [0, 1, 2, 6]                   # unknowns psi, delta, beta, lambda
    rows = [3, 4, 5, 6]                  # accelerations, lambda'
    scale = np.array([1.0, 1.0, 1.0, model.params.L])
    if not model.tyre.ground:            # no tyre: lambda is frozen, only the angles move
        idx, rows, scale = idx[:3], rows[:3], scale[:3]
    for it in range(1, max_iter + 1):
        f, J = ev.f_fx(y[None, :])
        A = J[0][np.ix_(rows, idx)]
        try:
            dx = np.linalg.solve(A, -f[0][rows])
        except np.linalg.LinAlgError:
            raise ConvergenceError("singular Jacobian while solving for straight rolling",
                                   where=f"V = {V:g} m/s, Fz = {Fz:g} N") from None
        big = float(np.max(np.abs(dx[:3])))
        damp = max(1.0, big / 0.3)
        y[idx] += dx / damp
        if float(np.max(np.abs(dx / scale))) < tol and damp == 1.0:
            res = float(np.max(np.abs(ev.f(y[None, :])[0][rows])))
            return MultibodyEquilibrium(x=y.copy(), x_full=model.full_state(y), V=V, Fz=Fz,
                                        residual=res, iterations=it, params=model.params)
    raise ConvergenceError(f"Newton's method did not converge in {max_iter} iterations",
                           where=f"V = {V:g} m/s, Fz = {Fz:g} N")


def full_jacobian_columns(model: GearModel, x: np.ndarray, cols: list[int]) -> np.ndarray:
    """Central-difference columns ``cols`` of the full Jacobian (11, len(cols)) placed in an
    (11, 11) array (other columns zero)."""
    h = _steps(N_FULL)
    J = np.zeros((N_FULL, N_FULL))
    for j in cols:
        e = np.zeros(N_FULL)
        e[j] = h[j]
        J[:, j] = (model.rhs(x + e) - model.rhs(x - e)) / (2.0 * h[j])
    return J[:, cols]


# ---------------------------------------------------------------------- modes
def modes_of(J: np.ndarray, params: Parameters, inertia: np.ndarray, Fz: float
             ) -> tuple[Mode, ...]:
    """Eigenvalues and eigenvectors of a reduced-coordinate Jacobian as :class:`Mode`
    records: participation by :func:`gear.dof.modal_participation` (energy weighted
    with the joint stiffnesses, ``inertia`` [kg m^2] and the tyre's lateral spring at the
    vertical force Fz [N] for an oscillatory mode; amplitude in slip-angle units for a real
    one), dominant DoF its argmax - the reduced model's rule."""
    weights = params.replace(I_psi=float(max(inertia[0], 1e-12)),
                             I_delta=float(max(inertia[1], 1e-12)),
                             I_beta=float(max(inertia[2], 1e-12)))
    return modes_of_jacobian(J, weights, Fz)


def linear_analysis(model: GearModel, V: float, Fz: float,
                    x0: np.ndarray | None = None) -> MultibodyLinearAnalysis:
    """Straight rolling at (V, Fz) and the eigenvalues of the linearised multibody model."""
    eq = straight_rolling(model, V, Fz, x0)
    J = reduced_rhs(model).f_fx(eq.x[None, :])[1][0]
    inertia = effective_inertia(model, eq.x_full)
    return MultibodyLinearAnalysis(equilibrium=eq, modes=modes_of(J, model.params, inertia, Fz),
                                   jacobian=J, mass=model.mass_name,
                                   gyroscopic=model.gyroscopic, effective_inertia=inertia)


def mode_families(model: GearModel, V: float, Fz: float, eigenvalues: np.ndarray,
                  n_steps: int = 60) -> list[str]:
    """The uncoupled DoF each eigenvalue of straight rolling at (V, Fz) descends from.

    The multibody model's modes are followed by continuity along Fz -> 0 at fixed V (steps
    matched by eigenvector overlap with the eigenvalue distance as a tie-breaker); at Fz = 0
    the tyre forces vanish and the dominant DoF of each mode names its family - the same
    definition as :func:`reduced_model.linear.mode_families`, applied to this model.

    Returns
    -------
    list of str
        'psi', 'delta', 'beta' or 'lambda' for every entry of ``eigenvalues``.

    Raises
    ------
    ConvergenceError
        If straight rolling is lost on the way to Fz = 0 (the branch of straight rolling in
        Fz can fold at a high load): the families are then unknown, and the message says so
        and names the load where it was lost (:func:`gear.modal.families_unknown`, the
        reduced model's message).
    """
    try:
        return follow_modes_to_zero_load(
            lambda fz, x0: linear_analysis(model, V, fz, x0=x0), Fz, eigenvalues, n_steps)
    except ConvergenceError as exc:
        raise families_unknown(exc, V, Fz, n_steps) from None
    finally:
        model.set_operating_point(V, Fz)


# ---------------------------------------------------------------------- Hopf points
def hopf_crossings(pairs: Callable[[float], np.ndarray], v_min: float, v_max: float,
                   n_grid: int = 60, xtol: float = 1e-6,
                   on_grid_point: Callable[[float], None] | None = None
                   ) -> list[tuple[float, complex, str]]:
    """Crossings of the imaginary axis by complex pairs as V varies (model-independent).

    Every complex pair (``pairs(V)`` returns the eigenvalues with Im > 0 [1/s]) is followed
    over a geometric grid of ``n_grid`` velocities in [v_min, v_max], matched between
    neighbouring grid points by the assignment that minimises the eigenvalue distances (a
    pair that appears or disappears, where a mode becomes overdamped, starts or ends a
    track; a real eigenvalue crossing zero is not a Hopf point and is not reported). Where
    the real part of a pair changes sign, Brent's method locates the crossing on the real part
    of the pair closest to the linear interpolation of the tracked eigenvalue.

    ``on_grid_point(V)`` is called after each grid point (progress reporting).

    Returns
    -------
    list of (V [m/s], eigenvalue at V, 'loss' or 'gain')
        Sorted by V. 'loss': the pair's real part increases through zero with V.
    """
    grid = np.geomspace(v_min, v_max, int(n_grid))
    # a track is a list of (grid index, eigenvalue); pairs may appear or disappear where a
    # complex pair turns into two real eigenvalues (overdamping), so the count may change
    tracks: list[list[tuple[int, complex]]] = []
    active: list[int] = []
    for gi, V in enumerate(grid):
        ev = np.asarray(pairs(float(V)), dtype=complex)
        new_active: list[int] = []
        used: set[int] = set()
        if active and ev.size:
            last = np.array([tracks[i][-1][1] for i in active])
            r, c = linear_sum_assignment(np.abs(last[:, None] - ev[None, :]))
            for i, j in zip(r, c):
                tracks[active[i]].append((gi, complex(ev[j])))
                new_active.append(active[i])
                used.add(int(j))
        for j in range(ev.size):
            if j not in used:
                tracks.append([(gi, complex(ev[j]))])
                new_active.append(len(tracks) - 1)
        active = new_active
        if on_grid_point is not None:
            on_grid_point(float(V))
    out: list[tuple[float, complex, str]] = []
    for tr in tracks:
        for (k, sa), (k1, sb) in zip(tr[:-1], tr[1:]):
            if not (sa.real * sb.real < 0.0 or sb.real == 0.0):
                continue
            a, b = float(grid[k]), float(grid[k1])

            def nearest(V: float, a: float = a, b: float = b, sa: complex = sa,
                        sb: complex = sb) -> complex:
                ev = np.asarray(pairs(V), dtype=complex)
                guess = sa + (V - a) / (b - a) * (sb - sa)
                if ev.size == 0:
                    return guess
                return complex(ev[int(np.argmin(np.abs(ev - guess)))])

            v0 = brentq(lambda V: nearest(V).real, a, b, xtol=xtol)
            out.append((float(v0), nearest(v0), "loss" if sb.real > sa.real else "gain"))
    return sorted(out, key=lambda h: h[0])
