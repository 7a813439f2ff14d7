"""What every branch and curve of the engine can do: its special points, reversal, joining,
export.

A branch is a frozen dataclass whose per-point data lie in the fields named by ``_along``
(arrays or tuples whose first axis runs along the branch) and whose labelled points (with an
``index`` into those) lie in ``_points_field``. On that alone this module builds

* :meth:`BranchMixin.point` / :meth:`BranchMixin.points` - special points bound to the
  branch's problem and settings, ready to continue from;
* :meth:`BranchMixin.reversed` and :func:`concatenate` - the only place where branches are
  turned round and joined (``direction="both"`` uses them);
* :meth:`BranchMixin.to_dataframe` (pandas, optional) and :meth:`BranchMixin.to_csv`;
* :meth:`BranchMixin.save` / :meth:`BranchMixin.load` - atomic ``.npz`` files.
"""

from __future__ import annotations

import csv
import dataclasses
import io as _io
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np

from .errors import ParameterError
from .io import Saved, atomic_write_text
from .registry import rebuild_problem, spec_text
from .settings import worst_status

__all__ = ["BranchMixin", "concatenate", "stacked_columns", "write_csv", "to_frame",
           "column_units", "true_runs"]

B = TypeVar("B", bound="BranchMixin")


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """The maximal runs of True in the boolean array ``mask`` (e.g. a branch's ``stable``):
    ``(first, last)`` index pairs, both included, in order."""
    mask = np.asarray(mask, dtype=bool)
    M = mask.size
    runs = []
    i = 0
    while i < M:
        if not mask[i]:
            i += 1
            continue
        j = i
        while j + 1 < M and mask[j + 1]:
            j += 1
        runs.append((i, j))
        i = j + 1
    return runs


