"""Property-based checks (hypothesis) of everything a user hands in: parameter values,
operating points, CSV paths and saved result files. Each gives a result or a ParameterError
(in Python) / a one-line error with exit status 2 (on the command line) - never another
exception, never a traceback."""

from __future__ import annotations

import dataclasses
import io
import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from _cli import run as _run
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from analyses.operations.paths import OperatingPath, load_path_csv
from gear.parameters import OPERATING_ENVELOPE
from reduced_model import Parameters, linear_analysis, simulate
from reduced_model.errors import ParameterError
from reduced_model.io import ResultFileError
from gear.timeseries import SimulationResult

# no example database: nothing is written into the working tree
FAST = settings(max_examples=60, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])

#: The numeric fields of Parameters (string-valued model-form fields are not numbers).
NUMERIC_FIELDS = [f.name for f in dataclasses.fields(Parameters)
                  if isinstance(getattr(Parameters(), f.name), float)]

#: Anything a caller might pass for a number.
ANY_VALUE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e4, max_value=1e4),
    st.integers(min_value=-10**20, max_value=10**20),
    st.booleans(),
    st.text(max_size=6),
    st.none(),
    st.floats(min_value=-1e3, max_value=1e3).map(np.float32),
    st.integers(min_value=-10**6, max_value=10**6).map(np.int64),
    st.lists(st.floats(), max_size=2),
)


@FAST
@given(st.dictionaries(st.sampled_from(NUMERIC_FIELDS), ANY_VALUE, max_size=4))
def test_parameters_are_valid_or_refused(changes: dict) -> None:
    try:
        p = Parameters(**changes)
    except ParameterError as exc:
        assert str(exc).startswith("Parameters.") or "L_beta" in str(exc)
        return
    for name in NUMERIC_FIELDS:
        v = getattr(p, name)
        assert type(v) is float and math.isfinite(v)
    assert Parameters.from_dict(p.to_dict()) == p


OPERATING_VALUE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=0.0, max_value=400.0),
    st.floats(min_value=0.0, max_value=1e7),
    st.sampled_from([0.0, 0.05, 1e-20, 1e-300, 400.0, 400.0001, 1e7, 1.00001e7, 1e300, -1.0]),
    st.integers(min_value=-10, max_value=10**8),
    st.booleans(), st.text(max_size=4),
    st.integers(min_value=1, max_value=400).map(np.int64),
)


@FAST
@given(OPERATING_VALUE, OPERATING_VALUE)
@example(1.0, 2215430)        # Newton from the undeflected gear failed: now a load homotopy
def test_operating_points_give_a_result_or_a_parameter_error(V, Fz) -> None:
    try:
        la = linear_analysis(Parameters(), V, Fz)
    except ParameterError:
        return
    assert OPERATING_ENVELOPE.contains(float(V), float(Fz))
    ev = np.array([complex(e["re"], e["im"]) for e in la.to_dict()["eigenvalues"]])
    assert ev.size == 7 and np.all(np.isfinite(ev))


NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(min_value=-500, max_value=500).map(lambda x: f"{x:g}"),
    st.sampled_from(["-2e5", "1e-300", "1e400", "-inf", "nan", "abc", "", "0x10", "1_0",
                     "--v", "-", "4e5", "40"]),
    st.text(alphabet="0123456789.-+eE", min_size=1, max_size=7),
)


@settings(max_examples=40, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(NUMBER_TEXT, NUMBER_TEXT, NUMBER_TEXT)
def test_cli_operating_point_is_a_result_or_one_line(capsys, mu: str, v: str, fz: str) -> None:
    code, out, err = _run(capsys, "linear", "--mu", mu, "--v", v, "--fz", fz, "--json")
    assert "Traceback" not in err
    if code == 0:
        assert len(json.loads(out)["eigenvalues"]) == 7
    else:
        assert code == 2 and out == ""
        assert len([ln for ln in err.splitlines() if ln.strip()]) == 1


CELL = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(min_value=0.05, max_value=400).map(lambda x: f"{x:.6g}"),
    st.floats(min_value=0, max_value=1e7).map(lambda x: f"{x:.6g}"),
    st.sampled_from(["", "abc", "-1", "1e9", '"3"', "2e5", "V", "Fz"]),
)
HEADER = st.sampled_from(["", "V_mps,Fz_N", "V [km/h],Fz [kN]", "speed (kt), load (N)",
                          "Fz_N,V_mps", "V,Fz", "t,V_mps,Fz_N", "V [mph],Fz", "a,b",
                          "V_mps,V_mps", "# comment"])


