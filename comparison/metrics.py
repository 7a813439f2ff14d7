"""Metrics of the comparison, their kinds and the tolerance policy.

Three models at every side-stay angle
-------------------------------------
Every metric compares one number of a *compared model* with the same number of the
*reference*, the Lagrangian variant of the reduced equations (``Parameters(equations=
"lagrangian")``: Lagrange's equations of the gear's kinetic energy and springs, docs/model.md
reading 14). Metrics are of three kinds:

``checked``
    the multibody model with matched masses and no gyroscopic effect against the Lagrangian
    variant. The two are the same mechanics written twice - one assembled by Exudyn from
    bodies and joints, one generated from the Lagrangian - so only numerics separate them,
    and the tolerances below are derived from the numerics. These carry a verdict.
``model-form``
    the paper's equations (2.1)-(2.9) against the Lagrangian variant: they differ by terms of
    relative size O(delta) (delta the in-plane deflection: the twist rate is taken as
    omega . u_psi in the inertia and in M_beta but the spring acts on psi + beta sin p).
    Reported with the O(delta) size estimate beside it (:attr:`Metric.estimate`), no verdict.
``sensitivity``
    the other multibody configurations (physical masses, spinning wheels) against the
    Lagrangian variant: what an assumption of the paper moves. No verdict. The passive
    deflection of a limit cycle (beta~ at twice the shimmy frequency) is shown as its
    amplitude in each model side by side, also without a verdict.

Tolerances of the checked metrics (relative unless stated) and where they come from
------------------------------------------------------------------------------------
* ``eigenvalue`` 1e-6 of |s|: the multibody Jacobian is a fourth-order difference of the
  assembled system accurate to ~1e-12 (measured against the generated exact Jacobian, 6e-13
  at large states), the variant's is exact; measured agreement 1e-13.
* ``hopf_v``, ``hopf_freq`` 1e-6: both Hopf points solve the Hopf defining system by Newton's
  method to 1e-10 with those Jacobians; measured 1e-12.
* ``lyapunov`` 1e-3: l1 is a small difference of third derivatives, formed by central
  differences of the Jacobian with a 1e-3 step; the multibody value moves by ~1e-5 between
  step scales 0.3 and 3 and agrees with the variant's to 3e-4 at worst (the report's 22
  Hopf points at mu = 0 and 24 deg).
* ``cycle`` 1e-6 (frequency, psi amplitude and main deflection of a limit cycle): both orbits
  solve the same collocation system (60 intervals, 4 points, V fixed) from the same start
  (the reference's orbit), Newton's method to 1e-10 with residuals equal to 2.5e-14; the
  amplitudes are taken over the same mesh points in the same phase; measured worst 1.5e-10
  (the paper's five orbits).
  The freeplay cycle (group ``freeplay``: d 0.5 deg, eps 0.05 deg, mu 0, V 3 m/s, Fz 2e5 N)
  is held to the same 1e-6 on the same mesh; measured 4e-14 (amplitude), 1e-16 (frequency).
* ``special_v`` 1e-4 (TR and LPC points of cycle branches, interval ends): both branches use
  the same collocation mesh (40 intervals, 4 points) and event location; measured 1.7e-12
  (a fold reached along a different path moves by ~1e-6 with the adapted mesh).
* ``hopf_curve`` 1e-6 in window units (V / V-range, Fz / Fz-range): the distance of a Hopf
  point to a curve (kept for saved results; the report checks ``hopf_curve_v``).
* ``hopf_curve_v`` 1e-5 (relative): the Hopf speed of the multibody Hopf curve at the Fz of
  each Hopf point of the variant (on the report's Fz slices), found by correcting the
  nearest curve point on the Hopf defining system (Newton to 1e-10), against the variant's
  Hopf point; measured ~1e-12.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

from reduced_model.io import Saved, to_jsonable

__all__ = [
    "GROUPS",
    "KINDS",
    "PAPER_MODEL",
    "REFERENCE_MODEL",
    "TOLERANCES",
    "ComparisonResult",
    "Metric",
    "rel_diff",
    "tolerance",
]

#: Quantity -> tolerance of the checked metrics (see the module docstring).
TOLERANCES: dict[str, float] = {
    "eigenvalue": 1e-6,
    "hopf_v": 1e-6,
    "hopf_freq": 1e-6,
    "lyapunov": 1e-3,
    "cycle": 1e-6,
    "cycle_type": 0.5,
    "special_v": 1e-4,
    "hopf_curve": 1e-6,
    "hopf_curve_v": 1e-5,
}

#: The groups of the report, in report order, with their headings.
GROUPS: dict[str, str] = {
    "linear": "Linear modes of straight rolling",
    "hopf": "Hopf points in V",
    "cycle": "Limit cycles (collocation)",
    "diagram": "Bifurcation diagrams",
    "freeplay": "Freeplay: torsional shimmy below the linear critical speed",
}

#: Kinds of metric (see the module docstring).
KINDS = ("checked", "model-form", "sensitivity")

#: Names of the two reduced models as the report prints them.
REFERENCE_MODEL = "Lagrangian variant"
PAPER_MODEL = "paper's equations"


def tolerance(quantity: str) -> float:
    """The tolerance of a checked quantity (see :data:`TOLERANCES`)."""
    return TOLERANCES[quantity]


def rel_diff(a: float, b: float, scale: float | None = None) -> float:
    """|a - b| / scale (default scale max(|a|, |b|), or 1 if both vanish)."""
    s = scale if scale is not None else max(abs(a), abs(b))
    return abs(a - b) / s if s > 0 else 0.0


@dataclass(frozen=True)
class Metric:
    """One compared number.

    Attributes
    ----------
    name : str
        Unique key, e.g. 'hopf/mu=24/Fz=200000/H1/V/multibody matched'.
    label : str
        The metric in words, e.g. 'Hopf point 1 (beta family), mu 24 deg, Fz 2e5 N: V'.
    group : str
        One of :data:`GROUPS`.
    metric_class : str
        One of :data:`KINDS` ('checked', 'model-form', 'sensitivity') (``kind`` before:
        read from old files and kept in summary.json, and a read-only alias, for one
        release).
    model : str
        The compared model ('multibody matched', "paper's equations", ...).
    reference : float
        Value of the reference model (the Lagrangian variant) [unit].
    value : float
        Value of the compared model [unit]; nan if it has no such point.
    unit : str
        Unit of the values.
    difference : float
        Relative difference (or the normalised difference stated in ``note``).
    tolerance : float or None
        Allowed difference (checked metrics only).
    passed : bool or None
        ``difference <= tolerance`` (checked metrics only).
    estimate : float or None
        O(delta) size estimate of a model-form difference (relative, as ``difference``).
    note : str
        What is compared and how.
    reference_im, value_im : float or None
        Imaginary parts where the compared numbers are complex (eigenvalues: ``reference`` and
        ``value`` are then the real parts, s = reference + i reference_im).
    """

    _renamed_fields: ClassVar[dict[str, str]] = {"kind": "metric_class"}

    name: str
    label: str
    group: str
    metric_class: str
    model: str
    reference: float
    value: float
    unit: str
    difference: float
    tolerance: float | None = None
    passed: bool | None = None
    estimate: float | None = None
    note: str = ""
    reference_im: float | None = None
    value_im: float | None = None

    @classmethod
    def make(cls, name: str, label: str, group: str, metric_class: str, model: str,
             reference: float,
             value: float, unit: str, *, quantity: str | None = None,
             difference: float | None = None, estimate: float | None = None,
             note: str = "", reference_im: float | None = None,
             value_im: float | None = None) -> Metric:
        """Build a metric; a checked one gets the tolerance of ``quantity`` and its verdict.

        A value missing in either model (nan) is an infinite difference (a checked metric
        then fails).
        """
        if group not in GROUPS or metric_class not in KINDS:
            raise ValueError(f"group {group!r} / metric class {metric_class!r} unknown")
        diff = rel_diff(reference, value) if difference is None else difference
        if not (math.isfinite(reference) and math.isfinite(value)):
            diff = math.inf
        tol = (tolerance(quantity) if metric_class == "checked" and quantity is not None
               else None)
        if metric_class == "checked" and tol is None:
            raise ValueError(f"checked metric {name!r} needs a quantity with a tolerance")
        return cls(name=name, label=label, group=group, metric_class=metric_class, model=model,
                   reference=float(reference), value=float(value), unit=unit,
                   difference=float(diff), tolerance=tol,
                   passed=(bool(diff <= tol) if tol is not None else None),
                   estimate=None if estimate is None else float(estimate), note=note,
                   reference_im=None if reference_im is None else float(reference_im),
                   value_im=None if value_im is None else float(value_im))

    @property
    def kind(self) -> str:
        """Deprecated alias of :attr:`metric_class` (one release)."""
        return self.metric_class

    @property
    def ratio(self) -> float:
        """difference / tolerance (checked), difference / estimate (model-form), else nan."""
        if self.tolerance:
            return self.difference / self.tolerance
        if self.estimate:
            return self.difference / self.estimate
        return math.nan


@dataclass(frozen=True)
class GroupSummary:
    """One line of the report's summary: a group and its worst checked metric.

    Attributes
    ----------
    group : str
        Key of :data:`GROUPS`.
    title : str
        Heading.
    n_checked, n_failed, n_model_form, n_sensitivity : int
        Counts by kind.
    worst : Metric or None
        The checked metric with the largest difference / tolerance.
    """

    group: str
    title: str
    n_checked: int
    n_failed: int
    n_model_form: int
    n_sensitivity: int
    worst: Metric | None

    @property
    def passed(self) -> bool:
        """Every checked metric of the group within tolerance."""
        return self.n_failed == 0


@dataclass(frozen=True)
class ComparisonResult(Saved):
    """All metrics of a report run, with settings and timings.

    Attributes
    ----------
    metrics : tuple of Metric
        Every compared number.
    settings : dict
        What was run (mu list, grids, configurations).
    timings : dict
        Wall time per stage [s].
    figures : tuple of str
        File names of the figures (relative to the report directory).
    tables : dict
        Extra tables of the report (e.g. ``special_points``: rows of the special points of
        the diagrams in every model), JSON-ready.
    """

    _saved_as = "json"

    metrics: tuple[Metric, ...]
    settings: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    figures: tuple[str, ...] = ()
    tables: dict = field(default_factory=dict)

    @property
    def checked(self) -> list[Metric]:
        """Metrics with a tolerance."""
        return [m for m in self.metrics if m.metric_class == "checked"]

    @property
    def passed(self) -> bool:
        """All checked metrics within tolerance (and at least one checked)."""
        return bool(self.checked) and all(m.passed for m in self.checked)

    def failures(self) -> list[Metric]:
        """Checked metrics outside their tolerance."""
        return [m for m in self.checked if not m.passed]

    def of(self, group: str | None = None, metric_class: str | None = None, *,
           kind: str | None = None) -> list[Metric]:
        """The metrics of one group and/or metric class, in report order (``kind=``: the old
        name of ``metric_class``, kept for one release)."""
        metric_class = metric_class if metric_class is not None else kind
        return [m for m in self.metrics if (group is None or m.group == group)
                and (metric_class is None or m.metric_class == metric_class)]

    def groups(self) -> list[GroupSummary]:
        """One :class:`GroupSummary` per group that has metrics, in report order."""
        out = []
        for g, title in GROUPS.items():
            ms = self.of(g)
            if not ms:
                continue
            chk = [m for m in ms if m.metric_class == "checked"]
            worst = max(chk, key=lambda m: m.ratio) if chk else None
            out.append(GroupSummary(group=g, title=title, n_checked=len(chk),
                                    n_failed=sum(not m.passed for m in chk),
                                    n_model_form=sum(m.metric_class == "model-form" for m in ms),
                                    n_sensitivity=sum(m.metric_class == "sensitivity"
                                                        for m in ms),
                                    worst=worst))
        return out

    def summary(self) -> dict:
        """The content of summary.json: ``status`` (``completed``: a summary is written only
        for a finished report), ``message`` (the verdict in words), ``passed``, counts,
        ``groups``, ``metrics``, settings, timings, figures and tables."""
        n_failed = len(self.failures())
        return {"status": "completed",
                "message": ("every checked metric within its tolerance" if self.passed else
                            f"{n_failed} of {len(self.checked)} checked metrics outside their "
                            "tolerance"),
                "passed": self.passed,
                "n_metrics": len(self.metrics), "n_checked": len(self.checked),
                "n_failed": len(self.failures()),
                "n_model_form": len(self.of(metric_class="model-form")),
                "n_sensitivity": len(self.of(metric_class="sensitivity")),
                "groups": [{"group": s.group, "title": s.title, "n_checked": s.n_checked,
                            "n_failed": s.n_failed, "passed": s.passed,
                            "worst": None if s.worst is None else s.worst.label,
                            "worst_ratio": None if s.worst is None else s.worst.ratio}
                           for s in self.groups()],
                # "kind": the old name of "metric_class", kept for one release
                "metrics": [{**to_jsonable(m), "kind": m.metric_class} for m in self.metrics],
                "settings": to_jsonable(self.settings), "timings": dict(self.timings),
                "figures": list(self.figures), "tables": to_jsonable(self.tables)}

