"""Write tests/data/curve_points.npz: critical orbits of the gear at which the structured
solvers of fold and torus curves (continuation/_babd_curves.py) are checked
against sparse LU (tests/test_performance_numerics.py).

* mu = 0, Fz = 4e5 N (Fig. 9b): the torus points near V = 20.05 (delta branch) and 205.69 (psi
  branch);
* mu = 24 deg, Fz = 5e5 N (Fig. 13): the two folds of the psi-shimmy isola near V = 8.57 and
  44.22.

Each is stored as (mu, Fz, V, period, torus angle, mesh, profile); NTST = 40, NCOL = 4 as the
branches were computed. Usage: python benchmarks/make_curve_points.py (about 20 s).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from _common import run_main, save_reference

from analyses.bifurcation import bifurcation_diagram
from reduced_model import Parameters

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "curve_points.npz"
WANT = [("TR", 0.0, 4e5, 20.05, False), ("TR", 0.0, 4e5, 205.69, False),
        ("LPC", 24.0, 5e5, 8.57, True), ("LPC", 24.0, 5e5, 44.22, True)]


def main() -> None:
    diags = {}
    rec = {}
    for i, (kind, mu, fz, v, isolas) in enumerate(WANT):
        key = (mu, fz)
        if key not in diags:
            diags[key] = bifurcation_diagram(Parameters(mu=mu), fz, isolas=isolas)
        pts = [s for br in diags[key].branches for s in br.special_points if s.type == kind]
        s = min(pts, key=lambda s: abs(s.param - v))
        if abs(s.param - v) > 0.05:
            raise SystemExit(f"no {kind} point near V = {v} at mu = {mu}, Fz = {fz}")
        theta = float(getattr(s, "torus_angle", np.nan)) if kind == "TR" else np.nan
        rec[f"p{i}_meta"] = np.array([mu, fz, s.param, s.period, theta])
        rec[f"p{i}_kind"] = np.array(kind)
        rec[f"p{i}_mesh"] = np.asarray(s.mesh, float)
        rec[f"p{i}_profile"] = np.asarray(s.profile, float)
        print(f"{kind} at mu = {mu}, Fz = {fz:g}: V = {s.param:.6f}, T = {s.period:.6f}, "
              f"theta = {theta:.4f}")
    buf = io.BytesIO()
    np.savez_compressed(buf, n=np.array(len(WANT)), **rec)
    save_reference(OUT, buf.getvalue())
    print("wrote", OUT)


if __name__ == "__main__":
    run_main(main)
