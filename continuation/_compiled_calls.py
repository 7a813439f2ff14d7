"""A user's Python callable compiled with numba and evaluated over many states in one call.

:class:`~continuation.problem.FunctionProblem` with ``jit=True`` calls its callables
through :func:`compiled_over_states`: the callable ``fn(x, p)`` (one state) is compiled with
``numba.njit`` and called for every state inside one compiled loop, so the engine's one call
per evaluation costs what the arithmetic costs, not one Python call per collocation point. A
callable written for all states at once (``vectorized``) is compiled and called once.
:func:`compiled_f_fx_fp` evaluates the right-hand side, its state Jacobian and its
derivative along one parameter in one such loop (one call per Jacobian evaluation where
three would be made).

A one-state callable that returns ``np.array`` of a nested list display (``np.array([[0.0,
-1.0], [x, a]])``) is compiled first in a form with tuple displays in place of the lists
(:func:`_tuple_form`): the same values (``np.array`` of nested tuples of scalars is the array
of the nested lists), without the heap-allocated lists numba builds for every state (about
three times faster for a 3 x 3 Jacobian). Where that form does not compile (mixed element
types, ...), or the source is not available, the callable as written is compiled.

Compiling costs about a second per callable, once per process and callable; it pays for
itself on branches of a few hundred points and more (``benchmarks/bench_small.py``).
"""

from __future__ import annotations

import ast
import functools
import inspect
import textwrap
from collections.abc import Callable

import numpy as np

__all__ = ["compiled_over_states", "compiled_f_fx_fp", "compiled_equilibrium", "CompileError"]


class CompileError(Exception):
    """numba could not compile a callable (its first message line in ``str``)."""


class _ListsToTuples(ast.NodeTransformer):
    """``np.array([...])`` / ``numpy.array([...])`` of (nested) list displays -> of tuples."""

    changed = False

    @staticmethod
    def _as_tuple(node: ast.AST) -> ast.AST:
        if isinstance(node, ast.List):
            return ast.Tuple(elts=[_ListsToTuples._as_tuple(e) for e in node.elts],
                             ctx=ast.Load())
        return node

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        fn = node.func
        if (isinstance(fn, ast.Attribute) and fn.attr == "array"
                and isinstance(fn.value, ast.Name) and fn.value.id in ("np", "numpy")
                and node.args and isinstance(node.args[0], ast.List)
                and not any(isinstance(e, ast.Starred) for e in ast.walk(node.args[0]))):
            node.args[0] = self._as_tuple(node.args[0])
            self.changed = True
        return node


def _source_tree(fn: Callable) -> ast.Module | None:
    """The parsed source of ``fn``: one plain ``def`` (no closure, no decorator, not a
    lambda) of the same name; None otherwise or where the source is not available."""
    code = getattr(fn, "__code__", None)
    if code is None or code.co_freevars or fn.__name__ == "<lambda>":
        return None
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    except (OSError, TypeError, SyntaxError, IndentationError):
        return None
    if len(tree.body) != 1 or not isinstance(tree.body[0], ast.FunctionDef) or (
            tree.body[0].decorator_list or tree.body[0].name != fn.__name__):
        return None
    return tree


@functools.lru_cache(maxsize=256)
def _tuple_form(fn: Callable) -> Callable | None:
    """``fn`` rebuilt from its source with :class:`_ListsToTuples` applied, in its own
    globals; None where nothing changes or it cannot be rebuilt (no source, a closure,
    decorators, a lambda)."""
    tree = _source_tree(fn)
    if tree is None:
        return None
    tr = _ListsToTuples()
    tree = ast.fix_missing_locations(tr.visit(tree))
    return _rebuilt(fn, tree) if tr.changed else None


