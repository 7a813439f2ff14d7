"""Where the time of a straight-rolling run goes (issue 11, target 1: the equilibrium run of
``bench_auto.py``).

The runs of ``bench_auto.py``: straight rolling continued in V from 0.05 to 350 m/s (DS =
0.05, DSMAX = 3) with its Hopf points located on the Hopf system and their first Lyapunov
coefficients, at Fig. 9b (mu = 0, Fz = 4e5 N) and Fig. 13 (mu = 24 deg, Fz = 5e5 N); without
the mode labels of the Hopf points (the work AUTO-07p does) and with them (as users run it).

Each run is timed best of ``--repeat`` (CPU time, ``time.process_time``; numba compilation
excluded), then profiled over ``--repeat`` more runs with the engine's pieces wrapped: every
wrapped call's CPU time is charged to its category unless it happens inside another wrapped
call (the categories partition the run):

* ``corrector`` - palc's Newton corrector of a step (model evaluations, bordered solves);
* ``tangent`` - the tangent of an accepted point (a bordered solve, scaling, orientation);
* ``test functions`` - eigenvalues of f_x, their sorting and matching, the BP determinant;
* ``event detection`` - the sign changes of a step (without their location);
* ``event location`` - palc's location of a sign change on the step length;
* ``Hopf points`` - Newton's method on the Hopf system and l1 (``locate_hopf``);
* ``mode labels`` - the mode family and dominant DoF of each Hopf point (labelled run only);
* ``the rest`` - palc's own loop, the start and the branch's assembly: the profiled run's
  time minus the above and minus the wrappers' own cost (measured on a wrapped no-op, times
  the number of wrapped calls).

The profiled runs are slower than the timed ones (the wrappers, and time spent in the clock
reads inside the categories); their mean is printed beside the best time.

Then the eigenvalues of the gear's 7 x 7 Jacobian alone: the compiled QR of the test
functions against LAPACK's dgeev, both from compiled loops.

Usage: python benchmarks/bench_straight_rolling.py [--repeat 20]
Writes benchmarks/results/straight_rolling.json (atomically, at the end: Ctrl-C stops it with
one line and exit code 130, the file of an earlier run intact).
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import CallTimer, run_main, write_results  # noqa: E402
from _engine import MLGProblem, equilibria as eq_branch  # noqa: E402

import continuation.equilibria as equilibria  # noqa: E402
import continuation.palc as palc  # noqa: E402
from continuation._lapack import eigenvalues, eigvals_work  # noqa: E402
from continuation._qr_eigenvalues import qr_eigenvalues  # noqa: E402
from reduced_model import Parameters  # noqa: E402

CASES = {"fig9b": (0.0, 4e5), "fig13": (24.0, 5e5)}
V_MIN, V_MAX, DS, DS_MAX = 0.05, 350.0, 0.05, 3.0

#: (owner, attribute, category); palc and equilibria look these up at call time
WRAPPED = ((palc, "_correct", "corrector"), (palc, "_tangent", "tangent"),
           (equilibria, "branch_point_tests", "test functions"),
           (palc, "_sign_changes", "event detection"), (palc, "_locate", "event location"),
           (equilibria, "locate_hopf", "Hopf points"),
           (MLGProblem, "classify_mode", "mode labels"),
           (MLGProblem, "mode_family", "mode labels"))

#: Categories timed also inside another wrapped call (and taken out of its time).
ALWAYS = {"mode labels"}


class Partition(CallTimer):
    """The run partitioned among the keys of ``WRAPPED`` (outermost calls only, the ``ALWAYS``
    keys wherever they happen), while the engine's functions are replaced by timed ones."""

    def __init__(self) -> None:
        super().__init__(outermost=True, always=ALWAYS)
        self._saved: list = []

    def __enter__(self) -> "Partition":
        for owner, name, key in WRAPPED:
            fn = owner.__dict__[name]
            self._saved.append((owner, name, fn))
            setattr(owner, name, self.wrap(fn, key))
        return self

    def __exit__(self, *exc) -> None:
        for owner, name, fn in self._saved:
            setattr(owner, name, fn)
        self._saved.clear()


def wrapper_cost(calls: int = 20000) -> float:
    """CPU time [s] a wrapper adds to one outermost call (two clock reads and the
    bookkeeping), from a wrapped no-op."""
    part = Partition()
    noop = part.wrap(lambda: None, "noop")
    bare = lambda: None                                            # noqa: E731
    c0 = time.process_time()
    for _ in range(calls):
        bare()
    t_bare = time.process_time() - c0
    c0 = time.process_time()
    for _ in range(calls):
        noop()
    return max(0.0, (time.process_time() - c0 - t_bare) / calls)