class BranchMixin(Saved):
    """Shared behaviour of branches and curves (see the module docstring); saved and loaded
    by the engine's serializer (:class:`.io.Saved`: ``.npz``; the problem itself is not saved,
    its spec is: loading rebinds it where its package is imported, see :mod:`.registry`)."""

    _along: ClassVar[tuple[str, ...]] = ()
    _points_field: ClassVar[str] = "special_points"
    #: text fields that describe how each half ended, joined as 'first/second'
    _joined: ClassVar[tuple[str, ...]] = ()

    # ------------------------------------------------------------------ size, points
    def __len__(self) -> int:
        return len(getattr(self, self._along[0]))

    def __post_init__(self) -> None:
        # the problem is transient; its spec is stored: made from a bound problem, and on a
        # loaded branch (no problem, a spec) the problem rebuilt where its package registered
        # its kind (see .registry)
        fields = getattr(self, "__dataclass_fields__", {})
        if "problem_spec" not in fields:
            return
        problem = getattr(self, "problem", None)
        if problem is not None and not self.problem_spec:
            object.__setattr__(self, "problem_spec", spec_text(problem))
        elif problem is None and self.problem_spec:
            object.__setattr__(self, "problem", rebuild_problem(self.problem_spec))

    def __repr__(self) -> str:
        """A short summary: the parameter range, the number of points, the special points by
        type and how the run ended (no arrays)."""
        n = len(self)
        if hasattr(self, "param_names"):
            a, b = self.param_names
            av, bv = np.asarray(getattr(self, "a")), np.asarray(getattr(self, "b"))
            where = (f"{a} in [{av.min():.6g}, {av.max():.6g}], {b} in [{bv.min():.6g}, "
                     f"{bv.max():.6g}]") if n else "empty"
        else:
            pv = np.asarray(getattr(self, "param", ()))
            name = getattr(self, "param_name", "p")
            where = f"{name} from {pv[0]:.6g} to {pv[-1]:.6g}" if n else "empty"
        counts: dict[str, int] = {}
        for s in getattr(self, self._points_field, ()):
            counts[s.type] = counts.get(s.type, 0) + 1
        special = ", ".join(f"{k} {t}" for t, k in counts.items()) or "none"
        status = getattr(self, "status", None)
        tail = f"; {status}" if status is not None else ""
        return f"{type(self).__name__}({where}, {n} points; special: {special}{tail})"

    def _bind(self, pt: Any) -> Any:
        fields = getattr(pt, "__dataclass_fields__", {})
        if "problem" in fields:
            extra = ({"problem_spec": getattr(self, "problem_spec", "")}
                     if "problem_spec" in fields else {})
            return dataclasses.replace(pt, problem=getattr(self, "problem", None),
                                       settings=getattr(self, "settings", None), **extra)
        return pt

    def points(self, type: str | None = None) -> list:
        """Special points (of one ``type``, e.g. 'H', 'LPC', 'TR', 'HH'), in branch order, bound
        to the branch's problem."""
        return [self._bind(s) for s in getattr(self, self._points_field)
                if type is None or s.type == type]

    def point(self, type: str, k: int = 1):
        """The k-th special point of ``type`` (1-based, in branch order; -1 = the last).

        Raises
        ------
        ParameterError
            If the branch has fewer such points, naming the types it has.
        """
        pts = self.points(type)
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k == 0:
            raise ParameterError(f"k = {k!r} must be a non-zero integer (1 = the first)")
        if not pts or abs(k) > len(pts):
            have = sorted({s.type for s in getattr(self, self._points_field)})
            raise ParameterError(f"the branch has {len(pts)} point(s) of type {type!r}, so no "
                                 f"point number {k}; it has points of types {have}")
        return pts[k - 1] if k > 0 else pts[k]

    def with_problem(self: B, problem: Any) -> B:
        """A copy bound to ``problem`` (e.g. after :meth:`load` of a result whose problem's
        package is not imported, see :mod:`.registry`)."""
        if "problem_spec" in getattr(self, "__dataclass_fields__", {}):
            return dataclasses.replace(self, problem=problem,
                                       problem_spec=spec_text(problem) if problem else "")
        return dataclasses.replace(self, problem=problem)

    # ------------------------------------------------------------------ reversal
    def reversed(self: B) -> B:
        """The same branch traversed the other way (indices of special points mapped)."""
        M = len(self)
        changes = {}
        for name in self._along:
            v = getattr(self, name)
            changes[name] = v[::-1] if not isinstance(v, tuple) else tuple(reversed(v))
            if isinstance(v, np.ndarray):
                changes[name] = np.ascontiguousarray(changes[name])
        pts = [dataclasses.replace(s, index=M - 1 - s.index)
               for s in getattr(self, self._points_field)]
        pts.sort(key=lambda s: s.index)
        changes[self._points_field] = tuple(pts)
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ export
    def _columns(self) -> dict[str, np.ndarray]:
        """Per-point scalar columns for tables (override to add derived columns)."""
        cols: dict[str, np.ndarray] = {}
        for name in self._along:
            v = getattr(self, name)
            if isinstance(v, tuple):
                cols[name] = np.array(v, dtype=object)
                continue
            v = np.asarray(v)
            if v.ndim == 1:
                cols[name] = v
        return cols

    def table(self) -> dict[str, np.ndarray]:
        """One column per quantity (:meth:`_columns`) and a 'special' column with the labels of
        the special points nearest each row."""
        cols = dict(self._columns())
        labels = [""] * len(self)
        for s in getattr(self, self._points_field):
            if 0 <= s.index < len(labels):
                labels[s.index] = (labels[s.index] + ";" if labels[s.index] else "") + s.type
        cols["special"] = np.array(labels, dtype=object)
        return cols

    def column_units(self) -> dict[str, str]:
        """The unit of each column of :meth:`table` that has one, from the problem
        (:meth:`~.problem.ODEProblem.units`, and its ``time_unit`` for periods; observables'
        ``_max``/``_amplitude`` columns take the observable's unit); empty when the branch is
        not bound to a problem."""
        problem = getattr(self, "problem", None)
        if problem is None:
            return {}
        return column_units(self.table(), dict(problem.units()),
                            getattr(problem, "time_unit", ""))

    def to_dataframe(self):
        """One row per point (pandas, an optional dependency: ``pip install pandas``); the
        columns' units are in ``df.attrs["units"]`` (column name -> unit)."""
        return to_frame(self.table(), self.column_units())

    def to_csv(self, path: str | Path) -> None:
        """Write :meth:`table` as CSV (one row per point), atomically; a column with a unit
        is headed ``name [unit]`` (e.g. ``psi_max [deg]``)."""
        write_csv(self.table(), path, self.column_units())

    # ------------------------------------------------------------------ files
    def check_loaded(self) -> None:
        """Consistency of a loaded branch: every per-point field has one entry per point, the
        special points index into them, the continuation parameter is finite.

        Raises
        ------
        ValueError
            Naming the field at fault.
        """
        from .settings import Status

        if not isinstance(getattr(self, "status", Status.COMPLETED), Status):
            raise ValueError(f"status = {self.status!r} is not a Status")
        M = len(getattr(self, self._along[0]))
        if M < 1:
            raise ValueError(f"{self._along[0]} is empty: a branch has at least one point")
        for name in self._along:
            v = getattr(self, name)
            if len(v) != M:
                raise ValueError(f"{name} has {len(v)} entries, {self._along[0]} has {M}")
        first = np.asarray(getattr(self, self._along[0]))
        if first.dtype.kind in "fc" and not np.all(np.isfinite(first)):
            raise ValueError(f"{self._along[0]} holds non-finite values")
        for sp in getattr(self, self._points_field):
            if not 0 <= int(sp.index) < M:
                raise ValueError(f"a {sp.type} point has index {sp.index} outside [0, {M})")



