"""Writes tests/data/diagram_reference.json: the curves and codimension-two points of two
(V, Fz) panels as the code computed them before the engine's redesign and the structured curve
solvers (issues 10 and 11), for tests/test_two_parameter.py::test_panels_match_the_reference.

Run it on the checkout of that code (commit 8163315) with the project's venv:

    git worktree add --detach /tmp/ref 8163315
    PYTHONPATH=/tmp/ref NUMBA_CACHE_DIR=/tmp/ref-numba .venv/bin/python \\
        benchmarks/make_diagram_reference.py tests/data/diagram_reference.json

The panels: mu = 0 with 12 slices (the test's mu0 fixture) and a mu = 24 deg window V in
[5, 120] m/s, Fz in [1e5, 3.5e5] N with 6 slices. Each curve keeps its kind, whether it is
closed, its end reasons and up to 80 of its points.
"""

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from _common import run_main, save_reference

from analyses.diagram2d import two_parameter_diagram
from reduced_model import Parameters

PANELS = {
    "mu0_12slices": dict(params=dict(mu=0.0), kw=dict(n_slices=12, workers=2)),
    "mu24_window": dict(params=dict(mu=24.0), kw=dict(v_min=5.0, v_max=120.0, fz_min=1e5,
                                                    fz_max=3.5e5, n_slices=6, workers=2)),
}


def summary(d) -> dict:
    tr = getattr(d, "tr_curves", None)
    if tr is None:          # the code before the redesign (commit 8163315) called them NS
        tr = d.ns_curves
    out = {"window": [d.window.a_min, d.window.a_max, d.window.b_min, d.window.b_max],
           "codim2": [[p.type, float(p.a), float(p.b)] for p in d.codim2], "curves": []}
    for kind, group in (("hopf", d.hopf_curves), ("lpc", d.lpc_curves), ("tr", tr)):
        for c in group:
            k = np.unique(np.linspace(0, c.a.size - 1, min(c.a.size, 80)).astype(int))
            out["curves"].append({"kind": kind, "closed": bool(c.closed),
                                  "end_reason": getattr(c, "end_reason", ""),
                                  "a": c.a[k].tolist(), "b": c.b[k].tolist()})
    return out


def main(path: str) -> None:
    t0 = time.time()
    import reduced_model
    here = Path(reduced_model.__file__).resolve().parent
    rev = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                         cwd=here).stdout.strip()
    data = {"generated": time.strftime("%Y-%m-%d %H:%M"), "commit": rev, "panels": {}}
    for name, spec in PANELS.items():
        d = two_parameter_diagram(Parameters(**spec["params"]), **spec["kw"])
        data["panels"][name] = summary(d)
    data["seconds"] = round(time.time() - t0, 1)
    save_reference(Path(path), json.dumps(data, indent=1))
    print(f"wrote {path} ({data['seconds']} s)")


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1] if len(sys.argv) > 1
                          else "tests/data/diagram_reference.json"))
