"""The worked model variant of docs/architecture.md (a cubic torsional damper) and the check
that a variant overriding only f is caught."""

from __future__ import annotations

import numpy as np
import pytest

from analyses.bifurcation import bifurcation_diagram, hopf_points
from continuation.problem import ODEProblem
from gear.model import Model
from reduced_model import Parameters, ParameterError
from reduced_model.errors import VariantError
from reduced_model.problem import MLGProblem
from reduced_model.variants import CubicDamperModel, CubicDamperProblem

P = Parameters(mu=0.0)
#: the branch study's settings here: mu = 0, Fz = 2e5 N, V in [1, 60] m/s, no isola search
BRANCH = dict(Fz=2e5, v_min=1.0, v_max=60.0, ntst=20, isolas=False)
STATES = np.random.default_rng(3).normal(size=(12, 7)) * [0.05, 0.02, 0.02, 2.0, 1.0, 1.0, 0.01]


@pytest.fixture(scope="module")
def cubic_branch():
    m = CubicDamperModel(5.0)
    return m, bifurcation_diagram(P, model=m, **BRANCH)


def test_cubic_damper_off_is_the_reduced_model() -> None:
    base, off = MLGProblem(P), CubicDamperProblem(P, c3=0.0)
    q = base.with_values(V=40.0, Fz=2e5)
    np.testing.assert_array_equal(off.f(STATES, q), base.f(STATES, q))
    for a, b in zip(off._all(STATES, q), base._all(STATES, q)):
        np.testing.assert_array_equal(a, b)
    # through the studies (the variant takes the generic paths, not the compiled shortcuts):
    # measured 1 ulp on the Hopf point, 2e-13 m/s on the branch
    h0, h1 = hopf_points(P, 2e5, 1.0, 100.0), hopf_points(P, 2e5, 1.0, 100.0,
                                                             model=CubicDamperModel(0.0))
    assert [h.param for h in h1.hopf] == pytest.approx([h.param for h in h0.hopf], rel=1e-12)
    (b0,), (b1,) = (bifurcation_diagram(P, **BRANCH).branches,
                    bifurcation_diagram(P, model=CubicDamperModel(0.0), **BRANCH).branches)
    assert b1.param.size == b0.param.size
    np.testing.assert_allclose(b1.param, b0.param, rtol=0, atol=1e-10)
    np.testing.assert_allclose(b1.period, b0.period, rtol=1e-12)


def test_cubic_damper_derivatives_are_exact() -> None:
    on, base = CubicDamperProblem(P, c3=5.0), MLGProblem(P)
    q = on.with_values(V=40.0, Fz=2e5)
    f, J, Jp = on._all(STATES, q)
    np.testing.assert_array_equal(f, on.f(STATES, q))
    # the damper's part of df/dx, df/dV, df/dFz against central differences of its part of f
    # (the reduced model's truncation error cancels, not the rounding, eps |f| / h), relative
    # to the largest entry of the whole derivative: measured 1.4e-10, 2.0e-7, 1.1e-8
    _, Jb, Jpb = base._all(STATES, q)
    fd = [ODEProblem.fx(on, STATES, q) - ODEProblem.fx(base, STATES, q)]
    fd += [ODEProblem.fp(on, STATES, q, i) - ODEProblem.fp(base, STATES, q, i) for i in (0, 1)]
    for exact, approx, whole in zip((J - Jb, Jp[..., 0] - Jpb[..., 0], Jp[..., 1] - Jpb[..., 1]),
                                    fd, (J, Jp[..., 0], Jp[..., 1])):
        err = np.max(np.abs(exact - approx)) / np.max(np.abs(whole))
        assert err < 1e-6


def test_cubic_damper_orbit_against_simulation(cubic_branch) -> None:
    m, d = cubic_branch
    assert isinstance(m, Model)
    (br,) = d.branches
    k = int(np.argmin(np.abs(br.param - 40.0)))
    T = float(br.period[k])
    _, X = br.orbit(k, 8)
    # five periods simulated from the continued orbit, sampled at its 8 phases: measured
    # 1.1e-5 (ntst = 20) on states up to 7.7 rad/s
    run = m.simulate(P, float(br.param[k]), 2e5, 5 * T, x0=X[0], init={}, sample_rate=8 / T)
    assert run.x.shape == (41, 7)
    np.testing.assert_allclose(run.x, np.vstack([np.tile(X, (5, 1)), X[:1]]), rtol=0, atol=1e-4)
    # the nonlinearity acts: the torsional shimmy is smaller than the reduced model's 9.10 deg
    assert br.observable("psi", "amp")[k] == pytest.approx(6.240, abs=2e-3)
    # and the Hopf point stays the reduced model's (dT/dx = 0 at straight rolling)
    assert [h.param for h in d.hopf.hopf] == pytest.approx([4.4775228], rel=1e-7)


