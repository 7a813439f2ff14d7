"""Answers the engine can back: Floquet multipliers with an accuracy check, no special point
read off multipliers that failed it, no exception after the first point, input checks at the
door (issues 24 and 28, the engine's part)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.linalg as sl

from continuation import (ContinuationSettings, FunctionProblem, ParameterError, Status,
                          continuation)
from continuation._floquet import periodic_multipliers
from continuation.examples import ab_f as ab
from continuation.examples import lorenz_f as lorenz


def twisted(x, p):
    """tests/test_engine.py's oscillator: a PD at mu = (lam^2 + 1/4) / k^2, doubled period
    4 pi."""
    mu, lam, k = p
    X, Y, u, v = x
    r2 = X * X + Y * Y
    w2 = u * u + v * v
    return np.array([mu * X - Y - X * r2, X + mu * Y - Y * r2,
                     lam * u + k * (X * u + Y * v) - u * w2,
                     lam * v + k * (Y * u - X * v) - v * w2])


# ----------------------------------------------------------------------------- periodic QR
def test_periodic_qr_keeps_every_multiplier_of_a_wide_spread() -> None:
    # M = (expm(A T / N))^N with eigenvalues of A (3, 0, -5, -5.0001), T = 20: multipliers
    # e^60, 1, e^-100, e^-100.002 - the explicit product loses all but the largest
    rng = np.random.default_rng(0)
    S = rng.standard_normal((4, 4))
    lam = np.array([3.0, 0.0, -5.0, -5.0001])
    A = S @ np.diag(lam) @ np.linalg.inv(S)
    G = np.array([sl.expm(A * 20.0 / 80)] * 80)
    exact = np.exp(lam * 20.0)
    mu = periodic_multipliers(G)
    np.testing.assert_allclose(np.sort(mu.real), np.sort(exact), rtol=1e-8)
    explicit = np.linalg.eigvals(np.linalg.multi_dot(G[::-1]))
    assert np.min(np.abs(explicit - 1.0)) > 1e-3          # the trivial one is lost there


def test_periodic_qr_complex_pair() -> None:
    A = np.array([[0.1, -2.0, 0.0], [2.0, 0.1, 0.0], [0.0, 0.0, -3.0]])
    G = np.array([sl.expm(A * 0.1)] * 80)                 # T = 8
    mu = periodic_multipliers(G)
    exact = np.exp(np.array([0.1 + 2j, 0.1 - 2j, -3.0]) * 8.0)
    np.testing.assert_allclose(np.sort_complex(mu), np.sort_complex(exact), rtol=1e-10)


# ----------------------------------------------------------------------------- branches
@pytest.fixture(scope="module")
def lorenz_hopf():
    P = FunctionProblem(lorenz, 3, ("r", "sigma", "b"), [20.0, 10.0, 8.0 / 3.0])
    x = math.sqrt(8.0 / 3.0 * 19.0)
    eq = continuation(P, np.array([x, x, 19.0]), P.p0, "r",
                      settings=ContinuationSettings(p_min=10.0, p_max=30.0))
    return eq.point("H", 1)


@pytest.mark.slow
def test_lorenz_cycles_to_the_homoclinic_orbit_have_no_fold(lorenz_hopf) -> None:
    # the subcritical Hopf point r = 470/19; the orbits approach the homoclinic orbit of the
    # origin near r = 13.9266 monotonically: no fold of cycles, one unstable multiplier
    h = lorenz_hopf
    assert h.param == pytest.approx(470.0 / 19.0, abs=1e-7)
    br = continuation(h, settings=ContinuationSettings(ntst=80, ncol=4, max_period=60.0,
                                                       p_min=5.0, p_max=30.0,
                                                       max_steps=2000))
    assert br.status is Status.COMPLETED
    assert not br.points("LPC") and not br.points("PD") and not br.points("TR")
    known = br.stability_known
    assert known[:20].all()
    assert np.all(br.n_unstable[known] == 1)
    assert np.all(br.trivial_error[known] < 1e-2)
    assert br.param[-1] == pytest.approx(13.9266, abs=1e-3)
    # where the check failed the branch says so, from where
    if not known.all():
        assert "stability unknown" in br.message


@pytest.mark.slow
def test_lorenz_issue_case_to_period_1000_has_no_fold(lorenz_hopf) -> None:
    # the issue's case in full: NTST 80, NCOL 4, max_period 1000 (528 points); it reported
    # six folds at r = 13.9265574 (T 15 to 35). Even where the multipliers are recomputed on
    # 2x and 4x meshes no fold's double multiplier +1 appears: none is reported
    br = continuation(lorenz_hopf, settings=ContinuationSettings(
        ntst=80, ncol=4, max_period=1000.0, p_min=5.0, p_max=30.0, max_steps=2000))
    assert br.status is Status.COMPLETED
    assert br.period[-1] > 1000.0
    assert not br.points("LPC") and not br.points("PD") and not br.points("TR")
    assert "approaches a homoclinic orbit near r = 13.926" in br.message
    known = br.stability_known
    assert known[:20].all() and np.all(br.n_unstable[known] == 1)


def _ab_hopf(B: float, k: int):
    P = FunctionProblem(ab, 2, ("D", "B", "beta"), [0.0, B, 3.0])
    eq = continuation(P, np.zeros(2), P.p0, "D",
                      settings=ContinuationSettings(p_min=0.0, p_max=0.5, max_steps=2000,
                                                    ds_max=0.01))
    return eq.points("H")[k]


@pytest.mark.slow
def test_ab_b17_upper_hopf_no_pd_no_false_fold_and_homoclinic() -> None:
    h = _ab_hopf(17.0, -1)
    assert h.param == pytest.approx(0.217080509686, abs=1e-8)
    br = continuation(h, settings=ContinuationSettings(ntst=40, max_steps=1000,
                                                       max_period=1000.0, p_min=0.0,
                                                       p_max=0.3))
    assert not br.points("PD") and not br.points("TR") and not br.points("LPC")
    assert "approaches a homoclinic orbit near D = 0.119" in br.message
    assert "shrank to a Hopf point" not in br.message
    assert br.period.max() > 100.0


@pytest.mark.slow
def test_ab_b16_passes_the_fold_of_cycles() -> None:
    h = _ab_hopf(16.0, 0)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        br = continuation(h, settings=ContinuationSettings(ntst=40, max_steps=1000,
                                                           max_period=1000.0, p_min=0.0,
                                                           p_max=0.3))
    # exp overflows in the user's f and the differences of its infinite values (the
    # default Jacobian's) are counted on the result, not printed
    assert not [w for w in seen if issubclass(w.category, RuntimeWarning)]
    assert "floating-point warnings inside the problem's functions" in br.message
    assert br.status is Status.COMPLETED
    # from the subcritical Hopf point (unstable orbits) to the supercritical one (stable)
    assert br.n_unstable[0] == 1 and br.n_unstable[-1] == 0
    assert br.special_points[-1].type == "H"
    assert br.special_points[-1].param == pytest.approx(0.254188399, abs=1e-6)
    # the fold of cycles AUTO-07p passes: the parameter turns once, and the located turning is
    # reported although the double multiplier +1 shows only on a finer mesh (the orbit is
    # solved again there: at NTST 40 the pair is (0.28, 3.2), at NTST 100 (0.95, 1.05))
    turns = np.sum(np.diff(np.sign(np.diff(br.param))) != 0)
    assert turns == 1
    lpc = br.points("LPC")
    assert len(lpc) == 1
    # where the parameter turns (the turning's parameter to the spacing of the points
    # there), and the fold's D on NTST 40 and 100 agree to 1e-9 (measured 1e-10)
    i = int(np.argmin(br.param[: br.param.size // 2 + 20]))
    assert lpc[0].param == pytest.approx(br.param[i], abs=1e-8)
    assert lpc[0].param == pytest.approx(0.1306373152, abs=1e-9)
    d = np.sort(np.abs(lpc[0].multipliers - 1.0))
    # the fold's double multiplier, from the orbit solved again on 160 intervals: its pair is
    # within 0.1 of 1 on some machines, 0.106 on an AMD EPYC (the orbit is ill-conditioned:
    # 320 intervals give 0.109); where it is not within 0.1 the fold is confirmed by the
    # branch's stability beside it: one real multiplier leaves the unit circle through +1
    assert d[1] < 0.12
    k = lpc[0].index
    assert {int(br.n_unstable[k - 1]), int(br.n_unstable[k])} == {0, 1}
    # the finer mesh on the spot: fewer points of unknown stability (6 before, of 71)
    assert np.sum(~br.stability_known) <= 3


def test_nan_during_cycle_continuation_ends_failed(lorenz_hopf) -> None:
    def f(s, p):
        if p[0] < 23.5:
            return np.full(3, np.nan)
        return lorenz(s, p)

    P = FunctionProblem(f, 3, ("r", "sigma", "b"), [20.0, 10.0, 8.0 / 3.0])
    br = continuation(lorenz_hopf, problem=P,
                      settings=ContinuationSettings(ntst=20, p_min=5.0, p_max=30.0,
                                                    max_steps=200))
    assert br.status is Status.FAILED and len(br) >= 2
    assert "r = 23" in br.message or "r = 24" in br.message


# ----------------------------------------------------------------------------- planar
hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings as hsettings, strategies as hst  # noqa: E402


@hsettings(max_examples=6, deadline=None)
@given(hst.lists(hst.floats(-1.0, 1.0), min_size=4, max_size=4))
def test_planar_polynomial_systems_never_get_pd_or_torus(c) -> None:
    # x' = mu x - y + c0 x^2 + c1 x y - (x^2 + y^2) x (1 + c2 y), y' = x + mu y + c3 y^2 -
    # (x^2 + y^2) y: a Hopf point at mu = 0 for every c; its cycles are planar
    def f(s, p):
        x, y = s
        r2 = x * x + y * y
        return np.array([p[0] * x - y + c[0] * x * x + c[1] * x * y - r2 * x * (1 + c[2] * y),
                         x + p[0] * y + c[3] * y * y - r2 * y])

    P = FunctionProblem(f, 2, ("mu",), [-0.3])
    eq = continuation(P, np.zeros(2), P.p0, "mu",
                      settings=ContinuationSettings(p_min=-0.3, p_max=0.3))
    for h in eq.points("H"):
        br = continuation(h, settings=ContinuationSettings(ntst=20, max_steps=60, p_min=-1.0,
                                                           p_max=1.0, max_period=200.0))
        assert not br.points("PD") and not br.points("TR")


# ----------------------------------------------------------------------------- switching
def test_period_doubled_branch_starts_at_an_end_point_on_the_users_mesh() -> None:
    P = FunctionProblem(twisted, 4, ("mu", "lambda", "k"), [-0.5, -0.5, 1.0])
    eq = continuation(P, np.zeros(4), P.p0, "mu",
                      settings=ContinuationSettings(p_min=-0.5, p_max=1.5))
    cyc = continuation(eq.point("H", 1), settings=ContinuationSettings(ntst=30, ds_max=0.1))
    pd = cyc.point("PD", 1)
    dbl = continuation(pd, settings=ContinuationSettings(ds_max=0.1, ntst=40))
    assert dbl.special_points[0].type == "EP" and not dbl.points("PD")
    assert dbl.ntst == 40 and dbl.mesh.shape[1] == 41
    np.testing.assert_allclose(dbl.period, 4 * math.pi, rtol=1e-9)
    default = continuation(pd, settings=ContinuationSettings(ds_max=0.1))
    assert default.ntst == 60                              # the parent's mesh twice


# ----------------------------------------------------------------------------- input checks
def test_function_problem_checks_its_arguments() -> None:
    with pytest.raises(ParameterError, match="n = 0"):
        FunctionProblem(lorenz, 0, ("r",), [1.0])
    with pytest.raises(ParameterError, match="p0"):
        FunctionProblem(lorenz, 3, ("r", "sigma", "b"), [1.0, 2.0])
    with pytest.raises(ParameterError, match="p0"):
        FunctionProblem(lorenz, 3, ("r",), [1.0, 2.0])
    with pytest.raises(ParameterError, match="repeated"):
        FunctionProblem(lorenz, 3, ("r", "r", "b"), [1.0, 2.0, 3.0])


@pytest.mark.parametrize("ret, what", [(lambda x, p: np.zeros(2), "shape"),
                                       (lambda x, p: 1.0, "shape"),
                                       (lambda x, p: None, "None"),
                                       (lambda x, p: np.zeros(3) + 1j, "complex")])
def test_function_problem_checks_what_f_returns(ret, what) -> None:
    P = FunctionProblem(ret, 3, ("r",), [1.0])
    with pytest.raises(ParameterError, match=what):
        P.f(np.zeros((2, 3)), P.p0)


def test_continuation_checks_its_start() -> None:
    P = FunctionProblem(lorenz, 3, ("r", "sigma", "b"), [20.0, 10.0, 8.0 / 3.0])
    with pytest.raises(ParameterError, match="x0 has shape"):
        continuation(P, np.zeros(5), P.p0, "r")
    with pytest.raises(ParameterError, match="x0 .* not finite"):
        continuation(P, np.array([np.nan, 0.0, 0.0]), P.p0, "r")
    with pytest.raises(ParameterError, match="p has shape"):
        continuation(P, np.zeros(3), [1.0], "r")
    with pytest.raises(ParameterError, match="unknown continuation parameter"):
        continuation(P, np.zeros(3), P.p0, "q")


def test_jac_p_is_used_and_matches_differences() -> None:
    def jac_p(s, p):
        x, y, z = s
        return np.array([[0.0, y - x, 0.0], [x, 0.0, 0.0], [0.0, 0.0, -z]])

    P = FunctionProblem(lorenz, 3, ("r", "sigma", "b"), [20.0, 10.0, 8.0 / 3.0], jac_p=jac_p)
    Q = FunctionProblem(lorenz, 3, ("r", "sigma", "b"), [20.0, 10.0, 8.0 / 3.0])
    X = np.array([[1.0, 2.0, 3.0], [-0.5, 0.2, 4.0]])
    for i in range(3):
        np.testing.assert_allclose(P.fp(X, P.p0, i), Q.fp(X, Q.p0, i), atol=1e-7)


def test_warnings_of_the_users_function_are_collected(recwarn) -> None:
    def f(s, p):
        np.exp(np.array([1000.0]))             # overflows, harmlessly
        return np.array([p[0] * s[0] - s[0] ** 3])

    P = FunctionProblem(f, 1, ("mu",), [-1.0])
    br = continuation(P, np.zeros(1), P.p0, "mu",
                      settings=ContinuationSettings(p_min=-1.0, p_max=-0.5))
    assert "overflow" in br.message
    assert not [w for w in recwarn.list if issubclass(w.category, RuntimeWarning)]
    # on the result's own field: one entry per kind, with the number of times
    assert len(br.warnings) == 1 and br.warnings[0].startswith("overflow (")
    count = int(br.warnings[0].split("(")[1].split()[0])
    assert count >= len(br)                          # f is called at least once a point


def test_warnings_field_saves_and_old_files_load(tmp_path) -> None:
    import json
    import zipfile

    from continuation import EquilibriumBranch

    def f(s, p):
        np.exp(np.array([1000.0]))
        return np.array([p[0] * s[0] - s[0] ** 3])

    P = FunctionProblem(f, 1, ("mu",), [-1.0])
    br = continuation(P, np.zeros(1), P.p0, "mu", direction="both",
                      settings=ContinuationSettings(p_min=-1.0, p_max=-0.5))
    assert br.warnings and br.warnings[0].startswith("overflow (")
    path = tmp_path / "eq.npz"
    br.save(path)
    back = EquilibriumBranch.load(path)
    assert back.warnings == br.warnings
    # a file written before the field existed (its __meta__ without "warnings") loads,
    # with no warnings
    old = tmp_path / "old.npz"
    with zipfile.ZipFile(path) as zin, zipfile.ZipFile(old, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "__meta__.npy":
                with zin.open(item) as fh:
                    meta = json.loads(str(np.lib.format.read_array(fh)))
                del meta["warnings"]
                meta.pop("__sha256__", None)    # such files had no content hash either
                import io as _io
                buf = _io.BytesIO()
                np.lib.format.write_array(buf, np.array(json.dumps(meta)))
                data = buf.getvalue()
            zout.writestr(item, data)
    legacy = EquilibriumBranch.load(old)
    assert legacy.warnings == ()
    np.testing.assert_array_equal(legacy.param, br.param)
    # a run without warnings has none
    Q = FunctionProblem(lambda s, p: np.array([p[0] * s[0] - s[0] ** 3]), 1, ("mu",), [-1.0])
    clean = continuation(Q, np.zeros(1), Q.p0, "mu",
                         settings=ContinuationSettings(p_min=-1.0, p_max=-0.5))
    assert clean.warnings == ()
