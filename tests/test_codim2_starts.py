"""Curves started at codimension-two points through the verb (issue 23): both Hopf curves
from a double-Hopf point, the Hopf and the fold curve from a zero-Hopf point, the Hopf curve
and the fold-of-cycles curve from a Bautin (DH) point - on normal forms whose curves are
known exactly - and the start dispatch and the curves' closure rule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from continuation import (Codim2Point, ContinuationSettings, FunctionProblem, ParameterError,
                          Window, continuation)
from continuation._curve_watch import CurveWatch
from continuation.verb import CODIM2_CURVES

W2 = math.sqrt(2.0)


def _double_hopf(x, p):
    """Two oscillators: rates m1 = b1 + b2 (frequency 1), m2 = b2 - b1 / 2 (frequency
    sqrt(2) + b1), cubic coupling. Hopf curves b1 + b2 = 0 (omega = 1) and b2 = b1 / 2
    (omega = sqrt(2) + b1); the double-Hopf point (0, 0)."""
    b1, b2 = p
    m1, m2, w2 = b1 + b2, b2 - 0.5 * b1, W2 + b1
    r1, r2 = x[0] ** 2 + x[1] ** 2, x[2] ** 2 + x[3] ** 2
    return np.array([m1 * x[0] - x[1] - (r1 + 0.5 * r2) * x[0],
                     x[0] + m1 * x[1] - (r1 + 0.5 * r2) * x[1],
                     m2 * x[2] - w2 * x[3] - (r2 - 0.3 * r1) * x[2],
                     w2 * x[2] + m2 * x[3] - (r2 - 0.3 * r1) * x[3]])


def _fold_hopf() -> FunctionProblem:
    """x1' = b1 - x1^2, (x2, x3) a focus with rate b2 + x1, frequency 1: fold curve b1 = 0,
    Hopf curve b1 = b2^2 (kappa = 1), zero-Hopf point (0, 0)."""
    def f(x, p):
        m = p[1] + x[0]
        return np.array([p[0] - x[0] ** 2, m * x[1] - x[2], x[1] + m * x[2]])
    return FunctionProblem(f, 3, ("b1", "b2"), (1.0, 0.3))


def _bautin(x, p):
    """r' = r (mu + beta r^2 - r^4), theta' = 1: Hopf curve mu = 0, DH at (0, 0), fold of
    cycles mu = -beta^2 / 4 (beta > 0) with r^2 = beta / 2."""
    mu, beta = p
    r2 = x[0] ** 2 + x[1] ** 2
    g = mu + beta * r2 - r2 ** 2
    return np.array([g * x[0] - x[1], x[0] + g * x[1]])


def _first_hopf_curve(prob, x0, p0, lo, hi, window):
    eq = continuation(prob, x0, np.asarray(p0, float), prob.param_names[0],
                      settings=ContinuationSettings(p_min=lo, p_max=hi, ds=0.02, ds_max=0.05))
    return eq, continuation(eq.point("H", 1), prob.param_names,
                            settings=ContinuationSettings(window=window), direction="both")


def test_both_hopf_curves_from_a_double_hopf_point() -> None:
    prob = FunctionProblem(_double_hopf, 4, ("b1", "b2"), (-0.5, 0.4))
    _, hc = _first_hopf_curve(prob, np.zeros(4), (-0.5, 0.4), -0.5, 0.5, Window(-1, 1, -1, 1))
    hh = hc.point("HH", 1)
    assert hh.located and abs(hh.a) < 1e-9 and abs(hh.b) < 1e-9
    assert hh.freq_hz == pytest.approx(1 / (2 * math.pi), rel=1e-9)
    assert hh.freq2_hz == pytest.approx(W2 / (2 * math.pi), rel=1e-9)
    own = continuation(hh, ("b1", "b2"), curve="hopf", which=1, direction="both")
    assert np.max(np.abs(own.a + own.b)) < 1e-9
    np.testing.assert_allclose(own.omega, 1.0, atol=1e-9)
    other = continuation(hh, ("b1", "b2"), curve="hopf", which=2, direction="both")
    assert np.max(np.abs(other.b - 0.5 * other.a)) < 1e-9
    np.testing.assert_allclose(other.omega, W2 + other.a, atol=1e-9)
    for c in (own, other):              # across the window, the start not listed again
        assert c.a.min() < -0.95 and c.a.max() > 0.95 and not c.points("HH")
    with pytest.raises(ParameterError, match="which=1"):
        continuation(hh, ("b1", "b2"), curve="hopf")
    with pytest.raises(ParameterError, match="curve='hopf'"):
        continuation(hh, ("b1", "b2"), curve="fold", which=1)
    with pytest.raises(ParameterError, match="HH point"):
        continuation(hc.point("HH", 1), ("b1", "b2"), curve="hopf", which=3)


def test_hopf_and_fold_curves_from_a_zero_hopf_point() -> None:
    prob = _fold_hopf()
    eq = continuation(prob, np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.3]), "b1",
                      direction=-1, settings=ContinuationSettings(p_min=-0.5, p_max=1.0,
                                                                  ds=0.02, ds_max=0.05))
    win = ContinuationSettings(window=Window(-0.5, 1.0, -0.8, 0.8))
    fc = continuation(eq.point("LP", 1), ("b1", "b2"), settings=win, direction="both")
    hc = continuation(eq.point("H", 1), ("b1", "b2"), settings=win, direction="both")
    # from the ZH point of the fold curve: the Hopf curve b1 = b2^2, kappa = 1, both ways
    h = continuation(fc.point("ZH", 1), ("b1", "b2"), curve="hopf", direction="both")
    assert np.max(np.abs(h.a - h.b ** 2)) < 1e-9 and np.max(np.abs(h.kappa - 1.0)) < 1e-9
    assert h.b.min() < -0.75 and h.b.max() > 0.75 and not h.points("ZH")
    # from the ZH point of the Hopf curve: the fold curve b1 = 0
    f = continuation(hc.point("ZH", 1), ("b1", "b2"), curve="fold", direction="both")
    assert np.max(np.abs(f.a)) < 1e-9 and f.b.min() < -0.75 and f.b.max() > 0.75
    assert not f.points("ZH")
    with pytest.raises(ParameterError, match="curve='hopf' or curve='fold'"):
        continuation(fc.point("ZH", 1), ("b1", "b2"), curve="lpc")


def test_hopf_and_fold_of_cycles_curves_from_a_bautin_point() -> None:
    prob = FunctionProblem(_bautin, 2, ("mu", "beta"), (-0.5, -1.0))
    _, hc = _first_hopf_curve(prob, np.zeros(2), (-0.5, -1.0), -0.5, 0.5,
                              Window(-1.0, 0.1, -1.5, 1.5))
    dh = hc.point("DH", 1)
    # l1 = 2 beta: the DH point is (0, 0) (located to a few 1e-6 in beta: l1 by differences)
    assert abs(dh.a) < 1e-9 and abs(dh.b) < 1e-5
    h = continuation(dh, ("mu", "beta"), curve="hopf", direction="both")
    assert np.max(np.abs(h.a)) < 1e-9 and h.b.min() < -1.4 and h.b.max() > 1.4
    lpc = continuation(dh, ("mu", "beta"), curve="lpc", direction="both",
                       settings=ContinuationSettings(ntst=12, ds_max=0.06))
    assert lpc.kind == "LPC" and len(lpc) > 15
    assert lpc.b.max() > 1.4                          # to the window's edge
    assert "shrank to zero amplitude" in lpc.message  # and into the DH point
    away = lpc.b > 0.1                                # (orbits of radius > 0.22)
    assert away.sum() > 10
    np.testing.assert_allclose(lpc.a[away], -lpc.b[away] ** 2 / 4, atol=1e-8)
    r2 = lpc.profiles[:, 0, 0] ** 2 + lpc.profiles[:, 0, 1] ** 2
    np.testing.assert_allclose(r2[away], lpc.b[away] / 2, atol=1e-7)
    with pytest.raises(ParameterError, match="curve='hopf' or curve='lpc'"):
        continuation(dh, ("mu", "beta"), curve="fold")


def test_codim2_points_without_curves_and_unknown_starts_are_refused() -> None:
    cp = Codim2Point(type="CP", a=0.0, b=0.0, index=0, x=np.zeros(1), p=np.zeros(2),
                     problem=FunctionProblem(lambda x, p: -x, 1, ("a", "b"), (0.0, 0.0)))
    with pytest.raises(ParameterError, match="no curve starts at a 'CP'"):
        continuation(cp, ("a", "b"), curve="fold")
    with pytest.raises(ParameterError, match="cannot continue from a str"):
        continuation("x")
    assert set(CODIM2_CURVES) == {"BT", "ZH", "HH", "DH"}


def test_curve_closes_only_when_it_comes_back_the_way_it_started() -> None:
    win = Window(-1.0, 1.0, -1.0, 1.0)
    # a circle of radius 0.5 around (0, 0.5), started at (0, 0) going +a: closes
    w = CurveWatch(win, ("a", "b"), 0.01)
    for th in np.linspace(0.0, 2 * math.pi, 400):
        w(0.5 * math.sin(th), 0.5 - 0.5 * math.cos(th), np.array([math.cos(th), math.sin(th)]))
        if w.stop:
            break
    assert w.closed and w.stop == "the curve closed on itself"
    # a hairpin: out along b = 0 and back along b = 0.005 the other way: passes, not closed
    w = CurveWatch(win, ("a", "b"), 0.01)
    for a in np.linspace(0.0, 0.5, 60):
        w(a, 0.0, np.array([1.0, 0.0]))
    for a in np.linspace(0.5, -0.9, 150):
        w(a, 0.005, np.array([-1.0, 0.0]))
    assert not w.closed and w.stop is None
    w(1.2, 0.0, np.array([1.0, 0.0]))
    assert w.stop.startswith("left the window")
