"""The kernels' disk cache follows a change of any source they share (continuation.kernel_cache):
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
    from continuation.kernel_cache import share_compiled_code
    share_compiled_code({pkg!r}, depends_on=("dep",))
    from pkg.a import f, f2, h
    print(f(1.0), f2(1.0), h(1.0), type(f._cache._impl.locator).__name__,
          type(h._cache._impl.locator).__name__)
""")


def _kernel(path: Path, name: str, body: str) -> None:
    path.write_text(f"import numba\n\n\n@numba.njit(cache=True)\ndef {name}(x):\n"
                    f"    return {body}\n")


def _run(root: Path) -> list[str]:
    out = subprocess.run([sys.executable, "-c", _RUN.format(root=str(root),
                                                           pkg=str(root / "pkg"))],
                         capture_output=True, text=True, check=True, timeout=300)
    return out.stdout.split()


def test_a_kernel_calling_a_changed_kernel_of_another_file_compiles_again(tmp_path) -> None:
    """f (pkg/a.py) calls g (pkg/b.py) and f2 calls k (dep/d.py, a package pkg names in
    depends_on), all cached: after g or k changes, a new process computes with the new code
    (with numba's own locators f(1.0) stays 4.0 after g changed, measured with numba 0.68); a
    function of a file outside registered packages (h) keeps numba's locator. The caches are
    in the sources' __pycache__ (numba's place)."""
    for d in ("pkg", "dep", "other"):
        (tmp_path / d).mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "dep" / "__init__.py").write_text("")
    _kernel(tmp_path / "other" / "c.py", "h", "x - 1.0")
    (tmp_path / "pkg" / "a.py").write_text(textwrap.dedent(f"""
        import sys
        import numba
        from .b import g
        from dep.d import k
        sys.path.insert(0, {str(tmp_path / "other")!r})
        from c import h


        @numba.njit(cache=True)
        def f(x):
            return g(x) * 2.0


        @numba.njit(cache=True)
        def f2(x):
            return k(x) * 3.0
    """))
    _kernel(tmp_path / "pkg" / "b.py", "g", "x + 1.0")
    _kernel(tmp_path / "dep" / "d.py", "k", "x + 2.0")
    first = _run(tmp_path)
    assert first == ["4.0", "9.0", "0.0", "SharedInTreeCacheLocator", "InTreeCacheLocator"]
    assert any((tmp_path / "pkg" / "__pycache__").glob("a.f-*.nbi"))
    assert _run(tmp_path)[:3] == ["4.0", "9.0", "0.0"]              # from the cache
    _kernel(tmp_path / "pkg" / "b.py", "g", "x + 100.0")
    assert _run(tmp_path)[:3] == ["202.0", "9.0", "0.0"]
    _kernel(tmp_path / "dep" / "d.py", "k", "x + 20.0")
    assert _run(tmp_path)[:3] == ["202.0", "63.0", "0.0"]


def test_the_project_kernels_use_the_shared_stamp_whatever_is_imported_first() -> None:
    """Kernels of the engine, the gear and both models are cached by the shared-stamp
    locators, with the same stamp whichever package a process imports first (so processes
    that import differently do not overwrite each other's caches)."""
    check = ("import importlib; importlib.import_module({first!r}); "
             "import continuation._babd as b, gear.freeplay as fp, multibody._tree as t, "
             "reduced_model.equations as e; "
             "locs = [fn._cache._impl.locator for fn in "
             "(b.factor_blocks, fp.deadzone_scalar, t.tree_f, e.rhs_many_kernel)]; "
             "print(*[type(x).__name__ for x in locs]); "
             "print(*[x.get_source_stamp()[1].hex() for x in locs])")
    root = str(Path(__file__).resolve().parents[1])
    seen = []
    for first in ("gear.freeplay", "multibody", "reduced_model", "continuation"):
        out = subprocess.run([sys.executable, "-c", check.format(first=first)], cwd=root,
                             capture_output=True, text=True, check=True, timeout=300)
        names, stamps = out.stdout.splitlines()
        assert names.split() == ["SharedInTreeCacheLocator"] * 4, (first, out.stdout)
        seen.append(stamps)
    assert len(set(seen)) == 1
    engine, gear, multibody, reduced = seen[0].split()
    # the engine's kernels are stamped by its sources only; the models' by theirs, the
    # gear's and the engine's
    assert len({engine, gear, multibody, reduced}) == 4
