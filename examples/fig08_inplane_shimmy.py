"""Fig. 8 of the paper: in-plane delta-shimmy at mu = 0, V = 100 m/s, Fz = 4e5 N.

The point is bistable (Fig. 9b): a start with a large in-plane deflection (delta = 4.6 deg)
ends on delta-shimmy, the default start (psi = 1 deg) on psi-shimmy.

Usage: python examples/fig08_inplane_shimmy.py [OUT.png]
"""

import sys

from analyses.plotting import plot_time_series, save_figure
from reduced_model import Parameters, simulate

out = sys.argv[1] if len(sys.argv) > 1 else "fig08.png"
run = simulate(Parameters(mu=0.0), V=100.0, Fz=4e5, t_end=10.0, init={"delta": 4.6})
ss = run.steady_state()
print(f"{ss.dominant_dof}-shimmy at {ss.dominant_freq_hz['delta']:.2f} Hz: delta~ "
      f"{ss.delta_tilde_amplitude_mm:.1f} mm, psi {ss.psi_amplitude_deg:.2f} deg")
save_figure(plot_time_series(run), out)
print(f"wrote {out}")
