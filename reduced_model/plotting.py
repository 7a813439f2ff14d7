"""Figures in the style of the paper: time series with spectra (Figs. 7, 8 and 14).

Matplotlib is used with the non-interactive Agg backend unless a backend was already chosen,
so plotting works on machines without a display.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .io import atomic_write_bytes  # noqa: E402
from .signals import spectrum  # noqa: E402
from .timeseries import SimulationResult  # noqa: E402

__all__ = ["plot_time_series", "save_figure", "plot_bifurcation_diagram", "plot_bifurcation_panels",
           "STABLE_COLOR", "UNSTABLE_COLOR"]

_SIGNALS = (("psi", r"$\psi$ [deg]"), ("delta", r"$\tilde\delta$ [mm]"),
            ("beta", r"$\tilde\beta$ [mm]"), ("lambda", r"$\lambda$ [mm]"))


def save_figure(fig: "plt.Figure", path: str | Path, dpi: int = 130) -> None:
    """Save a figure atomically (format from the file suffix)."""
    import io

    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or "png", dpi=dpi, bbox_inches="tight")
    atomic_write_bytes(path, buf.getvalue())


def plot_time_series(results: SimulationResult | Sequence[SimulationResult], *,
                     t_range: tuple[float, float] | None = None,
                     spectrum_window: tuple[float, float] | None = None,
                     windows: Sequence[tuple[float, float]] = (),
                     labels: Sequence[str] | None = None, title: str | None = None,
                     f_max: float = 40.0) -> "plt.Figure":
    """Time series of psi, delta~, beta~, lambda (left) and their spectra (right).

    Parameters
    ----------
    results : SimulationResult or sequence of them
        One run, or several to overlay (e.g. reduced and multibody).
    t_range : (float, float), optional
        Time interval shown [s] (default: the whole run).
    spectrum_window : (float, float), optional
        Interval whose spectrum is drawn (default: the steady-state window of the first run).
    windows : sequence of (float, float)
        Intervals to shade, each annotated with its dominant psi frequency (Fig. 14).
    labels : sequence of str, optional
        Legend labels of the runs.
    title : str, optional
        Figure title.
    f_max : float
        Upper end of the spectrum axis [Hz].
    """
    runs = [results] if isinstance(results, SimulationResult) else list(results)
    labels = list(labels) if labels is not None else [r.model for r in runs]
    fig, axes = plt.subplots(4, 2, figsize=(11, 8.5), gridspec_kw={"width_ratios": [3, 1]},
                             sharex="col")
    ss = runs[0].steady_state()
    sw = spectrum_window or (ss.t_start, ss.t_end)
    colors = ["C0", "C3", "C2", "C1", "C4", "C5", "C6", "C8"]
    for row, (name, ylabel) in enumerate(_SIGNALS):
        ax_t, ax_f = axes[row]
        for j, r in enumerate(runs):
            sig = r.signal(name)
            m = np.ones(r.t.size, bool) if t_range is None else (
                (r.t >= t_range[0]) & (r.t <= t_range[1]))
            ax_t.plot(r.t[m], sig[m], lw=0.6, color=colors[j % len(colors)], label=labels[j])
            ms = (r.t >= sw[0]) & (r.t <= sw[1])
            f, mag = spectrum(r.t[ms], sig[ms])
            keep = f <= f_max
            ax_f.plot(f[keep], mag[keep], lw=0.9, color=colors[j % len(colors)])
        for (a, b) in windows:
            ax_t.axvspan(a, b, color="0.85", zorder=0)
            if row == 0:
                w = runs[0].window(a, b)
                ax_t.annotate(f"{w.dominant_freq_hz['psi']:.2f} Hz", xy=(0.5 * (a + b), 1.0),
                              xycoords=("data", "axes fraction"), ha="center", va="bottom",
                              fontsize=8)
        ax_t.set_ylabel(ylabel)
        ax_f.set_yticks([])
        ax_t.grid(alpha=0.3)
        ax_f.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("f [Hz]")
    axes[0, 1].set_title(f"spectrum, t in [{sw[0]:.3g}, {sw[1]:.3g}] s", fontsize=9)
    if len(runs) > 1:
        axes[0, 0].legend(loc="upper right", fontsize=8)
    r0 = runs[0]
    fig.suptitle(title or (f"mu = {r0.params.mu:g} deg, V = {r0.V:g} m/s, Fz = {r0.Fz:g} N: "
                           f"{ss.shimmy_type}-shimmy" if ss.shimmy_type != "none" else
                           f"mu = {r0.params.mu:g} deg, V = {r0.V:g} m/s, Fz = {r0.Fz:g} N"))
    fig.tight_layout()
    return fig


# ----------------------------------------------------------------------------- bifurcation
STABLE_COLOR = "#1a9c3c"     # green, as in the paper
UNSTABLE_COLOR = "#d62728"   # red
_MARKERS = {"H": dict(color=UNSTABLE_COLOR, marker="o", ms=5, zorder=5),
            "TR": dict(color="black", marker="o", ms=5, zorder=5),
            "LPC": dict(color=STABLE_COLOR, marker="o", ms=5, zorder=5, mec="black", mew=0.5),
            "PD": dict(color="tab:blue", marker="s", ms=5, zorder=5),
            "BP": dict(color="tab:purple", marker="^", ms=5, zorder=5)}
_LABELS = {"psi": r"max $\psi$ [deg]", "delta": r"max $\tilde\delta$ [mm]",
           "beta": r"max $\tilde\beta$ [mm]", "lambda": r"max $\lambda$ [mm]"}


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i, j] of constant mask value (consecutive, overlapping at the ends)."""
    out = []
    i = 0
    while i < mask.size:
        j = i
        while j + 1 < mask.size and mask[j + 1] == mask[i]:
            j += 1
        out.append((i, min(j + 1, mask.size - 1)))
        i = j + 1
    return out


