"""Eigenvalues of straight rolling on a (V, Fz) grid: every model against the Lagrangian
variant of the reduced equations."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from reduced_model import Parameters, linear_analysis

from .configs import Configuration, paper_parameters, reference_parameters
from .metrics import PAPER_MODEL, Metric
from .words import fz_words

__all__ = ["ModePair", "compare_linear"]


@dataclass(frozen=True)
class ModePair:
    """One oscillatory mode of straight rolling in the reference and in a compared model.

    Attributes
    ----------
    mu, V, Fz : float
        Side-stay angle [deg], velocity [m/s], vertical force [N].
    model : str
        The compared model ("paper's equations", 'multibody matched', ...).
    dominant_dof : str
        Dominant DoF (the shimmy type) of the mode in the reference.
    s_reference, s_value : complex
        Eigenvalues [1/s].
    delta_eq : float
        In-plane deflection delta of straight rolling in the reference [rad] (the small
        parameter of the model-form difference).
    """

    mu: float
    V: float
    Fz: float
    model: str
    dominant_dof: str
    s_reference: complex
    s_value: complex
    delta_eq: float

    @property
    def rel_diff(self) -> float:
        """|s_value - s_reference| / |s_reference|."""
        return abs(self.s_value - self.s_reference) / abs(self.s_reference)


def _pairs(ref, other, mu: float, V: float, Fz: float, model: str) -> list[ModePair]:
    red = ref.oscillatory_modes()
    cmp_ = other.oscillatory_modes()
    if not red or not cmp_:
        return []
    sr = np.array([m.eigenvalue for m in red])
    sm = np.array([m.eigenvalue for m in cmp_])
    cost = np.abs(sr[:, None] - sm[None, :]) / np.abs(sr)[:, None]
    rows, cols = linear_sum_assignment(cost)
    d = float(ref.equilibrium.x[1])
    return [ModePair(mu=mu, V=V, Fz=Fz, model=model, dominant_dof=red[i].dominant_dof,
                     s_reference=complex(sr[i]), s_value=complex(sm[j]), delta_eq=d)
            for i, j in zip(rows, cols)]


def compare_linear(mu: float, V_grid: Sequence[float], Fz_grid: Sequence[float],
                   configurations: Sequence[Configuration], backends: Mapping[str, object],
                   base: Parameters | None = None) -> tuple[list[Metric], list[ModePair]]:
    """Modes of straight rolling on V_grid x Fz_grid [m/s x N] at side-stay angle mu [deg].

    For each model - the paper's equations and every multibody configuration - and each
    dominant DoF of the reference's modes, the metric is the largest |s - s_ref| / |s_ref|
    over the grid (checked for the matched multibody configuration; model-form, with the
    |delta| of straight rolling at the worst point as its O(delta) estimate, for the paper's
    equations; sensitivities otherwise). ``base``: the parameters other than mu (default
    Table 1). Returns the metrics and every mode pair.
    """
    ref_p, paper_p = reference_parameters(mu, base), paper_parameters(mu, base)
    pairs: list[ModePair] = []
    for V in V_grid:
        for Fz in Fz_grid:
            V, Fz = float(V), float(Fz)
            ref = linear_analysis(ref_p, V, Fz)
            pairs += _pairs(ref, linear_analysis(paper_p, V, Fz), mu, V, Fz, PAPER_MODEL)
            for cfg in configurations:
                pairs += _pairs(ref, backends[cfg.name].linear(paper_p, V, Fz), mu, V, Fz,
                                cfg.model)
    models = [(PAPER_MODEL, "model-form")] + [(c.model, c.metric_class) for c in configurations]
    metrics = []
    for model, kind in models:
        for dof in ("psi", "delta", "beta"):
            sel = [p for p in pairs if p.model == model and p.dominant_dof == dof]
            if not sel:
                continue
            w = max(sel, key=lambda p: p.rel_diff)
            est = abs(w.delta_eq) if kind == "model-form" else None
            metrics.append(Metric.make(
                f"linear/mu={mu:g}/{dof}/eigenvalue/{model}",
                f"{dof}-dominated modes, mu {mu:g} deg: eigenvalue",
                "linear", kind, model, w.s_reference.real, w.s_value.real, "1/s",
                quantity="eigenvalue", difference=w.rel_diff, estimate=est,
                reference_im=w.s_reference.imag, value_im=w.s_value.imag,
                note=f"largest |s - s_ref| / |s_ref| over {len(sel)} {dof}-dominated modes of "
                     f"the grid, at V = {w.V:g} m/s, {fz_words(w.Fz)}"
                     + ("; estimate |delta| of straight rolling there" if est is not None
                        else "")))
    return metrics, pairs
