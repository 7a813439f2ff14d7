"""The per-step helpers of the cycle branches that replace several calls by one (issue 24):
each gives the numbers of the calls it replaces to the last bit, and those agree with a
plain numpy computation of the same quantity."""

from __future__ import annotations

import numpy as np

from continuation import FunctionProblem
from continuation._babd import piecewise_values, piecewise_values_many
from continuation._mesh import phase_row
from continuation.collocation import (CollocationMesh, Discretisation, _is_unit_last,
                                      _reference_derivative, evaluate_piecewise_reference)
from continuation.cycles import _orbit_sizes
from continuation.examples import roessler_f, roessler_jac, roessler_jac_p


def _mesh(rng: np.random.Generator, ntst: int = 12, ncol: int = 4) -> CollocationMesh:
    inner = np.sort(rng.uniform(0.0, 1.0, ntst - 1))
    return CollocationMesh(np.concatenate([[0.0], inner, [1.0]]), ncol)


def test_orbit_sizes_are_the_l2_deviation_and_the_largest_excursion() -> None:
    rng = np.random.default_rng(5)
    U = rng.standard_normal((49, 3))
    w = rng.uniform(0.5, 1.5, 49)
    w /= w.sum()
    amp, size = _orbit_sizes(U, w)
    # the quantities themselves (numpy, another summation order): to 1e-14
    dev = U - w @ U
    assert abs(amp - np.sqrt(np.sum(w[:, None] * dev ** 2))) < 1e-14 * amp
    assert abs(size - np.max(np.linalg.norm(dev, axis=1))) < 1e-14 * size


def test_is_unit_last_is_the_test_for_e_n() -> None:
    e = np.zeros(7)
    e[-1] = 1.0
    assert _is_unit_last(e)
    for i, v in ((0, 1e-300), (3, np.nan), (6, 2.0), (6, np.nan)):
        x = e.copy()
        x[i] = v
        assert not _is_unit_last(x)
        assert _is_unit_last(x) == bool(x[-1] == 1.0 and not x[:-1].any())


def test_piecewise_values_at_sorted_and_unsorted_points() -> None:
    rng = np.random.default_rng(11)
    mesh = _mesh(rng)
    U = rng.standard_normal((mesh.ntst * mesh.ncol + 1, 2))
    sorted_tau = np.linspace(0.0, 1.0, 257, endpoint=False)
    # unsorted, outside [0, 1) (taken modulo 1), on mesh points, and the sorted ones shuffled
    mixed = np.concatenate([rng.permutation(sorted_tau), [-0.25, 1.0, 1.75, 0.0],
                            mesh.tau, mesh.tau[::-1]])
    a = piecewise_values(mesh.tau, U, sorted_tau, mesh.ncol)
    b = piecewise_values(mesh.tau, U, mixed, mesh.ncol)
    # each point's value does not depend on the order of the points: equal to the last bit
    perm = np.argsort(mixed[:257])
    assert np.array_equal(b[:257][perm], a)
    # against the numpy evaluation (searchsorted, Lagrange products by division): 1e-13
    for tau, X in ((sorted_tau, a), (mixed, b)):
        ref = evaluate_piecewise_reference(mesh, U, tau)
        assert np.max(np.abs(X - ref)) < 1e-13 * np.max(np.abs(ref))
    many = piecewise_values_many(np.stack([mesh.tau, mesh.tau]), np.stack([U, 2 * U]),
                                 mixed, mesh.ncol)
    assert np.array_equal(many[0], b)


def test_piecewise_values_many_shares_the_basis_of_equal_meshes_only() -> None:
    """A branch's orbits sampled together: runs of orbits on one mesh share its interval and
    basis values, a changed mesh (even one mesh point by one ulp) gets its own; every orbit
    equals its own :func:`piecewise_values` to the last bit, at sorted and unsorted points."""
    rng = np.random.default_rng(5)
    base = _mesh(rng)
    m, n = base.ncol, 3
    taus = [base.tau.copy() for _ in range(7)]
    taus[3] = _mesh(rng).tau                              # another mesh between equal runs
    taus[5] = taus[4].copy()
    taus[5][4] = np.nextafter(taus[5][4], 1.0)            # one mesh point by one ulp
    meshes = np.stack(taus)
    U = rng.standard_normal((7, base.ntst * m + 1, n))
    for tau in (np.linspace(0.0, 1.0, 512, endpoint=False),
                rng.uniform(-1.0, 2.0, 300), np.sort(np.concatenate([base.tau, [0.0, 1.0]]))):
        many = piecewise_values_many(meshes, U, tau, m)
        for i in range(7):
            assert np.array_equal(many[i], piecewise_values(meshes[i], U[i], tau, m))