def _rebuilt(fn: Callable, tree: ast.Module) -> Callable | None:
    """The function ``fn`` defined again by ``tree`` (its transformed source) in ``fn``'s
    globals, with its defaults; None where that fails (the callable is kept as written)."""
    space: dict = {}
    try:
        exec(compile(tree, fn.__code__.co_filename, "exec"), fn.__globals__, space)  # noqa: S102
    except Exception:                    # noqa: BLE001 - keep the callable as written
        return None
    new = space.get(fn.__name__)
    if not callable(new):
        return None
    new.__defaults__ = fn.__defaults__
    new.__kwdefaults__ = fn.__kwdefaults__
    return new


class _ReturnsToTuples(ast.NodeTransformer):
    """``return np.array(<nested list or tuple display>)`` -> ``return <nested tuple display>``
    with every leaf as ``float(leaf)``; ``ok`` False where some ``return`` has another form
    (or there is a nested function, whose returns are not the callable's)."""

    def __init__(self) -> None:
        self.ok = True
        self.count = 0

    @staticmethod
    def _leaves(node: ast.AST) -> ast.AST:
        if isinstance(node, (ast.List, ast.Tuple)):
            return ast.Tuple(elts=[_ReturnsToTuples._leaves(e) for e in node.elts],
                             ctx=ast.Load())
        return ast.Call(func=ast.Name(id="float", ctx=ast.Load()), args=[node], keywords=[])

    def visit_FunctionDef(self, node: ast.FunctionDef) -> ast.AST:
        if self.count or any(isinstance(e, (ast.FunctionDef, ast.Lambda, ast.AsyncFunctionDef))
                             for e in ast.walk(node) if e is not node):
            self.ok = False
            return node
        self.count += 1
        self.generic_visit(node)
        return node

    def visit_Return(self, node: ast.Return) -> ast.AST:
        v = node.value
        if (isinstance(v, ast.Call) and isinstance(v.func, ast.Attribute)
                and v.func.attr == "array" and isinstance(v.func.value, ast.Name)
                and v.func.value.id in ("np", "numpy") and len(v.args) == 1
                and not v.keywords and isinstance(v.args[0], (ast.List, ast.Tuple))
                and not any(isinstance(e, ast.Starred) for e in ast.walk(v.args[0]))):
            node.value = self._leaves(v.args[0])
        else:
            self.ok = False
        return node


@functools.lru_cache(maxsize=256)
def tuple_return_form(fn: Callable) -> Callable | None:
    """``fn`` rebuilt from its source with every ``return np.array([...])`` of a (nested)
    display returning the nested tuple of its entries as floats instead - the same numbers
    (``np.array`` of a display of real scalars is the float64 array of them), without an
    array allocated per call: compiled, a tuple of floats lives on the stack. For the
    compiled collocation kernels (:mod:`._jit_collocation`), which copy the entries out. None
    where a ``return`` has another form or the source cannot be rebuilt
    (:func:`_source_tree`)."""
    tree = _source_tree(fn)
    if tree is None:
        return None
    tr = _ReturnsToTuples()
    tree = ast.fix_missing_locations(tr.visit(tree))
    return _rebuilt(fn, tree) if tr.ok else None


_STACK = "_engine_stack_rows_"


class _ListsToStack(ast.NodeTransformer):
    """``np.array([...])`` of a list display (no other arguments) -> ``_STACK([...])``."""

    changed = False

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        fn = node.func
        if (isinstance(fn, ast.Attribute) and fn.attr == "array"
                and isinstance(fn.value, ast.Name) and fn.value.id in ("np", "numpy")
                and len(node.args) == 1 and not node.keywords
                and isinstance(node.args[0], ast.List)
                and not any(isinstance(e, ast.Starred) for e in ast.walk(node.args[0]))):
            self.changed = True
            return ast.Call(func=ast.Name(id=_STACK, ctx=ast.Load()), args=node.args,
                            keywords=[])
        return node


