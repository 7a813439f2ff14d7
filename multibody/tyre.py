"""The von Schlippe tyre of the multibody model: Exudyn user functions.

The lateral tyre deflection lambda is the single coordinate of an Exudyn ``NodeGenericODE1``
driven by an ``ObjectGenericODE1`` whose right-hand side is :meth:`TyreLoads.lambda_rate`.
The ground forces act on the wheel-assembly link of the kinematic tree through a
``MarkerKinematicTreeRigid`` at the axle centre A, as a ``LoadForceVector`` and a
``LoadTorqueVector`` with user functions; Exudyn projects them onto the joints with its own
kinematics.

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

from reduced_model.parameters import Parameters
from reduced_model.tire import MAGIC_B, MAGIC_C

__all__ = ["TyreLoads", "lateral_force_scalar", "aligning_moment_scalar", "ALIGNING_MODES"]

ALIGNING_MODES = ("torsional", "assembly")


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
    """

    def __init__(self, params: Parameters, marker: Any, aligning: str = "torsional") -> None:
        self.params = params
        self.marker = marker
        self.aligning = aligning
        self.V = 1.0
        self.Fz = 0.0
        self.ground = True
        self.joint_load = [0.0] * 5
        self.n_evaluations = 0
        self._force = [0.0, 0.0, 0.0]
        self._torque = [0.0, 0.0, 0.0]
        self._m_torsion = 0.0
        self._rate = 0.0
        import exudyn as exu
        self._ov = exu.OutputVariableType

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
        R = mbs.GetMarkerOutput(mk, ov.RotationMatrix)  # row-major 3x3
        v = mbs.GetMarkerOutput(mk, ov.Velocity)
        w = mbs.GetMarkerOutput(mk, ov.AngularVelocity)
        prm = self.params
        V, Fz = self.V, self.Fz
        # axle direction u_a (2nd column) and strut direction u_psi (3rd column)
        ax, ay, az = R[1], R[4], R[7]
        pz = R[8]
        nh = math.sqrt(ax * ax + ay * ay)
        lx, ly = ax / nh, ay / nh            # u_lambda
        fx, fy = ly, -lx                     # u_f
        # u_r: lowest direction in the wheel plane, -(e_Z - az u_a) / |.|
        s = -1.0 / math.sqrt(1.0 - az * az)
        rx, ry, rz = -az * ax * s, -az * ay * s, (1.0 - az * az) * s
        r, hh = prm.r, 0.5 * prm.h
        # d = r u_r + h/2 u_f: from A to the mean contact-front point
        dx, dy, dz = r * rx + hh * fx, r * ry + hh * fy, r * rz
        wx, wy, wz = w[0], w[1], w[2]
        vfx = v[0] + wy * dz - wz * dy
        vfy = v[1] + wz * dx - wx * dz
        rate = -V / prm.L * lam - V * lx - (vfx * lx + vfy * ly)
        # forces
        F = lateral_force_scalar(lam, Fz, prm)
        Flx, Fly = F * lx, F * ly
        eps = math.asin(az)
        dF = -2.0 * prm.a * eps * prm.k_t    # F_L - F_R (vertical)
        # torque about A: r u_r x (F_lambda + Fz e_Z) + a u_a x (dF e_Z)
        gx, gy, gz = Flx, Fly, Fz
        tx = r * (ry * gz - rz * gy) + prm.a * ay * dF
        ty = r * (rz * gx - rx * gz) - prm.a * ax * dF
        tz = r * (rx * gy - ry * gx)
        psi_rate = wx * R[2] + wy * R[5] + wz * pz
        M_alpha = aligning_moment_scalar(lam, Fz, prm) + prm.c_lambda * psi_rate * pz / V
        if self.aligning == "assembly":
            tz -= M_alpha
            self._m_torsion = 0.0
        else:
            self._m_torsion = -M_alpha * pz
        self._force = [Flx, Fly, Fz]
        self._torque = [tx, ty, tz]
        self._rate = rate
        return rate

    # ------------------------------------------------------------------ Exudyn callbacks
    def lambda_rate(self, mbs: Any, t: float, itemNumber: Any, q: Any) -> list[float]:
        """``ObjectGenericODE1.rhsUserFunction``: [lambda'] (and caches the loads)."""
        return [self.evaluate(mbs, q[0])]

    def force(self, mbs: Any, t: float, loadVector: Any) -> list[float]:
        """``LoadForceVector`` user function: F_lambda + F_L + F_R at A [N]."""
        return self._force

    def torque(self, mbs: Any, t: float, loadVector: Any) -> list[float]:
        """``LoadTorqueVector`` user function: moment of the ground forces about A [N m]."""
        return self._torque

    def joint_forces(self, mbs: Any, t: float, itemNumber: Any, q: Any, q_t: Any
                     ) -> list[float]:
        """``ObjectKinematicTree.forceUserFunction``: aligning moment in the torsion joint
        (mode 'torsional') plus :attr:`joint_load` [N m]."""
        jl = self.joint_load
        return [jl[0], jl[1], jl[2] + self._m_torsion, jl[3], jl[4]]
