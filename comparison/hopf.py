"""Hopf points of straight rolling in V: reduced model against multibody."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from reduced_model import Parameters
from reduced_model.bifurcation import hopf_points

from .configs import Configuration
from .metrics import Metric, tolerance

__all__ = ["HopfPair", "compare_hopf"]


@dataclass(frozen=True)
class HopfPair:
    """A Hopf point in both models (nan where one model has none)."""

    mu: float
    Fz: float
    configuration: str
    v_reduced: float
    v_multibody: float
    freq_reduced: float
    freq_multibody: float
    family: str


def compare_hopf(params: Parameters, Fz: float, cfg: Configuration, backend,
                 v_min: float = 0.05, v_max: float = 350.0
                 ) -> tuple[list[Metric], list[HopfPair]]:
    """Hopf points in V over [v_min, v_max] at Fz [N], matched by velocity and frequency."""
    red = hopf_points(params, Fz, v_min, v_max).hopf
    mb = backend.hopf(params, Fz, v_min, v_max)
    mu = params.mu
    pairs: list[HopfPair] = []
    used_m: set[int] = set()
    if red and mb:
        vr = np.array([h.param for h in red])
        fr = np.array([h.freq_hz for h in red])
        vm = np.array([h["v"] for h in mb])
        fm = np.array([h["freq_hz"] for h in mb])
        cost = (np.abs(vr[:, None] - vm[None, :]) / np.maximum(vr[:, None], 1.0)
                + np.abs(fr[:, None] - fm[None, :]) / fr[:, None])
        rows, cols = linear_sum_assignment(cost)
        for i, j in zip(rows, cols):
            if cost[i, j] > 1.0:
                continue
            used_m.add(int(j))
            pairs.append(HopfPair(mu, Fz, cfg.name, float(vr[i]), float(vm[j]), float(fr[i]),
                                  float(fm[j]), red[i].mode_family))
    matched_r = {p.v_reduced for p in pairs}
    for h in red:
        if h.param not in matched_r:
            pairs.append(HopfPair(mu, Fz, cfg.name, h.param, math.nan, h.freq_hz, math.nan,
                                  h.mode_family))
    for j, h in enumerate(mb):
        if j not in used_m:
            pairs.append(HopfPair(mu, Fz, cfg.name, math.nan, h["v"], math.nan, h["freq_hz"],
                                  h["dominant_dof"]))
    pairs.sort(key=lambda p: p.v_reduced if math.isfinite(p.v_reduced) else p.v_multibody)
    metrics = []
    for k, p in enumerate(pairs):
        tag = f"hopf/mu={mu:g}/Fz={Fz:g}/H{k + 1}({p.family})"
        metrics.append(Metric.make(f"{tag}/V", "hopf", cfg.name, p.v_reduced, p.v_multibody,
                                   "m/s", cfg.checked, tolerance("hopf_v", mu),
                                   note="velocity of the Hopf point"
                                        + ("" if math.isfinite(p.v_reduced + p.v_multibody)
                                           else " (present in one model only)")))
        if math.isfinite(p.freq_reduced + p.freq_multibody):
            metrics.append(Metric.make(f"{tag}/frequency", "hopf", cfg.name, p.freq_reduced,
                                       p.freq_multibody, "Hz", cfg.checked,
                                       tolerance("hopf_freq", mu),
                                       note="frequency of the critical pair"))
    return metrics, pairs
