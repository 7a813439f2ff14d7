"""The report's interactive page: its diagrams (every model's cycle branches on each slice of
the diagram section, and the freeplay branch) drawn with plotly, one self-contained HTML file
(``interactive.html``) beside ``report.html``, which links to it.

plotly is an optional extra (``pip install -e ".[interactive]"``; also in ``test``), not part
of the plain install: without it no page is written and the report says how to get it. The
page follows :mod:`analyses.interactive` (the one of ``mlg-shimmy plot --html``): the paper's
colours (stable green, unstable red dashed, unknown grey dotted), one legend group per model
(a click hides or shows it), the hover giving V, the amplitude, the stability and the shimmy
type of each orbit, special points with their type and V. The report keeps only what its
figures need of a branch (:class:`comparison.diagrams.BranchTrace`), so the page is drawn from
those, not from saved runs.
"""

from __future__ import annotations

import html
import importlib
import math
from pathlib import Path

import numpy as np

from reduced_model.io import atomic_write_text

from .metrics import REFERENCE_MODEL

__all__ = ["INTERACTIVE_FILE", "INTERACTIVE_HINT", "plotly_available", "write_interactive"]

#: The page's file name (beside report.html).
INTERACTIVE_FILE = "interactive.html"
#: What the report says when plotly is missing.
INTERACTIVE_HINT = ("No interactive page of the diagrams: it needs plotly, an optional extra "
                    "(pip install -e \".[interactive]\"); run the report again after "
                    "installing it.")

_STABLE, _UNSTABLE, _UNKNOWN = "#1a9c3c", "#d62728", "#8c8c8c"
_POINT = {"H": "#d62728", "TR": "black", "LPC": "#1a9c3c", "PD": "#17becf", "BP": "#9467bd"}
#: Line dash and width of each model (the model is told by the line, stability by colour).
_MODEL_LINE = {REFERENCE_MODEL: ("solid", 5.0, 0.35), "paper's equations": ("dash", 1.6, 0.9),
               "multibody matched": ("dot", 2.2, 1.0),
               "multibody matched+gyro": ("dashdot", 1.4, 0.9),
               "multibody physical": ("longdash", 1.4, 0.9),
               "multibody physical+gyro": ("longdashdot", 1.4, 0.9)}


def _go():
    """plotly.graph_objects, or None when plotly is not importable."""
    try:
        return importlib.import_module("plotly.graph_objects")
    except ImportError:
        return None


def plotly_available() -> bool:
    """Whether plotly is importable (the interactive page can be written)."""
    return _go() is not None


def _segments(V, y, state):
    """Runs of constant stability state, each joined to the next at its last point."""
    out, i, n = [], 0, len(V)
    while i < n:
        j = i
        while j + 1 < n and state[j + 1] == state[i]:
            j += 1
        k = min(j + 1, n - 1)
        out.append((i, k, int(state[i])))
        i = j + 1
    return out


def _traces(go, V, y, state, model: str, dof, shown: set, extra: str = "") -> list:
    dash, width, alpha = _MODEL_LINE.get(model, ("solid", 1.6, 1.0))
    words = {1: "stable", 0: "unstable", -1: "stability unknown"}
    out = []
    if model not in shown:
        # the legend entry: the model's line in grey (the colour means stability)
        out.append(go.Scatter(x=[None], y=[None], mode="lines", name=model, legendgroup=model,
                              showlegend=True, opacity=max(alpha, 0.6), hoverinfo="skip",
                              line=dict(color="#555555", width=width, dash=dash)))
        shown.add(model)
    for i, k, st in _segments(V, y, state):
        col = _STABLE if st == 1 else _UNSTABLE if st == 0 else _UNKNOWN
        ds = "dot" if st < 0 else "dash" if (st == 0 and dash == "solid") else dash
        text = [f"{html.escape(model)}{extra}<br>V = {v:.5f} m/s<br>psi = {a:.5f} deg<br>"
                f"{words[st]}" + (f"<br>type: {dof[m]}" if dof is not None and dof[m] else "")
                for m, (v, a) in enumerate(zip(V[i:k + 1], y[i:k + 1]), start=i)]
        out.append(go.Scatter(x=np.asarray(V[i:k + 1]), y=np.asarray(y[i:k + 1]),
                              mode="lines", name=model, legendgroup=model,
                              showlegend=False, opacity=alpha,
                              line=dict(color=col, width=width if st == 1 else
                                        max(width * 0.6, 1.2), dash=ds),
                              hovertext=text, hoverinfo="text"))
    return out


def _points(go, xs, ys, types, model: str, labels) -> object:
    return go.Scatter(x=xs, y=ys, mode="markers", name=f"{model}: special points",
                      legendgroup=model, showlegend=False, hovertext=labels, hoverinfo="text",
                      marker=dict(color=[_POINT.get(t, "grey") for t in types], size=9,
                                  line=dict(color="white", width=0.6)))


