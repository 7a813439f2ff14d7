"""The 7-state MLG model as sympy expressions (needs the optional dependency sympy).

This is the source from which :mod:`reduced_model._kernels` is generated (see
:mod:`reduced_model.codegen`). It uses the same symbols as the flat kernel vector
(:data:`reduced_model.kernel_layout.K_NAMES`) and the state ``x0..x6`` =
(psi, delta, beta, psi', delta', beta', lambda).

The model-form options enter through the two switch symbols ``psi_s_twist`` and
``lagrangian`` of the kernel vector (0 or 1, see :mod:`reduced_model.kernel_layout`):

* the angle of the wheel rotation about the strut is psi_s = psi + psi_s_twist beta sin p, its
  rate psi' + psi_s_twist beta' sin p (docs/model.md, reading 2);
* with c = lagrangian (u_beta . u_psi + sin p) and c' = lagrangian u_beta . (u_delta x u_psi)
  = dc/d delta, the equations of motion are Lagrange's equations of the kinetic energy
  T = I_psi w^2 / 2 + I_delta delta'^2 / 2 + I_beta cos^2 p beta'^2 / 2, w = psi' + c beta',
  with the generalised force M_beta* - M_psi (u_beta . u_psi) + c M_psi on beta (docs/model.md,
  reading 14). With lagrangian = 0, c = c' = 0 and they are the paper's (2.1)-(2.3), (2.9).
"""

from __future__ import annotations

from dataclasses import dataclass

from .kernel_layout import K_NAMES

__all__ = ["SymbolicModel", "build_symbolic_model"]


@dataclass(frozen=True)
class SymbolicModel:
    """The right-hand side f(x, k) as sympy expressions."""

    x: tuple  # state symbols x0..x6
    k: tuple  # kernel parameter symbols, in K_NAMES order
    f: tuple  # 7 expressions


