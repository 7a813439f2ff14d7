"""Sensitivity of the freeplay cycles to the contact model (docs/freeplay.md, issue 26): psi
amplitude against V at mu 0, Fz 2e5 N, freeplay d = 0.5 deg for several smoothings eps, the
exact deadzone (eps = 0, event-located simulations) and the gear without freeplay.

Usage: python examples/freeplay_eps_sweep.py [OUT.png] [--eps 0.1 0.05 0.025]

Each smoothing's cycle branch in V over [1, 8] m/s is continued from a simulated cycle at
V 3 m/s (analyses.freeplay_study.freeplay_branch; NTST 100, 160 for eps < 0.05 deg: the
orbit's corners sharpen as eps shrinks); the exact deadzone has no continuation, its cycles
are simulations from psi 10 deg (20 s, measured over 1 s); the linear gear's branch starts
at its first Hopf point (4.4775 m/s). Writes OUT.png (default docs/freeplay_eps_sweep.png)
and prints the special points of each branch.
"""

import argparse
from pathlib import Path

import numpy as np

from continuation import ContinuationSettings, continuation
from reduced_model import Parameters
from analyses.bifurcation import hopf_points
from reduced_model.freeplay_cycles import simulated_cycle
from analyses.freeplay_study import freeplay_branch
from analyses.plotting import save_figure

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("out", nargs="?", default=str(Path(__file__).resolve().parents[1] / "docs"
                                              / "freeplay_eps_sweep.png"))
ap.add_argument("--eps", type=float, nargs="+", default=[0.1, 0.05, 0.025])
args = ap.parse_args()

D, FZ, V_MIN, V_MAX = 0.5, 2e5, 1.0, 8.0
P0 = Parameters(mu=0.0)
branches = {}
for eps in args.eps:
    b = freeplay_branch(P0, D, Fz=FZ, v_min=V_MIN, v_max=V_MAX, v_start=3.0,
                        smoothing=eps / D, ntst=100 if eps >= 0.05 else 160)
    branches[eps] = b
    sp = ", ".join(f"{s.type} {s.param:.4f}" for s in b.special)
    print(f"eps {eps:g} deg: {b.V.size} orbits, {b.status}; {sp}")

dead = []
for V in (2.0, 3.0, 4.0, 5.0, 6.0, 8.0):
    m, _ = simulated_cycle(P0.replace(freeplay_psi=D), V, FZ, t_settle=20.0, t_measure=1.0,
                           init={"psi": 10.0}, rtol=1e-10, atol=1e-12)
    dead.append((V, m.amplitude))
    print(f"exact deadzone, V {V:g} m/s: psi {m.amplitude:.5f} deg (drift {m.drift:.1e})")

h = hopf_points(P0, FZ, V_MIN, V_MAX, labels=False).hopf[0]
lin = continuation(h, settings=ContinuationSettings(p_min=V_MIN, p_max=V_MAX, ntst=60))
print(f"no freeplay: Hopf point {h.param:.4f} m/s, branch to V {lin.param[-1]:.3f} m/s")

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, (ax, axz) = plt.subplots(1, 2, figsize=(11, 4.3), gridspec_kw={"width_ratios": [3, 2]})
for a, zoom in ((ax, False), (axz, True)):
    for k, (eps, b) in enumerate(branches.items()):
        col = f"C{k}"
        for mask, ls in ((b.stable, "-"), (~b.stable, ":")):
            a.plot(b.V, np.where(mask, b.amplitude, np.nan), ls, color=col, lw=1.2,
                   label=f"eps = {eps:g} deg" if ls == "-" else None)
        for s in b.special:
            if s.type in ("LPC", "TR"):
                a.plot(s.param, s.amplitude, "o" if s.type == "LPC" else "s", color=col, ms=4)
    a.plot(*zip(*dead), "kx", ms=7, label="eps = 0 (simulation)")
    st = lin.stable
    a.plot(lin.param, np.where(st, lin.observable("psi"), np.nan), "-", color="0.45",
           lw=1.0, label="no freeplay")
    a.plot(lin.param, np.where(~st, lin.observable("psi"), np.nan), ":", color="0.45",
           lw=1.0)
    a.axvline(h.param, color="k", lw=0.6, ls="--")
    a.set_xlabel("V [m/s]")
    a.grid(alpha=0.3)
    if zoom:
        a.set_xlim(1.1, 1.8)
        a.set_ylim(0.0, 0.8)
        a.set_title("low speed: moves with eps (H, LPC, TR)", fontsize=9)
    else:
        a.set_ylabel("psi amplitude [deg]")
        a.set_title(f"d = {D:g} deg, mu 0, Fz {FZ:g} N: psi amplitude of the cycles "
                    "(solid stable, dotted unstable)", fontsize=9)
        a.legend(fontsize=8, loc="upper left")
fig.tight_layout()
save_figure(fig, args.out)
print(f"wrote {args.out}")
