"""Limit cycles sustained by the torsion link's freeplay: measured in a simulation and
computed by continuation (docs/freeplay.md).

* :func:`simulated_cycle` integrates the gear until the oscillation has settled and measures
  one limit cycle precisely: the period from the mean spacing of many upward crossings of
  psi = 0 (sub-sample interpolation), the psi amplitude from the peaks (parabola through the
  three samples around each maximum), and how settled it is (the drift of the amplitude over
  the measured window).
* :func:`cycle_from_simulation` turns such a run into a periodic orbit of the continuation
  engine (:class:`continuation.OrbitGuess`) and corrects it by collocation: a
  :class:`continuation.CycleBranch` in the chosen parameter starting at the simulated orbit.
* :func:`orbit_measures` measures an orbit of a branch the same way (its collocation
  polynomial sampled finely), so both sides are compared on equal terms.

Amplitudes are psi in degrees (max over the orbit; at mu = 0 the cycle is symmetric, so this
is also half the peak-to-peak), periods in seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from continuation import ContinuationSettings, OrbitGuess, continuation
from continuation.cycles import CycleBranch
from gear.parameters import Parameters

from .equations import MLGSystem
from .errors import ConvergenceError, ParameterError
from .problem import MLGProblem
from .simulate import simulate

__all__ = ["CycleMeasure", "simulated_cycle", "orbit_measures", "cycle_from_simulation",
           "peak_amplitude"]


@dataclass(frozen=True)
class CycleMeasure:
    """One limit cycle, measured.

    Attributes
    ----------
    amplitude : float
        Largest psi over the cycle [deg].
    period : float
        Period [s].
    drift : float
        Relative change of the amplitude between the first and the second half of the
        measured window of a simulation (0 for an orbit of a branch): an upper estimate of how
        far the run is from the settled cycle.
    source : str
        'simulation' or 'continuation'.
    """

    amplitude: float
    period: float
    drift: float
    source: str

    @property
    def frequency(self) -> float:
        """1 / period [Hz]."""
        return 1.0 / self.period


def peak_amplitude(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Maxima of a sampled signal refined by the parabola through each peak sample and its
    two neighbours (the peak heights; the samples must resolve the oscillation)."""
    i = np.where((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]))[0] + 1
    if i.size == 0:
        return np.empty(0)
    a, b, c = y[i - 1], y[i], y[i + 1]
    den = a - 2.0 * b + c
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den < 0.0, b - 0.125 * (a - c) ** 2 / den, b)


def _crossing_period(t: np.ndarray, y: np.ndarray) -> float:
    """Mean spacing of the upward crossings of y = 0 (cubic interpolation at each)."""
    up = np.where((y[:-1] < 0.0) & (y[1:] >= 0.0))[0]
    up = up[(up >= 1) & (up + 2 < y.size)]
    if up.size < 3:
        raise ConvergenceError("fewer than three upward crossings of psi = 0: no oscillation "
                               "to measure")
    tc = []
    for j in up:
        # the cubic through four samples around the crossing, its root in [t_j, t_j+1]
        tt, yy = t[j - 1:j + 3], y[j - 1:j + 3]
        c = np.polyfit(tt - t[j], yy, 3)
        roots = np.roots(c)
        h = t[j + 1] - t[j]
        r = [float(z.real) for z in roots if abs(z.imag) < 1e-12 * h and
             -1e-9 * h <= z.real <= h * (1 + 1e-9)]
        tc.append(t[j] + (r[0] if r else -y[j] * h / (y[j + 1] - y[j])))
    tc = np.asarray(tc)
    return float((tc[-1] - tc[0]) / (tc.size - 1))


def simulated_cycle(params: Parameters, V: float, Fz: float, *, t_settle: float = 30.0,
                    t_measure: float = 5.0, init: dict | None = None,
                    x0: np.ndarray | None = None,
                    sample_rate: float = 20000.0, rtol: float = 1e-11, atol: float = 1e-13,
                    method: str = "dopri5") -> tuple[CycleMeasure, "object"]:
    """Simulate until ``t_settle`` [s], then measure the limit cycle over ``t_measure`` [s].

    The run starts at ``x0`` (absolute state, 7 values) if given, else at straight rolling
    plus ``init`` (default psi + 1 deg, see :func:`reduced_model.simulate.simulate`).

    Returns
    -------
    (CycleMeasure, SimulationResult)
        The measured cycle and the run (its samples, for :func:`cycle_from_simulation`).
    """
    if not (t_settle > 0 and t_measure > 0):
        raise ParameterError("t_settle and t_measure must be > 0 s")
    from .equilibrium import straight_rolling
    from .simulate import initial_state

    if x0 is None:
        x0 = initial_state(straight_rolling(MLGSystem(params), V, Fz).x, init or {"psi": 1.0})
    pre = simulate(params, V, Fz, t_settle, x0=x0, sample_rate=10.0, rtol=rtol, atol=atol,
                   method=method)
    run = simulate(params, V, Fz, t_measure, x0=pre.x[-1], sample_rate=sample_rate,
                   rtol=rtol, atol=atol, method=method)
    t, psi = run.t, np.degrees(run.x[:, 0])
    peaks = peak_amplitude(t, psi)
    if peaks.size < 4:
        raise ConvergenceError(f"no sustained oscillation at V = {V:g} m/s (fewer than four "
                               "peaks of psi in the measured window)")
    half = peaks.size // 2
    a1, a2 = float(np.mean(peaks[:half])), float(np.mean(peaks[half:]))
    T = _crossing_period(t, run.x[:, 0])
    amp = float(np.mean(peaks))
    return CycleMeasure(amp, T, abs(a2 - a1) / max(abs(amp), 1e-300), "simulation"), run


def orbit_measures(branch: CycleBranch, index: int, n_points: int = 20000) -> CycleMeasure:
    """The psi amplitude [deg] and period [s] of orbit ``index`` of a branch, from its
    collocation polynomial at ``n_points`` phases (peak refined by a parabola)."""
    t, X = branch.orbit(index, n_points)
    psi = np.degrees(X[:, 0])
    k = int(np.argmax(psi))
    a, b, c = psi[k - 1], psi[k], psi[(k + 1) % psi.size]
    den = a - 2.0 * b + c
    amp = b - 0.125 * (a - c) ** 2 / den if den < 0.0 else b
    return CycleMeasure(float(amp), float(branch.period[index]), 0.0, "continuation")


def cycle_from_simulation(params: Parameters, V: float, Fz: float, run, *, param: str = "V",
                          settings: ContinuationSettings | None = None,
                          direction: int = 1, last_periods: float = 3.0) -> CycleBranch:
    """Correct the simulated orbit of ``run`` (a settled :class:`SimulationResult` at (V, Fz))
    by collocation and continue it in ``param``: the branch's first orbit is the simulated
    cycle at (V, Fz) (the exact deadzone is refused: continuation needs
    ``freeplay_smoothing > 0``)."""
    prob = MLGProblem(params, V=V, Fz=Fz)
    p = prob.with_values(V=V, Fz=Fz)
    t, x = run.t, run.x
    T_est = _crossing_period(t, x[:, 0])
    keep = t >= t[-1] - max(last_periods, 3.0) * T_est * 2.0
    guess = OrbitGuess.from_samples(prob, t[keep], x[keep], p, param, component=0)
    return continuation(guess, settings=settings, direction=direction)


def relative_difference(a: float, b: float) -> float:
    """|a - b| / |b|."""
    return abs(a - b) / abs(b) if b != 0 else math.inf
