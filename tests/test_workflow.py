"""Runs you can name, reopen, continue, compare and read (issue 27): results that carry their
model, labelled special points, `show`/`continue`/`plot`, units in CSV headers, progress that
tracks the window, short reprs, a closed pipe."""

from __future__ import annotations

import csv
import io
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from _cli import run

from analyses.runs import load_run, run_labels
from continuation import (
    ContinuationSettings,
    EquilibriumBranch,
    FunctionProblem,
    ParameterError,
    continuation,
    registry,
)
from continuation.progress import Progress
from reduced_model import Parameters
from reduced_model.problem import MLGProblem

ROOT = Path(__file__).resolve().parents[1]


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def fig9b_run(tmp_path_factory) -> Path:
    """`branch --mu 0 --fz 4e5 --no-isolas --out DIR` (the paper's Fig. 9b branches)."""
    out = tmp_path_factory.mktemp("fig9b")
    from mlg_shimmy.cli import main
    assert main(["branch", "--mu", "0", "--fz", "4e5", "--no-isolas", "--out", str(out)]) == 0
    return out


def _gear_hopf_branch() -> EquilibriumBranch:
    gear = MLGProblem(Parameters(mu=0.0))
    return continuation(gear, np.zeros(7), gear.with_values(V=0.05, Fz=2e5), "V",
                        settings=ContinuationSettings(p_min=0.05, p_max=20.0))


# ----------------------------------------------------------------------------- the model
def test_a_loaded_branch_continues_with_no_extra_step_in_a_fresh_process(tmp_path) -> None:
    eq = _gear_hopf_branch()
    eq.save(tmp_path / "eq.npz")
    st = ContinuationSettings(p_min=4.0, p_max=20.0, ntst=20, max_steps=12)
    here = continuation(eq.point("H", 1), settings=st)
    code = (
        "import numpy as np, sys\n"
        "import reduced_model.problem\n"            # the model's package: registers its kind
        "from continuation import EquilibriumBranch, ContinuationSettings, continuation\n"
        f"eq = EquilibriumBranch.load({str(tmp_path / 'eq.npz')!r})\n"
        "st = ContinuationSettings(p_min=4.0, p_max=20.0, ntst=20, max_steps=12)\n"
        "cyc = continuation(eq.point('H', 1), settings=st)\n"
        "np.save(sys.argv[1], np.c_[cyc.param, cyc.period])\n")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "there.npy")],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    there = np.load(tmp_path / "there.npy")
    # the same problem rebuilt from the file: the same branch, bit for bit
    np.testing.assert_array_equal(there, np.c_[here.param, here.period])


def test_loading_rebinds_the_model_and_keeps_the_spec(tmp_path) -> None:
    eq = _gear_hopf_branch()
    eq.save(tmp_path / "eq.npz")
    registry._CACHE.clear()                      # as in a new session
    back = EquilibriumBranch.load(tmp_path / "eq.npz")
    assert isinstance(back.problem, MLGProblem) and back.problem is not eq.problem
    assert back.problem.params == eq.problem.params
    np.testing.assert_array_equal(back.problem.p0, eq.problem.p0)
    assert back.problem_spec == eq.problem_spec
    h = back.point("H", 1)
    assert h.problem is back.problem
    assert h.value("Fz") == 2e5


def test_an_unbound_result_says_how_to_bind_it(tmp_path) -> None:
    # a problem of Python callables has no spec: the message names the fix
    prob = FunctionProblem(lambda x, q: np.array([q[0] * x[0] - x[1] - x[0] * (x[0] ** 2 +
                                                                                 x[1] ** 2),
                                                  x[0] + q[0] * x[1] - x[1] * (x[0] ** 2 +
                                                                               x[1] ** 2)]),
                           2, ("mu",), [-0.5])
    eq = continuation(prob, np.zeros(2), prob.p0, "mu",
                      settings=ContinuationSettings(p_min=-0.5, p_max=0.5, ds=0.1))
    eq.save(tmp_path / "f.npz")
    back = EquilibriumBranch.load(tmp_path / "f.npz")
    assert back.problem is None and back.problem_spec == ""
    with pytest.raises(ParameterError, match=r"with_problem"):
        continuation(back.point("H", 1))
    # a kind no imported package registered: the message names the module to import
    spec = json.dumps({"kind": "nobody/else", "module": "somepkg.models", "args": {}})
    msg = registry.unbound_message(spec, "this point")
    assert "somepkg.models" in msg and "with_problem" in msg
    assert registry.rebuild_problem(spec) is None
    assert registry.rebuild_problem("{not json") is None
    # arguments the package refuses: unbound, not an exception
    bad = json.dumps({"kind": "mlg-shimmy/reduced", "module": "x", "args": {"params": 3}})
    assert registry.rebuild_problem(bad) is None
    with pytest.raises(ValueError, match="non-empty"):
        registry.register_problem("", lambda a: None)


