"""Every import inside a function of the project (the CLI's lazy imports, the studies' optional
ones) names a module and a name that exist: such an import runs only on its path, e.g.
`freeplay --curves-plot` imported `save_figure` from a module that had moved and crashed after
ten minutes of computation."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("continuation", "gear", "reduced_model", "multibody", "analyses", "comparison",
            "mlg_shimmy")
#: optional dependencies a lazy import may name (absent from the plain install)
OPTIONAL = {"plotly", "dask", "distributed", "tqdm", "hypothesis", "exudyn"}


def _lazy_imports() -> list[tuple[str, int, str, str | None]]:
    """(file, line, module, name) of every import inside a function body."""
    out = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            tree = ast.parse(path.read_text(), str(path))
            modname = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            if path.name == "__init__.py":
                modname = modname.rsplit(".", 1)[0]
                package = modname
            else:
                package = modname.rsplit(".", 1)[0]
            for fn in ast.walk(tree):
                if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    continue
                for node in ast.walk(fn):
                    rel = str(path.relative_to(ROOT))
                    if isinstance(node, ast.ImportFrom):
                        mod = importlib.util.resolve_name("." * node.level + (node.module or ""),
                                                          package) if node.level else node.module
                        for a in node.names:
                            out.append((rel, node.lineno, mod, a.name))
                    elif isinstance(node, ast.Import):
                        for a in node.names:
                            out.append((rel, node.lineno, a.name, None))
    return out


def test_every_lazy_import_resolves() -> None:
    imports = _lazy_imports()
    assert len(imports) > 50                      # the walk found the CLI's lazy imports
    bad = []
    for rel, line, mod, name in imports:
        if mod.split(".")[0] in OPTIONAL:
            continue
        try:
            m = importlib.import_module(mod)
        except ImportError as exc:
            bad.append(f"{rel}:{line}: import {mod}: {exc}")
            continue
        if name is not None and name != "*" and not hasattr(m, name):
            try:
                importlib.import_module(f"{mod}.{name}")        # a submodule
            except ImportError:
                bad.append(f"{rel}:{line}: {mod} has no {name}")
    assert not bad, "\n".join(bad)
