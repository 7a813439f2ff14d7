"""Shared fixtures."""

from __future__ import annotations

import os
import signal

import matplotlib
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")

from reduced_model import MLGSystem, Parameters  # noqa: E402


@pytest.fixture(scope="session")
def table1() -> Parameters:
    return Parameters()


@pytest.fixture(scope="session")
def sys_mu0() -> MLGSystem:
    return MLGSystem(Parameters(mu=0.0))


@pytest.fixture(scope="session")
def sys_mu24() -> MLGSystem:
    return MLGSystem(Parameters(mu=24.0))


@pytest.fixture(autouse=True, scope="session")
def _python_sigint_handler():
    """Python's KeyboardInterrupt handler for SIGINT during the tests, also where the run
    inherited SIGINT ignored (a background job of a non-interactive shell): the interrupt tests
    send SIGINT to this process, and the engine honours an ignored SIGINT."""
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    if previous is signal.SIG_IGN:
        signal.signal(signal.SIGINT, previous)
