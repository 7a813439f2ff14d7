"""FunctionProblem(jit=True) cycle branches through the compiled collocation kernels
(continuation/_jit_collocation.py: the residual and Jacobian with the user's callables in one
call, the whole Newton-chord iteration in one call): the same points and special points as
the Python callables (to 1e-10) and as the same compiled callables without the kernels (the
driver's own loop), on Roessler's period doubling and the `ab` demo's branch between its two
Hopf points (through its fold of cycles)."""

from __future__ import annotations

import numpy as np
import pytest

from continuation import ContinuationSettings, FunctionProblem, continuation
from continuation._compiled_calls import tuple_return_form
from continuation.collocation import Discretisation
from continuation.examples import (ab_f, ab_jac, ab_jac_p, roessler_equilibrium, roessler_f,
                                   roessler_jac, roessler_jac_p)

pytestmark = pytest.mark.slow          # numba compiles the kernels (~10-20 s)


CASES = {
    "roessler": dict(f=roessler_f, jac=roessler_jac, jac_p=roessler_jac_p, n=3,
                     names=("a", "b", "c"), p0=[-0.1, 0.2, 5.7], param="a",
                     x0=roessler_equilibrium(-0.1), window=(-0.1, 0.3), ds=0.002, ds_max=0.5,
                     eq_steps=81, cyc_steps=80, special="PD"),
    "ab": dict(f=ab_f, jac=ab_jac, jac_p=ab_jac_p, n=2, names=("D", "B", "beta"),
               p0=[0.0, 16.0, 3.0], param="D", x0=np.zeros(2), window=(0.0, 0.3), ds=0.002,
               ds_max=2.0, eq_steps=299, cyc_steps=100, special="H"),
}


def _cycles(case: dict, jit: bool):
    P = FunctionProblem(case["f"], case["n"], case["names"], case["p0"], jac=case["jac"],
                        jac_p=case["jac_p"], jit=jit)
    lo, hi = case["window"]
    base = dict(p_min=lo, p_max=hi, ds=case["ds"], ds_max=case["ds_max"], ds_min=1e-7,
                newton_tol=1e-10)
    eq = continuation(P, case["x0"], P.p0, case["param"],
                      settings=ContinuationSettings(**base, max_steps=case["eq_steps"]))
    cyc = continuation(eq.point("H", 1), settings=ContinuationSettings(
        **base, ntst=20, ncol=4, max_steps=case["cyc_steps"], max_period=1e4))
    return P, cyc


def _special(cyc) -> list[tuple[str, float, float]]:
    return [(s.type, s.param, getattr(s, "period", np.nan)) for s in cyc.special_points
            if s.type != "EP"]


def _assert_same(c1, c0, tol: float, drift: tuple[float, float, float] | None = None) -> None:
    """The two branches' points, multipliers and special points agree to ``tol``; with
    ``drift`` = (param, period, multipliers) tolerances, the points only to those (absolute,
    relative, relative) and the multipliers to theirs where the points still agree to
    ``tol`` (the special points always to ``tol``)."""
    assert len(c1) == len(c0)
    p_tol, T_tol, mu_tol = (tol, tol, tol) if drift is None else drift
    assert np.allclose(c1.param, c0.param, rtol=0, atol=p_tol)
    assert np.allclose(c1.period, c0.period, rtol=T_tol, atol=0)
    # the multipliers where they passed their check (next to the fold of the `ab` branch
    # the trivial one is lost at NTST 20: those points are of unknown stability in both)
    good = (c1.trivial_error <= 1e-2) & (c0.trivial_error <= 1e-2)
    assert np.array_equal(c1.trivial_error <= 1e-2, c0.trivial_error <= 1e-2)
    if drift is not None:
        good &= (np.abs(c1.param - c0.param) <= tol) & np.isclose(c1.period, c0.period,
                                                                  rtol=tol, atol=0)
        assert good.sum() >= len(c0) // 2
    scale = np.maximum(1.0, np.abs(c0.multipliers[good])) if drift is not None else 1.0
    assert np.all(np.abs(c1.multipliers[good] - c0.multipliers[good]) <= mu_tol * scale)
    s1, s0 = _special(c1), _special(c0)
    assert [s[0] for s in s1] == [s[0] for s in s0]
    for a, b in zip(s1, s0):
        assert a[1] == pytest.approx(b[1], abs=tol) and a[2] == pytest.approx(b[2], rel=tol)


@pytest.mark.parametrize("name", ["roessler", "ab"])
def test_jit_cycle_branch_agrees_with_python_callables(name: str) -> None:
    case = CASES[name]
    P1, c1 = _cycles(case, True)
    _, c0 = _cycles(case, False)
    # the kernels were used: checked against the problem's own evaluations at first use
    K = P1.collocation_kernels()
    assert K is not None and K.checked and K.usable
    # Roessler: the first period doubling at a = 0.1096389 (AUTO-07p: 0.10963893656,
    # benchmarks/results/small_problems.json); `ab`: the branch ends at the upper Hopf point
    assert case["special"] in [s[0] for s in _special(c1)][1:]
    if name == "roessler":
        assert c1.point("PD", 1).param == pytest.approx(0.10963893656, abs=1e-7)
    # `ab`: numpy's exp and the compiled one differ in the last bit on some machines (AMD
    # EPYC), and the orbits past its fold of cycles (period 6-14, the trivial multiplier
    # 1e-3 from 1) amplify that: the points drift along the same curve, 1e-12 in the period
    # at point 73 to 5.5e-7 in D and 5.6e-6 in the period by the last; the multipliers
    # differ by 8.5e-6 (relative) where the points still agree to 1e-10, the special points
    # (located) to 1e-15. Elsewhere (and on Intel machines seen) both are the same to 1e-10.
    _assert_same(c1, c0, 1e-10, drift=None if name == "roessler" else (5e-6, 5e-5, 1e-4))


def test_compiled_chord_iteration_is_the_driver_loop(monkeypatch) -> None:
    """The same compiled callables with and without the kernels (the driver's Newton-chord
    loop and the problem's f_fx_fp between compiled passes): the same branch to rounding
    (the same arithmetic, step by step)."""
    case = CASES["roessler"]
    _, c1 = _cycles(case, True)
    monkeypatch.setattr(Discretisation, "compiled_kernels", lambda self: None)
    P0, c0 = _cycles(case, True)
    assert P0.collocation_kernels() is not None       # available, but not used
    _assert_same(c1, c0, 1e-13)
    assert [s[0] for s in _special(c1)] == [s[0] for s in _special(c0)]


def test_tuple_return_form() -> None:
    g = tuple_return_form(roessler_jac)
    x, p = np.array([0.3, -0.2, 1.5]), np.array([0.1, 0.2, 5.7])
    assert np.array_equal(np.array(g(x, p)), roessler_jac(x, p))

    def two_returns(s, p):
        if s[0] > 0:
            return np.array([s[0]])
        return -s                    # not an np.array display: no tuple form
    assert tuple_return_form(two_returns) is None
