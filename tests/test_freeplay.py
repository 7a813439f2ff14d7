"""Freeplay of the torsion link (issue 26, docs/freeplay.md): the law s(x), zero freeplay bit
for bit the paper's kernels, the freeplay kernels against the plain transcription and finite
differences, the exact deadzone by located events, the limit cycle of simulation against
continuation, the scaling and eps -> 0 limits, and the multibody model."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from continuation import ContinuationSettings
from reduced_model import MLGSystem, ParameterError, Parameters
from gear.freeplay import deadzone_scalar
from reduced_model._freeplay_kernels import rhs_jac_linear, rhs_linear
from reduced_model.equations import rhs_jac_kernel, rhs_kernel
from gear.freeplay import deadzone, deadzone_derivative, deadzone_energy
from reduced_model.freeplay_cycles import (cycle_from_simulation, orbit_measures,
                                           simulated_cycle)
from reduced_model.problem import MLGProblem
from reduced_model.reference import reference_rhs

RNG = np.random.default_rng(26)
SCALE = np.array([0.02, 0.02, 0.01, 5.0, 2.0, 1.0, 0.05])   # psi ~ 1 deg: across the edges
OPTIONS = [dict(), dict(psi_s="torsion"), dict(equations="lagrangian"), dict(mu=24.0),
           dict(mu=40.0, rho=10.0, phi0=6.0, equations="lagrangian")]
D = math.radians(0.5)


# ------------------------------------------------------------------ the law
def _formula(x, d, eps):
    """s(x) exactly as the issue writes it (cancellation for eps << |x - d|)."""
    return (((x - d) + np.sqrt((x - d) ** 2 + eps ** 2)) / 2
            - ((-x - d) + np.sqrt((-x - d) ** 2 + eps ** 2)) / 2)


def test_deadzone_law() -> None:
    x = np.linspace(-5 * D, 5 * D, 2001)
    # eps = 0: zero inside |x| <= d, x - d sign(x) outside, odd
    s0 = deadzone(x, D, 0.0)
    assert np.all(s0[np.abs(x) <= D] == 0.0)
    out = np.abs(x) > D
    np.testing.assert_allclose(s0[out], x[out] - D * np.sign(x[out]), rtol=0, atol=1e-16)
    for eps in (0.1 * D, 0.01 * D, 0.0):
        s = deadzone(x, D, eps)
        np.testing.assert_array_equal(deadzone(-x, D, eps), -s)          # odd, exactly
        # the cancellation-free form equals the formula where that has no cancellation
        np.testing.assert_allclose(s, _formula(x, D, eps), rtol=0, atol=1e-15)
        # within eps / 2 of the exact deadzone, and -> x - d sign(x) far outside
        assert np.max(np.abs(s - s0)) <= eps / 2 + 1e-18
        far = np.abs(x) > 4 * D
        assert np.max(np.abs(s[far] - s0[far])) <= eps ** 2 / (4 * 3 * D) + 1e-18
    # eps > 0: smooth - the derivative is continuous and equals the difference quotient
    eps = 0.1 * D
    ds = deadzone_derivative(x, D, eps)
    h = 1e-7 * D
    np.testing.assert_allclose(ds, (deadzone(x + h, D, eps) - deadzone(x - h, D, eps)) / (2 * h),
                               atol=1e-6)
    assert np.max(np.abs(np.diff(ds))) < 0.05      # no jump (eps = 0 jumps by 1 at |x| = d)
    assert np.all((ds > 0) & (ds < 1))
    # the compiled scalar law is the same numbers
    for xi in (-3 * D, -D, -0.3 * D, 0.0, 0.7 * D, D, 2 * D):
        s_c, ds_c = deadzone_scalar(xi, D, eps)
        assert s_c == pytest.approx(float(deadzone(xi, D, eps)), abs=1e-17)
        assert ds_c == pytest.approx(float(deadzone_derivative(xi, D, eps)), abs=1e-15)
    # the energy's derivative is s
    e = deadzone_energy(x, D, eps)
    np.testing.assert_allclose((deadzone_energy(x + h, D, eps) - deadzone_energy(x - h, D, eps))
                               / (2 * h), deadzone(x, D, eps), atol=1e-9)
    assert e.min() >= 0.0


def test_parameters_validation() -> None:
    p = Parameters()
    assert (p.freeplay_psi, p.freeplay_smoothing, p.has_freeplay) == (0.0, 0.0, False)
    for bad in (-0.1, math.nan, math.inf, "1"):
        with pytest.raises(ParameterError, match="freeplay_psi"):
            Parameters(freeplay_psi=bad)
        with pytest.raises(ParameterError, match="freeplay_smoothing"):
            Parameters(freeplay_smoothing=bad)
    assert Parameters.allowed_range("freeplay_psi") == "[0, inf) deg"
    q = Parameters(freeplay_psi=0.5, freeplay_smoothing=0.05)
    assert q.freeplay_psi_rad == pytest.approx(D) and q.has_freeplay
    assert Parameters.from_dict(q.to_dict()) == q


# ------------------------------------------------------------------ zero freeplay: bit for bit
@pytest.mark.parametrize("opts", OPTIONS)
def test_zero_freeplay_is_the_generated_kernels_bit_for_bit(opts) -> None:
    """d = eps = 0: rhs_kernel and rhs_jac_kernel (used by every caller) are the generated
    kernels' arithmetic to the last bit, at random states."""
    s = MLGSystem(Parameters(**opts))
    k = s.k(30.0, 3e5)
    for _ in range(50):
        x = RNG.normal(size=7) * SCALE * 10
        a, b = np.empty(7), np.empty(7)
        rhs_kernel(x, k, a)
        rhs_linear(x, k, b)
        assert a.tobytes() == b.tobytes()
        outs = [(np.empty(7), np.empty((7, 7)), np.empty((7, 2))) for _ in range(2)]
        rhs_jac_kernel(x, k, *outs[0])
        rhs_jac_linear(x, k, *outs[1])
        for u, v in zip(*outs):
            assert u.tobytes() == v.tobytes()


