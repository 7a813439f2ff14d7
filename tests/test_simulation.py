"""Time simulation: the paper's Figs. 7, 8 and 14, integrator accuracy, impulses, I/O."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reduced_model import (Impulse, MLGSystem, ParameterError, Parameters, SimulationResult,
                           simulate, straight_rolling)
from gear.timeseries import parse_impulse


@pytest.fixture(scope="module")
def fig7(sys_mu0: MLGSystem) -> SimulationResult:
    return simulate(sys_mu0, 40.0, 2e5, 12.0)


def test_fig7_torsional_shimmy(fig7: SimulationResult) -> None:
    ss = fig7.steady_state()
    assert ss.dominant_dof == "psi" and ss.settled
    # "a relatively large amplitude of nearly 10 deg" read off Fig. 7: 15 % is honest
    assert ss.psi_amplitude_deg == pytest.approx(10.0, rel=0.15)
    # "psi and delta locked into ~10.6 Hz, beta at twice this value": +-0.1 Hz (the quoted digit)
    assert ss.dominant_freq_hz["psi"] == pytest.approx(10.6, abs=0.1)
    assert ss.dominant_freq_hz["delta"] == pytest.approx(ss.dominant_freq_hz["psi"], rel=1e-4)
    assert ss.dominant_freq_hz["lambda"] == pytest.approx(ss.dominant_freq_hz["psi"], rel=1e-4)
    assert ss.dominant_freq_hz["beta"] == pytest.approx(2 * ss.dominant_freq_hz["psi"], rel=1e-3)
    # delta~ and beta~ "in the submillimetre range"
    assert ss.delta_tilde_amplitude_mm < 1.0 and ss.beta_tilde_amplitude_mm < 1.0


def test_fig8_inplane_shimmy_and_bistability(sys_mu0: MLGSystem) -> None:
    # bistable point: a large delta start ends on delta-shimmy, the default psi start on psi
    r = simulate(sys_mu0, 100.0, 4e5, 10.0, init={"delta": 4.6})
    ss = r.steady_state()
    assert ss.dominant_dof == "delta" and ss.settled
    assert ss.dominant_freq_hz["delta"] == pytest.approx(15.5, rel=0.02)  # "about 15.5 Hz"
    # "lambda oscillates with the frequency of delta, a phase shift of pi/2"
    m = r.t >= ss.t_start
    d = r.delta_tilde_mm[m] - r.delta_tilde_mm[m].mean()
    lam = r.lambda_mm[m] - r.lambda_mm[m].mean()
    cosphase = (d @ lam) / math.sqrt((d @ d) * (lam @ lam))
    assert abs(cosphase) < 0.35  # |phase| within about 70-110 deg
    r2 = simulate(sys_mu0, 100.0, 4e5, 10.0)
    assert r2.steady_state().dominant_dof == "psi"


def test_fig14_switching(sys_mu24: MLGSystem) -> None:
    imps = [Impulse("delta", 20.0, 1e4), Impulse("beta", 40.0, 4e3)]
    r = simulate(sys_mu24, 30.0, 5e5, 60.0, impulses=imps, init={"psi": 10.0})
    kinds = [r.window(a, a + 5.0).dominant_dof for a in (15.0, 35.0, 55.0)]
    assert kinds == ["psi", "delta", "beta"]
    f = [r.window(a, a + 5.0).dominant_freq_hz["psi"] for a in (15.0, 35.0, 55.0)]
    # each near its DoF's coupled frequency: psi < beta < delta (uncoupled 9.81 < 13.63 < 16.05)
    assert f[0] < f[2] < f[1]


def test_tolerance_convergence(sys_mu0: MLGSystem) -> None:
    # the state after 3 s of growing shimmy does not move when the tolerances tighten 100-fold
    a = simulate(sys_mu0, 40.0, 2e5, 3.0, rtol=1e-8, atol=1e-10)
    b = simulate(sys_mu0, 40.0, 2e5, 3.0, rtol=1e-10, atol=1e-12)
    scale = np.max(np.abs(b.x), axis=0)
    assert np.max(np.abs(a.x - b.x) / scale) < 1e-5
    # and agrees with scipy's DOP853 on the same compiled right-hand side
    c = simulate(sys_mu0, 40.0, 2e5, 3.0, rtol=1e-10, atol=1e-12, method="DOP853")
    assert np.max(np.abs(c.x - b.x) / scale) < 1e-6


def test_dense_output_fourth_order(sys_mu0: MLGSystem) -> None:
    # samples between steps come from the 4th-order continuous extension; at 5 kHz sampling
    # they must agree with a 1000x tighter run to the integration tolerance
    a = simulate(sys_mu0, 40.0, 2e5, 1.0, sample_rate=5000.0, rtol=1e-9, atol=1e-11)
    b = simulate(sys_mu0, 40.0, 2e5, 1.0, sample_rate=5000.0, rtol=1e-12, atol=1e-14)
    scale = np.max(np.abs(b.x), axis=0)
    assert np.max(np.abs(a.x - b.x) / scale) < 1e-6


def test_mirror_symmetric_trajectories(sys_mu0: MLGSystem) -> None:
    S = np.diag([-1.0, -1.0, 1.0, -1.0, -1.0, 1.0, -1.0])
    x0 = straight_rolling(sys_mu0, 40.0, 2e5).x + np.array([0.02, 0.003, 0.001, 0.5, 0, 0, 0.01])
    a = simulate(sys_mu0, 40.0, 2e5, 2.0, x0=x0, init={})
    b = simulate(sys_mu0, 40.0, 2e5, 2.0, x0=S @ x0, init={})
    scale = np.max(np.abs(a.x), axis=0)
    assert np.max(np.abs(b.x - a.x @ S) / scale) < 1e-7


def test_impulse_window_exact_oscillator() -> None:
    # Fz = 0, no rake, mu = 0, c_beta = 0: beta is an exact undamped oscillator
    # I beta'' + k beta = M on [t0, t0 + T]; afterwards beta = M/k (cos w(t - t0 - T) - cos w(t - t0))
    p = Parameters(phi0=0.0, c_beta=0.0)
    J, t0, T = 4e3, 0.1, 0.05
    r = simulate(p, 30.0, 0.0, 0.6, x0=np.zeros(7), init={},
                 impulses=[Impulse("beta", t0, J, T)], rtol=1e-11, atol=1e-14)
    w = math.sqrt(p.k_beta / p.I_beta)
    M = J / T
    t = r.t
    during = (t >= t0) & (t <= t0 + T)
    after = t > t0 + T
    exact = np.zeros_like(t)
    exact[during] = M / p.k_beta * (1 - np.cos(w * (t[during] - t0)))
    exact[after] = M / p.k_beta * (np.cos(w * (t[after] - t0 - T)) - np.cos(w * (t[after] - t0)))
    np.testing.assert_allclose(r.x[:, 2], exact, atol=1e-9 * M / p.k_beta)
    assert np.max(np.abs(r.x[:, [0, 1, 6]])) < 1e-12


def test_parse_impulse_and_errors() -> None:
    imp = parse_impulse("delta:20:10")
    assert (imp.dof, imp.t, imp.magnitude, imp.duration) == ("delta", 20.0, 1e4, 0.05)
    assert imp.moment == pytest.approx(2e5)
    with pytest.raises(ParameterError, match="DOF:T:KNMS"):
        parse_impulse("delta:20")
    with pytest.raises(ParameterError, match="one of psi, delta, beta"):
        parse_impulse("gamma:1:2")
    with pytest.raises(ParameterError, match="t_end"):
        simulate(Parameters(), 40.0, 2e5, -1.0)
    with pytest.raises(ParameterError, match="initial offset"):
        simulate(Parameters(), 40.0, 2e5, 1.0, init={"theta": 1.0})


def test_result_roundtrip(tmp_path, fig7: SimulationResult) -> None:
    fig7.save(tmp_path / "run.npz")
    back = SimulationResult.load(tmp_path / "run.npz")
    np.testing.assert_array_equal(back.x, fig7.x)
    np.testing.assert_array_equal(back.t, fig7.t)
    assert back.params == fig7.params and back.stats == fig7.stats
    assert back.steady_state() == fig7.steady_state()
    assert not list(tmp_path.glob(".*tmp"))  # atomic write leaves no temporary file
