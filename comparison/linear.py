"""Linear frequencies and damping of straight rolling: reduced model against multibody."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from reduced_model import Parameters, linear_analysis

from .configs import Configuration
from .metrics import Metric, tolerance

__all__ = ["ModePair", "compare_linear"]


@dataclass(frozen=True)
class ModePair:
    """One oscillatory mode of straight rolling in both models at one operating point.

    Attributes
    ----------
    mu, V, Fz : float
        Side-stay angle [deg], velocity [m/s], vertical force [N].
    configuration : str
        Multibody configuration.
    dof : str
        Dominant DoF in the reduced model.
    s_reduced, s_multibody : complex
        Eigenvalues [1/s].
    """

    mu: float
    V: float
    Fz: float
    configuration: str
    dof: str
    s_reduced: complex
    s_multibody: complex

    @property
    def freq_rel_diff(self) -> float:
        """Relative difference of the frequencies |Im s|."""
        a, b = abs(self.s_reduced.imag), abs(self.s_multibody.imag)
        return abs(a - b) / max(a, b)

    @property
    def growth_diff(self) -> float:
        """Difference of the growth rates Re s, relative to |s| of the reduced model."""
        return abs(self.s_reduced.real - self.s_multibody.real) / abs(self.s_reduced)


def _pairs(params: Parameters, V: float, Fz: float, backend, cfg: Configuration
           ) -> list[ModePair]:
    red = linear_analysis(params, V, Fz).oscillatory_modes()
    mb = backend.linear(params, V, Fz).oscillatory_modes()
    if not red or not mb:
        return []
    sr = np.array([m.eigenvalue for m in red])
    sm = np.array([m.eigenvalue for m in mb])
    cost = np.abs(sr[:, None] - sm[None, :]) / np.abs(sr)[:, None]
    rows, cols = linear_sum_assignment(cost)
    return [ModePair(mu=params.mu, V=V, Fz=Fz, configuration=cfg.name,
                     dof=red[i].dominant_dof, s_reduced=complex(sr[i]),
                     s_multibody=complex(sm[j])) for i, j in zip(rows, cols)]


def compare_linear(params: Parameters, V_grid: Sequence[float], Fz_grid: Sequence[float],
                   cfg: Configuration, backend) -> tuple[list[Metric], list[ModePair]]:
    """Modes of straight rolling on the grid V_grid x Fz_grid [m/s x N] in both models.

    Returns the worst-case metrics (frequency and growth rate, per dominant DoF) and every
    matched mode pair (for the deviation plot).
    """
    pairs: list[ModePair] = []
    for V in V_grid:
        for Fz in Fz_grid:
            pairs.extend(_pairs(params, float(V), float(Fz), backend, cfg))
    metrics = []
    mu = params.mu
    for dof in ("psi", "delta", "beta"):
        sel = [p for p in pairs if p.dof == dof]
        if not sel:
            continue
        worst = max(sel, key=lambda p: p.freq_rel_diff)
        metrics.append(Metric.make(
            f"linear/mu={mu:g}/{dof}/frequency", "linear", cfg.name,
            abs(worst.s_reduced.imag) / (2 * math.pi), abs(worst.s_multibody.imag) / (2 * math.pi),
            "Hz", cfg.checked, tolerance("freq", mu), difference=worst.freq_rel_diff,
            note=f"largest relative difference over {len(sel)} {dof}-dominated modes, at "
                 f"V = {worst.V:g} m/s, Fz = {worst.Fz:g} N"))
        worst = max(sel, key=lambda p: p.growth_diff)
        metrics.append(Metric.make(
            f"linear/mu={mu:g}/{dof}/growth_rate", "linear", cfg.name, worst.s_reduced.real,
            worst.s_multibody.real, "1/s", cfg.checked, tolerance("growth", mu),
            difference=worst.growth_diff,
            note=f"largest |Re s difference| / |s| over {len(sel)} {dof}-dominated modes, at "
                 f"V = {worst.V:g} m/s, Fz = {worst.Fz:g} N"))
    return metrics, pairs
