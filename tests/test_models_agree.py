"""One analysis layer for every model (issue 23): with matched masses the multibody gear is the
Lagrangian variant of the reduced model (``Parameters(equations="lagrangian")``) to about
1e-12 in its right-hand side (tests/test_multibody.py), so every study, run through the same
code with ``model=``, must give the same answer on both. Asserted to 1e-6 relative (what the
issue asks); measured relative differences: damper c_min 5e-14, take-off risk ends 5e-14, the
atlas' HH point 6e-14 and its DH point 5e-8 in Fz (the DH point is located by its test function to the
engine's tolerance, not by Newton on a defining system).

And ``mlg-shimmy damper|path|atlas|hopf|branch|diagram --model multibody`` run, with the
same numbers, on small windows.
"""

from __future__ import annotations

import json

import pytest
from _cli import run as _run

from analyses.atlas import AtlasWarning, atlas
from analyses.bifurcation import bifurcation_diagram, hopf_points
from analyses.operations import analyze_path, line_path, load_path_csv, takeoff_path
from analyses.operations.damper import minimum_damping_path
from multibody import MultibodyModel
from reduced_model import Parameters

#: the Lagrangian variant of the reduced model and the multibody model's parameters (mu = 0)
LAG = Parameters(equations="lagrangian")
MB = Parameters()
#: the damper's path: V from 2 to 10 m/s at Fz = 2e5 N, crossing the psi Hopf point at 4.48
LINE = (2.0, 10.0, 2e5)
#: the atlas' window at mu = 0 (Fig. 10): the high-speed HH (208.6, 3.61e5) and DH
#: (210.7, 4.27e5) points
ATLAS = dict(v_min=150.0, v_max=260.0, fz_min=2.5e5, fz_max=5e5, n_slices=3)
REL = 1e-6


def _close(a: float, b: float, scale: float | None = None) -> bool:
    return abs(a - b) <= REL * (abs(b) if scale is None else scale)


@pytest.fixture(scope="module")
def mb() -> MultibodyModel:
    return MultibodyModel()


def test_damper_sizing_is_the_same_on_both_models(mb) -> None:
    red = minimum_damping_path(LAG, line_path(*LINE), isolas=False, ntst=10)
    mbr = minimum_damping_path(MB, line_path(*LINE), isolas=False, ntst=10, model=mb)
    assert red.complete and mbr.complete and red.feasible and mbr.feasible
    assert 500.0 < red.c_min < 1000.0                       # a real sizing, psi Hopf curve
    assert _close(mbr.c_min, red.c_min)
    a, b = red.limiting, mbr.limiting
    assert (a.type, a.dominant_dof) == (b.type, b.dominant_dof) == ("H", "psi")
    assert _close(b.V, a.V) and _close(b.Fz, a.Fz) and _close(b.freq_hz, a.freq_hz)
    assert mbr.model == mb.describe() and red.model == "reduced model"


def test_takeoff_risk_intervals_are_the_same_on_both_models(mb) -> None:
    path = takeoff_path(2e5, 75.0)
    red = analyze_path(LAG, path, isolas=False, ntst=20)
    mbr = analyze_path(MB, path, isolas=False, ntst=20, model=mb)
    assert red.complete and mbr.complete
    kinds = [(iv.kind, iv.dominant_dof) for iv in red.intervals]
    assert kinds == [(iv.kind, iv.dominant_dof) for iv in mbr.intervals]
    assert ("stable_shimmy", "psi") in kinds
    for x, y in zip(red.intervals, mbr.intervals):
        assert _close(y.s_start, x.s_start, path.length)
        assert _close(y.s_end, x.s_end, path.length)
    assert [e.type for e in red.events] == [e.type for e in mbr.events] == ["H", "H"]


