"""Atomic file writing and (de)serialisation of result dataclasses.

Result objects are written as ``.npz`` archives: every numpy array field is stored as an
array, everything else (numbers, strings, nested dataclasses, lists) as one JSON document
under the key ``__meta__``. Files are written to a temporary file in the same directory and
then renamed over the target, so a crash never leaves a half-written file and an existing file
is only replaced by a complete one.

Every saved result carries its kind (the class name, ``__class__``) and the format version
(``__format__``, :data:`FORMAT_VERSION`); an ``.npz`` file also carries a manifest of its arrays
(shape, dtype, whether all values were finite, CRC-32 of the bytes), and a content hash
(``__sha256__``: SHA-256 of the rest of the JSON document in canonical form - sorted keys, no
spaces - which holds the arrays' CRCs, so it covers every value of the file). Loading checks all
of them and raises :class:`ResultFileError` - one line naming the file and the fault - for a
missing, truncated, foreign, corrupted, edited or newer file, so a caller can recompute instead
of failing later. Files written before the hash existed (no ``__sha256__``) still load, with
the other checks.
A class may also define ``check_loaded(self)`` (raising ``ValueError``) for checks of its own
(shapes that must agree, values that must be finite); it runs after every load.

**The one serializer.** A result class derives from :class:`Saved` and gets ``obj.save(path)``
and ``Class.load(path)``, which call :func:`save_result` and :func:`load_result`; the class
states what differs, as class attributes (not fields):

* ``_saved_as``: the layout, ``"npz"`` (default: arrays in the archive) or ``"json"``;
* ``_saved_version``: the version of the class's own fields (default 1), written as
  ``__version__`` beside ``__class__``; a file of a newer version of the class is refused, an
  older one is passed through the class's ``_upgrade(version, data)`` (a classmethod returning
  the fields as they are now), if it has one;
* ``_renamed_fields``: ``{old name: new name}`` of renamed fields, so that a file written
  before the rename loads (applied to nested dataclasses too, at any depth).

Files written before ``__version__`` existed are version 1 of their class.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import io
import json
import os
import tempfile
import types
import typing
import zipfile
import zlib
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np

from .errors import ParameterError

__all__ = ["atomic_write_bytes", "atomic_write_text", "written_files", "save_dataclass",
           "load_dataclass", "to_jsonable", "from_jsonable", "save_json", "load_json", "TRANSIENT",
           "stored_fields", "FORMAT_VERSION", "ResultFileError", "set_program_name",
           "content_hash", "HASH_KEY", "Saved", "save_result", "load_result",
           "read_json_object", "stored_class_name", "class_version"]

T = TypeVar("T")

#: Version of the saved-file layout. 1: kind, version and array manifest in ``__meta__``
#: (files without ``__format__`` are version 0 and load without the manifest checks).
FORMAT_VERSION = 1

#: The program named in messages about foreign or newer files; an application built on the
#: engine sets its own name (:func:`set_program_name`).
_PROGRAM = {"name": "this program"}


def set_program_name(name: str) -> None:
    """Name the application in messages about files it did not write ("not a result saved by
    NAME", "update NAME")."""
    _PROGRAM["name"] = str(name)


class ResultFileError(ParameterError):
    """A saved result cannot be used: missing, unreadable, truncated, foreign, corrupted or
    written by a newer version. The message names the file and the fault.

    Attributes
    ----------
    path : str
        The file.
    fault : str
        What is wrong with it.
    """

    def __init__(self, path: str | Path, fault: str, what: str = "result file"):
        super().__init__(f"{what} {str(path)!r}: {fault}")
        self.path = str(path)
        self.fault = fault

#: Field metadata marking a field that is not saved (e.g. the problem a branch was computed
#: for, which is code, not data): ``field(default=None, metadata=TRANSIENT)``.
TRANSIENT = {"transient": True}


def stored_fields(obj_or_cls: Any) -> list[dataclasses.Field]:
    """The fields of a dataclass that are saved (all but the transient ones)."""
    return [f for f in dataclasses.fields(obj_or_cls) if not f.metadata.get("transient")]


#: every path :func:`atomic_write_bytes` completed in this process, in order
_WRITTEN: list[str] = []


def written_files(since: int = 0) -> list[str]:
    """The paths this process has written with :func:`atomic_write_bytes` (each complete),
    from the ``since``-th on (``len(written_files())`` before a run marks its start)."""
    return _WRITTEN[since:]


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file + rename; recorded in
    :func:`written_files`)."""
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
        _WRITTEN.append(str(path))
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
    data = _with_new_names(cls, data)
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in stored_fields(cls):
        if not f.init or f.name not in data:
            continue
        kwargs[f.name] = _from_value(hints.get(f.name, Any), data[f.name])
    return cls(**kwargs)


def _with_new_names(cls: type, data: dict[str, Any]) -> dict[str, Any]:
    """``data`` with the old names of renamed fields (``cls._renamed_fields``) replaced by the
    new ones (a file that holds both keeps the new one)."""
    renamed = getattr(cls, "_renamed_fields", None)
    if not renamed or not isinstance(data, dict):
        return data
    out = dict(data)
    for old, new in renamed.items():
        if old in out:
            value = out.pop(old)
            out.setdefault(new, value)
    return out


#: Key of the content hash in a saved document.
HASH_KEY = "__sha256__"


def content_hash(doc: dict[str, Any]) -> str:
    """SHA-256 (hex) of a JSON document in canonical form (sorted keys, no spaces), without its
    own :data:`HASH_KEY`."""
    body = {k: v for k, v in doc.items() if k != HASH_KEY}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _with_hash(doc: dict[str, Any]) -> dict[str, Any]:
    return {**doc, HASH_KEY: content_hash(doc)}


def _check_hash(path: str | Path, doc: dict[str, Any]) -> None:
    """Check (and remove) the content hash of a loaded document; none: an older file."""
    stored = doc.pop(HASH_KEY, None)
    if stored is None:
        return
    if not isinstance(stored, str) or stored != content_hash(doc):
        raise ResultFileError(path, "content hash mismatch: its metadata or arrays were "
                                    "changed after it was saved")


def save_json(obj: Any, path: str | Path) -> None:
    """Write a dataclass (or JSON-able object) as indented JSON, atomically.

    A dataclass is written with its kind (``__class__``) and the format version
    (``__format__``) as the first keys and its content hash (``__sha256__``) as the last, which
    :func:`load_json` checks.
    """
    data = to_jsonable(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        data = _with_hash({**_tags(type(obj)), **data})
    atomic_write_text(path, json.dumps(data, indent=2))


def _tags(cls: type) -> dict[str, Any]:
    """The first keys of a saved document: kind, format version, the class's version."""
    return {"__class__": cls.__qualname__, "__format__": FORMAT_VERSION,
            "__version__": class_version(cls)}