def plot_bifurcation_diagram(diagram, observable: str = "psi", ax=None, *,
                             annotate: bool = True, v_range: tuple[float, float] | None = None):
    """Amplitude against V in the style of Figs. 9 and 13.

    Stable solutions green, unstable red (dashed); Hopf points red dots, torus points black
    dots, folds of cycles green dots; straight rolling drawn at its own value of the observable.

    Parameters
    ----------
    diagram : BifurcationDiagram
        From :func:`reduced_model.bifurcation.bifurcation_diagram`.
    observable : str
        'psi' [deg], 'delta' or 'beta' (strut-bottom deflections [mm]), 'lambda' [mm].
    ax : matplotlib Axes, optional
        Where to draw (a new figure otherwise).
    annotate : bool
        Label each branch with its shimmy type near its largest amplitude.
    v_range : (float, float), optional
        V axis limits [m/s].
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.5))
    eq = diagram.hopf.equilibria
    from reduced_model.problem import MLGProblem
    prob = MLGProblem(diagram.params)
    p = prob.with_values(V=1.0, Fz=diagram.Fz)
    eq_obs = prob.observables(eq.x, p)[observable]
    for i, j in _runs(eq.stable):
        st = eq.stable[i]
        ax.plot(eq.param[i:j + 1], eq_obs[i:j + 1], color=STABLE_COLOR if st else UNSTABLE_COLOR,
                lw=1.6 if st else 1.0, ls="-" if st else "--")
    for br in diagram.branches:
        y = br.observable(observable)
        for i, j in _runs(br.stable):
            st = br.stable[i]
            ax.plot(br.param[i:j + 1], y[i:j + 1], color=STABLE_COLOR if st else UNSTABLE_COLOR,
                    lw=1.6 if st else 1.0, ls="-" if st else "--")
        for s in br.special_points:
            if s.type in _MARKERS and s.type != "H":
                k = min(max(s.index, 0), br.param.size - 1)
                ax.plot([s.param], [y[k]], ls="none", **_MARKERS[s.type])
        if annotate and br.param.size:
            k = int(np.argmax(y))
            dofs = [d for d in br.dominant_dof if d]
            if dofs:
                dom = max(set(dofs), key=dofs.count)
                ax.annotate(rf"$\{dom}$-shimmy" if dom in ("psi", "delta", "beta") else dom,
                            (br.param[k], y[k]), textcoords="offset points", xytext=(4, 4),
                            fontsize=8)
    for h in diagram.hopf.hopf:
        k = int(np.argmin(np.abs(eq.param - h.param)))
        ax.plot([h.param], [eq_obs[k]], ls="none", **_MARKERS["H"])
    ax.set_xlabel("V [m/s]")
    ax.set_ylabel(_LABELS.get(observable, observable))
    if v_range:
        ax.set_xlim(*v_range)
    ax.grid(alpha=0.3)
    ax.set_title(f"mu = {diagram.params.mu:g} deg, Fz = {diagram.Fz:g} N", fontsize=9)
    return ax


def plot_bifurcation_panels(diagrams, observables: Sequence[str] = ("psi", "delta"),
                            v_range: tuple[float, float] | None = None) -> "plt.Figure":
    """A grid of diagrams (rows) by observables (columns), like Fig. 9."""
    diagrams = list(diagrams)
    fig, axes = plt.subplots(len(diagrams), len(observables),
                             figsize=(5.2 * len(observables), 3.6 * len(diagrams)), squeeze=False)
    for r, d in enumerate(diagrams):
        for c, obs in enumerate(observables):
            plot_bifurcation_diagram(d, obs, axes[r, c], v_range=v_range)
    fig.tight_layout()
    return fig
