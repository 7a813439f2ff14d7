"""The multibody gear behind the model protocol (:class:`gear.model.Model`), for the studies
(:mod:`analyses`), the CLI (``--model multibody``) and the comparison.

:class:`MultibodyModel` gives ``problem`` (:class:`multibody.problem.MultibodyProblem`),
``straight_rolling``, ``linear`` (straight rolling and eigenvalues, JSON with the reduced
model's keys), ``simulate`` (a :class:`gear.timeseries.SimulationResult`) and ``probe`` (the
isola search's RK44 runs). Built Exudyn systems are cached per geometry
(:data:`multibody.build.GEOMETRIC_FIELDS`), so a sweep over V and Fz, or over stiffness,
damping and tyre constants, reuses one system; :meth:`MultibodyModel.problem` shares that
cache with the continuation problem.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from gear.parameters import Parameters, validate_operating_point
from continuation.errors import ParameterError
from gear.timeseries import Impulse, SimulationResult

from .build import GearModel, geometry_key
from .linear import MultibodyLinearAnalysis, linear_analysis
from .probe import probe_tree
from .problem import MultibodyProblem, check_configuration
from .simulate import simulate

__all__ = ["ISOLA_MAX_T_END", "ISOLA_STEP", "ISOLA_T_END", "MultibodyBackend", "MultibodyModel",
           "PROBE_INTEGRATORS"]

#: Duration [s] and RK44 step [s] of each isola-search simulation; a run that has not settled
#: is continued (doubling its time) up to :data:`ISOLA_MAX_T_END` [s] (see
#: :func:`analyses.discovery.probe_settled`), less than the reduced model's 240 s because
#: a multibody second costs about 50 times more.
ISOLA_T_END = 15.0
ISOLA_STEP = 1e-3
ISOLA_MAX_T_END = 60.0
#: The integrators of the isola search's runs (:attr:`MultibodyModel.probe_integrator`).
PROBE_INTEGRATORS = ("tree", "exudyn")


class MultibodyModel:
    """Exudyn rigid-body model of the gear, for the CLI and for comparisons.

    Parameters
    ----------
    mass : str
        'matched' (inertias of Table 1) or 'physical' (component masses).
    gyroscopic : bool
        Wheels spinning at V / r (True) or not (False, the paper's assumption).
    aligning : str
        Where the tyre's aligning moment acts: 'torsional' (paper) or 'assembly'.
    jacobian : str
        How the continuation problems take Jacobians: 'tree' (default) or 'exudyn'
        (:data:`multibody.problem.JACOBIAN_METHODS`).
    probe_integrator : str
        How the isola search's runs (:meth:`probe`) integrate: 'tree' (default; the
        compiled kinematic tree, :mod:`multibody.probe`) or 'exudyn' (Exudyn's RK44, as
        :meth:`simulate`). Both take the same RK44 steps of the same system.
    """

    name = "multibody"
    isola_t_end = ISOLA_T_END
    isola_max_t_end = ISOLA_MAX_T_END

    def __init__(self, mass: str = "matched", gyroscopic: bool = False,
                 aligning: str = "torsional", jacobian: str = "tree",
                 probe_integrator: str = "tree") -> None:
        check_configuration(mass, gyroscopic, jacobian)
        if probe_integrator not in PROBE_INTEGRATORS:
            raise ParameterError(f"probe_integrator = {probe_integrator!r}: choose one of "
                                 f"{PROBE_INTEGRATORS}")
        self.probe_integrator = probe_integrator
        self.mass = mass
        self.gyroscopic = gyroscopic
        self.aligning = aligning
        self.jacobian = jacobian
        self._models: dict[tuple[float, ...], GearModel] = {}

    def __getstate__(self) -> dict:
        """Pickled without the built systems (for a process pool: each worker builds its
        own)."""
        return {**self.__dict__, "_models": {}}

    def model(self, params: Parameters) -> GearModel:
        """The built Exudyn model for this geometry (built on first use, then reused with the
        non-geometric parameters updated)."""
        if not isinstance(params, Parameters):
            raise ParameterError(f"params must be a Parameters object, not {type(params)!r}")
        key = geometry_key(params)
        m = self._models.get(key)
        if m is None:
            m = GearModel(params, mass=self.mass, gyroscopic=self.gyroscopic,
                          aligning=self.aligning)
            self._models[key] = m
        else:
            m.set_parameters(params)
        return m

    def linear(self, params: Parameters, V: float, Fz: float) -> MultibodyLinearAnalysis:
        """Straight rolling at (V [m/s], Fz [N]) and its eigenvalues."""
        V, Fz = validate_operating_point(V, Fz)
        return linear_analysis(self.model(params), V, Fz)

    def simulate(self, params: Parameters, V: float, Fz: float, t_end: float,
                 init: Mapping[str, float] | None = None, impulses: Sequence[Impulse] = (),
                 progress: bool = False, **options: Any) -> SimulationResult:
        """Time simulation from straight rolling plus ``init`` (None: psi + 1 deg)."""
        V, Fz = validate_operating_point(V, Fz)
        return simulate(self.model(params), V, Fz, t_end, init=init, impulses=impulses,
                        progress=progress, **options)

    def problem(self, params: Parameters) -> MultibodyProblem:
        """The continuation problem of this configuration at ``params`` (sharing the built
        systems with :meth:`model`)."""
        if not isinstance(params, Parameters):
            raise ParameterError(f"params must be a Parameters object, not {type(params)!r}")
        return MultibodyProblem(params, mass=self.mass, gyroscopic=self.gyroscopic,
                                aligning=self.aligning, models=self._models,
                                jacobian=self.jacobian)

    def describe(self) -> str:
        return (f"{self.name} model ({self.mass} masses, gyroscopic {self.gyroscopic}, "
                f"aligning moment {self.aligning})")

    def straight_rolling(self, params: Parameters, V: float, Fz: float) -> np.ndarray:
        """The straight-rolling state (7,) in reduced coordinates at (V [m/s], Fz [N])."""
        V, Fz = validate_operating_point(V, Fz)
        prob = self.problem(params)
        return prob.straight_rolling(prob.with_values(V=V, Fz=Fz))

    def probe(self, params: Parameters, V: float, Fz: float, duration: float, *,
              init: Mapping[str, float] | None = None, x0: np.ndarray | None = None
              ) -> SimulationResult:
        """The isola search's run: ``duration`` [s] of RK44 with step :data:`ISOLA_STEP` [s],
        on the compiled kinematic tree (:func:`multibody.probe.probe_tree`, its right-hand
        side checked against Exudyn's on the run) with :attr:`probe_integrator` 'tree'
        (default), else (or where the tree does not apply) through Exudyn."""
        V, Fz = validate_operating_point(V, Fz)
        prob = self.problem(params)
        pv = prob.with_values(V=V, Fz=Fz)
        if self.probe_integrator == "tree":
            run = probe_tree(prob, pv, duration, init=init, x0=x0,
                             sample_rate=1.0 / ISOLA_STEP, step=ISOLA_STEP)
            if run is not None:
                return run
        m = prob.model_at(pv)
        return simulate(m, V, Fz, duration, init=init, x0=x0, sample_rate=1.0 / ISOLA_STEP,
                        step=ISOLA_STEP)


#: The name the README and older scripts use.
MultibodyBackend = MultibodyModel
