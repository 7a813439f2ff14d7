"""Compiled mode following of the reduced model: the loop of
:func:`reduced_model.linear.mode_families` in one numba call.

:func:`follow_to_zero_load` runs, for every load of a descending sequence Fz_0 > ... > 0 at
fixed V, the steps of :func:`reduced_model.linear.follow_modes_to_zero_load` with the
reduced model's linearisation:

1. straight rolling by Newton's method from the previous equilibrium (the first from x = 0),
   the iteration of :func:`reduced_model.equilibrium.straight_rolling` (same damping, test
   and limits; dgesv as ``numpy.linalg.solve``);
2. the eigenpairs of the Jacobian there (dgeev as ``numpy.linalg.eig``); at the first and the
   last load ordered and normalised as :class:`reduced_model.linear.Mode` has them;
3. the assignment of the followed modes to the new ones: at the first load the targets to
   the nearest eigenvalues, afterwards on eigenvector overlap with the eigenvalue distance as
   tie-breaker (:func:`reduced_model._assignment.solve_assignment`);

and returns the followed eigenpairs at the last load (Fz = 0), whose dominant DoF (the rule
of :class:`reduced_model.linear.Mode`, applied by the caller) names their family. Failures
are returned as status codes, the caller raises.
"""

from __future__ import annotations

import numba
import numpy as np

from ._assignment import solve_assignment
from continuation.kernels import eig_work, eigenpairs, solve_work
from .equations import N_STATE
from .equilibrium import NO_CONVERGENCE, OK, SINGULAR, straight_rolling_newton
from .kernel_layout import IDX_FZ

__all__ = ["follow_to_zero_load", "OK", "SINGULAR", "NO_CONVERGENCE", "EIG_FAILED"]

#: Status codes of :func:`follow_to_zero_load` (the first three those of
#: :func:`reduced_model.equilibrium.straight_rolling_newton`).
EIG_FAILED = 3
#: Weight of the eigenvalue distance against the eigenvector overlap in the matching.
_DIST_WEIGHT = 0.1


# ------------------------------------------------------------------------------ Newton
# ------------------------------------------------------------------------------ modes
@numba.njit(cache=True)
def _before(a: complex, b: complex) -> bool:  # pragma: no cover - compiled
    """Whether eigenvalue a comes before b in the order of LinearAnalysis.modes (decreasing
    real part rounded to 1e-9, then decreasing imaginary part)."""
    ra, rb = -round(a.real, 9), -round(b.real, 9)
    if ra != rb:
        return ra < rb
    return -a.imag < -b.imag


@numba.njit(cache=True)
def _sort_modes(vals: np.ndarray, vecs: np.ndarray) -> None:  # pragma: no cover - compiled
    """Order the eigenpairs (rows of vecs) as LinearAnalysis.modes (a stable sort)."""
    n = vals.shape[0]
    row = np.empty(vecs.shape[1], dtype=vecs.dtype)
    for i in range(1, n):
        s = vals[i]
        row[:] = vecs[i]
        j = i
        while j > 0 and _before(s, vals[j - 1]):
            vals[j] = vals[j - 1]
            vecs[j] = vecs[j - 1]
            j -= 1
        vals[j] = s
        vecs[j] = row


@numba.njit(cache=True)
def _normalise(v: np.ndarray) -> None:  # pragma: no cover - compiled
    """Scale v in place as Mode.eigenvector: its largest angle component (psi, delta, beta;
    lambda if those vanish) real and positive, unit 2-norm."""
    j = 0
    for i in range(1, 3):
        if abs(v[i]) > abs(v[j]):
            j = i
    if not abs(v[j]) > 0.0:
        j = 6
    if abs(v[j]) > 0.0:
        phase = abs(v[j]) / v[j]
        for i in range(v.shape[0]):
            v[i] = v[i] * phase
    sq = 0.0
    for i in range(v.shape[0]):
        sq += v[i].real * v[i].real
    sq_imag = 0.0
    for i in range(v.shape[0]):
        sq_imag += v[i].imag * v[i].imag
    norm = np.sqrt(sq + sq_imag)
    for i in range(v.shape[0]):
        v[i] = v[i] / norm


@numba.njit(cache=True)
def _linearise(x: np.ndarray, k: np.ndarray, tol: float, max_iter: int, ws: tuple,
               labelled: bool) -> tuple[int, float]:  # pragma: no cover - compiled
    """Straight rolling at the load in k, and the eigenpairs of its Jacobian into ws
    (``labelled``: ordered and normalised as LinearAnalysis.modes). Returns (status, max
    |f|)."""
    status, res, _ = straight_rolling_newton(x, k, tol, max_iter, ws)
    if status != OK:
        return status, res
    J, vals, vecs, eig = ws[1], ws[5], ws[6], ws[7]
    if not np.isfinite(J).all() or eigenpairs(J, vals, vecs, eig) != 0:
        return EIG_FAILED, res
    if labelled:
        _sort_modes(vals, vecs)
        for i in range(vals.shape[0]):
            _normalise(vecs[i])
    return OK, res


