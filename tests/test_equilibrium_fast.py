"""The compiled path of equilibrium branches (a problem with an ``equilibrium_evaluator``)
against the generic NumPy path (the same problem without it) and against the special points
the NumPy path gave before the compiled one existed; and the compiled pieces
(continuation/_equilibrium_kernels.py) against NumPy."""

from __future__ import annotations

import numpy as np
import pytest

from reduced_model import Parameters
from continuation import ContinuationSettings, continuation
from continuation._equilibrium_kernels import (bordered_det, bordered_solve,
                                                             point_tests, sort_eigenvalues)
from continuation.equilibria import _hopf_tests, match_eigenvalues, real_eigenvalues
from reduced_model.errors import ParameterError
from reduced_model.problem import MLGProblem

#: The straight-rolling runs of benchmarks/bench_auto.py: (mu [deg], Fz [N]).
CASES = {"mu0": (0.0, 4e5), "mu24": (24.0, 5e5)}

#: (V, l1) of the Hopf points of the NumPy path at commit ffa7b5a (128 points each).
RECORDED_HOPF = {
    "mu0": [(1.2145264955132724, -0.00013778417112310286),
            (3.1080632841669296, -0.00011100216670114137),
            (7.927017502037882, -4.5466608025500785e-05),
            (214.59886524348235, -0.00015480606459017135),
            (332.6382684473116, -0.00010369162367053361)],
    "mu24": [(2.7222244880520505, -5.291015010348441e-05),
             (10.511342140898384, 0.00010792541797379793),
             (184.07614044881257, 0.0014216332536288927)],
}


class _GenericMLG(MLGProblem):
    """The gear without its fast evaluator: the engine's generic NumPy path."""

    def equilibrium_evaluator(self, p, i):
        return None


def _branch(problem: MLGProblem, fz: float):
    settings = ContinuationSettings(ds=0.05, ds_max=3.0, p_min=0.05, p_max=350.0,
                                    max_steps=3000)
    return continuation(problem, np.zeros(7), problem.with_values(V=0.05, Fz=fz), "V",
                        settings=settings, labels=False)


@pytest.fixture(scope="module", params=sorted(CASES))
def branches(request):
    mu, fz = CASES[request.param]
    fast = _branch(MLGProblem(Parameters(mu=mu)), fz)
    generic = _branch(_GenericMLG(Parameters(mu=mu)), fz)
    return request.param, fast, generic


def test_compiled_path_gives_the_generic_numbers(branches):
    _, fast, generic = branches
    assert fast.param.size == generic.param.size
    np.testing.assert_allclose(fast.param, generic.param, rtol=1e-9, atol=0)
    np.testing.assert_allclose(fast.x, generic.x, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(fast.n_unstable, generic.n_unstable)
    assert [(s.type, s.index) for s in fast.special_points] == \
        [(s.type, s.index) for s in generic.special_points]
    for a, b in zip(fast.special_points, generic.special_points):
        assert a.param == pytest.approx(b.param, rel=1e-9)
        if a.type == "H":
            assert a.lyapunov == pytest.approx(b.lyapunov, rel=1e-6)
            assert a.omega == pytest.approx(b.omega, rel=1e-9)


def test_hopf_points_as_recorded(branches):
    case, fast, generic = branches
    for br in (fast, generic):
        # the branch covers the window in steps no longer than ds_max (V has weight 1), and
        # ends at its end: what the run promises, not how many steps it took
        assert br.status == "completed"
        assert (br.param[0], br.param[-1]) == (pytest.approx(0.05, abs=1e-12),
                                               pytest.approx(350.0, abs=1e-9))
        assert np.all(np.diff(br.param) > 0) and np.max(np.diff(br.param)) <= 3.0 + 1e-12
        hopf = [(h.param, h.lyapunov) for h in br.hopf_points()]
        assert len(hopf) == len(RECORDED_HOPF[case])
        for (v, l1), (v0, l10) in zip(hopf, RECORDED_HOPF[case]):
            assert v == pytest.approx(v0, rel=1e-9)
            assert l1 == pytest.approx(l10, rel=1e-6)


def test_evaluator_is_f_fx_fp():
    prob = MLGProblem(Parameters(mu=24.0))
    p = prob.with_values(V=30.0, Fz=5e5)
    rng = np.random.default_rng(3)
    for i, scale in ((0, 300.0), (1, 6e5)):
        evaluate = prob.equilibrium_evaluator(p, i)
        for _ in range(20):
            y = np.append(0.1 * rng.normal(size=7), scale * rng.uniform(0.01, 1.0))
            q = p.copy()
            q[i] = y[7]
            F, J, Fp = prob.f_fx_fp(y[None, :7], q, i)
            F2, DF = evaluate(y)
            np.testing.assert_array_equal(F2, F[0])
            np.testing.assert_array_equal(DF, np.hstack([J[0], Fp[0][:, None]]))
    assert prob.equilibrium_evaluator(p, 2) is None
    with pytest.raises(ParameterError, match="V = "):
        prob.equilibrium_evaluator(p, 0)(np.append(np.zeros(7), -1.0))


def test_bordered_solve_and_det_as_numpy():
    rng = np.random.default_rng(0)
    for m in (2, 5, 8, 12):
        for _ in range(20):
            DF = rng.normal(size=(m - 1, m)) * 10.0 ** rng.uniform(-3, 3, size=(m - 1, 1))
            r = rng.normal(size=m)
            rhs = rng.normal(size=m)
            A = np.vstack([DF, r])
            z = bordered_solve(DF, r, rhs)
            np.testing.assert_allclose(A @ z, rhs, rtol=0, atol=1e-9 * np.abs(A).max()
                                       * np.abs(z).max() + 1e-12)
            np.testing.assert_allclose(z, np.linalg.solve(A, rhs), rtol=1e-8, atol=1e-12)
            assert bordered_det(DF, r) == pytest.approx(np.linalg.det(A), rel=1e-10)
    DF = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0]])
    with pytest.raises(np.linalg.LinAlgError):
        bordered_solve(DF, np.array([2.0, 4.0, 6.0]), np.ones(3))
    assert bordered_det(DF, np.array([2.0, 4.0, 6.0])) == 0.0


