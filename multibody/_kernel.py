"""Compiled arithmetic of the tyre user function (numba).

One call computes, from the wheel-assembly kinematics that the Exudyn callback read, the tyre
rate lambda', the ground force F at the axle centre A, its moment tau about A, the aligning
moment's share in the torsion joint and (for the 'joint' path) the generalised forces on the
three hinges. The formulas are documented in :mod:`multibody.tyre`; this module only makes
them cheap (a Python version of the same arithmetic took 9 us per stage, this one well under
1 us plus the call).

Layout of ``c`` (constants, set by :class:`multibody.tyre.TyreLoads`):

    0 r, 1 h/2, 2 1/L, 3 a, 4 k_t, 5 k_lambda, 6 k_alpha alpha_m / pi, 7 pi / alpha_m,
    8 alpha_m, 9 c_lambda, 10 V, 11 Fz, 12 aligning on the assembly (1) or torsion joint (0),
    13 -e, 14 -L_delta, 15 u_beta . w0, 16-18 u_beta, 19-21 w0 = P_delta - P_beta at rest,
    22-24 u_beta x w0, 25 B (2.5), 26 C (2.5), 27 sin p

Layout of ``out``:

    0 lambda', 1-3 F, 4-6 tau, 7 torsion-joint moment, 8-10 Q_beta, Q_delta, Q_psi_s
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["N_CONST", "N_OUT", "tyre_kernel"]

N_CONST = 28
N_OUT = 11


@njit(cache=True, fastmath=False)
def tyre_kernel(R: np.ndarray, q: np.ndarray, qt: np.ndarray, v: np.ndarray, w: np.ndarray,
                use_vw: bool, lam: float, c: np.ndarray, out: np.ndarray) -> None:
    """Tyre quantities for rotation R (9, row-major), joint angles q and rates qt, and (if
    ``use_vw``) Exudyn's axle-centre velocity v and angular velocity w instead of the closed
    form from the joint rates (the twist rate of the c_lambda term always comes from qt)."""
    px, py, pz = R[2], R[5], R[8]
    ub0, ub1, ub2 = c[16], c[17], c[18]
    ex, ez = c[13], c[14]
    # hinge axis u_delta = u_psi x u_beta / |.| and lever arms (joint path)
    ux = py * ub2 - pz * ub1
    uy = pz * ub0 - px * ub2
    uz = px * ub1 - py * ub0
    n = 1.0 / math.sqrt(ux * ux + uy * uy + uz * uz)
    ux *= n
    uy *= n
    uz *= n
    adx = ex * R[0] + ez * px
    ady = ex * R[3] + ez * py
    adz = ex * R[6] + ez * pz
    b = q[0]
    cb, sb = math.cos(b), math.sin(b)
    k = c[15] * (1.0 - cb)
    abx = adx + c[19] * cb + c[22] * sb + ub0 * k
    aby = ady + c[20] * cb + c[23] * sb + ub1 * k
    abz = adz + c[21] * cb + c[24] * sb + ub2 * k
    if use_vw:
        vx, vy = v[0], v[1]
        wx, wy, wz = w[0], w[1], w[2]
    else:
        bd, dd, sd = qt[0], qt[1], qt[2]
        ox, oy, oz = dd * ux + sd * px, dd * uy + sd * py, dd * uz + sd * pz
        wx, wy, wz = ox + bd * ub0, oy + bd * ub1, oz + bd * ub2
        vx = bd * (ub1 * abz - ub2 * aby) + oy * adz - oz * ady
        vy = bd * (ub2 * abx - ub0 * abz) + oz * adx - ox * adz
    r, hh, invL, a, k_t, k_lambda = c[0], c[1], c[2], c[3], c[4], c[5]
    V, Fz = c[10], c[11]
    ax, ay, az = R[1], R[4], R[7]
    nh = math.sqrt(ax * ax + ay * ay)
    lx, ly = ax / nh, ay / nh
    sr = 1.0 / math.sqrt(1.0 - az * az)
    rx, ry, rz = az * ax * sr, az * ay * sr, -(1.0 - az * az) * sr
    dx, dy, dz = r * rx + hh * ly, r * ry - hh * lx, r * rz
    vfx = vx + wy * dz - wz * dy
    vfy = vy + wz * dx - wx * dz
    out[0] = -V * invL * lam - V * lx - (vfx * lx + vfy * ly)
    g = math.atan(c[25] * lam * invL)
    F = k_lambda * g * math.cos(c[26] * g) * Fz
    Flx, Fly = F * lx, F * ly
    dF = -2.0 * a * math.asin(az) * k_t
    tx = r * (ry * Fz - rz * Fly) + a * ay * dF
    ty = r * (rz * Flx - rx * Fz) - a * ax * dF
    tz = r * (rx * Fly - ry * Flx)
    alpha = math.atan(lam * invL)
    M = c[6] * math.sin(c[7] * alpha) * Fz if abs(alpha) <= c[8] else 0.0
    # c_lambda psi' u_psi,Z / V with psi' = psi_s' - beta' sin p, the rate of the paper's psi
    M += c[9] * (qt[2] - c[27] * qt[0]) * pz / V
    if c[12] > 0.5:
        tz -= M
        out[7] = 0.0
    else:
        out[7] = -M * pz
    out[1] = Flx
    out[2] = Fly
    out[3] = Fz
    out[4] = tx
    out[5] = ty
    out[6] = tz
    mdx, mdy, mdz = tx + ady * Fz - adz * Fly, ty + adz * Flx - adx * Fz, tz + adx * Fly - ady * Flx
    mbx, mby, mbz = tx + aby * Fz - abz * Fly, ty + abz * Flx - abx * Fz, tz + abx * Fly - aby * Flx
    out[8] = mbx * ub0 + mby * ub1 + mbz * ub2
    out[9] = mdx * ux + mdy * uy + mdz * uz
    out[10] = mdx * px + mdy * py + mdz * pz
