"""Assembly of the Exudyn model of the gear and evaluation of its right-hand side.

Bodies and joints (one ``ObjectKinematicTree`` in minimal coordinates, five links, all
``RevoluteZ`` joints whose local z axes are the hinge axes of :mod:`multibody.geometry`):

====  ===================  ===========  ==============================  ====================
link  body                 parent       joint axis, through             spring / damper
====  ===================  ===========  ==============================  ====================
0     upper strut          ground       u_beta, P_beta (top of strut)   k_beta, c_beta
1     lower strut          0            u_delta, P_delta                k_delta, c_delta
2     wheel assembly       1            u_psi (strut axis), P_delta     k_psi, c_psi (psi_s)
3     left wheel           2            axle, left wheel centre         free bearing
4     right wheel          2            axle, right wheel centre        free bearing
====  ===================  ===========  ==============================  ====================

The springs and dampers are Exudyn's joint P/D control (``jointPControlVector``,
``jointDControlVector``) on the joint angles, so the torsion spring acts on the relative
twist psi_s. The torsion link's freeplay (``Parameters.freeplay_psi``, ``freeplay_smoothing``)
adds k_psi (psi_s - s(psi_s)) to the torsion joint's force user function
(:meth:`multibody.tyre.TyreLoads.joint_forces`), so the spring moment is -k_psi s(psi_s), the
law of :mod:`gear.freeplay`. The tyre deflection lambda is an ``NodeGenericODE1`` coordinate of an
``ObjectGenericODE1`` (:mod:`multibody.tyre`). The full state is

    x = (q_beta, q_delta, q_psi_s, q_wl, q_wr, their rates, lambda)   (11 values).

The reduced model's coordinates follow from the joint coordinates by the kinematics of the
tree: delta and beta are the hinge angles and the wheel twist is psi = psi_s - beta sin p
(:meth:`GearGeometry.to_reduced`).

A :class:`GearModel` is built once per geometry and mass configuration; the operating point
(V, Fz), the spring/damper/tyre constants and the state are changed in place
(:meth:`GearModel.set_parameters`, :meth:`GearModel.set_operating_point`).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from gear.parameters import Parameters, validate_operating_point
from continuation.errors import ParameterError

from .geometry import GearGeometry
from .masses import MASS_CONFIGURATIONS, MassConfiguration, mass_configuration
from .tyre import ALIGNING_MODES, PROJECTIONS, TyreLoads

__all__ = ["GEOMETRIC_FIELDS", "N_FULL", "N_JOINTS", "GearModel", "geometry_key"]

N_JOINTS = 5
N_FULL = 2 * N_JOINTS + 1
IDX_LAMBDA = 2 * N_JOINTS

#: Parameters that change the bodies, axes or mass configuration (the Exudyn system is
#: rebuilt when one of them changes; all others are updated in place).
GEOMETRIC_FIELDS = ("rho", "mu", "e", "phi0", "a", "L_delta", "L_beta", "I_psi", "I_delta",
                    "I_beta")


def geometry_key(params: Parameters) -> tuple[float, ...]:
    """The values of :data:`GEOMETRIC_FIELDS` (cache key of a built model)."""
    return tuple(getattr(params, f) for f in GEOMETRIC_FIELDS)


class GearModel:
    """The Exudyn system of one gear geometry and mass configuration.

    Parameters
    ----------
    params : Parameters
        Table 1 parameters (angles in degrees as in :class:`Parameters`).
    mass : str
        'matched' or 'physical' (:mod:`multibody.masses`).
    gyroscopic : bool
        Wheels rolling at V / r (True) or not spinning (False, as in the paper).
    aligning : str
        'torsional' (paper) or 'assembly' (see :mod:`multibody.tyre`).
    projection : str
        How the ground loads reach the joints: 'joint' (virtual work in the tree's force
        user function, default, faster) or 'exudyn' (Exudyn marker loads); see
        :mod:`multibody.tyre`.

    Raises
    ------
    ParameterError
        For an unknown mass configuration or aligning mode, or an impossible geometry.
    """

    def __init__(self, params: Parameters, mass: str = "matched", gyroscopic: bool = False,
                 aligning: str = "torsional", projection: str = "joint") -> None:
        import exudyn as exu
        import exudyn.itemInterface as ei

        if not isinstance(params, Parameters):
            raise ParameterError(f"params must be a Parameters object, not {type(params)!r}")
        if mass not in MASS_CONFIGURATIONS:
            raise ParameterError(f"mass = {mass!r}: choose one of {MASS_CONFIGURATIONS}")
        if aligning not in ALIGNING_MODES:
            raise ParameterError(f"aligning = {aligning!r}: choose one of {ALIGNING_MODES}")
        if projection not in PROJECTIONS:
            raise ParameterError(f"projection = {projection!r}: choose one of {PROJECTIONS}")
        if not isinstance(gyroscopic, bool):
            raise ParameterError(f"gyroscopic = {gyroscopic!r} must be True or False")
        self._exu = exu
        self.geometry = GearGeometry.from_parameters(params)
        self.mass_name = mass
        self.masses: MassConfiguration = mass_configuration(mass, self.geometry)
        self.gyroscopic = gyroscopic
        self.aligning = aligning
        self.projection = projection
        self.key = geometry_key(params)
        g = self.geometry

        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        self.SC, self.mbs = SC, mbs
        n = N_JOINTS
        self.node = mbs.AddNode(ei.NodeGenericODE2(
            referenceCoordinates=[0.0] * n, initialCoordinates=[0.0] * n,
            initialCoordinates_t=[0.0] * n, numberOfODE2Coordinates=n))
        links = self.masses.links
        self.tree = mbs.AddObject(ei.ObjectKinematicTree(
            nodeNumber=self.node,
            jointTypes=[exu.JointType.RevoluteZ] * n,
            linkParents=[-1, 0, 1, 2, 2],
            jointTransformations=exu.Matrix3DList([np.asarray(T) for T in
                                                   g.joint_transformations()]),
            jointOffsets=exu.Vector3DList([list(map(float, o)) for o in g.joint_offsets()]),
            linkInertiasCOM=exu.Matrix3DList([np.asarray(lk.inertia) for lk in links]),
            linkCOMs=exu.Vector3DList([list(map(float, lk.com)) for lk in links]),
            linkMasses=[lk.mass for lk in links],
            jointPControlVector=[0.0] * n, jointDControlVector=[0.0] * n,
            jointPositionOffsetVector=[0.0] * n, jointVelocityOffsetVector=[0.0] * n,
            visualization={'show': False, 'showLinks': False, 'showJoints': False,
                           'color': [-1.0, -1.0, -1.0, -1.0], 'graphicsDataList': []}))
        self.marker = mbs.AddMarker(ei.MarkerKinematicTreeRigid(
            objectNumber=self.tree, linkNumber=2,
            localPosition=[float(v) for v in g.axle_centre_local]))
        self.marker_upper = mbs.AddMarker(ei.MarkerKinematicTreeRigid(
            objectNumber=self.tree, linkNumber=0, localPosition=[0.0, 0.0, 0.0]))
        self.marker_lower = mbs.AddMarker(ei.MarkerKinematicTreeRigid(
            objectNumber=self.tree, linkNumber=1, localPosition=[0.0, 0.0, 0.0]))
        self.tyre = TyreLoads(params, self.marker, g, aligning, projection)
        mbs.SetObjectParameter(self.tree, "forceUserFunction", self.tyre.joint_forces)
        self.node_lambda = mbs.AddNode(ei.NodeGenericODE1(
            referenceCoordinates=[0.0], initialCoordinates=[0.0], numberOfODE1Coordinates=1))
        self.ode1 = mbs.AddObject(ei.ObjectGenericODE1(
            nodeNumbers=[self.node_lambda], rhsUserFunction=self.tyre.lambda_rate))
        if projection == "exudyn":
            mbs.AddLoad(ei.LoadForceVector(
                markerNumber=self.marker, loadVector=[0.0, 0.0, 0.0], bodyFixed=False,
                loadVectorUserFunction=self.tyre.force_uf))
            mbs.AddLoad(ei.LoadTorqueVector(
                markerNumber=self.marker, loadVector=[0.0, 0.0, 0.0], bodyFixed=False,
                loadVectorUserFunction=self.tyre.torque_uf))
        self.sensor_q = mbs.AddSensor(ei.SensorNode(
            nodeNumber=self.node, outputVariableType=exu.OutputVariableType.Coordinates,
            storeInternal=True, writeToFile=False))
        self.sensor_v = mbs.AddSensor(ei.SensorNode(
            nodeNumber=self.node, outputVariableType=exu.OutputVariableType.Coordinates_t,
            storeInternal=True, writeToFile=False))
        self.sensor_l = mbs.AddSensor(ei.SensorNode(
            nodeNumber=self.node_lambda, outputVariableType=exu.OutputVariableType.Coordinates,
            storeInternal=True, writeToFile=False))
        mbs.Assemble()
        self.params = params
        self.set_parameters(params)
        self._settings = exu.SimulationSettings()
        self._settings.timeIntegration.verboseMode = 0
        self._settings.solution.file.write = False
        self._settings.timeIntegration.solverType = exu.DynamicSolverType.RK44
        self._settings.timeIntegration.explicit.computeEndOfStepAccelerations = False
        self._solver = exu.MainSolverExplicit()
        self._solver.InitializeSolver(mbs, self._settings)

    # ------------------------------------------------------------------ parameters
    def set_parameters(self, params: Parameters) -> None:
        """Update springs, dampers and tyre constants in place.

        Raises
        ------
        ParameterError
            If ``params`` differs from the built model in a field of
            :data:`GEOMETRIC_FIELDS` (build a new model for a new geometry).
        """
        if geometry_key(params) != self.key:
            changed = [f for f, a, b in zip(GEOMETRIC_FIELDS, geometry_key(params), self.key)
                       if a != b]
            raise ParameterError(f"parameters {changed} differ from the built multibody "
                                 "model; build a new GearModel for this geometry")
        self.params = params
        self.tyre.params = params
        P = [params.k_beta, params.k_delta, params.k_psi, 0.0, 0.0]
        D = [params.c_beta, params.c_delta, params.c_psi, 0.0, 0.0]
        self.mbs.SetObjectParameter(self.tree, "jointPControlVector", P)
        self.mbs.SetObjectParameter(self.tree, "jointDControlVector", D)

    def set_operating_point(self, V: float, Fz: float) -> None:
        """Set the forward velocity V [m/s] (> 0) and vertical force Fz [N] (>= 0)."""
        V, Fz = validate_operating_point(V, Fz)
        self.tyre.V = V
        self.tyre.Fz = Fz

    @property
    def V(self) -> float:
        """Forward velocity [m/s]."""
        return self.tyre.V

    @property
    def Fz(self) -> float:
        """Vertical force [N]."""
        return self.tyre.Fz

    def spin_rate(self) -> float:
        """Absolute spin rate of the wheels about the axle [rad/s]: V / r if gyroscopic."""
        return self.tyre.V / self.params.r if self.gyroscopic else 0.0

    # ------------------------------------------------------------------ state access
    def set_state(self, x: np.ndarray) -> None:
        """Write the full state x (11,) into Exudyn's current configuration."""
        sd = self.mbs.systemData
        cur = self._exu.ConfigurationType.Current
        sd.SetODE2Coordinates(x[:N_JOINTS].tolist(), cur)
        sd.SetODE2Coordinates_t(x[N_JOINTS:2 * N_JOINTS].tolist(), cur)
        sd.SetODE1Coordinates([float(x[IDX_LAMBDA])], cur)

    def set_initial_state(self, x: np.ndarray) -> None:
        """Write the full state x (11,) into Exudyn's initial configuration."""
        sd = self.mbs.systemData
        ini = self._exu.ConfigurationType.Initial
        sd.SetODE2Coordinates(x[:N_JOINTS].tolist(), ini)
        sd.SetODE2Coordinates_t(x[N_JOINTS:2 * N_JOINTS].tolist(), ini)
        sd.SetODE1Coordinates([float(x[IDX_LAMBDA])], ini)

    def current_state(self) -> np.ndarray:
        """The full state (11,) of Exudyn's current configuration."""
        sd = self.mbs.systemData
        return np.concatenate([sd.GetODE2Coordinates(), sd.GetODE2Coordinates_t(),
                               sd.GetODE1Coordinates()])

    def rhs(self, x: np.ndarray) -> np.ndarray:
        """dx/dt of the assembled Exudyn system at the full state x (11,).

        The ODE1 right-hand side is evaluated first (it computes the tyre loads, as at every
        stage of Exudyn's explicit integrators), then the mass matrix M(q) and the ODE2
        right-hand side f(q, q') (joint springs, dampers, loads, gyroscopic and Coriolis
        terms); the accelerations solve M q'' = f.
        """
        self.set_state(x)
        s = self._solver
        s.ComputeODE1RHS(self.mbs)
        lam_rate = float(s.GetSystemResidual()[N_JOINTS])
        s.ComputeODE2RHS(self.mbs)
        f = np.array(s.GetSystemResidual()[:N_JOINTS])
        s.ComputeMassMatrix(self.mbs)
        M = np.array(s.GetSystemMassMatrix())
        acc = np.linalg.solve(M, f)
        out = np.empty(N_FULL)
        out[:N_JOINTS] = x[N_JOINTS:2 * N_JOINTS]
        out[N_JOINTS:2 * N_JOINTS] = acc
        out[IDX_LAMBDA] = lam_rate
        return out

    def mass_matrix(self, x: np.ndarray) -> np.ndarray:
        """Exudyn's joint-space mass matrix M(q) (5, 5) at the full state x [kg m^2]."""
        self.set_state(x)
        self._solver.ComputeMassMatrix(self.mbs)
        return np.array(self._solver.GetSystemMassMatrix())

    def kinetic_energy(self, x: np.ndarray) -> float:
        """Kinetic energy q'^T M(q) q' / 2 [J]."""
        v = x[N_JOINTS:2 * N_JOINTS]
        return 0.5 * float(v @ self.mass_matrix(x) @ v)

    def potential_energy(self, x: np.ndarray) -> float:
        """Energy stored in the three joint springs [J] (the torsion spring's with the
        freeplay law, k_psi times the integral of s, where the gear has freeplay)."""
        p = self.params
        q = x[:3]
        if p.has_freeplay:
            from gear.freeplay import deadzone_energy
            e_psi = p.k_psi * float(deadzone_energy(q[2], p.freeplay_psi_rad,
                                                    p.freeplay_smoothing_rad))
            return 0.5 * (p.k_beta * q[0] ** 2 + p.k_delta * q[1] ** 2) + e_psi
        return 0.5 * (p.k_beta * q[0] ** 2 + p.k_delta * q[1] ** 2 + p.k_psi * q[2] ** 2)

    def axle_kinematics(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Exudyn's position, velocity, rotation matrix and angular velocity of the wheel
        assembly at the axle centre for the full state x (global frame)."""
        self.set_state(x)
        ov = self._exu.OutputVariableType
        mk = self.marker
        out = {"position": np.array(self.mbs.GetMarkerOutput(mk, ov.Position)),
               "velocity": np.array(self.mbs.GetMarkerOutput(mk, ov.Velocity)),
               "rotation": np.array(self.mbs.GetMarkerOutput(mk, ov.RotationMatrix)
                                    ).reshape(3, 3),
               "angular_velocity": np.array(self.mbs.GetMarkerOutput(mk, ov.AngularVelocity))}
        return out

    def assembly_rate_along_axle(self, x: np.ndarray) -> float:
        """omega_assembly . u_a [rad/s]: how fast the wheel assembly turns about the axle."""
        k = self.axle_kinematics(x)
        return float(k["angular_velocity"] @ k["rotation"][:, 1])

    # ------------------------------------------------------------------ coordinates
    def full_state(self, y: np.ndarray) -> np.ndarray:
        """Full state (11,) from reduced coordinates y = (psi, delta, beta, rates, lambda).

        The wheel spin angles are 0 and the relative spin rates are chosen so that each wheel
        turns at :meth:`spin_rate` about its axle in absolute terms (the wheel-assembly rate
        about the axle is subtracted).
        """
        y = np.asarray(y, dtype=float)
        if y.shape != (7,) or not np.all(np.isfinite(y)):
            raise ParameterError("a reduced state must be 7 finite numbers (psi, delta, beta "
                                 "[rad], their rates [rad/s], lambda [m])")
        B = self.geometry.from_reduced()
        x = np.zeros(N_FULL)
        x[:3] = B @ y[:3]
        x[N_JOINTS:N_JOINTS + 3] = B @ y[3:6]
        x[IDX_LAMBDA] = y[6]
        w = self.assembly_rate_along_axle(x)
        x[N_JOINTS + 3] = x[N_JOINTS + 4] = self.spin_rate() - w
        return x

    def reduced_state(self, x: np.ndarray) -> np.ndarray:
        """Reduced coordinates (psi, delta, beta, psi', delta', beta', lambda) of full states
        x (..., 11)."""
        x = np.asarray(x, dtype=float)
        C = self.geometry.to_reduced()
        out = np.empty(x.shape[:-1] + (7,))
        out[..., :3] = x[..., :3] @ C.T
        out[..., 3:6] = x[..., N_JOINTS:N_JOINTS + 3] @ C.T
        out[..., 6] = x[..., IDX_LAMBDA]
        return out

    def parameter_summary(self) -> dict[str, Any]:
        """Build options and the non-geometric parameters currently set."""
        return {"mass": self.mass_name, "gyroscopic": self.gyroscopic,
                "aligning": self.aligning, "projection": self.projection, "V": self.V, "Fz": self.Fz,
                **{f.name: getattr(self.params, f.name) for f in fields(self.params)}}
