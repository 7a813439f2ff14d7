"""numba's on-disk cache of the project's kernels, invalidated by a change of any of their
sources, not only of their own file.

numba keys a cached function on its own source file (its SHA-256, numba 0.68): a kernel that
calls, inlines or reads a constant of another module keeps its compiled code after that
other module changed, and runs the old version of it. Measured with numba 0.68: ``f`` in a.py
calling ``g`` in b.py, both ``cache=True``; after ``g``'s ``x + 1.0`` became ``x + 100.0``,
``f(1.0)`` still returned 4.0 in a new process. The engine's kernels call each other across
files (``_babd``, ``_kinematic``, ``_jit_collocation``, the models' kernels in
``reduced_model``, ``multibody`` and ``gear``), so an editable install updated by ``git pull``
could compute with a mix of old and new code.

:func:`install` puts locators in front of numba's own that store the cache where numba would
(``__pycache__`` beside the source, or ``NUMBA_CACHE_DIR``, or the user-wide directory) but
stamp it with the source file's hash *and* a hash of every ``.py`` file of the packages that
share compiled code (:data:`PACKAGES`): after any change there each kernel compiles once more
and overwrites its cache index (nothing accumulates). Functions outside those packages keep
numba's own locators.
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Sequence
from pathlib import Path

from numba.core import caching

__all__ = ["PACKAGES", "install", "sources_stamp"]

#: The packages whose compiled kernels call each other (or read each other's constants).
PACKAGES = ("continuation", "gear", "reduced_model", "multibody")

_ROOT = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=8)
def sources_stamp(root: str, packages: tuple[str, ...]) -> bytes:
    """SHA-256 of the relative path and content of every ``.py`` file of the packages under
    root (in sorted order)."""
    h = hashlib.sha256()
    base = Path(root)
    for pkg in packages:
        d = base / pkg
        if not d.is_dir():
            continue
        for f in sorted(d.rglob("*.py")):
            h.update(f.relative_to(base).as_posix().encode())
            h.update(b"\0")
            h.update(f.read_bytes())
    return h.digest()


def _locators(root: str, packages: tuple[str, ...]) -> list[type]:
    dirs = tuple(os.path.join(os.path.abspath(root), p) + os.sep for p in packages)

    class _Stamped:
        """A numba locator whose source stamp also covers the packages' sources."""

        def get_source_stamp(self):
            return (super().get_source_stamp(), sources_stamp(root, packages))

        @classmethod
        def from_function(cls, py_func, py_file):
            if not os.path.abspath(py_file).startswith(dirs):
                return None
            return super().from_function(py_func, py_file)

    out = []
    for name in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator"):
        base = getattr(caching, name, None) or getattr(caching, "_" + name, None)
        if base is not None:
            out.append(type("Project" + name, (_Stamped, base),
                            {"__module__": __name__, "packages": packages}))
    return out


def install(root: str | os.PathLike | None = None,
            packages: Sequence[str] = PACKAGES) -> None:
    """Put the project's locators in front of numba's (once per root and packages); call it
    before the packages' kernels are defined (``continuation/__init__`` does). With a numba
    whose cache does not have the locator list of numba 0.56-0.68, nothing is changed."""
    root = str(_ROOT if root is None else Path(root).resolve())
    packages = tuple(packages)
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    if not isinstance(classes, list):       # another numba: its own locators stay
        return
    if any(getattr(c, "packages", None) == packages and getattr(c, "root", None) == root
           for c in classes):
        return
    new = _locators(root, packages)
    for c in new:
        c.root = root
    classes[0:0] = new
