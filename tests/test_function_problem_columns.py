"""FunctionProblem without jit: one-state callables called once with the states as columns,
including Jacobians written as np.array of nested lists that mix constants and state entries
(their np.array broadcast, continuation._compiled_calls.broadcast_form), only where that gives
the values of the calls state by state."""

from __future__ import annotations

import numpy as np
import pytest

from continuation import FunctionProblem
from continuation._compiled_calls import _stack_rows, broadcast_form
from continuation.examples import roessler_f, roessler_jac

SCALE = 1.0


def plain_f(s, p):
    return -s


def scaled_jac(s, p):
    x, y, z = s
    return np.array([[SCALE, 0.0, 0.0], [0.0, SCALE * y, 0.0], [0.0, 0.0, 1.0]])


def branching_jac(s, p):
    x, y, z = s
    if x > 0:                            # no column form: truth value of an array
        return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, z]])
    return np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, z]])


def _states(N: int = 11) -> np.ndarray:
    return np.random.default_rng(5).normal(size=(N, 3))


def test_mixed_constant_jacobian_is_called_with_the_states_as_columns() -> None:
    P = FunctionProblem(roessler_f, 3, ("a", "b", "c"), [0.1, 0.2, 5.7], jac=roessler_jac)
    X = _states()
    ref = np.array([roessler_jac(x, P.p0) for x in X])
    first = P.fx(X, P.p0)                # checked against the state-by-state calls
    assert P._broadcast["jac"] is True
    again = P.fx(X, P.p0)                # the column form itself
    assert np.array_equal(first, ref) and np.array_equal(again, ref)


def test_the_rebuilt_callable_shares_the_globals_of_the_original() -> None:
    global SCALE
    P = FunctionProblem(roessler_f, 3, ("a", "b", "c"), [0.1, 0.2, 5.7], jac=scaled_jac)
    X = _states()
    P.fx(X, P.p0)
    assert P._broadcast["jac"] is True
    try:
        SCALE = 3.0
        J = P.fx(X, P.p0)
    finally:
        SCALE = 1.0
    assert np.allclose(J[:, 0, 0], 3.0) and np.allclose(J[:, 1, 1], 3.0 * X[:, 1])


def test_a_callable_without_a_column_form_is_called_state_by_state() -> None:
    P = FunctionProblem(roessler_f, 3, ("a", "b", "c"), [0.1, 0.2, 5.7], jac=branching_jac)
    X = _states()
    J = P.fx(X, P.p0)
    assert P._broadcast["jac"] is False
    assert np.array_equal(J, np.array([branching_jac(x, P.p0) for x in X]))


def test_stack_rows_broadcasts_scalars_and_refuses_irregular_nesting() -> None:
    v = np.arange(4.0)
    out = _stack_rows([[0.0, v], [v * 2, 1.0]])
    assert out.shape == (2, 2, 4)
    assert np.array_equal(out[0, 0], np.zeros(4)) and np.array_equal(out[1, 1], np.ones(4))
    assert np.array_equal(out[1, 0], 2 * v)
    with pytest.raises(ValueError):
        _stack_rows([[0.0, v], [v]])
    assert broadcast_form(plain_f) is None             # no np.array of a list display
    assert broadcast_form(lambda s, p: np.array([s[0], 1.0])) is None
