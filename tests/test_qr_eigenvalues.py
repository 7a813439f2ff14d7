"""The compiled Francis QR eigenvalues (continuation/_qr_eigenvalues.py)
against NumPy's (LAPACK dgeev) and against matrices whose eigenvalues are known exactly."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from reduced_model import Parameters
from continuation._equilibrium_kernels import jacobian_eigvals
from continuation._qr_eigenvalues import qr_eigenvalues
from reduced_model.problem import MLGProblem

EPS = np.finfo(float).eps


def _qr(A: np.ndarray) -> tuple[int, np.ndarray]:
    A = np.ascontiguousarray(A, dtype=float)
    n = A.shape[0]
    vals = np.full(n, np.nan, dtype=complex)
    info = qr_eigenvalues(A, vals, np.empty((n, n)), np.empty(max(n, 3)))
    return info, vals


def _distance(a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance between the two sets of eigenvalues, optimally paired."""
    C = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(C)
    return float(C[r, c].max())


def _pairs_exact(vals: np.ndarray) -> bool:
    """Every eigenvalue with Im > 0 is followed by its exact conjugate."""
    for i, v in enumerate(vals):
        if v.imag > 0 and not (i + 1 < vals.size and vals[i + 1] == np.conj(v)):
            return False
    return True


@pytest.mark.parametrize("n", range(1, 11))
def test_random_matrices_as_numpy(n):
    # well-conditioned on average: the eigenvalues to a few hundred eps of the norm
    rng = np.random.default_rng(n)
    for _ in range(200):
        A = rng.normal(size=(n, n)) * np.exp(rng.uniform(-5, 5))
        info, vals = _qr(A)
        assert info == 0
        assert _distance(vals, np.linalg.eigvals(A)) <= 200 * EPS * np.abs(A).sum(axis=0).max()
        assert _pairs_exact(vals)
        # trace and determinant: invariants of the similarity
        assert vals.sum().real == pytest.approx(np.trace(A), abs=1e-12 * np.abs(A).max() * n)
        assert abs(vals.sum().imag) <= 1e-12 * np.abs(A).max() * n


def test_badly_scaled_similarity_is_balanced():
    # D B D^-1 with D spanning 12 decades: unbalanced, the norm of A is up to 1e12 times
    # that of B, but balancing restores B's scale - the eigenvalues (those of B) to eps |B|
    rng = np.random.default_rng(11)
    for _ in range(200):
        B = rng.normal(size=(7, 7))
        D = 10.0 ** rng.uniform(-6, 6, size=7)
        A = (D[:, None] * B) / D[None, :]
        info, vals = _qr(A)
        assert info == 0
        assert _distance(vals, np.linalg.eigvals(B)) <= 1e-11 * np.abs(B).max()


def test_known_spectra():
    rng = np.random.default_rng(12)
    Q, _ = np.linalg.qr(rng.normal(size=(7, 7)))
    # a diagonal matrix under an orthogonal similarity
    d = np.array([-3.0, -1.0, 0.0, 0.5, 2.0, 2.0, 7.0])
    info, vals = _qr(Q @ np.diag(d) @ Q.T)
    assert info == 0
    assert _distance(vals, d.astype(complex)) < 1e-13
    # rotation blocks: a +- i b exactly conjugate
    R = np.zeros((7, 7))
    want = []
    for k, (a, b) in enumerate([(-0.5, 2.0), (0.0, 1.0), (3.0, 0.25)]):
        R[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[a, b], [-b, a]]
        want += [a + 1j * b, a - 1j * b]
    R[6, 6] = -2.0
    want.append(-2.0)
    info, vals = _qr(Q @ R @ Q.T)
    assert info == 0 and _pairs_exact(vals)
    assert _distance(vals, np.array(want)) < 1e-13
    # the companion matrix of (z - 1)(z - 2)...(z - 6)
    c = np.poly(np.arange(1.0, 7.0))
    C = np.zeros((6, 6))
    C[0, :] = -c[1:]
    C[1:, :-1] = np.eye(5)
    info, vals = _qr(C)
    assert info == 0
    assert _distance(vals, np.arange(1.0, 7.0).astype(complex)) < 1e-8
    # the cyclic shift (the standard shifts stall on it; the exceptional ones break it): the
    # 7th roots of unity
    P = np.roll(np.eye(7), 1, axis=0)
    info, vals = _qr(P)
    assert info == 0
    assert _distance(vals, np.exp(2j * np.pi * np.arange(7) / 7)) < 1e-13
    # zero, identity, a nilpotent Jordan block (eigenvalues to eps^(1/7) under a similarity,
    # as for NumPy)
    for A, ev in ((np.zeros((7, 7)), 0.0), (np.eye(7), 1.0)):
        info, vals = _qr(A)
        assert info == 0 and np.all(vals == ev)
    info, vals = _qr(Q @ np.eye(7, k=1) @ Q.T)
    assert info == 0 and np.abs(vals).max() < 0.05
    assert np.abs(np.linalg.eigvals(Q @ np.eye(7, k=1) @ Q.T)).max() < 0.05
    # 1 x 1, 2 x 2 and the empty matrix
    assert _qr(np.array([[-4.5]])) == (0, pytest.approx(np.array([-4.5 + 0j])))
    info, vals = _qr(np.array([[1.0, -5.0], [1.0, 1.0]]))
    assert info == 0 and list(vals) == [1 + np.sqrt(5) * 1j, 1 - np.sqrt(5) * 1j]
    assert _qr(np.zeros((0, 0)))[0] == 0


