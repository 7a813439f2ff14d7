"""Operational analysis: take-off/landing paths, the risk table along a path, the damper study.

Reference numbers - regression values, produced by this code, not the paper's (the paper's
numbers and their comparison: docs/validation.md) - (mu = 0, Table 1): Fz = 2e5 N Hopf points
at V = 4.4775 and 128.352 m/s;
Fz = 4e5 N Hopf points 1.2145, 3.1081, 7.9270, 214.599, 332.638 and torus points 20.046,
205.686 m/s; mu = 24, Fz = 5e5 N: psi-shimmy isola between folds at 8.5685 and 44.2173 m/s.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math

import numpy as np
import pytest
from _cli import run as _run

from analyses.bifurcation import bifurcation_diagram, hopf_points
from analyses.operations import (
    FZ_SCALE,
    OperatingPath,
    PathProblem,
    PathRisk,
    analyze_path,
    landing_path,
    line_path,
    load_path_csv,
    table_path,
    takeoff_path,
)
from analyses.operations.damper import (
    DamperResult,
    minimum_damping_box,
    minimum_damping_path,
    simulate_below,
)
from analyses.operations.risk import _risk_intervals, status_along
from reduced_model import ParameterError, Parameters, linear_analysis, simulate
from reduced_model.problem import MLGProblem

# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def line_2e5() -> PathRisk:
    """The horizontal path Fz = 2e5 N, V from 0.5 to 150 m/s, mu = 0."""
    return analyze_path(Parameters(), line_path(0.5, 150.0, 2e5), isolas=False)


@pytest.fixture(scope="module")
def box_mu0() -> DamperResult:
    """Minimum c_psi over V in [1, 80] m/s, Fz <= 2e5 N at mu = 0 (no isola search: none
    exists there, see the Fz = 2e5 N slice of the two-parameter tests)."""
    return minimum_damping_box(Parameters(), v_min=1.0, v_max=80.0, fz_max=2e5, n_levels=4,
                               isolas=False)


# --------------------------------------------------------------------------- paths
def test_takeoff_and_landing_models() -> None:
    """Fz = Fz_static (1 - (V / V_ref)^2) to 1e-6 of the static load along the interpolated
    path; ends where the model says; the landing is the same curve travelled backwards."""
    to = takeoff_path(4e5, 80.0, v_start=1.0)
    s = np.linspace(0.0, to.length, 3001)
    V, Fz = to.evaluate(s)
    assert np.max(np.abs(Fz - 4e5 * (1 - (V / 80.0) ** 2))) < 1e-6 * 4e5
    assert (V[0], V[-1]) == pytest.approx((1.0, 80.0), abs=1e-12)
    assert Fz[0] == pytest.approx(4e5 * (1 - 1 / 6400), rel=1e-12) and Fz[-1] == 0.0
    assert np.all(np.diff(V) > 0) and np.all(np.diff(Fz) < 0) and np.all(Fz >= 0)
    ld = landing_path(4e5, 70.0, v_taxi=10.0)
    Vl, Fl = ld.evaluate(np.linspace(0.0, ld.length, 2001))
    assert Vl[0] == pytest.approx(70.0) and Vl[-1] == pytest.approx(10.0) and Fl[0] == 0.0
    assert np.all(np.diff(Vl) < 0)
    assert np.max(np.abs(Fl - 4e5 * (1 - (Vl / 70.0) ** 2))) < 1e-6 * 4e5
    # arc length metric: a horizontal line has s = V - V_start, a vertical one s = dFz / 1e4
    assert line_path(2.0, 50.0, 1e5).length == pytest.approx(48.0, rel=1e-12)
    assert line_path(10.0, 10.0, 1e5, 3e5).length == pytest.approx(2e5 / FZ_SCALE)
    with pytest.raises(ParameterError, match="rotation speed"):
        takeoff_path(4e5, -3.0)
    with pytest.raises(ParameterError, match="start speed"):
        takeoff_path(4e5, 80.0, v_start=90.0)
    with pytest.raises(ParameterError, match="point 1: V"):
        table_path([5.0, 0.0], [1e5, 1e5])
    with pytest.raises(ParameterError, match="Fz"):
        table_path([5.0, 6.0], [1e5, -1.0])


def test_csv_paths(tmp_path) -> None:
    f = tmp_path / "run.csv"
    f.write_text("# measured take-off\nV [m/s]; Fz [N]\n2; 3e5\n20; 2.5e5\n\n60; 1e5\n")
    p = load_path_csv(f)
    assert p.V.tolist() == [2.0, 20.0, 60.0] and p.Fz.tolist() == [3e5, 2.5e5, 1e5]
    out = tmp_path / "back.csv"
    p.to_csv(out)
    q = load_path_csv(out)
    assert np.allclose(q.V, p.V) and np.allclose(q.Fz, p.Fz)
    # the interpolant passes through the points and never overshoots them
    V, Fz = p.evaluate(p.s_nodes)
    assert np.allclose(V, p.V, rtol=1e-12) and np.allclose(Fz, p.Fz, rtol=1e-12)
    _, Fd = p.evaluate(np.linspace(0, p.length, 500))
    assert Fd.max() <= 3e5 * (1 + 1e-12) and Fd.min() >= 1e5 * (1 - 1e-12)
    (tmp_path / "bad.csv").write_text("V,Fz\n1,2e5\nfast,3e5\n")
    with pytest.raises(ParameterError, match="line 3"):
        load_path_csv(tmp_path / "bad.csv")
    with pytest.raises(ParameterError, match="no such file|No such file"):
        load_path_csv(tmp_path / "missing.csv")
    p.save(str(tmp_path / "p.npz"))
    r = OperatingPath.load(str(tmp_path / "p.npz"))
    assert np.allclose(r.s_nodes, p.s_nodes) and r.length == pytest.approx(p.length)


def test_path_problem_derivatives() -> None:
    """d f / d s is the exact chain rule of the V and Fz derivatives (central differences to
    1e-7 relative); the damping derivative is MLGProblem's; the parameter vector maps onto
    MLGProblem's."""
    path = takeoff_path(4e5, 80.0)
    P = Parameters(mu=24)
    prob = PathProblem(path, P)
    X = np.array([[0.02, 0.003, -0.002, 0.3, -0.05, 0.02, 0.004],
                  [-0.1, 0.001, 0.002, -1.0, 0.1, 0.0, -0.01]])
    for s in (0.3, 17.0, path.length - 0.5):
        p = prob.with_values(s=s)
        h = 1e-5
        fd = (prob.f(X, prob.with_values(s=s + h)) - prob.f(X, prob.with_values(s=s - h))) / (
            2 * h)
        ex = prob.fp(X, p, 0)
        assert np.max(np.abs(ex - fd)) < 1e-7 * max(1.0, np.max(np.abs(ex)))
        assert np.allclose(prob.f_fx_fp(X, p, 0)[2], ex)
        V, Fz = prob.operating_point(s)
        mlg = MLGProblem(P)
        q = mlg.with_values(V=V, Fz=Fz)
        assert np.allclose(prob.f(X, p), mlg.f(X, q))
        i = prob.index("c_psi")
        assert np.allclose(prob.fp(X, p, i), mlg.fp(X, q, mlg.index("c_psi")))
    with pytest.raises(ParameterError, match="arc length"):
        prob.check_parameters(prob.with_values(s=2 * path.length))


