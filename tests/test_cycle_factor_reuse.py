"""The per-step savings of cycle continuation with compiled callables (issue 24): the user's
callables inlined into the collocation kernels give the very numbers of the kernels that call
them as functions, and the chord iteration with a factorisation kept for another border row,
corrected by Sherman-Morrison along the tangent, converges to the point of the chord
iteration with the factorisation bordered anew."""

from __future__ import annotations

import numpy as np
import pytest

from continuation import ContinuationSettings, FunctionProblem, continuation
from continuation import palc as palc_module
from continuation._compiled_calls import tuple_return_form
from continuation._jit_collocation import _build
from continuation.collocation import CollocationMesh
from continuation.examples import (roessler_equilibrium, roessler_f, roessler_jac,
                                   roessler_jac_p)

pytestmark = pytest.mark.slow          # numba compiles the kernels (~10-20 s)


def test_inlined_callables_give_the_same_residual_and_jacobian() -> None:
    forms = [tuple_return_form(g) for g in (roessler_f, roessler_jac, roessler_jac_p)]
    inl, sep = _build(*forms, True), _build(*forms, False)
    mesh = CollocationMesh.uniform(10, 4)
    N, m, n = 10, 4, 3
    Lc, Dc = mesh.basis
    rng = np.random.default_rng(3)
    y = rng.standard_normal((N * m + 1) * n + 2)
    p = np.array([0.1, 0.2, 5.7])
    wref = rng.standard_normal((N * m, n))
    out = []
    for ks in (inl, sep):
        F = np.empty(N * m * n + n + 1)
        A = np.empty((N, m * n, (m + 1) * n + 2))
        R = np.empty_like(F)
        ks[0](y, p, 0, Lc, Dc, mesh.h, wref, n, F, A)
        ks[1](y, p, 0, Lc, Dc, mesh.h, wref, n, R)
        out.append((F, A, R))
    # the same operations in the same order: equal to the last bit
    for a, b in zip(*out):
        assert np.array_equal(a, b)


def _roessler_equilibria() -> tuple:
    """The Roessler equilibria of the small-problem benchmark (jit=True) and its settings."""
    P = FunctionProblem(roessler_f, 3, ("a", "b", "c"), [-0.1, 0.2, 5.7], jac=roessler_jac,
                        jac_p=roessler_jac_p, jit=True)
    base = dict(p_min=-0.1, p_max=0.3, ds=0.002, ds_max=0.005, ds_min=1e-7, newton_tol=1e-10)
    eq = continuation(P, roessler_equilibrium(-0.1), P.p0, "a",
                      settings=ContinuationSettings(**base, max_steps=81))
    return eq, base


def test_sherman_morrison_chord_converges_to_the_rebordered_point(monkeypatch) -> None:
    eq, base = _roessler_equilibria()
    seen = []
    real = palc_module._correct

    def spy(prob, y_pred, y_prev, t_prev, ds, settings, chord=None, **kw):
        w = prob.weights
        if chord is not None and not seen and chord.unit_solution_of(t_prev, w):
            # the step's chord iterations with the previous point's factorisation (its border
            # row the step before's: Sherman-Morrison), then with it bordered anew by w t
            disc = prob.residual.__self__
            args = (y_pred, y_prev, t_prev, w, ds, disc.residual(y_pred),
                    settings.newton_tol, 8, None, False, palc_module._CHORD_MAX_RATE,
                    palc_module._CHORD_ERROR)
            y_sm, it_sm, _, _ = disc.chord(chord, *args)
            chord._unit_solution = None
            y_re, it_re, _, _ = disc.chord(chord, *args)
            seen.append((y_sm, it_sm, y_re, it_re, chord._row_of[0] is t_prev))
        return real(prob, y_pred, y_prev, t_prev, ds, settings, chord=chord, **kw)

    monkeypatch.setattr(palc_module, "_correct", spy)
    br = continuation(eq.point("H", 1), settings=ContinuationSettings(
        **base, ntst=20, ncol=4, max_steps=30, max_period=1e4))
    assert len(br) == 31 and seen           # the kept factorisation was used
    y_sm, it_sm, y_re, it_re, rebordered = seen[0]
    assert rebordered and it_sm == it_re
    # the same linear systems solved two ways: the points agree to rounding (the corrector's
    # tolerance is 1e-10 in the weighted norm)
    assert np.max(np.abs(y_sm - y_re)) < 1e-12


