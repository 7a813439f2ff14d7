"""The continuation engine on its own, on ODEs with known answers (independent of the gear):

* the Bautin (generalised Hopf) normal form - its fold-of-cycles curve is mu = -beta^2 / 4;
* the Lorenz system - Hopf at r = sigma (sigma + b + 3) / (sigma - b - 1);
* a pitchfork of equilibria (x' = mu x - x^3) and a pitchfork of cycles, with switching onto
  the bifurcating branch (x^2 = mu; z^2 = mu - 1);
* a period doubling with a closed form: a Hopf oscillator whose transverse pair turns by half
  the oscillator's phase, so the doubled orbit, its period and the PD curve are exact;
* the engine's surface: one verb, typed points bound to their problem, reversal and joining,
  save/load, CSV and DataFrame export, and a package that stands alone.
"""

from __future__ import annotations

import ast
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from continuation import (ContinuationSettings, CycleBranch, CyclePoint,
                                        EquilibriumBranch, EquilibriumPoint, FunctionProblem,
                                        HopfPoint,
                                        ParameterError, Status, Window, concatenate,
                                        continuation)

ENGINE = Path(__file__).resolve().parents[1] / "continuation"


# ----------------------------------------------------------------------------- problems
def bautin(x, p):
    """r' = r (mu + beta r^2 - r^4), theta' = 1."""
    mu, beta = p
    r2 = x[0] ** 2 + x[1] ** 2
    g = mu + beta * r2 - r2 ** 2
    return np.array([g * x[0] - x[1], x[0] + g * x[1]])


def lorenz(x, p):
    s, r, b = p
    return np.array([s * (x[1] - x[0]), r * x[0] - x[1] - x[0] * x[2], x[0] * x[1] - b * x[2]])


def lorenz_jac(x, p):
    s, r, b = p
    return np.array([[-s, s, 0.0], [r - x[2], -1.0, -x[0]], [x[1], x[0], -b]])


def cycle_pitchfork(x, p):
    """A Hopf oscillator (r^2 = mu on its cycle) and z' = (r^2 - 1) z - z^3."""
    (mu,) = p
    r2 = x[0] ** 2 + x[1] ** 2
    return np.array([mu * x[0] - x[1] - x[0] * r2, x[0] + mu * x[1] - x[1] * r2,
                     (r2 - 1.0) * x[2] - x[2] ** 3])


def twisted(x, p):
    """A Hopf oscillator (x, y) (r^2 = mu, period 2 pi) and a transverse pair w = (u, v) with
    w' = (lam + k [[x, y], [y, -x]]) w - |w|^2 w. In the frame turning by half the
    oscillator's phase the pair has constant coefficients, so on the cycle the transverse
    multipliers are -exp(2 pi (lam +- sqrt(k^2 mu - 1/4))): period doubling at
    mu = (lam^2 + 1/4) / k^2, and the doubled orbit has |w|^2 = lam + sqrt(k^2 mu - 1/4) and
    period 4 pi."""
    mu, lam, k = p
    X, Y, u, v = x
    r2 = X * X + Y * Y
    w2 = u * u + v * v
    return np.array([mu * X - Y - X * r2, X + mu * Y - Y * r2,
                     lam * u + k * (X * u + Y * v) - u * w2,
                     lam * v + k * (Y * u - X * v) - v * w2])


def _hopf(prob, x0, lo, hi, param):
    eq = continuation(prob, x0, prob.p0, param,
                      settings=ContinuationSettings(ds=0.1, p_min=lo, p_max=hi))
    return eq, eq.point("H", 1)


