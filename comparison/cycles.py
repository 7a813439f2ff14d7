"""Limit cycles inside the shimmy regions: the reduced models' orbits (simulation corrected by
collocation) against multibody simulations started on the reference orbit."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from reduced_model import Parameters, SimulationResult, simulate
from continuation import (
    ContinuationSettings,
    OrbitGuess,
    continuation,
    orbit_guess_from_samples,
)
from reduced_model.errors import ConvergenceError
from reduced_model.problem import MLGProblem

from .configs import Configuration, paper_parameters, reference_parameters
from .metrics import PAPER_MODEL, Metric
from .words import fz_words, mu_words

__all__ = [
    "MB_STEP",
    "PAPER_SAMPLES",
    "CycleSample",
    "ReducedOrbit",
    "compare_cycles",
    "reduced_orbit",
]

#: RK44 step of the multibody runs started on the reference orbit [s] (keeps the integration
#: error of a 16 Hz cycle over 12 s below 3e-4).
MB_STEP = 1e-3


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

    @property
    def where(self) -> str:
        """'mu 0 deg, V 40 m/s, Fz 2e5 N'."""
        return f"{mu_words(self.mu)}, V {self.V:g} m/s, {fz_words(self.Fz)}"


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
    """A reduced model's orbit at a sample: from a simulation, corrected by collocation.

    Attributes
    ----------
    sample : CycleSample
        Where.
    run : SimulationResult
        The simulation that found it.
    period : float
        Period [s].
    psi_amp_deg, delta_amp_mm, beta_amp_mm : float
        Half peak-to-peak of psi [deg], delta~ and beta~ [mm].
    shimmy_type : str
        Dominant DoF of the orbit.
    x0 : ndarray (7,)
        A point of the orbit.
    delta_max : float
        Largest |delta| over the orbit [rad] (the small parameter of the model-form
        difference).
    corrected : bool
        Whether the collocation correction converged (else the numbers are the
        simulation's).
    """

    sample: CycleSample
    run: SimulationResult
    period: float
    psi_amp_deg: float
    delta_amp_mm: float
    beta_amp_mm: float
    shimmy_type: str
    x0: np.ndarray
    delta_max: float
    corrected: bool


def _complete(run: SimulationResult) -> SimulationResult:
    """``run``, if it ran to its end: an interrupted simulation (Ctrl-C) never feeds a
    comparison - the interrupt goes on to the caller."""
    if run.status == "interrupted":
        raise KeyboardInterrupt("the simulation was interrupted")
    return run


def reduced_orbit(sample: CycleSample, params: Parameters, t_end: float = 20.0) -> ReducedOrbit:
    """Simulate the reduced model ``params`` at the sample, then correct the orbit by
    collocation (60 intervals)."""
    run = _complete(simulate(params, sample.V, sample.Fz, t_end, init=sample.init,
                             sample_rate=2000.0))
    m = run.t >= t_end - 4.0
    T, tau, X = orbit_guess_from_samples(run.t[m], run.x[m])
    prob = MLGProblem(params)
    p = prob.with_values(V=sample.V, Fz=sample.Fz)
    try:
        br = continuation(OrbitGuess(problem=prob, period=T, tau=tau, states=X, p=p, param="V"),
                          settings=ContinuationSettings(ds=0.01, ds_max=0.01, max_steps=1,
                                                        ntst=60, ncol=4, adapt_every=0))
        amps = {n: br.observable(n, "amp")[0] for n in ("psi", "delta", "beta")}
        period = float(br.period[0])
        dom = br.dominant_dof[0]
        _, Xo = br.orbit(0, 400)
        x0, dmax, ok = Xo[0], float(np.max(np.abs(Xo[:, 1]))), True
    except ConvergenceError:
        ss = run.window(t_end - 4.0)
        amps = {"psi": ss.psi_amplitude_deg, "delta": ss.delta_tilde_amplitude_mm,
                "beta": ss.beta_tilde_amplitude_mm}
        period, dom, x0 = T, ss.shimmy_type, run.x[-1]
        dmax, ok = float(np.max(np.abs(run.x[m, 1]))), False
    return ReducedOrbit(sample=sample, run=run, period=period, psi_amp_deg=float(amps["psi"]),
                        delta_amp_mm=float(amps["delta"]), beta_amp_mm=float(amps["beta"]),
                        shimmy_type=dom, x0=np.asarray(x0), delta_max=dmax, corrected=ok)


def _main_and_passive(o: ReducedOrbit) -> tuple[str, str]:
    """Names of the larger ('main') and smaller ('passive') strut deflection of an orbit."""
    return ("delta", "beta") if o.delta_amp_mm >= o.beta_amp_mm else ("beta", "delta")


def compare_cycles(sample: CycleSample, configurations: Sequence[Configuration],
                   backends: Mapping[str, object], t_end: float = 12.0,
                   base: Parameters | None = None
                   ) -> tuple[list[Metric], ReducedOrbit, list[SimulationResult]]:
    """The orbit at ``sample`` in every model.

    The reference orbit is the Lagrangian variant's (simulated, corrected by collocation);
    the paper's equations give theirs the same way (model-form; estimate: the largest |delta|
    on the reference orbit); each multibody configuration is simulated for ``t_end`` s from a
    point of the reference orbit (RK44 at :data:`MB_STEP`) and analysed over the last 4 s.
    Compared: shimmy type, frequency, psi amplitude and the main strut deflection's amplitude.
    The passive deflection (the smaller one, e.g. beta~ at twice the shimmy frequency) is a
    second-order response to inertial and geometric couplings: its amplitude in each model is
    reported side by side, as a sensitivity without a verdict.

    Returns
    -------
    (metrics, reference orbit, multibody runs in the order of ``configurations``); no
    metrics and no runs if the reference has no limit cycle at the sample (no orbit that
    collocation converges on; possible on ``base`` parameters other than Table 1).
    """
    ref = reduced_orbit(sample, reference_parameters(sample.mu, base))
    if not ref.corrected or ref.shimmy_type == "none":
        # no limit cycle at the sample with these parameters (the simulation decays and
        # collocation finds no orbit): nothing to compare
        return [], ref, []
    paper = reduced_orbit(sample, paper_parameters(sample.mu, base))
    main, passive = _main_and_passive(ref)
    tag = f"cycle/{sample.name}"
    lab = f"{sample.name} orbit ({sample.where})"
    metrics: list[Metric] = []
    ref_vals = {"freq": 1.0 / ref.period, "psi": ref.psi_amp_deg,
                "delta": ref.delta_amp_mm, "beta": ref.beta_amp_mm}
    rows = [(PAPER_MODEL, "model-form", {"freq": 1.0 / paper.period, "psi": paper.psi_amp_deg,
                                        "delta": paper.delta_amp_mm,
                                        "beta": paper.beta_amp_mm}, paper.shimmy_type,
             "1 / period of the collocation-corrected orbit")]
    runs = []
    for cfg in configurations:
        run = _complete(backends[cfg.name].simulate(
            paper_parameters(sample.mu, base), sample.V, sample.Fz, t_end, init={},
            impulses=(), progress=False, x0=ref.x0, step=MB_STEP))
        runs.append(run)
        ss = run.window(t_end - 4.0)
        freq = ss.dominant_freq_hz["psi"] if ss.shimmy_type != "none" else math.nan
        rows.append((cfg.model, cfg.kind,
                     {"freq": freq, "psi": ss.psi_amplitude_deg,
                      "delta": ss.delta_tilde_amplitude_mm, "beta": ss.beta_tilde_amplitude_mm},
                     ss.shimmy_type, "dominant frequency of psi over the last 4 s of the run"))
    for model, kind, vals, dom, how in rows:
        mf = kind == "model-form"
        est = ref.delta_max if mf else None
        metrics += [
            Metric.make(f"{tag}/type/{model}", f"{lab}: shimmy type", "cycle", kind, model,
                        0.0, 0.0 if dom == ref.shimmy_type else 1.0, "", quantity="cycle_type",
                        difference=0.0 if dom == ref.shimmy_type else 1.0,
                        note=f"dominant DoF: reference {ref.shimmy_type}, {model} {dom}"),
            Metric.make(f"{tag}/frequency/{model}", f"{lab}: frequency", "cycle", kind, model,
                        ref_vals["freq"], vals["freq"], "Hz", quantity="cycle", estimate=est,
                        note=f"reference: 1 / period (collocation); {model}: {how}"),
            Metric.make(f"{tag}/psi_amplitude/{model}", f"{lab}: psi amplitude", "cycle",
                        kind, model, ref_vals["psi"], vals["psi"], "deg", quantity="cycle",
                        estimate=est, note="half peak-to-peak of psi"),
            Metric.make(f"{tag}/{main}_amplitude/{model}", f"{lab}: {main}~ amplitude "
                        "(main strut deflection)", "cycle", kind, model, ref_vals[main],
                        vals[main], "mm", quantity="cycle", estimate=est,
                        note=f"half peak-to-peak of the strut-bottom deflection {main}~"),
        ]
    for model, _, vals, _, _ in rows:
        metrics.append(Metric.make(
            f"{tag}/{passive}_amplitude/{model}", f"{lab}: passive {passive}~ amplitude",
            "cycle", "sensitivity", model, ref_vals[passive], vals[passive], "mm",
            note=f"the smaller strut deflection, a second-order response; amplitudes side by "
                 f"side, no verdict (main deflection: {main}~ = {ref_vals[main]:.4g} mm)"))
    return metrics, ref, runs
