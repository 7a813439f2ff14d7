"""The paper's numbers against the project's: computed, tabulated, and checked for staleness.

Every row of the generated tables in docs/validation.md is one statement of the paper
(:mod:`reduced_model.paper_numbers`) with the value the project computes for it through its
public API (:func:`reduced_model.simulate`, :func:`reduced_model.linear_analysis`,
:func:`analyses.bifurcation.hopf_points`, :func:`~analyses.bifurcation.
bifurcation_diagram`, :func:`~analyses.diagram2d.two_parameter_diagram`). The command
``mlg-shimmy validate`` (:mod:`mlg_shimmy.commands.validate`) computes them and rewrites the
tables between their markers, keeping the hand-written text around them.

Cost tiers
----------
Each group of rows belongs to a tier, so that the test suite can check the committed numbers
without recomputing the expensive ones more than once:

``cheap`` (1.2 s with the compiled code cached)
    formulas, the simulations of Figs. 7, 8 and 14, straight rolling and its Hopf points;
    recomputed by ``tests/test_validation.py`` on every run.
``slow`` (4.7 s)
    one-parameter cycle branches (Figs. 9 and 13) and the Hopf curves of Fig. 10; recomputed
    by the test marked ``slow`` in ``tests/test_validation.py``.
``atlas`` (about 1 min)
    the Hopf curves of Fig. 11 (mu = 7, 20, 21, 22, 23, 24 deg), computed with exactly the calls of the
    module fixtures of ``tests/test_two_parameter.py``, whose tests check these rows with
    :func:`row_values` and :func:`mismatches` (no extra computation).

Comparison at the printed precision
-----------------------------------
A committed number agrees with the code if it is the code's value rounded at the precision it
is printed with: |printed - computed| <= half a unit of its last printed digit. The comparison
is numeric, so a change of formatting (or of numpy's printing) does not fail it, and a change
of the computed value beyond the printed digits does.
"""

from __future__ import annotations

import datetime
import math
import re
import subprocess
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gear.parameters import Parameters
from reduced_model.paper_numbers import PAPER_NUMBERS, PaperNumber, paper_number

__all__ = ["Row", "ROWS", "GROUPS", "TIERS", "compute", "group_values", "render_table",
           "render_citation", "update_document", "document_values", "mismatches",
           "printed_resolution", "hopf_velocity", "row_values", "DOC_PATH", "FIG7", "FIG8",
           "FIG14", "fig13_diagram", "mu0_hopf_curves", "atlas_diagram", "ATLAS_MUS",
           "READING_VARIANTS", "READING_ROWS", "ReadingRow", "reading_values",
           "render_readings_table", "document_readings", "reading_mismatches",
           "update_readings"]

#: docs/validation.md of a source checkout.
DOC_PATH = Path(__file__).resolve().parent.parent / "docs" / "validation.md"

#: The tiers, cheapest first.
TIERS = ("cheap", "slow", "atlas")

#: Operating points and runs of the time-series figures: (mu [deg], V [m/s], Fz [N], t_end [s],
#: initial offsets [deg]). 30 s runs: the analysis window (the last 6 s) starts long after the
#: transient.
FIG7 = dict(mu=0.0, V=40.0, Fz=2e5, t_end=30.0, init=None)
FIG8 = dict(mu=0.0, V=100.0, Fz=4e5, t_end=30.0, init={"delta": 4.6})
FIG14 = dict(mu=24.0, V=30.0, Fz=5e5, t_end=60.0, init={"psi": 10.0})
#: mu values of the atlas tier (the ``hopf_only`` fixture of tests/test_two_parameter.py).
ATLAS_MUS = (7.0, 20.0, 21.0, 22.0, 23.0, 24.0)


# ----------------------------------------------------------------------------- small helpers
def hopf_velocity(h: object) -> float:
    """V [m/s] of a Hopf point of :func:`~analyses.bifurcation.hopf_points`: ``param``
    (the engine's HopfPoint) or ``v`` (the older record)."""
    return float(h.param) if hasattr(h, "param") else float(h.v)


def _phase_deg(t: np.ndarray, ref: np.ndarray, sig: np.ndarray, f0: float) -> float:
    """Phase of ``sig`` relative to ``ref`` at f0 [Hz] (Hann-windowed Fourier coefficients),
    in (-180, 180] deg; negative = ``sig`` lags."""
    w = np.hanning(t.size)
    e = np.exp(-2j * np.pi * f0 * (t - t[0]))
    a = np.sum((ref - ref.mean()) * w * e)
    b = np.sum((sig - sig.mean()) * w * e)
    return float(np.degrees(np.angle(b / a)))


def _interp_cubic(x: np.ndarray, y: np.ndarray, x0: float) -> float:
    """y(x0) by the cubic through the four samples nearest x0 (x sorted, len >= 4)."""
    i = int(np.clip(np.searchsorted(x, x0) - 2, 0, len(x) - 4))
    xs, ys = x[i:i + 4], y[i:i + 4]
    return float(sum(ys[j] * np.prod([(x0 - xs[m]) / (xs[j] - xs[m]) for m in range(4) if m != j])
                     for j in range(4)))


def _interval_containing(intervals: Iterable[tuple[float, float, str]], dof: str,
                         V: float) -> tuple[float, float]:
    """The stable interval of ``dof``-shimmy that contains V [m/s]."""
    for a, b, d in intervals:
        if d == dof and min(a, b) <= V <= max(a, b):
            return min(a, b), max(a, b)
    raise ValueError(f"no stable {dof}-shimmy at V = {V:g} m/s")