def test_eigenvalues_sorting_and_tests_as_numpy():
    rng = np.random.default_rng(1)
    prev = None
    for _ in range(50):
        J = rng.normal(size=(7, 7))
        DF = np.hstack([J, rng.normal(size=(7, 1))])
        t = rng.normal(size=8)
        ev = real_eigenvalues(DF[:, :7])
        np.testing.assert_array_equal(ev, np.linalg.eigvals(J).astype(complex))
        srt = ev[np.lexsort((-ev.imag, -ev.real))]
        np.testing.assert_array_equal(sort_eigenvalues(ev), srt)
        ref = np.empty(0, complex) if prev is None else prev
        values, got, matched = point_tests(ev, ref, DF, t)
        want = srt if prev is None else match_eigenvalues(prev, srt)
        if matched:
            np.testing.assert_array_equal(got, want)
            np.testing.assert_array_equal(values[2:], _hopf_tests(want))
        assert values[0] == t[7]
        assert values[1] == pytest.approx(np.linalg.det(np.vstack([DF, t])), rel=1e-10)
        # the next matrix near this one: its eigenvalues continue these slots
        prev = want
    ties = np.array([1.0 + 2j, 1.0 - 2j, 1.0 + 2j, 3.0 + 0j, 1.0 - 2j])
    np.testing.assert_array_equal(sort_eigenvalues(ties),
                                  ties[np.lexsort((-ties.imag, -ties.real))])
    _, _, matched = point_tests(np.array([1.0, 1.1, 5.0], complex),
                                np.array([1.0, 1.05, 1.06], complex),
                                np.eye(3, 4), np.ones(4))
    assert not matched                      # two slots nearest the same eigenvalue


def test_lyapunov_states_are_the_difference_stencils():
    # x; x +- h (Re q, Im q, Re qb, Im qb); x +- h u +- h v over the pairs of nonzero
    # directions, with the factors of C(q, q, qb) - fewer pairs where Re q or Im q vanishes
    from continuation._equilibrium_kernels import lyapunov_states

    rng = np.random.default_rng(5)
    x, h = rng.normal(size=4), 1e-3
    q = rng.normal(size=4) + 1j * rng.normal(size=4)
    X, coef = lyapunov_states(x, q, h)
    U = np.array([q.real, q.imag, q.real, -q.imag])
    np.testing.assert_array_equal(X[:9], np.vstack([x, x + h * U, x - h * U]))
    np.testing.assert_array_equal(coef, [1.0, 1j, 1j, -1.0])
    u, v = q.imag, q.real                                  # the third pair: (Im q, Re q)
    np.testing.assert_array_equal(X[17:21], [x + h * u + h * v, x + h * u - h * v,
                                             x - h * u + h * v, x - h * u - h * v])
    X, coef = lyapunov_states(x, q.real + 0j, h)
    assert X.shape == (13, 4) and list(coef) == [1.0]


