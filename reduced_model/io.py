"""Atomic file writing and (de)serialisation of result dataclasses.

Result objects are written as ``.npz`` archives: every numpy array field is stored as an
array, everything else (numbers, strings, nested dataclasses, lists) as one JSON document
under the key ``__meta__``. Files are written to a temporary file in the same directory and
then renamed over the target, so a crash never leaves a half-written file and an existing file
is only replaced by a complete one.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

__all__ = ["atomic_write_bytes", "atomic_write_text", "save_dataclass", "load_dataclass",
           "to_jsonable"]

T = TypeVar("T")


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def to_jsonable(obj: Any) -> Any:
    """Convert dataclasses, numpy scalars/arrays, tuples and complex numbers to JSON types."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if np.iscomplexobj(obj):
            return {"__complex_array__": True, "re": obj.real.tolist(), "im": obj.imag.tolist()}
        return obj.tolist()
    if isinstance(obj, (complex, np.complexfloating)):
        return {"re": float(obj.real), "im": float(obj.imag)}
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def save_dataclass(obj: Any, path: str | Path) -> None:
    """Save a (possibly nested) dataclass of arrays and scalars to an ``.npz`` file atomically.

    Top-level numpy-array fields become arrays of the archive; all other fields are stored as
    JSON. Use :func:`load_dataclass` with the same class to read it back.
    """
    arrays: dict[str, np.ndarray] = {}
    meta: dict[str, Any] = {"__class__": type(obj).__qualname__}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, np.ndarray):
            arrays[f.name] = v
        else:
            meta[f.name] = to_jsonable(v)
    buf = io.BytesIO()
    np.savez_compressed(buf, __meta__=np.array(json.dumps(meta)), **arrays)
    atomic_write_bytes(path, buf.getvalue())


def load_dataclass(cls: type[T], path: str | Path) -> T:
    """Load an object written by :func:`save_dataclass`.

    ``cls`` may define a classmethod ``_from_saved(fields: dict)`` to rebuild nested
    dataclasses from their JSON form; otherwise the fields are passed to ``cls`` as they are.
    """
    with np.load(Path(path), allow_pickle=False) as data:
        meta = json.loads(str(data["__meta__"]))
        values: dict[str, Any] = {k: data[k] for k in data.files if k != "__meta__"}
    stored = meta.pop("__class__", None)
    if stored is not None and stored != cls.__qualname__:
        raise ValueError(f"{path} holds a {stored}, not a {cls.__qualname__}")
    values.update(meta)
    if hasattr(cls, "_from_saved"):
        return cls._from_saved(values)  # type: ignore[attr-defined]
    return cls(**values)