def stacked_columns(parts) -> dict[str, np.ndarray]:
    """The tables of several branches or curves one under the other.

    ``parts`` is a sequence of ``(tags, branch)``: every row of ``branch.table()`` gets the
    (constant) columns of the dict ``tags`` (e.g. ``{"branch": 2, "origin": "hopf V=3.1"}``).
    Columns missing from a part are left empty (nan or '').
    """
    tables = []
    for tags, br in parts:
        t = dict(tags)
        body = br.table()
        n = len(br)
        cols = {k: np.full(n, v, dtype=object if isinstance(v, str) else
                           int if isinstance(v, (int, np.integer)) else float)
                for k, v in t.items()}
        cols.update(body)
        tables.append((n, cols))
    names: list[str] = []
    for _, cols in tables:
        names += [k for k in cols if k not in names]
    out: dict[str, np.ndarray] = {}
    for name in names:
        pieces = []
        for n, cols in tables:
            if name in cols:
                pieces.append(np.asarray(cols[name], dtype=object))
            else:
                pieces.append(np.full(n, "", dtype=object))
        out[name] = np.concatenate(pieces) if pieces else np.zeros(0, dtype=object)
    return out


#: suffixes of per-observable columns, which take the observable's unit
_OBSERVABLE_SUFFIXES = ("_max", "_min", "_amplitude")
#: columns whose unit follows from the problem's time unit
_TIME_COLUMNS = {"period": "{t}", "T": "{t}", "t": "{t}", "omega": "rad/{t}",
                 "freq": "1/{t}"}


def column_units(columns: dict[str, Any], units: dict[str, str],
                 time_unit: str = "") -> dict[str, str]:
    """The unit of each of the named ``columns`` that has one: a name in ``units`` (parameter
    or observable name -> unit), an observable's ``_max``/``_min``/``_amplitude`` column, or a
    period/frequency column from ``time_unit`` (see :meth:`BranchMixin.column_units`)."""
    units = {k: v for k, v in units.items() if isinstance(v, str) and v}
    t = time_unit
    out: dict[str, str] = {}
    for name in columns:
        base = name
        for suffix in _OBSERVABLE_SUFFIXES:
            if name.endswith(suffix) and name[:-len(suffix)] in units:
                base = name[:-len(suffix)]
        if base in units:
            out[name] = units[base]
        elif name in _TIME_COLUMNS and t:
            out[name] = _TIME_COLUMNS[name].format(t=t)
    return out


