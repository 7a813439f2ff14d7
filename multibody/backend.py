"""The command-line back-end of the multibody model (``--model multibody``).

:class:`MultibodyBackend` offers the same calls as ``mlg_shimmy.backends.ReducedBackend``:
``linear`` (straight rolling and eigenvalues, JSON with the reduced model's keys),
``simulate`` (a :class:`reduced_model.SimulationResult`) and ``hopf`` (Hopf points in V).
Built Exudyn systems are cached per geometry (:data:`multibody.build.GEOMETRIC_FIELDS`), so a
sweep over V and Fz, or over stiffness, damping and tyre constants, reuses one system.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from reduced_model.errors import ParameterError
from reduced_model.parameters import V_MIN_DEFAULT, Parameters, validate_operating_point
from reduced_model.timeseries import Impulse, SimulationResult

from .build import GearModel, geometry_key
from .linear import MultibodyLinearAnalysis, hopf_points, linear_analysis
from .masses import MASS_CONFIGURATIONS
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

    def hopf(self, params: Parameters, Fz: float, v_min: float = V_MIN_DEFAULT,
             v_max: float = 350.0, progress: bool = False, n_grid: int = 60) -> list[dict]:
        """Hopf points of straight rolling in V at fixed Fz [N] over [v_min, v_max] [m/s], as
        dicts with keys v [m/s], freq_hz, lyapunov (None: not computed for the multibody
        model), dominant_dof and direction ('loss' or 'gain' of stability with increasing
        V). ``progress`` shows a bar over the V grid."""
        return [h.to_dict() for h in hopf_points(self.model(params), Fz, v_min=v_min,
                                                  v_max=v_max, n_grid=n_grid,
                                                  progress=progress)]
