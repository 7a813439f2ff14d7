"""The driver's check of a sharply turning step by two half steps (``palc._check_by_half_steps``)
on a curve with a known answer: the unit circle x^2 + p^2 = 1 beside the circle of radius 1.3.

F(x, p) = (r^2 - 1)(r^2 - 1.3^2), r^2 = x^2 + p^2, continued from (1, 0) along the unit circle
in steps of 0.8 (one turns the tangent by asin(0.8) = 53 degrees, under the driver's
60-degree bound). On the step's hyperplane (0.8 along the tangent) Newton's method from the
prediction converges to the outer circle (height 1.025 against the unit circle's 0.6, the
prediction at 1): without the check the branch jumps onto it, with a tangent turned by 38
degrees. Two half steps end on the unit circle, 0.42 from that point: the step is rejected and
retried shorter. A single circle (nothing to jump to) gets the same points with and without
the check: a sharp turn alone is not rejected.
"""

from __future__ import annotations

import numpy as np
import pytest

from continuation import ContinuationSettings
from continuation import palc as palc_module
from continuation.palc import PALCProblem, palc

R_OUT = 1.3


def _circles(two: bool) -> PALCProblem:
    def residual_jacobian(y):
        x, p = y
        r2 = x * x + p * p
        if two:
            F = (r2 - 1.0) * (r2 - R_OUT ** 2)
            dF = (r2 - R_OUT ** 2) + (r2 - 1.0)                  # d F / d r2
        else:
            F = r2 - 1.0
            dF = 1.0
        return np.array([F]), np.array([[2.0 * x * dF, 2.0 * p * dF]])

    def solve(DF, t, rhs):
        return np.linalg.solve(np.vstack([DF, t]), rhs)

    return PALCProblem(residual_jacobian=residual_jacobian, solve=solve, weights=np.ones(2),
                       param_index=1)


def _run(prob: PALCProblem, steps: int = 8):
    settings = ContinuationSettings(p_min=-10.0, p_max=10.0, ds=0.8, ds_max=0.8, ds_min=1e-6,
                                    max_steps=steps, newton_tol=1e-12).resolved("equilibria")
    return palc(prob, np.array([1.0, 0.0]), np.array([0.0, 1.0]), settings)


def _radii(res) -> np.ndarray:
    return np.array([np.hypot(*pt.y) for pt in res.points])


def test_a_step_onto_the_other_circle_is_rejected(monkeypatch) -> None:
    res = _run(_circles(True))
    r = _radii(res)
    assert len(r) == 9 and np.all(np.abs(r - 1.0) < 1e-10)
    # the points go round the unit circle (its angle grows at every step)
    angle = np.unwrap([np.arctan2(pt.y[1], pt.y[0]) for pt in res.points])
    assert np.all(np.diff(angle) > 0.1)
    # without the check the same run jumps onto the outer circle (the test's premise)
    monkeypatch.setattr(palc_module, "_check_by_half_steps", lambda *a, **k: None)
    r_unchecked = _radii(_run(_circles(True)))
    assert np.any(np.abs(r_unchecked - R_OUT) < 1e-10)


def test_a_sharp_turn_on_a_single_curve_is_kept(monkeypatch) -> None:
    checked = _run(_circles(False))
    monkeypatch.setattr(palc_module, "_check_by_half_steps", lambda *a, **k: None)
    unchecked = _run(_circles(False))
    assert len(checked.points) == len(unchecked.points) == 9
    for a, b in zip(checked.points, unchecked.points):
        assert np.array_equal(a.y, b.y)
    # each step of ds along the tangent lands at the angle asin(ds) further on the unit circle
    # (a chord of 2 sin(asin(ds) / 2)); the steps are 0.8, then 0.56 (the step control after
    # six Newton iterations), each turning the tangent by more than the check's 30 degrees
    ds = np.array([pt.ds for pt in checked.points[1:]])
    chords = [np.linalg.norm(b.y - a.y) for a, b in zip(checked.points, checked.points[1:])]
    assert ds[0] == 0.8 and np.all(np.degrees(np.arcsin(ds)) > 30.0)
    assert chords == pytest.approx(2.0 * np.sin(np.arcsin(ds) / 2.0), rel=1e-9)
