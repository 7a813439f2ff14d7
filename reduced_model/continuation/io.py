"""Atomic file writing and (de)serialisation of result dataclasses.

Result objects are written as ``.npz`` archives: every numpy array field is stored as an
array, everything else (numbers, strings, nested dataclasses, lists) as one JSON document
under the key ``__meta__``. Files are written to a temporary file in the same directory and
then renamed over the target, so a crash never leaves a half-written file and an existing file
is only replaced by a complete one.
"""

from __future__ import annotations

import dataclasses
import enum
import io
import json
import os
import tempfile
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

__all__ = ["atomic_write_bytes", "atomic_write_text", "save_dataclass", "load_dataclass",
           "to_jsonable", "from_jsonable", "save_json", "load_json", "TRANSIENT",
           "stored_fields"]

T = TypeVar("T")

#: Field metadata marking a field that is not saved (e.g. the problem a branch was computed
#: for, which is code, not data): ``field(default=None, metadata=TRANSIENT)``.
TRANSIENT = {"transient": True}


def stored_fields(obj_or_cls: Any) -> list[dataclasses.Field]:
    """The fields of a dataclass that are saved (all but the transient ones)."""
    return [f for f in dataclasses.fields(obj_or_cls) if not f.metadata.get("transient")]


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)   # mkstemp creates 0600; give the file normal permissions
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
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in stored_fields(obj)}
    if isinstance(obj, enum.Enum):
        return obj.value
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


def _from_value(tp: Any, value: Any) -> Any:
    """Rebuild a value of (annotated) type ``tp`` from its JSON form."""
    if value is None:
        return None
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        non_none = [a for a in args if a is not type(None)]
        for a in non_none:
            try:
                return _from_value(a, value)
            except (TypeError, ValueError, KeyError):
                continue
        return value
    if isinstance(value, np.ndarray):
        return value
    if tp is np.ndarray:
        if isinstance(value, dict) and value.get("__complex_array__"):
            return np.asarray(value["re"]) + 1j * np.asarray(value["im"])
        return np.asarray(value, dtype=float)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return tp(value)
    if tp is complex:
        return complex(value["re"], value["im"]) if isinstance(value, dict) else complex(value)
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        if isinstance(value, dict) and value.get("__type__") not in (None, tp.__qualname__):
            tp = _subclass_named(tp, value["__type__"])
        return from_jsonable(tp, value)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_from_value(args[0], v) for v in value)
        if args:
            return tuple(_from_value(a, v) for a, v in zip(args, value))
        return tuple(value)
    if origin is list:
        return [_from_value(args[0], v) for v in value] if args else list(value)
    if origin is dict:
        return {k: _from_value(args[1], v) for k, v in value.items()} if args else dict(value)
    if tp is float:
        return float(value)
    if tp is int:
        return int(value)
    return value


def _subclass_named(tp: type, name: str) -> type:
    """The subclass of ``tp`` called ``name`` (for fields annotated with a base class)."""
    todo = list(tp.__subclasses__())
    while todo:
        c = todo.pop()
        if c.__qualname__ == name:
            return c
        todo.extend(c.__subclasses__())
    raise ValueError(f"a stored {name} is not a kind of {tp.__qualname__}")


def from_jsonable(cls: type[T], data: dict[str, Any]) -> T:
    """Rebuild dataclass ``cls`` from the output of :func:`to_jsonable`, using its type hints.

    Fields declared with ``init=False`` are skipped (they are derived in ``__post_init__``).
    """
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in stored_fields(cls):
        if not f.init or f.name not in data:
            continue
        kwargs[f.name] = _from_value(hints.get(f.name, Any), data[f.name])
    return cls(**kwargs)


def save_json(obj: Any, path: str | Path) -> None:
    """Write a dataclass (or JSON-able object) as indented JSON, atomically."""
    atomic_write_text(path, json.dumps(to_jsonable(obj), indent=2))


def load_json(cls: type[T], path: str | Path) -> T:
    """Read a dataclass written by :func:`save_json`."""
    return from_jsonable(cls, json.loads(Path(path).read_text()))


def _split_arrays(obj: Any, arrays: dict[str, np.ndarray], path: str) -> Any:
    """Like :func:`to_jsonable`, but numeric arrays go to ``arrays`` (by path) and are replaced
    by ``{"__npz__": key}``."""
    if isinstance(obj, np.ndarray) and obj.dtype.kind in "biufc":
        arrays[path] = obj
        return {"__npz__": path}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {f.name: _split_arrays(getattr(obj, f.name), arrays, f"{path}.{f.name}")
               for f in stored_fields(obj)}
        out["__type__"] = type(obj).__qualname__   # subclasses are rebuilt as themselves
        return out
    if isinstance(obj, (list, tuple)):
        return [_split_arrays(v, arrays, f"{path}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, dict):
        return {str(k): _split_arrays(v, arrays, f"{path}{{{k}}}") for k, v in obj.items()}
    return to_jsonable(obj)


def _join_arrays(obj: Any, arrays: dict[str, np.ndarray]) -> Any:
    if isinstance(obj, dict):
        if set(obj) == {"__npz__"}:
            return arrays[obj["__npz__"]]
        return {k: _join_arrays(v, arrays) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_join_arrays(v, arrays) for v in obj]
    return obj


def save_dataclass(obj: Any, path: str | Path) -> None:
    """Save a (possibly nested) dataclass of arrays and scalars to an ``.npz`` file atomically.

    Numeric arrays anywhere in the object (also inside nested dataclasses, lists and dicts)
    become arrays of the archive; everything else is stored as one JSON document. Use
    :func:`load_dataclass` with the same class to read it back.
    """
    arrays: dict[str, np.ndarray] = {}
    meta: dict[str, Any] = {"__class__": type(obj).__qualname__}
    for f in stored_fields(obj):
        meta[f.name] = _split_arrays(getattr(obj, f.name), arrays, f.name)
    buf = io.BytesIO()
    np.savez_compressed(buf, __meta__=np.array(json.dumps(meta)), **arrays)
    atomic_write_bytes(path, buf.getvalue())


def load_dataclass(cls: type[T], path: str | Path) -> T:
    """Load an object written by :func:`save_dataclass` (nested dataclasses are rebuilt from
    the type hints of ``cls``)."""
    with np.load(Path(path), allow_pickle=False) as data:
        meta = json.loads(str(data["__meta__"]))
        arrays: dict[str, Any] = {k: data[k] for k in data.files if k != "__meta__"}
    stored = meta.pop("__class__", None)
    if stored is not None and stored != cls.__qualname__:
        raise ValueError(f"{path} holds a {stored}, not a {cls.__qualname__}")
    hints = typing.get_type_hints(cls)
    values: dict[str, Any] = {}
    for f in stored_fields(cls):
        if f.init and f.name in meta:
            values[f.name] = _from_value(hints.get(f.name, Any), _join_arrays(meta[f.name],
                                                                            arrays))
    return cls(**values)