@st.composite
def csv_text(draw) -> bytes:
    sep = draw(st.sampled_from([",", ";", "\t", " ", ", "]))
    rows = draw(st.lists(st.lists(CELL, min_size=1, max_size=3), max_size=8))
    lines = [draw(HEADER).replace(",", sep)] + [sep.join(r) for r in rows]
    text = "\n".join(lines).encode("utf-8")
    if draw(st.booleans()):
        text += draw(st.binary(max_size=12))       # trailing garbage, maybe not UTF-8
    return text


@FAST
@given(csv_text())
def test_csv_paths_load_or_are_refused(tmp_path_factory, data: bytes) -> None:
    f = tmp_path_factory.mktemp("csv") / "path.csv"
    f.write_bytes(data)
    try:
        p = load_path_csv(f)
    except ParameterError as exc:
        assert "path.csv" in str(exc) and "\n" not in str(exc)
        return
    assert isinstance(p, OperatingPath) and p.V.size >= 2
    assert np.all(np.isfinite(p.V)) and np.all(p.V >= OPERATING_ENVELOPE.v_min)
    assert np.all(p.V <= OPERATING_ENVELOPE.v_max) and np.all(p.Fz <= OPERATING_ENVELOPE.fz_max)


# ------------------------------------------------------------------------- saved files
@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> tuple[SimulationResult, bytes, Path]:
    d = tmp_path_factory.mktemp("saved")
    r = simulate(Parameters(mu=24.0), 30.0, 5e5, 1.0, sample_rate=200.0)
    r.save(str(d / "run.npz"))
    return r, (d / "run.npz").read_bytes(), d


def _members(raw: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(raw)) as z:
        return {k: z[k] for k in z.files}


def _rewrite(members: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **members)
    return buf.getvalue()


@st.composite
def corruption(draw, raw: bytes) -> bytes:
    kind = draw(st.sampled_from(["truncate", "flip", "array", "meta", "drop"]))
    if kind == "truncate":
        return raw[:draw(st.integers(0, len(raw) - 1))]
    if kind == "flip":
        data = bytearray(raw)
        for _ in range(draw(st.integers(1, 4))):
            i = draw(st.integers(0, len(data) - 1))
            data[i] ^= draw(st.integers(1, 255))
        return bytes(data)
    members = _members(raw)
    meta = json.loads(str(members["__meta__"]))
    if kind == "array":
        key = draw(st.sampled_from(["t", "x"]))
        a = members[key].astype(float)
        change = draw(st.sampled_from(["nan", "inf", "shape", "scale", "dtype"]))
        if change in ("nan", "inf"):
            a.reshape(-1)[draw(st.integers(0, a.size - 1))] = np.nan if change == "nan" else np.inf
        elif change == "shape":
            a = a[:-draw(st.integers(1, 5))]
        elif change == "scale":
            a = a * 1.5
        else:
            a = a.astype(np.float32)
        members[key] = a
        if draw(st.booleans()):                     # also drop the manifest (an older file)
            meta.pop("__arrays__", None)
            meta.pop("__format__", None)
    elif kind == "meta":
        field = draw(st.sampled_from(["V", "Fz", "stats", "impulses", "params", "__class__",
                                      "__format__", "model"]))
        meta[field] = draw(st.one_of(st.none(), st.text(max_size=4), st.integers(-5, 99),
                                     st.floats(allow_nan=True), st.lists(st.integers(),
                                                                         max_size=2)))
    else:
        meta.pop(draw(st.sampled_from(["V", "t", "x", "params", "stats", "__arrays__"])))
    members["__meta__"] = np.array(json.dumps(meta))
    return _rewrite(members)


@settings(max_examples=80, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_corrupted_saved_files_load_or_are_refused(saved, data) -> None:
    ref, raw, d = saved
    bad = data.draw(corruption(raw))
    f = d / "bad.npz"
    f.write_bytes(bad)
    try:
        back = SimulationResult.load(str(f))
    except ResultFileError as exc:
        assert isinstance(exc, ParameterError)
        assert "bad.npz" in str(exc) and "\n" not in str(exc)
        return
    # it loaded: then it holds a consistent run (maybe with edited scalars), with finite
    # samples of the right shape
    assert back.x.shape == (back.t.size, 7) and np.all(np.isfinite(back.x))
    assert isinstance(back.params, Parameters)


def test_saved_file_round_trip_is_exact(saved) -> None:
    ref, raw, d = saved
    back = SimulationResult.load(str(d / "run.npz"))
    assert np.array_equal(back.x, ref.x) and back.params == ref.params
    with zipfile.ZipFile(io.BytesIO(raw)) as z:
        assert sorted(z.namelist()) == ["__meta__.npy", "t.npy", "x.npy"]
