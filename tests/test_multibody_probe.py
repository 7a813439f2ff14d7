"""The isola search's runs of the multibody gear on the compiled kinematic tree
(multibody/probe.py) against the same runs through Exudyn.

Tolerance: both are RK44 with the same steps and samples; Exudyn integrates the 11 full states,
the tree the 7 reduced ones on the invariant set of the wheel spin, so the two differ by the
integration error only. Measured at mu = 24 deg, Fz = 5e5 N: ~1e-8 of each state's range over
2 s (psi + 10 deg at 200 m/s, delta + 3 deg at 30 m/s), ~4e-7 over 15 s (phase drift).
Asserted: 1e-6 over 1 s.
"""

from __future__ import annotations

import numpy as np
import pytest

from continuation.errors import ParameterError
from gear.parameters import Parameters
from multibody.backend import MultibodyModel
from multibody.probe import probe_tree


@pytest.mark.parametrize("V, init, gyroscopic", [(200.0, {"psi": 10.0}, False),
                                                 (30.0, {"delta": 3.0}, True)])
def test_tree_probe_is_the_exudyn_run(V: float, init: dict, gyroscopic: bool) -> None:
    """Same sample times and, to 1e-6 of each state's range, the same states as Exudyn's RK44
    run, also from an absolute state x0 (the continuation of an unsettled probe)."""
    p = Parameters(mu=24.0)
    tree = MultibodyModel(gyroscopic=gyroscopic)
    exu = MultibodyModel(gyroscopic=gyroscopic, probe_integrator="exudyn")
    rt = tree.probe(p, V, 5e5, 1.0, init=init)
    re = exu.probe(p, V, 5e5, 1.0, init=init)
    assert rt.stats.method.startswith("tree RK44") and re.stats.method.startswith("exudyn")
    assert rt.model == re.model and rt.t.shape == re.t.shape == (1001,)
    assert np.max(np.abs(rt.t - re.t)) < 1e-12
    scale = np.max(np.abs(re.x - re.x[0]), axis=0)
    assert np.all(scale > 0)
    assert np.all(np.max(np.abs(rt.x - re.x), axis=0) <= 1e-6 * scale)
    x0 = re.x[-1]
    rt2, re2 = tree.probe(p, V, 5e5, 0.5, x0=x0), exu.probe(p, V, 5e5, 0.5, x0=x0)
    assert np.allclose(rt2.x[0], x0, rtol=0, atol=0)
    assert np.all(np.max(np.abs(rt2.x - re2.x), axis=0) <= 1e-6 * scale)


def test_tree_probe_falls_back_where_the_tree_differs() -> None:
    """A compiled tree that no longer matches the Exudyn system (torsion stiffness changed by
    1 %) is caught on the run: None with a warning (the caller simulates through Exudyn); a
    bad integrator name is refused naming the option."""
    tree = MultibodyModel()
    prob = tree.problem(Parameters(mu=24.0))
    q = prob.with_values(V=30.0, Fz=5e5)
    assert probe_tree(prob, q, 0.2) is not None
    prob._tree_at(q)._P[2] *= 1.01          # cached with the parameters: not reset
    with pytest.warns(RuntimeWarning, match="Exudyn"):
        assert probe_tree(prob, q, 0.2) is None
    with pytest.raises(ParameterError, match="probe_integrator"):
        MultibodyModel(probe_integrator="scipy")
    with pytest.raises(ParameterError, match="duration"):
        probe_tree(prob, q, 0.0)
