"""Distances between points and curves in a plane of two parameters: the one home of curve
coverage (is this seed already on a computed curve?) and curve identity (are these two curves
the same?).

Distances are measured in window units: each coordinate divided by the width of its window
(e.g. V / (v_max - v_min), Fz / (fz_max - fz_min)), so that a tolerance means the same in
every panel.

Tolerances (each stated once, here)
-----------------------------------
* :data:`ON_CURVE_TOL` = 4e-3 - a point lies on a curve (a seed that needs no new curve; a
  curve that has run onto one computed before; a fold of a slice at an LPC curve's
  crossing, which needs no branch started there);
* :data:`SAME_CURVE_TOL` = 5e-3 - a curve repeats another if 80 % of (up to 40 of) its points
  lie this close to the other;
* :data:`SAME_POINT_TOL` = 5e-3 - two codimension-two points of one type are one point;
* :data:`SAME_FREQ_TOL` = 0.03 - a Hopf point lies on a Hopf curve if it is within
  :data:`ON_CURVE_TOL` of it and its frequency is within 3 % of the curve's nearest point
  (two Hopf curves of different modes can cross).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

__all__ = [
    "ON_CURVE_TOL",
    "SAME_CURVE_TOL",
    "SAME_FREQ_TOL",
    "SAME_POINT_TOL",
    "distance_to_curves",
    "distance_to_polyline",
    "nearest_on_polyline",
    "hopf_on_curves",
    "on_any_curve",
    "same_curve",
    "same_point",
]

ON_CURVE_TOL = 4e-3
SAME_CURVE_TOL = 5e-3
SAME_POINT_TOL = 5e-3
SAME_FREQ_TOL = 0.03


def nearest_on_polyline(xs: np.ndarray, ys: np.ndarray, x: float, y: float,
                        scales: tuple[float, float]) -> tuple[float, int, float]:
    """The point of the polyline (xs, ys) nearest to (x, y): ``(distance, k, t)`` with the
    point at ``(1 - t) * P[k] + t * P[k + 1]`` (t = 0 for a polyline of one point), distance
    in window units ((inf, -1, 0) for an empty polyline)."""
    sx, sy = scales
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    if xs.size == 0:
        return math.inf, -1, 0.0
    P = np.column_stack([xs / sx, ys / sy])
    q = np.array([x / sx, y / sy])
    if P.shape[0] == 1:
        return float(np.linalg.norm(P[0] - q)), 0, 0.0
    A, B = P[:-1], P[1:]
    AB = B - A
    t = np.clip(np.einsum("ij,ij->i", q - A, AB) / np.maximum(np.einsum("ij,ij->i", AB, AB),
                                                                1e-300), 0.0, 1.0)
    d = np.linalg.norm(A + t[:, None] * AB - q, axis=1)
    k = int(np.argmin(d))
    return float(d[k]), k, float(t[k])


def distance_to_polyline(xs: np.ndarray, ys: np.ndarray, x: float, y: float,
                         scales: tuple[float, float]) -> float:
    """Distance of (x, y) to the polyline (xs, ys), in window units (inf for an empty
    polyline)."""
    return nearest_on_polyline(xs, ys, x, y, scales)[0]


def distance_to_curves(curves: Iterable, x: float, y: float,
                       scales: tuple[float, float]) -> float:
    """Distance of (x, y) to the nearest of ``curves`` (objects with arrays ``a``, ``b``)."""
    return min((distance_to_polyline(c.a, c.b, x, y, scales) for c in curves),
               default=math.inf)


def on_any_curve(curves: Iterable, x: float, y: float, scales: tuple[float, float],
                 tol: float = ON_CURVE_TOL) -> bool:
    """Whether (x, y) lies within ``tol`` (window units) of one of ``curves``."""
    return distance_to_curves(curves, x, y, scales) < tol


def same_curve(c, other, scales: tuple[float, float], tol: float = SAME_CURVE_TOL) -> bool:
    """Does curve ``c`` run along ``other`` (80 % of up to 40 of its points within ``tol``)?"""
    if c.a.size == 0 or other.a.size < 2:
        return False
    k = np.linspace(0, c.a.size - 1, min(c.a.size, 40)).astype(int)
    near = [distance_to_polyline(other.a, other.b, c.a[i], c.b[i], scales) < tol for i in k]
    return float(np.mean(near)) > 0.8


def same_point(a: tuple[float, float], b: tuple[float, float], scales: tuple[float, float],
               tol: float = SAME_POINT_TOL) -> bool:
    """Are the points ``a`` and ``b`` of the plane one point (closer than ``tol``, window
    units)?"""
    sx, sy = scales
    return math.hypot((a[0] - b[0]) / sx, (a[1] - b[1]) / sy) < tol


def hopf_on_curves(curves: Iterable, x: float, y: float, freq_hz: float,
                   scales: tuple[float, float], tol: float = ON_CURVE_TOL) -> bool:
    """Does the Hopf point (x, y) of frequency ``freq_hz`` [Hz] lie on one of the Hopf
    ``curves`` (objects with ``a``, ``b``, ``freq_hz``): within ``tol`` of it and of a
    frequency within :data:`SAME_FREQ_TOL` of the curve's nearest computed point?"""
    sx, sy = scales
    for c in curves:
        if distance_to_polyline(c.a, c.b, x, y, scales) >= tol:
            continue
        k = int(np.argmin(np.hypot((np.asarray(c.a) - x) / sx, (np.asarray(c.b) - y) / sy)))
        if abs(c.freq_hz[k] - freq_hz) < SAME_FREQ_TOL * abs(freq_hz):
            return True
    return False
