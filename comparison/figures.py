"""Figures of the cross-validation report."""

from __future__ import annotations

import math
from collections.abc import Sequence

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from analyses.plotting import STABLE_COLOR, UNSTABLE_COLOR

from .hopf import HopfPair
from .linear import ModePair
from .metrics import PAPER_MODEL, REFERENCE_MODEL, GroupSummary

__all__ = [
    "FIGURE_DPI",
    "FONT_PT",
    "MODEL_LINE",
    "MODEL_STYLE",
    "min_font_pt",
    "orbit_overlay_figure",
    "paper_curves_figure",
    "paper_slice_figure",
    "hopf_curve_figure",
    "hopf_deviation_figure",
    "linear_deviation_figure",
    "summary_chart",
    "freeplay_figure",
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


#: The smallest font of every figure [pt]; figures are drawn at most 6.4 in wide and shown at
#: 100 CSS px per inch (their printed size), so a label is shown at its size in points.
FONT_PT = 9.5
#: Resolution of the saved PNG [dots per inch]: twice the shown size (click: full size).
FIGURE_DPI = 200
#: Width of every figure [in].
FIG_W = 6.4
plt.rcParams.update({"font.size": 10, "xtick.labelsize": FONT_PT, "ytick.labelsize": FONT_PT,
                     "legend.fontsize": FONT_PT, "axes.titlesize": 10,
                     "axes.labelsize": 10, "figure.titlesize": 10})

#: Line style of every model in the diagrams drawn in the paper's colours (stable green,
#: unstable red): the model is told by the line, the stability by the colour.
MODEL_LINE: dict[str, dict] = {
    REFERENCE_MODEL: dict(ls="-", lw=4.0, alpha=0.35, ms=9),
    PAPER_MODEL: dict(ls=(0, (6, 2)), lw=1.3, alpha=0.9, ms=5),
    "multibody matched": dict(ls=(0, (1, 1.5)), lw=2.0, alpha=1.0, ms=4),
    "multibody matched+gyro": dict(ls="-.", lw=1.1, alpha=0.9, ms=4),
    "multibody physical": dict(ls=(0, (3, 1, 1, 1, 1, 1)), lw=1.1, alpha=0.9, ms=4),
    "multibody physical+gyro": dict(ls=(0, (8, 2, 1, 2)), lw=1.1, alpha=0.9, ms=4),
}


def min_font_pt(fig: plt.Figure) -> float:
    """The smallest font size [pt] of the visible, non-empty text of ``fig`` (tick labels,
    labels, titles, legends, annotations)."""
    fig.canvas.draw()
    sizes = [t.get_fontsize() for t in fig.findobj(matplotlib.text.Text)
             if t.get_visible() and t.get_text().strip()]
    return float(min(sizes)) if sizes else math.inf


def _line(model: str) -> dict:
    return MODEL_LINE.get(model, dict(ls="-", lw=1.0, alpha=1.0, ms=4))


def _say_empty(ax, why: str) -> None:
    """Write on an empty panel why it is empty."""
    ax.text(0.5, 0.5, why, transform=ax.transAxes, ha="center", va="center", fontsize=FONT_PT,
            wrap=True, color="0.3")


def paper_slice_figure(res, spec) -> plt.Figure:
    """One slice in the paper's conventions (Figs. 9b, 13): max psi of straight rolling and of
    every periodic orbit against V, stable green, unstable red; Hopf points red dots, torus
    points black dots, folds of cycles green dots; every model overlaid, told apart by its line
    style (legend); the reference's multistable interval shaded."""
    from matplotlib.lines import Line2D

    fig, ax = plt.subplots(figsize=(FIG_W, 4.4))
    models = [m for m, _ in res.models if res.slice_of(m, spec.name) is not None]
    handles, empty = [], []
    for m in models:
        o = res.slice_of(m, spec.name)
        st = _line(m)
        traces = ([o.rolling] if o.rolling is not None else []) + list(o.branches)
        for b in traces:
            V, y, ok = np.asarray(b.V), np.asarray(b.psi_max), np.asarray(b.stable, bool)
            for mask, col in ((ok, STABLE_COLOR), (~ok, UNSTABLE_COLOR)):
                # keep the segments touching a change of stability joined
                m2 = mask | np.r_[False, mask[:-1]] if mask.any() else mask
                ax.plot(V, np.where(m2, y, np.nan), color=col, ls=st["ls"], lw=st["lw"],
                        alpha=st["alpha"])
        if o.rolling is not None:
            for h in o.hopf:
                k = int(np.argmin(np.abs(o.rolling.V - h)))
                ax.plot(h, o.rolling.psi_max[k], "o", color=UNSTABLE_COLOR, ms=st["ms"],
                        alpha=max(st["alpha"], 0.6), zorder=5)
        for sp in o.special:
            if sp.type not in ("TR", "LPC"):
                continue
            b = o.branches[sp.branch]
            yv = float(np.interp(sp.V, *_monotone(np.asarray(b.V), np.asarray(b.psi_max))))
            ax.plot(sp.V, yv, "o", color="black" if sp.type == "TR" else STABLE_COLOR,
                    mec="black", mew=0.5, ms=st["ms"], alpha=max(st["alpha"], 0.6), zorder=6)
        if not o.branches:
            empty.append(m)
        handles.append(Line2D([], [], color="0.2", ls=st["ls"], lw=st["lw"], alpha=st["alpha"],
                              label=m))
    ref = res.slice_of(REFERENCE_MODEL, spec.name)
    iv = ref.common_interval(spec.interval) if ref is not None else None
    if iv is not None:
        ax.axvspan(iv[0], iv[1], color="0.88", zorder=0, lw=0)
    handles += [Line2D([], [], color=STABLE_COLOR, lw=1.6, label="stable"),
                Line2D([], [], color=UNSTABLE_COLOR, lw=1.6, label="unstable"),
                Line2D([], [], ls="none", marker="o", color=UNSTABLE_COLOR, label="Hopf"),
                Line2D([], [], ls="none", marker="o", color="black", label="torus (TR)"),
                Line2D([], [], ls="none", marker="o", color=STABLE_COLOR, mec="black",
                       label="fold (LPC)")]
    if not models:
        _say_empty(ax, f"no model computed {spec.name}")
    elif empty:
        ax.text(0.02, 0.97, "no periodic orbit (no Hopf point in the window, no isola found): "
                + ", ".join(empty), transform=ax.transAxes, va="top", fontsize=FONT_PT,
                color="0.3", wrap=True)
    ax.set_xlim(spec.v_min, spec.v_max)
    ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    ax.set_xlabel("V [m/s]")
    ax.set_ylabel("max psi [deg]")
    ax.set_title(f"{spec.name}: {spec.where}" + (f" (shaded: {spec.interval_name} interval of "
                                                  "the Lagrangian variant)" if iv else ""))
    ax.grid(alpha=0.3)
    fig.legend(handles=handles, loc="lower center", ncol=3, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    fig.tight_layout(rect=(0, 0.03 + 0.055 * math.ceil(len(handles) / 3), 1, 1))
    return fig


def paper_curves_figure(res, mu: float) -> plt.Figure:
    """The Hopf curves at one mu in the paper's convention (red), every model overlaid, told
    apart by its line style; circles: the Hopf points of the reference whose speed is
    checked."""
    from matplotlib.lines import Line2D

    fig, ax = plt.subplots(figsize=(FIG_W, 4.4))
    handles = []
    outs = [(m, res.curves_of(m, mu)) for m, _ in res.models]
    outs = [(m, o) for m, o in outs if o is not None]
    for m, o in outs:
        st = _line(m)
        for c in o.curves:
            ax.plot(c[:, 0], c[:, 1], color=UNSTABLE_COLOR, ls=st["ls"], lw=st["lw"],
                    alpha=st["alpha"])
        handles.append(Line2D([], [], color=UNSTABLE_COLOR, ls=st["ls"], lw=st["lw"],
                              alpha=st["alpha"], label=m + ("" if o.curves else
                                                            " (no Hopf curve in the window)")))
    ref = res.curves_of(REFERENCE_MODEL, mu)
    if ref is not None and ref.checks:
        ax.plot([ck.V for ck in ref.checks], [ck.Fz for ck in ref.checks], "o", mfc="none",
                mec="black", ms=6, zorder=4)
        handles.append(Line2D([], [], ls="none", marker="o", mfc="none", mec="black",
                              label="checked Hopf points"))
    if not outs:
        _say_empty(ax, f"no Hopf curves computed at mu = {mu:g} deg")
    ax.set_xlim(0, 350)
    ax.set_ylim(0, 1e6)
    ax.set_xlabel("V [m/s]")
    ax.set_ylabel("Fz [N]")
    ax.set_title(f"Hopf curves, mu = {mu:g} deg")
    ax.grid(alpha=0.3)
    fig.legend(handles=handles, loc="lower center", ncol=2, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    fig.tight_layout(rect=(0, 0.03 + 0.06 * math.ceil(len(handles) / 2), 1, 1))
    return fig


_OVERLAY_SIGNALS = (("psi", "psi [deg]"), ("delta", "delta~ [mm]"), ("beta", "beta~ [mm]"),
                    ("lambda", "lambda [mm]"))


def orbit_overlay_figure(orbits, title: str, periods: float = 2.0) -> plt.Figure:
    """Periodic orbits of several models over ``periods`` periods, each aligned in phase
    (t = 0 at its maximum of psi): psi, delta~, beta~ and lambda. ``orbits``: ModelOrbit
    records (the reference first); one that did not converge is named in the legend."""
    fig, axes = plt.subplots(4, 1, figsize=(FIG_W, 7.2), sharex=True)
    for o in orbits:
        st = _style(o.model)
        ln = _line(o.model)
        if not o.converged:
            axes[0].plot([], [], color=st["color"], label=f"{o.model}: no orbit near the "
                                                          "reference's")
            continue
        T = o.period
        n = int(math.ceil(periods))
        t = np.concatenate([o.t + k * T for k in range(n)] + [[n * T]])
        for ax, (name, lab) in zip(axes, _OVERLAY_SIGNALS):
            y = np.asarray(o.signals[name])
            yy = np.concatenate([y] * n + [y[:1]])
            keep = t <= periods * T + 1e-12
            ax.plot(1e3 * t[keep], yy[keep], color=st["color"], ls=ln["ls"],
                    lw=max(ln["lw"] * 0.6, 1.0), alpha=ln["alpha"],
                    label=o.model + ("" if o.stable is not False else " (unstable)"))
            ax.set_ylabel(lab)
            ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [ms] (t = 0 at each orbit's maximum of psi)")
    axes[0].set_title(title)
    # the legend below the panels, outside every axes, so it covers no data
    handles, labels = axes[0].get_legend_handles_labels()
    ncol = 2
    fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=FONT_PT,
               frameon=False, bbox_to_anchor=(0.5, 0.0))
    rows = math.ceil(len(labels) / ncol)
    fig.tight_layout(rect=(0, 0.01 + 0.032 * rows, 1, 1))
    return fig


def _style(model: str) -> dict:
    return MODEL_STYLE.get(model, dict(color="C0", marker="."))


def summary_chart(groups: Sequence[GroupSummary]) -> plt.Figure:
    """One bar per group: its worst checked difference divided by its tolerance (log scale;
    the verdict line at 1)."""
    fig, ax = plt.subplots(figsize=(FIG_W, 0.6 * max(len(groups), 1) + 1.4))
    names = [g.title for g in groups]
    vals = [max(g.worst.ratio, 1e-16) if g.worst is not None else np.nan for g in groups]
    y = np.arange(len(groups))[::-1]
    colors = ["#1a7f37" if g.passed else "#c00" for g in groups]
    ax.barh(y, vals, color=colors, height=0.55)
    ax.axvline(1.0, color="k", lw=1.2, ls="--")
    ax.set_xscale("log")
    ax.set_yticks(y)
    ax.set_yticklabels(names)
    finite = [v for v in vals if np.isfinite(v)]
    lo = min(finite + [1e-6]) / 10
    ax.set_xlim(lo, max(finite + [1.0]) * 10)
    ax.set_xlabel("worst difference / tolerance (checked metrics; < 1 passes)")
    for yi, v in zip(y, vals):
        if np.isfinite(v):
            ax.text(v * 1.3, yi, f"{v:.1e}", va="center", fontsize=FONT_PT)
    ax.grid(alpha=0.3, axis="x", which="both")
    fig.tight_layout()
    return fig


def hopf_curve_figure(curves, pairs: Sequence[HopfPair], mu: float) -> plt.Figure:
    """Hopf curves of the reference with the Hopf points of every model on the Fz slices."""
    fig, ax = plt.subplots(figsize=(FIG_W, 4.8))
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
    ax.set_title(f"Hopf points on the reference's Hopf curves (grey), mu = {mu:g} deg")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def linear_deviation_figure(pairs: Sequence[ModePair]) -> plt.Figure:
    """|s - s_ref| / |s_ref| of every matched mode against V, by model and mu."""
    mus = sorted({p.mu for p in pairs})
    fig, axes = plt.subplots(len(mus), 1, figsize=(FIG_W, 3.4 * len(mus) + 0.6),
                             squeeze=False)
    for c, mu in enumerate(mus):
        ax = axes[c, 0]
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
        ax.set_title(f"mu = {mu:g} deg (dashed: tolerance of the checked model)")
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=FONT_PT, ncol=2)
    fig.tight_layout()
    return fig


def hopf_deviation_figure(pairs: Sequence[HopfPair]) -> plt.Figure:
    """|V - V_ref| / V_ref of every Hopf point, by model (one row of bars per point)."""
    keys = sorted({(p.mu, p.Fz, round(p.v_reference, 3)) for p in pairs
                   if math.isfinite(p.v_reference)})
    models = [m for m in MODEL_STYLE if m != REFERENCE_MODEL]
    fig, ax = plt.subplots(figsize=(FIG_W, 0.42 * max(len(keys), 1) + 2.0))
    width = 0.8 / len(models)
    y0 = np.arange(len(keys))[::-1]
    for k, name in enumerate(models):
        vals = []
        for mu, Fz, v in keys:
            m = [p for p in pairs if p.model == name and p.mu == mu and p.Fz == Fz
                 and math.isfinite(p.v_reference) and round(p.v_reference, 3) == v]
            vals.append(max(abs(m[0].v_value / m[0].v_reference - 1.0), 1e-16)
                        if m and math.isfinite(m[0].v_value) else np.nan)
        ax.barh(y0 - k * width + 0.4 - width / 2, vals, width, color=_style(name)["color"],
                label=name)
    ax.axvline(1e-6, color="C3", lw=0.8, ls="--")
    ax.set_xscale("log")
    ax.set_yticks(y0)
    ax.set_yticklabels([f"mu {mu:g}, Fz {Fz:.0e}, V {v:.4g}" for mu, Fz, v in keys])
    ax.set_xlabel("|V - V_ref| / V_ref (no bar: no matching point)")
    ax.set_title("Hopf velocities against the Lagrangian variant (dashed: tolerance)")
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.06), ncol=2, frameon=False)
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    return fig