# ----------------------------------------------------------------------------- known answers
def test_bautin_fold_of_cycles_curve_is_exact() -> None:
    prob = FunctionProblem(bautin, 2, ("mu", "beta"), [-0.5, 1.0])
    _, h = _hopf(prob, np.zeros(2), -0.5, 0.5, "mu")
    assert h.criticality == "subcritical" and h.lyapunov > 0           # beta > 0
    cyc = continuation(h, settings=ContinuationSettings(ntst=20, ds_max=0.05, p_min=-1,
                                                        p_max=1))
    lpc = cyc.point("LPC", 1)
    assert lpc.param == pytest.approx(-0.25, abs=1e-10)          # -beta^2 / 4, beta = 1
    assert lpc.period == pytest.approx(2 * math.pi, rel=1e-10)
    curve = continuation(lpc, ("mu", "beta"), direction="both",
                         settings=ContinuationSettings(window=Window(-1.0, 0.1, 0.2, 1.5),
                                                       ntst=12, ds_max=0.06))
    assert curve.type == "LPC" and curve.status is Status.COMPLETED and len(curve) > 20
    assert curve.b.min() < 0.3 and curve.b.max() > 1.4            # across the window
    np.testing.assert_allclose(curve.a, -curve.b ** 2 / 4, atol=1e-9)
    # the critical orbit has r^2 = beta / 2 all along the curve
    r2 = curve.profiles[:, 0, 0] ** 2 + curve.profiles[:, 0, 1] ** 2
    np.testing.assert_allclose(r2, curve.b / 2, atol=1e-8)
    # a curve point as a start (CycleCurve.point_at): the LPC orbit there, bound to the
    # problem; the curve restarted from it starts at that point and stays on a = -b^2 / 4
    k = len(curve) // 2
    pt = curve.point_at(k)
    assert (pt.type, pt.param_name, pt.problem) == ("LPC", "mu", prob)
    assert (pt.p[0], pt.p[1]) == (curve.a[k], curve.b[k]) and pt.param == curve.a[k]
    np.testing.assert_array_equal(pt.profile, curve.profiles[k])
    again = continuation(pt, ("mu", "beta"), settings=ContinuationSettings(
        window=Window(-1.0, 0.1, curve.b[k] - 0.1, curve.b[k] + 0.1), ntst=12, ds_max=0.06))
    assert (again.a[0], again.b[0]) == pytest.approx((curve.a[k], curve.b[k]), abs=1e-9)
    assert len(again) > 2
    np.testing.assert_allclose(again.a, -again.b ** 2 / 4, atol=1e-9)
    with pytest.raises(ParameterError, match="index"):
        curve.point_at(len(curve))


def test_lorenz_hopf_point() -> None:
    s, b = 10.0, 8.0 / 3.0
    prob = FunctionProblem(lorenz, 3, ("sigma", "r", "b"), [s, 2.0, b], jac=lorenz_jac)
    c = math.sqrt(b * (2.0 - 1.0))
    eq, h = _hopf(prob, np.array([c, c, 1.0]), 1.5, 40.0, "r")
    assert h.param == pytest.approx(s * (s + b + 3) / (s - b - 1), rel=1e-10)   # 24.7368
    # at the Hopf point the characteristic polynomial s^3 + (sigma + b + 1) s^2 +
    # b (sigma + r) s + 2 b sigma (r - 1) has the roots +-i omega, omega^2 = b (sigma + r)
    assert h.omega == pytest.approx(math.sqrt(b * (s + h.param)), rel=1e-8)
    assert h.criticality == "subcritical"                      # the classical result for Lorenz
    assert eq.n_unstable[eq.param < h.param - 1e-6].max() == 0
    assert eq.n_unstable[eq.param > h.param + 1e-6].min() == 2


