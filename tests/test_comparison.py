"""Cross-validation of the reduced models against the multibody model, and the report.

The reference is the Lagrangian variant of the reduced equations; the matched multibody model
is checked against it (tolerances: comparison.metrics), the paper's equations are a
model-form comparison. The numbers asserted here come from independent computations: the
reduced kernels (generated from the Lagrangian) against Exudyn's assembled system, and
first-order perturbation theory against the computed model-form shifts.
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
import subprocess

import numpy as np
import pytest

from comparison import ReportSettings, run_report
from comparison.configs import REFERENCE
from comparison.cycles import PAPER_SAMPLES, compare_cycles
from comparison.diagrams import CurveSpec, DiagramSlice
from comparison.freeplay import FreeplaySpec
from comparison.hopf import compare_hopf
from comparison.linear import compare_linear
from comparison.metrics import PAPER_MODEL
from continuation import Window
from multibody import MultibodyBackend
from reduced_model import Parameters

LAGRANGIAN = "equations" in [f.name for f in dataclasses.fields(Parameters)]
pytestmark = pytest.mark.skipif(
    not LAGRANGIAN, reason="reduced_model.Parameters has no 'equations' option yet: the "
                           "Lagrangian variant (issue 12 item 3) is the comparison's reference")


@pytest.fixture(scope="module")
def backends() -> dict:
    return {"matched": MultibodyBackend(mass="matched", gyroscopic=False)}


def test_linear_and_hopf_mu24_three_models(backends) -> None:
    """mu = 24 deg: the matched multibody model equals the Lagrangian variant to 1e-11 in
    eigenvalues and Hopf velocities (measured 5e-14 and 2e-12) and to 1e-3 in l1 (measured
    1.1e-4); the paper's equations differ by O(delta): eigenvalues by up to 1.1e-3 (below
    |delta| of straight rolling there, 5e-4 to 2.9e-3), the Fig. 13 Hopf points by 2.05 %,
    1.97 % and 0.43 %, which first-order perturbation by the O(delta) terms of the Jacobian
    predicts to within 5 % of the shift."""
    lin, _ = compare_linear(24.0, (10.0, 40.0), (1e5, 5e5), (REFERENCE,), backends)
    hopf, pairs = compare_hopf(24.0, 5e5, (REFERENCE,), backends)
    checked = [m for m in lin + hopf if m.kind == "checked"]
    assert len(checked) == 3 + 9 and all(m.passed for m in checked)
    assert max(m.difference for m in lin if m.kind == "checked") < 1e-11
    assert max(m.difference for m in hopf if m.kind == "checked" and
               m.label.endswith(": V")) < 1e-10
    mf = [m for m in lin if m.kind == "model-form"]
    assert all(m.model == PAPER_MODEL and m.passed is None and m.tolerance is None for m in mf)
    assert all(1e-8 < m.difference < m.estimate for m in mf)
    assert max(m.difference for m in mf) == pytest.approx(1.12e-3, rel=0.01)
    vs = [m for m in hopf if m.kind == "model-form" and m.label.endswith(": V")]
    assert [round(m.reference, 4) for m in vs] == [2.7792, 10.3038, 183.2825]
    assert [round(m.value, 4) for m in vs] == [2.7222, 10.5113, 184.0761]
    for m in vs:
        assert m.estimate == pytest.approx(m.difference, rel=0.05)
    assert {p.family for p in pairs} == {"delta", "beta"}


def test_fig7_cycle_and_passive_deflection(backends) -> None:
    """Fig. 7 (mu = 0, V = 40 m/s, Fz = 2e5 N), compared as orbits: the multibody orbit,
    corrected by collocation from the Lagrangian variant's on the same mesh, agrees in type,
    frequency, psi amplitude and delta~ to 1e-6 (measured 3e-14: the residuals are equal to
    2.5e-14). The passive beta~ (twice the shimmy frequency) is a sensitivity: 0.00545 mm in
    the variant and the multibody model (agreeing to 1e-3), 0.0247 mm - 4.5 times more - in
    the paper's equations, whose O(delta) inertial terms drive it at second order."""
    metrics, orbit, orbits = compare_cycles(PAPER_SAMPLES[0], (REFERENCE,), backends,
                                            t_end=6.0)
    assert orbit.dominant_dof == "psi" and orbit.corrected
    assert orbit.psi_amp_deg == pytest.approx(8.9798, abs=1e-3)
    checked = [m for m in metrics if m.kind == "checked"]
    assert len(checked) == 4 and all(m.passed for m in checked)
    assert max(m.difference for m in checked) < 1e-9
    passive = {m.model: m for m in metrics if "passive" in m.label}
    assert set(passive) == {PAPER_MODEL, "multibody matched"}
    assert all(m.passed is None and m.tolerance is None for m in passive.values())
    ref = passive["multibody matched"].reference
    assert ref == pytest.approx(0.00545, abs=5e-5)
    assert passive["multibody matched"].value == pytest.approx(ref, rel=1e-3)
    assert passive[PAPER_MODEL].value / ref == pytest.approx(4.5, abs=0.2)
    assert [o.model for o in orbits] == [PAPER_MODEL, "multibody matched"]
    mb = orbits[1]
    assert mb.converged and mb.stable is True and mb.how == "the reference orbit"
    # aligned in phase: every orbit's psi is largest at t = 0
    for o in (orbit.orbit, *orbits):
        assert int(np.argmax(o.signals["psi"])) == 0 and o.t[0] == 0.0


