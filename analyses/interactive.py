"""An interactive page of saved runs: one self-contained HTML file to explore rather than read.

:func:`runs_html` draws the runs of :func:`analyses.plotting.plot_runs` with plotly (an
optional extra: ``pip install 'mlg-shimmy[interactive]'``): every orbit's hover shows V, the
period, the largest non-trivial Floquet multiplier's modulus, the shimmy type and the
stability; every special point its label (the one ``mlg-shimmy show`` prints), type, V and
period. Clicking a run in the legend hides or shows all of it (its traces share one legend
group). The page embeds plotly's script, so it opens with no network.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from reduced_model.errors import ParameterError
from reduced_model.io import atomic_write_text

from .plotting import _runs, stability_state

__all__ = ["runs_figure", "runs_html"]

_STABLE, _UNSTABLE = "#1a9c3c", "#d62728"
_POINT_COLORS = {"H": "#d62728", "TR": "black", "LPC": "#1a9c3c", "PD": "#1f77b4",
                 "BP": "#9467bd", "EP": "#7f7f7f"}
_RUN_COLORS = ("#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#17becf", "#e377c2", "#7f7f7f",
               "#bcbd22")
_AXIS = {"psi": "max psi [deg]", "delta": "max delta~ [mm]", "beta": "max beta~ [mm]",
         "lambda": "max lambda [mm]", "period": "period [s]"}


def _plotly():
    try:
        import plotly.graph_objects as go
    except ImportError:
        raise ParameterError("the interactive page needs plotly: pip install "
                             "'mlg-shimmy[interactive]' (or pip install plotly)") from None
    return go


def _largest_nontrivial(mult: np.ndarray) -> np.ndarray:
    mods = np.abs(np.asarray(mult))
    if mods.ndim != 2 or mods.shape[1] < 2:
        return np.full(mods.shape[0] if mods.ndim else 0, math.nan)
    trivial = np.argmin(np.abs(mods - 1.0), axis=1)
    mods = mods.copy()
    mods[np.arange(mods.shape[0]), trivial] = -np.inf
    return mods.max(axis=1)


def _branch_traces(go, br, y: str, name: str, color: str | None, first: bool) -> list:
    yy = br.period if y == "period" else br.observable(y)
    mu = _largest_nontrivial(br.multipliers)
    text = [f"V = {v:.4f} m/s<br>T = {T:.5f} s<br>|mu| max (non-trivial) = {m:.4f}<br>"
            f"type: {d or '-'}<br>{s}"
            for v, T, m, d, s in zip(br.param, br.period, mu, br.dominant_dof, br.stability)]
    out = []
    state = stability_state(br)
    for i, j in _runs(state):
        st = int(state[i])
        line = (dict(color="#8c8c8c", width=1.2, dash="dot") if st < 0 else
                dict(color=color or (_STABLE if st else _UNSTABLE), width=2.2 if st else 1.2,
                     dash="solid" if st else "dash"))
        out.append(go.Scatter(
            x=br.param[i:j + 1], y=yy[i:j + 1], mode="lines", legendgroup=name, name=name,
            showlegend=first and not out, hovertext=text[i:j + 1], hoverinfo="text",
            line=line))
    return out


def runs_figure(runs, y: str = "psi", x: str = "V", *, log_x: bool = False,
                labels=None, title: str | None = None):
    """A plotly Figure of ``runs`` (:class:`analyses.runs.Run`), one legend group per
    run (see the module docstring)."""
    go = _plotly()
    from .runs import run_labels

    runs = list(runs)
    if not runs:
        raise ParameterError("the interactive page needs at least one run")
    auto_labels, auto_title = run_labels(runs)
    labels = list(labels) if labels is not None else auto_labels
    fig = go.Figure()
    single = len(runs) == 1
    for k, (run, name) in enumerate(zip(runs, labels)):
        color = None if single else _RUN_COLORS[k % len(_RUN_COLORS)]
        res = run.result
        if hasattr(res, "branches") and hasattr(res, "hopf"):
            branches = list(res.branches)
        elif hasattr(res, "observable") and hasattr(res, "param_name"):
            branches = [res]
        else:
            raise ParameterError(f"run {run.name!r} ({type(res).__name__}) has no branches "
                                 f"in one parameter to draw interactively")
        for br in branches:
            if br.param_name != x:
                raise ParameterError(f"--x {x}: run {run.name!r} is in {br.param_name}")
            for tr in _branch_traces(go, br, y, name, color, first=not fig.data or all(
                    t.legendgroup != name for t in fig.data)):
                fig.add_trace(tr)
        pts = [lp for lp in run.points if lp.type in _POINT_COLORS and lp.type != "EP"]
        if pts:
            xs, ys, text, cols = [], [], [], []
            for lp in pts:
                p, br = lp.point, lp.branch
                if not hasattr(br, "observable"):
                    continue                         # straight rolling: drawn at zero
                kk = min(max(int(p.index), 0), len(br) - 1)
                yy = br.period if y == "period" else br.observable(y)
                xs.append(float(p.param))
                ys.append(float(getattr(p, "period", math.nan)) if y == "period" and
                          lp.type == "H" else float(yy[kk]))
                text.append(f"label {lp.label}: {lp.type}<br>V = {float(p.param):.4f} m/s<br>"
                            f"T = {float(getattr(p, 'period', math.nan)):.5f} s<br>{lp.where}")
                cols.append(_POINT_COLORS[lp.type])
            fig.add_trace(go.Scatter(x=xs, y=ys, mode="markers", legendgroup=name,
                                     name=f"{name}: special points", showlegend=False,
                                     hovertext=text, hoverinfo="text",
                                     marker=dict(color=cols, size=8,
                                                 line=dict(color="white", width=0.5))))
    fig.update_layout(title=title if title is not None else auto_title,
                      xaxis_title=f"{x} [{'m/s' if x == 'V' else 'N'}]",
                      yaxis_title=_AXIS.get(y, y), template="plotly_white",
                      legend=dict(title="runs (click to hide/show)"), hovermode="closest")
    if log_x:
        fig.update_xaxes(type="log")
    return fig


def runs_html(runs, path: str | Path, y: str = "psi", x: str = "V", *, log_x: bool = False,
              labels=None, title: str | None = None) -> Path:
    """Write the interactive page of ``runs`` to ``path`` (self-contained HTML, atomically)
    and return the path."""
    fig = runs_figure(runs, y, x, log_x=log_x, labels=labels, title=title)
    html = fig.to_html(include_plotlyjs=True, full_html=True,
                       div_id="runs-plot", config={"displaylogo": False})
    path = Path(path)
    atomic_write_text(path, html)
    return path
