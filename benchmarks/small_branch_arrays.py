"""Every array of the six small-problem branches of ``bench_small.py``, saved and compared:
the check that an engine change is bit for bit (or how far it moves the numbers).

The branches are those of ``bench_small.engine_runs`` (Roessler equilibria, cycles and
period-doubled branch, Lorenz and ``ab`` equilibria and cycles), each with and without
``jit``, saved as the engine saves them (``Branch.save``: one .npz each).

Usage::

    python benchmarks/small_branch_arrays.py dump DIR        # the engine on the path
    python benchmarks/small_branch_arrays.py compare DIR_A DIR_B

``compare`` prints every array that differs (with its largest relative difference, for
floating-point arrays) and the count, and exits 1 where any differs (0 where none; 2 with one
line for a missing directory, an empty one or an unreadable file); the saved files'
checksums are left out (they differ wherever an array does). To dump another commit's engine, run the script from a worktree of
it (``git worktree add /tmp/base <commit>``; ``PYTHONPATH=/tmp/base python
benchmarks/small_branch_arrays.py dump /tmp/a``). Ctrl-C ends a dump with one line and exit
code 130, keeping the branches saved before it (each file is a complete branch: the one the
interrupt cut short is not saved).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_small  # noqa: E402

from _common import run_main  # noqa: E402

from continuation import continuation  # noqa: E402


def dump(out: Path) -> None:
    from continuation import interrupt

    def save(branch, name: str) -> None:
        # (never a branch cut short by Ctrl-C: the engine returns it as a partial result)
        interrupt.check()
        branch.save(out / name)

    out.mkdir(parents=True, exist_ok=True)
    for name, spec in bench_small.PROBLEMS.items():
        sets = bench_small.engine_settings(spec)
        for jit in (True, False):
            P = bench_small.engine_problem(spec, jit)
            eq = continuation(P, spec["x0"](), P.p0, spec["param"],
                              settings=sets["equilibria"])
            save(eq, f"{name}_equilibria_jit{jit}.npz")
            cyc = continuation(eq.point("H", 1), settings=sets["cycles"])
            save(cyc, f"{name}_cycles_jit{jit}.npz")
            if "doubled" in sets:
                dbl = continuation(cyc.point("PD", 1), settings=sets["doubled"])
                save(dbl, f"{name}_doubled_jit{jit}.npz")
    print(f"wrote the branches to {out}")


def _without_checksums(meta: object) -> object:
    if isinstance(meta, dict):
        return {k: _without_checksums(v) for k, v in meta.items()
                if k not in ("crc32", "__sha256__")}
    if isinstance(meta, list):
        return [_without_checksums(v) for v in meta]
    return meta


def _fail(msg: str) -> None:
    """One line on stderr, exit code 2 (a bad argument, not a difference)."""
    print(f"error: {msg}", file=sys.stderr)
    raise SystemExit(2)


def _load(path: Path):
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        _fail(f"{path} is not a readable .npz file ({type(exc).__name__})")


def compare(a: Path, b: Path) -> int:
    """Print every array of the dump ``a`` that differs in ``b``; returns their count."""
    for d in (a, b):
        if not d.is_dir():
            _fail(f"{d} is not a directory (a dump of this script)")
    files = sorted(a.glob("*.npz"))
    if not files:
        _fail(f"{a} holds no .npz files (a dump of this script)")
    count = differ = 0
    for fa in files:
        fb = b / fa.name
        if not fb.exists():
            print(f"{fa.name}: missing in {b}")
            differ += 1
            continue
        za, zb = _load(fa), _load(fb)
        for key in za.files:
            count += 1
            va, vb = za[key], zb[key] if key in zb.files else None
            if key == "__meta__":
                same = vb is not None and _without_checksums(json.loads(str(va))) == (
                    _without_checksums(json.loads(str(vb))))
                extra = ""
            elif va.dtype.kind in "fc":
                same = vb is not None and va.shape == vb.shape and np.array_equal(
                    va, vb, equal_nan=True)
                extra = ""
                if not same and vb is not None and va.shape == vb.shape:
                    with np.errstate(all="ignore"):
                        rel = np.abs(va - vb) / np.maximum(np.abs(va), 1e-300)
                    rel = rel[np.isfinite(rel)]
                    extra = f" (largest relative difference {rel.max():.2g})" if rel.size \
                        else ""
            else:
                same = vb is not None and np.array_equal(va, vb)
                extra = ""
            if not same:
                differ += 1
                print(f"{fa.name}: {key} differs{extra}")
    print(f"{count} arrays compared, {differ} differ")
    return differ


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("dump")
    d.add_argument("dir", type=Path)
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    args = ap.parse_args()
    if args.cmd == "dump":
        dump(args.dir)
    else:
        sys.exit(1 if compare(args.a, args.b) else 0)


if __name__ == "__main__":
    run_main(main)
