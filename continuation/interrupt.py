"""One interruption path: Ctrl-C (SIGINT) anywhere ends the current computation, whose
partial result is then marked interrupted.

Python raises :class:`KeyboardInterrupt` where the signal lands. When it lands while a
numba-compiled function is running, the interrupt is raised inside the dispatcher and reaches
the caller as ``SystemError: CPUDispatcher(...) returned a result with an exception set``,
with the :class:`KeyboardInterrupt` as its cause. :func:`is_interrupt` recognises both forms;
``except`` clauses that guard compiled calls use it (or :func:`reraise_interrupt`) so that an
interrupt is never mistaken for a numerical failure.

While numba compiles or loads a cached kernel into LLVM, an exception raised by the signal
handler can corrupt the JIT and crash the process; inside an :class:`InterruptScope` the
interrupt is then held back until the compiler is done (a few milliseconds).

An :class:`InterruptScope` (used by the command line around one command) records that an
interrupt happened, even if a loop deep down turned it into a partial result and carried on;
:func:`check` raises :class:`KeyboardInterrupt` again at the next safe point of any loop that
calls it, so the whole computation stops, not only the innermost step. Outside a scope,
:func:`check` and :func:`interrupted` do nothing: API users keep Python's default behaviour.

This module imports nothing outside the engine.
"""

from __future__ import annotations

import _thread
import signal
import sys
import threading
import time
from types import FrameType, TracebackType

__all__ = ["is_interrupt", "reraise_interrupt", "InterruptScope", "interrupted", "check",
           "note_interrupt"]

_scopes: list["InterruptScope"] = []


def _compiler_lock():
    """numba's global compiler lock (held while it compiles or loads cached kernels), or
    None if numba is not loaded; found without importing numba."""
    mod = sys.modules.get("numba.core.compiler_lock")
    return getattr(getattr(mod, "global_compiler_lock", None), "_lock", None)


def _compiler_busy() -> bool:
    """Does this thread hold numba's compiler lock (it is inside a compilation)?"""
    lock = _compiler_lock()
    try:
        return bool(lock is not None and lock._is_owned())
    except Exception:                  # pragma: no cover - another numba lock type
        return False


def _wait_for_compiler() -> None:
    """Wait (from another thread) until no thread holds numba's compiler lock."""
    lock = _compiler_lock()
    if lock is None:
        return
    while not lock.acquire(blocking=False):
        time.sleep(0.002)
    lock.release()


def is_interrupt(exc: BaseException | None, scope: "InterruptScope | None" = None) -> bool:
    """Is ``exc`` a user interrupt, directly or wrapped by a compiled function?

    Parameters
    ----------
    exc : BaseException or None
        An exception caught by the caller.
    scope : InterruptScope, optional
        The scope the exception left (default: the active ones): an :class:`ImportError`
        after that scope recorded an interrupt is one (the signal landed while an extension
        module initialised: Exudyn then reports "initialization failed", with no chained
        cause).

    Returns
    -------
    bool
        True for a :class:`KeyboardInterrupt`; for a :class:`SystemError` whose cause or
        context chain holds one (what a numba dispatcher raises when SIGINT lands inside it);
        and for any exception raised explicitly *from* one, directly or through a chain of
        explicit causes (what an extension raises when SIGINT lands in a Python callback it
        runs: Exudyn's ``ModelError`` from the ``SystemError`` "returned a result with an
        exception set" from the KeyboardInterrupt in a user function).
    """
    if isinstance(exc, KeyboardInterrupt):
        return True
    if isinstance(exc, ImportError) and (scope.interrupted if scope is not None
                                         else interrupted()):
        return True
    seen: set[int] = set()
    e = getattr(exc, "__cause__", None)
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__
    if not isinstance(exc, SystemError):
        return False
    seen = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


def reraise_interrupt(exc: BaseException) -> None:
    """Raise :class:`KeyboardInterrupt` (from ``exc``) if ``exc`` is a wrapped interrupt.

    Call it first in an ``except Exception`` clause that guards compiled code, so the
    interrupt reaches the loop that turns it into an interrupted partial result.
    """
    if not isinstance(exc, KeyboardInterrupt) and is_interrupt(exc):
        note_interrupt()
        raise KeyboardInterrupt("interrupted inside compiled code") from exc


def note_interrupt() -> None:
    """Record an interrupt in the active scopes (called where one is caught and turned into a
    partial result, in case it did not come through the scope's signal handler)."""
    for s in _scopes:
        s.interrupted = True


def interrupted() -> bool:
    """Has an interrupt happened in the innermost active scope (False outside any scope)?"""
    return bool(_scopes) and _scopes[-1].interrupted


def check() -> None:
    """Raise :class:`KeyboardInterrupt` if an interrupt happened in the active scope.

    Loops call this at safe points (before a step, before the next sub-computation), so an
    interrupt that an inner loop absorbed into a partial result also stops the outer loops.
    """
    if interrupted():
        raise KeyboardInterrupt("interrupted earlier in this computation")


class InterruptScope:
    """Context manager: record SIGINT while a computation runs.

    Inside the scope, SIGINT raises :class:`KeyboardInterrupt` as usual and also sets
    :attr:`interrupted`; an interrupt that Python could not raise (inside a callback from
    compiled code) sets it too, silently. The previous handlers are restored on exit. Outside
    the main thread the handler cannot be installed and only :func:`note_interrupt` sets the
    flag.

    Examples
    --------
    >>> with InterruptScope() as scope:
    ...     result = compute()          # may return a partial result on Ctrl-C
    >>> if scope.interrupted:
    ...     ...                         # never a verdict from this result
    """

    def __init__(self) -> None:
        self.interrupted = False
        self._previous = None
        self._installed = False
        self._unraisable = None
        self._deferred = False

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        self.interrupted = True
        if _compiler_busy():
            # numba is compiling or loading a cached kernel into LLVM: an exception raised
            # there can corrupt the JIT (and crash the process); raise it once that is done
            if not self._deferred:
                self._deferred = True
                threading.Thread(target=self._redeliver, daemon=True).start()
            return
        raise KeyboardInterrupt

    def _redeliver(self) -> None:
        time.sleep(0.001)
        _wait_for_compiler()
        self._deferred = False
        _thread.interrupt_main()

    def _unraisable_hook(self, info) -> None:
        # an interrupt raised where Python cannot propagate it (a ctypes callback of the
        # compiler, a destructor) is recorded, not printed as an "Exception ignored" traceback
        if info.exc_type is not None and issubclass(info.exc_type, KeyboardInterrupt):
            self.interrupted = True
            return
        (self._unraisable or sys.__unraisablehook__)(info)

    def __enter__(self) -> "InterruptScope":
        if threading.current_thread() is threading.main_thread():
            try:
                self._previous = signal.getsignal(signal.SIGINT)
                if self._previous is not signal.SIG_IGN:
                    signal.signal(signal.SIGINT, self._handler)
                    self._installed = True
            except (ValueError, OSError):   # pragma: no cover - embedded interpreters
                self._installed = False
        self._unraisable = sys.unraisablehook
        sys.unraisablehook = self._unraisable_hook
        _scopes.append(self)
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc is not None and is_interrupt(exc):
            self.interrupted = True
        if _scopes and _scopes[-1] is self:
            _scopes.pop()
        elif self in _scopes:             # pragma: no cover - scopes closed out of order
            _scopes.remove(self)
        if sys.unraisablehook == self._unraisable_hook:
            sys.unraisablehook = self._unraisable
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            self._installed = False
