"""The von Schlippe tyre of the multibody model: Exudyn user functions.

The lateral tyre deflection lambda is the single coordinate of an Exudyn ``NodeGenericODE1``
driven by an ``ObjectGenericODE1`` whose right-hand side is :meth:`TyreLoads.lambda_rate`.
The ground forces act on the wheel-assembly link (link 2) of the kinematic tree, reduced to a
force F at the axle centre A and a moment tau about A.

What the tyre needs about the gear is the orientation R of the wheel assembly (columns: x_s
forward, u_a along the axle to the left wheel, u_psi along the strut), its angular velocity
omega and the velocity v_A of the axle centre. From these, in the global frame (Z up):

* heading: u_lambda = (u_a,X, u_a,Y, 0) / |.| (horizontal, along the axle) and
  u_f = (u_a,Y, -u_a,X, 0) / |.| (horizontal, forward in the wheel plane);
* contact points: the lowest point of each wheel disc, P_LC,RC = W_L,R + r u_r with
  u_r = -(e_Z - u_a,Z u_a) / |.|; contact centre P_C = A + r u_r; contact-front points
  P_LCF,RCF = P_LC,RC + h/2 u_f, moving as points of the wheel assembly, so their mean
  velocity is v_A + omega x (r u_r + h/2 u_f);
* tyre ODE (2.4): lambda' = -V/L lambda - V u_lambda,X - (V_LCF + V_RCF)/2 . u_lambda;
* lateral force F_lambda = u_lambda F_klambda(lambda) at P_C (2.5);
* vertical reactions F_L,R = (Fz/2 -+ a eps k_t) e_Z at P_LC, P_RC, eps = asin(u_a,Z);
* aligning moment M_alpha = (M_kalpha(lambda) + c_lambda psi' u_psi,Z / V) e_Z (2.6 and
  section 2.3), with psi' = psi_s' - beta' sin p the rate of the reduced coordinate psi, as
  the paper's psi'. (The wheel assembly's rate about the strut, omega . u_psi, differs from it
  by beta' (u_beta . u_psi + sin p) = O(delta) beta'; using it moved the Fig. 9b torus point of
  the delta-shimmy branch by 1.1e-4 against a Lagrangian reduced model.)

Two coupling paths (``projection``) give the same right-hand side to rounding (tested):

``'exudyn'`` (reference path)
    R, omega and v_A are Exudyn's outputs of a ``MarkerKinematicTreeRigid`` at A, and F, tau
    are a ``LoadForceVector`` and a ``LoadTorqueVector`` with user functions on that marker,
    projected onto the joints by Exudyn;
``'joint'`` (default, twice as fast)
    R is Exudyn's marker output and the joint angles and rates are Exudyn's coordinates;
    omega, v_A and the generalised forces use the tree's velocity Jacobian in closed form:
    hinge axes u_beta (fixed), u_delta = u_psi x u_beta / |.| and u_psi (from R), hinge
    points P_beta (fixed) and P_delta,

        omega = beta' u_beta + delta' u_delta + psi_s' u_psi,
        v_A = beta' u_beta x (A - P_beta) + (delta' u_delta + psi_s' u_psi) x (A - P_delta),
        Q_j = u_j . (tau + (A - o_j) x F)        (virtual power),

    returned by the tree's ``forceUserFunction``. Exudyn's velocity outputs and marker loads
    on a kinematic tree cost about 5 us each per call, more than all of the tyre arithmetic.

Where the aligning moment goes is a modelling choice (``aligning``):

``'torsional'`` (default, the paper's assumption "felt only by the torsional DoF")
    it acts in the torsion joint, as the generalised force -M_alpha . u_psi on psi_s;
``'assembly'``
    the free moment -M_alpha acts on the wheel assembly and is reacted by the ground, so it
    also loads the in-plane and out-of-plane hinges.

Call order: Exudyn's explicit integrators evaluate the ODE1 right-hand side first at each
stage, then the kinematic tree (and loads). So :meth:`TyreLoads.lambda_rate` reads the state
and computes all tyre quantities once per stage; the other callbacks return them.
:meth:`multibody.build.GearModel.rhs` keeps the same order for the linearisation.

The constitutive laws (2.5) and (2.6) are those of :mod:`gear.tire` (Table 1
material laws, shared by both models); they are restated here for scalars with ``math``
because the numpy versions cost more than the rest of a stage (tests check they agree). The
arithmetic itself runs in a numba kernel (:mod:`multibody._kernel`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gear.parameters import Parameters
from gear.freeplay import deadzone_scalar
from gear.tire import MAGIC_B, MAGIC_C

from ._kernel import N_CONST, N_OUT, tyre_kernel

__all__ = [
    "ALIGNING_MODES",
    "PROJECTIONS",
    "TyreLoads",
    "aligning_moment_scalar",
    "lateral_force_scalar",
]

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
    projection : str
        'joint' or 'exudyn' (see module).
    joint_load : list of float
        Extra generalised forces on the five joints [N m] (impulse windows).
    reuse_same_point : bool
        See :meth:`lambda_rate` (set by the time integration only).
    kinematics : tuple or None
        ``(R, q, q_t)``: the wheel assembly's rotation matrix (Exudyn's marker output, 9
        values row-major) and the joint angles and rates that the caller has just written into
        Exudyn's current configuration ('joint' path only). When set, :meth:`evaluate` uses
        them instead of reading them back from Exudyn (three reads of about 2.5 us each);
        :class:`multibody.rhs.ReducedRHS` sets it around its own evaluations. None (default):
        read from Exudyn.
    n_evaluations : int
        Number of tyre evaluations so far.
    """

    def __init__(self, params: Parameters, marker: Any, geometry: Any,
                 aligning: str = "torsional", projection: str = "joint") -> None:
        import exudyn as exu
        ov = exu.OutputVariableType
        self._ovR, self._ovV, self._ovW = ov.RotationMatrix, ov.Velocity, ov.AngularVelocity
        self._cur = exu.ConfigurationType.Current
        self.marker = marker
        self.projection = projection
        self._c = np.zeros(N_CONST)
        self._out = np.zeros(N_OUT)
        self._zero3 = np.zeros(3)
        self._zero5 = np.zeros(5)
        c = self._c
        ub = np.asarray(geometry.u_beta, dtype=float)
        w0 = -np.asarray(geometry.P_beta, dtype=float)  # P_delta - P_beta at rest
        c[13] = float(geometry.axle_centre_local[0])
        c[14] = float(geometry.axle_centre_local[2])
        c[15] = float(ub @ w0)
        c[16:19] = ub
        c[19:22] = w0
        c[22:25] = np.cross(ub, w0)
        c[25], c[26] = MAGIC_B, MAGIC_C
        c[27] = float(geometry.sin_p)
        self.aligning = aligning
        self.V = 1.0
        self.Fz = 0.0
        self.ground = True
        self.joint_load = [0.0] * 5
        self.reuse_same_point = False
        self.kinematics: tuple[Any, Any, Any] | None = None
        self.n_evaluations = 0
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
        # the torsion link's freeplay (gear.freeplay): (d, eps [rad], k_psi), or None
        # for the paper's linear spring (Exudyn's P control alone, as before)
        self._freeplay = ((prm.freeplay_psi_rad, prm.freeplay_smoothing_rad, prm.k_psi)
                          if prm.has_freeplay else None)
        self._c[:10] = (prm.r, 0.5 * prm.h, 1.0 / prm.L, prm.a, prm.k_t, prm.k_lambda,
                        prm.k_alpha * prm.alpha_m / math.pi, math.pi / prm.alpha_m,
                        prm.alpha_m, prm.c_lambda)

    @property
    def V(self) -> float:
        """Forward velocity [m/s]."""
        return float(self._c[10])

    @V.setter
    def V(self, value: float) -> None:
        self._c[10] = value

    @property
    def Fz(self) -> float:
        """Vertical force [N]."""
        return float(self._c[11])

    @Fz.setter
    def Fz(self, value: float) -> None:
        self._c[11] = value

    @property
    def aligning(self) -> str:
        """'torsional' or 'assembly'."""
        return "assembly" if self._c[12] > 0.5 else "torsional"

    @aligning.setter
    def aligning(self, value: str) -> None:
        self._c[12] = 1.0 if value == "assembly" else 0.0

    @property
    def constants(self) -> np.ndarray:
        """The tyre kernel's constant vector (layout in :mod:`multibody._kernel`; the live
        array, updated in place with V, Fz and the parameters; do not write)."""
        return self._c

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
        out = self._out
        if not self.ground:
            out[:] = 0.0
            self._rate = 0.0
            return 0.0
        kin = self.kinematics
        if kin is not None and self.projection == "joint":
            tyre_kernel(kin[0], kin[1], kin[2], self._zero3, self._zero3, False, lam, self._c,
                        out)
            self._rate = rate = float(out[0])
            return rate
        R = mbs.GetMarkerOutput(self.marker, self._ovR)
        if self.projection == "exudyn":
            v = mbs.GetMarkerOutput(self.marker, self._ovV)
            w = mbs.GetMarkerOutput(self.marker, self._ovW)
            sd = mbs.systemData
            tyre_kernel(R, self._zero5, sd.GetODE2Coordinates_t(self._cur, copy=False), v, w,
                        True, lam, self._c, out)
            out[8:11] = 0.0  # Exudyn's marker loads carry the forces on this path
        else:
            sd = mbs.systemData
            q = sd.GetODE2Coordinates(self._cur, copy=False)
            qt = sd.GetODE2Coordinates_t(self._cur, copy=False)
            tyre_kernel(R, q, qt, self._zero3, self._zero3, False, lam, self._c, out)
        self._rate = rate = float(out[0])
        return rate

    def loads(self) -> dict[str, np.ndarray | float]:
        """The last evaluation: force F at the axle centre [N], moment tau about it [N m],
        torsion-joint moment [N m] and hinge forces Q ('joint' path) [N m], global frame."""
        o = self._out
        return {"force": o[1:4].copy(), "torque": o[4:7].copy(), "torsion": float(o[7]),
                "Q": o[8:11].copy(), "lambda_rate": float(o[0])}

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

    def force_uf(self, mbs: Any, t: float, loadVector: Any) -> list[float]:
        """``LoadForceVector`` user function ('exudyn' path): F_lambda + F_L + F_R at A [N]."""
        o = self._out
        return [o[1], o[2], o[3]]

    def torque_uf(self, mbs: Any, t: float, loadVector: Any) -> list[float]:
        """``LoadTorqueVector`` user function ('exudyn' path): moment of the ground forces
        about A [N m]."""
        o = self._out
        return [o[4], o[5], o[6]]

    def joint_forces(self, mbs: Any, t: float, itemNumber: Any, q: Any, q_t: Any
                     ) -> list[float]:
        """``ObjectKinematicTree.forceUserFunction``: the ground loads on the hinges ('joint'
        path), the aligning moment in the torsion joint ('torsional'), :attr:`joint_load`
        [N m] and, with the torsion link's freeplay, the moment k_psi (psi_s - s(psi_s)) that
        turns the joint's linear spring -k_psi psi_s into -k_psi s(psi_s)
        (:mod:`gear.freeplay`; psi_s = q[2], the torsion joint's angle)."""
        jl = self.joint_load
        o = self._out
        fp = self._freeplay
        if fp is None:
            return [jl[0] + o[8], jl[1] + o[9], jl[2] + o[10] + o[7], jl[3], jl[4]]
        # the joint's P control gives -k_psi psi_s; the freeplay law is -k_psi s(psi_s)
        ps = float(q[2])
        s_val, _ = deadzone_scalar(ps, fp[0], fp[1])
        m = fp[2] * (ps - s_val)
        return [jl[0] + o[8], jl[1] + o[9], jl[2] + o[10] + o[7] + m, jl[3], jl[4]]
