"""The report's freeplay section (issue 26), its interactive page and the orbit overlay's
legend (issue 27 leftovers).

The freeplay cycle at mu 0, V 3 m/s, Fz 2e5 N, d 0.5 deg, eps 0.05 deg: the matched
multibody model's orbit, corrected by collocation from the Lagrangian variant's on the same
mesh, has its psi amplitude and frequency to 1e-6 (the issue's cross-check tolerance;
measured 4e-14 and 1e-16); the paper's equations differ by O(delta) terms (measured 8.8e-6
and 2.1e-6, below the O(delta) estimate 1.1e-4); the reference's orbit agrees with an
independent simulation (located peaks and zero crossings) to 1e-4 (the issue's
simulation-against-continuation tolerance).
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from comparison import ReportSettings, run_report
from comparison.configs import REFERENCE
from comparison.figures import min_font_pt, orbit_overlay_figure
from comparison.freeplay import FreeplaySpec, compare_freeplay, freeplay_answer
from comparison.interactive import INTERACTIVE_FILE, plotly_available, write_interactive
from comparison.metrics import PAPER_MODEL, REFERENCE_MODEL
from multibody import MultibodyBackend
from reduced_model import Parameters
from reduced_model.errors import ParameterError

#: A branch window cheap enough for the suite (the default report's is V in [1, 5] m/s at
#: NTST 100, 20-30 s): V in [2.5, 3.5] m/s at NTST 60, about 3 s.
SMALL = FreeplaySpec(v_min=2.5, v_max=3.5, ntst=60)


@pytest.fixture(scope="module")
def cycle():
    backends = {"matched": MultibodyBackend(mass="matched", gyroscopic=False)}
    return compare_freeplay(FreeplaySpec(), (REFERENCE,), backends, branch=False)


def test_freeplay_cycle_agrees_between_the_models(cycle) -> None:
    from reduced_model.freeplay_cycles import simulated_cycle

    metrics, out = cycle
    assert [o.model for o in out.orbits] == [REFERENCE_MODEL, PAPER_MODEL, "multibody matched"]
    ref = out.orbits[0]
    assert ref.stable is True and ref.psi_amp_deg > out.spec.d     # a cycle beyond the stops
    chk = [m for m in metrics if m.kind == "checked"]
    assert {m.unit for m in chk} == {"deg", "Hz"} and len(chk) == 2
    assert all(m.group == "freeplay" and m.tolerance == 1e-6 and m.passed for m in chk)
    assert max(m.difference for m in chk) < 1e-6
    # the paper's equations beside them: a model-form difference, O(delta), not zero
    mf = [m for m in metrics if m.kind == "model-form"]
    assert len(mf) == 2 and all(0 < m.difference < m.estimate for m in mf)
    # the reference's collocation orbit against an independent simulation of the same model
    sim, _ = simulated_cycle(Parameters(mu=0.0, equations="lagrangian", freeplay_psi=0.5,
                                        freeplay_smoothing=0.05), 3.0, 2e5, t_settle=30.0,
                             t_measure=1.0)
    assert abs(sim.amplitude - ref.psi_amp_deg) / sim.amplitude < 1e-4
    assert abs(sim.frequency - ref.freq_hz) / sim.frequency < 1e-4
    assert out.v_linear_hopf == pytest.approx(4.4775228, abs=1e-6)


def test_overlay_legend_covers_no_data(cycle) -> None:
    """The orbit overlay's legend sits below the panels: its box overlaps no axes."""
    _, out = cycle
    fig = orbit_overlay_figure(list(out.orbits), "freeplay cycle")
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    assert not any(ax.get_legend() for ax in fig.axes)
    (leg,) = fig.legends
    box = leg.get_window_extent(r)
    for ax in fig.axes:
        assert not box.overlaps(ax.get_window_extent(r)), ax.get_ylabel()
    assert min_font_pt(fig) >= 9.0


def test_freeplay_spec_refuses_bad_input() -> None:
    with pytest.raises(ParameterError, match="eps"):
        FreeplaySpec(eps=0.0)
    with pytest.raises(ParameterError, match="v_min < V < v_max"):
        FreeplaySpec(V=6.0)


