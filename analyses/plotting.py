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

from reduced_model.io import atomic_write_bytes  # noqa: E402
from gear.signals import spectrum  # noqa: E402
from gear.timeseries import SimulationResult  # noqa: E402

__all__ = ["plot_time_series", "save_figure", "plot_bifurcation_diagram", "plot_bifurcation_panels",
           "STABLE_COLOR", "UNSTABLE_COLOR", "SHIMMY_COLORS", "UNKNOWN_COLOR", "diagram_title",
           "multistable_intervals", "straight_rolling_stable_intervals", "plot_runs",
           "RUN_COLORS", "stability_state", "stability_style"]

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
#: The one colour of each shimmy type in every figure (branch labels, path and damper plots,
#: region hatching of the (V, Fz) diagrams and atlas, the report) - none of them the green or
#: red that mean stable and unstable.
SHIMMY_COLORS = {"psi": "#1f77b4", "delta": "#ff7f0e", "beta": "#9467bd", "": "0.4"}
_MARKERS = {"H": dict(color=UNSTABLE_COLOR, marker="o", ms=5, zorder=5),
            "TR": dict(color="black", marker="o", ms=5, zorder=5),
            "LPC": dict(color=STABLE_COLOR, marker="o", ms=5, zorder=5, mec="black", mew=0.5),
            "PD": dict(color="#17becf", marker="s", ms=5, zorder=5),
            "BP": dict(color="tab:purple", marker="^", ms=5, zorder=5)}
_LABELS = {"psi": r"max $\psi$ [deg]", "delta": r"max $\tilde\delta$ [mm]",
           "beta": r"max $\tilde\beta$ [mm]", "lambda": r"max $\lambda$ [mm]",
           "period": "period [s]"}
#: one colour per run when runs are overlaid (none of them the paper's green or red)
RUN_COLORS = ("#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#17becf", "#e377c2", "#7f7f7f",
              "#bcbd22")


#: line style of a solution by stability state: 1 stable, 0 unstable, -1 unknown (Floquet
#: multipliers that failed their accuracy check: drawn grey and dotted, never as a verdict)
UNKNOWN_COLOR = "0.55"


def stability_state(br) -> np.ndarray:
    """Per point of a branch: 1 stable, 0 unstable, -1 unknown (``n_unstable < 0``)."""
    n = np.asarray(br.n_unstable)
    return np.where(n < 0, -1, np.where(n == 0, 1, 0))


def stability_style(state: int, color: str | None = None) -> dict:
    """matplotlib line style of a stability state (see :data:`UNKNOWN_COLOR`); ``color`` (a
    run's colour when runs are overlaid) replaces the green/red, not the unknown grey."""
    if state < 0:
        return dict(color=UNKNOWN_COLOR, lw=1.0, ls=":")
    stable = state > 0
    return dict(color=color or (STABLE_COLOR if stable else UNSTABLE_COLOR),
                lw=1.6 if stable else 1.0, ls="-" if stable else "--")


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


_TYPE_NAMES = {"psi": r"$\psi$-shimmy", "delta": r"$\delta$-shimmy", "beta": r"$\beta$-shimmy"}
_MARKER_NAMES = {"H": "Hopf point", "TR": "torus point", "LPC": "fold of cycles",
                 "PD": "period doubling", "BP": "branch point"}


def straight_rolling_stable_intervals(diagram) -> list[tuple[float, float]]:
    """V intervals [m/s] where straight rolling is stable, ends at the located Hopf (or fold,
    branch) points (:func:`analyses.bifurcation.rolling_stability`)."""
    from .bifurcation import rolling_stability

    return [tuple(sorted((iv.v_start, iv.v_end)))
            for iv in rolling_stability(diagram.hopf.equilibria) if iv.stable]


def multistable_intervals(diagram) -> list[tuple[float, float, int]]:
    """V intervals where two or more stable states coexist (straight rolling and the stable
    orbits of every branch), ``(v_start, v_end, count)``, from the diagram's stable
    intervals."""
    ivs = [(a, b) for a, b, _ in diagram.stable_intervals()]
    ivs += straight_rolling_stable_intervals(diagram)
    edges = sorted({v for iv in ivs for v in iv})
    out: list[tuple[float, float, int]] = []
    for a, b in zip(edges[:-1], edges[1:]):
        if b - a <= 1e-8 * max(1.0, abs(a)):
            continue        # one point located twice (a branch's end and straight rolling's)
        mid = 0.5 * (a + b)
        n = sum(1 for lo, hi in ivs if lo < mid < hi)
        if n >= 2:
            if out and out[-1][2] == n and abs(out[-1][1] - a) <= 1e-12 * max(1.0, abs(a)):
                out[-1] = (out[-1][0], b, n)
            else:
                out.append((a, b, n))
    return out