def class_version(cls: type) -> int:
    """The version of a class's saved fields (``cls._saved_version``, default 1)."""
    return int(getattr(cls, "_saved_version", 1))


def load_json(cls: type[T], path: str | Path) -> T:
    """Read a dataclass written by :func:`save_json`.

    Raises
    ------
    ResultFileError
        If the file is missing, not UTF-8 JSON, holds another kind of object or a newer
        format, its content hash does not match (edited after it was saved), or its values do
        not make a ``cls``.
    """
    data = read_json_object(path, what="result file", holds=f"a saved {cls.__qualname__}")
    _check_kind(path, dict(data), cls)
    _check_hash(path, data)
    version = _check_kind(path, data, cls)
    return _rebuild(path, cls, lambda: from_jsonable(cls, _upgraded(cls, version, data)))


def read_json_object(path: str | Path, *, what: str = "result file",
                     holds: str = "a JSON object") -> dict[str, Any]:
    """The JSON object a file holds, or :class:`ResultFileError` (``what`` 'path': fault) for a
    missing, unreadable, non-UTF-8, invalid or non-object file (``holds`` names what it should
    hold, for that message)."""
    raw = _read_file(path, what)
    try:
        data = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ResultFileError(path, f"not UTF-8 text (byte {exc.start})", what) from None
    except json.JSONDecodeError as exc:
        raise ResultFileError(path, f"not valid JSON (line {exc.lineno}, column {exc.colno}: "
                                    f"{exc.msg}); the file may be truncated", what) from None
    if not isinstance(data, dict):
        raise ResultFileError(path, f"holds a JSON {type(data).__name__}, not {holds}", what)
    return data