# --------------------------------------------------------------------------- risk along a path
def test_path_along_fz_2e5_reproduces_one_parameter_hopf_points(line_2e5) -> None:
    """Issue test 1: a path crossing the mu = 0, Fz = 2e5 N line finds the one-parameter Hopf
    points there - along the line (to 1e-8 m/s of hopf_points) and on a slanted table path
    through the first one (its crossing lies on the node, to 1e-7 m/s)."""
    ref = [h.param for h in hopf_points(Parameters(), 2e5, 0.5, 150.0).hopf]
    assert ref == pytest.approx([4.4775, 128.352], abs=1e-3)
    ev = [e for e in line_2e5.events if e.type == "H"]
    assert [e.V for e in ev] == pytest.approx(ref, abs=1e-8)
    assert all(e.Fz == pytest.approx(2e5, rel=1e-12) for e in ev)
    assert all(e.detail == "supercritical" and e.dominant_dof == "psi" for e in ev)
    # the risk table: straight rolling unstable and stable psi-shimmy exactly between them
    (un,) = line_2e5.intervals_of("straight_rolling_unstable")
    (sh,) = line_2e5.intervals_of("stable_shimmy")
    for iv in (un, sh):
        assert (iv.v_start, iv.v_end) == pytest.approx(ref, abs=1e-8)
        assert iv.bounded_by == ("H", "H")
    assert sh.dominant_dof == "psi"
    # orbit frequencies start at the Hopf frequencies (10.670, 12.061 Hz) and dip to 10.27 Hz
    assert sh.freq_hz[1] == pytest.approx(12.0606, abs=2e-3)
    assert 10.2 < sh.freq_hz[0] < 10.4
    assert 14.0 < sh.psi_amp_deg[1] < 15.5 and sh.psi_amp_deg[0] < 0.5
    # slanted path through the first Hopf point
    slant = analyze_path(Parameters(), table_path([2.0, ref[0], 30.0], [1.5e5, 2e5, 3e5]),
                         isolas=False)
    first = next(e for e in slant.events if e.type == "H")
    assert first.V == pytest.approx(ref[0], abs=1e-7) and first.Fz == pytest.approx(2e5,
                                                                                    rel=1e-9)


