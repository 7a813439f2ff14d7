"""Result types of time simulations, shared by the reduced and the multibody model.

A :class:`SimulationResult` holds the sampled states of a run in the reduced model's
coordinates x = (psi, delta, beta, psi', delta', beta', lambda) and derives from them what the
paper plots: psi in degrees, the strut-bottom deflections delta~ and beta~ in millimetres (the
displacement of P_0, section 3.1) and the tyre deflection. Steady-state amplitudes, dominant
frequencies and the shimmy type come from :meth:`SimulationResult.steady_state` and
:meth:`SimulationResult.window`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from continuation.checks import as_real
from continuation.errors import ParameterError
from continuation.io import Saved, to_jsonable
from continuation.settings import Status
from gear.geometry import Geometry
from gear.parameters import Parameters

from .signals import amplitude, dominant_dof_of_window, dominant_frequency, energy_shares

__all__ = ["INIT_UNITS", "initial_state", "Impulse", "SimulationStats", "SteadyState", "SimulationResult", "DOF_INDEX",
           "parse_impulse", "impulse_pieces", "IMPULSE_MIN_DURATION", "WINDOW_MIN_DURATION"]

DOF_INDEX = {"psi": 0, "delta": 1, "beta": 2}

#: Shortest impulse window [s] the simulation resolves: the integrator stops exactly at both
#: window edges, so the window must be a representable, non-negligible interval of time (the
#: integrator's smallest step is 1e-14 of the time reached). Shorter windows are refused
#: instead of being dropped.
IMPULSE_MIN_DURATION = 1e-6
#: Shortest analysis window of :meth:`SimulationResult.steady_state` [s].
WINDOW_MIN_DURATION = 1.0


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
        if not isinstance(name, str) or name not in _INIT_INDEX:
            raise ParameterError(f"initial offset {name!r}: choose one of {list(INIT_UNITS)}")
        v = as_real(value, f"initial offset {name}", f"(-inf, inf) {INIT_UNITS[name]}")
        x[_INIT_INDEX[name]] += v if name == "lambda" else math.radians(v)
    return x



@dataclass(frozen=True)
class Impulse:
    """An angular impulse on one DoF, spread uniformly over a time window (Fig. 14).

    Attributes
    ----------
    dof : str
        'psi', 'delta' or 'beta'.
    t : float
        Start of the window [s].
    magnitude : float
        Angular impulse [N m s] (the paper's 10 kN m s is 1e4).
    duration : float
        Length of the window [s] (paper: 0.05 s; at least :data:`IMPULSE_MIN_DURATION`). The
        generalised moment applied during the window is magnitude / duration [N m].
    """

    dof: str
    t: float
    magnitude: float
    duration: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.dof, str) or self.dof not in DOF_INDEX:
            raise ParameterError(f"impulse dof = {self.dof!r} must be one of psi, delta, beta")
        t = as_real(self.t, "impulse t", "[0, inf) s")
        if t < 0.0:
            raise ParameterError(f"impulse t = {self.t!r} s is outside the allowed range "
                                 "[0, inf) s")
        dur = as_real(self.duration, "impulse duration", f"[{IMPULSE_MIN_DURATION:g}, inf) s")
        if dur < IMPULSE_MIN_DURATION or t + dur <= t:
            raise ParameterError(
                f"impulse duration = {self.duration!r} s is shorter than the simulation "
                f"resolves; allowed range [{IMPULSE_MIN_DURATION:g}, inf) s (the same angular "
                "impulse over a longer window acts the same on the gear)")
        mag = as_real(self.magnitude, "impulse magnitude", "(-inf, inf) N m s")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "duration", dur)
        object.__setattr__(self, "magnitude", mag)

    @property
    def moment(self) -> float:
        """Generalised moment during the window [N m]."""
        return self.magnitude / self.duration

    @property
    def t_end(self) -> float:
        """End of the window [s]."""
        return self.t + self.duration


def impulse_pieces(t_end: float, impulses: Sequence[Impulse], chunk: float
                   ) -> list[tuple[float, float, np.ndarray]]:
    """Split [0, t_end] [s] at every impulse-window edge and into pieces of at most ``chunk``
    [s]; each piece ``(t_a, t_b, M)`` carries the generalised moments M [N m] on (psi, delta,
    beta) that act on it (an integrator can then treat each piece as smooth)."""
    edges = {0.0, float(t_end)}
    for imp in impulses:
        for e in (imp.t, imp.t_end):
            if 0.0 < e < t_end:
                edges.add(float(e))
    pts = sorted(edges)
    out: list[tuple[float, float, np.ndarray]] = []
    for a, b in zip(pts[:-1], pts[1:]):
        mid = 0.5 * (a + b)
        m = np.zeros(3)
        for imp in impulses:
            if imp.t <= mid < imp.t_end:
                m[DOF_INDEX[imp.dof]] += imp.moment
        n = max(1, int(math.ceil((b - a) / chunk - 1e-9)))
        e = np.linspace(a, b, n + 1)
        out += [(float(e[i]), float(e[i + 1]), m) for i in range(n)]
    return out


def parse_impulse(text: str) -> Impulse:
    """Parse ``DOF:T:KNMS[:DURATION]``, e.g. ``delta:20:10`` = 10 kN m s on delta at 20 s.

    Raises
    ------
    ParameterError
        With the expected format.
    """
    parts = text.split(":")
    if len(parts) not in (3, 4):
        raise ParameterError(f"--impulse {text!r}: expected DOF:T:KNMS[:DURATION_S], "
                             "e.g. delta:20:10")
    try:
        t = float(parts[1])
        mag = float(parts[2]) * 1e3
        dur = float(parts[3]) if len(parts) == 4 else 0.05
    except ValueError:
        raise ParameterError(f"--impulse {text!r}: T, KNMS and DURATION must be numbers") from None
    return Impulse(dof=parts[0], t=t, magnitude=mag, duration=dur)


@dataclass(frozen=True)
class SimulationStats:
    """Cost and settings of a run."""

    method: str
    rtol: float
    atol: float
    n_fev: int = 0
    n_steps: int = 0
    n_rejected: int = 0
    wall_time_s: float = 0.0
    status: str = "success"


@dataclass(frozen=True)
class SteadyState:
    """Amplitudes, frequencies and shimmy type over an analysis window.

    Attributes
    ----------
    t_start, t_end : float
        Window [s].
    psi_amplitude_deg, delta_tilde_amplitude_mm, beta_tilde_amplitude_mm : float
        Half peak-to-peak of psi [deg] and of the deflections delta~, beta~ [mm].
    lambda_amplitude_mm : float
        Half peak-to-peak of the tyre deflection [mm].
    psi_max_deg, delta_tilde_max_mm, beta_tilde_max_mm : float
        Maxima over the window (what the paper's bifurcation diagrams plot).
    dominant_freq_hz : dict
        Dominant frequency of psi, delta (delta~), beta (beta~) and lambda [Hz].
    energy_shares : dict
        Oscillation-energy shares of psi, delta, beta.
    dominant_dof : str
        The shimmy type: 'psi', 'delta', 'beta' (the DoF with the largest energy share) or
        'none' (the motion died out). Called ``shimmy_type`` before; that name is still read
        from old files and is a read-only alias for one release.
    amplitude_trend : float
        psi-energy-weighted amplitude in the second half of the window divided by that in the
        first half: ~1 for a settled oscillation, < 1 decaying, > 1 growing.
    """

    t_start: float
    t_end: float
    psi_amplitude_deg: float
    delta_tilde_amplitude_mm: float
    beta_tilde_amplitude_mm: float
    lambda_amplitude_mm: float
    psi_max_deg: float
    delta_tilde_max_mm: float
    beta_tilde_max_mm: float
    dominant_freq_hz: dict[str, float]
    energy_shares: dict[str, float]
    dominant_dof: str
    amplitude_trend: float

    _renamed_fields: ClassVar[dict[str, str]] = {"shimmy_type": "dominant_dof"}

    @property
    def shimmy_type(self) -> str:
        """Deprecated alias of :attr:`dominant_dof` (one release)."""
        return self.dominant_dof

    @property
    def settled(self) -> bool:
        """True if the amplitude changed by less than 2 % across the window."""
        return abs(self.amplitude_trend - 1.0) < 0.02

    def to_dict(self) -> dict:
        """JSON-ready dict (the keys of ``mlg-shimmy simulate --json``)."""
        d = to_jsonable(self)
        d["settled"] = self.settled
        d["shimmy_type"] = self.dominant_dof      # deprecated key, one release (docs/cli.md)
        return d


@dataclass(frozen=True)
class SimulationResult(Saved):
    """A time simulation of the gear in the reduced model's coordinates.

    Attributes
    ----------
    t : ndarray (N,)
        Sample times [s].
    x : ndarray (N, 7)
        States (psi, delta, beta [rad], rates [rad/s], lambda [m]).
    params : Parameters
        Parameter set.
    V, Fz : float
        Forward velocity [m/s] and vertical force [N].
    impulses : tuple of Impulse
        Perturbations applied.
    stats : SimulationStats
        Solver settings and cost.
    model : str
        'reduced' or 'multibody' (plus its configuration, e.g. 'multibody/matched').
    """

    t: np.ndarray
    x: np.ndarray
    params: Parameters
    V: float
    Fz: float
    impulses: tuple[Impulse, ...] = ()
    stats: SimulationStats = field(default_factory=lambda: SimulationStats("unknown", 0, 0))
    model: str = "reduced"

    # ---------------------------------------------------------------- derived signals
    @functools.cached_property
    def _geometry(self) -> Geometry:
        return Geometry.from_parameters(self.params)

    @property
    def psi_deg(self) -> np.ndarray:
        """Torsion angle psi [deg]."""
        return np.degrees(self.x[:, 0])

    @functools.cached_property
    def _deflections_mm(self) -> tuple[np.ndarray, np.ndarray]:
        d, b = self._geometry.deflections(self.x[:, 1], self.x[:, 2])
        return 1e3 * d, 1e3 * b

    @property
    def delta_tilde_mm(self) -> np.ndarray:
        """In-plane deflection delta~ of the strut bottom P_0 [mm]."""
        return self._deflections_mm[0]

    @property
    def beta_tilde_mm(self) -> np.ndarray:
        """Out-of-plane deflection beta~ of the strut bottom P_0 [mm]."""
        return self._deflections_mm[1]

    @property
    def lambda_mm(self) -> np.ndarray:
        """Lateral tyre deflection lambda [mm]."""
        return 1e3 * self.x[:, 6]

    def signal(self, name: str) -> np.ndarray:
        """One of 'psi' [deg], 'delta' (delta~ [mm]), 'beta' (beta~ [mm]), 'lambda' [mm]."""
        table = {"psi": self.psi_deg, "delta": self.delta_tilde_mm, "beta": self.beta_tilde_mm,
                 "lambda": self.lambda_mm}
        if name not in table:
            raise ParameterError(f"signal {name!r}: choose one of {sorted(table)}")
        return table[name]

    # ---------------------------------------------------------------- analysis
    def window(self, t_start: float, t_end: float | None = None) -> SteadyState:
        """Amplitudes, frequencies and shimmy type over [t_start, t_end] [s]."""
        t_end = float(self.t[-1]) if t_end is None else float(t_end)
        m = (self.t >= t_start - 1e-12) & (self.t <= t_end + 1e-12)
        if np.count_nonzero(m) < 8:
            raise ParameterError(f"analysis window [{t_start:g}, {t_end:g}] s holds fewer than "
                                 f"8 samples of a run over [{self.t[0]:g}, {self.t[-1]:g}] s")
        t = self.t[m]
        sig = {n: self.signal(n)[m] for n in ("psi", "delta", "beta", "lambda")}
        amps = {n: amplitude(s) for n, s in sig.items()}
        shares = energy_shares(self.x[m], self.params)
        half = t.size // 2
        a1 = amplitude(sig["psi"][:half]) + amplitude(sig["delta"][:half]) + amplitude(
            sig["beta"][:half])
        a2 = amplitude(sig["psi"][half:]) + amplitude(sig["delta"][half:]) + amplitude(
            sig["beta"][half:])
        trend = a2 / a1 if a1 > 0 else 1.0
        return SteadyState(
            t_start=float(t[0]), t_end=float(t[-1]),
            psi_amplitude_deg=amps["psi"], delta_tilde_amplitude_mm=amps["delta"],
            beta_tilde_amplitude_mm=amps["beta"], lambda_amplitude_mm=amps["lambda"],
            psi_max_deg=float(np.max(sig["psi"])), delta_tilde_max_mm=float(np.max(sig["delta"])),
            beta_tilde_max_mm=float(np.max(sig["beta"])),
            dominant_freq_hz={n: dominant_frequency(t, s) for n, s in sig.items()},
            energy_shares=shares,
            dominant_dof=dominant_dof_of_window(amps["psi"], amps["delta"], amps["beta"], shares),
            amplitude_trend=float(trend))

    def steady_state(self, fraction: float = 0.2, min_duration: float = WINDOW_MIN_DURATION,
                     max_duration: float = 10.0) -> SteadyState:
        """Analysis over the last part of the run (default: the last 20 %, at least 1 s and at
        most 10 s, never before the last impulse has ended).

        Raises
        ------
        ParameterError
            If the run, or its part after the last impulse, is shorter than ``min_duration``
            [s]: the window never shrinks below it (the message names ``t_end``).
        """
        t0, t1 = float(self.t[0]), float(self.t[-1])
        span = t1 - t0
        slack = 1e-9 * max(1.0, abs(t1))
        if span < min_duration - slack:
            raise ParameterError(
                f"the run covers {span:g} s, less than the analysis window of at least "
                f"{min_duration:g} s; make t_end (--t-end) at least {t0 + min_duration:g} s")
        dur = min(max(span * fraction, min_duration), max_duration, span)
        start = t1 - dur
        if self.impulses:
            last = max(i.t_end for i in self.impulses)
            if last > start:
                if t1 - last < min_duration - slack:
                    raise ParameterError(
                        f"the analysis window after the last impulse (it ends at {last:g} s) "
                        f"would be {max(t1 - last, 0.0):g} s, less than its minimum "
                        f"{min_duration:g} s; make t_end (--t-end) at least "
                        f"{last + min_duration:g} s")
                start = last
        return self.window(start, t1)

    # ---------------------------------------------------------------- I/O
    def summary(self) -> dict:
        """JSON-ready summary: operating point, steady state, solver statistics."""
        ss = self.steady_state()
        d = ss.to_dict()
        d.update({"model": self.model, "V": self.V, "Fz": self.Fz, "mu": self.params.mu,
                  "rho": self.params.rho, "t_end": float(self.t[-1]),
                  "impulses": to_jsonable(self.impulses), "stats": to_jsonable(self.stats)})
        return d

    @property
    def status(self) -> Status:
        """How the run ended: ``completed`` (reached its end time), ``interrupted`` (Ctrl-C:
        the samples computed so far) or ``failed`` (the integrator gave up; see
        ``stats.status`` for why)."""
        st = self.stats.status
        if st == "success":
            return Status.COMPLETED
        if st == "interrupted":
            return Status.INTERRUPTED
        return Status.FAILED

    @property
    def message(self) -> str:
        """One line on how the run ended and the time reached."""
        end = float(self.t[-1]) if self.t.size else 0.0
        if self.status is Status.COMPLETED:
            return f"completed to t = {end:g} s"
        return f"{self.stats.status} at t = {end:g} s"

    def check_loaded(self) -> None:
        """Consistency of a loaded run: the parts of the right types, t (N,) increasing and
        x (N, 7), all finite.

        Raises
        ------
        ValueError
            Naming the array at fault.
        """
        for name, tp in (("params", Parameters), ("stats", SimulationStats)):
            if not isinstance(getattr(self, name), tp):
                raise ValueError(f"{name} = {getattr(self, name)!r:.60} is not a "
                                 f"{tp.__name__}")
        if not (isinstance(self.impulses, tuple)
                and all(isinstance(i, Impulse) for i in self.impulses)):
            raise ValueError(f"impulses = {self.impulses!r:.60} is not a tuple of Impulse")
        if not isinstance(self.model, str):
            raise ValueError(f"model = {self.model!r:.60} is not a name")
        for name in ("V", "Fz"):
            as_real(getattr(self, name), name)
        if not (isinstance(self.t, np.ndarray) and isinstance(self.x, np.ndarray)):
            raise ValueError("t and x must be arrays")
        t, x = self.t, self.x
        if t.ndim != 1 or t.size < 1:
            raise ValueError(f"t must be a non-empty 1-d array of times, got shape {t.shape}")
        if x.shape != (t.size, 7):
            raise ValueError(f"x must have shape ({t.size}, 7) to match t, got {x.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
            raise ValueError("t and x must be finite (the file holds NaN or inf samples)")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise ValueError("t must increase")
        if not (math.isfinite(self.V) and self.V > 0 and math.isfinite(self.Fz)
                and self.Fz >= 0):
            raise ValueError(f"V = {self.V!r} m/s and Fz = {self.Fz!r} N must be finite, "
                             "V > 0 and Fz >= 0")

