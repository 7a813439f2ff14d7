"""Write the saved-file fixtures of tests/test_serial.py: small results saved by the code of
the commit that added them (before the one serializer), so that a later change of the saving
code is tested against files that code wrote.

It ran on the code of commit 2dbc9d4 (before the serializer and the renames of issue 23: it
names fields by their old names, ``shimmy_type``, ``dof``, ``kind``), from the repository root:
``python tests/data/saved/make_fixtures.py`` (about 1-2 min). It does not run on later code and
is not to be rerun: the point is that these files stay as the old code wrote them.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from analyses.bifurcation import bifurcation_diagram
from analyses.diagram2d import Diagram2D
from analyses.discovery import UnresolvedProbe
from analyses.operations import analyze_path, takeoff_path
from continuation import ContinuationSettings, continuation
from continuation.settings import Window
from reduced_model import Parameters, linear_analysis, simulate, straight_rolling
from reduced_model.problem import MLGProblem

HERE = Path(__file__).parent


def main() -> None:
    p = Parameters(mu=7.0)
    p.save(HERE / "parameters.json")
    straight_rolling(Parameters(), 40.0, 4e5).save(HERE / "equilibrium.json")
    linear_analysis(Parameters(), 40.0, 4e5).save(HERE / "linear.json")
    r = simulate(Parameters(), 40.0, 4e5, 0.2, init={"psi": 1.0})
    r.save(HERE / "simulation.npz")

    gear = MLGProblem(Parameters(mu=0.0))
    eq = continuation(gear, np.zeros(7), gear.with_values(V=0.05, Fz=2e5), "V",
                      settings=ContinuationSettings(p_min=0.05, p_max=20.0))
    eq.save(HERE / "equilibrium_branch.npz")

    d = bifurcation_diagram(Parameters(mu=0.0), 4e5, v_max=80.0, ntst=10, isolas=False)
    probe = UnresolvedProbe(value=12.5, start="psi=10", shimmy_type="psi", amplitude=3.25,
                            unit="deg", period=0.0625, settled=True, t_simulated=40.0,
                            why="a fixture")
    d = dataclasses.replace(d, unresolved=(probe,))
    d.save(HERE / "diagram.npz")

    path = takeoff_path(3e5, 75.0, n_nodes=41)
    path.save(HERE / "path.npz")
    analyze_path(Parameters(), path, isolas=False, ntst=10).save(HERE / "risk.npz")

    Diagram2D(params=Parameters(), window=Window(0.05, 350.0, 0.0, 1e6), hopf_curves=(),
              lpc_curves=(), tr_curves=(), codim2=(), slices=(), boundary=(),
              settings={"ntst": 20}).save(HERE / "panel.npz")




def comparison_fixtures() -> None:
    """The comparison's JSON records (no computation): a slice outcome whose special points
    and branch traces name the shimmy type ``dof`` (its name then), and a result of metrics."""
    from comparison.diagrams import BranchTrace, DiagramResults, SliceOutcome, SpecialRecord
    from comparison.metrics import ComparisonResult, Metric

    trace = BranchTrace(V=np.array([10.0, 20.0, 30.0]), psi_max=np.array([0.5, 1.5, 2.0]),
                        stable=np.array([True, True, False]), dof=("psi", "psi", "delta"),
                        origin="the Hopf point at V = 5")
    so = SliceOutcome(model="reduced", slice="mu=0, Fz=400 kN", hopf=(5.0, 61.0),
                      special=(SpecialRecord(type="TR", V=25.0, dof="psi", period=0.07,
                                             delta_max=1e-3, branch=0),),
                      stable=((5.0, 25.0, "psi"),), branches=(trace,), status="completed",
                      message="", seconds=1.5, rolling=None)
    so.save(HERE / "slice.json")
    DiagramResults(slices=(so,), curves=()).save(HERE / "diagram_results.json")
    m = Metric(name="hopf/mu=0/V1", label="first Hopf point", group="hopf", kind="model-form",
               model="multibody", reference=5.0, value=5.0001, unit="m/s", difference=2e-5,
               tolerance=1e-3, passed=True)
    ComparisonResult(metrics=(m,), settings={"ntst": 20}, timings={"hopf": 1.0}).save(
        HERE / "comparison.json")



def engine_fixtures() -> None:
    """An LPC curve of the engine's Bautin normal form (its curve type then named ``kind``)."""
    import math

    from continuation import FunctionProblem

    def bautin(x, p):
        mu, beta = p
        r2 = x[0] ** 2 + x[1] ** 2
        g = mu + beta * r2 - r2 ** 2
        return np.array([g * x[0] - x[1], x[0] + g * x[1]])

    prob = FunctionProblem(bautin, 2, ("mu", "beta"), [-0.5, 1.0])
    eq = continuation(prob, np.zeros(2), prob.p0, "mu",
                      settings=ContinuationSettings(ds=0.1, p_min=-0.5, p_max=0.5))
    cyc = continuation(eq.point("H", 1), settings=ContinuationSettings(
        ntst=10, ds_max=0.05, p_min=-1, p_max=1))
    curve = continuation(cyc.point("LPC", 1), ("mu", "beta"), settings=ContinuationSettings(
        window=Window(-1.0, 0.1, 0.9, 1.3), ntst=8, ds_max=0.1))
    assert curve.kind == "LPC" and math.isfinite(curve.a[-1])
    curve.save(HERE / "lpc_curve.npz")


if __name__ == "__main__":
    main()
    comparison_fixtures()
    engine_fixtures()
