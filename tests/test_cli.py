"""The command line: JSON contracts, units in --help, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from _cli import run


def test_linear_json(capsys) -> None:
    code, out, _ = run(capsys, "linear", "--mu", "0", "--v", "40", "--fz", "2e5", "--json")
    assert code == 0
    d = json.loads(out)
    assert len(d["equilibrium"]) == 7 and d["equilibrium"][2] > 0
    ev = d["eigenvalues"]
    assert len(ev) == 7
    assert [e["re"] for e in ev] == sorted((e["re"] for e in ev), reverse=True)
    assert set(ev[0]) >= {"re", "im", "freq_hz", "dominant_dof"}
    assert ev[0]["dominant_dof"] == "psi" and ev[0]["re"] == pytest.approx(2.196, abs=1e-3)


def test_simulate_json_and_files(capsys, tmp_path) -> None:
    out_file, png = tmp_path / "run" / "simulation.npz", tmp_path / "r.png"
    code, out, _ = run(capsys, "simulate", "--mu", "0", "--v", "40", "--fz", "2e5", "--t-end",
                       "8", "--out", str(tmp_path / "run"), "--plot", str(png), "--json")
    assert code == 0
    d = json.loads(out)
    for key in ("psi_amplitude_deg", "delta_tilde_amplitude_mm", "beta_tilde_amplitude_mm",
                "dominant_freq_hz", "dominant_dof"):
        assert key in d
    assert set(d["dominant_freq_hz"]) == {"psi", "delta", "beta", "lambda"}
    assert d["dominant_dof"] == "psi" and d["status"] == "completed"
    assert d["shimmy_type"] == d["dominant_dof"]            # the old key, kept one release
    assert out_file.stat().st_size > 1000 and png.stat().st_size > 10000
    saved = json.loads((tmp_path / "run" / "simulation.json").read_text())
    assert saved["status"] == "completed" and saved["dominant_dof"] == "psi"


def test_simulate_init_and_impulse(capsys) -> None:
    code, out, _ = run(capsys, "simulate", "--mu", "0", "--v", "100", "--fz", "4e5",
                       "--t-end", "8", "--init", "delta=4.6", "--json")
    assert code == 0 and json.loads(out)["dominant_dof"] == "delta"
    code, out, _ = run(capsys, "simulate", "--mu", "24", "--v", "30", "--fz", "5e5", "--t-end",
                       "30", "--init", "psi=10", "--impulse", "delta:20:10", "--json")
    assert code == 0 and json.loads(out)["dominant_dof"] == "delta"


@pytest.mark.parametrize("argv,fragment", [
    (["linear", "--mu", "0", "--v", "-3", "--fz", "1e5"], "--v"),
    (["linear", "--mu", "120", "--v", "3", "--fz", "1e5"], "--mu"),
    (["linear", "--mu", "0", "--v", "3", "--fz", "abc"], "--fz"),
    (["linear", "--mu", "0", "--v", "3", "--fz", "1e5", "--param", "k_psi=-1"], "k_psi"),
    (["simulate", "--mu", "0", "--v", "3", "--fz", "1e5", "--t-end", "1", "--init", "x=1"],
     "--init"),
    (["simulate", "--mu", "0", "--v", "3", "--fz", "1e5", "--t-end", "1", "--impulse", "psi:1"],
     "--impulse"),
    (["simulate", "--mu", "0", "--v", "3", "--fz", "1e5", "--t-end", "nan"], "--t-end"),
])
def test_bad_values_one_line_error(capsys, argv, fragment) -> None:
    code, _, err = run(capsys, *argv)
    assert code == 2
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in err


@pytest.mark.parametrize("cmd,units", [("linear", ["[deg]", "[m/s]", "[N]"]),
                                       ("simulate", ["[deg]", "[m/s]", "[N]", "[s]", "[kN m s]"])])
def test_help_has_units(cmd: str, units: list[str]) -> None:
    out = subprocess.run([sys.executable, "-m", "mlg_shimmy.cli", cmd, "--help"],
                         capture_output=True, text=True, check=True).stdout
    for u in units:
        assert u in out


# ----------------------------------------------------------------------------- CLI drift (issue 23)
def _subparsers() -> dict:
    import argparse

    from mlg_shimmy.cli import build_parser

    act = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(act.choices)


def _option(parser, dest: str):
    return next((a for a in parser._actions if a.dest == dest), None)


def test_ntst_defaults_are_the_project_default_or_say_why() -> None:
    from mlg_shimmy._common import NTST_DEFAULT

    seen = {}
    for name, parser in _subparsers().items():
        opt = _option(parser, "ntst")
        if opt is None:
            continue
        seen[name] = opt.default
        if opt.default != NTST_DEFAULT:
            # the help says why this command differs from the others' 40
            assert f"{NTST_DEFAULT}" in opt.help and ("not the other commands'" in opt.help
                                                      or "the project's default" in opt.help), \
                (name, opt.help)
    assert seen["branch"] == NTST_DEFAULT == 40 and seen["diagram"] == seen["atlas"] == 20


def test_diagram_takes_no_isolas(capsys, monkeypatch) -> None:
    import analyses.diagram2d as d2

    got = {}

    def fake(params, **kwargs):
        from reduced_model import ParameterError

        got.update(kwargs)
        raise ParameterError("stop")     # stop here: only the arguments are under test

    monkeypatch.setattr(d2, "two_parameter_diagram", fake)
    assert run(capsys, "diagram", "--mu", "0", "--no-isolas", "--slices", "2")[0] == 2
    assert got["isolas"] is False
    assert run(capsys, "diagram", "--mu", "0", "--slices", "2")[0] == 2
    assert got["isolas"] is True
    # a diagram without the search records it (and one with it records what it always did,
    # so that panels saved before match)
    assert d2.diagram_settings(n_slices=2, ntst=20, isolas=False)["isolas"] is False
    assert "isolas" not in d2.diagram_settings(n_slices=2, ntst=20)


def test_validate_out_is_a_directory(capsys, tmp_path) -> None:
    # checked before any work: a directory without the document, a missing directory
    code, _, err = run(capsys, "validate", "--check", "--out", str(tmp_path))
    assert code == 2 and "has no validation.md" in err
    code, _, err = run(capsys, "validate", "--check", "--out", str(tmp_path / "nowhere"))
    assert code == 2 and "no such directory" in err
    # a file path (the form before): still the document itself, with a note
    doc = tmp_path / "other.md"
    doc.write_text("no blocks", encoding="utf-8")
    code, _, err = run(capsys, "validate", "--check", "--out", str(doc))
    assert code == 2 and "other.md lacks generated" in err and len(err.strip().splitlines()) == 1
    (tmp_path / "validation.md").write_text("no blocks", encoding="utf-8")
    code, _, err = run(capsys, "validate", "--check", "--out", str(tmp_path))
    assert code == 2 and "validation.md lacks generated blocks" in err and "note" not in err


def test_hopf_json_help_lists_every_key(capsys) -> None:
    import re

    code, out, err = run(capsys, "hopf", "--mu", "0", "--fz", "2e5", "--v-min", "1",
                         "--v-max", "10", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["hopf"], "one Hopf point in [1, 10] m/s at mu = 0, Fz = 2e5 N (4.48 m/s)"
    helped = set(re.findall(r'"(\w+)"', _option(_subparsers()["hopf"], "json").help))
    assert set(data) <= helped and set(data["hopf"][0]) <= helped
    assert set(data["straight_rolling"]) <= helped
