"""Local worker processes that stop when the run stops.

Every process pool of the studies (the atlas's panels, a diagram's slices, the damper study's
angles, the comparison's diagram jobs) is a :class:`WorkerPool`. What it adds to
:class:`concurrent.futures.ProcessPoolExecutor`:

* The workers ignore SIGINT. Ctrl-C (to the process group or to the main process alone) is
  handled once, by the process that owns the pool: when any exception (the
  ``KeyboardInterrupt`` of Ctrl-C or of a SIGTERM the command line turned into one) leaves the
  ``with`` block, the workers are terminated at once (SIGTERM, then SIGKILL after
  :data:`KILL_AFTER` seconds) instead of being waited for. Without this a worker that took the
  interrupt while it held the pool's queue lock or was writing its result deadlocked, and a
  Ctrl-C to the main process alone waited for the panels being computed.
* A worker dies with its owner (Linux ``PR_SET_PDEATHSIG``): a killed owner leaves no orphan
  that goes on computing and holds the caller's stdout and stderr open.
* A worker that died of a signal sent to the whole process group (SIGTERM) makes the pool
  "broken" a moment before the owner runs its own handler of that signal; the owner then
  waits for it (:data:`SIGNAL_GRACE` seconds) so the run ends as interrupted, not as a
  failure.

Results are unaffected: the workers run the same functions on the same inputs.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from types import TracebackType
from typing import Any, TypeVar

T = TypeVar("T")

__all__ = ["WorkerPool", "guarded", "KILL_AFTER", "SIGNAL_GRACE"]

#: Seconds a terminated worker is given before it is killed.
KILL_AFTER = 2.0
#: Seconds the owner waits, after its pool broke, for a signal that is on its way.
SIGNAL_GRACE = 0.5

_PR_SET_PDEATHSIG = 1


def _worker_start(user_init: Any, user_args: tuple) -> None:
    """Initializer of every worker: SIGINT ignored (the owner stops the pool), SIGTERM at its
    default (a worker ends at once), death with the owner."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
            if os.getppid() == 1:        # the owner died before prctl took effect
                os._exit(1)
        except (OSError, AttributeError):  # pragma: no cover - no prctl
            pass
    if user_init is not None:
        user_init(*user_args)


def _wait_for_signal() -> None:
    """Give a signal sent to the whole process group the time to reach this process's own
    handler (which raises ``KeyboardInterrupt`` here)."""
    time.sleep(SIGNAL_GRACE)


def guarded(results: Iterator[T]) -> Iterator[T]:
    """The results of :meth:`WorkerPool.map`, with a pool broken by a signal to the process
    group reported as the interruption it is (the owner's handler raises it while this
    waits, :data:`SIGNAL_GRACE` s) rather than as a failure."""
    try:
        yield from results
    except BrokenProcessPool:
        _wait_for_signal()
        raise


class WorkerPool(ProcessPoolExecutor):
    """A :class:`~concurrent.futures.ProcessPoolExecutor` whose workers end with the run.

    Parameters
    ----------
    max_workers : int
        Worker processes.
    initializer, initargs
        As for :class:`~concurrent.futures.ProcessPoolExecutor` (run after this module's own
        set-up of the worker).

    Use it as a context manager: leaving the block normally waits for the workers as usual;
    leaving it by an exception terminates them (:meth:`terminate`).
    """

    def __init__(self, max_workers: int, *, initializer: Any = None,
                 initargs: tuple = ()) -> None:
        super().__init__(max_workers=max_workers, initializer=_worker_start,
                         initargs=(initializer, tuple(initargs)))

    def terminate(self) -> None:
        """End every worker now (SIGTERM; SIGKILL after :data:`KILL_AFTER` s) and drop the
        queued work."""
        procs = list((getattr(self, "_processes", None) or {}).values())
        for p in procs:
            try:
                p.terminate()
            except (OSError, ValueError, AttributeError):
                pass
        deadline = time.monotonic() + KILL_AFTER
        for p in procs:
            try:
                p.join(max(0.0, deadline - time.monotonic()))
                if p.is_alive():
                    p.kill()
                    p.join(1.0)
            except (OSError, ValueError, AssertionError, AttributeError):
                pass
        self.shutdown(wait=False, cancel_futures=True)

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> bool:
        if exc is None:
            self.shutdown(wait=True)
            return False
        try:
            if isinstance(exc, BrokenProcessPool):
                # a worker killed by a signal to the process group: the owner's own handler of
                # that signal is on its way and turns this into an interruption
                _wait_for_signal()
        finally:
            self.terminate()
        return False