def test_cubic_damper_refuses_bad_c3() -> None:
    for c3 in (-1.0, float("nan"), 1e308):
        with pytest.raises(ParameterError, match="c3 = "):
            CubicDamperModel(c3)


class _FOnly(CubicDamperProblem):
    """The variant's f with the reduced model's compiled derivatives: silently wrong."""

    _all = MLGProblem._all


def test_a_variant_overriding_only_f_is_caught() -> None:
    v = _FOnly(P, c3=5.0)
    q = v.with_values(V=40.0, Fz=2e5)
    x = np.zeros((1, 7))          # straight rolling: where f and the compiled f agree
    for call in (lambda: v.fx(x, q), lambda: v.f_fx(x, q), lambda: v.f_fx_fp(x, q, 0),
                 lambda: v.fp(x, q, 1), lambda: v.f_fx_fp2(x, q, 0, 1)):
        with pytest.raises(VariantError, match="_FOnly overrides f.*override _all"):
            call()
    # through a study
    with pytest.raises(VariantError):
        hopf_points(P, 2e5, 1.0, 100.0, problem=_FOnly(P, c3=5.0), labels=False)
    # the variant's straight rolling is the reduced model's (w = 0): not refused
    np.testing.assert_array_equal(v.straight_rolling(q), MLGProblem(P).straight_rolling(q))


def test_finite_difference_derivatives_on_request() -> None:
    class FD(_FOnly):
        finite_difference_derivatives = True

    v, exact = FD(P, c3=5.0), CubicDamperProblem(P, c3=5.0)
    q = v.with_values(V=40.0, Fz=2e5)
    f, J, Jp = v._all(STATES, q)
    fe, Je, Jpe = exact._all(STATES, q)
    np.testing.assert_array_equal(f, fe)
    assert np.max(np.abs(J - Je)) < 1e-8 * np.max(np.abs(Je))
    np.testing.assert_allclose(v.fx(STATES, q), J, rtol=0, atol=0)


def test_a_subclass_with_a_consistent_shift_is_not_refused() -> None:
    # a constant added to f keeps the derivatives: its inherited fx passes the probe
    class Shifted(MLGProblem):
        def f(self, X, p):
            return super().f(X, p) + 1.0

    sh = Shifted(P)
    q = sh.with_values(V=40.0, Fz=2e5)
    np.testing.assert_array_equal(sh.fx(STATES, q), MLGProblem(P).fx(STATES, q))
    with pytest.raises(VariantError, match="inherited f_fx"):
        sh.f_fx(STATES, q)           # it returns the compiled f, not the shifted one


def test_the_cli_runs_a_registered_variant(capsys, tmp_path, cubic_branch) -> None:
    """``--model cubic-damper --model-option c3=5`` runs the variant through the same study:
    the saved branch is the API's to rounding (its psi amplitudes, 6.240 deg at 40 m/s, not
    the reduced model's 9.10); bad options are refused naming the option and its range."""
    from _cli import run

    from analyses.bifurcation import BifurcationDiagram

    args = ["branch", "--mu", "0", "--fz", "2e5", "--v-min", "1", "--v-max", "60",
            "--ntst", "20", "--no-isolas"]
    code, _, err = run(capsys, *args, "--model", "cubic-damper", "--model-option", "c3=5",
                       "--out", str(tmp_path / "cd"))
    assert code == 0, err
    (cli,) = BifurcationDiagram.load(str(tmp_path / "cd" / "branches.npz")).branches
    (api,) = cubic_branch[1].branches
    assert cli.param.shape == api.param.shape
    np.testing.assert_allclose(cli.observable("psi", "amp"), api.observable("psi", "amp"),
                               rtol=1e-9, atol=1e-9)
    for bad, says in ((["--model-option", "c4=5"], "--model-option c4: --model cubic-damper "
                                                   "takes c3"),
                      (["--model-option", "c3=-1"], "outside the range [0, 1e6]"),
                      (["--model-option", "c3=x"], "not a number"),
                      (["--model-option", "c3"], "give NAME=VALUE")):
        code, _, err = run(capsys, *args, "--model", "cubic-damper", *bad)
        assert code == 2 and says in err, err
    code, _, err = run(capsys, *args, "--model-option", "c3=5")
    assert code == 2 and "the reduced model takes none" in err