def test_atlas_codimension_two_points_are_the_same_on_both_models(mb, tmp_path) -> None:
    [red] = atlas([0.0], tmp_path / "red", base=LAG, workers=1, cycles=False, **ATLAS)
    [mbr] = atlas([0.0], tmp_path / "mb", base=MB, workers=1, cycles=False, model=mb, **ATLAS)
    assert mbr.settings["model"] == mb.describe() and "model" not in red.settings
    key = sorted((p.type, p.a, p.b) for p in red.codim2)
    got = sorted((p.type, p.a, p.b) for p in mbr.codim2)
    assert [t for t, *_ in key] == [t for t, *_ in got] == ["DH", "HH"]
    for (_, va, fa), (_, vb, fb) in zip(key, got):
        assert _close(vb, va) and _close(fb, fa)
    # a panel is not reused for another model: the reduced run computes its own again
    with pytest.warns(AtlasWarning, match="model 'multibody model"):
        [again] = atlas([0.0], tmp_path / "mb", base=MB, workers=1, cycles=False, **ATLAS)
    assert "model" not in again.settings


# ------------------------------------------------------------------------------- the CLI
def _json(capsys, *argv: str):
    code, out, err = _run(capsys, *argv)
    assert code == 0, err
    return json.loads(out)


def test_cli_hopf_branch_multibody(capsys) -> None:
    win = ("--mu", "0", "--fz", "2e5", "--v-min", "2", "--v-max", "10", "--json",
           "--model", "multibody")
    ref = hopf_points(LAG, 2e5, 2.0, 10.0).hopf
    h = _json(capsys, "hopf", *win)["hopf"]
    assert len(h) == len(ref) == 1 and _close(h[0]["v"], ref[0].param)
    br = _json(capsys, "branch", *win, "--ntst", "10", "--no-isolas")["branches"]
    d = bifurcation_diagram(LAG, 2e5, 2.0, 10.0, ntst=10, isolas=False)
    assert len(br) == len(d.branches) == 1
    (lo, hi, dof), = br[0]["stable_intervals"]
    assert dof == "psi" and _close(lo, ref[0].param) and hi == 10.0


def test_cli_diagram_atlas_multibody(capsys, tmp_path) -> None:
    ref = atlas([0.0], tmp_path / "red", base=LAG, workers=1, cycles=False, **ATLAS)[0]
    win = ("--v-min", "150", "--v-max", "260", "--fz-min", "2.5e5", "--fz-max", "5e5",
           "--slices", "3", "--model", "multibody")
    d = _json(capsys, "diagram", "--mu", "0", *win, "--json")
    at = _json(capsys, "atlas", "--mu-list", "0", *win, "--out", str(tmp_path / "mb"),
               "--workers", "1", "--json")
    want = sorted((p.type, p.a, p.b) for p in ref.codim2)
    for pts in (d["codim2_points"], at[0]["codim2_points"]):
        got = sorted((p["type"], p.get("v", p.get("a")), p.get("fz", p.get("b")))
                     for p in pts)
        assert [t for t, *_ in got] == [t for t, *_ in want]
        assert all(_close(g[1], w[1]) and _close(g[2], w[2]) for g, w in zip(got, want))


def test_cli_path_damper_multibody(capsys, tmp_path) -> None:
    csv = tmp_path / "line.csv"
    csv.write_text("V [m/s],Fz [N]\n2,2e5\n10,2e5\n")
    opts = ("--mu", "0", "--csv", str(csv), "--no-isolas", "--ntst", "10", "--json",
            "--model", "multibody")
    ivs = _json(capsys, "path", *opts)
    path = load_path_csv(str(csv))
    ref = analyze_path(LAG, path, isolas=False, ntst=10)
    assert [iv["kind"] for iv in ivs] == [iv.kind for iv in ref.intervals]
    assert len(ivs) == 2 and all(_close(a["v_start"], b.v_start) and _close(a["v_end"], b.v_end)
                                 for a, b in zip(ivs, ref.intervals))
    [r] = _json(capsys, "damper", *opts)
    red = minimum_damping_path(LAG, path, isolas=False, ntst=10)
    assert r["complete"] and r["model"].startswith("multibody")
    assert _close(r["c_min"], red.c_min)
