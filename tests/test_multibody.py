"""The Exudyn multibody model against physics and against the reduced model.

Tolerances and why they are not zero
-------------------------------------
* mu = 0 (p = 0): the two models are the same mechanics; eigenvalues agree to ~1e-8 relative,
  the finite-difference noise of the multibody Jacobian (central differences, FD_STEPS).
  Asserted: 1e-6.
* mu = 24 deg: the reduced model's equations (2.1)-(2.3), (2.9) treat the twist rate as
  omega . u_psi in the inertia and in M_beta but the twist angle as psi + beta sin p in the
  springs; the two differ by O(delta) beta' and the straight-rolling state has delta ~ -1e-3
  rad, so the reduced model's linearisation carries O(1e-3) coupling terms the Lagrangian
  multibody model does not. Eigenvalues differ by ~2e-4 relative (asserted: 1e-3). A
  reduced model made consistent (M_beta = M_beta* + sin p M_psi and the kinetic energy
  I_psi (psi' + (u_beta . u_psi + sin p) beta')^2 / 2) agrees with the multibody model to
  ~2e-8 (asserted: 1e-6), which pins the difference on that inconsistency.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import fsolve

from multibody import GearModel, MultibodyBackend, linear_analysis, simulate
from multibody.linear import effective_inertia, hopf_crossings, hopf_points, reduced_jacobian
from multibody.tyre import aligning_moment_scalar, lateral_force_scalar
from reduced_model import Impulse, Parameters, SimulationResult
from reduced_model import linear_analysis as reduced_linear
from reduced_model import simulate as reduced_simulate
from reduced_model.errors import ParameterError
from reduced_model.geometry import Geometry
from reduced_model.reference import reference_moments
from reduced_model.tire import aligning_moment, lateral_force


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
    np.testing.assert_allclose(inertia, [p.I_psi, p.I_delta, p.I_beta * cos2p], rtol=1e-7)


def test_uncoupled_frequencies_of_the_free_undamped_gear() -> None:
    """No ground, no damping, mu = 0: the eigenvalues of the multibody gear are the uncoupled
    oscillators of Table 1, 9.81, 16.05 and 13.63 Hz (paper), to 0.5 %."""
    p = Parameters(mu=0.0, phi0=0.0, c_psi=0.0, c_delta=0.0, c_beta=0.0)
    m = GearModel(p)
    m.tyre.ground = False
    la = linear_analysis(m, 40.0, 0.0)
    f = {md.dominant_dof: md.freq_hz for md in la.oscillatory_modes()}
    for dof, paper in (("psi", 9.81), ("delta", 16.05), ("beta", 13.63)):
        assert f[dof] == pytest.approx(paper, rel=5e-3)
        exact = math.sqrt(getattr(p, f"k_{dof}") / getattr(p, f"I_{dof}")) / (2 * math.pi)
        assert f[dof] == pytest.approx(exact, rel=1e-6)
    assert all(abs(md.growth_rate) < 1e-6 for md in la.oscillatory_modes())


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


# ------------------------------------------------------------------------ linearisation
@pytest.mark.parametrize("V, Fz", [(10.0, 1e5), (40.0, 2e5), (100.0, 4e5), (250.0, 6e5)])
def test_eigenvalues_match_reduced_model_mu0(mb0: GearModel, V: float, Fz: float) -> None:
    la = linear_analysis(mb0, V, Fz)
    red = reduced_linear(Parameters(mu=0.0), V, Fz)
    assert _match(la.eigenvalues, red.eigenvalues) < 1e-6
    np.testing.assert_allclose(la.equilibrium.x, red.equilibrium.x, atol=1e-10)
    assert la.stable == red.stable
    assert [m.dominant_dof for m in la.modes] == [m.dominant_dof for m in red.modes]


def test_fig7_point_psi_eigenvalue(mb0: GearModel) -> None:
    s = linear_analysis(mb0, 40.0, 2e5).leading().eigenvalue
    assert s.real == pytest.approx(2.196, abs=5e-4)
    assert s.imag == pytest.approx(73.96, abs=5e-3)


def _consistent_reduced_rhs(x: np.ndarray, geom: Geometry, V: float, Fz: float) -> np.ndarray:
    """The reduced model with M_beta = M_beta* + sin p M_psi and the kinetic energy of a
    holonomic twist psi = psi_s - beta sin p (see module docstring)."""
    prm = geom.params
    psi, delta, beta, dpsi, ddelta, dbeta, _ = x
    conf = geom.configuration(psi, delta, beta)
    sp = geom.sin_p
    cc = float(conf.u_beta @ conf.u_psi) + sp
    mom = reference_moments(x, geom, V, Fz)
    F = np.array([
        mom["M_psi"] - prm.c_psi * (dpsi + dbeta * sp) - prm.k_psi * (psi + beta * sp),
        mom["M_delta"] - prm.c_delta * ddelta - prm.k_delta * delta,
        mom["M_beta_star"] + sp * mom["M_psi"] - (prm.c_beta + prm.c_psi * sp * sp) * dbeta
        - prm.c_psi * sp * dpsi - (prm.k_beta + prm.k_psi * sp * sp) * beta
        - prm.k_psi * sp * psi])
    M = np.array([[prm.I_psi, 0.0, prm.I_psi * cc], [0.0, prm.I_delta, 0.0],
                  [prm.I_psi * cc, 0.0, prm.I_beta * (1 - sp * sp) + prm.I_psi * cc ** 2]])
    acc = np.linalg.solve(M, F)
    return np.array([dpsi, ddelta, dbeta, *acc, mom["lambda_rate"]])


@pytest.mark.parametrize("V, Fz", [(10.0, 1e5), (40.0, 2e5), (100.0, 4e5)])
def test_eigenvalues_mu24_paper_and_consistent_reduced_model(mb24: GearModel, V: float,
                                                             Fz: float) -> None:
    p = Parameters(mu=24.0)
    la = linear_analysis(mb24, V, Fz)
    red = reduced_linear(p, V, Fz)
    d_paper = _match(la.eigenvalues, red.eigenvalues)
    assert 1e-6 < d_paper < 1e-3
    geom = Geometry.from_parameters(p)
    xe = fsolve(lambda z: _consistent_reduced_rhs(z, geom, V, Fz), red.equilibrium.x,
                xtol=1e-13)
    h = np.array([1e-7] * 6 + [1e-8])
    J = np.column_stack([(_consistent_reduced_rhs(xe + hj * e, geom, V, Fz)
                          - _consistent_reduced_rhs(xe - hj * e, geom, V, Fz)) / (2 * hj)
                         for hj, e in zip(h, np.eye(7))])
    assert _match(la.eigenvalues, np.linalg.eigvals(J)) < 1e-6
    np.testing.assert_allclose(la.equilibrium.x, xe, rtol=1e-6, atol=1e-12)


def _reduced_hopf(p: Parameters, Fz: float) -> list[tuple[float, complex, str]]:
    def pairs(V: float) -> np.ndarray:
        return np.array([m.eigenvalue for m in reduced_linear(p, V, Fz).oscillatory_modes()])
    return hopf_crossings(pairs, 0.05, 350.0, 60, 1e-8)


@pytest.mark.parametrize("Fz", [2e5, 4e5])
def test_hopf_points_mu0_match_reduced_model(mb0: GearModel, Fz: float) -> None:
    mb = hopf_points(mb0, Fz)
    red = _reduced_hopf(Parameters(mu=0.0), Fz)
    assert len(mb) == len(red) >= 2
    for h, (v, s, direction) in zip(mb, red):
        assert h.v == pytest.approx(v, rel=1e-2)      # issue: 1 %; measured ~1e-7
        assert h.v == pytest.approx(v, rel=1e-5)
        assert h.freq_hz == pytest.approx(abs(s.imag) / (2 * math.pi), rel=1e-4)
        assert h.direction == direction
    if Fz == 2e5:  # the psi-shimmy window of Fig. 9(a)
        assert [round(h.v, 2) for h in mb] == [4.48, 128.35]


@pytest.mark.slow
def test_hopf_points_mu24_explained_by_the_consistent_reduced_model(mb24: GearModel) -> None:
    """mu = 24 deg, Fz = 5e5 N (Fig. 13): the multibody Hopf points are within 5 % of the
    paper's equations (measured 0.4-2 %: the O(delta) inconsistency of the module docstring
    moves slow crossings) and within 1e-3 of the consistent reduced model (measured 7e-5)."""
    p = Parameters(mu=24.0)
    Fz = 5e5
    geom = Geometry.from_parameters(p)
    h = np.array([1e-7] * 6 + [1e-8])

    def consistent_pairs(V: float) -> np.ndarray:
        x0 = reduced_linear(p, V, Fz).equilibrium.x
        xe = fsolve(lambda z: _consistent_reduced_rhs(z, geom, V, Fz), x0, xtol=1e-13)
        J = np.column_stack([(_consistent_reduced_rhs(xe + hj * e, geom, V, Fz)
                              - _consistent_reduced_rhs(xe - hj * e, geom, V, Fz)) / (2 * hj)
                             for hj, e in zip(h, np.eye(7))])
        ev = np.linalg.eigvals(J)
        return ev[ev.imag > 1e-6]

    mb = hopf_points(mb24, Fz)
    paper = _reduced_hopf(p, Fz)
    consistent = hopf_crossings(consistent_pairs, 0.05, 350.0, 60, 1e-8)
    assert len(mb) == len(paper) == len(consistent) == 3
    for a, b, c in zip(mb, paper, consistent):
        assert a.v == pytest.approx(b[0], rel=0.05)
        assert a.v == pytest.approx(c[0], rel=1e-3)
    assert max(abs(a.v - b[0]) / b[0] for a, b in zip(mb, paper)) > 1e-3


# ------------------------------------------------------------------------ time simulation
def test_fig7_limit_cycle_amplitude_and_frequency(mb0: GearModel) -> None:
    """V = 40 m/s, Fz = 2e5 N, psi + 1 deg: the stable psi-shimmy of Fig. 7. Issue: within
    5 % of the reduced model; measured: amplitude 6e-6, frequency 1e-6 relative."""
    p = Parameters(mu=0.0)
    r = simulate(mb0, 40.0, 2e5, 30.0)
    assert isinstance(r, SimulationResult) and r.model == "multibody/matched"
    assert r.x.shape[1] == 7 and r.stats.status == "success"
    ref = reduced_simulate(p, 40.0, 2e5, 30.0).steady_state()
    ss = r.steady_state()
    assert ss.shimmy_type == "psi"
    assert ss.psi_amplitude_deg == pytest.approx(ref.psi_amplitude_deg, rel=0.05)
    assert ss.dominant_freq_hz["psi"] == pytest.approx(ref.dominant_freq_hz["psi"], rel=0.05)
    assert ss.psi_amplitude_deg == pytest.approx(ref.psi_amplitude_deg, rel=1e-3)
    assert ss.dominant_freq_hz["psi"] == pytest.approx(ref.dominant_freq_hz["psi"], rel=1e-4)
    assert ss.psi_amplitude_deg == pytest.approx(8.98, abs=0.01)
    assert ss.dominant_freq_hz["psi"] == pytest.approx(10.61, abs=0.02)


@pytest.mark.slow
def test_fig14_shimmy_sequence(mb24: GearModel) -> None:
    """Fig. 14 (mu = 24 deg, V = 30 m/s, Fz = 5e5 N, psi + 10 deg, impulses of 10 kN m s on
    delta at 20 s and 4 kN m s on beta at 40 s): the multibody model switches psi -> delta ->
    beta shimmy like the reduced model, window frequencies within 0.2 % (measured 0.12 %) and
    the dominant amplitudes within 5 % (measured 0.4-3 %)."""
    p = Parameters(mu=24.0)
    imps = (Impulse("delta", 20.0, 1e4), Impulse("beta", 40.0, 4e3))
    r = simulate(mb24, 30.0, 5e5, 60.0, init={"psi": 10.0}, impulses=imps)
    ref = reduced_simulate(p, 30.0, 5e5, 60.0, init={"psi": 10.0}, impulses=imps)
    for (a, b), kind, key in (((15.0, 20.0), "psi", "psi_amplitude_deg"),
                              ((35.0, 40.0), "delta", "delta_tilde_amplitude_mm"),
                              ((55.0, 60.0), "beta", "beta_tilde_amplitude_mm")):
        w, wr = r.window(a, b), ref.window(a, b)
        assert w.shimmy_type == wr.shimmy_type == kind
        assert w.dominant_freq_hz["psi"] == pytest.approx(wr.dominant_freq_hz["psi"], rel=2e-3)
        assert getattr(w, key) == pytest.approx(getattr(wr, key), rel=0.05)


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
    hp = be.hopf(p, 2e5, 0.05, 350.0, False, n_grid=30)  # the CLI passes these positionally
    assert {"v", "freq_hz", "lyapunov", "dominant_dof"} <= set(hp[0])
    assert hp[0]["lyapunov"] is None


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
    with pytest.raises(ParameterError, match="v_max"):
        hopf_points(mb0, 2e5, v_min=10.0, v_max=5.0)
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
