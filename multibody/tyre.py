"""The von Schlippe tyre of the multibody model: Exudyn user functions.

The lateral tyre deflection lambda is the single coordinate of an Exudyn ``NodeGenericODE1``
driven by an ``ObjectGenericODE1`` whose right-hand side is :meth:`TyreLoads.lambda_rate`.
The ground forces act on the wheel-assembly link of the kinematic tree, reduced to a force F
at the axle centre A and a moment tau about A. Two ways of projecting them onto the joints
give the same generalised forces (the tests check it to rounding):

``projection='exudyn'``
    a ``LoadForceVector`` and a ``LoadTorqueVector`` with user functions on a
    ``MarkerKinematicTreeRigid`` at A; Exudyn projects them with its own kinematics;
``projection='joint'`` (default, about twice as fast per stage)
    the tree's ``forceUserFunction`` returns the virtual-work projection
    Q_j = u_j . (tau + (A - o_j) x F) on the three hinges, with the current hinge axes
    u_beta, u_delta = u_psi x u_beta / |.|, u_psi (from Exudyn's rotation matrix) and hinge
    points o_beta = P_beta, o_delta = o_psi = P_delta. Exudyn's marker loads on a kinematic
    tree cost about 5 us each per stage, more than all of the tyre arithmetic.

Everything the tyre needs about the gear is read from Exudyn's body kinematics at the marker:
position P_A and velocity v_A of the axle centre, angular velocity omega and rotation matrix
R of the wheel assembly (columns: x_s forward, u_a along the axle to the left wheel, u_psi
along the strut). From these, in the global frame (Z up):

* heading: u_lambda = (u_a,X, u_a,Y, 0) / |.| (horizontal, along the axle) and
  u_f = (u_a,Y, -u_a,X, 0) / |.| (horizontal, forward along the wheel plane);
* contact points: the lowest point of each wheel disc, P_LC,RC = W_L,R + r u_r with
  u_r = -(e_Z - u_a,Z u_a) / |.|; contact centre P_C = A + r u_r; contact-front points
  P_LCF,RCF = P_LC,RC + h/2 u_f, moving as points of the wheel assembly, so their mean
  velocity is v_A + omega x (r u_r + h/2 u_f);
* tyre ODE (2.4): lambda' = -V/L lambda - V u_lambda,X - (V_LCF + V_RCF)/2 . u_lambda;
* lateral force F_lambda = u_lambda F_klambda(lambda) at P_C (2.5);
* vertical reactions F_L,R = (Fz/2 -+ a eps k_t) e_Z at P_LC, P_RC, eps = asin(u_a,Z);
* aligning moment M_alpha = (M_kalpha(lambda) + c_lambda psi' u_psi,Z / V) e_Z with the twist
  rate psi' = omega . u_psi (2.6 and section 2.3).

Where the aligning moment goes is a modelling choice (``aligning``):

``'torsional'`` (default, the paper's assumption "felt only by the torsional DoF")
    it acts in the torsion joint, as the generalised force -M_alpha . u_psi on psi_s (through
    the tree's ``forceUserFunction``);
``'assembly'``
    the free moment -M_alpha acts on the wheel assembly and is reacted by the ground, so it
    also loads the in-plane and out-of-plane hinges (through the torque load).

Call order: Exudyn's explicit integrators evaluate the ODE1 right-hand side first at each
stage, then the kinematic tree and the loads. So :meth:`lambda_rate` reads the state and
computes all tyre quantities once per stage; the three other callbacks return them.
:class:`multibody.build.GearModel` keeps the same order when it evaluates the right-hand side
for the linearisation.

The constitutive laws (2.5) and (2.6) are the same as :mod:`reduced_model.tire` (Table 1
material laws, shared by both models); they are restated here for scalars with ``math``
because the numpy versions cost more than the rest of a stage (tests check they agree).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from reduced_model.parameters import Parameters
from reduced_model.tire import MAGIC_B, MAGIC_C

__all__ = ["TyreLoads", "lateral_force_scalar", "aligning_moment_scalar", "ALIGNING_MODES",
           "PROJECTIONS"]

ALIGNING_MODES = ("torsional", "assembly")
PROJECTIONS = ("joint", "exudyn")


def lateral_force_scalar(lam: float, Fz: float, prm: Parameters) -> float:
    """F_klambda of (2.5) for a scalar lambda [m] and Fz [N] -> [N]."""
    g = math.atan(MAGIC_B * lam / prm.L)
    return prm.k_lambda * g * math.cos(MAGIC_C * g) * Fz


def aligning_moment_scalar(lam: float, Fz: float, prm: Parameters) -> float:
    """M_kalpha of (2.6) for a scalar lambda [m] and Fz [N] -> [N m]."""
    alpha = math.atan(lam / prm.L)
    if abs(alpha) > prm.alpha_m:
        return 0.0
    return prm.k_alpha * prm.alpha_m / math.pi * math.sin(math.pi * alpha / prm.alpha_m) * Fz


class TyreLoads:
    """State and user functions of the tyre (one instance per Exudyn system).

    Attributes
    ----------
    V : float
        Forward velocity [m/s].
    Fz : float
        Vertical force [N].
    params : Parameters
        Tyre parameters r, h, L, k_t, k_alpha, k_lambda, c_lambda, alpha_m and a.
    ground : bool
        False switches every ground force off and freezes lambda (a freely suspended gear).
    aligning : str
        'torsional' or 'assembly' (see module).
    joint_load : list of float
        Extra generalised forces on the five joints [N m] (impulse windows).
    projection : str
        'joint' or 'exudyn' (see module).
    """

    def __init__(self, params: Parameters, marker: Any, aligning: str = "torsional",
                 projection: str = "joint", geometry: Any = None) -> None:
        import exudyn as exu
        self._ov = exu.OutputVariableType
        self.marker = marker
        self.aligning = aligning
        self.projection = projection
        if geometry is not None:
            g = geometry
            ub = [float(c) for c in g.u_beta]
            w0 = [float(c) for c in (np.zeros(3) - g.P_beta)]  # P_delta - P_beta at rest
            self._ub = ub
            self._w0 = w0
            self._ubxw0 = [ub[1] * w0[2] - ub[2] * w0[1], ub[2] * w0[0] - ub[0] * w0[2],
                           ub[0] * w0[1] - ub[1] * w0[0]]
            self._ubw0 = sum(a * b for a, b in zip(ub, w0))
            self._a_loc = (float(g.axle_centre_local[0]), float(g.axle_centre_local[2]))
        self._geo = (0.0,) * 9
        self.V = 1.0
        self.Fz = 0.0
        self.ground = True
        self.joint_load = [0.0] * 5
        self.reuse_same_point = False
        self.n_evaluations = 0
        self._force = [0.0, 0.0, 0.0]
        self._torque = [0.0, 0.0, 0.0]
        self._m_torsion = 0.0
        self._rate = 0.0
        self._last = (math.nan, math.nan)
        self.params = params

    @property
    def params(self) -> Parameters:
        """The parameter set whose tyre constants are used."""
        return self._params

    @params.setter
    def params(self, prm: Parameters) -> None:
        self._params = prm
        self._k = (prm.r, 0.5 * prm.h, 1.0 / prm.L, prm.a, prm.k_t, prm.k_lambda,
                   prm.k_alpha * prm.alpha_m / math.pi, math.pi / prm.alpha_m, prm.alpha_m,
                   prm.c_lambda)

    def reset_cache(self) -> None:
        """Forget the last (t, lambda) so the next ODE1 call recomputes."""
        self._last = (math.nan, math.nan)

    # ------------------------------------------------------------------ the computation
    def evaluate(self, mbs: Any, lam: float) -> float:
        """Read the wheel-assembly kinematics from ``mbs`` (current configuration), compute
        all tyre quantities for deflection ``lam`` [m] and cache the loads.

        Returns
        -------
        float
            lambda' [m/s].
        """
        self.n_evaluations += 1
        if not self.ground:
            self._force = [0.0, 0.0, 0.0]
            self._torque = [0.0, 0.0, 0.0]
            self._m_torsion = 0.0
            self._rate = 0.0
            return 0.0
        ov = self._ov
        mk = self.marker
        get = mbs.GetMarkerOutput
        # Python floats: scalar arithmetic on numpy float64 would be several times slower
        R = get(mk, ov.RotationMatrix).tolist()  # row-major 3x3
        v = get(mk, ov.Velocity).tolist()
        w = get(mk, ov.AngularVelocity).tolist()
        r, hh, invL, a, k_t, k_lambda, ma, pa, alpha_m, c_lambda = self._k
        V, Fz = self.V, self.Fz
        # axle direction u_a (2nd column) and strut direction u_psi (3rd column)
        ax, ay, az = R[1], R[4], R[7]
        pz = R[8]
        nh = math.sqrt(ax * ax + ay * ay)
        lx, ly = ax / nh, ay / nh            # u_lambda
        # u_f = (ly, -lx, 0); u_r = -(e_Z - az u_a) / |.|, the lowest direction in the disc
        s = 1.0 / math.sqrt(1.0 - az * az)
        rx, ry, rz = az * ax * s, az * ay * s, -(1.0 - az * az) * s
        # d = r u_r + h/2 u_f: from A to the mean contact-front point
        dx, dy, dz = r * rx + hh * ly, r * ry - hh * lx, r * rz
        wx, wy, wz = w[0], w[1], w[2]
        vfx = v[0] + wy * dz - wz * dy
        vfy = v[1] + wz * dx - wx * dz
        rate = -V * invL * lam - V * lx - (vfx * lx + vfy * ly)
        # lateral force (2.5) along u_lambda at P_C
        g = math.atan(MAGIC_B * lam * invL)
        F = k_lambda * g * math.cos(MAGIC_C * g) * Fz
        Flx, Fly = F * lx, F * ly
        dF = -2.0 * a * math.asin(az) * k_t   # F_L - F_R (vertical), eps = asin(u_a,Z)
        # torque about A: r u_r x (F_lambda + Fz e_Z) + a u_a x (dF e_Z)
        tx = r * (ry * Fz - rz * Fly) + a * ay * dF
        ty = r * (rz * Flx - rx * Fz) - a * ax * dF
        tz = r * (rx * Fly - ry * Flx)
        # aligning moment (2.6) and contact-patch damping, about e_Z
        alpha = math.atan(lam * invL)
        M_alpha = ma * math.sin(pa * alpha) * Fz if abs(alpha) <= alpha_m else 0.0
        M_alpha += c_lambda * (wx * R[2] + wy * R[5] + wz * pz) * pz / V
        if self.aligning == "assembly":
            tz -= M_alpha
            self._m_torsion = 0.0
        else:
            self._m_torsion = -M_alpha * pz
        self._force = [Flx, Fly, Fz]
        self._torque = [tx, ty, tz]
        self._rate = rate
        # u_psi and A - P_delta = R (-e, 0, -L_delta), for the joint projection
        ex, ez = self._a_loc
        self._geo = (R[2], R[5], pz, ex * R[0] + ez * R[2], ex * R[3] + ez * R[5],
                     ex * R[6] + ez * pz)
        return rate

    # ------------------------------------------------------------------ Exudyn callbacks
    def lambda_rate(self, mbs: Any, t: float, itemNumber: Any, q: Any) -> list[float]:
        """``ObjectGenericODE1.rhsUserFunction``: [lambda'] (and caches the loads).

        With :attr:`reuse_same_point` (set during time integration only) a call at the same
        time and lambda as the previous one returns the cached rate: Exudyn's RK44 evaluates
        the ODE1 right-hand side once more at the end of every step, at the state where the
        next step's first stage evaluates it again.
        """
        lam = q[0]
        key = (t, lam)
        if self.reuse_same_point and key == self._last:
            return [self._rate]
        self._last = key
        return [self.evaluate(mbs, lam)]

    def force(self, mbs: Any, t: float, loadVector: Any) -> list[float]:
        """``LoadForceVector`` user function: F_lambda + F_L + F_R at A [N]."""
        return self._force

    def torque(self, mbs: Any, t: float, loadVector: Any) -> list[float]:
        """``LoadTorqueVector`` user function: moment of the ground forces about A [N m]."""
        return self._torque

    def joint_forces(self, mbs: Any, t: float, itemNumber: Any, q: Any, q_t: Any
                     ) -> list[float]:
        """``ObjectKinematicTree.forceUserFunction``: the ground loads projected on the
        hinges (mode 'joint'), the aligning moment in the torsion joint (mode 'torsional')
        and :attr:`joint_load` [N m]."""
        jl = self.joint_load
        if self.projection != "joint" or not self.ground:
            return [jl[0], jl[1], jl[2] + self._m_torsion, jl[3], jl[4]]
        Fx, Fy, Fz = self._force
        tx, ty, tz = self._torque
        px, py, pz, ax, ay, az = self._geo
        # A - P_beta = (A - P_delta) + R(u_beta, beta) (P_delta0 - P_beta)
        b = q[0]
        c, s = math.cos(b), math.sin(b)
        ub, w0, uw, k = self._ub, self._w0, self._ubxw0, self._ubw0 * (1.0 - c)
        bx = ax + w0[0] * c + uw[0] * s + ub[0] * k
        by = ay + w0[1] * c + uw[1] * s + ub[1] * k
        bz = az + w0[2] * c + uw[2] * s + ub[2] * k
        # moments about P_delta and P_beta
        mdx, mdy, mdz = tx + ay * Fz - az * Fy, ty + az * Fx - ax * Fz, tz + ax * Fy - ay * Fx
        mbx, mby, mbz = tx + by * Fz - bz * Fy, ty + bz * Fx - bx * Fz, tz + bx * Fy - by * Fx
        # u_delta = u_psi x u_beta / |.|
        dx, dy, dz = py * ub[2] - pz * ub[1], pz * ub[0] - px * ub[2], px * ub[1] - py * ub[0]
        n = 1.0 / math.sqrt(dx * dx + dy * dy + dz * dz)
        Qb = mbx * ub[0] + mby * ub[1] + mbz * ub[2]
        Qd = (mdx * dx + mdy * dy + mdz * dz) * n
        Qp = mdx * px + mdy * py + mdz * pz
        return [jl[0] + Qb, jl[1] + Qd, jl[2] + Qp + self._m_torsion, jl[3], jl[4]]
