"""A user's Python callable compiled with numba and evaluated over many states in one call.

:class:`~continuation.problem.FunctionProblem` with ``compile=True`` calls its callables
through :func:`compiled_over_states`: the callable ``fn(x, p)`` (one state) is compiled with
``numba.njit`` and called for every state inside one compiled loop, so the engine's one call
per evaluation costs what the arithmetic costs, not one Python call per collocation point. A
callable written for all states at once (``vectorized``) is compiled and called once.

Compiling costs about a second per callable, once per process and callable; it pays for
itself on branches of a few hundred points and more (``benchmarks/bench_small.py``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

__all__ = ["compiled_over_states", "CompileError"]


class CompileError(Exception):
    """numba could not compile a callable (its first message line in ``str``)."""


@functools.lru_cache(maxsize=128)
def compiled_over_states(fn: Callable, shape: tuple[int, ...], vectorized: bool
                         ) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """``X (N, n), p -> (N, *shape)``: ``fn`` compiled, over all the states of X.

    Parameters
    ----------
    fn : callable
        ``fn(x, p)`` for one state x (n,), or ``fn(X, p) -> (N, *shape)`` if ``vectorized``.
    shape : tuple of int
        Shape of the value for one state.
    vectorized : bool
        Whether ``fn`` takes all the states at once.

    Returns
    -------
    callable
        The compiled evaluation (one per callable, shape and form in a process: a problem
        built again from the same callables does not compile them again). Nothing is compiled until its first call; numba's typing
        errors then raise :class:`CompileError`.
    """
    import numba

    jfn = numba.njit(fn)
    if vectorized:
        def run_vectorized(X: np.ndarray, p: np.ndarray) -> np.ndarray:
            return np.asarray(_typed(jfn, X, p), dtype=float)
        return run_vectorized

    @numba.njit
    def each(X, p, out):                                    # pragma: no cover - compiled
        for i in range(X.shape[0]):
            out[i] = jfn(X[i], p)

    def run_each(X: np.ndarray, p: np.ndarray) -> np.ndarray:
        out = np.empty((X.shape[0],) + shape)
        _typed(each, X, p, out)
        return out
    return run_each


def _typed(dispatcher, *args):
    """A compiled call; numba's typing errors (raised at the first call) as CompileError."""
    from numba.core.errors import NumbaError
    try:
        return dispatcher(*args)
    except NumbaError as exc:
        first = next((ln.strip() for ln in str(exc).splitlines() if ln.strip()), repr(exc))
        raise CompileError(first) from None
