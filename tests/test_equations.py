"""The generated kernels against the plain transcription of the paper, exact Jacobians
against finite differences, and the mu = 0 mirror symmetry - for every model-form option
(psi_s, equations); the Lagrangian equations also against energy conservation and the
multibody model."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from gear.geometry import Geometry
from reduced_model import MLGSystem, ParameterError, Parameters, simulate
from reduced_model.reference import reference_moments, reference_rhs

RNG = np.random.default_rng(20130723)
SCALE = np.array([0.2, 0.02, 0.01, 5.0, 2.0, 1.0, 0.05])  # typical shimmy magnitudes
GEOMETRIES = [dict(mu=0.0), dict(mu=24.0), dict(mu=90.0), dict(mu=40.0, rho=10.0, phi0=6.0),
              dict(mu=-30.0, rho=-5.0, e=-0.05)]
#: The model-form options that change the right-hand side (beta_pivot is output only).
OPTIONS = [dict(), dict(psi_s="torsion"), dict(equations="lagrangian")]


def _random_cases(n: int):
    # options and geometries cycle with coprime periods: every combination occurs in 15 cases
    for i in range(n):
        g = {**GEOMETRIES[i % len(GEOMETRIES)], **OPTIONS[i % len(OPTIONS)]}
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


@pytest.mark.parametrize("equations", ["paper", "lagrangian"])
@pytest.mark.parametrize("V,Fz", [(40.0, 2e5), (100.0, 4e5), (3.0, 9e5)])
def test_mirror_symmetry_mu0(V: float, Fz: float, equations: str) -> None:
    # mu = 0, rho = 0: reflection Y -> -Y maps (psi, delta, lambda) -> -(...), beta kept
    s = MLGSystem(Parameters(mu=0.0, equations=equations))
    for _ in range(5):
        x = RNG.normal(size=7) * SCALE
        np.testing.assert_allclose(s.f(MIRROR @ x, V, Fz), MIRROR @ s.f(x, V, Fz),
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


# ------------------------------------------------------------------ the Lagrangian equations
@pytest.mark.parametrize("g", GEOMETRIES)
def test_coupling_of_the_lagrangian_equations_in_closed_form(g) -> None:
    """u_beta . u_psi = sin(delta - p) and u_beta . (u_delta x u_psi) = cos(delta - p) for any
    geometry and state: u_psi turns about u_delta0 by delta, and a beta rotation leaves the
    product alone (u_delta0 = u_psi0 x u_beta / cos p). So c(delta) = sin(delta - p) + sin p
    and the generated c' = dc/d delta are exact."""
    geom = Geometry.from_parameters(Parameters(**g))
    for _ in range(4):
        x = RNG.normal(size=7) * SCALE * 5.0
        mom = reference_moments(x, geom, 30.0, 5e5)
        assert mom["u_beta_dot_u_psi"] == pytest.approx(math.sin(x[1] - geom.p), abs=1e-15)
        assert mom["dc_ddelta"] == pytest.approx(math.cos(x[1] - geom.p), abs=1e-15)


def _energy(X: np.ndarray, p: Parameters) -> np.ndarray:
    """T + U of the gear [J] with T of the Lagrangian equations (in closed form, see above) and
    the spring energy U whose gradient is the paper's spring terms of (2.1)-(2.3)."""
    sp = Geometry.from_parameters(p).sin_p
    psi, delta, beta, dpsi, ddelta, dbeta = X[:, :6].T
    w = dpsi + (np.sin(delta - math.asin(sp)) + sp) * dbeta
    T = 0.5 * (p.I_psi * w ** 2 + p.I_delta * ddelta ** 2 + p.I_beta * (1 - sp * sp) * dbeta ** 2)
    U = 0.5 * (p.k_psi * (psi + beta * sp) ** 2 + p.k_delta * delta ** 2 + p.k_beta * beta ** 2)
    return T + U


def test_lagrangian_equations_conserve_energy() -> None:
    """Free, undamped gear (no load, no dampers; k_t, the only stiffness of an unloaded tyre,
    negligible): Lagrange's equations conserve T + U - to the integration tolerance, 1e-10 of
    the energy over 0.5 s of large motion (delta to 0.1 rad). The paper's equations, whose
    inertia is T's only at delta = 0, do not (measured drift ~1e-3)."""
    free = dict(mu=24.0, rho=10.0, c_psi=0.0, c_delta=0.0, c_beta=0.0, c_lambda=0.0,
                k_t=1e-30)
    x0 = np.array([0.05, 0.1, 0.03, 3.0, -2.0, 4.0, 0.0])
    drift = {}
    for equations in ("lagrangian", "paper"):
        p = Parameters(**free, equations=equations)
        run = simulate(p, 30.0, 0.0, 0.5, x0=x0, init={}, rtol=1e-12, atol=1e-14)
        E = _energy(run.x, p)
        drift[equations] = float(np.max(np.abs(E - E[0])) / E[0])
    assert drift["lagrangian"] < 1e-10
    assert drift["paper"] > 1e-5


