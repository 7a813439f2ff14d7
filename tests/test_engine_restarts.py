"""The engine's one way to correct an orbit guess (``correct_orbit``, no step) and to
(re)locate a Hopf point of a given mode (``locate_hopf(..., omega=)``), on problems with
exact answers (issue 23: no hand-built one-step runs or frequency checks outside the engine).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from continuation import (CycleBranch, ContinuationSettings, ConvergenceError, FunctionProblem,
                          OrbitGuess, OtherModeError, Status, continuation, correct_orbit,
                          locate_hopf)
from continuation.cycles import CORRECTED
from continuation.examples import radial_form


def _hopf_oscillator(x, p):
    """r' = r (mu - r^2), theta' = 1, z' = -z: the orbit r^2 = mu of period 2 pi, multipliers
    1, exp(-4 pi mu), exp(-2 pi)."""
    (mu,) = p
    r2 = x[0] ** 2 + x[1] ** 2
    return np.array([mu * x[0] - x[1] - r2 * x[0], x[0] + mu * x[1] - r2 * x[1], -x[2]])


def _two_modes(x, p):
    """Two oscillators with rates b1 + b2 (frequency 1) and b2 - b1 / 2 (frequency sqrt(2) +
    b1); equilibrium 0."""
    b1, b2 = p
    m1, m2, w2 = b1 + b2, b2 - 0.5 * b1, math.sqrt(2.0) + b1
    r1, r2 = x[0] ** 2 + x[1] ** 2, x[2] ** 2 + x[3] ** 2
    return np.array([m1 * x[0] - x[1] - r1 * x[0], x[0] + m1 * x[1] - r1 * x[1],
                     m2 * x[2] - w2 * x[3] - r2 * x[2], w2 * x[2] + m2 * x[3] - r2 * x[3]])


def test_correct_orbit_is_the_first_point_of_a_run_and_takes_no_step() -> None:
    prob = FunctionProblem(_hopf_oscillator, 3, ("mu",), (0.25,))
    tau = np.linspace(0.0, 1.0, 50, endpoint=False)
    X = np.column_stack([0.55 * np.cos(2 * np.pi * tau), 0.55 * np.sin(2 * np.pi * tau),
                         np.full(tau.size, 0.01)])
    guess = OrbitGuess(problem=prob, period=6.0, tau=tau, states=X, p=np.array([0.25]),
                       param="mu")
    st = ContinuationSettings(ds=0.01, ds_max=0.01, ntst=20, ncol=4, adapt_every=0,
                              newton_tol=1e-10, newton_max_iter=12)
    one = correct_orbit(guess, settings=st)
    assert isinstance(one, CycleBranch) and len(one) == 1
    assert one.status is Status.COMPLETED and one.message == CORRECTED
    assert one.param[0] == 0.25                                  # the parameter is fixed
    assert one.period[0] == pytest.approx(2 * math.pi, abs=1e-9)
    r2 = one.profiles[0][:, 0] ** 2 + one.profiles[0][:, 1] ** 2
    np.testing.assert_allclose(r2, 0.25, atol=1e-8)
    mu = np.sort(np.abs(one.multipliers[0]))[::-1]
    np.testing.assert_allclose(mu, [1.0, math.exp(-math.pi), math.exp(-2 * math.pi)],
                               atol=1e-8)
    assert bool(one.stable[0])
    # the same corrector as the first point of a run from the guess
    run = continuation(guess, settings=st.replace(max_steps=1))
    assert len(run) == 2 and run.period[0] == one.period[0]
    np.testing.assert_array_equal(run.multipliers[0], one.multipliers[0])
    np.testing.assert_array_equal(run.profiles[0], one.profiles[0])


def test_locate_hopf_of_a_given_mode() -> None:
    prob = FunctionProblem(_two_modes, 4, ("b1", "b2"), (-0.29, 0.3))
    p = np.array([-0.29, 0.3])
    h = locate_hopf(prob, np.zeros(4), p, "b1", omega=1.0)       # m1 = 0: b1 = -b2
    assert h.param == pytest.approx(-0.3, abs=1e-10) and h.omega == pytest.approx(1.0, 1e-10)
    with pytest.raises(OtherModeError) as err:
        locate_hopf(prob, np.zeros(4), p, "b1", omega=math.sqrt(2.0) - 0.29)
    assert isinstance(err.value, ConvergenceError)
    assert err.value.omega == pytest.approx(1.0, 1e-10)
    assert "another mode" in str(err.value)
    # within the tolerance: accepted
    h2 = locate_hopf(prob, np.zeros(4), p, "b1", omega=1.02, omega_rtol=0.03)
    assert h2.param == h.param


def _oscillator_w(x, p):
    """r' = r (mu - r^2), theta' = w: orbits r^2 = mu of period 2 pi / w."""
    mu, w = p
    r2 = x[0] ** 2 + x[1] ** 2
    return np.array([mu * x[0] - w * x[1] - r2 * x[0], w * x[0] + mu * x[1] - r2 * x[1]])


def test_guess_at_restarts_an_orbit_of_a_branch_in_another_parameter() -> None:
    prob = FunctionProblem(_oscillator_w, 2, ("mu", "w"), (-0.2, 1.0))
    eq = continuation(prob, np.zeros(2), prob.p0, "mu",
                      settings=ContinuationSettings(ds=0.05, p_min=-0.2, p_max=0.5))
    br = continuation(eq.point("H", 1), settings=ContinuationSettings(ntst=20, ds_max=0.05,
                                                                      p_min=-0.2, p_max=0.5))
    k = int(np.argmin(np.abs(br.param - 0.3)))
    mu_k = float(br.param[k])
    guess = br.guess_at(k, param="w", n_points=200)
    assert guess.param == "w" and guess.p[0] == mu_k and guess.period == br.period[k]
    on = continuation(guess, direction="both",
                      settings=ContinuationSettings(ntst=20, ds=0.05, ds_max=0.1, p_min=0.5,
                                                    p_max=2.0))
    assert on.param_name == "w" and on.param.min() < 0.55 and on.param.max() > 1.95
    np.testing.assert_allclose(on.period, 2 * math.pi / on.param, rtol=1e-8)
    r2 = np.array([prof[:, 0] ** 2 + prof[:, 1] ** 2 for prof in on.profiles])
    np.testing.assert_allclose(r2, mu_k, atol=1e-7)
    # at another parameter vector: the orbit of mu_k as a guess at mu = 0.2 (corrected there)
    other = correct_orbit(br.guess_at(k, p=np.array([0.2, 1.0])),
                          settings=ContinuationSettings(ntst=20))
    r2 = other.profiles[0][:, 0] ** 2 + other.profiles[0][:, 1] ** 2
    np.testing.assert_allclose(r2, 0.2, atol=1e-7)


def _bautin_with_twist():
    """r' = r (mu + beta r^2 - r^4), theta' = 1 + r^2 in Cartesian form: cycles of
    r^2 = (beta +- sqrt(beta^2 + 4 mu)) / 2 for -beta^2 / 4 < mu < 0 (a fold of cycles at
    mu = -beta^2 / 4), period 2 pi / (1 + r^2); none for mu < -beta^2 / 4."""
    f, _ = radial_form(lambda r2, p: p[0] + p[1] * r2 - r2 * r2)
    return FunctionProblem(f, 2, ("mu", "beta"), [-0.2, 1.0])


def _circle(P, mu: float, r2: float) -> OrbitGuess:
    tau = np.linspace(0.0, 1.0, 40, endpoint=False)
    X = np.sqrt(r2) * np.column_stack([np.cos(2 * np.pi * tau), np.sin(2 * np.pi * tau)])
    return OrbitGuess(P, 2 * np.pi / (1 + r2), tau, X, np.array([mu, 1.0]), "mu")


def test_a_guess_beyond_a_fold_of_cycles_is_refused_not_collapsed() -> None:
    # beyond the fold (mu = -0.27 < -1/4) the collocation equations still have a solution:
    # the equilibrium at the origin, a constant of any period; it was returned as a
    # 'completed' orbit of amplitude 7e-30
    P = _bautin_with_twist()
    st = ContinuationSettings(ntst=20, ncol=4, p_min=-1.0, p_max=1.0, max_steps=10)
    with pytest.raises(ConvergenceError, match="collapsed onto an equilibrium at mu = -0.27"):
        correct_orbit(_circle(P, -0.27, 0.5), settings=st)
    with pytest.raises(ConvergenceError, match="collapsed onto an equilibrium"):
        continuation(_circle(P, -0.27, 0.5), settings=st)
    # inside the fold the guess converges to the outer cycle, r^2 = (1 + sqrt(1 - 0.8)) / 2
    b = correct_orbit(_circle(P, -0.2, 0.7), settings=st)
    r2 = (1.0 + math.sqrt(1.0 - 0.8)) / 2.0
    x = b.observable("x0")[0]
    assert x ** 2 == pytest.approx(r2, rel=1e-7)
    assert b.period[0] == pytest.approx(2 * np.pi / (1 + r2), rel=1e-7)
