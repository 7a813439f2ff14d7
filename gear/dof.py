"""Which degree of freedom dominates: the one decision behind every shimmy-type label.

The gear has three mechanical DoFs (psi, delta, beta). Whether a mode, an orbit or a time
series is called psi-, delta- or beta-shimmy is decided here and nowhere else, always by the
largest share of oscillation energy E_i = k_i |q_i|^2 + I_i |q_i'|^2:

* a mode s with eigenvector v (:func:`modal_participation`): the rate components of v are
  s v_i, so w_i = (k_i + I_i |s|^2) |v_i|^2;
* an orbit or a window of a time series (:func:`energy_shares`): w_i = k_i var(q_i) +
  I_i var(q_i') over the samples, with quadrature weights for a collocation mesh.

Linear analysis, continuation (Hopf points and cycle branches), time series, the operational
analyses and the comparison all call :func:`dominant_dof_of_mode` or
:func:`dominant_dof_of_orbit`.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["DOFS", "modal_participation", "energy_shares", "dominant_dof",
           "dominant_dof_of_mode", "dominant_dof_of_orbit", "dominant_dofs_of_orbits"]

#: The mechanical degrees of freedom, in state order.
DOFS = ("psi", "delta", "beta")


def _stiffness_inertia(params) -> tuple[tuple[float, ...], tuple[float, ...]]:
    return ((params.k_psi, params.k_delta, params.k_beta),
            (params.I_psi, params.I_delta, params.I_beta))


def modal_participation(s: complex, v: np.ndarray, params) -> dict[str, float]:
    """Energy shares of psi, delta and beta in an eigenvector v of eigenvalue s [1/s].

    ``params`` is anything with the stiffness and inertia fields of
    :class:`reduced_model.Parameters` (k_psi [N m/rad], I_psi [kg m^2], ...).
    """
    k, inertia = _stiffness_inertia(params)
    s2 = abs(s) ** 2
    w = [(k[i] + inertia[i] * s2) * abs(v[i]) ** 2 for i in range(3)]
    tot = sum(w)
    if tot == 0.0:
        return {d: 0.0 for d in DOFS}
    return {d: float(wi / tot) for d, wi in zip(DOFS, w)}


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
    """The DoF with the largest share (ties: the first in psi, delta, beta order)."""
    return max(shares, key=shares.get)


def dominant_dof_of_mode(s: complex, v: np.ndarray, params) -> str:
    """'psi', 'delta' or 'beta': the largest energy share of the mode (s, v)."""
    return dominant_dof(modal_participation(s, v, params))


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
