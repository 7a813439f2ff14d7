"""The compiled mode following of mode_families against the generic path it replaces, and its
parts (the assignment solver, the LAPACK bindings) against scipy and NumPy."""

from __future__ import annotations

import itertools

import numba
import numpy as np
import pytest
import scipy.optimize
from scipy.optimize import linear_sum_assignment

import reduced_model.linear as linear
from continuation import ContinuationSettings, continuation
from continuation._lapack import eig_work, eigenpairs, solve, solve_work
from gear.parameters import OperatingEnvelope, operating_envelope
from reduced_model import ConvergenceError, MLGSystem, ParameterError, Parameters
from reduced_model._assignment import solve_assignment
from reduced_model._modefollow import NO_CONVERGENCE, follow_to_zero_load
from reduced_model.linear import _follow_compiled, _mode_families_reference, mode_families
from reduced_model.problem import MLGProblem


# ------------------------------------------------------------------------- assignment
def _random_costs(rng: np.random.Generator, m: int, n: int, kind: int) -> np.ndarray:
    """Continuous costs, small integers (many ties), or signed large ones."""
    if kind == 0:
        return rng.random((m, n))
    if kind == 1:
        return rng.integers(0, 3, (m, n)).astype(float)
    return rng.normal(size=(m, n)) * 1e3


def _unique_optimum(cost: np.ndarray) -> bool:
    """Whether one assignment is cheaper than every other by more than round-off."""
    m, n = cost.shape
    totals = sorted(cost[np.arange(m), list(p)].sum() for p in itertools.permutations(range(n), m))
    return len(totals) == 1 or totals[1] - totals[0] > 1e-9 * (1.0 + abs(totals[0]))


@pytest.mark.parametrize("kind", [0, 1, 2])
def test_assignment_matches_scipy(kind: int) -> None:
    rng = np.random.default_rng(kind)
    compared = 0
    for _ in range(1500):
        n = int(rng.integers(1, 8))
        m = int(rng.integers(1, n + 1)) if rng.random() < 0.3 else n
        cost = _random_costs(rng, m, n, kind)
        rows, cols = linear_sum_assignment(cost)
        mine = solve_assignment(cost)
        assert sorted(set(mine.tolist())) == sorted(mine.tolist())          # distinct columns
        assert abs(cost[np.arange(m), mine].sum() - cost[rows, cols].sum()) <= 1e-12 * max(
            1.0, float(np.abs(cost).max()))
        if n <= 6 and _unique_optimum(cost):
            assert np.array_equal(mine, cols)
            compared += 1
    assert compared > 300


def test_assignment_small_and_tied_cases() -> None:
    assert solve_assignment(np.array([[3.5]])).tolist() == [0]
    assert solve_assignment(np.array([[1.0, 0.0], [0.0, 1.0]])).tolist() == [1, 0]
    assert solve_assignment(np.array([[0.0, 1.0], [1.0, 0.0]])).tolist() == [0, 1]
    assert solve_assignment(np.array([[2.0, 1.0, 0.5]])).tolist() == [2]
    for cost in (np.zeros((3, 3)), np.ones((2, 2)), np.zeros((2, 5))):      # all tied
        mine = solve_assignment(cost)
        assert len(set(mine.tolist())) == cost.shape[0]
    assert solve_assignment(np.zeros((0, 4))).shape == (0,)


def test_assignment_refuses_bad_input() -> None:
    with pytest.raises(ValueError):
        solve_assignment(np.array([[0.0, np.nan], [1.0, 2.0]]))
    with pytest.raises(ValueError):
        solve_assignment(np.ones((3, 2)))


# ------------------------------------------------------------------------- LAPACK
@numba.njit
def _eig(A: np.ndarray) -> tuple:
    vals = np.empty(A.shape[0], dtype=np.complex128)
    vecs = np.empty(A.shape, dtype=np.complex128)
    info = eigenpairs(A, vals, vecs, eig_work(A.shape[0]))
    return info, vals, vecs


@numba.njit
def _solve(A: np.ndarray, b: np.ndarray) -> tuple:
    x = b.copy()
    return solve(A, x, solve_work(A.shape[0])), x


def test_lapack_bindings_match_numpy() -> None:
    rng = np.random.default_rng(5)
    for _ in range(200):
        n = int(rng.integers(1, 9))
        A = rng.normal(size=(n, n))
        info, vals, vecs = _eig(A)
        w, V = np.linalg.eig(A)
        assert info == 0
        np.testing.assert_allclose(vals, w, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(vecs, V.T, rtol=1e-12, atol=1e-13)
        b = rng.normal(size=n)
        info, x = _solve(A, b)
        assert info == 0
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-12, atol=1e-12)
    assert _solve(np.zeros((3, 3)), np.ones(3))[0] > 0                        # singular


# ------------------------------------------------------------------------- labels
def _hopf_points(mu: float, Fz: float) -> list:
    prob = MLGProblem(Parameters(mu=mu))
    br = continuation(prob, np.zeros(7), prob.with_values(V=0.05, Fz=Fz), "V",
                      settings=ContinuationSettings(ds=0.05, ds_max=3.0, p_min=0.05,
                                                    p_max=350.0, max_steps=3000),
                      labels=False)
    return [(prob, s) for s in br.special_points if s.type == "H"]


@pytest.fixture(scope="module")
def hopf_mu0() -> list:
    return _hopf_points(0.0, 4e5)


