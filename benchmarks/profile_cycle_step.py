"""Where a cycle continuation point's time goes: one small-problem branch of
``bench_small.py`` (``jit=True``) timed by component, with every compiled kernel that Python
calls and the driver's Python stages wrapped in a wall-clock timer.

Two tables, per continuation point of the branch:

* **compiled calls**: every numba dispatcher of the ``continuation`` package called from
  Python (and the problem's compiled collocation kernels), each call timed with its
  argument unboxing and result boxing - what Python waits for;
* **stages**: the driver's Python-level steps (``palc._correct``, ``Discretisation.chord``,
  the cycle problem's ``tests``, ``accept`` and ``on_accept`` ...), each inclusive of what
  it calls (they nest: the column does not add up).

The timers cost about 0.2 us a call, so the total is a few per cent above that of the
branch untimed (printed first, from a run without the timers). The rest of the total -
the total minus the compiled calls - is the Python glue and the timers.

Usage::

    python benchmarks/profile_cycle_step.py [--problem roessler|lorenz|ab] [--repeat 3]

Writes benchmarks/results/cycle_step_profile_<problem>.json and prints both tables.
"""

from __future__ import annotations

import argparse
import collections
import importlib
import pkgutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_small  # noqa: E402
from _common import run_main, write_results  # noqa: E402

import continuation as C  # noqa: E402
from continuation import continuation  # noqa: E402

_PALC = ("_correct", "_tangent", "_make_point", "_detect", "_accepted")
_DISC = ("chord", "_jacobian_bordered", "residual_jacobian", "remesh", "adapted_mesh",
         "transferred", "set_reference", "solve_bordered")
_CYCLES = ("_checked_multipliers", "_matched_tests", "_finer_multipliers", "_assemble")
_PROBLEM = ("tests", "accept", "on_accept", "transfer")


class _Timers:
    def __init__(self) -> None:
        self.t: collections.Counter = collections.Counter()
        self.n: collections.Counter = collections.Counter()

    def wrap(self, fn, label: str):
        pc = time.perf_counter
        t, n = self.t, self.n

        def timed(*a, **k):
            t0 = pc()
            try:
                return fn(*a, **k)
            finally:
                t[label] += pc() - t0
                n[label] += 1
        return timed

    def clear(self) -> None:
        self.t.clear()
        self.n.clear()


def _instrument(kernels: _Timers, stages: _Timers) -> None:
    from numba.core.registry import CPUDispatcher

    import continuation._jit_collocation as jc
    import continuation.collocation as col
    import continuation.cycles as cy
    import continuation.palc as pa

    done: dict[int, object] = {}
    for info in pkgutil.iter_modules(C.__path__):
        mod = importlib.import_module(f"continuation.{info.name}")
        for name, obj in list(vars(mod).items()):
            if isinstance(obj, CPUDispatcher):
                if id(obj) not in done:
                    done[id(obj)] = kernels.wrap(obj, name)
                setattr(mod, name, done[id(obj)])
    for meth in ("jacobian", "residual", "chord"):
        orig = getattr(jc.CollocationKernels, meth)
        setattr(jc.CollocationKernels, meth, kernels.wrap(orig, f"kernels.{meth}"))
    for name in _PALC:
        setattr(pa, name, stages.wrap(getattr(pa, name), f"palc.{name}"))
    for name in _DISC:
        setattr(col.Discretisation, name,
                stages.wrap(getattr(col.Discretisation, name), f"Discretisation.{name}"))
    for name in _CYCLES:
        setattr(cy, name, stages.wrap(getattr(cy, name), f"cycles.{name}"))
    real_palc = cy.palc

    def palc(prob, *a, **k):
        for name in _PROBLEM:
            setattr(prob, name, stages.wrap(getattr(prob, name), f"problem.{name}"))
        return real_palc(prob, *a, **k)
    cy.palc = palc


def _branch(spec: dict):
    """A call that continues the cycles of ``spec`` from its Hopf point (``jit=True``; the
    equilibria continued once, here)."""
    P = bench_small.engine_problem(spec, jit=True)
    sets = bench_small.engine_settings(spec)
    eq = continuation(P, spec["x0"](), P.p0, spec["param"], settings=sets["equilibria"])
    h = eq.point("H", 1)
    return lambda: continuation(h, settings=sets["cycles"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--problem", default="roessler", choices=sorted(bench_small.PROBLEMS))
    ap.add_argument("--repeat", type=int, default=3, help="runs timed (>= 1; the best kept)")
    a = ap.parse_args()
    if a.repeat < 1:
        ap.error(f"--repeat {a.repeat}: must be >= 1")
    run = _branch(bench_small.PROBLEMS[a.problem])
    run()                                           # compilation
    plain = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        br = run()
        plain.append((time.perf_counter() - t0) / len(br))
    kernels, stages = _Timers(), _Timers()
    _instrument(kernels, stages)
    run()
    best = None
    for _ in range(a.repeat):
        kernels.clear()
        stages.clear()
        t0 = time.perf_counter()
        br = run()
        total = time.perf_counter() - t0
        if best is None or total < best[0]:
            best = (total, len(br), dict(kernels.t), dict(kernels.n), dict(stages.t),
                    dict(stages.n))
    total, npt, kt, kn, st, sn = best
    us = 1e6 / npt

    def rows(t: dict, n: dict) -> list[dict]:
        return [{"name": k, "calls": n[k], "us_per_point": v * us,
                 "us_per_call": 1e6 * v / n[k]} for k, v in sorted(t.items(),
                                                                  key=lambda kv: -kv[1])]
    out = {"problem": a.problem, "points": npt, "us_per_point_untimed": 1e6 * min(plain),
           "us_per_point_timed": total * us,
           "us_per_point_compiled": sum(kt.values()) * us,
           "compiled": rows(kt, kn), "stages": rows(st, sn)}
    print(f"{a.problem} cycles, {npt} points: {out['us_per_point_untimed']:.1f} us a point "
          f"untimed, {out['us_per_point_timed']:.1f} timed, of which compiled calls "
          f"{out['us_per_point_compiled']:.1f}")
    for title, key in (("compiled calls", "compiled"), ("stages (inclusive)", "stages")):
        print(f"\n| {title} | calls | us a point | us a call |\n|---|---|---|---|")
        for r in out[key]:
            if r["us_per_point"] >= 0.05:
                print(f"| {r['name']} | {r['calls']} | {r['us_per_point']:.2f} | "
                      f"{r['us_per_call']:.2f} |")
    print("wrote", write_results(f"cycle_step_profile_{a.problem}", out))


if __name__ == "__main__":
    run_main(main)
