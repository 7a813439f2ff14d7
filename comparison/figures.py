"""Figures of the cross-validation report."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from reduced_model import SimulationResult  # noqa: E402
from reduced_model.plotting import plot_time_series  # noqa: E402

from .hopf import HopfPair  # noqa: E402
from .linear import ModePair  # noqa: E402

__all__ = ["overlay_figure", "hopf_curve_figure", "linear_deviation_figure",
           "hopf_deviation_figure"]

_CFG_STYLE = {"matched": dict(color="C3", marker="x"), "matched+gyro": dict(color="C1", marker="^"),
              "physical": dict(color="C2", marker="s"), "physical+gyro": dict(color="C4",
                                                                              marker="d")}


def overlay_figure(reduced: SimulationResult, multibody: Sequence[SimulationResult],
                   labels: Sequence[str], title: str, show: float = 0.6) -> "plt.Figure":
    """Last ``show`` seconds of every run on a common time axis (t - t_end), with spectra of
    the last 4 s."""
    runs = [reduced, *multibody]
    shifted = [dataclasses.replace(r, t=r.t - r.t[-1]) for r in runs]
    return plot_time_series(shifted, t_range=(-show, 0.0), spectrum_window=(-4.0, 0.0),
                            labels=["reduced", *labels], title=title)


def hopf_curve_figure(curves, pairs: Sequence[HopfPair], mu: float) -> "plt.Figure":
    """Hopf curves of the reduced model with the Hopf points of both models on Fz slices."""
    fig, ax = plt.subplots(figsize=(7.5, 5))
    for c in curves:
        ax.plot(c.a, c.b, color="0.4", lw=1.0, zorder=1)
    sel = [p for p in pairs if p.mu == mu]
    red = [(p.v_reduced, p.Fz) for p in sel if math.isfinite(p.v_reduced)]
    if red:
        ax.plot(*zip(*red), "o", mfc="none", mec="black", ms=9, label="reduced", zorder=2)
    for name, st in _CFG_STYLE.items():
        pts = [(p.v_multibody, p.Fz) for p in sel if p.configuration == name
               and math.isfinite(p.v_multibody)]
        if pts:
            ax.plot(*zip(*pts), ls="none", ms=6, label=f"multibody {name}", zorder=3, **st)
    ax.set_xlabel("V [m/s]")
    ax.set_ylabel("Fz [N]")
    ax.set_xlim(0, 350)
    ax.set_ylim(0, 1e6)
    ax.set_title(f"Hopf points on the Hopf curves, mu = {mu:g} deg", fontsize=10)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def linear_deviation_figure(pairs: Sequence[ModePair]) -> "plt.Figure":
    """Relative frequency and growth-rate differences of every matched mode."""
    mus = sorted({p.mu for p in pairs})
    fig, axes = plt.subplots(2, len(mus), figsize=(5.5 * len(mus), 7), squeeze=False)
    for c, mu in enumerate(mus):
        for r, (attr, lab) in enumerate((("freq_rel_diff", "relative frequency difference"),
                                         ("growth_diff", "|Re s difference| / |s|"))):
            ax = axes[r, c]
            for name, st in _CFG_STYLE.items():
                sel = [p for p in pairs if p.mu == mu and p.configuration == name]
                if not sel:
                    continue
                y = np.array([max(getattr(p, attr), 1e-16) for p in sel])
                x = np.array([p.V for p in sel]) * (1 + 0.03 * list(_CFG_STYLE).index(name))
                ax.semilogy(x, y, ls="none", ms=5, label=name, **st)
            ax.set_xscale("log")
            ax.set_xlabel("V [m/s]")
            ax.set_ylabel(lab)
            ax.set_title(f"mu = {mu:g} deg", fontsize=9)
            ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def hopf_deviation_figure(pairs: Sequence[HopfPair]) -> "plt.Figure":
    """Relative difference of the Hopf velocities, per Hopf point and configuration."""
    keys = sorted({(p.mu, p.Fz, round(p.v_reduced, 3)) for p in pairs
                   if math.isfinite(p.v_reduced)})
    fig, ax = plt.subplots(figsize=(max(7, 0.55 * len(keys) + 2), 4.5))
    width = 0.8 / len(_CFG_STYLE)
    for k, (name, st) in enumerate(_CFG_STYLE.items()):
        vals = []
        for mu, Fz, v in keys:
            m = [p for p in pairs if p.configuration == name and p.mu == mu and p.Fz == Fz
                 and math.isfinite(p.v_reduced) and round(p.v_reduced, 3) == v]
            if m and math.isfinite(m[0].v_multibody):
                vals.append(max(abs(m[0].v_multibody - v) / v, 1e-12))
            else:
                vals.append(np.nan)
        ax.bar(np.arange(len(keys)) + k * width, vals, width, color=st["color"], label=name)
    ax.set_yscale("log")
    ax.set_xticks(np.arange(len(keys)) + 0.4 - width / 2)
    ax.set_xticklabels([f"mu {mu:g}\nFz {Fz:.0e}\nV {v:.4g}" for mu, Fz, v in keys], fontsize=6)
    ax.set_ylabel("|V_multibody - V_reduced| / V_reduced")
    ax.set_title("Hopf velocities: multibody against reduced (missing bar: no matching "
                 "point)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig
