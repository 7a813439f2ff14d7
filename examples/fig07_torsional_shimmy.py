"""Fig. 7 of the paper: torsional psi-shimmy at mu = 0, V = 40 m/s, Fz = 2e5 N.

Usage: python examples/fig07_torsional_shimmy.py [OUT.png]
"""

import sys

from analyses.plotting import plot_time_series, save_figure
from reduced_model import Parameters, simulate

out = sys.argv[1] if len(sys.argv) > 1 else "fig07.png"
run = simulate(Parameters(mu=0.0), V=40.0, Fz=2e5, t_end=10.0)  # starts at psi = 1 deg
ss = run.steady_state()
print(f"{ss.dominant_dof}-shimmy: psi {ss.psi_amplitude_deg:.2f} deg at "
      f"{ss.dominant_freq_hz['psi']:.2f} Hz, beta at {ss.dominant_freq_hz['beta']:.2f} Hz, "
      f"delta~ {ss.delta_tilde_amplitude_mm:.2f} mm, beta~ {ss.beta_tilde_amplitude_mm:.3f} mm")
save_figure(plot_time_series(run, t_range=(0.0, 10.0)), out)
print(f"wrote {out}")
