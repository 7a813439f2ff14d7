"""A subset of the grid run of issue 28 (benchmarks/grid_branches.py): a default `branch`
ends complete, or complete with named open items, never failed because of a probe."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.grid_branches import run_case, table  # noqa: E402


@pytest.mark.slow
@pytest.mark.parametrize("mu, fz, v_min", [(0.0, 1e5, 0.5), (90.0, 1e5, 1.0)])
def test_grid_subset_ends_complete_or_with_named_open_items(mu, fz, v_min) -> None:
    r = run_case("reduced", mu, fz, v_min)
    assert r["verdict"] in ("complete", "open"), r["message"]
    assert not r["probe_failure"] and r["status"] == "completed"
    # open items are counted and each is named by one sentence
    assert len(r["open"]) == r["unresolved"] + r["open_ends"]
    assert r["hopf"] >= 1 and r["branches"] >= 1
    row = table([r]).splitlines()[-1]
    assert f"| reduced | {mu:g} | {fz:.0e} | {v_min:g} | {r['verdict']} |" in row


def test_grid_keeps_finished_cases_and_resumes(tmp_path, monkeypatch, capsys) -> None:
    # every finished case is appended to <name>.partial.jsonl at once; --resume computes
    # only the cases not there (here none: the row written before is used, its time kept),
    # and a line cut by an interruption is skipped
    import json

    import benchmarks._common as common
    import benchmarks.grid_branches as grid
    monkeypatch.setattr(common, "RESULTS", tmp_path)
    monkeypatch.setattr(grid, "RESULTS", tmp_path)
    monkeypatch.setattr(grid, "run_case", lambda *a: pytest.fail(f"computed {a}"))
    row = {"model": "reduced", "mu": 0.0, "fz": 1e5, "v_min": 0.5, "verdict": "complete",
           "status": "completed", "branches": 1, "hopf": 2, "unresolved": 0, "open_ends": 0,
           "message": "", "open": [], "seconds": 12.3, "probe_failure": False}
    (tmp_path / "g.partial.jsonl").write_text(json.dumps(row) + "\n" + '{"model": "red')
    code = grid.main(["--mu", "0", "--fz", "1e5", "--v-min", "0.5", "--workers", "1",
                      "--out", "g", "--resume"])
    assert code == 0
    saved = json.loads((tmp_path / "g.json").read_text())
    assert saved["cases"] == [row] and saved["wall_seconds"] == pytest.approx(12.3)
    assert "| reduced | 0 | 1e+05 | 0.5 | complete | 2 | 1 | 0 | 0 | 12.3 |" in (
        capsys.readouterr().out)


def test_grid_table_only_lists_the_cases_not_run(tmp_path, monkeypatch, capsys) -> None:
    import json

    import benchmarks._common as common
    import benchmarks.grid_branches as grid
    monkeypatch.setattr(common, "RESULTS", tmp_path)
    monkeypatch.setattr(grid, "RESULTS", tmp_path)
    monkeypatch.setattr(grid, "run_case", lambda *a: pytest.fail(f"computed {a}"))
    row = {"model": "reduced", "mu": 0.0, "fz": 1e5, "v_min": 0.5, "verdict": "open",
           "status": "completed", "branches": 1, "hopf": 2, "unresolved": 1, "open_ends": 0,
           "message": "", "open": ["x"], "seconds": 2.0, "probe_failure": False}
    (tmp_path / "g.partial.jsonl").write_text(json.dumps(row) + "\n")
    assert grid.main(["--mu", "0", "--fz", "1e5,2e5", "--v-min", "0.5", "--out", "g",
                      "--table-only"]) == 0
    saved = json.loads((tmp_path / "g.json").read_text())
    assert saved["cases"] == [row] and saved["counts"]["open"] == 1
    assert saved["not_run"] == [{"mu": 0.0, "fz": 2e5, "v_min": 0.5}]
    assert "1 case(s) not run: mu 0 Fz 2e+05 v-min 0.5" in capsys.readouterr().out