def _stack_rows(rows: list) -> np.ndarray:
    """``np.array(rows)`` for a regular nested list whose entries are scalars or arrays of
    one broadcast shape S: the entries broadcast to S, shape (*nesting, *S)."""
    flat: list = []

    def walk(x, depth: int) -> tuple[int, ...]:
        if isinstance(x, list):
            shapes = {walk(e, depth + 1) for e in x}
            if len(shapes) > 1:
                raise ValueError("irregular nesting")
            return (len(x),) + (shapes.pop() if shapes else ())
        flat.append(x)
        return ()
    nest = walk(rows, 0)
    parts = np.broadcast_arrays(*[np.asarray(v) for v in flat])
    out = np.array(parts)
    return out.reshape(nest + out.shape[1:])


@functools.lru_cache(maxsize=256)
def broadcast_form(fn: Callable) -> Callable | None:
    """``fn`` rebuilt from its source with every ``np.array`` of a list display made by
    :func:`_stack_rows` (the scalar entries broadcast against the array ones), so that a
    one-state callable such as ``def jac(s, p): return np.array([[0.0, -1.0], [s[1], p[0]]])``
    can be called with the states as columns (:meth:`.problem.FunctionProblem._call_columns`,
    which uses it only after it gave the values of the calls state by state). None where
    nothing changes or the source cannot be rebuilt (:func:`_source_tree`)."""
    tree = _source_tree(fn)
    if tree is None:
        return None
    code = fn.__code__
    tr = _ListsToStack()
    fdef = tr.visit(tree.body[0])
    if not tr.changed:
        return None
    # the helper as a closure variable of the rebuilt function: nothing is added to the
    # globals it shares with fn
    maker = ast.FunctionDef(
        name="_engine_make_", args=ast.arguments(
            posonlyargs=[], args=[ast.arg(arg=_STACK)], vararg=None, kwonlyargs=[],
            kw_defaults=[], kwarg=None, defaults=[]),
        body=[fdef, ast.Return(value=ast.Name(id=fn.__name__, ctx=ast.Load()))],
        decorator_list=[], returns=None, type_params=[])
    mod = ast.fix_missing_locations(ast.Module(body=[maker], type_ignores=[]))
    space: dict = {}
    try:
        exec(compile(mod, code.co_filename, "exec"), fn.__globals__, space)  # noqa: S102
        new = space["_engine_make_"](_stack_rows)
    except Exception:                    # noqa: BLE001 - keep the callable as written
        return None
    new.__defaults__ = fn.__defaults__
    new.__kwdefaults__ = fn.__kwdefaults__
    return new


@functools.lru_cache(maxsize=256)
def _njit(form: Callable) -> Callable:
    """``numba.njit(form)``, one dispatcher per form: the kernels that call a callable share
    its compiled code (compiled once per argument types, not once per kernel)."""
    import numba
    return numba.njit(form)


@functools.lru_cache(maxsize=256)
def _njit_inline(form: Callable) -> Callable:
    """``numba.njit(form, inline='always')``: ``form`` inlined into every kernel that calls
    it (in numba's IR, before LLVM sees it), so that the state it is handed as a row of an
    array is no view made and reference-counted per call, and its returned tuple is no
    value passed back (the same operations in the same order: the same numbers; each kernel
    compiles its own copy)."""
    import numba
    return numba.njit(inline="always")(form)


def _forms(fn: Callable) -> list[Callable]:
    """The one-state forms of ``fn`` to compile, in order of preference."""
    t = _tuple_form(fn)
    return [fn] if t is None else [t, fn]


