"""Codimension-two points of equilibria (issue 24): Bogdanov-Takens and zero-Hopf points on
Hopf curves (through BT onto the neutral-saddle part), fold curves with cusp, BT and ZH points,
and the curves started at a BT point - on normal forms with exact answers and on AUTO-07p's
demo ``ab``, whose BT points are computed independently (scipy's fsolve on f = 0, det J = 0,
tr J = 0)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from continuation import (ContinuationSettings, FoldCurve, FunctionProblem, HopfCurve,
                          ParameterError, Window, continuation)

S = -1.0        # the x y coefficient of the BT normal form


def _bt_normal_form() -> FunctionProblem:
    """x' = y, y' = b1 + b2 x + x^2 + s x y: BT at (0, 0), Hopf curve b1 = 0 (b2 < 0; omega^2
    = -b2), neutral saddles on b1 = 0, b2 > 0, fold curve b1 = b2^2 / 4."""
    return FunctionProblem(
        lambda x, p: np.array([x[1], p[0] + p[1] * x[0] + x[0] ** 2 + S * x[0] * x[1]]),
        2, ("b1", "b2"), (0.0, -1.0),
        jac=lambda x, p: np.array([[0.0, 1.0], [p[1] + 2 * x[0] + S * x[1], S * x[0]]]))


def _cusp_normal_form() -> FunctionProblem:
    """x' = b1 + b2 x - x^3: fold curve 27 b1^2 = 4 b2^3, cusp at (0, 0)."""
    return FunctionProblem(lambda x, p: np.array([p[0] + p[1] * x[0] - x[0] ** 3]), 1,
                           ("b1", "b2"), (0.0, 1.0),
                           jac=lambda x, p: np.array([[p[1] - 3 * x[0] ** 2]]))


def _fold_hopf() -> FunctionProblem:
    """x1' = b1 - x1^2, (x2, x3) a focus with rate b2 + x1 and frequency 1: fold curve b1 = 0,
    Hopf curve b1 = b2^2 (x1 = -b2, omega = 1), zero-Hopf point at (0, 0)."""
    def f(x, p):
        m = p[1] + x[0]
        return np.array([p[0] - x[0] ** 2, m * x[1] - x[2], x[1] + m * x[2]])

    def jac(x, p):
        m = p[1] + x[0]
        return np.array([[-2 * x[0], 0.0, 0.0], [x[1], m, -1.0], [x[2], 1.0, m]])
    return FunctionProblem(f, 3, ("b1", "b2"), (1.0, 0.3), jac=jac)


def _ab(B: float = 8.0) -> FunctionProblem:
    """AUTO-07p's demo ab: u1' = -u1 + D (1 - u1) e^u2, u2' = -u2 + B D (1 - u1) e^u2 - beta u2."""
    def f(x, p):
        D, B_, beta = p
        e = D * (1 - x[0]) * math.exp(x[1])
        return np.array([-x[0] + e, -x[1] + B_ * e - beta * x[1]])

    def jac(x, p):
        D, B_, beta = p
        e = math.exp(x[1])
        return np.array([[-1 - D * e, D * (1 - x[0]) * e],
                         [-B_ * D * e, -1 + B_ * D * (1 - x[0]) * e - beta]])
    return FunctionProblem(f, 2, ("D", "B", "beta"), (0.0, B, 0.5), jac=jac)


def _ab_bt_points(B: float = 8.0) -> list[tuple[float, float]]:
    """The BT points (D, beta) of ab, from fsolve on (f, det J, tr J) = 0 from two guesses."""
    prob = _ab(B)

    def F(z):
        x, p = z[:2], np.array([z[2], B, z[3]])
        J = prob.fx(x[None, :], p)[0]
        return np.concatenate([prob.f(x[None, :], p)[0], [np.linalg.det(J), np.trace(J)]])
    out = []
    for guess in ([0.5, 2.0, 0.13, 1.0], [0.8, 5.2, 0.02, 0.24]):
        z = fsolve(F, guess, xtol=1e-13)
        assert np.max(np.abs(F(z))) < 1e-13
        out.append((z[2], z[3]))
    return sorted(out)


def _dist(pt, a: float, b: float) -> float:
    return max(abs(pt.a - a), abs(pt.b - b))


# ------------------------------------------------------------------------- BT normal form
@pytest.fixture(scope="module")
def bt_branch():
    prob = _bt_normal_form()
    eq = continuation(prob, np.array([-0.4, 0.0]), np.array([-0.6, -1.0]), "b1",
                      settings=ContinuationSettings(p_min=-0.6, p_max=0.3, ds=0.02,
                                                    ds_max=0.05))
    return prob, eq


WIN = Window(-1.0, 1.0, -1.0, 1.0)


