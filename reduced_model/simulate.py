"""Time simulation of the reduced model with initial perturbations and impulses.

The run starts from straight rolling plus offsets (default: psi + 1 deg), applies impulse
windows exactly (the integrator stops at every window edge), and samples the state on a
uniform grid. The default integrator is the compiled Dormand-Prince 5(4) of
:mod:`reduced_model.integrators`; any ``scipy.integrate.solve_ivp`` method can be chosen
instead (implicit ones get the exact Jacobian).

Long runs are integrated in chunks of simulated time with a progress bar; Ctrl-C returns
what was computed so far (``status == 'interrupted'``), also when the interrupt lands inside
the compiled integrator (see :mod:`continuation.interrupt`). Before anything is
allocated the memory of the samples is estimated (:func:`memory_estimate`) and a run above
``memory_limit`` is refused.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from continuation import interrupt
from continuation.checks import as_int, as_real
from gear.parameters import Parameters, validate_operating_point
from gear.timeseries import (
    INIT_UNITS,
    Impulse,
    SimulationResult,
    SimulationStats,
    impulse_pieces,
    initial_state,
)

from .equations import MLGSystem, rhs_jac_kernel, rhs_kernel
from .equilibrium import straight_rolling
from .errors import ConvergenceError, ParameterError
from .freeplay import integrate_deadzone
from .integrators import STATUS_MESSAGES, dopri5
from .kernel_layout import IDX_MEXT

__all__ = ["simulate", "initial_state", "INIT_UNITS", "memory_estimate", "MEMORY_LIMIT"]

#: Default largest memory a simulation may take for its samples [bytes] (2 GB: 1000 samples/s
#: for about 4 hours of simulated time).
MEMORY_LIMIT = 2e9
#: Bytes per output sample: the state (7 floats) and its time, twice (the integration buffer
#: and the result, which a partial run copies).
_BYTES_PER_SAMPLE = 2 * 8 * 8



def memory_estimate(t_end: float, sample_rate: float = 1000.0) -> float:
    """Memory a simulation of ``t_end`` [s] sampled at ``sample_rate`` [Hz] needs for its
    samples [bytes] (two copies of time and state per sample)."""
    n = t_end * sample_rate
    return (math.floor(n + 1e-9) + 1) * _BYTES_PER_SAMPLE if math.isfinite(n) else math.inf


def simulate(system: MLGSystem | Parameters, V: float, Fz: float, t_end: float, *,
             init: Mapping[str, float] | None = None, x0: np.ndarray | None = None,
             impulses: Sequence[Impulse] = (), sample_rate: float = 1000.0,
             rtol: float = 1e-8, atol: float = 1e-10, method: str = "dopri5",
             max_steps: int = 50_000_000, progress: bool = False,
             chunk: float = 1.0, memory_limit: float = MEMORY_LIMIT) -> SimulationResult:
    """Simulate the gear at (V, Fz) from straight rolling plus a perturbation.

    Parameters
    ----------
    system : MLGSystem or Parameters
        The model.
    V : float
        Forward velocity [m/s] (> 0).
    Fz : float
        Vertical force [N] (>= 0).
    t_end : float
        Duration [s] (> 0).
    init : mapping, optional
        Offsets from straight rolling: psi, delta, beta [deg], psi_rate, delta_rate,
        beta_rate [deg/s], lambda [m]. Default (and if neither ``init`` nor ``x0`` is given):
        psi + 1 deg.
    x0 : ndarray (7,), optional
        Absolute initial state instead of straight rolling plus ``init``.
    impulses : sequence of Impulse
        Angular impulses spread over windows (Fig. 14).
    sample_rate : float
        Output samples per second [Hz].
    rtol, atol : float
        Integrator tolerances.
    method : str
        'dopri5' (compiled, default) or a ``solve_ivp`` method name ('RK45', 'DOP853',
        'Radau', 'BDF', 'LSODA'). With the exact deadzone of the torsion link's freeplay
        (``freeplay_psi > 0``, ``freeplay_smoothing = 0``) the run uses ``solve_ivp`` with
        located switching events at |psi_s| = d ('dopri5' means 'DOP853' there), see
        :func:`reduced_model.freeplay.integrate_deadzone`.
    max_steps : int
        Step budget of the compiled integrator.
    progress : bool
        Show a tqdm progress bar over simulated time.
    chunk : float
        Simulated time per progress update [s].
    memory_limit : float
        Largest memory the samples may take [bytes] (default :data:`MEMORY_LIMIT`, 2 GB);
        see :func:`memory_estimate`.

    Returns
    -------
    SimulationResult
        Sampled states and statistics. If interrupted (Ctrl-C) the samples computed so far,
        with ``stats.status = 'interrupted'``.

    Raises
    ------
    ParameterError
        For invalid inputs: numbers that are not real numbers (bool and strings are not),
        out of range, an impulse that starts at or after ``t_end``, or samples that would
        need more than ``memory_limit``.
    ConvergenceError
        If the integrator fails; ``partial`` holds the result up to the failure.
    """
    if not isinstance(system, (MLGSystem, Parameters)):
        raise ParameterError(f"system = {system!r}: give an MLGSystem or Parameters")
    sys_ = system if isinstance(system, MLGSystem) else MLGSystem(system)
    V, Fz = validate_operating_point(V, Fz)
    values = {}
    for name, val, unit in (("t_end", t_end, "s"), ("sample_rate", sample_rate, "Hz"),
                            ("rtol", rtol, "1"), ("atol", atol, "1"), ("chunk", chunk, "s"),
                            ("memory_limit", memory_limit, "bytes")):
        v = as_real(val, name, f"(0, inf) {unit}")
        if not v > 0.0:
            raise ParameterError(f"{name} = {val!r} {unit} is outside the allowed range "
                                 f"(0, inf) {unit}")
        values[name] = v
    t_end, sample_rate, rtol, atol, chunk = (values[n] for n in
                                             ("t_end", "sample_rate", "rtol", "atol", "chunk"))
    max_steps = as_int(max_steps, "max_steps", 1)
    methods = ("dopri5", "RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
    if not isinstance(method, str) or method not in methods:
        raise ParameterError(f"method = {method!r}: choose one of {methods}")
    if init is not None and not isinstance(init, Mapping):
        raise ParameterError(f"init = {init!r}: give a mapping of offsets, e.g. {{'psi': 1.0}}")
    if isinstance(impulses, (str, bytes, Impulse)) or not isinstance(impulses, Iterable):
        raise ParameterError(f"impulses = {impulses!r}: give a sequence of Impulse")
    impulses = tuple(impulses)
    for imp in impulses:
        if not isinstance(imp, Impulse):
            raise ParameterError(f"impulses: {imp!r} is not an Impulse")
        if imp.t >= t_end:
            raise ParameterError(f"impulse on {imp.dof} at t = {imp.t:g} s starts at or after "
                                 f"the end of the run t_end = {t_end:g} s")
    need = memory_estimate(t_end, sample_rate)
    if need > values["memory_limit"]:
        raise ParameterError(
            f"t_end = {t_end:g} s at sample_rate = {sample_rate:g} Hz keeps "
            f"{need / _BYTES_PER_SAMPLE:.3g} samples, about {need / 1e9:.3g} GB, above the "
            f"memory limit of {values['memory_limit'] / 1e9:.3g} GB; shorten t_end, lower "
            "sample_rate or raise memory_limit (--max-memory)")
    if x0 is not None:
        try:
            x_start = np.array(x0, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"x0 = {x0!r} is not 7 numbers (psi, delta, beta, rates, "
                                 "lambda)") from None
        if x_start.shape != (7,) or not np.all(np.isfinite(x_start)):
            raise ParameterError("x0 must be 7 finite numbers (psi, delta, beta, rates, lambda)")
        x_start = initial_state(x_start, init)
    else:
        base = straight_rolling(sys_, V, Fz).x
        x_start = initial_state(base, init if init is not None else {"psi": 1.0})

    n_samples = int(math.floor(t_end * sample_rate + 1e-9)) + 1
    t_grid = np.arange(n_samples) / sample_rate
    y = np.empty((n_samples, 7))
    k_base = sys_.k(V, Fz)
    prm = sys_.params
    exact_deadzone = prm.freeplay_psi > 0.0 and prm.freeplay_smoothing == 0.0
    # split at impulse edges, and into chunks for progress reporting / interruption
    pieces = impulse_pieces(float(t_end), list(impulses), chunk)

    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=float(t_end), unit="s", desc=f"simulate V={V:g} Fz={Fz:g}",
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")
    x = x_start.copy()
    y[0] = x
    n_fev = n_steps = n_rej = 0
    written = 1
    status = "success"
    h = 0.0
    t_wall = time.perf_counter()
    try:
        for a, b, m in pieces:
            interrupt.check()   # an interrupt absorbed elsewhere in this computation
            k = k_base.copy()
            for i, idx in enumerate(IDX_MEXT):
                k[idx] = m[i]
            lo = np.searchsorted(t_grid, a, side="right")
            hi = np.searchsorted(t_grid, b + 1e-12, side="right")
            t_out = t_grid[lo:hi]
            if exact_deadzone:
                # the exact deadzone (freeplay, eps = 0): located switching events
                x, nf, na, _ = integrate_deadzone(k, x, float(a), float(b), t_out, y, lo,
                                                  method, rtol, atol)
                n_fev += nf
                n_steps += na
                written = hi
            elif method == "dopri5":
                out = np.empty((t_out.size, 7))
                st, x_end, t_reached, nf, na, nr, h, nw = dopri5(
                    k, x, float(a), float(b), t_out, out, rtol, atol, h, max_steps, 0.05)
                n_fev += nf
                n_steps += na
                n_rej += nr
                y[lo:lo + nw] = out[:nw]
                written = lo + nw
                if st != 0:
                    status = STATUS_MESSAGES[st]
                    raise ConvergenceError(f"integration failed: {status}",
                                           where=f"t = {t_reached:.6g} s, V = {V:g} m/s, "
                                                 f"Fz = {Fz:g} N")
                x = np.array(x_end)
            else:
                x, nf, na = _solve_ivp_piece(k, x, a, b, t_out, y, lo, method, rtol, atol)
                n_fev += nf
                n_steps += na
                written = hi
            if bar is not None:
                bar.update(float(b - a))
    except KeyboardInterrupt:
        status = "interrupted"
        interrupt.note_interrupt()
    except SystemError as exc:          # an interrupt that landed inside dopri5
        if not interrupt.is_interrupt(exc):
            raise
        status = "interrupted"
        interrupt.note_interrupt()
    except ConvergenceError as exc:
        exc.partial = _result(sys_, V, Fz, t_grid[:written].copy(), y[:written].copy(),
                              impulses, method, rtol, atol, n_fev, n_steps, n_rej, t_wall,
                              status)
        raise
    finally:
        if bar is not None:
            bar.close()
    # a complete run hands over its buffers; a partial one keeps a copy of what it filled
    if written == n_samples:
        t_res, y_res = t_grid, y
    else:
        t_res, y_res = t_grid[:written].copy(), y[:written].copy()
    return _result(sys_, V, Fz, t_res, y_res, impulses, method, rtol, atol,
                   n_fev, n_steps, n_rej, t_wall, status)


def _result(sys_: MLGSystem, V: float, Fz: float, t: np.ndarray, y: np.ndarray,
            impulses: Sequence[Impulse], method: str, rtol: float, atol: float, n_fev: int,
            n_steps: int, n_rej: int, t_wall: float, status: str) -> SimulationResult:
    stats = SimulationStats(method=method, rtol=rtol, atol=atol, n_fev=int(n_fev),
                            n_steps=int(n_steps), n_rejected=int(n_rej),
                            wall_time_s=time.perf_counter() - t_wall, status=status)
    return SimulationResult(t=t, x=y, params=sys_.params, V=float(V), Fz=float(Fz),
                            impulses=tuple(impulses), stats=stats)


def _solve_ivp_piece(k: np.ndarray, x: np.ndarray, a: float, b: float, t_out: np.ndarray,
                     y: np.ndarray, lo: int, method: str, rtol: float, atol: float
                     ) -> tuple[np.ndarray, int, int]:
    from scipy.integrate import solve_ivp

    def fun(_t: float, z: np.ndarray) -> np.ndarray:
        out = np.empty(7)
        rhs_kernel(z, k, out)
        return out

    def jac(_t: float, z: np.ndarray) -> np.ndarray:
        out = np.empty(7)
        J = np.empty((7, 7))
        Jp = np.empty((7, 2))
        rhs_jac_kernel(z, k, out, J, Jp)
        return J

    kw = {"jac": jac} if method in ("Radau", "BDF", "LSODA") else {}
    sol = solve_ivp(fun, (a, b), x, method=method, dense_output=True, rtol=rtol, atol=atol, **kw)
    if sol.status != 0:
        raise ConvergenceError(f"solve_ivp ({method}) failed: {sol.message}",
                               where=f"t in [{a:g}, {b:g}] s")
    if t_out.size:
        y[lo:lo + t_out.size] = sol.sol(t_out).T
    return np.array(sol.y[:, -1]), int(sol.nfev), int(sol.t.size - 1)
