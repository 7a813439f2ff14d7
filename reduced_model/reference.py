"""A plain numpy transcription of equations (2.1)-(2.9), written to be read, not to be fast.

It is the oracle the generated fast kernels are tested against, and the baseline right-hand
side of the benchmarks (integrated with scipy's ``solve_ivp``). It computes every point and
vector of section 2.3 with explicit rotation matrices (:meth:`Geometry.configuration`), then
the moments, exactly in the order of the paper. The interpretations of ambiguous symbols are
those of docs/model.md (e_z = global vertical in F_L,R, u_r = R(u_f, -pi/2) u_a) and the
model-form options of the parameters: psi_s (reading 2) and equations (reading 14; the
Lagrangian accelerations come from an explicit 3 x 3 mass matrix and Coriolis vector here,
where the generated kernels use a closed-form elimination).
"""

from __future__ import annotations

import numpy as np

from gear.geometry import E_Z, Geometry

from gear.freeplay import spring_moment
from gear.tire import aligning_moment, lateral_force

__all__ = ["reference_rhs", "reference_moments"]


def reference_moments(x: np.ndarray, geom: Geometry, V: float, Fz: float) -> dict[str, float]:
    """Moments M_psi, M_delta, M_beta* and M_beta of (2.7)-(2.9) and the tyre rate [SI units].

    Returns a dict with keys ``M_psi``, ``M_delta``, ``M_beta_star``, ``M_beta`` (the paper's
    (2.9)) [N m], ``lambda_rate`` [m/s] (the right-hand side of (2.4)), and the coupling of the
    Lagrangian equations: ``u_beta_dot_u_psi`` and its derivative in delta, ``dc_ddelta`` =
    u_beta . (u_delta x u_psi) [-].
    """
    prm = geom.params
    psi, delta, beta, dpsi, ddelta, dbeta, lam = (float(v) for v in x)
    c = geom.configuration(psi, delta, beta)
    dpsi_s = dpsi + dbeta * geom.psi_s_factor  # rate of the rotation applied about the strut

    def point_velocity(P: np.ndarray) -> np.ndarray:
        return (np.cross(c.u_psi, P - c.P_0) * dpsi_s + np.cross(c.u_delta, P - c.P_delta)
                * ddelta + np.cross(c.u_beta, P - c.P_beta) * dbeta)

    V_LCF = point_velocity(c.P_LCF)
    V_RCF = point_velocity(c.P_RCF)
    lam_rate = -V / prm.L * lam - V * c.u_lambda[0] - 0.5 * (V_LCF + V_RCF) @ c.u_lambda

    F_lambda = c.u_lambda * float(lateral_force(lam, Fz, prm))
    eps = np.arcsin(c.u_a[2])
    F_L = (0.5 * Fz - prm.a * eps * prm.k_t) * E_Z
    F_R = (0.5 * Fz + prm.a * eps * prm.k_t) * E_Z
    M_alpha = (float(aligning_moment(lam, Fz, prm)) + prm.c_lambda * dpsi * c.u_psi[2] / V) * E_Z

    def moment_about(P: np.ndarray) -> np.ndarray:
        return (np.cross(c.P_LC - P, F_L) + np.cross(c.P_RC - P, F_R)
                + np.cross(c.P_C - P, F_lambda))

    M_psi = float((moment_about(c.P_0) - M_alpha) @ c.u_psi)
    M_delta = float(moment_about(c.P_delta) @ c.u_delta)
    M_beta_star = float(moment_about(c.P_beta) @ c.u_beta)
    M_beta = M_beta_star - M_psi * float(c.u_beta @ c.u_psi)
    return {"M_psi": M_psi, "M_delta": M_delta, "M_beta_star": M_beta_star, "M_beta": M_beta,
            "lambda_rate": float(lam_rate), "u_beta_dot_u_psi": float(c.u_beta @ c.u_psi),
            "dc_ddelta": float(c.u_beta @ np.cross(c.u_delta, c.u_psi))}


def reference_rhs(t: float, x: np.ndarray, geom: Geometry, V: float, Fz: float,
                  M_ext: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Right-hand side of the 7-state system, x = (psi, delta, beta, psi', delta', beta', lambda).

    Parameters
    ----------
    t : float
        Time [s] (unused: the system is autonomous; kept for ``solve_ivp``).
    x : ndarray (7,)
        State: angles [rad], rates [rad/s], tyre deflection lambda [m].
    geom : Geometry
        Geometry and parameters.
    V : float
        Forward velocity [m/s], > 0.
    Fz : float
        Vertical force [N].
    M_ext : tuple of 3 floats
        External generalised moments on psi, delta, beta [N m] (impulse windows).
    """
    prm = geom.params
    psi, delta, beta, dpsi, ddelta, dbeta, _ = (float(v) for v in x)
    mom = reference_moments(x, geom, V, Fz)
    sp = geom.sin_p
    cp2 = 1.0 - sp * sp
    if not prm.has_freeplay:
        Q_psi = (mom["M_psi"] + M_ext[0] - prm.c_psi * (dpsi + dbeta * sp)
                 - prm.k_psi * (psi + beta * sp))
        Q_beta_springs = (M_ext[2] - (prm.c_beta + prm.c_psi * sp * sp) * dbeta
                          - prm.c_psi * sp * dpsi - (prm.k_beta + prm.k_psi * sp * sp) * beta
                          - prm.k_psi * sp * psi)
    else:
        # the torsion link's freeplay: k_psi s(psi + beta sin p) (gear.freeplay)
        m_spring = float(spring_moment(psi + beta * sp, prm))
        Q_psi = mom["M_psi"] + M_ext[0] - prm.c_psi * (dpsi + dbeta * sp) - m_spring
        Q_beta_springs = (M_ext[2] - (prm.c_beta + prm.c_psi * sp * sp) * dbeta
                          - prm.c_psi * sp * dpsi - prm.k_beta * beta - sp * m_spring)
    Q_delta = mom["M_delta"] + M_ext[1] - prm.c_delta * ddelta - prm.k_delta * delta
    if prm.equations == "paper":
        ddpsi = Q_psi / prm.I_psi
        dddelta = Q_delta / prm.I_delta
        ddbeta = (mom["M_beta"] + Q_beta_springs) / (prm.I_beta * cp2)
    else:
        # Lagrange's equations of T = I_psi w^2/2 + I_delta delta'^2/2 + I_beta cos^2 p
        # beta'^2/2, w = psi' + c beta', c(delta) = u_beta . u_psi + sin p: M(q) q'' = Q - C
        c = mom["u_beta_dot_u_psi"] + sp
        dc = mom["dc_ddelta"]
        w = dpsi + c * dbeta
        Ip = prm.I_psi
        M = np.array([[Ip, 0.0, Ip * c], [0.0, prm.I_delta, 0.0],
                      [Ip * c, 0.0, prm.I_beta * cp2 + Ip * c * c]])
        # C = d/dt(dT/dq') - dT/dq - M q'' (the velocity terms; dT/d beta = 0)
        C = np.array([Ip * dc * ddelta * dbeta, -Ip * w * dc * dbeta,
                      Ip * c * dc * ddelta * dbeta + Ip * w * dc * ddelta])
        Q = np.array([Q_psi, Q_delta, mom["M_beta_star"] + sp * mom["M_psi"] + Q_beta_springs])
        ddpsi, dddelta, ddbeta = np.linalg.solve(M, Q - C)
    return np.array([dpsi, ddelta, dbeta, ddpsi, dddelta, ddbeta, mom["lambda_rate"]])