# ------------------------------------------------------------------------------ matching
@numba.njit(cache=True)
def _match_targets(target: np.ndarray, vals: np.ndarray, cost: np.ndarray
                   ) -> np.ndarray:  # pragma: no cover - compiled
    """The column of the nearest eigenvalue for every target (least total |distance|)."""
    for i in range(target.shape[0]):
        for j in range(vals.shape[0]):
            cost[i, j] = abs(target[i] - vals[j])
    return solve_assignment(cost)


@numba.njit(cache=True)
def _match_modes(f_vals: np.ndarray, f_vecs: np.ndarray, vals: np.ndarray, vecs: np.ndarray,
                 cost: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """The new mode of every followed one: least total (1 - |overlap|) + 0.1 distance."""
    n = vals.shape[0]
    for i in range(f_vals.shape[0]):
        scale = 1.0 + abs(f_vals[i])
        for j in range(n):
            dot = 0j
            for c in range(vecs.shape[1]):
                dot += np.conj(f_vecs[i, c]) * vecs[j, c]
            dist = abs(f_vals[i] - vals[j]) / scale
            cost[i, j] = (1.0 - abs(dot)) + _DIST_WEIGHT * dist
    return solve_assignment(cost)


@numba.njit(cache=True)
def _take(cols: np.ndarray, vals: np.ndarray, vecs: np.ndarray, f_vals: np.ndarray,
          f_vecs: np.ndarray) -> None:  # pragma: no cover - compiled
    """The followed modes become the assigned new ones."""
    for i in range(cols.shape[0]):
        f_vals[i] = vals[cols[i]]
        f_vecs[i] = vecs[cols[i]]


# ------------------------------------------------------------------------------ driver
@numba.njit(cache=True)
def _workspace(n: int, m: int) -> tuple:  # pragma: no cover - compiled
    """f, J, df/d(V, Fz), the Newton step, LU work, eigenvalues, eigenvectors (rows), eig
    work and the assignment costs (m, n)."""
    return (np.empty(n), np.empty((n, n)), np.empty((n, 2)), np.empty(n), solve_work(n),
            np.empty(n, dtype=np.complex128), np.empty((n, n), dtype=np.complex128),
            eig_work(n), np.empty((m, n)))


@numba.njit(cache=True)
def follow_to_zero_load(k: np.ndarray, loads: np.ndarray, target: np.ndarray, tol: float,
                        max_iter: int) -> tuple:  # pragma: no cover - compiled
    """Follow the modes nearest ``target`` along ``loads``.

    Parameters
    ----------
    k : ndarray
        Kernel vector of the model at the fixed V (its Fz entry is overwritten).
    loads : ndarray (n_loads,)
        Vertical forces [N]: the operating point's first, then the steps down to 0.
    target : ndarray (m,) complex128
        Eigenvalues to name [1/s], finite, m <= 7.
    tol, max_iter : float, int
        Newton's tolerance and iteration limit (those of ``straight_rolling``).

    Returns
    -------
    status : int
        OK, SINGULAR (a singular Jacobian in Newton's method), NO_CONVERGENCE or EIG_FAILED
        (a non-finite Jacobian or dgeev failed).
    index : int
        The load where it stopped (the last on success).
    residual : float
        max |f| of Newton's last evaluation there.
    eigenvalues : ndarray (m,) complex128
        The followed eigenvalues at the last load [1/s] (valid on success).
    eigenvectors : ndarray (m, 7) complex128
        Their unit eigenvectors (rows).
    """
    m = target.shape[0]
    ws = _workspace(N_STATE, m)
    vals, vecs, cost = ws[5], ws[6], ws[8]
    f_vals = np.zeros(m, dtype=np.complex128)
    f_vecs = np.zeros((m, N_STATE), dtype=np.complex128)
    x = np.zeros(N_STATE)
    last = loads.shape[0] - 1
    res = 0.0
    for step in range(last + 1):
        k[IDX_FZ] = loads[step]
        status, res = _linearise(x, k, tol, max_iter, ws, step == 0 or step == last)
        if status != OK:
            return status, step, res, f_vals, f_vecs
        if step == 0:
            cols = _match_targets(target, vals, cost)
        else:
            cols = _match_modes(f_vals, f_vecs, vals, vecs, cost)
        _take(cols, vals, vecs, f_vals, f_vecs)
    return OK, last, res, f_vals, f_vecs
