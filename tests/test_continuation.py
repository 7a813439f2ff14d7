"""The continuation engine: a textbook case with a closed-form answer, then the paper's
one-parameter diagrams (Figs. 9 and 13), cross-checked against time simulation, the
eigenvalues of straight rolling, mesh refinement and variational integration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from analyses.bifurcation import BifurcationDiagram, bifurcation_diagram, hopf_points
from continuation import (
    ContinuationSettings,
    CycleBranch,
    FunctionProblem,
    continuation,
    orbit_guess_from_samples,
)
from reduced_model import Parameters, linear_analysis, simulate
from reduced_model.problem import MLGProblem


# ----------------------------------------------------------------------------- Hopf normal form
def normal_form(x, p):
    """x' = mu x - w y + s x r^2 + h.o.t., y' = w x + mu y + s y r^2, z' = -z (+ x^2)."""
    mu, om, sig = p
    r2 = x[0] ** 2 + x[1] ** 2
    return np.array([mu * x[0] - om * x[1] + sig * x[0] * r2 + 0.3 * x[0] ** 5,
                     om * x[0] + mu * x[1] + sig * x[1] * r2,
                     -x[2] + x[0] ** 2])


def _nf_problem(sig: float) -> FunctionProblem:
    return FunctionProblem(normal_form, 3, ("mu", "omega", "sigma"), [-0.5, 2.0, sig])


def _first_hopf(prob, x0, p, param: str, lo: float, hi: float):
    """The first Hopf point of the equilibrium branch from (x0, p[param] = lo) up to hi."""
    q = np.array(p, dtype=float)
    q[prob.index(param)] = lo
    eq = continuation(prob, x0, q, param,
                      settings=ContinuationSettings(ds=0.05, ds_max=0.25, p_min=lo, p_max=hi))
    return eq.point("H", 1)


@pytest.mark.parametrize("sig", [-1.0, 0.5])
def test_normal_form_hopf_point_and_lyapunov(sig: float) -> None:
    prob = _nf_problem(sig)
    br = continuation(prob, np.zeros(3), prob.p0, "mu",
                      settings=ContinuationSettings(ds=0.1, ds_max=0.2, p_min=-0.5, p_max=0.5))
    (h,) = br.hopf_points()
    assert h.param == pytest.approx(0.0, abs=1e-10)
    assert h.omega == pytest.approx(2.0, rel=1e-10)
    # l1 = Re(c1) / omega with c1 = 2 sigma for the normalisation q^H q = 1 (Kuznetsov);
    # the x^5 and x^2 terms do not enter l1 but test the finite-difference forms
    assert h.lyapunov == pytest.approx(2 * sig / 2.0, rel=1e-4)
    assert h.criticality == ("supercritical" if sig < 0 else "subcritical")
    assert br.status == "completed"
    assert np.all(br.n_unstable[br.param < -1e-6] == 0)
    assert np.all(br.n_unstable[br.param > 1e-6] == 2)


def test_normal_form_cycles_closed_form() -> None:
    # x^5 term removed so that the orbits are exact circles r^2 = -mu / sigma, T = pi
    prob = FunctionProblem(lambda x, p: normal_form(x, p) - np.array([0.3 * x[0] ** 5, 0, x[0] ** 2]),
                           3, ("mu", "omega", "sigma"), [0.0, 2.0, -1.0])
    h = _first_hopf(prob, np.zeros(3), prob.p0, "mu", -0.5, 0.5)
    br = continuation(h, settings=ContinuationSettings(ds=0.05, ds_max=0.1, p_min=-1,
                                                       p_max=0.8, ntst=20, ncol=4))
    mu = br.param
    assert br.status == "completed" and mu.max() == pytest.approx(0.8)
    np.testing.assert_allclose(br.amplitudes[:, 0], np.sqrt(mu), atol=1e-9)
    np.testing.assert_allclose(br.period, math.pi, atol=1e-9)
    # multipliers: trivial 1, radial exp(-2 mu T), transverse exp(-T)
    T = math.pi
    for k in (5, len(mu) - 1):
        got = np.sort(np.abs(br.multipliers[k]))[::-1]
        np.testing.assert_allclose(got, np.sort([1.0, math.exp(-2 * mu[k] * T), math.exp(-T)])[::-1],
                                   rtol=1e-8, atol=1e-10)
    assert np.all(br.stable) and br.trivial_error.max() < 1e-8


