"""The compiled per-step helpers of the cycle branches give the numbers of the numpy / Python
code they replace, bit for bit (issue 24, speed on small problems): the mesh arrays, the
arclength weights and node scale of the mesh adaptation, the explicit multipliers with their
check, and the matching with the test functions."""

import math

import numpy as np

from continuation import cycles
from continuation._floquet import multiplier_check
from continuation.collocation import CollocationMesh
from continuation.equilibria import match_eigenvalues, real_eigenvalues


def _meshes(rng, count=60):
    for trial in range(count):
        N, m = int(rng.integers(2, 60)), int(rng.integers(2, 8))
        tau = (np.linspace(0.0, 1.0, N + 1) if trial % 3 == 0 else
               np.concatenate([[0.0], np.sort(rng.random(N - 1)), [1.0]]))
        yield CollocationMesh(tau, m)


def test_mesh_arrays_equal_numpy():
    rng = np.random.default_rng(3)
    for mesh in _meshes(rng):
        for a, b in zip(mesh._arrays, mesh._arrays_reference()):
            assert a.shape == b.shape and np.array_equal(a, b)
        # the node weights integrate the constant exactly; the nodes start at 0, end at 1
        assert math.isclose(mesh.node_weights.sum(), 1.0, rel_tol=1e-13)
        assert mesh.nodes[0] == 0.0 and mesh.nodes[-1] == 1.0


def test_weights_and_node_scale_equal_numpy():
    rng = np.random.default_rng(4)
    for mesh in _meshes(rng, 20):
        n = int(rng.integers(1, 6))
        w = np.empty(mesh.nodes.size * n + 2)
        cycles._fill_weights(mesh.node_weights, n, w)
        assert np.array_equal(w, np.concatenate([np.repeat(mesh.node_weights, n), [1.0, 1.0]]))
        U = rng.standard_normal((mesh.nodes.size, n)) * 10.0 ** rng.integers(-14, 3, size=n)
        U[:, 0] = 0.0                                   # a component that vanishes: 1e-12
        assert np.array_equal(cycles._node_scale(U),
                              np.maximum(np.max(np.abs(U), axis=0), 1e-12))
        U[3, -1] = math.nan
        assert np.array_equal(cycles._node_scale(U),
                              np.maximum(np.max(np.abs(U), axis=0), 1e-12), equal_nan=True)


def test_explicit_multipliers_and_tests_equal_python():
    rng = np.random.default_rng(5)
    for trial in range(200):
        n = int(rng.integers(2, 7))
        M = rng.standard_normal((n, n))
        if trial % 4 == 0:                              # a multiplier at 1 (a periodic orbit)
            v = rng.standard_normal(n)
            M = M - np.outer(M @ v - v, v) / (v @ v)
        mu, state, triv = cycles._explicit_multipliers(M)
        assert state == 0
        ref = real_eigenvalues(M)
        assert np.array_equal(mu, ref)
        assert triv == multiplier_check(ref, 0.0)[0]
        # matched against a perturbed copy of itself, then the tests
        prev = rng.permutation(ref) * (1.0 + 1e-3 * rng.standard_normal(n))
        t_par = float(rng.standard_normal())
        out, done, tv = cycles._matched_tests(prev, mu, t_par)
        if done:
            matched = match_eigenvalues(prev, ref)
            assert np.array_equal(out, matched)
            assert np.array_equal(tv, cycles._cycle_tests(matched, t_par))
    bad = np.full((3, 3), math.nan)
    mu, state, triv = cycles._explicit_multipliers(bad)
    assert state == 2 and math.isinf(triv) and np.all(np.isnan(mu.real))
    # a non-finite multiplier or reference: the caller's path
    assert not cycles._matched_tests(np.ones(3, complex), np.array([1, math.nan, 0], complex),
                                     0.0)[1]
