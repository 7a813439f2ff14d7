"""Compiled rigid-body dynamics of the gear's kinematic tree (numba): the reduced right-hand
side, its state Jacobian and its derivatives in V and Fz at many states in one call.

This is the same mechanical system as the Exudyn ``ObjectKinematicTree`` of
:mod:`multibody.build`, evaluated from the same data (joint transformations and offsets,
link masses, centres of mass and inertia tensors, the joints' P/D control) and with the same
tyre kernel (:func:`multibody._kernel.tyre_kernel`), but without Exudyn: the forward
kinematics, the joint-space mass matrix and the velocity-dependent (Coriolis, centrifugal,
gyroscopic) forces are written out below for five revolute joints. It exists to make the
Jacobian cheap; the residual of a continuation stays Exudyn's (:mod:`multibody.jacobian`
checks at every call that the two right-hand sides agree at the states asked for).

Conventions (Exudyn's ``KinematicTree``; checked against Exudyn in tests/test_multibody.py):
link i's frame is ``A_i = A_parent T_i Rz(q_i)`` and its origin ``p_i = p_parent +
A_parent o_i`` (ground: identity, origin 0), so the joint axis is ``z_i = A_i e_z``; the
centre of mass is ``r_i = p_i + A_i c_i`` and the inertia about it ``A_i I_i A_i^T``. The
equations of motion are M(q) q'' = Q - P q - D q' - b(q, q'), with M = sum over links of
m J_v^T J_v + J_w^T I J_w and b the generalised inertial forces at q'' = 0 (recursive
velocities and accelerations, then the links' inertial wrenches projected onto the joint
axes), Q the tyre's generalised forces and the extra joint loads.

Spinning wheels: with the gyroscopic effect the wheels turn at V / r about the axle, and
omega x I omega of a wheel (|omega| ~ V / r) has no component of order (V / r)^2 for a wheel
spinning about its symmetry axis - but evaluated in global axes, with I_global = A I A^T,
the (V / r)^2 parts of its products cancel only up to rounding, eps J_p (V / r)^2. So it is
evaluated in each link's own axes, omega_l = A_i^T omega_parent + e_z q_i' (the joint rate
added exactly along the local z, A_i^T z_i = e_z), and rotated back: each product is then of
the size of the physical gyroscopic moment J_p (V / r) omega_transverse. (In global axes the
tree differed from Exudyn by 2e-6 to 0.8 of the accelerations at V ~ 4e10 m/s, where a
refined-mesh Newton corrector of the Fig. 9b slice once sent its iterates; with the local
axes it agrees to 5e-14 there, tests/test_multibody.py.)

Layout of the reduced state ``y`` and the map to the joints: as :mod:`multibody.rhs`
(q = (beta, delta, psi + beta sin p, 0, 0); relative wheel spin rates keeping the absolute
spin rate).

The torsion link's freeplay (:mod:`gear.freeplay`): the joint's P control gives
-k_psi psi_s (psi_s = q[2], the torsion joint's angle); with freeplay the moment
k_psi (psi_s - s(psi_s)) is added to the torsion joint's load, as the Exudyn model's force
user function does (:meth:`multibody.tyre.TyreLoads.joint_forces`), so the spring is
-k_psi s(psi_s). ``fpl`` = (d [rad], eps [rad], k_psi [N m/rad], on) carries the law (on = 0:
the paper's linear spring, the joint loads untouched). In the state Jacobian the moment is
held at its value at the state while the stencils run (they see only the smooth rest,
including the mass matrix's dependence on the angles), and its own derivative enters exactly:
df/dy += M^-1 e_psi_s k_psi (1 - s'(psi_s)) dpsi_s/dy, with dpsi_s/dpsi = 1 and
dpsi_s/dbeta = sin p. (The stencils' angle step, 1e-3 rad, is not small against a
smoothing eps ~ 1e-3 rad; the exact term does not depend on it.)
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gear.freeplay import deadzone_scalar

from ._kernel import N_OUT, tyre_kernel

__all__ = ["tree_f", "tree_f_fx", "tree_fp", "tree_rk4"]

NL = 5


@njit(cache=True)
def _freeplay_load(q2, jl, fpl, jln):
    """jln = the joint loads jl with the freeplay moment k_psi (q2 - s(q2)) added on the
    torsion joint (jl itself where fpl[3] = 0); returns its derivative k_psi (1 - s'(q2))."""
    for r in range(NL):
        jln[r] = jl[r]
    if fpl[3] == 0.0:
        return 0.0
    s, ds = deadzone_scalar(q2, fpl[0], fpl[1])
    jln[2] = jl[2] + fpl[2] * (q2 - s)
    return fpl[2] * (1.0 - ds)


@njit(cache=True)
def _solve_unit(LU, piv, j, a):
    """a = M^-1 e_j with the factors of :func:`_prepare`."""
    for k in range(NL):
        a[k] = 0.0
    a[j] = 1.0
    _lu_solve(LU, piv, a)


@njit(cache=True)
def _lu_solve(LU, piv, a):
    """a <- M^-1 a in place, with the factors of :func:`_prepare` (row swaps ``piv``, then
    the unit-lower and the upper triangle of ``LU``)."""
    for k in range(NL):
        p = piv[k]
        if p != k:
            a[k], a[p] = a[p], a[k]
    for i in range(NL):
        for k in range(i):
            a[i] -= LU[i, k] * a[k]
    for i in range(NL - 1, -1, -1):
        for k in range(i + 1, NL):
            a[i] -= LU[i, k] * a[k]
        a[i] /= LU[i, i]


@njit(cache=True)
def _prepare(q, T, o, parent, Icom, com, mass, anc, A, P, Z, Rc, Ig, M, LU, piv, ws):
    """Forward kinematics, link inertias in global axes and the mass matrix (factorised) at
    the joint angles q (5,); ws: work space (:func:`_workspace`)."""
    B = ws[4, :3, :3]
    for i in range(NL):
        par = parent[i]
        if par < 0:
            for r in range(3):
                for k in range(3):
                    B[r, k] = T[i, r, k]
                P[i, r] = o[i, r]
        else:
            for r in range(3):
                for k in range(3):
                    B[r, k] = (A[par, r, 0] * T[i, 0, k] + A[par, r, 1] * T[i, 1, k]
                               + A[par, r, 2] * T[i, 2, k])
                P[i, r] = P[par, r] + (A[par, r, 0] * o[i, 0] + A[par, r, 1] * o[i, 1]
                                       + A[par, r, 2] * o[i, 2])
        c, s = math.cos(q[i]), math.sin(q[i])
        for r in range(3):
            A[i, r, 0] = c * B[r, 0] + s * B[r, 1]
            A[i, r, 1] = -s * B[r, 0] + c * B[r, 1]
            A[i, r, 2] = B[r, 2]
            Z[i, r] = B[r, 2]
        for r in range(3):
            Rc[i, r] = P[i, r] + A[i, r, 0] * com[i, 0] + A[i, r, 1] * com[i, 1] \
                + A[i, r, 2] * com[i, 2]
        # A I A^T
        for r in range(3):
            for k in range(3):
                B[r, k] = A[i, r, 0] * Icom[i, 0, k] + A[i, r, 1] * Icom[i, 1, k] \
                    + A[i, r, 2] * Icom[i, 2, k]
        for r in range(3):
            for k in range(3):
                Ig[i, r, k] = B[r, 0] * A[i, k, 0] + B[r, 1] * A[i, k, 1] + B[r, 2] * A[i, k, 2]
    # mass matrix: sum over links i of m (z_j x d_ij) . (z_k x d_ik) + z_j . Ig_i z_k
    for j in range(NL):
        for k in range(NL):
            M[j, k] = 0.0
    cj = ws[5, 0, :3]
    ck = ws[5, 1, :3]
    for i in range(NL):
        for j in range(NL):
            if not anc[i, j]:
                continue
            dx, dy, dz = Rc[i, 0] - P[j, 0], Rc[i, 1] - P[j, 1], Rc[i, 2] - P[j, 2]
            cj[0] = Z[j, 1] * dz - Z[j, 2] * dy
            cj[1] = Z[j, 2] * dx - Z[j, 0] * dz
            cj[2] = Z[j, 0] * dy - Z[j, 1] * dx
            for k in range(j, NL):
                if not anc[i, k]:
                    continue
                ex, ey, ez = Rc[i, 0] - P[k, 0], Rc[i, 1] - P[k, 1], Rc[i, 2] - P[k, 2]
                ck[0] = Z[k, 1] * ez - Z[k, 2] * ey
                ck[1] = Z[k, 2] * ex - Z[k, 0] * ez
                ck[2] = Z[k, 0] * ey - Z[k, 1] * ex
                v = mass[i] * (cj[0] * ck[0] + cj[1] * ck[1] + cj[2] * ck[2])
                for r in range(3):
                    v += Z[j, r] * (Ig[i, r, 0] * Z[k, 0] + Ig[i, r, 1] * Z[k, 1]
                                    + Ig[i, r, 2] * Z[k, 2])
                M[j, k] += v
    for j in range(NL):
        for k in range(j):
            M[j, k] = M[k, j]
    # LU with partial pivoting
    for j in range(NL):
        for k in range(NL):
            LU[j, k] = M[j, k]
    for k in range(NL):
        p = k
        big = abs(LU[k, k])
        for i in range(k + 1, NL):
            if abs(LU[i, k]) > big:
                big = abs(LU[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(NL):
                LU[k, j], LU[p, j] = LU[p, j], LU[k, j]
        for i in range(k + 1, NL):
            LU[i, k] /= LU[k, k]
            for j in range(k + 1, NL):
                LU[i, j] -= LU[i, k] * LU[k, j]


@njit(cache=True)
def _dynamics(y, q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jl, sin_p, ub,
              spin, c, ws, out):
    """The reduced rate of change (7,) at y, with the angle-dependent quantities prepared
    for q (:func:`_prepare`); tyre constants c (with V and Fz), absolute spin rate, work
    space ws (:func:`_workspace`)."""
    qd = ws[0, 0]
    bd, dd = y[5], y[4]
    qd[0] = bd
    qd[1] = dd
    qd[2] = y[3] + sin_p * bd
    # relative spin rates keeping the absolute one (as multibody.rhs.ReducedRHS._set_rates)
    px, py, pz = A[2, 0, 2], A[2, 1, 2], A[2, 2, 2]
    ax, ay, az = A[2, 0, 1], A[2, 1, 1], A[2, 2, 1]
    b0, b1, b2 = ub[0], ub[1], ub[2]
    ux = py * b2 - pz * b1
    uy = pz * b0 - px * b2
    uz = px * b1 - py * b0
    nu = math.sqrt(ux * ux + uy * uy + uz * uz)
    w_a = bd * (b0 * ax + b1 * ay + b2 * az) + dd * (ux * ax + uy * ay + uz * az) / nu
    qd[3] = spin - w_a
    qd[4] = spin - w_a
    # tyre
    R = ws[1, 0]
    for r in range(3):
        for k in range(3):
            R[3 * r + k] = A[2, r, k]
    z3 = ws[2, 0, :3]
    tout = ws[3, 0]
    tyre_kernel(R, q, qd, z3, z3, False, y[6], c, tout)
    # generalised inertial forces at q'' = 0
    W = ws[4, :, :3]
    Al = ws[5, :, :3]
    Ap = ws[6, :, :3]
    Fl = ws[7, :, :3]
    Nl = ws[8, :, :3]
    for i in range(NL):
        par = parent[i]
        if par < 0:
            wpx = wpy = wpz = 0.0
            apx = apy = apz = 0.0
            aax = aay = aaz = 0.0
            dx, dy, dz = P[i, 0], P[i, 1], P[i, 2]
        else:
            wpx, wpy, wpz = W[par, 0], W[par, 1], W[par, 2]
            aax, aay, aaz = Al[par, 0], Al[par, 1], Al[par, 2]
            dx, dy, dz = P[i, 0] - P[par, 0], P[i, 1] - P[par, 1], P[i, 2] - P[par, 2]
            # a_origin = a_parent + alpha_p x d + w_p x (w_p x d)
            vx = wpy * dz - wpz * dy
            vy = wpz * dx - wpx * dz
            vz = wpx * dy - wpy * dx
            apx = Ap[par, 0] + (aay * dz - aaz * dy) + (wpy * vz - wpz * vy)
            apy = Ap[par, 1] + (aaz * dx - aax * dz) + (wpz * vx - wpx * vz)
            apz = Ap[par, 2] + (aax * dy - aay * dx) + (wpx * vy - wpy * vx)
        zx, zy, zz = Z[i, 0], Z[i, 1], Z[i, 2]
        s = qd[i]
        wx, wy, wz = wpx + zx * s, wpy + zy * s, wpz + zz * s
        alx = aax + (wpy * zz - wpz * zy) * s
        aly = aay + (wpz * zx - wpx * zz) * s
        alz = aaz + (wpx * zy - wpy * zx) * s
        W[i, 0], W[i, 1], W[i, 2] = wx, wy, wz
        Al[i, 0], Al[i, 1], Al[i, 2] = alx, aly, alz
        Ap[i, 0], Ap[i, 1], Ap[i, 2] = apx, apy, apz
        ex, ey, ez = Rc[i, 0] - P[i, 0], Rc[i, 1] - P[i, 1], Rc[i, 2] - P[i, 2]
        vx = wy * ez - wz * ey
        vy = wz * ex - wx * ez
        vz = wx * ey - wy * ex
        acx = apx + (aly * ez - alz * ey) + (wy * vz - wz * vy)
        acy = apy + (alz * ex - alx * ez) + (wz * vx - wx * vz)
        acz = apz + (alx * ey - aly * ex) + (wx * vy - wy * vx)
        m = mass[i]
        Fl[i, 0], Fl[i, 1], Fl[i, 2] = m * acx, m * acy, m * acz
        # omega x I omega in the link's own axes, omega_l = A_i^T omega_parent + e_z q_i'
        # (A_i^T z_i = e_z exactly): a wheel spinning at V / r about its symmetry axis gives
        # no term of order (V / r)^2 to cancel (module docstring, "Spinning wheels")
        ox = A[i, 0, 0] * wpx + A[i, 1, 0] * wpy + A[i, 2, 0] * wpz
        oy = A[i, 0, 1] * wpx + A[i, 1, 1] * wpy + A[i, 2, 1] * wpz
        oz = A[i, 0, 2] * wpx + A[i, 1, 2] * wpy + A[i, 2, 2] * wpz + s
        Iw0 = Icom[i, 0, 0] * ox + Icom[i, 0, 1] * oy + Icom[i, 0, 2] * oz
        Iw1 = Icom[i, 1, 0] * ox + Icom[i, 1, 1] * oy + Icom[i, 1, 2] * oz
        Iw2 = Icom[i, 2, 0] * ox + Icom[i, 2, 1] * oy + Icom[i, 2, 2] * oz
        gx = oy * Iw2 - oz * Iw1
        gy = oz * Iw0 - ox * Iw2
        gz = ox * Iw1 - oy * Iw0
        Nl[i, 0] = (Ig[i, 0, 0] * alx + Ig[i, 0, 1] * aly + Ig[i, 0, 2] * alz
                    + A[i, 0, 0] * gx + A[i, 0, 1] * gy + A[i, 0, 2] * gz)
        Nl[i, 1] = (Ig[i, 1, 0] * alx + Ig[i, 1, 1] * aly + Ig[i, 1, 2] * alz
                    + A[i, 1, 0] * gx + A[i, 1, 1] * gy + A[i, 1, 2] * gz)
        Nl[i, 2] = (Ig[i, 2, 0] * alx + Ig[i, 2, 1] * aly + Ig[i, 2, 2] * alz
                    + A[i, 2, 0] * gx + A[i, 2, 1] * gy + A[i, 2, 2] * gz)
    f = ws[9, 0, :NL]
    f[0] = jl[0] + tout[8]
    f[1] = jl[1] + tout[9]
    f[2] = jl[2] + tout[10] + tout[7]
    f[3] = jl[3]
    f[4] = jl[4]
    for j in range(NL):
        f[j] -= Pk[j] * q[j] + Dk[j] * qd[j]
        b = 0.0
        for i in range(NL):
            if not anc[i, j]:
                continue
            dx, dy, dz = Rc[i, 0] - P[j, 0], Rc[i, 1] - P[j, 1], Rc[i, 2] - P[j, 2]
            tx = Nl[i, 0] + dy * Fl[i, 2] - dz * Fl[i, 1]
            ty = Nl[i, 1] + dz * Fl[i, 0] - dx * Fl[i, 2]
            tz = Nl[i, 2] + dx * Fl[i, 1] - dy * Fl[i, 0]
            b += Z[j, 0] * tx + Z[j, 1] * ty + Z[j, 2] * tz
        f[j] -= b
    _lu_solve(LU, piv, f)             # solve M a = f with the factors
    out[0] = y[3]
    out[1] = y[4]
    out[2] = y[5]
    out[3] = f[2] - sin_p * f[0]
    out[4] = f[1]
    out[5] = f[0]
    out[6] = tout[0]


@njit(cache=True)
def _workspace():
    """Work space of :func:`_dynamics` (the third axis long enough for every vector)."""
    ws = np.zeros((10, NL, max(N_OUT, 9)))
    return ws


@njit(cache=True)
def _work():
    """The arrays one evaluation of the tree fills: the links' rotations A, positions P,
    joint axes Z, centres Rc, inertias Ig, mass matrix M and its LU factors (LU, piv), the
    joint angles q, the work space ws (:func:`_workspace`) and the joint loads jln."""
    return (np.empty((NL, 3, 3)), np.empty((NL, 3)), np.empty((NL, 3)), np.empty((NL, 3)),
            np.empty((NL, 3, 3)), np.empty((NL, NL)), np.empty((NL, NL)),
            np.empty(NL, dtype=np.int64), np.empty(NL), _workspace(), np.empty(NL))


@njit(cache=True)
def _angles(y, sin_p, q):
    q[0] = y[2]
    q[1] = y[1]
    q[2] = y[0] + sin_p * y[2]
    q[3] = 0.0
    q[4] = 0.0


@njit(cache=True)
def tree_f(Y, T, o, parent, Icom, com, mass, anc, Pk, Dk, jl, sin_p, ub, spin, c, fpl, F):
    """Reduced right-hand side at the states Y (N, 7) into F (N, 7)."""
    A, P, Z, Rc, Ig, M, LU, piv, q, ws, jln = _work()
    for n in range(Y.shape[0]):
        _angles(Y[n], sin_p, q)
        _freeplay_load(q[2], jl, fpl, jln)
        _prepare(q, T, o, parent, Icom, com, mass, anc, A, P, Z, Rc, Ig, M, LU, piv, ws)
        _dynamics(Y[n], q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jln, sin_p, ub,
                  spin, c, ws, F[n])


@njit(cache=True)
def tree_f_fx(Y, T, o, parent, Icom, com, mass, anc, Pk, Dk, jl, sin_p, ub, spin, c, fpl,
              rate_step, lambda_step, angle_step, F, J):
    """Right-hand side F (N, 7) and state Jacobian J (N, 7, 7) at the states Y (N, 7), by
    the stencils of :meth:`multibody.rhs.ReducedRHS.f_fx` (exact central differences along
    the rates, fourth-order along lambda and the angles) on the compiled tree; the freeplay
    moment's own derivative exactly (module docstring)."""
    A, P, Z, Rc, Ig, M, LU, piv, q, ws, jln = _work()
    g = np.empty((4, 7))
    yp = np.empty(7)
    a = np.empty(NL)
    for n in range(Y.shape[0]):
        y0 = Y[n]
        for k in range(7):
            yp[k] = y0[k]
            for j in range(7):
                J[n, k, j] = 0.0
        J[n, 0, 3] = 1.0
        J[n, 1, 4] = 1.0
        J[n, 2, 5] = 1.0
        _angles(y0, sin_p, q)
        # the freeplay moment, held at its value at y0 in the stencils; its derivative gm
        gm = _freeplay_load(q[2], jl, fpl, jln)
        _prepare(q, T, o, parent, Icom, com, mass, anc, A, P, Z, Rc, Ig, M, LU, piv, ws)
        _dynamics(y0, q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jln, sin_p, ub,
                  spin, c, ws, F[n])
        if gm != 0.0:
            _solve_unit(LU, piv, 2, a)
        for j in range(3, 6):
            yp[j] = y0[j] + rate_step
            _dynamics(yp, q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jln, sin_p,
                      ub, spin, c, ws, g[0])
            yp[j] = y0[j] - rate_step
            _dynamics(yp, q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jln, sin_p,
                      ub, spin, c, ws, g[1])
            yp[j] = y0[j]
            for k in range(3, 7):
                J[n, k, j] = (g[0, k] - g[1, k]) / (2.0 * rate_step)
        h = lambda_step
        for i in range(4):
            s = h if i == 0 else (-h if i == 1 else (2.0 * h if i == 2 else -2.0 * h))
            yp[6] = y0[6] + s
            _dynamics(yp, q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jln, sin_p,
                      ub, spin, c, ws, g[i])
        yp[6] = y0[6]
        for k in range(3, 7):
            J[n, k, 6] = (8.0 * (g[0, k] - g[1, k]) - (g[2, k] - g[3, k])) / (12.0 * h)
        h = angle_step
        for j in range(3):
            for i in range(4):
                s = h if i == 0 else (-h if i == 1 else (2.0 * h if i == 2 else -2.0 * h))
                yp[j] = y0[j] + s
                _angles(yp, sin_p, q)
                _prepare(q, T, o, parent, Icom, com, mass, anc, A, P, Z, Rc, Ig, M, LU, piv, ws)
                _dynamics(yp, q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jln,
                          sin_p, ub, spin, c, ws, g[i])
            yp[j] = y0[j]
            for k in range(3, 7):
                J[n, k, j] = (8.0 * (g[0, k] - g[1, k]) - (g[2, k] - g[3, k])) / (12.0 * h)
        if gm != 0.0:
            # exact: M^-1 e_psi_s k_psi (1 - s') dpsi_s/dy_j, j = psi (1), beta (sin p)
            for j in (0, 2):
                dq = gm if j == 0 else gm * sin_p
                J[n, 3, j] += (a[2] - sin_p * a[0]) * dq
                J[n, 4, j] += a[1] * dq
                J[n, 5, j] += a[0] * dq


@njit(cache=True)
def tree_fp(Y, T, o, parent, Icom, com, mass, anc, Pk, Dk, jl, sin_p, ub, spin, c, fpl,
            which, step, r_spin, Fp):
    """Derivative of the right-hand side along V (which = 0: fourth-order stencil of step
    ``step`` [m/s]; the spin rate V r_spin moves with it) or Fz (which = 1: one-sided of
    step ``step`` [N], exact: the right-hand side is affine in Fz) into Fp (N, 7)."""
    A, P, Z, Rc, Ig, M, LU, piv, q, ws, jln = _work()
    g = np.empty((4, 7))
    cc = c.copy()
    for n in range(Y.shape[0]):
        _angles(Y[n], sin_p, q)
        _freeplay_load(q[2], jl, fpl, jln)     # independent of V and Fz
        _prepare(q, T, o, parent, Icom, com, mass, anc, A, P, Z, Rc, Ig, M, LU, piv, ws)
        if which == 1:
            cc[11] = c[11] + step
            _dynamics(Y[n], q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jln, sin_p,
                      ub, spin, cc, ws, g[0])
            _dynamics(Y[n], q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jln, sin_p,
                      ub, spin, c, ws, g[1])
            for k in range(7):
                Fp[n, k] = (g[0, k] - g[1, k]) / step
        else:
            for i in range(4):
                s = step if i == 0 else (-step if i == 1 else
                                         (2.0 * step if i == 2 else -2.0 * step))
                cc[10] = c[10] + s
                _dynamics(Y[n], q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jln,
                          sin_p, ub, spin + s * r_spin, cc, ws, g[i])
            for k in range(7):
                Fp[n, k] = (8.0 * (g[0, k] - g[1, k]) - (g[2, k] - g[3, k])) / (12.0 * step)


@njit(cache=True)
def tree_rk4(y0, h, n_steps, every, T, o, parent, Icom, com, mass, anc, Pk, Dk, jl, sin_p,
             ub, spin, c, fpl, X, y_end):
    """Classical fourth-order Runge-Kutta (Exudyn's RK44 tableau) of the reduced right-hand
    side from y0 (7,): ``n_steps`` steps of ``h`` [s], the state after every ``every`` steps
    into the rows of X (n_steps // every, 7) and the last state into y_end (7,). Returns the
    steps taken: fewer if the state stops being finite (then y_end is the non-finite state
    and no row of it is written)."""
    A, P, Z, Rc, Ig, M, LU, piv, q, ws, jln = _work()
    k = np.empty((4, 7))
    y = y0.copy()
    ys = np.empty(7)
    row = 0
    for step in range(n_steps):
        for st in range(4):
            if st == 0:
                for i in range(7):
                    ys[i] = y[i]
            else:
                w = h if st == 3 else 0.5 * h
                for i in range(7):
                    ys[i] = y[i] + w * k[st - 1, i]
            _angles(ys, sin_p, q)
            _freeplay_load(q[2], jl, fpl, jln)
            _prepare(q, T, o, parent, Icom, com, mass, anc, A, P, Z, Rc, Ig, M, LU, piv, ws)
            _dynamics(ys, q, parent, mass, anc, A, P, Z, Rc, Ig, Icom, LU, piv, Pk, Dk, jln,
                      sin_p, ub, spin, c, ws, k[st])
        finite = True
        for i in range(7):
            y[i] += h / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
            if not math.isfinite(y[i]):
                finite = False
        if not finite:
            for i in range(7):
                y_end[i] = y[i]
            return step
        if (step + 1) % every == 0:
            for i in range(7):
                X[row, i] = y[i]
            row += 1
    for i in range(7):
        y_end[i] = y[i]
    return n_steps
