"""The kinematic reduction of the collocation system (continuation/_kinematic.py): the same
solutions, monodromy matrices and branches as the full system, checked against the full
structured solver, a sparse direct solve and the full system's branches; its fallback where
the equations are not kinematic."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sps
import scipy.sparse.linalg as spla
from scipy.integrate import solve_ivp

from reduced_model import Parameters
from continuation import (ContinuationSettings, FunctionProblem,
                                        continuation)
from continuation._kinematic import KinematicLayout, ReducedJacobian
from continuation.collocation import (CollocationJacobian, CollocationMesh,
                                                    Discretisation)
from reduced_model.problem import MLGProblem


def _oscillator(x, p):
    """A van der Pol oscillator (x0' = x1: kinematic) driving a first-order state x2."""
    return np.array([x[1], p[0] * (1 - x[0] ** 2) * x[1] - x[0] + 0.2 * x[2],
                     -x[2] + x[0] ** 2])


def _oscillator_jac(x, p):
    return np.array([[0.0, 1.0, 0.0],
                     [-2 * p[0] * x[0] * x[1] - 1.0, p[0] * (1 - x[0] ** 2), 0.2],
                     [2 * x[0], 0.0, -1.0]])


def _bordered_sparse(CJ: CollocationJacobian, brow: np.ndarray) -> sps.csr_matrix:
    return sps.vstack([CJ.to_sparse(), sps.csr_matrix(brow[None, :])]).tocsr()


@pytest.mark.parametrize("m", [2, 3, 4, 5, 7])
def test_layout_eliminates_the_interior_positions(m: int) -> None:
    mesh = CollocationMesh(np.linspace(0.0, 1.0, 5), m)
    Lc, Dc = mesh.basis
    L = KinematicLayout.make(7, ((0, 3), (1, 4), (2, 5)), Lc, Dc)
    assert np.allclose(L.E @ Dc[:, 1:m], np.vstack([np.eye(m - 1), np.zeros((1, m - 1))]),
                       atol=1e-12)
    assert abs(np.linalg.det(L.E)) > 1e-8
    assert L.rows == m * 4 + 3 and L.k_red == (m - 1) * 4
    assert sorted(L.colmap[1:m][L.colmap[1:m] >= 0].tolist()) == list(range(L.k_red))


def test_bad_pairs_are_named() -> None:
    mesh = CollocationMesh(np.linspace(0.0, 1.0, 3), 4)
    with pytest.raises(ValueError, match=r"kinematic pairs \(\(0, 3\), \(3, 5\)\)"):
        KinematicLayout.make(7, ((0, 3), (3, 5)), *mesh.basis)
    # a problem's declaration is checked where it is made, with the allowed range
    for bad in (((0, 3),), ((0, 1), (0, 2)), ((1, 1),), ((0, 1), (1, 2))):
        with pytest.raises(ValueError, match=r"in 0\.\.2"):
            FunctionProblem(_oscillator, 3, ("mu",), [0.5], kinematic=bad)
    with pytest.raises(ValueError, match="pairs"):
        FunctionProblem(_oscillator, 3, ("mu",), [0.5], kinematic=(0, 1))
    # ... and a problem that sets the attribute itself, before any continuation step
    prob = FunctionProblem(_oscillator, 3, ("mu",), [0.5])
    prob.kinematic = ((0, 7),)
    with pytest.raises(ValueError, match=r"kinematic pairs \(\(0, 7\),\)"):
        Discretisation(prob, prob.p0, 0, mesh)


def _gear_orbits():
    prob = MLGProblem(Parameters(mu=24.0))
    p = prob.with_values(V=10.5113, Fz=5e5)
    from continuation.equilibria import locate_hopf
    h = locate_hopf(prob, np.zeros(7), p, "V")
    s = ContinuationSettings(ds=0.05, ds_max=3.0, p_min=0.05, p_max=40.0, max_steps=40,
                             ntst=40, ncol=4)
    return prob, continuation(h, settings=s, problem=prob)


def test_reduced_solves_equal_the_full_system() -> None:
    # three orbits of the Fig. 13 branch from H 10.511: the same residual bit for bit, solves
    # as close to a sparse direct solve (spsolve) as the full structured solver's (within 10
    # times its distance, both below 1e-9 relative), monodromy matrices equal to 1e-11 of
    # their norm
    prob, br = _gear_orbits()
    rng = np.random.default_rng(4)
    for k in (3, len(br.param) // 2, len(br.param) - 1):
        mesh = CollocationMesh(np.asarray(br.mesh[k]), 4)
        q = np.array(br.p, float)
        q[0] = br.param[k]
        disc = Discretisation(prob, q, 0, mesh)
        y = np.concatenate([br.profiles[k].ravel(), [br.period[k], br.param[k]]])
        disc.set_reference(y)
        F_full, full = disc.residual_jacobian(y)
        F_red, red = disc.residual_jacobian_reduced(y)
        assert isinstance(red, ReducedJacobian)
        assert np.array_equal(F_full, F_red)
        brow = rng.normal(size=y.size)
        rhs = rng.normal(size=(y.size, 2))
        ref = spla.spsolve(_bordered_sparse(full, brow).tocsc(), rhs)
        x_full = full.solve_bordered(brow, rhs)
        x_red = red.solve_bordered(brow, rhs)
        scale = np.abs(ref).max()
        e_full = np.abs(x_full - ref).max() / scale
        e_red = np.abs(x_red - ref).max() / scale
        assert e_red < 1e-9 and e_red < 10 * e_full + 1e-13, (e_red, e_full)
        assert np.array_equal(red.solve_bordered(brow, rhs[:, 0]), x_red[:, 0])
        M_full, M_red = full.monodromy(), red.monodromy()
        assert np.abs(M_red - M_full).max() < 1e-11 * np.abs(M_full).max()


def test_not_kinematic_falls_back_to_the_full_system() -> None:
    # a problem that declares a pair its equations do not have (and one whose Jacobian comes
    # from differences, not exactly 1): the full system, the same numbers
    f = lambda x, p: _oscillator(x, p) + np.array([1e-3 * x[2], 0.0, 0.0])  # noqa: E731
    for jac in (None, _oscillator_jac):
        prob = FunctionProblem(f if jac is None else _oscillator, 3, ("mu",), [0.5], jac=jac,
                               kinematic=((0, 1),))
        mesh = CollocationMesh(np.linspace(0.0, 1.0, 9), 4)
        disc = Discretisation(prob, prob.p0, 0, mesh)
        t = np.linspace(0.0, 1.0, disc.n_nodes)
        U = np.stack([2 * np.cos(2 * np.pi * t), -4 * np.pi * np.sin(2 * np.pi * t),
                      2 + np.cos(4 * np.pi * t)], axis=1)
        y = np.concatenate([U.ravel(), [6.6, 0.5]])
        disc.set_reference(y)
        F1, _ = disc.residual_jacobian(y, arranged=True)
        F2, D2 = disc.residual_jacobian_reduced(y)
        assert np.array_equal(F1, F2)
        if jac is None:
            assert isinstance(D2, CollocationJacobian)
        else:
            assert isinstance(D2, ReducedJacobian)


@pytest.mark.parametrize("reduced", [True, False])
def test_branch_with_and_without_the_reduction(reduced: bool, monkeypatch) -> None:
    # the van der Pol branch from its Hopf point at mu = 0 with the reduction and with the
    # full system: the same points to 1e-8 of the state size, the same period to 1e-9
    prob = FunctionProblem(_oscillator, 3, ("mu",), [-0.5], jac=_oscillator_jac,
                           kinematic=((0, 1),))
    eq = continuation(prob, np.zeros(3), prob.p0, "mu",
                      settings=ContinuationSettings(ds=0.05, ds_max=0.2, p_min=-0.5,
                                                    p_max=0.5))
    h = eq.point("H", 1)
    assert abs(h.param) < 1e-9
    s = ContinuationSettings(ds=0.02, ds_max=0.1, p_min=-0.5, p_max=1.5, max_steps=60,
                             ntst=20, ncol=4)
    calls = {"reduced": 0}
    orig = Discretisation.residual_jacobian_reduced

    def counting(self, y):
        F, DF = orig(self, y)
        calls["reduced"] += isinstance(DF, ReducedJacobian)
        return F, DF

    monkeypatch.setattr(Discretisation, "residual_jacobian_reduced", counting)
    a = continuation(h, settings=s, problem=prob)
    assert calls["reduced"] > 50
    monkeypatch.setattr(Discretisation, "residual_jacobian_reduced",
                        lambda self, y: self.residual_jacobian(y, arranged=True))
    b = continuation(h, settings=s, problem=prob)
    assert a.param.size == b.param.size
    assert np.abs(a.param - b.param).max() < 1e-9
    assert np.abs(a.period - b.period).max() < 1e-9 * np.abs(b.period).max()
    # an independent check of the last orbit: a time simulation over its period from its
    # first node returns to that node (to 1e-5 of the orbit's size)
    x0, T, mu = a.profiles[-1][0], a.period[-1], a.param[-1]
    assert mu > 1.0
    sol = solve_ivp(lambda t, x: _oscillator(x, [mu]), (0.0, T), x0, rtol=1e-11, atol=1e-12)
    assert np.abs(sol.y[:, -1] - x0).max() < 1e-5 * np.abs(a.profiles[-1]).max()
