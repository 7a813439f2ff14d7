"""Textbook problems with known answers, ready to continue: the Roessler system, the Lorenz
system and AUTO-07p's demo ``ab``.

Each comes as its right-hand side ``*_f(s, p)``, state Jacobian ``*_jac(s, p)`` and parameter
Jacobian ``*_jac_p(s, p)`` in the form :class:`~continuation.FunctionProblem` takes (plain
numpy, so ``jit=True`` compiles them), and as a function returning the problem:

* :func:`roessler` - x' = -y - z, y' = x + a y, z' = b + z (x - c); p = (a, b, c), default
  (-0.1, 0.2, 5.7): a Hopf point at a = 0.0059784418 and a period-doubling cascade;
* :func:`lorenz` - x' = sigma (y - x), y' = r x - y - x z, z' = x y - b z; p = (r, sigma, b),
  default (20, 10, 8/3): the subcritical Hopf points at r = 470/19;
* :func:`ab` - u1' = -u1 + D (1 - u1) e^u2, u2' = -u2 + B D (1 - u1) e^u2 - beta u2;
  p = (D, B, beta), default (0, 16, 3): folds and Hopf points of equilibria in D;
* :func:`radial_form` - r' = r g(r^2, p), theta' = 1 + r^2 in Cartesian form, for a given
  g: circular cycles of radius r wherever g(r^2, p) = 0, with period 2 pi / (1 + r^2)
  (normal forms with folds of cycles and isolas at known places).

The benchmarks against AUTO-07p (benchmarks/bench_small.py) and the engine's tests use these.
"""

from __future__ import annotations

import math

import numpy as np

from .problem import FunctionProblem

__all__ = ["roessler", "roessler_f", "roessler_jac", "roessler_jac_p", "roessler_equilibrium",
           "lorenz", "lorenz_f", "lorenz_jac", "lorenz_jac_p", "ab", "ab_f", "ab_jac",
           "ab_jac_p", "radial_form"]


def roessler_f(s, p):
    x, y, z = s
    a, b, c = p
    return np.array([-y - z, x + a * y, b + z * (x - c)])


def roessler_jac(s, p):
    x, y, z = s
    a, b, c = p
    return np.array([[0.0, -1.0, -1.0], [1.0, a, 0.0], [z, 0.0, x - c]])


def roessler_jac_p(s, p):
    x, y, z = s
    return np.array([[0.0, 0.0, 0.0], [y, 0.0, 0.0], [0.0, 1.0, -z]])


def roessler_equilibrium(a: float, b: float = 0.2, c: float = 5.7) -> np.ndarray:
    """The Roessler equilibrium near the origin, (a z, -z, z) with
    z = (c - sqrt(c^2 - 4 a b)) / (2 a) (a != 0)."""
    z = (c - math.sqrt(c * c - 4.0 * a * b)) / (2.0 * a)
    return np.array([a * z, -z, z])


def roessler(p0=(-0.1, 0.2, 5.7), jit: bool = False) -> FunctionProblem:
    """The Roessler system with its exact derivatives (see the module docstring)."""
    return FunctionProblem(roessler_f, 3, ("a", "b", "c"), p0, jac=roessler_jac,
                           jac_p=roessler_jac_p, jit=jit)


def lorenz_f(s, p):
    x, y, z = s
    r, sig, b = p
    return np.array([sig * (y - x), r * x - y - x * z, x * y - b * z])


def lorenz_jac(s, p):
    x, y, z = s
    r, sig, b = p
    return np.array([[-sig, sig, 0.0], [r - z, -1.0, -x], [y, x, -b]])


def lorenz_jac_p(s, p):
    x, y, z = s
    return np.array([[0.0, y - x, 0.0], [x, 0.0, 0.0], [0.0, 0.0, -z]])


def lorenz(p0=(20.0, 10.0, 8.0 / 3.0), jit: bool = False) -> FunctionProblem:
    """The Lorenz system with its exact derivatives (see the module docstring)."""
    return FunctionProblem(lorenz_f, 3, ("r", "sigma", "b"), p0, jac=lorenz_jac,
                           jac_p=lorenz_jac_p, jit=jit)


def ab_f(s, p):
    u1, u2 = s
    D, B, beta = p
    e = D * (1.0 - u1) * np.exp(u2)
    return np.array([-u1 + e, -u2 + B * e - beta * u2])


def ab_jac(s, p):
    u1, u2 = s
    D, B, beta = p
    ex = np.exp(u2)
    e = D * (1.0 - u1) * ex
    return np.array([[-1.0 - D * ex, e], [-B * D * ex, -1.0 + B * e - beta]])


def ab_jac_p(s, p):
    u1, u2 = s
    D, B, beta = p
    ex = np.exp(u2)
    g = (1.0 - u1) * ex
    return np.array([[g, 0.0, 0.0], [B * g, D * g, -u2]])


def ab(p0=(0.0, 16.0, 3.0), jit: bool = False) -> FunctionProblem:
    """AUTO-07p's demo ab with its exact derivatives (see the module docstring)."""
    return FunctionProblem(ab_f, 2, ("D", "B", "beta"), p0, jac=ab_jac, jac_p=ab_jac_p,
                           jit=jit)


def radial_form(g, g_r2=None):
    """The planar system x' = g x - w y, y' = g y + w x with r^2 = x^2 + y^2 and
    w = 1 + r^2 (r' = r g, theta' = w): its periodic orbits are the circles r^2 = c with
    g(c, p) = 0, of period 2 pi / (1 + c), and the equilibrium x = y = 0.

    Parameters
    ----------
    g : callable
        g(r2, p), the radial growth rate.
    g_r2 : callable, optional
        dg/d(r^2)(r2, p); with it the state Jacobian is returned as well.

    Returns
    -------
    (f, jac)
        The right-hand side f(s, p) and, with ``g_r2``, its state Jacobian jac(s, p) (else
        None), in the form :class:`~continuation.FunctionProblem` takes.
    """
    for name, fn in (("g", g), ("g_r2", g_r2)):
        if fn is not None and not callable(fn):
            raise TypeError(f"radial_form: {name} must be a function of (r2, p), got "
                            f"{type(fn).__name__}")

    def f(s, p):
        x, y = s
        r2 = x * x + y * y
        gv = g(r2, p)
        w = 1.0 + r2
        return np.array([gv * x - w * y, gv * y + w * x])

    if g_r2 is None:
        return f, None

    def jac(s, p):
        x, y = s
        r2 = x * x + y * y
        gv = g(r2, p)
        gr = g_r2(r2, p)
        w = 1.0 + r2
        return np.array([[gv + 2 * x * x * gr - 2 * x * y, -w + 2 * x * y * gr - 2 * y * y],
                         [2 * x * y * gr + w + 2 * x * x, gv + 2 * y * y * gr + 2 * x * y]])

    return f, jac
