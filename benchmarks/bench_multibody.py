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

Usage: python benchmarks/bench_multibody.py
Writes benchmarks/results/multibody.json.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import best_of, run_main, write_results  # noqa: E402

from multibody import GearModel, MultibodyProblem, linear_analysis, simulate  # noqa: E402
from multibody import hopf_points as multibody_hopf_points  # noqa: E402
from multibody.simulate import DEFAULT_STEP  # noqa: E402
from reduced_model import MLGSystem, Parameters  # noqa: E402
from reduced_model import linear_analysis as reduced_linear  # noqa: E402
from reduced_model import simulate as reduced_simulate  # noqa: E402
from reduced_model.bifurcation import hopf_points as reduced_hopf_points  # noqa: E402

V, FZ, T_END = 40.0, 2e5, 10.0


def main() -> None:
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
        return multibody_hopf_points(problem, FZ)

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
