"""Figures of the operational analysis.

* :func:`plot_path_risk` - the path over the (V, Fz) diagram, coloured by what can happen
  (safe / hysteresis / shimmy / no stable orbit), with the bifurcation points it crosses; the
  psi amplitude and frequency of every branch along the path; the risk table as bars.
* :func:`plot_damper` - the curves of a damper study in (V, c) (counted parts solid), the
  limiting point and the minimum damping; for a box study also the damping needed per load.
* :func:`plot_damper_study` - minimum damping against mu, labelled by the limiting type.
"""

from __future__ import annotations

import math

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..plotting import SHIMMY_COLORS, STABLE_COLOR, UNSTABLE_COLOR
from .risk import CrossingCurves, PathRisk, status_along

__all__ = [
    "DOF_COLORS",
    "STATUS_COLORS",
    "plot_damper",
    "plot_damper_study",
    "plot_path_risk",
]

#: Colours of the path by status.
STATUS_COLORS = {"safe": "#2ca02c", "hysteresis": "#ff9f1c", "shimmy": "#d62728",
                 "no_stable_orbit": "#9467bd", "not_searched": "#bbbbbb",
                 "stable_rolling": "#98df8a"}
#: Colours of the shimmy types.
DOF_COLORS = SHIMMY_COLORS     # the shimmy types' colours of every figure
_CURVE_STYLE = {"H": dict(color=UNSTABLE_COLOR, lw=1.2), "LPC": dict(color=STABLE_COLOR, lw=1.1),
                "TR": dict(color="black", lw=0.9)}
_EVENT_MARK = {"H": ("o", UNSTABLE_COLOR), "LPC": ("s", STABLE_COLOR), "TR": ("D", "black"),
               "PD": ("^", "tab:purple"), "BP": ("v", "0.3")}
_KIND_LABEL = {"straight_rolling_unstable": "straight rolling unstable",
               "stable_shimmy": "stable shimmy", "hysteresis": "hysteresis (after a push)",
               "no_stable_orbit": "no stable orbit",
               "not_searched": "unstable, isolas not searched"}


def _xaxis(risk: PathRisk, s: np.ndarray) -> tuple[np.ndarray, str]:
    if risk.path.v_monotone:
        return risk.path.evaluate(s)[0], "V [m/s]"
    return s, "arc length s [m/s]"


