"""Which degree of freedom dominates: the one decision behind every shimmy-type label.

The gear has three mechanical DoFs (psi, delta, beta) and the tyre's lateral deflection lambda.
Whether a mode, an orbit or a time series is called psi-, delta- or beta-shimmy (or, for a
mode, the tyre relaxation mode ``lambda``) is decided here and nowhere else, always as the
argmax of a reported share:

* a mode s with eigenvector v (:func:`modal_participation`), shares of psi, delta, beta and
  lambda:

  - oscillatory (Im s != 0): the energy share. The rate components of v are s v_i, so the
    oscillators carry w_i = (k_i + I_i |s|^2) |v_i|^2 and the tyre, a massless spring of
    lateral stiffness k_y = B k_lambda Fz / L (the slope of (2.5) at lambda = 0, B = 7),
    w_lambda = k_y |v_lambda|^2;
  - real (Im s = 0): the amplitude share in slip-angle units, w_i = |v_i|^2 for the angles
    [rad] and w_lambda = |v_lambda / L|^2 (the slip angle atan(lambda / L) of the tyre's
    deflection, to first order). A real mode does not oscillate: its "energy" (k_i + I_i s^2)
    |v_i|^2 is not the energy of an oscillation and, with the tyre's small spring, would call
    the tyre relaxation mode (eigenvalue near -V / L, mostly lambda) psi-dominated;

* an orbit or a window of a time series (:func:`energy_shares`): w_i = k_i var(q_i) +
  I_i var(q_i') of psi, delta, beta over the samples, with quadrature weights for a
  collocation mesh.

Linear analysis, continuation (Hopf points and cycle branches), time series, the operational
analyses and the comparison all call :func:`dominant_dof_of_mode` (or
:func:`modal_participation` and :func:`dominant_dof`) or :func:`dominant_dof_of_orbit`.
"""

from __future__ import annotations

import math
import sys

import numba
import numpy as np

from gear.tire import MAGIC_B

__all__ = ["DOFS", "MODE_DOFS", "is_real_eigenvalue", "tyre_lateral_stiffness",
           "check_measurable", "modal_participation", "energy_shares", "dominant_dof", "dominant_dof_of_mode",
           "dominant_dof_of_orbit", "dominant_dofs_of_orbits"]

#: The mechanical degrees of freedom, in state order.
DOFS = ("psi", "delta", "beta")
#: The shares of a mode: the mechanical DoFs and the tyre deflection (state 6), in that order.
MODE_DOFS = DOFS + ("lambda",)
#: A mode is real if |Im s| < REAL_TOL max(1, |s|).
REAL_TOL = 1e-9
#: The largest |s| [1/s] whose energy weight I |s|^2 is a finite float.
S_MAX = math.sqrt(sys.float_info.max)


def _stiffness_inertia(params) -> tuple[tuple[float, ...], tuple[float, ...]]:
    return ((params.k_psi, params.k_delta, params.k_beta),
            (params.I_psi, params.I_delta, params.I_beta))


def is_real_eigenvalue(s: complex) -> bool:
    """Whether the eigenvalue s [1/s] is real (|Im s| < 1e-9 max(1, |s|)): a non-oscillatory
    mode, measured by amplitude in :func:`modal_participation`."""
    s = complex(s)
    return abs(s.imag) < REAL_TOL * max(1.0, abs(s))


def check_measurable(eigenvalues: np.ndarray) -> None:
    """Refuse eigenvalues whose modes cannot be weighed: |s| >= :data:`S_MAX` (I |s|^2
    overflows) or not finite.

    Raises
    ------
    OverflowError
        Naming the largest |s| [1/s] (the linearisation is outside what a float can measure,
        e.g. a damping of 1e308 N m s/rad).
    """
    mag = np.abs(np.asarray(eigenvalues, dtype=complex))
    if mag.size and not bool(np.all(mag < S_MAX)):
        raise OverflowError(f"an eigenvalue of the linearisation has |s| = {np.max(mag):.3g} 1/s"
                            f" (at most {S_MAX:.3g}): its mode's energy I |s|^2 overflows")


def tyre_lateral_stiffness(params, Fz: float) -> float:
    """k_y = B k_lambda Fz / L [N/m]: the slope dF_klambda / dlambda of (2.5) at lambda = 0
    (B = 7), the tyre's spring in the energy of an oscillatory mode."""
    return MAGIC_B * params.k_lambda * float(Fz) / params.L


