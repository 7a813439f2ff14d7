"""Starting a branch of cycles at a fold of cycles (an LPC point): corrected on the LPC
curve's defining system at a fixed value of its second parameter
(:meth:`CycleCurve.point_where`), then continued in the first along the fold's tangent
(``continuation(lpc_point)``, :func:`continuation.cycles.cycles_from_fold`).

The known answer: a normal form with an isola of circular cycles,

    x' = g x - w y,   y' = g y + w x,   r^2 = x^2 + y^2,
    g = b2 - (r^2 - 2)^2 - b1^2,   w = 1 + r^2,

whose periodic orbits are the circles of radius r with g = 0 - for b2 > 0 the closed curve
(r^2 - 2)^2 + b1^2 = b2 in (b1, r^2), an isola no Hopf point reaches (r^2 >= 2 - sqrt(b2) > 0
for b2 < 4) - with period 2 pi / (1 + r^2). Its folds are where dg/d(r^2) = 0: r^2 = 2,
b1 = +-sqrt(b2), so the LPC curve in (b1, b2) is b1^2 = b2 and the fold orbit there has
period 2 pi / 3. The orbits are circles, which collocation represents to far below the
tolerances used here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from continuation import (ContinuationSettings, FunctionProblem, OrbitGuess, ParameterError,
                          Status, Window, continuation, locate_cycle_point)
from continuation.cycles import branch_tangent
from continuation.examples import radial_form


# g = b2 - (r^2 - 2)^2 - b1^2, dg/d(r^2) = -2 (r^2 - 2)
_f, _jac = radial_form(lambda r2, p: p[1] - (r2 - 2.0) ** 2 - p[0] * p[0],
                       lambda r2, p: -2.0 * (r2 - 2.0))


def _jac_p(s, p):
    x, y = s
    b1, _ = p
    return np.array([[-2.0 * b1 * x, x], [-2.0 * b1 * y, y]])


WINDOW = Window(-1.5, 1.5, -0.5, 2.0)


@pytest.fixture(scope="module")
def problem():
    return FunctionProblem(_f, 2, ("b1", "b2"), (0.0, 1.0), jac=_jac, jac_p=_jac_p)


def _circle_guess(problem, r2: float, b1: float, b2: float) -> OrbitGuess:
    tau = np.linspace(0.0, 1.0, 64, endpoint=False)
    r = math.sqrt(r2)
    X = np.column_stack([r * np.cos(2 * math.pi * tau), r * np.sin(2 * math.pi * tau)])
    return OrbitGuess(problem=problem, period=2 * math.pi / (1 + r2), tau=tau, states=X,
                      p=np.array([b1, b2]), param="b1")


def test_an_isola_from_a_guess_closes_on_its_start_once(problem) -> None:
    """The isola of circles at b2 = 1, continued from a circle that is not a fold (r^2 = 2.5
    at b1 = sqrt(0.75)), closes on its start after one round: its two folds b1 = +-1 once
    each (the steps straddle the start, which the 0.5 % box alone missed: four folds), and
    every orbit on it has (r^2 - 2)^2 + b1^2 = 1."""
    st = ContinuationSettings(p_min=-1.5, p_max=1.5, ntst=20, ds=0.05, ds_max=0.1,
                              max_steps=400)
    isola = continuation(_circle_guess(problem, 2.5, math.sqrt(0.75), 1.0), settings=st)
    assert isola.closed and "closed on itself (isola)" in isola.message
    lpc = sorted(s.param for s in isola.points("LPC"))
    assert lpc == pytest.approx([-1.0, 1.0], abs=1e-6)
    assert isola.param[-1] == isola.param[0] == pytest.approx(math.sqrt(0.75), abs=1e-9)
    r2 = np.array([np.mean(np.sum(np.asarray(x) ** 2, axis=1)) for x in isola.profiles])
    assert np.allclose((r2 - 2.0) ** 2 + isola.param ** 2, 1.0, atol=1e-6)
    # once round: b1 passes each value of (-1, 1) twice (upper and lower circles), no more
    crossings = np.sum(np.diff(np.sign(isola.param - 0.3)) != 0)
    assert crossings == 2


@pytest.fixture(scope="module")
def lpc_curve(problem):
    """The LPC curve in (b1, b2) through the fold b1 = +1 of the isola at b2 = 1 (that
    isola's branch started from a circle of radius^2 2.5 at b1 = sqrt(0.75))."""
    st = ContinuationSettings(p_min=-1.5, p_max=1.5, ntst=20, ds=0.05, ds_max=0.1,
                              max_steps=400)
    isola = continuation(_circle_guess(problem, 2.5, math.sqrt(0.75), 1.0), settings=st)
    lpc = max(isola.points("LPC"), key=lambda s: s.param)
    assert lpc.param == pytest.approx(1.0, abs=1e-6)
    return continuation(lpc, ("b1", "b2"), direction="both",
                        settings=ContinuationSettings(window=WINDOW, ntst=20))


def test_point_where_is_the_fold_on_the_line(lpc_curve) -> None:
    """The LPC curve's point on b2 = 0.64 (between two computed points, corrected with b2
    fixed): b1 = sqrt(0.64) = 0.8, r^2 = 2, period 2 pi / 3 - to 1e-7."""
    assert lpc_curve.status is Status.COMPLETED
    assert np.allclose(lpc_curve.a ** 2, lpc_curve.b, atol=1e-6)      # the curve is b1^2 = b2
    assert not np.any(np.isclose(lpc_curve.b, 0.64, atol=1e-4))        # not a computed point
    pt = lpc_curve.point_where("b2", 0.64, near=0.8)
    assert pt.type == "LPC" and pt.param_name == "b1"
    assert pt.p[1] == 0.64
    assert pt.param == pytest.approx(0.8, abs=1e-7)
    assert pt.period == pytest.approx(2 * math.pi / 3, abs=1e-7)
    r2 = np.sum(np.asarray(pt.profile) ** 2, axis=1)
    assert np.max(np.abs(r2 - 2.0)) < 1e-7
    # the other fold of the line, and the same point asked for in b1
    assert lpc_curve.point_where("b2", 0.64, near=-0.8).param == pytest.approx(-0.8, abs=1e-7)
    q = lpc_curve.point_where("b1", 0.8, param="b2")
    assert q.param_name == "b2" and q.param == pytest.approx(0.64, abs=1e-7)


def test_point_where_refuses(lpc_curve) -> None:
    """Bad requests: a parameter the curve is not in, a line it does not cross, and a line
    crossed twice with no ``near``."""
    with pytest.raises(ParameterError, match="one of the curve's parameters"):
        lpc_curve.point_where("b3", 0.5)
    with pytest.raises(ParameterError, match="does not cross"):
        lpc_curve.point_where("b2", 3.0)
    with pytest.raises(ParameterError, match="2 times"):
        lpc_curve.point_where("b2", 0.64)


def test_fold_tangent_has_no_parameter_component(problem, lpc_curve) -> None:
    """At the fold the branch's tangent is the null vector of F_(u,T) with no b1 part: the
    velocity of the radius, d(r^2) along it, and d b1 = 0 (to 1e-6 of its weighted size 1);
    +1 is the side of growing period (the inner circles)."""
    pt = lpc_curve.point_where("b2", 0.64, near=0.8)
    t = branch_tangent(pt)
    assert abs(t[-1]) < 1e-6
    assert t[-2] > 0                       # the period grows: the radius shrinks
    U = np.asarray(pt.profile)
    dU = t[:-2].reshape(U.shape)
    # along the tangent the circle stays a circle: d(r^2) the same at every node
    dr2 = 2 * np.sum(U * dU, axis=1)
    assert np.ptp(dr2) < 1e-6 * np.max(np.abs(dr2))
    assert np.mean(dr2) < 0


def test_branch_from_the_fold_is_the_isola(problem, lpc_curve) -> None:
    """``continuation(lpc_point)`` at b2 = 0.64 runs round the whole isola from its fold at
    b1 = 0.8 and closes on it: the other fold at b1 = -0.8 (to 1e-6), every orbit on
    (r^2 - 2)^2 + b1^2 = 0.64 with period 2 pi / (1 + r^2) (1e-6), stable on the outer
    half, unstable on the inner."""
    pt = lpc_curve.point_where("b2", 0.64, near=0.8)
    st = ContinuationSettings(p_min=-1.5, p_max=1.5, ds=0.05, ds_max=0.1, max_steps=400)
    br = continuation(pt, settings=st, direction="both")
    assert br.closed and br.status is Status.COMPLETED, br.message
    lpcs = sorted(s.param for s in br.points("LPC"))
    assert len(lpcs) == 2
    assert lpcs == pytest.approx([-0.8, 0.8], abs=1e-6)
    assert br.points("LPC")[0].index == 0 and br.param[0] == pytest.approx(0.8, abs=1e-7)
    r2 = np.array([np.mean(np.sum(np.asarray(U) ** 2, axis=1)) for U in br.profiles])
    assert np.max(np.abs((r2 - 2.0) ** 2 + br.param ** 2 - 0.64)) < 1e-6
    assert np.max(np.abs(br.period - 2 * math.pi / (1 + r2))) < 1e-6
    inner, outer = r2 < 2.0 - 0.05, r2 > 2.0 + 0.05
    assert np.all(br.n_unstable[inner] == 1) and np.all(br.n_unstable[outer] == 0)
    assert inner.any() and outer.any()


# ---------------------------------------------------------------- the Bautin normal form
# g = b1 + b2 r^2 - r^4, dg/d(r^2) = b2 - 2 r^2
_bautin_f, _bautin_jac = radial_form(lambda r2, p: p[0] + p[1] * r2 - r2 * r2,
                                     lambda r2, p: p[1] - 2.0 * r2)


def _bautin_jac_p(s, p):
    x, y = s
    r2 = x * x + y * y
    return np.array([[x, r2 * x], [y, r2 * y]])


def test_bautin_fold_by_hand_joins_both_sides() -> None:
    """The Bautin normal form r' = r (b1 + b2 r^2 - r^4) (angular speed 1 + r^2), b2 = 1: its
    fold of cycles is at b1 = -b2^2 / 4 = -0.25, r^2 = b2 / 2 = 0.5. A hand-made LPC point a
    little off it (the circle of r^2 = 0.45 at b1 = -0.25, not a solution) is corrected along
    the fold's tangent, and the branch runs both ways: the inner, unstable circles to the
    Hopf point at b1 = 0 (r -> 0) and the outer, stable ones to the window's end b1 = 0.5;
    the fold once, at the junction, at b1 = -0.25 (1e-6); every orbit on
    b1 + r^2 - r^4 = 0 (1e-6)."""
    from continuation import CyclePoint
    from continuation.collocation import CollocationMesh

    prob = FunctionProblem(_bautin_f, 2, ("b1", "b2"), (-0.25, 1.0), jac=_bautin_jac,
                           jac_p=_bautin_jac_p)
    mesh = CollocationMesh.uniform(20, 4)
    r = math.sqrt(0.45)
    U = np.column_stack([r * np.cos(2 * math.pi * mesh.nodes),
                         r * np.sin(2 * math.pi * mesh.nodes)])
    pt = CyclePoint(type="LPC", index=0, param_name="b1", param=-0.25,
                    p=np.array([-0.25, 1.0]), x=U[0].copy(), period=2 * math.pi / 1.45,
                    ncol=4, mesh=mesh.tau.copy(), profile=U, problem=prob)
    br = continuation(pt, settings=ContinuationSettings(p_min=-1.0, p_max=0.5, ds=0.02,
                                                        ds_max=0.05, max_steps=300),
                      direction="both")
    assert not br.closed
    lpcs = br.points("LPC")
    assert len(lpcs) == 1 and 0 < lpcs[0].index < br.param.size - 1
    assert lpcs[0].param == pytest.approx(-0.25, abs=1e-6)
    assert np.mean(np.sum(lpcs[0].profile ** 2, axis=1)) == pytest.approx(0.5, abs=1e-6)
    r2 = np.array([np.mean(np.sum(np.asarray(V) ** 2, axis=1)) for V in br.profiles])
    assert np.max(np.abs(br.param + r2 - r2 ** 2)) < 1e-6
    ends = sorted([br.param[0], br.param[-1]])
    assert ends[1] == pytest.approx(0.5, abs=1e-9)                 # the window's end
    assert abs(ends[0]) < 1e-3 and min(r2[0], r2[-1]) < 0.05        # at the Hopf point
    assert np.all(br.n_unstable[r2 < 0.45] == 1) and np.all(br.n_unstable[r2 > 0.55] == 0)


def test_locate_cycle_point_from_a_guess_off_the_line(problem, lpc_curve) -> None:
    """``locate_cycle_point`` from a curve point taken to another b (its orbit and a kept):
    the fold at that b, b1 = sqrt(b2) (1e-7), with no window given; a point of another
    type is refused."""
    from continuation import locate_cycle_point

    k = int(np.argmin(np.abs(lpc_curve.b - 1.0)))
    q = np.array([lpc_curve.a[k], 1.2])
    pt = locate_cycle_point(lpc_curve.point_at(k, p=q), ("b1", "b2"))
    assert pt.type == "LPC" and pt.p[1] == 1.2
    assert pt.param == pytest.approx(math.sqrt(1.2), abs=1e-7)
    import dataclasses
    with pytest.raises(ParameterError, match="not a 'EP' point"):
        locate_cycle_point(dataclasses.replace(lpc_curve.point_at(k), type="EP"),
                           ("b1", "b2"))


def test_a_curve_needs_two_different_parameters(lpc_curve, problem) -> None:
    """One parameter twice, or three, is refused with one line naming the call (the curves
    of the verb and locate_cycle_point share the check); a non-function g of radial_form too."""
    pt = lpc_curve.point_where("b2", 0.64, near=0.8)
    with pytest.raises(ParameterError, match="locate_cycle_point: the two parameters of a "
                                             "curve must differ"):
        locate_cycle_point(pt, ("b1", "b1"))
    with pytest.raises(ParameterError, match="locate_cycle_point: expected the two "):
        locate_cycle_point(pt, ("b1", "b2", "b1"))
    with pytest.raises(ParameterError, match="continuation: the two parameters of a curve "
                                             "must differ"):
        continuation(pt, ("b2", "b2"))
    with pytest.raises(TypeError, match="radial_form: g must be a function"):
        radial_form(3.0)
