"""Figures of the cross-validation report."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from analyses.plotting import plot_time_series
from reduced_model import SimulationResult

from .hopf import HopfPair
from .linear import ModePair
from .metrics import PAPER_MODEL, REFERENCE_MODEL, GroupSummary

__all__ = [
    "MODEL_STYLE",
    "curves_figure",
    "hopf_curve_figure",
    "hopf_deviation_figure",
    "linear_deviation_figure",
    "overlay_figure",
    "slice_figure",
    "summary_chart",
]

#: Line colour and marker of every model in every figure.
MODEL_STYLE: dict[str, dict] = {
    REFERENCE_MODEL: dict(color="black", marker="o"),
    PAPER_MODEL: dict(color="0.55", marker="v"),
    "multibody matched": dict(color="C3", marker="x"),
    "multibody matched+gyro": dict(color="C1", marker="^"),
    "multibody physical": dict(color="C2", marker="s"),
    "multibody physical+gyro": dict(color="C4", marker="d"),
}


def _style(model: str) -> dict:
    return MODEL_STYLE.get(model, dict(color="C0", marker="."))


def summary_chart(groups: Sequence[GroupSummary]) -> plt.Figure:
    """One bar per group: its worst checked difference divided by its tolerance (log scale;
    the verdict line at 1)."""
    fig, ax = plt.subplots(figsize=(6.0, 0.55 * max(len(groups), 1) + 1.3))
    names = [g.title for g in groups]
    vals = [max(g.worst.ratio, 1e-16) if g.worst is not None else np.nan for g in groups]
    y = np.arange(len(groups))[::-1]
    colors = ["#1a7f37" if g.passed else "#c00" for g in groups]
    ax.barh(y, vals, color=colors, height=0.55)
    ax.axvline(1.0, color="k", lw=1.2, ls="--")
    ax.set_xscale("log")
    ax.set_yticks(y)
    ax.set_yticklabels(names, fontsize=9)
    finite = [v for v in vals if np.isfinite(v)]
    lo = min(finite + [1e-6]) / 10
    ax.set_xlim(lo, max(finite + [1.0]) * 10)
    ax.set_xlabel("worst difference / tolerance (checked metrics; < 1 passes)", fontsize=8)
    for yi, v in zip(y, vals):
        if np.isfinite(v):
            ax.text(v * 1.3, yi, f"{v:.1e}", va="center", fontsize=8)
    ax.grid(alpha=0.3, axis="x", which="both")
    fig.tight_layout()
    return fig


def overlay_figure(reduced: SimulationResult, multibody: Sequence[SimulationResult],
                   labels: Sequence[str], title: str, show: float = 0.6) -> plt.Figure:
    """Last ``show`` seconds of every run on a common time axis (t - t_end), with spectra of
    the last 4 s."""
    runs = [reduced, *multibody]
    shifted = [dataclasses.replace(r, t=r.t - r.t[-1]) for r in runs]
    return plot_time_series(shifted, t_range=(-show, 0.0), spectrum_window=(-4.0, 0.0),
                            labels=[REFERENCE_MODEL, *labels], title=title)


def hopf_curve_figure(curves, pairs: Sequence[HopfPair], mu: float) -> plt.Figure:
    """Hopf curves of the reference with the Hopf points of every model on the Fz slices."""
    fig, ax = plt.subplots(figsize=(6.5, 4.6))
    for c in curves:
        ax.plot(c.a, c.b, color="0.6", lw=1.0, zorder=1)
    sel = [p for p in pairs if p.mu == mu]
    red = sorted({(p.v_reference, p.Fz) for p in sel if math.isfinite(p.v_reference)})
    if red:
        ax.plot(*zip(*red), "o", mfc="none", mec="black", ms=9, label=REFERENCE_MODEL,
                zorder=2)
    for name in MODEL_STYLE:
        if name == REFERENCE_MODEL:
            continue
        pts = [(p.v_value, p.Fz) for p in sel if p.model == name and math.isfinite(p.v_value)]
        if pts:
            st = _style(name)
            ax.plot(*zip(*pts), ls="none", ms=5, label=name, zorder=3, color=st["color"],
                    marker=st["marker"])
    ax.set_xlabel("V [m/s]")
    ax.set_ylabel("Fz [N]")
    ax.set_xlim(0, 350)
    ax.set_ylim(0, 1e6)
    ax.set_title(f"Hopf points on the reference's Hopf curves (grey), mu = {mu:g} deg",
                 fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def linear_deviation_figure(pairs: Sequence[ModePair]) -> plt.Figure:
    """|s - s_ref| / |s_ref| of every matched mode against V, by model and mu."""
    mus = sorted({p.mu for p in pairs})
    fig, axes = plt.subplots(1, len(mus), figsize=(4.6 * len(mus), 3.8), squeeze=False)
    for c, mu in enumerate(mus):
        ax = axes[0, c]
        for k, name in enumerate(MODEL_STYLE):
            sel = [p for p in pairs if p.mu == mu and p.model == name]
            if not sel:
                continue
            y = np.array([max(p.rel_diff, 1e-16) for p in sel])
            x = np.array([p.V for p in sel]) * (1 + 0.03 * k)
            st = _style(name)
            ax.semilogy(x, y, ls="none", ms=4, label=name, color=st["color"],
                        marker=st["marker"])
        ax.axhline(1e-6, color="C3", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_xlabel("V [m/s]")
        ax.set_ylabel("|s - s_ref| / |s_ref|")
        ax.set_title(f"mu = {mu:g} deg (dashed: tolerance of the checked model)", fontsize=8)
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=6)
    fig.tight_layout()
    return fig


def hopf_deviation_figure(pairs: Sequence[HopfPair]) -> plt.Figure:
    """|V - V_ref| / V_ref of every Hopf point, by model."""
    keys = sorted({(p.mu, p.Fz, round(p.v_reference, 3)) for p in pairs
                   if math.isfinite(p.v_reference)})
    models = [m for m in MODEL_STYLE if m != REFERENCE_MODEL]
    fig, ax = plt.subplots(figsize=(max(6.5, 0.5 * len(keys) + 2), 4.0))
    width = 0.8 / len(models)
    for k, name in enumerate(models):
        vals = []
        for mu, Fz, v in keys:
            m = [p for p in pairs if p.model == name and p.mu == mu and p.Fz == Fz
                 and math.isfinite(p.v_reference) and round(p.v_reference, 3) == v]
            vals.append(max(abs(m[0].v_value / m[0].v_reference - 1.0), 1e-16)
                        if m and math.isfinite(m[0].v_value) else np.nan)
        ax.bar(np.arange(len(keys)) + k * width, vals, width, color=_style(name)["color"],
               label=name)
    ax.axhline(1e-6, color="C3", lw=0.8, ls="--")
    ax.set_yscale("log")
    ax.set_xticks(np.arange(len(keys)) + 0.4 - width / 2)
    ax.set_xticklabels([f"mu {mu:g}\nFz {Fz:.0e}\nV {v:.4g}" for mu, Fz, v in keys],
                       fontsize=6)
    ax.set_ylabel("|V - V_ref| / V_ref")
    ax.set_title("Hopf velocities against the Lagrangian variant (no bar: no matching point; "
                 "dashed: tolerance of the checked model)", fontsize=8)
    ax.legend(fontsize=6)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def slice_figure(res, spec) -> plt.Figure:
    """Max psi of every periodic orbit against V on one slice, one panel per model (solid:
    stable), with its special points."""
    outs = [(m, res.slice_of(m, spec.name)) for m, _ in res.models]
    outs = [(m, o) for m, o in outs if o is not None]
    n = len(outs)
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.3 * cols, 3.1 * rows), squeeze=False,
                             sharex=True, sharey=True)
    marks = {"TR": ("D", "C0"), "LPC": ("s", "C1"), "PD": ("^", "C2"), "BP": ("x", "k")}
    for ax, (m, o) in zip(axes.ravel(), outs):
        for b in o.branches:
            V, y, st = np.asarray(b.V), np.asarray(b.psi_max), np.asarray(b.stable, bool)
            ax.plot(V, np.where(st, y, np.nan), color=_style(m)["color"], lw=1.4)
            ax.plot(V, np.where(~st, y, np.nan), color=_style(m)["color"], lw=0.8, ls=":")
        for s in o.special:
            b = o.branches[s.branch]
            yv = float(np.interp(s.V, *_monotone(np.asarray(b.V), np.asarray(b.psi_max))))
            mk, col = marks.get(s.type, (".", "k"))
            ax.plot(s.V, yv, mk, color=col, ms=5)
        iv = o.common_interval(spec.interval)
        if iv is not None:
            ax.axvspan(iv[0], iv[1], color="0.9", zorder=0)
        ax.set_title(f"{m}", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("V [m/s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("max psi [deg]")
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    fig.suptitle(f"{spec.name} ({spec.where}): periodic orbits (solid stable, dotted "
                 f"unstable; diamonds TR, squares LPC; shaded: {spec.interval_name} interval)",
                 fontsize=9)
    fig.tight_layout()
    return fig


def _monotone(V: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(V)
    return V[order], y[order]


def curves_figure(res, mu: float) -> plt.Figure:
    """The Hopf curves of every model at one mu, one panel per model over the reference's
    (grey), with the checked Hopf points of the reference."""
    outs = [(m, res.curves_of(m, mu)) for m, _ in res.models]
    outs = [(m, o) for m, o in outs if o is not None]
    ref = res.curves_of(REFERENCE_MODEL, mu)
    n = len(outs)
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.3 * cols, 3.2 * rows), squeeze=False,
                             sharex=True, sharey=True)
    for ax, (m, o) in zip(axes.ravel(), outs):
        if ref is not None and m != REFERENCE_MODEL:
            for c in ref.curves:
                ax.plot(c[:, 0], c[:, 1], color="0.75", lw=2.5, zorder=1)
        for c in o.curves:
            ax.plot(c[:, 0], c[:, 1], color=_style(m)["color"], lw=1.0, zorder=2)
        for t, a, b in o.codim2:
            ax.plot(a, b, "*", color="k", ms=6, zorder=3)
        if ref is not None:
            ax.plot([ck.V for ck in ref.checks], [ck.Fz for ck in ref.checks], "o", mfc="none",
                    mec="k", ms=4, zorder=4)
        ax.set_title(m, fontsize=8)
        ax.set_xlim(0, 350)
        ax.set_ylim(0, 1e6)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("V [m/s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("Fz [N]")
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    fig.suptitle(f"Hopf curves, mu = {mu:g} deg (grey: the Lagrangian variant's; stars: "
                 "codimension-two points; circles: the checked Hopf points)", fontsize=9)
    fig.tight_layout()
    return fig
