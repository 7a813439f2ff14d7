"""The model-form options side by side (docs/model.md, readings 2, 10 and 14).

Each option is compared with the default where it matters - mu = 24 deg (p = -1.22 deg,
straight rolling at delta = -2.9e-3 rad) and a side-stay inclination rho = 20 deg (p = 20 deg) -
and at mu = 0, rho = 0, where it must not matter: there p = 0 and straight rolling has
delta = 0, so the readings are the same equations at the linearisation (agreement to 1e-12
asserted; measured: bit-identical). The lower bounds at mu = 24 deg and rho = 20 deg sit a
factor 3 to 10 below the measured differences (stated per test): they make an option that
silently does nothing fail.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from analyses.bifurcation import hopf_points
from analyses.validation import hopf_velocity
from reduced_model import Parameters, linear_analysis, simulate
from analyses import validation as val

MODEL_MD = Path(__file__).resolve().parent.parent / "docs" / "model.md"

#: (V [m/s], Fz [N]) of the comparisons: the Fig. 14 point and the Fig. 7 point.
POINTS = {"mu24": (dict(mu=24.0), 30.0, 5e5), "rho20": (dict(mu=0.0, rho=20.0), 40.0, 2e5),
          "mu0": (dict(mu=0.0), 40.0, 2e5), "mu0-fig8": (dict(mu=0.0), 100.0, 4e5)}


def _distance(a: np.ndarray, b: np.ndarray) -> float:
    """Largest relative distance from an eigenvalue of a to the nearest one of b."""
    return max(float(np.min(np.abs(b - s)) / abs(s)) for s in a)


def _eigs(options: dict, point: str) -> np.ndarray:
    geo, V, Fz = POINTS[point]
    return linear_analysis(Parameters(**geo, **options), V, Fz).eigenvalues


@pytest.mark.parametrize("options,point,low", [
    # measured 1.1e-4 (mu = 24) and 5.9e-3 (rho = 20)
    (dict(psi_s="torsion"), "mu24", 3e-5), (dict(psi_s="torsion"), "rho20", 1e-3),
    # measured 5.7e-4 and 4.0e-6 (at mu = 0 straight rolling keeps delta = 0; what is left
    # is the coupling c' M_psi, M_psi = k_psi beta sin p != 0 for rho != 0)
    (dict(equations="lagrangian"), "mu24", 1e-4), (dict(equations="lagrangian"), "rho20", 1e-6),
])
def test_option_moves_the_eigenvalues_where_it_matters(options: dict, point: str,
                                                       low: float) -> None:
    assert _distance(_eigs(options, point), _eigs({}, point)) > low


@pytest.mark.parametrize("options", [dict(psi_s="torsion"), dict(equations="lagrangian"),
                                     dict(beta_pivot="origin")])
@pytest.mark.parametrize("point", ["mu0", "mu0-fig8"])
def test_options_agree_at_mu0(options: dict, point: str) -> None:
    assert _distance(_eigs(options, point), _eigs({}, point)) < 1e-12


@pytest.mark.parametrize("point", ["mu24", "rho20"])
def test_beta_pivot_changes_the_reported_deflection_only(point: str) -> None:
    """The pivot of P_0 is output only (the equations use differences of points): straight
    rolling and its eigenvalues are identical to the last bit where the other options move
    them (the small-angle beta~ of each pivot: tests/test_parameters.py)."""
    geo, V, Fz = POINTS[point]
    a = linear_analysis(Parameters(**geo, beta_pivot="origin"), V, Fz)
    b = linear_analysis(Parameters(**geo), V, Fz)
    np.testing.assert_array_equal(a.eigenvalues, b.eigenvalues)
    np.testing.assert_array_equal(a.equilibrium.x, b.equilibrium.x)


def test_fig7_beta_tilde_by_pivot() -> None:
    """Fig. 7's passive beta~ (0.0248 mm about P_beta, 0.0074 mm about the origin): the ratio
    is L_delta / L_beta = 0.3 to 1e-3 - the beta motion dominates beta~ - and the orbit is the
    same (psi amplitude identical)."""
    runs = {pv: simulate(Parameters(beta_pivot=pv), 40.0, 2e5, 30.0).steady_state()
            for pv in ("P_beta", "origin")}
    assert runs["origin"].psi_amplitude_deg == runs["P_beta"].psi_amplitude_deg
    ratio = runs["origin"].beta_tilde_amplitude_mm / runs["P_beta"].beta_tilde_amplitude_mm
    assert ratio == pytest.approx(0.3, rel=1e-3)


@pytest.mark.parametrize("options,geo,Fz,index,expect", [
    # the torsion reading moves the first Hopf point of rho = 20 deg from 4.2710 to 4.1993 m/s;
    # the Lagrangian equations move the first of mu = 24 deg, Fz = 5e5 from 2.7222 to 2.7792
    # m/s, the multibody model's value (docs/multibody.md: 2.779)
    (dict(psi_s="torsion"), dict(mu=0.0, rho=20.0), 2e5, 0, 4.1993),
    (dict(equations="lagrangian"), dict(mu=24.0), 5e5, 0, 2.7792),
])
def test_continuation_follows_the_option(options: dict, geo: dict, Fz: float, index: int,
                                         expect: float) -> None:
    """Hopf points found by the continuation engine (MLGProblem's kernels) with an option set
    are where the leading eigenvalues of linear_analysis with that option cross the axis, and
    not where the default's do."""
    p = Parameters(**geo, **options)
    h = hopf_points(p, Fz).hopf[index]
    V = hopf_velocity(h)
    assert V == pytest.approx(expect, abs=1e-4)

    def growth(prm: Parameters, v: float) -> float:
        modes = linear_analysis(prm, v, Fz).oscillatory_modes()
        return min(modes, key=lambda m: abs(m.freq_hz - h.freq_hz)).growth_rate

    assert growth(p, V * (1 - 1e-4)) * growth(p, V * (1 + 1e-4)) < 0
    default = Parameters(**geo)
    assert growth(default, V * (1 - 1e-4)) * growth(default, V * (1 + 1e-4)) > 0


def test_readings_table_cheap_rows_are_current() -> None:
    """The first rows of docs/model.md's table of readings, recomputed for every option."""
    bad = val.reading_mismatches(MODEL_MD.read_text(encoding="utf-8"),
                                 val.reading_values(("cheap",)))
    assert not bad, ("docs/model.md's readings table is stale (run `mlg-shimmy validate "
                     "--readings`):\n" + "\n".join(bad))
