"""Fig. 14 of the paper: switching between psi-, delta- and beta-shimmy by impulses.

mu = 24 deg, V = 30 m/s, Fz = 5e5 N (the tristable region). 10 kN m s on delta at t = 20 s and
4 kN m s on beta at t = 40 s, each over 0.05 s. The paper does not state the initial condition;
a start at psi = 10 deg lies in the basin of psi-shimmy (psi = 1 deg ends on beta-shimmy).

Usage: python examples/fig14_tristability.py [OUT.png]
"""

import sys

from analyses.plotting import plot_time_series, save_figure
from reduced_model import Impulse, Parameters, simulate

out = sys.argv[1] if len(sys.argv) > 1 else "fig14.png"
impulses = [Impulse("delta", t=20.0, magnitude=10e3), Impulse("beta", t=40.0, magnitude=4e3)]
run = simulate(Parameters(mu=24.0), V=30.0, Fz=5e5, t_end=60.0, init={"psi": 10.0},
               impulses=impulses, progress=True)
windows = [(15.0, 20.0), (35.0, 40.0), (55.0, 60.0)]
for a, b in windows:
    w = run.window(a, b)
    print(f"t in [{a:g}, {b:g}] s: {w.dominant_dof}-shimmy at {w.dominant_freq_hz['psi']:.2f} Hz")
save_figure(plot_time_series(run, windows=windows, spectrum_window=(55.0, 60.0)), out)
print(f"wrote {out}")
