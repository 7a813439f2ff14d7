"""Limit cycles inside the shimmy regions: reduced model (continuation and simulation)
against multibody (simulation started on the reduced model's orbit)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from reduced_model import Parameters, SimulationResult, simulate
from reduced_model.continuation import (ContinuationSettings, OrbitGuess, continuation,
                                        orbit_guess_from_samples)
from reduced_model.errors import ConvergenceError
from reduced_model.problem import MLGProblem

from .configs import Configuration
from .metrics import Metric, tolerance

__all__ = ["CycleSample", "ReducedOrbit", "reduced_orbit", "compare_cycle", "PAPER_SAMPLES"]


@dataclass(frozen=True)
class CycleSample:
    """A point inside a shimmy region and the start that reaches the orbit there.

    Attributes
    ----------
    name : str
        Label (e.g. 'Fig. 7').
    mu, V, Fz : float
        Side-stay angle [deg], velocity [m/s], vertical force [N].
    init : dict
        Offsets from straight rolling (deg, deg/s, m) of the reduced simulation.
    expected : str
        The shimmy type the paper reports there.
    """

    name: str
    mu: float
    V: float
    Fz: float
    init: dict = field(default_factory=dict)
    expected: str = ""


#: The paper's shimmy examples: Figs. 7 and 8, and the three orbits of Fig. 14.
PAPER_SAMPLES: tuple[CycleSample, ...] = (
    CycleSample("Fig. 7", 0.0, 40.0, 2e5, {"psi": 1.0}, "psi"),
    CycleSample("Fig. 8", 0.0, 100.0, 4e5, {"delta": 4.6}, "delta"),
    CycleSample("Fig. 14 psi", 24.0, 30.0, 5e5, {"psi": 10.0}, "psi"),
    CycleSample("Fig. 14 delta", 24.0, 30.0, 5e5, {"delta": 3.0}, "delta"),
    CycleSample("Fig. 14 beta", 24.0, 30.0, 5e5, {"delta": 1.0}, "beta"),
)


@dataclass(frozen=True)
class ReducedOrbit:
    """The reduced model's orbit at a sample: from a simulation, corrected by collocation."""

    sample: CycleSample
    run: SimulationResult
    period: float
    psi_amp_deg: float
    delta_amp_mm: float
    beta_amp_mm: float
    shimmy_type: str
    x0: np.ndarray


def reduced_orbit(sample: CycleSample, t_end: float = 20.0) -> ReducedOrbit:
    """Simulate the reduced model at the sample, then correct the orbit by collocation."""
    params = Parameters(mu=sample.mu)
    run = simulate(params, sample.V, sample.Fz, t_end, init=sample.init, sample_rate=2000.0)
    m = run.t >= t_end - 4.0
    T, tau, X = orbit_guess_from_samples(run.t[m], run.x[m])
    prob = MLGProblem(params)
    p = prob.with_values(V=sample.V, Fz=sample.Fz)
    try:
        br = continuation(OrbitGuess(problem=prob, period=T, tau=tau, states=X, p=p, param="V"),
                          settings=ContinuationSettings(ds=0.01, ds_max=0.01, max_steps=1,
                                                        ntst=60, ncol=4, adapt_every=0))
        k = 0
        amps = {n: br.observable(n, "amp")[k] for n in ("psi", "delta", "beta")}
        period = float(br.period[k])
        dom = br.dominant_dof[k]
        _, Xo = br.orbit(k, 8)
        x0 = Xo[0]
    except ConvergenceError:
        ss = run.window(t_end - 4.0)
        amps = {"psi": ss.psi_amplitude_deg, "delta": ss.delta_tilde_amplitude_mm,
                "beta": ss.beta_tilde_amplitude_mm}
        period, dom, x0 = T, ss.shimmy_type, run.x[-1]
    return ReducedOrbit(sample=sample, run=run, period=period, psi_amp_deg=float(amps["psi"]),
                        delta_amp_mm=float(amps["delta"]), beta_amp_mm=float(amps["beta"]),
                        shimmy_type=dom, x0=np.asarray(x0))


def compare_cycle(orbit: ReducedOrbit, cfg: Configuration, backend, t_end: float = 12.0,
                  step: float = 1e-3) -> tuple[list[Metric], SimulationResult]:
    """Multibody simulation started on the reduced orbit (RK4 step ``step`` [s]; 1 ms keeps the
    integration error of a 16 Hz cycle below 3e-4); amplitudes and frequency compared."""
    s = orbit.sample
    params = Parameters(mu=s.mu)
    run = backend.simulate(params, s.V, s.Fz, t_end, init={}, x0=orbit.x0, step=step)
    ss = run.window(t_end - 4.0)
    freq_r = 1.0 / orbit.period
    freq_m = ss.dominant_freq_hz["psi"] if ss.shimmy_type != "none" else math.nan
    tol = tolerance("cycle", s.mu)
    tag = f"cycle/{s.name}/mu={s.mu:g}/V={s.V:g}/Fz={s.Fz:g}"
    metrics = [
        Metric.make(f"{tag}/type", "cycle", cfg.name, 0.0,
                    0.0 if ss.shimmy_type == orbit.shimmy_type else 1.0, "", cfg.checked, 0.5,
                    note=f"shimmy type: reduced {orbit.shimmy_type}, multibody {ss.shimmy_type}"),
        Metric.make(f"{tag}/frequency", "cycle", cfg.name, freq_r, freq_m, "Hz", cfg.checked,
                    tol, note="1 / period (reduced, collocation) vs dominant frequency "
                              "(multibody, last 4 s)"),
        Metric.make(f"{tag}/psi_amplitude", "cycle", cfg.name, orbit.psi_amp_deg,
                    ss.psi_amplitude_deg, "deg", cfg.checked, tol,
                    note="half peak-to-peak of psi"),
    ]
    scale = max(orbit.delta_amp_mm, orbit.beta_amp_mm, 1e-9)
    for name, red, mb in (("delta_tilde_amplitude", orbit.delta_amp_mm,
                           ss.delta_tilde_amplitude_mm),
                          ("beta_tilde_amplitude", orbit.beta_amp_mm, ss.beta_tilde_amplitude_mm)):
        # both deflections are compared against the larger one; the smaller is a passive,
        # second-order response with its own tolerance (see comparison.metrics)
        passive = red < 0.2 * scale
        metrics.append(Metric.make(
            f"{tag}/{name}", "cycle", cfg.name, red, mb, "mm", cfg.checked,
            tolerance("cycle_passive", s.mu) if passive else tol,
            difference=abs(red - mb) / scale,
            note="half peak-to-peak, difference relative to the larger of the orbit's two "
                 "deflection amplitudes" + (" (passive deflection)" if passive else "")))
    return metrics, run
