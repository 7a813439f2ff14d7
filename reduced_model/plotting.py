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

__all__ = ["plot_time_series", "save_figure"]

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
    colors = ["C0", "C3", "C2", "C1"]
    for row, (name, ylabel) in enumerate(_SIGNALS):
        ax_t, ax_f = axes[row]
        for j, r in enumerate(runs):
            sig = r.signal(name)
            m = np.ones(r.t.size, bool) if t_range is None else (
                (r.t >= t_range[0]) & (r.t <= t_range[1]))
            ax_t.plot(r.t[m], sig[m], lw=0.6, color=colors[j % 4], label=labels[j])
            ms = (r.t >= sw[0]) & (r.t <= sw[1])
            f, mag = spectrum(r.t[ms], sig[ms])
            keep = f <= f_max
            ax_f.plot(f[keep], mag[keep], lw=0.9, color=colors[j % 4])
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
