"""The gear's automatic searches made dependable (issue 28).

* an isola probe is evidence, not a verdict: a simulated orbit is used only once it has
  settled (the run is continued until it has), a probe that cannot be corrected is recorded as
  unresolved and leaves the branches from Hopf points their verdicts (exit 3, stated);
* honest negatives: ``hopf`` and ``branch`` state the stability of straight rolling over the
  whole window, checked here against the eigenvalues of ``linear_analysis``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from _cli import run

from analyses.bifurcation import hopf_points
from analyses import discovery
from reduced_model import Parameters, linear_analysis, simulate


# ----------------------------------------------------------------- a probe is evidence
def test_unsettled_probe_is_continued_until_it_settles() -> None:
    # mu = 0, Fz = 4e5 N, V = 219.096 m/s from psi + 10 deg (the probe of `branch --mu 0
    # --fz 4e5 --v-min 0.5`): after 15 s psi beats at 13.9 Hz against delta at 15.6 Hz (the
    # amplitude trend is within the old 2 % rule); it settles on the delta-shimmy branch
    p = Parameters(mu=0.0)
    run15 = simulate(p, 219.096, 4e5, 15.0, init={"psi": 10.0}, sample_rate=2000.0)
    ok, ss, why = discovery.probe_settled(run15)
    assert not ok and why
    search = discovery.OrbitSearch(
        values=[219.096], starts=[{"psi": 10.0}], simulate_at=None, t_end=15.0,
        extend_at=lambda V, x0, d: simulate(p, V, 4e5, d, x0=x0, sample_rate=2000.0),
        max_t_end=240.0)
    last, ss, ok, why, total, stopped = discovery._settle(search, 219.096, run15)
    assert ok and not stopped and total <= 240.0
    assert ss.dominant_dof == "delta"
    # the independent long run: its last 3 s of a 240 s simulation
    ref = simulate(p, 219.096, 4e5, 240.0, init={"psi": 10.0}, sample_rate=2000.0)
    w = ref.window(237.0, 240.0)
    assert ss.delta_tilde_max_mm == pytest.approx(w.delta_tilde_max_mm, rel=2e-3)
    assert ss.dominant_freq_hz["delta"] == pytest.approx(w.dominant_freq_hz["delta"],
                                                         rel=1e-3)
    assert w.delta_tilde_max_mm == pytest.approx(36.74, abs=0.05)


@pytest.mark.slow
def test_probe_grid_does_not_decide_the_diagram(capsys) -> None:
    # Fig. 9b on two windows: both complete (exit 0), no unresolved probe, the same special
    # points in both to 1e-9 relative (window independence)
    found = []
    for v_min in ("0.5", "0.05"):
        code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "4e5", "--v-min", v_min,
                             "--json")
        assert code == 0, err
        d = json.loads(out)
        assert d["status"] == "completed" and d["unresolved"] == []
        hopf = [b for b in d["branches"] if b["origin"].startswith("hopf")]
        assert len(hopf) == 3 and all(b["status"] == "completed" for b in hopf)
        found.append({(s["type"], round(s["v"], 3)): s["v"] for b in hopf
                      for s in b["special_points"] if s["v"] > 1.0})
    common = set(found[0]) & set(found[1])
    assert {t for t, _ in common} >= {"H", "TR"} and len(common) >= 6
    for k in common:
        assert found[0][k] == pytest.approx(found[1][k], rel=1e-9)


def test_unresolved_probe_is_named_and_keeps_the_hopf_verdicts(capsys, monkeypatch) -> None:
    # every settled probe taken as new and its correction made to fail: the branch from the
    # Hopf point keeps its verdict, the probes are listed, exit 3
    monkeypatch.setattr(discovery, "on_branch", lambda *a, **k: False)
    monkeypatch.setattr(discovery, "_correct", lambda *a, **k: (None, "test: no convergence"))
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--v-min", "1",
                         "--v-max", "20")
    assert code == 3, err
    assert "stable psi-shimmy for V in (4.4775, 20.0000)" in out
    assert "unresolved: a stable orbit of" in out and "was not continued" in out
    assert "complete except" in err and "unresolved probe(s)" in err
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--v-min", "1",
                         "--v-max", "20", "--json")
    assert code == 3
    d = json.loads(out)
    assert d["status"] == "completed" and d["unresolved"]
    u = d["unresolved"][0]
    assert {"value", "start", "amplitude", "period", "why", "text"} <= set(u)
    assert 1 <= u["value"] <= 20 and u["dominant_dof"] == "psi" and u["settled"]
    assert u["shimmy_type"] == "psi"                  # the old key, kept one release
    # the probe is the psi-shimmy orbit of the branch: its period near the branch's
    (b,) = d["branches"]
    assert b["status"] == "completed"
    (h,) = [s for s in b["special_points"] if s["type"] == "H"]
    assert u["period"] == pytest.approx(h["period"], rel=0.05)


# ----------------------------------------------------------------- honest negatives
def test_hopf_states_straight_rolling_unstable_over_the_window(capsys) -> None:
    code, out, err = run(capsys, "hopf", "--mu", "40", "--fz", "3e5")
    assert code == 0, err
    assert "none in the window" in out
    assert "unstable for V in (0.0500, 350.0000) m/s" in out
    code, out, err = run(capsys, "hopf", "--mu", "40", "--fz", "3e5", "--json")
    d = json.loads(out)
    assert d["hopf"] == []
    (iv,) = d["straight_rolling"]["intervals"]
    assert not iv["stable"] and iv["v_start"] == 0.05 and iv["v_end"] == 350.0
    assert iv["modes"] and "psi" in iv["modes"][0]
    # independently: the eigenvalues at six speeds of the window
    for V in (0.05, 1.0, 10.0, 100.0, 300.0, 350.0):
        la = linear_analysis(Parameters(mu=40.0), V, 3e5)
        assert not la.stable
        assert sum(m.growth_rate > 0 for m in la.modes) == iv["n_unstable"]


def test_stability_intervals_end_at_the_hopf_points() -> None:
    scan = hopf_points(Parameters(mu=0.0), 4e5)
    ivs = scan.rolling()
    hs = [h.param for h in scan.hopf]
    assert [iv.v_end for iv in ivs[:-1]] == hs and [iv.v_start for iv in ivs[1:]] == hs
    assert [iv.stable for iv in ivs] == [False, True, False, False, False, True]
    for iv in ivs:                # the count at an inner point, from linear_analysis
        V = 0.5 * (iv.v_start + iv.v_end)
        la = linear_analysis(Parameters(mu=0.0), V, 4e5)
        assert sum(m.growth_rate > 0 for m in la.modes) == iv.n_unstable


def test_branch_without_hopf_point_states_straight_rolling(capsys) -> None:
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "1e7", "--no-isolas")
    assert code == 0, err
    assert "no branch of periodic orbits from a Hopf point (isolas not searched)" in out
    assert "unstable for V in (0.0500, 350.0000) m/s: 4 unstable" in out
    la = linear_analysis(Parameters(mu=0.0), 40.0, 1e7)
    real = sorted(m.growth_rate for m in la.modes if m.growth_rate > 0 and m.freq_hz == 0)
    assert len(real) == 2 and real[-1] == pytest.approx(161, abs=1)
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "1e7", "--no-isolas",
                         "--json")
    d = json.loads(out)
    assert d["branches"] == [] and d["status"] == "completed"
    assert [iv["stable"] for iv in d["straight_rolling"]["intervals"]] == [False]
    assert np.isfinite(d["straight_rolling"]["v_max"])


# ----------------------------------------------------------------- path
def test_path_without_isolas_says_not_searched(capsys, tmp_path) -> None:
    # mu = 24 deg, 10 -> 20 m/s at 2e5 N: straight rolling unstable, no Hopf point on the
    # path; without the isola search nothing is known about stable orbits
    csv = tmp_path / "p.csv"
    csv.write_text("V_mps,Fz_N\n10,2e5\n20,2e5\n")
    code, out, err = run(capsys, "path", "--mu", "24", "--csv", str(csv), "--no-isolas",
                         "--json")
    assert code == 0, err
    kinds = [r["kind"] for r in json.loads(out)]
    assert "no_stable_orbit" not in kinds and "not_searched" in kinds


@pytest.mark.slow
def test_path_with_isolas_finds_the_psi_shimmy(capsys, tmp_path) -> None:
    csv = tmp_path / "p.csv"
    csv.write_text("V_mps,Fz_N\n10,2e5\n20,2e5\n")
    code, out, err = run(capsys, "path", "--mu", "24", "--csv", str(csv), "--json")
    assert code == 0, err
    (sh,) = [r for r in json.loads(out) if r["kind"] == "stable_shimmy"]
    assert sh["dominant_dof"] == "psi"
    assert sh["psi_amp_deg"][0] == pytest.approx(11.4, abs=0.1)
    assert sh["psi_amp_deg"][1] == pytest.approx(13.8, abs=0.1)


def _tiny_diagram(**changes):
    """A complete diagram with no curves (enough for the parameter check)."""
    from analyses.diagram2d import Diagram2D
    from continuation import Window
    return Diagram2D(params=Parameters(**changes), window=Window(0.05, 350.0, 0.0, 1e6),
                     hopf_curves=(), lpc_curves=(), tr_curves=(), codim2=(), slices=(),
                     boundary=())


def test_path_refuses_a_diagram_of_other_parameters_or_incomplete(capsys, tmp_path) -> None:
    import dataclasses
    csv = tmp_path / "p.csv"
    csv.write_text("V_mps,Fz_N\n10,2e5\n20,2e5\n")
    base = _tiny_diagram(mu=0.0)
    cases = [(dataclasses.replace(base), "mu = 0.0 in the diagram, 24.0 here"),
             (dataclasses.replace(base, params=Parameters(mu=24.0, c_psi=301.0)),
              "c_psi = 301.0 in the diagram, 300.0 here"),
             (dataclasses.replace(base, params=Parameters(mu=24.0), status="interrupted",
                                  message="interrupted by the user"),
              "holds an incomplete diagram (status interrupted")]
    for k, (d, fragment) in enumerate(cases):
        f = tmp_path / f"d{k}.npz"
        d.save(str(f))
        code, out, err = run(capsys, "path", "--mu", "24", "--csv", str(csv), "--no-isolas",
                             "--diagram", str(f), "--plot", str(tmp_path / "x.png"))
        assert code == 2 and fragment in err and out == "", err
        assert not (tmp_path / "x.png").exists()


# ----------------------------------------------------------------- branch ends
def _failing_hopf_branches(monkeypatch, v_cut: float | None, fail_finer: bool) -> list:
    """Make the branches from Hopf points fail at V = v_cut: the engine's branch is computed
    up to v_cut (p_max; None: one step only) and its end turned into a corrector failure;
    with ``fail_finer`` also on the finer retry. Returns the list of the settings of the
    calls."""
    import dataclasses

    from continuation import HopfPoint, Status

    calls = []
    real = discovery.continuation

    def fake(start, *args, **kwargs):
        if not isinstance(start, HopfPoint):
            return real(start, *args, **kwargs)
        st = kwargs["settings"]
        calls.append(st)
        if len(calls) > 1 and not fail_finer:
            return real(start, *args, **kwargs)
        cut = st.replace(p_max=v_cut) if v_cut is not None else st.replace(max_steps=1)
        br = real(start, *args, **dict(kwargs, settings=cut))
        return dataclasses.replace(br, status=Status.FAILED,
                                   message=f"corrector failed at V = {br.param[-1]:g} (test)")

    monkeypatch.setattr(discovery, "continuation", fake)
    return calls


def test_branch_failing_after_its_special_points_ends_open(capsys, monkeypatch) -> None:
    # mu = 0, Fz = 2e5 N, V in [1, 20]: one psi-shimmy branch from the Hopf point at 4.4775
    # m/s, stable to the window's end. Made to fail at V = 15 (also on the finer retry): the
    # branch keeps its points up to 15 m/s, the diagram is complete except the open end
    # (exit 3), the verdict up to 15 m/s is the untouched run's
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--v-min", "1",
                         "--v-max", "20", "--no-isolas", "--json")
    assert code == 0, err
    ref = json.loads(out)
    calls = _failing_hopf_branches(monkeypatch, 15.0, fail_finer=True)
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--v-min", "1",
                         "--v-max", "20", "--no-isolas", "--json")
    assert code == 3, err
    assert "complete except 1 open item(s)" in err
    d = json.loads(out)
    assert d["status"] == "completed"
    (b,) = d["branches"]
    assert b["status"] == "failed"
    # retried once on a mesh twice as fine with the same largest step
    assert len(calls) == 2 and calls[1].ntst == 2 * calls[0].ntst
    assert calls[1].ds_max == calls[0].ds_max
    (e,) = d["open_ends"]
    assert e["value"] == pytest.approx(15.0, abs=1e-6)
    assert e["origin"] == pytest.approx(ref["hopf"][0]["v"], rel=1e-12)
    assert "corrector failed at V = 15 (test)" in e["text"] and "not followed beyond" in \
        e["text"]
    ((a, bb, dof),) = b["stable_intervals"]
    ((a0, _, dof0),) = ref["branches"][0]["stable_intervals"]
    assert dof == dof0 == "psi" and a == pytest.approx(a0, rel=1e-6)
    assert bb == pytest.approx(15.0, abs=1e-6)
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--v-min", "1",
                         "--v-max", "20", "--no-isolas")
    assert code == 3
    assert "unresolved: the branch from the Hopf point at V = 4.478 m/s ends at V = 15 m/s" \
        in out
    assert "branch incomplete" in out


def test_branch_failure_is_retried_on_a_finer_mesh(capsys, monkeypatch) -> None:
    # the first attempt fails at V = 15, the finer retry runs to the window's end: complete,
    # exit 0, the same special points as the untouched run (to the location tolerance), a
    # note naming the retry
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--v-min", "1",
                         "--v-max", "20", "--no-isolas", "--json")
    ref = json.loads(out)
    calls = _failing_hopf_branches(monkeypatch, 15.0, fail_finer=False)
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--v-min", "1",
                         "--v-max", "20", "--no-isolas", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert len(calls) == 2 and d["open_ends"] == [] and d["status"] == "completed"
    assert any("recomputed on NTST = 80" in n for n in d["notes"])
    ((a, bb, _),) = d["branches"][0]["stable_intervals"]
    ((a0, b0, _),) = ref["branches"][0]["stable_intervals"]
    assert a == pytest.approx(a0, rel=1e-6) and bb == pytest.approx(b0, rel=1e-9)


def test_branch_that_cannot_leave_its_hopf_point_fails(capsys, monkeypatch) -> None:
    # a failure at the first orbit after the Hopf point is no open end: the diagram is
    # failed (exit 1)
    _failing_hopf_branches(monkeypatch, None, fail_finer=True)
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--v-min", "1",
                         "--v-max", "20", "--no-isolas")
    assert code == 1 and "incomplete (failed)" in err


def test_unsettled_probe_growing_towards_a_known_stable_orbit_is_matched() -> None:
    # mu = 0, Fz = 4e5 N (Fig. 9b): at V = 248.2 m/s from psi + 2 deg the motion is still
    # growing after 15 s (2.8 mm of delta~): it grows towards the stable delta-shimmy orbit of
    # the branch from the Hopf point at 7.93 m/s (31.7 mm), which a 240 s run reaches (the
    # multibody probes of `branch --model multibody --mu 0 --fz 4e5` after 60 s, issue 28)
    from analyses.bifurcation import bifurcation_diagram
    p = Parameters(mu=0.0)
    d = bifurcation_diagram(p, 4e5, isolas=False)
    run15 = simulate(p, 248.2, 4e5, 15.0, init={"psi": 2.0}, sample_rate=2000.0)
    ok, ss, why = discovery.probe_settled(run15)
    assert not ok and ss.dominant_dof == "delta" and ss.amplitude_trend > 1.0
    f = ss.dominant_freq_hz["delta"]
    found = [discovery._approached(b, 248.2, 1.0 / f, ss) for b in d.branches]
    (k,) = [i for i, t in enumerate(found) if t]
    assert d.origins[k].startswith("hopf V=7.927")
    ref = simulate(p, 248.2, 4e5, 240.0, init={"psi": 2.0}, sample_rate=2000.0)
    w = ref.window(237.0, 240.0)
    assert f"stable orbit of {w.delta_tilde_max_mm:.3g}" in found[k]
    # a decaying motion is not attracted by an orbit larger than itself
    import dataclasses
    decaying = dataclasses.replace(ss, amplitude_trend=0.9)
    assert discovery._approached(d.branches[k], 248.2, 1.0 / f, decaying) == ""


# ----------------------------------------------------------------- maps
def test_hopf_check_finds_the_curves_the_seeding_slices_missed() -> None:
    # `atlas --mu 90 --slices 2`: the two seeding slices (Fz = 2.5e5, 7.5e5 N) have no Hopf
    # point, while `hopf --mu 90 --fz 1e5` has three: the check slices (every 2.5e4 N) start
    # the curves through them, and no Hopf point of the check slices is left off the curves
    from analyses.diagram2d import two_parameter_diagram
    from analyses.proximity import hopf_on_curves
    p = Parameters(mu=90.0)
    bare = two_parameter_diagram(p, n_slices=2, cycles=False, workers=1, hopf_check_dfz=0)
    assert bare.hopf_curves == () and bare.hopf_check == {}
    d = two_parameter_diagram(p, n_slices=2, cycles=False, workers=1)
    assert d.status == "completed" and d.hopf_off_curves == () and d.open_items() == []
    assert d.hopf_check["n_slices"] == 40 and d.hopf_check["off"] == 0
    assert d.hopf_check["new_curves"] == len(d.hopf_curves) >= 1
    scan = hopf_points(p, 1e5)
    assert [round(h.param, 2) for h in scan.hopf] == [10.64, 41.81, 128.80]
    for h in scan.hopf:          # an independent slice, not one of the check slices
        assert hopf_on_curves(d.hopf_curves, h.param, 1e5, h.freq_hz, d.window.scales)
    assert d.settings["hopf_check_dfz"] == 2.5e4


def test_path_without_isolas_gives_no_shimmy_free_verdict() -> None:
    # mu = 0, 220 -> 240 m/s at 1.5e5 N: straight rolling stable along the path (the
    # 'straight' face of diagram --mu 0), no Hopf point on it. Without the isola search a
    # stable orbit coexisting with it is not looked for: no verdict (None), not True.
    from analyses.operations.paths import line_path
    from analyses.operations.risk import analyze_path
    path = line_path(220.0, 240.0, 1.5e5)
    off = analyze_path(Parameters(mu=0.0), path, isolas=False)
    assert off.complete and not off.intervals and off.straight_rolling_stable is True
    assert off.isolas_searched is False and off.shimmy_free is None
    assert off.summary()["shimmy_free"] is None and off.summary()["isolas_searched"] is False
