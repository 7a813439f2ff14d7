"""The two unresolved faces of the atlas's 16-slice panels at mu = 22 and 40 deg (issue 28):
an isola the LPC-curve crossing could not start (its orbit guess is a fold orbit, whose
correction at fixed V next to the fold fails), and a stable orbit that a slice missed and
whose bounding point lies between two slices. Each checked against a simulation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import analyses.diagram2d as d2
from continuation import OrbitGuess, Window, continuation
from continuation.collocation import CollocationMesh
from reduced_model import Parameters, simulate
from reduced_model.problem import MLGProblem

WINDOW = Window(0.05, 350.0, 0.0, 1e6)
DATA = Path(__file__).resolve().parent / "data" / "lpc_crossing_mu40.npz"


def test_isola_at_an_lpc_crossing_is_started_from_its_fold_orbit(monkeypatch) -> None:
    # mu = 40 deg, Fz = 2.8125e5 N (a slice of the 16): an LPC curve crosses it at V = 6.23
    # and 58.5 m/s (the folds of a psi-shimmy isola no Hopf point of the slice reaches). A
    # simulation at 17.6 m/s from psi + 5 deg settles on psi-shimmy of 12.2 deg at 10.47 Hz
    # (and from beta + 2 deg on beta-shimmy: both stable). The fold orbit of that isola, as
    # the crossing hands it over, is corrected at fixed V neither at the fold nor 1 or 3 %
    # from it; from 10-20 % inside it is, and the isola is the simulated one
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
    monkeypatch.setattr(d2, "FILL_OFFSETS", d2.FILL_OFFSETS[:5])    # 0, +-1, +-3 %
    assert d2._fill_job(job)[0] == []
    monkeypatch.undo()
    branches, _, notes = d2._fill_job(job)
    assert len(branches) == 1 and not notes
    (isola,) = branches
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
