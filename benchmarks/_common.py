"""Helpers shared by the benchmark scripts: timing, machine description, result files."""

from __future__ import annotations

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


def write_results(name: str, data: dict) -> Path:
    """Write ``benchmarks/results/<name>.json`` atomically and return the path."""
    path = RESULTS / f"{name}.json"
    atomic_write_text(path, json.dumps({"machine": machine(), **data}, indent=2))
    return path