def test_hopf_jacobians_are_the_generic_calls():
    # the gear's one compiled call gives the numbers of ODEProblem's three calls, bit for bit
    from continuation.problem import ODEProblem

    prob = MLGProblem(Parameters(mu=24.0))
    q = prob.with_values(V=30.0, Fz=5e5)
    rng = np.random.default_rng(4)
    for i, scale in ((0, 30.0), (1, 5e5)):
        for _ in range(10):
            x = 0.05 * rng.normal(size=7)
            hx, ha = 1e-6 * rng.uniform(0.5, 2.0), 1e-6 * scale
            fast = prob.hopf_jacobians(x, q, i, hx, ha)
            generic = ODEProblem.hopf_jacobians(prob, x, q, i, hx, ha)
            for a, b in zip(fast, generic):
                np.testing.assert_array_equal(a, b)
    # q_V - ha below the allowed range: the ParameterError of the generic calls
    with pytest.raises(ParameterError, match="V = "):
        prob.hopf_jacobians(np.zeros(7), prob.with_values(V=1e-7, Fz=5e5), 0, 1e-6, 1e-6)


class _ShiftedMLG(MLGProblem):
    """Another model: the gear's f plus a constant (its evaluations overridden)."""

    SHIFT = np.linspace(-1.0, 1.0, 7)

    def _all(self, X, p):
        out, J, Jp = super()._all(X, p)
        return out + self.SHIFT, J, Jp

    def f(self, X, p):
        return super().f(X, p) + self.SHIFT


def test_a_subclass_with_other_equations_is_not_shortcut():
    # the compiled shortcuts call the kernels, not the methods: a subclass that overrides
    # an evaluation gets the generic path through its own methods
    prob = _ShiftedMLG(Parameters(mu=24.0))
    q = prob.with_values(V=30.0, Fz=5e5)
    assert prob.equilibrium_evaluator(q, 0) is None
    f = prob.hopf_jacobians(np.zeros(7), q, 0, 1e-6, 1e-5)[0]
    np.testing.assert_allclose(f, MLGProblem(Parameters(mu=24.0)).hopf_jacobians(
        np.zeros(7), q, 0, 1e-6, 1e-5)[0] + _ShiftedMLG.SHIFT, rtol=0, atol=1e-12)
    assert MLGProblem(Parameters(mu=24.0)).equilibrium_evaluator(q, 0) is not None


def test_newton_update_is_the_generic_iteration():
    # the evaluator's one-call Newton iteration against palc's steps over its evaluation and
    # the bordered solve: the same iterate, Jacobian and update sizes, bit for bit
    from continuation.palc import _chord_rhs, _chord_update

    prob = MLGProblem(Parameters(mu=24.0))
    p = prob.with_values(V=30.0, Fz=5e5)
    rng = np.random.default_rng(6)
    w = np.ones(8)
    for i, scale in ((0, 30.0), (1, 5e5)):
        evaluate = prob.equilibrium_evaluator(p, i)
        for _ in range(20):
            y_prev = np.append(0.01 * rng.normal(size=7), scale * rng.uniform(0.5, 1.5))
            t = rng.normal(size=8)
            t /= np.linalg.norm(t)
            ds = rng.uniform(-1.0, 1.0)
            y = y_prev + ds * t + 1e-4 * rng.normal(size=8)
            y1, y2 = y.copy(), y.copy()
            DF1, upd1, rel1, finite = evaluate.newton_update(y1, y_prev, t, w, ds)
            F, DF2 = evaluate(y2)
            rhs = np.empty(8)
            assert finite and _chord_rhs(F, w, t, y2, y_prev, ds, rhs)
            upd2, rel2 = _chord_update(y2, bordered_solve(DF2, t, rhs), w)
            np.testing.assert_array_equal(y1, y2)
            np.testing.assert_array_equal(DF1, DF2)
            assert (upd1, rel1) == (upd2, rel2)
    with pytest.raises(ParameterError, match="V = "):
        prob.equilibrium_evaluator(p, 0).newton_update(np.append(np.zeros(7), -1.0),
                                                       np.zeros(8), np.ones(8), w, 0.1)
    y = np.append(np.full(7, np.nan), 30.0)
    _, upd, _, finite = prob.equilibrium_evaluator(p, 0).newton_update(y.copy(), y, np.ones(8),
                                                                       w, 0.1)
    assert not finite and upd == np.inf
