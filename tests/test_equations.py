"""The generated kernels against the plain transcription of the paper, exact Jacobians
against finite differences, and the mu = 0 mirror symmetry."""

from __future__ import annotations

import numpy as np
import pytest

from reduced_model import MLGSystem, ParameterError, Parameters
from reduced_model.reference import reference_rhs

RNG = np.random.default_rng(20130723)
SCALE = np.array([0.2, 0.02, 0.01, 5.0, 2.0, 1.0, 0.05])  # typical shimmy magnitudes
GEOMETRIES = [dict(mu=0.0), dict(mu=24.0), dict(mu=90.0), dict(mu=40.0, rho=10.0, phi0=6.0),
              dict(mu=-30.0, rho=-5.0, e=-0.05)]


def _random_cases(n: int):
    for i in range(n):
        g = GEOMETRIES[i % len(GEOMETRIES)]
        x = RNG.normal(size=7) * SCALE
        V = float(RNG.uniform(0.5, 350.0))
        Fz = float(RNG.uniform(0.0, 1e6))
        yield g, x, V, Fz


@pytest.mark.parametrize("g,x,V,Fz", list(_random_cases(15)))
def test_kernel_matches_reference(g, x, V, Fz) -> None:
    # same equations written twice (sympy-generated vs numpy transcription): round-off only
    s = MLGSystem(Parameters(**g))
    f = s.f(x, V, Fz)
    fr = reference_rhs(0.0, x, s.geometry, V, Fz)
    np.testing.assert_allclose(f, fr, rtol=1e-11, atol=1e-11 * np.max(np.abs(fr)))


@pytest.mark.parametrize("g,x,V,Fz", list(_random_cases(10)))
def test_jacobians_against_central_differences(g, x, V, Fz) -> None:
    s = MLGSystem(Parameters(**g))
    _, J, Jp = s.f_and_jacobians(x, V, Fz)
    # central differences of the reference: truncation O(h^2) ~ 1e-10 relative, so 1e-6 is
    # a generous bound that still catches any wrong term (those are O(1) relative)
    cols = []
    for i in range(7):
        h = 1e-6 * SCALE[i]
        e = np.zeros(7)
        e[i] = h
        cols.append((reference_rhs(0, x + e, s.geometry, V, Fz)
                     - reference_rhs(0, x - e, s.geometry, V, Fz)) / (2 * h))
    J_fd = np.array(cols).T
    np.testing.assert_allclose(J, J_fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(J)))
    hV, hF = 1e-5 * V, 1e-5 * max(Fz, 1e3)
    dV = (reference_rhs(0, x, s.geometry, V + hV, Fz)
          - reference_rhs(0, x, s.geometry, V - hV, Fz)) / (2 * hV)
    dF = (reference_rhs(0, x, s.geometry, V, Fz + hF)
          - reference_rhs(0, x, s.geometry, V, Fz - hF)) / (2 * hF)
    np.testing.assert_allclose(Jp[:, 0], dV, rtol=1e-6, atol=1e-6 * np.max(np.abs(dV)))
    np.testing.assert_allclose(Jp[:, 1], dF, rtol=1e-6, atol=1e-6 * np.max(np.abs(dF)) + 1e-12)


def test_vectorised_equals_pointwise(sys_mu24: MLGSystem) -> None:
    X = RNG.normal(size=(50, 7)) * SCALE
    F, J, Jp = sys_mu24.f_and_jacobians(X, 30.0, 5e5)
    for i in (0, 17, 49):
        f1, J1, Jp1 = sys_mu24.f_and_jacobians(X[i], 30.0, 5e5)
        np.testing.assert_array_equal(F[i], f1)
        np.testing.assert_array_equal(J[i], J1)
        np.testing.assert_array_equal(Jp[i], Jp1)
    np.testing.assert_array_equal(sys_mu24.f(X, 30.0, 5e5), F)


MIRROR = np.diag([-1.0, -1.0, 1.0, -1.0, -1.0, 1.0, -1.0])


@pytest.mark.parametrize("V,Fz", [(40.0, 2e5), (100.0, 4e5), (3.0, 9e5)])
def test_mirror_symmetry_mu0(sys_mu0: MLGSystem, V: float, Fz: float) -> None:
    # mu = 0, rho = 0: reflection Y -> -Y maps (psi, delta, lambda) -> -(...), beta kept
    for _ in range(5):
        x = RNG.normal(size=7) * SCALE
        np.testing.assert_allclose(sys_mu0.f(MIRROR @ x, V, Fz), MIRROR @ sys_mu0.f(x, V, Fz),
                                   rtol=1e-12, atol=1e-9)


def test_mirror_symmetry_broken_for_mu_nonzero(sys_mu24: MLGSystem) -> None:
    x = np.array([0.1, 0.01, 0.005, 1.0, 0.5, 0.2, 0.02])
    a = sys_mu24.f(MIRROR @ x, 40.0, 2e5)
    b = MIRROR @ sys_mu24.f(x, 40.0, 2e5)
    assert np.max(np.abs(a - b)) > 1.0


def test_bad_inputs_are_named(sys_mu0: MLGSystem) -> None:
    with pytest.raises(ParameterError, match=r"V = 0.0 m/s is outside the allowed range \(0, inf\)"):
        sys_mu0.f(np.zeros(7), 0.0, 2e5)
    with pytest.raises(ParameterError, match="Fz"):
        sys_mu0.f(np.zeros(7), 10.0, -1.0)
    with pytest.raises(ParameterError, match="7 entries"):
        sys_mu0.f(np.zeros(6), 10.0, 1.0)


@pytest.mark.slow
def test_generated_kernels_are_up_to_date() -> None:
    pytest.importorskip("sympy")
    from reduced_model.codegen import KERNEL_PATH, generate_source

    assert generate_source() == KERNEL_PATH.read_text(), (
        "reduced_model/_kernels.py is stale: run `python -m reduced_model.codegen`")
