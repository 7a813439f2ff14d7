"""Table 1 of Howcroft et al. (2013) as a validated, immutable parameter set.

Angles that describe the geometry (``mu``, ``rho``, ``phi0``) are given in degrees at the
interface and converted to radians inside (properties ``mu_rad``, ``rho_rad``, ``phi0_rad``).
The maximum slip angle ``alpha_m`` is kept in radians, exactly as Table 1 lists it.

Three string fields choose the model form where the paper's text admits more than one reading
(docs/model.md): ``psi_s``, ``beta_pivot`` and ``equations``. Their defaults are the readings the
project has always used; :data:`MODEL_FORM_CHOICES` lists the allowed values.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from continuation import ParameterError
from continuation.checks import as_real
from continuation.io import atomic_write_text, read_json_object

__all__ = ["Parameters", "validate_operating_point", "V_MIN_DEFAULT", "OperatingEnvelope",
           "OPERATING_ENVELOPE", "operating_envelope", "current_envelope",
           "MODEL_FORM_CHOICES"]

#: Default lower end of the forward velocity [m/s]. V -> 0 is singular (the c_lambda / V
#: tyre damping term and the V / L relaxation term), see docs/model.md.
V_MIN_DEFAULT = 0.05

# (lower, upper, lower_open, upper_open, unit) for every field; None = unbounded (every value
# must still be finite). The upper bounds that are not geometric are physical ones, far above
# Table 1 (lengths 8 to 30 times, k_alpha and k_lambda 100 to 5000 times, inertias, dampings
# and stiffnesses 10^3 to 10^5 times) and every study's range (the damper sizing goes to
# c_psi = 1e4), so that a typo such as c_psi = 1e308 is refused by name instead of overflowing.
# The freeplay's angles stay unbounded: a free angle wider than any motion is the spring
# switched off, which the model handles.
_RANGES: dict[str, tuple[float | None, float | None, bool, bool, str]] = {
    "rho": (-80.0, 80.0, False, False, "deg"),
    "mu": (-90.0, 90.0, False, False, "deg"),
    "e": (-1.0, 1.0, False, False, "m"),
    "phi0": (-30.0, 30.0, False, False, "deg"),
    "a": (0.0, 2.0, True, False, "m"),
    "L_delta": (0.0, 20.0, True, False, "m"),
    "L_beta": (0.0, 20.0, True, False, "m"),
    "I_psi": (0.0, 1e6, True, False, "kg m^2"),
    "I_delta": (0.0, 1e6, True, False, "kg m^2"),
    "I_beta": (0.0, 1e6, True, False, "kg m^2"),
    "c_psi": (0.0, 1e7, False, False, "N m s/rad"),
    "c_delta": (0.0, 1e7, False, False, "N m s/rad"),
    "c_beta": (0.0, 1e7, False, False, "N m s/rad"),
    "k_psi": (0.0, 1e10, True, False, "N m/rad"),
    "k_delta": (0.0, 1e10, True, False, "N m/rad"),
    "k_beta": (0.0, 1e10, True, False, "N m/rad"),
    "r": (0.0, 3.0, True, False, "m"),
    "h": (0.0, 6.0, True, False, "m"),
    "L": (0.0, 10.0, True, False, "m"),
    "k_t": (0.0, 1e10, True, False, "N/m"),
    "k_alpha": (0.0, 100.0, False, False, "m"),
    "k_lambda": (0.0, 10.0, False, False, "1/rad"),
    "c_lambda": (0.0, 1e7, False, False, "N m^2/rad"),
    "alpha_m": (0.0, math.pi / 2, True, True, "rad"),
    "freeplay_psi": (0.0, None, False, False, "deg"),
    "freeplay_smoothing": (0.0, None, False, False, "deg"),
}


def _fmt_range(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    return f"{left}{lo_s}, {hi_s}{right}"


def _check_range(name: str, value: Any, lo: float | None, hi: float | None,
                 lo_open: bool, hi_open: bool, unit: str, owner: str) -> float:
    """``float(value)`` if it is a real number in the range, else :class:`ParameterError`.

    Real numbers are Python and numpy ints and floats; bool and strings are refused with the
    message of :func:`continuation.checks.as_real`.
    """
    v = as_real(value, f"{owner}{name}", f"{_fmt_range(lo, hi, lo_open, hi_open)} {unit}",
                finite=False)
    bad = not math.isfinite(v)
    if not bad and lo is not None:
        bad = v <= lo if lo_open else v < lo
    if not bad and hi is not None:
        bad = v >= hi if hi_open else v > hi
    if bad:
        raise ParameterError(f"{owner}{name} = {value!r} {unit} is outside the allowed range "
                             f"{_fmt_range(lo, hi, lo_open, hi_open)} {unit}")
    return v


# ---------------------------------------------------------------------- model-form options
#: The model-form options: field -> allowed values, the default (today's reading) first.
#: ``psi_s``: angle of the wheel rotation about the strut in P_L, P_R, u_a and the rate in the
#: contact-front velocities - 'twist' = psi + beta sin p (and its rate), 'torsion' = psi (and
#: psi') as printed. ``beta_pivot``: the point the beta rotation turns P_0 about in the
#: deflection beta~ - 'P_beta' (the top of the strut, held by the airframe) or 'origin' (the
#: delta pivot, as the printed formula for P_0 has it). ``equations``: 'paper' = (2.1)-(2.3) and
#: (2.9) as printed, 'lagrangian' = Lagrange's equations of the same kinetic energy and springs
#: (docs/model.md, reading 14).
MODEL_FORM_CHOICES: dict[str, tuple[str, ...]] = {
    "psi_s": ("twist", "torsion"),
    "beta_pivot": ("P_beta", "origin"),
    "equations": ("paper", "lagrangian"),
}


def _check_choice(name: str, value: Any, owner: str) -> str:
    """``value`` if it is one of the allowed values of the option ``name``, else
    :class:`ParameterError` naming the field and the allowed values."""
    allowed = MODEL_FORM_CHOICES[name]
    if not isinstance(value, str) or value not in allowed:
        raise ParameterError(f"{owner}{name} = {value!r} is not an allowed choice; choose one "
                             f"of {', '.join(repr(a) for a in allowed)}")
    return value


def _check_model_form(prm: "Parameters") -> None:
    """Check the model-form options of ``prm`` and their combination."""
    for name in MODEL_FORM_CHOICES:
        _check_choice(name, getattr(prm, name), "Parameters.")
    if prm.equations == "lagrangian" and prm.psi_s != "twist":
        raise ParameterError(
            "Parameters.equations = 'lagrangian' needs psi_s = 'twist': its kinetic energy is "
            "that of wheels turned by psi + beta sin p, the angle the torsion spring acts on "
            "(with psi_s = 'torsion' the wheels and the spring would not turn by the same angle)")


@dataclass(frozen=True)
class Parameters:
    """Parameters of the dual-wheel main landing gear (Table 1 of the paper).

    Geometric parameters
    --------------------
    rho : float
        Inclination of the side-stay attachment point relative to the strut attachment [deg].
    mu : float
        Orientation of the attachment-point line in the (X, Y)-plane, from the Y-axis [deg];
        0 = side-stay perpendicular to the direction of travel, 90 = aligned with it.
    e : float
        Caster length: distance from the strut axis to the wheel-axle centre line [m].
    phi0 : float
        Static rake angle of the main strut from the vertical Z-axis [deg] (Table 1: 0.05236 rad).
    a : float
        Half track width: distance of each wheel from the axle centre [m].
    L_delta : float
        Radius of the in-plane deflection: height of the delta pivot P_delta above the axle [m].
    L_beta : float
        Gear length from the axle centre to the top of the main strut [m].

    Structural parameters
    ---------------------
    I_psi, I_delta, I_beta : float
        Torsional, in-plane and out-of-plane inertia [kg m^2].
    c_psi, c_delta, c_beta : float
        Torsional, in-plane and out-of-plane damping [N m s/rad].
    k_psi, k_delta, k_beta : float
        Torsional, in-plane and out-of-plane stiffness [N m/rad].

    Tyre parameters
    ---------------
    r : float
        Tyre radius [m].
    h : float
        Contact-patch length [m].
    L : float
        Relaxation length of the von Schlippe tyre model [m].
    k_t : float
        Vertical tyre stiffness [N/m].
    k_alpha : float
        Self-aligning coefficient [m] (moment per unit vertical load).
    k_lambda : float
        Lateral restoring coefficient [1/rad] (force per unit vertical load).
    c_lambda : float
        Tyre (contact-patch) rotational damping coefficient [N m^2/rad].
    alpha_m : float
        Maximum slip angle beyond which the self-aligning moment vanishes [rad].

    Freeplay of the torsion link (docs/freeplay.md)
    -----------------------------------------------
    freeplay_psi : float
        Half-width d >= 0 of the torsion link's free angle [deg]; 0 (default) is the paper's
        linear spring, bit for bit.
    freeplay_smoothing : float
        Smoothing eps >= 0 of the edges of the free angle [deg]: the restoring moment
        k_psi psi_s becomes k_psi s(psi_s), s(x) = ((x - d) + sqrt((x - d)^2 + eps^2)) / 2
        - ((-x - d) + sqrt((-x - d)^2 + eps^2)) / 2 (:func:`gear.freeplay.deadzone`).
        eps = 0 with d > 0 is the exact deadzone (simulation only: continuation needs eps > 0).

    Model-form options (strings; see :data:`MODEL_FORM_CHOICES` and docs/model.md)
    ---------------------------------------------------------------------------------
    psi_s : str
        'twist' (default): the wheels turn about the strut by psi + beta sin p, the deflection
        of the torsion spring, and the contact fronts move with its rate; 'torsion': by psi and
        with psi', as printed (reading 2).
    beta_pivot : str
        'P_beta' (default): the beta rotation turns the strut bottom P_0 about the top of the
        strut in the deflection beta~ (about L_beta cos p beta); 'origin': about the delta
        pivot, as the printed P_0 (about L_delta cos p beta). Output only (reading 10).
    equations : str
        'paper' (default): (2.1)-(2.3) and (2.9) as printed; 'lagrangian': Lagrange's equations
        of the kinetic energy I_psi w^2/2 + I_delta delta'^2/2 + I_beta cos^2 p beta'^2/2 with
        the twist rate w = psi' + (u_beta . u_psi + sin p) beta' and the same springs, dampers
        and tyre forces (reading 14). Needs psi_s = 'twist'.

    Notes
    -----
    The continuation parameters V (forward velocity, m/s) and Fz (vertical force, N) are not
    fields: they are the operating point, passed alongside a ``Parameters`` object. Only the
    float fields are numeric parameters of the continuation problem; the string fields are
    fixed choices.
    """

    rho: float = 0.0
    mu: float = 0.0
    e: float = 0.12
    phi0: float = 3.0
    a: float = 0.25
    L_delta: float = 0.75
    L_beta: float = 2.5
    I_psi: float = 100.0
    I_delta: float = 600.0
    I_beta: float = 750.0
    c_psi: float = 300.0
    c_delta: float = 300.0
    c_beta: float = 300.0
    k_psi: float = 3.8e5
    k_delta: float = 6.1e6
    k_beta: float = 5.5e6
    r: float = 0.362
    h: float = 0.1
    L: float = 0.3
    k_t: float = 7.0e5
    k_alpha: float = 1.0
    k_lambda: float = 0.002
    c_lambda: float = 570.0
    alpha_m: float = 0.1745
    freeplay_psi: float = 0.0
    freeplay_smoothing: float = 0.0
    psi_s: str = "twist"
    beta_pivot: str = "P_beta"
    equations: str = "paper"

    def __post_init__(self) -> None:
        _check_model_form(self)
        for f in fields(self):
            if f.name in MODEL_FORM_CHOICES:
                continue
            lo, hi, lo_open, hi_open, unit = _RANGES[f.name]
            v = _check_range(f.name, getattr(self, f.name), lo, hi, lo_open, hi_open, unit,
                             "Parameters.")
            object.__setattr__(self, f.name, v)
        if self.L_beta <= self.L_delta:
            raise ParameterError(
                f"Parameters.L_beta = {self.L_beta:g} m must exceed L_delta = {self.L_delta:g} m "
                "(the delta pivot lies between the axle and the top of the strut)")
        if self.h >= 2.0 * self.r:
            raise ParameterError(
                f"Parameters.h = {self.h:g} m must be shorter than the tyre diameter 2 r = "
                f"{2 * self.r:g} m")

    # ------------------------------------------------------------------ conversions
    @property
    def mu_rad(self) -> float:
        """Side-stay orientation angle mu [rad]."""
        return math.radians(self.mu)

    @property
    def rho_rad(self) -> float:
        """Attachment-point inclination rho [rad]."""
        return math.radians(self.rho)

    @property
    def phi0_rad(self) -> float:
        """Static rake angle phi0 [rad]."""
        return math.radians(self.phi0)

    @property
    def freeplay_psi_rad(self) -> float:
        """Half-width d of the torsion link's free angle [rad]."""
        return math.radians(self.freeplay_psi)

    @property
    def freeplay_smoothing_rad(self) -> float:
        """Smoothing eps of the freeplay's edges [rad]."""
        return math.radians(self.freeplay_smoothing)

    @property
    def has_freeplay(self) -> bool:
        """Whether the torsion spring is not the paper's linear one (d > 0 or eps > 0)."""
        return self.freeplay_psi != 0.0 or self.freeplay_smoothing != 0.0

    @property
    def uncoupled_frequencies_hz(self) -> dict[str, float]:
        """Uncoupled linear frequencies sqrt(k/I)/(2 pi) of psi, delta and beta [Hz]."""
        return {
            "psi": math.sqrt(self.k_psi / self.I_psi) / (2 * math.pi),
            "delta": math.sqrt(self.k_delta / self.I_delta) / (2 * math.pi),
            "beta": math.sqrt(self.k_beta / self.I_beta) / (2 * math.pi),
        }

    # ------------------------------------------------------------------ variants, I/O
    def replace(self, **changes: float | str) -> "Parameters":
        """Return a copy with some fields changed (validated like the original).

        Raises
        ------
        ParameterError
            If a name is not a field or a value is outside its allowed range.
        """
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise ParameterError(f"unknown parameter(s) {unknown}; known: "
                                 f"{[f.name for f in fields(self)]}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, float | str]:
        """All fields as a plain dict (angles in degrees, alpha_m in rad; the model-form
        options as their strings)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Parameters":
        """Build from a dict as written by :meth:`to_dict` (unknown keys are an error)."""
        unknown = sorted(set(data) - {f.name for f in fields(cls)})
        if unknown:
            raise ParameterError(f"unknown parameter(s) {unknown}")
        return cls(**data)

    def to_json(self) -> str:
        """JSON text of :meth:`to_dict`."""
        return json.dumps(self.to_dict(), indent=2)

    def save(self, path: str | Path) -> None:
        """Write the parameters to a JSON file (atomically)."""
        atomic_write_text(Path(path), self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> "Parameters":
        """Read parameters written by :meth:`save`.

        Raises
        ------
        ParameterError
            One line naming the file and the fault: missing, a directory, unreadable, not
            UTF-8, not JSON, not an object, unknown names or values out of range.
        """
        data = read_json_object(path, what="parameters file",
                                holds="an object of parameter names and values")
        where = f"parameters file {str(path)!r}"
        try:
            return cls.from_dict(data)
        except TypeError as exc:
            raise ParameterError(f"{where}: {exc}") from None

    @staticmethod
    def allowed_range(name: str) -> str:
        """Human-readable allowed range of a field, e.g. ``'[-90, 90] deg'`` (for a model-form
        option the allowed values, e.g. ``"one of 'twist', 'torsion'"``)."""
        if name in MODEL_FORM_CHOICES:
            return "one of " + ", ".join(repr(a) for a in MODEL_FORM_CHOICES[name])
        lo, hi, lo_open, hi_open, unit = _RANGES[name]
        return f"{_fmt_range(lo, hi, lo_open, hi_open)} {unit}"

    @staticmethod
    def unit(name: str) -> str:
        """The unit of a numeric field (e.g. ``'deg'`` for mu, ``'N m/rad'`` for k_psi);
        ``''`` for a model-form option or an unknown name."""
        entry = _RANGES.get(name)
        return entry[4] if entry else ""


def validate_operating_point(V: Any, Fz: Any, *, v_min: float = 0.0) -> tuple[float, float]:
    """Check the forward velocity and vertical force.

    Parameters
    ----------
    V : float
        Forward velocity [m/s]; must be finite and > ``v_min`` (and > 0: the tyre model has
        c_lambda / V and V / L terms), and inside the operating envelope.
    Fz : float
        Vertical force on the gear [N]; must be finite and >= 0, and inside the operating
        envelope.

    Returns
    -------
    (float, float)
        ``(V, Fz)`` as floats.

    Raises
    ------
    ParameterError
        Naming the offending quantity and its allowed range (with the envelope, unless
        :func:`operating_envelope` lifted it).

    Notes
    -----
    The envelope in force is :func:`current_envelope` (default :data:`OPERATING_ENVELOPE`:
    V in [0.05, 400] m/s, Fz in [0, 1e7] N).
    """
    v = _check_range("V", V, max(v_min, 0.0), None, True, False, "m/s", "")
    fz = _check_range("Fz", Fz, 0.0, None, False, False, "N", "")
    env = current_envelope()
    if env is not None:
        env.check(v, fz)
    return v, fz


@dataclass(frozen=True)
class OperatingEnvelope:
    """The physical operating envelope: the (V, Fz) rectangle where the model is meant to be
    used and every analysis accepts operating points.

    Attributes
    ----------
    v_min : float
        Lowest forward velocity [m/s] (default :data:`V_MIN_DEFAULT` = 0.05: the model is
        singular at V = 0, and below this round-off decides stability).
    v_max : float
        Highest forward velocity [m/s] (default 400, beyond any take-off or landing run).
    fz_min, fz_max : float
        Vertical force on the gear [N] (default 0 to 1e7, ten times the largest load of the
        paper's diagrams).
    """

    v_min: float = V_MIN_DEFAULT
    v_max: float = 400.0
    fz_min: float = 0.0
    fz_max: float = 1e7

    def __post_init__(self) -> None:
        for name in ("v_min", "v_max", "fz_min", "fz_max"):
            object.__setattr__(self, name, as_real(getattr(self, name),
                                                   f"OperatingEnvelope.{name}"))
        if not (0.0 < self.v_min < self.v_max and 0.0 <= self.fz_min < self.fz_max):
            raise ParameterError(f"operating envelope {self.describe()} is empty or includes "
                                 "V <= 0 or Fz < 0")

    def describe(self) -> str:
        """``'V in [0.05, 400] m/s, Fz in [0, 1e+07] N'``."""
        return (f"V in [{self.v_min:g}, {self.v_max:g}] m/s, Fz in [{self.fz_min:g}, "
                f"{self.fz_max:g}] N")

    def contains(self, V: float, Fz: float) -> bool:
        """Is (V [m/s], Fz [N]) inside (boundary included)?"""
        return self.v_min <= V <= self.v_max and self.fz_min <= Fz <= self.fz_max

    def check(self, V: float, Fz: float, *, what: str = "") -> None:
        """Raise :class:`ParameterError` with the envelope if (V, Fz) lies outside.

        Parameters
        ----------
        V, Fz : float
            Operating point [m/s], [N].
        what : str
            Prefix of the message (e.g. ``'path point 3: '``).
        """
        for name, x, lo, hi, unit in (("V", V, self.v_min, self.v_max, "m/s"),
                                      ("Fz", Fz, self.fz_min, self.fz_max, "N")):
            if not lo <= x <= hi:
                raise ParameterError(
                    f"{what}{name} = {x:g} {unit} is outside the operating envelope "
                    f"{self.describe()} (for research, lift it: --outside-envelope on the "
                    "command line, gear.parameters.operating_envelope(None) in Python)")


#: The default operating envelope (V in [0.05, 400] m/s, Fz in [0, 1e7] N).
OPERATING_ENVELOPE = OperatingEnvelope()
_ENVELOPES: list[OperatingEnvelope | None] = [OPERATING_ENVELOPE]


def current_envelope() -> OperatingEnvelope | None:
    """The envelope operating points are checked against (None: lifted)."""
    return _ENVELOPES[-1]


@contextlib.contextmanager
def operating_envelope(envelope: OperatingEnvelope | None) -> Iterator[None]:
    """Check operating points against ``envelope`` inside the ``with`` block (``None``
    lifts the envelope for research: only V > 0 and Fz >= 0, finite, remain).

    Examples
    --------
    >>> with operating_envelope(None):
    ...     linear_analysis(Parameters(), 600.0, 2e7)     # outside the default envelope
    """
    if envelope is not None and not isinstance(envelope, OperatingEnvelope):
        raise ParameterError(f"operating_envelope({envelope!r}): give an OperatingEnvelope "
                             "or None")
    _ENVELOPES.append(envelope)
    try:
        yield
    finally:
        _ENVELOPES.pop()
