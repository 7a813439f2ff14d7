"""Straight rolling and its eigenvalues."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reduced_model import MLGSystem, Parameters, linear_analysis, straight_rolling
from gear.dof import DOFS, MODE_DOFS, is_real_eigenvalue, tyre_lateral_stiffness
from reduced_model.linear import LinearAnalysis
from reduced_model.reference import reference_moments
from gear.tire import lateral_force


def test_equilibrium_is_not_zero_and_balances_moments(sys_mu0: MLGSystem) -> None:
    eq = straight_rolling(sys_mu0, 40.0, 2e5)
    assert eq.residual < 1e-9
    # mu = 0: symmetric in psi, delta, lambda; beta deflected by the load's moment arm
    assert abs(eq.x[0]) < 1e-14 and abs(eq.x[1]) < 1e-14 and abs(eq.x[6]) < 1e-14
    mom = reference_moments(eq.x, sys_mu0.geometry, 40.0, 2e5)
    assert eq.x[2] == pytest.approx(mom["M_beta"] / 5.5e6, rel=1e-10)
    # first-order statics: Fz acts with lever l = L_beta sin phi0 - e cos phi0 (contact centre
    # ahead of the strut top) and softens the beta spring by Fz * H (H = height of P_beta above
    # the ground); the remaining 1.5 % are the second-order geometric terms
    phi0 = math.radians(3.0)
    lever = 2.5 * math.sin(phi0) - 0.12 * math.cos(phi0)
    H = 2.5 * math.cos(phi0) + 0.12 * math.sin(phi0) + 0.362
    assert eq.x[2] == pytest.approx(2e5 * lever / (5.5e6 - 2e5 * H), rel=0.02)


def test_equilibrium_mu24_all_dofs_deflected(sys_mu24: MLGSystem) -> None:
    eq = straight_rolling(sys_mu24, 30.0, 5e5)
    assert eq.residual < 1e-9
    assert np.all(np.abs(eq.x[[0, 1, 2]]) > 1e-7)
    assert np.all(np.abs(eq.x[3:6]) < 1e-14)


def test_fz_zero_analytic_eigenvalues() -> None:
    # Fz = 0, no rake, mu = 0: tyre forces vanish; psi, beta and lambda decouple exactly:
    # psi: I s^2 + (c_psi + c_lambda / V) s + k = 0;  beta: I s^2 + c s + k = 0;  lambda: -V/L
    p = Parameters(phi0=0.0)
    V = 50.0
    la = linear_analysis(p, V, 0.0)
    ev = la.eigenvalues

    def roots(I: float, c: float, k: float) -> complex:
        return complex(-c / (2 * I), math.sqrt(k / I - (c / (2 * I)) ** 2))

    for s in (roots(p.I_psi, p.c_psi + p.c_lambda / V, p.k_psi), roots(p.I_beta, p.c_beta, p.k_beta),
              complex(-V / p.L, 0.0)):
        assert np.min(np.abs(ev - s)) < 1e-9 * abs(s)
    assert la.leading("psi").freq_hz == pytest.approx(
        math.sqrt(p.k_psi / p.I_psi - ((p.c_psi + p.c_lambda / V) / (2 * p.I_psi)) ** 2)
        / (2 * math.pi), rel=1e-10)


def test_fig7_point_psi_mode_unstable(sys_mu0: MLGSystem) -> None:
    la = linear_analysis(sys_mu0, 40.0, 2e5)
    lead = la.modes[0]
    assert not la.stable
    assert lead.dominant_dof == "psi" and lead.growth_rate > 0
    # the growing psi mode is near the uncoupled torsional frequency, raised by the tyre's
    # aligning stiffness (k_alpha Fz): between 9.81 and sqrt((k_psi + k_alpha Fz)/I_psi)/2pi
    assert 9.81 < lead.freq_hz < math.sqrt((3.8e5 + 2e5) / 100) / (2 * math.pi)
    assert la.modes[-1].dominant_dof == "lambda"
    assert la.modes[-1].eigenvalue.real == pytest.approx(-141.04, abs=0.01)
    re = [m.growth_rate for m in la.modes]
    assert re == sorted(re, reverse=True)
    for m in la.modes:
        assert sum(m.participation.values()) == pytest.approx(1.0, abs=1e-12)


def test_delta_mode_unstable_at_fig8_point(sys_mu0: MLGSystem) -> None:
    la = linear_analysis(sys_mu0, 100.0, 4e5)
    unstable = {m.dominant_dof for m in la.modes if m.growth_rate > 0}
    assert unstable == {"psi", "delta"}
    # the paper's "about 15.5 Hz" (Fig. 8's delta-shimmy response, printed to 0.1 Hz): the
    # linear delta mode there is within half its last digit (measured 15.540 Hz)
    assert la.leading("delta").freq_hz == pytest.approx(15.5, abs=0.05)


def test_linear_roundtrip(tmp_path, sys_mu24: MLGSystem) -> None:
    la = linear_analysis(sys_mu24, 30.0, 5e5)
    la.save(tmp_path / "lin.json")
    back = LinearAnalysis.load(tmp_path / "lin.json")
    np.testing.assert_array_equal(back.eigenvalues, la.eigenvalues)
    np.testing.assert_array_equal(back.equilibrium.x, la.equilibrium.x)
    assert back.equilibrium.params == la.equilibrium.params
    assert back.to_dict() == la.to_dict()


# --------------------------------------------------------------- dominant DoF = argmax
GRID_MU = (0.0, 24.0, 60.0, 90.0)
GRID_V = (1.0, 10.0, 40.0, 100.0, 300.0)
GRID_FZ = (1e5, 4e5, 1e6, 5e6)


def _expected_shares(m, p: Parameters, Fz: float) -> np.ndarray:
    """The rule of docs/model.md (13) written out: squared amplitudes in slip-angle units for
    a real mode, energies with the tyre's lateral spring for an oscillatory one."""
    v = np.abs(m.eigenvector)
    if abs(m.eigenvalue.imag) < 1e-9 * max(1.0, abs(m.eigenvalue)):
        w = np.array([v[0], v[1], v[2], v[6] / p.L]) ** 2
    else:
        s2 = abs(m.eigenvalue) ** 2
        w = np.array([(p.k_psi + p.I_psi * s2) * v[0] ** 2,
                      (p.k_delta + p.I_delta * s2) * v[1] ** 2,
                      (p.k_beta + p.I_beta * s2) * v[2] ** 2,
                      7.0 * p.k_lambda * Fz / p.L * v[6] ** 2])
    return w / w.sum()


