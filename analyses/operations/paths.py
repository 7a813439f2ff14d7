"""Operating paths in the (V, Fz) plane: take-off and landing runs, lines, and tables.

A take-off run starts at low speed under the static load on the gear and ends at the take-off
(rotation) speed with the gear unloaded; a landing runs the other way (section 5 of Howcroft
et al. 2013). Both are modelled with a lift that grows with the square of the speed,

    Fz(V) = Fz_static (1 - (V / V_ref)^2),       0 < V <= V_ref,

where ``V_ref`` is the rotation speed V_R (take-off) or the touchdown speed V_TD (landing): the
wing carries the whole weight at V_ref, so the gear is unloaded there. A measured path can be
given instead as a table of (V, Fz) points (CSV).

Every path is parameterised by its arc length ``s`` in [0, L]: the chord length of its node
polyline in the metric ds^2 = dV^2 + (dFz / FZ_SCALE)^2 with FZ_SCALE = 1e4 N per m/s, so s
is in m/s (a horizontal path has s = V - V_start; on a take-off run of a 4e5 N static load
the load term weighs as much as the speed term where the curve is steepest). V(s) and Fz(s)
are shape-preserving cubic (PCHIP) interpolants of the nodes (or piecewise linear), so they
never overshoot the data (Fz stays >= 0, V > 0) and have continuous first derivatives, which
the continuation along the path needs. The scale matters for the continuation: its
arclength weighs the parameter s against the orbit states as V is weighed in the
one-parameter diagrams.
"""

from __future__ import annotations

import csv
import functools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar
from pathlib import Path

import numpy as np

from continuation.checks import as_real
from gear.parameters import current_envelope
from reduced_model.errors import ParameterError
from reduced_model.io import Saved, atomic_write_text

__all__ = [
    "FZ_SCALE",
    "V_START_DEFAULT",
    "V_TAXI_DEFAULT",
    "OperatingPath",
    "landing_path",
    "line_path",
    "load_path_csv",
    "MAX_PATH_ROWS",
    "table_path",
    "takeoff_path",
]

#: Lowest speed of a generated take-off run [m/s]: the model is singular at V = 0 (tyre terms
#: c_lambda / V and V / L); at 1 m/s (3.6 km/h) the aircraft is just rolling away.
V_START_DEFAULT = 1.0
#: Speed at which a generated landing run ends [m/s]: 10 m/s (36 km/h) is a typical runway
#: exit / taxi speed.
V_TAXI_DEFAULT = 10.0
#: Weight of the load in the arc length [N per m/s]: ds^2 = dV^2 + (dFz / FZ_SCALE)^2.
FZ_SCALE = 1e4
#: Largest extrapolation beyond the ends of a path, as a fraction of its length, that a
#: continuation step may evaluate (the path is extended along its end tangents).
S_MARGIN = 0.05