def modal_participation(s: complex, v: np.ndarray, params, Fz: float) -> dict[str, float]:
    """Shares of psi, delta, beta and lambda in an eigenvector v of eigenvalue s [1/s].

    Parameters
    ----------
    s : complex
        The eigenvalue [1/s].
    v : ndarray (7,)
        Its eigenvector in state order (psi, delta, beta [rad], rates [rad/s], lambda [m]).
    params
        Anything with the stiffness, inertia and tyre fields of
        :class:`reduced_model.Parameters` (k_psi [N m/rad], I_psi [kg m^2], ..., L [m],
        k_lambda [1/rad]).
    Fz : float
        Vertical force of the operating point [N] (the tyre's lateral stiffness).

    Returns
    -------
    dict
        ``{'psi', 'delta', 'beta', 'lambda'}`` -> share (sum 1; all 0 for v = 0). An
        oscillatory mode: energy shares (k_i + I_i |s|^2) |v_i|^2 and k_y |v_lambda|^2
        (:func:`tyre_lateral_stiffness`); a real mode (:func:`is_real_eigenvalue`): amplitude
        shares in slip-angle units, |v_i|^2 and |v_lambda / L|^2. The mode's label is the
        argmax (:func:`dominant_dof`).
    """
    k, inertia = _stiffness_inertia(params)
    a = np.abs(np.asarray(v)[[0, 1, 2, 6]]) ** 2
    if is_real_eigenvalue(s):
        w = [float(a[0]), float(a[1]), float(a[2]), float(a[3]) / params.L ** 2]
    else:
        s2 = abs(s) ** 2
        w = [(k[i] + inertia[i] * s2) * float(a[i]) for i in range(3)]
        w.append(tyre_lateral_stiffness(params, Fz) * float(a[3]))
    tot = sum(w)
    if tot == 0.0:
        return {d: 0.0 for d in MODE_DOFS}
    return {d: float(wi / tot) for d, wi in zip(MODE_DOFS, w)}


def energy_shares(x: np.ndarray, params, weights: np.ndarray | None = None) -> dict[str, float]:
    """Oscillation-energy shares of psi, delta, beta over states x (N, 7).

    ``weights`` (N,) are quadrature weights of the samples (uniform if omitted), so that the
    same measure serves uniformly sampled time series and collocation meshes.
    """
    x = np.asarray(x, dtype=float)
    w = (np.full(x.shape[0], 1.0 / x.shape[0]) if weights is None
         else np.asarray(weights, dtype=float) / np.sum(weights))

    def var(v: np.ndarray) -> float:
        return float(w @ (v - w @ v) ** 2)

    e = [float(ei) for ei in _energies(np.array([var(x[:, i]) for i in range(3)]),
                                       np.array([var(x[:, 3 + i]) for i in range(3)]), params)]
    tot = float(sum(e))
    if tot == 0.0:
        return {d: 0.0 for d in DOFS}
    return {d: float(ei / tot) for d, ei in zip(DOFS, e)}


def dominant_dof(shares: dict[str, float]) -> str:
    """The DoF with the largest share (ties: the first in psi, delta, beta, lambda order)."""
    return max(shares, key=shares.get)


def dominant_dof_of_mode(s: complex, v: np.ndarray, params, Fz: float) -> str:
    """'psi', 'delta', 'beta' or 'lambda': the largest share of the mode (s, v) at the
    vertical force Fz [N] (:func:`modal_participation`)."""
    return dominant_dof(modal_participation(s, v, params, Fz))


def dominant_dof_of_orbit(x: np.ndarray, params, weights: np.ndarray | None = None) -> str:
    """'psi', 'delta' or 'beta': the largest oscillation-energy share over the states x."""
    return dominant_dof(energy_shares(x, params, weights))


def dominant_dofs_of_orbits(x: np.ndarray, params) -> list[str]:
    """:func:`dominant_dof_of_orbit` of M orbits x (M, N, 7), uniformly sampled, at once."""
    var = _sample_variances(np.ascontiguousarray(x, dtype=float), 6)        # (M, 6)
    e = _energies(var[:, :3], var[:, 3:], params)
    return [DOFS[int(i)] for i in np.argmax(np.stack(e, axis=1), axis=1)]


@numba.njit(cache=True)
def _sample_variances(x: np.ndarray, k: int) -> np.ndarray:  # pragma: no cover - compiled
    """np.var(x[:, :, :k], axis=1) of orbits x (M, N, n) in one compiled pass per orbit
    (two-pass: the mean, then the mean squared deviation)."""
    M, N, n = x.shape
    out = np.empty((M, k))
    mean = np.empty(k)
    for i in range(M):
        for c in range(k):
            mean[c] = 0.0
            out[i, c] = 0.0
        for j in range(N):
            for c in range(k):
                mean[c] += x[i, j, c]
        for c in range(k):
            mean[c] /= N
        for j in range(N):
            for c in range(k):
                d = x[i, j, c] - mean[c]
                out[i, c] += d * d
        for c in range(k):
            out[i, c] /= N
    return out


def _energies(var_q, var_rate, params) -> list:
    """E_i = k_i var(q_i) + I_i var(q_i') for psi, delta, beta (scalars or arrays)."""
    k, inertia = _stiffness_inertia(params)
    return [k[i] * var_q[..., i] + inertia[i] * var_rate[..., i] for i in range(3)]