# ----------------------------------------------------------------------------- computations
def _linear() -> dict[str, object]:
    f = Parameters().uncoupled_frequencies_hz
    return {"linear.psi": f["psi"], "linear.delta": f["delta"], "linear.beta": f["beta"],
            "linear.psi.3.1": f["psi"], "linear.delta.3.1": f["delta"]}


def _simulation(spec: dict, impulses: Sequence = ()):  # -> SimulationResult
    from reduced_model.simulate import simulate

    return simulate(Parameters(mu=spec["mu"]), spec["V"], spec["Fz"], spec["t_end"],
                    init=spec["init"], impulses=list(impulses))


def _fig7() -> dict[str, object]:
    run = _simulation(FIG7)
    ss = run.steady_state()
    m = run.t >= ss.t_start
    f = ss.dominant_freq_hz
    return {"fig7.type": ss.shimmy_type, "fig7.psi_amplitude": ss.psi_amplitude_deg,
            "fig7.freq_psi": f["psi"], "fig7.freq_delta": f["delta"],
            "fig7.beta_ratio": f["beta"] / f["psi"], "fig7.freq_lambda": f["lambda"] / f["psi"],
            "fig7.phase_lambda": _phase_deg(run.t[m], run.psi_deg[m], run.lambda_mm[m], f["psi"]),
            "fig7.delta_tilde": ss.delta_tilde_amplitude_mm,
            "fig7.beta_tilde": ss.beta_tilde_amplitude_mm}


def _fig8() -> dict[str, object]:
    run = _simulation(FIG8)
    ss = run.steady_state()
    m = run.t >= ss.t_start
    f0 = ss.dominant_freq_hz["delta"]
    return {"fig8.type": ss.shimmy_type, "fig8.freq": f0,
            "fig8.phase_lambda": abs(_phase_deg(run.t[m], run.delta_tilde_mm[m],
                                                run.lambda_mm[m], f0))}


def _fig14() -> dict[str, object]:
    from gear.timeseries import Impulse

    run = _simulation(FIG14, [Impulse("delta", 20.0, 1e4), Impulse("beta", 40.0, 4e3)])
    wins = [run.window(a, a + 5.0) for a in (15.0, 35.0, 55.0)]
    out: dict[str, object] = {"fig14.sequence": " -> ".join(w.shimmy_type for w in wins)}
    for i, w in enumerate(wins, 1):
        out[f"fig14.freq{i}"] = w.dominant_freq_hz[w.shimmy_type]
    return out


def _fig9a_hopf() -> dict[str, object]:
    from .bifurcation import hopf_points

    hopf = hopf_points(Parameters(mu=0.0), 2e5).hopf
    vs = sorted(hopf_velocity(h) for h in hopf)
    return {"fig9a.n_hopf": len(hopf),
            "fig9a.kinds": ", ".join(sorted({str(h.criticality) for h in hopf})),
            "fig9a.hopf1": vs[0], "fig9a.hopf2": vs[-1]}


def _fig9a_orbit() -> dict[str, object]:
    """Frequency of the Fig. 7 orbit from the continued psi-shimmy branch of Fig. 9(a)."""
    from .bifurcation import bifurcation_diagram

    d = bifurcation_diagram(Parameters(mu=0.0), 2e5, isolas=False)
    (br,) = d.branches
    order = np.argsort(br.param)
    return {"fig7.freq_orbit": _interp_cubic(br.param[order], 1.0 / br.period[order],
                                             FIG7["V"])}


def _fig9b() -> dict[str, object]:
    from .bifurcation import bifurcation_diagram

    d = bifurcation_diagram(Parameters(mu=0.0), 4e5, isolas=False)
    fam = {round(hopf_velocity(h), 6): h.mode_family for h in d.hopf.hopf}
    pair = None
    for br in d.branches:
        ends = [s for s in (br.special_points[0], br.special_points[-1]) if s.type == "H"]
        if len(ends) == 2:
            f = {fam.get(round(float(s.param), 6), "") for s in ends}
            if f == {"delta"}:
                pair = sorted(float(s.param) for s in ends)
    iv = d.stable_intervals()
    lo = max(_interval_containing(iv, "psi", 100.0)[0], _interval_containing(iv, "delta", 100.0)[0])
    hi = min(_interval_containing(iv, "psi", 100.0)[1], _interval_containing(iv, "delta", 100.0)[1])
    out: dict[str, object] = {"fig9b.bistable.left": lo, "fig9b.bistable.right": hi,
                              "fig9b.delta_pair": "delta" if pair else "none"}
    if pair:
        out["fig9b.delta_hopf1"], out["fig9b.delta_hopf2"] = pair
    return out


def mu0_hopf_curves():  # -> Diagram2D
    """The Hopf curves of Fig. 10 (mu = 0): ``two_parameter_diagram(Parameters(mu=0),
    cycles=False, n_slices=4, workers=1)``. The codimension-two points are located on the
    curves (Newton), so the number of seeding slices does not move them (measured: 4, 8 and
    24 slices agree to 3e-8 relative)."""
    from .diagram2d import two_parameter_diagram

    return two_parameter_diagram(Parameters(mu=0.0), cycles=False, n_slices=4, workers=1)


