"""Files cannot lie, input is checked at the door (issue 28)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from continuation import Window
from continuation.io import HASH_KEY, ResultFileError
from reduced_model import Parameters
from reduced_model.errors import ParameterError
from reduced_model.linear import linear_analysis
from reduced_model.simulate import SimulationResult, simulate
from tests._cli import run


def _rewrite_meta(src: Path, dst: Path, edit) -> None:
    with np.load(src) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["__meta__"]))
    edit(meta)
    arrays["__meta__"] = np.array(json.dumps(meta))
    np.savez(dst, **arrays)


def test_content_hash_of_saved_results(tmp_path: Path) -> None:
    r = simulate(Parameters(), 40.0, 2e5, 0.5, sample_rate=200.0)
    r.save(str(tmp_path / "ok.npz"))
    with np.load(tmp_path / "ok.npz") as z:
        assert len(json.loads(str(z["__meta__"]))[HASH_KEY]) == 64
    # an edited metadata field (consistent with every other check) is refused, naming the file
    _rewrite_meta(tmp_path / "ok.npz", tmp_path / "edited.npz",
                  lambda m: m.__setitem__("V", 41.0))
    with pytest.raises(ResultFileError, match=r"edited\.npz.*content hash"):
        SimulationResult.load(str(tmp_path / "edited.npz"))
    # a file written before the hash existed still loads
    _rewrite_meta(tmp_path / "ok.npz", tmp_path / "old.npz", lambda m: m.pop(HASH_KEY))
    assert SimulationResult.load(str(tmp_path / "old.npz")).V == 40.0
    # JSON results carry it too
    la = linear_analysis(Parameters(), 40.0, 2e5)
    la.save(str(tmp_path / "la.json"))
    doc = json.loads((tmp_path / "la.json").read_text())
    assert HASH_KEY in doc
    assert type(la).load(str(tmp_path / "la.json")).equilibrium.V == 40.0
    doc["equilibrium"]["V"] = 41.0
    (tmp_path / "la2.json").write_text(json.dumps(doc))
    with pytest.raises(ResultFileError, match=r"la2\.json.*content hash"):
        type(la).load(str(tmp_path / "la2.json"))
    doc.pop(HASH_KEY)
    (tmp_path / "la3.json").write_text(json.dumps(doc))
    assert type(la).load(str(tmp_path / "la3.json")).equilibrium.V == 41.0


def _panel(settings: dict, params: Parameters = Parameters()):
    from analyses.diagram2d import Diagram2D

    return Diagram2D(params=params, window=Window(0.05, 350.0, 0.0, 1e6), hopf_curves=(),
                     lpc_curves=(), tr_curves=(), codim2=(), slices=(), boundary=(),
                     settings=settings)


def test_atlas_panel_of_other_settings_is_not_reused(tmp_path: Path) -> None:
    from analyses.atlas import _expected, load_panel, panel_path
    from analyses.diagram2d import diagram_settings

    path = panel_path(tmp_path, 0.0)
    _panel(diagram_settings(n_slices=24, ntst=20)).save(str(path))
    same = _expected(Parameters(), dict(n_slices=24))
    assert load_panel(path, same)[0] is not None
    d, why = load_panel(path, _expected(Parameters(), dict(n_slices=2, fz_max=5e5)))
    assert d is None
    assert "n_slices 24 -> 2" in why and "fz_max 1e+06 -> 500000" in why, why
    d, why = load_panel(path, _expected(Parameters(c_psi=600.0), dict(n_slices=24)))
    assert d is None and "c_psi" in why, why
    # a panel saved before panels recorded their settings cannot be checked: not reused
    _panel({}).save(str(path))
    d, why = load_panel(path, same)
    assert d is None and "settings" in why


def test_validate_out_damaged_document(capsys, tmp_path: Path) -> None:
    for text in ("", "# Validation\n\nsome text without the generated block\n"):
        doc = tmp_path / "v.md"
        doc.write_text(text)
        code, out, err = run(capsys, "validate", "--out", str(doc))
        assert code == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in err and "v.md" in err, err


def test_parameters_load_refuses_binary_and_directory(tmp_path: Path) -> None:
    (tmp_path / "bin.json").write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    with pytest.raises(ParameterError, match=r"bin\.json.*UTF-8"):
        Parameters.load(tmp_path / "bin.json")
    with pytest.raises(ParameterError, match="directory"):
        Parameters.load(tmp_path)
    (tmp_path / "t.json").write_text('{"mu": 3')
    with pytest.raises(ParameterError, match=r"t\.json.*JSON"):
        Parameters.load(tmp_path / "t.json")
    Parameters(mu=7.0).save(tmp_path / "p.json")
    assert Parameters.load(tmp_path / "p.json").mu == 7.0


def test_no_numpy_warning_in_one_line_errors(capsys) -> None:
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        code, out, err = run(capsys, "linear", "--mu", "0", "--v", "40", "--fz", "2e5",
                             "--param", "c_psi=1e308")
    assert code in (1, 2) and err.startswith("mlg-shimmy linear: error:"), err
    assert not [w for w in seen if issubclass(w.category, RuntimeWarning)]
    assert "RuntimeWarning" not in err and "Traceback" not in err, err
    assert len([ln for ln in err.splitlines() if ln.strip()]) <= 1, err


def test_outside_envelope_answers_are_marked(capsys) -> None:
    args = ("linear", "--mu", "0", "--v", "450", "--fz", "2e5", "--outside-envelope")
    code, out, err = run(capsys, *args)
    assert code == 0, err
    assert out.strip().splitlines()[-1].startswith("note: outside the operating envelope")
    assert "--v 450 m/s > 400" in out
    code, out, err = run(capsys, *args, "--json")
    assert code == 0, err
    mark = json.loads(out)["outside_envelope"]
    assert mark["inputs"] == ["--v 450 m/s > 400"]
    # inside the envelope, the flag alone marks nothing
    code, out, err = run(capsys, "linear", "--mu", "0", "--v", "40", "--fz", "2e5",
                         "--outside-envelope", "--json")
    assert code == 0 and "outside_envelope" not in json.loads(out)


def test_validate_check_finds_the_docs_from_anywhere(tmp_path: Path, monkeypatch) -> None:
    from mlg_shimmy.commands.validate import _PROJECT, _document

    monkeypatch.chdir(tmp_path)
    assert Path(_document("--out", None, "validation.md")) == _PROJECT / "docs" / \
        "validation.md"
    with pytest.raises(Exception, match=r"looked in .*nothing\.md"):
        _document("--out", None, "nothing.md")