def test_other_parameters_orbits_compared_as_orbits(tmp_path) -> None:
    """`report --param c_psi=600 --rho 5` at the Fig. 14 point (mu = 24 deg, V = 30 m/s):
    simulation windows compared the models on different attractors there (psi amplitude
    7.518 against 7.591 deg, beta~ 20.20 against 20.66 mm: four failures). As orbits - the
    multibody orbit corrected from the reference's - they agree to 1e-6 (measured 1e-10);
    the reference's psi-shimmy orbit there is unstable, which the report says; and the start
    of the Fig. 14 beta sample reaches the same psi-shimmy orbit, so that sample is left out
    with the reason instead of being compared twice."""
    base = Parameters(c_psi=600.0, rho=5.0)
    settings = ReportSettings(mu_list=(24.0,), V_grid=(40.0,), Fz_grid=(5e5,),
                              hopf_fz=(5e5,), samples=(PAPER_SAMPLES[2], PAPER_SAMPLES[4]),
                              configurations=(REFERENCE,), hopf_curves=False, diagrams=False,
                              base=base)
    res = run_report(tmp_path, settings, progress=False)
    assert res.passed
    cyc = [m for m in res.of("cycle", "checked")]
    assert len(cyc) == 4 and max(m.difference for m in cyc) < 1e-6
    psi = next(m for m in cyc if m.label.endswith("psi amplitude"))
    assert psi.reference == pytest.approx(7.518, abs=1e-3)
    notes = res.settings["notes"]
    assert any(n.startswith("Fig. 14 beta") and "same orbit as Fig. 14 psi" in n
               for n in notes), notes
    assert any(n.startswith("Fig. 14 psi") and "unstable" in n for n in notes), notes
    # eigenvalue rows show the eigenvalue, not its modulus
    lin = res.of("linear", "checked")[0]
    assert lin.reference_im is not None and abs(lin.reference_im) > 10 * abs(lin.reference)
    md = (tmp_path / "report.md").read_text()
    assert f"{lin.reference:.6g} {'+' if lin.reference_im >= 0 else '-'} " \
           f"{abs(lin.reference_im):.6g}i" in md
    assert "Quick report (--quick)" in md


#: A slice and a Hopf-curve window cheap enough for the test suite: the delta-shimmy branch of
#: Fig. 9b up to V = 24 m/s (its torus point at 20.02 m/s bounds the stable delta-shimmy) and
#: the Hopf curves near Fz = 4e5 N at mu = 0.
TEST_SLICE = DiagramSlice("Fig. 9b delta branch", 0.0, 4e5, ("delta",), "delta-stable",
                          v_min=7.0, v_max=22.0)