def _fig10() -> dict[str, object]:
    d = mu0_hopf_curves()
    out: dict[str, object] = {}
    for kind in ("HH", "DH"):
        pts = sorted((p for p in d.codim2 if p.type == kind), key=lambda p: p.a)
        out[f"fig10.n_{kind.lower()}"] = len(pts)
        if pts:
            for name, p in (("low", pts[0]), ("high", pts[-1])):
                out[f"fig10.{kind.lower()}_{name}.V"] = float(p.a)
                out[f"fig10.{kind.lower()}_{name}.Fz"] = float(p.b)
    return out


def fig13_diagram(params: Parameters | None = None):  # -> BifurcationDiagram
    """The branches of Fig. 13 that bound the tristable interval: ``bifurcation_diagram(
    Parameters(mu=24), 5e5, v_max=60, isola_v=[30], isola_starts=[{'psi': 10}])`` - the
    delta-shimmy branches from the Hopf points and the psi-shimmy isola, found by one
    simulation at V = 30 m/s from psi + 10 deg (Fig. 14's start). The full window (with the
    beta-shimmy branch that makes the interval tristable) is checked by
    ``tests/test_continuation.py::test_fig13_isola_and_tristability``."""
    from .bifurcation import bifurcation_diagram

    return bifurcation_diagram(params or Parameters(mu=24.0), 5e5, v_max=60.0, isola_v=[30.0],
                               isola_starts=[{"psi": 10.0}])


def _fig13() -> dict[str, object]:
    d = fig13_diagram()
    iv = d.stable_intervals()
    psi = _interval_containing(iv, "psi", 30.0)
    delta = _interval_containing(iv, "delta", 30.0)
    isola = [br for br in d.branches
             if any(dd == "psi" and min(a, b) <= 30.0 <= max(a, b)
                    for a, b, dd in br.stable_intervals())]
    folds = sum(1 for s in isola[0].special_points if s.type == "LPC") if isola else 0
    return {"fig13.tristable.left": delta[0], "fig13.tristable.right": psi[1],
            "fig13.isola.left": psi[0], "fig13.isola.folds": folds}


def atlas_diagram(mu: float):  # -> Diagram2D
    """The Hopf curves of one Fig. 11 panel, exactly as the ``hopf_only`` fixture of
    ``tests/test_two_parameter.py`` computes them: ``two_parameter_diagram(Parameters(mu=mu),
    cycles=False, n_slices=24, workers=1)``."""
    from .diagram2d import two_parameter_diagram

    return two_parameter_diagram(Parameters(mu=mu), cycles=False, n_slices=24, workers=1)


def hopf_curve_connectivity(d) -> set[frozenset]:
    """Which sides of the window each open Hopf curve joins (a signature of the connectivity:
    side and position to 1e5 N or 25 m/s)."""
    w = d.window

    def side(a: float, b: float) -> str:
        cands = {"left": abs(a - w.a_min) / 350, "right": abs(a - w.a_max) / 350,
                 "bottom": abs(b - w.b_min) / 1e6, "top": abs(b - w.b_max) / 1e6}
        s = min(cands, key=cands.get)
        pos = b if s in ("left", "right") else a
        return f"{s}:{round(pos / (1e5 if s in ('left', 'right') else 25))}"

    return {frozenset({side(c.a[0], c.b[0]), side(c.a[-1], c.b[-1])})
            for c in d.hopf_curves if not c.closed}


def smallest_hopf_gap(d, V: float, Fz: float, box_v: float, box_f: float) -> float:
    """Smallest distance between points of two different Hopf curves inside the box
    |V - V0| < box_v, |Fz - Fz0| < box_f, in window units (350 m/s, 1e6 N)."""
    scale = np.array([350.0, 1e6])
    pts = []
    for c in d.hopf_curves:
        m = (np.abs(c.a - V) < box_v) & (np.abs(c.b - Fz) < box_f)
        pts.append(np.column_stack([c.a[m], c.b[m]]) / scale)
    best = math.inf
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            if len(pts[i]) and len(pts[j]):
                dd = np.linalg.norm(pts[i][:, None, :] - pts[j][None, :, :], axis=2)
                best = min(best, float(dd.min()))
    return best


#: The saddle transitions of Fig. 11: row id -> (mu before, mu between, mu after, V [m/s],
#: Fz [N], half-width of the box in V [m/s]); the box is |Fz - Fz0| < 6e4 N in Fz.
SADDLES = {"fig11.saddle1": (20.0, 21.0, 22.0, 7.0, 5.1e5, 6.0),
           "fig11.saddle2": (22.0, 23.0, 24.0, 9.0, 2.6e5, 8.0)}