def plot_bifurcation_diagram(diagram, observable: str = "psi", ax=None, *,
                             annotate: bool = True, v_range: tuple[float, float] | None = None,
                             label: str | None = None, color: str | None = None,
                             shade_multistable: bool | None = None, legend: bool = True,
                             title: str | None = None):
    """Amplitude against V in the style of Figs. 9 and 13.

    Stable solutions green, unstable red (dashed); Hopf points red dots, torus points black
    dots, folds of cycles green dots; straight rolling drawn at its own value of the observable.
    With ``color`` (overlaying several runs) every line of this run takes that colour, stable
    solid and unstable dashed, and ``label`` names the run in the legend.

    Parameters
    ----------
    diagram : BifurcationDiagram
        From :func:`analyses.bifurcation.bifurcation_diagram`.
    observable : str
        'psi' [deg], 'delta' or 'beta' (strut-bottom deflections [mm]), 'lambda' [mm].
    ax : matplotlib Axes, optional
        Where to draw (a new figure otherwise).
    annotate : bool
        Label each stable part of each branch with its own shimmy type.
    v_range : (float, float), optional
        V axis limits [m/s].
    label : str, optional
        The run's name in the legend.
    color : str, optional
        One colour for every line of this run (default: the paper's green/red).
    shade_multistable : bool, optional
        Shade the V intervals where two or more stable states coexist (default: when no
        ``color`` is given, i.e. for a single run).
    legend : bool
        Draw the legend (line styles, special points, the run's label).
    title : str, optional
        The axes title (default: mu, Fz and every non-default parameter).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.5))
    if shade_multistable is None:
        shade_multistable = color is None
    eq = diagram.hopf.equilibria
    from reduced_model.problem import MLGProblem
    prob = MLGProblem(diagram.params)
    p = prob.with_values(V=1.0, Fz=diagram.Fz)
    period = observable == "period"          # straight rolling has none: not drawn
    eq_obs = np.full(len(eq), np.nan) if period else prob.observables(eq.x, p)[observable]

    def line(x, y, state):
        ax.plot(x, y, **stability_style(state, color))

    for i, j in _runs(eq.stable):
        line(eq.param[i:j + 1], eq_obs[i:j + 1], 1 if eq.stable[i] else 0)
    seen: set[str] = set()
    unknown = False
    for br in diagram.branches:
        y = br.period if period else br.observable(observable)
        state = stability_state(br)
        unknown = unknown or bool(np.any(state < 0))
        for i, j in _runs(state):
            line(br.param[i:j + 1], y[i:j + 1], int(state[i]))
        for s in br.special_points:
            if s.type in _MARKERS and s.type != "H":
                k = min(max(s.index, 0), br.param.size - 1)
                ax.plot([s.param], [y[k]], ls="none", **_MARKERS[s.type])
                seen.add(s.type)
        if annotate and br.param.size:
            for a, b, dof in br.stable_intervals():
                if not dof:
                    continue
                mid = 0.5 * (a + b)
                inside = np.flatnonzero(br.stable & (br.param >= min(a, b))
                                        & (br.param <= max(a, b)))
                if inside.size == 0:
                    continue
                k = int(inside[np.argmin(np.abs(br.param[inside] - mid))])
                ax.annotate(_TYPE_NAMES.get(dof, dof), (br.param[k], y[k]),
                            textcoords="offset points", xytext=(3, 4), fontsize=8,
                            color=color or SHIMMY_COLORS.get(dof, "black"))
    for h in diagram.hopf.hopf:
        k = int(np.argmin(np.abs(eq.param - h.param)))
        ax.plot([h.param], [h.period if period else eq_obs[k]], ls="none", **_MARKERS["H"])
        seen.add("H")
    shaded = []
    if shade_multistable:
        for a, b, n in multistable_intervals(diagram):
            ax.axvspan(a, b, color="0.6" if n >= 3 else "0.85", alpha=0.35, zorder=0, lw=0)
            shaded.append(n)
    ax.set_xlabel("V [m/s]")
    ax.set_ylabel(_LABELS.get(observable, observable))
    if v_range:
        ax.set_xlim(*v_range)
    ax.grid(alpha=0.3)
    ax.set_title(title if title is not None else diagram_title(diagram.params, diagram.Fz),
                 fontsize=9)
    if legend:
        handles = [Line2D([], [], color=color or STABLE_COLOR, lw=1.6, label="stable"),
                   Line2D([], [], color=color or UNSTABLE_COLOR, lw=1.0, ls="--",
                          label="unstable")]
        if unknown:
            handles.append(Line2D([], [], label="stability unknown (multipliers failed their "
                                  "check)", **stability_style(-1)))
        handles += [Line2D([], [], ls="none", label=_MARKER_NAMES[t], **_MARKERS[t])
                    for t in _MARKERS if t in seen]
        for n, name in ((2, "bistable"), (3, "tristable")):
            if n in shaded or (n == 2 and any(m > 3 for m in shaded)):
                handles.append(Patch(color="0.6" if n >= 3 else "0.85", alpha=0.35,
                                     label=name))
        if label:
            handles.insert(0, Line2D([], [], color=color or "black", lw=2.0, label=label))
        ax.legend(handles=handles, fontsize=7, loc="best", framealpha=0.8)
    return ax


def diagram_title(params, Fz: float | None = None) -> str:
    """``mu = .. deg, Fz = .. N`` and every parameter that differs from Table 1 (with its
    unit), e.g. ``mu = 0 deg, Fz = 400000 N, c_psi = 600 N m s/rad``."""
    from .runs import nondefault_parameters

    head = f"mu = {params.mu:g} deg" + (f", Fz = {Fz:g} N" if Fz is not None else "")
    rest = [t for t in nondefault_parameters(params) if not t.startswith("mu =")]
    return ", ".join([head] + rest)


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


# ----------------------------------------------------------------------------- runs overlaid
_CURVE_STYLES = {"hopf": dict(color=UNSTABLE_COLOR, ls="-"), "lpc": dict(color=STABLE_COLOR,
                                                                          ls="--"),
                 "tr": dict(color="black", ls=":"),
                 "pd": {"color": "black", "ls": "-."}}


def _curves_of(result) -> list[tuple[str, object]]:
    if hasattr(result, "hopf_curves"):
        return ([("hopf", c) for c in result.hopf_curves] + [("lpc", c) for c in
                                                              result.lpc_curves]
                + [("tr", c) for c in result.tr_curves]
                + [("pd", c) for c in getattr(result, "pd_curves", ())])
    if hasattr(result, "omega"):
        return [("hopf", result)]
    kind = str(getattr(result, "type", "")).lower() or "tr"
    return [(kind if kind in _CURVE_STYLES else "tr", result)]


def plot_runs(runs, y: str = "psi", x: str = "V", *, log_x: bool = False, ax=None,
              labels=None, title: str | None = None):
    """Several saved runs overlaid, one colour per run, in the paper's conventions.

    One-parameter runs (diagrams in V, branches) draw ``y`` (an observable's maximum:
    'psi' [deg], 'delta', 'beta', 'lambda' [mm], or 'period' [s]) against their parameter;
    two-parameter runs (a (V, Fz) diagram, a curve) draw their curves in (V, Fz), Hopf solid,
    folds of cycles dashed, torus curves dotted, in the run's colour.

    Parameters
    ----------
    runs : sequence of Run
        From :func:`analyses.runs.load_run`.
    y, x : str
        What to draw against what (``x`` the runs' continuation parameter, V or Fz).
    log_x : bool
        A logarithmic x axis.
    ax : matplotlib Axes, optional
        Where to draw (a new figure otherwise).
    labels : sequence of str, optional
        The runs' legend labels (default: what differs between them, see
        :func:`analyses.runs.run_labels`).
    title : str, optional
        The title (default: what the runs share).
    """
    from matplotlib.lines import Line2D

    from reduced_model.errors import ParameterError

    from .runs import run_labels

    runs = list(runs)
    if not runs:
        raise ParameterError("plot_runs needs at least one run")
    auto_labels, auto_title = run_labels(runs)
    labels = list(labels) if labels is not None else auto_labels
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 4.8))
    handles = []
    single = len(runs) == 1
    for k, (run, label) in enumerate(zip(runs, labels)):
        color = None if single else RUN_COLORS[k % len(RUN_COLORS)]
        res = run.result
        if hasattr(res, "branches") and hasattr(res, "hopf"):
            if x != "V":
                raise ParameterError(f"--x {x}: run {run.name!r} is a diagram in V")
            plot_bifurcation_diagram(res, y, ax, label=None, color=color, legend=single,
                                     annotate=single, title="")
        elif hasattr(res, "observable") and hasattr(res, "param_name"):        # a branch
            if res.param_name != x:
                raise ParameterError(f"--x {x}: run {run.name!r} is a branch in "
                                     f"{res.param_name}")
            yy = res.period if y == "period" else res.observable(y)
            state = stability_state(res)
            for i, j in _runs(state):
                ax.plot(res.param[i:j + 1], yy[i:j + 1], **stability_style(int(state[i]), color))
            for s in res.special_points:
                if s.type in _MARKERS:
                    kk = min(max(s.index, 0), res.param.size - 1)
                    ax.plot([s.param], [yy[kk]], ls="none", **_MARKERS[s.type])
            ax.set_xlabel(f"{x} [{'m/s' if x == 'V' else 'N'}]")
            ax.set_ylabel(_LABELS.get(y, y))
        else:                                                     # curves in (V, Fz)
            for kind, c in _curves_of(res):
                style = dict(_CURVE_STYLES[kind])
                if color:
                    style["color"] = color
                ax.plot(c.a, c.b, lw=1.3, **style)
                for sp in getattr(c, "special_points", ()):
                    ax.plot([sp.a], [sp.b], "o", color="black", ms=4, zorder=5)
            ax.set_xlabel("V [m/s]")
            ax.set_ylabel("Fz [N]")
        if not single:
            handles.append(Line2D([], [], color=color, lw=2.0, label=label))
    if not single:
        handles += [Line2D([], [], color="0.3", lw=1.6, label="stable"),
                    Line2D([], [], color="0.3", lw=1.0, ls="--", label="unstable")]
        ax.legend(handles=handles, fontsize=7, loc="best", framealpha=0.8)
    if log_x:
        ax.set_xscale("log")
    ax.grid(alpha=0.3)
    ax.set_title(title if title is not None else auto_title, fontsize=9)
    return ax