def test_chord_evaluates_the_prediction_residual_itself(monkeypatch) -> None:
    """The compiled chord iteration given no residual (it evaluates F(y_pred) in the same
    call) converges to the very point, in the same iterations, as given the residual of
    :meth:`Discretisation.residual` at the prediction."""
    eq, base = _roessler_equilibria()
    seen = []
    real = palc_module._correct

    def spy(prob, y_pred, y_prev, t_prev, ds, settings, chord=None, **kw):
        if chord is not None and len(seen) < 3:
            disc = prob.residual.__self__
            args = (y_pred, y_prev, t_prev, prob.weights, ds)
            rest = (settings.newton_tol, 8, None, False, palc_module._CHORD_MAX_RATE,
                    palc_module._CHORD_ERROR)
            u = chord._unit_solution
            a = disc.chord(chord, *args, disc.residual(y_pred), *rest)
            chord._unit_solution = u
            b = disc.chord(chord, *args, None, *rest)
            chord._unit_solution = u
            seen.append((a, b))
        return real(prob, y_pred, y_prev, t_prev, ds, settings, chord=chord, **kw)

    monkeypatch.setattr(palc_module, "_correct", spy)
    continuation(eq.point("H", 1), settings=ContinuationSettings(
        **base, ntst=20, ncol=4, max_steps=12, max_period=1e4))
    assert len(seen) == 3
    for a, b in seen:
        assert a is not None and b is not None
        assert np.array_equal(a[0], b[0]) and a[1:3] == b[1:3]


def test_factorisation_with_tangent_and_monodromy_is_the_three_calls() -> None:
    from continuation._babd import (_fsolve, babd_factor_monodromy, factor_border_periodic,
                                    factor_border_tangent_periodic, periodic_coupling)
    rng = np.random.default_rng(5)
    N, m, n = 12, 4, 3
    A = rng.standard_normal((N, m * n, (m + 1) * n + 2))
    phase = rng.standard_normal((N * m + 1) * n)
    brow = rng.standard_normal(phase.size + 2)
    R, Pz = periodic_coupling(n)
    A1, A2 = A.copy(), A.copy()
    fac, S0, SN, Szz = factor_border_periodic(A1, n, phase, brow, R, Pz)
    e = np.zeros((phase.size + 2, 1))
    e[-1, 0] = 1.0
    x = _fsolve(*fac, R, Pz, e)[:, 0]
    M = babd_factor_monodromy(fac[0], n)
    fac2, S02, SN2, Szz2, x2, M2 = factor_border_tangent_periodic(A2, n, phase, brow, R, Pz)
    for a, b in zip(fac + (S0, SN, Szz, x, M), fac2 + (S02, SN2, Szz2, x2, M2)):
        assert np.array_equal(a, b)
    # and the solution is the one of the bordered system: [J; brow] x = e_N (the residual of
    # the rows at rounding level; checked on the last row, brow . x = 1)
    assert float(brow @ x) == pytest.approx(1.0, abs=1e-10)


def test_a_failed_factorisation_at_the_converged_point_is_numerical(monkeypatch) -> None:
    """A failure of the generic factorisation after the chord iteration (no user callable
    runs there) is a numerical failure: the step is retried shorter and the branch goes on;
    where it persists the branch ends 'failed' with its points and a message naming the
    factorisation (not the user's callables)."""
    import continuation.collocation as col

    eq, base = _roessler_equilibria()
    real = col.factor_border_tangent_periodic
    state = {"calls": 0, "fail": set(), "fail_from": None}

    def flaky(*args):
        state["calls"] += 1
        k = state["calls"]
        if k in state["fail"] or (state["fail_from"] is not None and k >= state["fail_from"]):
            raise ZeroDivisionError("division by zero")
        return real(*args)

    monkeypatch.setattr(col, "factor_border_tangent_periodic", flaky)
    settings = ContinuationSettings(**base, ntst=20, ncol=4, max_steps=12, max_period=1e4)
    # twice in a row at the eighth call: the step is retried, the branch has all its points
    state["fail"] = {8, 9}
    br = continuation(eq.point("H", 1), settings=settings)
    assert len(br) == 13 and br.status != "failed"
    assert state["calls"] > 13
    # from the eighth call on, always: the branch ends failed and keeps what it computed
    state.update(calls=0, fail=set(), fail_from=8)
    br = continuation(eq.point("H", 1), settings=settings)
    assert br.status == "failed" and 3 <= len(br) < 13
    assert "factorisation of the collocation system" in br.message
    assert "callables" not in br.message
