"""Numerical continuation for smooth ODEs x' = f(x, p): the tools the paper used AUTO-07p for.

One verb, applied again to its own results (see :mod:`.verb` and docs/engine.md)::

    eq   = continuation(problem, x0, p, "a")            # equilibria, with H / LP / BP points
    cyc  = continuation(eq.point("H", 1))               # cycles born at the first Hopf point
    hc   = continuation(eq.point("H", 1), ("a", "b"))   # the Hopf curve
    fc   = continuation(eq.point("LP", 1), ("a", "b"))  # the fold curve
    hc2  = continuation(fc.point("BT", 1), ("a", "b"), curve="hopf")  # Hopf curve from BT
    lpc  = continuation(cyc.point("LPC", 1), ("a", "b"))  # the fold-of-cycles curve
    isl  = continuation(lpc.point_where("b", b0, near=a0))  # the branch in a through its fold
    dbl  = continuation(cyc.point("PD", 1))             # the period-doubled branch

Modules: :mod:`.problem` (the ODE interface and its hooks), :mod:`.settings` (one settings
type, the run status), :mod:`.points` (typed special points), :mod:`.branch` (reversal,
joining, export), :mod:`.palc` (pseudo-arclength driver), :mod:`.equilibria`,
:mod:`.collocation` and :mod:`.cycles` (periodic orbits, Floquet multipliers),
:mod:`.codim2` (Hopf curves), :mod:`.fold_curves` (fold curves of equilibria),
:mod:`.cycle_curves` (LPC, TR and PD curves), :mod:`.verb`; :mod:`.registry` (rebinding a loaded
result to its problem), :mod:`.progress`, :mod:`.kernels` (compiled building blocks for models), :mod:`.kernel_cache`
(numba's disk cache stamped with every source a package's kernels share).

The package imports nothing outside itself but numpy, scipy, numba and tqdm.
"""

# first: the compiled kernels' disk cache keyed on every source they share (a kernel calling
# a changed kernel of another file compiles again; see kernel_cache)
from . import kernel_cache  # noqa: F401  (registers the engine)
from .branch import concatenate
from .codim2 import HopfCurve
from .cycle_curves import CycleCurve, floquet_eigenfunction, locate_cycle_point
from .cycles import (CycleBranch, OrbitGuess, branch_tangent, correct_orbit,
                     orbit_guess_from_samples)
from .fold_curves import FoldCurve
from .equilibria import (EquilibriumBranch, first_lyapunov_coefficient, locate_hopf,
                         solve_equilibrium)
from .errors import ConvergenceError, OtherModeError, ParameterError
from .points import Codim2Point, CyclePoint, EquilibriumPoint, HopfPoint, SpecialPoint
from .problem import FunctionProblem, ODEProblem
from .registry import register_problem
from .settings import (KIND_DEFAULTS, STATUS_SEVERITY, ContinuationSettings, Status, Window,
                       worst_status)
from .verb import continuation, switching_direction

__all__ = [
    "continuation", "ODEProblem", "FunctionProblem", "ContinuationSettings", "KIND_DEFAULTS",
    "Status", "STATUS_SEVERITY", "worst_status", "Window", "OrbitGuess",
    "orbit_guess_from_samples", "correct_orbit", "EquilibriumBranch",
    "CycleBranch", "HopfCurve", "FoldCurve", "CycleCurve", "SpecialPoint", "EquilibriumPoint",
    "HopfPoint",
    "CyclePoint", "Codim2Point", "concatenate", "switching_direction",
    "floquet_eigenfunction", "first_lyapunov_coefficient", "solve_equilibrium",
    "ConvergenceError", "ParameterError", "OtherModeError", "register_problem", "locate_hopf",
    "locate_cycle_point", "branch_tangent",
]