TEST_CURVES = CurveSpec(0.0, Window(0.05, 20.0, 3.5e5, 4.5e5), (4e5,), (3.8e5, 4.2e5),
                        ds_max=0.05)


@pytest.mark.slow
def test_report_files_and_browser(tmp_path) -> None:
    """The report with its diagram section (reduced to the slice and window above): verdict,
    counts and the special-point table in the summary, the Markdown in the same order, and the
    page as a real browser renders it (DOM: verdict, number of checked metrics, the new
    section's table; no test marker in sight). The torus point moves from 20.0460 (paper) to
    20.0216 (Lagrangian variant and multibody, 3e-13 apart)."""
    settings = ReportSettings(mu_list=(0.0,), V_grid=(40.0,), Fz_grid=(2e5,), hopf_fz=(2e5,),
                              samples=PAPER_SAMPLES[:1], configurations=(REFERENCE,),
                              cycle_t_end=6.0, hopf_curves=False, diagrams=True,
                              diagram_workers=1, diagram_slices=(TEST_SLICE,),
                              diagram_curves=(TEST_CURVES,),
                              freeplay_spec=FreeplaySpec(v_min=2.5, v_max=3.5, ntst=60))
    res = run_report(tmp_path, settings, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["passed"] is True and summary["passed"] == res.passed
    assert [g["group"] for g in summary["groups"]] == ["linear", "hopf", "cycle", "diagram",
                                                       "freeplay"]
    assert all(g["passed"] and g["worst_ratio"] < 1.0 for g in summary["groups"])
    n_checked = summary["n_checked"]
    assert n_checked == len(res.checked) > 20
    assert all({"name", "label", "kind", "reference", "value", "tolerance", "passed"}
               <= set(m) for m in summary["metrics"])
    tr = [m for m in res.of("diagram", "checked") if "torus point" in m.label]
    assert len(tr) == 1 and tr[0].reference == pytest.approx(20.0216, abs=1e-4)
    assert tr[0].difference < 1e-10
    rows = summary["tables"]["special_points"]
    row = next(r for r in rows if r["point"].startswith("torus point"))
    assert row["models"][PAPER_MODEL]["V"] == pytest.approx(20.0460, abs=1e-4)
    assert row["models"]["multibody matched"]["shift"] == pytest.approx(0.0, abs=1e-10)
    curve_checks = [m for m in res.of("diagram", "checked") if m.label.startswith("Hopf curves")]
    assert len(curve_checks) >= 4 and max(m.difference for m in curve_checks) < 1e-6
    for f in summary["figures"]:
        assert (tmp_path / f).stat().st_size > 5000
    md = (tmp_path / "report.md").read_text()
    order = [md.index(h) for h in ("## Answer", "## Summary", "## Linear modes", "## Hopf points",
                                   "## Limit cycles", "## Bifurcation diagrams")]
    assert order == sorted(order) and "PASSED" in md
    assert "How far each special point moves" in md
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("Debian's chromium is not installed (README's test command installs it)")
    out = subprocess.run(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", f"--user-data-dir={tmp_path / 'chrome'}",
         "--virtual-time-budget=10000", "--dump-dom", (tmp_path / "report.html").as_uri()],
        capture_output=True, text=True, timeout=120)
    dom = out.stdout
    n = len(summary["figures"])
    assert f"figures-loaded:{n}/{n}" in dom, dom[-500:]
    assert 'id="figure-check" hidden' in dom          # the marker is out of sight
    assert f'data-n-checked="{n_checked}"' in dom and f"PASSED: {n_checked} checked" in dom
    assert 'id="summary"' in dom and dom.count("<tr class=\"pass\"") >= 4
    table = dom[dom.index('id="special-points"'):]
    table = table[:table.index("</table>")]
    assert "torus point, delta-shimmy branch" in table and "20.0216" in table
    assert "20.046" in table
    assert not math.isnan(res.timings["diagrams"])
    # the first screen: the answer table and the paper's diagrams, before the verification
    assert dom.index('id="answer"') < dom.index('id="summary-section"')
    ans = dom[dom.index('id="answers-fig_9b_delta_branch"'):]
    ans = ans[:ans.index("</table>")]
    lag = next(r for r in summary["tables"]["answers"]["slices"][0]["models"]
               if r["model"] == "Lagrangian variant")
    (lo, hi), = lag["stable"]["delta"]
    assert lo == pytest.approx(20.0216, abs=1e-4) and hi == 22.0   # up to the window's end
    for model in ("Lagrangian variant", "paper's equations", "multibody matched"):
        assert f"<td>{model}" in ans
    assert f"({lo:.5g}, 22)" in ans
    first = dom[dom.index('id="answer"'):dom.index('id="summary-section"')]
    assert first.count("<img class=\"fig\"") == 2          # the slice and the Hopf curves
    assert "diagram_fig_9b_delta_branch.png" in first and "hopf_curves_mu0.png" in first
    # figures readable: fonts >= 9 pt at the size shown (100 CSS px per inch of figure)
    for name, info in summary["tables"]["figures"].items():
        assert info["min_font_pt"] >= 9.0, name
        assert info["shown_width_px"] == round(100 * info["width_in"]) <= 700
        assert f'data-file="{name}" width="{info["shown_width_px"]}"' in dom
    # the freeplay answer on the first screen; the interactive page linked and rendered
    assert 'id="answers-freeplay"' in first and 'id="freeplay-answer"' in first
    if summary["tables"]["interactive"].get("file"):
        assert '<a href="interactive.html">' in first
        out = subprocess.run(
            [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-background-networking", f"--user-data-dir={tmp_path / 'chrome2'}",
             "--virtual-time-budget=10000", "--dump-dom",
             (tmp_path / "interactive.html").as_uri()],
            capture_output=True, text=True, timeout=120)
        page = out.stdout
        assert page.count('class="plot-container plotly"') == 2, page[-500:]
        assert "Fig. 9b delta branch" in page and "Freeplay: d 0.5 deg" in page