def test_labels_are_the_argmax_of_participation_on_grid() -> None:
    """Every mode on mu x V x Fz (80 points, 560 modes): participation names psi, delta, beta
    and lambda, sums to 1, is the measure of docs/model.md (13), and the label is its argmax.
    Oscillatory modes: the tyre's spring is a small share (< 1 %, measured at most 0.36 %)
    and leaves every label as the mechanical energies alone give it."""
    n_real = 0
    for mu in GRID_MU:
        p = Parameters(mu=mu)
        sys_ = MLGSystem(p)
        for V in GRID_V:
            for Fz in GRID_FZ:
                for m in linear_analysis(sys_, V, Fz).modes:
                    part = m.participation
                    assert tuple(part) == MODE_DOFS
                    assert sum(part.values()) == pytest.approx(1.0, abs=1e-12)
                    np.testing.assert_allclose(list(part.values()), _expected_shares(m, p, Fz),
                                               rtol=1e-12, atol=1e-15)
                    assert m.dominant_dof == max(part, key=part.get)
                    if is_real_eigenvalue(m.eigenvalue):
                        n_real += 1
                        continue
                    assert part["lambda"] < 0.01 and m.dominant_dof != "lambda"
                    mech = {d: part[d] for d in DOFS}
                    assert m.dominant_dof == max(mech, key=mech.get)
    assert n_real == 106                 # the rest are 454 modes of 227 oscillatory pairs


def test_tyre_relaxation_mode_is_lambda_by_its_participation(sys_mu0: MLGSystem) -> None:
    """``linear --mu 0 --v 40 --fz 2e5``: the real eigenvalue -141.04 is the tyre mode, and its
    participation says so (amplitude in slip-angle units: lambda / L against the angles)."""
    la = linear_analysis(sys_mu0, 40.0, 2e5)
    (m,) = [m for m in la.modes if is_real_eigenvalue(m.eigenvalue)]
    assert m.eigenvalue.real == pytest.approx(-141.04, abs=0.01)
    assert m.dominant_dof == "lambda" == max(m.participation, key=m.participation.get)
    v = np.abs(m.eigenvector)
    slip = v[6] / sys_mu0.params.L
    assert m.participation["lambda"] == pytest.approx(slip ** 2 / (slip ** 2 + v[0] ** 2
                                                                   + v[1] ** 2 + v[2] ** 2),
                                                      rel=1e-12)
    assert m.participation["lambda"] > 0.99          # measured 0.99264
    # why not energy for a real mode: the tyre's spring holds 4.8 % of the psi term there
    p = sys_mu0.params
    e_psi = (p.k_psi + p.I_psi * abs(m.eigenvalue) ** 2) * v[0] ** 2
    assert tyre_lateral_stiffness(p, 2e5) * v[6] ** 2 / e_psi == pytest.approx(0.0478, abs=5e-4)
    summary = la.to_dict()["eigenvalues"][-1]
    assert summary["dominant_dof"] == "lambda"
    assert max(summary["participation"], key=summary["participation"].get) == "lambda"


def test_tyre_spring_is_the_slope_of_the_lateral_force_law() -> None:
    """k_y of the oscillatory-mode energy is dF_klambda/dlambda of (2.5) at lambda = 0."""
    p = Parameters()
    h = 1e-7 * p.L
    slope = (lateral_force(h, 4e5, p) - lateral_force(-h, 4e5, p)) / (2 * h)
    assert tyre_lateral_stiffness(p, 4e5) == pytest.approx(float(slope), rel=1e-9)


def test_mode_families_lost_on_the_way_to_zero_load_say_so() -> None:
    # mu = 24 deg, V = 40 m/s: straight rolling in Fz folds near 2.2e6 N, so the modes at
    # 3e6 N cannot be followed to Fz = 0; a clear ConvergenceError, not Newton's bare one
    from reduced_model.errors import ConvergenceError
    from reduced_model.linear import mode_families
    from reduced_model.problem import MLGProblem

    p = Parameters(mu=24.0)
    la = linear_analysis(p, 40.0, 3e6)
    with pytest.raises(ConvergenceError, match=r"mode families are unknown.*lost at V = 40 "
                                               r"m/s, Fz = 2\.2e\+06 N") as exc:
        mode_families(p, 40.0, 3e6, la.eigenvalues)
    assert exc.value.where == "V = 40 m/s, Fz = 3e+06 N"
    # the continuation problem's label is '' there (unknown), and a load that can be
    # followed still gets its families
    prob = MLGProblem(p)
    q = prob.with_values(V=40.0, Fz=3e6)
    assert prob.mode_family(la.eigenvalues[1], prob.straight_rolling(q), q) == ""
    assert mode_families(p, 40.0, 1e6, linear_analysis(p, 40.0, 1e6).eigenvalues)