def test_pitchfork_of_equilibria_branch_switching() -> None:
    prob = FunctionProblem(lambda x, p: np.array([p[0] * x[0] - x[0] ** 3, -x[1]]), 2,
                           ("mu",), [-1.0])
    eq = continuation(prob, np.zeros(2), prob.p0, "mu",
                      settings=ContinuationSettings(ds=0.1, p_min=-1, p_max=1))
    bp = eq.point("BP", 1)
    assert isinstance(bp, EquilibriumPoint) and bp.param == pytest.approx(0.0, abs=1e-9)
    assert np.all(eq.n_unstable[eq.param > 1e-6] == 1)       # x = 0 loses stability
    other = continuation(bp, direction="both", settings=ContinuationSettings(ds=0.05,
                                                                             ds_max=0.1))
    assert other.status is Status.COMPLETED
    assert other.x[:, 0].min() == pytest.approx(-1.0) and other.x[:, 0].max() == pytest.approx(
        1.0)                                                   # both sides, to mu = 1
    np.testing.assert_allclose(other.x[:, 0] ** 2, other.param, atol=1e-10)
    assert np.all(other.n_unstable[np.abs(other.x[:, 0]) > 1e-3] == 0)   # supercritical


def test_pitchfork_of_cycles_branch_switching() -> None:
    prob = FunctionProblem(cycle_pitchfork, 3, ("mu",), [-0.5])
    _, h = _hopf(prob, np.zeros(3), -0.5, 2.0, "mu")
    cyc = continuation(h, settings=ContinuationSettings(ntst=20, ds_max=0.1))
    bp = cyc.point("BP", 1)
    assert bp.param == pytest.approx(1.0, abs=1e-8)          # r^2 = mu = 1
    assert cyc.n_unstable[cyc.param > 1.0 + 1e-6].min() == 1
    br = continuation(bp, direction="both", settings=ContinuationSettings(ds_max=0.1))
    assert br.status is Status.COMPLETED and br.param.max() == pytest.approx(2.0)
    z = br.profiles[:, 0, 2]
    assert z.min() == pytest.approx(-1.0, abs=1e-8) and z.max() == pytest.approx(1.0, abs=1e-8)
    np.testing.assert_allclose(z ** 2, br.param - 1.0, atol=1e-8)
    assert np.all(br.n_unstable == 0)


@pytest.fixture(scope="module")
def twisted_branch() -> tuple[FunctionProblem, CycleBranch]:
    prob = FunctionProblem(twisted, 4, ("mu", "lambda", "k"), [-0.5, -0.5, 1.0])
    _, h = _hopf(prob, np.zeros(4), -0.5, 1.5, "mu")
    return prob, continuation(h, settings=ContinuationSettings(ntst=30, ds_max=0.1))


def test_period_doubling_switching_onto_the_doubled_branch(twisted_branch) -> None:
    prob, cyc = twisted_branch
    pd = cyc.point("PD", 1)
    assert pd.param == pytest.approx(0.5, abs=1e-9)         # (lam^2 + 1/4) / k^2
    assert np.min(np.abs(pd.multipliers + 1.0)) < 1e-8
    dbl = continuation(pd, settings=ContinuationSettings(ds_max=0.1))
    assert dbl.status is Status.COMPLETED and dbl.param.max() == pytest.approx(1.5)
    np.testing.assert_allclose(dbl.period, 4 * math.pi, rtol=1e-10)
    w2 = dbl.profiles[:, 0, 2] ** 2 + dbl.profiles[:, 0, 3] ** 2
    np.testing.assert_allclose(w2, -0.5 + np.sqrt(dbl.param - 0.25), atol=1e-9)
    assert np.all(dbl.n_unstable == 0)                       # the doubled orbit is stable
    assert cyc.n_unstable[cyc.param > 0.5 + 1e-6].min() == 1 # the primary orbit is not
    # a time simulation started on a doubled orbit returns to it after two laps (not one)
    from scipy.integrate import solve_ivp
    k = len(dbl) - 1
    t, X = dbl.orbit(k, 8)
    q = np.array([dbl.param[k], -0.5, 1.0])
    sol = solve_ivp(lambda _t, x: twisted(x, q), (0, dbl.period[k]), X[0], rtol=1e-11,
                    atol=1e-12, dense_output=True)
    half = sol.sol(dbl.period[k] / 2)
    assert np.linalg.norm(sol.y[:, -1] - X[0]) < 1e-7
    assert np.linalg.norm(half[2:] + X[0][2:]) < 1e-7        # w has turned by pi
    assert np.linalg.norm(half[2:] - X[0][2:]) > 0.1


