"""Bifurcation analysis of the multibody gear: the reduced model's analyses, run on
:class:`multibody.problem.MultibodyProblem` through the same engine verb and result types.

Each function is the gear-level analysis of :mod:`reduced_model.bifurcation` or
:mod:`reduced_model.diagram2d` called with the multibody problem (and, for the isola search,
the multibody simulation), so the steps, windows, meshes and tolerances are the reduced
model's and differences between the models are differences of the models:

* :func:`hopf_points` - straight rolling continued in V, every Hopf point located (first
  Lyapunov coefficient, dominant DoF, mode family): a :class:`reduced_model.bifurcation.
  HopfScan` of :class:`~continuation.HopfPoint` objects;
* :func:`bifurcation_diagram` - every periodic-orbit branch in V (from each Hopf point, and
  from orbits found by multibody simulation: isolas), with Floquet multipliers and their LPC,
  TR and PD points: a :class:`reduced_model.bifurcation.BifurcationDiagram`;
* :func:`hopf_curves` - the Hopf curves in (V, Fz) through Hopf points of a few Fz slices,
  each curve once (:func:`reduced_model.diagram2d.hopf_curves`), and :func:`codim2_points`.
"""

from __future__ import annotations

from collections.abc import Sequence

from continuation import ContinuationSettings, HopfCurve, HopfPoint, Window
from gear.parameters import V_MIN_DEFAULT
from reduced_model import bifurcation as _reduced
from reduced_model.bifurcation import DEFAULT_ISOLA_STARTS, BifurcationDiagram, HopfScan
from reduced_model.diagram2d import hopf_curves as _hopf_curves
from reduced_model.diagram2d import merge_codim2
from reduced_model.errors import ParameterError

from .problem import MultibodyProblem

__all__ = ["ISOLA_STEP", "ISOLA_T_END", "ISOLA_MAX_T_END", "bifurcation_diagram",
           "codim2_points", "hopf_curves", "hopf_points"]

#: Duration [s] and RK44 step [s] of each isola-search simulation; a run that has not settled
#: is continued (doubling its time) up to :data:`ISOLA_MAX_T_END` [s] (see
#: :func:`reduced_model.discovery.probe_settled`), less than the reduced model's 240 s because
#: a multibody second costs about 50 times more.
ISOLA_T_END = 15.0
ISOLA_STEP = 1e-3
ISOLA_MAX_T_END = 60.0


def _problem(problem: MultibodyProblem) -> MultibodyProblem:
    if not isinstance(problem, MultibodyProblem):
        raise ParameterError(f"expected a MultibodyProblem, got {type(problem).__name__}")
    return problem


def hopf_points(problem: MultibodyProblem, Fz: float, v_min: float = V_MIN_DEFAULT,
                v_max: float = 350.0, *, progress: bool = False) -> HopfScan:
    """Straight rolling of the multibody gear in V over [v_min, v_max] [m/s] at vertical force
    Fz [N] and its Hopf points (:func:`reduced_model.bifurcation.hopf_points` on ``problem``;
    the points are bound to it, so cycle branches and Hopf curves can start from them).

    Raises
    ------
    ParameterError
        For an invalid window or Fz.
    """
    problem = _problem(problem)
    return _reduced.hopf_points(problem.params, Fz, v_min, v_max, progress=progress,
                                problem=problem)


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

    def simulate_at(V: float, init: dict):
        m = problem.model_at(problem.with_values(V=V, Fz=Fz))
        return simulate(m, V, Fz, ISOLA_T_END, init=init, sample_rate=1.0 / ISOLA_STEP,
                        step=ISOLA_STEP)

    def extend_at(V: float, x0, duration: float):
        m = problem.model_at(problem.with_values(V=V, Fz=Fz))
        return simulate(m, V, Fz, duration, x0=x0, sample_rate=1.0 / ISOLA_STEP,
                        step=ISOLA_STEP)

    return _reduced.bifurcation_diagram(
        problem.params, Fz, v_min, v_max, ntst=ntst, ncol=ncol, isolas=isolas,
        isola_v=isola_v, isola_starts=isola_starts, max_steps=max_steps,
        v_scan_max=v_scan_max, ds_max=ds_max, progress=progress, problem=problem,
        simulate_at=simulate_at, isola_t_end=ISOLA_T_END, extend_at=extend_at,
        isola_max_t_end=ISOLA_MAX_T_END)


def hopf_curves(problem, seeds: Sequence[HopfPoint], window: Window, *,
                max_steps: int | None = None, ds_max: float | None = None,
                notes: list[str] | None = None, progress: bool = False
                ) -> tuple[HopfCurve, ...]:
    """The Hopf curves in (V, Fz) through ``seeds`` (Hopf points in V of some Fz slices, e.g.
    ``hopf_points(problem, Fz).hopf`` for a few Fz), each curve once
    (:func:`reduced_model.diagram2d.hopf_curves`). Any problem with parameters 'V' and 'Fz'
    will do (the multibody or the reduced model), so that both are seeded and followed the
    same way. ``max_steps`` and ``ds_max`` (window units) override the engine's defaults;
    failures are appended to ``notes``.
    """
    settings = ContinuationSettings(max_steps=max_steps, ds_max=ds_max)
    return tuple(_hopf_curves(problem, seeds, window, settings=settings, notes=notes,
                              progress=progress))


def codim2_points(curves: Sequence[HopfCurve], window: Window) -> tuple:
    """The codimension-two points of ``curves``, each once
    (:func:`reduced_model.diagram2d.merge_codim2`)."""
    return tuple(merge_codim2([p for c in curves for p in c.special_points], window))
