"""The command-line back-end of the multibody model (``--model multibody``).

:class:`MultibodyBackend` offers the same calls as ``mlg_shimmy.backends.ReducedBackend``:
``linear`` (straight rolling and eigenvalues, JSON with the reduced model's keys),
``simulate`` (a :class:`reduced_model.SimulationResult`), ``hopf`` (Hopf points in V, as the
engine's :class:`~reduced_model.continuation.HopfPoint`), ``branch`` (all periodic-orbit
branches in V, a :class:`reduced_model.bifurcation.BifurcationDiagram`) and ``hopf_curves``
(Hopf curves in (V, Fz)). Built Exudyn systems are cached per geometry
(:data:`multibody.build.GEOMETRIC_FIELDS`), so a sweep over V and Fz, or over stiffness,
damping and tyre constants, reuses one system; :meth:`MultibodyBackend.problem` shares that
cache with the continuation problem.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from reduced_model.bifurcation import BifurcationDiagram
from reduced_model.continuation import HopfCurve, HopfPoint, Window
from reduced_model.errors import ParameterError
from reduced_model.parameters import V_MIN_DEFAULT, Parameters, validate_operating_point
from reduced_model.timeseries import Impulse, SimulationResult

from .build import GearModel, geometry_key
from .linear import MultibodyLinearAnalysis, linear_analysis
from .masses import MASS_CONFIGURATIONS
from .problem import MultibodyProblem
from .simulate import simulate

__all__ = ["MultibodyBackend"]


class MultibodyBackend:
    """Exudyn rigid-body model of the gear, for the CLI and for comparisons.

    Parameters
    ----------
    mass : str
        'matched' (inertias of Table 1) or 'physical' (component masses).
    gyroscopic : bool
        Wheels spinning at V / r (True) or not (False, the paper's assumption).
    aligning : str
        Where the tyre's aligning moment acts: 'torsional' (paper) or 'assembly'.
    """

    name = "multibody"

    def __init__(self, mass: str = "matched", gyroscopic: bool = False,
                 aligning: str = "torsional") -> None:
        if mass not in MASS_CONFIGURATIONS:
            raise ParameterError(f"mass = {mass!r}: choose one of {MASS_CONFIGURATIONS}")
        if not isinstance(gyroscopic, bool):
            raise ParameterError(f"gyroscopic = {gyroscopic!r} must be True or False")
        self.mass = mass
        self.gyroscopic = gyroscopic
        self.aligning = aligning
        self._models: dict[tuple[float, ...], GearModel] = {}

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
                                aligning=self.aligning, models=self._models)

    def hopf(self, params: Parameters, Fz: float, v_min: float = V_MIN_DEFAULT,
             v_max: float = 350.0, progress: bool = False) -> list[HopfPoint]:
        """Hopf points of straight rolling in V at fixed Fz [N] over [v_min, v_max] [m/s]:
        the engine's :class:`~reduced_model.continuation.HopfPoint` (V in ``param``,
        ``freq_hz``, ``lyapunov``, ``dominant_dof``, ``mode_family``), in order of V."""
        from .bifurcation import hopf_points

        return list(hopf_points(self.problem(params), Fz, v_min, v_max,
                                progress=progress).hopf)

    def branch(self, params: Parameters, Fz: float, v_min: float = V_MIN_DEFAULT,
               v_max: float = 350.0, *, ntst: int = 40, ncol: int = 4, isolas: bool = True,
               progress: bool = False) -> BifurcationDiagram:
        """All periodic-orbit branches in V at Fz [N] (from every Hopf point and, with
        ``isolas``, from orbits found by multibody simulation)."""
        from .bifurcation import bifurcation_diagram

        return bifurcation_diagram(self.problem(params), Fz, v_min, v_max, ntst=ntst,
                                   ncol=ncol, isolas=isolas, progress=progress)

    def hopf_curves(self, params: Parameters, window: Window, fz_seeds: Sequence[float],
                    progress: bool = False) -> tuple[HopfCurve, ...]:
        """The Hopf curves in (V, Fz) inside ``window`` through the Hopf points of the slices
        Fz in ``fz_seeds`` [N]."""
        from .bifurcation import hopf_curves, hopf_points

        prob = self.problem(params)
        seeds = [h for fz in fz_seeds for h in hopf_points(prob, fz, window.a_min,
                                                           window.a_max).hopf]
        return hopf_curves(prob, seeds, window, progress=progress)
