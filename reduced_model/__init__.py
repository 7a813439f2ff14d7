"""The reduced 7-state model of a dual-wheel main landing gear (Howcroft et al. 2013).

State x = (psi, delta, beta, psi', delta', beta', lambda): torsion, in-plane and out-of-plane
angles [rad], their rates [rad/s], and the lateral tyre deflection [m]. Continuation
parameters V (forward velocity, m/s) and Fz (vertical force, N).

Public API
----------
Parameters, Geometry                  - Table 1 and the section 2.3 geometry
MLGSystem                             - fast right-hand side and exact Jacobians
straight_rolling, linear_analysis     - equilibrium and its eigenvalues
simulate, Impulse, SimulationResult   - time simulation with perturbations
ReducedModel                          - the model protocol (gear.model.Model) for analyses/
"""

# first: the kernels' disk cache keyed on the sources they share (continuation.kernel_cache)
from continuation.kernel_cache import share_compiled_code

share_compiled_code(__path__[0], depends_on=("gear",))

from gear.geometry import Geometry
from gear.timeseries import Impulse, SimulationResult, SimulationStats, SteadyState, parse_impulse
from gear.parameters import V_MIN_DEFAULT, Parameters, validate_operating_point

from .equations import N_STATE, STATE_NAMES, MLGSystem
from .equilibrium import Equilibrium, straight_rolling
from .errors import ConvergenceError, ModelError, ParameterError
from .linear import LinearAnalysis, Mode, linear_analysis
from .model import ReducedModel
from .simulate import simulate

__all__ = [
    "Parameters", "Geometry", "MLGSystem", "STATE_NAMES", "N_STATE", "Equilibrium",
    "straight_rolling", "LinearAnalysis", "Mode", "linear_analysis", "simulate", "Impulse",
    "SimulationResult", "SimulationStats", "SteadyState", "parse_impulse", "ParameterError",
    "ConvergenceError", "ModelError", "V_MIN_DEFAULT", "validate_operating_point",
    "ReducedModel",
]
