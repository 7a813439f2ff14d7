"""The default eight-panel atlas (Figs. 11-12): wall time, peak memory, and Dask
(issue 11, targets 4 and 6).

Runs (``--runs``, comma-separated, each into a fresh temporary directory):

* ``pool``  - ``atlas(PAPER_MU_LIST)`` on the local process pool, 2 processes (the default);
* ``dask1``, ``dask2`` - the same atlas on a ``dask.distributed.LocalCluster`` with 1 and 2
  worker processes (one thread each), submitted with ``atlas(client=...)``;
* ``pool_sparse`` - ``pool`` with the engine's fold/torus curves replaced by their sparse-LU
  implementation from before issue 11 (``curve_sparse_reference.py``; the processes are
  forked after the replacement): what the switch onto ``_babd_curves`` gained.

Memory: the resident set of this process and all its descendants (pool workers, Dask
nanny/worker processes), sampled every 0.2 s with psutil; the peak of the sum and the
largest single process are reported.

Usage: python benchmarks/bench_atlas.py [--runs pool,dask1,dask2] [--n-slices 16]
Writes benchmarks/results/atlas.json (runs already in the file and not rerun are kept).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import run_main, write_results  # noqa: E402

from analyses.atlas import PAPER_MU_LIST, atlas  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results" / "atlas.json"


class MemorySampler:
    """Peak RSS of this process tree (sum and largest process), sampled in a thread."""

    def __init__(self, every: float = 0.2):
        import psutil
        self.ps, self.every = psutil, every
        self.peak_sum = self.peak_one = 0
        self._stop = threading.Event()
        self._th = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        me = self.ps.Process()
        while not self._stop.is_set():
            try:
                procs = [me] + me.children(recursive=True)
                rss = []
                for p in procs:
                    try:
                        rss.append(p.memory_info().rss)
                    except (self.ps.NoSuchProcess, self.ps.AccessDenied):
                        pass
                self.peak_sum = max(self.peak_sum, sum(rss))
                self.peak_one = max(self.peak_one, max(rss))
            except self.ps.Error:
                pass
            self._stop.wait(self.every)

    def __enter__(self):
        self._th.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._th.join()


def _summary(ds, seconds, mem) -> dict:
    return {"seconds": seconds, "peak_rss_total_mb": mem.peak_sum / 2 ** 20,
            "peak_rss_one_process_mb": mem.peak_one / 2 ** 20,
            "panels": [{"mu": d.params.mu, "seconds": d.timings.get("total"),
                        "status": str(d.status), "hopf": len(d.hopf_curves),
                        "lpc": len(d.lpc_curves), "tr": len(d.tr_curves),
                        "codim2": [[q.type, q.a, q.b] for q in d.codim2],
                        "stages_s": dict(d.timings)} for d in ds]}


def run(name: str, n_slices: int, keep: str | None = None) -> dict:
    kw = dict(n_slices=n_slices)
    with tempfile.TemporaryDirectory() as tmp:
        if keep:
            tmp = str(Path(keep) / name)
            if Path(tmp).exists():
                import shutil
                shutil.rmtree(tmp)
        if name in ("pool", "pool_sparse"):
            import continuation.cycle_curves as cc
            import continuation.verb as verb
            original = cc.cycle_curve
            if name == "pool_sparse":
                from curve_sparse_reference import sparse_cycle_curve
                cc.cycle_curve = verb.cycle_curve = sparse_cycle_curve
            try:
                with MemorySampler() as mem:
                    t0 = time.perf_counter()
                    ds = atlas(PAPER_MU_LIST, tmp, workers=2, **kw)
                    dt = time.perf_counter() - t0
            finally:
                cc.cycle_curve = verb.cycle_curve = original
            return _summary(ds, dt, mem)
        from dask.distributed import Client, LocalCluster
        nw = int(name.removeprefix("dask"))
        with MemorySampler() as mem:
            with LocalCluster(n_workers=nw, threads_per_worker=1, processes=True,
                              dashboard_address=":0") as cluster, Client(cluster) as client:
                # warm-up: import the project and load the numba cache in every worker
                client.run(lambda: __import__("analyses.diagram2d"))
                t0 = time.perf_counter()
                ds = atlas(PAPER_MU_LIST, tmp, client=client, **kw)
                dt = time.perf_counter() - t0
        return _summary(ds, dt, mem)


def _to_polyline(P, Q):
    """Distance of every point of P (k, 2) to the polyline Q (l, 2)."""
    import numpy as np
    if len(Q) == 1:
        return np.linalg.norm(P - Q[0], axis=1)
    A, B = Q[:-1], Q[1:]
    d = B - A
    L2 = np.maximum(np.sum(d * d, axis=1), 1e-300)
    t = np.clip(((P[:, None, :] - A[None]) * d[None]).sum(axis=2) / L2[None], 0.0, 1.0)
    proj = A[None] + t[:, :, None] * d[None]
    return np.min(np.linalg.norm(P[:, None, :] - proj, axis=2), axis=1)


def compare_runs(dir_a: str, dir_b: str) -> dict:
    """Curves of two kept runs, panel by panel: for every LPC / TR curve of either, the
    largest distance of its points (window units) to the nearest curve of the same kind in
    the other run, without the last point of the curve (its end next to a degenerate point
    depends on rounding)."""
    import numpy as np

    from analyses.atlas import load_panel, panel_path
    out = {}
    for mu in PAPER_MU_LIST:
        a, _ = load_panel(panel_path(dir_a, mu))
        b, _ = load_panel(panel_path(dir_b, mu))
        if a is None or b is None:
            continue
        sa, sb = a.window.scales
        row = {}
        for kind in ("hopf_curves", "lpc_curves", "tr_curves"):
            ca, cb = getattr(a, kind), getattr(b, kind)
            worst = []
            for X, Y in ((ca, cb), (cb, ca)):
                for c in X:
                    P = np.column_stack([c.a / sa, c.b / sb])[:-1]
                    if not len(P) or not Y:
                        worst.append(np.inf)
                        continue
                    worst.append(min(float(np.max(_to_polyline(
                        P, np.column_stack([d.a / sa, d.b / sb])))) for d in Y))
            row[kind] = {"counts": [len(ca), len(cb)],
                         "max_distance": max(worst) if worst else 0.0,
                         "distances": sorted(worst)}
        out[f"{mu:g}"] = row
        print(f"mu = {mu:4g}: " + ", ".join(
            f"{k.split('_')[0]} {r['counts'][0]}/{r['counts'][1]} (max {r['max_distance']:.1e})"
            for k, r in row.items()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", default="pool,dask1,dask2")
    ap.add_argument("--n-slices", type=int, default=16)
    ap.add_argument("--keep", metavar="DIR", help="keep the panels in DIR/<run>/ (for "
                    "comparing runs) instead of a temporary directory")
    ap.add_argument("--compare", nargs=2, metavar=("DIR_A", "DIR_B"),
                    help="only compare the curves of two kept runs")
    args = ap.parse_args()
    if args.compare:
        compare_runs(*args.compare)
        return
    res = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    res.pop("machine", None)
    res.setdefault("runs", {})
    from analyses.diagram2d import two_parameter_diagram
    from reduced_model import Parameters
    two_parameter_diagram(Parameters(mu=0.0), cycles=False, n_slices=2, workers=1)  # numba
    for name in args.runs.split(","):
        r = run(name, args.n_slices, args.keep)
        r["n_slices"] = args.n_slices
        r["date"] = time.strftime("%Y-%m-%d %H:%M")
        res["runs"][name] = r
        print(f"{name:16s} {r['seconds']:7.1f} s, peak RSS {r['peak_rss_total_mb']:.0f} MB "
              f"(largest process {r['peak_rss_one_process_mb']:.0f} MB)")
        write_results("atlas", res)
    runs = res["runs"]
    if "dask1" in runs and "dask2" in runs:
        res["dask_speedup_2_over_1"] = runs["dask1"]["seconds"] / runs["dask2"]["seconds"]
        print(f"Dask speed-up, 2 workers over 1: {res['dask_speedup_2_over_1']:.2f}")
    print("wrote", write_results("atlas", res))


if __name__ == "__main__":
    run_main(main)