# ------------------------------------------------------------------ the freeplay kernels
@pytest.mark.parametrize("opts", OPTIONS)
@pytest.mark.parametrize("d,eps", [(0.5, 0.05), (0.5, 0.0), (0.0, 0.1), (1.0, 0.3)])
def test_freeplay_kernels_against_reference_and_differences(opts, d, eps) -> None:
    s = MLGSystem(Parameters(**opts, freeplay_psi=d, freeplay_smoothing=eps))
    for _ in range(4):
        x = RNG.normal(size=7) * SCALE
        V, Fz = float(RNG.uniform(1.0, 100.0)), float(RNG.uniform(0.0, 5e5))
        f, J, Jp = s.f_and_jacobians(x, V, Fz)
        fr = reference_rhs(0.0, x, s.geometry, V, Fz)
        np.testing.assert_allclose(f, fr, rtol=1e-12, atol=1e-12 * np.max(np.abs(fr)))
        ps = x[0] + x[2] * s.geometry.sin_p
        if eps == 0.0 and abs(abs(ps) - math.radians(d)) < 1e-5:
            continue        # too close to a kink for central differences
        cols = []
        for i in range(7):
            h = 1e-7 * SCALE[i]
            e = np.zeros(7)
            e[i] = h
            cols.append((reference_rhs(0, x + e, s.geometry, V, Fz)
                         - reference_rhs(0, x - e, s.geometry, V, Fz)) / (2 * h))
        np.testing.assert_allclose(J, np.array(cols).T, rtol=1e-6, atol=1e-7 * np.max(np.abs(J)))
        # the freeplay's own part of the Jacobian (psi and beta columns of the psi'' and
        # beta'' rows) is checked sharper against the difference of the freeplay part alone
        lin = MLGSystem(Parameters(**opts))
        dfp = []
        for i in (0, 2):
            h = 1e-6 * SCALE[i]
            e = np.zeros(7)
            e[i] = h
            g = lambda z: s.f(z, V, Fz) - lin.f(z, V, Fz)  # noqa: E731
            dfp.append((g(x + e) - g(x - e)) / (2 * h))
        Jfp = J - lin.jacobian(x, V, Fz)
        # (the differences' rounding is ~1e-5 here; k_psi / I_psi = 3800 1/s^2)
        np.testing.assert_allclose(Jfp[:, [0, 2]], np.array(dfp).T, rtol=1e-5, atol=1e-4)


def test_continuation_refuses_the_exact_deadzone() -> None:
    with pytest.raises(ParameterError, match="freeplay_smoothing"):
        MLGProblem(Parameters(freeplay_psi=0.5))
    prob = MLGProblem(Parameters(freeplay_psi=0.5, freeplay_smoothing=0.05))
    p = prob.with_values(freeplay_smoothing=0.0)
    with pytest.raises(ParameterError, match="exact deadzone"):
        prob.check_parameters(p)


# ------------------------------------------------------------------ the limit cycle
V3, FZ = 3.0, 2e5
PRM = Parameters(freeplay_psi=0.5, freeplay_smoothing=0.05)


@pytest.fixture(scope="module")
def cycle_v3():
    return simulated_cycle(PRM, V3, FZ, t_settle=40.0, t_measure=2.0)