def test_entries_near_the_ends_of_the_exponent_range():
    # D B D^-1 with D spanning 300 decades, and a 2 x 2 whose off-diagonal entries are
    # 1e300 and 1e-300 (trace 1, determinant -1: eigenvalues (1 +- sqrt 5) / 2) - balancing
    # by powers of 2 brings both to unit scale without overflow
    rng = np.random.default_rng(14)
    B = rng.normal(size=(7, 7))
    D = 10.0 ** np.linspace(-150.0, 150.0, 7)
    info, vals = _qr((D[:, None] * B) / D[None, :])
    assert info == 0
    assert _distance(vals, np.linalg.eigvals(B)) < 1e-12 * np.abs(B).max()
    info, vals = _qr(np.array([[1e-300, 1e300], [1e-300, 1.0]]))
    assert info == 0
    assert _distance(vals, np.array([(1 + 5 ** 0.5) / 2, (1 - 5 ** 0.5) / 2],
                                    dtype=complex)) < 1e-12


def test_no_convergence_is_reported():
    # a matrix that needs QR sweeps, with none allowed: code 2 (the caller then uses LAPACK);
    # one already triangular needs none
    rng = np.random.default_rng(13)
    A = rng.normal(size=(6, 6))
    vals = np.zeros(6, dtype=complex)
    assert qr_eigenvalues(A, vals, np.empty((6, 6)), np.empty(6), 0) == 2
    assert qr_eigenvalues(A, vals, np.empty((6, 6)), np.empty(6), 1) == 2
    assert qr_eigenvalues(A, vals, np.empty((6, 6)), np.empty(6)) == 0
    U = np.triu(A)
    assert qr_eigenvalues(U, vals, np.empty((6, 6)), np.empty(6), 0) == 0
    assert _distance(vals, np.diag(U).astype(complex)) == 0.0


def test_non_finite_entries_are_refused():
    for bad in (np.nan, np.inf, -np.inf):
        A = np.eye(5)
        A[2, 3] = bad
        assert _qr(A)[0] == 1
        vals, ok = jacobian_eigvals(A)
        assert not ok


@pytest.mark.parametrize("mu, fz", [(0.0, 4e5), (24.0, 5e5), (24.0, 1.2e6)])
def test_gear_jacobians_as_numpy(mu, fz):
    # the Jacobians of straight rolling and of states off it, V over the benchmark window:
    # entries up to 2e4 1/s, eigenvalues to 1e-13 of the norm
    prob = MLGProblem(Parameters(mu=mu))
    rng = np.random.default_rng(int(mu))
    for v in np.geomspace(0.05, 350.0, 40):
        evaluate = prob.equilibrium_evaluator(prob.with_values(V=v, Fz=fz), 0)
        y = np.append(0.02 * rng.normal(size=7), v)
        J = np.ascontiguousarray(evaluate(y)[1][:, :7])
        vals, ok = jacobian_eigvals(J)
        assert ok and _pairs_exact(vals)
        assert _distance(vals, np.linalg.eigvals(J)) <= 1e-13 * np.abs(J).max()