@dataclass(frozen=True)
class OperatingPath(Saved):
    """A path in the (V, Fz) plane parameterised by its arc length s in [0, length] [m/s].

    Attributes
    ----------
    V : ndarray (M,)
        Forward velocity at the nodes [m/s] (> 0), in the order the path is travelled.
    Fz : ndarray (M,)
        Vertical force on the gear at the nodes [N] (>= 0).
    origin : str
        Where the path comes from: 'takeoff', 'landing', 'line' or 'table' (``kind``
        before: read from old files, and a read-only alias for one release).
    description : str
        One line saying what the path is (model and inputs).
    inputs : dict
        The model inputs (static load [N], reference speed [m/s], ...), for the record.
    interpolation : str
        'pchip' (shape-preserving cubic, default) or 'linear'.

    Notes
    -----
    ``s_nodes`` (arc length of the nodes [m/s]: 0 at the first, ``length`` at the last; the
    chord length in the metric ds^2 = dV^2 + (dFz / FZ_SCALE)^2) and ``length`` (of the whole
    path [m/s]) are derived from the nodes.
    """

    V: np.ndarray
    Fz: np.ndarray
    _renamed_fields: ClassVar[dict[str, str]] = {"kind": "origin"}

    origin: str = "table"
    description: str = ""
    inputs: dict = field(default_factory=dict)
    interpolation: str = "pchip"

    def __post_init__(self) -> None:
        for name in ("V", "Fz"):
            kind = np.asarray(getattr(self, name)).dtype.kind
            if kind not in "iuf":
                raise ParameterError(f"path {name} = {getattr(self, name)!r:.60} is not an "
                                     "array of numbers")
        V = np.asarray(self.V, dtype=float).ravel()
        Fz = np.asarray(self.Fz, dtype=float).ravel()
        if V.size != Fz.size:
            raise ParameterError(f"path: {V.size} values of V but {Fz.size} of Fz")
        if V.size < 2:
            raise ParameterError("path: at least two (V, Fz) points are needed")
        for i, (v, f) in enumerate(zip(V, Fz)):
            if not (math.isfinite(v) and v > 0.0):
                raise ParameterError(f"path point {i}: V = {v!r} m/s is outside the allowed "
                                     "range (0, inf) m/s")
            if not (math.isfinite(f) and f >= 0.0):
                raise ParameterError(f"path point {i}: Fz = {f!r} N is outside the allowed "
                                     "range [0, inf) N")
        if self.interpolation not in ("pchip", "linear"):
            raise ParameterError(f"path interpolation {self.interpolation!r}: choose 'pchip' "
                                 "or 'linear'")
        seg = np.hypot(np.diff(V), np.diff(Fz) / FZ_SCALE)
        keep = np.concatenate([[True], seg > 1e-9])      # drop repeated points
        V, Fz = V[keep], Fz[keep]
        seg = seg[seg > 1e-9]
        if V.size < 2:
            raise ParameterError("path: all points coincide; a path needs two distinct points")
        object.__setattr__(self, "V", V)
        object.__setattr__(self, "Fz", Fz)

    @functools.cached_property
    def s_nodes(self) -> np.ndarray:
        """Arc length of the nodes [m/s] (0 at the first node)."""
        seg = np.hypot(np.diff(self.V), np.diff(self.Fz) / FZ_SCALE)
        return np.concatenate([[0.0], np.cumsum(seg)])

    @property
    def kind(self) -> str:
        """Deprecated alias of :attr:`origin` (one release)."""
        return self.origin

    @property
    def length(self) -> float:
        """Arc length of the whole path [m/s]."""
        return float(self.s_nodes[-1])

    # ------------------------------------------------------------------ evaluation
    @functools.cached_property
    def _interp(self):
        from scipy.interpolate import PchipInterpolator, make_interp_spline

        if self.interpolation == "linear" or self.V.size == 2:
            iv = make_interp_spline(self.s_nodes, self.V, k=1)
            ifz = make_interp_spline(self.s_nodes, self.Fz, k=1)
        else:
            iv = PchipInterpolator(self.s_nodes, self.V)
            ifz = PchipInterpolator(self.s_nodes, self.Fz)
        div, difz = iv.derivative(), ifz.derivative()
        L = self.length
        ends = (float(div(0.0)), float(difz(0.0)), float(div(L)), float(difz(L)))
        return iv, ifz, div, difz, ends

    def at(self, s: float) -> tuple[float, float, float, float]:
        """(V [m/s], Fz [N], dV/ds [1], dFz/ds [N s/m]) at arc length s [m/s].

        Beyond the ends (up to :data:`S_MARGIN` of the length outside [0, length], as a
        continuation step may evaluate) the path is extended along its end tangents.

        Raises
        ------
        ParameterError
            If s is not finite or too far outside [0, length].
        """
        s = float(s)
        L = self.length
        m = S_MARGIN * L
        if not (math.isfinite(s) and -m <= s <= L + m):
            raise ParameterError(f"path arc length s = {s!r} m/s is outside the allowed range "
                                 f"[{-m:.4g}, {L + m:.4g}] m/s (the path is s in [0, {L:.6g}])")
        iv, ifz, div, difz, ends = self._interp
        if s < 0.0:
            V, Fz, dV, dFz = (float(self.V[0]) + s * ends[0], float(self.Fz[0]) + s * ends[1],
                              ends[0], ends[1])
        elif s > L:
            d = s - L
            V, Fz, dV, dFz = (float(self.V[-1]) + d * ends[2],
                              float(self.Fz[-1]) + d * ends[3], ends[2], ends[3])
        else:
            V, Fz, dV, dFz = float(iv(s)), float(ifz(s)), float(div(s)), float(difz(s))
            # the ends exactly (an unloaded end stays at Fz = 0, not at round-off)
            if s <= 1e-12 * L:
                V, Fz = float(self.V[0]), float(self.Fz[0])
            elif s >= L * (1 - 1e-12):
                V, Fz = float(self.V[-1]), float(self.Fz[-1])
        # the load of an unloaded end (take-off, touchdown) stays 0, also in round-off and in
        # the extension along the end tangent
        if Fz < 0.0:
            Fz, dFz = 0.0, 0.0
        return V, Fz, dV, dFz

    def evaluate(self, s: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """V [m/s] and Fz [N] at arc lengths s [m/s] (array)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        out = np.array([self.at(x)[:2] for x in s])
        return out[:, 0], out[:, 1]

    def sample(self, n: int = 400) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s [m/s], V [m/s], Fz [N]) at n points evenly spaced in s (for plots)."""
        s = np.linspace(0.0, self.length, int(n))
        V, Fz = self.evaluate(s)
        return s, V, Fz

    @property
    def v_range(self) -> tuple[float, float]:
        """Smallest and largest V of the nodes [m/s]."""
        return float(np.min(self.V)), float(np.max(self.V))

    @property
    def fz_range(self) -> tuple[float, float]:
        """Smallest and largest Fz of the nodes [N]."""
        return float(np.min(self.Fz)), float(np.max(self.Fz))

    @property
    def v_monotone(self) -> bool:
        """Does V change monotonically along the path (then V labels every point)?"""
        d = np.diff(self.V)
        return bool(np.all(d >= 0) or np.all(d <= 0))

    # ------------------------------------------------------------------ I/O
    def to_csv(self, path: str | Path) -> None:
        """Write the nodes as CSV with header ``V_mps,Fz_N`` (atomically)."""
        lines = ["V_mps,Fz_N"] + [f"{v:.10g},{f:.10g}" for v, f in zip(self.V, self.Fz)]
        atomic_write_text(Path(path), "\n".join(lines) + "\n")


# ---------------------------------------------------------------------- generated paths
def _check_positive(name: str, value: float, unit: str) -> float:
    """A real number > 0 (bool and strings refused) inside the operating envelope's range of
    its quantity (``unit`` m/s: V, N: Fz)."""
    v = as_real(value, name, f"(0, inf) {unit}")
    if not v > 0:
        raise ParameterError(f"{name} = {value!r} {unit} is outside the allowed range "
                             f"(0, inf) {unit}")
    env = current_envelope()
    if env is not None:
        env.check(v if unit == "m/s" else env.v_min, v if unit == "N" else env.fz_min,
                  what=f"{name}: ")
    return v


def _check_points(V: Sequence[float], Fz: Sequence[float]) -> None:
    """Every (V, Fz) point of a table or line inside the operating envelope."""
    env = current_envelope()
    if env is None:
        return
    for i, (v, f) in enumerate(zip(np.asarray(V, float).ravel(), np.asarray(Fz, float).ravel())):
        env.check(float(v), float(f), what=f"path point {i}: ")


def _lift_curve(static_load: float, v_ref: float, v_lo: float, n: int
                ) -> tuple[np.ndarray, np.ndarray]:
    """Nodes of Fz = static_load (1 - (V / v_ref)^2) on [v_lo, v_ref], evenly spaced in the
    arc length."""
    Vf = np.linspace(v_lo, v_ref, 4001)
    Ff = static_load * (1.0 - (Vf / v_ref) ** 2)
    Ff[-1] = 0.0
    seg = np.hypot(np.diff(Vf), np.diff(Ff) / FZ_SCALE)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    V = np.interp(np.linspace(0.0, s[-1], n), s, Vf)
    V[0], V[-1] = v_lo, v_ref
    Fz = np.maximum(static_load * (1.0 - (V / v_ref) ** 2), 0.0)
    Fz[-1] = 0.0
    return V, Fz


def takeoff_path(static_load: float, v_rotation: float, *, v_start: float = V_START_DEFAULT,
                 n_nodes: int = 401) -> OperatingPath:
    """A take-off run: Fz = Fz_static (1 - (V / V_R)^2) from V = v_start up to V = V_R.

    Parameters
    ----------
    static_load : float
        Vertical force on this gear at rest [N] (its share of the aircraft weight).
    v_rotation : float
        Rotation (take-off) speed V_R [m/s]: the gear is unloaded there.
    v_start : float
        Speed at which the analysis starts [m/s] (default 1; must be below V_R).
    n_nodes : int
        Nodes of the interpolated path (default 401: the interpolation error of Fz is then
        below 2e-7 of the static load).
    """
    fz0 = _check_positive("static load", static_load, "N")
    vr = _check_positive("rotation speed V_R", v_rotation, "m/s")
    v0 = _check_positive("start speed", v_start, "m/s")
    if v0 >= vr:
        raise ParameterError(f"start speed {v0:g} m/s must be below the rotation speed "
                             f"V_R = {vr:g} m/s")
    V, Fz = _lift_curve(fz0, vr, v0, max(int(n_nodes), 8))
    return OperatingPath(V=V, Fz=Fz, origin="takeoff",
                         description=f"take-off: Fz = {fz0:g} N (1 - (V / {vr:g} m/s)^2), "
                                     f"V from {v0:g} to {vr:g} m/s",
                         inputs={"static_load_N": fz0, "v_rotation_mps": vr,
                                 "v_start_mps": v0})


def landing_path(static_load: float, v_touchdown: float, *, v_taxi: float = V_TAXI_DEFAULT,
                 n_nodes: int = 401) -> OperatingPath:
    """A landing run: Fz = Fz_static (1 - (V / V_TD)^2) from touchdown at V_TD down to v_taxi.

    Parameters
    ----------
    static_load : float
        Vertical force on this gear at rest [N].
    v_touchdown : float
        Touchdown speed V_TD [m/s]: the wing still carries the weight, the gear is unloaded.
    v_taxi : float
        Speed at which the run ends [m/s] (default 10; must be below V_TD).
    n_nodes : int
        Nodes of the interpolated path (default 401).
    """
    fz0 = _check_positive("static load", static_load, "N")
    vtd = _check_positive("touchdown speed V_TD", v_touchdown, "m/s")
    vt = _check_positive("taxi speed", v_taxi, "m/s")
    if vt >= vtd:
        raise ParameterError(f"taxi speed {vt:g} m/s must be below the touchdown speed "
                             f"V_TD = {vtd:g} m/s")
    V, Fz = _lift_curve(fz0, vtd, vt, max(int(n_nodes), 8))
    return OperatingPath(V=V[::-1].copy(), Fz=Fz[::-1].copy(), origin="landing",
                         description=f"landing: Fz = {fz0:g} N (1 - (V / {vtd:g} m/s)^2), "
                                     f"V from {vtd:g} down to {vt:g} m/s",
                         inputs={"static_load_N": fz0, "v_touchdown_mps": vtd,
                                 "v_taxi_mps": vt})


def line_path(v_start: float, v_end: float, fz_start: float,
              fz_end: float | None = None) -> OperatingPath:
    """A straight path from (v_start, fz_start) to (v_end, fz_end) [m/s, N] (constant Fz if
    ``fz_end`` is omitted)."""
    fz_end = fz_start if fz_end is None else fz_end
    for name, value, unit in (("v_start", v_start, "m/s"), ("v_end", v_end, "m/s"),
                              ("fz_start", fz_start, "N"), ("fz_end", fz_end, "N")):
        as_real(value, name, f"[0, inf) {unit}")
    _check_points([v_start, v_end], [fz_start, fz_end])
    return OperatingPath(V=np.array([v_start, v_end], float),
                         Fz=np.array([fz_start, fz_end], float), origin="line",
                         description=f"line from (V, Fz) = ({v_start:g} m/s, {fz_start:g} N) "
                                     f"to ({v_end:g} m/s, {fz_end:g} N)",
                         inputs={"v_start_mps": float(v_start), "v_end_mps": float(v_end),
                                 "fz_start_N": float(fz_start), "fz_end_N": float(fz_end)},
                         interpolation="linear")


def table_path(V: Sequence[float], Fz: Sequence[float], *, description: str = "table",
               interpolation: str = "pchip") -> OperatingPath:
    """A path through given (V [m/s], Fz [N]) points, in the order given (each inside the
    operating envelope)."""
    path = OperatingPath(V=np.asarray(V), Fz=np.asarray(Fz), origin="table",
                         description=description, inputs={"n_points": len(V)},
                         interpolation=interpolation)
    _check_points(path.V, path.Fz)
    return path


#: Most rows a path table may have (a take-off run needs a few hundred nodes; thin longer
#: recordings before analysing them).
MAX_PATH_ROWS = 10_000
#: Units a CSV header may give, with their factor to m/s and N.
V_UNITS = {"m/s": 1.0, "mps": 1.0, "ms": 1.0, "km/h": 1 / 3.6, "kmh": 1 / 3.6, "kph": 1 / 3.6,
           "kt": 0.514444, "kts": 0.514444, "kn": 0.514444, "knots": 0.514444}
FZ_UNITS = {"n": 1.0, "kn": 1e3}
_V_NAMES = ("v", "velocity", "speed")
_FZ_NAMES = ("fz", "load")
_HEADER_CELL = re.compile(r"^(?P<name>[A-Za-z]+)(?:[\s_]*(?:\[(?P<u1>[^\]]*)\]|\((?P<u2>[^)]*)\)"
                          r"|(?P<u3>[A-Za-z/]+)))?$")


def _header_columns(cells: list[str], where: str) -> tuple[int, float, int, float]:
    """Columns and unit factors of V and Fz named by a header row, or ParameterError."""
    found: dict[str, tuple[int, float]] = {}
    for i, cell in enumerate(cells):
        m = _HEADER_CELL.match(cell.strip())
        if not m:
            continue
        name = m["name"].lower()
        unit = (m["u1"] or m["u2"] or m["u3"] or "").strip()
        if name in _V_NAMES:
            key, units, default, shown = "V", V_UNITS, "m/s", "m/s (default), km/h or kt"
        elif name in _FZ_NAMES:
            key, units, default, shown = "Fz", FZ_UNITS, "N", "N (default) or kN"
        else:
            continue
        factor = units.get((unit or default).lower())
        if factor is None:
            raise ParameterError(f"{where}: column {cell.strip()!r} gives the unit {unit!r}; "
                                 f"{key} takes {shown}")
        if key in found:
            raise ParameterError(f"{where}: the header names two {key} columns")
        found[key] = (i, factor)
    if set(found) != {"V", "Fz"}:
        raise ParameterError(f"{where}: header {cells} names no V and Fz columns (write e.g. "
                             "V_mps,Fz_N or 'V [km/h]; Fz [kN]')")
    return found["V"][0], found["V"][1], found["Fz"][0], found["Fz"][1]


def load_path_csv(path: str | Path, *, interpolation: str = "pchip",
                  max_rows: int = MAX_PATH_ROWS) -> OperatingPath:
    """Read a path from a CSV file of (V, Fz) rows, in the order travelled.

    A header row names the columns: V (or velocity, speed) and Fz (or load), each with an
    optional unit - ``V_mps,Fz_N``, ``V [km/h]; Fz [kN]``, ``speed (kt), load (N)``; V takes
    m/s (default), km/h or kt, Fz takes N (default) or kN; other columns are ignored. Without a
    header the first two columns are V [m/s] and Fz [N]. Every point must lie inside the
    operating envelope (:func:`gear.parameters.current_envelope`), which catches
    swapped columns and wrong units. Lines starting with '#' are comments; commas, semicolons,
    tabs or spaces separate the columns.

    Parameters
    ----------
    path : path
        The CSV file (UTF-8).
    interpolation : str
        'pchip' or 'linear' (see :class:`OperatingPath`).
    max_rows : int
        Most data rows accepted (default :data:`MAX_PATH_ROWS`).

    Raises
    ------
    ParameterError
        One line naming the file (and the line) and the fault: unreadable, not UTF-8, no rows,
        a header without V and Fz or with an unknown unit, a value that is not a number, a
        point outside the envelope, too many rows.
    """
    p = Path(path)
    where = f"path file {str(p)!r}"
    try:
        raw = p.read_bytes()
    except IsADirectoryError:
        raise ParameterError(f"{where} is a directory, not a file") from None
    except OSError as exc:
        raise ParameterError(f"{where}: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{where} is not UTF-8 text (byte {exc.start}); save it as "
                             "UTF-8 CSV") from None
    rows: list[list[str]] = []
    lines: list[int] = []
    for k, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if "," in line or ";" in line or "\t" in line:
            delim = "," if "," in line else (";" if ";" in line else "\t")
            try:
                cells = [c.strip() for c in next(csv.reader([line], delimiter=delim))]
            except csv.Error as exc:
                raise ParameterError(f"{where} line {k}: {exc}") from None
        else:
            cells = line.split()
        rows.append(cells)
        lines.append(k)
        if len(rows) > max_rows + 1:
            raise ParameterError(f"{where} holds more than {max_rows} rows; thin the table (a "
                                 "take-off run is described well by a few hundred points)")
    if not rows:
        raise ParameterError(f"{where} holds no (V, Fz) rows")
    iv, ifz, fv, ffz = 0, 1, 1.0, 1.0

    def numeric(cells: list[str]) -> bool:
        try:
            [float(c) for c in cells[:2]]
            return True
        except ValueError:
            return False

    header = not numeric(rows[0])
    if header:
        iv, fv, ifz, ffz = _header_columns(rows[0], f"{where} line {lines[0]}")
        rows, lines = rows[1:], lines[1:]
    if not rows:
        raise ParameterError(f"{where} holds a header but no (V, Fz) rows")
    if len(rows) > max_rows:
        raise ParameterError(f"{where} holds {len(rows)} rows, more than {max_rows}; thin the "
                             "table (a take-off run is described well by a few hundred points)")
    env = current_envelope()
    hint = ("" if header else " (without a header the columns are read as V [m/s], Fz [N]: "
            "are they swapped? a header such as V_mps,Fz_N names them)")
    V, Fz = [], []
    for cells, k in zip(rows, lines):
        if len(cells) <= max(iv, ifz):
            raise ParameterError(f"{where} line {k}: expected V and Fz columns, got {cells}")
        try:
            v, f = float(cells[iv]) * fv, float(cells[ifz]) * ffz
        except ValueError:
            raise ParameterError(f"{where} line {k}: {cells} is not a pair of numbers "
                                 "(V [m/s], Fz [N])") from None
        if not (math.isfinite(v) and math.isfinite(f)):
            raise ParameterError(f"{where} line {k}: V = {v!r} m/s, Fz = {f!r} N must be "
                                 "finite")
        if env is not None:
            try:
                env.check(v, f)
            except ParameterError as exc:
                raise ParameterError(f"{where} line {k}: {exc}{hint}") from None
        V.append(v)
        Fz.append(f)
    try:
        return OperatingPath(V=np.array(V), Fz=np.array(Fz), origin="table",
                             description=f"table {p.name} ({len(V)} points)",
                             inputs={"file": str(p), "n_points": len(V)},
                             interpolation=interpolation)
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None
