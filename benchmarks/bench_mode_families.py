"""Benchmark of the mode-family labels of the straight-rolling branch's Hopf points.

The branch at mu = 0, Fz = 4e5 N, V in [0.05, 350] m/s (the run of bench_auto.py) has five
Hopf points; MLGProblem.mode_family names each by following its mode to Fz = 0 in 60 steps.
Timed (CPU time, best of 5, in the same run):

* before: the generic path (``reduced_model.linear._mode_families_reference``: one Python
  step per load through straight_rolling, numpy.linalg.eig and scipy's assignment), called
  as mode_family called it before (a new MLGSystem per call);
* after: ``MLGProblem.mode_family`` (the compiled path).

The labels of both are checked to be equal.

Usage: python benchmarks/bench_mode_families.py
Writes benchmarks/results/mode_families.json.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from continuation import ContinuationSettings, continuation
from gear.parameters import operating_envelope
from reduced_model import MLGSystem, Parameters
from reduced_model.linear import _mode_families_reference
from reduced_model.problem import MLGProblem

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import run_main, write_results  # noqa: E402

N_STEPS = 60


def best_cpu(fn, repeat: int = 5) -> float:
    """Best CPU time [s] of ``repeat`` calls of fn (after a warm-up call)."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def main() -> None:
    prob = MLGProblem(Parameters(mu=0.0))
    br = continuation(prob, np.zeros(7), prob.with_values(V=0.05, Fz=4e5), "V",
                      settings=ContinuationSettings(ds=0.05, ds_max=3.0, p_min=0.05,
                                                    p_max=350.0, max_steps=3000),
                      labels=False)
    hopf = [s for s in br.special_points if s.type == "H"]

    def before() -> list[str]:
        with operating_envelope(None):
            return [_mode_families_reference(MLGSystem(prob.parameters_at(s.p)), float(s.p[0]),
                                             float(s.p[1]), np.array([1j * s.omega]))[0]
                    for s in hopf]

    def after() -> list[str]:
        return [prob.mode_family(1j * s.omega, s.x, s.p) for s in hopf]

    labels = after()
    assert labels == before(), (labels, before())
    t_before, t_after = best_cpu(before), best_cpu(after)
    steps = len(hopf) * (N_STEPS + 1)
    print(f"{len(hopf)} Hopf points at V = {', '.join(f'{s.param:.4g}' for s in hopf)} m/s: "
          f"{labels}")
    print(f"before: {1e3 * t_before:.2f} ms ({1e6 * t_before / steps:.1f} us per step)")
    print(f"after:  {1e3 * t_after:.2f} ms ({1e6 * t_after / steps:.1f} us per step)")
    print(f"ratio:  {t_before / t_after:.1f}")
    path = write_results("mode_families", {
        "hopf_v": [float(s.param) for s in hopf], "labels": labels, "steps": steps,
        "cpu_before_s": t_before, "cpu_after_s": t_after, "ratio": t_before / t_after})
    print(f"wrote {path}")


if __name__ == "__main__":
    run_main(main)