def test_line_fz_4e5_hopf_and_torus_points() -> None:
    """All Hopf and torus points of the Fz = 4e5 N slice, located in s, and the two stable
    shimmy intervals they bound (psi from the Hopf point at 3.108 to the torus point at
    205.686; delta from the torus point at 20.046 to the Hopf point at 332.638)."""
    r = analyze_path(Parameters(), line_path(0.5, 350.0, 4e5), isolas=False)
    hs = [e.V for e in r.events if e.type == "H"]
    assert hs == pytest.approx([1.21453, 3.10806, 7.92702, 214.59887, 332.63827], abs=1e-4)
    ref = [h.param for h in hopf_points(Parameters(), 4e5, 0.5, 350.0).hopf]
    assert hs == pytest.approx(ref, abs=1e-7)
    tr = sorted(e.V for e in r.events if e.type == "TR")
    assert any(abs(v - 20.046) < 1e-3 for v in tr) and any(abs(v - 205.686) < 1e-3 for v in tr)
    sh = {iv.dominant_dof: iv for iv in r.intervals_of("stable_shimmy") if iv.v_end > 100}
    assert (sh["psi"].v_start, sh["psi"].v_end) == pytest.approx((3.1081, 205.686), abs=1e-3)
    assert sh["psi"].bounded_by == ("H", "TR")
    assert (sh["delta"].v_start, sh["delta"].v_end) == pytest.approx((20.046, 332.638),
                                                                      abs=1e-3)
    assert 15.4 < sh["delta"].freq_hz[0] < sh["delta"].freq_hz[1] < 15.7   # near 16.05 Hz
    # the delta~ amplitude dominates the delta-shimmy [mm]
    assert sh["delta"].delta_amp_mm[1] > 40 > sh["psi"].delta_amp_mm[1]