def test_bt_normal_form_hopf_curve_through_bt_onto_the_neutral_saddles(bt_branch) -> None:
    prob, eq = bt_branch
    h = eq.point("H", 1)
    assert abs(h.param) < 1e-10
    hc = continuation(h, ("b1", "b2"), settings=ContinuationSettings(window=WIN),
                      direction="both")
    assert isinstance(hc, HopfCurve)
    # every point on b1 = 0 with kappa = -b2 (the exact Hopf / neutral-saddle curve), from
    # b2 = -1 to b2 = 1: the curve went through BT instead of following the fold curve
    assert np.max(np.abs(hc.a)) < 1e-9
    assert np.max(np.abs(hc.kappa + hc.b)) < 1e-9
    assert hc.b.min() < -0.99 and hc.b.max() > 0.99
    # the neutral-saddle part is labelled: no frequency, no Lyapunov coefficient claimed
    ns = hc.neutral_saddle
    assert np.array_equal(ns, hc.b > 0)
    assert np.all(np.isnan(hc.omega[ns])) and np.all(np.isnan(hc.lyapunov[ns]))
    assert np.all(np.isfinite(hc.omega[~ns])) and np.all(np.isfinite(hc.lyapunov[hc.b < -0.01]))
    np.testing.assert_allclose(hc.omega[~ns], np.sqrt(-hc.b[~ns]), atol=1e-9)
    assert "neutral_saddle" in hc.table()
    bts = hc.points("BT")
    assert len(bts) == 1 and bts[0].located
    assert _dist(bts[0], 0.0, 0.0) < 1e-10
    assert [s.type for s in hc.special_points] == ["BT"]


def test_bt_normal_form_fold_curve_and_its_bt_point(bt_branch, tmp_path) -> None:
    prob, eq = bt_branch
    lp = eq.point("LP", 1)
    assert abs(lp.param - 0.25) < 1e-8
    fc = continuation(lp, ("b1", "b2"), settings=ContinuationSettings(window=WIN),
                      direction="both")
    assert isinstance(fc, FoldCurve)
    assert np.max(np.abs(fc.a - fc.b ** 2 / 4)) < 1e-9
    assert fc.b.min() < -0.99 and fc.b.max() > 0.99
    np.testing.assert_allclose(fc.x[:, 0], -fc.b / 2, atol=1e-9)
    assert [s.type for s in fc.special_points] == ["BT"]       # no cusp: w^T B(v, v) = 2 w_2
    bt = fc.point("BT", 1)
    assert bt.located and _dist(bt, 0.0, 0.0) < 1e-10
    # the quadratic coefficient a = w^T B(v, v) / 2 w^T v with v = (1, 0), w ~ (-s x, 1):
    # a = 1 / (-s x) = 2 / (s b2)
    far = np.abs(fc.b) > 0.1
    np.testing.assert_allclose(fc.normal_form_a[far], 2 / (S * fc.b[far]), rtol=1e-6)
    # save / load
    fc.save(tmp_path / "fold.npz")
    back = FoldCurve.load(tmp_path / "fold.npz")
    np.testing.assert_array_equal(back.a, fc.a)
    assert back.point("BT", 1).a == bt.a
    # from the BT point: the Hopf curve (direction +1: its Hopf part, kappa > 0)
    hc = continuation(bt, ("b1", "b2"), curve="hopf")
    assert isinstance(hc, HopfCurve)
    assert np.max(np.abs(hc.a)) < 1e-9 and np.all(hc.b[1:] < 0) and hc.b.min() < -0.95
    assert not hc.points("BT")                  # its start is not reported again
    ns = continuation(bt, ("b1", "b2"), curve="hopf", direction=-1)
    assert np.all(ns.b[1:] > 0) and np.all(ns.neutral_saddle[1:])
    # ... and the fold curve again, both ways (its start, the BT point, not listed again)
    fc2 = continuation(bt, ("b1", "b2"), curve="fold", direction="both")
    assert np.max(np.abs(fc2.a - fc2.b ** 2 / 4)) < 1e-9
    assert fc2.b.min() < -0.95 and fc2.b.max() > 0.95 and not fc2.special_points


def test_curves_from_codim2_points_refuse_what_does_not_fit(bt_branch) -> None:
    prob, eq = bt_branch
    h = eq.point("H", 1)
    with pytest.raises(ParameterError, match="curve"):
        continuation(h, ("b1", "b2"), curve="fold", settings=ContinuationSettings(window=WIN))
    hc = continuation(h, ("b1", "b2"), settings=ContinuationSettings(window=WIN))
    bt = hc.point("BT", 1)
    with pytest.raises(ParameterError, match="curve='hopf' or"):
        continuation(bt, ("b1", "b2"))
    with pytest.raises(ParameterError, match="two parameters"):
        continuation(bt, curve="hopf")
    with pytest.raises(ParameterError, match="'LP'"):
        continuation(eq.point("EP", 1), ("b1", "b2"), settings=ContinuationSettings(window=WIN))


