"""Benchmark of the two-parameter diagrams (issue 4 targets: Fig. 10 under 2 minutes, the
eight-panel atlas of Figs. 11-12 under 10 minutes on the 2-core machine).

In the same run: the Fig. 10 diagram (mu = 0, defaults: 24 slices, V in [0.05, 350], Fz in
[0, 1e6]) on one process (the baseline) and on two; then the whole atlas on two processes
(panels in parallel), and the Hopf-curves-only atlas (Fig. 11).

Usage: python benchmarks/bench_diagrams.py [--skip-serial] [--skip-atlas]
Writes benchmarks/results/diagrams.json.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import run_main, write_results  # noqa: E402

from analyses.atlas import PAPER_MU_LIST, atlas  # noqa: E402
from analyses.diagram2d import two_parameter_diagram  # noqa: E402
from reduced_model import Parameters  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--skip-serial", action="store_true")
    ap.add_argument("--skip-atlas", action="store_true")
    args = ap.parse_args()
    res: dict = {}
    # warm-up: numba caches
    two_parameter_diagram(Parameters(mu=0.0), cycles=False, n_slices=2, workers=1)
    for workers in ((1, 2) if not args.skip_serial else (2,)):
        t0 = time.perf_counter()
        d = two_parameter_diagram(Parameters(mu=0.0), workers=workers)
        dt = time.perf_counter() - t0
        res[f"fig10_workers{workers}"] = {
            "seconds": dt, "stages": d.timings, "hopf_curves": len(d.hopf_curves),
            "lpc_curves": len(d.lpc_curves), "tr_curves": len(d.tr_curves),
            "codim2": [[p.type, p.a, p.b] for p in d.codim2],
            "boundary_max_distance": d.max_boundary_distance()}
        print(f"Fig. 10, {workers} process(es): {dt:.1f} s {d.timings}")
    if "fig10_workers1" in res:
        res["fig10_parallel_speedup"] = (res["fig10_workers1"]["seconds"]
                                         / res["fig10_workers2"]["seconds"])
    if not args.skip_atlas:
        for kind, kw in (("hopf_only", {"cycles": False}), ("full", {})):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                ds = atlas(PAPER_MU_LIST, tmp, workers=2, **kw)
                dt = time.perf_counter() - t0
            res[f"atlas_{kind}"] = {"seconds": dt, "panels": [
                {"mu": d.params.mu, "seconds": d.timings.get("total"),
                 "hopf": len(d.hopf_curves), "lpc": len(d.lpc_curves),
                 "tr": len(d.tr_curves)} for d in ds]}
            print(f"atlas ({kind}), 2 processes: {dt:.1f} s")
    print("wrote", write_results("diagrams", res))


if __name__ == "__main__":
    run_main(main)
