"""The report's Hopf-curve check off the defaults: every Hopf point of the reference's Fz
slices is found on the model's own curves and corrected onto them.

``report --param c_psi=600 --rho 5`` (docs/report.md's example) failed two of these checks
at mu = 0: the Hopf point at (302 m/s, 4e5 N) seeded a curve that was dropped because its
middle point lay on another curve (the curves meet there), and the point at (9.212 m/s,
6e5 N) lies on a curve whose computed points are 2.6 m/s apart there (the curve runs almost
along Fz = const), so Newton from the nearest computed point did not converge. The
reference model against its own curves: the corrected V equals the slice's Hopf point to
rounding (the same Hopf defining system solved twice).
"""

from __future__ import annotations

import math

import pytest

from comparison.diagrams import DIAGRAM_CURVES, curve_outcome
from comparison.metrics import REFERENCE_MODEL
from gear.parameters import Parameters


@pytest.mark.parametrize("spec", DIAGRAM_CURVES, ids=lambda s: f"mu{s.mu:g}")
def test_every_hopf_point_is_corrected_onto_the_curves_off_the_defaults(spec) -> None:
    # (the paper's equations are a model-form comparison without a verdict: their Hopf
    # points may lie off the reference's by O(delta); not checked here)
    out = curve_outcome(REFERENCE_MODEL, spec, base=Parameters(c_psi=600.0, rho=5.0))
    assert out.status == "completed", out.message
    assert out.checks
    for c in out.checks:
        assert math.isfinite(c.V_curve), c
        assert c.V_curve == pytest.approx(c.V, rel=1e-9), c
    if spec.mu == 0.0:
        # the two points of the failed report, now on the curves
        fz_v = {(c.Fz, round(c.V, 2)) for c in out.checks}
        assert (4e5, 301.99) in fz_v and (6e5, 9.21) in fz_v
