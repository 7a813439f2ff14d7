"""The Exudyn multibody model against physics and against the reduced model.

Tolerances and why they are not zero
-------------------------------------
* Numerics of the multibody model: its reduced-coordinate right-hand side reproduces the
  full-state route to rounding (1e-14); its Jacobian (fourth-order stencils, exact central
  differences along the rates) is accurate to ~1e-13 relative, measured against the reduced
  model's generated exact Jacobian at mu = 0 where the two linearisations are the same.
  Asserted: 1e-11.
* The multibody model (matched masses, no gyroscopic effect) *is* a Lagrangian model of the
  gear: its right-hand side equals, at arbitrary large states and for any geometry, that of a
  reduced model with the kinetic energy I_psi (psi' + c(delta) beta')^2 / 2 + I_delta delta'^2
  / 2 + I_beta cos^2 p beta'^2 / 2, c(delta) = u_beta . u_psi + sin p, and the generalised
  force M_beta* + sin p M_psi (:func:`_lagrangian_rhs`, derived here independently). Measured
  2.5e-14, asserted 1e-12.
* The paper's equations differ from that Lagrangian model by terms of relative size O(delta)
  (delta: the in-plane deflection; docs/model.md reading 14): at mu = 24 deg straight rolling
  has delta ~ -1e-3 to -3e-3 rad, and eigenvalues differ by ~2e-4 relative (asserted below
  1e-3, above 1e-6); at mu = 0 straight rolling has delta = 0 (linearisations equal), but on
  a delta-shimmy orbit delta is not small and the Fig. 9b torus point of that branch moves by
  1.2e-3 relative (asserted: between 5e-4 and 5e-3), while that of the psi-shimmy branch moves
  by 4e-5 (asserted < 1e-4).
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import fsolve

from analyses.bifurcation import HopfScan, hopf_points
from analyses.bifurcation import hopf_points as reduced_hopf_points
from continuation import ContinuationSettings, HopfPoint, continuation
from gear.geometry import Geometry
from multibody import (
    GearModel,
    MultibodyBackend,
    MultibodyModel,
    MultibodyProblem,
    linear_analysis,
    simulate,
)
from multibody.linear import effective_inertia, hopf_crossings, reduced_jacobian
from multibody.rhs import RATE_STEP, ReducedRHS
from multibody.tyre import aligning_moment_scalar, lateral_force_scalar
from reduced_model import Impulse, Parameters, SimulationResult
from reduced_model import linear_analysis as reduced_linear
from reduced_model import simulate as reduced_simulate
from reduced_model.errors import ParameterError
from reduced_model.problem import MLGProblem
from gear.tire import aligning_moment, lateral_force


@pytest.fixture(scope="module")
def mb0() -> GearModel:
    return GearModel(Parameters(mu=0.0))


@pytest.fixture(scope="module")
def mb24() -> GearModel:
    return GearModel(Parameters(mu=24.0))


def _match(a: np.ndarray, b: np.ndarray) -> float:
    """Largest relative distance from each eigenvalue of a to the nearest one of b."""
    return max(float(np.min(np.abs(b - s)) / abs(s)) for s in a)


# ------------------------------------------------------------------------ kinematics, laws
def test_exudyn_kinematics_match_the_paper_rotation_sequence() -> None:
    """Exudyn's orientation and angular velocity of the wheel assembly equal the section 2.3
    rotations R(u_beta, beta) R(u_delta0, delta) R(u_psi0, psi + beta sin p), and relative
    points (axle centre to top of strut) agree, for a skewed, raked geometry."""
    p = Parameters(mu=60.0, rho=10.0, phi0=5.0)
    m = GearModel(p)
    g = Geometry.from_parameters(p)
    rng = np.random.default_rng(7)
    for _ in range(4):
        y = np.concatenate([rng.normal(size=3) * 0.2, rng.normal(size=3), [0.0]])
        k = m.axle_kinematics(m.full_state(y))
        c = g.configuration(*y[:3])
        np.testing.assert_allclose(k["rotation"][:, 1], c.u_a, atol=1e-13)
        np.testing.assert_allclose(k["rotation"][:, 2], c.u_psi, atol=1e-13)
        w = c.u_beta * y[5] + c.u_delta * y[4] + c.u_psi * (y[3] + y[5] * g.sin_p)
        np.testing.assert_allclose(k["angular_velocity"], w, atol=1e-13)
        # the paper rotates about the origin, the multibody hinge passes through P_beta:
        # positions differ by a translation, differences of points do not
        A_red = 0.5 * (c.P_L + c.P_R)
        np.testing.assert_allclose(k["position"] - m.geometry.P_beta, A_red - c.P_beta,
                                   atol=1e-13)


def test_scalar_tyre_laws_equal_the_shared_laws() -> None:
    p = Parameters()
    for lam in (-0.2, -0.05, -1e-3, 0.0, 2e-4, 0.03, 0.06, 0.5):
        assert lateral_force_scalar(lam, 3e5, p) == pytest.approx(
            float(lateral_force(lam, 3e5, p)), rel=1e-14, abs=1e-12)
        assert aligning_moment_scalar(lam, 3e5, p) == pytest.approx(
            float(aligning_moment(lam, 3e5, p)), rel=1e-14, abs=1e-12)
    assert aligning_moment_scalar(0.5, 3e5, p) == 0.0  # beyond alpha_m


@pytest.mark.parametrize("aligning", ["torsional", "assembly"])
def test_joint_projection_equals_exudyn_marker_loads(aligning: str) -> None:
    p = Parameters(mu=60.0, rho=10.0, phi0=5.0)
    a = GearModel(p, projection="joint", aligning=aligning)
    b = GearModel(p, projection="exudyn", aligning=aligning)
    for m in (a, b):
        m.set_operating_point(40.0, 2e5)
    rng = np.random.default_rng(3)
    for _ in range(3):
        y = rng.normal(size=7) * np.array([0.1, 0.05, 0.05, 1.0, 1.0, 1.0, 0.01])
        ra, rb = a.rhs(a.full_state(y)), b.rhs(b.full_state(y))
        assert np.max(np.abs(ra - rb)) <= 1e-12 * np.max(np.abs(rb))


def test_joint_and_exudyn_paths_integrate_alike() -> None:
    """The fast path reads Exudyn's joint coordinates at every RK stage; over 0.5 s at the
    Fig. 14 point (mu = 24 deg, psi + 5 deg) it follows the all-Exudyn reference path to
    rounding."""
    p = Parameters(mu=24.0)
    runs = [simulate(GearModel(p, projection=pr), 30.0, 5e5, 0.5, init={"psi": 5.0})
            for pr in ("joint", "exudyn")]
    scale = np.max(np.abs(runs[1].x), axis=0)
    assert np.max(np.abs(runs[0].x - runs[1].x) / scale) < 1e-9


# ------------------------------------------------------------------------ mass configurations
@pytest.mark.parametrize("mu", [0.0, 24.0])
def test_matched_mass_matrix_reproduces_reduced_inertias(mu: float) -> None:
    p = Parameters(mu=mu)
    m = GearModel(p)
    inertia = effective_inertia(m, m.full_state(np.zeros(7)))
    cos2p = 1.0 - m.geometry.sin_p ** 2
    # exact up to the 1e-12 kg token masses at the joint origins (relative effect ~1e-14)
    np.testing.assert_allclose(inertia, [p.I_psi, p.I_delta, p.I_beta * cos2p], rtol=1e-12)


def test_uncoupled_frequencies_of_the_free_undamped_gear() -> None:
    """No ground, no damping, mu = 0: the eigenvalues of the multibody gear are the uncoupled
    oscillators of Table 1, 9.81, 16.05 and 13.63 Hz (paper), to 0.5 %."""
    p = Parameters(mu=0.0, phi0=0.0, c_psi=0.0, c_delta=0.0, c_beta=0.0)
    m = GearModel(p)
    m.tyre.ground = False
    la = linear_analysis(m, 40.0, 0.0)
    f = {md.dominant_dof: md.freq_hz for md in la.oscillatory_modes()}
    for dof, paper in (("psi", 9.81), ("delta", 16.05), ("beta", 13.63)):
        assert f[dof] == pytest.approx(paper, rel=5e-3)     # the paper prints 4 digits
        exact = math.sqrt(getattr(p, f"k_{dof}") / getattr(p, f"I_{dof}")) / (2 * math.pi)
        assert f[dof] == pytest.approx(exact, rel=1e-11)
    assert all(abs(md.growth_rate) < 1e-9 for md in la.oscillatory_modes())


def test_physical_configuration_is_plausible() -> None:
    m = GearModel(Parameters(), mass="physical")
    assert 500.0 < m.masses.total_mass < 1000.0
    I = effective_inertia(m, m.full_state(np.zeros(7)))
    assert np.all(I > 0)
    # lumped bodies below the pivots: I_delta >= (mass below P_delta) * (distance)^2 bound
    below = m.masses.links[2].mass + 2 * m.masses.links[3].mass
    assert I[1] > 0.5 * below * 0.5 ** 2
    la = linear_analysis(m, 40.0, 2e5)
    assert len(la.oscillatory_modes()) == 3


# ------------------------------------------------------------------------ right-hand side
def _lagrangian_rhs(X: np.ndarray, p: Parameters, V: float, Fz: float) -> np.ndarray:
    """The reduced model made Lagrangian, from the paper's right-hand side (states X (N, 7)).

    Kinetic energy T = I_psi w^2 / 2 + I_delta delta'^2 / 2 + I_beta cos^2 p beta'^2 / 2 with
    w = psi' + c(delta) beta' (the wheel assembly's rate about the strut), c = u_beta . u_psi
    + sin p; u_beta . u_psi = -sin p cos delta + s2 sin delta with s2 = u_beta . (u_delta0 x
    u_psi0) (u_psi turns about u_delta0 by delta; a beta rotation leaves the product alone).
    Generalised forces: those of the paper's (2.1)-(2.3) except M_beta = M_beta* - M_psi
    (u_beta . u_psi) -> M_beta* + sin p M_psi, i.e. Q_beta = (paper's beta force) + M_psi c.
    Lagrange's equations then read M(delta) q'' = Q - (Coriolis terms of T).
    """
    prob = MLGProblem(p)
    F = prob.f(X, prob.with_values(V=V, Fz=Fz))
    g = Geometry.from_parameters(p)
    sp = g.sin_p
    s2 = float(g.u_beta @ np.cross(g.u_delta0, g.u_psi0))
    psi, delta, beta, dpsi, ddelta, dbeta = X[:, :6].T
    c = sp * (1.0 - np.cos(delta)) + s2 * np.sin(delta)
    c1 = sp * np.sin(delta) + s2 * np.cos(delta)             # dc / d delta
    Ip, Id, Ibc = p.I_psi, p.I_delta, p.I_beta * (1.0 - sp * sp)
    M_psi = Ip * F[:, 3] + p.c_psi * (dpsi + dbeta * sp) + p.k_psi * (psi + beta * sp)
    Q = np.column_stack([Ip * F[:, 3], Id * F[:, 4], Ibc * F[:, 5] + M_psi * c])
    w = dpsi + c * dbeta
    Q -= np.column_stack([Ip * c1 * ddelta * dbeta, -Ip * w * c1 * dbeta,
                          Ip * c * c1 * ddelta * dbeta + Ip * w * c1 * ddelta])
    M = np.zeros((X.shape[0], 3, 3))
    M[:, 0, 0], M[:, 1, 1] = Ip, Id
    M[:, 0, 2] = M[:, 2, 0] = Ip * c
    M[:, 2, 2] = Ibc + Ip * c * c
    out = F.copy()
    out[:, 3:6] = np.linalg.solve(M, Q[:, :, None])[:, :, 0]
    return out


@pytest.mark.parametrize("mu, rho", [(0.0, 0.0), (24.0, 0.0), (60.0, 10.0)])
def test_rhs_is_the_lagrangian_reduced_model(mu: float, rho: float) -> None:
    """At large, arbitrary states (psi to 0.2 rad, rates to 10 rad/s) the matched multibody
    gear and the Lagrangian reduced model have the same right-hand side (measured 2.5e-14 of
    each row's largest value); the paper's equations differ at the 1e-2 level there."""
    p = Parameters(mu=mu, rho=rho)
    mb = MultibodyProblem(p)
    rng = np.random.default_rng(5)
    X = rng.normal(size=(8, 7)) * np.array([0.1, 0.03, 0.03, 5.0, 2.0, 2.0, 0.02])
    a = mb.f(X, mb.with_values(V=30.0, Fz=5e5))
    scale = np.max(np.abs(a), axis=0)
    assert np.max(np.abs(a - _lagrangian_rhs(X, p, 30.0, 5e5)) / scale) < 1e-12
    paper = MLGProblem(p).f(X, mb.with_values(V=30.0, Fz=5e5))
    assert np.max(np.abs(a - paper)[:, 3:6] / scale[3:6]) > 1e-3


def test_reduced_rhs_equals_the_full_state_route(mb24: GearModel) -> None:
    """The fast evaluator (states written in place, spin rates from the axle direction)
    gives Exudyn's full-state right-hand side mapped to reduced coordinates, with the
    gyroscopic effect on. Its Jacobian equals the independent full-state central differences
    (FD_STEPS, ~1e-11) at states with zero rates (where that route, which differentiates at
    fixed relative spin rates, is valid); at moving states its angle columns equal a
    second-order difference of the evaluator (h = 1e-5 rad, error ~1e-9), and its rate
    columns are exact for any step (the right-hand side is quadratic in the rates)."""
    p = Parameters(mu=24.0)
    m = GearModel(p, gyroscopic=True)
    m.set_operating_point(40.0, 2e5)
    ev = ReducedRHS(m)
    rng = np.random.default_rng(1)
    Y = rng.normal(size=(4, 7)) * np.array([0.1, 0.01, 0.01, 5.0, 1.0, 1.0, 0.01])
    C = m.geometry.to_reduced()
    for y, f in zip(Y, ev.f(Y)):
        r = m.rhs(m.full_state(y))
        ref = np.concatenate([C @ r[:3], C @ r[5:8], r[10:]])
        assert np.max(np.abs(f - ref)) <= 1e-14 * np.max(np.abs(ref))
    Y0 = Y.copy()
    Y0[:, 3:6] = 0.0
    for y, Jk in zip(Y0, ev.f_fx(Y0)[1]):
        Jref = reduced_jacobian(m, m.full_state(y))
        assert np.max(np.abs(Jk - Jref)) <= 1e-9 * np.max(np.abs(Jref))
    J = ev.f_fx(Y)[1]
    scale = np.max(np.abs(J[:, 3:, :]))
    for j, h in ((0, 1e-5), (1, 1e-5), (2, 1e-5), (3, 1e-2), (4, 1e-2), (5, 1e-2)):
        e = np.zeros(7)
        e[j] = h
        col = (ev.f(Y + e) - ev.f(Y - e)) / (2 * h)
        assert np.max(np.abs(col - J[:, :, j])) <= (1e-11 if j > 2 else 1e-8) * scale, j
    assert RATE_STEP == 1.0


@pytest.mark.parametrize("kw", [{"mass": "matched"}, {"mass": "physical", "gyroscopic": True}])
def test_tree_jacobian_equals_the_exudyn_differences(kw: dict) -> None:
    """The 'tree' Jacobian method (the kinematic tree compiled, multibody/_tree.py) at random
    large states, mu = 24 deg, rho = 5 deg: its right-hand side is Exudyn's to rounding
    (measured 1e-15 of each component's largest value; asserted 1e-13), f_fx returns Exudyn's
    f itself, and its state Jacobian and derivatives in V and Fz equal those of the 'exudyn'
    method (the same stencils on Exudyn's evaluations) to 1e-10 of each row's largest entry
    (measured 2.5e-12) and 1e-9 of the largest derivative (measured 1e-11)."""
    p = Parameters(mu=24.0, rho=5.0)
    tree = MultibodyProblem(p, **kw)
    exu = MultibodyProblem(p, jacobian="exudyn", models=tree._models, **kw)
    q = tree.with_values(V=60.0, Fz=4e5)
    rng = np.random.default_rng(11)
    X = rng.normal(size=(12, 7)) * np.array([0.1, 0.05, 0.05, 3.0, 2.0, 2.0, 0.02])
    F = exu.f(X, q)
    Ft = tree._tree_at(q).f(X)
    assert np.max(np.abs(Ft - F) / np.maximum(np.max(np.abs(F), axis=0), 1.0)) < 1e-13
    for i in (0, 1):
        a, b = tree.f_fx_fp(X, q, i), exu.f_fx_fp(X, q, i)
        assert np.array_equal(a[0], F) and np.array_equal(b[0], F)
        rows = np.max(np.abs(b[1]), axis=2, keepdims=True)
        assert np.max(np.abs(a[1] - b[1]) / rows) < 1e-10
        assert np.max(np.abs(a[2] - b[2])) < 1e-9 * np.max(np.abs(b[2]))
    assert tree.n_fallbacks == 0


def test_tree_jacobian_falls_back_where_the_models_differ() -> None:
    """A tree that no longer matches the Exudyn system (here its torsion stiffness changed by
    1 %, as a new spring law in the Exudyn model would) is detected at the first call: the
    Jacobian is Exudyn's differences (bit for bit), with a warning and the count."""
    p = Parameters(mu=24.0)
    tree = MultibodyProblem(p)
    exu = MultibodyProblem(p, jacobian="exudyn", models=tree._models)
    q = tree.with_values(V=30.0, Fz=5e5)
    X = np.random.default_rng(3).normal(size=(5, 7)) * np.array([0.1, 0.05, 0.05, 3, 2, 2, .02])
    tree.f_fx(X, q)
    tree._tree_at(q)._P[2] *= 1.01          # cached with the parameters: not reset
    with pytest.warns(RuntimeWarning, match="Exudyn"):
        F, J = tree.f_fx(X, q)
    F0, J0 = exu.f_fx(X, q)
    assert np.array_equal(F, F0) and np.array_equal(J, J0) and tree.n_fallbacks == 1
    with pytest.raises(ParameterError, match="jacobian"):
        MultibodyProblem(p, jacobian="analytic")


def test_tree_agreement_allows_the_rounding_of_a_wheel_lying_flat() -> None:
    """A Newton iterate of the ``report --param c_psi=600 --rho 5`` orbit correction (Fig. 14's
    beta orbit, physical masses, mu 24 deg, V 30 m/s, Fz 5e5 N) went to psi = -113 deg,
    beta = -93 deg: the wheel lies nearly flat (the tyre's contact geometry divides by
    sqrt(1 - a_z^2), the likely cause), and a change of psi by 1e-15 of itself moves the
    compiled f by 1.1e-8 of itself. There the tree and Exudyn differed by 2.2e-8 (over AGREEMENT_TOL), and
    the problem fell back with a RuntimeWarning that the tree is wrong. Differences within ten
    times the measured rounding sensitivity now agree (no fallback, no warning); a difference
    of 1e-6 of one component at the same states (a force law the tree does not know) still
    does not."""
    import warnings

    p = Parameters(mu=24.0, rho=5.0, c_psi=600.0)
    prob = MultibodyProblem(p, mass="physical")
    q = prob.with_values(V=30.0, Fz=5e5)
    x = np.array([-1.974089902295482, -0.06688802950701787, -1.6304014374777893,
                  -1.400825002763854e-07, -7.516588369335928e-09, -1.211345918826682e-07,
                  0.19760208447869787])
    X = x + np.outer(np.linspace(-1, 1, 9), [1e-12, 1e-11, 1e-12, 1e-9, 1e-9, 1e-9, 1e-12])
    t = prob._tree_at(q)
    F, Ft = prob.f(X, q), t.f(X)
    rel = np.max(np.abs(Ft - F) / np.maximum(np.max(np.abs(F), axis=0), 1.0))
    assert 1e-10 < rel < 1e-6                         # over AGREEMENT_TOL, at rounding's size
    assert not t.agrees(Ft, F) and t.agrees(Ft, F, X)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        f, _ = prob.f_fx(X, q)
    assert np.array_equal(f, F) and prob.n_fallbacks == 0
    for k in (3, 4, 5):
        Fb = F.copy()
        Fb[:, k] *= 1.0 + 1e-6
        assert not t.agrees(Ft, Fb, X)


@pytest.mark.parametrize("mass, gyro", [("matched", True), ("matched", False),
                                        ("physical", True)])
def test_tree_equals_exudyn_with_fast_spinning_wheels(mass: str, gyro: bool) -> None:
    """The compiled tree against Exudyn at large-amplitude states (psi ~ 0.1 rad, rates
    ~ 3 rad/s) and near-Hopf states (rates ~ 1e-6 rad/s), mu = 0, Fz = 4e5 N, at V = 40 and
    350 m/s and at V = 4e10 m/s, where the Fig. 9b slice's refined-mesh corrector once sent
    its Newton iterates (matched+gyro; the wheels then spin at 1.1e11 rad/s). Right-hand
    sides agree to 1e-13 of each component's largest value (floor 1) (measured 5e-14; before
    the wheels' omega x I omega was taken in their own axes the (V/r)^2 terms cancelled in
    rounding and the tree differed by 0.47 with the gyroscopic effect), the state Jacobian
    equals the fourth-order differences of Exudyn's right-hand side
    (:meth:`ReducedRHS.f_fx`) to 1e-9 of each row's largest entry (measured 4.5e-11; before:
    3.6e-3), and the problem takes the tree without a fallback or warning."""
    import warnings

    p = Parameters(mu=0.0)
    tree = MultibodyProblem(p, mass=mass, gyroscopic=gyro, Fz=4e5)
    rng = np.random.default_rng(5)
    X = np.vstack([rng.normal(size=(6, 7)) * np.array([0.1, 0.05, 0.05, 3.0, 2.0, 2.0, 0.02]),
                   rng.normal(size=(6, 7)) * np.array([1e-2, 1e-3, 1e-3, 1e-6, 1e-6, 1e-6,
                                                       5e-3])])
    for V in (40.0, 350.0, 4e10):
        q = tree.with_values(V=V)
        ev, t = tree._evaluator(q), tree._tree_at(q)
        for Y in (X[:6], X[6:]):
            F, Je = ev.f_fx(Y)
            Ft, Jt = t.f_fx(Y)
            assert np.max(np.abs(Ft - F) / np.maximum(np.max(np.abs(F), axis=0), 1.0)) < 1e-13
            rows = np.max(np.abs(Je), axis=2, keepdims=True)
            assert np.max(np.abs(Jt - Je) / rows) < 1e-9, V
            with warnings.catch_warnings():
                warnings.simplefilter("error", RuntimeWarning)
                f, _ = tree.f_fx(Y, q)
            assert np.array_equal(f, F)
    assert tree.n_fallbacks == 0


@pytest.mark.slow
def test_special_point_same_with_both_jacobian_methods() -> None:
    """The delta-shimmy branch of Fig. 9b (mu = 0, Fz = 4e5 N) from its Hopf point at 7.93 m/s
    to 20.5 m/s with both Jacobian methods: the torus point agrees to 1e-8 relative (measured
    3e-16 here, 4e-13 over the benchmark's longer branch) and is 20.0216 m/s
    (docs/multibody.md). Its orbit is the multibody model's own: the collocation equations
    u' = T f(u) with Exudyn's right-hand side hold at the Gauss points to 1e-10 of |u'|
    (measured 2e-14)."""
    from continuation.collocation import CollocationMesh, Discretisation

    p = Parameters(mu=0.0)
    tree = MultibodyProblem(p, Fz=4e5)
    exu = MultibodyProblem(p, Fz=4e5, jacobian="exudyn", models=tree._models)
    h = min(hopf_points(p, 4e5, problem=tree).hopf, key=lambda s: abs(s.param - 7.93))
    st = ContinuationSettings(p_min=0.05, p_max=20.5)
    tr = [continuation(h, settings=st, problem=prob).points("TR") for prob in (tree, exu)]
    assert len(tr[0]) == len(tr[1]) == 1
    a, b = tr[0][0], tr[1][0]
    assert abs(a.param / b.param - 1.0) < 1e-8
    assert round(a.param, 4) == 20.0216
    assert tree.n_fallbacks == 0
    disc = Discretisation(exu, a.p, 0, CollocationMesh(np.asarray(a.mesh), a.ncol))
    u, du = disc.colloc_values(np.asarray(a.profile))
    n = u.shape[-1]
    r = du.reshape(-1, n) - a.period * ReducedRHS(exu.model_at(a.p)).f(u.reshape(-1, n))
    assert np.max(np.abs(r)) < 1e-10 * np.max(np.abs(du))


@pytest.mark.parametrize("V, Fz", [(10.0, 1e5), (40.0, 2e5), (100.0, 4e5), (250.0, 6e5)])
def test_eigenvalues_match_reduced_model_mu0(mb0: GearModel, V: float, Fz: float) -> None:
    """At mu = 0 straight rolling has delta = 0, where the paper's equations and the
    multibody model have the same linearisation: the Jacobians agree to 1e-11 of their
    largest entry (measured 2e-14; the generated kernels' Jacobian is exact)."""
    la = linear_analysis(mb0, V, Fz)
    red = reduced_linear(Parameters(mu=0.0), V, Fz)
    prob = MLGProblem(Parameters(mu=0.0))
    Jr = prob.fx(red.equilibrium.x[None, :], prob.with_values(V=V, Fz=Fz))[0]
    assert np.max(np.abs(la.jacobian - Jr)) < 1e-11 * np.max(np.abs(Jr))
    assert _match(la.eigenvalues, red.eigenvalues) < 1e-11
    np.testing.assert_allclose(la.equilibrium.x, red.equilibrium.x, atol=1e-13)
    assert la.stable == red.stable
    assert [m.dominant_dof for m in la.modes] == [m.dominant_dof for m in red.modes]



def test_labels_are_argmax_of_participation_and_match_reduced(mb0: GearModel,
                                                              mb24: GearModel) -> None:
    """The reduced model's rule (gear.dof) on the multibody linearisation: on
    mu in {0, 24} x V in {1, 10, 40, 100, 300} x Fz in {1e5, 4e5, 1e6, 5e6} (280 modes) the
    participation (effective inertias) sums to 1, names lambda, its argmax is the label, and
    the labels are the reduced model's, mode by mode (at mu = 60, 10 m/s, 1e6 N one mixed pair
    is psi here and delta there: the effective inertias differ from I_psi, I_delta)."""
    for model in (mb0, mb24):
        for V in (1.0, 10.0, 40.0, 100.0, 300.0):
            for Fz in (1e5, 4e5, 1e6, 5e6):
                la = linear_analysis(model, V, Fz)
                red = reduced_linear(model.params, V, Fz)
                for m in la.modes:
                    assert set(m.participation) == {"psi", "delta", "beta", "lambda"}
                    assert sum(m.participation.values()) == pytest.approx(1.0, abs=1e-12)
                    assert m.dominant_dof == max(m.participation, key=m.participation.get)
                assert [m.dominant_dof for m in la.modes] == [m.dominant_dof for m in red.modes]
    la = linear_analysis(mb0, 40.0, 2e5)
    assert la.modes[-1].eigenvalue.real == pytest.approx(-141.04, abs=0.01)
    assert la.modes[-1].dominant_dof == "lambda" and la.modes[-1].participation["lambda"] > 0.99

def test_fig7_point_psi_eigenvalue(mb0: GearModel) -> None:
    s = linear_analysis(mb0, 40.0, 2e5).leading().eigenvalue   # docs/multibody.md
    assert s.real == pytest.approx(2.19600, abs=5e-6)
    assert s.imag == pytest.approx(73.96259, abs=5e-6)


def _lagrangian_jacobian(x: np.ndarray, p: Parameters, V: float, Fz: float) -> np.ndarray:
    h = np.array([1e-6] * 3 + [1e-4] * 3 + [1e-8])
    return np.column_stack([(_lagrangian_rhs((x + hj * e)[None], p, V, Fz)[0]
                             - _lagrangian_rhs((x - hj * e)[None], p, V, Fz)[0]) / (2 * hj)
                            for hj, e in zip(h, np.eye(7))])


@pytest.mark.parametrize("V, Fz", [(10.0, 1e5), (40.0, 2e5), (30.0, 5e5)])
def test_eigenvalues_mu24_paper_and_lagrangian_reduced_model(mb24: GearModel, V: float,
                                                            Fz: float) -> None:
    """mu = 24 deg: the paper's equations differ from the multibody model by 1e-5 to 1e-3
    relative (measured 4e-5 to 6e-4: O(delta) terms with delta = -1e-3 to -3e-3 rad); the
    Lagrangian reduced model agrees to 1e-9 (its Jacobian here is a central difference,
    ~1e-10)."""
    p = Parameters(mu=24.0)
    la = linear_analysis(mb24, V, Fz)
    red = reduced_linear(p, V, Fz)
    d_paper = _match(la.eigenvalues, red.eigenvalues)
    assert 1e-5 < d_paper < 1e-3
    xe = fsolve(lambda z: _lagrangian_rhs(z[None], p, V, Fz)[0], red.equilibrium.x,
                xtol=1e-12)
    np.testing.assert_allclose(la.equilibrium.x, xe, rtol=1e-9, atol=1e-14)
    assert _match(la.eigenvalues, np.linalg.eigvals(_lagrangian_jacobian(xe, p, V, Fz))) < 1e-9


# ------------------------------------------------------------------------ continuation
@pytest.fixture(scope="module")
def scan0_4e5() -> tuple:
    p = Parameters(mu=0.0)
    return hopf_points(p, 4e5, problem=MultibodyProblem(p)), reduced_hopf_points(p, 4e5)


def test_hopf_points_mu0_match_reduced_model(scan0_4e5) -> None:
    """mu = 0, Fz = 4e5 N (Fig. 9b): the five Hopf points of the multibody model through the
    engine equal the paper's to 1e-10 in V and frequency (the same linearisation; measured
    6e-15). Their first Lyapunov coefficients differ by 0.1-0.5 % (measured): l1 depends on
    second and third derivatives, where the paper drops the O(delta) inertial terms the
    Lagrangian multibody model has; all stay supercritical."""
    mb, red = scan0_4e5
    assert mb.status == "completed"
    assert len(mb.hopf) == len(red.hopf) == 5
    for a, b in zip(mb.hopf, red.hopf):
        assert a.param == pytest.approx(b.param, rel=1e-10)
        assert a.freq_hz == pytest.approx(b.freq_hz, rel=1e-10)
        assert a.criticality == b.criticality == "supercritical"
        assert 1e-4 < abs(a.lyapunov / b.lyapunov - 1.0) < 1e-2
        assert a.dominant_dof == b.dominant_dof and a.mode_family == b.mode_family
    assert [round(h.param, 4) for h in mb.hopf] == [1.2145, 3.1081, 7.9270, 214.5989,
                                                     332.6383]


def _lagrangian_problem(p: Parameters, mb: MultibodyProblem):
    """The Lagrangian reduced model as an engine problem, with a fourth-order difference
    Jacobian (steps 1e-3 rad, 1e-5 m; exact central differences along the rates, in which the
    right-hand side is quadratic)."""
    from continuation import FunctionProblem

    def f(X, q):
        return _lagrangian_rhs(np.atleast_2d(X), p, float(q[0]), float(q[1]))

    def jac(X, q):
        X = np.atleast_2d(X)
        J = np.empty((X.shape[0], 7, 7))
        for j, h in enumerate((1e-3, 1e-3, 1e-3, 1.0, 1.0, 1.0, 1e-5)):
            e = np.zeros(7)
            e[j] = h
            if 3 <= j <= 5:
                J[:, :, j] = (f(X + e, q) - f(X - e, q)) / (2 * h)
            else:
                J[:, :, j] = (8 * (f(X + e, q) - f(X - e, q))
                              - (f(X + 2 * e, q) - f(X - 2 * e, q))) / (12 * h)
        return J

    return FunctionProblem(f, 7, mb.param_names, mb.p0, jac=jac, vectorized=True)


def test_lyapunov_coefficient_is_the_lagrangian_models() -> None:
    """The first Lyapunov coefficient of the multibody model at the delta-shimmy Hopf point
    of Fig. 9b (V = 7.927 m/s) equals that of the Lagrangian reduced model (its own
    difference Jacobian) to 1e-4 (measured 2.6e-5). l1 is a small difference of third
    derivatives: with the engine's default step the helper's value still moves by 2e-3
    between step scales 0.3 and 3 (the multibody value by 1.3e-5), so the helper is evaluated
    at scale 3 (truncation ~1e-5). The paper's equations give 0.33 % more (measured)."""
    from continuation import first_lyapunov_coefficient

    p = Parameters(mu=0.0)
    mb = MultibodyProblem(p)
    h = hopf_points(p, 4e5, 7.0, 9.0, problem=mb).hopf[0]
    q = mb.with_values(V=h.param, Fz=4e5)
    l1 = first_lyapunov_coefficient(_lagrangian_problem(p, mb), h.x, q, h.omega, h.q, 3.0)
    assert h.lyapunov == pytest.approx(l1, rel=1e-4)
    paper = reduced_hopf_points(p, 4e5, 7.0, 9.0).hopf[0]
    assert paper.lyapunov / h.lyapunov - 1.0 == pytest.approx(3.3e-3, abs=5e-4)


def test_fig9b_torus_points_lagrangian_and_paper() -> None:
    """mu = 0, Fz = 4e5 N: the torus points bounding the bistable interval of Fig. 9b, on the
    multibody model, continued (downwards in V, over a window of 0.04 and 0.015 m/s) from the
    paper model's torus orbits. Psi-shimmy branch: 205.6777 against the paper's 205.6864
    (4e-5, asserted < 1e-4); delta-shimmy branch: 20.0216 against 20.0460 (1.2e-3: on that
    orbit delta is not small and the O(delta) terms of the paper's equations show; asserted
    between 5e-4 and 5e-3) - and both against the Lagrangian reduced model's to 3e-13
    (measured; asserted 1e-6)."""
    p = Parameters(mu=0.0)
    prob = MLGProblem(p)
    trs = []
    for h, v_end in zip(reduced_hopf_points(p, 4e5).hopf[1:3], (210.0, 25.0)):
        st = ContinuationSettings(ds=0.05, ds_min=1e-8, ds_max=3.0, p_min=0.05, p_max=v_end)
        trs += continuation(h, settings=st, problem=prob).points("TR")
    trs.sort(key=lambda s: s.param)
    assert [round(s.param, 4) for s in trs] == [20.0460, 205.6864]
    mb = MultibodyProblem(p)
    found = {}
    for name, model in (("mb", mb), ("lag", _lagrangian_problem(p, mb))):
        for s, width in zip(trs, (0.04, 0.015)):
            st = ContinuationSettings(ds=-0.5 * width, ds_max=width, p_min=s.param - width,
                                      p_max=s.param + width)
            tr = continuation(s, settings=st, direction=-1, problem=model).points("TR")
            assert len(tr) == 1, (name, s.param)
            found[name, round(s.param)] = tr[0].param
    assert abs(found["mb", 206] / trs[1].param - 1.0) < 1e-4
    assert 5e-4 < abs(found["mb", 20] / trs[0].param - 1.0) < 5e-3
    assert found["mb", 20] == pytest.approx(found["lag", 20], rel=1e-6)
    assert found["mb", 206] == pytest.approx(found["lag", 206], rel=1e-6)
    assert [round(found["mb", k], 4) for k in (20, 206)] == [20.0216, 205.6777]


def test_periodic_orbit_from_continuation_matches_simulation(mb0: GearModel) -> None:
    """The psi-shimmy orbit of Fig. 7 (mu = 0, V = 40 m/s, Fz = 2e5 N), corrected by
    collocation on the multibody problem from a multibody simulation, and a multibody
    simulation started on it (RK44 at 0.5 ms) agree in period and psi amplitude to 1e-3
    (measured 1e-6 and 2e-5: RK4 phase error and the zero-crossing estimate)."""
    from continuation import OrbitGuess

    mb = MultibodyProblem(Parameters(mu=0.0), models={mb0.key: mb0})
    q = mb.with_values(V=40.0, Fz=2e5)
    run = simulate(mb0, 40.0, 2e5, 20.0, init={"psi": 1.0}, sample_rate=1000.0, step=1e-3)
    m = run.t >= 16.0
    guess = OrbitGuess.from_samples(mb, run.t[m], run.x[m], q, "V")
    br = continuation(guess, settings=ContinuationSettings(ds=0.01, ds_max=0.01, max_steps=1))
    T = float(br.period[0])
    psi_amp = float(br.observable("psi", "amp")[0])
    assert br.dominant_dof[0] == "psi" and br.stable[0]
    _, X = br.orbit(0, 8)
    sim = simulate(mb0, 40.0, 2e5, 3.0, x0=X[0], init={}, sample_rate=2000.0, step=5e-4)
    ss = sim.window(1.0, 3.0)
    t_up = _upward_crossings(sim.t, sim.x[:, 0] - np.mean(sim.x[:, 0]))
    assert np.mean(np.diff(t_up)) == pytest.approx(T, rel=1e-3)
    assert ss.psi_amplitude_deg == pytest.approx(psi_amp, rel=1e-3)
    assert psi_amp == pytest.approx(8.98, abs=0.01)


def _upward_crossings(t: np.ndarray, s: np.ndarray) -> np.ndarray:
    i = np.where((s[:-1] < 0) & (s[1:] >= 0))[0]
    return t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])


@pytest.mark.slow
def test_hopf_points_mu24_paper_and_lagrangian(mb24: GearModel) -> None:
    """mu = 24 deg, Fz = 5e5 N (Fig. 13): the multibody Hopf points are 0.4-2 % from the
    paper's equations (the O(delta) terms move slow crossings) and within 1e-7 of the
    Lagrangian reduced model's (grid + Brent on its eigenvalues, xtol 1e-9 m/s)."""
    p = Parameters(mu=24.0)
    Fz = 5e5

    def lagrangian_pairs(V: float) -> np.ndarray:
        x0 = reduced_linear(p, V, Fz).equilibrium.x
        xe = fsolve(lambda z: _lagrangian_rhs(z[None], p, V, Fz)[0], x0, xtol=1e-12)
        ev = np.linalg.eigvals(_lagrangian_jacobian(xe, p, V, Fz))
        return ev[ev.imag > 1e-6]

    mb = hopf_points(p, Fz, problem=MultibodyProblem(p)).hopf
    paper = reduced_hopf_points(p, Fz).hopf
    lag = hopf_crossings(lagrangian_pairs, 0.05, 350.0, 60, 1e-9)
    assert len(mb) == len(paper) == len(lag) == 3
    for a, b, c in zip(mb, paper, lag):
        assert 1e-3 < abs(a.param / b.param - 1.0) < 0.05
        assert a.param == pytest.approx(c[0], rel=1e-7)


# ------------------------------------------------------------------------ time simulation
def test_fig7_limit_cycle_amplitude_and_frequency(mb0: GearModel) -> None:
    """V = 40 m/s, Fz = 2e5 N, psi + 1 deg: the stable psi-shimmy of Fig. 7 agrees with the
    reduced model's to 1e-3 in amplitude and 1e-4 in frequency (measured 1e-4 and 6e-6 at the
    default RK44 step: its phase error)."""
    p = Parameters(mu=0.0)
    r = simulate(mb0, 40.0, 2e5, 30.0)
    assert isinstance(r, SimulationResult) and r.model == "multibody/matched"
    assert r.x.shape[1] == 7 and r.stats.status == "success"
    ref = reduced_simulate(p, 40.0, 2e5, 30.0).steady_state()
    ss = r.steady_state()
    assert ss.dominant_dof == "psi"
    assert ss.psi_amplitude_deg == pytest.approx(ref.psi_amplitude_deg, rel=1e-3)
    assert ss.dominant_freq_hz["psi"] == pytest.approx(ref.dominant_freq_hz["psi"], rel=1e-4)
    assert ss.psi_amplitude_deg == pytest.approx(8.98, abs=0.01)
    assert ss.dominant_freq_hz["psi"] == pytest.approx(10.61, abs=0.02)


@pytest.mark.slow
def test_fig14_shimmy_sequence(mb24: GearModel) -> None:
    """Fig. 14 (mu = 24 deg, V = 30 m/s, Fz = 5e5 N, psi + 10 deg, impulses of 10 kN m s on
    delta at 20 s and 4 kN m s on beta at 40 s): the multibody model switches psi -> delta ->
    beta shimmy like the reduced model, window frequencies within 0.2 % (measured 0.12 %) and
    the dominant amplitudes within about twice their measured differences (psi 0.37 %, delta~
    0.19 %, beta~ 1.55 %)."""
    p = Parameters(mu=24.0)
    imps = (Impulse("delta", 20.0, 1e4), Impulse("beta", 40.0, 4e3))
    r = simulate(mb24, 30.0, 5e5, 60.0, init={"psi": 10.0}, impulses=imps)
    ref = reduced_simulate(p, 30.0, 5e5, 60.0, init={"psi": 10.0}, impulses=imps)
    for (a, b), kind, key, tol in (((15.0, 20.0), "psi", "psi_amplitude_deg", 1e-2),
                                   ((35.0, 40.0), "delta", "delta_tilde_amplitude_mm", 5e-3),
                                   ((55.0, 60.0), "beta", "beta_tilde_amplitude_mm", 3e-2)):
        w, wr = r.window(a, b), ref.window(a, b)
        assert w.dominant_dof == wr.dominant_dof == kind
        assert w.dominant_freq_hz["psi"] == pytest.approx(wr.dominant_freq_hz["psi"], rel=2e-3)
        assert getattr(w, key) == pytest.approx(getattr(wr, key), rel=tol)


@pytest.mark.parametrize("mu, tol", [(0.0, 5e-4), (24.0, 3e-3)])
def test_impulses_follow_the_reduced_model(mu: float, tol: float) -> None:
    """Small impulses on delta, beta and psi at a stable straight-rolling point: the
    generalised moments reach the joints as C^T M, and the response matches the reduced
    model's. Measured: 2e-4 (mu = 0) and 1.6e-3 (mu = 24 deg, where the linearisations
    differ by ~2e-4) of each signal's peak; RK44 at 0.5 ms (at the default 2.5 ms the phase
    error of RK4 adds ~0.3 % per second at 16 Hz). Outputs are sampled at the same times
    (linear interpolation between 2.5 ms samples would itself cost ~1 %)."""
    p = Parameters(mu=mu)
    m = GearModel(p)
    imps = (Impulse("delta", 0.1, 100.0), Impulse("beta", 0.5, 40.0), Impulse("psi", 0.8, 5.0))
    init = {"psi": 0.0}
    r = simulate(m, 100.0, 1e5, 1.2, init=init, impulses=imps, sample_rate=400.0, step=5e-4)
    ref = reduced_simulate(p, 100.0, 1e5, 1.2, init=init, impulses=imps, sample_rate=400.0)
    assert r.impulses == imps
    np.testing.assert_allclose(r.t, ref.t, atol=1e-9)
    for k in range(7):
        dev = ref.x[:, k] - ref.x[0, k]
        assert np.max(np.abs(dev)) > 0, k
        assert np.max(np.abs(r.x[:, k] - ref.x[:, k])) < tol * np.max(np.abs(dev)), k
    assert np.max(np.abs(ref.x[:, 1])) > 5e-4  # the delta impulse moved delta


@pytest.mark.parametrize("mass, gyro", [("matched", False), ("physical", False),
                                        ("physical", True)])
def test_free_undamped_unloaded_gear_conserves_energy(mass: str, gyro: bool) -> None:
    """No ground, no damping, large initial rates, skewed geometry (mu = 24, rho = 5 deg):
    kinetic energy (Exudyn's mass matrix, spinning wheels included) plus spring energy is
    conserved up to RK4's own dissipation, which falls as h^5 (measured drift over 1 s:
    8e-9 matched, 2.5e-7 physical at 0.25 ms; 1000 times more at 1 ms)."""
    p = Parameters(mu=24.0, rho=5.0, c_psi=0.0, c_delta=0.0, c_beta=0.0)
    m = GearModel(p, mass=mass, gyroscopic=gyro)
    m.tyre.ground = False
    y0 = np.array([0.05, 0.02, -0.03, 3.0, -2.0, 1.5, 0.0])
    e_spin = m.masses.wheel_polar_inertia * m.spin_rate() ** 2  # both wheels, 2 * J W^2 / 2

    def drift(step: float) -> tuple[float, float, SimulationResult]:
        r = simulate(m, 40.0, 0.0, 1.0, x0=y0, init={}, sample_rate=100.0, step=step)
        # full_state keeps the absolute spin rate, as the free bearings do in the run
        E = np.array([m.kinetic_energy(m.full_state(y)) + m.potential_energy(m.full_state(y))
                      for y in r.x])
        osc = E[0] - e_spin
        return float(np.max(np.abs(E - E[0])) / osc), osc, r

    d_fine, osc, r = drift(2.5e-4)
    assert osc > 1000.0
    assert d_fine < 1e-6
    d_coarse, _, _ = drift(1e-3)
    assert d_coarse / d_fine > 300.0  # ~4^5: the integrator, not the model, loses energy
    assert np.ptp(r.x[:, 0]) > 0.05   # the motion is not trivial


def test_damping_dissipates_energy() -> None:
    p = Parameters(mu=24.0)
    m = GearModel(p)
    m.tyre.ground = False
    r = simulate(m, 40.0, 0.0, 1.0, x0=np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
                 init={})
    e = [m.kinetic_energy(m.full_state(y)) + m.potential_energy(m.full_state(y))
         for y in (r.x[0], r.x[-1])]
    assert e[1] < 0.2 * e[0]


def test_gyroscopic_switch_changes_the_modes() -> None:
    p = Parameters(mu=0.0)
    off = linear_analysis(GearModel(p), 80.0, 2e5)
    on_model = GearModel(p, gyroscopic=True)
    on = linear_analysis(on_model, 80.0, 2e5)
    assert on.equilibrium.x_full[8] == pytest.approx(80.0 / p.r, rel=1e-12)  # spin V/r
    assert _match(on.eigenvalues, off.eigenvalues) > 1e-3  # spinning wheels couple the DoFs
    slow = linear_analysis(on_model, 0.5, 2e5)
    ref = linear_analysis(GearModel(p), 0.5, 2e5)
    assert _match(slow.eigenvalues, ref.eigenvalues) < 1e-3  # vanishes as V -> 0


# ------------------------------------------------------------------------ interface, errors
def test_backend_json_has_the_reduced_keys() -> None:
    be = MultibodyBackend()
    p = Parameters(mu=0.0)
    d = be.linear(p, 40.0, 2e5).to_dict()
    ref = reduced_linear(p, 40.0, 2e5).to_dict()
    assert set(d) == set(ref)
    assert len(d["equilibrium"]) == 7
    assert [set(e) for e in d["eigenvalues"]] == [set(e) for e in ref["eigenvalues"]]
    re = [e["re"] for e in d["eigenvalues"]]
    assert re == sorted(re, reverse=True)
    # the system is built once per geometry and reused across V, Fz and stiffness
    m1 = be.model(p)
    be.linear(p.replace(k_psi=4e5), 60.0, 3e5)
    assert be.model(p) is m1
    assert be.model(p.replace(mu=10.0)) is not m1
    scan = hopf_points(p, 2e5, 0.05, 350.0, model=be)  # the studies take the model
    assert isinstance(scan, HopfScan) and scan.status == "completed"
    hp = scan.hopf
    assert isinstance(hp[0], HopfPoint)       # the engine's type, as for the reduced model
    assert [round(h.param, 4) for h in hp] == [4.4775, 128.3519]
    assert hp[0].criticality == "supercritical" and hp[0].dominant_dof == "psi"
    assert be.problem(p).model_at(be.problem(p).p0) is m1


def test_cli_linear_multibody_json() -> None:
    out = subprocess.run([sys.executable, "-m", "mlg_shimmy.cli", "linear", "--model",
                          "multibody", "--mu", "0", "--v", "40", "--fz", "2e5", "--json"],
                         check=False, capture_output=True, text=True, timeout=120,
                         cwd=str(Path(__file__).resolve().parents[1]))
    assert out.returncode == 0, out.stderr
    import json
    d = json.loads(out.stdout)
    assert d["eigenvalues"][0]["re"] == pytest.approx(2.196, abs=1e-3)
    assert d["eigenvalues"][0]["dominant_dof"] == "psi"


def test_bad_inputs_name_the_parameter(mb0: GearModel) -> None:
    p = Parameters()
    with pytest.raises(ParameterError, match="mass"):
        GearModel(p, mass="heavy")
    with pytest.raises(ParameterError, match="aligning"):
        GearModel(p, aligning="nowhere")
    with pytest.raises(ParameterError, match="projection"):
        GearModel(p, projection="magic")
    with pytest.raises(ParameterError, match="V"):
        linear_analysis(mb0, 0.0, 2e5)
    with pytest.raises(ParameterError, match="Fz"):
        linear_analysis(mb0, 40.0, -1.0)
    with pytest.raises(ParameterError, match="t_end"):
        simulate(mb0, 40.0, 2e5, -1.0)
    with pytest.raises(ParameterError, match="initial offset"):
        simulate(mb0, 40.0, 2e5, 0.1, init={"gamma": 1.0})
    with pytest.raises(ParameterError, match="mu"):
        mb0.set_parameters(p.replace(mu=30.0))
    with pytest.raises(ParameterError, match="V window"):
        hopf_points(p, 2e5, v_min=10.0, v_max=5.0, model=MultibodyModel())
    with pytest.raises(ParameterError, match="V"):
        MultibodyProblem(p).check_parameters(np.r_[-1.0, MultibodyProblem(p).p0[1:]])
    with pytest.raises(ParameterError, match="mass"):
        MultibodyBackend(mass="heavy")


def test_reduced_jacobian_is_in_reduced_coordinates(mb24: GearModel) -> None:
    """psi is the wheel twist: at mu = 24 deg a pure beta rotation with psi_s = beta sin p
    leaves psi = 0 (the reduced coordinates of the full state built from it)."""
    y = np.array([0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0])
    x = mb24.full_state(y)
    assert x[2] == pytest.approx(0.01 * mb24.geometry.sin_p, rel=1e-14)
    np.testing.assert_allclose(mb24.reduced_state(x), y, atol=1e-16)
    mb24.set_operating_point(40.0, 2e5)
    J = reduced_jacobian(mb24, mb24.full_state(np.zeros(7)))
    np.testing.assert_allclose(J[:3, 3:6], np.eye(3), atol=1e-9)


def test_interrupt_in_the_tyre_user_function_gives_a_partial_run(mb0: GearModel) -> None:
    # SIGINT during the integration lands, almost always, in the tyre force (an Exudyn user
    # function), which Exudyn turns into a ModelError raised from the KeyboardInterrupt: the
    # run ends as interrupted with the samples so far, and nothing is printed
    import os
    import signal
    import threading

    from continuation.interrupt import InterruptScope

    simulate(mb0, 40.0, 2e5, 0.05)                    # warm: the timer hits the integration
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    with InterruptScope() as scope:
        timer.start()
        run = simulate(mb0, 40.0, 2e5, 300.0)
    timer.join()
    assert scope.interrupted
    assert run.status == "interrupted" and 0.0 < run.t[-1] < 300.0
    assert np.all(np.isfinite(run.x)) and run.x.shape == (run.t.size, 7)


def test_mode_families_lost_on_the_way_to_zero_load_say_so(mb24: GearModel) -> None:
    # the reduced model's case (tests/test_linear.py): mu = 24 deg, V = 40 m/s, straight
    # rolling in Fz folds near 2.2e6 N, so the modes at 3e6 N cannot be followed to Fz = 0;
    # the multibody model gives the same clear ConvergenceError, not Newton's bare one, and
    # leaves its operating point where it was asked
    from multibody.linear import linear_analysis, mode_families
    from reduced_model.errors import ConvergenceError

    la = linear_analysis(mb24, 40.0, 3e6)
    with pytest.raises(ConvergenceError, match=r"mode families are unknown.*lost at V = 40 "
                                               r"m/s, Fz = 2\.2e\+06 N") as exc:
        mode_families(mb24, 40.0, 3e6, la.eigenvalues)
    assert exc.value.where == "V = 40 m/s, Fz = 3e+06 N"
    assert (mb24.V, mb24.Fz) == (40.0, 3e6)
    # a load that can be followed still gets its families
    assert mode_families(mb24, 40.0, 1e6, linear_analysis(mb24, 40.0, 1e6).eigenvalues) == [
        "psi", "psi", "beta", "beta", "delta", "delta", "lambda"]
