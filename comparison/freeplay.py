"""The report's freeplay section (issue 26): the torsional limit cycle that a freeplay in the
torsion link sustains below the linear critical speed, in every reduced model and the matched
multibody model, and the reference's cycle branch in V.

* **The cycle at one speed** (default mu 0, V 3 m/s, Fz 2e5 N, freeplay_psi d = 0.5 deg,
  freeplay_smoothing eps = 0.05 deg): the reference's orbit (the Lagrangian variant, a
  simulation from psi + 1 deg corrected by collocation, :data:`comparison.cycles.ORBIT_NTST`
  intervals) and every other model's orbit corrected by collocation from it on the same mesh
  (:func:`comparison.cycles.correct_orbit`): the multibody model with matched masses and no
  gyroscopic effect is *checked* (psi amplitude and frequency, tolerance ``cycle`` 1e-6: the
  same equations, only numerics between them), the paper's equations are a *model-form*
  difference (estimate: the largest |delta| on the orbit).
* **The branch in V** of the reference (:func:`analyses.freeplay_study.freeplay_branch`,
  NTST :attr:`FreeplaySpec.ntst`, V window :attr:`FreeplaySpec.v_min` - :attr:`v_max`): its
  Hopf point, folds and torus points, and the speed ranges of freeplay-induced shimmy (stable
  cycles below the linear critical speed, the first Hopf point of the gear without freeplay),
  each end named. The multibody branch is not computed here (at NTST 100 over V in [1.3, 3.5]
  m/s it takes about 70 s, beyond the section's budget; ``mlg-shimmy freeplay --model
  multibody`` computes it, docs/freeplay.md).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from continuation import interrupt
from reduced_model import Parameters
from reduced_model.errors import ConvergenceError, ParameterError
from reduced_model.problem import MLGProblem

from .configs import Configuration, paper_parameters, reference_parameters
from .cycles import CycleSample, ModelOrbit, _model_orbit, reduced_orbit
from .metrics import PAPER_MODEL, REFERENCE_MODEL, Metric
from .words import fz_words, mu_words

__all__ = ["FreeplaySpec", "FreeplayOutcome", "compare_freeplay", "freeplay_answer"]


@dataclass(frozen=True)
class FreeplaySpec:
    """Where the freeplay section looks.

    Attributes
    ----------
    mu, V, Fz : float
        Side-stay angle [deg], speed of the compared cycle [m/s], vertical force [N].
    d, eps : float
        ``freeplay_psi`` and ``freeplay_smoothing`` [deg] (eps > 0: continuation needs it).
    psi0 : float
        Start of the reference's simulation: straight rolling + psi0 [deg].
    t_end : float
        Simulation time of the reference [s] (its orbit is corrected from the last 4 s).
    v_min, v_max : float
        V window of the reference's branch [m/s] (it must contain V and the linear critical
        speed for the ranges to end there).
    ntst : int
        Collocation intervals of the branch (NTST 40 misses the low-speed fold pair and
        leaves orbits near V 3 m/s with unknown stability, docs/freeplay.md).
    """

    mu: float = 0.0
    V: float = 3.0
    Fz: float = 2e5
    d: float = 0.5
    eps: float = 0.05
    psi0: float = 1.0
    t_end: float = 20.0
    v_min: float = 1.0
    v_max: float = 5.0
    ntst: int = 100

    def __post_init__(self) -> None:
        if not (math.isfinite(self.d) and self.d > 0):
            raise ParameterError(f"FreeplaySpec.d = {self.d!r} deg must be > 0")
        if not (math.isfinite(self.eps) and 0 < self.eps <= self.d):
            raise ParameterError(f"FreeplaySpec.eps = {self.eps!r} deg must be in (0, d = "
                                 f"{self.d:g}] deg (continuation needs eps > 0)")
        if not (0 < self.v_min < self.V < self.v_max and math.isfinite(self.v_max)):
            raise ParameterError(f"FreeplaySpec: need 0 < v_min < V < v_max [m/s], got "
                                 f"{self.v_min!r}, {self.V!r}, {self.v_max!r}")

    @property
    def where(self) -> str:
        """'d 0.5 deg, eps 0.05 deg; mu 0 deg, V 3 m/s, Fz 2e5 N'."""
        return (f"d {self.d:g} deg, eps {self.eps:g} deg; {mu_words(self.mu)}, "
                f"V {self.V:g} m/s, {fz_words(self.Fz)}")

    def base(self, base: Parameters | None = None) -> Parameters:
        """``base`` (default Table 1) with this freeplay."""
        return (base or Parameters()).replace(freeplay_psi=float(self.d),
                                              freeplay_smoothing=float(self.eps))


@dataclass(frozen=True)
class FreeplayOutcome:
    """What the section computed.

    Attributes
    ----------
    spec : FreeplaySpec
        Where.
    orbits : tuple of ModelOrbit
        The cycle at V in every model (the reference first; a model without an orbit near
        the reference's has ``converged=False`` and the reason).
    metric_classes : tuple of str
        'reference', 'model-form', 'checked' or 'sensitivity', per orbit (``kinds``: its
        old name, an alias for one release).
    branch : FreeplayBranch or None
        The reference's branch in V (None if it failed: ``message`` says why).
    v_linear_hopf : float
        The linear critical speed [m/s] (first Hopf point without freeplay; nan if none).
    seconds : dict
        Wall time of the parts [s].
    message : str
        What failed, if anything.
    rolling : tuple of ndarray or None
        Straight rolling of the reference with the freeplay over the window: (V [m/s],
        psi [deg], stability state: 1 stable, 0 unstable, -1 unknown).
    rolling_hopf : tuple of float
        Its Hopf points in the window [m/s].
    """

    spec: FreeplaySpec
    orbits: tuple[ModelOrbit, ...]
    metric_classes: tuple[str, ...]
    branch: object
    v_linear_hopf: float
    seconds: dict
    message: str = ""
    rolling: tuple | None = None
    rolling_hopf: tuple[float, ...] = ()

    @property
    def kinds(self) -> tuple[str, ...]:
        """Deprecated alias of :attr:`metric_classes` (one release)."""
        return self.metric_classes

    def table(self) -> dict:
        """JSON-ready summary (``tables.freeplay`` of summary.json)."""
        s = self.spec
        out = {"where": s.where, "mu": s.mu, "V": s.V, "Fz": s.Fz, "d": s.d, "eps": s.eps,
               "v_window": [s.v_min, s.v_max], "ntst_branch": s.ntst,
               "v_linear_hopf": self.v_linear_hopf, "message": self.message,
               "rolling_hopf": list(self.rolling_hopf),
               "seconds": dict(self.seconds),
               "orbits": [{"model": o.model, "metric_class": k, "kind": k,
                           "converged": o.converged,
                           "psi_amplitude_deg": o.psi_amp_deg, "frequency_hz": o.freq_hz,
                           "period_s": o.period, "stable": o.stable, "message": o.message}
                          for o, k in zip(self.orbits, self.metric_classes)],
               "branch": None, "answer": freeplay_answer(self)}
        b = self.branch
        if b is not None:
            out["branch"] = {
                "model": REFERENCE_MODEL, "n_orbits": int(b.V.size), "status": b.status,
                "message": b.message, "start": b.start,
                "special": [{"type": p.type, "V": p.param, "psi_amplitude_deg": p.amplitude}
                            for p in b.special],
                "ranges": [{"v_lo": r.v_lo, "v_hi": r.v_hi, "lo_end": r.lo_end,
                            "hi_end": r.hi_end, "lo_kind": r.lo_end, "hi_kind": r.hi_end,
                            "psi_min_deg": r.amplitude_min,
                            "psi_max_deg": r.amplitude_max,
                            "inside_free_angle": r.inside_free_angle} for r in b.ranges]}
        return out


def compare_freeplay(spec: FreeplaySpec, configurations: Sequence[Configuration],
                     backends: Mapping[str, object], base: Parameters | None = None,
                     branch: bool = True) -> tuple[list[Metric], FreeplayOutcome]:
    """The freeplay cycle at ``spec`` in every model, and the reference's branch in V.

    Parameters
    ----------
    spec : FreeplaySpec
        Where (and the freeplay).
    configurations : sequence of Configuration
        The multibody configurations; only the checked one (matched masses, no gyroscopic
        effect) is compared here.
    backends : mapping
        ``configuration name -> MultibodyBackend`` (as the report builds them).
    base : Parameters, optional
        The parameters other than mu and the freeplay (None: Table 1).
    branch : bool
        Also the reference's branch in V (the figure and the speed ranges).

    Returns
    -------
    (metrics of group 'freeplay', the outcome)
    """
    t_all = time.perf_counter()
    seconds: dict[str, float] = {}
    fb = spec.base(base)
    sample = CycleSample("Freeplay cycle", spec.mu, spec.V, spec.Fz, {"psi": spec.psi0}, "psi")
    ref = reduced_orbit(sample, reference_parameters(spec.mu, fb), spec.t_end)
    orbits: list[ModelOrbit] = []
    kinds: list[str] = []
    message = ""
    metrics: list[Metric] = []
    if ref.corrected and ref.orbit is not None and ref.psi_amp_deg > spec.d:
        pp = paper_parameters(spec.mu, fb)
        orbits = [ref.orbit, _model_orbit(sample, MLGProblem(pp), PAPER_MODEL, ref)]
        kinds = ["reference", "model-form"]
        for cfg in configurations:
            if cfg.checked:
                orbits.append(_model_orbit(sample, backends[cfg.name].problem(pp), cfg.model,
                                           ref))
                kinds.append(cfg.metric_class)
        metrics = _metrics(spec, ref, orbits, kinds)
    else:
        message = ("the reference has no freeplay cycle beyond d at V = "
                   f"{spec.V:g} m/s (simulation from psi + {spec.psi0:g} deg: psi amplitude "
                   f"{ref.psi_amp_deg:.4g} deg); nothing compared")
    seconds["cycle"] = time.perf_counter() - t_all
    t0 = time.perf_counter()
    from analyses.bifurcation import V_MIN_DEFAULT, hopf_points
    from analyses.freeplay_study import freeplay_branch, linear_critical_speed

    rp = reference_parameters(spec.mu, base)
    # the first Hopf point of the gear without freeplay, from the envelope's lowest speed
    vh = linear_critical_speed(rp, spec.Fz, V_MIN_DEFAULT, 350.0)
    rolling, rolling_hopf = None, ()
    try:
        scan = hopf_points(reference_parameters(spec.mu, fb), spec.Fz, spec.v_min, spec.v_max,
                           labels=False)
        eq = scan.equilibria
        nu = np.asarray(eq.n_unstable)
        rolling = (np.asarray(eq.param, float), np.degrees(np.asarray(eq.x)[:, 0]),
                   np.where(nu < 0, -1, np.where(nu == 0, 1, 0)))
        rolling_hopf = tuple(float(h.param) for h in scan.hopf)
    except (ConvergenceError, ParameterError) as exc:
        message = (message + "; " if message else "") + f"straight rolling failed: {exc}"
    seconds["straight rolling"] = time.perf_counter() - t0
    br = None
    if branch:
        t0 = time.perf_counter()
        try:
            br = freeplay_branch(rp, spec.d, Fz=spec.Fz, v_min=spec.v_min, v_max=spec.v_max,
                                 v_start=spec.V, smoothing=spec.eps / spec.d, ntst=spec.ntst,
                                 v_linear_hopf=vh)
        except (ConvergenceError, ParameterError) as exc:
            message = (message + "; " if message else "") + f"branch in V failed: {exc}"
        # a Ctrl-C the continuation turned into a partial branch stops the report here
        # (under the command line's interrupt scope; a no-op for API users)
        interrupt.check()
        if br is not None and br.status != "completed":
            message = ((message + "; " if message else "") + f"the branch in V is incomplete "
                       f"({br.status}): {br.message}")
        seconds["branch"] = time.perf_counter() - t0
    seconds["total"] = time.perf_counter() - t_all
    return metrics, FreeplayOutcome(spec, tuple(orbits), tuple(kinds), br, vh, seconds,
                                    message, rolling, rolling_hopf)


def _metrics(spec: FreeplaySpec, ref, orbits: Sequence[ModelOrbit], kinds: Sequence[str]
             ) -> list[Metric]:
    tag = "freeplay/cycle"
    lab = f"Freeplay cycle ({spec.where})"
    stab = {True: "stable", False: "unstable", None: "stability unknown"}
    r = orbits[0]
    out: list[Metric] = []
    for o, kind in zip(orbits[1:], kinds[1:]):
        est = ref.delta_max if kind == "model-form" else None
        how = (f"{o.model}: orbit corrected by collocation from the reference orbit "
               f"({stab[o.stable]}; reference {stab[r.stable]})" if o.converged else
               f"cannot be compared: {o.message}")
        out += [Metric.make(f"{tag}/psi_amplitude/{o.model}", f"{lab}: psi amplitude",
                            "freeplay", kind, o.model, r.psi_amp_deg, o.psi_amp_deg, "deg",
                            quantity="cycle", estimate=est,
                            note=f"half peak-to-peak of psi; {how}"),
                Metric.make(f"{tag}/frequency/{o.model}", f"{lab}: frequency", "freeplay",
                            kind, o.model, r.freq_hz, o.freq_hz, "Hz", quantity="cycle",
                            estimate=est, note="1 / period")]
    return out


def _ends(r) -> str:
    return f"[{r.v_lo:.4f} ({r.lo_end}), {r.v_hi:.4f} ({r.hi_end})]"


def freeplay_answer(out: FreeplayOutcome) -> str:
    """The section's answer in one sentence (the report's first screen)."""
    s = out.spec
    head = (f"With {s.d:g} deg freeplay in the torsion link (smoothing {s.eps:g} deg) at "
            f"{mu_words(s.mu)}, {fz_words(s.Fz)}")
    b = out.branch
    vh = out.v_linear_hopf
    vh_w = f"{vh:.4f} m/s" if math.isfinite(vh) else "none in the window"
    if b is None:
        return head + f": no branch in V ({out.message}); linear critical speed {vh_w}."
    rng = [r for r in b.ranges if not r.inside_free_angle]
    if not rng:
        return (head + f": no stable freeplay cycle beyond d below the linear critical "
                f"speed {vh_w} on the reference's branch over V in ({s.v_min:g}, "
                f"{s.v_max:g}) m/s.")
    lo = min(r.v_lo for r in rng)
    hi = max(r.v_hi for r in rng)
    if b.status != "completed":
        head += f" (the branch in V is incomplete, {b.status}: ranges may go on)"
    words = (head + f", torsional shimmy (a stable freeplay cycle) from V = {lo:.4f} to "
             f"{hi:.4f} m/s, below the linear critical speed {vh_w} (the reference's branch, "
             f"V in ({s.v_min:g}, {s.v_max:g}) m/s): " + ", ".join(_ends(r) for r in rng))
    if len(rng) > 1:
        ov = [(max(a.v_lo, c.v_lo), min(a.v_hi, c.v_hi)) for i, a in enumerate(rng)
              for c in rng[i + 1:] if min(a.v_hi, c.v_hi) > max(a.v_lo, c.v_lo)]
        if ov:
            words += "; two stable cycles coexist for V in " + ", ".join(
                f"({a:.4f}, {b_:.4f})" for a, b_ in ov) + " m/s"
    h = [r for r in rng if r.lo_end == "H"]
    if h:
        words += ("; the lowest end is a Hopf point of the smoothing's residual torsional "
                  f"stiffness inside the free angle (cycles there from psi "
                  f"{h[0].amplitude_min:.2g} deg, smaller than d): it moves with eps "
                  "(docs/freeplay.md)")
    return words + "."


def branch_trace(b) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(V [m/s], psi amplitude [deg], stability state: 1 stable, 0 unstable, -1 unknown)."""
    nu = np.asarray(b.n_unstable)
    return (np.asarray(b.V), np.asarray(b.amplitude),
            np.where(nu < 0, -1, np.where(nu == 0, 1, 0)))
