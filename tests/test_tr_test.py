"""The torus (TR) test of cycle branches: its sign follows the complex pairs that cross the
unit circle and does not change where two real multipliers become a pair (which once hid a
crossing in the same step: the mu = 22 deg, Fz = 468750 N slice's branch from 229 m/s)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from continuation import cycles


def _tests(mu) -> np.ndarray:
    mu = np.asarray(mu, dtype=np.complex128)
    tv = np.empty(4)
    cycles._cycle_tests_into(mu, 0.0, tv)
    py = cycles._cycle_tests(mu, 0.0)
    assert np.array_equal(tv, py)                 # the compiled and the Python test agree
    return tv


def test_two_reals_becoming_a_pair_do_not_change_the_tr_sign() -> None:
    """Two real multipliers inside the circle meet at 0.95 and leave it as 0.95 +- 0.03i:
    the TR test keeps its sign and is continuous there (their product is the pair's
    |mu|^2); PD and BP are unchanged."""
    base = [1.0, -0.2 + 0.5j, -0.2 - 0.5j, 0.1]
    before = _tests(base + [0.94, 0.96])
    meet = _tests(base + [0.95, 0.95])
    after = _tests(base + [0.95 + 0.03j, 0.95 - 0.03j])
    assert np.sign(before[1]) == np.sign(meet[1]) == np.sign(after[1]) != 0
    assert after[1] == pytest.approx(math.tanh((0.95 ** 2 + 0.03 ** 2 - 1) / 0.02)
                                     * math.tanh((0.25 + 0.04 - 1) / 0.02), rel=1e-12)
    assert abs(meet[1] - before[1]) < 0.01


def test_a_crossing_in_the_same_step_as_a_merge_changes_the_sign() -> None:
    """The measured step of that branch (V 0.0796 -> 0.05 m/s): the pair -0.189 +- 0.978i
    (|mu| 0.996) leaves the circle (-0.189 +- 0.984i, 1.0016) while 0.8945 and 0.9638 become
    0.971 +- 0.022i. The TR test changes sign once (the crossing); the product over the
    complex pairs alone did not."""
    prev = [-0.1888 + 0.978j, -0.1888 - 0.978j, 0.0171 + 0.0443j, 0.0171 - 0.0443j, 0.8945,
            0.9638, 1.0]
    new = [-0.1891 + 0.9836j, -0.1891 - 0.9836j, 0.0076 + 0.0021j, 0.0076 - 0.0021j,
           0.9709 + 0.0222j, 0.9709 - 0.0222j, 1.0]
    assert _tests(prev)[1] * _tests(new)[1] < 0
    old = [math.prod(math.tanh((abs(z) - 1) / 0.01) for z in m if z.imag > 1e-7)
           for m in (prev, new)]
    assert old[0] * old[1] > 0
    assert cycles._circle_crossed(np.array(prev), np.array(new))


def test_reciprocal_real_multipliers_change_the_sign_but_are_no_torus() -> None:
    """A neutral saddle (0.5 and 2 become 0.5 and 2.1 through 0.5 x 2 = 1) changes the TR
    sign, but no complex multiplier crosses the circle: the branch's event filter skips it."""
    a = [1.0, 0.49, 2.0, 0.1 + 0.2j, 0.1 - 0.2j]
    b = [1.0, 0.51, 2.0, 0.1 + 0.2j, 0.1 - 0.2j]
    assert _tests(a)[1] * _tests(b)[1] < 0
    assert not cycles._circle_crossed(np.array(a), np.array(b))


def test_the_slice_branch_finds_the_torus_point_at_the_window_end() -> None:
    """mu = 22 deg, Fz = 468750 N (``diagram --mu 22 --slices 16``): the branch from the Hopf
    point at 229.1 m/s ends at the window's 0.05 m/s with 2 unstable multipliers after none;
    the torus point in that last step is located (0.059 m/s) with a complex pair on the unit
    circle (to the event tolerance), not missed."""
    from analyses.diagram2d import _slice_job
    from gear.parameters import Parameters

    d = _slice_job((Parameters(mu=22.0).to_dict(), 468750.0, 0.05, 350.0, 1050.0, 20, True))
    (br,) = [b for b in d.branches if b.special_points[0].type == "H"
             and 200.0 < b.special_points[0].param < 260.0]
    nun = np.asarray(br.n_unstable)
    assert nun[-1] == 2 and nun[-2] == 0
    tr = [s for s in br.special_points if s.type == "TR" and s.param < 0.0796]
    assert len(tr) == 1 and 0.05 < tr[0].param < 0.0796
    mu = np.asarray(tr[0].multipliers)
    assert np.min(np.abs(np.abs(mu[np.abs(mu.imag) > 1e-3]) - 1.0)) < 1e-4