def test_a_subclass_of_the_gear_problem_is_not_rebuilt_as_the_gear() -> None:
    class Variant(MLGProblem):
        pass

    assert MLGProblem().spec()["kind"] == "mlg-shimmy/reduced"
    assert Variant().spec() is None


# ----------------------------------------------------------------------------- show
def test_show_numbers_the_special_points_of_a_saved_run(capsys, fig9b_run) -> None:
    code, out, err = run(capsys, "show", str(fig9b_run), "--json")
    assert code == 0, err
    rows = json.loads(out)
    assert [r["label"] for r in rows] == list(range(1, len(rows) + 1))
    assert all({"label", "type", "v"} <= set(r) for r in rows)
    from analyses.bifurcation import BifurcationDiagram
    d = BifurcationDiagram.load(fig9b_run / "branches.npz")
    tr = sorted(s.param for br in d.branches for s in br.special_points if s.type == "TR")
    assert sorted(r["v"] for r in rows if r["type"] == "TR") == tr
    # the paper's torus points bounding the bistability (Fig. 9b: about 19.5 and 205.7 m/s)
    assert tr == pytest.approx([20.046, 205.686], abs=1e-3)
    # a TR orbit's amplitudes are the orbit's own (half peak-to-peak) in deg and mm
    r14 = next(r for r in rows if r["type"] == "TR" and r["v"] < 100)
    lp = load_run(fig9b_run).point(r14["label"])
    prof = lp.point.profile
    obs = lp.branch.problem.observables(prof, lp.point.p)
    assert r14["psi_amplitude"] == pytest.approx(0.5 * np.ptp(obs["psi"]), rel=1e-12)
    assert r14["stability"] in ("stable", "unstable")
    code, text, _ = run(capsys, "show", str(fig9b_run))
    assert code == 0 and "LAB" in text and "psi [deg]" in text and "TR" in text


def test_show_refuses_what_is_not_a_run(capsys, tmp_path) -> None:
    code, _, err = run(capsys, "show", str(tmp_path))
    assert code == 2 and "without a run" in err
    (tmp_path / "x.npz").write_bytes(b"not a zip")
    code, _, err = run(capsys, "show", str(tmp_path / "x.npz"))
    assert code == 2 and "x.npz" in err


