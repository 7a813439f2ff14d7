"""The two unresolved faces of the atlas's 16-slice panels at mu = 22 and 40 deg (issue 28):
an isola the LPC-curve crossing could not start (its orbit guess is a fold orbit, whose
correction at fixed V next to the fold fails), and a stable orbit that a slice missed and
whose bounding point lies between two slices. Each checked against a simulation."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import analyses.diagram2d as d2
from continuation import OrbitGuess, Window, continuation
from reduced_model import Parameters, simulate
from reduced_model.problem import MLGProblem

WINDOW = Window(0.05, 350.0, 0.0, 1e6)
DATA = Path(__file__).resolve().parent / "data" / "lpc_crossing_mu40.npz"


def test_isola_at_an_lpc_crossing_is_started_from_its_fold_orbit() -> None:
    # mu = 40 deg, Fz = 2.8125e5 N (a slice of the 16): an LPC curve crosses it at V = 6.23
    # and 58.5 m/s (the folds of a psi-shimmy isola no Hopf point of the slice reaches). A
    # simulation at 17.6 m/s from psi + 5 deg settles on psi-shimmy of 12.2 deg at 10.47 Hz
    # (and from beta + 2 deg on beta-shimmy: both stable). The fold orbit of that isola, as
    # the crossing hands it over, was corrected at fixed V neither at the fold nor 1 or 3 %
    # from it (a singular Jacobian at the fold); it is now located on the slice on the LPC
    # system and the isola continued from the fold along its tangent, and it is the
    # simulated one
    params = Parameters(mu=40.0)
    prob = MLGProblem(params)
    Fz, V = 281250.0, 17.6
    run = simulate(params, V, Fz, 30.0, init={"psi": 5.0}, sample_rate=2000.0)
    ss = run.window(25.0, 30.0)
    assert ss.dominant_dof == "psi" and ss.amplitude_trend == pytest.approx(1.0, abs=1e-2)
    m = run.t >= 28.0
    guess = OrbitGuess.from_samples(prob, run.t[m], run.x[m], prob.with_values(V=V, Fz=Fz),
                                    "V")
    st = d2.window_settings(d2.FILL_CYCLES, 0.05, 350.0, ntst=d2.FILL_NTST, ncol=4)
    br = continuation(guess, settings=st.replace(p_max=V + 1.0), direction=-1)
    fold = [s for s in br.special_points if s.type == "LPC"]
    assert fold and fold[0].param == pytest.approx(6.23, abs=0.05)
    # the point of the atlas's LPC curve next to the slice (25 intervals, at 6.235 m/s,
    # 2.816e5 N), as the crossing hands it over: saved from the 16-slice atlas panel at
    # mu = 40 deg (Diagram2D.lpc_curves[0], analyses.diagram2d._lpc_crossings)
    z = np.load(DATA)
    assert float(z["v_cross"]) == pytest.approx(fold[0].param, abs=0.02)
    crossing = (float(z["v_cross"]), float(z["v"]), float(z["period"]), z["mesh"],
                int(z["ncol"]), z["profile"])
    job = (params.to_dict(), Fz, [], [crossing], WINDOW, 20, ())
    branches, _, notes = d2._fill_job(job)
    assert len(branches) == 1 and not notes
    (isola,) = branches
    # started at the fold itself (located on the slice, then left along its tangent): the
    # isola's first point is its LPC point, the fold of the branch from the simulation
    assert isola.special_points[0].type == "LPC" and isola.special_points[0].index == 0
    assert isola.param[0] == pytest.approx(fold[0].param, abs=1e-3)
    assert isola.closed
    assert any(t == "psi" and a < V < b for a, b, t in isola.stable_intervals())
    # the stable orbits either side of V, interpolated to it
    v, ok = np.asarray(isola.param), np.asarray(isola.stable) & (np.array(list(isola.dominant_dof)) == "psi")
    lo = int(np.argmax(np.where(ok & (v <= V), v, -np.inf)))
    hi = int(np.argmin(np.where(ok & (v >= V), v, np.inf)))
    assert v[lo] <= V <= v[hi] and v[hi] - v[lo] < 3.0
    s = (V - v[lo]) / (v[hi] - v[lo])
    psi = (1 - s) * isola.observable("psi")[lo] + s * isola.observable("psi")[hi]
    freq = (1 - s) / isola.period[lo] + s / isola.period[hi]
    assert psi == pytest.approx(ss.psi_max_deg, rel=0.02)
    assert freq == pytest.approx(ss.dominant_freq_hz["psi"], rel=0.01)



def test_a_branch_bridged_onto_a_slice_is_bridged_on_to_the_next() -> None:
    # mu = 22 deg, the face inside a closed torus curve at V 9-68 m/s, Fz 3.2-5.05e5 N: the
    # slice at 4.6875e5 N has stable beta-shimmy there, those at 4.0625e5 and 3.4375e5 N
    # none. The first round bridges it onto 4.0625e5 N; the samples of that slice then have
    # it and those of 3.4375e5 N do not, so a second round continues the bridged orbit on
    # to 3.4375e5 N: it arrives stable, and its branch has stable beta-shimmy at the
    # face's sample (47.9 m/s), where a simulation from beta + 2 deg settles on beta-shimmy
    # of the same amplitude and frequency (and from psi + 5 deg on psi-shimmy: both stable)
    params = Parameters(mu=22.0)
    prob = MLGProblem(params)
    job = (params.to_dict(), 0.0, 0.05, 350.0, 1050.0, 20, True)
    upper, middle, lower = (d2._slice_job((*job[:1], fz, *job[2:]))
                            for fz in (468750.0, 406250.0, 343750.0))
    for d in (middle, lower):
        assert not any(t == "beta" for _, _, t in d.stable_intervals())
    st = d2.window_settings(d2.FILL_CYCLES, 0.05, 350.0, ntst=d2.FILL_NTST, ncol=4)
    first = d2._bridge(prob, upper, 20.53, 468750.0, 406250.0, "beta", st)
    assert first is not None
    middle = dataclasses.replace(middle, branches=tuple(middle.branches) + (first,),
                                 origins=tuple(middle.origins) + ("bridged",))
    # the same orbit bridged again onto that slice arrives on the branch it now has: not a
    # branch the slice missed, so none is started (and the branch it is on is named)
    already: list = []
    assert d2._bridge(prob, upper, 20.53, 468750.0, 406250.0, "beta", st, target=middle,
                      already=already) is None
    assert [origin for origin, _ in already] == ["bridged"]
    assert first.param.min() <= already[0][1] <= first.param.max()
    V = 47.89
    second = d2._bridge(prob, middle, V, 406250.0, 343750.0, "beta", st)
    assert second is not None
    assert any(t == "beta" and a < V < b for a, b, t in second.stable_intervals())
    v, ok = np.asarray(second.param), np.asarray(second.stable)
    k = int(np.argmin(np.where(ok, np.abs(v - V), np.inf)))
    Vk, T = float(v[k]), float(second.period[k])
    assert abs(Vk - V) < 5.0
    run = simulate(params, Vk, 343750.0, 30.0, init={"beta": 2.0}, sample_rate=2000.0)
    ss = run.window(25.0, 30.0)
    assert ss.dominant_dof == "beta"
    assert ss.beta_tilde_max_mm == pytest.approx(second.observable("beta")[k], rel=0.03)
    assert ss.dominant_freq_hz["beta"] == pytest.approx(1.0 / T, rel=0.01)
    other = simulate(params, Vk, 343750.0, 30.0, init={"psi": 5.0}, sample_rate=2000.0)
    assert other.window(25.0, 30.0).dominant_dof == "psi"



def test_a_bridge_that_meets_a_torus_point_seeds_its_curve() -> None:
    # mu = 22 deg: the stable delta-shimmy orbit of the slice at 4.6875e5 N near 21.35 m/s,
    # continued in Fz towards 4.0625e5 N (whose slice has no stable delta-shimmy there),
    # loses its stability at a torus point near 4.34e5 N: that point is handed back as a
    # seed of the torus curve (as a point in V), and no branch is bridged. Simulations from
    # that orbit stay on delta-shimmy above the point and leave it below
    params = Parameters(mu=22.0)
    prob = MLGProblem(params)
    upper = d2._slice_job((params.to_dict(), 468750.0, 0.05, 350.0, 1050.0, 20, True))
    st = d2.window_settings(d2.FILL_CYCLES, 0.05, 350.0, ntst=d2.FILL_NTST, ncol=4)
    seeds: list = []
    assert d2._bridge(prob, upper, 21.35, 468750.0, 406250.0, "delta", st,
                      seeds=seeds) is None
    assert len(seeds) == 1
    fz, sp = seeds[0]
    assert sp.type == "TR" and sp.param_name == "V"
    assert sp.param == pytest.approx(float(sp.p[prob.index("V")]))
    assert float(sp.p[prob.index("Fz")]) == pytest.approx(fz)
    assert 406250.0 < fz < 468750.0
    c = continuation(sp, ("V", "Fz"), problem=prob, direction="both",
                     settings=d2.ContinuationSettings(window=WINDOW, ds_max=d2.CURVE_DS_MAX,
                                                      max_steps=6))
    assert c.a.size > 3
    x0 = sp.profile[0]
    for f, kept in ((fz + 2e4, True), (fz - 2e4, False)):
        run = simulate(params, sp.param, f, 120.0, x0=x0, init={}, sample_rate=1000.0)
        assert (run.window(110.0, 120.0).dominant_dof == "delta") is kept
