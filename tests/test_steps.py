"""The studies' step sizes come from one factory (analyses.steps) and reproduce the recipes
they used before it existed bit for bit; a mesh given for equilibria is inherited by the
cycles started from their Hopf points (issue 23)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from analyses import steps
from continuation import ContinuationSettings, FunctionProblem, continuation

#: spans of windows [parameter units]: below, at and above every cap's crossover
SPANS = [(0.05, 0.8), (0.0, 7.0), (0.05, 350.0), (0.0, 1234.5), (100.0, 40_100.0)]


def _old(name: str, lo: float, hi: float) -> ContinuationSettings:
    """The recipes as the studies spelled them before analyses/steps.py."""
    span = hi - lo
    if name == "HOPF_SCAN":
        return ContinuationSettings(ds=min(0.5, span / 20), ds_min=1e-9 * span,
                                    ds_max=min(5.0, span / 10), p_min=lo, p_max=hi,
                                    max_steps=5000)
    if name == "PATH_EQUILIBRIA":
        return ContinuationSettings(ds=min(0.5, span / 20), ds_min=1e-9 * span,
                                    ds_max=min(3.0, span / 20), p_min=lo, p_max=hi,
                                    max_steps=5000)
    if name == "CYCLES":
        return ContinuationSettings(ds=0.05, ds_min=1e-8, ds_max=min(3.0, span / 20),
                                    p_min=lo, p_max=hi)
    if name == "FILL_CYCLES":
        return ContinuationSettings(ds=0.5, ds_min=1e-8, ds_max=min(3.0, span / 20),
                                    p_min=lo, p_max=hi, max_steps=800)
    if name == "PATH_CYCLES":
        ds_max = min(3.0, span / 20)
        return ContinuationSettings(ds=min(0.05, ds_max), ds_min=1e-8, ds_max=ds_max,
                                    p_min=lo, p_max=hi)
    if name == "DAMPING_PROBE":
        return ContinuationSettings(ds=min(5.0, span / 500), ds_min=1e-7 * span,
                                    ds_max=span / 200, p_min=lo, p_max=hi, max_steps=800)
    raise KeyError(name)


@pytest.mark.parametrize("name", ["HOPF_SCAN", "PATH_EQUILIBRIA", "CYCLES", "FILL_CYCLES",
                                  "PATH_CYCLES", "DAMPING_PROBE"])
def test_each_recipe_is_the_study_s_old_one(name: str) -> None:
    from continuation import ParameterError

    for lo, hi in SPANS:
        try:
            old = _old(name, lo, hi)
        except ParameterError:       # a window too short for the recipe: refused as before
            with pytest.raises(ParameterError, match=r"ds_min <= \|ds\| <= ds_max"):
                steps.window_settings(getattr(steps, name), lo, hi)
            continue
        got = steps.window_settings(getattr(steps, name), lo, hi)
        assert dataclasses.asdict(got) == dataclasses.asdict(old), (name, lo, hi)


def test_the_call_sites_use_it() -> None:
    from analyses.freeplay_study import DS_MAX_FREEPLAY, _settings
    from analyses.operations.risk import _cycle_settings, _eq_settings

    L = 123.4
    assert _eq_settings(L) == _old("PATH_EQUILIBRIA", 0.0, L)
    assert _cycle_settings(L, 30, 3, 700) == dataclasses.replace(
        _old("PATH_CYCLES", 0.0, L), ntst=30, ncol=3, max_steps=700, min_amplitude=0.06)
    assert _settings(60, 1.0, 9.0, 400) == ContinuationSettings(
        ntst=60, p_min=1.0, p_max=9.0, max_steps=400, ds=DS_MAX_FREEPLAY, ds_max=DS_MAX_FREEPLAY)
    # the slices' largest step: the span / 40 they used
    assert steps.window_settings(steps.SLICE_CYCLES, 0.05, 350.0).ds_max == (350.0 - 0.05) / 40
    # every other field is passed through, and overrides the recipe's
    st = steps.window_settings(steps.CYCLES, 1.0, 61.0, ntst=17, ncol=3, ds_max=0.7)
    assert (st.ntst, st.ncol, st.ds_max, st.ds) == (17, 3, 0.7, 0.05)


def _hopf_problem() -> FunctionProblem:
    """r' = r (mu - r^2) in Cartesian form: a supercritical Hopf point at mu = 0."""
    def f(s, p):
        x, y = s
        g = p[0] - x * x - y * y
        return np.array([g * x - y, x + g * y])

    return FunctionProblem(f, 2, ("mu",), [-0.5])


def test_cycles_inherit_the_mesh_given_for_the_equilibria() -> None:
    # the engine tour's ntst = 30 for the equilibria was dropped by continuation(hopf)
    ode = _hopf_problem()
    eq = continuation(ode, np.zeros(2), ode.p0, "mu",
                      settings=ContinuationSettings(p_min=-0.5, p_max=0.3, ntst=12, ncol=3))
    hopf = eq.point("H", 1)
    cycles = continuation(hopf, settings=ContinuationSettings(max_steps=5))
    assert (cycles.ntst, cycles.ncol) == (12, 3)
    assert cycles.settings.ntst == 12
    # settings given at the restart win
    cycles = continuation(hopf, settings=ContinuationSettings(max_steps=5, ntst=8))
    assert (cycles.ntst, cycles.ncol) == (8, 3)
    # no mesh anywhere: the engine's default
    eq = continuation(ode, np.zeros(2), ode.p0, "mu",
                      settings=ContinuationSettings(p_min=-0.5, p_max=0.3))
    cycles = continuation(eq.point("H", 1), settings=ContinuationSettings(max_steps=5))
    assert cycles.ntst == 40
