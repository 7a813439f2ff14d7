"""Shared fixtures."""

from __future__ import annotations

import os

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
