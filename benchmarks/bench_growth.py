"""How the cost grows (issue 11, target 4): one cycle branch against the mesh size, one
two-parameter panel against the number of slices.

* Branch: the psi-shimmy branch of Fig. 9b (mu = 0, Fz = 4e5 N, from the Hopf point near
  V = 3.108 m/s, DS = 0.05, DSMAX = 3, V in [0.05, 350]) at NTST = 20, 40, 80, 160 (NCOL 4):
  wall and CPU time (best of ``--repeat``), points, time per point, and the cost of one
  Jacobian evaluation, one factorisation and one solve at that mesh (CPU time, best of many).
  The work per Newton step is O(NTST): the time per point should grow linearly.
* Panel: the mu = 0 panel (Fig. 10 window, all curves) on one process with n_slices = 4, 8,
  16, 24 (``--slices``), wall time and the time of each stage.

Usage: python benchmarks/bench_growth.py [--repeat 3] [--slices 4,8,16,24] [--skip-panel]
Writes benchmarks/results/growth.json; ``plot_growth.py`` draws docs/performance_growth.png.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import run_main, write_results  # noqa: E402
from _engine import MLGProblem, cycles_from_hopf, hopf_near  # noqa: E402

from continuation.collocation import CollocationJacobian, CollocationMesh, Discretisation  # noqa: E402
from reduced_model import Parameters  # noqa: E402

KW = dict(ds=0.05, ds_max=3.0, p_min=0.05, p_max=350.0, max_steps=800)


def _cpu_best(fn, n: int = 50, rounds: int = 7) -> float:
    fn()
    best = np.inf
    for _ in range(rounds):
        t0 = time.process_time()
        for _ in range(n):
            fn()
        best = min(best, (time.process_time() - t0) / n)
    return best


def kernels_at(prob, br, ntst: int) -> dict:
    """CPU time of one evaluation / factorisation / solve / monodromy on an orbit of br."""
    k = len(br.param) // 2
    mesh = CollocationMesh(np.asarray(br.mesh[k]), 4)
    p = np.array(br.p, float)
    p[0] = br.param[k]
    disc = Discretisation(prob, p, 0, mesh)
    y = np.concatenate([br.profiles[k].ravel(), [br.period[k], br.param[k]]])
    disc.set_reference(y)
    _, DF = disc.residual_jacobian(y)
    rng = np.random.default_rng(0)
    brow, rhs = rng.normal(size=y.size), rng.normal(size=y.size)

    def factor():
        CollocationJacobian(DF.C, DF.Cz, DF.phase, DF.n, DF.N, DF.m).factorise(brow)
    DF.factorise(brow)
    return {"evaluation_s": _cpu_best(lambda: disc.residual_jacobian(y)),
            "factorisation_s": _cpu_best(factor),
            "solve_s": _cpu_best(lambda: DF.solve_bordered(brow, rhs)),
            "monodromy_s": _cpu_best(lambda: (setattr(DF, "_mono", None), DF.monodromy()))}


def branch_growth(repeat: int) -> list[dict]:
    prob = MLGProblem(Parameters(mu=0.0))
    p = prob.with_values(V=3.108, Fz=4e5)
    h = hopf_near(prob, np.zeros(7), p, "V")
    out = []
    for ntst in (20, 40, 80, 160):
        cycles_from_hopf(prob, h, p, "V", ntst=ntst, ncol=4, **dict(KW, max_steps=5))  # warm
        best_w, best_c, br = np.inf, np.inf, None
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            br = cycles_from_hopf(prob, h, p, "V", ntst=ntst, ncol=4, **KW)
            best_w = min(best_w, time.perf_counter() - t0)
            best_c = min(best_c, time.process_time() - c0)
        tr = [s.param for s in br.special_points if s.type == "TR"]
        row = {"ntst": ntst, "wall_s": best_w, "cpu_s": best_c, "n_points": int(len(br.param)),
               "cpu_per_point_s": best_c / len(br.param), "tr_v": tr,
               **kernels_at(prob, br, ntst)}
        print(f"NTST {ntst:4d}: {best_w:6.3f} s wall, {best_c:6.3f} s CPU, {len(br.param)} "
              f"points, {1e3 * row['cpu_per_point_s']:.2f} ms CPU/point; evaluation "
              f"{1e6 * row['evaluation_s']:.0f} us, factorisation "
              f"{1e6 * row['factorisation_s']:.0f} us, solve {1e6 * row['solve_s']:.0f} us; "
              f"TR {tr}")
        out.append(row)
    return out


def panel_growth(slices: list[int]) -> list[dict]:
    from analyses.diagram2d import two_parameter_diagram

    two_parameter_diagram(Parameters(mu=0.0), cycles=False, n_slices=2, workers=1)  # warm-up
    out = []
    for ns in slices:
        t0 = time.perf_counter()
        d = two_parameter_diagram(Parameters(mu=0.0), n_slices=ns, workers=1)
        dt = time.perf_counter() - t0
        row = {"n_slices": ns, "wall_s": dt, "stages_s": dict(d.timings),
               "status": str(d.status), "hopf_curves": len(d.hopf_curves),
               "lpc_curves": len(d.lpc_curves), "tr_curves": len(d.tr_curves),
               "codim2": [[q.type, q.a, q.b] for q in d.codim2]}
        print(f"panel mu = 0, {ns:2d} slices: {dt:6.1f} s  {d.timings}")
        out.append(row)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--slices", default="4,8,16,24")
    ap.add_argument("--skip-panel", action="store_true")
    ap.add_argument("--skip-branch", action="store_true")
    args = ap.parse_args()
    path = Path(__file__).resolve().parent / "results" / "growth.json"
    import json
    res = json.loads(path.read_text()) if path.exists() else {}
    res.pop("machine", None)
    if not args.skip_branch:
        res["branch_vs_ntst"] = branch_growth(args.repeat)
    if not args.skip_panel:
        res["panel_vs_slices"] = panel_growth([int(s) for s in args.slices.split(",")])
    print("wrote", write_results("growth", res))


if __name__ == "__main__":
    run_main(main)
