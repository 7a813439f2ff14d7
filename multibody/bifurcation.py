"""Bifurcation analysis of the multibody gear: the reduced model's analyses, run on
:class:`multibody.problem.MultibodyProblem` through the same engine verb and result types.

* :func:`hopf_points` - straight rolling continued in V, every Hopf point located (first
  Lyapunov coefficient, dominant DoF, mode family): a :class:`reduced_model.bifurcation.
  HopfScan` of :class:`~reduced_model.continuation.HopfPoint` objects;
* :func:`bifurcation_diagram` - every periodic-orbit branch in V (from each Hopf point, and
  from orbits found by multibody simulation: isolas), with Floquet multipliers and their LPC,
  TR and PD points: a :class:`reduced_model.bifurcation.BifurcationDiagram`, built by
  :func:`reduced_model.discovery.periodic_branches`;
* :func:`hopf_curves` - the Hopf curves in (V, Fz) through the Hopf points of a few Fz slices,
  each curve once (coverage by :mod:`reduced_model.proximity`).

The continuation settings are those of :mod:`reduced_model.bifurcation` (same steps, windows
and meshes), so that differences between the models are differences of the models.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from reduced_model.bifurcation import DEFAULT_ISOLA_STARTS, BifurcationDiagram, HopfScan
from reduced_model.continuation import (
    ContinuationSettings,
    HopfCurve,
    HopfPoint,
    ODEProblem,
    Status,
    Window,
    continuation,
)
from reduced_model.continuation.settings import worst_status
from reduced_model.discovery import OrbitSearch, periodic_branches
from reduced_model.errors import ConvergenceError, ParameterError
from reduced_model.parameters import V_MIN_DEFAULT
from reduced_model.proximity import SAME_POINT_TOL, on_any_curve, same_curve

from .problem import MultibodyProblem

__all__ = [
    "ISOLA_STEP",
    "ISOLA_T_END",
    "bifurcation_diagram",
    "hopf_curves",
    "hopf_points",
]

#: Duration [s] and RK44 step [s] of each isola-search simulation (the last 3 s are analysed).
ISOLA_T_END = 15.0
ISOLA_STEP = 1e-3


def _check_window(v_min: float, v_max: float, Fz: float) -> None:
    if not (math.isfinite(v_min) and math.isfinite(v_max)) or not 0 < v_min < v_max:
        raise ParameterError(f"V window [{v_min!r}, {v_max!r}] m/s must satisfy "
                             "0 < v_min < v_max")
    if not (math.isfinite(Fz) and Fz >= 0):
        raise ParameterError(f"Fz = {Fz!r} N is outside the allowed range [0, inf) N")


def _problem(problem: MultibodyProblem) -> MultibodyProblem:
    if not isinstance(problem, MultibodyProblem):
        raise ParameterError(f"expected a MultibodyProblem, got {type(problem).__name__}")
    return problem


def hopf_points(problem: MultibodyProblem, Fz: float, v_min: float = V_MIN_DEFAULT,
                v_max: float = 350.0, *, progress: bool = False) -> HopfScan:
    """Continue straight rolling of the multibody gear in V over [v_min, v_max] [m/s] at
    vertical force Fz [N] and locate its Hopf points.

    Returns
    -------
    HopfScan
        ``hopf`` holds :class:`~reduced_model.continuation.HopfPoint` objects (V [m/s] in
        ``param``, frequency, first Lyapunov coefficient, dominant DoF and mode family from
        the problem's hooks), bound to ``problem`` so that cycle branches and Hopf curves can
        start from them.

    Raises
    ------
    ParameterError
        For an invalid window or Fz.
    """
    problem = _problem(problem)
    _check_window(v_min, v_max, Fz)
    p = problem.with_values(V=v_min, Fz=Fz)
    span = v_max - v_min
    settings = ContinuationSettings(ds=min(0.5, span / 20), ds_min=1e-9 * span,
                                    ds_max=min(5.0, span / 10), p_min=v_min, p_max=v_max,
                                    max_steps=5000)
    eq = continuation(problem, problem.straight_rolling(p), p, "V", settings=settings,
                      progress=progress)
    return HopfScan(params=problem.params, Fz=float(Fz), equilibria=eq,
                    hopf=tuple(eq.points("H")))


def bifurcation_diagram(problem: MultibodyProblem, Fz: float, v_min: float = V_MIN_DEFAULT,
                        v_max: float = 350.0, *, ntst: int = 40, ncol: int = 4,
                        isolas: bool = True, isola_v: Sequence[float] | None = None,
                        isola_starts: Sequence[dict[str, float]] = DEFAULT_ISOLA_STARTS,
                        max_steps: int = 800, v_scan_max: float | None = None,
                        ds_max: float | None = None, progress: bool = False
                        ) -> BifurcationDiagram:
    """All periodic-orbit branches of the multibody gear in V over [v_min, v_max] at Fz [N].

    The arguments are those of :func:`reduced_model.bifurcation.bifurcation_diagram`; the
    isola search simulates the multibody model (RK44, :data:`ISOLA_STEP`, for
    :data:`ISOLA_T_END` s) from straight rolling plus each of ``isola_starts`` at each of
    ``isola_v`` (default: 12 values spread over the window). One branch takes 20-60 s
    (``ntst = 40``; docs/multibody.md).
    """
    from .simulate import simulate

    problem = _problem(problem)
    _check_window(v_min, v_max, Fz)
    v_scan = max(v_max, v_scan_max or v_max)
    scan = hopf_points(problem, Fz, v_min, v_scan, progress=progress)
    span = v_max - v_min
    settings = ContinuationSettings(ds=0.05, ds_min=1e-8,
                                    ds_max=ds_max if ds_max else min(3.0, span / 20),
                                    p_min=v_min, p_max=v_max, max_steps=max_steps, ntst=ntst,
                                    ncol=ncol)
    settings_ext = dataclasses.replace(settings, p_max=v_scan)
    search = None
    if isolas:
        vs = (np.asarray(isola_v, float) if isola_v is not None
              else np.linspace(v_min + 0.04 * span, v_max - 0.04 * span, 12))

        def simulate_at(V: float, init: dict):
            m = problem.model_at(problem.with_values(V=V, Fz=Fz))
            return simulate(m, V, Fz, ISOLA_T_END, init=init, sample_rate=1.0 / ISOLA_STEP,
                            step=ISOLA_STEP)

        search = OrbitSearch(values=[float(v) for v in vs], starts=tuple(isola_starts),
                             simulate_at=simulate_at, t_end=ISOLA_T_END)
    found = periodic_branches(
        scan.hopf, settings=settings,
        settings_for=lambda h: settings if h.param <= v_max else settings_ext,
        search=search, problem=problem, p=problem.with_values(V=v_min, Fz=Fz), param="V",
        describe=lambda v: f"V={v:.6g}", progress=progress)
    status = worst_status([scan.status, found.status])
    message = found.message if found.status is not Status.COMPLETED else (
        scan.message if scan.status is not Status.COMPLETED else "")
    return BifurcationDiagram(params=problem.params, Fz=float(Fz), v_min=float(v_min),
                              v_max=float(v_max), hopf=scan, branches=found.branches,
                              origins=found.origins, notes=found.notes, status=status,
                              message=message)


def hopf_curves(problem: ODEProblem, seeds: Sequence[HopfPoint], window: Window, *,
                max_steps: int | None = None, ds_max: float | None = None,
                notes: list[str] | None = None, progress: bool = False
                ) -> tuple[HopfCurve, ...]:
    """The Hopf curves in (V, Fz) through ``seeds`` (Hopf points in V of some Fz slices,
    e.g. ``hopf_points(problem, Fz).hopf`` for a few Fz, bound to their problem), each curve
    once. Any problem with parameters 'V' and 'Fz' will do (the multibody or the reduced
    model), so that both are seeded and followed the same way.

    A seed that lies on a curve already computed (:func:`reduced_model.proximity.
    on_any_curve`, window units) is skipped; a curve that repeats an earlier one
    (:func:`reduced_model.proximity.same_curve`) is dropped. Failures are appended to
    ``notes``. ``max_steps`` and ``ds_max`` (window units) override the engine's defaults.
    """
    problem.index("V"), problem.index("Fz")
    out: list[HopfCurve] = []
    scales = window.scales
    settings = ContinuationSettings(window=window, max_steps=max_steps, ds_max=ds_max)
    for h in seeds:
        V, Fz = float(h.param), float(h.value("Fz"))
        if not window.contains(V, Fz) or on_any_curve(out, V, Fz, scales):
            continue
        try:
            c = continuation(h, ("V", "Fz"), settings=settings, direction="both",
                             progress=progress, problem=problem)
        except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
            if notes is not None:
                notes.append(f"Hopf curve from (V, Fz) = ({V:.4g}, {Fz:.4g}): {exc}")
            continue
        if not any(same_curve(c, o, scales) for o in out):
            out.append(c)
    return tuple(out)


def codim2_points(curves: Sequence[HopfCurve], window: Window) -> tuple:
    """The codimension-two points of ``curves``, each once (points of one type closer than
    :data:`reduced_model.proximity.SAME_POINT_TOL` in window units are one point; a curve
    continued both ways from a seed lists a point near the seed twice)."""
    out: list = []
    sa, sb = window.scales
    for p in sorted((p for c in curves for p in c.special_points), key=lambda p: (p.type, p.a)):
        if any(q.type == p.type and math.hypot((q.a - p.a) / sa, (q.b - p.b) / sb)
               < SAME_POINT_TOL for q in out):
            continue
        out.append(p)
    return tuple(out)