def test_mu24_isola_found_on_a_path() -> None:
    """The psi-shimmy isola of mu = 24, Fz = 5e5 N (no Hopf point on it) is found by the
    simulation search and bounded by its folds 8.5685 and 44.2173 m/s; psi-, delta- and
    beta-shimmy are all stable between 14.49 and 44.22 m/s (the tristable range)."""
    r = analyze_path(Parameters(mu=24), line_path(1.0, 80.0, 5e5), isola_points=6)
    psi = [iv for iv in r.intervals_of("stable_shimmy") if iv.dominant_dof == "psi"]
    assert len(psi) == 1
    assert (psi[0].v_start, psi[0].v_end) == pytest.approx((8.5685, 44.2173), abs=1e-3)
    assert psi[0].bounded_by == ("LPC", "LPC")
    assert any(o.startswith("simulation") for o in r.origins)
    kinds = {iv.dominant_dof for iv in r.intervals_of("stable_shimmy")
             if iv.v_start < 15 and iv.v_end > 44}
    assert {"beta", "delta"} <= kinds
    (dl,) = [iv for iv in r.intervals_of("stable_shimmy") if iv.dominant_dof == "delta"]
    assert dl.v_start == pytest.approx(14.49, abs=0.02) and dl.bounded_by[0] == "TR"


def test_takeoff_risk_matches_simulation() -> None:
    """On the mu = 0 take-off run (static load 3e5 N, V_R = 75 m/s) the risk table says psi-
    shimmy between the two Hopf crossings; a simulation at a point inside settles on psi-shimmy
    with the amplitude and frequency of the branch there (1 %), one outside decays."""
    path = takeoff_path(3e5, 75.0)
    r = analyze_path(Parameters(), path, isolas=False)
    (sh,) = r.intervals_of("stable_shimmy")
    assert sh.dominant_dof == "psi" and sh.bounded_by == ("H", "H")
    assert (sh.v_start, sh.v_end) == pytest.approx((3.5265, 61.0444), abs=1e-3)
    s = 0.5 * (sh.s_start + sh.s_end)
    V, Fz = path.evaluate([s])
    run = simulate(Parameters(), float(V[0]), float(Fz[0]), 30.0, init={"psi": 1.0})
    st = run.window(27.0, 30.0)
    br = r.branches[sh.branch]
    amp = float(np.interp(s, br.param, br.observable("psi", "amp")))
    f = float(np.interp(s, br.param, 1.0 / br.period))
    assert st.dominant_dof == "psi" and st.settled
    assert st.psi_amplitude_deg == pytest.approx(amp, rel=1e-2)
    assert st.dominant_freq_hz["psi"] == pytest.approx(f, rel=1e-2)
    assert status_along(r, [s])[0] == "shimmy"
    s_out = 0.5 * (sh.s_end + path.length)
    V2, F2 = path.evaluate([s_out])
    # computed without the isola search: stable straight rolling with no stable orbit found
    # is not called safe there (a stable isola may coexist; it was 'safe' until issue 28)
    assert status_along(r, [s_out])[0] == "stable_rolling"
    import dataclasses
    searched = dataclasses.replace(r, isolas_searched=True)
    assert status_along(searched, [s, s_out]).tolist() == ["shimmy", "safe"]
    run2 = simulate(Parameters(), float(V2[0]), float(F2[0]), 10.0, init={"psi": 1.0})
    assert run2.window(9.0, 10.0).psi_amplitude_deg < 0.1


def test_hysteresis_when_straight_rolling_is_stable(line_2e5) -> None:
    """Where a stable orbit coexists with stable straight rolling the table says
    'hysteresis'. Table 1 has no such zone on the paths tested, so straight rolling of the
    Fz = 2e5 N analysis is declared stable for V < 40 m/s: the psi branch must then be reported
    as hysteresis up to there and as stable shimmy beyond."""
    eq = line_2e5.equilibria
    nun = np.where(eq.param < 39.5, 0, eq.n_unstable)
    sps = tuple(sp for sp in eq.special_points if not (sp.type == "H" and sp.param < 39.5))
    eq2 = dataclasses.replace(eq, n_unstable=nun, special_points=sps)
    prob = PathProblem(line_2e5.path, line_2e5.params)
    rows = _risk_intervals(prob, eq2, line_2e5.branches)
    kinds = [(r.kind, r.dominant_dof) for r in rows]
    assert ("hysteresis", "psi") in kinds and ("stable_shimmy", "psi") in kinds
    hy = next(r for r in rows if r.kind == "hysteresis")
    st = next(r for r in rows if r.kind == "stable_shimmy")
    assert hy.v_start == pytest.approx(4.4775, abs=1e-3) and hy.v_end == st.v_start
    assert 39.5 < hy.v_end < 41.5 and st.v_end == pytest.approx(128.352, abs=1e-3)
    assert hy.bounded_by == ("H", "stability")


