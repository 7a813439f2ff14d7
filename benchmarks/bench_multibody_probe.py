"""Benchmark of the multibody isola probes: the compiled kinematic tree against Exudyn's RK44.

* One probe: 15 s simulated (the isola search's first run, ``ISOLA_T_END``) at mu = 24 deg,
  Fz = 5e5 N, from psi + 10 deg at V = 200 m/s and from delta + 3 deg at V = 30 m/s, with
  ``MultibodyModel(probe_integrator='tree')`` (default) and ``'exudyn'``: wall time (best of
  3 after a warm-up), and the agreement of the two runs (largest state difference over the run
  relative to each state's range; psi peak and dominant frequency over the last 3 s).
* With ``--branch``: one default ``mlg-shimmy branch --model multibody`` (``--mu 24 --fz 5e5
  --v-min 0.5``: :func:`analyses.bifurcation.bifurcation_diagram`) with each integrator, once
  each (wall time), and what it found with each: status, Hopf points, branches and their
  special points (largest relative difference), unresolved probes.

Usage: python benchmarks/bench_multibody_probe.py [--branch]
Writes benchmarks/results/multibody_probe.json.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import best_of, write_results  # noqa: E402

from gear.parameters import Parameters  # noqa: E402
from multibody.backend import ISOLA_T_END, MultibodyModel  # noqa: E402

MU, FZ = 24.0, 5e5
PROBES = ((200.0, {"psi": 10.0}), (30.0, {"delta": 3.0}))
BRANCH_V_MIN = 0.5


def probes() -> list[dict]:
    p = Parameters(mu=MU)
    models = {k: MultibodyModel(probe_integrator=k) for k in ("tree", "exudyn")}
    out = []
    for V, init in PROBES:
        runs, secs = {}, {}
        for k, m in models.items():
            secs[k] = best_of(lambda m=m: m.probe(p, V, FZ, ISOLA_T_END, init=init), repeat=3)
            runs[k] = m.probe(p, V, FZ, ISOLA_T_END, init=init)
        rt, re = runs["tree"], runs["exudyn"]
        scale = np.max(np.abs(re.x - re.x[0]), axis=0)
        wt, we = rt.window(ISOLA_T_END - 3, ISOLA_T_END), re.window(ISOLA_T_END - 3,
                                                                     ISOLA_T_END)
        out.append({"V": V, "init": init, "t_end": ISOLA_T_END,
                    "seconds_tree": secs["tree"], "seconds_exudyn": secs["exudyn"],
                    "speedup": secs["exudyn"] / secs["tree"],
                    "max_state_diff_rel": float(np.max(np.abs(rt.x - re.x).max(0) / scale)),
                    "psi_max_deg": [wt.psi_max_deg, we.psi_max_deg],
                    "freq_hz": [wt.dominant_freq_hz[wt.dominant_dof],
                                we.dominant_freq_hz[we.dominant_dof]]})
        print(out[-1], flush=True)
    return out


def branch() -> dict:
    from analyses.bifurcation import bifurcation_diagram

    res = {}
    special = {}
    for k in ("tree", "exudyn"):
        m = MultibodyModel(probe_integrator=k)
        t0 = time.perf_counter()
        d = bifurcation_diagram(Parameters(mu=MU), FZ, BRANCH_V_MIN, 350.0, model=m)
        sec = time.perf_counter() - t0
        special[k] = [sorted((s.type, float(s.param)) for s in b.special_points)
                      for b in d.branches]
        res[k] = {"seconds": sec, "status": str(d.status), "hopf": len(d.hopf.hopf),
                  "branches": len(d.branches), "points": [int(b.param.size) for b in d.branches],
                  "unresolved": d.unresolved_lines()}
        print(k, res[k], flush=True)
    same = [len(a) == len(b) and all(x[0] == y[0] for x, y in zip(a, b))
            for a, b in zip(special["tree"], special["exudyn"])]
    diff = max((abs(x[1] - y[1]) / max(abs(y[1]), 1.0)
                for a, b in zip(special["tree"], special["exudyn"])
                for x, y in zip(a, b)), default=0.0)
    res["same_special_point_types"] = bool(len(special["tree"]) == len(special["exudyn"])
                                           and all(same))
    res["max_special_point_diff_rel"] = float(diff)
    res["speedup"] = res["exudyn"]["seconds"] / res["tree"]["seconds"]
    return res


def main() -> None:
    res = {"mu": MU, "Fz": FZ, "probes": probes()}
    if "--branch" in sys.argv[1:]:
        res["branch"] = {"v_min": BRANCH_V_MIN, **branch()}
    print(f"wrote {write_results('multibody_probe', res)}")


if __name__ == "__main__":
    main()
