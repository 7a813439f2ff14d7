"""Every array of the six small-problem branches of ``bench_small.py``, saved and compared:
the check that an engine change is bit for bit (or how far it moves the numbers).

The branches are those of ``bench_small.engine_runs`` (Roessler equilibria, cycles and
period-doubled branch, Lorenz and ``ab`` equilibria and cycles), each with and without
``jit``, saved as the engine saves them (``Branch.save``: one .npz each).

Usage::

    python benchmarks/small_branch_arrays.py dump DIR        # the engine on the path
    python benchmarks/small_branch_arrays.py compare DIR_A DIR_B

``compare`` prints every array that differs (with its largest relative difference, for
floating-point arrays) and the count; the saved files' checksums are left out (they differ
wherever an array does). To dump another commit's engine, run the script from a worktree of
it (``git worktree add /tmp/base <commit>``; ``PYTHONPATH=/tmp/base python
benchmarks/small_branch_arrays.py dump /tmp/a``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_small  # noqa: E402

from continuation import ContinuationSettings, FunctionProblem, continuation  # noqa: E402


def dump(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, spec in bench_small.PROBLEMS.items():
        for jit in (True, False):
            P = FunctionProblem(spec["f"], spec["n"], spec["names"], spec["p0"],
                                jac=spec["jac"], jac_p=spec["jac_p"], jit=jit)
            lo, hi = spec["window"]
            npt = spec["points"]
            base = dict(p_min=lo, p_max=hi, ds=spec["ds"], ds_max=spec["ds_max"],
                        ds_min=1e-7, newton_tol=1e-10)
            eq = continuation(P, spec["x0"](), P.p0, spec["param"], settings=(
                ContinuationSettings(**base, max_steps=npt["equilibria"] - 1)))
            eq.save(out / f"{name}_equilibria_jit{jit}.npz")
            cs = ContinuationSettings(**base, ntst=spec["ntst"], ncol=4,
                                      max_steps=npt["cycles"] - 1, max_period=1e4)
            cyc = continuation(eq.point("H", 1), settings=cs)
            cyc.save(out / f"{name}_cycles_jit{jit}.npz")
            if spec["doubled"]:
                dbl = continuation(cyc.point("PD", 1),
                                   settings=cs.replace(max_steps=npt["doubled"] - 1))
                dbl.save(out / f"{name}_doubled_jit{jit}.npz")
    print(f"wrote the branches to {out}")


def _without_checksums(meta: object) -> object:
    if isinstance(meta, dict):
        return {k: _without_checksums(v) for k, v in meta.items()
                if k not in ("crc32", "__sha256__")}
    if isinstance(meta, list):
        return [_without_checksums(v) for v in meta]
    return meta


def compare(a: Path, b: Path) -> int:
    count = differ = 0
    for fa in sorted(a.glob("*.npz")):
        fb = b / fa.name
        if not fb.exists():
            print(f"{fa.name}: missing in {b}")
            differ += 1
            continue
        za, zb = np.load(fa, allow_pickle=False), np.load(fb, allow_pickle=False)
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
    main()
