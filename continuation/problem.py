"""Smooth ODE problems x' = f(x, p) as the continuation engine sees them.

The engine needs, at many states at once, the right-hand side, its state Jacobian and its
derivative with respect to one named parameter. :class:`ODEProblem` is that interface;
:class:`FunctionProblem` wraps plain Python callables (any smooth ODE, e.g. the Hopf normal
form of the tests). A model's own problem class lives with the model: the engine knows
nothing of what the states mean, their units or the units of time.

Optional hooks
--------------
A problem may override these to label what the engine computes; the defaults say nothing:

* :meth:`ODEProblem.observables` - named quantities along an orbit (default: the states);
  cycle branches record their maxima and amplitudes.
* :meth:`ODEProblem.classify_orbit` - a label for a periodic orbit (e.g. the state whose
  oscillation carries the most energy); default ``""``.
* :meth:`ODEProblem.classify_mode` - a label for a critical eigenvector (the dominant DoF of
  a Hopf point); default ``""``.
* :meth:`ODEProblem.mode_family` - a second label of a Hopf point (e.g. the uncoupled mode
  it descends from); default ``""``.
* :meth:`ODEProblem.describe` - how a parameter value is printed in messages.
* :meth:`ODEProblem.units` - units of parameters and observables, for tables and CSV headers.
* :meth:`ODEProblem.spec` - what rebuilds the problem after a saved result is loaded
  (:mod:`.registry`).

A problem may also declare ``kinematic``: pairs (r, s) of components with f_r(x, p) = x_s
identically (a second-order equation written as two first-order ones, q' = q_rate). The
periodic-orbit solver then eliminates those equations first (:mod:`._kinematic`: smaller
interval blocks, the same solutions); it checks the form at every collocation point and uses
the full system where the Jacobian does not have it (e.g. derivatives by differences).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .errors import ParameterError

__all__ = ["ODEProblem", "FunctionProblem", "kinematic_pairs", "parameter_pair"]


def parameter_pair(params, where: str) -> tuple[str, str]:
    """The two parameters of a curve, ``(a, b)``: two different names.

    Raises
    ------
    ParameterError
        Naming ``where`` and what was given, for anything else.
    """
    if (isinstance(params, (tuple, list)) and len(params) == 2
            and all(isinstance(q, str) for q in params)):
        if params[0] == params[1]:
            raise ParameterError(f"{where}: the two parameters of a curve must differ, got "
                                 f"({params[0]!r}, {params[1]!r})")
        return (params[0], params[1])
    raise ParameterError(f"{where}: expected the two parameters of a curve as a pair of "
                         f"names, e.g. ('a', 'b'), got {params!r}")


def kinematic_pairs(pairs, n: int) -> tuple[tuple[int, int], ...]:
    """A declaration of kinematic equations (``ODEProblem.kinematic``) as a tuple of int
    pairs (r, s), f_r = x_s, checked against the state dimension n.

    Raises
    ------
    ValueError
        Naming the pairs and the rules: r and s different states in 0..n-1, every r once,
        no s itself kinematic.
    """
    try:
        out = tuple((int(r), int(s)) for r, s in pairs)
    except (TypeError, ValueError):
        raise ValueError(f"kinematic must be pairs (r, s) of state indices, got "
                         f"{pairs!r}") from None
    rs = [r for r, _ in out]
    if len(set(rs)) != len(rs) or any(not (0 <= r < n and 0 <= s < n) or s in rs or r == s
                                      for r, s in out):
        raise ValueError(f"kinematic pairs {out}: each (r, s) must name two different states "
                         f"in 0..{n - 1} (f_r = x_s), every r once, no s itself kinematic")
    return out


class ODEProblem:
    """Interface of a parameter-dependent autonomous ODE x' = f(x, p).

    Subclasses set ``n`` (state dimension), ``param_names`` and ``p0`` (default parameter
    vector) and implement :meth:`f`; :meth:`fx` and :meth:`fp` default to central differences.
    All methods take states of shape (N, n) and one parameter vector p.
    """

    n: int
    param_names: tuple[str, ...]
    p0: np.ndarray
    #: pairs (r, s) with f_r = x_s exactly (see the module docstring); none by default
    kinematic: tuple[tuple[int, int], ...] = ()
    #: the unit of the independent variable t, for messages and labels (e.g. ``"s"``); ``""``
    #: means dimensionless time. Periods are in this unit, frequencies in its inverse.
    time_unit: str = ""

    def index(self, name: str) -> int:
        """Position of a named parameter in the parameter vector."""
        try:
            return self.param_names.index(name)
        except ValueError:
            raise ParameterError(f"unknown continuation parameter {name!r}; choose one of "
                                 f"{list(self.param_names)}") from None

    def f(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        """Right-hand side at states X (N, n)."""
        raise NotImplementedError

    def fx(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        """State Jacobians (N, n, n) (default: central differences)."""
        X = np.atleast_2d(X)
        N, n = X.shape
        J = np.empty((N, n, n))
        for j in range(n):
            h = 1e-6 * np.maximum(1.0, np.abs(X[:, j]))
            Xp, Xm = X.copy(), X.copy()
            Xp[:, j] += h
            Xm[:, j] -= h
            fp_, fm_ = self.f(Xp, p), self.f(Xm, p)
            with self._difference_errstate():
                J[:, :, j] = (fp_ - fm_) / (2 * h)[:, None]
        return J

    def _difference_errstate(self):
        """The floating-point state for the central differences of the default
        derivatives: where the problem collects the warnings of its own functions
        (:meth:`FunctionProblem.take_warnings`), a difference of their non-finite values is
        counted with them, not printed."""
        note = getattr(self, "_note", None)
        if note is None:
            return np.errstate()
        return np.errstate(over="call", divide="call", invalid="call", call=note)

    def f_fx(self, X: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Right-hand side and state Jacobians together."""
        return self.f(X, p), self.fx(X, p)

    def f_fx_fp(self, X: np.ndarray, p: np.ndarray, i: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Right-hand side, state Jacobians and the derivative along parameter i together."""
        f, J = self.f_fx(X, p)
        return f, J, self.fp(X, p, i)

    def f_fx_fp2(self, X: np.ndarray, p: np.ndarray, i: int, j: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`f_fx_fp` and the derivative along a second parameter j (the curves of two
        parameters need both): f (N, n), f_x (N, n, n), df/dp_i and df/dp_j (N, n each), in
        the units of f per unit of the parameter; by default :meth:`f_fx_fp` and
        :meth:`fp`."""
        f, J, fi = self.f_fx_fp(X, p, i)
        return f, J, fi, self.fp(X, p, j)

    def fp(self, X: np.ndarray, p: np.ndarray, i: int) -> np.ndarray:
        """Derivative of f with respect to parameter i, (N, n) (default: central differences)."""
        h = 1e-6 * max(1.0, abs(float(p[i])))
        pp, pm = np.array(p, float), np.array(p, float)
        pp[i] += h
        pm[i] -= h
        fp_, fm_ = self.f(X, pp), self.f(X, pm)
        with self._difference_errstate():
            return (fp_ - fm_) / (2 * h)

    def check_parameters(self, p: np.ndarray) -> None:
        """Raise :class:`ParameterError` if p is outside the problem's domain."""

    def equilibrium_evaluator(self, p: np.ndarray, i: int
                              ) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None:
        """Optional fast evaluation for equilibrium branches in parameter i (default: None, the
        engine then calls :meth:`f_fx_fp` and :meth:`check_parameters` at every point).

        Returns
        -------
        callable or None
            ``y -> (F (n,), DF (n, n + 1))`` for y = (x, a): F = f(x, q) and DF = [f_x | f_p_i]
            at q = p with q[i] = a, the same numbers as :meth:`f_fx_fp`, in new arrays;
            raising :class:`ParameterError` where q is outside the domain. It may also have a
            ``newton_update`` method: one Newton iteration of the continuation in one call
            (the signature of :attr:`.palc.PALCProblem.newton_update`, unit weights).
        """
        return None

    def collocation_kernels(self):
        """Compiled kernels of the collocation system that include the problem's own
        evaluations (:class:`._jit_collocation.CollocationKernels`), or None (the default:
        the discretisation calls :meth:`f_fx_fp` and :meth:`f` between its compiled
        passes)."""
        return None

    def hopf_jacobians(self, x: np.ndarray, q: np.ndarray, i: int, hx: float, ha: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The derivatives one Newton iteration on the Hopf system needs, at the state x (n,)
        and parameters q, for the Hopf point in parameter i.

        Parameters
        ----------
        x : ndarray (n,)
            The state.
        q : ndarray
            The parameters (q[i] the Hopf parameter's iterate).
        i : int
            The index of the Hopf parameter.
        hx, ha : float
            The difference steps in the states and in q[i] (their units).

        Returns
        -------
        tuple
            ``(f, Js, fa, J_plus, J_minus)``: f (n,) at (x, q); Js (2n + 1, n, n) the state
            Jacobians at x, at x + hx e_k and at x - hx e_k (k = 0..n-1, in that order); fa (n,)
            = df/dq_i at (x, q); J_plus and J_minus (n, n) the state Jacobians at x with q_i
            + ha and q_i - ha. Default: three calls of :meth:`f_fx_fp` / :meth:`fx`; a
            problem may give the same numbers in one (raising :class:`ParameterError` for q
            or q_i +- ha outside the domain, as those calls do).
        """
        eye = np.eye(x.size)
        Fs, Js, fas = self.f_fx_fp(np.concatenate([x[None, :], x + hx * eye, x - hx * eye]),
                                   q, i)
        qp, qm = q.copy(), q.copy()
        qp[i] += ha
        qm[i] -= ha
        return (Fs[0], Js, fas[0], self.fx(x[None, :], qp)[0], self.fx(x[None, :], qm)[0])

    def observables(self, X: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
        """Named quantities along an orbit or at an equilibrium (default: the states)."""
        return {f"x{i}": X[:, i] for i in range(X.shape[1])}

    def observables_many(self, X: np.ndarray, P: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`observables` of M orbits at once: X (M, N, n), parameter vectors P (M, np);
        each entry (M, N) (default: one call per orbit; for the default observables, the
        states, their columns copied at once)."""
        if type(self).observables is ODEProblem.observables and X.ndim == 3 and X.shape[0]:
            return {f"x{i}": np.array(X[:, :, i]) for i in range(X.shape[2])}
        per = [self.observables(X[i], P[i]) for i in range(X.shape[0])]
        return {k: np.array([d[k] for d in per]) for k in (per[0] if per else {})}

    # ------------------------------------------------------------------ optional hooks
    def classify_orbit(self, X: np.ndarray, p: np.ndarray) -> str:
        """A label for the periodic orbit sampled uniformly in time at X (N, n) (default:
        none)."""
        return ""

    def classify_orbits(self, X: np.ndarray, P: np.ndarray) -> list[str]:
        """:meth:`classify_orbit` of M orbits at once: X (M, N, n), P (M, np) (default: one
        call per orbit)."""
        return [self.classify_orbit(X[i], P[i]) for i in range(X.shape[0])]

    def classify_mode(self, eigenvalue: complex, eigenvector: np.ndarray, x: np.ndarray,
                      p: np.ndarray) -> str:
        """A label for a critical mode (eigenvalue, eigenvector) at the equilibrium x (default:
        none)."""
        return ""

    def mode_family(self, eigenvalue: complex, x: np.ndarray, p: np.ndarray) -> str:
        """A second label for a critical mode, e.g. the branch of eigenvalues it belongs to
        (default: none)."""
        return ""

    def describe(self, name: str, value: float) -> str:
        """A parameter value as messages print it (default ``'name = value'``)."""
        return f"{name} = {value:.6g}"

    def units(self) -> dict[str, str]:
        """The unit of each parameter and observable by name, for tables and CSV headers
        (``'psi_max [deg]'``); the period's unit is :attr:`time_unit`. Default: none."""
        return {}

    def spec(self) -> dict | None:
        """What rebuilds this problem after a result of it is loaded (see :mod:`.registry`):
        ``{"kind": str, "module": str, "args": dict}`` with JSON-ready ``args`` that the
        function registered for ``kind`` accepts; ``None`` (the default) if it cannot be
        rebuilt from data (a loaded result then needs ``with_problem``)."""
        return None


class FunctionProblem(ODEProblem):
    """An ODE given by Python callables.

    Parameters
    ----------
    f : callable
        ``f(x, p) -> (n,)`` for one state, or ``f(X, p) -> (N, n)`` if ``vectorized``; real
        values (checked: a clear :class:`ParameterError` for another shape, a scalar, None
        or complex values).
    n : int
        State dimension (>= 1).
    param_names : sequence of str
        Names of the entries of p (distinct, at least one).
    p0 : array_like
        Default parameter values, one per name, finite.
    jac : callable, optional
        ``jac(x, p) -> (n, n)`` (or (N, n, n) if vectorized); central differences otherwise.
    vectorized : bool
        Whether the callables accept (N, n) arrays.
    kinematic : sequence of (int, int), optional
        Pairs (r, s) with f_r(x, p) = x_s (see the module docstring).
    jac_p : callable, optional
        ``jac_p(x, p) -> (n, len(p))`` (or (N, n, len(p)) if vectorized): the derivatives of f
        along every parameter (column i along p[i]); central differences otherwise.
    jit : bool
        Compile the callables with numba (:mod:`._compiled_calls`) and evaluate them over all
        the states of an evaluation in one compiled call: for callables numba can compile
        (numpy arithmetic, ``np.array`` of nested lists, ``np.exp``...). The first call of each
        is checked against the Python callable on the same states (to 1e-13 relative); a
        callable numba cannot compile, or whose compiled values differ, raises
        :class:`ParameterError` naming it. About a second of compilation per callable, once
        per process, and some more for the kernels of periodic orbits that include them
        (:meth:`collocation_kernels`); compiled callables raise no floating-point warnings to
        count.

    Notes
    -----
    Floating-point warnings numpy raises inside the callables (overflow in exp, ...) are not
    printed: they are counted (:meth:`take_warnings`), and :func:`~continuation.continuation`
    appends them to its result's message.
    """

    def __init__(self, f: Callable, n: int, param_names: Sequence[str], p0: Sequence[float],
                 jac: Callable | None = None, vectorized: bool = False,
                 kinematic: Sequence[tuple[int, int]] = (),
                 jac_p: Callable | None = None, jit: bool = False) -> None:
        for name, fn in (("f", f), ("jac", jac), ("jac_p", jac_p)):
            if fn is not None and not callable(fn):
                raise ParameterError(f"{name} must be callable, got {type(fn).__name__}")
        if f is None:
            raise ParameterError("f must be callable, got None")
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ParameterError(f"n = {n!r}: the state dimension must be an integer >= 1")
        if isinstance(param_names, str):
            raise ParameterError(f"param_names = {param_names!r}: give a sequence of names, "
                                 "e.g. ('mu',)")
        names = tuple(param_names)
        if not names or not all(isinstance(k, str) and k for k in names):
            raise ParameterError(f"param_names = {param_names!r}: give at least one name, "
                                 "each a non-empty string")
        if len(set(names)) != len(names):
            raise ParameterError(f"param_names = {names!r} has a repeated name")
        try:
            p0a = np.asarray(p0, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"p0 = {p0!r} is not an array of numbers") from None
        if p0a.shape != (len(names),):
            raise ParameterError(f"p0 has shape {p0a.shape}: it needs one value per name of "
                                 f"param_names ({len(names)}: {names})")
        if not np.all(np.isfinite(p0a)):
            raise ParameterError(f"p0 = {p0a.tolist()} is not finite")
        self._f, self._jac, self._jac_p, self._vec = f, jac, jac_p, bool(vectorized)
        self.n = int(n)
        self.kinematic = kinematic_pairs(kinematic, self.n)
        self.param_names = names
        self.p0 = p0a
        self._warnings: dict[str, int] = {}
        #: per callable: whether it may be called with all states as columns (see _call)
        self._broadcast: dict[str, bool] = {}
        #: per callable: the forms of it tried with the states as columns (see _call_columns)
        self._columns_forms: dict[str, list[Callable]] = {}
        self.jit = bool(jit)
        #: per callable: its compiled evaluation over states, and whether it was checked
        self._compiled: dict[str, Callable] = {}
        self._compiled_checked: set[str] = set()
        #: with jit: f, jac and jac_p compiled in one loop (once all three were checked)
        self._fused: Callable | None = None

    # ------------------------------------------------------------------ calls
    def _note(self, kind: str, flag: int) -> None:
        self._warnings[kind] = self._warnings.get(kind, 0) + 1

    def take_warnings(self) -> dict[str, int]:
        """The floating-point warnings raised inside the callables since the last call
        (kind -> count), and forget them."""
        out, self._warnings = self._warnings, {}
        return out

    def _call(self, fn: Callable, what: str, X: np.ndarray, p: np.ndarray,
              shape: tuple[int, ...]) -> np.ndarray:
        """fn over the states X (N, n), checked to give real values of ``shape`` per state.

        A callable written for one state is first tried on all of them at once, given the
        states as columns (an (n, N) array: ``x, y, z = s`` then unpacks rows of N values and
        numpy's elementwise arithmetic does the rest). That form is used only after it gave,
        on states that are not all equal, the values of the calls state by state (to 1e-13
        relative); where it raises or returns another shape or other values, the callable is
        called state by state, as before. A callable whose ``np.array`` of a list display
        mixes constants and state entries (``np.array([[0.0, -1.0], [x, a]])``) raises on
        columns as written; it is then tried in a form rebuilt from its source that
        broadcasts those entries (:func:`._compiled_calls.broadcast_form`), under the same
        check. With ``jit`` the compiled evaluation is used
        (:meth:`_call_compiled`)."""
        if self.jit:
            return self._call_compiled(fn, what, X, p, shape)
        if not self._vec and X.shape[0] > 1 and self._broadcast.get(what) is not False:
            R = self._call_columns(fn, what, X, p, shape)
            if R is not None:
                return R
        return self._call_each(fn, what, X, p, shape)

    def _call_compiled(self, fn: Callable, what: str, X: np.ndarray, p: np.ndarray,
                       shape: tuple[int, ...]) -> np.ndarray:
        """fn compiled over the states X; its first call checked against the Python calls."""
        run = self._compiled.get(what)
        if what in self._compiled_checked:           # validated: the compiled call alone
            try:
                return run(np.ascontiguousarray(X, dtype=float),
                           np.ascontiguousarray(p, dtype=float))
            except Exception as exc:     # noqa: BLE001 - shape errors inside compiled code
                raise ParameterError(f"jit=True: the compiled {what} failed on states of "
                                     f"shape {X.shape}: {type(exc).__name__}: {exc}") from None
        from ._compiled_calls import CompileError, compiled_over_states
        if run is None:
            run = self._compiled[what] = compiled_over_states(fn, shape, self._vec)
        Xc = np.ascontiguousarray(X, dtype=float)
        pc = np.ascontiguousarray(p, dtype=float)
        try:
            R = run(Xc, pc)
        except CompileError as exc:
            raise ParameterError(f"jit=True: numba cannot compile {what}: {exc} (give "
                                 "jit=False to call it from Python)") from None
        except Exception as exc:         # noqa: BLE001 - shape errors inside compiled code
            raise ParameterError(f"jit=True: the compiled {what} failed on states of shape "
                                 f"{X.shape}: {type(exc).__name__}: {exc}") from None
        ref = self._call_each(fn, what, X, p, shape)
        scale = float(np.max(np.abs(ref))) if ref.size else 0.0
        if R.shape != ref.shape or R.dtype.kind != "f" or not (
                bool(np.all(np.isfinite(R) == np.isfinite(ref))) and bool(
                np.all(np.abs(np.nan_to_num(R - ref)) <= 1e-13 * max(scale, 1e-300)))):
            raise ParameterError(f"jit=True: the compiled {what} gives other values than the "
                                 "Python callable (give jit=False)")
        self._compiled_checked.add(what)
        return ref

    def _call_columns(self, fn: Callable, what: str, X: np.ndarray, p: np.ndarray,
                      shape: tuple[int, ...]) -> np.ndarray | None:
        """fn of the states as columns (see :meth:`_call`), or None where that form is not
        (yet) known to give the values of the calls state by state."""
        N = X.shape[0]
        forms = self._columns_forms.get(what)
        if forms is None:
            # fn as written, then with its np.array of list displays broadcast (a Jacobian
            # that mixes constants and state entries); the first that works is kept
            from ._compiled_calls import broadcast_form
            g = broadcast_form(fn)
            forms = self._columns_forms[what] = [fn] if g is None else [fn, g]
        A = None
        for k, form in enumerate(forms):
            try:
                with np.errstate(over="call", divide="call", invalid="call",
                                 call=self._note):
                    A = np.asarray(form(X.T, p))
            except Exception:            # noqa: BLE001 - any failure: the next form
                A = None
            if A is not None and A.dtype.kind == "f" and A.shape == shape + (N,):
                if k:
                    self._columns_forms[what] = forms[k:]
                break
            A = None
        if A is None:                    # no form works: call state by state
            self._broadcast[what] = False
            return None
        R = np.ascontiguousarray(np.moveaxis(A, -1, 0))
        if self._broadcast.get(what):
            return R
        if not np.any(np.ptp(X, axis=0) > 0.0):
            return None                  # equal states cannot tell: decide on a later call
        ref = self._call_each(fn, what, X, p, shape)
        scale = float(np.max(np.abs(ref))) if ref.size else 0.0
        same = bool(np.all(np.isfinite(R) == np.isfinite(ref))) and bool(
            np.all(np.abs(np.nan_to_num(R - ref)) <= 1e-13 * max(scale, 1e-300)))
        self._broadcast[what] = same
        return ref

    def _call_each(self, fn: Callable, what: str, X: np.ndarray, p: np.ndarray,
                   shape: tuple[int, ...]) -> np.ndarray:
        """fn state by state (or once, vectorized), with the checks of what it returns."""
        with np.errstate(over="call", divide="call", invalid="call", call=self._note):
            if self._vec:
                vals = [fn(X, p)]
            else:
                vals = [fn(x, p) for x in X]
        if not self._vec:
            # the usual case at once: real arrays of the right shape
            try:
                R = np.array(vals)
            except (ValueError, TypeError):
                R = None
            if R is not None and R.dtype.kind == "f" and R.shape == (X.shape[0],) + shape:
                return R
        out = []
        for v in vals:
            if v is None:
                raise ParameterError(f"{what}(x, p) returned None: it must return an array "
                                     f"of shape {shape}")
            a = np.asarray(v)
            if a.dtype.kind == "c":
                raise ParameterError(f"{what}(x, p) returned complex values: the ODE must be "
                                     "real")
            if a.dtype.kind not in "fiub":
                raise ParameterError(f"{what}(x, p) returned {a.dtype} values, not numbers")
            out.append(a.astype(float, copy=False))
        R = out[0] if self._vec else np.array(out) if all(
            a.shape == shape for a in out) else None
        want = (X.shape[0],) + shape
        if R is None or R.shape != want:
            got = out[0].shape if self._vec else next(a.shape for a in out if a.shape != shape)
            raise ParameterError(f"{what}(x, p) returned shape {got}: expected "
                                 f"{want if self._vec else shape}"
                                 f"{' (vectorized)' if self._vec else ''}")
        return R

    def f(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        return self._call(self._f, "f", np.atleast_2d(X), p, (self.n,))

    def equilibrium_evaluator(self, p: np.ndarray, i: int
                              ) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None:
        """With ``jit`` and one-state callables ``f``, ``jac`` and ``jac_p``: ``y -> (F,
        DF)`` (see :meth:`ODEProblem.equilibrium_evaluator`) in one compiled call
        (:func:`._compiled_calls.compiled_equilibrium`; its calls before all three callables
        were checked against their Python values go through :meth:`f_fx_fp`, which checks
        them). Otherwise None (the generic path)."""
        if not (self.jit and not self._vec and self._jac is not None
                and self._jac_p is not None):
            return None
        return _JitEquilibrium(self, p, i)

    def f_fx_fp(self, X: np.ndarray, p: np.ndarray, i: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """f, its state Jacobians and df/dp_i at the states X (N, n). With ``jit``, one-state
        callables ``f``, ``jac`` and ``jac_p`` and each of them already checked against its
        Python values (:meth:`_call_compiled`): one compiled loop over the states for the
        three (:func:`._compiled_calls.compiled_f_fx_fp`, the same values)."""
        fused = self._fused
        if fused is None and self.jit and not self._vec and self._jac is not None and (
                self._jac_p is not None) and self._compiled_checked >= {"f", "jac", "jac_p"}:
            from ._compiled_calls import compiled_f_fx_fp
            fused = self._fused = compiled_f_fx_fp(self._f, self._jac, self._jac_p, self.n,
                                                   len(self.param_names))
        if fused is None:
            return super().f_fx_fp(X, p, i)
        return fused(np.ascontiguousarray(np.atleast_2d(X), dtype=float),
                     np.ascontiguousarray(p, dtype=float), int(i))

    def collocation_kernels(self):
        """With ``jit``, one-state callables ``f``, ``jac`` and ``jac_p`` and each of them
        already checked against its Python values: the collocation system's kernels compiled
        with them (:func:`._jit_collocation.compiled_collocation`; the discretisation checks
        their first values against :meth:`f_fx_fp`'s before it uses them). None otherwise."""
        if not (self.jit and not self._vec and self._jac is not None
                and self._jac_p is not None
                and self._compiled_checked >= {"f", "jac", "jac_p"}):
            return None
        from ._jit_collocation import compiled_collocation
        return compiled_collocation(self._f, self._jac, self._jac_p)

    def fx(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        if self._jac is None:
            return super().fx(X, p)
        return self._call(self._jac, "jac", np.atleast_2d(X), p, (self.n, self.n))

    def fp(self, X: np.ndarray, p: np.ndarray, i: int) -> np.ndarray:
        if self._jac_p is None:
            return super().fp(X, p, i)
        return self._call(self._jac_p, "jac_p", np.atleast_2d(X), p,
                          (self.n, len(self.param_names)))[:, :, i]


class _JitEquilibrium:
    """:meth:`FunctionProblem.equilibrium_evaluator`: f and [f_x | f_p_i] at y = (x, p_i)."""

    __slots__ = ("problem", "p", "i", "n", "_kernel")

    def __init__(self, problem: FunctionProblem, p: np.ndarray, i: int) -> None:
        self.problem, self.i, self.n = problem, int(i), problem.n
        self.p = np.array(p, dtype=float)
        self._kernel: Callable | None = None

    def __call__(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = self.n
        k = self._kernel
        if k is None:
            P = self.problem
            if not P._compiled_checked >= {"f", "jac", "jac_p"}:
                q = self.p.copy()
                q[self.i] = y[n]
                F, J, Fp = P.f_fx_fp(y[None, :n], q, self.i)
                return F[0], np.hstack([J[0], Fp[0][:, None]])
            from ._compiled_calls import compiled_equilibrium
            k = self._kernel = compiled_equilibrium(P._f, P._jac, P._jac_p, n,
                                                    len(P.param_names))
        F, DF = np.empty(n), np.empty((n, n + 1))
        try:
            k(np.ascontiguousarray(y, dtype=float), self.p, self.i, F, DF)
        except Exception as exc:         # noqa: BLE001 - errors inside compiled code
            raise ParameterError(f"jit=True: the compiled callables failed at y = "
                                 f"{np.asarray(y).tolist()}: {type(exc).__name__}: "
                                 f"{exc}") from None
        return F, DF
