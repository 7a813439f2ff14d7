"""Hopf points of straight rolling in V on Fz slices: every model against the Lagrangian
variant of the reduced equations."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from analyses.bifurcation import hopf_points
from continuation import HopfPoint
from reduced_model import Parameters, linear_analysis

from .configs import Configuration, paper_parameters, reference_parameters
from .metrics import PAPER_MODEL, Metric
from .words import fz_words, mu_words

__all__ = ["HopfPair", "compare_hopf", "match_points"]


@dataclass(frozen=True)
class HopfPair:
    """A Hopf point of the reference and the matching one of a compared model (nan where one
    model has none).

    Attributes
    ----------
    mu, Fz : float
        Side-stay angle [deg], vertical force [N].
    model : str
        The compared model.
    v_reference, v_value : float
        Velocities [m/s].
    freq_reference, freq_value : float
        Frequencies of the critical pair [Hz].
    family : str
        Mode family of the point (the reference's, or the compared model's if only it has the
        point).
    """

    mu: float
    Fz: float
    model: str
    v_reference: float
    v_value: float
    freq_reference: float
    freq_value: float
    family: str


def match_points(ref: Sequence[HopfPoint], other: Sequence[HopfPoint]
                 ) -> tuple[list[tuple[int, int]], list[int], list[int]]:
    """Pair two lists of Hopf points in V by velocity and frequency (minimum total relative
    distance; a pair further apart than 1 in that measure is no pair). Returns the pairs
    (i, j), the unmatched indices of ``ref`` and of ``other``."""
    if not ref or not other:
        return [], list(range(len(ref))), list(range(len(other)))
    vr = np.array([h.param for h in ref])
    fr = np.array([h.freq_hz for h in ref])
    vm = np.array([h.param for h in other])
    fm = np.array([h.freq_hz for h in other])
    cost = (np.abs(vr[:, None] - vm[None, :]) / np.maximum(vr[:, None], 1.0)
            + np.abs(fr[:, None] - fm[None, :]) / fr[:, None])
    rows, cols = linear_sum_assignment(cost)
    pairs = [(int(i), int(j)) for i, j in zip(rows, cols) if cost[i, j] <= 1.0]
    mi = {i for i, _ in pairs}
    mj = {j for _, j in pairs}
    return (pairs, [i for i in range(len(ref)) if i not in mi],
            [j for j in range(len(other)) if j not in mj])


def _first_order_shift(mu: float, h: HopfPoint, Fz: float, base: Parameters | None = None
                       ) -> tuple[float, float]:
    """First-order estimate of how far the paper's equations move a Hopf point of the
    reference, and the crossing speed.

    With J_l, J_p the Jacobians of straight rolling of the reference and of the paper's
    equations at the reference's Hopf point (V_h, Fz), J_l v = i omega v and w^H J_l = i omega
    w^H, the critical eigenvalue moves by ds = w^H (J_p - J_l) v / (w^H v), and the crossing
    by dV = -Re ds / (d Re s / dV). J_p - J_l holds exactly the O(delta) terms.

    Returns
    -------
    (|dV| / V_h, |d Re s / dV| [1/m])
    """
    Jl = linear_analysis(reference_parameters(mu, base), h.param, Fz).jacobian
    Jp = linear_analysis(paper_parameters(mu, base), h.param, Fz).jacobian
    ev, R = np.linalg.eig(Jl)
    i = int(np.argmin(np.abs(ev - 1j * h.omega)))
    evl, L = np.linalg.eig(Jl.conj().T)
    k = int(np.argmin(np.abs(evl + 1j * h.omega)))
    v, w = R[:, i], L[:, k]
    ds = (w.conj() @ (Jp - Jl) @ v) / (w.conj() @ v)
    p = reference_parameters(mu, base)
    dv = 1e-3 * max(h.param, 0.05)
    res = []
    for V in (h.param - dv, h.param + dv):
        e = linear_analysis(p, V, Fz).eigenvalues
        res.append(e[int(np.argmin(np.abs(e - 1j * h.omega)))].real)
    speed = abs(res[1] - res[0]) / (2 * dv)
    return (abs(ds.real) / (h.param * speed) if speed > 0 else math.inf), speed


def compare_hopf(mu: float, Fz: float, configurations: Sequence[Configuration],
                 backends: Mapping[str, object], v_min: float = 0.05, v_max: float = 350.0,
                 base: Parameters | None = None) -> tuple[list[Metric], list[HopfPair]]:
    """Hopf points in V over [v_min, v_max] [m/s] at Fz [N] and mu [deg]: velocity,
    frequency and first Lyapunov coefficient of every point, in every model.

    The model-form estimate of a velocity is the first-order shift that the O(delta) terms of
    the Jacobian give (:func:`_first_order_shift`: an O(delta) change of the eigenvalue moves
    a slowly crossing pair far); of a frequency, |delta| of straight rolling (the relative
    size of the neglected terms). The first Lyapunov coefficient has no such estimate (the
    O(delta) terms enter the cubic normal form at leading order). ``base``: the parameters
    other than mu (default Table 1).
    """
    ref_p, paper_p = reference_parameters(mu, base), paper_parameters(mu, base)
    ref = list(hopf_points(ref_p, Fz, v_min, v_max).hopf)
    models: list[tuple[str, str, list[HopfPoint]]] = [
        (PAPER_MODEL, "model-form", list(hopf_points(paper_p, Fz, v_min, v_max).hopf))]
    for cfg in configurations:
        models.append((cfg.model, cfg.metric_class,
                       list(hopf_points(paper_p, Fz, v_min, v_max,
                                        model=backends[cfg.name]).hopf)))
    metrics: list[Metric] = []
    hp: list[HopfPair] = []
    where = f"{mu_words(mu)}, {fz_words(Fz)}"
    shift = {i: _first_order_shift(mu, h, Fz, base) for i, h in enumerate(ref)}
    for model, kind, pts in models:
        pairs, only_ref, only_other = match_points(ref, pts)
        rows = [(i, j) for i, j in pairs] + [(i, None) for i in only_ref]
        for i, j in sorted(rows):
            h = ref[i]
            o = pts[j] if j is not None else None
            tag = f"hopf/mu={mu:g}/Fz={Fz:g}/H{i + 1}"
            lab = f"Hopf point {i + 1} ({h.mode_family or h.dominant_dof} family), {where}"
            d = abs(float(h.x[1]))
            mf = kind == "model-form"
            v = o.param if o is not None else math.nan
            f = o.freq_hz if o is not None else math.nan
            l1 = o.lyapunov if o is not None else math.nan
            miss = "" if o is not None else f" (no matching point in the {model})"
            est_v = shift[i][0] if mf else None
            metrics += [
                Metric.make(f"{tag}/V/{model}", f"{lab}: V", "hopf", kind, model, h.param, v,
                            "m/s", quantity="hopf_v", estimate=est_v,
                            note="velocity of the Hopf point" + miss
                                 + (f"; estimate: first-order shift by the O(delta) terms of the "
                                    f"Jacobian (|delta| = {d:.3g} rad, |dRe s/dV| = "
                                    f"{shift[i][1]:.3g} 1/m)" if est_v is not None else "")),
                Metric.make(f"{tag}/frequency/{model}", f"{lab}: frequency", "hopf", kind,
                            model, h.freq_hz, f, "Hz", quantity="hopf_freq",
                            estimate=d if mf else None,
                            note="frequency of the critical pair" + miss),
                Metric.make(f"{tag}/lyapunov/{model}", f"{lab}: first Lyapunov coefficient",
                            "hopf", kind, model, h.lyapunov, l1, "", quantity="lyapunov",
                            note="l1 (Kuznetsov's normalisation), relative difference" + miss
                                 + ("; no O(delta) estimate: the neglected terms enter the "
                                    "cubic normal form at leading order" if mf else "")),
            ]
            hp.append(HopfPair(mu, Fz, model, h.param, v, h.freq_hz, f,
                               h.mode_family or h.dominant_dof))
        for j in only_other:
            o = pts[j]
            metrics.append(Metric.make(
                f"hopf/mu={mu:g}/Fz={Fz:g}/extra{j + 1}/V/{model}",
                f"Hopf point at V {o.param:.4g} m/s ({o.mode_family or o.dominant_dof} "
                f"family) only in the {model}, {where}: V", "hopf", kind, model, math.nan,
                o.param, "m/s", quantity="hopf_v",
                note="a Hopf point the reference does not have"))
            hp.append(HopfPair(mu, Fz, model, math.nan, o.param, math.nan, o.freq_hz,
                               o.mode_family or o.dominant_dof))
    return metrics, hp
