"""The step sizes of the studies' one-parameter continuations: one factory from the window.

A study continues in one parameter over a window [p_min, p_max] (V [m/s], the arc length of
an operating path, a damping), and its steps scale with the span of that window: each step
bound is a cap, a fraction of the span (``span / parts``), or the smaller of the two. The
recipes below are the studies' own (each reproduces the numbers its study used before it was
written here); :func:`window_settings` makes the :class:`ContinuationSettings` of one, with
every other setting (mesh, step limit, ...) passed through, so nothing is silently dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

from continuation import ContinuationSettings

__all__ = ["StepRecipe", "window_settings", "HOPF_SCAN", "PATH_EQUILIBRIA", "CYCLES",
           "SLICE_CYCLES", "FILL_CYCLES", "PATH_CYCLES", "DAMPING_PROBE", "fixed_steps"]


@dataclass(frozen=True)
class StepRecipe:
    """Step bounds from the span of a window (parameter units).

    ``ds = min(ds, span / ds_parts)`` and ``ds_max = min(ds_max, span / ds_max_parts)``, where a
    ``None`` leaves that bound out; ``ds_within_max`` also caps ds at ds_max. ``ds_min`` is
    ``ds_min_rel * span`` where that is given, else ``ds_min`` (None: the engine's default).
    ``max_steps`` is the recipe's step limit (None: the caller's or the engine's).
    """

    ds: float | None = None
    ds_parts: float | None = None
    ds_max: float | None = None
    ds_max_parts: float | None = None
    ds_min: float | None = None
    ds_min_rel: float | None = None
    ds_within_max: bool = False
    max_steps: int | None = None


def _bound(cap: float | None, parts: float | None, span: float) -> float | None:
    if parts is None:
        return cap
    return span / parts if cap is None else min(cap, span / parts)


def window_settings(recipe: StepRecipe, p_min: float, p_max: float, **fields
                    ) -> ContinuationSettings:
    """The settings of a continuation over [p_min, p_max] with the steps of ``recipe``;
    ``fields`` (any other :class:`ContinuationSettings` field, or a step bound to override
    the recipe's) are passed through."""
    span = p_max - p_min
    ds_max = _bound(recipe.ds_max, recipe.ds_max_parts, span)
    ds = _bound(recipe.ds, recipe.ds_parts, span)
    if recipe.ds_within_max and ds is not None and ds_max is not None:
        ds = min(ds, ds_max)
    ds_min = recipe.ds_min if recipe.ds_min_rel is None else recipe.ds_min_rel * span
    values = dict(ds=ds, ds_min=ds_min, ds_max=ds_max, p_min=p_min, p_max=p_max,
                  max_steps=recipe.max_steps)
    values.update(fields)
    return ContinuationSettings(**values)


def fixed_steps(ds: float) -> StepRecipe:
    """A recipe of one step size ds for both the first and the largest step, whatever the
    span (the freeplay study's: its orbits have corners at the stops)."""
    return StepRecipe(ds=ds, ds_max=ds)


#: straight rolling in V (:func:`analyses.bifurcation.hopf_points`)
HOPF_SCAN = StepRecipe(ds=0.5, ds_parts=20, ds_max=5.0, ds_max_parts=10, ds_min_rel=1e-9,
                       max_steps=5000)
#: straight rolling along an operating path in its arc length (analyses.operations.risk)
PATH_EQUILIBRIA = StepRecipe(ds=0.5, ds_parts=20, ds_max=3.0, ds_max_parts=20,
                             ds_min_rel=1e-9, max_steps=5000)
#: periodic orbits in V (:func:`analyses.bifurcation.bifurcation_diagram`)
CYCLES = StepRecipe(ds=0.05, ds_max=3.0, ds_max_parts=20, ds_min=1e-8)
#: the largest step of the slices of a (V, Fz) diagram (analyses.diagram2d)
SLICE_CYCLES = StepRecipe(ds_max_parts=40)
#: branches started on a slice at an LPC-curve crossing (analyses.diagram2d)
FILL_CYCLES = StepRecipe(ds=0.5, ds_max=3.0, ds_max_parts=20, ds_min=1e-8, max_steps=800)
#: periodic orbits along an operating path (analyses.operations.risk)
PATH_CYCLES = StepRecipe(ds=0.05, ds_max=3.0, ds_max_parts=20, ds_min=1e-8, ds_within_max=True)
#: straight rolling in a damping coefficient (analyses.operations.damper)
DAMPING_PROBE = StepRecipe(ds=5.0, ds_parts=500, ds_max_parts=200, ds_min_rel=1e-7,
                           max_steps=800)
