"""The model protocol: what every study of the gear (:mod:`analyses`) needs of a model.

A model is a model form - the reduced 7-state ODE (:class:`reduced_model.ReducedModel`), the
multibody gear (:class:`multibody.MultibodyModel`) or a variant of either - that, for given
:class:`~gear.parameters.Parameters`, gives

* :meth:`Model.problem` - the gear as a problem of the continuation engine, with parameters
  ``("V", "Fz", ...)`` first (V [m/s], Fz [N]), ``with_values``, ``parameters_at`` and
  ``straight_rolling`` (:class:`GearProblem`);
* :meth:`Model.straight_rolling` - the straight-rolling equilibrium at (V, Fz);
* :meth:`Model.linear` - straight rolling and its eigenvalues at (V, Fz), an object with
  ``eigenvalues``, ``modes``, ``stable`` and ``to_dict()``;
* :meth:`Model.simulate` - a time simulation, a ``reduced_model.SimulationResult``;
* :meth:`Model.probe` - the time simulation of the isola search (how long, how fine: the
  model's own choice, :attr:`Model.isola_t_end`, :attr:`Model.isola_max_t_end` [s]).

The parameters are passed to each call, not held: one model object serves a sweep over mu,
the damping or the load, and caches what it built (the multibody model its Exudyn systems).
The protocol is structural: a model does not import this module. See docs/architecture.md.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .parameters import Parameters

__all__ = ["GearProblem", "Model"]


@runtime_checkable
class GearProblem(Protocol):
    """The continuation problem of a model (an engine ``ODEProblem``) with what the gear's
    studies need beyond it.

    Attributes
    ----------
    params : Parameters
        The base parameter set.
    param_names : tuple of str
        Starting with ``("V", "Fz")``.
    """

    params: Parameters
    param_names: tuple[str, ...]

    def with_values(self, **values: float) -> np.ndarray:
        """The default parameter vector with some entries replaced by name."""

    def parameters_at(self, p: np.ndarray) -> Parameters:
        """The :class:`Parameters` of a parameter vector."""

    def straight_rolling(self, p: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
        """The straight-rolling equilibrium (n,) at the parameter vector p."""


@runtime_checkable
class Model(Protocol):
    """A model of the gear (see the module docstring).

    Attributes
    ----------
    name : str
        ``'reduced'``, ``'multibody'``, ... (the CLI's ``--model``).
    isola_t_end, isola_max_t_end : float
        Duration [s] of each isola-search simulation, and the longest it is continued to when
        it has not settled.
    """

    name: str
    isola_t_end: float
    isola_max_t_end: float

    def describe(self) -> str:
        """One line naming the model and its configuration (for notes and reports)."""

    def problem(self, params: Parameters) -> GearProblem:
        """The continuation problem at ``params`` (parameters V, Fz, then the model's)."""

    def straight_rolling(self, params: Parameters, V: float, Fz: float) -> np.ndarray:
        """The straight-rolling state (7,) at (V [m/s], Fz [N])."""

    def linear(self, params: Parameters, V: float, Fz: float) -> Any:
        """Straight rolling and its eigenvalues at (V [m/s], Fz [N])."""

    def simulate(self, params: Parameters, V: float, Fz: float, t_end: float,
                 init: Mapping[str, float] | None = None, impulses: Sequence[Any] = (),
                 progress: bool = False) -> Any:
        """A time simulation of ``t_end`` [s] from straight rolling plus ``init``."""

    def probe(self, params: Parameters, V: float, Fz: float, duration: float, *,
              init: Mapping[str, float] | None = None, x0: np.ndarray | None = None) -> Any:
        """The isola search's simulation of ``duration`` [s] from straight rolling plus
        ``init``, or from the state ``x0`` (continuing a run that has not settled)."""
