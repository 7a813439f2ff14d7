"""The one serializer (continuation.io.Saved / save_result / load_result): files written by the
code before it (tests/data/saved, written by make_fixtures.py there) load to equal objects, old
field names included; saving them again writes the same content but for the documented
differences (the class version ``__version__``, renamed keys); versions are checked."""

from __future__ import annotations

import dataclasses
import enum
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from analyses.bifurcation import BifurcationDiagram
from analyses.diagram2d import Diagram2D
from analyses.operations import OperatingPath, PathRisk, takeoff_path
from comparison.diagrams import DiagramResults, SliceOutcome
from comparison.metrics import ComparisonResult
from continuation import CycleCurve, EquilibriumBranch
from continuation.io import (
    ResultFileError,
    Saved,
    content_hash,
    load_result,
    save_result,
    stored_class_name,
)
from reduced_model import (
    Equilibrium,
    LinearAnalysis,
    Parameters,
    SimulationResult,
    linear_analysis,
    straight_rolling,
)

DATA = Path(__file__).parent / "data" / "saved"

FILES = [(Parameters, "parameters.json"), (Equilibrium, "equilibrium.json"),
         (LinearAnalysis, "linear.json"), (SimulationResult, "simulation.npz"),
         (EquilibriumBranch, "equilibrium_branch.npz"), (BifurcationDiagram, "diagram.npz"),
         (OperatingPath, "path.npz"), (PathRisk, "risk.npz"), (Diagram2D, "panel.npz"),
         (SliceOutcome, "slice.json"), (DiagramResults, "diagram_results.json"),
         (ComparisonResult, "comparison.json"), (CycleCurve, "lpc_curve.npz")]


