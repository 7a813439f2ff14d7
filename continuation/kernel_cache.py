"""numba's on-disk cache of compiled kernels, invalidated by a change of any source they
share, not only of their own file.

numba keys a cached function on its own source file (its SHA-256, numba 0.68): a kernel that
calls, inlines or reads a constant of another module keeps its compiled code after that
other module changed, and runs the old version of it. Measured with numba 0.68: ``f`` in a.py
calling ``g`` in b.py, both ``cache=True``; after ``g``'s ``x + 1.0`` became ``x + 100.0``,
``f(1.0)`` still returned 4.0 in a new process. The engine's kernels call each other across
files, and a model's kernels call the engine's, so an editable install updated by ``git
pull`` could compute with a mix of old and new code.

:func:`share_compiled_code` registers a package (its directory) and the packages its kernels
use; the locators this module puts in front of numba's own store the cache where numba would
(``__pycache__`` beside the source, or ``NUMBA_CACHE_DIR``, or the user-wide directory) but
stamp each cached kernel of a registered package with its file's hash *and* a hash of every
``.py`` file of that package, of the packages it named and of this engine: after any change
there the kernel compiles once more and overwrites its cache index (nothing accumulates).
The stamp depends only on the package the kernel's file belongs to, not on what a process
imported before. Functions outside registered packages keep numba's own locators. The
engine registers itself on import; a package calls this before its kernels are defined::

    from continuation.kernel_cache import share_compiled_code
    share_compiled_code(__path__[0], depends_on=("othermodels",))
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
from collections.abc import Sequence
from pathlib import Path

from numba.core import caching

__all__ = ["share_compiled_code", "sources_stamp", "registered"]

_ENGINE = os.path.dirname(os.path.abspath(__file__))

#: registered package directory (absolute, with a trailing separator) -> the directories
#: whose sources stamp its kernels (sorted)
_REGISTRY: dict[str, tuple[str, ...]] = {}


@functools.lru_cache(maxsize=32)
def sources_stamp(dirs: tuple[str, ...]) -> bytes:
    """SHA-256 of the path (relative to its directory's parent) and content of every ``.py``
    file under the directories, in sorted order."""
    h = hashlib.sha256()
    for d in dirs:
        base = Path(d)
        for f in sorted(base.rglob("*.py")):
            h.update(f.relative_to(base.parent).as_posix().encode())
            h.update(b"\0")
            h.update(f.read_bytes())
    return h.digest()


def registered() -> dict[str, tuple[str, ...]]:
    """The registered package directories and the directories stamping their kernels."""
    return dict(_REGISTRY)


def _package_dir(name: str) -> str:
    spec = importlib.util.find_spec(name)
    locs = list(spec.submodule_search_locations or []) if spec is not None else []
    if not locs:
        raise ValueError(f"depends_on: {name!r} is not an importable package")
    return os.path.abspath(locs[0])


def _entry(py_file: str) -> tuple[str, ...] | None:
    path = os.path.abspath(py_file)
    best = None
    for d, dirs in _REGISTRY.items():
        if path.startswith(d) and (best is None or len(d) > len(best[0])):
            best = (d, dirs)
    return None if best is None else best[1]


class _Stamped:
    """A numba locator whose source stamp also covers the sources its package shares."""

    def get_source_stamp(self):
        return (super().get_source_stamp(), sources_stamp(self._shared))

    @classmethod
    def from_function(cls, py_func, py_file):
        dirs = _entry(py_file)
        if dirs is None:
            return None
        self = super().from_function(py_func, py_file)
        if self is not None:
            self._shared = dirs
        return self


def _locators() -> list[type]:
    out = []
    for name in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator"):
        base = getattr(caching, name, None) or getattr(caching, "_" + name, None)
        if base is not None:
            out.append(type("Shared" + name, (_Stamped, base), {"__module__": __name__}))
    return out


def _install() -> bool:
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    if not isinstance(classes, list):       # another numba: its own locators stay
        return False
    if not any(getattr(c, "__module__", "") == __name__ for c in classes):
        classes[0:0] = _locators()
    return True


def share_compiled_code(package_dir: str | os.PathLike,
                        depends_on: Sequence[str] = ()) -> None:
    """Stamp the cached kernels under ``package_dir`` with the sources of that package, of
    the packages named in ``depends_on`` (importable names, located without importing
    them) and of this engine. Call it before the package's kernels are defined (first in
    its ``__init__``). With a numba whose cache has no locator list (as numba 0.56-0.68
    have), nothing changes."""
    if not _install():
        return
    d = os.path.abspath(os.fspath(package_dir))
    dirs = {d, _ENGINE} | {_package_dir(n) for n in depends_on}
    _REGISTRY[d.rstrip(os.sep) + os.sep] = tuple(sorted(dirs))


share_compiled_code(_ENGINE)