def to_frame(columns: dict[str, np.ndarray], units: dict[str, str] | None = None):
    """A pandas DataFrame of ``columns`` (pandas is optional: ``pip install pandas``), with
    ``df.attrs["units"]`` = ``units`` (column name -> unit, the columns that have one)."""
    try:
        import pandas as pd
    except ImportError as exc:
        raise ImportError("to_dataframe needs pandas: pip install pandas (or use to_csv)") \
            from exc
    df = pd.DataFrame({k: list(v) for k, v in columns.items()})
    df = df.infer_objects()
    df.attrs["units"] = {k: v for k, v in (units or {}).items() if k in columns}
    return df


def write_csv(columns: dict[str, np.ndarray], path: str | Path,
              units: dict[str, str] | None = None) -> None:
    """Write ``columns`` (equal lengths) as CSV with a header row, atomically; a column with
    a unit in ``units`` is headed ``name [unit]``."""
    buf = _io.StringIO()
    w = csv.writer(buf)
    names = list(columns)
    units = units or {}
    w.writerow([f"{c} [{units[c]}]" if units.get(c) else c for c in names])
    n = len(next(iter(columns.values()))) if columns else 0
    for i in range(n):
        w.writerow([_cell(columns[c][i]) for c in names])
    atomic_write_text(path, buf.getvalue())


def _cell(v: Any) -> Any:
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        return repr(float(v))
    if isinstance(v, (np.integer, int)):
        return int(v)
    return v


def concatenate(first: B, second: B, *, message: str | None = None) -> B:
    """``first`` followed by ``second``, which must start where ``first`` ends (their shared
    point is kept once). Special points keep their order; the status is the worse of the two.

    The usual use is joining the two halves of a branch continued from one point in opposite
    directions: ``concatenate(backward.reversed(), forward)``.
    """
    if type(first) is not type(second):
        raise ParameterError(f"cannot join a {type(first).__name__} and a "
                             f"{type(second).__name__}")
    n1 = len(first)
    changes: dict[str, Any] = {}
    for name in first._along:
        a, b = getattr(first, name), getattr(second, name)
        if isinstance(a, tuple):
            changes[name] = a + tuple(b[1:])
        else:
            changes[name] = np.concatenate([a, b[1:]], axis=0)
    field = first._points_field
    # the junction is an interior point: end points there are dropped, and a point both halves
    # carry there (e.g. the start of both) is kept once
    pts = [q for q in getattr(first, field) if not (q.index == n1 - 1 and q.type == "EP")]
    for s in getattr(second, field):
        if s.index == 0 and (s.type == "EP" or any(q.index == n1 - 1 and q.type == s.type
                                                   for q in pts)):
            continue
        pts.append(dataclasses.replace(s, index=n1 - 1 + s.index))
    pts.sort(key=lambda s: s.index)
    changes[field] = tuple(pts)
    if hasattr(first, "status"):
        changes["status"] = worst_status([first.status, second.status])
    if hasattr(first, "message"):
        changes["message"] = message if message is not None else \
            f"{first.message}; {second.message}"
    if hasattr(first, "warnings"):
        changes["warnings"] = _merged_warnings(first.warnings, second.warnings)
    for name in first._joined:
        changes[name] = f"{getattr(first, name)}/{getattr(second, name)}"
    return dataclasses.replace(second, **changes)


def _merged_warnings(a: tuple[str, ...], b: tuple[str, ...]) -> tuple[str, ...]:
    """The warnings of two halves of a result: counts of the same kind ("overflow (3
    times)") added, other entries kept once, in order."""
    counts: dict[str, int] = {}
    other: list[str] = []
    for w in tuple(a) + tuple(b):
        kind, sep, rest = w.partition(" (")
        if sep and rest.endswith(" times)") and rest[:-7].isdigit():
            counts[kind] = counts.get(kind, 0) + int(rest[:-7])
        elif w not in other:
            other.append(w)
    return tuple(f"{k} ({v} times)" for k, v in counts.items()) + tuple(other)
