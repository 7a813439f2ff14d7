"""Orbits of unknown stability and period-doubling curves behind the unresolved faces of the
atlas at mu = 24 deg (issue 28): the multipliers of orbits through the tyre kink pass their
accuracy check only on a mesh 4 or 8 times finer, and a PD point that bounds a stable
interval has its curve followed (on a finer mesh where 25 intervals fail)."""

from __future__ import annotations

import numpy as np
import pytest

from analyses.diagram2d import CURVE_FINE_NTST, _slice_job
from continuation import ContinuationSettings, Window, continuation
from continuation.cycles import TRIVIAL_TOL
from reduced_model import Parameters, simulate
from reduced_model.problem import MLGProblem

MU, FZ = 24.0, 906250.0          # the atlas slice of the 16 at mu = 24 deg
WINDOW = Window(0.05, 350.0, 0.0, 1e6)


@pytest.fixture(scope="module")
def slice24():
    """The slice as the diagram computes it (NTST 20, no isola search)."""
    return _slice_job((Parameters(mu=MU).to_dict(), FZ, 0.05, 350.0, 1050.0, 20, True))


def _branch_from_hopf_near(d, v: float):
    return min(d.branches, key=lambda br: min(abs(s.param - v) for s in br.special_points
                                              if s.type == "H") if any(
        s.type == "H" for s in br.special_points) else np.inf)


@pytest.mark.slow
def test_orbits_through_the_kink_have_known_stability(slice24) -> None:
    # before: 15 of its 150 orbits (V 90-138 m/s) failed the check on 20 intervals and on
    # 40 (trivial multiplier 2-12e-2 from 1; the refinement stopped at the first mesh not
    # twice better); on 80 or 160 they pass
    br = _branch_from_hopf_near(slice24, 1.28)
    assert np.all(br.n_unstable >= 0)
    assert np.all(br.trivial_error <= TRIVIAL_TOL)
    # one stable run from the beta-shimmy of low speeds through those orbits to the fold
    # at 189 m/s (its orbits turn from beta- to psi-dominated on the way, near 125 m/s)
    assert any(a < 90.0 and b > 185.0 for a, b, _ in br.stable_intervals())
    dof = {br.dominant_dof[k] for k in np.flatnonzero(br.stable & (br.param > 20.0))}
    assert dof == {"beta", "psi"}


@pytest.mark.slow
def test_an_orbit_checked_on_the_finer_mesh_is_stable_in_simulation(slice24) -> None:
    # the orbit at V ~ 116 m/s, stable by its refined multipliers: a simulation started 10 %
    # off it (every state scaled) returns to its amplitude
    br = _branch_from_hopf_near(slice24, 1.28)
    k = int(np.argmin(np.where(br.stable, np.abs(br.param - 116.0), np.inf)))
    assert abs(br.param[k] - 116.0) < 5.0
    V, T = float(br.param[k]), float(br.period[k])
    run = simulate(Parameters(mu=MU), V, FZ, 200 * T, x0=1.1 * br.profiles[k][0], init={},
                   sample_rate=2000.0)
    ss = run.window(190 * T, 200 * T)
    assert ss.psi_max_deg == pytest.approx(br.observable("psi")[k], rel=0.03)


@pytest.mark.slow
def test_pd_curve_followed_on_the_finer_mesh(slice24) -> None:
    # the PD point of the delta-shimmy branch near V = 98.5 m/s bounds a stable interval; its
    # curve on 25 intervals fails within 0.05 window units both ways, on CURVE_FINE_NTST it
    # reaches the window's top edge (Fz = 1e6 N) and runs down past Fz = 8.7e5 N
    pd = [s for br in slice24.branches for s in br.special_points
          if s.type == "PD" and 90.0 < s.param < 110.0]
    assert len(pd) == 1
    c = continuation(pd[0], ("V", "Fz"), direction="both", problem=MLGProblem(Parameters(mu=MU)),
                     settings=ContinuationSettings(window=WINDOW, ds_max=0.01,
                                                   ntst=CURVE_FINE_NTST, max_steps=1500))
    assert c.b.max() > 0.99e6 and c.b.min() < 8.7e5
    assert np.all(np.diff(c.a) ** 2 / 350.0 ** 2 + np.diff(c.b) ** 2 / 1e12 < 0.045 ** 2)


@pytest.mark.slow
def test_stable_orbit_missed_by_a_slice_is_bridged_from_its_neighbour() -> None:
    # the atlas at mu = 24: the slice at Fz = 4.6875e5 N has stable beta-shimmy over almost
    # the whole window, the one at 4.0625e5 none, and no curve between (a face of two
    # samples, unresolved). The beta orbit near V = 233 m/s continued in Fz at its V
    # stays stable down to 4.0625e5 N with no special point: the lower slice missed that
    # branch. Started there, it has stable beta-shimmy orbits near 236 m/s, and a
    # simulation from one (10 % off) returns to it
    from analyses.diagram2d import FILL_NTST, _bridge
    from analyses.steps import FILL_CYCLES, window_settings

    params = Parameters(mu=MU)
    upper = _slice_job((params.to_dict(), 468750.0, 0.05, 350.0, 1050.0, 20, True))
    lower = _slice_job((params.to_dict(), 406250.0, 0.05, 350.0, 1050.0, 20, True))
    assert not any(t == "beta" and a < 236.0 < b for a, b, t in lower.stable_intervals())
    settings = window_settings(FILL_CYCLES, 0.05, 350.0, ntst=FILL_NTST, ncol=4)
    br = _bridge(MLGProblem(params), upper, 233.0, 468750.0, 406250.0, "beta", settings)
    assert br is not None
    assert any(t == "beta" and a < 236.0 < b for a, b, t in br.stable_intervals())
    k = int(np.argmin(np.where(br.stable, np.abs(br.param - 236.0), np.inf)))
    V, T = float(br.param[k]), float(br.period[k])
    run = simulate(params, V, 406250.0, 200 * T, x0=1.1 * br.profiles[k][0], init={},
                   sample_rate=2000.0)
    ss = run.window(190 * T, 200 * T)
    assert ss.dominant_dof == "beta"
    assert ss.psi_max_deg == pytest.approx(br.observable("psi")[k], rel=0.03)