def test_landing_path_order_and_files(tmp_path) -> None:
    """A landing is tabulated in the order travelled (V decreasing); results survive save /
    load and the JSON has no NaN."""
    r = analyze_path(Parameters(), landing_path(3e5, 75.0, v_taxi=10.0), isolas=False)
    (sh,) = r.intervals_of("stable_shimmy")
    assert sh.v_start > sh.v_end
    assert sh.v_start == pytest.approx(61.0444, abs=1e-3)    # same crossing as the take-off
    r.save(str(tmp_path / "risk.npz"))
    back = PathRisk.load(str(tmp_path / "risk.npz"))
    assert [iv.to_dict() for iv in back.intervals] == [iv.to_dict() for iv in r.intervals]
    assert back.path.length == pytest.approx(r.path.length) and back.events == r.events
    text = json.dumps(r.summary(), allow_nan=False)
    assert json.loads(text)["intervals"][0]["kind"] == r.intervals[0].kind


def test_incomplete_or_interrupted_analysis_gives_no_verdict(monkeypatch) -> None:
    """Issue 14: an analysis whose branch hits its step limit, or that is interrupted (here
    in the orbit search), carries that status and gives no verdict (None, null in JSON)."""
    path = line_path(0.5, 150.0, 2e5)
    short = analyze_path(Parameters(), path, isolas=False, max_steps=3)
    assert short.status == "max_steps" and not short.complete
    assert short.shimmy_free is None and short.straight_rolling_stable is None
    js = json.loads(json.dumps(short.summary(), allow_nan=False))
    assert js["complete"] is False and js["shimmy_free"] is None
    assert "INCOMPLETE" in short.table()

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(importlib.import_module("reduced_model.simulate"), "simulate",
                        interrupt)
    r = analyze_path(Parameters(), path, isola_points=1)
    assert r.status == "interrupted" and r.shimmy_free is None and len(r.branches) == 1


# --------------------------------------------------------------------------- damper
def test_minimum_damping_removes_all_shimmy_in_the_box(box_mu0) -> None:
    """Issue test 2: c_psi_min over V in [1, 80] m/s, Fz <= 2e5 N (mu = 0) is 916.15 N m s/rad,
    set by psi-shimmy at the fold of the Hopf curve at (V, Fz) = (20.60 m/s, 2e5 N). Just above
    it (1 %), one-parameter continuation in V at loads across the box finds no Hopf point and
    no periodic orbit (isola search included at the limiting load); 10 % below, simulation at
    the limiting point settles on psi-shimmy."""
    r = box_mu0
    assert r.feasible and r.confirmed
    assert r.c_min == pytest.approx(916.15, abs=0.05)
    lim = r.limiting
    assert (lim.type, lim.dominant_dof) == ("H", "psi")
    assert lim.V == pytest.approx(20.60, abs=0.05) and lim.Fz == pytest.approx(2e5, rel=1e-9)
    above = Parameters(c_psi=1.01 * r.c_min)
    for fz in (5e4, 1e5, 1.5e5, 1.9e5, 2e5):
        d = bifurcation_diagram(above, fz, 1.0, 80.0, isolas=(fz == 2e5),
                                isola_v=(10.0, 20.6, 40.0, 70.0))
        assert not d.hopf.hopf and not d.branches, fz
        assert np.all(d.hopf.equilibria.n_unstable == 0)
    st = simulate_below(r, 0.9)
    assert st.dominant_dof == "psi" and st.settled and st.psi_amplitude_deg > 1.0