def test_period_doubling_curve_is_exact(twisted_branch) -> None:
    _, cyc = twisted_branch
    curve = continuation(cyc.point("PD", 1), ("mu", "lambda"), direction="both",
                         settings=ContinuationSettings(window=Window(0.0, 2.0, -1.0, -0.2),
                                                       ntst=16, ds_max=0.06))
    assert curve.type == "PD" and curve.status is Status.COMPLETED and len(curve) > 10
    assert curve.b.min() == pytest.approx(-1.0, abs=0.05)
    assert curve.b.max() == pytest.approx(-0.2, abs=0.05)
    np.testing.assert_allclose(curve.a, curve.b ** 2 + 0.25, atol=1e-9)
    np.testing.assert_allclose(curve.period, 2 * math.pi, rtol=1e-9)


# ----------------------------------------------------------------------------- the surface
def test_points_are_typed_bound_and_restart_without_relocation() -> None:
    prob = FunctionProblem(bautin, 2, ("mu", "beta"), [-0.5, -1.0])   # supercritical
    eq, h = _hopf(prob, np.zeros(2), -0.5, 0.5, "mu")
    assert isinstance(eq, EquilibriumBranch) and isinstance(h, HopfPoint)
    assert h.problem is prob and h.value("beta") == -1.0 and h.criticality == "supercritical"
    assert h.settings.p_max == 0.5
    cyc = continuation(h)                          # inherits the window mu in [-0.5, 0.5]
    assert isinstance(cyc.special_points[0], HopfPoint)
    assert cyc.param.max() == pytest.approx(0.5)
    assert cyc.settings.ntst == 40 and cyc.settings.ds_max == 2.0     # kind defaults
    end = cyc.point("EP", -1)
    assert isinstance(end, CyclePoint)
    # restart from the end point: continues the same branch back down
    back = continuation(end, direction=-1, settings=ContinuationSettings(p_min=0.1))
    assert back.param[-1] == pytest.approx(0.1) and back.param[0] == pytest.approx(0.5)
    r2 = back.profiles[:, 0, 0] ** 2 + back.profiles[:, 0, 1] ** 2
    np.testing.assert_allclose(r2 + r2 ** 2, back.param, atol=1e-8)   # mu - r^2 - r^4 = 0
    with pytest.raises(ParameterError, match="0 point.*'LPC'"):
        cyc.point("LPC", 1)
    with pytest.raises(ParameterError, match="direction"):
        continuation(h, direction=2)
    with pytest.raises(ParameterError, match="LPC, TR or PD"):
        continuation(end, ("mu", "beta"))


def test_reverse_concatenate_save_load_and_export(tmp_path) -> None:
    prob = FunctionProblem(bautin, 2, ("mu", "beta"), [-0.5, 1.0])
    eq, h = _hopf(prob, np.zeros(2), -0.5, 0.5, "mu")
    cyc = continuation(h, settings=ContinuationSettings(ntst=16, ds_max=0.1, p_min=-1,
                                                        p_max=0.5))
    rev = cyc.reversed()
    np.testing.assert_array_equal(rev.param, cyc.param[::-1])
    assert [s.type for s in rev.special_points] == [s.type for s in cyc.special_points][::-1]
    assert rev.point("LPC", 1).param == cyc.point("LPC", 1).param
    # a located point lies within one step of the stored point it is indexed at: |d mu| <=
    # ds_max = 0.1 (the bound, not a fit to the run: measured 2.5e-3 at most here)
    assert all(rev.param[s.index] == pytest.approx(s.param, abs=0.1) for s in
               rev.special_points)
    joined = concatenate(rev, cyc)                  # ends where it began: shared point once
    assert len(joined) == 2 * len(cyc) - 1
    assert [s.type for s in joined.points("LPC")] == ["LPC", "LPC"]
    cyc.save(tmp_path / "c.npz")
    back = CycleBranch.load(tmp_path / "c.npz")
    assert back.problem is None and back.settings == cyc.settings
    assert back.status is Status.COMPLETED
    assert [type(s) for s in back.special_points] == [type(s) for s in cyc.special_points]
    lpc = back.with_problem(prob).point("LPC", 1)
    np.testing.assert_array_equal(lpc.profile, cyc.point("LPC", 1).profile)
    assert lpc.problem is prob
    cyc.to_csv(tmp_path / "c.csv")
    lines = (tmp_path / "c.csv").read_text().splitlines()
    assert lines[0].startswith("mu,period,") and len(lines) == len(cyc) + 1
    assert sum("LPC" in ln for ln in lines) == 1
    pd = pytest.importorskip("pandas")
    df = eq.to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == len(eq)
    assert list(df["special"]).count("H") == 1