def plot_path_risk(risk: PathRisk, *, diagram=None, curves: CrossingCurves | None = None,
                   title: str | None = None) -> plt.Figure:
    """The path over the (V, Fz) diagram and the branches along it.

    Parameters
    ----------
    risk : PathRisk
        A path analysis.
    diagram : Diagram2D, optional
        A two-parameter diagram (:func:`analyses.diagram2d.two_parameter_diagram`) drawn
        under the path with its regions.
    curves : CrossingCurves, optional
        The curves through the path's bifurcation points
        (:func:`analyses.operations.risk.crossing_curves`), drawn when no diagram is given.
    title : str, optional
        Figure title (default: mu and the path description).
    """
    fig = plt.figure(figsize=(13, 7.5), constrained_layout=True)
    gs = fig.add_gridspec(3, 2, width_ratios=[1.05, 1], height_ratios=[1.2, 1, 0.55])
    ax_p = fig.add_subplot(gs[:, 0])
    ax_a = fig.add_subplot(gs[0, 1])
    ax_f = fig.add_subplot(gs[1, 1], sharex=ax_a)
    ax_t = fig.add_subplot(gs[2, 1], sharex=ax_a)
    path = risk.path
    s, V, Fz = path.sample(600)
    # ---------------------------------------------------------------- the plane
    if diagram is not None:
        from ..plotting2d import plot_diagram2d
        plot_diagram2d(diagram, ax_p, labels=False)
    elif curves is not None:
        for c in curves.curves:
            ax_p.plot(c.V, c.Fz, **_CURVE_STYLE.get(c.type, {}), zorder=2)
    st = status_along(risk, 0.5 * (s[:-1] + s[1:]))
    k0 = 0
    for k in range(1, st.size + 1):          # one polyline per run of equal status
        if k == st.size or st[k] != st[k0]:
            ax_p.plot(V[k0:k + 1], Fz[k0:k + 1], color=STATUS_COLORS[st[k0]], lw=4.0,
                      solid_capstyle="butt", solid_joinstyle="round", zorder=4)
            k0 = k
    k_arrow = int(0.55 * s.size)
    ax_p.annotate("", xy=(V[k_arrow + 3], Fz[k_arrow + 3]), xytext=(V[k_arrow], Fz[k_arrow]),
                  arrowprops=dict(arrowstyle="-|>", color="black", lw=1.2), zorder=6)
    for e in risk.events:
        mk, col = _EVENT_MARK.get(e.type, ("x", "0.3"))
        ax_p.plot([e.V], [e.Fz], mk, color=col, mfc="white" if e.type == "H" else col,
                  ms=6, zorder=7)
    vmax = max(float(np.max(V)) * 1.15, 1.0)
    fmax = max(float(np.max(Fz)) * 1.2, 1e4)
    if diagram is None:
        ax_p.set_xlim(0.0, vmax)
        ax_p.set_ylim(0.0, fmax)
    ax_p.set_xlabel("V [m/s]")
    ax_p.set_ylabel("Fz [N]")
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color=STATUS_COLORS[k], lw=4, label=lab) for k, lab in
               (("safe", "safe"), ("hysteresis", "hysteresis: shimmy after a push"),
                ("shimmy", "straight rolling unstable: shimmy"),
                ("no_stable_orbit", "unstable, no stable orbit"))]
    handles += [Line2D([], [], color=STATUS_COLORS[k], lw=4, label=lab) for k, lab in
                (("not_searched", "unstable, isolas not searched"),
                 ("stable_rolling", "stable rolling, isolas not searched")) if k in set(st)]
    handles += [Line2D([], [], ls="", marker=_EVENT_MARK[t][0], color=_EVENT_MARK[t][1],
                       mfc="white" if t == "H" else _EVENT_MARK[t][1], label=lab)
                for t, lab in (("H", "Hopf"), ("LPC", "fold of cycles"), ("TR", "torus"))]
    if curves is not None and diagram is None:
        handles += [Line2D([], [], **_CURVE_STYLE[t], label=f"{lab} curve") for t, lab in
                    (("H", "Hopf"), ("LPC", "fold"), ("TR", "torus"))
                    if any(c.type == t for c in curves.curves)]
    ax_p.legend(handles=handles, fontsize=7, loc="upper right", framealpha=0.9)
    ax_p.set_title((title or f"mu = {risk.params.mu:g} deg: {path.description}")
                   + ("" if risk.complete else f" - INCOMPLETE ({risk.status})"), fontsize=9)
    # ---------------------------------------------------------------- branches along the path
    _, xlabel = _xaxis(risk, s)
    eq = risk.equilibria
    xe, _ = _xaxis(risk, eq.param)
    for k in range(eq.param.size - 1):
        ok = eq.n_unstable[k] == 0 and eq.n_unstable[k + 1] == 0
        ax_a.plot(xe[k:k + 2], [0, 0], color=STABLE_COLOR if ok else UNSTABLE_COLOR,
                  ls="-" if ok else "--", lw=1.5)
    for br in risk.branches:
        xb, _ = _xaxis(risk, br.param)
        amp = br.observable("psi", "amp")
        fr = 1.0 / br.period
        stb = br.stable
        for k in range(br.param.size - 1):
            ok = bool(stb[k] and stb[k + 1])
            col = DOF_COLORS.get(br.dominant_dof[k], "0.4") if ok else UNSTABLE_COLOR
            ls = "-" if ok else ":"
            ax_a.plot(xb[k:k + 2], amp[k:k + 2], color=col, ls=ls, lw=1.6 if ok else 1.0)
            ax_f.plot(xb[k:k + 2], fr[k:k + 2], color=col, ls=ls, lw=1.6 if ok else 1.0)
    for e in risk.events:
        mk, col = _EVENT_MARK.get(e.type, ("x", "0.3"))
        xe_, _ = _xaxis(risk, np.array([e.s]))
        y = e.psi_amp_deg if e.branch >= 0 else 0.0
        ax_a.plot(xe_, [y], mk, color=col, mfc="white" if e.type == "H" else col, ms=5)
    ax_a.set_ylabel("psi amplitude [deg]")
    ax_f.set_ylabel("frequency [Hz]")
    ax_a.grid(alpha=0.3)
    ax_f.grid(alpha=0.3)
    handles = [Line2D([], [], color=DOF_COLORS[d], lw=1.6, label=f"stable {d}-shimmy")
               for d in ("psi", "delta", "beta")]
    handles.append(Line2D([], [], color=UNSTABLE_COLOR, ls=":", label="unstable orbits"))
    ax_a.legend(handles=handles, fontsize=7, loc="upper right")
    # ---------------------------------------------------------------- the risk table as bars
    rows = []
    for iv in risk.intervals:
        rows.append((iv.category, iv.dominant_dof))
    labels = list(dict.fromkeys(rows))
    for iv in risk.intervals:
        y = labels.index((iv.category, iv.dominant_dof))
        xa, _ = _xaxis(risk, np.array([iv.s_start, iv.s_end]))
        col = {"straight_rolling_unstable": "0.45", "stable_shimmy": STATUS_COLORS["shimmy"],
               "hysteresis": STATUS_COLORS["hysteresis"],
               "no_stable_orbit": STATUS_COLORS["no_stable_orbit"],
               "not_searched": STATUS_COLORS["not_searched"]}[iv.category]
        ax_t.plot(xa, [y, y], color=col, lw=7, solid_capstyle="butt")
    ax_t.set_yticks(range(len(labels)))
    ax_t.set_yticklabels([f"{_KIND_LABEL[k]}{' ' + d if d else ''}" for k, d in labels],
                         fontsize=7)
    ax_t.set_ylim(-0.7, max(len(labels) - 0.3, 0.7))
    ax_t.invert_yaxis()
    ax_t.set_xlabel(xlabel)
    if risk.path.v_monotone and risk.path.V[0] > risk.path.V[-1]:
        ax_a.invert_xaxis()
    plt.setp(ax_a.get_xticklabels(), visible=False)
    plt.setp(ax_f.get_xticklabels(), visible=False)
    return fig


