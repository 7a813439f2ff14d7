"""LAPACK's dgeev and dgesv for numba-compiled code: eigenpairs and linear solves of small
real matrices as NumPy gives them.

numba's own ``np.linalg.eig`` refuses a real matrix with complex eigenvalues, and on a complex
copy it runs zgeev (about twice the time of dgeev for the 7 x 7 Jacobians here) with a
workspace query and fresh arrays on every call. :func:`eigenpairs` calls dgeev of
``scipy.linalg.cython_lapack`` (the routine ``numpy.linalg.eig`` runs) on work arrays the
caller keeps, and assembles the complex eigenvectors as NumPy does: unit 2-norm, a conjugate
pair from the real and imaginary parts dgeev returns in two adjacent columns.

:func:`eigenvalues` is dgeev without eigenvectors (``numpy.linalg.eigvals``), for the
equilibrium test functions and the Floquet multipliers. :func:`solve` is dgesv (LU with
partial pivoting, the routine of ``numpy.linalg.solve``) on kept work arrays.

The routines are bound by symbol name (``llvmlite.binding.add_symbol``), not as a ctypes
pointer, so the compiled callers can be cached on disk.
"""

from __future__ import annotations

import llvmlite.binding as llvm
import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import get_cython_function_address, intrinsic

__all__ = ["eig_work", "eigenpairs", "eigvals_work", "eigenvalues", "solve_work", "solve"]


def _bind(name: str, n_args: int) -> types.ExternalFunction:
    """scipy's LAPACK routine ``name`` as a numba external function of pointer arguments."""
    symbol = f"continuation_{name}"
    llvm.add_symbol(symbol, get_cython_function_address("scipy.linalg.cython_lapack", name))
    return types.ExternalFunction(symbol, types.void(*([types.voidptr] * n_args)))


#: dgeev(jobvl, jobvr, n, a, lda, wr, wi, vl, ldvl, vr, ldvr, work, lwork, info)
_dgeev = _bind("dgeev", 14)
#: dgesv(n, nrhs, a, lda, ipiv, b, ldb, info)
_dgesv = _bind("dgesv", 8)


@intrinsic
def _address(typingctx, arr):
    """The data pointer of an array, as void* (for the LAPACK call)."""
    def codegen(context, builder, signature, args):
        ary = context.make_array(arr)(context, builder, args[0])
        return builder.bitcast(ary.data, cgutils.voidptr_t)
    return types.voidptr(arr), codegen


