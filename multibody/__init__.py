"""Exudyn rigid-body model of the dual-wheel main landing gear (independent of the reduced
model's equations).

Modules
-------
geometry   - joint axes, points and link frames from Table 1 (mu, rho, rake)
masses     - the 'matched' and 'physical' mass configurations
tyre       - the von Schlippe tyre: ODE1 state and ground loads as Exudyn user functions
build      - the Exudyn system (kinematic tree + ODE1 node), state maps, right-hand side
rhs        - the assembled system's right-hand side and Jacobian in reduced coordinates
linear     - straight rolling, linearisation, eigenvalues
problem    - MultibodyProblem: the gear as a problem of the continuation engine
simulate   - time simulation returning gear.timeseries.SimulationResult
backend    - MultibodyModel, the model protocol (gear.model.Model) for the studies of
             analyses/, the CLI and the comparison

See docs/multibody.md.
"""

# first: the kernels' disk cache keyed on the sources they share (continuation.kernel_cache)
from continuation.kernel_cache import share_compiled_code

share_compiled_code(__path__[0], depends_on=("gear",))

from .backend import MultibodyBackend, MultibodyModel
from .build import GearModel
from .geometry import GearGeometry
from .linear import (
                     MultibodyEquilibrium,
                     MultibodyLinearAnalysis,
                     linear_analysis,
                     straight_rolling,
)
from .masses import MassConfiguration, mass_configuration
from .problem import MultibodyProblem
from .simulate import simulate

__all__ = [
                     "GearGeometry",
                     "GearModel",
                     "MassConfiguration",
                     "MultibodyBackend",
                     "MultibodyModel",
                     "MultibodyEquilibrium",
                     "MultibodyLinearAnalysis",
                     "MultibodyProblem",
                     "linear_analysis",
                     "mass_configuration",
                     "simulate",
                     "straight_rolling",
]
