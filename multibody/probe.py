"""The isola search's runs of the multibody gear on its compiled kinematic tree.

An isola probe is a long fixed-step run (15 s, continued up to 60 s) whose last window gives
an orbit guess or an unresolved probe; the corrector that follows uses Exudyn's right-hand
side. Through Exudyn (:func:`multibody.simulate.simulate`) one RK44 step costs about 170 us
(four Exudyn evaluations and the solver's bookkeeping); the probes were four fifths of a
multibody ``branch``. :func:`probe_tree` takes the same RK44 steps (same step size h, same
1 s pieces, same output samples) of the same rigid-body system compiled
(:mod:`multibody._tree`, whose right-hand side equals Exudyn's to rounding), and checks at the
start state and at :data:`CHECK_SAMPLES` states spread over the run that the compiled
right-hand side is Exudyn's to :data:`multibody.jacobian.AGREEMENT_TOL`; where it is not, or
where the tree does not model the system (ground forces off), it returns None and the caller
simulates through Exudyn.

What differs from Exudyn's run: Exudyn integrates the 11 full states (joint angles and rates,
wheel spin angles and rates, lambda); the tree integrates the 7 reduced ones, with the wheel
spin rates that keep the absolute spin rate (the invariant set on which the two are the same
flow). The two RK44 solutions therefore differ by the integration error only (measured in
tests/test_multibody_probe.py: ~1e-9 of the amplitude over 2 s).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Mapping

import numpy as np

from continuation import interrupt
from continuation.errors import ConvergenceError, ParameterError
from gear.freeplay import require_smooth_freeplay
from gear.timeseries import SimulationResult, SimulationStats, impulse_pieces

from .simulate import model_name, rk44_step, start_state

__all__ = ["CHECK_SAMPLES", "probe_tree"]

#: States of a run (spread evenly, plus the start) at which the compiled right-hand side is
#: compared with Exudyn's.
CHECK_SAMPLES = 16


def probe_tree(problem, p: np.ndarray, duration: float, *,
               init: Mapping[str, float] | None = None, x0: np.ndarray | None = None,
               sample_rate: float = 1000.0, step: float = 1e-3, chunk: float = 1.0
               ) -> SimulationResult | None:
    """RK44 run of ``duration`` [s] of the multibody gear at the parameter vector ``p`` of
    ``problem`` (:class:`multibody.problem.MultibodyProblem`) on the compiled tree.

    Parameters
    ----------
    problem : MultibodyProblem
        The problem (its built model, Exudyn evaluator and compiled tree are used).
    p : ndarray
        Parameter vector (V [m/s], Fz [N], ...).
    duration : float
        Simulated time [s] (> 0).
    init, x0
        As :func:`multibody.simulate.simulate`: offsets (deg, deg/s, m) from straight
        rolling, or from the absolute reduced state ``x0`` (7,).
    sample_rate : float
        Output samples per second [Hz] (rounded to a whole number of steps).
    step : float
        Largest step [s]; reduced as :func:`multibody.simulate.simulate` reduces it.
    chunk : float
        Simulated time per piece [s] (an interrupt is taken between pieces).

    Returns
    -------
    SimulationResult or None
        The run (``stats.method`` 'tree RK44 h=...'; on Ctrl-C the samples so far with
        status 'interrupted'), or None where the compiled tree does not apply or its
        right-hand side differs from Exudyn's on the run (then simulate through Exudyn).

    Raises
    ------
    ParameterError
        For invalid inputs (naming the parameter).
    ConvergenceError
        If the state stops being finite (``partial`` holds the samples so far).
    """
    for name, v in (("duration", duration), ("sample_rate", sample_rate), ("step", step),
                    ("chunk", chunk)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise ParameterError(f"{name} = {v!r} must be a finite number > 0")
    m = problem.model_at(p)
    V, Fz = float(p[0]), float(p[1])
    require_smooth_freeplay(m.params, "the multibody simulation (fixed-step RK44 without "
                                      "event location)")
    tree = problem._tree_at(p)
    if not tree.applicable or any(abs(v) > 0.0 for v in m.tyre.joint_load):
        return None
    h = rk44_step(m, V, step)
    y0 = start_state(m, V, Fz, x0, init)
    every = max(1, int(round(1.0 / (sample_rate * h))))
    times: list[np.ndarray] = [np.array([0.0])]
    states: list[np.ndarray] = [y0[None, :]]
    y = y0
    n_steps = 0
    status = "success"
    t_wall = time.perf_counter()
    try:
        for a, b, _ in impulse_pieces(float(duration), [], chunk):
            n = max(1, int(round((b - a) / h)))
            hh = (b - a) / n
            X, y_end, taken = tree.rk4(y, hh, n, every)
            n_steps += taken
            times.append(a + hh * every * np.arange(1, X.shape[0] + 1))
            states.append(X)
            if taken < n:
                status = "non-finite state"
                exc = ConvergenceError("the multibody state became non-finite",
                                       where=f"t = {a + hh * (taken + 1):.6g} s, V = {V:g} "
                                             f"m/s, Fz = {Fz:g} N")
                exc.partial = _result(m, V, Fz, times, states, h, n_steps, t_wall, status)
                raise exc
            y = y_end
    except KeyboardInterrupt:
        status = "interrupted"
        interrupt.note_interrupt()
    run = _result(m, V, Fz, times, states, h, n_steps, t_wall, status)
    k = np.unique(np.linspace(0, run.x.shape[0] - 1, CHECK_SAMPLES + 1).astype(int))
    X = run.x[k]
    if not tree.agrees(tree.f(X), problem.f(X, p), X):
        warnings.warn("the compiled kinematic tree's right-hand side differs from Exudyn's "
                      f"on an isola-search run at V = {V:g} m/s, Fz = {Fz:g} N: simulated "
                      "through Exudyn", RuntimeWarning, stacklevel=2)
        return None
    return run


def _result(m, V: float, Fz: float, times: list[np.ndarray], states: list[np.ndarray],
            h: float, n_steps: int, t_wall: float, status: str) -> SimulationResult:
    t = np.concatenate(times)
    x = np.concatenate(states, axis=0)
    n = min(t.size, x.shape[0])
    stats = SimulationStats(method=f"tree RK44 h={h:.3g}s", rtol=0.0, atol=0.0,
                            n_fev=4 * int(n_steps), n_steps=int(n_steps), n_rejected=0,
                            wall_time_s=time.perf_counter() - t_wall, status=status)
    return SimulationResult(t=t[:n], x=x[:n], params=m.params, V=float(V), Fz=float(Fz),
                            impulses=(), stats=stats, model=model_name(m))
