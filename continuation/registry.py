"""Problems that a saved result can be rebound to after loading.

A branch or curve holds its problem as a transient field: the problem's code (compiled kernels,
a multibody model) is not data and is never written to a file. What *is* written is the
problem's **spec** (:meth:`~.problem.ODEProblem.spec`): a small JSON document naming a *kind*
and the arguments that rebuild the same problem. A model package registers each kind it
defines with :func:`register_problem` when it is imported; loading a result whose spec names a
registered kind rebinds it, so that a special point of a loaded branch continues with no extra
step::

    d = CycleBranch.load("branch.npz")           # the model's package imported somewhere
    continuation(d.point("TR", 1), ("a", "b"))   # just works

Nothing is imported because a file says so (a file is data, not an instruction): a kind whose
package has not been imported stays unbound, and :func:`unbound_message` tells the user which
module to import or to call ``with_problem(...)``.

Rebuilt problems are cached by their spec text (one problem object for all branches of a
saved run, as at computation time).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

__all__ = ["register_problem", "registered_kinds", "spec_text", "rebuild_problem",
           "unbound_message"]

_REBUILD: dict[str, Callable[[dict], Any]] = {}
_CACHE: dict[str, Any] = {}
_CACHE_SIZE = 16


def register_problem(kind: str, rebuild: Callable[[dict], Any]) -> None:
    """Declare how problems of ``kind`` are rebuilt from their spec's ``args``.

    Parameters
    ----------
    kind : str
        The name a problem's :meth:`~.problem.ODEProblem.spec` gives as ``"kind"``.
    rebuild : callable
        ``rebuild(args: dict) -> ODEProblem``; may raise ``ValueError`` (or a
        :class:`~.errors.ParameterError`) for arguments it cannot accept.
    """
    if not isinstance(kind, str) or not kind:
        raise ValueError(f"kind must be a non-empty string, got {kind!r}")
    if not callable(rebuild):
        raise ValueError(f"rebuild for {kind!r} must be callable, got {rebuild!r}")
    _REBUILD[kind] = rebuild
    for key in [k for k in _CACHE if _kind_of(k) == kind]:
        del _CACHE[key]


def registered_kinds() -> tuple[str, ...]:
    """The kinds that can be rebuilt now."""
    return tuple(sorted(_REBUILD))


def spec_text(problem: Any) -> str:
    """The problem's spec as canonical JSON text, ``""`` if it has none (or none that JSON can
    hold: a problem of Python callables, e.g.)."""
    spec = getattr(problem, "spec", None)
    if spec is None:
        return ""
    try:
        d = spec()
    except (TypeError, ValueError, AttributeError):
        return ""
    if not isinstance(d, dict) or not isinstance(d.get("kind"), str):
        return ""
    try:
        text = json.dumps(d, sort_keys=True, allow_nan=True)
    except (TypeError, ValueError):
        return ""
    if len(_CACHE) < _CACHE_SIZE and text not in _CACHE:
        _CACHE[text] = problem          # a load in this process rebinds to the same object
    return text


def _parse(text: str) -> dict | None:
    try:
        d = json.loads(text)
    except (TypeError, ValueError):
        return None
    if not isinstance(d, dict) or not isinstance(d.get("kind"), str):
        return None
    return d


def _kind_of(text: str) -> str:
    d = _parse(text)
    return d["kind"] if d else ""


def rebuild_problem(text: str) -> Any:
    """The problem a spec text describes, or ``None`` (no spec, a damaged one, a kind that no
    imported package registered, or arguments its package refuses)."""
    if not text:
        return None
    if text in _CACHE:
        return _CACHE[text]
    d = _parse(text)
    if d is None or d["kind"] not in _REBUILD:
        return None
    args = d.get("args", {})
    if not isinstance(args, dict):
        return None
    try:
        problem = _REBUILD[d["kind"]](args)
    except (TypeError, ValueError, KeyError):
        return None
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[text] = problem
    return problem


def unbound_message(text: str, what: str = "this result") -> str:
    """Why ``what`` has no problem, and the fix, for error messages."""
    d = _parse(text) if text else None
    if d is None:
        return (f"{what} is not bound to a problem (it was loaded from a file that names none, "
                f"or its problem cannot be saved): bind it with .with_problem(problem), or "
                f"pass problem=")
    module = d.get("module")
    where = f" (defined in {module})" if isinstance(module, str) and module else ""
    if d["kind"] not in _REBUILD:
        hint = f"import {module} first, or " if where else ""
        return (f"{what} was computed with a problem of kind {d['kind']!r}{where}, which no "
                f"imported package has registered: {hint}bind it with "
                f".with_problem(problem), or pass problem=")
    return (f"{what} names a problem of kind {d['kind']!r}{where} whose arguments its package "
            f"refused: bind it with .with_problem(problem), or pass problem=")