def test_freeplay_sustains_a_limit_cycle_below_the_hopf_point(cycle_v3) -> None:
    """mu 0, Fz 2e5 N, V 3 m/s (below the Hopf point 4.478 m/s of the linear gear, where
    straight rolling of the linear gear is stable): d = 0.5 deg sustains a torsional cycle of
    1.3256 deg at 8.21 Hz (docs/freeplay.md)."""
    m, _ = cycle_v3
    assert m.drift < 1e-6
    assert m.amplitude == pytest.approx(1.32555, rel=1e-4)
    assert m.frequency == pytest.approx(8.2139, rel=1e-4)
    from reduced_model import linear_analysis
    assert linear_analysis(Parameters(), V3, FZ).stable


def test_simulation_and_continuation_agree(cycle_v3) -> None:
    """The done-when of issue 26: amplitude and period to 1e-4 (measured: 2e-7, 4e-8)."""
    m, run = cycle_v3
    br = cycle_from_simulation(PRM, V3, FZ, run, settings=ContinuationSettings(
        p_min=2.0, p_max=4.0, max_steps=1, ntst=60))
    assert br.param[0] == V3
    c = orbit_measures(br, 0)
    assert abs(c.amplitude - m.amplitude) / m.amplitude < 1e-5
    assert abs(c.period - m.period) / m.period < 1e-6
    assert bool(br.stable[0])


@pytest.mark.slow
def test_eps_to_zero_converges_to_the_event_driven_deadzone() -> None:
    """The smoothed cycles converge to the exact deadzone's (located events) at a rate close
    to eps^2 (measured ratio per halving of eps: 3.3-3.5 in the amplitude, 3.0-3.4 in the
    period, docs/freeplay.md)."""
    runs = {eps: simulated_cycle(Parameters(freeplay_psi=0.5, freeplay_smoothing=eps), V3, FZ,
                                 t_settle=40.0, t_measure=1.5)
            for eps in (0.05, 0.025, 0.0125)}
    x_start = runs[0.0125][1].x[-1]
    exact, _ = simulated_cycle(Parameters(freeplay_psi=0.5), V3, FZ, t_settle=10.0,
                               t_measure=1.5, x0=x_start, rtol=1e-10, atol=1e-12)
    err = {eps: (abs(m.amplitude - exact.amplitude) / exact.amplitude,
                 abs(m.period - exact.period) / exact.period) for eps, (m, _) in runs.items()}
    assert err[0.0125][0] < 5e-4 and err[0.0125][1] < 2e-5
    for a, b in ((0.05, 0.025), (0.025, 0.0125)):
        assert 2.8 < err[a][0] / err[b][0] < 4.2
        assert 2.5 < err[a][1] / err[b][1] < 4.2


@pytest.mark.slow
def test_amplitude_scales_with_the_freeplay() -> None:
    """At fixed eps / d = 0.1 the cycle's amplitude / d is nearly constant (piecewise linear
    up to the tyre's and the geometry's nonlinearity): 2.6602, 2.6583, 2.6511 for d = 0.125,
    0.25, 0.5 deg; the deviation grows like d^2 (docs/freeplay.md)."""
    ratio = {}
    for d in (0.125, 0.25, 0.5):
        m, _ = simulated_cycle(Parameters(freeplay_psi=d, freeplay_smoothing=0.1 * d), V3, FZ,
                               t_settle=40.0, t_measure=1.0, init={"psi": 2.5 * d})
        ratio[d] = m.amplitude / d
    assert ratio[0.125] == pytest.approx(2.6602, rel=2e-4)
    dev1 = ratio[0.125] - ratio[0.25]
    dev2 = ratio[0.25] - ratio[0.5]
    assert 0 < dev1 < dev2 and 2.5 < dev2 / dev1 < 6.0         # ~ d^2
    assert abs(ratio[0.5] / ratio[0.125] - 1) < 5e-3


# ------------------------------------------------------------------ the multibody model
@pytest.mark.skipif(importlib.util.find_spec("exudyn") is None, reason="exudyn not installed")
def test_multibody_freeplay_is_the_lagrangian_reduced_model() -> None:
    from multibody import MultibodyProblem

    for mu in (0.0, 24.0):
        p = Parameters(mu=mu, equations="lagrangian", freeplay_psi=0.5,
                       freeplay_smoothing=0.05)
        mb = MultibodyProblem(p)
        X = RNG.normal(size=(8, 7)) * np.array([0.02, 0.03, 0.03, 5.0, 2.0, 2.0, 0.02])
        q = mb.with_values(V=30.0, Fz=5e5)
        a, b = mb.f(X, q), MLGProblem(p).f(X, q)
        assert np.max(np.abs(a - b) / np.max(np.abs(a), axis=0)) < 1e-12
    with pytest.raises(ParameterError, match="exact deadzone"):
        MultibodyProblem(Parameters(freeplay_psi=0.5)).check_parameters(
            MultibodyProblem(Parameters()).with_values(V=3.0, Fz=2e5, freeplay_psi=0.5))