# ------------------------------------------------------------------------- cusp
def test_cusp_normal_form_fold_curve_and_cusp() -> None:
    prob = _cusp_normal_form()
    eq = continuation(prob, np.array([1.2]), np.array([-0.6, 1.0]), "b1",
                      settings=ContinuationSettings(p_min=-0.6, p_max=0.6, ds=0.02,
                                                    ds_max=0.05))
    lp = eq.point("LP", 1)
    assert abs(abs(lp.param) - 2 / (3 * math.sqrt(3))) < 1e-8
    fc = continuation(lp, ("b1", "b2"), direction="both",
                      settings=ContinuationSettings(window=Window(-1.0, 1.0, -0.5, 1.5)))
    assert np.max(np.abs(27 * fc.a ** 2 - 4 * fc.b ** 3)) < 1e-9
    assert np.max(np.abs(fc.b - 3 * fc.x[:, 0] ** 2)) < 1e-9
    # both halves of the curve, through the cusp
    assert fc.x[:, 0].min() < -0.3 and fc.x[:, 0].max() > 0.3
    cps = fc.points("CP")
    assert len(cps) == 1 and cps[0].located and _dist(cps[0], 0.0, 0.0) < 1e-9
    assert [s.type for s in fc.special_points] == ["CP"]
    # a = f_xx / 2 = -3 x
    np.testing.assert_allclose(fc.normal_form_a, -3 * fc.x[:, 0], atol=1e-6)


# ------------------------------------------------------------------------- zero-Hopf
def test_zero_hopf_on_the_fold_and_the_hopf_curve() -> None:
    prob = _fold_hopf()
    eq = continuation(prob, np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.3]), "b1",
                      direction=-1, settings=ContinuationSettings(p_min=-0.5, p_max=1.0,
                                                                  ds=0.02, ds_max=0.05))
    lp, h = eq.point("LP", 1), eq.point("H", 1)
    assert abs(lp.param) < 1e-8 and abs(h.param - 0.09) < 1e-8
    win = Window(-0.5, 1.0, -0.8, 0.8)
    fc = continuation(lp, ("b1", "b2"), settings=ContinuationSettings(window=win),
                      direction="both")
    assert np.max(np.abs(fc.a)) < 1e-9 and fc.b.min() < -0.79 and fc.b.max() > 0.79
    zh = fc.points("ZH")
    assert len(zh) == 1 and zh[0].located and _dist(zh[0], 0.0, 0.0) < 1e-9
    assert abs(zh[0].freq_hz - 1 / (2 * math.pi)) < 1e-8
    assert [s.type for s in fc.special_points] == ["ZH"]
    hc = continuation(h, ("b1", "b2"), settings=ContinuationSettings(window=win),
                      direction="both")
    assert np.max(np.abs(hc.a - hc.b ** 2)) < 1e-9
    np.testing.assert_allclose(hc.kappa, 1.0, atol=1e-9)
    zh = hc.points("ZH")
    assert len(zh) == 1 and zh[0].located and _dist(zh[0], 0.0, 0.0) < 1e-8
    assert not hc.points("BT")


# ------------------------------------------------------------------------- ab
@pytest.fixture(scope="module")
def ab_curves():
    prob = _ab()
    eq = continuation(prob, np.zeros(2), np.array([0.0, 8.0, 0.5]), "D",
                      settings=ContinuationSettings(p_min=0.0, p_max=0.3, ds=0.005,
                                                    ds_max=0.01))
    win = Window(0.0, 0.4, 0.0, 6.0)
    st = ContinuationSettings(window=win)
    hc = continuation(eq.point("H", 1), ("D", "beta"), settings=st, direction="both")
    fc = continuation(eq.point("LP", 1), ("D", "beta"), settings=st, direction="both")
    return prob, hc, fc


def test_ab_bogdanov_takens_points_on_the_hopf_curve(ab_curves) -> None:
    prob, hc, _ = ab_curves
    exact = _ab_bt_points()
    bts = sorted(hc.points("BT"), key=lambda s: s.a)
    # both real BT points, located (the issue: both missed, two false ones from rounding)
    assert len(bts) == 2
    for s, (D, beta) in zip(bts, exact):
        assert s.located and _dist(s, D, beta) < 1e-8, (s.a, s.b, D, beta)
    # no point of the curve lies on the fold curve unlabelled: every point is a Hopf point
    # (tr J = 0, kappa = det J) or a neutral saddle (the same equations, kappa < 0, labelled)
    for k in range(len(hc)):
        p = np.array([hc.a[k], 8.0, hc.b[k]])
        J = prob.fx(hc.x[k][None, :], p)[0]
        assert abs(np.trace(J)) < 1e-7 and abs(np.linalg.det(J) - hc.kappa[k]) < 1e-7
    ns = hc.neutral_saddle
    assert ns.any() and (~ns).any()
    assert np.all(np.isnan(hc.omega[ns])) and np.all(np.isnan(hc.lyapunov[ns]))
    assert np.all(hc.omega[~ns] > 0)


