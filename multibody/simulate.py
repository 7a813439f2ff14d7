"""Time simulation of the multibody gear with Exudyn's explicit integrators.

Inputs and output match :func:`reduced_model.simulate`: the run starts from straight rolling
plus offsets (angles in deg, rates in deg/s, lambda in m; default psi + 1 deg), impulses are
generalised moments on the reduced DoFs psi, delta, beta spread over their windows, and the
result is a :class:`gear.timeseries.SimulationResult` in the reduced model's coordinates.

Integration: Exudyn's RK44 (classical Runge-Kutta) at a fixed step, 3 ms by default, reduced
when needed so that h V / L stays below 1.5 (the tyre relaxation eigenvalue -V/L must stay
inside RK4's stability region) and h omega below 0.3 for the fastest joint mode. (Exudyn's
adaptive DOPRI5 needed more right-hand-side evaluations for the same accuracy here.) Exudyn's implicit integrators are not used: they treat the
coupling between the ODE1 tyre state and the mechanical states as absent in their Newton
matrix. The run is split at impulse-window edges and into chunks of simulated time (progress
bar, Ctrl-C returns the samples so far); each piece is a ``SolveDynamic`` call on the same
system. An impulse's generalised moment M on (psi, delta, beta) enters the joints as C^T M
(C = :meth:`GearGeometry.to_reduced`), i.e. as a torque in the hinge of the DoF plus, for
beta, the torsion-joint share -M_psi sin p, so that it does the same virtual work as in the
reduced model.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence

import numpy as np

from continuation import interrupt
from continuation.errors import ConvergenceError, ParameterError
from gear.timeseries import (Impulse, SimulationResult, SimulationStats, impulse_pieces,
                             initial_state)

from .build import N_JOINTS, GearModel
from .linear import effective_inertia, straight_rolling

__all__ = [
    "DEFAULT_STEP",
    "MAX_STEP_OSCILLATION",
    "MAX_STEP_RELAXATION",
    "fastest_structural_rate",
    "model_name",
    "simulate",
]

#: Default (largest) RK44 step [s]; with the Table 1 stiffnesses the oscillation cap below
#: makes it 2.98 ms for the matched masses. At the Fig. 7 point the limit-cycle amplitude
#: differs from that at 1 ms by 4e-5 relative and the frequency by 3e-6 (docs/multibody.md).
DEFAULT_STEP = 3e-3
#: Largest h V / L accepted (RK4 is stable on the negative real axis up to 2.785).
MAX_STEP_RELAXATION = 1.5
#: Largest h omega accepted for the fastest uncoupled structural mode (RK4 phase error per
#: step ~ (h omega)^5 / 120, i.e. 2e-5 rad at 0.3).
MAX_STEP_OSCILLATION = 0.3


def fastest_structural_rate(model: GearModel) -> float:
    """Largest uncoupled joint frequency sqrt(k_i / I_eff,i) [rad/s] of the model (effective
    inertias at the undeflected state, cached per model and stiffness set)."""
    p = model.params
    key = (p.k_psi, p.k_delta, p.k_beta, model.gyroscopic)
    cache = model.__dict__.setdefault("_rate_cache", {})
    if key not in cache:
        I = effective_inertia(model, model.full_state(np.zeros(7)))
        cache[key] = max(math.sqrt(k / i) for k, i in zip((p.k_psi, p.k_delta, p.k_beta), I))
    return cache[key]


def rk44_step(model: GearModel, V: float, step: float) -> float:
    """The fixed RK44 step [s]: ``step``, at most MAX_STEP_RELAXATION of the tyre's
    relaxation time L / V and MAX_STEP_OSCILLATION of the fastest structural mode's period
    scale."""
    return min(float(step), MAX_STEP_RELAXATION * model.params.L / V,
               MAX_STEP_OSCILLATION / fastest_structural_rate(model))


def start_state(model: GearModel, V: float, Fz: float, x0, init) -> np.ndarray:
    """The initial state (7,): ``x0`` (psi, delta, beta [rad], their rates [rad/s], lambda
    [m]) if given, else straight rolling at (V, Fz), plus the offsets ``init``
    (default psi + 1 deg when neither is given)."""
    if x0 is not None:
        y0 = np.array(x0, dtype=float)
        if y0.shape != (7,) or not np.all(np.isfinite(y0)):
            raise ParameterError("x0 must be 7 finite numbers (psi, delta, beta [rad], rates "
                                 "[rad/s], lambda [m])")
        return initial_state(y0, init)
    base = straight_rolling(model, V, Fz).x
    return initial_state(base, init if init is not None else {"psi": 1.0})


def model_name(model: GearModel) -> str:
    """'multibody/<mass>' plus '+gyro' when the wheels spin."""
    return f"multibody/{model.mass_name}" + ("+gyro" if model.gyroscopic else "")


def _check_positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} must be a number") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ParameterError(f"{name} = {value!r} must be a finite number > 0")
    return v


def simulate(model: GearModel, V: float, Fz: float, t_end: float, *,
             init: Mapping[str, float] | None = None, x0: np.ndarray | None = None,
             impulses: Sequence[Impulse] = (), sample_rate: float = 1000.0,
             step: float = DEFAULT_STEP, progress: bool = False,
             chunk: float = 1.0) -> SimulationResult:
    """Simulate the multibody gear at (V, Fz) from straight rolling plus a perturbation.

    Parameters
    ----------
    model : GearModel
        The built model (its operating point is set to (V, Fz)).
    V : float
        Forward velocity [m/s] (> 0).
    Fz : float
        Vertical force [N] (>= 0).
    t_end : float
        Duration [s] (> 0).
    init : mapping, optional
        Offsets from straight rolling: psi, delta, beta [deg], psi_rate, delta_rate,
        beta_rate [deg/s], lambda [m]. Default: psi + 1 deg.
    x0 : ndarray (7,), optional
        Absolute initial state in reduced coordinates instead of straight rolling (``init``
        is added to it).
    impulses : sequence of Impulse
        Angular impulses on psi, delta or beta spread over their windows.
    sample_rate : float
        Output samples per second [Hz]; the output period is rounded to a whole number of
        steps (at least one).
    step : float
        Largest RK44 step [s]; reduced automatically so that h V / L <= 1.5 and
        h omega <= 0.3 for the fastest uncoupled joint mode sqrt(k / I_eff).
    progress : bool
        Show a tqdm progress bar over simulated time.
    chunk : float
        Simulated time per progress update [s].

    Returns
    -------
    SimulationResult
        ``model`` is 'multibody/matched', 'multibody/physical' (+ '+gyro'); ``stats`` has the
        step count, the tyre evaluations and the wall time. On Ctrl-C the samples so far with
        ``stats.status = 'interrupted'``.

    Raises
    ------
    ParameterError
        For invalid inputs (naming the parameter).
    ConvergenceError
        If the state stops being finite (``partial`` holds the samples so far).
    """
    model.set_operating_point(V, Fz)
    V, Fz = model.V, model.Fz
    t_end = _check_positive("t_end", t_end)
    sample_rate = _check_positive("sample_rate", sample_rate)
    step = _check_positive("step", step)
    chunk = _check_positive("chunk", chunk)
    for imp in impulses:
        if not isinstance(imp, Impulse):
            raise ParameterError(f"impulses must be Impulse objects, got {imp!r}")
    from gear.freeplay import require_smooth_freeplay
    require_smooth_freeplay(model.params, "the multibody simulation (fixed-step RK44 without "
                                          "event location)")
    h = rk44_step(model, V, step)
    y0 = start_state(model, V, Fz, x0, init)

    exu = model._exu
    mbs = model.mbs
    settings = exu.SimulationSettings()
    ti = settings.timeIntegration
    ti.verboseMode = 0
    ti.explicit.computeEndOfStepAccelerations = False
    settings.solution.file.write = False
    settings.show.computationTime = False
    settings.show.statistics = False
    n_per_sample = max(1, int(round(1.0 / (sample_rate * h))))
    BT = model.geometry.to_reduced().T  # joint torques from reduced moments

    x = model.full_state(y0)
    times: list[np.ndarray] = [np.array([0.0])]
    states: list[np.ndarray] = [model.reduced_state(x)[None, :]]
    n_steps = 0
    status = "success"
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=float(t_end), unit="s", desc=f"multibody V={V:g} Fz={Fz:g}",
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")
    ev0 = model.tyre.n_evaluations
    t_wall = time.perf_counter()
    model.tyre.reuse_same_point = True
    # Exudyn prints a user function's exception before raising it (a page for an
    # interrupt): the exception carries the message, the console gets nothing
    print_to_console = exu.config.printToConsole
    exu.config.printToConsole = False
    try:
        for a, b, m in impulse_pieces(t_end, list(impulses), chunk):
            n = max(1, int(round((b - a) / h)))
            load = BT @ m
            model.tyre.joint_load = [float(load[0]), float(load[1]), float(load[2]), 0.0, 0.0]
            model.set_initial_state(x)
            model.tyre.reset_cache()
            ti.startTime = a
            ti.endTime = b
            ti.numberOfSteps = n
            settings.solution.sensors.writePeriod = (b - a) / n * n_per_sample
            exu.SolveDynamic(mbs, settings, solverType=exu.DynamicSolverType.RK44,
                             showHints=False, showCausingItems=False)
            n_steps += n
            dq = np.array(mbs.GetSensorStoredData(model.sensor_q))
            dv = np.array(mbs.GetSensorStoredData(model.sensor_v))
            dl = np.array(mbs.GetSensorStoredData(model.sensor_l))
            full = np.concatenate([dq[:, 1:], dv[:, 1:], dl[:, 1:2]], axis=1)
            keep = dq[:, 0] > a + 1e-9 * (1.0 + a)
            times.append(dq[keep, 0])
            states.append(model.reduced_state(full[keep]))
            x = model.current_state()
            if not np.all(np.isfinite(x)):
                status = "non-finite state"
                raise ConvergenceError("the multibody state became non-finite",
                                       where=f"t = {b:.6g} s, V = {V:g} m/s, Fz = {Fz:g} N")
            if bar is not None:
                bar.update(b - a)
    except ConvergenceError as exc:
        exc.partial = _result(model, V, Fz, times, states, impulses, h, n_steps, ev0, t_wall,
                              status)
        raise
    except (KeyboardInterrupt, Exception) as exc:
        # also an interrupt that landed in the tyre's user function: Exudyn raises a
        # ModelError from the KeyboardInterrupt
        if not interrupt.is_interrupt(exc):
            raise
        status = "interrupted"
        interrupt.note_interrupt()
    finally:
        exu.config.printToConsole = print_to_console
        model.tyre.reuse_same_point = False
        model.tyre.reset_cache()
        model.tyre.joint_load = [0.0] * N_JOINTS
        if bar is not None:
            bar.close()
    return _result(model, V, Fz, times, states, impulses, h, n_steps, ev0, t_wall, status)


def _result(model: GearModel, V: float, Fz: float, times: list[np.ndarray],
            states: list[np.ndarray], impulses: Sequence[Impulse], h: float, n_steps: int,
            ev0: int, t_wall: float, status: str) -> SimulationResult:
    t = np.concatenate(times)
    y = np.concatenate(states, axis=0)
    # an interrupt between the two appends of a chunk leaves one of them longer
    n = min(t.size, y.shape[0])
    t, y = t[:n], y[:n]
    stats = SimulationStats(method=f"exudyn RK44 h={h:.3g}s", rtol=0.0, atol=0.0,
                            n_fev=int(model.tyre.n_evaluations - ev0), n_steps=int(n_steps),
                            n_rejected=0, wall_time_s=time.perf_counter() - t_wall,
                            status=status)
    return SimulationResult(t=t, x=y, params=model.params, V=float(V), Fz=float(Fz),
                            impulses=tuple(impulses), stats=stats, model=model_name(model))