def row_values(diagrams: Mapping[float, object]) -> dict[str, object]:
    """The atlas-tier values from Hopf-curve diagrams keyed by mu (any subset of
    :data:`ATLAS_MUS`): the mu = 7 double Hopf point near V = 145 m/s and its beta-family pair,
    and the saddle transitions ('yes' if the connectivity of the open Hopf curves differs
    between the outer two values of mu and two different curves come within 1 % of the window
    of each other, inside the paper's box, at the middle one). ``tests/test_two_parameter.py``
    passes its fixtures here."""
    from reduced_model.linear import linear_analysis, mode_families

    out: dict[str, object] = {}
    if 7.0 in diagrams:
        d = diagrams[7.0]
        hh = [p for p in d.codim2 if p.type == "HH" and 100.0 < p.a < 200.0]
        if hh:
            p = min(hh, key=lambda q: abs(q.a - 145.0))
            prm = Parameters(mu=7.0)
            modes = linear_analysis(prm, p.a, p.b).oscillatory_modes()
            ev = np.array([m.eigenvalue for m in modes])
            crit = ev[np.argsort(np.abs(ev.real))[:2]]
            fam = mode_families(prm, p.a, p.b, crit)
            out["fig11.mu7.hh.V"], out["fig11.mu7.hh.Fz"] = float(p.a), float(p.b)
            out["fig11.mu7.hh.family"] = "beta" if "beta" in fam else "+".join(sorted(fam))
            if "beta" in fam:
                out["fig11.mu7.hh.freq_beta"] = abs(crit[fam.index("beta")].imag) / (2 * math.pi)
    for key, (mu_a, mu_m, mu_b, V, Fz, bv) in SADDLES.items():
        if all(m in diagrams for m in (mu_a, mu_m, mu_b)):
            changes = (hopf_curve_connectivity(diagrams[mu_a])
                       != hopf_curve_connectivity(diagrams[mu_b]))
            touch = smallest_hopf_gap(diagrams[mu_m], V, Fz, bv, 0.6e5) < 0.01
            out[key] = "yes" if changes and touch else \
                f"no (connectivity changes: {changes}; curves within 1 % at mu = {mu_m:g}: {touch})"
    return out


def _atlas() -> dict[str, object]:
    return row_values({mu: atlas_diagram(mu) for mu in ATLAS_MUS})


#: Groups of rows: name -> (tier, function computing the group's values).
GROUPS: dict[str, tuple[str, Callable[[], dict[str, object]]]] = {
    "linear": ("cheap", _linear),
    "fig7": ("cheap", _fig7),
    "fig8": ("cheap", _fig8),
    "fig14": ("cheap", _fig14),
    "fig9a": ("cheap", _fig9a_hopf),
    "fig9a-orbit": ("slow", _fig9a_orbit),
    "fig9b": ("slow", _fig9b),
    "fig10": ("slow", _fig10),
    "fig13": ("slow", _fig13),
    "atlas": ("atlas", _atlas),
}


def group_values(group: str) -> dict[str, object]:
    """The values of one group (see :data:`GROUPS`)."""
    return GROUPS[group][1]()


def compute(tiers: Sequence[str] = TIERS, *, progress: Callable[[str], None] | None = None
            ) -> dict[str, object]:
    """All values of the groups in ``tiers``, keyed by row id.

    Parameters
    ----------
    tiers : sequence of str
        Subset of :data:`TIERS`.
    progress : callable, optional
        Called with the name of each group before it is computed.
    """
    bad = sorted(set(tiers) - set(TIERS))
    if bad:
        raise ValueError(f"unknown tier(s) {bad}; choose from {TIERS}")
    out: dict[str, object] = {}
    for name, (tier, fn) in GROUPS.items():
        if tier in tiers:
            if progress:
                progress(name)
            out.update(fn())
    return out


# ----------------------------------------------------------------------------- the rows
@dataclass(frozen=True)
class Row:
    """One row of a generated table.

    Attributes
    ----------
    key : str
        Row id = the key of its :class:`~reduced_model.paper_numbers.PaperNumber`.
    table : str
        The generated block it belongs to ('reduced', 'continuation', 'two-parameter').
    group : str
        The group of :data:`GROUPS` that computes it.
    fmt : str
        Format of the project's value: ``'.4f'`` style, ``'sci3'`` (three significant digits,
        ``5.12e5``) or ``'s'`` (as is).
    test : str
        The test that checks the value against the paper (or '' if only this table shows it).
    """

    key: str
    table: str
    group: str
    fmt: str
    test: str = ""

    @property
    def paper(self) -> PaperNumber:
        """The paper's statement."""
        return paper_number(self.key)


_T_PAR = "test_parameters::test_uncoupled_frequencies"
_T_F7 = "test_simulation::test_fig7_torsional_shimmy"
_T_F8 = "test_simulation::test_fig8_inplane_shimmy_and_bistability"
_T_F14 = "test_simulation::test_fig14_switching"
_T_F9A = "test_continuation::test_fig9a_two_supercritical_hopf_points_joined_by_psi_shimmy"
_T_F9B = "test_continuation::test_fig9b_delta_pair_and_torus_points"
_T_F10 = "test_two_parameter::test_mu0_codimension_two_points"
_T_F11 = "test_two_parameter::test_mu7_loop_with_double_hopf_near_145"
_T_SAD = "test_two_parameter::test_saddle_transitions_of_hopf_curves"
_T_F13 = "test_continuation::test_fig13_isola_and_tristability"