def test_set_reference_gives_the_phase_data_of_the_two_kernels() -> None:
    rng = np.random.default_rng(2)
    P = FunctionProblem(roessler_f, 3, ("a", "b", "c"), [0.1, 0.2, 5.7], jac=roessler_jac,
                        jac_p=roessler_jac_p)
    mesh = _mesh(rng, 10, 4)
    disc = Discretisation(P, P.p0, 0, mesh)
    y = rng.standard_normal(disc.size)
    disc.set_reference(y)
    wref, prow = disc._phase_data()
    N, m, n = mesh.ntst, mesh.ncol, disc.n
    Lc, Dc = mesh.basis
    U = y[:disc.n_u].reshape(disc.n_nodes, n)
    ref = _reference_derivative(U, Lc, Dc, mesh.h, N, m, n)
    wref0, prow0 = phase_row(mesh.quadrature_weights, ref, Lc)
    assert np.array_equal(disc.ref_deriv, ref)
    assert np.array_equal(wref, wref0) and np.array_equal(prow, prow0)
    # the numpy construction of the phase data: 1e-13
    wref1, prow1 = disc._phase_data_reference()
    assert np.max(np.abs(wref - wref1)) < 1e-13 * np.max(np.abs(wref1))
    assert np.max(np.abs(prow - prow1)) < 1e-13 * np.max(np.abs(prow1))


def test_default_observables_of_many_orbits_are_those_of_each() -> None:
    rng = np.random.default_rng(8)
    P = FunctionProblem(roessler_f, 3, ("a", "b", "c"), [0.1, 0.2, 5.7])
    X = rng.standard_normal((4, 16, 3))
    Q = np.tile(P.p0, (4, 1))
    many = P.observables_many(X, Q)
    per = [P.observables(X[i], Q[i]) for i in range(4)]
    assert list(many) == ["x0", "x1", "x2"]
    for k, v in many.items():
        assert v.shape == (4, 16) and v.flags.c_contiguous
        assert np.array_equal(v, np.array([d[k] for d in per]))
    assert P.observables_many(X[:0], Q[:0]) == {}


def test_extrema_of_the_samples_without_the_samples() -> None:
    """The largest and smallest sampled value of each state (a branch of a problem that
    observes its states) equal numpy's max and min over :func:`piecewise_values_many`'s
    samples to the last bit, on meshes shared by runs of orbits and not, with a nan state
    value giving nan for that orbit's component only."""
    from continuation.collocation import extrema_piecewise_many

    rng = np.random.default_rng(8)
    meshes = np.stack([_mesh(rng).tau for _ in range(4)] * 3)      # runs of equal meshes
    meshes = meshes[np.argsort(np.arange(12) % 4, kind="stable")]
    m, n = 4, 3
    U = rng.standard_normal((12, (meshes.shape[1] - 1) * m + 1, n))
    U[7, 5, 2] = np.nan
    tau = np.linspace(0.0, 1.0, 512, endpoint=False)
    X = piecewise_values_many(meshes, U, tau, m)
    hi, lo = extrema_piecewise_many(meshes, U, m, tau)
    assert np.array_equal(hi, X.max(axis=1), equal_nan=True)
    assert np.array_equal(lo, X.min(axis=1), equal_nan=True)
    assert np.isnan(hi[7, 2]) and np.isnan(lo[7, 2]) and np.isfinite(hi[7, :2]).all()
    assert np.isfinite(np.delete(hi, 7, axis=0)).all()


def test_extrema_at_unsorted_points_and_other_degrees() -> None:
    """The same equality at unsorted points outside [0, 1) (taken modulo 1), for NCOL 1 to
    6 and up to seven states: the extrema follow the values of :func:`piecewise_values` to
    the last bit whatever the order in which the points visit the intervals."""
    from continuation.collocation import extrema_piecewise_many

    rng = np.random.default_rng(21)
    for m in range(1, 7):
        n = int(rng.integers(1, 8))
        meshes = np.stack([_mesh(rng, ntst=9, ncol=m).tau
                           for _ in range(5)])
        U = rng.standard_normal((5, 9 * m + 1, n)) * 10.0 ** rng.uniform(-6, 6)
        tau = rng.uniform(-1.5, 2.5, 300)
        hi, lo = extrema_piecewise_many(meshes, U, m, tau)
        for i in range(5):
            X = piecewise_values(meshes[i], U[i], tau, m)
            assert np.array_equal(hi[i], X.max(axis=0)) and np.array_equal(lo[i], X.min(axis=0))