def _upgraded(cls: type, version: int, data: dict[str, Any]) -> dict[str, Any]:
    """The fields of an older version of ``cls`` as they are now (``cls._upgrade``)."""
    upgrade = getattr(cls, "_upgrade", None)
    if version < class_version(cls) and callable(upgrade):
        return upgrade(version, data)
    return data


def _read_file(path: str | Path, what: str = "result file") -> bytes:
    """The bytes of a file, or :class:`ResultFileError` saying why not."""
    p = Path(path)
    try:
        return p.read_bytes()
    except FileNotFoundError:
        raise ResultFileError(path, "no such file", what) from None
    except IsADirectoryError:
        raise ResultFileError(path, "is a directory, not a file", what) from None
    except PermissionError:
        raise ResultFileError(path, "permission denied", what) from None
    except OSError as exc:
        raise ResultFileError(path, f"cannot be read ({exc.strerror or exc})", what) from None


def _check_kind(path: str | Path, meta: dict, cls: type) -> int:
    """Check the stored kind, format version and class version against ``cls`` and this
    program; the class version of the file (1 if it names none)."""
    stored = meta.pop("__class__", None)
    if stored is not None and stored != cls.__qualname__:
        raise ResultFileError(path, f"holds a {stored}, not a {cls.__qualname__}")
    version = meta.pop("__format__", 0)
    if isinstance(version, bool) or not isinstance(version, int) or version < 0:
        raise ResultFileError(path, f"format version {version!r} is not a version number")
    if version > FORMAT_VERSION:
        raise ResultFileError(path, f"written in format version {version}, newer than this "
                                    f"program reads ({FORMAT_VERSION}); update {_PROGRAM['name']}")
    own = meta.pop("__version__", 1)
    if isinstance(own, bool) or not isinstance(own, int) or own < 1:
        raise ResultFileError(path, f"version {own!r} of {cls.__qualname__} is not a version "
                                    "number")
    if own > class_version(cls):
        raise ResultFileError(path, f"holds version {own} of {cls.__qualname__}, newer than "
                                    f"this program reads ({class_version(cls)}); update "
                                    f"{_PROGRAM['name']}")
    return own


def _rebuild(path: str | Path, cls: type[T], build: Any) -> T:
    """Run ``build()`` and the class's own ``check_loaded``; any fault becomes a
    :class:`ResultFileError` naming the file."""
    try:
        obj = build()
        check = getattr(obj, "check_loaded", None)
        if callable(check):
            check()
    except ResultFileError:
        raise
    except (TypeError, ValueError, KeyError, IndexError, AttributeError) as exc:
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ResultFileError(path, f"does not make a valid {cls.__qualname__}: {detail}"
                              ) from None
    return obj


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


def _crc32(a: np.ndarray) -> int:
    """CRC-32 of the values of an array (in C order)."""
    return zlib.crc32(np.ascontiguousarray(a).reshape(-1).view(np.uint8)) if a.size else 0


def _manifest_entry(a: np.ndarray) -> dict[str, Any]:
    finite = bool(np.all(np.isfinite(a))) if a.dtype.kind in "fc" else True
    return {"shape": list(a.shape), "dtype": a.dtype.str, "finite": finite,
            "crc32": _crc32(a)}


