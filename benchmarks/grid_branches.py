"""The grid run of issue 28: every default ``branch`` on a grid of (mu, Fz, v_min) ends
complete, or complete with named open items (unresolved probes, open branch ends), never
"failed" because of a probe.

Each case is :func:`analyses.bifurcation.bifurcation_diagram` with the defaults of
``mlg-shimmy branch`` (V up to 350 m/s, NTST = 40, the isola search on). A case's verdict:

* ``complete`` - status completed, nothing open (``branch`` exits 0);
* ``open`` - status completed with unresolved probes or open branch ends (exit 3), counted;
* ``incomplete`` - any other status (exit 1), with the message; the run fails if one of these
  comes from a probe (a message naming the isola search), which the rules of
  :mod:`analyses.discovery` exclude.

Usage::

    python benchmarks/grid_branches.py                    # the reduced model, the full grid
    python benchmarks/grid_branches.py --model multibody --mu 0,24
    python benchmarks/grid_branches.py --mu 0 --fz 4e5 --v-min 0.5   # one case

The table (one row per case) is printed as Markdown and written with the run time to
``benchmarks/results/grid_branches[_<model>].json`` (or ``--out``). Every finished case is
appended at once to ``<name>.partial.jsonl`` beside it, so an interrupted run keeps its cases;
``--resume`` skips the cases already there (their rows and times are kept);
``--table-only`` computes nothing and writes the table of the cases there, listing the
others as not run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks._common import RESULTS, write_results  # noqa: E402

GRID_MU = (0.0, 7.0, 20.0, 22.0, 24.0, 40.0, 60.0, 90.0)
GRID_FZ = tuple(k * 1e5 for k in range(1, 10))
GRID_V_MIN = (0.05, 0.5, 1.0)


def run_case(model: str, mu: float, fz: float, v_min: float) -> dict:
    """One default ``branch``: its verdict, counts, message and wall time [s]."""
    from analyses.bifurcation import bifurcation_diagram
    from gear.parameters import Parameters

    if model == "reduced":
        from reduced_model.model import ReducedModel
        m = ReducedModel()
    else:
        from multibody.backend import MultibodyModel
        m = MultibodyModel()
    t0 = time.perf_counter()
    d = bifurcation_diagram(Parameters(mu=mu), fz, v_min, 350.0, model=m)
    seconds = time.perf_counter() - t0
    status = str(d.status)
    n_open = len(d.unresolved) + len(d.open_ends)
    verdict = ("incomplete" if status != "completed" else "open" if n_open else "complete")
    return {"model": model, "mu": mu, "fz": fz, "v_min": v_min, "verdict": verdict,
            "status": status, "branches": len(d.branches), "hopf": len(d.hopf.hopf),
            "unresolved": len(d.unresolved), "open_ends": len(d.open_ends),
            "message": d.message if status != "completed" else "",
            "open": d.unresolved_lines(), "seconds": seconds,
            "probe_failure": status == "failed" and "isola" in d.message}


def _job(args: tuple) -> dict:
    return run_case(*args)


def table(rows: list[dict]) -> str:
    """The Markdown table of the rows."""
    out = ["| model | mu [deg] | Fz [N] | v_min [m/s] | verdict | Hopf points | branches | "
           "unresolved probes | open ends | time [s] |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['model']} | {r['mu']:g} | {r['fz']:.0e} | {r['v_min']:g} | "
                   f"{r['verdict']} | {r['hopf']} | {r['branches']} | {r['unresolved']} | "
                   f"{r['open_ends']} | {r['seconds']:.1f} |")
    return "\n".join(out)


def _key(case: tuple) -> tuple:
    """A case's identity (model, mu, Fz, v_min), rounded for matching."""
    model, mu, fz, v_min = case
    return (model, round(float(mu), 9), round(float(fz), 3), round(float(v_min), 9))


