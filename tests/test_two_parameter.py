"""Two-parameter diagrams in (V, Fz) (paper Figs. 10-12): Hopf, LPC and TR curves,
codimension-two points, the mu-transitions of the Hopf curves, and the stability regions,
checked against one-parameter continuation and time simulation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from analyses.atlas import atlas, panel_path
from analyses.bifurcation import bifurcation_diagram, hopf_points
import analyses.diagram2d as d2
from analyses.diagram2d import Diagram2D, two_parameter_diagram
from analyses.proximity import distance_to_curves
from reduced_model import Parameters, simulate

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def mu0() -> Diagram2D:
    return two_parameter_diagram(Parameters(mu=0.0), n_slices=12, workers=2)


@pytest.fixture(scope="module")
def hopf_only() -> dict[float, Diagram2D]:
    return {mu: two_parameter_diagram(Parameters(mu=mu), cycles=False, n_slices=24, workers=1)
            for mu in (7.0, 20.0, 21.0, 22.0, 23.0, 24.0)}


def _dist(curves, V, Fz, window) -> float:
    return distance_to_curves(curves, V, Fz, window.scales)


def test_mu0_hopf_curves_through_one_parameter_hopf_points(mu0) -> None:
    for Fz in (2e5, 4e5):
        for h in hopf_points(Parameters(mu=0.0), Fz).hopf:
            # 1e-3 of the window = 0.35 m/s or 1 kN: the curves are sampled every ~1 %
            assert _dist(mu0.hopf_curves, h.param, Fz, mu0.window) < 1e-3, (h.param, Fz)


def test_mu0_codimension_two_points(mu0) -> None:
    # Fig. 10: a closed Hopf curve meets a second Hopf curve at two HH points; two DH points
    kinds = sorted(p.type for p in mu0.codim2)
    assert kinds == ["DH", "DH", "HH", "HH"]
    assert any(c.closed for c in mu0.hopf_curves)
    hh = sorted((p.a, p.b) for p in mu0.codim2 if p.type == "HH")
    assert hh[0][0] < 10 and hh[1][0] > 150          # one at low, one at high speed
    for p in mu0.codim2:
        assert p.located


def test_mu0_lpc_curves_emanate_from_dh_points(mu0) -> None:
    dh = [p for p in mu0.codim2 if p.type == "DH"]
    ends = [(c.a[k], c.b[k]) for c in mu0.lpc_curves for k in (0, -1)]
    for p in dh:
        d = min(math.hypot((p.a - a) / 350, (p.b - b) / 1e6) for a, b in ends)
        assert d < 0.02, (p.a, p.b, d)


def test_mu0_tr_curve_through_torus_points(mu0) -> None:
    d = bifurcation_diagram(Parameters(mu=0.0), 4e5, isolas=False, ntst=20)
    trs = [s.param for br in d.branches for s in br.special_points if s.type == "TR"]
    for v in (min(trs), 205.686):   # the torus points bounding the bistable interval
        assert _dist(mu0.tr_curves, v, 4e5, mu0.window) < 2e-3, v


def test_small_closed_torus_curve_at_mu90() -> None:
    # at mu = 90 deg the torus curve is a loop of about a tenth of the window (V 11-39 m/s,
    # Fz 101-231 kN), a dozen steps round: it is recognised as closed (not run round to the
    # step limit) and passes through the torus points of one-parameter branches
    d90 = two_parameter_diagram(Parameters(mu=90.0), n_slices=16, workers=2)
    assert [c.closed for c in d90.tr_curves] == [True]
    assert len(d90.tr_curves[0].a) < 100
    for Fz in (1.2e5, 1.6e5):
        d = bifurcation_diagram(Parameters(mu=90.0), Fz, isolas=False, ntst=20, labels=False)
        trs = [s.param for br in d.branches for s in br.special_points if s.type == "TR"]
        assert len(trs) == 2, (Fz, trs)     # the loop crosses the line twice
        for v in trs:
            # 5e-3 of the window: the loop's chords are ~3e-2 long
            assert _dist(d90.tr_curves, v, Fz, d90.window) < 5e-3, (Fz, v)


def test_region_boundaries_lie_on_curves(mu0) -> None:
    checks = [b for b in mu0.boundary if math.isfinite(b.distance)]
    assert len(checks) > 20
    hopf = [b.distance for b in checks if b.curve_type == "hopf"]
    assert max(hopf) < 2e-3
    close = np.mean([b.distance < 0.01 for b in checks])
    assert close > 0.85, sorted((b.distance, b.type, b.V, b.Fz) for b in checks)[-8:]


def test_region_samples_by_simulation(mu0) -> None:
    # inside a psi- and a delta-shimmy region: start on the predicted orbit, simulate 8 s
    samples = {}
    for sl in mu0.slices:
        for a, b, dof in sl.stable:
            if dof in ("psi", "delta") and b - a > 40 and dof not in samples:
                samples[dof] = (sl.Fz, 0.5 * (a + b))
    assert set(samples) == {"psi", "delta"}
    for dof, (Fz, V) in samples.items():
        d = bifurcation_diagram(Parameters(mu=0.0), Fz, isolas=False, ntst=20)
        best = None
        for br in d.branches:
            for k in range(br.param.size):
                if br.stable[k] and br.dominant_dof[k] == dof:
                    if best is None or abs(br.param[k] - V) < abs(best[0].param[best[1]] - V):
                        best = (br, k)
        br, k = best
        V_k = float(br.param[k])
        run = simulate(Parameters(mu=0.0), V_k, Fz, 8.0, x0=br.profiles[k][0], init={})
        ss = run.window(6.0, 8.0)
        assert ss.dominant_dof == dof and ss.settled
        assert ss.psi_max_deg == pytest.approx(br.observable("psi")[k], rel=0.02)


def _attractors(params: Parameters, V: float, Fz: float) -> set[str]:
    """What simulations from five starts at (V, Fz) settle on: 'none' (straight rolling) or a
    shimmy type. A run that has not settled after 16 s is continued for 16 s more."""
    starts = ({"psi": 0.2}, {"psi": 10.0}, {"delta": 3.0}, {"delta": 1.0}, {"psi": 3.0})
    out = set()
    for init in starts:
        run = simulate(params, V, Fz, 16.0, init=init, sample_rate=1000.0)
        ss = run.window(13.0, 16.0)
        if not ss.settled and ss.dominant_dof != "none" and ss.amplitude_trend > 0.8:
            run = simulate(params, V, Fz, 16.0, x0=run.x[-1], init={}, sample_rate=1000.0)
            ss = run.window(13.0, 16.0)
        decaying = ss.amplitude_trend < 0.8 or ss.dominant_dof == "none"
        out.add("none" if decaying else ss.dominant_dof)
    return out


def test_region_faces_reached_by_simulation(mu0) -> None:
    # the faces of the curves' arrangement, classified from the slices: simulations from
    # several starts at a face's sample reach exactly the face's stable states
    faces = [r for r in mu0.regions if r.status == "classified" and r.sample[0] < 220]
    assert sum(r.area for r in mu0.regions if r.status == "classified") > 0.75
    chosen = {}
    for r in sorted(faces, key=lambda r: -r.area):
        chosen.setdefault(r.label, r)
    assert {"straight", "psi", "delta+psi"} <= set(chosen)
    for label in ("straight", "psi", "delta+psi"):
        r = chosen[label]
        expected = set(r.shimmy) | ({"none"} if r.straight_stable else set())
        V, Fz = map(float, r.sample)
        assert _attractors(mu0.params, V, Fz) == expected, (label, V, Fz)


@pytest.fixture(scope="module")
def mu24_window() -> Diagram2D:
    # a second panel: mu = 24 deg, a window of low loads where straight rolling and psi-shimmy
    # share the plane
    return two_parameter_diagram(Parameters(mu=24.0), v_min=5.0, v_max=120.0, fz_min=1e5,
                                 fz_max=3.5e5, n_slices=6, workers=2)


def _same_panel(d: Diagram2D, ref: dict) -> None:
    """d has ref's codimension-two points (to 1e-6 of the window) and, for each reference
    curve, a curve of the same kind that passes through all of it (to 2e-3 of the window),
    its ends included: the same curves, ending where they ended, or further. The end of a
    fold or torus curve at a degenerate or double Hopf point is where its orbits fell below
    3 % of the largest amplitude met so far, which depends on where the curve was started:
    the last two stored points there are left out (the HH and DH points themselves are
    compared)."""
    from analyses.proximity import distance_to_polyline

    sa, sb = d.window.scales
    got = [(p.type, p.a, p.b) for p in d.codim2]
    assert len(got) == len(ref["codim2"])
    for t, a, b in ref["codim2"]:
        dist = min(math.hypot((a - x) / sa, (b - y) / sb) for tt, x, y in got if tt == t)
        assert dist < 1e-6, (t, a, b, dist)
    groups = {"hopf": d.hopf_curves, "lpc": d.lpc_curves, "tr": d.tr_curves}
    for c in ref["curves"]:
        ends = (c["end_reason"] or "/").split("/")
        lo = 2 if ends[0] == "zero_amplitude" else 0
        hi = len(c["a"]) - (2 if ends[-1] == "zero_amplitude" else 0)
        pts = list(zip(c["a"], c["b"]))[lo:hi]
        best = min(max(distance_to_polyline(g.a, g.b, a, b, d.window.scales) for a, b in pts)
                   for g in groups[c["kind"]])
        assert best < 2e-3, (c["kind"], c["a"][0], c["b"][0], best)
    # no fold or torus curve runs along a Hopf curve (the continuation of a spurious fold at
    # a Hopf point, whose orbits vanish all along: the reference's one such curve is removed,
    # see its "removed" entry)
    for c in list(d.lpc_curves) + list(d.tr_curves):
        far = max(min(distance_to_polyline(h.a, h.b, a, b, d.window.scales)
                      for h in d.hopf_curves) for a, b in zip(c.a, c.b))
        assert far > 0.01, (c.a[0], c.b[0], far)


def test_panels_match_the_reference(mu0, mu24_window) -> None:
    # the curves and codimension-two points the code computed before the engine's redesign
    # and the structured curve solvers (tests/data/diagram_reference.json; written by
    # benchmarks/make_diagram_reference.py on commit 8163315; one spurious curve removed
    # since, see the file's "removed" entry)
    import json
    ref = json.loads((Path(__file__).parent / "data" / "diagram_reference.json").read_text())
    _same_panel(mu0, ref["panels"]["mu0_12slices"])
    _same_panel(mu24_window, ref["panels"]["mu24_window"])


def test_region_faces_reached_by_simulation_mu24(mu24_window) -> None:
    d = mu24_window
    faces = [r for r in d.regions if r.status == "classified" and r.area > 0.05]
    chosen = {}
    for r in sorted(faces, key=lambda r: -r.area):
        chosen.setdefault(r.label, r)
    assert {"straight", "psi"} <= set(chosen)
    for label in ("straight", "psi"):
        r = chosen[label]
        expected = set(r.shimmy) | ({"none"} if r.straight_stable else set())
        V, Fz = map(float, r.sample)
        assert _attractors(d.params, V, Fz) == expected, (label, V, Fz)


def test_mu7_loop_with_double_hopf_near_145(hopf_only) -> None:
    from pathlib import Path

    from analyses.validation import mismatches, row_values
    from reduced_model import linear_analysis
    from reduced_model.linear import mode_families

    d = hopf_only[7.0]
    hh = [p for p in d.codim2 if p.type == "HH"]
    near = [p for p in hh if 135.0 < p.a < 155.0]
    assert near, [(p.a, p.b) for p in hh]
    # the loop's section born there oscillates near the beta frequency (Fig. 11(b)). A window
    # of frequencies cannot tell: both critical pairs at this HH point lie at 12.7-12.8 Hz,
    # between the linear psi (9.81) and beta (13.63) frequencies. Their identity can: followed
    # to Fz = 0 at fixed V (mode_families), one pair descends from the beta oscillator - the
    # paper's green section - and the other from psi.
    p = near[0]
    prm = Parameters(mu=7.0)
    ev = np.array([m.eigenvalue for m in linear_analysis(prm, p.a, p.b).oscillatory_modes()])
    crit = ev[np.argsort(np.abs(ev.real))[:2]]
    assert np.max(np.abs(crit.real)) < 1e-6              # both pairs critical (measured 7e-13)
    assert sorted(mode_families(prm, p.a, p.b, crit)) == ["beta", "psi"]
    # docs/validation.md's rows of this point are current (atlas tier of
    # analyses.validation, computed from this fixture)
    rows = {k: v for k, v in row_values({7.0: d}).items() if k.startswith("fig11.mu7")}
    doc = Path(__file__).resolve().parent.parent / "docs" / "validation.md"
    assert not mismatches(doc.read_text(encoding="utf-8"), rows)


def test_saddle_transitions_of_hopf_curves(hopf_only) -> None:
    # between mu = 20 and 22 near (7, 5.1e5) and between 22 and 24 near (9, 2.6e5) the
    # Hopf curves change connectivity; in between, two curves nearly touch there
    # (connectivity: each open curve as the pair of window sides it ends on; gap: the
    # smallest distance between two different Hopf curves in a box, in window units)
    from analyses.validation import hopf_curve_connectivity as _ends
    from analyses.validation import smallest_hopf_gap as _gap_near
    assert _ends(hopf_only[20.0]) != _ends(hopf_only[22.0])
    assert _ends(hopf_only[22.0]) != _ends(hopf_only[24.0])
    assert _gap_near(hopf_only[21.0], 7.0, 5.1e5, 6.0, 0.6e5) < 0.01
    assert _gap_near(hopf_only[23.0], 9.0, 2.6e5, 8.0, 0.6e5) < 0.01
    # ... and docs/validation.md says what these diagrams give (staleness of its rows)
    from analyses.validation import mismatches, row_values
    vals = {k: v for k, v in row_values(hopf_only).items() if k.startswith("fig11.saddle")}
    assert vals
    assert not mismatches((Path(__file__).parents[1] / "docs/validation.md").read_text(), vals)


def test_diagram_json_contract_and_roundtrip(tmp_path, mu0) -> None:
    j = mu0.to_json()
    types = {c["type"] for c in j["curves"]}
    assert types == {"hopf", "lpc", "tr"}
    hopf = [c for c in j["curves"] if c["type"] == "hopf"]
    assert all({"v", "fz", "freq_hz"} <= set(c["points"][0]) for c in hopf)
    assert {p["type"] for p in j["codim2_points"]} == {"HH", "DH"}
    mu0.save(tmp_path / "d.npz")
    back = Diagram2D.load(tmp_path / "d.npz")
    assert back.to_json() == j


def test_atlas_on_local_dask_cluster_and_resume(tmp_path) -> None:
    distributed = pytest.importorskip("dask.distributed")
    kw = dict(cycles=False, n_slices=4, v_max=100.0, fz_max=4e5)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        ds = atlas([0.0, 40.0], tmp_path, scheduler=cluster.scheduler_address, **kw)
    assert [d.params.mu for d in ds] == [0.0, 40.0]
    assert all(panel_path(tmp_path, m).exists() for m in (0.0, 40.0))
    stamp = panel_path(tmp_path, 0.0).stat().st_mtime_ns
    ds2 = atlas([0.0, 40.0, 90.0], tmp_path, workers=1, **kw)   # resumes: only 90 is new
    assert panel_path(tmp_path, 0.0).stat().st_mtime_ns == stamp
    assert len(ds2) == 3 and ds2[0].to_json() == ds[0].to_json()


def test_mu0_high_load_face_resolved_and_reached_by_simulation(mu0) -> None:
    # issue 28: the face over V 0-130 m/s, Fz 0.55e6-1e6 N was '? unresolved' (orbits of
    # unknown stability voting, a face leaking past curve ends). Now no face is unresolved
    # and the face at (80 m/s, 7.7e5 N) is psi + delta, which simulations from five starts
    # reach (both, and nothing else)
    from shapely.geometry import Point, Polygon
    assert not [r for r in mu0.regions if r.status == "unresolved"]
    (face,) = [r for r in mu0.regions if Polygon(r.exterior).contains(Point(80.0, 7.7e5))]
    assert face.status == "classified" and face.label == "delta+psi"
    assert _attractors(Parameters(mu=0.0), 80.0, 7.7e5) == {"psi", "delta"}


def test_straight_rolling_intervals_end_at_their_hopf_points() -> None:
    """A slice's straight-rolling stable intervals end at the Hopf points that bound them,
    however long the equilibrium branch's steps are: at mu = 20 deg, Fz = 218750 N the
    branch's points 0.05 (stable) and 0.55 m/s (unstable) bracket the Hopf point at 0.107
    m/s, 0.55 and 1.25 m/s (stable) the one at 0.76 m/s, and 3.602 (stable) and 5.52 m/s the
    one at 4.45 m/s (a rule of 5 % of V snapped none of them: the intervals were 1.25-3.602
    m/s, and none from 0.05). Checked against the eigenvalues at points inside and outside
    each interval."""
    from reduced_model import linear_analysis

    params = Parameters(mu=20.0)
    d = d2._slice_job((params.to_dict(), 218750.0, 0.05, 350.0, 1050.0, 20, False))
    sl = d2._summarise(d)
    hv = {h.param for h in d.hopf.hopf}
    for a, b in sl.straight_stable:
        assert a == 0.05 or a in hv
        assert b == 350.0 or b in hv
    assert [round(a, 3) for a, _ in sl.straight_stable][:2] == [0.05, 0.76]
    assert [round(b, 3) for _, b in sl.straight_stable][:2] == [0.107, 4.455]
    for V, stable in ((0.08, True), (0.3, False), (1.0, True), (4.3, True), (4.6, False)):
        assert linear_analysis(params, V, 218750.0).stable is stable
