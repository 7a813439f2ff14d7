"""Benchmark of the Exudyn multibody model against the reduced model, in the same run.

* Fig. 7 run: 10 s simulated at mu = 0, V = 40 m/s, Fz = 2e5 N from straight rolling plus
  psi = 1 deg; the multibody model (matched masses, RK44 at its default step and at 1 ms) against the reduced model's compiled DOPRI5 (rtol 1e-8). Agreement is measured, not
  assumed: the largest difference of psi over the run relative to the psi peak (the reduced
  model re-run with output at the multibody sample times), and the
  amplitude and frequency over the last 2 s. Issue target: within 20 times the reduced
  model's time.
* One linearisation (straight rolling + eigenvalues) and one Hopf search in V (straight
  rolling continued over 0.05-350 m/s at Fz = 2e5 N, Hopf points located, through the one
  engine for both, labels included), multibody against reduced.
* Multibody continuation, the two Jacobian methods on the same branches in the same run
  (``MultibodyProblem(jacobian='tree')``, the default: the kinematic tree differenced as
  compiled code, against ``jacobian='exudyn'``: differences of Exudyn evaluations; the
  residual is Exudyn's in both): the psi-shimmy cycle branch of the Fig. 13 slice (mu = 24
  deg, Fz = 5e5 N) from its Hopf point at 10.30 m/s over V in (0.05, 60) m/s and the
  delta-shimmy branch of the Fig. 9b slice (mu = 0, Fz = 4e5 N) from 7.93 m/s over (0.05,
  25) m/s. CPU time per branch point (best of 2, after a warm-up) and the ratio; the special
  points (H, LPC, TR) of both methods compared (stated tolerance 1e-8 relative) and with the
  reduced model's Lagrangian variant (``Parameters(equations='lagrangian')``, 1e-6). Issue
  target: 5 times faster per point.

Usage: python benchmarks/bench_multibody.py [--continuation-only]
Writes benchmarks/results/multibody.json (simulation, linearisation, Hopf search; skipped with
--continuation-only) and benchmarks/results/multibody_continuation.json (the two Jacobian
methods).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import best_of, run_main, write_results  # noqa: E402

from analyses.bifurcation import hopf_points as reduced_hopf_points  # noqa: E402
from continuation import ContinuationSettings, continuation  # noqa: E402
from multibody import GearModel, MultibodyProblem, linear_analysis, simulate  # noqa: E402
from multibody.simulate import DEFAULT_STEP  # noqa: E402
from reduced_model import MLGSystem, Parameters  # noqa: E402
from reduced_model import linear_analysis as reduced_linear  # noqa: E402
from reduced_model import simulate as reduced_simulate  # noqa: E402
from reduced_model.problem import MLGProblem  # noqa: E402

V, FZ, T_END = 40.0, 2e5, 10.0

#: (name, mu [deg], Fz [N], Hopf point to start from [m/s], V window [m/s])
BRANCHES = (("fig13_psi_branch", 24.0, 5e5, 10.30, (0.05, 60.0)),
            ("fig9b_delta_branch", 0.0, 4e5, 7.93, (0.05, 25.0)))
#: stated tolerances of the special points: between the two Jacobian methods, and against
#: the reduced model's Lagrangian variant (relative)
TOL_METHODS, TOL_LAGRANGIAN = 1e-8, 1e-6


def _special(branch) -> list[tuple[str, float]]:
    return [(s.type, float(s.param)) for s in branch.special_points if s.type != "EP"]


def _worst(a: list[tuple[str, float]], b: list[tuple[str, float]]) -> float:
    """Largest relative difference of matching special points (inf if the lists differ in
    types or number)."""
    if [t for t, _ in a] != [t for t, _ in b]:
        return float("inf")
    return max((abs(x / y - 1.0) for (_, x), (_, y) in zip(a, b)), default=0.0)


def continuation_methods() -> dict:
    """Both Jacobian methods on the branches of :data:`BRANCHES` (see module)."""
    out: dict = {"tolerance_methods": TOL_METHODS, "tolerance_lagrangian": TOL_LAGRANGIAN,
                 "branches": {}}
    for name, mu, fz, v_hopf, (v_lo, v_hi) in BRANCHES:
        st = ContinuationSettings(p_min=v_lo, p_max=v_hi, max_steps=400)
        starts, runs = {}, {}
        for method in ("tree", "exudyn"):
            prob = MultibodyProblem(Parameters(mu=mu), Fz=fz, jacobian=method)
            hopf = reduced_hopf_points(prob.params, fz, problem=prob).hopf
            starts[method] = min(hopf, key=lambda h: abs(h.param - v_hopf))
            continuation(starts[method], settings=st.replace(max_steps=3))   # warm-up
            runs[method] = {"problem": prob, "cpu": [], "wall": []}
        for _ in range(2):      # interleaved, so that both methods see the same load
            for method in ("tree", "exudyn"):
                t0, w0 = time.process_time(), time.perf_counter()
                br = continuation(starts[method], settings=st)
                runs[method]["cpu"].append(time.process_time() - t0)
                runs[method]["wall"].append(time.perf_counter() - w0)
                runs[method]["branch"] = br
        lag = MLGProblem(Parameters(mu=mu, equations="lagrangian"))
        h_lag = min(reduced_hopf_points(Parameters(mu=mu, equations="lagrangian"), fz).hopf,
                    key=lambda h: abs(h.param - v_hopf))
        sp_lag = _special(continuation(h_lag, settings=st, problem=lag))
        res: dict = {"mu_deg": mu, "Fz_N": fz, "V_window": [v_lo, v_hi],
                     "ntst": runs["tree"]["branch"].settings.ntst,
                     "ncol": runs["tree"]["branch"].settings.ncol}
        for method, r in runs.items():
            br = r["branch"]
            n = len(br)
            res[method] = {"points": n, "cpu_s": min(r["cpu"]), "wall_s": min(r["wall"]),
                           "cpu_per_point_s": min(r["cpu"]) / n,
                           "wall_per_point_s": min(r["wall"]) / n,
                           "fallbacks": r["problem"].n_fallbacks,
                           "special_points": _special(br)}
        sp_t, sp_e = res["tree"]["special_points"], res["exudyn"]["special_points"]
        res["speedup_per_point_cpu"] = (res["exudyn"]["cpu_per_point_s"]
                                        / res["tree"]["cpu_per_point_s"])
        res["speedup_per_point_wall"] = (res["exudyn"]["wall_per_point_s"]
                                         / res["tree"]["wall_per_point_s"])
        res["lagrangian_special_points"] = sp_lag
        res["max_rel_diff_methods"] = _worst(sp_t, sp_e)
        res["max_rel_diff_tree_vs_lagrangian"] = _worst(sp_t, sp_lag)
        res["max_rel_diff_exudyn_vs_lagrangian"] = _worst(sp_e, sp_lag)
        res["agree"] = bool(res["max_rel_diff_methods"] <= TOL_METHODS
                            and res["max_rel_diff_tree_vs_lagrangian"] <= TOL_LAGRANGIAN
                            and res["max_rel_diff_exudyn_vs_lagrangian"] <= TOL_LAGRANGIAN)
        out["branches"][name] = res
        print(f"{name}: {res['tree']['points']} points; per point tree "
              f"{1e3 * res['tree']['cpu_per_point_s']:.1f} ms, exudyn "
              f"{1e3 * res['exudyn']['cpu_per_point_s']:.1f} ms CPU: "
              f"{res['speedup_per_point_cpu']:.2f}x (wall {res['speedup_per_point_wall']:.2f}x); "
              f"special points {sp_t}; methods differ by {res['max_rel_diff_methods']:.1e}, "
              f"from the Lagrangian model by {res['max_rel_diff_tree_vs_lagrangian']:.1e}: "
              f"{'agree' if res['agree'] else 'DO NOT AGREE'}")
    return out


def main() -> None:
    if "--continuation-only" not in sys.argv[1:]:
        simulation_and_linear()
    path = write_results("multibody_continuation", continuation_methods())
    print(f"wrote {path}")


def simulation_and_linear() -> None:
    """The Fig. 7 run, one linearisation and the Hopf search (see module)."""
    p = Parameters(mu=0.0)
    system = MLGSystem(p)
    model = GearModel(p)
    res: dict = {"operating_point": {"mu": 0.0, "V": V, "Fz": FZ, "t_end": T_END,
                                     "init": {"psi": 1.0}}}

    t_red = best_of(lambda: reduced_simulate(system, V, FZ, T_END), repeat=7)
    red = reduced_simulate(system, V, FZ, T_END)
    runs = {}
    for label, step in (("default", DEFAULT_STEP), ("1ms", 1e-3)):
        t = best_of(lambda step=step: simulate(model, V, FZ, T_END, step=step), repeat=3)
        mb = simulate(model, V, FZ, T_END, step=step)
        # the reduced model sampled at the multibody output times (no interpolation error)
        rate = 1.0 / float(mb.t[1] - mb.t[0])
        psi_red = reduced_simulate(system, V, FZ, T_END, sample_rate=rate).x[:, 0]
        n = min(psi_red.size, mb.t.size)
        err = float(np.max(np.abs(mb.x[:n, 0] - psi_red[:n])) / np.max(np.abs(red.x[:, 0])))
        ss, ss_red = mb.window(T_END - 2.0), red.window(T_END - 2.0)
        runs[label] = {
            "wall_s": t, "ratio_to_reduced": t / t_red, "steps": mb.stats.n_steps,
            "step_s": float(mb.t[1] - mb.t[0]),
            "tyre_evaluations": mb.stats.n_fev,
            "us_per_step": 1e6 * t / mb.stats.n_steps,
            "psi_max_error_rel": err,
            "psi_amplitude_deg": ss.psi_amplitude_deg,
            "psi_amplitude_deg_reduced": ss_red.psi_amplitude_deg,
            "psi_freq_hz": ss.dominant_freq_hz["psi"],
            "psi_freq_hz_reduced": ss_red.dominant_freq_hz["psi"]}
        print(f"Fig. 7 10 s, multibody {label}: {t:.3f} s ({t / t_red:.1f} x reduced), "
              f"{mb.stats.n_steps} steps, psi error {err:.2e}")
    res["fig7_run"] = {"reduced_s": t_red, "reduced_nfev": red.stats.n_fev,
                       "multibody": runs}
    print(f"Fig. 7 10 s, reduced: {t_red:.4f} s")

    t_lin_mb = best_of(lambda: linear_analysis(model, V, FZ), repeat=5, number=10)
    t_lin_red = best_of(lambda: reduced_linear(system, V, FZ), repeat=5, number=10)
    res["linearisation"] = {"multibody_s": t_lin_mb, "reduced_s": t_lin_red,
                            "ratio": t_lin_mb / t_lin_red}
    print(f"linearisation: multibody {1e3 * t_lin_mb:.2f} ms, reduced {1e3 * t_lin_red:.2f} ms")

    problem = MultibodyProblem(p, Fz=FZ)

    def mb_hopf():
        return reduced_hopf_points(p, FZ, problem=problem)

    def red_hopf():
        return reduced_hopf_points(p, FZ)

    t_h_mb = best_of(mb_hopf, repeat=2)
    t_h_red = best_of(red_hopf, repeat=2)
    hp, hr = mb_hopf().hopf, red_hopf().hopf
    res["hopf_search"] = {"multibody_s": t_h_mb, "reduced_s": t_h_red,
                          "ratio": t_h_mb / t_h_red,
                          "multibody_v": [h.param for h in hp],
                          "reduced_v": [h.param for h in hr]}
    print(f"Hopf search: multibody {t_h_mb:.2f} s, reduced {t_h_red:.2f} s; "
          f"V = {[round(h.param, 4) for h in hp]} vs {[round(h.param, 4) for h in hr]}")
    path = write_results("multibody", res)
    print(f"wrote {path}")


if __name__ == "__main__":
    run_main(main)
