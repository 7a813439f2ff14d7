"""The kernels' disk cache follows a change of any source they share (continuation/_numba_cache):
numba alone keys a cached function on its own file, so a kernel calling a changed kernel of
another file would keep running the old code."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

_RUN = textwrap.dedent("""
    import sys
    sys.path.insert(0, {root!r})
    from continuation import _numba_cache
    _numba_cache.install({root!r}, ("pkg",))
    from pkg.a import f
    from pkg.a import h
    print(f(1.0), h(1.0), type(f._cache._impl.locator).__name__,
          type(h._cache._impl.locator).__name__)
""")


def _write(pkg: Path, g_body: str) -> None:
    (pkg / "b.py").write_text("import numba\n\n\n@numba.njit(cache=True)\ndef g(x):\n"
                              f"    return {g_body}\n")


def _run(root: Path) -> list[str]:
    out = subprocess.run([sys.executable, "-c", _RUN.format(root=str(root))],
                         capture_output=True, text=True, check=True, timeout=300)
    return out.stdout.split()


def test_a_kernel_calling_a_changed_kernel_of_another_file_compiles_again(tmp_path) -> None:
    """f (a.py) calls g (b.py), both cached: after g changes, a new process computes f with
    the new g (with numba's own locators f(1.0) stays 4.0, measured with numba 0.68); a
    function of a file outside the packages (h, its module loaded from elsewhere) keeps
    numba's locator. Both caches are in the sources' __pycache__ (numba's place)."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    other = tmp_path / "other"
    other.mkdir()
    (other / "c.py").write_text("import numba\n\n\n@numba.njit(cache=True)\ndef h(x):\n"
                                "    return x - 1.0\n")
    (pkg / "a.py").write_text(textwrap.dedent(f"""
        import sys
        import numba
        from .b import g
        sys.path.insert(0, {str(other)!r})
        from c import h


        @numba.njit(cache=True)
        def f(x):
            return g(x) * 2.0
    """))
    _write(pkg, "x + 1.0")
    first = _run(tmp_path)
    assert first[:2] == ["4.0", "0.0"]
    assert first[2] == "ProjectInTreeCacheLocator" and first[3] == "InTreeCacheLocator"
    assert any((pkg / "__pycache__").glob("a.f-*.nbi"))
    assert _run(tmp_path)[:2] == ["4.0", "0.0"]              # from the cache
    _write(pkg, "x + 100.0")
    assert _run(tmp_path)[:2] == ["202.0", "0.0"]


def test_the_project_kernels_use_the_keyed_locator() -> None:
    """Kernels of each package that shares compiled code (the engine, the gear, both models)
    are cached by the keyed locators, whichever package a process imports first."""
    check = ("import importlib; importlib.import_module({first!r}); "
             "import continuation._babd as b, gear.freeplay as fp, multibody._tree as t, "
             "reduced_model.equations as e; "
             "print(*[type(fn._cache._impl.locator).__name__ for fn in "
             "(b.factor_blocks, fp.deadzone_scalar, t.tree_f, e.rhs_many_kernel)])")
    root = str(Path(__file__).resolve().parents[1])
    for first in ("gear.freeplay", "multibody", "reduced_model", "continuation"):
        out = subprocess.run([sys.executable, "-c", check.format(first=first)], cwd=root,
                             capture_output=True, text=True, check=True, timeout=300)
        assert out.stdout.split() == ["ProjectInTreeCacheLocator"] * 4, (first, out.stdout)