def test_fig13_tristable_ends_multibody_equals_lagrangian() -> None:
    """mu = 24 deg, Fz = 5e5 N (Fig. 13): the tristable interval is bounded below by the torus
    point of the delta-shimmy branch and above by the upper fold of the psi-shimmy isola. In
    the Lagrangian variant: 14.32622 and 45.45908 m/s (the paper's equations: 14.49108 and
    44.21734, model-form shifts of 1.1 % and 2.8 %). The multibody model, continued from the
    variant's torus orbit and from an orbit of the isola 0.4 m/s below its fold, finds both
    to 1e-4 (the checked tolerance; measured 1e-9 for the torus point, 1e-6 for the fold,
    whose location moves by that much with the adapted mesh of the path that reaches it)."""
    from analyses.bifurcation import hopf_points
    from continuation import ContinuationSettings, OrbitGuess, continuation
    from multibody import MultibodyProblem
    from reduced_model import simulate
    from reduced_model.problem import MLGProblem

    lag = MLGProblem(Parameters(mu=24.0, equations="lagrangian"))
    mb = MultibodyProblem(Parameters(mu=24.0))
    h = hopf_points(lag.params, 5e5, 5.0, 20.0).hopf[0]
    delta_branch = continuation(h, settings=ContinuationSettings(ds=0.05, ds_max=1.0,
                                                                 p_min=5.0, p_max=16.0))
    tr = delta_branch.point("TR", 1)
    run = simulate(lag.params, 30.0, 5e5, 15.0, init={"psi": 10.0}, sample_rate=2000.0)
    m = run.t >= 12.0
    guess = OrbitGuess.from_samples(lag, run.t[m], run.x[m], lag.with_values(V=30.0, Fz=5e5),
                                    "V")
    isola = continuation(guess, settings=ContinuationSettings(ds=0.5, ds_max=2.0, p_min=5.0,
                                                              p_max=60.0, max_steps=16))
    lpc = isola.point("LPC", 1)
    assert tr.param == pytest.approx(14.32622, abs=1e-5)
    assert lpc.param == pytest.approx(45.45908, abs=2e-4)    # located on another mesh: 1e-6
    def on_mb(br, k: int) -> OrbitGuess:
        t, X = br.orbit(k, 200)
        return OrbitGuess(problem=mb, period=float(br.period[k]), tau=t / br.period[k],
                          states=X, p=mb.with_values(V=float(br.param[k]), Fz=5e5), param="V")

    k = int(np.argmin(np.abs(isola.param[:lpc.index] - (lpc.param - 0.4))))
    mb_lpc = continuation(on_mb(isola, k), settings=ContinuationSettings(
        ds=0.2, ds_max=0.2, p_min=40.0, p_max=50.0, max_steps=8)).point("LPC", 1)
    mb_tr = continuation(on_mb(delta_branch, tr.index + 1), settings=ContinuationSettings(
        ds=0.05, ds_max=0.2, p_min=tr.param - 0.05, p_max=16.0), direction=-1).point("TR", 1)
    assert mb_tr.param == pytest.approx(tr.param, rel=1e-4)
    assert mb_lpc.param == pytest.approx(lpc.param, rel=1e-4)
    assert mb_lpc.dominant_dof == "psi" and mb_tr.dominant_dof == "delta"