def _load_partial(path: Path) -> dict:
    """The cases already finished in ``path`` (one JSON row a line), by :func:`_key`."""
    done = {}
    if path.exists():
        for line in path.read_text(encoding="utf-8").splitlines():
            try:
                r = json.loads(line)
            except json.JSONDecodeError:      # a line cut by an interruption
                continue
            done[_key((r["model"], r["mu"], r["fz"], r["v_min"]))] = r
    return done


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(x) for x in text.split(","))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=("reduced", "multibody"), default="reduced")
    ap.add_argument("--mu", type=_floats, default=GRID_MU, help="side-stay angles [deg]")
    ap.add_argument("--fz", type=_floats, default=GRID_FZ, help="vertical forces [N]")
    ap.add_argument("--v-min", type=_floats, default=GRID_V_MIN, help="window starts [m/s]")
    ap.add_argument("--workers", type=int, default=2, help="processes (one case each)")
    ap.add_argument("--out", default=None, help="result name (default grid_branches[_model])")
    ap.add_argument("--resume", action="store_true",
                    help="skip the cases already in <name>.partial.jsonl")
    ap.add_argument("--table-only", action="store_true",
                    help="compute nothing: the table and result file of the cases already in "
                         "<name>.partial.jsonl (of an interrupted run), the others listed as "
                         "not run")
    a = ap.parse_args(argv)
    a.resume = a.resume or a.table_only
    name = a.out or ("grid_branches" if a.model == "reduced" else f"grid_branches_{a.model}")
    partial = RESULTS / f"{name}.partial.jsonl"
    cases = [(a.model, mu, fz, v) for mu in a.mu for fz in a.fz for v in a.v_min]
    done = _load_partial(partial) if a.resume else {}
    if not a.resume:
        partial.unlink(missing_ok=True)
    rows: list[dict] = [done[_key(c)] for c in cases if _key(c) in done]
    todo = [c for c in cases if _key(c) not in done]
    not_run = []
    if a.table_only:
        not_run, todo = todo, []
    t0 = time.perf_counter()

    def record(r: dict) -> None:
        rows.append(r)
        with open(partial, "a", encoding="utf-8") as fh:   # one line per finished case
            fh.write(json.dumps(r) + "\n")
        print(json.dumps({k: r[k] for k in ("mu", "fz", "v_min", "verdict", "seconds")}),
              flush=True)

    if a.workers > 1 and len(todo) > 1:
        from analyses.workers import WorkerPool, guarded
        with WorkerPool(a.workers) as ex:
            for r in guarded(ex.map(_job, todo)):
                record(r)
    else:
        for c in todo:
            record(run_case(*c))
    wall = time.perf_counter() - t0 + sum(r["seconds"] for r in rows[:len(rows) - len(todo)])
    order = {_key(c): i for i, c in enumerate(cases)}
    rows.sort(key=lambda r: order[_key((r["model"], r["mu"], r["fz"], r["v_min"]))])
    counts = {v: sum(r["verdict"] == v for r in rows) for v in ("complete", "open",
                                                                 "incomplete")}
    print(table(rows))
    print(f"\n{len(rows)} cases in {wall:.0f} s on {a.workers} process(es): {counts}")
    if not_run:
        print(f"{len(not_run)} case(s) not run: " + ", ".join(
            f"mu {c[1]:g} Fz {c[2]:.0e} v-min {c[3]:g}" for c in not_run))
    for r in rows:
        if r["verdict"] == "incomplete":
            print(f"incomplete: mu = {r['mu']:g}, Fz = {r['fz']:g}, v_min = {r['v_min']:g}: "
                  f"{r['message']}")
    path = write_results(name, {"wall_seconds": wall, "workers": a.workers, "counts": counts,
                                "cases": rows,
                                "not_run": [{"mu": c[1], "fz": c[2], "v_min": c[3]}
                                            for c in not_run]})
    print(f"wrote {path}")
    return 1 if any(r["probe_failure"] for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