#: Every generated row, in table order.
ROWS: tuple[Row, ...] = (
    Row("linear.psi", "reduced", "linear", ".4f", _T_PAR),
    Row("linear.delta", "reduced", "linear", ".4f", _T_PAR),
    Row("linear.beta", "reduced", "linear", ".4f", _T_PAR),
    Row("linear.psi.3.1", "reduced", "linear", ".4f", _T_PAR),
    Row("linear.delta.3.1", "reduced", "linear", ".4f", _T_PAR),
    Row("fig7.type", "reduced", "fig7", "s", _T_F7),
    Row("fig7.psi_amplitude", "reduced", "fig7", ".3f", _T_F7),
    Row("fig7.freq_psi", "reduced", "fig7", ".4f", _T_F7),
    Row("fig7.freq_delta", "reduced", "fig7", ".4f", _T_F7),
    Row("fig7.freq_orbit", "reduced", "fig9a-orbit", ".5f", "test_continuation::"
        "test_branch_agrees_with_long_simulation"),
    Row("fig7.beta_ratio", "reduced", "fig7", ".4f", _T_F7),
    Row("fig7.freq_lambda", "reduced", "fig7", ".5f", _T_F7),
    Row("fig7.phase_lambda", "reduced", "fig7", ".1f"),
    Row("fig7.delta_tilde", "reduced", "fig7", ".3f", _T_F7),
    Row("fig7.beta_tilde", "reduced", "fig7", ".4f", _T_F7),
    Row("fig8.type", "reduced", "fig8", "s", _T_F8),
    Row("fig8.freq", "reduced", "fig8", ".3f", _T_F8),
    Row("fig8.phase_lambda", "reduced", "fig8", ".1f", _T_F8),
    Row("fig14.sequence", "reduced", "fig14", "s", _T_F14),
    Row("fig14.freq1", "reduced", "fig14", ".3f", _T_F14),
    Row("fig14.freq2", "reduced", "fig14", ".3f", _T_F14),
    Row("fig14.freq3", "reduced", "fig14", ".3f", _T_F14),
    Row("fig9a.n_hopf", "continuation", "fig9a", "s", _T_F9A),
    Row("fig9a.kinds", "continuation", "fig9a", "s", _T_F9A),
    Row("fig9a.hopf1", "continuation", "fig9a", ".4f", _T_F9A),
    Row("fig9a.hopf2", "continuation", "fig9a", ".3f", _T_F9A),
    Row("fig9b.delta_pair", "continuation", "fig9b", "s", _T_F9B),
    Row("fig9b.delta_hopf1", "continuation", "fig9b", ".4f", _T_F9B),
    Row("fig9b.delta_hopf2", "continuation", "fig9b", ".3f", _T_F9B),
    Row("fig9b.bistable.left", "continuation", "fig9b", ".3f", _T_F9B),
    Row("fig9b.bistable.right", "continuation", "fig9b", ".3f", _T_F9B),
    Row("fig13.tristable.left", "continuation", "fig13", ".3f", _T_F13),
    Row("fig13.tristable.right", "continuation", "fig13", ".4f", _T_F13),
    Row("fig13.isola.left", "continuation", "fig13", ".4f", _T_F13),
    Row("fig13.isola.folds", "continuation", "fig13", "s", _T_F13),
    Row("fig10.n_hh", "two-parameter", "fig10", "s", _T_F10),
    Row("fig10.n_dh", "two-parameter", "fig10", "s", _T_F10),
    Row("fig10.hh_low.V", "two-parameter", "fig10", ".3f", _T_F10),
    Row("fig10.hh_low.Fz", "two-parameter", "fig10", "sci4", _T_F10),
    Row("fig10.hh_high.V", "two-parameter", "fig10", ".2f", _T_F10),
    Row("fig10.hh_high.Fz", "two-parameter", "fig10", "sci4", _T_F10),
    Row("fig10.dh_low.V", "two-parameter", "fig10", ".3f", _T_F10),
    Row("fig10.dh_low.Fz", "two-parameter", "fig10", "sci4", _T_F10),
    Row("fig10.dh_high.V", "two-parameter", "fig10", ".2f", _T_F10),
    Row("fig10.dh_high.Fz", "two-parameter", "fig10", "sci4", _T_F10),
    Row("fig11.mu7.hh.V", "two-parameter", "atlas", ".2f", _T_F11),
    Row("fig11.mu7.hh.Fz", "two-parameter", "atlas", "sci4", _T_F11),
    Row("fig11.mu7.hh.family", "two-parameter", "atlas", "s", _T_F11),
    Row("fig11.mu7.hh.freq_beta", "two-parameter", "atlas", ".3f", _T_F11),
    Row("fig11.saddle1", "two-parameter", "atlas", "s", _T_SAD),
    Row("fig11.saddle2", "two-parameter", "atlas", "s", _T_SAD),
)

#: The generated tables, in document order, with their headings.
TABLES = ("reduced", "continuation", "two-parameter")


def _format(value: object, fmt: str) -> str:
    if fmt == "s" or isinstance(value, str):
        return str(value)
    v = float(value)  # type: ignore[arg-type]
    if fmt.startswith("sci"):
        digits = int(fmt[3:])
        exp = math.floor(math.log10(abs(v))) if v != 0 else 0
        mant = v / 10 ** exp
        if round(abs(mant), digits - 1) >= 10.0:
            exp, mant = exp + 1, mant / 10.0
        return f"{mant:.{digits - 1}f}e{exp}"
    return format(v, fmt)


def printed_resolution(text: str) -> float:
    """The unit of the last digit of a printed number: 0.001 for ``'20.046'``, 1e2 for
    ``'5.12e4'``, 1 for ``'7'``."""
    m = re.fullmatch(r"\s*[-+]?(\d*)(?:\.(\d*))?(?:[eE]([-+]?\d+))?\s*", text)
    if not m or not (m.group(1) or m.group(2)):
        raise ValueError(f"{text!r} is not a number")
    decimals = len(m.group(2) or "")
    exp = int(m.group(3) or 0)
    return 10.0 ** (exp - decimals)