class _FirstCompiling:
    """Kernels built from the forms of the callables, the first that compiles kept."""

    def __init__(self, builds: list[Callable]) -> None:
        self._builds = builds
        self._kernel = None

    def __call__(self, *args):
        if self._kernel is not None:
            return self._kernel(*args)
        from numba.core.errors import NumbaError
        first = None
        for build in self._builds:
            k = build()
            try:
                out = k(*args)
            except NumbaError as exc:
                if first is None:
                    first = exc
                continue
            self._kernel = k
            return out
        msg = next((ln.strip() for ln in str(first).splitlines() if ln.strip()), repr(first))
        raise CompileError(msg) from None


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
        built again from the same callables does not compile them again). Nothing is
        compiled until its first call; numba's typing errors then raise
        :class:`CompileError`.
    """
    import numba

    if vectorized:
        jfn = numba.njit(fn)

        def run_vectorized(X: np.ndarray, p: np.ndarray) -> np.ndarray:
            return np.asarray(_typed(jfn, X, p), dtype=float)
        return run_vectorized

    def build(form: Callable) -> Callable:
        def make():
            jfn = _njit(form)

            @numba.njit
            def each(X, p, out):                            # pragma: no cover - compiled
                for i in range(X.shape[0]):
                    out[i] = jfn(X[i], p)
            return each
        return make
    kernel = _FirstCompiling([build(g) for g in _forms(fn)])

    def run_each(X: np.ndarray, p: np.ndarray) -> np.ndarray:
        out = np.empty((X.shape[0],) + shape)
        kernel(X, p, out)
        return out
    return run_each


@functools.lru_cache(maxsize=128)
def compiled_f_fx_fp(f: Callable, jac: Callable, jac_p: Callable, n: int, n_par: int
                     ) -> Callable[[np.ndarray, np.ndarray, int], tuple]:
    """``X (N, n), p, i -> (f (N, n), f_x (N, n, n), df/dp_i (N, n))``: the three one-state
    callables compiled in one loop over the states (the forms of
    :func:`compiled_over_states`, so the values are those of its three evaluations).

    Raises :class:`CompileError` at the first call where numba cannot compile them."""
    import numba

    def build(ff: Callable, fj: Callable, fq: Callable) -> Callable:
        def make():
            jf, jj, jq = _njit(ff), _njit(fj), _njit(fq)

            @numba.njit
            def fused(X, p, i, F, J, Fa):                   # pragma: no cover - compiled
                for k in range(X.shape[0]):
                    x = X[k]
                    F[k] = jf(x, p)
                    J[k] = jj(x, p)
                    Fa[k] = jq(x, p)[:, i]
            return fused
        return make
    kernel = _FirstCompiling([build(a, b, c) for a in _forms(f) for b in _forms(jac)
                              for c in _forms(jac_p)])

    def run(X: np.ndarray, p: np.ndarray, i: int) -> tuple:
        N = X.shape[0]
        F, J, Fa = np.empty((N, n)), np.empty((N, n, n)), np.empty((N, n))
        kernel(X, p, i, F, J, Fa)
        return F, J, Fa
    return run


@functools.lru_cache(maxsize=128)
def compiled_equilibrium(f: Callable, jac: Callable, jac_p: Callable, n: int, n_par: int
                         ) -> Callable:
    """``kernel(y, p, i, F, DF)``: at y = (x, a) and q = p with q[i] = a, F (n,) = f(x, q)
    and DF (n, n + 1) = [f_x | df/dp_i] (the forms of :func:`compiled_over_states`, so the
    values of :func:`compiled_f_fx_fp` at the one state x) in one compiled call.

    Raises :class:`CompileError` at the first call where numba cannot compile them."""
    import numba

    def build(ff: Callable, fj: Callable, fq: Callable) -> Callable:
        def make():
            jf, jj, jq = _njit(ff), _njit(fj), _njit(fq)

            @numba.njit
            def at(y, p, i, F, DF):                         # pragma: no cover - compiled
                q = p.copy()
                q[i] = y[n]
                x = y[:n].copy()
                F[:] = jf(x, q)
                DF[:, :n] = jj(x, q)
                DF[:, n] = jq(x, q)[:, i]
            return at
        return make
    return _FirstCompiling([build(a, b, c) for a in _forms(f) for b in _forms(jac)
                            for c in _forms(jac_p)])


def _typed(dispatcher, *args):
    """A compiled call; numba's typing errors (raised at the first call) as CompileError."""
    from numba.core.errors import NumbaError
    try:
        return dispatcher(*args)
    except NumbaError as exc:
        first = next((ln.strip() for ln in str(exc).splitlines() if ln.strip()), repr(exc))
        raise CompileError(first) from None