def test_subcritical_branch_is_unstable_and_bends_back() -> None:
    prob = FunctionProblem(lambda x, p: normal_form(x, p) - np.array([0.3 * x[0] ** 5, 0, 0]),
                           3, ("mu", "omega", "sigma"), [0.0, 2.0, 0.5])
    h = _first_hopf(prob, np.zeros(3), prob.p0, "mu", -0.5, 0.5)
    br = continuation(h, settings=ContinuationSettings(ds=0.05, ds_max=0.1, p_min=-0.5,
                                                       p_max=0.5, ntst=20, ncol=4))
    assert np.all(br.param[1:] < 0)            # orbits exist for mu < 0 only
    assert np.all(br.n_unstable[1:] == 1)      # one multiplier outside the unit circle
    np.testing.assert_allclose(br.amplitudes[1:, 0], np.sqrt(-br.param[1:] / 0.5), rtol=1e-6)


def test_failure_is_reported_with_partial_branch() -> None:
    # a right-hand side that stops being defined beyond mu = 0.2: the run must stop there,
    # say where and why, and keep the points computed before
    def f(x, p):
        bad = np.nan if p[0] > 0.2 else 0.0
        return np.array([-(x[0] - p[0]) + bad, -x[1]])

    prob = FunctionProblem(f, 2, ("mu",), [-0.5])
    br = continuation(prob, np.zeros(2), prob.p0, "mu",
                      settings=ContinuationSettings(ds=0.05, ds_max=0.05, p_min=-0.5, p_max=0.5))
    assert br.status == "failed"
    assert "corrector failed at mu = 0.2" in br.message or "corrector failed at mu = 0.19999" in br.message
    assert "non-finite" in br.message
    assert br.param.size > 10 and br.param.max() <= 0.2
    np.testing.assert_allclose(br.x[:, 0], br.param, atol=1e-12)


# ----------------------------------------------------------------------------- the landing gear
@pytest.fixture(scope="module")
def fig9a() -> BifurcationDiagram:
    return bifurcation_diagram(Parameters(mu=0.0), 2e5, isolas=False)


@pytest.fixture(scope="module")
def fig9b() -> BifurcationDiagram:
    return bifurcation_diagram(Parameters(mu=0.0), 4e5, isolas=False)


def test_fig9a_two_supercritical_hopf_points_joined_by_psi_shimmy(fig9a) -> None:
    hopf = fig9a.hopf.hopf
    assert len(hopf) == 2
    assert all(h.criticality == "supercritical" and h.mode_family == "psi" for h in hopf)
    (br,) = fig9a.branches
    assert br.special_points[0].type == "H" and br.special_points[-1].type == "H"
    assert br.special_points[-1].param == pytest.approx(hopf[1].param, rel=1e-8)
    (iv,) = br.stable_intervals()
    assert iv[2] == "psi"
    assert iv[0] == pytest.approx(hopf[0].param, rel=1e-8) and iv[1] == pytest.approx(
        hopf[1].param, rel=1e-8)
    assert not [s for s in br.special_points if s.type in ("TR", "LPC", "PD")]


def test_hopf_points_match_eigenvalue_sign_changes(fig9a, fig9b) -> None:
    # independent check: bisection on the growth rate of the leading mode of each family
    for diag in (fig9a, fig9b):
        p = diag.params
        for h in diag.hopf.hopf:
            def growth(V: float) -> float:
                # growth rate of the mode with the Hopf point's frequency
                la = linear_analysis(p, V, diag.Fz)
                m = min(la.oscillatory_modes(), key=lambda m: abs(m.freq_hz - h.freq_hz))
                return m.growth_rate
            a, b = h.param * (1 - 1e-3), h.param * (1 + 2e-3)
            ga, gb = growth(a), growth(b)
            assert ga * gb < 0
            for _ in range(40):
                c = 0.5 * (a + b)
                gc = growth(c)
                if gc == 0.0:
                    a = b = c
                    break
                if gc * ga < 0:
                    b = c
                else:
                    a, ga = c, gc
            assert h.param == pytest.approx(0.5 * (a + b), rel=1e-7)