def save_dataclass(obj: Any, path: str | Path) -> None:
    """Save a (possibly nested) dataclass of arrays and scalars to an ``.npz`` file atomically.

    Numeric arrays anywhere in the object (also inside nested dataclasses, lists and dicts)
    become arrays of the archive; everything else is stored as one JSON document, with the
    kind (``__class__``), the format version (``__format__``), the array manifest
    (``__arrays__``) and the content hash (``__sha256__``). Use :func:`load_dataclass` with the
    same class to read it back.
    """
    arrays: dict[str, np.ndarray] = {}
    meta: dict[str, Any] = _tags(type(obj))
    for f in stored_fields(obj):
        meta[f.name] = _split_arrays(getattr(obj, f.name), arrays, f.name)
    meta["__arrays__"] = {k: _manifest_entry(a) for k, a in arrays.items()}
    meta = _with_hash(meta)
    atomic_write_bytes(path, _npz_bytes({"__meta__": np.array(json.dumps(meta)), **arrays}))


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """An ``.npz`` archive (what ``numpy.load`` reads): members up to 1 MB deflated, larger ones
    stored (sampled states do not compress - their low-order bits are noise - and deflating
    them made saving a long simulation take long)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", allowZip64=True) as zf:
        for key, a in arrays.items():
            a = np.asanyarray(a)
            small = a.nbytes <= 1 << 20
            info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED if small else zipfile.ZIP_STORED
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, a, allow_pickle=False)
    return buf.getvalue()


def _read_npz(path: str | Path, cls: type) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The metadata and arrays of an ``.npz`` result file of a ``cls``: its kind and version
    checked first (a newer or foreign file is named as such), then its content hash, then the
    arrays against the manifest."""
    raw = _read_file(path)
    if not raw.startswith(b"PK"):
        raise ResultFileError(path, "not an .npz archive (a saved result starts as a zip "
                                    "file); the file is foreign or damaged")
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as data:
            files = list(data.files)
            if "__meta__" not in files:
                raise ResultFileError(path, "an .npz archive without the __meta__ record: "
                                            f"not a result saved by {_PROGRAM['name']}")
            text = str(data["__meta__"])
            arrays = {k: data[k] for k in files if k != "__meta__"}
    except ResultFileError:
        raise
    except MemoryError:
        raise ResultFileError(path, "corrupted archive (an array claims more memory than "
                                    "there is)") from None
    except Exception as exc:  # noqa: BLE001 - whatever a damaged archive raises is its fault
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if "allow_pickle" in detail:
            detail = "it holds pickled objects, which are never loaded"
        if not isinstance(exc, (zipfile.BadZipFile, zlib.error, EOFError, ValueError, OSError,
                                KeyError)):
            detail = f"{type(exc).__name__}: {detail}"
        raise ResultFileError(path, f"truncated or corrupted archive ({detail})") from None
    try:
        meta = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ResultFileError(path, f"corrupted __meta__ record ({exc.msg})") from None
    if not isinstance(meta, dict):
        raise ResultFileError(path, "corrupted __meta__ record (not a JSON object)")
    _check_kind(path, dict(meta), cls)
    _check_hash(path, meta)
    manifest = meta.pop("__arrays__", None)
    if manifest is not None:
        _check_manifest(path, manifest, arrays)
    return meta, arrays


def _check_manifest(path: str | Path, manifest: Any, arrays: dict[str, np.ndarray]) -> None:
    if not isinstance(manifest, dict):
        raise ResultFileError(path, "corrupted array manifest")
    for k in arrays:
        if k not in manifest:
            raise ResultFileError(path, f"array {k!r} is not in the manifest (the archive "
                                        "was changed after it was saved)")
    for k, entry in manifest.items():
        if k not in arrays:
            raise ResultFileError(path, f"array {k!r} is missing")
        if not isinstance(entry, dict):
            raise ResultFileError(path, f"corrupted manifest entry of array {k!r}")
        a = arrays[k]
        if list(a.shape) != entry.get("shape"):
            raise ResultFileError(path, f"array {k!r} has shape {tuple(a.shape)}, saved as "
                                        f"{tuple(entry.get('shape') or ())}")
        if a.dtype.str != entry.get("dtype"):
            raise ResultFileError(path, f"array {k!r} has dtype {a.dtype.str}, saved as "
                                        f"{entry.get('dtype')}")
        if entry.get("finite") and a.dtype.kind in "fc" and not np.all(np.isfinite(a)):
            raise ResultFileError(path, f"array {k!r} holds NaN or inf values (all were "
                                        "finite when it was saved)")
        if _crc32(a) != entry.get("crc32"):
            raise ResultFileError(path, f"array {k!r} is corrupted (checksum mismatch)")


