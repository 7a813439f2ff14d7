"""Table 1, validation and the section 2.3 geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reduced_model import Geometry, ParameterError, Parameters
from reduced_model.geometry import rotation_matrix


def test_table1_values(table1: Parameters) -> None:
    # Table 1 of the paper, verbatim (phi0 = 0.05236 rad = 3 deg, alpha_m = 0.1745 rad)
    p = table1
    assert (p.rho, p.e, p.a, p.L_delta, p.L_beta) == (0.0, 0.12, 0.25, 0.75, 2.5)
    assert math.radians(p.phi0) == pytest.approx(0.05236, abs=5e-6)
    assert (p.I_psi, p.I_delta, p.I_beta) == (100.0, 600.0, 750.0)
    assert (p.c_psi, p.c_delta, p.c_beta) == (300.0, 300.0, 300.0)
    assert (p.k_psi, p.k_delta, p.k_beta) == (3.8e5, 6.1e6, 5.5e6)
    assert (p.r, p.h, p.L, p.k_t) == (0.362, 0.1, 0.3, 7e5)
    assert (p.k_alpha, p.k_lambda, p.c_lambda, p.alpha_m) == (1.0, 0.002, 570.0, 0.1745)


def test_uncoupled_frequencies(table1: Parameters) -> None:
    # Section 2.3: 9.81, 16.05 and 13.63 Hz, quoted to 2 decimals -> tolerance 0.005 Hz
    f = table1.uncoupled_frequencies_hz
    assert f["psi"] == pytest.approx(9.81, abs=0.005)
    assert f["delta"] == pytest.approx(16.05, abs=0.005)
    assert f["beta"] == pytest.approx(13.63, abs=0.005)


@pytest.mark.parametrize("field,value,fragment", [
    ("mu", 95.0, "Parameters.mu = 95.0 deg is outside the allowed range [-90, 90] deg"),
    ("c_psi", -1.0, "Parameters.c_psi"),
    ("k_delta", 0.0, "(0, inf) N m/rad"),
    ("alpha_m", 2.0, "alpha_m"),
    ("L", float("nan"), "Parameters.L"),
    ("r", "abc", "Parameters.r = 'abc' is not a number"),
])
def test_validation_names_field_and_range(field: str, value: object, fragment: str) -> None:
    with pytest.raises(ParameterError) as exc:
        Parameters(**{field: value})
    assert fragment in str(exc.value)


def test_replace_validates_and_rejects_unknown(table1: Parameters) -> None:
    assert table1.replace(mu=24.0).mu == 24.0
    with pytest.raises(ParameterError, match="unknown parameter"):
        table1.replace(muu=3.0)
    with pytest.raises(ParameterError, match="L_beta"):
        table1.replace(L_beta=0.5)


def test_parameters_roundtrip(tmp_path, table1: Parameters) -> None:
    p = table1.replace(mu=22.0, c_psi=450.0)
    p.save(tmp_path / "p.json")
    assert Parameters.load(tmp_path / "p.json") == p


@pytest.mark.parametrize("mu,rho", [(0, 0), (24, 0), (60, 10), (90, -20), (-35, 5)])
def test_p_m_equal_rho_mu_without_rake(mu: float, rho: float) -> None:
    g = Geometry.from_parameters(Parameters(mu=mu, rho=rho, phi0=0.0))
    assert math.degrees(g.p) == pytest.approx(rho, abs=1e-12)
    assert math.degrees(g.m) == pytest.approx(mu, abs=1e-12)


@pytest.mark.parametrize("mu,rho,phi0", [(0, 0, 3), (24, 0, 3), (60, 10, 8), (90, -20, 3)])
def test_axes_orthogonality_and_paper_formula(mu: float, rho: float, phi0: float) -> None:
    g = Geometry.from_parameters(Parameters(mu=mu, rho=rho, phi0=phi0))
    # u_delta0 (paper's formula in m) is the normal of the side-stay plane (u_psi0, u_beta)
    assert g.u_delta0 @ g.u_psi0 == pytest.approx(0.0, abs=1e-14)
    assert g.u_delta0 @ g.u_beta == pytest.approx(0.0, abs=1e-14)
    cross = np.cross(g.u_psi0, g.u_beta)
    np.testing.assert_allclose(cross / np.linalg.norm(cross), g.u_delta0, atol=1e-14)
    # |u_psi0 x u_beta| = cos p and sin p = -u_beta . u_psi0
    assert np.linalg.norm(cross) == pytest.approx(math.cos(g.p), abs=1e-14)
    assert g.sin_p == pytest.approx(-(g.u_beta @ g.u_psi0), abs=1e-14)
    # u_beta in the strut frame has the global formula with (rho, mu) -> (p, m)
    R = rotation_matrix(-np.array([0, 1.0, 0]), math.radians(phi0))
    ub_strut = R.T @ g.u_beta
    expect = [-math.cos(g.p) * math.sin(g.m), -math.cos(g.p) * math.cos(g.m), -math.sin(g.p)]
    np.testing.assert_allclose(ub_strut, expect, atol=1e-14)


def test_p_under_rake_and_mu() -> None:
    # rho = 0, rake 3 deg: sin p = -sin(mu) sin(phi0), tan m = tan(mu) cos(phi0)
    g = Geometry.from_parameters(Parameters(mu=24.0))
    phi0, mu = math.radians(3.0), math.radians(24.0)
    assert g.sin_p == pytest.approx(-math.sin(mu) * math.sin(phi0), rel=1e-12)
    assert math.tan(g.m) == pytest.approx(math.tan(mu) * math.cos(phi0), rel=1e-12)


def test_rest_configuration(table1: Parameters) -> None:
    g = Geometry.from_parameters(table1)
    c = g.configuration(0.0, 0.0, 0.0)
    phi0 = math.radians(3.0)
    ground = -(0.75 * math.cos(phi0) + 0.12 * math.sin(phi0) + 0.362)
    assert c.P_LC[2] == pytest.approx(ground, abs=1e-14)
    assert c.P_LC[1] == pytest.approx(0.25) and c.P_RC[1] == pytest.approx(-0.25)
    np.testing.assert_allclose(c.u_r, [0, 0, -1], atol=1e-15)
    np.testing.assert_allclose(c.u_f, [1, 0, 0], atol=1e-15)
    # contact trails the strut axis: mechanical trail > 0
    axis_x_at_ground = -ground * math.tan(phi0)
    trail = 0.12 / math.cos(phi0) + 0.362 * math.tan(phi0)   # e / cos phi0 + r tan phi0
    assert axis_x_at_ground - c.P_C[0] == pytest.approx(trail, abs=1e-14)
    np.testing.assert_allclose(c.P_LCF - c.P_LC, [0.05, 0, 0], atol=1e-15)


def test_rejects_beta_axis_along_strut() -> None:
    with pytest.raises(ParameterError, match=r"\|p\| must be <= 80"):
        Geometry.from_parameters(Parameters(rho=80.0, mu=-90.0, phi0=10.0))


def test_deflections_small_angle(table1: Parameters) -> None:
    g = Geometry.from_parameters(table1.replace(mu=24.0))
    d, b = g.deflections(np.array([1e-6, 0.0]), np.array([0.0, 1e-6]))
    assert d[0] == pytest.approx(0.75e-6, rel=1e-5)      # delta~ = L_delta delta
    assert b[0] == pytest.approx(0.0, abs=1e-15)
    assert b[1] == pytest.approx(2.5e-6 * math.cos(g.p), rel=1e-5)  # beta~ = L_beta cos p beta
