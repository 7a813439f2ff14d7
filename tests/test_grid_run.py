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
