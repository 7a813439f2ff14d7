"""Saved runs: reopen a result, number its special points, continue from a label.

AUTO-07p numbers every special point of a saved run (``LAB``) and restarts from any label in
a later run (``IRS=label``). Here a *run* is a saved result of the project - a
:class:`~analyses.bifurcation.BifurcationDiagram` (``mlg-shimmy branch --out``), a
:class:`~analyses.diagram2d.Diagram2D` (``diagram --out``), or one branch or curve of the
engine (``mlg-shimmy continue --out``) - and its special points are numbered 1, 2, ... in a
fixed order that depends only on the saved content:

* a bifurcation diagram: the points of straight rolling (Hopf points, the branch's ends), then
  each branch of periodic orbits in the order of the file, each in branch order;
* a two-parameter diagram: the points on its Hopf curves, then its fold-of-cycles curves, then
  its torus curves;
* a single branch or curve: its points in order.

The labels are therefore stable: the same file gives the same labels in every session.
A labelled point of a loaded run is bound to its model again (the result stores its model's
spec, :mod:`continuation.registry`), so ``continue_from(run, label)`` needs nothing else.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from continuation import CycleBranch, CycleCurve, EquilibriumBranch, HopfCurve
from continuation.io import ResultFileError, load_result, stored_class_name
from gear.observables import OBSERVABLES
from reduced_model.errors import ParameterError

__all__ = ["Run", "LabelledPoint", "load_run", "labelled_points", "rebound", "RUN_FILES",
           "nondefault_parameters", "run_labels"]

#: The file a run directory holds, by the command that wrote it (tried in this order).
RUN_FILES = ("branches.npz", "run.npz", "diagram.npz")



@dataclass(frozen=True)
class LabelledPoint:
    """A numbered special point of a run.

    Attributes
    ----------
    label : int
        Its number in the run (1-based, stable for a given file).
    type : str
        'H', 'LPC', 'TR', 'PD', 'BP', 'EP', 'LP' or a codimension-two type ('HH', 'DH', ...).
    where : str
        The branch or curve it lies on ('straight rolling', 'branch 2 (hopf V=10.5)', ...).
    point : Any
        The special point (bound to the run's model where it could be rebuilt).
    branch : Any
        The branch or curve it belongs to.
    """

    label: int
    type: str
    where: str
    point: Any
    branch: Any

    # --------------------------------------------------------------------- a table row
    def row(self) -> dict[str, Any]:
        """One row of ``mlg-shimmy show``: label, type, V [m/s], Fz [N], period [s], the
        amplitudes (half peak-to-peak) of psi [deg] and delta~, beta~, lambda [mm] where the
        point is an orbit, its stability, and where it lies."""
        p, br = self.point, self.branch
        out: dict[str, Any] = {"label": self.label, "type": self.type}
        if hasattr(p, "a") and hasattr(p, "b") and not hasattr(p, "param"):   # codim 2
            names = getattr(br, "param_names", ("a", "b"))
            out["v"] = float(p.a) if names[0] == "V" else math.nan
            out["fz"] = float(p.b) if names[1] == "Fz" else math.nan
            out.update({names[0]: float(p.a), names[1]: float(p.b)})
            out["period"] = 1.0 / p.freq_hz if p.freq_hz and math.isfinite(p.freq_hz) \
                else math.nan
            out["stability"] = ""
        else:
            out["v"] = _parameter(p, br, "V")
            out["fz"] = _parameter(p, br, "Fz")
            out["period"] = float(getattr(p, "period", math.nan))
            out["stability"] = _stability(p, br)
        for name, _ in OBSERVABLES:
            out[f"{name}_amplitude"] = _amplitude(p, br, name)
        out["dominant_dof"] = str(getattr(p, "dominant_dof", "") or "")
        out["where"] = self.where
        return out


def _parameter(p: Any, br: Any, name: str) -> float:
    """The value of parameter ``name`` at a one-parameter special point (nan if unknown)."""
    if getattr(p, "param_name", None) == name:
        return float(p.param)
    problem = getattr(p, "problem", None) or getattr(br, "problem", None)
    if problem is not None and name in getattr(problem, "param_names", ()):
        return float(p.p[problem.index(name)])
    names = ("V", "Fz")             # the gear's vector starts with (V, Fz)
    if name in names and len(getattr(p, "p", ())) > 2:
        return float(p.p[names.index(name)])
    return math.nan


def _stability(p: Any, br: Any) -> str:
    """'stable' / 'unstable' for the orbit or equilibrium at the point (its branch's row),
    'unknown' where its multipliers failed their accuracy check; 'supercritical' /
    'subcritical' for a Hopf point."""
    criticality = getattr(p, "criticality", None)
    if isinstance(criticality, str) and p.type == "H":
        return criticality
    n_unstable = getattr(br, "n_unstable", None)
    if n_unstable is None or not len(n_unstable):
        return ""
    k = min(max(int(p.index), 0), len(n_unstable) - 1)
    n = int(n_unstable[k])
    return "unknown" if n < 0 else "stable" if n == 0 else "unstable"


def _amplitude(p: Any, br: Any, name: str) -> float:
    """Half peak-to-peak of an observable over the point's orbit (0 at an equilibrium point,
    nan where unknown): from the orbit itself where the model is bound, otherwise from the
    nearest stored orbit of the branch."""
    if getattr(p, "type", "") == "H" and not hasattr(p, "profile"):
        return 0.0                      # a Hopf point: the orbit of zero amplitude
    if not isinstance(br, CycleBranch):
        return 0.0 if isinstance(br, EquilibriumBranch) else math.nan
    problem = getattr(br, "problem", None)
    profile = getattr(p, "profile", None)
    if problem is not None and profile is not None and np.size(profile):
        try:
            obs = problem.observables(np.asarray(profile), np.asarray(p.p))
        except (ParameterError, ValueError):
            obs = {}
        if name in obs:
            v = np.asarray(obs[name])
            return float(0.5 * (v.max() - v.min()))
    if name not in br.observable_names:
        return math.nan
    k = min(max(int(p.index), 0), len(br) - 1)
    return float(br.amplitudes[k, br.observable_names.index(name)])


@dataclass(frozen=True)
class Run:
    """A saved result reopened (see the module docstring).

    Attributes
    ----------
    path : Path
        The file it was read from.
    result : Any
        The result (a BifurcationDiagram, Diagram2D, or a branch or curve of the engine).
    points : tuple of LabelledPoint
        Its special points, numbered.
    """

    path: Path
    result: Any
    points: tuple[LabelledPoint, ...]

    @property
    def name(self) -> str:
        """What the run is called in tables and legends: its directory or file stem."""
        return self.path.parent.name if self.path.name in RUN_FILES else self.path.stem

    @property
    def params(self) -> Any:
        """The run's :class:`~gear.parameters.Parameters` (None if not known)."""
        params = getattr(self.result, "params", None)
        if params is not None:
            return params
        problem = getattr(self.result, "problem", None)
        return getattr(problem, "params", None)

    @property
    def model(self) -> str:
        """'reduced', 'multibody/<mass>...' or '' (from the run's bound problem)."""
        for br in _branches(self.result):
            problem = getattr(br, "problem", None)
            if problem is not None:
                label = getattr(problem, "label", None)
                return label if isinstance(label, str) else "reduced"
        return ""

    def point(self, label: int) -> LabelledPoint:
        """The point numbered ``label``.

        Raises
        ------
        ParameterError
            Naming the labels the run has.
        """
        for lp in self.points:
            if lp.label == label:
                return lp
        have = f"1..{len(self.points)}" if self.points else "none"
        raise ParameterError(f"label {label} is not in run {self.name!r} (its labels: {have}; "
                             f"'mlg-shimmy show {self.path}' lists them)")

    def table(self) -> list[dict[str, Any]]:
        """One row per labelled point (:meth:`LabelledPoint.row`)."""
        return [lp.row() for lp in self.points]

    def __repr__(self) -> str:
        types: dict[str, int] = {}
        for lp in self.points:
            types[lp.type] = types.get(lp.type, 0) + 1
        kinds = ", ".join(f"{n} {t}" for t, n in types.items()) or "no special points"
        return f"Run({self.name!r}: {type(self.result).__name__}, {kinds})"


def _branches(result: Any) -> list[Any]:
    if hasattr(result, "branches") and hasattr(result, "hopf"):            # diagram in V
        return [result.hopf.equilibria, *result.branches]
    if hasattr(result, "hopf_curves"):                                       # (V, Fz)
        return [*result.hopf_curves, *result.lpc_curves, *result.tr_curves,
                *getattr(result, "pd_curves", ())]
    return [result]


def labelled_points(result: Any) -> tuple[LabelledPoint, ...]:
    """The special points of ``result`` numbered in the fixed order of the module docstring."""
    parts: list[tuple[str, Any]] = []
    if hasattr(result, "branches") and hasattr(result, "hopf"):
        parts.append(("straight rolling", result.hopf.equilibria))
        origins = getattr(result, "origins", ())
        for k, br in enumerate(result.branches):
            origin = origins[k] if k < len(origins) else ""
            parts.append((f"branch {k + 1}" + (f" ({origin})" if origin else ""), br))
    elif hasattr(result, "hopf_curves"):
        for name, curves in (("Hopf curve", result.hopf_curves),
                             ("LPC curve", result.lpc_curves), ("TR curve", result.tr_curves),
                             ("PD curve", getattr(result, "pd_curves", ()))):
            parts += [(f"{name} {k + 1}", c) for k, c in enumerate(curves)]
    else:
        parts.append((type(result).__name__, result))
    out: list[LabelledPoint] = []
    for where, br in parts:
        pts = br.points() if hasattr(br, "points") else ()
        for pt in pts:
            out.append(LabelledPoint(len(out) + 1, pt.type, where, pt, br))
    return tuple(out)


def _result_class(path: Path) -> type:
    """The class a saved file holds (its ``__class__`` record), among the kinds of runs."""
    from .bifurcation import BifurcationDiagram
    from .diagram2d import Diagram2D

    kinds = {c.__qualname__: c for c in (BifurcationDiagram, Diagram2D, CycleBranch,
                                         EquilibriumBranch, HopfCurve, CycleCurve)}
    stored = stored_class_name(path)     # None: load_result names the fault below
    if stored is None:
        return BifurcationDiagram
    if stored not in kinds:
        raise ResultFileError(path, f"holds a {stored}, which is not a run (a diagram, branch "
                                    f"or curve)")
    return kinds[stored]


def load_run(path: str | Path) -> Run:
    """Reopen a saved run: a file written by ``save`` of a diagram, branch or curve, or a
    directory written by ``--out`` (holding one of :data:`RUN_FILES`).

    Raises
    ------
    ResultFileError
        For a missing, damaged or foreign file, or a directory without a run, naming it.
    """
    p = Path(path)
    if p.is_dir():
        for name in RUN_FILES:
            if (p / name).is_file():
                p = p / name
                break
        else:
            found = sorted(p.glob("*.npz"))
            if len(found) != 1:
                what = (f"holds {len(found)} .npz files ({', '.join(f.name for f in found)}): "
                        f"name one" if found else
                        f"is a directory without a run (none of {', '.join(RUN_FILES)})")
                raise ResultFileError(p, what)
            p = found[0]
    cls = _result_class(p) if p.is_file() else None
    if cls is None:
        raise ResultFileError(p, "does not exist")
    result = load_result(cls, p)
    return Run(path=p, result=result, points=labelled_points(result))


def rebound(run: Run, problem: Any) -> Run:
    """The run with every branch bound to ``problem`` (for a run whose model's package is not
    imported, or a model built by hand)."""
    result = run.result
    if hasattr(result, "branches") and hasattr(result, "hopf"):
        hopf = dataclasses.replace(result.hopf,
                                   equilibria=result.hopf.equilibria.with_problem(problem))
        result = dataclasses.replace(result, hopf=hopf, branches=tuple(
            b.with_problem(problem) for b in result.branches))
    elif hasattr(result, "with_problem"):
        result = result.with_problem(problem)
    return Run(path=run.path, result=result, points=labelled_points(result))


# ----------------------------------------------------------------------- what differs
def _fmt_value(name: str, value: Any) -> str:
    from gear.parameters import Parameters

    unit = Parameters.unit(name)
    text = f"{value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) \
        else str(value)
    return f"{name} = {text}" + (f" {unit}" if unit else "")


def nondefault_parameters(params: Any) -> list[str]:
    """``'name = value unit'`` for every field of ``params`` that differs from Table 1 (the
    defaults of :class:`~gear.parameters.Parameters`), in field order."""
    from gear.parameters import Parameters

    if params is None:
        return []
    default = Parameters()
    return [_fmt_value(f.name, getattr(params, f.name)) for f in dataclasses.fields(Parameters)
            if getattr(params, f.name) != getattr(default, f.name)]


def run_labels(runs: list[Run]) -> tuple[list[str], str]:
    """Legend labels naming what differs between ``runs`` (parameters, model, the Fz of a
    diagram), and a title with what they share (mu and the common non-default parameters).

    Returns
    -------
    labels : list of str
        One per run (its name where nothing differs).
    title : str
        What all runs share.
    """
    from gear.parameters import Parameters

    params = [r.params for r in runs]
    fields = [f.name for f in dataclasses.fields(Parameters)]
    differ = [n for n in fields if len({repr(getattr(q, n, None)) for q in params}) > 1]
    models = [r.model for r in runs]
    fzs = [getattr(r.result, "Fz", None) for r in runs]
    labels = []
    for r, q, m, fz in zip(runs, params, models, fzs):
        parts = [_fmt_value(n, getattr(q, n)) for n in differ if q is not None]
        if len(set(models)) > 1:
            parts.append(m or "reduced")
        if len(set(fzs)) > 1 and fz is not None:
            parts.append(f"Fz = {fz:g} N")
        label = ", ".join(parts) if parts else r.name
        status = str(getattr(r.result, "status", "completed"))
        labels.append(label if status == "completed" else f"{label} (incomplete: {status})")
    q0 = params[0] if params else None
    shared = [] if q0 is None else [t for t in nondefault_parameters(q0)
                                    if t.split(" = ")[0] not in differ and
                                    not t.startswith("mu =")]
    head = [] if q0 is None or "mu" in differ else [f"mu = {q0.mu:g} deg"]
    if len(set(fzs)) == 1 and fzs[0] is not None:
        head.append(f"Fz = {fzs[0]:g} N")
    if len(set(models)) == 1 and models[0] and models[0] != "reduced":
        head.append(models[0])
    return labels, ", ".join(head + shared)
