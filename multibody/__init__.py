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
bifurcation- Hopf points, periodic-orbit branches and Hopf curves through the engine
simulate   - time simulation returning reduced_model.SimulationResult
backend    - MultibodyBackend for the command line

See docs/multibody.md.
"""

from .backend import MultibodyBackend
from .bifurcation import bifurcation_diagram, hopf_curves, hopf_points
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
                     "MultibodyEquilibrium",
                     "MultibodyLinearAnalysis",
                     "MultibodyProblem",
                     "bifurcation_diagram",
                     "hopf_curves",
                     "hopf_points",
                     "linear_analysis",
                     "mass_configuration",
                     "simulate",
                     "straight_rolling",
]