# ----------------------------------------------------------------------------- continue
@pytest.mark.slow
def test_continue_from_a_torus_label_into_its_curve_cli_and_python(capsys, fig9b_run,
                                                                   tmp_path) -> None:
    rows = json.loads(run(capsys, "show", str(fig9b_run), "--json")[1])
    tr = next(r for r in rows if r["type"] == "TR" and r["v"] < 100)
    out = tmp_path / "tr"
    code, text, err = run(capsys, "continue", str(fig9b_run), str(tr["label"]), "--in",
                          "V,Fz", "--max-steps", "8", "--out", str(out))
    assert code in (0, 1), err           # 8 steps: the curve stops at its step limit
    curve = load_run(out).result
    # the torus curve passes through the TR point it started from: (V_TR, 4e5 N)
    k = int(np.argmin(np.abs(curve.b - 4e5)))
    assert curve.b[k] == pytest.approx(4e5, rel=1e-9)
    assert curve.a[k] == pytest.approx(tr["v"], rel=1e-7)
    with open(out / "run.csv") as fh:
        header = next(csv.reader(fh))
    assert header[:3] == ["V [m/s]", "Fz [N]", "period [s]"]
    # the same from Python after a fresh load, in a new process
    code_py = (
        "import sys, numpy as np\n"
        "from analyses.runs import load_run\n"
        "from continuation import continuation, ContinuationSettings, Window\n"
        f"run = load_run({str(fig9b_run)!r})\n"
        f"pt = run.point({tr['label']}).point\n"
        "st = ContinuationSettings(window=Window(pt.settings.p_min, pt.settings.p_max, 0.0, "
        "1e6), max_steps=8)\n"
        "c = continuation(pt, ('V', 'Fz'), settings=st, direction='both')\n"
        "np.save(sys.argv[1], np.c_[c.a, c.b])\n")
    res = subprocess.run([sys.executable, "-c", code_py, str(tmp_path / "py.npy")],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    np.testing.assert_array_equal(np.load(tmp_path / "py.npy"), np.c_[curve.a, curve.b])


def test_continue_names_a_missing_label(capsys, fig9b_run) -> None:
    code, _, err = run(capsys, "continue", str(fig9b_run), "999")
    assert code == 2 and "label 999" in err and "show" in err


# ----------------------------------------------------------------------------- plot
@pytest.mark.slow
def test_plot_overlays_runs_with_a_legend_naming_what_differs(capsys, fig9b_run,
                                                              tmp_path) -> None:
    other = tmp_path / "c600"
    assert run(capsys, "branch", "--mu", "0", "--fz", "4e5", "--no-isolas", "--param",
               "c_psi=600", "--out", str(other))[0] == 0
    runs = [load_run(fig9b_run), load_run(other)]
    labels, title = run_labels(runs)
    assert labels == ["c_psi = 300 N m s/rad", "c_psi = 600 N m s/rad"]
    assert title == "mu = 0 deg, Fz = 400000 N"
    from analyses.plotting import plot_runs
    ax = plot_runs(runs, "delta")
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend[:2] == labels
    colours = {tuple(ln.get_color()) if not isinstance(ln.get_color(), str) else
               ln.get_color() for ln in ax.get_lines() if ln.get_linestyle() in ("-", "--")}
    assert len(colours) >= 2
    png = tmp_path / "o.png"
    code, _, err = run(capsys, "plot", str(fig9b_run), str(other), "--y", "delta", "--out",
                       str(png))
    assert code == 0, err
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_a_single_run_labels_each_stable_part_with_its_own_type(fig9b_run) -> None:
    from analyses.plotting import multistable_intervals, plot_bifurcation_diagram
    d = load_run(fig9b_run).result
    ax = plot_bifurcation_diagram(d, "psi")
    texts = [t.get_text() for t in ax.texts]
    wanted = [dof for a, b, dof in d.stable_intervals() if dof]
    assert sorted(texts) == sorted({"psi": r"$\psi$-shimmy", "delta": r"$\delta$-shimmy",
                                    "beta": r"$\beta$-shimmy"}[w] for w in wanted)
    # Fig. 9b: psi- and delta-shimmy both stable between the two torus points
    ms = multistable_intervals(d)
    assert len(ms) == 1 and ms[0][2] == 2
    tr = sorted(s.param for br in d.branches for s in br.special_points if s.type == "TR")
    assert ms[0][:2] == pytest.approx(tr, rel=1e-12)
    assert "bistable" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert "c_psi" not in ax.get_title()        # Table 1 values are not named


def test_titles_state_the_non_default_parameters() -> None:
    from analyses.plotting import diagram_title
    assert diagram_title(Parameters(mu=24.0), 5e5) == "mu = 24 deg, Fz = 500000 N"
    assert diagram_title(Parameters(mu=0.0, c_psi=600.0, rho=5.0), 4e5) == \
        "mu = 0 deg, Fz = 400000 N, rho = 5 deg, c_psi = 600 N m s/rad"


# ----------------------------------------------------------------------------- CSV units
def test_csv_headers_and_dataframes_carry_units(tmp_path) -> None:
    eq = _gear_hopf_branch()
    cyc = continuation(eq.point("H", 1), settings=ContinuationSettings(
        p_min=4.0, p_max=20.0, ntst=20, max_steps=6))
    cyc.to_csv(tmp_path / "c.csv")
    with open(tmp_path / "c.csv") as fh:
        header = next(csv.reader(fh))
    for col in ("V [m/s]", "period [s]", "psi_max [deg]", "delta_amplitude [mm]",
                "lambda_max [mm]"):
        assert col in header
    assert "n_unstable" in header and "stable" in header     # no unit, no brackets
    pd = pytest.importorskip("pandas")
    df = cyc.to_dataframe()
    assert isinstance(df, pd.DataFrame)
    assert df.attrs["units"]["psi_max"] == "deg" and df.attrs["units"]["period"] == "s"
    assert "n_unstable" not in df.attrs["units"]


# ----------------------------------------------------------------------------- progress
class _Stream(io.StringIO):
    def isatty(self) -> bool:
        return False


def test_progress_reports_the_window_fraction_as_lines_when_not_a_terminal() -> None:
    s = _Stream()
    p = Progress("cycles in V", 0.0, 10.0, stream=s, interval=0.0)
    for v in (1.0, 2.0, 4.0, 3.0, 6.0):        # it turns at a fold: 1 + 2 + 1 + 3
        p.update(v)
    assert p.fraction == pytest.approx(0.7)
    p.close("completed")
    lines = s.getvalue().splitlines()
    assert len(lines) == 6 and lines[-1].endswith("- completed")
    assert "0% of [0, 10] (1), 1 points" in lines[0]          # a line as soon as it starts
    assert "70% of [0, 10]" in lines[-1] and "5 points" in lines[-1]
    q = Progress("Hopf curve in (V, Fz)", stream=_Stream(), interval=1e9)
    q.update(1.0)
    q.update(2.0)
    assert math.isnan(q.fraction)
    assert len(q.stream.getvalue().splitlines()) == 1          # the first point only


def test_a_branch_with_progress_writes_lines_on_a_redirected_stderr(capsys) -> None:
    eq = _gear_hopf_branch()
    continuation(eq.point("H", 1), settings=ContinuationSettings(
        p_min=4.0, p_max=20.0, ntst=20, max_steps=6), progress=True)
    err = capsys.readouterr().err
    assert "cycles in V:" in err and "% of [4, 20]" in err


# ----------------------------------------------------------------------------- reprs
def test_reprs_are_short_and_have_no_arrays() -> None:
    eq = _gear_hopf_branch()
    h = eq.point("H", 1)
    text = repr(h)
    assert "array(" not in text and len(text) < 160
    assert text.startswith("HopfPoint(H at V = 4.4775") and "Hz" in text
    cyc = continuation(h, settings=ContinuationSettings(p_min=4.0, p_max=20.0, ntst=20,
                                                         max_steps=6))
    assert repr(cyc).startswith("CycleBranch(V from 4.4775") and "array(" not in repr(cyc)
    ep = cyc.point("EP", 1)
    assert "T = " in repr(ep) and " s" in repr(ep) and "array(" not in repr(ep)


# ----------------------------------------------------------------------------- pipes
def test_a_closed_pipe_ends_quietly() -> None:
    code = ("import subprocess, sys\n"
            "p = subprocess.Popen([sys.executable, '-m', 'mlg_shimmy.cli', 'linear', '--mu', "
            "'0', '--v', '40', '--fz', '2e5', '--json'], stdout=subprocess.PIPE, "
            "stderr=subprocess.PIPE)\n"
            "p.stdout.close()\n"               # the reader goes away before the output
            "err = p.stderr.read().decode()\n"
            "print(p.wait()); print(repr(err))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, cwd=ROOT)
    status, err = out.stdout.splitlines()[:2]
    assert status in ("0", "141") and err == "''", out.stdout


# ----------------------------------------------------------------------------- interactive
def test_the_interactive_page_opens_in_a_headless_browser_with_its_runs(capsys, fig9b_run,
                                                                         tmp_path) -> None:
    import shutil
    pytest.importorskip("plotly")
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("Debian's chromium is not installed (README's test command installs it)")
    # a second run: the same diagram saved under another name (a run is a file)
    from analyses.bifurcation import BifurcationDiagram
    d = BifurcationDiagram.load(fig9b_run / "branches.npz")
    d.save(tmp_path / "again.npz")
    page = tmp_path / "runs.html"
    code, out, err = run(capsys, "plot", str(fig9b_run), str(tmp_path / "again.npz"), "--html",
                         str(page))
    assert code == 0, err
    assert "runs.png" not in out              # --html alone writes only the page
    res = subprocess.run(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", f"--user-data-dir={tmp_path / 'chrome'}",
         "--virtual-time-budget=10000", "--dump-dom", page.as_uri()],
        capture_output=True, text=True, timeout=120)
    dom = res.stdout
    # plotly drew the figure: its SVG, and a legend entry per run (toggles)
    assert 'class="main-svg"' in dom, dom[-400:]
    legend = dom.count('class="legendtext"')
    assert legend >= 2
    assert "fig9b" in dom and "again" in dom


# ----------------------------------------------------------------------------- --csv
def _header(path: Path) -> list[str]:
    with open(path) as fh:
        return next(csv.reader(fh))


def test_every_computing_command_writes_csv_with_units(capsys, tmp_path) -> None:
    code, _, err = run(capsys, "hopf", "--mu", "0", "--fz", "2e5", "--csv",
                       str(tmp_path / "h.csv"))
    assert code == 0, err
    h = _header(tmp_path / "h.csv")
    assert h[:5] == ["V [m/s]", "psi [deg]", "delta [mm]", "beta [mm]", "lambda [mm]"]
    with open(tmp_path / "h.csv") as fh:
        rows = list(csv.DictReader(fh))
    # Fig. 9a: the two Hopf points of straight rolling (4.478 and 128.35 m/s)
    assert sum(r["special"] == "H" for r in rows) == 2
    code, _, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--v-max", "20",
                       "--no-isolas", "--csv", str(tmp_path / "b.csv"))
    assert code == 0, err
    b = _header(tmp_path / "b.csv")
    assert {"branch", "origin", "V [m/s]", "period [s]", "psi_max [deg]"} <= set(b)
    path_in = tmp_path / "p.csv"
    path_in.write_text("V_mps,Fz_N\n1,1.5e5\n4.4775228030905,2e5\n60,2e5\n")
    code, _, err = run(capsys, "path", "--mu", "0", "--csv", str(path_in), "--no-isolas",
                       "--csv-out", str(tmp_path / "risk.csv"))
    assert code == 0, err
    r = _header(tmp_path / "risk.csv")
    assert r[:6] == ["kind", "dominant_dof", "s_start", "s_end", "V_start [m/s]",
                     "V_end [m/s]"]
    code, _, err = run(capsys, "atlas", "--mu", "0", "--slices", "2", "--fz-max", "5e5",
                       "--out", str(tmp_path / "atlas"), "--csv", str(tmp_path / "a.csv"))
    assert code in (0, 3), err                   # 3: open items named (a coarse atlas)
    assert _header(tmp_path / "a.csv")[:5] == ["mu [deg]", "curve", "type", "V [m/s]",
                                               "Fz [N]"]
    # an unwritable --csv is refused before any work
    code, _, err = run(capsys, "hopf", "--mu", "0", "--fz", "2e5", "--csv",
                       str(tmp_path / "h.txt"))
    assert code == 2 and "--csv" in err and ".csv" in err