def plot_damper(result, *, ax=None) -> plt.Figure:
    """Curves of a damper study against V (counted parts solid, others dotted), the limiting
    point and the minimum damping; a box study adds the damping each load line needs."""
    box = result.region == "box"
    if ax is None:
        if box:
            fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12.5, 5), constrained_layout=True,
                                          gridspec_kw={"width_ratios": [1.4, 1]})
        else:
            fig, ax = plt.subplots(figsize=(7.5, 5), constrained_layout=True)
            ax2 = None
    else:
        fig, ax2 = ax.figure, None
    fz_all = sorted({float(np.round(np.median(p.Fz), 3)) for p in result.paths})
    cmap = plt.get_cmap("viridis")
    for cv in result.curves:
        if cv.x.size == 0 or cv.coordinate == "Fz":
            continue
        st = _CURVE_STYLE[cv.type]
        if box and cv.coordinate == "s" and len(fz_all) > 1:
            fz = float(np.median(cv.Fz))
            col = cmap(fz_all.index(min(fz_all, key=lambda f: abs(f - fz))) /
                       max(len(fz_all) - 1, 1))
        else:
            col = st["color"]
        x = cv.V
        y = cv.c
        m = cv.counted
        ax.plot(x, y, color=col, lw=0.7, ls=":")
        yc = np.where(m, y, np.nan)
        ax.plot(x, yc, color=col, lw=st["lw"] + 0.4,
                ls="-" if cv.type == "H" else ("--" if cv.type == "LPC" else "-."))
    lim = result.limiting
    c0 = getattr(result.params, result.damper)
    ax.axhline(c0, color="0.5", lw=0.8, ls="--")
    ax.annotate(f"baseline {c0:g}", (ax.get_xlim()[0], c0), fontsize=7, color="0.4",
                xytext=(3, 3), textcoords="offset points")
    if not result.complete:
        ax.set_title(f"incomplete ({result.status}): no verdict", fontsize=9)
    elif result.feasible and math.isfinite(result.c_min):
        ax.axhline(result.c_min, color="black", lw=1.0)
        ax.plot([lim.V], [lim.damping], "*", color="gold", mec="black", ms=14, zorder=6)
        ax.annotate(f"{result.damper} = {result.c_min:.1f} N m s/rad\n"
                    f"{lim.type} of {lim.dominant_dof}-shimmy at V = {lim.V:.2f} m/s, "
                    f"Fz = {lim.Fz:.3g} N", (lim.V, lim.damping), fontsize=8,
                    xytext=(8, 8), textcoords="offset points")
    else:
        ax.set_title(f"infeasible: {', '.join(result.persistent)} persist up to "
                     f"{result.c_search_max:g}", fontsize=9)
    ax.set_xlabel("V [m/s]")
    ax.set_ylabel(f"{result.damper} [N m s/rad]")
    ax.set_ylim(0, max(1.25 * np.nanmax([result.c_min if math.isfinite(result.c_min) else 0,
                                         c0] + [cv.c_top for cv in result.curves
                                                if math.isfinite(cv.c_top)]), 1.0))
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color="0.2", ls="-", label="Hopf (straight rolling)"),
               Line2D([], [], color="0.2", ls="--", label="fold of stable cycles"),
               Line2D([], [], color="0.2", ls="-.", label="torus of stable cycles"),
               Line2D([], [], color="0.2", ls=":", lw=0.7, label="not bounding stable motion")]
    ax.legend(handles=handles, fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    if not (box and ax2 is not None):
        if not ax.get_title():
            ax.set_title(f"mu = {result.params.mu:g} deg: damper study along "
                         f"{result.paths[0].description}", fontsize=9)
        return fig
    state = (f"incomplete ({result.status})" if not result.complete else
             f"{result.damper} >= {result.c_min:.1f}" if result.feasible else
             f"infeasible: {', '.join(result.persistent)} persist")
    ax.set_title(f"mu = {result.params.mu:g} deg: box V in [{result.box[0]:g}, "
                 f"{result.box[1]:g}] m/s, Fz <= {result.box[3]:g} N ({state}; lines coloured "
                 "by Fz, dark = low)", fontsize=9)
    # damping needed per load line
    per = {}
    for cv in result.curves:
        if cv.coordinate != "s" or not math.isfinite(cv.c_top):
            continue
        fz = float(np.median(cv.Fz))
        per[fz] = max(per.get(fz, 0.0), cv.c_top)
    if per:
        f = np.array(sorted(per))
        ax2.plot(f, [per[x] for x in f], "o-", color="0.2", label="highest curve top per line")
    for cv in result.curves:
        if cv.coordinate == "Fz" and cv.x.size:
            ax2.plot(cv.Fz, np.where(cv.counted, cv.c, np.nan), color=_CURVE_STYLE[cv.type][
                "color"], lw=1.0, label=f"{cv.type} curve in (Fz, c) at V = {cv.V[0]:.3g}")
    if result.feasible:
        ax2.plot([lim.Fz], [lim.damping], "*", color="gold", mec="black", ms=14)
    ax2.axhline(c0, color="0.5", lw=0.8, ls="--")
    ax2.set_xlabel("Fz [N]")
    ax2.set_ylabel(f"{result.damper} needed [N m s/rad]")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=7)
    return fig