def _agreement(p: PaperNumber, value: object) -> str:
    """How the project's value compares with the paper's statement, in words."""
    if p.relation == "figure":
        return "(figure only)"
    if p.relation == "is":
        return "same" if str(value) == str(p.value) else f"differs (paper: {p.value})"
    v, ref = float(value), float(p.value)  # type: ignore[arg-type]
    if p.relation == "<":
        return f"below {p.value:g} {p.unit}" if v < ref else f"ABOVE {p.value:g} {p.unit}"
    if p.relation == "nearly":
        return f"{(ref - v) / ref:.0%} below {p.value:g}" if v <= ref else \
            f"{(v - ref) / ref:.0%} above {p.value:g}"
    diff = v - ref
    if p.resolution is not None and abs(diff) <= 0.5 * p.resolution * (1 + 1e-12):
        return "agrees to the printed digits"
    rel = f" ({abs(diff) / abs(ref):.1%})" if ref != 0 else ""
    return f"differs by {diff:+.3g} {p.unit}{rel}".replace("  ", " ")


def _cell(s: str) -> str:
    return s.replace("|", "\\|")


def render_table(table: str, values: Mapping[str, object]) -> str:
    """The Markdown table ``table`` (one of 'reduced', 'continuation', 'two-parameter')."""
    lines = ["| quantity | paper | where | project | agreement | id |",
             "|---|---|---|---|---|---|"]
    for row in ROWS:
        if row.table != table:
            continue
        p = row.paper
        unit = f" [{p.unit}]" if p.unit else ""
        if values.get(row.key, "(not computed)") != "(not computed)":
            proj = _format(values[row.key], row.fmt)
            agree = _agreement(p, values[row.key])
        else:
            proj, agree = "(not computed)", ""
        numeric = re.search(r"\d", p.printed) and p.relation not in ("figure", "is")
        paper = p.printed + (f" {p.unit}" if p.unit and numeric else "")
        lines.append(f"| {_cell(p.quantity + unit)} | {_cell(paper)} | {_cell(p.where)} | "
                     f"{_cell(proj)} | {_cell(agree)} | `{row.key}` |")
    return "\n".join(lines)


def _version() -> str:
    """Package version and, in a git checkout, the commit (and whether files differ from it)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        v = version("mlg-shimmy")
    except PackageNotFoundError:  # pragma: no cover - not installed
        v = "unknown"
    root = Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=10, check=False)
        # the generated documents themselves do not count as a change of the code
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no", "--", ".", ":(exclude)docs"],
                               capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):  # pragma: no cover - no git
        return v
    if rev.returncode == 0 and rev.stdout.strip():
        v += f", commit {rev.stdout.strip()}"
        if dirty.stdout.strip():
            v += " with uncommitted changes"
    return v


def render_citation(command: str, date: datetime.date | None = None) -> str:
    """The "how to cite" paragraph: the command, the version and the date of the run."""
    import textwrap

    date = date or datetime.date.today()
    return textwrap.fill(
        f"Generated by `{command}` with mlg-shimmy {_version()} on {date.isoformat()}. Cite a "
        "number by its id (last column of the tables), this version and this date; rerun the "
        "command to regenerate the tables.", width=95, break_on_hyphens=False,
        break_long_words=False)


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- BEGIN GENERATED: {name} -->", f"<!-- END GENERATED: {name} -->"


#: The generated blocks of docs/validation.md and of the readings document (docs/model.md).
DOCUMENT_BLOCKS = ("citation", *TABLES)
READINGS_BLOCKS = ("readings-citation", "readings")


def missing_blocks(text: str, names: Sequence[str]) -> list[str]:
    """The generated blocks of ``names`` that ``text`` lacks (no BEGIN ... END marker pair in
    that order): a document that is truncated, empty or not the project's."""
    out = []
    for name in names:
        begin, end = _markers(name)
        i = text.find(begin)
        if i < 0 or text.find(end, i) < 0:
            out.append(name)
    return out


def _replace_block(text: str, name: str, body: str) -> str:
    begin, end = _markers(name)
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"the document has no block {begin} ... {end}")
    return text[:i + len(begin)] + "\n" + body + "\n" + text[j:]


def update_document(text: str, values: Mapping[str, object], command: str,
                    date: datetime.date | None = None) -> str:
    """``text`` with the citation and every table block regenerated from ``values``."""
    text = _replace_block(text, "citation", render_citation(command, date))
    for table in TABLES:
        text = _replace_block(text, table, render_table(table, values))
    return text


def document_values(text: str) -> dict[str, str]:
    """The project column of every generated row of a document, by row id (as printed)."""
    out: dict[str, str] = {}
    for table in TABLES:
        begin, end = _markers(table)
        i, j = text.find(begin), text.find(end)
        if i < 0 or j < i:
            continue
        for line in text[i:j].splitlines():
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            if len(cells) == 6 and cells[5].startswith("`"):
                out[cells[5].strip("`")] = cells[3].replace("\\|", "|")
    return out


def mismatches(text: str, values: Mapping[str, object]) -> list[str]:
    """Rows of the document whose number is not ``values[id]`` at the printed precision.

    Parameters
    ----------
    text : str
        The document (docs/validation.md).
    values : mapping
        Computed values by row id (any subset of the rows).

    Returns
    -------
    list of str
        One message per stale or missing row (empty if the document is current).
    """
    printed = document_values(text)
    fmts = {r.key: r.fmt for r in ROWS}
    bad = []
    for key, value in values.items():
        if key not in fmts:
            continue
        if key not in printed:
            bad.append(f"{key}: no row in the document")
            continue
        s = printed[key]
        if fmts[key] == "s" or isinstance(value, str):
            if s != str(value):
                bad.append(f"{key}: document says {s!r}, the code gives {value!r}")
            continue
        try:
            num, res = float(s), printed_resolution(s)
        except ValueError:
            bad.append(f"{key}: document says {s!r}, the code gives {value!r}")
            continue
        if not abs(num - float(value)) <= 0.5 * res * (1 + 1e-9):  # type: ignore[arg-type]
            bad.append(f"{key}: document says {s}, the code gives {float(value):.10g} "
                       f"(printed precision {res:g})")
    return bad


