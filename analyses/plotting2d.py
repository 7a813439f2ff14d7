"""Figures of two-parameter diagrams in the style of Figs. 10-12 of the paper.

Curves: Hopf red, fold of cycles (LPC) green, torus (TR) black; codimension-two points labelled.
Regions of stable shimmy are the faces of the arrangement of the curves
(:mod:`analyses.regions`): psi left-slanted hatching, delta right-slanted, beta dotted
(overlaid where several are stable); where only straight rolling is stable the plane is left
white; a face whose slices disagree (a bounding curve was not followed) is drawn grey with a
'?' and named in the legend, not shaded with a guess.
Fig. 11 draws the Hopf curves coloured by the frequency of the bifurcating orbit, with the
uncoupled frequencies of psi, beta and delta marked on the colour bar.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.colors import LinearSegmentedColormap  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from .plotting import SHIMMY_COLORS, STABLE_COLOR, UNSTABLE_COLOR  # noqa: E402

__all__ = ["plot_diagram2d", "plot_hopf_frequency", "plot_atlas", "HATCH", "FREQ_CMAP"]

HATCH = {"psi": "////", "delta": "\\\\\\\\", "beta": "...."}
_REGION_COLOR = SHIMMY_COLORS          # one colour per shimmy type in every figure
#: psi blue (9.81 Hz) -> beta light green (13.63 Hz) -> delta red (16.05 Hz), as in Fig. 11
FREQ_CMAP = LinearSegmentedColormap.from_list(
    "mlg_hopf", [(0.0, "#1f3fbf"), (0.35, "#2fa8e0"), (0.58, "#7fd17f"), (0.8, "#f0a030"),
                 (1.0, "#d0202a")])
F_RANGE = (9.0, 17.0)


def _xy(c) -> tuple[np.ndarray, np.ndarray]:
    """Curve coordinates, with a closed curve closed."""
    if getattr(c, "closed", False) and c.a.size > 2:
        return np.append(c.a, c.a[0]), np.append(c.b, c.b[0])
    return c.a, c.b


def _regions(ax, d, kinds: Sequence[str] = ("psi", "delta", "beta")) -> bool:
    """Shade the regions of ``d``; returns whether any face is unresolved."""
    unresolved = False
    for r in getattr(d, "regions", ()):
        if r.status == "unresolved":
            unresolved = True
            ax.add_patch(Polygon(r.exterior, closed=True, fc="0.85", ec="0.5", lw=0.3,
                                 alpha=0.6, zorder=0.5, hatch="xx"))
            ax.annotate("?", tuple(r.sample), fontsize=8, color="0.3", ha="center",
                        va="center", zorder=4)
            continue
        if r.status != "classified":
            continue
        for kind in kinds:
            # ('beta/psi': one stable shimmy whose type changes across the face: both)
            if any(kind in t.split("/") for t in r.shimmy):
                ax.add_patch(Polygon(r.exterior, closed=True, fill=False, lw=0,
                                     hatch=HATCH[kind], ec=_REGION_COLOR[kind], alpha=0.45,
                                     zorder=1))
    return unresolved


def _incomplete(d) -> str:
    """' (incomplete: <status>)' for a diagram that did not run to its end, else ''."""
    status = str(getattr(d, "status", "completed"))
    return "" if status == "completed" else f" (incomplete: {status})"


def plot_diagram2d(d, ax=None, *, regions: bool = True, labels: bool = True):
    """Curves, codimension-two points and regions of a :class:`Diagram2D` (Figs. 10, 12)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 5.5))
    unresolved = _regions(ax, d) if regions else False
    for c in d.hopf_curves:
        ax.plot(*_xy(c), color=UNSTABLE_COLOR, lw=1.5, zorder=3)
    for c in d.lpc_curves:
        ax.plot(*_xy(c), color=STABLE_COLOR, lw=1.3, zorder=3)
    for c in d.tr_curves:
        ax.plot(*_xy(c), color="black", lw=1.1, zorder=3)
    for c in getattr(d, "pd_curves", ()):
        ax.plot(*_xy(c), color="black", lw=1.1, ls="--", zorder=3)
    for p in d.codim2:
        ax.plot([p.a], [p.b], "o", ms=5, color="black", mfc="white", zorder=5)
        if labels:
            ax.annotate(p.type, (p.a, p.b), textcoords="offset points", xytext=(4, 4),
                        fontsize=8, zorder=6)
    w = d.window
    ax.set_xlim(0.0 if w.a_min < 1 else w.a_min, w.a_max)
    ax.set_ylim(w.b_min, w.b_max)
    ax.set_xlabel("V [m/s]")
    ax.set_ylabel("Fz [N]")
    ax.set_title(f"mu = {d.params.mu:g} deg" + _incomplete(d), fontsize=10)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    handles = [Line2D([], [], color=UNSTABLE_COLOR, label="Hopf"),
               Line2D([], [], color=STABLE_COLOR, label="fold of cycles"),
               Line2D([], [], color="black", label="torus")]
    if getattr(d, "pd_curves", ()):
        handles.append(Line2D([], [], color="black", ls="--", label="period doubling"))
    if regions:
        handles += [Patch(fill=False, hatch=HATCH[k], ec=_REGION_COLOR[k], label=f"{k}-shimmy")
                    for k in ("psi", "delta", "beta")]
        if unresolved:
            handles.append(Patch(fc="0.85", ec="0.5", hatch="xx",
                                 label="? unresolved (a bounding curve was not followed)"))
    ax.legend(handles=handles, fontsize=7, loc="upper right", framealpha=0.85)
    return ax