def test_ab_fold_curve_bt_and_cusp_points(ab_curves) -> None:
    prob, _, fc = ab_curves
    exact = _ab_bt_points()
    bts = sorted(fc.points("BT"), key=lambda s: s.a)
    assert len(bts) == 2
    for s, (D, beta) in zip(bts, exact):
        assert s.located and _dist(s, D, beta) < 1e-8
    # every point a fold: f = 0, det J = 0
    for k in range(len(fc)):
        p = np.array([fc.a[k], 8.0, fc.b[k]])
        assert np.max(np.abs(prob.f(fc.x[k][None, :], p))) < 1e-9
        J = prob.fx(fc.x[k][None, :], p)[0]
        assert abs(np.linalg.det(J)) < 1e-7
    # at B = 8 the BT point (D, beta) = (e^-2, 1) (u = (1/2, 2)) is also a cusp: there v =
    # (1, 4) and B(v, v) = D e^u2 ((1 - u1) v2^2 - 2 v1 v2) (1, B) = 0 exactly
    cps = fc.points("CP")
    assert len(cps) == 1 and cps[0].located and _dist(cps[0], math.exp(-2.0), 1.0) < 1e-8
    # starting the Hopf curve at the (non-degenerate) BT point: it reaches the other one
    hc = continuation(bts[0], ("D", "beta"), curve="hopf")
    far = hc.points("BT")
    assert len(far) == 1 and _dist(far[0], *exact[1]) < 1e-8
    assert len(hc.points("DH")) == 1


def test_hopf_curve_save_load_keeps_kappa(ab_curves, tmp_path) -> None:
    _, hc, _ = ab_curves
    hc.save(tmp_path / "h.npz")
    back = HopfCurve.load(tmp_path / "h.npz")
    np.testing.assert_array_equal(back.kappa, hc.kappa)
    np.testing.assert_array_equal(back.neutral_saddle, hc.neutral_saddle)
    bt = back.with_problem(hc.problem).point("BT", 1)
    np.testing.assert_array_equal(bt.x, hc.point("BT", 1).x)


def test_ab_hopf_curve_from_the_degenerate_bt_point(ab_curves) -> None:
    """Issue 24: from the BT point (e^-2, 1), also a cusp, the Hopf curve ran back past its
    start on its other leg (in the opposite direction) and was taken for closed after 46
    points. Now it is the curve from the Hopf point: through the DH point to the other BT."""
    prob, hc, fc = ab_curves
    exact = _ab_bt_points()
    deg = min(fc.points("BT"), key=lambda s: _dist(s, math.exp(-2.0), 1.0))
    assert _dist(deg, math.exp(-2.0), 1.0) < 1e-8
    up = continuation(deg, ("D", "beta"), curve="hopf")
    assert not up.closed and "left the window" in up.message
    far = up.points("BT")
    assert len(far) == 1 and far[0].located and _dist(far[0], *exact[0]) < 1e-8
    dh, dh0 = up.points("DH"), hc.points("DH")
    assert len(dh) == 1 and len(dh0) == 1 and _dist(dh[0], dh0[0].a, dh0[0].b) < 1e-6
    for k in range(len(up)):
        J = prob.fx(up.x[k][None, :], np.array([up.a[k], 8.0, up.b[k]]))[0]
        assert abs(np.trace(J)) < 1e-7 and abs(np.linalg.det(J) - up.kappa[k]) < 1e-7
    # the neutral-saddle side: kappa < 0 all along
    down = continuation(deg, ("D", "beta"), curve="hopf", direction=-1)
    assert np.all(down.kappa[1:] < 0) and np.all(down.neutral_saddle[1:])
    # the fold curve from it (there also a cusp): folds all along, through the other BT point
    fold = continuation(deg, ("D", "beta"), curve="fold", direction="both")
    for k in range(len(fold)):
        p = np.array([fold.a[k], 8.0, fold.b[k]])
        assert np.max(np.abs(prob.f(fold.x[k][None, :], p))) < 1e-9
        assert abs(np.linalg.det(prob.fx(fold.x[k][None, :], p)[0])) < 1e-7
    bt = fold.points("BT")
    assert len(bt) == 1 and bt[0].located and _dist(bt[0], *exact[0]) < 1e-8