def test_minimum_damping_is_the_top_of_the_hopf_curve(box_mu0) -> None:
    """The limiting value is a located fold of the Hopf curve: 0.01 % below it straight
    rolling at the limiting point is unstable (growth rate > 0), 0.01 % above it stable at
    every V within 3 m/s of it (the growth rate peaks there)."""
    c = box_mu0.c_min
    V0 = box_mu0.limiting.V
    below = linear_analysis(Parameters(c_psi=c * (1 - 1e-4)), V0, 2e5)
    assert below.leading().growth_rate > 0 and below.leading().dominant_dof == "psi"
    rates = [linear_analysis(Parameters(c_psi=c * (1 + 1e-4)), V, 2e5).leading().growth_rate
             for V in np.linspace(V0 - 3.0, V0 + 3.0, 13)]
    assert max(rates) < 0 and int(np.argmax(rates)) == 6
    # the damping each load line needs grows with the load (the box's worst case is its top)
    tops = sorted((float(np.median(cv.Fz)), cv.c_top) for cv in box_mu0.curves
                  if cv.coordinate == "s")
    assert [t for _, t in tops] == sorted(t for _, t in tops)


def test_damper_results_save_and_load(box_mu0, tmp_path) -> None:
    box_mu0.save(str(tmp_path / "d.npz"))
    back = DamperResult.load(str(tmp_path / "d.npz"))
    assert back.c_min == box_mu0.c_min and back.limiting == box_mu0.limiting
    assert len(back.curves) == len(box_mu0.curves)
    summary = json.loads(json.dumps(back.summary(), allow_nan=False))
    assert summary["limiting_dominant_dof"] == "psi" == summary["limiting_type"]  # old key: alias


@pytest.mark.slow
def test_damper_along_takeoff_runs() -> None:
    """Along a take-off run inside the box of the test above (static load 2e5 N, V_R = 75 m/s)
    the psi Hopf crossing sets c_psi, below the box value; with 3e5 N, c_psi alone cannot give
    a shimmy-free run: psi-shimmy needs 1189.4 N m s/rad, but from about 1100 N m s/rad on the
    in-plane mode loses stability (delta-shimmy at 15.7 Hz, confirmed by simulation)."""
    r = minimum_damping_path(Parameters(), takeoff_path(2e5, 75.0), isolas=False)
    assert r.feasible and r.confirmed
    assert (r.limiting.type, r.limiting.dominant_dof) == ("H", "psi")
    assert 300 < r.c_min < 916.2          # the path lies in the box: it needs no more
    st = simulate_below(r, 0.9)
    assert st.dominant_dof == "psi" and st.psi_amplitude_deg > 0.5
    inf = minimum_damping_path(Parameters(), takeoff_path(3e5, 75.0), isolas=False)
    assert not inf.feasible and "delta" in inf.persistent
    assert math.isnan(inf.c_min) and inf.summary()["c_min"] is None
    assert inf.by_type()["psi"] == pytest.approx(1189.4, abs=0.5)
    pb = next(p for p in inf.probes if p.persistent and p.kind == "orbit")
    run = simulate(Parameters(c_psi=1.05 * inf.by_type()["psi"]), pb.V, pb.Fz, 20.0,
                   init={"delta": 1.0})
    w = run.window(17.0, 20.0)
    assert w.dominant_dof == "delta" and w.dominant_freq_hz["delta"] == pytest.approx(15.7,
                                                                                    abs=0.1)


