"""Table 1, validation and the section 2.3 geometry."""

from __future__ import annotations


import math
import re

import numpy as np
import pytest

from gear.parameters import MODEL_FORM_CHOICES
from reduced_model import Geometry, ParameterError, Parameters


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
    ("k_delta", 0.0, "(0, 1e+10] N m/rad"),
    # finite and physically bounded (issue 23: c_psi = 1e308 was accepted)
    ("c_psi", 1e308, "Parameters.c_psi = 1e+308 N m s/rad is outside the allowed range "
                     "[0, 1e+07] N m s/rad"),
    ("k_psi", float("inf"), "Parameters.k_psi = inf N m/rad is outside the allowed range"),
    ("I_psi", 2e6, "Parameters.I_psi = 2000000.0 kg m^2 is outside the allowed range "
                   "(0, 1e+06] kg m^2"),
    ("c_lambda", 1e30, "Parameters.c_lambda"),
    ("L", 50.0, "(0, 10] m"),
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
    p = table1.replace(mu=22.0, c_psi=450.0, psi_s="torsion", beta_pivot="origin")
    p.save(tmp_path / "p.json")
    back = Parameters.load(tmp_path / "p.json")
    assert back == p and (back.psi_s, back.beta_pivot, back.equations) == (
        "torsion", "origin", "paper")
    q = table1.replace(equations="lagrangian")
    assert Parameters.from_dict(q.to_dict()) == q and q.to_dict()["equations"] == "lagrangian"
    # a file written before the options existed reads with today's readings
    old = {k: v for k, v in table1.to_dict().items() if k not in MODEL_FORM_CHOICES}
    assert Parameters.from_dict(old) == table1


def test_model_form_defaults_are_todays_readings(table1: Parameters) -> None:
    assert (table1.psi_s, table1.beta_pivot, table1.equations) == ("twist", "P_beta", "paper")
    assert {n: v[0] for n, v in MODEL_FORM_CHOICES.items()} == {
        "psi_s": "twist", "beta_pivot": "P_beta", "equations": "paper"}
    assert Parameters.allowed_range("psi_s") == "one of 'twist', 'torsion'"


@pytest.mark.parametrize("field,value", [("psi_s", "twisted"), ("beta_pivot", "P_0"),
                                         ("equations", "Lagrangian"), ("equations", 1.0),
                                         ("psi_s", None)])
def test_model_form_choice_is_validated(field: str, value: object) -> None:
    allowed = ", ".join(repr(a) for a in MODEL_FORM_CHOICES[field])
    with pytest.raises(ParameterError) as exc:
        Parameters(**{field: value})
    assert f"Parameters.{field} = {value!r} is not an allowed choice; choose one of {allowed}" \
        in str(exc.value)
    with pytest.raises(ParameterError, match=f"Parameters.{field}"):
        Parameters().replace(**{field: value})


def test_lagrangian_equations_need_the_twist_reading() -> None:
    with pytest.raises(ParameterError, match="equations = 'lagrangian' needs psi_s = 'twist'"):
        Parameters(equations="lagrangian", psi_s="torsion")


def test_options_are_not_continuation_parameters() -> None:
    # the continuation's parameter vector holds the float fields only; options are carried
    # from the base set into every parameter set it builds
    from reduced_model.problem import MLGProblem

    prob = MLGProblem(Parameters(mu=24.0, equations="lagrangian", beta_pivot="origin"))
    assert not set(MODEL_FORM_CHOICES) & set(prob.param_names)
    q = prob.parameters_at(prob.with_values(mu=30.0))
    assert (q.mu, q.equations, q.beta_pivot, q.psi_s) == (30.0, "lagrangian", "origin", "twist")


@pytest.mark.parametrize("mu,rho", [(0, 0), (24, 0), (60, 10), (90, -20), (-35, 5)])
def test_p_m_equal_rho_mu_without_rake(mu: float, rho: float) -> None:
    g = Geometry.from_parameters(Parameters(mu=mu, rho=rho, phi0=0.0))
    assert math.degrees(g.p) == pytest.approx(rho, abs=1e-12)
    assert math.degrees(g.m) == pytest.approx(mu, abs=1e-12)


@pytest.mark.parametrize("mu,rho,phi0", [(0, 0, 3), (24, 0, 3), (60, 10, 8), (90, -20, 3)])
def test_paper_formula_for_u_delta0_is_the_side_stay_normal(mu: float, rho: float,
                                                             phi0: float) -> None:
    # docs/model.md reading 3: the paper's u_delta0 = (cos m cos phi0, -sin m, cos m sin phi0),
    # with (p, m) the polar angles of u_beta in the strut frame, is the unit normal of the
    # side-stay plane spanned by u_psi0 and u_beta, oriented as u_psi0 x u_beta, to rounding.
    # Reading m as mu instead misses the normal by 4.7e-4 at mu = 24 and 6.8e-3 at (mu, rho,
    # phi0) = (60, 10, 8) deg, far above the 1e-15 asserted here.
    g = Geometry.from_parameters(Parameters(mu=mu, rho=rho, phi0=phi0))
    ph, m = math.radians(phi0), g.m
    paper = np.array([math.cos(m) * math.cos(ph), -math.sin(m), math.cos(m) * math.sin(ph)])
    cross = np.cross(g.u_psi0, g.u_beta)
    np.testing.assert_allclose(cross / np.linalg.norm(cross), paper, atol=1e-15)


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


@pytest.mark.parametrize("pivot,arm", [("P_beta", 2.5), ("origin", 0.75)])
def test_deflections_small_angle(table1: Parameters, pivot: str, arm: float) -> None:
    # delta~ = L_delta delta; beta~ = (distance of P_0 from the beta pivot) cos p beta:
    # L_beta for the top of the strut, L_delta for the origin (docs/model.md, reading 10);
    # relative error O(angle) = 1e-6
    g = Geometry.from_parameters(table1.replace(mu=24.0, rho=10.0, beta_pivot=pivot))
    d, b = g.deflections(np.array([1e-6, 0.0]), np.array([0.0, 1e-6]))
    assert d[0] == pytest.approx(0.75e-6, rel=1e-5)
    assert b[0] == pytest.approx(0.0, abs=1e-15)
    assert b[1] == pytest.approx(arm * 1e-6 * math.cos(g.p), rel=1e-5)


def test_every_numeric_field_is_bounded_except_the_freeplay_angles() -> None:
    # every Table 1 value inside its range, and a value above the bound refused by name
    from gear.parameters import _RANGES

    table1 = Parameters()
    for name, (lo, hi, *_rest, unit) in _RANGES.items():
        if name.startswith("freeplay_"):
            assert hi is None        # a free angle wider than any motion: the spring off
            continue
        assert hi is not None, name
        v = getattr(table1, name)
        assert lo <= v <= hi, (name, v, hi)
        with pytest.raises(ParameterError, match=rf"Parameters\.{name} = .* {re.escape(unit)}"):
            Parameters(**{name: 10 * abs(hi) + 1.0})