def test_orbits_of_unknown_stability_are_drawn_and_listed_as_unknown(fig9b_run) -> None:
    # multipliers that failed their accuracy check (n_unstable = -1) are never shown as a
    # verdict: grey dotted in the figure, 'unknown' in the special-point table
    import dataclasses

    from analyses.plotting import plot_bifurcation_diagram, stability_style
    from analyses.runs import labelled_points
    d = load_run(fig9b_run).result
    k = max(range(len(d.branches)), key=lambda i: len(d.branches[i]))
    br = d.branches[k]
    n = np.array(br.n_unstable)
    n[: len(n) // 2] = -1
    d2 = dataclasses.replace(d, branches=tuple(dataclasses.replace(b, n_unstable=n) if i == k
                                               else b for i, b in enumerate(d.branches)))
    ax = plot_bifurcation_diagram(d2, "psi")
    grey = stability_style(-1)
    assert any(ln.get_linestyle() == ":" and ln.get_color() == grey["color"]
               for ln in ax.get_lines())
    assert any("stability unknown" in t.get_text() for t in ax.get_legend().get_texts())
    mine = [lp for lp in labelled_points(d2) if lp.branch is d2.branches[k]
            and lp.type != "H"]
    assert mine
    for lp in mine:
        unknown = n[min(lp.point.index, len(n) - 1)] < 0
        assert (lp.row()["stability"] == "unknown") == unknown