@pytest.mark.skipif(importlib.util.find_spec("exudyn") is None, reason="exudyn not installed")
def test_multibody_tree_jacobian_knows_the_freeplay() -> None:
    """The compiled tree's Jacobian (the default 'tree' method) has the freeplay law: no
    fall-back to Exudyn differences (no RuntimeWarning), and at random states across the
    edges it equals the reduced Lagrangian model's exact Jacobian to 1e-10 of each row
    (measured 8e-13) and central differences of Exudyn's right-hand side (step 1e-6 rad,
    1e-3 rad/s, 1e-8 m) to 1e-6 (measured 2e-8, the differences' own error)."""
    import warnings

    from multibody import MultibodyProblem

    for d, eps in ((0.5, 0.05), (1.0, 0.2)):
        p = Parameters(mu=24.0, equations="lagrangian", freeplay_psi=d, freeplay_smoothing=eps)
        mb = MultibodyProblem(p)
        q = mb.with_values(V=30.0, Fz=5e5)
        X = RNG.normal(size=(6, 7)) * np.array([0.01, 0.03, 0.03, 5.0, 2.0, 2.0, 0.02])
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            _, J = mb.f_fx(X, q)
            mb.fp(X, q, 0)
        assert mb.n_fallbacks == 0
        Jr = MLGProblem(p).fx(X, q)
        scale = np.max(np.abs(Jr), axis=(0, 2))[None, :, None]
        assert np.max(np.abs(J - Jr) / scale) < 1e-10
        Jd = np.empty_like(J)
        for i, h in enumerate((1e-6,) * 3 + (1e-3,) * 3 + (1e-8,)):
            e = np.zeros(7)
            e[i] = h
            Jd[:, :, i] = (mb.f(X + e, q) - mb.f(X - e, q)) / (2 * h)
        assert np.max(np.abs(J - Jd) / scale) < 1e-6


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("exudyn") is None, reason="exudyn not installed")
def test_multibody_freeplay_cycle_is_the_lagrangian_cycle() -> None:
    """The freeplay cycle at V 3 m/s corrected by collocation in the multibody model equals
    the Lagrangian reduced model's to 1e-6 (measured 2e-13 in amplitude, 1e-14 in period);
    the multibody simulation gives the reduced simulation's cycle to RK44's accuracy."""
    from continuation import OrbitGuess, continuation
    from multibody import MultibodyProblem

    prm = PRM.replace(equations="lagrangian")
    m, run = simulated_cycle(prm, V3, FZ, t_settle=40.0, t_measure=1.0)
    st = ContinuationSettings(p_min=2.0, p_max=4.0, max_steps=1, ntst=40)
    br = cycle_from_simulation(prm, V3, FZ, run, settings=st)
    c = orbit_measures(br, 0)
    import warnings

    mb = MultibodyProblem(prm)
    t, X = br.orbit(0, 200)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)      # the tree Jacobian, no fall-back
        bm = continuation(OrbitGuess(mb, float(br.period[0]), t / br.period[0], X,
                                     mb.with_values(V=V3, Fz=FZ), "V"), settings=st)
    assert mb.n_fallbacks == 0
    cm = orbit_measures(bm, 0)
    assert abs(cm.amplitude - c.amplitude) / c.amplitude < 1e-6
    assert abs(cm.period - c.period) / c.period < 1e-6
    # ... and the multibody simulation (Exudyn's fixed-step RK44) from the reduced cycle's
    # state: 8 s, measured over the last 4 s, against the reduced simulation (whose own
    # measurement over 1 s is good to ~2e-7). RK44's error goes like h^4: against a 2 s
    # reduced measurement, 1 ms 2.2e-7 / 1.8e-7, 0.5 ms 1.5e-8 / 8.8e-9 (amplitude / period);
    # the default 2.98 ms step 7.8e-5 / 3.2e-5 (docs/freeplay.md)
    from multibody.build import GearModel
    from multibody.simulate import simulate as mb_simulate
    from reduced_model.freeplay_cycles import _crossing_period, peak_amplitude

    model = GearModel(prm, mass="matched")
    for h, tol in ((1e-3, 1e-6), (5e-4, 5e-7)):
        r = mb_simulate(model, V3, FZ, 8.0, x0=run.x[-1], init={}, step=h, sample_rate=1 / h)
        keep = r.t >= r.t[-1] - 4.0
        amp = float(np.mean(peak_amplitude(r.t[keep], np.degrees(r.x[keep, 0]))))
        T = _crossing_period(r.t[keep], r.x[keep, 0])
        assert abs(amp - m.amplitude) / m.amplitude < tol
        assert abs(T - m.period) / m.period < tol