def load_dataclass(cls: type[T], path: str | Path) -> T:
    """Load an object written by :func:`save_dataclass` (nested dataclasses are rebuilt from
    the type hints of ``cls``).

    Raises
    ------
    ResultFileError
        If the file is missing, not an archive written by :func:`save_dataclass` (truncated,
        foreign, pickled), holds another kind of object or a newer format, its content hash
        does not match (metadata edited after it was saved), an array differs from the
        manifest (shape, dtype, NaN/inf, checksum), or the values do not make a
        ``cls`` (including the class's own ``check_loaded``).
    """
    meta, arrays = _read_npz(path, cls)
    version = _check_kind(path, meta, cls)

    def build() -> T:
        data = _upgraded(cls, version, _with_new_names(cls, meta))
        hints = typing.get_type_hints(cls)
        values: dict[str, Any] = {}
        for f in stored_fields(cls):
            if f.init and f.name in data:
                try:
                    joined = _join_arrays(data[f.name], arrays)
                except KeyError as exc:
                    raise ResultFileError(path, f"field {f.name!r} refers to a missing array "
                                                f"{exc}") from None
                values[f.name] = _from_value(hints.get(f.name, Any), joined)
        return cls(**values)

    return _rebuild(path, cls, build)


def stored_class_name(path: str | Path) -> str | None:
    """The kind (``__class__``) an ``.npz`` or JSON result file names, or ``None`` if it cannot
    be read or names none (:func:`load_result` then says what is wrong with it)."""
    try:
        raw = Path(path).read_bytes()
        if raw.startswith(b"PK"):
            with zipfile.ZipFile(io.BytesIO(raw)) as zf:
                member = zf.read("__meta__.npy")
            meta = json.loads(str(np.load(io.BytesIO(member), allow_pickle=False)))
        else:
            meta = json.loads(raw.decode("utf-8"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, zlib.error, EOFError):
        return None
    stored = meta.get("__class__") if isinstance(meta, dict) else None
    return stored if isinstance(stored, str) else None


def save_result(obj: Any, path: str | Path) -> None:
    """Save a result dataclass atomically in its class's layout (``_saved_as``: ``"npz"``,
    the default, or ``"json"``), with its kind, versions and content hash."""
    if not (dataclasses.is_dataclass(obj) and not isinstance(obj, type)):
        raise TypeError(f"save_result saves dataclass instances, not {type(obj).__name__}")
    layout = getattr(type(obj), "_saved_as", "npz")
    if layout == "json":
        save_json(obj, path)
    elif layout == "npz":
        save_dataclass(obj, path)
    else:
        raise ValueError(f"{type(obj).__qualname__}._saved_as = {layout!r}: 'npz' or 'json'")


def load_result(cls: type[T], path: str | Path) -> T:
    """Load a ``cls`` saved by :func:`save_result` (or by the older ``save_dataclass`` /
    ``save_json``): old field names and older versions of the class are read as they are now.

    Raises
    ------
    ResultFileError
        As :func:`load_dataclass` and :func:`load_json`.
    """
    layout = getattr(cls, "_saved_as", "npz")
    if layout == "json":
        return load_json(cls, path)
    if layout == "npz":
        return load_dataclass(cls, path)
    raise ValueError(f"{cls.__qualname__}._saved_as = {layout!r}: 'npz' or 'json'")


class Saved:
    """Base of a result dataclass: ``obj.save(path)`` and ``Class.load(path)`` through
    :func:`save_result` and :func:`load_result`.

    Class attributes (not fields) a subclass may set: ``_saved_as`` (``"npz"`` or
    ``"json"``), ``_saved_version`` (int, default 1), ``_renamed_fields`` (old name -> new
    name) and the classmethod ``_upgrade(version, data) -> data``; see the module docstring.
    """

    _saved_as: ClassVar[str] = "npz"
    _saved_version: ClassVar[int] = 1
    _renamed_fields: ClassVar[dict[str, str]] = {}

    def save(self, path: str | Path) -> None:
        """Write to a file atomically (``.npz`` or JSON: the class's layout); loading it with
        :meth:`load` gives an equal object. Transient fields (the problem) are not saved."""
        save_result(self, path)

    def save_json(self, path: str | Path) -> None:
        """Write the result's ``summary()`` (a JSON-ready report, for a class that defines
        one) as indented JSON, atomically; not a file :meth:`load` reads."""
        summary = getattr(self, "summary", None)
        if not callable(summary):
            raise TypeError(f"{type(self).__qualname__} has no summary() to write as JSON")
        save_json(summary(), path)

    @classmethod
    def load(cls: type[T], path: str | Path) -> T:
        """Read a file written by :meth:`save` (also one written before a field was renamed).

        Raises
        ------
        ResultFileError
            If the file is missing, damaged, foreign, edited or written by a newer version,
            naming the file and the fault.
        """
        return load_result(cls, path)