def test_edge_of_the_domain_ends_a_branch_not_a_failure() -> None:
    class Damped(FunctionProblem):
        def check_parameters(self, p):
            if p[0] < 0:
                raise ParameterError(f"c = {p[0]} must be >= 0")

    prob = Damped(lambda x, p: np.array([-(1.0 + p[0]) * x[0] + p[0]]), 1, ("c",), [1.0])
    eq = continuation(prob, np.zeros(1), prob.p0, "c", direction=-1,
                      settings=ContinuationSettings(ds=0.1, ds_max=0.2))
    assert eq.status is Status.COMPLETED and "edge of the problem's domain" in eq.message
    assert 0.0 <= eq.param[-1] < 1e-6                     # it got to c = 0
    np.testing.assert_allclose(eq.x[:, 0], eq.param / (1 + eq.param), atol=1e-12)


def test_loading_checks_the_branch(tmp_path) -> None:
    import dataclasses

    from continuation.io import ResultFileError, save_dataclass
    prob = FunctionProblem(bautin, 2, ("mu", "beta"), [-0.5, 1.0])
    eq, _ = _hopf(prob, np.zeros(2), -0.5, 0.5, "mu")
    save_dataclass(dataclasses.replace(eq, x=eq.x[:-2]), tmp_path / "short.npz")
    with pytest.raises(ResultFileError, match="short.npz.*x has"):
        EquilibriumBranch.load(tmp_path / "short.npz")
    save_dataclass(dataclasses.replace(eq, param=eq.param * np.nan), tmp_path / "nan.npz")
    with pytest.raises(ResultFileError, match="nan.npz.*non-finite"):
        EquilibriumBranch.load(tmp_path / "nan.npz")


_PROJECT = ("gear", "reduced_model", "multibody", "analyses", "comparison", "mlg_shimmy")


def test_engine_source_has_no_gear_words() -> None:
    # the engine knows nothing of gears: units, parameter names and observables come from
    # the problem (a word here would be a unit or a name the engine assumed)
    words = re.compile(r"shimmy|\btyres?\b|\btires?\b|\bFz\b|m/s|\[s\]|\bseconds\b|"
                       r"\bgears?\b|landing|\bMLG\b|\bpsi\b|side-stay|rad/s|\[Hz\]", re.I)
    found = [f"{f.name}:{i}: {line.strip()}" for f in sorted(ENGINE.glob("*.py"))
             for i, line in enumerate(f.read_text().splitlines(), 1) if words.search(line)]
    assert not found, "\n".join(found)


def test_nothing_outside_the_engine_imports_its_private_parts() -> None:
    # the engine's surface is its __init__ and its public modules; a private module or name
    # (underscored) is the engine's own business (tests and benchmarks of the internals
    # excepted)
    root = ENGINE.parent
    bad = []
    for pkg in _PROJECT:
        for f in (root / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.ImportFrom) and node.level == 0 and (
                        node.module or "").split(".")[0] == "continuation":
                    parts = node.module.split(".")[1:] + [a.name for a in node.names]
                    if any(x.startswith("_") and x != "__all__" for x in parts):
                        bad.append(f"{f.relative_to(root)}: from {node.module} import "
                                   f"{', '.join(a.name for a in node.names)}")
                elif isinstance(node, ast.Import):
                    for a in node.names:
                        if a.name.split(".")[0] == "continuation" and any(
                                x.startswith("_") for x in a.name.split(".")[1:]):
                            bad.append(f"{f.relative_to(root)}: import {a.name}")
    assert not bad, "\n".join(bad)


