"""Time simulation of the reduced model with initial perturbations and impulses.

The run starts from straight rolling plus offsets (default: psi + 1 deg), applies impulse
windows exactly (the integrator stops at every window edge), and samples the state on a
uniform grid. The default integrator is the compiled Dormand-Prince 5(4) of
:mod:`reduced_model.integrators`; any ``scipy.integrate.solve_ivp`` method can be chosen
instead (implicit ones get the exact Jacobian).

Long runs are integrated in chunks of simulated time with a progress bar; Ctrl-C returns
what was computed so far (``stats.status == 'interrupted'``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence

import numpy as np

from .equations import MLGSystem, rhs_jac_kernel, rhs_kernel
from .equilibrium import straight_rolling
from .errors import ConvergenceError, ParameterError
from .integrators import STATUS_MESSAGES, dopri5
from .kernel_layout import IDX_MEXT
from .parameters import Parameters
from .timeseries import Impulse, SimulationResult, SimulationStats, impulse_pieces

__all__ = ["simulate", "initial_state", "INIT_UNITS"]

#: Names accepted as initial offsets, with the unit they are given in.
INIT_UNITS = {"psi": "deg", "delta": "deg", "beta": "deg", "psi_rate": "deg/s",
              "delta_rate": "deg/s", "beta_rate": "deg/s", "lambda": "m"}
_INIT_INDEX = {n: i for i, n in enumerate(INIT_UNITS)}


def initial_state(base: np.ndarray, offsets: Mapping[str, float] | None) -> np.ndarray:
    """Add offsets (angles in deg, rates in deg/s, lambda in m) to a base state (7,).

    Raises
    ------
    ParameterError
        For an unknown name or a non-finite value.
    """
    x = np.array(base, dtype=float)
    for name, value in (offsets or {}).items():
        if name not in _INIT_INDEX:
            raise ParameterError(f"initial offset {name!r}: choose one of {list(INIT_UNITS)}")
        v = float(value)
        if not math.isfinite(v):
            raise ParameterError(f"initial offset {name} = {value!r} must be finite")
        x[_INIT_INDEX[name]] += v if name == "lambda" else math.radians(v)
    return x


def simulate(system: MLGSystem | Parameters, V: float, Fz: float, t_end: float, *,
             init: Mapping[str, float] | None = None, x0: np.ndarray | None = None,
             impulses: Sequence[Impulse] = (), sample_rate: float = 1000.0,
             rtol: float = 1e-8, atol: float = 1e-10, method: str = "dopri5",
             max_steps: int = 50_000_000, progress: bool = False,
             chunk: float = 1.0) -> SimulationResult:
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
        'Radau', 'BDF', 'LSODA').
    max_steps : int
        Step budget of the compiled integrator.
    progress : bool
        Show a tqdm progress bar over simulated time.
    chunk : float
        Simulated time per progress update [s].

    Returns
    -------
    SimulationResult
        Sampled states and statistics. If interrupted (Ctrl-C) the samples computed so far,
        with ``stats.status = 'interrupted'``.

    Raises
    ------
    ParameterError
        For invalid inputs.
    ConvergenceError
        If the integrator fails; ``partial`` holds the result up to the failure.
    """
    sys_ = system if isinstance(system, MLGSystem) else MLGSystem(system)
    sys_.k(V, Fz)  # validates V and Fz
    for name, val, lo in (("t_end", t_end, 0.0), ("sample_rate", sample_rate, 0.0),
                          ("rtol", rtol, 0.0), ("atol", atol, 0.0), ("chunk", chunk, 0.0)):
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > lo):
            raise ParameterError(f"{name} = {val!r} must be a finite number > {lo:g}")
    methods = ("dopri5", "RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
    if method not in methods:
        raise ParameterError(f"method = {method!r}: choose one of {methods}")
    if x0 is not None:
        x_start = np.array(x0, dtype=float)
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
            k = k_base.copy()
            for i, idx in enumerate(IDX_MEXT):
                k[idx] = m[i]
            lo = np.searchsorted(t_grid, a, side="right")
            hi = np.searchsorted(t_grid, b + 1e-12, side="right")
            t_out = t_grid[lo:hi]
            if method == "dopri5":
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
    except ConvergenceError as exc:
        exc.partial = _result(sys_, V, Fz, t_grid[:written], y[:written], impulses, method,
                              rtol, atol, n_fev, n_steps, n_rej, t_wall, status)
        raise
    finally:
        if bar is not None:
            bar.close()
    return _result(sys_, V, Fz, t_grid[:written], y[:written], impulses, method, rtol, atol,
                   n_fev, n_steps, n_rej, t_wall, status)


def _result(sys_: MLGSystem, V: float, Fz: float, t: np.ndarray, y: np.ndarray,
            impulses: Sequence[Impulse], method: str, rtol: float, atol: float, n_fev: int,
            n_steps: int, n_rej: int, t_wall: float, status: str) -> SimulationResult:
    stats = SimulationStats(method=method, rtol=rtol, atol=atol, n_fev=int(n_fev),
                            n_steps=int(n_steps), n_rejected=int(n_rej),
                            wall_time_s=time.perf_counter() - t_wall, status=status)
    return SimulationResult(t=t.copy(), x=y.copy(), params=sys_.params, V=float(V),
                            Fz=float(Fz), impulses=tuple(impulses), stats=stats)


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
