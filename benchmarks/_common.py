"""Helpers shared by the benchmark scripts: timing, machine description, result files."""

from __future__ import annotations

import collections
import json
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

from reduced_model.io import atomic_write_text

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict:
    """A short description of the machine the benchmark ran on."""
    try:
        import numba
        import numpy
        import scipy
        versions = {"numpy": numpy.__version__, "scipy": scipy.__version__,
                    "numba": numba.__version__}
    except ImportError:  # pragma: no cover
        versions = {}
    return {"python": platform.python_version(), "machine": platform.machine(),
            "processor": platform.processor(), "cpus": os.cpu_count(), **versions,
            "date": time.strftime("%Y-%m-%d %H:%M:%S")}


def best_of(fn: Callable[[], object], repeat: int = 5, number: int = 1) -> float:
    """Best wall time per call [s] over ``repeat`` rounds of ``number`` calls (after a warm-up)."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def median_of(fn: Callable[[], object], repeat: int = 3) -> float:
    """Median wall time [s] of single calls."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


class CallTimer:
    """CPU time (``time.process_time``) and call counts of wrapped functions, by key.

    By default a call is charged its time less that of the wrapped calls inside it
    (exclusive). With ``outermost`` only the calls outside every other wrapped call are timed
    - the keys then partition the run - except those of the keys in ``always``, which are
    timed wherever they happen and taken out of the call they happen in.
    """

    def __init__(self, outermost: bool = False, always: frozenset[str] = frozenset()):
        self.t: dict[str, float] = collections.defaultdict(float)
        self.n: collections.Counter = collections.Counter()
        self.outermost = outermost
        self.always = frozenset(always)
        self._stack: list[list[float]] = []   # per open call: time of the timed calls inside

    def wrap(self, fn: Callable, key: str) -> Callable:
        """fn, timed under ``key``."""
        timer = self
        skip_inside = self.outermost and key not in self.always

        def wrapped(*a, **k):
            if skip_inside and timer._stack:
                return fn(*a, **k)
            timer._stack.append([0.0])
            t0 = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                dt = time.process_time() - t0
                inner = timer._stack.pop()[0]
                timer.t[key] += dt - inner
                timer.n[key] += 1
                if timer._stack:
                    timer._stack[-1][0] += dt
        wrapped.__wrapped__ = fn
        return wrapped


def run_main(main: Callable[[], None]) -> None:
    """Run a benchmark's main(); Ctrl-C ends it with one line and exit code 130 (its results
    file is written atomically at the end, so nothing of an earlier run is lost).

    main runs inside an :class:`~continuation.interrupt.InterruptScope`: an
    interrupt that a continuation absorbed into a partial result stops the next one at once,
    and :func:`write_results` then refuses to write."""
    import sys

    from continuation import interrupt
    try:
        with interrupt.InterruptScope():
            main()
    except (KeyboardInterrupt, SystemError) as exc:
        # (SystemError: an interrupt that landed inside a compiled function)
        if not interrupt.is_interrupt(exc):
            raise
        print("interrupted: no results written", file=sys.stderr)
        raise SystemExit(130) from None


def save_reference(path: Path, data: str | bytes) -> None:
    """Write a reference file (test data) atomically; never from an interrupted run (see
    :func:`write_results`)."""
    from continuation import interrupt
    from continuation.io import atomic_write_bytes

    interrupt.check()
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        atomic_write_text(path, data)
    else:
        atomic_write_bytes(path, data)


def write_results(name: str, data: dict) -> Path:
    """Write ``benchmarks/results/<name>.json`` atomically and return the path; never from a
    run that was interrupted (under :func:`run_main` a Ctrl-C that the engine turned into a
    partial branch would otherwise be timed and written as a result)."""
    from continuation import interrupt

    interrupt.check()
    path = RESULTS / f"{name}.json"
    atomic_write_text(path, json.dumps({"machine": machine(), **data}, indent=2))
    return path
