"""The reduced 7-state model behind the model protocol (:class:`gear.model.Model`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from gear.parameters import Parameters, validate_operating_point

from .equilibrium import straight_rolling
from .linear import LinearAnalysis, linear_analysis
from .problem import MLGProblem
from gear.timeseries import Impulse, SimulationResult

__all__ = ["ISOLA_MAX_T_END", "ISOLA_SAMPLE_RATE", "ISOLA_T_END", "ReducedModel"]

#: Duration [s] of each isola-search simulation.
ISOLA_T_END = 15.0
#: Largest simulated time of one isola probe [s]: a run that has not settled after
#: ``isola_t_end`` is continued, doubling its time, up to this (see
#: :func:`analyses.discovery.probe_settled`). At mu = 0, Fz = 4e5 N, V = 219.1 m/s a run
#: from psi + 10 deg beats between 13.9 and 15.6 Hz for about 60 s before it settles on the
#: delta-shimmy branch (36.7 mm, 15.58 Hz).
ISOLA_MAX_T_END = 240.0
#: Samples per second [1/s] of the isola search's simulations.
ISOLA_SAMPLE_RATE = 2000.0


class ReducedModel:
    """The paper's 7-state ODE model (equations (2.1)-(2.9), or their Lagrangian variant
    with ``Parameters(equations='lagrangian')``)."""

    name = "reduced"
    isola_t_end = ISOLA_T_END
    isola_max_t_end = ISOLA_MAX_T_END

    def describe(self) -> str:
        return "reduced model"

    def problem(self, params: Parameters) -> MLGProblem:
        """The continuation problem ``MLGProblem(params)`` (parameters V, Fz, Table 1)."""
        return MLGProblem(params)

    def straight_rolling(self, params: Parameters, V: float, Fz: float) -> np.ndarray:
        """The straight-rolling state (7,) at (V [m/s], Fz [N])."""
        return straight_rolling(params, V, Fz).x

    def linear(self, params: Parameters, V: float, Fz: float) -> LinearAnalysis:
        """Straight rolling at (V [m/s], Fz [N]) and its eigenvalues."""
        return linear_analysis(params, V, Fz)

    def simulate(self, params: Parameters, V: float, Fz: float, t_end: float,
                 init: Mapping[str, float] | None = None, impulses: Sequence[Impulse] = (),
                 progress: bool = False, **options) -> SimulationResult:
        """Time simulation of ``t_end`` [s] (:func:`reduced_model.simulate`)."""
        from .simulate import simulate      # looked up at each call (tests replace it)

        return simulate(params, V, Fz, t_end, init=init, impulses=impulses, progress=progress,
                        **options)

    def probe(self, params: Parameters, V: float, Fz: float, duration: float, *,
              init: Mapping[str, float] | None = None, x0: np.ndarray | None = None
              ) -> SimulationResult:
        """The isola search's run: ``duration`` [s], :data:`ISOLA_SAMPLE_RATE` samples/s."""
        from .simulate import simulate      # looked up at each call (tests replace it)

        V, Fz = validate_operating_point(V, Fz)
        return simulate(params, V, Fz, duration, init=init, x0=x0,
                        sample_rate=ISOLA_SAMPLE_RATE)