def _monotone(V: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(V)
    return V[order], y[order]


def freeplay_figure(out) -> plt.Figure:
    """The freeplay section's figure (:class:`comparison.freeplay.FreeplayOutcome`): psi
    amplitude against V of the reference's freeplay cycle branch and of straight rolling, in
    the paper's conventions (stable green solid, unstable red dashed, stability unknown grey
    dotted; Hopf points red dots, torus points black dots, folds of cycles green dots), the
    linear critical speed (no freeplay) as a vertical line, every model's cycle at the
    compared speed as its marker; the right panel enlarges the low-speed end (the fold pair
    and torus point)."""
    from matplotlib.lines import Line2D

    from analyses.plotting import stability_style

    from .freeplay import branch_trace

    s = out.spec
    fig, (ax, az) = plt.subplots(1, 2, figsize=(FIG_W, 4.4),
                                 gridspec_kw={"width_ratios": [3, 2]})
    b = out.branch
    for a in (ax, az):
        traces = []
        if out.rolling is not None:
            traces.append(out.rolling)
        if b is not None:
            traces.append(branch_trace(b))
        for V, y, state in traces:
            for st in (1, 0, -1):
                mask = state == st
                if not mask.any():
                    continue
                # keep the segments touching a change of stability joined
                m2 = mask | np.r_[False, mask[:-1]]
                a.plot(V, np.where(m2, y, np.nan), **stability_style(st))
        for h in out.rolling_hopf:
            a.plot(h, 0.0, "o", color=UNSTABLE_COLOR, ms=5, zorder=5)
        if b is not None:
            V_b, y_b, _ = branch_trace(b)
            sy = max(float(np.ptp(y_b)), 1e-9) if y_b.size else 1.0
            sv = max(float(np.ptp(V_b)), 1e-9) if V_b.size else 1.0
            for p in b.special:
                if p.type in ("TR", "LPC") and V_b.size:
                    # on the drawn curve: the branch's orbit nearest the point (its amplitude
                    # is measured on a neighbouring orbit at 20000 phases)
                    j = int(np.argmin(np.abs(V_b - p.param) / sv
                                      + np.abs(y_b - p.amplitude) / sy))
                    a.plot(p.param, y_b[j], "o", ms=5, zorder=6, mec="black", mew=0.5,
                           color="black" if p.type == "TR" else STABLE_COLOR)
        if math.isfinite(out.v_linear_hopf):
            a.axvline(out.v_linear_hopf, color="0.35", lw=0.9, ls=(0, (4, 2)))
        for o in out.orbits:
            if o.converged:
                st = _style(o.model)
                a.plot(s.V, o.psi_amp_deg, ls="none", marker=st["marker"], color=st["color"],
                       mfc="none" if st["marker"] == "o" else st["color"],
                       ms=9 if o.model == REFERENCE_MODEL else 6, zorder=7)
        a.grid(alpha=0.3)
        a.set_xlabel("V [m/s]")
    ax.set_xlim(s.v_min, s.v_max)
    ax.set_ylim(bottom=-0.2)
    ax.set_ylabel("psi amplitude [deg]")
    if b is None:
        _say_empty(ax, f"no branch in V: {out.message}")
    # the low-speed end enlarged: the fold pair and the torus point
    lows = [p.param for p in (b.special if b is not None else ()) if p.type in ("LPC", "TR")]
    if lows:
        lo, hi = min(lows), max(lows)
        pad = max(0.3 * (hi - lo), 0.01)
        az.set_xlim(lo - pad, hi + pad)
        V, y, _ = branch_trace(b)
        sel = (V >= lo - pad) & (V <= hi + pad)
        y0, y1 = float(np.min(y[sel])), float(np.max(y[sel]))
        span = max(y1 - y0, 1e-3)
        az.set_ylim(y0 - 0.1 * span, y1 + 0.1 * span)
        az.set_title("folds and torus point (enlarged)", fontsize=FONT_PT)
    else:
        _say_empty(az, "no fold or torus point on the branch")
    ax.set_title("the reference's freeplay cycles", fontsize=FONT_PT)
    fig.suptitle(f"Freeplay: {s.where}", fontsize=10)
    handles = [Line2D([], [], color=STABLE_COLOR, lw=1.6, label="stable"),
               Line2D([], [], color=UNSTABLE_COLOR, lw=1.0, ls="--", label="unstable"),
               Line2D([], [], ls="none", marker="o", color=UNSTABLE_COLOR, label="Hopf"),
               Line2D([], [], ls="none", marker="o", color="black", label="torus (TR)"),
               Line2D([], [], ls="none", marker="o", color=STABLE_COLOR, mec="black",
                      label="fold (LPC)"),
               Line2D([], [], color="0.35", lw=0.9, ls=(0, (4, 2)),
                      label="linear critical speed" + (f" {out.v_linear_hopf:.4f} m/s"
                                                       if math.isfinite(out.v_linear_hopf)
                                                       else ""))]
    for o in out.orbits:
        if o.converged:
            st = _style(o.model)
            handles.append(Line2D([], [], ls="none", marker=st["marker"], color=st["color"],
                                  mfc="none" if st["marker"] == "o" else st["color"],
                                  label=f"{o.model}, V {s.V:g} m/s"))
    fig.legend(handles=handles, loc="lower center", ncol=3, frameon=False, fontsize=FONT_PT,
               bbox_to_anchor=(0.5, 0.0))
    fig.tight_layout(rect=(0, 0.03 + 0.055 * math.ceil(len(handles) / 3), 1, 1))
    return fig