def build_symbolic_model() -> SymbolicModel:
    """Build the right-hand side of (2.1)-(2.4) with the moments (2.7)-(2.9) symbolically."""
    import sympy as sp

    x = sp.symbols("x0:7", real=True)
    psi, delta, beta, dpsi, ddelta, dbeta, lam = x
    ks = tuple(sp.Symbol(n, real=True) for n in K_NAMES)
    K = dict(zip(K_NAMES, ks))

    def vec(name: str) -> "sp.Matrix":
        return sp.Matrix([K[f"{name}_{c}"] for c in "xyz"])

    u_psi0, u_beta, u_delta0 = vec("u_psi0"), vec("u_beta"), vec("u_delta0")
    q_beta, q_0, q_L, q_R = vec("q_beta"), vec("q_0"), vec("q_L"), vec("q_R")
    sin_p, cos_p = K["sin_p"], K["cos_p"]
    twist, lagrangian = K["psi_s_twist"], K["lagrangian"]

    def rot(v: "sp.Matrix", th: "sp.Expr") -> "sp.Matrix":
        Kx = sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        return sp.eye(3) * sp.cos(th) + sp.sin(th) * Kx + (1 - sp.cos(th)) * (v * v.T)

    psi_s = psi + twist * beta * sin_p
    dpsi_s = dpsi + twist * dbeta * sin_p
    R_b = rot(u_beta, beta)
    R_bd = R_b * rot(u_delta0, delta)
    R_bdp = R_bd * rot(u_psi0, psi_s)
    P_beta, P_0, P_L, P_R = R_b * q_beta, R_bd * q_0, R_bdp * q_L, R_bdp * q_R
    u_psi, u_delta = R_bd * u_psi0, R_b * u_delta0
    u_a = R_bdp * sp.Matrix([0, 1, 0])
    nh = sp.sqrt(u_a[0] ** 2 + u_a[1] ** 2)
    u_lambda = sp.Matrix([u_a[0] / nh, u_a[1] / nh, 0])
    u_f = sp.Matrix([u_a[1] / nh, -u_a[0] / nh, 0])
    # u_r = R(u_f, -pi/2) u_a = -u_f x u_a + (u_f . u_a) u_f, and u_f . u_a = 0
    u_r = -u_f.cross(u_a)
    P_LC, P_RC = P_L + K["r"] * u_r, P_R + K["r"] * u_r
    P_LCF, P_RCF = P_LC + K["h"] / 2 * u_f, P_RC + K["h"] / 2 * u_f
    P_C = (P_LC + P_RC) / 2

    def vel(P: "sp.Matrix") -> "sp.Matrix":
        return (u_psi.cross(P - P_0) * dpsi_s + u_delta.cross(P) * ddelta
                + u_beta.cross(P - P_beta) * dbeta)

    V, Fz, L = K["V"], K["Fz"], K["L"]
    lam_rate = -V / L * lam - V * u_lambda[0] - ((vel(P_LCF) + vel(P_RCF)) / 2).dot(u_lambda)

    alpha = sp.atan(lam / L)
    g = sp.atan(7 * lam / L)
    F_k = K["k_lambda"] * g * sp.cos(sp.Rational(95, 100) * g) * Fz
    M_k = sp.Piecewise(
        (K["k_alpha"] * K["alpha_m"] / sp.pi * sp.sin(sp.pi * alpha / K["alpha_m"]) * Fz,
         sp.Abs(alpha) <= K["alpha_m"]), (0, True))
    F_lam = u_lambda * F_k
    eps = sp.asin(u_a[2])
    e_Z = sp.Matrix([0, 0, 1])
    F_L = (Fz / 2 - K["a"] * eps * K["k_t"]) * e_Z
    F_R = (Fz / 2 + K["a"] * eps * K["k_t"]) * e_Z
    M_alpha = (M_k + K["c_lambda"] * dpsi * u_psi[2] / V) * e_Z

    def moment_about(P: "sp.Matrix") -> "sp.Matrix":
        return (P_LC - P).cross(F_L) + (P_RC - P).cross(F_R) + (P_C - P).cross(F_lam)

    ub_up = u_beta.dot(u_psi)
    c = lagrangian * (ub_up + sin_p)                        # 0 for the paper's equations
    c_delta = lagrangian * u_beta.dot(u_delta.cross(u_psi))  # dc/d delta
    M_psi = (moment_about(P_0) - M_alpha).dot(u_psi)
    M_delta = moment_about(sp.zeros(3, 1)).dot(u_delta)
    M_beta = moment_about(P_beta).dot(u_beta) - M_psi * ub_up + c * M_psi

    Q_psi = (M_psi + K["M_ext_psi"] - K["c_psi"] * (dpsi + dbeta * sin_p)
             - K["k_psi"] * (psi + beta * sin_p))
    Q_delta = M_delta + K["M_ext_delta"] - K["c_delta"] * ddelta - K["k_delta"] * delta
    Q_beta = (M_beta + K["M_ext_beta"] - (K["c_beta"] + K["c_psi"] * sin_p ** 2) * dbeta
              - K["c_psi"] * sin_p * dpsi - (K["k_beta"] + K["k_psi"] * sin_p ** 2) * beta
              - K["k_psi"] * sin_p * psi)
    # Lagrange's equations of T (see the module docstring), solved for the accelerations:
    # I_psi w' = Q_psi, I_delta delta'' - I_psi w c' beta' = Q_delta,
    # I_psi c w' + I_psi w c' delta' + I_beta cos^2 p beta'' = Q_beta
    I_psi = K["I_psi"]
    w = dpsi + c * dbeta
    ddbeta = (Q_beta - c * Q_psi - I_psi * w * c_delta * ddelta) / (K["I_beta"] * cos_p ** 2)
    ddpsi = Q_psi / I_psi - c * ddbeta - c_delta * ddelta * dbeta
    dddelta = (Q_delta + I_psi * w * c_delta * dbeta) / K["I_delta"]
    f = (dpsi, ddelta, dbeta, ddpsi, dddelta, ddbeta, lam_rate)
    return SymbolicModel(x=tuple(x), k=ks, f=f)