def test_report_on_other_parameters(tmp_path) -> None:
    """The report on parameters other than Table 1 (`report --param c_psi=600`): every model
    runs on them - the reference's Hopf points are those of the Lagrangian variant with
    c_psi = 600 computed directly, not Table 1's - the matched multibody model still equals
    the reference (the check does not depend on the parameters), and the report says on
    which parameters it ran."""
    from analyses.bifurcation import hopf_points

    base = Parameters(c_psi=600.0)
    settings = ReportSettings(mu_list=(0.0,), V_grid=(40.0,), Fz_grid=(2e5,), hopf_fz=(2e5,),
                              samples=(), configurations=(REFERENCE,), hopf_curves=False,
                              diagrams=False, base=base)
    res = run_report(tmp_path / "api", settings, progress=False)
    assert res.passed and len(res.checked) > 5
    vs = sorted(m.reference for m in res.of("hopf") if m.label.endswith(": V"))
    own = sorted(h.param for h in hopf_points(Parameters(mu=0.0, c_psi=600.0,
                                                         equations="lagrangian"), 2e5).hopf)
    table1 = sorted(h.param for h in hopf_points(Parameters(mu=0.0, equations="lagrangian"),
                                                 2e5).hopf)
    assert sorted(set(round(v, 9) for v in vs)) == [round(v, 9) for v in own]
    assert [round(v, 3) for v in own] != [round(v, 3) for v in table1]
    md = (tmp_path / "api" / "report.md").read_text()
    assert "Parameters: Table 1 of Howcroft et al. 2013 with c_psi = 600.0." in md
    # the command line passes --param/--params/--rho on (Table 1 itself as None)
    from mlg_shimmy.commands.report import _settings
    assert _settings((0.0,), base).base == base
    assert _settings((0.0,), Parameters()).base is None
    # with the psi damper at 5000 N m s/rad the Fig. 7 point has no limit cycle: the sample
    # is left out with a note, not compared as a decaying transient
    strong = dataclasses.replace(settings, samples=PAPER_SAMPLES[:1], cycle_t_end=6.0,
                                 base=Parameters(c_psi=5000.0))
    res = run_report(tmp_path / "strong", strong, progress=False)
    assert res.passed and not res.of("cycle")
    assert res.settings["notes"] == ["Fig. 7 (mu 0 deg, V 40 m/s, Fz 2e5 N): the reference "
                                     "has no limit cycle there with these parameters; sample "
                                     "left out"]