def plot_hopf_frequency(d, ax=None, *, colorbar: bool = True, params=None):
    """Hopf curves coloured by the frequency of the bifurcating orbit (Fig. 11)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 5.5))
    norm = plt.Normalize(*F_RANGE)
    lc = None
    for c in d.hopf_curves:
        a, b = _xy(c)
        f = c.freq_hz if a.size == c.a.size else np.append(c.freq_hz, c.freq_hz[0])
        pts = np.column_stack([a, b])
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        lc = LineCollection(segs, cmap=FREQ_CMAP, norm=norm, lw=2.0)
        lc.set_array(0.5 * (f[:-1] + f[1:]))
        ax.add_collection(lc)
    w = d.window
    ax.set_xlim(0.0 if w.a_min < 1 else w.a_min, w.a_max)
    ax.set_ylim(w.b_min, w.b_max)
    ax.set_xlabel("V [m/s]")
    ax.set_ylabel("Fz [N]")
    ax.set_title(f"mu = {d.params.mu:g} deg" + _incomplete(d), fontsize=10)
    if colorbar:
        sm = plt.cm.ScalarMappable(norm=norm, cmap=FREQ_CMAP)
        cb = ax.figure.colorbar(sm, ax=ax)
        f = (params or d.params).uncoupled_frequencies_hz
        cb.set_ticks([f["psi"], f["beta"], f["delta"]])
        cb.set_ticklabels([f"psi {f['psi']:.2f}", f"beta {f['beta']:.2f}",
                           f"delta {f['delta']:.2f}"])
        cb.set_label("Hopf frequency [Hz]")
    return ax


def plot_atlas(diagrams, kind: str = "regions", ncols: int = 4) -> "plt.Figure":
    """All panels of Fig. 11 (``kind='frequency'``) or Fig. 12 (``kind='regions'``)."""
    diagrams = sorted(diagrams, key=lambda d: d.params.mu)
    ncols = max(1, min(ncols, len(diagrams)))        # no blank columns for a few angles
    nrows = max(1, int(np.ceil(len(diagrams) / ncols)))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.4 * ncols, 3.8 * nrows), squeeze=False,
                             constrained_layout=True)
    handles: dict[str, object] = {}
    for ax, d in zip(axes.ravel(), diagrams):
        if kind == "frequency":
            plot_hopf_frequency(d, ax, colorbar=False)
        else:
            plot_diagram2d(d, ax, labels=True)        # HH, DH, ... named at their points
            legend = ax.get_legend()
            if legend is not None:
                for h, t in zip(legend.legend_handles, legend.get_texts()):
                    handles.setdefault(t.get_text(), h)
                legend.remove()
    for ax in axes.ravel()[len(diagrams):]:
        ax.axis("off")
    if handles:                                    # one legend for the figure (Fig. 12)
        fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                   ncols=min(len(handles), 4), fontsize=8, framealpha=0.9)
    if kind == "frequency" and diagrams:
        norm = plt.Normalize(*F_RANGE)
        sm = plt.cm.ScalarMappable(norm=norm, cmap=FREQ_CMAP)
        cb = fig.colorbar(sm, ax=axes.ravel().tolist(), shrink=0.6)
        f = diagrams[0].params.uncoupled_frequencies_hz
        cb.set_ticks([f["psi"], f["beta"], f["delta"]])
        cb.set_ticklabels([f"psi {f['psi']:.2f}", f"beta {f['beta']:.2f}",
                           f"delta {f['delta']:.2f}"])
        cb.set_label("Hopf frequency [Hz]")
    return fig