def test_interrupted_damper_study_gives_no_verdict(monkeypatch) -> None:
    """An interrupt in the confirming analysis stops the study: status interrupted, no c_min,
    null verdict fields, nothing to simulate below."""
    from analyses.operations import damper

    calls = []

    def analyze(*args, **kwargs):
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return analyze_path(*args, **kwargs)

    monkeypatch.setattr(damper, "analyze_path", analyze)
    r = minimum_damping_path(Parameters(), takeoff_path(2e5, 75.0), isolas=False)
    assert r.status == "interrupted" and not r.complete and len(calls) == 2
    assert math.isnan(r.c_min) and not r.feasible and not r.confirmed
    js = r.summary()
    assert js["c_min"] is None and js["feasible"] is None and js["confirmed"] is None
    assert js["status"] == "interrupted" and r.limiting.type == "H"
    with pytest.raises(ParameterError, match="incomplete"):
        simulate_below(r)


# --------------------------------------------------------------------------- CLI and plots
def test_cli_path_json(capsys, tmp_path) -> None:
    csv = tmp_path / "p.csv"
    csv.write_text("V_mps,Fz_N\n1,1.5e5\n4.4775228030905,2e5\n60,2e5\n")
    code, out, _ = _run(capsys, "path", "--mu", "0", "--csv", str(csv), "--no-isolas",
                        "--json", "--out", str(tmp_path / "o"))
    assert code == 0
    rows = json.loads(out)
    assert {"v_start", "v_end", "kind", "dominant_dof", "freq_hz"} <= set(rows[0])
    (sh,) = [r for r in rows if r["kind"] == "stable_shimmy"]
    assert sh["v_start"] == pytest.approx(4.4775228, abs=1e-6) and sh["dominant_dof"] == "psi"
    assert len(sh["freq_hz"]) == 2 and sh["freq_hz"][0] <= sh["freq_hz"][1]
    for name in ("risk.npz", "risk.json", "path.csv"):
        assert (tmp_path / "o" / name).stat().st_size > 40


@pytest.mark.parametrize("argv,fragment", [
    (["path", "--mu", "0", "--takeoff", "--static-load", "3e5"], "--vr"),
    (["path", "--mu", "0", "--takeoff", "--static-load", "-3", "--vr", "70"], "--static-load"),
    (["path", "--mu", "0", "--takeoff", "--static-load", "3e5", "--vr", "70", "--v-start",
      "80"], "--v-start"),
    (["path", "--mu", "0", "--landing", "--static-load", "3e5", "--vr", "70"], "--vtd"),
    (["path", "--mu", "0", "--csv", "/nonexistent/run.csv"], "run.csv"),
    (["path", "--mu", "0"], "--csv"),
    (["damper", "--mu", "0", "--fz-max", "0"], "--fz-max"),
    (["damper", "--mu", "0", "--v-min", "90"], "--v-min"),
    (["damper", "--mu", "0", "--c-max", "100"], "--c-max"),
    (["damper", "--mu", "0", "--damper", "k_psi"], "--damper"),
])
def test_cli_errors_name_the_option(capsys, argv, fragment) -> None:
    code, _, err = _run(capsys, *argv)
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1


def test_cli_damper_json(capsys) -> None:
    code, out, _ = _run(capsys, "damper", "--mu", "0", "--fz-max", "2e5", "--levels", "1",
                        "--no-isolas", "--json")
    assert code == 0
    (row,) = json.loads(out)
    assert row["c_psi_min"] == pytest.approx(916.15, abs=0.05) == row["c_min"]
    assert row["limiting_dominant_dof"] == "psi" and row["limiting_bifurcation"] == "H"
    assert row["limiting_type"] == row["limiting_dominant_dof"]       # the old key, one release
    assert row["feasible"] and row["confirmed"]
    for key in ("v", "fz", "freq_hz", "persistent", "by_type"):
        assert key in row


def test_plots(line_2e5, box_mu0, tmp_path) -> None:
    from analyses.operations.plotting import plot_damper, plot_path_risk
    from analyses.plotting import save_figure

    save_figure(plot_path_risk(line_2e5), tmp_path / "path.png")
    save_figure(plot_damper(box_mu0), tmp_path / "damper.png")
    assert (tmp_path / "path.png").stat().st_size > 20000
    assert (tmp_path / "damper.png").stat().st_size > 20000
