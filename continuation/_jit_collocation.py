"""The collocation system of a ``FunctionProblem(jit=True)`` in compiled calls that include
the user's callables: the residual and Jacobian evaluation (interpolation, f, f_x and df/dp_i
at every collocation point, the blocks in the condensation's order) in one call, the residual
alone in one call, and the whole Newton-chord iteration of palc's corrector - residuals,
right-hand sides, substitutions, updates and the convergence test - in one call.

The kernels are closures over the user's compiled one-state callables (numba cannot cache a
function that calls a callable it was handed), so they are compiled once per process and
callables; everything they call - :func:`._babd.colloc_interp`,
:func:`._babd.collocation_system_arranged`, :func:`._babd.collocation_residual`,
:func:`._babd._fsolve` (the substitutions), :func:`._newton_kernels.chord_rhs` and
``chord_update`` - is the engine's cached code, the arithmetic of the Python path's calls of
the same functions. The iteration is :func:`.palc._newton_chord` step by step: the same
updates, the same tests in the same order, the same iteration count.

The user's callables are compiled in the forms of :mod:`._compiled_calls`, first those that
return nested tuples instead of arrays (:func:`._compiled_calls.tuple_return_form`: no array
allocated per collocation point), each inlined into the kernels first
(:func:`._compiled_calls._njit_inline`: no array view of the state made and reference-
counted per call - Roessler's residual at 160 collocation points in 4 us instead of 10 us,
its Jacobian in 12 us instead of 22 us); the collocation discretisation checks the first
residual and Jacobian of the kernels against those of the problem's checked evaluations
before it uses them (:meth:`.collocation.Discretisation.compiled_kernels`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numba
import numpy as np

from ._compiled_calls import _forms, _njit, _njit_inline, tuple_return_form

__all__ = ["CollocationKernels", "compiled_collocation", "CHORD_FAILED", "CHORD_CONVERGED"]

#: status codes of the compiled chord iteration
CHORD_FAILED, CHORD_CONVERGED = 0, 1


def _forms_with_tuples(fn: Callable) -> list[Callable]:
    t = tuple_return_form(fn)
    return ([] if t is None else [t]) + _forms(fn)


class CollocationKernels:
    """The compiled kernels of one problem's callables (see the module docstring).

    ``jacobian(y, p, ip, Lc, Dc, h, wref, n, F, A)``: F and the arranged blocks A at y;
    ``residual(y, p, ip, Lc, Dc, h, wref, n, F)``: F alone; ``chord(...)``: the iteration.
    The forms of the callables are chosen at the first ``jacobian`` call (the first that
    compiles; :class:`._compiled_calls.CompileError` if none does) and shared by the three.
    ``checked`` is set by the discretisation once the first evaluations agreed with the
    problem's; ``usable`` is False where they did not or a kernel failed to compile.
    """

    def __init__(self, builds: list[Callable]) -> None:
        self._builds = builds
        self._kernels: tuple | None = None
        self.checked = False
        self.usable = True

    def jacobian(self, *args) -> None:
        if self._kernels is not None:
            self._kernels[0](*args)
            return
        from numba.core.errors import NumbaError

        from ._compiled_calls import CompileError
        first = None
        for build in self._builds:
            ks = build()
            try:
                ks[0](*args)
            except NumbaError as exc:
                if first is None:
                    first = exc
                continue
            self._kernels = ks
            return
        self.usable = False
        msg = next((ln.strip() for ln in str(first).splitlines() if ln.strip()), repr(first))
        raise CompileError(msg)

    def residual(self, *args) -> None:
        self._kernels[1](*args)

    def chord(self, *args) -> tuple[int, int, float]:
        return self._kernels[2](*args)


def _build(ff: Callable, fj: Callable, fq: Callable, inline: bool = False):
    """The kernels for one choice of forms (compiled at their first call); ``inline``: the
    callables inlined into them (:func:`._compiled_calls._njit_inline`)."""
    from ._babd import _fsolve, colloc_interp, collocation_residual, collocation_system_arranged
    from ._newton_kernels import chord_rhs, chord_update

    jit = _njit_inline if inline else _njit
    jf, jj, jq = jit(ff), jit(fj), jit(fq)

    @numba.njit
    def _values(y, p, ip, Lc, Dc, h, n, with_jac):       # pragma: no cover - compiled
        N = h.shape[0]
        m = Lc.shape[0]
        nn = N * m + 1
        size = y.shape[0]
        U = y[:nn * n].reshape((nn, n))
        q = p.copy()
        q[ip] = y[size - 1]
        uc, duc = colloc_interp(U, Lc, Dc, N, m, n)
        f = np.empty((N * m, n))
        J = np.empty((N * m, n, n) if with_jac else (1, n, n))
        fa = np.empty((N * m, n) if with_jac else (1, n))
        x = np.empty(n)                     # (one state at a time: no view per point)
        for k in range(N * m):
            for r in range(n):
                x[r] = uc[k, r]
            v = jf(x, q)
            for r in range(n):
                f[k, r] = v[r]
            if with_jac:
                g = jj(x, q)
                for r in range(n):
                    gr = g[r]
                    for c in range(n):
                        J[k, r, c] = gr[c]
                e = jq(x, q)
                for r in range(n):
                    fa[k, r] = e[r][ip]
        return U, uc, duc, f, J, fa

    @numba.njit
    def jacobian(y, p, ip, Lc, Dc, h, wref, n, F, A):     # pragma: no cover - compiled
        U, uc, duc, f, J, fa = _values(y, p, ip, Lc, Dc, h, n, True)
        collocation_system_arranged(Dc, Lc, h, y[y.shape[0] - 2], U, duc, f, J, fa, uc, wref,
                                    F, A)

    @numba.njit
    def residual(y, p, ip, Lc, Dc, h, wref, n, F):        # pragma: no cover - compiled
        U, uc, duc, f, J, fa = _values(y, p, ip, Lc, Dc, h, n, False)
        collocation_residual(h, y[y.shape[0] - 2], U, duc, f, uc, wref, F)

    @numba.njit
    def chord(y, y_pred, y_prev, t, w, ds, F0, have_f0, fac, R, Pz, p, ip, Lc, Dc, h, wref,
              n, tol, max_iter, reach, strict, max_rate, chord_error, sm, sm_d, F_at,
              A_at):  # pragma: no cover - compiled
        """palc._newton_chord from the residual F0 at y_pred (y = a copy of y_pred, updated
        in place; without ``have_f0`` the residual at y_pred is evaluated here first, F0
        unused): (status, iteration count for the step control, last update). With
        ``sm`` the factors are those of another border row a, t their solution for e_N
        (scaled), and sm_d = w t - a: every substitution's x is corrected to x - t (sm_d .
        x) / (w t . t) (Sherman-Morrison), the solution with the border row w t. On
        convergence F_at and A_at are filled with the residual and the arranged blocks at
        the converged y (``jacobian``'s, in the same call)."""
        LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf = fac
        size = y.shape[0]
        if have_f0:
            F = F0.copy()
        else:
            F = np.empty(size - 1)
            residual(y, p, ip, Lc, Dc, h, wref, n, F)
        rhs = np.empty(size)
        B = np.empty((size, 1))
        updates = np.empty(max(max_iter, 1))
        bt = 0.0
        if sm:
            for i in range(size):
                bt += w[i] * t[i] * t[i]
        for it in range(1, max_iter + 1):
            if it > 1:
                residual(y, p, ip, Lc, Dc, h, wref, n, F)
            if not chord_rhs(F, w, t, y, y_prev, ds, rhs):
                return CHORD_FAILED, 0, 0.0
            for i in range(size):
                B[i, 0] = rhs[i]
            X = _fsolve(LU1, piv1, Zs, beta, LU2, piv2, gamma, SN, BmN, LUf, pivf, R, Pz, B)
            if sm:
                c = 0.0
                for i in range(size):
                    c += sm_d[i] * X[i, 0]
                c /= bt
                for i in range(size):
                    X[i, 0] -= c * t[i]
            upd, rel = chord_update(y, X[:, 0], w)
            if not math.isfinite(upd):
                return CHORD_FAILED, 0, 0.0
            if it == 1:
                if upd < tol and rel < 100 * tol:
                    jacobian(y, p, ip, Lc, Dc, h, wref, n, F_at, A_at)
                    return CHORD_CONVERGED, 1, upd
            else:
                rate = upd / updates[it - 2]
                if rate > max_rate:
                    return CHORD_FAILED, 0, 0.0
                left = rate / (1.0 - rate)
                lim = chord_error if strict else 100.0
                if upd < lim * tol and (upd * left < chord_error * tol
                                        and rel * left < 100 * (chord_error * tol)):
                    s = 0.0
                    for i in range(size):
                        z = y[i] - y_pred[i]
                        s += z * w[i] * z
                    far = abs(ds) if math.isnan(reach) else reach
                    if math.sqrt(s) > far:
                        return CHORD_FAILED, 0, 0.0
                    updates[it - 1] = upd
                    jacobian(y, p, ip, Lc, Dc, h, wref, n, F_at, A_at)
                    return CHORD_CONVERGED, min(it, _newton_count(updates, it, tol)), upd
            updates[it - 1] = upd
        return CHORD_FAILED, 0, 0.0

    return jacobian, residual, chord


@numba.njit(cache=True)
def _newton_count(updates: np.ndarray, count: int, tol: float) -> int:  # pragma: no cover
    """:func:`.palc._newton_count` of the first ``count`` updates, compiled."""
    u1 = updates[0]
    if u1 < tol or count < 2:
        return 1
    u = updates[1]
    k = 2
    K = u / (u1 * u1)
    while u >= tol and k < 64:
        u = K * u * u
        k += 1
    return k


@functools.lru_cache(maxsize=64)
def compiled_collocation(f: Callable, jac: Callable, jac_p: Callable) -> CollocationKernels:
    """The kernels of the one-state callables f, jac and jac_p (one set per callables in a
    process; nothing is compiled before the first ``jacobian`` call)."""
    forms = [(a, b, c) for a in _forms_with_tuples(f) for b in _forms_with_tuples(jac)
             for c in _forms_with_tuples(jac_p)]
    # each choice of forms with the callables inlined first (about twice as fast for small
    # systems: no array view per collocation point and call), as separate functions where
    # that does not compile
    return CollocationKernels([functools.partial(_build, *abc, inline)
                               for abc in forms for inline in (True, False)])
