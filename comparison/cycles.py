"""Limit cycles inside the shimmy regions, compared as orbits: the reference's orbit
(simulation corrected by collocation) and every other model's orbit corrected by collocation
from it, so two models are never compared on different attractors."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from continuation import (
    ContinuationSettings,
    OrbitGuess,
    orbit_guess_from_samples,
)
from continuation import correct_orbit as corrected_guess
from reduced_model import Parameters, SimulationResult, simulate
from reduced_model.errors import ConvergenceError, ParameterError
from reduced_model.problem import MLGProblem

from .configs import Configuration, paper_parameters, reference_parameters
from .metrics import PAPER_MODEL, REFERENCE_MODEL, Metric
from .words import fz_words, mu_words

__all__ = [
    "ORBIT_NTST",
    "PAPER_SAMPLES",
    "CycleSample",
    "ModelOrbit",
    "ReducedOrbit",
    "compare_cycles",
    "correct_orbit",
    "reduced_orbit",
    "same_orbit",
]

#: Collocation mesh of every orbit of the comparison (intervals; 4 points each).
ORBIT_NTST = 60
#: Samples of one period in the stored, phase-aligned signals of an orbit.
_N_SIGNAL = 400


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
class ModelOrbit:
    """One model's periodic orbit at a sample, from collocation.

    Attributes
    ----------
    model : str
        Model name.
    converged : bool
        Whether collocation converged on an orbit (else every number is nan).
    period : float
        Period [s].
    psi_amp_deg, delta_amp_mm, beta_amp_mm : float
        Half peak-to-peak of psi [deg], delta~ and beta~ [mm].
    dominant_dof : str
        Dominant DoF of the orbit (the shimmy type).
    stable : bool or None
        Orbital stability from the Floquet multipliers (None: not known).
    delta_max : float
        Largest |delta| over the orbit [rad].
    t : ndarray (N,)
        Time over one period [s], t = 0 at the maximum of psi (phase-aligned).
    signals : dict of str to ndarray (N,)
        psi [deg], delta and beta (strut-bottom deflections delta~, beta~ [mm]), lambda [mm]
        at ``t``.
    how : str
        Where the collocation started ('the reference orbit', 'a simulation of the model').
    message : str
        Why it did not converge, if it did not.
    """

    model: str
    converged: bool
    period: float
    psi_amp_deg: float
    delta_amp_mm: float
    beta_amp_mm: float
    dominant_dof: str
    stable: bool | None
    delta_max: float
    t: np.ndarray
    signals: dict
    how: str = ""
    message: str = ""

    _renamed_fields: ClassVar[dict[str, str]] = {"shimmy_type": "dominant_dof"}

    @property
    def shimmy_type(self) -> str:
        """Deprecated alias of :attr:`dominant_dof` (one release)."""
        return self.dominant_dof

    @property
    def freq_hz(self) -> float:
        """1 / period [Hz] (nan if not converged)."""
        return 1.0 / self.period if self.converged and self.period > 0 else math.nan

    def value(self, name: str) -> float:
        """'freq', 'psi', 'delta' or 'beta' (Hz, deg, mm, mm)."""
        return {"freq": self.freq_hz, "psi": self.psi_amp_deg, "delta": self.delta_amp_mm,
                "beta": self.beta_amp_mm}[name]


@dataclass(frozen=True)
class ReducedOrbit:
    """The reference's orbit at a sample: from a simulation, corrected by collocation.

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
    dominant_dof : str
        Dominant DoF of the orbit (the shimmy type).
    x0 : ndarray (7,)
        A point of the orbit.
    delta_max : float
        Largest |delta| over the orbit [rad] (the small parameter of the model-form
        difference).
    corrected : bool
        Whether the collocation correction converged (else the numbers are the
        simulation's).
    orbit : ModelOrbit or None
        The corrected orbit (None if the correction did not converge).
    guess : tuple or None
        (period, tau (N,), states (N, 7)) of the corrected orbit: the start of every other
        model's correction.
    """

    sample: CycleSample
    run: SimulationResult
    period: float
    psi_amp_deg: float
    delta_amp_mm: float
    beta_amp_mm: float
    dominant_dof: str
    x0: np.ndarray
    delta_max: float
    corrected: bool
    orbit: ModelOrbit | None = None
    guess: tuple | None = None

    _renamed_fields: ClassVar[dict[str, str]] = {"shimmy_type": "dominant_dof"}

    @property
    def shimmy_type(self) -> str:
        """Deprecated alias of :attr:`dominant_dof` (one release)."""
        return self.dominant_dof


def _complete(run: SimulationResult) -> SimulationResult:
    """``run``, if it ran to its end: an interrupted simulation (Ctrl-C) never feeds a
    comparison - the interrupt goes on to the caller."""
    if run.status == "interrupted":
        raise KeyboardInterrupt("the simulation was interrupted")
    return run


def _failed(model: str, how: str, message: str) -> ModelOrbit:
    nan = math.nan
    return ModelOrbit(model=model, converged=False, period=nan, psi_amp_deg=nan,
                      delta_amp_mm=nan, beta_amp_mm=nan, dominant_dof="", stable=None,
                      delta_max=nan, t=np.zeros(0), signals={}, how=how, message=message)


def correct_orbit(problem, model: str, period: float, tau: np.ndarray, states: np.ndarray,
                  V: float, Fz: float, how: str) -> tuple[ModelOrbit, tuple | None]:
    """Correct an orbit guess of ``problem`` at (V [m/s], Fz [N]) by collocation
    (:data:`ORBIT_NTST` x 4, Newton to 1e-10, V fixed).

    Returns
    -------
    (the orbit, (period, tau, states) of the corrected orbit or None); a guess that does not
    converge, converges to straight rolling (amplitude of psi and delta below 1e-6) or to
    another V gives an orbit with ``converged=False`` and the reason.
    """
    p = problem.with_values(V=V, Fz=Fz)
    try:
        br = corrected_guess(OrbitGuess(problem=problem, period=period, tau=tau,
                                        states=states, p=p, param="V"),
                             settings=ContinuationSettings(ds=0.01, ds_max=0.01,
                                                           ntst=ORBIT_NTST, ncol=4,
                                                           adapt_every=0, newton_tol=1e-10,
                                                           newton_max_iter=12))
    except (ConvergenceError, ParameterError, np.linalg.LinAlgError) as exc:
        return _failed(model, how, f"collocation from {how} did not converge ({exc})"), None
    if len(br.param) == 0 or abs(br.param[0] - V) > 1e-9 * max(1.0, V):
        return _failed(model, how, f"collocation from {how} did not converge at V = {V:g}"), \
            None
    amps = {n: float(br.observable(n, "amp")[0]) for n in ("psi", "delta", "beta")}
    if max(amps["psi"], amps["delta"], amps["beta"]) < 1e-6:
        return _failed(model, how, f"collocation from {how} collapsed onto straight rolling"), \
            None
    t, X = br.orbit(0, _N_SIGNAL)
    T = float(br.period[0])
    obs = problem.observables(X, p)
    k = int(np.argmax(obs["psi"]))
    sig = {n: np.roll(np.asarray(v, float), -k) for n, v in obs.items()}
    known = bool(br.stability_known[0]) if hasattr(br, "stability_known") else True
    orbit = ModelOrbit(model=model, converged=True, period=T, psi_amp_deg=amps["psi"],
                       delta_amp_mm=amps["delta"], beta_amp_mm=amps["beta"],
                       dominant_dof=br.dominant_dof[0],
                       stable=bool(br.stable[0]) if known else None,
                       delta_max=float(np.max(np.abs(X[:, 1]))), t=np.asarray(t), signals=sig,
                       how=how)
    return orbit, (T, t / T, X)


def reduced_orbit(sample: CycleSample, params: Parameters, t_end: float = 20.0) -> ReducedOrbit:
    """Simulate the reduced model ``params`` at the sample, then correct the orbit by
    collocation (:data:`ORBIT_NTST` intervals)."""
    run = _complete(simulate(params, sample.V, sample.Fz, t_end, init=sample.init,
                             sample_rate=2000.0))
    m = run.t >= t_end - 4.0
    T, tau, X = orbit_guess_from_samples(run.t[m], run.x[m])
    prob = MLGProblem(params)
    name = REFERENCE_MODEL if params.equations == "lagrangian" else PAPER_MODEL
    orbit, guess = correct_orbit(prob, name, T, tau, X, sample.V, sample.Fz,
                                 "a simulation of the model")
    if orbit.converged:
        return ReducedOrbit(sample=sample, run=run, period=orbit.period,
                            psi_amp_deg=orbit.psi_amp_deg, delta_amp_mm=orbit.delta_amp_mm,
                            beta_amp_mm=orbit.beta_amp_mm, dominant_dof=orbit.dominant_dof,
                            x0=np.asarray(guess[2][0]), delta_max=orbit.delta_max,
                            corrected=True, orbit=orbit, guess=guess)
    ss = run.window(t_end - 4.0)
    return ReducedOrbit(sample=sample, run=run, period=T, psi_amp_deg=ss.psi_amplitude_deg,
                        delta_amp_mm=ss.delta_tilde_amplitude_mm,
                        beta_amp_mm=ss.beta_tilde_amplitude_mm, dominant_dof=ss.dominant_dof,
                        x0=run.x[-1], delta_max=float(np.max(np.abs(run.x[m, 1]))),
                        corrected=False)


def same_orbit(a: ReducedOrbit, b: ReducedOrbit, rtol: float = 1e-6, atol_amp: float = 1e-3
               ) -> bool:
    """Whether two corrected orbits at the same operating point are one orbit: periods within
    ``rtol`` and the three amplitudes within ``atol_amp`` relative (amplitudes are taken over
    the mesh points, so they depend on the orbit's phase on the mesh by up to ~1e-5)."""
    if not (a.corrected and b.corrected) or (a.sample.mu, a.sample.V, a.sample.Fz) != (
            b.sample.mu, b.sample.V, b.sample.Fz):
        return False
    if abs(a.period - b.period) > rtol * a.period:
        return False
    pairs = [(a.psi_amp_deg, b.psi_amp_deg), (a.delta_amp_mm, b.delta_amp_mm),
             (a.beta_amp_mm, b.beta_amp_mm)]
    return all(abs(x - y) <= atol_amp * max(abs(x), abs(y), 1e-9) for x, y in pairs)


def _main_and_passive(o: ReducedOrbit) -> tuple[str, str]:
    """Names of the larger ('main') and smaller ('passive') strut deflection of an orbit."""
    return ("delta", "beta") if o.delta_amp_mm >= o.beta_amp_mm else ("beta", "delta")


def _model_orbit(sample: CycleSample, problem, model: str, ref: ReducedOrbit) -> ModelOrbit:
    """``model``'s orbit at the sample, corrected by collocation from the reference's orbit
    (not converged: no orbit of the model near the reference's, with the reason)."""
    T, tau, X = ref.guess
    orbit, _ = correct_orbit(problem, model, T, tau, X, sample.V, sample.Fz,
                             "the reference orbit")
    if not orbit.converged:
        return dataclasses.replace(orbit, message=orbit.message + ": no orbit of this model "
                                   "near the reference's, so none to compare with it")
    return orbit


def compare_cycles(sample: CycleSample, configurations: Sequence[Configuration],
                   backends: Mapping[str, object], t_end: float = 20.0,
                   base: Parameters | None = None
                   ) -> tuple[list[Metric], ReducedOrbit, list[ModelOrbit]]:
    """The orbit at ``sample`` in every model, compared as orbits.

    The reference orbit is the Lagrangian variant's (simulated from ``sample.init`` for
    ``t_end`` s [s], corrected by collocation from the last 4 s). Every other model's orbit
    is corrected by collocation from it (same mesh, same V and Fz), so each model is compared on its own orbit near the
    reference's - never on another attractor a simulation happened to reach: the paper's
    equations (model-form; estimate: the largest |delta| on the reference orbit) and each
    multibody configuration (its backend's problem: the residual is the multibody model's
    own). A model without an orbit near the reference's (Newton's method from it does not
    converge, e.g. physical masses) is reported as not comparable there, with the reason:
    its metrics are nan (a checked one fails). Compared: shimmy type,
    frequency, psi amplitude and the main strut deflection's amplitude; stability (Floquet
    multipliers) in the notes. The passive deflection (the smaller one, e.g. beta~ at twice
    the shimmy frequency) is a second-order response to inertial and geometric couplings:
    its amplitude in each model is reported side by side, as a sensitivity without a
    verdict.

    Returns
    -------
    (metrics, reference orbit, the other models' orbits: the paper's equations, then
    ``configurations`` in order); no metrics and no orbits if the reference has no limit
    cycle at the sample (no orbit that collocation converges on; possible on ``base``
    parameters other than Table 1).
    """
    ref = reduced_orbit(sample, reference_parameters(sample.mu, base), t_end)
    if not ref.corrected or ref.dominant_dof == "none":
        return [], ref, []
    pp = paper_parameters(sample.mu, base)
    orbits = [_model_orbit(sample, MLGProblem(pp), PAPER_MODEL, ref)]
    kinds = [(PAPER_MODEL, "model-form")]
    for cfg in configurations:
        orbits.append(_model_orbit(sample, backends[cfg.name].problem(pp), cfg.model, ref))
        kinds.append((cfg.model, cfg.metric_class))
    main, passive = _main_and_passive(ref)
    tag = f"cycle/{sample.name}"
    lab = f"{sample.name} orbit ({sample.where})"
    metrics: list[Metric] = []
    ref_o = ref.orbit
    stab = {True: "stable", False: "unstable", None: "stability unknown"}
    for (model, kind), o in zip(kinds, orbits):
        mf = kind == "model-form"
        est = ref.delta_max if mf else None
        if o.converged:
            how = (f"{model}: orbit corrected by collocation from {o.how} "
                   f"({stab[o.stable]}; reference {stab[ref_o.stable]})")
        else:
            how = f"cannot be compared: {o.message}"
        type_diff = 0.0 if o.converged and o.dominant_dof == ref.dominant_dof else 1.0
        metrics += [
            Metric.make(f"{tag}/type/{model}", f"{lab}: shimmy type", "cycle", kind, model,
                        0.0, type_diff if o.converged else math.nan, "",
                        quantity="cycle_type", difference=type_diff,
                        note=f"dominant DoF: reference {ref.dominant_dof}, {model} "
                             f"{o.dominant_dof or 'none'}; {how}"),
            Metric.make(f"{tag}/frequency/{model}", f"{lab}: frequency", "cycle", kind, model,
                        ref_o.freq_hz, o.freq_hz, "Hz", quantity="cycle", estimate=est,
                        note=f"1 / period; {how}"),
            Metric.make(f"{tag}/psi_amplitude/{model}", f"{lab}: psi amplitude", "cycle",
                        kind, model, ref_o.psi_amp_deg, o.psi_amp_deg, "deg",
                        quantity="cycle", estimate=est, note="half peak-to-peak of psi"),
            Metric.make(f"{tag}/{main}_amplitude/{model}", f"{lab}: {main}~ amplitude "
                        "(main strut deflection)", "cycle", kind, model, ref_o.value(main),
                        o.value(main), "mm", quantity="cycle", estimate=est,
                        note=f"half peak-to-peak of the strut-bottom deflection {main}~"),
        ]
    for (model, _), o in zip(kinds, orbits):
        metrics.append(Metric.make(
            f"{tag}/{passive}_amplitude/{model}", f"{lab}: passive {passive}~ amplitude",
            "cycle", "sensitivity", model, ref_o.value(passive), o.value(passive), "mm",
            note=f"the smaller strut deflection, a second-order response; amplitudes side by "
                 f"side, no verdict (main deflection: {main}~ = {ref_o.value(main):.4g} mm)"))
    return metrics, ref, orbits
