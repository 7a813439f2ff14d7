"""A cycle branch that jumped onto another family in one continuation step (a defect, fixed
by the driver's check of a sharply turning step by two half steps).

mu = 22 deg, Fz = 468750 N - a slice of ``mlg-shimmy diagram --mu 22 --slices 16`` (20 mesh
intervals, V continued up to 3 x 350 m/s, the slices' largest step 350/40 m/s). Straight
rolling has Hopf points at about 1.92, 8.83, 229.1 and 614.1 m/s. The branches from 8.83 and
from 614.1 m/s are one branch seen from its two ends: both pass the torus points at 10.22,
115.5 and 216.4 m/s. Continued from 8.83 m/s it turns at its fold (LPC) at 8.40 m/s; continued
down from 614.1 m/s in steps of 8.75 (the largest step) it must reach the same fold and end at
the Hopf point at 8.83 m/s. Its step from V = 9.31 m/s (7 of 8 Newton iterations, a tangent
turned by 55.6 degrees, under the driver's 60-degree bound) used to land at V = 1.73 m/s on
the orbits born at 1.92 m/s and follow them down to the window's end. Two half steps from
9.31 m/s do not end there (``palc._check_by_half_steps``): the step is rejected and retried
shorter, and the branch turns at its fold.

Two independent continuations are compared (no stored values): the fold and the Hopf end of
the branch from 614.1 m/s against the fold of the branch from 8.83 m/s and the Hopf point of
the straight-rolling scan.
"""

from __future__ import annotations

import pytest

from analyses.diagram2d import _slice_job
from gear.parameters import Parameters


@pytest.fixture(scope="module")
def slice_22():
    return _slice_job((Parameters(mu=22.0).to_dict(), 468750.0, 0.05, 350.0, 1050.0, 20, True))


def _from_hopf(d, lo: float, hi: float):
    (br,) = [b for b in d.branches if b.special_points[0].type == "H"
             and lo < b.special_points[0].param < hi]
    return br


def test_slice_has_the_two_ends_of_one_branch(slice_22) -> None:
    """The set-up the defect needs (passes): Hopf points near 8.83 and 614.1 m/s, both
    branches with the torus points at 115.5 and 216.4 m/s (within 1e-6 relative: the same
    orbits located from either side)."""
    hopf = sorted(h.param for h in slice_22.hopf.hopf)
    assert len(hopf) == 4 and hopf[1] == pytest.approx(8.83, abs=0.01)
    assert hopf[3] == pytest.approx(614.1, abs=0.1)
    low, high = _from_hopf(slice_22, 8.0, 9.0), _from_hopf(slice_22, 600.0, 700.0)
    for v in (115.5, 216.4):
        a = [s.param for s in low.special_points if s.type == "TR" and abs(s.param - v) < 1]
        b = [s.param for s in high.special_points if s.type == "TR" and abs(s.param - v) < 1]
        assert len(a) == len(b) == 1 and b[0] == pytest.approx(a[0], rel=1e-6)


def test_branch_from_beyond_the_window_turns_at_its_fold(slice_22) -> None:
    """Continued from 614.1 m/s the branch meets the fold of the branch from 8.83 m/s (within
    1e-4 m/s) and ends at the Hopf point 8.83 m/s (1e-3 m/s); it never goes below the fold."""
    low, high = _from_hopf(slice_22, 8.0, 9.0), _from_hopf(slice_22, 600.0, 700.0)
    (fold,) = [s.param for s in low.special_points if s.type == "LPC"]
    h = sorted(h.param for h in slice_22.hopf.hopf)[1]
    assert float(high.param.min()) > fold - 1e-4
    lpc = [s.param for s in high.special_points if s.type == "LPC"]
    assert len(lpc) == 1 and lpc[0] == pytest.approx(fold, abs=1e-4)
    assert high.special_points[-1].type == "H"
    assert high.special_points[-1].param == pytest.approx(h, abs=1e-3)
