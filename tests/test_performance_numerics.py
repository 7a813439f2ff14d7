"""The compiled structured solvers against dense and sparse (SuperLU) solutions of the same
systems: the factorised BABD elimination of the cycle Jacobian, and the bordered fold (LPC),
torus (TR) and period-doubling (PD) systems and Newton systems of cycle curves
(continuation/_babd_curves.py), at real LPC and TR points of the gear
(tests/data/curve_points.npz, written by benchmarks/make_curve_points.py)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from continuation import _babd as babd
from continuation._babd import BABDFactors
from continuation._babd_curves import (
    CurveJacobian,
    collocation_vecmat,
    floquet_bordered,
    floquet_null_vectors,
    fold_bordered,
    fold_null_vectors,
)
from continuation.collocation import CollocationMesh, Discretisation
from reduced_model import Parameters
from reduced_model.problem import MLGProblem

DATA = Path(__file__).resolve().parent / "data" / "curve_points.npz"
TOL = 1e-10


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _dense(C, Cz, R, Pz, Brd, Bz) -> np.ndarray:
    """The structured matrix of continuation._babd, written out."""
    N, mn, _ = C.shape
    nc, nz = Cz.shape[0], Cz.shape[3]
    nb, _, nodes, n = Brd.shape
    m = mn // n
    nu = nodes * n
    M = np.zeros((nc * nu + nz, nc * nu + nz))
    for c in range(nc):
        for j in range(N):
            r0, c0 = c * nu + j * mn, c * nu + j * m * n
            M[r0:r0 + mn, c0:c0 + (m + 1) * n] = C[j]
            M[r0:r0 + mn, nc * nu:] = Cz[c, j]
        rb = c * nu + N * mn
        M[rb:rb + n, c * nu + N * m * n:(c + 1) * nu] += np.eye(n)
        for c2 in range(nc):
            M[rb:rb + n, c2 * nu:c2 * nu + n] -= R[c * n:(c + 1) * n, c2 * n:(c2 + 1) * n]
        M[rb:rb + n, nc * nu:] = Pz[c]
    for i in range(nb):
        M[nc * nu + i, :nc * nu] = Brd[i].ravel()
        M[nc * nu + i, nc * nu:] = Bz[i]
    return M


@pytest.mark.parametrize("N, m, n, nc, nz", [(3, 2, 2, 1, 2), (4, 3, 3, 2, 2), (5, 4, 7, 1, 3),
                                             (6, 4, 3, 2, 4), (1, 3, 2, 2, 1)])
def test_structured_factorisation_against_dense(N, m, n, nc, nz) -> None:
    rng = np.random.default_rng(N * 100 + m * 10 + n)
    args = (rng.normal(size=(N, m * n, (m + 1) * n)), rng.normal(size=(nc, N, m * n, nz)),
            rng.normal(size=(nc * n, nc * n)), rng.normal(size=(nc, n, nz)),
            rng.normal(size=(nz, nc, N * m + 1, n)), rng.normal(size=(nz, nz)))
    M = _dense(*args)
    f = BABDFactors(*args)
    b = rng.normal(size=(M.shape[0], 3))
    x_ref = np.linalg.solve(M, b)
    xt_ref = np.linalg.solve(M.T, b)
    assert _rel(f.solve(b), x_ref) < 1e-11
    assert _rel(f.solve_transpose(b), xt_ref) < 1e-11
    assert _rel(f.solve(b[:, 0]), x_ref[:, 0]) < 1e-11


@pytest.mark.parametrize("N, m, n, nc, nz", [(4, 3, 3, 2, 2), (5, 4, 7, 1, 2), (1, 3, 2, 2, 1)])
def test_blocks_bordered_anew_are_the_factorisation_of_the_new_rows(N, m, n, nc, nz) -> None:
    # the factorised blocks do not depend on the border rows: bordering them again for other
    # rows gives, bit for bit, the factorisation with those rows - and the blocks unchanged
    rng = np.random.default_rng(N * 10 + n)
    C, Cz = rng.normal(size=(N, m * n, (m + 1) * n)), rng.normal(size=(nc, N, m * n, nz))
    R, Pz = rng.normal(size=(nc * n, nc * n)), rng.normal(size=(nc, n, nz))
    rows = [(rng.normal(size=(nz, nc, N * m + 1, n)), rng.normal(size=(nz, nz)))
            for _ in range(2)]
    blocks = babd.factor_blocks(babd.arranged_blocks(C, Cz, n), n, nc, nz)
    kept = [a.copy() for a in blocks]
    for Brd, Bz in rows:
        fresh = BABDFactors(C, Cz, R, Pz, Brd, Bz)
        again = BABDFactors(None, None, R, Pz, Brd, Bz, blocks=blocks)
        for a, b in zip(fresh.f, again.f):
            np.testing.assert_array_equal(a, b)
        x_ref = np.linalg.solve(_dense(C, Cz, R, Pz, Brd, Bz), rng.normal(size=fresh.size))
        assert _rel(again.solve(_dense(C, Cz, R, Pz, Brd, Bz) @ x_ref), x_ref) < 1e-10
    for a, b in zip(blocks, kept):
        np.testing.assert_array_equal(a, b)


# ----------------------------------------------------------------------------- the gear
@pytest.fixture(scope="module")
def points() -> list[dict]:
    d = np.load(DATA)
    out = []
    for i in range(int(d["n"])):
        mu, fz, V, T, theta = d[f"p{i}_meta"]
        prob = MLGProblem(Parameters(mu=float(mu)))
        p = prob.with_values(V=float(V), Fz=float(fz))
        mesh = CollocationMesh(d[f"p{i}_mesh"], 4)
        disc = Discretisation(prob, p, prob.index("V"), mesh)
        y = np.concatenate([d[f"p{i}_profile"].ravel(), [T, V]])
        disc.set_reference(y)
        F, CJ = disc.residual_jacobian(y)
        out.append({"kind": str(d[f"p{i}_kind"]), "V": float(V), "theta": float(theta),
                    "disc": disc, "y": y, "F": F, "CJ": CJ, "prob": prob, "p": p})
    return out


def test_compiled_mesh_kernels_match_numpy(points) -> None:
    # the adapted mesh and the phase row of the compiled kernels (collocation._mesh) against
    # their numpy forms, on orbits of the gear (non-uniform meshes) and a uniform one
    for pt in points[:3]:
        disc, y = pt["disc"], pt["y"]
        U = disc.nodes_of(y)
        for scale in (None, np.maximum(np.max(np.abs(U), axis=0), 1e-12)):
            new = disc.adapted_mesh(U, scale).tau
            ref = disc.adapted_mesh_reference(U, scale).tau
            assert new[0] == 0.0 and new[-1] == 1.0 and np.all(np.diff(new) > 0)
            assert np.max(np.abs(new - ref)) < 1e-14
        wref, row = disc._phase_data()
        wref0, row0 = disc._phase_data_reference()
        assert np.max(np.abs(wref - wref0)) < 1e-14 * np.max(np.abs(wref0))
        assert np.max(np.abs(row - row0)) < 1e-14 * np.max(np.abs(row0))


def test_compiled_sample_variances_match_numpy() -> None:
    # the variances of the orbit labels (dof.dominant_dofs_of_orbits), with a large mean
    # on some components (cancellation would show)
    from gear.dof import _sample_variances

    rng = np.random.default_rng(3)
    x = rng.normal(size=(9, 512, 7)) * np.arange(1, 8) + np.array([1e3, 0, -5, 0, 0, 0, 2])
    ref = np.var(x[:, :, :6], axis=1)
    assert np.max(np.abs(_sample_variances(x, 6) - ref) / ref) < 1e-12


@pytest.mark.parametrize("mu, pivot", [(0.0, "P_beta"), (24.0, "P_beta"), (24.0, "origin")])
def test_compiled_deflections_match_strut_bottom(mu, pivot) -> None:
    # the one-pass deflections of a state series against P_0 - q_0 from strut_bottom
    from gear.geometry import Geometry

    g = Geometry.from_parameters(Parameters(mu=mu, beta_pivot=pivot))
    rng = np.random.default_rng(1)
    delta, beta = 0.05 * rng.normal(size=500), 0.05 * rng.normal(size=500)
    d, b = g.deflections(delta, beta)
    dP = g.strut_bottom(delta, beta) - g.q_0
    assert np.max(np.abs(d - dP @ g.n_inplane)) < 1e-15
    assert np.max(np.abs(b - dP @ g.u_delta0)) < 1e-15


def test_eigenvalue_matching_fast_path_is_the_optimal_assignment() -> None:
    # where every reference value's nearest value is a different one, match_eigenvalues
    # takes those (the sum of the row minima bounds every assignment's cost from below);
    # it must give the Hungarian method's assignment, for close and for scrambled sets
    from scipy.optimize import linear_sum_assignment

    from continuation.equilibria import match_eigenvalues

    rng = np.random.default_rng(5)
    fast = 0
    for trial in range(300):
        ref = rng.normal(size=7) + 1j * rng.normal(size=7)
        ev = rng.permutation(ref + (0.05 if trial % 2 else 1.0) * (rng.normal(size=7)
                                                                   + 1j * rng.normal(size=7)))
        cost = np.abs(ref[:, None] - ev[None, :])
        fast += np.unique(np.argmin(cost, axis=1)).size == 7
        _, cols = linear_sum_assignment(cost)
        np.testing.assert_array_equal(match_eigenvalues(ref, ev), ev[cols])
    assert 100 < fast < 300                        # both paths were taken


def test_sign_changes_of_the_test_functions() -> None:
    # an event where a test function goes from a nonzero finite value to one of the other
    # sign or to zero; nothing from or to nan/inf, nothing from zero
    from continuation.palc import _sign_changes

    a = np.array([1.0, -2.0, 0.0, 3.0, np.nan, 1.0, -1.0, 4.0, 5.0])
    b = np.array([-1.0, 2.0, 1.0, 3.0, 1.0, np.inf, 0.0, -0.0, 6.0])
    assert _sign_changes(a, b, 9).tolist() == [0, 1, 6, 7]
    assert _sign_changes(a, b, 2).tolist() == [0, 1]
    rng = np.random.default_rng(0)
    vals = np.array([0.0, -0.0, 1.0, -1.0, 2.5, -3e-300, np.nan, np.inf, -np.inf])
    for _ in range(500):
        a, b = rng.choice(vals, 9), rng.choice(vals, 9)
        want = [i for i in range(9) if math.isfinite(a[i]) and math.isfinite(b[i])
                and a[i] != 0.0 and np.sign(a[i]) != np.sign(b[i])]
        assert _sign_changes(a, b, 9).tolist() == want


def test_inverse_quadratic_interpolation_of_the_event_location() -> None:
    # palc._iqi: exact where s is a quadratic function of the test value g; nan where it
    # cannot be formed (no third point, two equal values), so that the secant step is taken
    from continuation.palc import _iqi

    def s_of(g):
        return 0.7 - 0.3 * g + 0.05 * g * g      # s(0) = 0.7

    pts = [(s_of(g), g) for g in (-1.3, 0.4, 2.1)]
    (a, fa), (b, fb), third = pts
    assert abs(_iqi(a, fa, b, fb, third) - 0.7) < 1e-14
    assert math.isnan(_iqi(a, fa, b, fb, None))
    assert math.isnan(_iqi(a, fa, b, fb, (0.2, fa)))


def _coll_rows(CJ, per_left) -> sps.csr_matrix:
    """Collocation rows and the rows v_N + per_left v_0, as a sparse matrix (nu x nu)."""
    n, N, m = CJ.n, CJ.N, CJ.m
    nu = (N * m + 1) * n
    dtype = complex if np.iscomplexobj(per_left) else float
    A = sps.lil_matrix((nu, nu), dtype=dtype)
    for j in range(N):
        A[j * m * n:(j + 1) * m * n, j * m * n:(j * m + m + 1) * n] = CJ.C[j]
    r = N * m * n
    A[r:r + n, nu - n:nu] = np.eye(n)
    A[r:r + n, :n] = per_left * np.eye(n)
    return A.tocsr()


def _superlu_bordered(L, B, C, hermitian: bool):
    """The sparse-LU solution (SuperLU), as cycle_curves computes it."""
    M = sps.bmat([[L, sps.csr_matrix(B[:, None])], [sps.csr_matrix(np.conj(C)[None, :]), None]],
                 format="csc")
    lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A")
    e = np.zeros(M.shape[0], dtype=M.dtype)
    e[-1] = 1.0
    x = lu.solve(e)
    xt = lu.solve(e, trans="H" if hermitian else "T")
    return x[:-1], xt[:-1], x[-1]


def test_cycle_jacobian_assembly_solve_and_monodromy(points) -> None:
    for pt in points[:2]:
        disc, y, CJ, F = pt["disc"], pt["y"], pt["CJ"], pt["F"]
        # the fused compiled assembly against numpy
        mesh, n = disc.mesh, CJ.n
        N, m = mesh.ntst, mesh.ncol
        Lc, Dc = mesh.basis
        U = disc.nodes_of(y)
        G = disc.interval_nodes(U)
        uc = np.einsum("ki,jic->jkc", Lc, G)
        duc = np.einsum("ki,jic->jkc", Dc, G)
        f, Jx, fa = pt["prob"].f_fx_fp(uc.reshape(-1, n), pt["p"], 0)
        hT = (mesh.h * y[-2])[:, None, None]
        r_col = duc - hT * f.reshape(N, m, n)
        r_ph = np.einsum("jk,jkc,jkc->", mesh.quadrature_weights, uc, disc.ref_deriv)
        F_ref = np.concatenate([r_col.ravel(), U[-1] - U[0], [r_ph]])
        assert np.max(np.abs(F - F_ref)) < 1e-12 * max(1.0, np.max(np.abs(F_ref)))
        # the residual alone (chord iterations) is the residual of the Jacobian evaluation
        assert np.max(np.abs(disc.residual(y) - F)) < 1e-13 * max(1.0, np.max(np.abs(F)))
        C_ref = (np.einsum("ki,rc->kric", Dc, np.eye(n))[None]
                 - np.einsum("j,ki,jkrc->jkric", mesh.h * y[-2], Lc, Jx.reshape(N, m, n, n)))
        np.testing.assert_allclose(CJ.C, C_ref.reshape(N, m * n, (m + 1) * n), rtol=1e-13,
                                   atol=1e-13 * np.max(np.abs(C_ref)))
        # factorised solve (twice: kept factors), transposed solve, against SuperLU
        rng = np.random.default_rng(0)
        brow = rng.normal(size=y.size)
        rhs = rng.normal(size=y.size)
        A = sps.vstack([CJ.to_sparse(), sps.csr_matrix(brow[None, :])], format="csc")
        lu = spla.splu(A)
        assert _rel(CJ.solve_bordered(brow, rhs), lu.solve(rhs)) < TOL
        assert _rel(CJ.solve_bordered(brow, rhs), lu.solve(rhs)) < TOL
        assert _rel(CJ.solve_bordered_transpose(brow, rhs), lu.solve(rhs, trans="T")) < TOL
        # monodromy: the product of the condensed transfer matrices, from numpy
        k = (m - 1) * n
        M_ref = np.eye(n)
        for j in range(N):
            Cj = CJ.C[j]
            Ai, AL, AR = Cj[:, n:n + k], Cj[:, :n], Cj[:, m * n:]
            Q, _ = np.linalg.qr(Ai, mode="complete")
            P = Q[:, k:].T                     # rows annihilating the interior columns
            M_ref = -np.linalg.solve(P @ AR, P @ AL) @ M_ref
        assert _rel(CJ.monodromy(), M_ref) < 1e-9
        mu = np.linalg.eigvals(CJ.monodromy())
        assert np.min(np.abs(mu - 1.0)) < 1e-6                            # trivial multiplier


def test_cycle_jacobian_factorised_in_place_is_the_same(points) -> None:
    # the branch's Jacobian (blocks in the condensation's order, factorised in place) gives the
    # solves and monodromy matrix of the copying one bit for bit; its blocks are rebuilt on
    # request before the first solve, and asking for them afterwards is an error
    rng = np.random.default_rng(3)
    for pt in points[:2]:
        disc, y, CJ = pt["disc"], pt["y"], pt["CJ"]
        F2, CJ2 = disc.residual_jacobian(y, arranged=True)
        np.testing.assert_array_equal(F2, pt["F"])
        np.testing.assert_array_equal(CJ2.C, CJ.C)
        np.testing.assert_array_equal(CJ2.Cz, CJ.Cz)
        _, CJ2 = disc.residual_jacobian(y, arranged=True)
        rows = [rng.normal(size=y.size) for _ in range(2)]
        rhs = rng.normal(size=y.size)
        for brow in rows + rows[:1]:            # a new row, another, and back: re-bordered
            np.testing.assert_array_equal(CJ2.solve_bordered(brow, rhs),
                                          CJ.solve_bordered(brow, rhs))
            np.testing.assert_array_equal(CJ2.solve_bordered_transpose(brow, rhs),
                                          CJ.solve_bordered_transpose(brow, rhs))
        np.testing.assert_array_equal(CJ2.monodromy(), CJ.monodromy())
        with pytest.raises(RuntimeError, match="factorised in place"):
            CJ2.C
        _, CJ3 = disc.residual_jacobian(y, arranged=True)
        np.testing.assert_array_equal(CJ3.monodromy(), CJ.monodromy())   # before any solve


def test_second_parameter_derivative_from_the_same_model_call(points) -> None:
    # the curves' Jacobian with df/db (residual_jacobian_fp, one kernel call for f, f_x,
    # f_a and f_b) is residual_jacobian's bit for bit, and f_b is the problem's fp at the
    # collocation points (to rounding: the points interpolated by the compiled pass there);
    # MLGProblem.f_fx_fp2 is f_fx_fp and fp bit for bit, and a subclass with its own
    # equations gets them through its methods
    from continuation.problem import ODEProblem

    for pt in points[:2]:
        disc, y, CJ, prob, p = pt["disc"], pt["y"], pt["CJ"], pt["prob"], pt["p"]
        F2, CJ2, fb = disc.residual_jacobian_fp(y, prob.index("Fz"))
        np.testing.assert_array_equal(F2, pt["F"])
        np.testing.assert_array_equal(CJ2.C, CJ.C)
        np.testing.assert_array_equal(CJ2.Cz, CJ.Cz)
        N, m, n = disc.mesh.ntst, disc.mesh.ncol, disc.n
        uc = disc.colloc_values(disc.nodes_of(y))[0].reshape(N * m, n)
        ref = prob.fp(uc, disc.params_of(y), prob.index("Fz"))
        assert np.abs(fb - ref).max() < 1e-12 * np.abs(ref).max()
        X = uc[:20]
        a = prob.f_fx_fp2(X, p, 0, 1)
        b = prob.f_fx_fp(X, p, 0) + (prob.fp(X, p, 1),)
        for u, v in zip(a, b):
            np.testing.assert_array_equal(u, v)
        # another parameter (by differences) and a subclass: the generic f_fx_fp and fp
        c = prob.f_fx_fp2(X, p, 0, prob.index("c_psi"))
        np.testing.assert_array_equal(c[3], prob.fp(X, p, prob.index("c_psi")))

    class Shifted(MLGProblem):
        def f(self, X, p):
            return super().f(X, p) + 1.0

        def f_fx_fp(self, X, p, i):
            f, J, fi = super().f_fx_fp(X, p, i)
            return f + 1.0, J, fi

    sh = Shifted(Parameters(mu=0.0))
    q = sh.with_values(V=20.0, Fz=4e5)
    X = np.zeros((3, 7))
    assert np.array_equal(sh.f_fx_fp2(X, q, 0, 1)[0],
                          ODEProblem.f_fx_fp2(sh, X, q, 0, 1)[0])
    assert np.array_equal(sh.f_fx_fp2(X, q, 0, 1)[0],
                          MLGProblem(Parameters(mu=0.0)).f_fx_fp2(X, q, 0, 1)[0] + 1.0)


def test_fold_bordered_against_superlu(points) -> None:
    for pt in (q for q in points if q["kind"] == "LPC"):
        CJ = pt["CJ"]
        nu = CJ.n_nodes * CJ.n
        A = CJ.to_sparse()[:, :nu + 1]                # d(coll, per, phase)/d(u, T)
        C, B = fold_null_vectors(CJ, np.random.default_rng(7))
        v, w, g = fold_bordered(CJ, B, C)
        v0, w0, g0 = _superlu_bordered(A, B, C, False)
        assert _rel(v, v0) < TOL and _rel(w, w0) < TOL
        assert abs(g - g0) < TOL * max(abs(g0), np.max(np.abs(v0)))
        # at the fold A is (nearly) singular: g is small against the null vector scale
        assert abs(g) < 1e-4 * np.max(np.abs(v))


def test_torus_and_pd_bordered_against_superlu(points) -> None:
    for pt in (q for q in points if q["kind"] == "TR"):
        CJ, theta = pt["CJ"], pt["theta"]
        L = _coll_rows(CJ, -np.exp(1j * theta))
        C, B = floquet_null_vectors(CJ, theta, np.random.default_rng(7))
        v, w, g = floquet_bordered(CJ, theta, B, C)
        v0, w0, g0 = _superlu_bordered(L, B, C, True)
        assert _rel(v, v0) < TOL and _rel(w, w0) < TOL
        assert abs(g - g0) < TOL * max(abs(g0), np.max(np.abs(v0)))
        assert abs(g) < 1e-4 * np.max(np.abs(v))       # exp(i theta) is a multiplier
        # PD (theta = pi), on the same orbit (L_pi is regular here)
        Lp = _coll_rows(CJ, 1.0)
        rng = np.random.default_rng(3)
        Br, Cr = rng.normal(size=L.shape[0]), rng.normal(size=L.shape[0])
        v, w, g = floquet_bordered(CJ, math.pi, Br, Cr)
        v0, w0, g0 = _superlu_bordered(Lp, Br, Cr, False)
        assert _rel(v, v0) < TOL and _rel(w, w0) < TOL and abs(g - g0) < TOL * abs(g0)
        # complex borders at theta = pi (a torus curve reaching the 1:2 resonance) stay complex
        Bc, Cc = Br + 1j * rng.normal(size=Br.size), Cr + 1j * rng.normal(size=Cr.size)
        v, w, g = floquet_bordered(CJ, math.pi, Bc, Cc)
        v0, w0, g0 = _superlu_bordered(_coll_rows(CJ, -np.exp(1j * math.pi)), Bc, Cc, True)
        assert _rel(v, v0) < TOL and _rel(w, w0) < TOL and abs(g - g0) < TOL * abs(g0)


def test_curve_newton_system_against_superlu(points) -> None:
    for pt, n_extra in ((points[0], 1), (points[2], 0)):
        CJ, disc, prob, y = pt["CJ"], pt["disc"], pt["prob"], pt["y"]
        nu = CJ.n_nodes * CJ.n
        N, m, n = CJ.N, CJ.m, CJ.n
        uc = disc.colloc_values(disc.nodes_of(y))[0].reshape(N * m, n)
        fb = prob.fp(uc, pt["p"], prob.index("Fz")).reshape(N, m * n)
        Cb = -(disc.mesh.h * y[-2])[:, None] * fb
        rng = np.random.default_rng(5)
        grad = rng.normal(size=(1 + n_extra, nu + 3 + n_extra))
        J = CurveJacobian(CJ, Cb, grad, n_extra=n_extra)
        brow = rng.normal(size=nu + 3 + n_extra)
        rhs = rng.normal(size=nu + 3 + n_extra)
        A = sps.vstack([J.to_sparse(), sps.csr_matrix(brow[None, :])], format="csc")
        x_ref = spla.splu(A, permc_spec="MMD_AT_PLUS_A").solve(rhs)
        assert _rel(J.solve_bordered(brow, rhs), x_ref) < TOL
        # the gradient helper: w^T dF_coll/d(u, T, a, b) from the blocks
        wc = rng.normal(size=N * m * n)
        ref = J.to_sparse()[:N * m * n].T @ wc
        got = collocation_vecmat(CJ.C, J.Cz[0][:, :, :3], wc)
        assert _rel(got, ref[:nu + 3]) < 1e-12


def test_skipped_event_locations_change_nothing(monkeypatch) -> None:
    # palc does not locate events the cycle driver drops for certain
    # (PALCProblem.skip_event): a BP where the LPC test changes sign in the same step (a fold
    # moves a multiplier through +1) and a BP, PD or TR on orbits within 5 % of a Hopf end. The branches of Fig. 13 (mu = 24 deg, Fz = 5e5 N, with their
    # folds) and of Fig. 9b (mu = 0, Fz = 4e5 N; the delta branch ends at a Hopf point through
    # a BP sign change) with and without the shortcuts: the same special points, bit for bit,
    # with fewer correctors
    import continuation.palc as palc_mod
    from analyses.bifurcation import bifurcation_diagram

    calls = {"n": 0}
    correct = palc_mod._correct

    def counting(*args, **kwargs):
        calls["n"] += 1
        return correct(*args, **kwargs)

    monkeypatch.setattr(palc_mod, "_correct", counting)

    def run() -> tuple[list, int]:
        calls["n"] = 0
        out = []
        for mu, Fz in ((24.0, 5e5), (0.0, 4e5)):
            d = bifurcation_diagram(Parameters(mu=mu), Fz, isolas=False, ntst=20,
                                    labels=False)
            out += [[(s.type, s.param) for s in br.special_points] for br in d.branches]
        return out, calls["n"]

    with_shortcuts, n_with = run()
    original = palc_mod.PALCProblem.__init__

    def no_shortcuts(self, *args, **kwargs):
        kwargs["skip_event"] = None
        original(self, *args, **kwargs)

    monkeypatch.setattr(palc_mod.PALCProblem, "__init__", no_shortcuts)
    without, n_without = run()
    assert with_shortcuts == without
    assert sum(t == "LPC" for sp in without for t, _ in sp) >= 2
    assert n_with < n_without


def _fig9b_psi_branch():
    from continuation import ContinuationSettings, continuation
    from continuation.equilibria import locate_hopf

    prob = MLGProblem(Parameters(mu=0.0))
    p = prob.with_values(V=3.1, Fz=4e5)
    h = locate_hopf(prob, np.zeros(7), p, "V")
    s = ContinuationSettings(ds=0.05, ds_max=3.0, p_min=0.05, p_max=350.0, max_steps=800,
                             ntst=40, ncol=4)
    return continuation(h, settings=s, problem=prob)


def test_newton_chord_corrector_matches_newton(monkeypatch) -> None:
    # the cycle corrector is Newton-chord (one Jacobian at the prediction, chord updates
    # after it); Newton's method (PALCProblem.residual = None) on the same branch - the
    # psi-shimmy branch of Fig. 9b - gives the same special points (1e-8 relative, the
    # location tolerance) and the same critical multipliers at the torus point (1e-8), with
    # about twice the factorisations. (At the located point the chord's multipliers are the
    # better ones: they come from the Jacobian at the point itself, Newton's from that of its
    # last iterate - the trivial multiplier is off by 1.2e-7 there.)
    import continuation._babd as babd_mod
    import continuation.palc as palc_mod

    n_fac = {"n": 0}
    init = babd_mod.BABDFactors.__init__

    def counting(self, *a, **k):
        n_fac["n"] += 1
        init(self, *a, **k)

    monkeypatch.setattr(babd_mod.BABDFactors, "__init__", counting)
    chord = _fig9b_psi_branch()
    n_chord, n_fac["n"] = n_fac["n"], 0
    original = palc_mod.PALCProblem.__init__

    def newton_only(self, *args, **kwargs):
        kwargs["residual"] = None
        original(self, *args, **kwargs)

    monkeypatch.setattr(palc_mod.PALCProblem, "__init__", newton_only)
    newton = _fig9b_psi_branch()
    n_newton = n_fac["n"]
    a = [(s.type, s.param) for s in chord.special_points]
    b = [(s.type, s.param) for s in newton.special_points]
    assert [t for t, _ in a] == [t for t, _ in b] == ["H", "TR", "H"]
    for (_, x), (_, y) in zip(a, b):
        assert abs(x - y) < 1e-8 * abs(y), (x, y)
    tr_a = chord.special_points[1].multipliers
    tr_b = newton.special_points[1].multipliers
    crit_a = tr_a[np.argmin(np.abs(np.abs(tr_a) - 1.0) + 10 * (np.abs(tr_a.imag) < 1e-9))]
    assert np.min(np.abs(tr_b - crit_a)) < 1e-8 and abs(abs(crit_a) - 1.0) < 1e-8
    assert np.min(np.abs(tr_a - 1.0)) < 1e-8          # the trivial multiplier
    # the trivial multiplier along the branch: as accurate as with Newton's method (both are
    # off by up to 1.3e-3 at V = 23 m/s, where a second real multiplier passes close to 1)
    assert np.median(chord.trivial_error) < 1e-9
    assert np.max(chord.trivial_error) <= np.max(newton.trivial_error) * (1 + 1e-6)
    assert abs(chord.param.size - newton.param.size) <= 3
    assert n_chord < 0.7 * n_newton, (n_chord, n_newton)


def test_fold_on_a_remeshing_step_is_found() -> None:
    # mu = 20 deg, Fz = 781 kN, NTST = 40: the branch from the low-speed Hopf point folds at
    # V = 182.87, 158.21 and about 172.4 m/s. A step whose accepted point is re-meshed keeps
    # the tests of the converged point and gets its tangent interpolated onto the new mesh;
    # before, the tangent evaluated at the interpolated orbit pointed past the third fold
    # and the fold was never seen (with the Newton-chord corrector's steps)
    from analyses.bifurcation import bifurcation_diagram

    kw = dict(isolas=False, v_scan_max=1050.0, ds_max=(350 - 0.05) / 40, labels=False)
    d = bifurcation_diagram(Parameters(mu=20.0), 781250.0, 0.05, 350.0, ntst=40, **kw)
    br = min(d.branches, key=lambda b: abs(b.param[0] - 1.544))
    lpc = sorted(s.param for s in br.special_points if s.type == "LPC")
    assert len(lpc) == 3, lpc
    assert abs(lpc[0] - 158.2124) < 1e-3 and abs(lpc[2] - 182.8745) < 1e-3
    assert 172.3 < lpc[1] < 172.6
    # the stored tests change sign exactly where the events are (no sign change is lost at
    # a re-meshed point): the LPC test is the parameter component of the tangent
    assert np.sum(np.diff(np.sign(np.diff(br.param))) != 0) == 3


def test_no_fold_at_a_hopf_end_stepped_through() -> None:
    # mu = 24 deg, Fz = 204 kN: the branch from the Hopf point at V = 166.2 m/s ends by
    # stepping through the Hopf point at V = 12.047, where its parameter turns back
    # (V - V_H ~ amplitude^2): not a fold of cycles. Before, an LPC was reported there, and
    # continued in (V, Fz) it ran along the Hopf curve with vanishing orbits
    from analyses.bifurcation import bifurcation_diagram

    d = bifurcation_diagram(Parameters(mu=24.0), 1e6 * 4.9 / 24, 5.0, 120.0, ntst=20,
                            ncol=4, isolas=False, v_scan_max=360.0, ds_max=(120 - 5.0) / 40,
                            labels=False)
    br = min(d.branches, key=lambda b: abs(b.param[0] - 166.2))
    # (whether its last step goes through the Hopf point or lands on a vanishing orbit short
    # of it depends on the step sequence, i.e. on rounding; the stepping through itself is
    # checked on the normal form below)
    assert "shrank to a Hopf point" in br.message
    types = [s.type for s in br.special_points]
    assert types[-1] == "H" and abs(br.special_points[-1].param - 12.047) < 1e-3
    assert "LPC" not in types


def test_no_fold_at_a_hopf_end_stepped_through_normal_form() -> None:
    # orbits r^2 = mu (1 - mu) between the Hopf points mu = 0 and 1: the branch from mu = 0
    # steps through the Hopf point at mu = 1, where its parameter turns back (mu - 1 ~ -r^2)
    # and the LPC test (the parameter component of the tangent) changes sign - not a fold
    from continuation import ContinuationSettings, FunctionProblem, continuation

    def f(x, p):
        g = p[0] * (1.0 - p[0])
        r2 = x[0] ** 2 + x[1] ** 2
        return np.array([g * x[0] - p[1] * x[1] - x[0] * r2,
                         p[1] * x[0] + g * x[1] - x[1] * r2, -x[2]])

    prob = FunctionProblem(f, 3, ("mu", "omega"), [-0.2, 2.0])
    eq = continuation(prob, np.zeros(3), prob.p0, "mu",
                      settings=ContinuationSettings(ds=0.05, ds_max=0.1, p_min=-0.2, p_max=1.2))
    br = continuation(eq.point("H", 1), settings=ContinuationSettings(
        ds=0.05, ds_max=0.1, p_min=-0.2, p_max=1.2, ntst=20, ncol=4))
    assert "stepped through" in br.message
    types = [s.type for s in br.special_points]
    assert types[-1] == "H" and abs(br.special_points[-1].param - 1.0) < 1e-6
    assert "LPC" not in types
