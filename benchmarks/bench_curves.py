"""Fold (LPC) and torus (TR) curves of cycles: the sparse-LU (SuperLU) implementation from
before issue 11 against the engine's, on the structured solvers (issue 11, target 2).

The sparse version is ``benchmarks/curve_sparse_reference.py`` (the engine's
``cycle_curves.py`` at commit 4a41498; the engine's ``cycle_curve`` differs from it only in
the linear algebra, since commit 869f3ac). Both run
from the same start orbits - the gear's LPC and TR points of tests/data/curve_points.npz
(mu = 0, Fz = 4e5: TR near V = 20.05 and 205.69; mu = 24, Fz = 5e5: the psi-isola folds near
V = 8.57 and 44.22) - in (V, Fz) over the window V in [0.05, 350], Fz in [0, 1e6], both
directions, with the engine's cycle-curve defaults (NTST 25). Reported: wall time (best of
``--repeat``), factorisations, the number of points, and the largest difference between the
points both curves have (in window units, and of the period), the last point of either
excluded: where a curve ends next to a degenerate or double Hopf point its system degenerates
and which last step succeeds depends on rounding (the end points are reported).

Usage: python benchmarks/bench_curves.py [--repeat 2]
Writes benchmarks/results/curves.json.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import run_main, write_results  # noqa: E402
from _engine import MLGProblem  # noqa: E402
from curve_sparse_reference import sparse_cycle_curve  # noqa: E402

from reduced_model import Parameters  # noqa: E402
from continuation import ContinuationSettings, Window  # noqa: E402
from continuation.cycle_curves import cycle_curve  # noqa: E402
from continuation.points import CyclePoint  # noqa: E402

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "curve_points.npz"
WINDOW = Window(0.05, 350.0, 0.0, 1e6)


def start_points():
    d = np.load(DATA)
    out = []
    for i in range(int(d["n"])):
        mu, fz, V, T, theta = d[f"p{i}_meta"]
        kind = str(d[f"p{i}_kind"])
        prob = MLGProblem(Parameters(mu=float(mu)))
        p = prob.with_values(V=float(V), Fz=float(fz))
        prof = d[f"p{i}_profile"]
        pt = CyclePoint(type=kind, index=0, param_name="V", param=float(V), p=p,
                        x=prof[0].copy(), period=float(T), ncol=4, mesh=d[f"p{i}_mesh"],
                        profile=prof, torus_angle=float(theta), problem=prob)
        out.append((f"{kind} mu={mu:g} Fz={fz:g} V={V:.3f}", pt))
    return out


def count_solves(fn):
    import scipy.sparse.linalg as spla
    from continuation import _babd

    n = {"splu": 0, "babd_factor": 0}
    orig_splu, orig_f = spla.splu, _babd.BABDFactors.__init__

    def splu(*a, **k):
        n["splu"] += 1
        return orig_splu(*a, **k)

    def fac(self, *a, **k):
        n["babd_factor"] += 1
        return orig_f(self, *a, **k)
    spla.splu, _babd.BABDFactors.__init__ = splu, fac
    try:
        out = fn()
    finally:
        spla.splu, _babd.BABDFactors.__init__ = orig_splu, orig_f
    return out, n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    st = ContinuationSettings(window=WINDOW)
    impls = {"sparse LU (before)": sparse_cycle_curve, "structured (engine)": cycle_curve}
    pts = start_points()
    for _, pt in pts[:1]:                   # warm-up (numba)
        for fn in impls.values():
            fn(pt, ("V", "Fz"), settings=st.replace(max_steps=3), direction=1)
    res: dict = {"curves": {}, "settings": {"window": [WINDOW.a_min, WINDOW.a_max,
                                                         WINDOW.b_min, WINDOW.b_max],
                                             "kind_defaults": "cycle_curve"}}
    totals = {k: 0.0 for k in impls}
    print(f"{'curve':38s} {'dir':>3s} " + " ".join(f"{k:>18s}" for k in impls)
          + "   points   dist    dT/T")
    for label, pt in pts:
        for direction in (1, -1):
            row = {}
            curves = {}
            for name, fn in impls.items():
                best = np.inf
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    c, nsolve = count_solves(lambda: fn(pt, ("V", "Fz"), settings=st,
                                                        direction=direction))
                    best = min(best, time.perf_counter() - t0)
                curves[name] = c
                row[name] = {"seconds": best, "n_points": int(c.a.size), "solves": nsolve,
                             "end_reason": c.end_reason, "status": str(c.status)}
                totals[name] += best
            c0, c1 = curves.values()
            # the points both curves have, but the last of either (where a curve stops next
            # to a degenerate or double Hopf point the system degenerates, and which last
            # step succeeds depends on rounding)
            k = min(c0.a.size, c1.a.size) - 1
            sa, sb = WINDOW.scales
            dist = float(np.max(np.hypot((c0.a[:k] - c1.a[:k]) / sa, (c0.b[:k] - c1.b[:k]) / sb)))
            dT = float(np.max(np.abs(c0.period[:k] - c1.period[:k]) / c0.period[:k]))
            row["max_distance_window_units"] = dist
            row["max_rel_period_diff"] = dT
            row["last_points"] = {"sparse": [float(c0.a[-1]), float(c0.b[-1])],
                                  "structured": [float(c1.a[-1]), float(c1.b[-1])]}
            row["same_end_reason"] = c0.end_reason == c1.end_reason
            res["curves"][f"{label} dir {direction:+d}"] = row
            print(f"{label:38s} {direction:+3d} " + " ".join(
                f"{row[k]['seconds']:9.2f} s ({row[k]['n_points']:4d})" for k in impls)
                + f"   {dist:.1e} {dT:.1e}  {row['structured (engine)']['end_reason']}")
    res["totals_s"] = totals
    res["speedup"] = totals["sparse LU (before)"] / totals["structured (engine)"]
    print("total", {k: round(v, 2) for k, v in totals.items()}, f"speed-up {res['speedup']:.2f}")
    print("wrote", write_results("curves", res))


if __name__ == "__main__":
    run_main(main)