def test_engine_stands_alone(tmp_path) -> None:
    # nothing in the engine imports the gear ...
    for f in ENGINE.glob("*.py"):
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                assert node.level <= 1, f"{f.name} imports from outside the engine"
                assert not (node.module or "").startswith(_PROJECT), f.name
            elif isinstance(node, ast.Import):
                assert not any(a.name.startswith(_PROJECT) for a in node.names), f.name
    # ... so the folder lifted out as a package of its own works unchanged
    # (with its __pycache__: numba's cache of the compiled kernels is keyed on each source
    # file's stamp, which copytree keeps, so the copy does not compile them all again)
    shutil.copytree(ENGINE, tmp_path / "contengine")
    code = ("import numpy as np\n"
            "from contengine import FunctionProblem, ContinuationSettings, continuation\n"
            "p = FunctionProblem(lambda x, q: np.array([q[0]*x[0] - x[1] - x[0]*(x[0]**2"
            "+x[1]**2), x[0] + q[0]*x[1] - x[1]*(x[0]**2+x[1]**2)]), 2, ('mu',), [-0.5])\n"
            "eq = continuation(p, np.zeros(2), p.p0, 'mu', settings=ContinuationSettings("
            "p_min=-0.5, p_max=0.5, ds=0.1))\n"
            "print(eq.point('H', 1).param)\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert abs(float(out.stdout.strip())) < 1e-9


def test_statuses_combine_in_one_severity_order() -> None:
    # issue 23: comparison/ took the alphabetically first status, mlg_shimmy had its own list;
    # now both use continuation.worst_status and its one order
    import dataclasses
    import itertools

    from continuation import STATUS_SEVERITY, Status, worst_status
    from mlg_shimmy._common import status_of

    assert [str(s) for s in STATUS_SEVERITY] == ["completed", "max_steps", "failed",
                                                 "interrupted"]
    assert worst_status([]) is Status.COMPLETED
    # where the alphabetical choice was wrong: failed + interrupted is interrupted, and
    # max_steps + failed is failed (alphabetical happened to agree there)
    assert sorted({"failed", "interrupted"})[0] == "failed"
    assert worst_status(["failed", "interrupted"]) is Status.INTERRUPTED
    assert worst_status(["max_steps", "completed", "failed"]) is Status.FAILED
    assert worst_status(["completed", "max_steps"]) is Status.MAX_STEPS
    for a, b in itertools.product(STATUS_SEVERITY, repeat=2):
        assert worst_status([a, b]) is max(a, b, key=STATUS_SEVERITY.index)
    with pytest.raises(ValueError):
        worst_status(["done"])

    @dataclasses.dataclass(frozen=True)
    class Part:
        status: str

    @dataclasses.dataclass(frozen=True)
    class Whole:
        parts: tuple

    whole = Whole((Part("failed"), Part("interrupted"), Part("settled")))   # 'settled': ignored
    assert status_of(whole)[0] == "interrupted"
    assert status_of(Whole((Part("completed"), Part("max_steps"))))[0] == "max_steps"
    # no other order of statuses in the studies, the comparison or the CLI
    root = Path(__file__).resolve().parents[1]
    for pkg in ("analyses", "comparison", "mlg_shimmy", "gear", "reduced_model", "multibody"):
        for f in (root / pkg).rglob("*.py"):
            text = f.read_text()
            assert "sorted(statuses" not in text and '("completed", "max_steps"' not in text, f