def _check_rows() -> None:  # pragma: no cover - a data error
    keys = [r.key for r in ROWS]
    if len(set(keys)) != len(keys):
        raise ValueError("duplicate row ids")
    for r in ROWS:
        paper_number(r.key)
        if r.group not in GROUPS:
            raise ValueError(f"{r.key}: unknown group {r.group!r}")
    missing = {p.key for p in PAPER_NUMBERS} - set(keys)
    if missing:
        raise ValueError(f"paper numbers without a row: {sorted(missing)}")


_check_rows()


# ----------------------------------------------------------------------------- the readings
#: The model-form variants compared in docs/model.md: column label -> Parameters options.
READING_VARIANTS: dict[str, dict[str, str]] = {
    "default": {},
    "psi_s = torsion": {"psi_s": "torsion"},
    "beta_pivot = origin": {"beta_pivot": "origin"},
    "equations = lagrangian": {"equations": "lagrangian"},
}


@dataclass(frozen=True)
class ReadingRow:
    """One row of the readings table of docs/model.md.

    Attributes
    ----------
    key : str
        Row id.
    quantity : str
        What is shown, with its unit.
    paper : str
        The paper's value, if it states one ('' otherwise).
    tier : str
        'cheap' (checked by tests/test_readings.py on every run) or 'slow' (regenerated by
        ``mlg-shimmy validate --readings``).
    fmt : str
        Format of the values (see :class:`Row`).
    """

    key: str
    quantity: str
    paper: str
    tier: str
    fmt: str


def _readings_rows() -> tuple[ReadingRow, ...]:
    rows = [
        ReadingRow("eq24.psi", "mu = 24, (V, Fz) = (30, 5e5): straight rolling psi [mrad]", "",
                   "cheap", ".6f"),
        ReadingRow("eq24.delta", "the same: delta [mrad]", "", "cheap", ".6f"),
        ReadingRow("eq24.beta", "the same: beta [mrad]", "", "cheap", ".6f"),
        ReadingRow("eq24.lambda", "the same: lambda [mm]", "", "cheap", ".6f"),
        ReadingRow("eq24.growth", "the same: leading growth rate [1/s]", "", "cheap", ".5f"),
        ReadingRow("eq24.freq", "the same: leading frequency [Hz]", "", "cheap", ".5f"),
        ReadingRow("rho20.growth", "mu = 0, rho = 20 deg, (40, 2e5): leading growth rate [1/s]",
                   "", "cheap", ".5f"),
        ReadingRow("rho20.freq", "the same: leading frequency [Hz]", "", "cheap", ".5f"),
        ReadingRow("fig7.beta_tilde", "Fig. 7 (mu = 0, V = 40, Fz = 2e5): beta~ amplitude [mm]",
                   "submillimetre", "cheap", ".5f"),
        ReadingRow("fig7.delta_tilde", "Fig. 7: delta~ amplitude [mm]", "submillimetre",
                   "cheap", ".4f"),
    ]
    for i in range(3):
        rows.append(ReadingRow(f"hopf24.{i + 1}", f"mu = 24, Fz = 5e5: Hopf point {i + 1} [m/s]",
                               "", "slow", ".5f"))
    for i in range(2):
        rows.append(ReadingRow(f"hopfrho.{i + 1}",
                               f"mu = 0, rho = 20 deg, Fz = 2e5: Hopf point {i + 1} [m/s]", "",
                               "slow", ".5f"))
    rows += [
        ReadingRow("fig13.tr", "Fig. 13: torus point of delta-shimmy (tristable, left) [m/s]",
                   "14.6", "slow", ".5f"),
        ReadingRow("fig13.lpc", "Fig. 13: fold of psi-shimmy (tristable, right) [m/s]", "44.2",
                   "slow", ".5f"),
        ReadingRow("fig13.lpc_low", "Fig. 13: lower fold of the psi-shimmy isola [m/s]", "",
                   "slow", ".5f"),
        ReadingRow("fig9b.left", "Fig. 9(b) (mu = 0, Fz = 4e5): bistable interval, left [m/s]",
                   "19.5", "slow", ".5f"),
        ReadingRow("fig9b.right", "Fig. 9(b): bistable interval, right [m/s]", "205.7", "slow",
                   ".4f"),
    ]
    return tuple(rows)


#: Rows of the readings table.
READING_ROWS: tuple[ReadingRow, ...] = _readings_rows()


