"""Linear stability of straight rolling: eigenvalues, frequencies and mode participation.

Each eigenvalue s of the Jacobian at the equilibrium is reported with its growth rate Re s
[1/s], frequency |Im s| / (2 pi) [Hz], damping ratio -Re s / |s|, and the participation of
psi, delta, beta and the tyre deflection lambda in its eigenvector v
(:func:`gear.dof.modal_participation`):

* an oscillatory mode: the energy share, (k_i + I_i |s|^2) |v_i|^2 for the oscillators and
  k_y |v_lambda|^2 for the tyre's lateral spring k_y = 7 k_lambda Fz / L, i.e. the fraction of
  (peak potential plus peak kinetic) energy of the mode carried by each;
* a real mode: the share of squared amplitude in slip-angle units, |v_i|^2 for the angles and
  |v_lambda / L|^2 for the tyre.

``dominant_dof`` is always the argmax of ``participation``: 'psi', 'delta' or 'beta' as the
paper names its modes, or 'lambda' (the tyre relaxation mode, a real eigenvalue near -V / L).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._modefollow import NO_CONVERGENCE, OK, SINGULAR, follow_to_zero_load
from gear.dof import DOFS, dominant_dof, modal_participation
from .equations import N_STATE, MLGSystem
from .equilibrium import (NEWTON_MAX_ITER, NEWTON_TOL, Equilibrium, not_converged_error,
                          singular_jacobian_error, straight_rolling)
from .errors import ConvergenceError
from .io import Saved
from gear.modal import (ModalAnalysisMixin, Mode, families_unknown, follow_modes_to_zero_load,
                        modes_of_jacobian)
from gear.parameters import Parameters, current_envelope

__all__ = ["Mode", "LinearAnalysis", "ModalAnalysisMixin", "linear_analysis",
           "modal_participation", "mode_families", "follow_modes_to_zero_load", "DOFS"]

@dataclass(frozen=True)
class LinearAnalysis(ModalAnalysisMixin, Saved):
    """Eigen-analysis of straight rolling at one operating point.

    Attributes
    ----------
    equilibrium : Equilibrium
        The straight-rolling state.
    modes : tuple of Mode
        Sorted by decreasing growth rate (conjugate pairs adjacent, Im >= 0 first).
    jacobian : ndarray (7, 7)
        df/dx at the equilibrium.
    """

    _saved_as = "json"

    equilibrium: Equilibrium
    modes: tuple[Mode, ...]
    jacobian: np.ndarray


def _modes_from_jacobian(J: np.ndarray, params: Parameters, Fz: float) -> tuple[Mode, ...]:
    """The modes of the Jacobian J at the vertical force Fz [N], sorted by decreasing growth
    rate, labelled by :func:`gear.dof.modal_participation`."""
    return modes_of_jacobian(J, params, Fz, fallback=6)


def linear_analysis(system: MLGSystem | Parameters, V: float, Fz: float,
                    x0: np.ndarray | None = None) -> LinearAnalysis:
    """Straight rolling at (V [m/s], Fz [N]) and the eigenvalues of its linearisation."""
    sys_ = system if isinstance(system, MLGSystem) else MLGSystem(system)
    eq = straight_rolling(sys_, V, Fz, x0)
    J = sys_.jacobian(eq.x, V, Fz)
    return LinearAnalysis(equilibrium=eq, modes=_modes_from_jacobian(J, sys_.params, Fz),
                          jacobian=J)


def mode_families(system: MLGSystem | Parameters, V: float, Fz: float,
                  eigenvalues: np.ndarray, n_steps: int = 60) -> list[str]:
    """The uncoupled DoF each eigenvalue descends from.

    The modes at (V, Fz) are followed by continuity along Fz -> 0 at fixed V, matching every
    step by eigenvector overlap (so that modes whose frequencies cross are not swapped) with
    the eigenvalue distance as a tie-breaker; at Fz = 0 the tyre forces vanish and the modes
    are nearly the uncoupled psi, delta and beta oscillators (and the tyre relaxation mode),
    whose dominant DoF names the family. This is the mode identity the paper colours its Hopf
    curves by (the frequency of the bifurcating orbit near the linear frequency of a DoF); it
    can differ from the energy-dominant DoF of a strongly mixed mode.

    The algorithm is :func:`follow_modes_to_zero_load` with this model's linearisation, run
    in one compiled call (:mod:`reduced_model._modefollow`); arguments it does not cover (more
    than 7 or non-finite eigenvalues, an operating envelope with Fz_min > 0, a failed
    eigen-decomposition) take the generic path, which gives the same labels.

    Parameters
    ----------
    system : MLGSystem or Parameters
        The model.
    V : float
        Forward velocity [m/s], fixed while the load is taken off.
    Fz, eigenvalues, n_steps
        As :func:`follow_modes_to_zero_load`: the load of the modes [N], the eigenvalues to
        name [1/s] and the number of steps to Fz = 0.

    Returns
    -------
    list of str
        'psi', 'delta', 'beta' or 'lambda' for every entry of ``eigenvalues``.

    Raises
    ------
    ConvergenceError
        If straight rolling is lost on the way to Fz = 0 (at a high load the branch of
        straight rolling in Fz can fold, e.g. mu = 24 deg, V = 40 m/s near Fz = 2.2e6 N): the
        families are then unknown, and the message says so and names the load where it was
        lost.
    """
    sys_ = system if isinstance(system, MLGSystem) else MLGSystem(system)
    target = np.asarray(eigenvalues, dtype=complex)
    if not _compiled_path_applies(target, n_steps):
        return _mode_families_reference(sys_, V, Fz, eigenvalues, n_steps)
    try:
        followed = _follow_compiled(sys_, V, Fz, target, n_steps)
    except ConvergenceError as exc:
        raise families_unknown(exc, V, Fz, n_steps) from None
    if followed is None:
        return _mode_families_reference(sys_, V, Fz, eigenvalues, n_steps)
    return followed[0]


def _follow_compiled(sys_: MLGSystem, V: float, Fz: float, target: np.ndarray, n_steps: int
                     ) -> tuple[list[str], np.ndarray] | None:
    """The families of ``target`` and their followed eigenvalues at Fz = 0 [1/s] by
    :func:`reduced_model._modefollow.follow_to_zero_load`; None if an eigen-decomposition
    failed there (the generic path then raises NumPy's error).

    Raises
    ------
    ConvergenceError
        If Newton's method for straight rolling fails at a load (as ``straight_rolling``).
    """
    fz0 = float(Fz)
    k = sys_.k(V, fz0)
    loads = np.concatenate(([fz0], np.linspace(Fz, 0.0, n_steps + 1)[1:]))
    status, index, residual, vals, vecs = follow_to_zero_load(
        k, loads, target, NEWTON_TOL, NEWTON_MAX_ITER)
    if status == SINGULAR:
        raise singular_jacobian_error(V, float(loads[index]))
    if status == NO_CONVERGENCE:
        raise not_converged_error(V, float(loads[index]), NEWTON_MAX_ITER, residual)
    if status != OK:
        return None
    params = sys_.params
    fz_last = float(loads[-1])                     # 0: the end of the path
    families = [dominant_dof(modal_participation(complex(s), v, params, fz_last))
                for s, v in zip(vals, vecs)]
    return families, vals


def _compiled_path_applies(target: np.ndarray, n_steps: int) -> bool:
    """Whether the compiled mode following reproduces the generic path for these arguments:
    at most 7 finite eigenvalues, a valid step count, and every load of the path inside the
    operating envelope (the generic path's error where it is not)."""
    env = current_envelope()
    return (target.ndim == 1 and target.size <= N_STATE and bool(np.all(np.isfinite(target)))
            and isinstance(n_steps, (int, np.integer)) and n_steps >= 0
            and (env is None or env.fz_min <= 0.0))


def _mode_families_reference(sys_: MLGSystem, V: float, Fz: float, eigenvalues: np.ndarray,
                             n_steps: int = 60) -> list[str]:
    """:func:`mode_families` by the generic :func:`follow_modes_to_zero_load` (one Python
    step per load): the reference of the compiled path."""

    def light(fz: float, x0: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # the steps in between need the eigenpairs only, not the labelled modes
        x = straight_rolling(sys_, V, fz, x0).x
        vals, vecs = np.linalg.eig(sys_.jacobian(x, V, fz))
        return x, vals, vecs.T

    try:
        return follow_modes_to_zero_load(lambda fz, x0: linear_analysis(sys_, V, fz, x0=x0), Fz,
                                         eigenvalues, n_steps, eigenpairs=light)
    except ConvergenceError as exc:
        raise families_unknown(exc, V, Fz, n_steps) from None
