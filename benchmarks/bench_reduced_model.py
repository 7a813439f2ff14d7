"""Benchmark of the reduced model: right-hand side, Jacobian and the 60 s Fig. 14 run,
each against a plain-Python baseline in the same run.

Baselines
---------
* right-hand side: ``reduced_model.reference.reference_rhs`` (numpy, explicit rotations);
* Jacobian: central differences of that right-hand side (14 evaluations), which is what a
  caller without exact derivatives would use;
* Fig. 14 run: ``scipy.integrate.solve_ivp`` with method RK45 - the same Dormand-Prince 5(4)
  pair as the compiled integrator, at the same tolerances - on the plain-Python right-hand side.
  Equal accuracy is checked, not assumed: both runs are compared with a reference solution at
  rtol = 1e-12 over the first 5 s (before the impulses), and their Fig. 14 window frequencies
  are compared.

Usage: python benchmarks/bench_reduced_model.py [--skip-baseline-run]
Writes benchmarks/results/reduced_model.json.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from _common import best_of, run_main, write_results  # noqa: E402

from reduced_model import Impulse, MLGSystem, Parameters, simulate, straight_rolling  # noqa: E402
from reduced_model.equations import rhs_jac_kernel, rhs_kernel  # noqa: E402
from reduced_model.reference import reference_rhs  # noqa: E402
from gear.timeseries import initial_state  # noqa: E402

V, FZ, T_END = 30.0, 5e5, 60.0
IMPULSES = [Impulse("delta", 20.0, 1e4), Impulse("beta", 40.0, 4e3)]
RTOL, ATOL = 1e-8, 1e-10


def fd_jacobian(x, geom):
    J = np.empty((7, 7))
    for i in range(7):
        h = 1e-7 * max(1.0, abs(x[i]))
        e = np.zeros(7)
        e[i] = h
        J[:, i] = (reference_rhs(0, x + e, geom, V, FZ) - reference_rhs(0, x - e, geom, V, FZ)) / (2 * h)
    return J


def baseline_fig14(geom, x0, t_grid):
    """solve_ivp RK45 on the plain-Python right-hand side, segment by segment."""
    edges = [0.0, 20.0, 20.05, 40.0, 40.05, T_END]
    moments = [(0, 0, 0), (0, 2e5, 0), (0, 0, 0), (0, 0, 8e4), (0, 0, 0)]
    x = x0.copy()
    ys, nfev = [], 0
    for a, b, m in zip(edges[:-1], edges[1:], moments):
        sel = t_grid[(t_grid > a) & (t_grid <= b)] if a > 0 else t_grid[t_grid <= b]
        sol = solve_ivp(lambda t, z: reference_rhs(t, z, geom, V, FZ, m), (a, b), x,
                        method="RK45", rtol=RTOL, atol=ATOL, dense_output=True)
        nfev += sol.nfev
        ys.append(sol.sol(sel).T)
        x = sol.y[:, -1]
    return np.vstack(ys), nfev


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--skip-baseline-run", action="store_true",
                    help="skip the (several minutes long) solve_ivp Fig. 14 baseline")
    args = ap.parse_args()
    s = MLGSystem(Parameters(mu=24.0))
    geom = s.geometry
    rng = np.random.default_rng(1)
    x = rng.normal(size=7) * np.array([0.2, 0.02, 0.01, 5, 2, 1, 0.05])
    k = s.k(V, FZ)
    out, J, Jp = np.empty(7), np.empty((7, 7)), np.empty((7, 2))
    X = rng.normal(size=(1000, 7)) * np.array([0.2, 0.02, 0.01, 5, 2, 1, 0.05])
    res = {}
    t_ref = best_of(lambda: reference_rhs(0, x, geom, V, FZ), repeat=5, number=200)
    t_ker = best_of(lambda: rhs_kernel(x, k, out), repeat=5, number=20000)
    t_api = best_of(lambda: s.f(x, V, FZ), repeat=5, number=5000)
    res["rhs_single"] = {"baseline_s": t_ref, "kernel_s": t_ker, "api_s": t_api,
                         "ratio_kernel": t_ref / t_ker, "ratio_api": t_ref / t_api}
    t_fd = best_of(lambda: fd_jacobian(x, geom), repeat=3, number=20)
    t_jk = best_of(lambda: rhs_jac_kernel(x, k, out, J, Jp), repeat=5, number=20000)
    t_ja = best_of(lambda: s.f_and_jacobians(x, V, FZ), repeat=5, number=5000)
    res["jacobian_single"] = {"baseline_s": t_fd, "kernel_s": t_jk, "api_s": t_ja,
                              "ratio_kernel": t_fd / t_jk, "ratio_api": t_fd / t_ja}
    t_ref_many = best_of(lambda: [reference_rhs(0, xi, geom, V, FZ) for xi in X], repeat=3)
    t_many = best_of(lambda: s.f(X, V, FZ), repeat=10, number=10)
    t_fd_many = best_of(lambda: [fd_jacobian(xi, geom) for xi in X[:100]], repeat=1) * 10
    t_jmany = best_of(lambda: s.f_and_jacobians(X, V, FZ), repeat=10, number=5)
    res["rhs_1000"] = {"baseline_s": t_ref_many, "kernel_s": t_many,
                       "ratio": t_ref_many / t_many}
    res["jacobian_1000"] = {"baseline_s": t_fd_many, "kernel_s": t_jmany,
                            "ratio": t_fd_many / t_jmany}
    for key, v in res.items():
        print(f"{key:16s} " + ", ".join(f"{a}={b:.3g}" for a, b in v.items()))

    x0 = initial_state(straight_rolling(s, V, FZ).x, {"psi": 10.0})
    run = lambda: simulate(s, V, FZ, T_END, x0=x0, init={}, impulses=IMPULSES, rtol=RTOL,  # noqa: E731
                           atol=ATOL)
    t_fast = best_of(run, repeat=5)
    fast = run()
    tight = simulate(s, V, FZ, T_END, x0=x0, init={}, impulses=IMPULSES, rtol=1e-12, atol=1e-14)
    early = fast.t <= 5.0
    scale = np.max(np.abs(tight.x[early]), axis=0)
    err_fast = float(np.max(np.abs(fast.x[early] - tight.x[early]) / scale))
    windows = [(15.0, 20.0), (35.0, 40.0), (55.0, 60.0)]
    fig14 = {"compiled_s": t_fast, "compiled_nfev": fast.stats.n_fev,
             "compiled_error_0_5s": err_fast,
             "compiled_windows": [[fast.window(a, b).dominant_dof,
                                   fast.window(a, b).dominant_freq_hz["psi"]] for a, b in windows]}
    print(f"Fig. 14 compiled: {t_fast:.3f} s, {fast.stats.n_fev} f-evals, error {err_fast:.2e}")
    if not args.skip_baseline_run:
        t0 = time.perf_counter()
        yb, nfev_b = baseline_fig14(geom, x0, fast.t)
        t_base = time.perf_counter() - t0
        err_base = float(np.max(np.abs(yb[early] - tight.x[early]) / scale))
        from reduced_model import SimulationResult
        base = SimulationResult(t=fast.t, x=yb, params=s.params, V=V, Fz=FZ)
        fig14.update({"baseline_s": t_base, "baseline_nfev": nfev_b,
                      "baseline_error_0_5s": err_base, "ratio": t_base / t_fast,
                      "baseline_windows": [[base.window(a, b).dominant_dof,
                                            base.window(a, b).dominant_freq_hz["psi"]]
                                           for a, b in windows]})
        print(f"Fig. 14 baseline: {t_base:.1f} s, {nfev_b} f-evals, error {err_base:.2e}, "
              f"ratio {t_base / t_fast:.0f}")
    res["fig14_run"] = fig14
    print("wrote", write_results("reduced_model", res))


if __name__ == "__main__":
    run_main(main)