def plot_damper_study(study, ax=None) -> "plt.Figure":
    """Minimum damping against mu, marked by the limiting shimmy type. Angles where the damper
    alone cannot remove every shimmy are drawn as crosses at the top with the persistent types;
    hollow markers give what the other types need there."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(7.5, 4.8), constrained_layout=True)
    else:
        fig = ax.figure
    res = sorted(study.results, key=lambda r: r.params.mu)
    partial = [v for r in res for v in r.by_type().values() if not isinstance(v, str)]
    top = max([r.c_min for r in res if r.feasible] + partial
              + [getattr(res[0].params, res[0].damper)])
    for k, r in enumerate(res):
        mu = r.params.mu
        if r.feasible:
            d = r.limiting.dominant_dof
            ax.plot([mu], [r.c_min], "o", ms=9, color=DOF_COLORS.get(d, "0.4"))
            ax.annotate(f"{r.c_min:.0f}\n{r.limiting.type}, V={r.limiting.V:.1f}",
                        (mu, r.c_min), fontsize=7, xytext=(6, -4), textcoords="offset points")
            continue
        kinds = (sorted({p.split("(")[-1].rstrip(")") for p in r.persistent}) if r.complete
                 else [f"incomplete ({r.status})"])
        ax.plot([mu], [1.12 * top], "x", ms=10, color="black")
        ax.annotate("+".join(kinds), (mu, 1.12 * top), fontsize=7, ha="center",
                    xytext=(0, 7 if k % 2 == 0 else -14), textcoords="offset points")
        for dof, v in r.by_type().items():
            if not isinstance(v, str):
                ax.plot([mu], [v], "o", ms=8, mfc="white", color=DOF_COLORS.get(dof, "0.4"))
    c0 = getattr(res[0].params, res[0].damper)
    ax.axhline(c0, color="0.5", ls="--", lw=0.8)
    ax.axhline(1.12 * top, color="0.8", lw=0.6)
    ax.set_xlabel("side-stay angle mu [deg]")
    ax.set_ylabel(f"minimum {res[0].damper} [N m s/rad]")
    ax.set_ylim(0, 1.25 * top)
    ax.grid(alpha=0.3)
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], ls="", marker="o", color=DOF_COLORS[d], label=f"{d}-shimmy limits")
               for d in ("psi", "delta", "beta")]
    handles += [Line2D([], [], ls="", marker="o", mfc="white", color="0.3",
                       label="needed by one type (others persist)"),
                Line2D([], [], ls="", marker="x", color="black",
                       label=f"not removable by {res[0].damper} alone"),
                Line2D([], [], ls="--", color="0.5", label=f"baseline {c0:g}")]
    ax.legend(handles=handles, fontsize=7, loc="center right")
    return fig
