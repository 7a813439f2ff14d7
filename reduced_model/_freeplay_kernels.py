"""The right-hand side kernels of the reduced model with the torsion link's freeplay.

Plain Python on scalars, compiled by numba (``reduced_model.equations`` exports them as
``rhs_kernel`` and ``rhs_jac_kernel``). They wrap the generated kernels of
:mod:`reduced_model._kernels`:

* where the freeplay entries of the kernel vector, d = ``k[IDX_FREEPLAY[0]]`` and
  eps = ``k[IDX_FREEPLAY[1]]`` [rad], are both exactly 0.0, they call the generated kernels
  unchanged: the paper's linear spring, bit for bit;
* otherwise the restoring moment k_psi psi_s of the torsion spring (psi_s = psi + beta sin p,
  its deflection as (2.1) and (2.3) write it) becomes k_psi s(psi_s). The moment that the
  deadzone takes away, Delta = k_psi (psi_s - s(psi_s)), is added to the generalised forces of
  psi (Delta) and beta (sin p Delta) through the external-moment entries of k, which enter
  (2.1) and (2.3) exactly there: the generated kernel then evaluates
  -k_psi psi_s + Delta = -k_psi s(psi_s) in the psi equation and -k_psi sin p s(psi_s) in the
  beta equation, for the paper's and the Lagrangian equations alike.

The Jacobian adds the term of Delta's dependence on the state: the generated kernels' response
to a unit generalised force (1, sin p) on (psi, beta) is, in closed form,
b_psi'' = 1 / I_psi - c b_beta'', b_beta'' = (sin p - c) / (I_beta cos^2 p), with the coupling
c = lagrangian (u_beta . u_psi + sin p) of the Lagrangian equations (0 for the paper's; see
:mod:`reduced_model.symbolic`), so df/dx += b (dDelta/dpsi_s) (e_psi + sin p e_beta)^T, exact.
The derivatives in V and Fz are unchanged (Delta depends on neither).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from gear.freeplay import deadzone_scalar

from . import _kernels
from .kernel_layout import IDX_FREEPLAY, IDX_MEXT, K_INDEX

__all__ = ["deadzone_scalar", "rhs", "rhs_jac", "rhs_linear", "rhs_jac_linear"]

_OPTS = dict(cache=True, fastmath=False, error_model="numpy")

#: The generated kernels (the paper's linear torsion spring).
rhs_linear = numba.njit(**_OPTS)(_kernels.rhs)
rhs_jac_linear = numba.njit(**_OPTS)(_kernels.rhs_jac)

_ID, _IE = IDX_FREEPLAY
_IMP, _IMB = IDX_MEXT[0], IDX_MEXT[2]
_IKPSI = K_INDEX["k_psi"]
_ISINP = K_INDEX["sin_p"]
_ICOSP = K_INDEX["cos_p"]
_IIPSI = K_INDEX["I_psi"]
_IIBETA = K_INDEX["I_beta"]
_ILAG = K_INDEX["lagrangian"]
_IUPSI0 = K_INDEX["u_psi0_x"]
_IUBETA = K_INDEX["u_beta_x"]
_IUDELTA0 = K_INDEX["u_delta0_x"]


@numba.njit(**_OPTS)
def _coupling(x: np.ndarray, k: np.ndarray) -> float:  # pragma: no cover - compiled
    """c = lagrangian (u_beta . u_psi + sin p), u_psi = R(u_beta, beta) R(u_delta0, delta)
    u_psi0 (the rotation about u_beta does not change the component along u_beta)."""
    lag = k[_ILAG]
    if lag == 0.0:
        return 0.0
    th = x[1]
    cth, sth = math.cos(th), math.sin(th)
    v0, v1, v2 = k[_IUDELTA0], k[_IUDELTA0 + 1], k[_IUDELTA0 + 2]
    p0, p1, p2 = k[_IUPSI0], k[_IUPSI0 + 1], k[_IUPSI0 + 2]
    b0, b1, b2 = k[_IUBETA], k[_IUBETA + 1], k[_IUBETA + 2]
    vp = (v0 * p0 + v1 * p1 + v2 * p2) * (1.0 - cth)
    u0 = p0 * cth + (v1 * p2 - v2 * p1) * sth + v0 * vp
    u1 = p1 * cth + (v2 * p0 - v0 * p2) * sth + v1 * vp
    u2 = p2 * cth + (v0 * p1 - v1 * p0) * sth + v2 * vp
    return lag * (b0 * u0 + b1 * u1 + b2 * u2 + k[_ISINP])


@numba.njit(**_OPTS)
def _shifted(x: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, float]:  # pragma: no cover
    """k with the deadzone's moment Delta = k_psi (psi_s - s(psi_s)) added to M_ext on psi
    and sin p Delta on beta, and dDelta/dpsi_s."""
    sin_p = k[_ISINP]
    psi_s = x[0] + x[2] * sin_p
    s, ds = deadzone_scalar(psi_s, k[_ID], k[_IE])
    kpsi = k[_IKPSI]
    delta_m = kpsi * (psi_s - s)
    kk = k.copy()
    kk[_IMP] = k[_IMP] + delta_m
    kk[_IMB] = k[_IMB] + sin_p * delta_m
    return kk, kpsi * (1.0 - ds)


@numba.njit(**_OPTS)
def rhs(x: np.ndarray, k: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Right-hand side f(x, k) into out (7,), with the torsion link's freeplay of k."""
    if k[_ID] == 0.0 and k[_IE] == 0.0:
        rhs_linear(x, k, out)
        return
    kk, _ = _shifted(x, k)
    rhs_linear(x, kk, out)


@numba.njit(**_OPTS)
def rhs_jac(x: np.ndarray, k: np.ndarray, out: np.ndarray, jac: np.ndarray,
            jac_p: np.ndarray) -> None:  # pragma: no cover - compiled
    """f(x, k) into out (7,), df/dx into jac (7, 7), df/d(V, Fz) into jac_p (7, 2), with the
    torsion link's freeplay of k (exact derivatives; one-sided at the kinks of eps = 0)."""
    if k[_ID] == 0.0 and k[_IE] == 0.0:
        rhs_jac_linear(x, k, out, jac, jac_p)
        return
    kk, g = _shifted(x, k)
    rhs_jac_linear(x, kk, out, jac, jac_p)
    sin_p = k[_ISINP]
    c = _coupling(x, k)
    b_beta = (sin_p - c) / (k[_IIBETA] * k[_ICOSP] * k[_ICOSP])
    b_psi = 1.0 / k[_IIPSI] - c * b_beta
    # Delta depends on psi (dpsi_s/dpsi = 1) and beta (sin p)
    jac[3, 0] += b_psi * g
    jac[3, 2] += b_psi * g * sin_p
    jac[5, 0] += b_beta * g
    jac[5, 2] += b_beta * g * sin_p