def test_fig9b_delta_pair_and_torus_points(fig9b) -> None:
    fams = [h.mode_family for h in fig9b.hopf.hopf]
    assert fams.count("delta") >= 2 and fams.count("psi") == 2
    by_type = {}
    for br in fig9b.branches:
        for a, b, dof in br.stable_intervals():
            by_type.setdefault(dof, []).append((a, b))
    psi_iv = max(by_type["psi"], key=lambda iv: iv[1] - iv[0])
    delta_iv = max(by_type["delta"], key=lambda iv: iv[1] - iv[0])
    # paper: bistability for V in (19.5, 205.7), bounded by torus bifurcations
    lo, hi = delta_iv[0], psi_iv[1]
    assert hi == pytest.approx(205.7, rel=5e-4)
    # the lower end is the mesh-converged 20.0460 (NTST 20, 40 and 80, docs/validation.md;
    # measured 20.046004 here); it differs from the paper's 19.5 by 2.8 %, a difference of the
    # model, not of the numerics ("Where the project and the paper differ"), so the paper's
    # tolerance is that difference and not a multiple of a numerical error
    assert lo == pytest.approx(20.0460, abs=1e-4)
    assert lo == pytest.approx(19.5, rel=0.03)
    tr = [s.param for br in fig9b.branches for s in br.special_points if s.type == "TR"]
    assert min(abs(t - hi) for t in tr) < 1e-6 and min(abs(t - lo) for t in tr) < 1e-6


def test_branch_agrees_with_long_simulation(fig9a) -> None:
    # the continued orbit at V = 40 m/s against a 40 s simulation (period and amplitude)
    (br,) = fig9a.branches
    k = int(np.argmin(np.abs(br.param - 40.0)))
    V = float(br.param[k])
    run = simulate(Parameters(mu=0.0), V, 2e5, 40.0, rtol=1e-10, atol=1e-12, sample_rate=4000)
    ss = run.window(30.0, 40.0)
    m = run.t >= 30.0
    T_sim = orbit_guess_from_samples(run.t[m], run.x[m], component=0)[0]  # mean-crossings
    assert br.period[k] == pytest.approx(T_sim, rel=1e-6)
    assert 1.0 / ss.dominant_freq_hz["psi"] == pytest.approx(T_sim, rel=1e-4)  # FFT estimate
    assert br.observable("psi", "amp")[k] == pytest.approx(ss.psi_amplitude_deg, rel=1e-4)
    assert br.observable("psi")[k] == pytest.approx(ss.psi_max_deg, rel=1e-4)
    assert br.dominant_dof[k] == ss.dominant_dof == "psi"


def test_floquet_multipliers_against_variational_integration(fig9b) -> None:
    br = max(fig9b.branches, key=lambda b: b.param.size)
    k = br.param.size // 2
    t, X = br.orbit(k, 8)
    prob = MLGProblem(Parameters(mu=0.0))
    p = prob.with_values(V=float(br.param[k]), Fz=4e5)
    T = float(br.period[k])

    def rhs(_t, z):
        x = z[:7]
        Phi = z[7:].reshape(7, 7)
        f, J = prob.f_fx(x[None, :], p)
        return np.concatenate([f[0], (J[0] @ Phi).ravel()])

    sol = solve_ivp(rhs, (0, T), np.concatenate([X[0], np.eye(7).ravel()]), rtol=1e-11,
                    atol=1e-12, method="DOP853")
    mu_var = np.linalg.eigvals(sol.y[7:, -1].reshape(7, 7))
    got = br.multipliers[k]
    for m in got:
        assert np.min(np.abs(mu_var - m)) < 1e-5
    assert br.trivial_error[k] < 1e-7


def test_mesh_refinement_converges() -> None:
    # the torus point at the left end of the delta-shimmy interval, Fz = 4e5 N
    prob = MLGProblem(Parameters(mu=0.0))
    h = _first_hopf(prob, np.zeros(7), prob.with_values(Fz=4e5), "V", 7.5, 8.5)
    assert h.param == pytest.approx(7.927, abs=1e-3)
    vals = []
    for ntst in (10, 20, 40):
        br = continuation(h, settings=ContinuationSettings(ds=0.05, ds_max=2.0, p_min=0.05,
                                                           p_max=30.0, ntst=ntst, ncol=4))
        (tr,) = [s.param for s in br.special_points if s.type == "TR"]
        vals.append(tr)
    d1, d2 = abs(vals[0] - vals[2]), abs(vals[1] - vals[2])
    assert d2 < d1 and d2 < 1e-4 * vals[2]


@pytest.mark.slow
def test_fig13_isola_and_tristability() -> None:
    d = bifurcation_diagram(Parameters(mu=24.0), 5e5)
    isolas = [br for br, o in zip(d.branches, d.origins) if o.startswith("simulation")]
    loop = [br for br in isolas if br.closed]
    assert loop, "the psi-shimmy loop was not found"
    lpc = sorted(s.param for s in loop[0].special_points if s.type == "LPC")
    assert len(lpc) == 2
    ivs = d.stable_intervals()
    kinds = {dof for _, _, dof in ivs}
    assert kinds == {"psi", "delta", "beta"}
    # paper: all three stable for V in (14.6, 44.2): right end the psi-shimmy fold, left end a
    # torus point of delta-shimmy
    assert lpc[1] == pytest.approx(44.2, rel=1e-3)
    around30 = [(a, b, dof) for a, b, dof in ivs if a < 30.0 < b]
    assert {dof for _, _, dof in around30} == {"psi", "delta", "beta"}
    lo = max(a for a, _, _ in around30)
    hi = min(b for _, b, _ in around30)
    assert lo == pytest.approx(14.6, rel=0.02) and hi == pytest.approx(44.2, rel=1e-3)