def _reading_values(options: Mapping[str, str], tiers: Sequence[str]) -> dict[str, float]:
    from reduced_model.linear import linear_analysis
    from reduced_model.simulate import simulate

    from .bifurcation import bifurcation_diagram, hopf_points

    out: dict[str, float] = {}
    if "cheap" in tiers:
        la = linear_analysis(Parameters(mu=24.0, **options), 30.0, 5e5)
        x = la.equilibrium.x
        s = la.leading().eigenvalue
        out.update({"eq24.psi": 1e3 * x[0], "eq24.delta": 1e3 * x[1], "eq24.beta": 1e3 * x[2],
                    "eq24.lambda": 1e3 * x[6], "eq24.growth": s.real,
                    "eq24.freq": abs(s.imag) / (2 * math.pi)})
        s = linear_analysis(Parameters(mu=0.0, rho=20.0, **options), 40.0, 2e5).leading().eigenvalue
        out.update({"rho20.growth": s.real, "rho20.freq": abs(s.imag) / (2 * math.pi)})
        spec = FIG7
        ss = simulate(Parameters(mu=spec["mu"], **options), spec["V"], spec["Fz"],
                      spec["t_end"], init=spec["init"]).steady_state()
        out.update({"fig7.beta_tilde": ss.beta_tilde_amplitude_mm,
                    "fig7.delta_tilde": ss.delta_tilde_amplitude_mm})
    if "slow" in tiers:
        for key, prm, Fz in (("hopf24", Parameters(mu=24.0, **options), 5e5),
                             ("hopfrho", Parameters(mu=0.0, rho=20.0, **options), 2e5)):
            for i, V in enumerate(sorted(hopf_velocity(h) for h in hopf_points(prm, Fz).hopf)):
                out[f"{key}.{i + 1}"] = V
        iv = fig13_diagram(Parameters(mu=24.0, **options)).stable_intervals()
        psi = _interval_containing(iv, "psi", 30.0)
        out.update({"fig13.tr": _interval_containing(iv, "delta", 30.0)[0],
                    "fig13.lpc": psi[1], "fig13.lpc_low": psi[0]})
        iv = bifurcation_diagram(Parameters(mu=0.0, **options), 4e5,
                                 isolas=False).stable_intervals()
        a, b = _interval_containing(iv, "psi", 100.0), _interval_containing(iv, "delta", 100.0)
        out.update({"fig9b.left": max(a[0], b[0]), "fig9b.right": min(a[1], b[1])})
    return out


def reading_values(tiers: Sequence[str] = ("cheap", "slow"), *,
                   progress: Callable[[str], None] | None = None) -> dict[str, dict[str, float]]:
    """The readings table: ``{variant label: {row id: value}}`` for every variant of
    :data:`READING_VARIANTS` and the rows of the given tiers."""
    out = {}
    for label, options in READING_VARIANTS.items():
        if progress:
            progress(label)
        known = {r.key for r in READING_ROWS if r.tier in tiers}
        out[label] = {k: v for k, v in _reading_values(options, tiers).items() if k in known}
    return out


def render_readings_table(values: Mapping[str, Mapping[str, object]]) -> str:
    """The Markdown table of the readings: one column per variant; beside each non-default
    value its relative change from the default (``=`` if identical)."""
    labels = list(READING_VARIANTS)
    lines = ["| quantity | paper | " + " | ".join(labels) + " | id |",
             "|---|---|" + "---|" * len(labels) + "---|"]
    for row in READING_ROWS:
        base = values.get("default", {}).get(row.key)
        cells = []
        for label in labels:
            v = values.get(label, {}).get(row.key)
            if v is None:
                cells.append("(not computed)")
                continue
            text = _format(v, row.fmt)
            if label != "default" and base is not None:
                fv, fb = float(v), float(base)  # type: ignore[arg-type]
                if fv == fb:
                    text += " (=)"
                elif fb != 0.0:
                    text += f" ({(fv - fb) / abs(fb):+.1e})"
            cells.append(text)
        lines.append(f"| {_cell(row.quantity)} | {_cell(row.paper)} | " + " | ".join(cells)
                     + f" | `{row.key}` |")
    return "\n".join(lines)


def document_readings(text: str) -> dict[str, dict[str, str]]:
    """The printed readings table of docs/model.md: ``{variant: {row id: number as printed}}``
    (the relative change in parentheses is left out)."""
    begin, end = _markers("readings")
    i, j = text.find(begin), text.find(end)
    out: dict[str, dict[str, str]] = {label: {} for label in READING_VARIANTS}
    if i < 0 or j < i:
        return out
    labels = list(READING_VARIANTS)
    for line in text[i:j].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == len(labels) + 3 and cells[-1].startswith("`"):
            for label, cell in zip(labels, cells[2:-1]):
                out[label][cells[-1].strip("`")] = cell.split(" (")[0]
    return out


def reading_mismatches(text: str, values: Mapping[str, Mapping[str, object]]) -> list[str]:
    """Entries of the readings table whose number is not the computed one at the printed
    precision (see :func:`mismatches`)."""
    printed = document_readings(text)
    bad = []
    for label, vals in values.items():
        for key, value in vals.items():
            s = printed.get(label, {}).get(key)
            if s is None:
                bad.append(f"{label} / {key}: no entry in the readings table")
                continue
            try:
                ok = abs(float(s) - float(value)) <= 0.5 * printed_resolution(s) * (1 + 1e-9)
            except ValueError:
                ok = False
            if not ok:
                bad.append(f"{label} / {key}: document says {s}, the code gives "
                           f"{float(value):.10g}")
    return bad


def update_readings(text: str, values: Mapping[str, Mapping[str, object]], command: str,
                    date: datetime.date | None = None) -> str:
    """docs/model.md with the readings table (and its citation line) regenerated."""
    text = _replace_block(text, "readings-citation", render_citation(command, date))
    return _replace_block(text, "readings", render_readings_table(values))
