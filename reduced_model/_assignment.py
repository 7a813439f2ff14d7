"""A compiled solver of the linear assignment problem for small dense cost matrices.

Given costs C (m, n) with m <= n, :func:`solve_assignment` picks one distinct column for every
row so that the sum of the chosen costs is least - the problem
:func:`scipy.optimize.linear_sum_assignment` solves, here callable from numba-compiled code
(mode following calls it at every step, where scipy's per-call overhead would dominate).

Method: successive shortest augmenting paths with dual potentials (the Hungarian method in
its Dijkstra form). Rows are added one at a time; for each, a shortest path in reduced costs
``C[i, j] - u[i] - v[j]`` (non-negative on every row already assigned) leads from the new row
to a free column, the assignment is flipped along it and the potentials are updated so that
the reduced costs stay non-negative and vanish on the assigned pairs. O(m^2 n) operations.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["solve_assignment"]


@numba.njit(cache=True)
def _all_finite(cost: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Whether every entry of a 2-D array is finite."""
    for i in range(cost.shape[0]):
        for j in range(cost.shape[1]):
            if not np.isfinite(cost[i, j]):
                return False
    return True


@numba.njit(cache=True)
def _nearest_unsettled(dist: np.ndarray, settled: np.ndarray,
                       row_of: np.ndarray) -> int:  # pragma: no cover - compiled
    """The unsettled column of least tentative distance (a free one among equals, else the
    first)."""
    best = -1
    for j in range(dist.shape[0]):
        if settled[j]:
            continue
        if best < 0 or dist[j] < dist[best] or (dist[j] == dist[best] and row_of[j] < 0
                                                 and row_of[best] >= 0):
            best = j
    return best


@numba.njit(cache=True)
def _shortest_path(cost: np.ndarray, start: int, u: np.ndarray, v: np.ndarray,
                   row_of: np.ndarray, dist: np.ndarray, pred: np.ndarray,
                   settled: np.ndarray) -> int:  # pragma: no cover - compiled
    """Dijkstra's search in reduced costs from the free row ``start`` to a free column.

    Fills ``dist`` (distance of every settled column), ``pred`` (the row before each column
    on its path) and ``settled``; returns the free column reached.
    """
    n = cost.shape[1]
    for j in range(n):
        dist[j] = np.inf
        settled[j] = False
    i, d_i = start, 0.0
    while True:
        for j in range(n):
            if not settled[j]:
                d = d_i + cost[i, j] - u[i] - v[j]
                if d < dist[j]:
                    dist[j] = d
                    pred[j] = i
        j = _nearest_unsettled(dist, settled, row_of)
        settled[j] = True
        if row_of[j] < 0:
            return j
        i, d_i = row_of[j], dist[j]


@numba.njit(cache=True)
def _update_potentials(start: int, sink: int, u: np.ndarray, v: np.ndarray,
                       row_of: np.ndarray, dist: np.ndarray,
                       settled: np.ndarray) -> None:  # pragma: no cover - compiled
    """Shift the potentials after a search so that reduced costs stay non-negative and the
    path to ``sink`` becomes tight."""
    d_sink = dist[sink]
    u[start] += d_sink
    for j in range(v.shape[0]):
        if settled[j] and j != sink:
            shift = d_sink - dist[j]
            u[row_of[j]] += shift
            v[j] -= shift


@numba.njit(cache=True)
def _augment(start: int, sink: int, pred: np.ndarray, row_of: np.ndarray,
             col_of: np.ndarray) -> None:  # pragma: no cover - compiled
    """Flip the assignment along the path from row ``start`` to column ``sink``."""
    j = sink
    while True:
        i = pred[j]
        row_of[j] = i
        j_next = col_of[i]
        col_of[i] = j
        if i == start:
            return
        j = j_next


@numba.njit(cache=True)
def solve_assignment(cost: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """The least-cost assignment of rows to distinct columns.

    Parameters
    ----------
    cost : ndarray (m, n) float64
        Finite costs (any unit), m <= n.

    Returns
    -------
    ndarray (m,) int64
        The column of every row: ``cost[arange(m), cols].sum()`` is least. Among optima of
        equal cost, which one is returned is unspecified (it may differ from scipy's).

    Raises
    ------
    ValueError
        If m > n or a cost is not finite.
    """
    m, n = cost.shape
    if m > n:
        raise ValueError("solve_assignment: more rows than columns")
    if not _all_finite(cost):
        raise ValueError("solve_assignment: the cost matrix has a non-finite entry")
    u = np.zeros(m)
    v = np.zeros(n)
    row_of = np.full(n, -1, dtype=np.int64)
    col_of = np.full(m, -1, dtype=np.int64)
    dist = np.empty(n)
    pred = np.empty(n, dtype=np.int64)
    settled = np.empty(n, dtype=np.bool_)
    for r in range(m):
        sink = _shortest_path(cost, r, u, v, row_of, dist, pred, settled)
        _update_potentials(r, sink, u, v, row_of, dist, settled)
        _augment(r, sink, pred, row_of, col_of)
    return col_of