def test_diagram_roundtrip_and_json(tmp_path, fig9b) -> None:
    fig9b.save(tmp_path / "d.npz")
    back = BifurcationDiagram.load(tmp_path / "d.npz")
    assert back.summary() == fig9b.summary()
    np.testing.assert_array_equal(back.branches[1].profiles, fig9b.branches[1].profiles)
    br = fig9b.branches[1]
    br.save(tmp_path / "b.npz")
    assert CycleBranch.load(tmp_path / "b.npz").stable_intervals() == br.stable_intervals()


def test_hopf_scan_reports_window_errors() -> None:
    from reduced_model import ParameterError
    with pytest.raises(ParameterError, match="0 < v_min < v_max"):
        hopf_points(Parameters(), 2e5, 10.0, 5.0)
    with pytest.raises(ParameterError, match="Fz"):
        hopf_points(Parameters(), -1.0)


def test_diagram_exports_one_row_per_orbit(tmp_path, fig9b) -> None:
    import csv
    fig9b.to_csv(tmp_path / "d.csv")
    raw = list(csv.DictReader((tmp_path / "d.csv").open()))
    # the header carries the units ('name [unit]', docs/cli.md); the rows read by name
    header = list(raw[0])
    assert {"V [m/s]", "period [s]", "psi_max [deg]", "delta_max [mm]"} <= set(header)
    rows = [{k.split(" [")[0]: v for k, v in r.items()} for r in raw]
    assert len(rows) == sum(len(br) for br in fig9b.branches)
    tr = sorted(float(r["V"]) for r in rows if "TR" in r["special"])
    # the labelled rows are the stored orbits nearest the torus points
    assert tr == sorted(float(br.param[s.index]) for br in fig9b.branches
                        for s in br.special_points if s.type == "TR")
    assert min(abs(v - 20.046) for v in tr) < 3.0 and min(abs(v - 205.686) for v in tr) < 3.0
    k = max(range(len(fig9b.branches)), key=lambda i: len(fig9b.branches[i]))
    mine = [r for r in rows if int(r["branch"]) == k]
    np.testing.assert_allclose([float(r["period"]) for r in mine], fig9b.branches[k].period)
    pd = pytest.importorskip("pandas")
    df = fig9b.to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == len(rows)
    assert df.attrs["units"]["V"] == "m/s" and df.attrs["units"]["psi_max"] == "deg"


@pytest.mark.slow
def test_failed_slice_branch_is_recomputed_on_a_finer_mesh() -> None:
    # mu = 20 deg, Fz = 854 kN (a slice of the default atlas panel), the diagrams' slice mesh
    # NTST = 20: the branch from the low-speed Hopf point fails its corrector at V = 142.7 m/s
    # (the orbit outgrows the mesh); the slice recomputes it on NTST = 40, which runs to its
    # end, and says so. (Until the Newton-chord corrector the slice Fz = 781 kN failed so at
    # V = 172.7; it now runs to its end on NTST = 20.)
    fz = 1e6 * 20.5 / 24
    kw = dict(isolas=False, v_scan_max=1050.0, ds_max=(350 - 0.05) / 40, labels=False)
    d = bifurcation_diagram(Parameters(mu=20.0), fz, 0.05, 350.0, ntst=20, **kw)
    assert d.status == "completed"
    (note,) = [n for n in d.notes if "recomputed on NTST = 40" in n]
    assert "on NTST = 20 corrector failed at V = 142.7" in note
    refined = [br for br in d.branches if br.settings.ntst == 40]
    assert len(refined) == 1 and refined[0].status == "completed"
    assert refined[0].param.max() > 175.0           # past where NTST = 20 failed
    # the same branch as a slice computed on NTST = 40 throughout
    d40 = bifurcation_diagram(Parameters(mu=20.0), fz, 0.05, 350.0, ntst=40, **kw)
    ref = min(d40.branches, key=lambda b: abs(b.param[0] - refined[0].param[0]))
    assert [(s.type, round(s.param, 6)) for s in ref.special_points] == \
        [(s.type, round(s.param, 6)) for s in refined[0].special_points]
