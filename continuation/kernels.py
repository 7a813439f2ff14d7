"""Compiled building blocks of the engine that a model's own compiled code may call.

A model that compiles its Newton iteration or its mode tracking with numba calls these from
inside its own ``@numba.njit`` functions; they are the engine's public kernels, re-exported
here so that nothing outside the engine imports its private modules.

* :func:`bordered_solve` - the solve with the Jacobian bordered by the tangent row of a
  pseudo-arclength step, (n + 1) x (n + 1), by LU with partial pivoting.
* :func:`chord_rhs`, :func:`chord_update` - the right-hand side and the update of one
  chord/Newton step of the pseudo-arclength corrector.
* :func:`eig_work`, :func:`eigenpairs` - LAPACK's dgeev (the routine of ``numpy.linalg.eig``)
  on work arrays the caller keeps: eigenvalues and unit-norm eigenvectors.
* :func:`solve_work`, :func:`solve` - LAPACK's dgesv (``numpy.linalg.solve``) on kept work
  arrays.

Each is documented in full where it is defined.
"""

from ._equilibrium_kernels import bordered_solve
from ._lapack import eig_work, eigenpairs, solve, solve_work
from ._newton_kernels import chord_rhs, chord_update

__all__ = ["bordered_solve", "chord_rhs", "chord_update", "eig_work", "eigenpairs", "solve",
           "solve_work"]
