"""Numerical continuation for smooth ODEs x' = f(x, p) (the tools the paper used AUTO-07p for).

* :mod:`.problem` - the ODE interface; :class:`MLGProblem` is the landing gear.
* :mod:`.palc` - pseudo-arclength driver with step control and event location.
* :mod:`.equilibria` - equilibria, folds, branch points, Hopf points and l1.
"""

from .equilibria import (EquilibriumBranch, HopfPoint, SpecialPoint, continue_equilibria,
                         first_lyapunov_coefficient, locate_hopf, solve_equilibrium)
from .palc import ContinuationSettings
from .problem import FunctionProblem, ODEProblem

__all__ = ["ODEProblem", "FunctionProblem", "ContinuationSettings",
           "EquilibriumBranch", "HopfPoint", "SpecialPoint", "continue_equilibria",
           "locate_hopf", "first_lyapunov_coefficient", "solve_equilibrium"]