def same(a, b, where: str = "") -> None:
    """Deep equality of results: dataclasses field by field (transient ones too, by identity
    of kind), arrays exactly (NaN equal to NaN, dtype kind equal), containers element-wise."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            if f.metadata.get("transient"):
                continue
            same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape, where
        if a.dtype.kind in "fc":
            np.testing.assert_array_equal(a, b, err_msg=where)
        else:
            assert a.tolist() == b.tolist(), where
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{k}]")
    elif isinstance(a, dict):
        assert set(a) == set(b), where
        for k in a:
            same(a[k], b[k], f"{where}{{{k}}}")
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), where
    else:
        assert a == b and type(a) is type(b), f"{where}: {a!r} != {b!r}"


#: Where an old file of the class holds a "kind" of another meaning, and its name now (the
#: serializer's _renamed_fields read the old one).
_KIND_RENAMED = {OperatingPath: (("", "origin"),),
                 PathRisk: (("path", "origin"), ("intervals[]", "category")),
                 ComparisonResult: (("metrics[]", "metric_class"),)}


def _at(doc: dict, where: str) -> list[dict]:
    """The dicts at ``where`` in ``doc`` ('' the document, 'a' its key a, 'a[]' each element
    of the list at a)."""
    if not where:
        return [doc]
    if where.endswith("[]"):
        return list(doc[where[:-2]])
    return [doc[where]]


def _meta(path: Path) -> dict:
    """The JSON document of a saved file (the __meta__ record of an .npz)."""
    raw = path.read_bytes()
    if raw.startswith(b"PK"):
        with np.load(path, allow_pickle=False) as z:
            return json.loads(str(z["__meta__"]))
    return json.loads(raw.decode("utf-8"))


#: fields a class gained after the fixtures were written, with the value an old file loads
#: with (PathRisk.isolas_searched: issue 28's path without the isola search; an old file
#: does not say whether the search ran: None, no verdict of 'safe'; Diagram2D.pd_curves:
#: the period-doubling curves, not followed before, none in an old file)
_ADDED = {PathRisk: {"isolas_searched": None}, Diagram2D: {"pd_curves": [], "unstarted_crossings": []}}


@pytest.mark.parametrize("cls,name", FILES, ids=[n for _, n in FILES])
def test_old_file_loads_and_saves_again_to_the_same_content(cls, name, tmp_path) -> None:
    """Load a file of the old code; save it with the new one; the new file loads to an equal
    object and holds the same document but for the class version (and, for the renamed
    fields, the new names), and the same arrays bit for bit."""
    old = cls.load(DATA / name)
    again = tmp_path / name
    old.save(again)
    same(cls.load(again), old)
    if cls is Parameters:                       # an input format: flat, unchanged
        assert again.read_bytes() == (DATA / name).read_bytes()
        return
    a, b = _meta(DATA / name), _meta(again)
    assert b.pop("__version__") == 1 and "__version__" not in a
    assert b.pop("__sha256__") == content_hash({**b, "__version__": 1})
    a.pop("__sha256__", None)
    renamed = json.dumps(a).replace('"shimmy_type"', '"dominant_dof"').replace(
        '"dof"', '"dominant_dof"')
    if cls is CycleCurve:
        renamed = renamed.replace('"kind"', '"type"')
    renamed = json.loads(renamed)
    for where, new in _KIND_RENAMED.get(cls, ()):          # the other meanings of "kind"
        for d in _at(renamed, where):
            d[new] = d.pop("kind")
    for field_name, default in _ADDED.get(cls, {}).items():   # fields added since, defaults
        assert field_name not in renamed
        renamed[field_name] = default
    assert renamed == b
    if name.endswith(".npz"):
        with np.load(DATA / name) as za, np.load(again) as zb:
            assert set(za.files) == set(zb.files)
            for k in za.files:
                if k != "__meta__":
                    assert za[k].dtype == zb[k].dtype
                    np.testing.assert_array_equal(za[k], zb[k], err_msg=k)


def test_old_files_equal_a_fresh_computation() -> None:
    """The deterministic fixtures equal what today's code computes (same inputs as
    make_fixtures.py): the old files load to the objects they were."""
    same(Parameters.load(DATA / "parameters.json"), Parameters(mu=7.0))
    eq = straight_rolling(Parameters(), 40.0, 4e5)
    same(Equilibrium.load(DATA / "equilibrium.json"), eq)
    la = LinearAnalysis.load(DATA / "linear.json")
    fresh = linear_analysis(Parameters(), 40.0, 4e5)
    np.testing.assert_allclose(la.jacobian, fresh.jacobian, rtol=1e-13, atol=0.0)
    assert [m.dominant_dof for m in la.modes] == [m.dominant_dof for m in fresh.modes]
    np.testing.assert_allclose([m.eigenvalue for m in la.modes],
                               [m.eigenvalue for m in fresh.modes], rtol=1e-12)
    same(OperatingPath.load(DATA / "path.npz"), takeoff_path(3e5, 75.0, n_nodes=41))


def test_renamed_fields_of_old_files() -> None:
    """Old names of the shimmy type (``shimmy_type`` of an unresolved probe, ``dof`` of the
    comparison's records) are read as ``dominant_dof``; the old attribute names remain as
    read-only aliases for one release."""
    d = BifurcationDiagram.load(DATA / "diagram.npz")
    (u,) = d.unresolved
    assert (u.dominant_dof, u.shimmy_type, u.amplitude, u.period) == ("psi", "psi", 3.25,
                                                                      0.0625)
    assert "shimmy_type" in json.dumps(_meta(DATA / "diagram.npz"))
    s = SliceOutcome.load(DATA / "slice.json")
    assert s.special[0].dominant_dof == "psi"
    assert s.branches[0].dominant_dof == ("psi", "psi", "delta")
    c = CycleCurve.load(DATA / "lpc_curve.npz")
    assert c.type == c.kind == "LPC" and '"kind"' in json.dumps(_meta(DATA / "lpc_curve.npz"))
    np.testing.assert_allclose(c.a, -c.b ** 2 / 4, atol=1e-6)   # the Bautin fold of cycles
    # the other meanings of "kind": a path's origin, a risk interval's category, a metric's
    # class, each read from the old key, the old attribute an alias
    path = OperatingPath.load(DATA / "path.npz")
    assert path.origin == path.kind == "takeoff" and '"kind"' in json.dumps(
        _meta(DATA / "path.npz"))
    risk = PathRisk.load(DATA / "risk.npz")
    assert risk.path.origin == "takeoff"
    assert [iv.category for iv in risk.intervals] == [iv.kind for iv in risk.intervals] == [
        "straight_rolling_unstable", "stable_shimmy"]
    rec = risk.intervals[1].to_dict()
    assert rec["category"] == rec["kind"] == "stable_shimmy"
    assert risk.summary()["path"]["origin"] == risk.summary()["path"]["kind"] == "takeoff"
    cr = ComparisonResult.load(DATA / "comparison.json")
    assert cr.metrics[0].metric_class == cr.metrics[0].kind == "model-form"
    assert cr.of(metric_class="model-form") == cr.of(kind="model-form") == list(cr.metrics)
    m = cr.summary()["metrics"][0]
    assert m["metric_class"] == m["kind"] == "model-form"
    r = SimulationResult.load(DATA / "simulation.npz")
    ss = r.window(0.0, 0.2)
    assert ss.dominant_dof == ss.shimmy_type == "psi"
    assert ss.to_dict()["shimmy_type"] == ss.to_dict()["dominant_dof"] == "psi"


def test_stored_class_name() -> None:
    for cls, name in FILES:
        assert stored_class_name(DATA / name) == (None if cls is Parameters else
                                                  cls.__qualname__)
    assert stored_class_name(DATA / "missing.npz") is None


# ------------------------------------------------------------------ generic serializer
class Colour(enum.Enum):
    RED = "red"
    BLUE = "blue"


@dataclass(frozen=True)
class Inner:
    a: np.ndarray
    c: Colour = Colour.RED


@dataclass(frozen=True)
class Outer(Saved):
    name: str
    inner: Inner
    pairs: tuple[tuple[float, str], ...]
    maybe: Inner | None = None
    z: complex = 0j
    table: dict = dataclasses.field(default_factory=dict)


@dataclass(frozen=True)
class OuterJson(Saved):
    _saved_as = "json"

    x: np.ndarray
    c: Colour
    inner: Inner | None = None


@dataclass(frozen=True)
class Inner2:
    values: np.ndarray
    c: Colour = Colour.RED
    _renamed_fields: ClassVar[dict[str, str]] = {"a": "values"}

@dataclass(frozen=True)
class Outer3(Saved):
    name: str
    inner: Inner2
    pairs: tuple[tuple[float, str], ...]
    maybe: Inner2 | None = None
    z: complex = 0j
    table: dict = dataclasses.field(default_factory=dict)

Outer3.__qualname__ = "Outer"      # a later form of Outer and Inner
Inner2.__qualname__ = "Inner"


def _outer() -> Outer:
    return Outer(name="o", inner=Inner(np.arange(6.0).reshape(2, 3), Colour.BLUE),
                 pairs=((1.5, "a"), (2.5, "b")), maybe=None, z=1 - 2j,
                 table={"k": [1, 2]})


@pytest.mark.parametrize("layout", ["npz", "json"])
def test_generic_round_trip(tmp_path, layout) -> None:
    """Nested dataclasses, arrays (also complex), tuples, enums, optional fields and dicts
    come back equal in both layouts; the layout is the class's."""
    if layout == "npz":
        obj, path = _outer(), tmp_path / "o.npz"
    else:
        obj = OuterJson(x=np.array([1 + 1j, 2.0]), c=Colour.BLUE,
                        inner=Inner(np.array([3.0]), Colour.RED))
        path = tmp_path / "o.json"
    obj.save(path)
    assert path.read_bytes().startswith(b"PK") == (layout == "npz")
    back = type(obj).load(path)
    same(back, obj)
    assert _meta(path)["__version__"] == 1 and _meta(path)["__class__"] == type(obj).__name__


def test_versions_checked_and_upgraded(tmp_path) -> None:
    """A file of a newer version of its class is refused, naming the versions; an older one
    goes through the class's ``_upgrade``; renamed fields are read at any depth."""
    path = tmp_path / "o.npz"
    _outer().save(path)

    @dataclass(frozen=True)
    class Outer2(Saved):               # a later version of Outer
        title: str
        inner: Inner
        pairs: tuple[tuple[float, str], ...]
        maybe: Inner | None = None
        z: complex = 0j
        table: dict = dataclasses.field(default_factory=dict)
        _saved_version = 2

        @classmethod
        def _upgrade(cls, version, data):
            assert version == 1
            data = dict(data)
            data["title"] = data.pop("name").upper()
            return data

    Outer2.__qualname__ = "Outer"
    up = Outer2.load(path)
    assert up.title == "O" and up.inner.c is Colour.BLUE and up.z == 1 - 2j
    newer = tmp_path / "newer.npz"
    up.save(newer)
    with pytest.raises(ResultFileError, match="version 2 of Outer, newer than this program "
                                              r"reads \(1\)"):
        Outer.load(newer)

    back = Outer3.load(path)
    np.testing.assert_array_equal(back.inner.values, np.arange(6.0).reshape(2, 3))


def test_save_result_refuses_what_is_not_a_result(tmp_path) -> None:
    with pytest.raises(TypeError, match="dataclass instances"):
        save_result({"a": 1}, tmp_path / "x.npz")
    _outer().save(tmp_path / "o.json")             # the class's layout, whatever the suffix
    assert (tmp_path / "o.json").read_bytes().startswith(b"PK")
    with pytest.raises(ResultFileError, match="o.json': not UTF-8"):
        load_result(OuterJson, tmp_path / "o.json")
    with pytest.raises(ResultFileError, match="holds a SliceOutcome, not a DiagramResults"):
        DiagramResults.load(DATA / "slice.json")


def test_hopf_record_names_the_criticality() -> None:
    """The Hopf records of the CLI (hopf/branch --json) name l1's verdict ``criticality``;
    ``kind``, its old name, is kept for one release with the same value."""
    from analyses.bifurcation import hopf_record

    d = BifurcationDiagram.load(DATA / "diagram.npz")
    assert d.hopf.hopf
    for h in d.hopf.hopf:
        rec = hopf_record(h)
        want = "supercritical" if h.lyapunov < 0 else "subcritical"
        assert rec["criticality"] == rec["kind"] == h.criticality == h.kind == want
        assert h.summary()["criticality"] == want


def test_damper_records_read_their_old_kind_names() -> None:
    """A damper probe's ``kind`` is its ``target`` now, a damper check's ``kinds`` its
    ``categories`` (no file of the old code holds them: the records as the old code wrote
    them)."""
    from analyses.operations.damper import DamperCheck, Probe
    from continuation.io import from_jsonable, to_jsonable

    pb = Probe(target="orbit", path_index=0, s=1.0, V=2.0, Fz=3e5, dominant_dof="psi",
               c_start=10.0, c_hit=math.nan, hit_type="", persistent=True, message="m")
    old = {("kind" if k == "target" else k): v for k, v in to_jsonable(pb).items()}
    again = from_jsonable(Probe, old)
    same(again, pb)
    assert again.kind == again.target == "orbit"
    ck = DamperCheck(damping=5.0, path_index=0, shimmy_free=False,
                     categories=("stable_shimmy",), types=("psi",))
    old = {("kinds" if k == "categories" else k): v for k, v in to_jsonable(ck).items()}
    again = from_jsonable(DamperCheck, old)
    same(again, ck)
    assert again.kinds == again.categories == ("stable_shimmy",)


def test_freeplay_ranges_read_their_old_kind_names() -> None:
    """A freeplay shimmy range's ends are ``lo_end``, ``hi_end`` now (``lo_kind``,
    ``hi_kind`` before): the old record loads to an equal range, the aliases read the new
    fields, and the JSON holds both names with one value."""
    from analyses.freeplay_study import ShimmyRange, _range_json
    from continuation.io import from_jsonable, to_jsonable

    r = ShimmyRange(2.5, 3.75, "window", "TR", 0.61, 1.32, False)
    old = {{"lo_end": "lo_kind", "hi_end": "hi_kind"}.get(k, k): v
           for k, v in to_jsonable(r).items()}
    assert "lo_end" not in old and old["hi_kind"] == "TR"
    again = from_jsonable(ShimmyRange, old)
    same(again, r)
    assert (again.lo_kind, again.hi_kind) == (again.lo_end, again.hi_end) == ("window", "TR")
    doc = _range_json(r)
    assert (doc["lo_end"], doc["hi_end"]) == (doc["lo_kind"], doc["hi_kind"]) == ("window",
                                                                                  "TR")


def test_freeplay_curve_ends_say_how_they_end() -> None:
    """``freeplay --json``'s curve ends: ``end`` (``kind``, its old name, beside it), each
    parameter under its name and V, Fz also as the gear JSON's ``v``, ``fz``."""
    from analyses.freeplay_curves import FreeplayCurves, SpecialCurve

    two = np.array([1.5, 2.5])
    c = SpecialCurve(type="LPC", start=2.0, a=two, b=np.array([3e5, 4e5]), period=two,
                     amplitude=two, theta=np.full(2, math.nan), ends=("window", "cusp"),
                     messages=("left", "met"))
    fc = FreeplayCurves(params=("V", "Fz"), window=(1.0, 3.0, 2e5, 5e5), b_start=3.5e5,
                        ntst=10, fixed={}, curves=(c,))
    ends = fc.summary()["curves"][0]["ends"]
    assert ends[1] == {"end": "cusp", "kind": "cusp", "V": 2.5, "Fz": 4e5, "v": 2.5,
                       "fz": 4e5, "message": "met"}
    fd = dataclasses.replace(fc, params=("V", "freeplay_psi"))
    assert fd.summary()["curves"][0]["ends"][0] == {
        "end": "window", "kind": "window", "V": 1.5, "freeplay_psi": 3e5, "v": 1.5,
        "message": "left"}


def test_saved_save_json_writes_the_summary(tmp_path: Path) -> None:
    """``Saved.save_json`` writes ``summary()`` atomically (the four study classes' one
    writer); a class without a summary says so instead of writing a file."""
    from continuation.io import Saved

    @dataclass(frozen=True)
    class WithSummary(Saved):
        x: float

        def summary(self) -> dict:
            return {"x": self.x, "twice": 2.0 * self.x}

    @dataclass(frozen=True)
    class WithoutSummary(Saved):
        x: float

    WithSummary(1.5).save_json(tmp_path / "s.json")
    assert json.loads((tmp_path / "s.json").read_text()) == {"x": 1.5, "twice": 3.0}
    with pytest.raises(TypeError, match="WithoutSummary has no summary"):
        WithoutSummary(1.0).save_json(tmp_path / "t.json")
    assert not (tmp_path / "t.json").exists()