def _slice_figure(go, res, spec):
    fig = go.Figure()
    shown: set = set()
    for model, _ in res.models:
        o = res.slice_of(model, spec.name)
        if o is None:
            continue
        traces = ([o.rolling] if o.rolling is not None else []) + list(o.branches)
        for k, b in enumerate(traces):
            ok = np.asarray(b.stable, bool)
            state = np.where(ok, 1, 0)
            for t in _traces(go, np.asarray(b.V), np.asarray(b.psi_max), state, model,
                             b.dominant_dof, shown, extra="" if k or o.rolling is None else
                             " (straight rolling)"):
                fig.add_trace(t)
        xs, ys, ts, lab = [], [], [], []
        if o.rolling is not None:
            for h in o.hopf:
                j = int(np.argmin(np.abs(np.asarray(o.rolling.V) - h)))
                xs.append(h), ys.append(float(o.rolling.psi_max[j])), ts.append("H")
                lab.append(f"{html.escape(model)}: Hopf point<br>V = {h:.6f} m/s")
        for sp in o.special:
            b = o.branches[sp.branch]
            j = int(np.argmin(np.abs(np.asarray(b.V) - sp.V)))
            xs.append(sp.V), ys.append(float(b.psi_max[j])), ts.append(sp.type)
            lab.append(f"{html.escape(model)}: {sp.type} ({sp.dominant_dof}-shimmy)<br>V = {sp.V:.6f} "
                       f"m/s<br>T = {sp.period:.6f} s")
        if xs:
            fig.add_trace(_points(go, xs, ys, ts, model, lab))
    fig.update_layout(title=f"{spec.name}: {spec.where}", xaxis_title="V [m/s]",
                      yaxis_title="max psi [deg]", template="plotly_white",
                      legend=dict(title="models (click to hide/show)"), hovermode="closest")
    return fig


def _freeplay_figure(go, fp):
    from .freeplay import branch_trace

    fig = go.Figure()
    shown: set = set()
    if fp.rolling is not None:
        for t in _traces(go, *fp.rolling, REFERENCE_MODEL, None, shown,
                         extra=" (straight rolling)"):
            fig.add_trace(t)
    xs, ys, ts, lab = [], [], [], []
    for h in fp.rolling_hopf:
        xs.append(h), ys.append(0.0), ts.append("H")
        lab.append(f"Hopf point of straight rolling<br>V = {h:.6f} m/s")
    b = fp.branch
    if b is not None:
        V, y, state = branch_trace(b)
        for t in _traces(go, V, y, state, REFERENCE_MODEL, None, shown,
                         extra=" (freeplay cycles)"):
            fig.add_trace(t)
        for p in b.special:
            if p.type != "H":
                xs.append(p.param), ys.append(p.amplitude), ts.append(p.type)
                lab.append(f"{p.type}<br>V = {p.param:.6f} m/s<br>psi = {p.amplitude:.5f} deg")
    if xs:
        fig.add_trace(_points(go, xs, ys, ts, REFERENCE_MODEL, lab))
    for o in fp.orbits:
        if o.converged:
            fig.add_trace(go.Scatter(
                x=[fp.spec.V], y=[o.psi_amp_deg], mode="markers", name=f"{o.model}: cycle",
                hovertext=[f"{html.escape(o.model)}<br>V = {fp.spec.V:g} m/s<br>psi = "
                           f"{o.psi_amp_deg:.7f} deg<br>f = {o.freq_hz:.7f} Hz"],
                hoverinfo="text", marker=dict(size=10, symbol="circle-open")))
    if math.isfinite(fp.v_linear_hopf):
        fig.add_vline(x=fp.v_linear_hopf, line=dict(color="grey", dash="dash", width=1),
                      annotation_text=f"linear critical speed {fp.v_linear_hopf:.4f} m/s")
    fig.update_layout(title=f"Freeplay: {fp.spec.where}", xaxis_title="V [m/s]",
                      yaxis_title="psi amplitude [deg]", template="plotly_white",
                      hovermode="closest")
    return fig


def write_interactive(out: str | Path, diagrams=None, slices=(), freeplay=None) -> dict:
    """Write :data:`INTERACTIVE_FILE` into ``out`` when plotly is importable.

    Parameters
    ----------
    out : path
        The report's directory (or its staging directory).
    diagrams : DiagramResults or None
        The diagram section's results (None: no slices on the page).
    slices : sequence of DiagramSlice
        The slices to draw.
    freeplay : FreeplayOutcome or None
        The freeplay section's outcome.

    Returns
    -------
    dict
        ``{"file": name, "panels": [titles]}`` (written), or ``{"hint": sentence}`` (plotly
        missing, or nothing to draw): ``tables.interactive`` of summary.json.
    """
    if diagrams is None and freeplay is None:
        return {"hint": "No interactive page: no diagram to draw (quick report)."}
    go = _go()
    if go is None:
        return {"hint": INTERACTIVE_HINT}
    figs = []
    if diagrams is not None:
        figs += [_slice_figure(go, diagrams, spec) for spec in slices
                 if any(diagrams.slice_of(m, spec.name) is not None for m, _ in
                        diagrams.models)]
    if freeplay is not None and (freeplay.branch is not None or freeplay.orbits):
        figs.append(_freeplay_figure(go, freeplay))
    if not figs:
        return {"hint": "No interactive page: no diagram to draw (quick report)."}
    body = []
    for k, f in enumerate(figs):
        body.append(f.to_html(full_html=False, include_plotlyjs=(k == 0),
                              div_id=f"panel-{k}", config={"displaylogo": False}))
    titles = [f.layout.title.text for f in figs]
    page = ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            "<title>mlg-shimmy report: interactive diagrams</title></head><body "
            "style='font-family: sans-serif; margin: 1.5em'>"
            "<h1>Cross-validation report: the diagrams, interactive</h1>"
            "<p>Hover a line: V, amplitude, stability and shimmy type of the orbit; click a "
            "model in a legend to hide or show it. <a href='report.html'>Back to the "
            "report</a>.</p>" + "".join(body) + "</body></html>\n")
    path = Path(out) / INTERACTIVE_FILE
    atomic_write_text(path, page)
    return {"file": INTERACTIVE_FILE, "panels": titles}
