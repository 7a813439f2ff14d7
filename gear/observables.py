"""What is measured on the gear, in either model: the observables and the units of tables.

A state x = (psi, delta, beta, psi', delta', beta', lambda) [rad, rad, rad, rad/s, rad/s,
rad/s, m] is shown as

* psi [deg] - the torsion angle;
* delta~ and beta~ [mm] - the in-plane and out-of-plane deflections of the strut bottom P_0
  (:meth:`gear.geometry.Geometry.deflections`), not the angles;
* lambda [mm] - the lateral tyre deflection.

Both models report these (the multibody model through the same geometry), so a branch of one
and a branch of the other are read in the same numbers.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .geometry import Geometry
from .parameters import Parameters

__all__ = ["OBSERVABLES", "gear_units", "table_units", "observables"]

#: The observables in table order, with their units.
OBSERVABLES: tuple[tuple[str, str], ...] = (("psi", "deg"), ("delta", "mm"), ("beta", "mm"),
                                            ("lambda", "mm"))

#: The numeric fields of :class:`Parameters`, in order.
_NUMERIC_FIELDS = tuple(f.name for f in dataclasses.fields(Parameters)
                        if f.type in (float, "float"))


def gear_units() -> dict[str, str]:
    """Units of the gear's parameters (V [m/s], Fz [N], Table 1) and observables (psi [deg];
    delta~, beta~, lambda [mm]; frequencies ``freq_hz`` [Hz]), for tables and CSV headers."""
    units = {"V": "m/s", "Fz": "N"}
    units.update({f: Parameters.unit(f) for f in _NUMERIC_FIELDS if Parameters.unit(f)})
    units.update(dict(OBSERVABLES))
    units.update({"freq_hz": "Hz", "freq": "Hz", "omega": "rad/s"})
    return units


def table_units(table: dict, **extra: str) -> dict[str, str]:
    """The unit of each column of a gear result's ``table`` (``to_csv`` heads them
    ``name [unit]``): :func:`gear_units` and periods in s, plus ``extra`` (column -> unit)."""
    from continuation.branch import column_units

    return column_units(table, {**gear_units(), **extra}, "s")


def observables(X: np.ndarray, geometry: Geometry) -> dict[str, np.ndarray]:
    """psi [deg], delta~ and beta~ [mm] (strut-bottom deflections), lambda [mm] of states
    X (N, 7) of a gear of this ``geometry``."""
    d, b = geometry.deflections(X[:, 1], X[:, 2])
    return {"psi": np.degrees(X[:, 0]), "delta": 1e3 * d, "beta": 1e3 * b,
            "lambda": 1e3 * X[:, 6]}