def test_report_has_the_freeplay_section(tmp_path) -> None:
    """The section in summary.json, report.md and report.html (first screen: the cycle in
    every model and the answer sentence), its figure readable, and the link to the
    interactive page when plotly is importable (the hint otherwise)."""
    settings = ReportSettings(mu_list=(0.0,), V_grid=(40.0,), Fz_grid=(2e5,), hopf_fz=(),
                              samples=(), configurations=(REFERENCE,),
                              hopf_curves=False, diagrams=False, freeplay=True,
                              freeplay_spec=SMALL)
    res = run_report(tmp_path, settings, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    (g,) = [g for g in summary["groups"] if g["group"] == "freeplay"]
    assert g["passed"] and g["n_checked"] == 2 and g["worst_ratio"] < 1.0
    fp = summary["tables"]["freeplay"]
    assert [o["model"] for o in fp["orbits"]] == [REFERENCE_MODEL, PAPER_MODEL,
                                                  "multibody matched"]
    b = fp["branch"]
    assert b["status"] == "completed" and b["n_orbits"] > 10
    (rng,) = b["ranges"]                 # stable over the whole small window
    assert (rng["v_lo"], rng["v_hi"]) == (2.5, 3.5) and rng["lo_kind"] == "window"
    assert rng["lo_end"] == "window" and rng["hi_end"] == rng["hi_kind"]
    assert all(o["metric_class"] == o["kind"] for o in fp["orbits"])
    assert fp["answer"].startswith("With 0.5 deg freeplay") and "4.4775 m/s" in fp["answer"]
    md = (tmp_path / "report.md").read_text()
    assert md.index("### Freeplay: the torsional limit cycle") < md.index("## Summary")
    assert "## Freeplay: torsional shimmy below the linear critical speed" in md
    assert "freeplay.png" in summary["figures"]
    assert summary["tables"]["figures"]["freeplay.png"]["min_font_pt"] >= 9.0
    page = (tmp_path / "report.html").read_text()
    assert "id='answers-freeplay'" in page and "id='freeplay-answer'" in page
    assert res.timings["freeplay"] > 0
    if plotly_available():
        assert f"<a href='{INTERACTIVE_FILE}'>" in page and f"]({INTERACTIVE_FILE})" in md
        inter = (tmp_path / INTERACTIVE_FILE).read_text()
        assert "Freeplay: d 0.5 deg" in inter and "plotly" in inter
    else:
        assert 'pip install -e ".[interactive]"' in md


def test_interactive_page_without_plotly(tmp_path, monkeypatch, cycle) -> None:
    """Without plotly no page is written and the report says how to get it."""
    from comparison.metrics import ComparisonResult
    from comparison.report import _Figures, _html, _markdown

    _, out = cycle
    for name in [m for m in sys.modules if m == "plotly" or m.startswith("plotly.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "plotly", None)              # import plotly fails
    monkeypatch.setitem(sys.modules, "plotly.graph_objects", None)
    assert not plotly_available()
    got = write_interactive(tmp_path, None, (), out)
    assert "hint" in got and not (tmp_path / INTERACTIVE_FILE).exists()
    res = ComparisonResult(metrics=(), settings={"diagrams": True},
                           tables={"interactive": got})
    figs = _Figures(tmp_path)
    for text in (_markdown(res, figs), _html(res, figs)):
        assert 'pip install -e ' in text and "[interactive]" in text
        assert INTERACTIVE_FILE not in text


def test_freeplay_answer_names_the_range_ends(cycle) -> None:
    """The first screen's sentence, from a branch's ranges: both ends with their kinds, the
    coexistence interval, and the smoothing's Hopf point called what it is."""
    import dataclasses

    from analyses.freeplay_study import FreeplayBranch, ShimmyRange

    _, out = cycle
    b = FreeplayBranch(0.5, 0.05, *([np.zeros(1)] * 4), (),
                       (ShimmyRange(1.165, 1.591, "H", "TR", 0.07, 0.62, False),
                        ShimmyRange(1.5446, 4.4775, "LPC", "linear Hopf", 0.64, 6.97, False)),
                       "test", "completed", "")
    words = freeplay_answer(dataclasses.replace(out, branch=b))
    assert "from V = 1.1650 to 4.4775 m/s" in words
    assert "[1.1650 (H), 1.5910 (TR)]" in words and "1.5446 (LPC)" in words
    assert "coexist for V in (1.5446, 1.5910)" in words and "residual torsional" in words


def test_quick_report_says_it_has_no_freeplay_section(tmp_path) -> None:
    """``--quick`` (no diagram section) skips the freeplay section and says so."""
    from comparison.metrics import ComparisonResult
    from comparison.report import _Figures, _markdown

    assert not ReportSettings(diagrams=False).with_freeplay
    assert ReportSettings().with_freeplay and ReportSettings(diagrams=False,
                                                             freeplay=True).with_freeplay
    md = _markdown(ComparisonResult(metrics=(), settings={"diagrams": False}),
                   _Figures(tmp_path))
    assert "Freeplay: no section in the quick report (--quick)" in md


def test_an_interrupted_branch_stops_the_section(monkeypatch) -> None:
    """A Ctrl-C that the continuation turned into a partial (interrupted) branch stops the
    section under the command line's interrupt scope, instead of reporting the partial
    branch's ranges as the answer."""
    import analyses.freeplay_study as fs
    from continuation import interrupt

    def interrupted_branch(*args, **kwargs):
        interrupt.note_interrupt()          # what the engine does when it absorbs a Ctrl-C
        return None

    monkeypatch.setattr(fs, "freeplay_branch", interrupted_branch)
    spec = FreeplaySpec(t_end=4.0)
    with interrupt.InterruptScope():
        with pytest.raises(KeyboardInterrupt):
            compare_freeplay(spec, (), {}, branch=True)
