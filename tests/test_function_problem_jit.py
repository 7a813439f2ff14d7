"""FunctionProblem(jit=True): the user's callables compiled with numba give the branches of
the Python callables (to rounding), and what numba cannot compile is refused by name."""

from __future__ import annotations

import numpy as np
import pytest

from continuation import ContinuationSettings, FunctionProblem, ParameterError, continuation
from continuation.examples import (roessler_equilibrium, roessler_f, roessler_jac,
                                   roessler_jac_p)

pytestmark = pytest.mark.slow          # numba compiles six small callables (~5 s)


def _branches(jit: bool):
    P = FunctionProblem(roessler_f, 3, ("a", "b", "c"), [-0.1, 0.2, 5.7], jac=roessler_jac,
                        jac_p=roessler_jac_p, jit=jit)
    base = dict(p_min=-0.1, p_max=0.3, ds=0.002, ds_max=0.005, ds_min=1e-7, newton_tol=1e-10)
    eq = continuation(P, roessler_equilibrium(-0.1), P.p0, "a",
                      settings=ContinuationSettings(**base, max_steps=81))
    cyc = continuation(eq.point("H", 1), settings=ContinuationSettings(
        **base, ntst=20, ncol=4, max_steps=60, max_period=1e4))
    return eq, cyc


def test_jit_gives_the_branches_of_the_python_callables() -> None:
    eq0, cyc0 = _branches(False)
    eq1, cyc1 = _branches(True)
    # the Hopf point of the Roessler system at b = 0.2, c = 5.7: a = 0.0059784418
    # (AUTO-07p and shooting, tests/data/auto_pd_reference.json)
    h0, h1 = eq0.point("H", 1), eq1.point("H", 1)
    assert h1.param == pytest.approx(0.0059784418, abs=1e-9)
    assert h1.param == pytest.approx(h0.param, rel=1e-12)
    assert len(eq1) == len(eq0) and np.allclose(eq1.param, eq0.param, rtol=0, atol=1e-12)
    # the cycle branch: the same points to rounding (the same arithmetic in another order)
    assert len(cyc1) == len(cyc0)
    assert np.allclose(cyc1.param, cyc0.param, rtol=0, atol=1e-10)
    assert np.allclose(cyc1.period, cyc0.period, rtol=1e-10)


def test_jit_vectorized_callable() -> None:
    def f_all(X, p):
        out = np.empty_like(X)
        out[:, 0] = -X[:, 1] - X[:, 2]
        out[:, 1] = X[:, 0] + p[0] * X[:, 1]
        out[:, 2] = p[1] + X[:, 2] * (X[:, 0] - p[2])
        return out
    P = FunctionProblem(f_all, 3, ("a", "b", "c"), [0.1, 0.2, 5.7], vectorized=True, jit=True)
    X = np.random.default_rng(1).normal(size=(7, 3))
    ref = np.array([roessler_f(x, P.p0) for x in X])
    assert np.array_equal(P.f(X, P.p0), ref)
    assert np.array_equal(P.f(X, P.p0), ref)           # after the first-call check


def test_jit_refuses_what_numba_cannot_compile() -> None:
    names = {0: "x"}

    def f_uses_a_dict(s, p):                           # a Python dict of strings: no numba type
        return np.array([-s[0] if names[0] == "x" else s[0]])

    P = FunctionProblem(f_uses_a_dict, 1, ("a",), [1.0], jit=True)
    with pytest.raises(ParameterError, match="numba cannot compile f"):
        P.f(np.array([[1.0], [2.0]]), P.p0)
    # the same callable from Python works
    Q = FunctionProblem(f_uses_a_dict, 1, ("a",), [1.0])
    assert Q.f(np.array([[1.0], [2.0]]), Q.p0).tolist() == [[-1.0], [-2.0]]


def test_jit_fused_evaluations_give_the_values_of_the_single_calls() -> None:
    # the three callables in one compiled loop (f_fx_fp) and the equilibrium evaluator give
    # bit for bit the values of the separately compiled callables, which the first calls
    # checked against Python to 1e-13
    from continuation._compiled_calls import _tuple_form

    P = FunctionProblem(roessler_f, 3, ("a", "b", "c"), [0.1, 0.2, 5.7], jac=roessler_jac,
                        jac_p=roessler_jac_p, jit=True)
    X = np.random.default_rng(4).normal(size=(9, 3))
    q = P.p0
    f, J, Jp = P.f(X, q), P.fx(X, q), P.fp(X, q, 2)      # checked against Python here
    f_ref = np.array([roessler_f(x, q) for x in X])
    J_ref = np.array([roessler_jac(x, q) for x in X])
    assert np.allclose(f, f_ref, rtol=1e-13, atol=0) and np.allclose(J, J_ref, rtol=1e-13,
                                                                     atol=0)
    Ff, Jf, Fpf = P.f_fx_fp(X, q, 2)
    assert np.array_equal(Ff, P.f(X, q)) and np.array_equal(Jf, P.fx(X, q))
    assert np.array_equal(Fpf, P.fp(X, q, 2)) and np.array_equal(Fpf, Jp)
    ev = P.equilibrium_evaluator(q, 0)
    y = np.append(X[3], 0.37)
    qa = q.copy()
    qa[0] = 0.37
    F1, DF1 = ev(y)
    F0, J0, Fp0 = P.f_fx_fp(X[3:4], qa, 0)
    assert np.array_equal(F1, F0[0]) and np.array_equal(DF1, np.hstack([J0[0], Fp0[0][:, None]]))
    # the tuple form of a Jacobian written with nested lists: the same values in Python;
    # a closure is compiled as written (no tuple form)
    t = _tuple_form(roessler_jac)
    assert t is not None and np.array_equal(t(X[0], q), roessler_jac(X[0], q))
    k = 2.0

    def closure(s, p):
        return np.array([k * s[0], s[1], s[2]])
    assert _tuple_form(closure) is None