def _run(prob: MLGProblem, fz: float, labels: bool):
    return eq_branch(prob, np.zeros(7), prob.with_values(V=V_MIN, Fz=fz), "V", labels=labels,
                     ds=DS, ds_max=DS_MAX, p_min=V_MIN, p_max=V_MAX, max_steps=3000)


def measure(mu: float, fz: float, labels: bool, repeat: int) -> dict:
    prob = MLGProblem(Parameters(mu=mu))
    br = _run(prob, fz, labels)                 # warm-up (numba compilation, caches)
    best = float("inf")
    for _ in range(repeat):
        c0 = time.process_time()
        _run(prob, fz, labels)
        best = min(best, time.process_time() - c0)
    with Partition() as part:
        c0 = time.process_time()
        for _ in range(repeat):
            _run(prob, fz, labels)
        wrapped_total = (time.process_time() - c0) / repeat
    keys = list(dict.fromkeys(k for _, _, k in WRAPPED))
    cats = {k: part.t[k] / repeat for k in keys if part.n[k]}
    calls = {k: part.n[k] / repeat for k in keys if part.n[k]}
    overhead = wrapper_cost() * sum(calls.values())
    cats["the rest"] = wrapped_total - sum(cats.values()) - overhead
    return {"points": int(br.param.size), "hopf_points": len(br.hopf_points()),
            "best_cpu_s": best, "profiled_mean_cpu_s": wrapped_total,
            "wrappers_s": overhead, "categories_s": cats, "calls_per_run": calls}


@numba.njit(cache=False)
def _qr_many(J, vals, H, v, k):  # pragma: no cover - compiled
    for _ in range(k):
        qr_eigenvalues(J, vals, H, v)


@numba.njit(cache=False)
def _dgeev_many(J, vals, work, k):  # pragma: no cover - compiled
    for _ in range(k):
        eigenvalues(J, vals, work)


def eigenvalue_timings(mu: float, fz: float, calls: int = 20000, repeat: int = 5) -> dict:
    """Time [s] of one eigenvalue computation of the gear's 7 x 7 Jacobian (straight rolling
    at V = 30 m/s) by the compiled QR and by LAPACK's dgeev, both called from compiled loops
    (best of ``repeat`` loops of ``calls``)."""
    prob = MLGProblem(Parameters(mu=mu))
    evaluate = prob.equilibrium_evaluator(prob.with_values(V=30.0, Fz=fz), 0)
    J = np.ascontiguousarray(evaluate(np.append(prob.straight_rolling(
        prob.with_values(V=30.0, Fz=fz)), 30.0))[1][:, :7])
    vals = np.zeros(7, dtype=complex)
    out = {}
    for name, fn, args in (("qr", _qr_many, (J, vals, np.empty((7, 7)), np.empty(7))),
                           ("dgeev", _dgeev_many, (J, vals, eigvals_work(7)))):
        fn(*args, 1)
        best = float("inf")
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn(*args, calls)
            best = min(best, (time.perf_counter() - t0) / calls)
        out[name] = best
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=20, help="runs timed and profiled (>= 1)")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")
    gc.collect()
    gc.freeze()
    out = {}
    for case, (mu, fz) in CASES.items():
        for labels in (False, True):
            key = f"{case}_{'labelled' if labels else 'unlabelled'}"
            r = out[key] = measure(mu, fz, labels, args.repeat)
            print(f"\n{key}: {r['points']} points, {r['hopf_points']} Hopf points; best "
                  f"{1e3 * r['best_cpu_s']:.2f} ms CPU, profiled mean "
                  f"{1e3 * r['profiled_mean_cpu_s']:.2f} ms, of which the wrappers "
                  f"{1e3 * r['wrappers_s']:.2f} ms")
            for k, v in r["categories_s"].items():
                n = r["calls_per_run"].get(k)
                per = f"  ({n:.0f} calls, {1e6 * v / n:.1f} us each)" if n else ""
                print(f"  {k:18s} {1e3 * v:7.3f} ms{per}")
    eig = {}
    for case, (mu, fz) in CASES.items():
        e = eig[case] = eigenvalue_timings(mu, fz)
        print(f"eigenvalues of the 7 x 7 Jacobian ({case}): QR {1e6 * e['qr']:.2f} us, "
              f"dgeev {1e6 * e['dgeev']:.2f} us")
    path = write_results("straight_rolling", {"repeat": args.repeat, "runs": out,
                                              "eigenvalues_s": eig})
    print(f"\nwrote {path}")


if __name__ == "__main__":
    run_main(main)