@pytest.mark.parametrize("mu,rho", [(24.0, 0.0), (60.0, 10.0)])
def test_lagrangian_equations_are_the_multibody_model(mu: float, rho: float) -> None:
    """The matched multibody gear (massless links with the Table 1 hinge inertias, no spin) is
    a Lagrangian model of the same mechanics built independently (Exudyn's mass matrix and
    Coriolis terms): its right-hand side equals that of equations='lagrangian' at large,
    arbitrary states to rounding (asserted 1e-11 of each row's largest value)."""
    if importlib.util.find_spec("exudyn") is None:
        pytest.skip("exudyn is not installed")
    from multibody import MultibodyProblem
    from reduced_model.problem import MLGProblem

    p = Parameters(mu=mu, rho=rho, equations="lagrangian")
    mb = MultibodyProblem(p)
    X = RNG.normal(size=(8, 7)) * np.array([0.1, 0.03, 0.03, 5.0, 2.0, 2.0, 0.02])
    q = mb.with_values(V=30.0, Fz=5e5)
    a = mb.f(X, q)
    b = MLGProblem(p).f(X, q)
    scale = np.max(np.abs(a), axis=0)
    assert np.max(np.abs(a - b) / scale) < 1e-11


# ------------------------------------------------------------------ the generated file
@pytest.mark.slow
def test_generated_kernels_are_up_to_date() -> None:
    """Regenerate the kernels from reduced_model/symbolic.py and compare them with the committed
    reduced_model/_kernels.py *numerically* (f, df/dx, df/d(V, Fz) at random states, every
    option): a new sympy release that prints or orders the code differently does not fail this
    test, a changed model does. Tolerance 1e-12 relative: the two programs differ only in the
    order of floating-point operations."""
    pytest.importorskip("sympy")
    from reduced_model import _kernels
    from reduced_model.codegen import generate_source

    fresh: dict = {}
    exec(compile(generate_source(), "<generated kernels>", "exec"), fresh)
    for g, x, V, Fz in _random_cases(15):
        k = MLGSystem(Parameters(**g)).k(V, Fz)
        outs = []
        for mod in (_kernels.__dict__, fresh):
            out, J, Jp = np.empty(7), np.empty((7, 7)), np.empty((7, 2))
            mod["rhs_jac"](x, k, out, J, Jp)
            out2 = np.empty(7)
            mod["rhs"](x, k, out2)
            outs.append((out, out2, J, Jp))
        for a, b in zip(*outs):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(b)),
                                       err_msg="reduced_model/_kernels.py is stale: run "
                                               "`python -m reduced_model.codegen`")


def test_stale_compiled_callers_dropped_when_compiled_in_sources_change() -> None:
    # numba's cache of a caller is keyed on the caller's own file only: every module whose
    # compiled functions a cached caller compiles in is among the sources stamping that
    # caller's cache (continuation.kernel_cache; a change there compiles it again,
    # tests/test_numba_cache.py)
    import importlib
    import re
    from pathlib import Path

    from numba.core.dispatcher import Dispatcher

    from reduced_model import equations

    root = Path(equations.__file__).resolve().parents[1]
    for caller in ("reduced_model/_modefollow.py", "continuation/_equilibrium_kernels.py",
                   "reduced_model/equations.py", "continuation/_kinematic.py"):
        src = (root / caller).read_text()
        base = caller.split("/")[0]
        own = importlib.import_module(caller.removesuffix(".py").replace("/", "."))
        stamped = next(f._cache._impl.locator._shared for f in vars(own).values()
                       if isinstance(f, Dispatcher) and f.py_func.__module__ == own.__name__)
        imports = re.findall(r"^from (\.?[\w.]+) import \(?([\w, ]+)\)?$", src, re.M)
        for mod, names in imports:
            if not mod.startswith(".") and mod.split(".")[0] != "continuation":
                continue        # numpy, numba, ... : nothing of the project compiled in
            module = importlib.import_module(mod, package=base)
            for nm in (n.strip() for n in names.split(",") if n.strip()):
                fn = getattr(module, nm, None)
                if isinstance(fn, Dispatcher):
                    # the file that defines it (a re-export such as continuation.kernels
                    # names the defining module through the function itself)
                    path = str(Path(importlib.import_module(fn.py_func.__module__).__file__
                                    ).resolve())
                    assert any(path.startswith(d) for d in stamped), (caller, path)