@numba.njit(cache=True)
def _to_column_major(A: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Copy A (n, n) into the C-ordered out as A.T: the column-major layout of A."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            out[j, i] = A[i, j]


@numba.njit(cache=True)
def eig_work(n: int) -> tuple:  # pragma: no cover - compiled
    """Work arrays of :func:`eigenpairs` for n x n matrices.

    The matrix copy in column-major order, wr, wi, vr, a dummy vl, the workspace, the integer
    arguments (n, 1, lwork, info) and the job flags ('N', 'V'). The workspace has the size
    dgeev asks for, as NumPy gives it: the size selects dgeev's blocked or unblocked
    back-substitution, whose eigenvectors differ in the last bit.
    """
    ints = np.array([n, 1, -1, 0], dtype=np.int32)
    flags = np.array([ord("N"), ord("V")], dtype=np.uint8)
    query = np.zeros(1)
    head = (np.zeros((n, n)), np.empty(n), np.empty(n), np.empty((n, n)), np.empty((1, 1)))
    _dgeev_call(head + (query, ints, flags))        # lwork = -1: the optimal size in query
    ints[2] = max(int(query[0]), 4 * n, 1)
    return head + (np.empty(ints[2]), ints, flags)


@numba.njit(cache=True)
def _dgeev_call(work: tuple) -> int:  # pragma: no cover - compiled
    """dgeev on the work arrays as they stand; LAPACK's info."""
    a, wr, wi, vr, vl, ws, ints, flags = work
    _dgeev(_address(flags[0:1]), _address(flags[1:2]), _address(ints[0:1]), _address(a),
           _address(ints[0:1]), _address(wr), _address(wi), _address(vl), _address(ints[1:2]),
           _address(vr), _address(ints[0:1]), _address(ws), _address(ints[2:3]),
           _address(ints[3:4]))
    return ints[3]


@numba.njit(cache=True)
def _dgeev_right(A: np.ndarray, work: tuple) -> int:  # pragma: no cover - compiled
    """dgeev with right eigenvectors of A (n, n) into the work arrays; LAPACK's info."""
    _to_column_major(A, work[0])
    return _dgeev_call(work)


@numba.njit(cache=True)
def eigenpairs(A: np.ndarray, vals: np.ndarray, vecs: np.ndarray,
               work: tuple) -> int:  # pragma: no cover - compiled
    """Eigenvalues and unit right eigenvectors of a real matrix, as ``numpy.linalg.eig``.

    Parameters
    ----------
    A : ndarray (n, n) float64
        The matrix (finite; any unit, here the Jacobian [1/s]).
    vals : ndarray (n,) complex128
        Out: the eigenvalues, in dgeev's order (a conjugate pair adjacent, Im > 0 first).
    vecs : ndarray (n, n) complex128
        Out: ``vecs[i]`` is the unit eigenvector of ``vals[i]`` (a row, i.e. the transpose
        of NumPy's column layout).
    work : tuple
        From :func:`eig_work`.

    Returns
    -------
    int
        LAPACK's info: 0 on success, > 0 if the QR algorithm did not converge.
    """
    info = _dgeev_right(A, work)
    if info != 0:
        return info
    wr, wi, vr = work[1], work[2], work[3]
    n = A.shape[0]
    j = 0
    while j < n:
        if wi[j] == 0.0 or j == n - 1:
            vals[j] = complex(wr[j], wi[j])
            for k in range(n):
                vecs[j, k] = vr[j, k]
            j += 1
            continue
        vals[j] = complex(wr[j], wi[j])
        vals[j + 1] = complex(wr[j + 1], wi[j + 1])
        for k in range(n):
            vecs[j, k] = complex(vr[j, k], vr[j + 1, k])
            vecs[j + 1, k] = complex(vr[j, k], -vr[j + 1, k])
        j += 2
    return 0


@numba.njit(cache=True)
def eigvals_work(n: int) -> tuple:  # pragma: no cover - compiled
    """Work arrays of :func:`eigenvalues` for n x n matrices (those of :func:`eig_work`, the
    job flags ('N', 'N'): no eigenvectors, as ``numpy.linalg.eigvals``)."""
    ints = np.array([n, 1, -1, 0], dtype=np.int32)
    flags = np.array([ord("N"), ord("N")], dtype=np.uint8)
    query = np.zeros(1)
    head = (np.zeros((n, n)), np.empty(n), np.empty(n), np.empty((1, 1)), np.empty((1, 1)))
    _dgeev_call(head + (query, ints, flags))
    ints[2] = max(int(query[0]), 3 * n, 1)
    return head + (np.empty(ints[2]), ints, flags)


@numba.njit(cache=True)
def eigenvalues(A: np.ndarray, vals: np.ndarray, work: tuple) -> int:  # pragma: no cover
    """Eigenvalues of a real matrix A (n, n, finite) into vals (n,) complex128, as
    ``numpy.linalg.eigvals`` (dgeev without eigenvectors, in dgeev's order); work from
    :func:`eigvals_work`. Returns LAPACK's info (0 on success)."""
    _to_column_major(A, work[0])
    info = _dgeev_call(work)
    if info == 0:
        wr, wi = work[1], work[2]
        for j in range(A.shape[0]):
            vals[j] = complex(wr[j], wi[j])
    return info


@numba.njit(cache=True)
def solve_work(n: int) -> tuple:  # pragma: no cover - compiled
    """Work arrays of :func:`solve` for n x n systems: the matrix copy in column-major order,
    the pivots and the integer arguments (n, 1, info)."""
    return (np.zeros((n, n)), np.zeros(n, dtype=np.int32),
            np.array([n, 1, 0], dtype=np.int32))


@numba.njit(cache=True)
def solve(A: np.ndarray, b: np.ndarray, work: tuple) -> int:  # pragma: no cover - compiled
    """Solve A x = b in place of b, as ``numpy.linalg.solve`` (dgesv).

    Parameters
    ----------
    A : ndarray (n, n) float64
        The matrix (left unchanged).
    b : ndarray (n,) float64
        In: the right-hand side; out: the solution (where info is 0).
    work : tuple
        From :func:`solve_work`.

    Returns
    -------
    int
        LAPACK's info: 0 on success, > 0 if A is exactly singular (a zero pivot).
    """
    a, ipiv, ints = work
    _to_column_major(A, a)
    _dgesv(_address(ints[0:1]), _address(ints[1:2]), _address(a), _address(ints[0:1]),
           _address(ipiv), _address(b), _address(ints[0:1]), _address(ints[2:3]))
    return ints[2]
