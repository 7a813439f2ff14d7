"""The assembled Exudyn system as a function of the reduced coordinates: right-hand side and
Jacobian fast and accurate enough for continuation.

The multibody state that the continuation engine sees is the reduced model's
``y = (psi, delta, beta, psi', delta', beta', lambda)``. The 11 Exudyn states follow from it
(:meth:`multibody.build.GearModel.full_state`): joint angles (beta, delta, psi_s) = B y[:3],
joint rates B y[3:6], wheel spin angles 0 (cyclic) and relative spin rates chosen so that each
wheel turns about the axle at the conserved absolute rate (V / r with the gyroscopic effect,
0 without). On that invariant set the dynamics close in y, and

    g(y) = (y[3:6], C a(y), lambda'(y)),     a = M(q)^-1 f_ODE2(q, q', lambda)   (joints 0-2)

is the right-hand side (C: :meth:`GearGeometry.to_reduced`; M, f_ODE2 and lambda' are
Exudyn's ``ComputeMassMatrix``, ``ComputeODE2RHS`` and ``ComputeODE1RHS`` of the assembled
system, with the tyre user functions of :mod:`multibody.tyre`).

Speed
-----
One evaluation writes the state into Exudyn's coordinate vectors in place, asks Exudyn for the
wheel assembly's rotation matrix (the spin constraint needs the axle direction), calls the
three Exudyn computations and solves M a = f in a compiled kernel: about 20 us, against 50 us
for ``full_state`` + ``rhs``. Columns of the Jacobian along rates and lambda keep the joint
angles, so they reuse the mass matrix and skip the rotation query.

Jacobian accuracy
-----------------
g is a quadratic polynomial in the rates at fixed angles and lambda (inertial, Coriolis and
gyroscopic terms are quadratic in the joint and spin rates; dampers, the tyre kinematics and
the c_lambda term are linear; the relative spin rate is linear in the joint rates), so a
central difference along a rate direction is exact for any step up to rounding: steps of
1 rad/s are used. Along angles and lambda a fourth-order central stencil
(8 (g(+h) - g(-h)) - (g(+2h) - g(-2h))) / 12 h with h = 1e-3 rad and 1e-5 m balances the
truncation error (h^4 g^(5) / 30) against rounding (eps |g| / h): about 1e-11 relative to the
largest entry of each row (measured against the reduced model's generated exact Jacobian at
mu = 0, where both are the same linearisation; see tests/test_multibody.py). Derivatives in
Fz are exact the same way (g is affine in Fz); in V and in the other parameters the fourth-order
stencil is used with a relative step of 1e-3.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from continuation.interrupt import is_interrupt

from .build import N_JOINTS, GearModel

__all__ = ["ANGLE_STEP", "LAMBDA_STEP", "PARAM_REL_STEP", "RATE_STEP", "ReducedRHS"]

#: Step of the (exact) central differences along the rates [rad/s].
RATE_STEP = 1.0
#: Step of the fourth-order stencil along the angles [rad].
ANGLE_STEP = 1e-3
#: Step of the fourth-order stencil along lambda [m].
LAMBDA_STEP = 1e-5
#: Relative step of the fourth-order stencil along V and the Table 1 parameters.
PARAM_REL_STEP = 1e-3


@njit(cache=True)
def _solve_small(M: np.ndarray, f: np.ndarray, out: np.ndarray) -> None:
    """Solve M out = f for a small dense matrix (Gaussian elimination, partial pivoting)."""
    n = f.shape[0]
    A = M.copy()
    b = f.copy()
    for k in range(n):
        piv = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                piv = i
        if piv != k:
            for j in range(n):
                A[k, j], A[piv, j] = A[piv, j], A[k, j]
            b[k], b[piv] = b[piv], b[k]
        for i in range(k + 1, n):
            c = A[i, k] / A[k, k]
            for j in range(k, n):
                A[i, j] -= c * A[k, j]
            b[i] -= c * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * out[j]
        out[i] = s / A[i, i]


@njit(cache=True)
def _finish(M: np.ndarray, f: np.ndarray, sin_p: float, y: np.ndarray, lam_rate: float,
            acc: np.ndarray, out: np.ndarray) -> None:
    """Joint accelerations from M a = f (first five entries of f), mapped to the reduced
    rates of change (psi'' = psi_s'' - sin p beta'') into out (7,)."""
    _solve_small(M, f[:5], acc)
    out[0] = y[3]
    out[1] = y[4]
    out[2] = y[5]
    out[3] = acc[2] - sin_p * acc[0]
    out[4] = acc[1]
    out[5] = acc[0]
    out[6] = lam_rate


class ReducedRHS:
    """Right-hand side and Jacobian of a :class:`GearModel` in reduced coordinates.

    Parameters
    ----------
    model : GearModel
        The built model; its operating point and parameters are whatever is set on it when a
        method is called.

    Attributes
    ----------
    n_evaluations : int
        Exudyn right-hand-side evaluations so far.
    """

    def __init__(self, model: GearModel) -> None:
        import exudyn as exu

        self.model = model
        g = model.geometry
        self._sin_p = float(g.sin_p)
        self._ub = tuple(float(v) for v in g.u_beta)
        self._ovR = exu.OutputVariableType.RotationMatrix
        self._cur = exu.ConfigurationType.Current
        self._M = np.zeros((N_JOINTS, N_JOINTS))
        self._acc = np.zeros(N_JOINTS)
        self._R = np.zeros(9)
        self._Rl: list[float] = [0.0] * 9
        self._joint_path = model.projection == "joint"
        self.n_evaluations = 0

    # ------------------------------------------------------------------ one point
    def _begin(self) -> None:
        sd = self.model.mbs.systemData
        self._q = sd.GetODE2Coordinates(self._cur, copy=False)
        self._qt = sd.GetODE2Coordinates_t(self._cur, copy=False)
        self._lam = sd.GetODE1Coordinates(self._cur, copy=False)
        self._spin = self.model.spin_rate()

    def _end(self) -> None:
        self.model.tyre.kinematics = None

    def _set_angles(self, y: np.ndarray) -> None:
        """Write the joint angles of y and read the assembly's rotation matrix."""
        q = self._q
        q[0] = y[2]
        q[1] = y[1]
        q[2] = y[0] + self._sin_p * y[2]
        q[3] = 0.0
        q[4] = 0.0
        R = self.model.mbs.GetMarkerOutput(self.model.marker, self._ovR)
        self._R = R
        self._Rl = R.tolist()
        if self._joint_path:
            self.model.tyre.kinematics = (R, self._q, self._qt)

    def _set_rates(self, y: np.ndarray) -> None:
        """Write joint rates, spin rates (absolute spin conserved) and lambda."""
        qt = self._qt
        bd = float(y[5])
        dd = float(y[4])
        qt[0] = bd
        qt[1] = dd
        qt[2] = y[3] + self._sin_p * bd
        # omega_assembly . u_a = beta' u_beta . u_a + delta' u_delta . u_a (u_psi . u_a = 0),
        # u_delta = u_psi x u_beta / |.|, u_psi = R e_z, u_a = R e_y (R row-major)
        R = self._Rl
        px, py, pz = R[2], R[5], R[8]
        ax, ay, az = R[1], R[4], R[7]
        b0, b1, b2 = self._ub
        ux = py * b2 - pz * b1
        uy = pz * b0 - px * b2
        uz = px * b1 - py * b0
        nu = math.sqrt(ux * ux + uy * uy + uz * uz)
        w_a = bd * (b0 * ax + b1 * ay + b2 * az) + dd * (ux * ax + uy * ay + uz * az) / nu
        spin = self._spin - w_a
        qt[3] = spin
        qt[4] = spin
        self._lam[0] = y[6]

    def _compute(self, with_mass: bool, out: np.ndarray, y: np.ndarray) -> None:
        """The ODE1 and ODE2 right-hand sides (and mass matrix) of the assembled system at the
        state written; the reduced rate of change into out (7,).

        On the 'joint' path the ODE1 right-hand side is the tyre user function itself
        (``ObjectGenericODE1`` adds nothing to it), so it is called directly with the
        kinematics just written instead of through ``ComputeODE1RHS``; it also caches the
        ground loads that ``ComputeODE2RHS`` then reads through the tree's force user
        function.
        """
        s = self.model._solver
        mbs = self.model.mbs
        self.n_evaluations += 1
        try:
            if self._joint_path:
                lam_rate = self.model.tyre.evaluate(mbs, float(self._lam[0]))
            else:
                s.ComputeODE1RHS(mbs)
                lam_rate = float(s.GetSystemResidual()[N_JOINTS])
            s.ComputeODE2RHS(mbs)
            f = s.GetSystemResidual()
            if with_mass:
                s.ComputeMassMatrix(mbs)
                self._M = s.GetSystemMassMatrix()
        except Exception as exc:
            # Ctrl-C inside the tyre's user function reaches here as Exudyn's ModelError
            # raised from the KeyboardInterrupt: every caller (linear analysis, continuation,
            # the integrator) sees the interrupt itself
            if is_interrupt(exc):
                raise KeyboardInterrupt from None
            raise
        _finish(self._M, f, self._sin_p, y, lam_rate, self._acc, out)

    def _eval(self, y: np.ndarray, out: np.ndarray) -> None:
        self._set_angles(y)
        self._set_rates(y)
        self._compute(True, out, y)

    # ------------------------------------------------------------------ public
    def f(self, Y: np.ndarray) -> np.ndarray:
        """dy/dt at reduced states Y (N, 7)."""
        Y = np.atleast_2d(np.asarray(Y, dtype=float))
        out = np.empty_like(Y)
        self._begin()
        try:
            for k in range(Y.shape[0]):
                self._eval(Y[k], out[k])
        finally:
            self._end()
        return out

    def f_fx(self, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """dy/dt (N, 7) and its Jacobian (N, 7, 7) at reduced states Y (N, 7)."""
        Y = np.atleast_2d(np.asarray(Y, dtype=float))
        N = Y.shape[0]
        F = np.empty((N, 7))
        J = np.zeros((N, 7, 7))
        J[:, 0, 3] = J[:, 1, 4] = J[:, 2, 5] = 1.0
        g = np.empty((4, 7))
        self._begin()
        try:
            for k in range(N):
                y0 = Y[k]
                Jk = J[k]
                # base point, then the columns that keep the angles (mass matrix and R reused)
                self._eval(y0, F[k])
                yp = y0.copy()
                for j in (3, 4, 5):
                    yp[j] = y0[j] + RATE_STEP
                    self._set_rates(yp)
                    self._compute(False, g[0], yp)
                    yp[j] = y0[j] - RATE_STEP
                    self._set_rates(yp)
                    self._compute(False, g[1], yp)
                    yp[j] = y0[j]
                    Jk[3:, j] = (g[0, 3:] - g[1, 3:]) / (2.0 * RATE_STEP)
                h = LAMBDA_STEP
                for i, s in enumerate((h, -h, 2 * h, -2 * h)):
                    yp[6] = y0[6] + s
                    self._set_rates(yp)
                    self._compute(False, g[i], yp)
                yp[6] = y0[6]
                Jk[3:, 6] = (8.0 * (g[0, 3:] - g[1, 3:]) - (g[2, 3:] - g[3, 3:])) / (12.0 * h)
                h = ANGLE_STEP
                for j in (0, 1, 2):
                    for i, s in enumerate((h, -h, 2 * h, -2 * h)):
                        yp[j] = y0[j] + s
                        self._eval(yp, g[i])
                    yp[j] = y0[j]
                    Jk[3:, j] = (8.0 * (g[0, 3:] - g[1, 3:]) - (g[2, 3:] - g[3, 3:])) / (12.0 * h)
        finally:
            self._end()
        return F, J