@pytest.fixture(scope="module")
def hopf_mu24() -> list:
    return _hopf_points(24.0, 5e5)


def _same_labels(system: MLGSystem, V: float, Fz: float, target: np.ndarray) -> list[str]:
    with operating_envelope(None):
        new = mode_families(system, V, Fz, target)
        ref = _mode_families_reference(system, V, Fz, target)
    assert new == ref, (V, Fz, target)
    return new


def test_labels_of_the_hopf_points_mu0(hopf_mu0) -> None:
    V = [s.param for _, s in hopf_mu0]
    np.testing.assert_allclose(V, [1.2145, 3.108, 7.927, 214.6, 332.6], rtol=2e-3)
    for prob, s in hopf_mu0:
        label = _same_labels(prob.system_at(s.p), s.p[0], s.p[1], np.array([1j * s.omega]))
        assert prob.mode_family(1j * s.omega, s.x, s.p) == label[0]


def test_labels_of_the_hopf_points_mu24(hopf_mu24) -> None:
    assert len(hopf_mu24) >= 3
    for prob, s in hopf_mu24:
        label = _same_labels(prob.system_at(s.p), s.p[0], s.p[1], np.array([1j * s.omega]))
        assert prob.mode_family(1j * s.omega, s.x, s.p) == label[0]


@pytest.mark.parametrize("mu", [0.0, 10.0, 24.0])
def test_labels_of_every_mode_on_a_grid(mu: float) -> None:
    system = MLGSystem(Parameters(mu=mu))
    seen = set()
    for V, Fz in itertools.product([5.0, 50.0, 200.0], [1e5, 5e5, 1e6]):
        ev = linear.linear_analysis(system, V, Fz).eigenvalues
        seen.update(_same_labels(system, V, Fz, ev))
    assert {"psi", "delta", "beta", "lambda"} <= seen


def _reference_final_eigenvalues(system: MLGSystem, V: float, Fz: float, target: np.ndarray,
                                 monkeypatch: pytest.MonkeyPatch) -> np.ndarray:
    """The followed eigenvalues at Fz = 0 of the generic path, read from its last
    linearisation and its last assignment."""
    analyses, assignments = [], []
    analyse, assign = linear.linear_analysis, scipy.optimize.linear_sum_assignment
    monkeypatch.setattr(linear, "linear_analysis",
                        lambda *a, **kw: analyses.append(analyse(*a, **kw)) or analyses[-1])
    monkeypatch.setattr(scipy.optimize, "linear_sum_assignment",
                        lambda c: assignments.append(assign(c)) or assignments[-1])
    _mode_families_reference(system, V, Fz, target)
    monkeypatch.undo()
    return analyses[-1].eigenvalues[assignments[-1][1]]


def test_final_eigenvalues_agree(hopf_mu0, monkeypatch: pytest.MonkeyPatch) -> None:
    cases = [(prob.system_at(s.p), s.p[0], s.p[1], np.array([1j * s.omega]))
             for prob, s in hopf_mu0]
    system = MLGSystem(Parameters(mu=24.0))
    cases.append((system, 50.0, 5e5, linear.linear_analysis(system, 50.0, 5e5).eigenvalues))
    for system, V, Fz, target in cases:
        with operating_envelope(None):
            ref = _reference_final_eigenvalues(system, V, Fz, target, monkeypatch)
            _, vals = _follow_compiled(system, V, Fz, target, 60)
        np.testing.assert_allclose(vals, ref, rtol=1e-10, atol=0.0)


# ------------------------------------------------------------------------- failures
def test_newton_failure_raises_as_the_generic_path() -> None:
    system = MLGSystem(Parameters(mu=24.0))
    messages = []
    for fn in (mode_families, _mode_families_reference):
        with operating_envelope(None), pytest.raises(ConvergenceError) as err:
            fn(system, 50.0, 1e7, np.array([80j]))
        messages.append(str(err.value))
    assert messages[0] == messages[1]
    assert "did not converge" in messages[0] and "Fz = 5e+06 N" in messages[0]
    prob = MLGProblem(Parameters(mu=24.0))
    assert prob.mode_family(80j, np.zeros(7), prob.with_values(V=50.0, Fz=1e7)) == ""


def test_iteration_limit_reported_by_the_kernel() -> None:
    system = MLGSystem(Parameters())
    loads = np.linspace(4e5, 0.0, 5)
    status, index, residual, _, _ = follow_to_zero_load(system.k(50.0, 4e5), loads,
                                                         np.array([80j]), 1e-12, 1)
    assert (status, index) == (NO_CONVERGENCE, 0) and residual > 0.0


def test_arguments_outside_the_compiled_path() -> None:
    system = MLGSystem(Parameters())
    ev = linear.linear_analysis(system, 50.0, 4e5).eigenvalues
    many = np.concatenate([ev, ev[:2]])                                 # more than 7
    assert mode_families(system, 50.0, 4e5, many) == _mode_families_reference(
        system, 50.0, 4e5, many)
    assert mode_families(system, 50.0, 4e5, ev, n_steps=0) == _mode_families_reference(
        system, 50.0, 4e5, ev, n_steps=0)
    assert mode_families(system, 50.0, 4e5, ev[:0]) == []
    with pytest.raises(ValueError):
        mode_families(system, 50.0, 4e5, np.array([np.nan]))
    with operating_envelope(OperatingEnvelope(fz_min=1e5)), pytest.raises(ParameterError):
        mode_families(system, 50.0, 4e5, ev)
