"""Straight rolling, linearisation and eigenvalues of the multibody model; Hopf points in V.

Method
------
Exudyn's own ``ComputeODE2Eigenvalues`` / ``ComputeLinearizedSystem`` ignore ODE1 coordinates
(the tyre deflection) and the stiffness of the tyre loads, so the Jacobian is taken by central
differences of the assembled system's right-hand side ``GearModel.rhs`` (Exudyn's
``ComputeODE1RHS``, ``ComputeODE2RHS`` and ``ComputeMassMatrix``), which contains every
coupling: joint springs and dampers, tyre user functions, inertia and gyroscopic terms.

The eleven full states are reduced to seven before the eigenvalue problem:

* the wheel spin angles are cyclic (axisymmetric wheels): their columns vanish and they are
  dropped;
* the absolute spin rate of each wheel, relative spin rate + omega_assembly . u_a, is
  conserved (free bearings, no torque about the axle). Perturbations keep it fixed, which
  expresses the relative spin-rate perturbations through the strut rates; the spin-rate rows
  are then implied and dropped. This removes the two zero eigenvalues of the conserved spin
  momenta without changing any other eigenvalue.

The remaining states (beta, delta, psi_s, their rates, lambda) are mapped to the reduced
model's coordinates (psi, delta, beta, psi', delta', beta', lambda) with psi = psi_s - beta
sin p, so that eigenvectors, participation and the equilibrium are reported in the same
coordinates as the reduced model.

Straight rolling is a root of the right-hand side with all rates zero (and the wheels
spinning at V / r when gyroscopic): Newton's method on (beta, delta, psi_s, lambda) with the
same finite-difference Jacobian. (Exudyn's static solver does not handle the ODE1 tyre state.)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, linear_sum_assignment

from reduced_model.errors import ConvergenceError, ParameterError
from reduced_model.linear import ModalAnalysisMixin, Mode, modal_participation
from reduced_model.parameters import Parameters, validate_operating_point

from .build import IDX_LAMBDA, N_FULL, N_JOINTS, GearModel

__all__ = [
    "FD_STEPS",
    "HopfPoint",
    "MultibodyEquilibrium",
    "MultibodyLinearAnalysis",
    "effective_inertia",
    "full_jacobian",
    "hopf_crossings",
    "hopf_points",
    "linear_analysis",
    "linearise",
    "modes_of",
    "reduced_jacobian",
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


@dataclass(frozen=True)
class HopfPoint:
    """A crossing of the imaginary axis by a complex pair as V varies.

    Attributes
    ----------
    v : float
        Forward velocity [m/s].
    freq_hz : float
        Frequency of the critical pair [Hz].
    dominant_dof : str
        psi, delta or beta.
    direction : str
        'loss' (the pair becomes unstable as V increases) or 'gain'.
    """

    v: float
    freq_hz: float
    dominant_dof: str
    direction: str

    def to_dict(self) -> dict:
        """The CLI record: v, freq_hz, lyapunov (None: not computed), dominant_dof."""
        return {"v": self.v, "freq_hz": self.freq_hz, "lyapunov": None,
                "dominant_dof": self.dominant_dof, "direction": self.direction}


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
def straight_rolling(model: GearModel, V: float, Fz: float, x0: np.ndarray | None = None,
                     *, tol: float = 1e-11, max_iter: int = 30) -> MultibodyEquilibrium:
    """Straight rolling at (V [m/s], Fz [N]): Newton on the multibody right-hand side.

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
    x = model.full_state(y)
    idx = [0, 1, 2, IDX_LAMBDA]          # unknowns
    rows = [N_JOINTS, N_JOINTS + 1, N_JOINTS + 2, IDX_LAMBDA]  # accelerations, lambda'
    scale = np.array([1.0, 1.0, 1.0, model.params.L])
    if not model.tyre.ground:            # no tyre: lambda is frozen, only the angles move
        idx, rows, scale = idx[:3], rows[:3], scale[:3]
    for it in range(1, max_iter + 1):
        f = model.rhs(x)
        J = full_jacobian_columns(model, x, idx)[rows]
        try:
            dx = np.linalg.solve(J, -f[rows])
        except np.linalg.LinAlgError:
            raise ConvergenceError("singular Jacobian while solving for straight rolling",
                                   where=f"V = {V:g} m/s, Fz = {Fz:g} N") from None
        big = float(np.max(np.abs(dx[:3])))
        damp = max(1.0, big / 0.3)
        x[idx] += dx / damp
        if float(np.max(np.abs(dx / scale))) < tol and damp == 1.0:
            x = model.full_state(model.reduced_state(x))  # spin rates consistent
            res = float(np.max(np.abs(model.rhs(x)[rows])))
            return MultibodyEquilibrium(x=model.reduced_state(x), x_full=x, V=V, Fz=Fz,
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
def _classify(s: complex, v: np.ndarray, part: dict[str, float], L: float) -> str:
    if abs(s.imag) < 1e-9 * max(1.0, abs(s)):
        if abs(v[6]) / L > max(abs(v[0]), abs(v[1]), abs(v[2])):
            return "lambda"
    return max(part, key=part.get)


def modes_of(J: np.ndarray, params: Parameters, inertia: np.ndarray) -> tuple[Mode, ...]:
    """Eigenvalues and eigenvectors of a reduced-coordinate Jacobian as :class:`Mode`
    records (participation weighted with the joint stiffnesses and ``inertia``)."""
    weights = params.replace(I_psi=float(max(inertia[0], 1e-12)),
                             I_delta=float(max(inertia[1], 1e-12)),
                             I_beta=float(max(inertia[2], 1e-12)))
    vals, vecs = np.linalg.eig(J)
    order = sorted(range(len(vals)), key=lambda i: (-round(vals[i].real, 9), -vals[i].imag))
    out = []
    for i in order:
        s = complex(vals[i])
        v = vecs[:, i].copy()
        j = int(np.argmax(np.abs(v[:3])))
        if abs(v[j]) > 0:
            v = v * (abs(v[j]) / v[j])
        v = v / np.linalg.norm(v)
        part = modal_participation(s, v, weights)
        out.append(Mode(eigenvalue=s, growth_rate=s.real, freq_hz=abs(s.imag) / (2 * math.pi),
                        damping_ratio=(-s.real / abs(s)) if abs(s) > 0 else 0.0,
                        participation=part, dominant_dof=_classify(s, v, part, params.L),
                        eigenvector=v))
    return tuple(out)


def linear_analysis(model: GearModel, V: float, Fz: float,
                    x0: np.ndarray | None = None) -> MultibodyLinearAnalysis:
    """Straight rolling at (V, Fz) and the eigenvalues of the linearised multibody model."""
    eq = straight_rolling(model, V, Fz, x0)
    J = reduced_jacobian(model, eq.x_full)
    inertia = effective_inertia(model, eq.x_full)
    return MultibodyLinearAnalysis(equilibrium=eq, modes=modes_of(J, model.params, inertia),
                                   jacobian=J, mass=model.mass_name,
                                   gyroscopic=model.gyroscopic, effective_inertia=inertia)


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


def hopf_points(model: GearModel, Fz: float, v_min: float = 0.05, v_max: float = 350.0,
                n_grid: int = 60, xtol: float = 1e-6, progress: bool = False
                ) -> list[HopfPoint]:
    """Hopf points of straight rolling of the multibody model in V at fixed Fz.

    Parameters
    ----------
    model : GearModel
        The model.
    Fz : float
        Vertical force [N] (>= 0).
    v_min, v_max : float
        Velocity range [m/s], 0 < v_min < v_max.
    n_grid : int
        Grid points of the pair tracking (>= 8), see :func:`hopf_crossings`.
    xtol : float
        Absolute tolerance of the crossing velocity [m/s].
    progress : bool
        Show a tqdm progress bar over the V grid.

    Returns
    -------
    list of HopfPoint
        Sorted by velocity, with the frequency and dominant DoF of the critical pair.
    """
    validate_operating_point(v_min, Fz)
    if not (isinstance(v_max, (int, float)) and math.isfinite(v_max) and v_max > v_min):
        raise ParameterError(f"v_max = {v_max!r} m/s must be finite and > v_min = {v_min:g}")
    if int(n_grid) < 8:
        raise ParameterError(f"n_grid = {n_grid!r} must be >= 8")

    def pairs(V: float) -> np.ndarray:
        return np.array([m.eigenvalue for m in
                         linear_analysis(model, V, Fz).oscillatory_modes()])

    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=int(n_grid), desc=f"multibody Hopf scan Fz={Fz:g}", unit="V")
    try:
        crossings = hopf_crossings(pairs, v_min, v_max, n_grid, xtol,
                                   (lambda _v: bar.update(1)) if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    out = []
    for v, s, direction in crossings:
        la = linear_analysis(model, v, Fz)
        mode = min(la.oscillatory_modes(), key=lambda m: abs(m.eigenvalue - s))
        out.append(HopfPoint(v=v, freq_hz=mode.freq_hz, dominant_dof=mode.dominant_dof,
                             direction=direction))
    return out
