"""Is the second torus point of the eps = 0.025 deg freeplay branch genuine? (docs/freeplay.md,
"Sensitivity to the contact model")

At mu 0, Fz 2e5 N, d 0.5 deg, eps 0.025 deg the cycle branch in V (NTST 160, as
examples/freeplay_eps_sweep.py) reports a TR at the lower fold of cycles (1.5316 m/s). This
script continues the branch through that fold from one of its orbits about 0.05 m/s above it
on three meshes (NTST 160, 240, 320; steps at most 0.002) and prints, at each fold and torus
point, V, the torus angle, the trivial multiplier's error (the engine's accuracy check) and
the three multipliers nearest the unit circle, and the number of unstable multipliers of
the orbits around the fold.

Usage: python examples/freeplay_tr_check.py   (about 2 min)
"""

import numpy as np

from analyses.freeplay_study import freeplay_branch
from continuation import ContinuationSettings, OrbitGuess, continuation
from reduced_model import Parameters

np.set_printoptions(precision=6, linewidth=150)
keep: list = []
b = freeplay_branch(Parameters(mu=0.0), 0.5, Fz=2e5, v_min=1.4, v_max=3.2, v_start=3.0,
                    smoothing=0.05, ntst=160, keep_branches=keep)
print("branch (NTST 160, V in [1.4, 3.2] m/s):",
      ", ".join(f"{s.type} {s.param:.6f}" for s in b.special))
down = next(h for h in keep if any(s.type == "LPC" for s in h.special_points))
lpc = next(s for s in down.special_points if s.type == "LPC")
k = max(int(lpc.index) - 12, 0)
print(f"start: orbit {k} at V = {down.param[k]:.6f} m/s (the lower fold at {lpc.param:.7f})")
prob = down.problem
t, X = down.orbit(k, 800)
T = float(down.period[k])
for ntst in (160, 240, 320):
    g = OrbitGuess(prob, T, t / T, X, prob.with_values(V=float(down.param[k]), Fz=2e5), "V")
    st = ContinuationSettings(ntst=ntst, p_min=1.50, p_max=1.60, max_steps=400, ds=0.0005,
                              ds_max=0.002)
    br = continuation(g, settings=st, direction=-1)
    print(f"NTST {ntst}: {br.param.size} orbits, V in [{br.param.min():.5f}, "
          f"{br.param.max():.5f}], {br.status}; largest trivial error "
          f"{np.nanmax(br.trivial_error):.1e}")
    for s in br.special_points:
        if s.type not in ("TR", "LPC"):
            continue
        i = int(s.index)
        mu = s.multipliers[np.argsort(np.abs(np.abs(s.multipliers) - 1.0))][:3]
        ang = getattr(s, "torus_angle", float("nan"))
        print(f"  {s.type:3s} V = {s.param:.7f} m/s  torus angle {ang:.4e} rad  trivial error "
              f"{br.trivial_error[i]:.1e}  multipliers {mu}")
        lo, hi = max(i - 3, 0), min(i + 4, br.param.size)
        print("      V:", " ".join(f"{v:.7f}" for v in br.param[lo:hi]))
        print("      unstable multipliers:", list(br.n_unstable[lo:hi]))
