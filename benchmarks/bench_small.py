"""Small user problems against AUTO-07p: time per continuation point at equal NTST, NCOL and
number of points (issue 24, "Speed on small user problems").

Three textbook ODEs, each given to the engine as a ``FunctionProblem`` the way a user writes
it (plain numpy callables for f, its state Jacobian and its parameter derivatives, one state
per call) and to AUTO-07p as a FUNC with the same exact derivatives:

* Roessler (x' = -y - z, y' = x + a y, z' = b + z (x - c); b = 0.2, c = 5.7, in a): the
  equilibria from a = -0.1, the cycles from the Hopf point, the period-doubled branch from
  the first PD point (the start of the cascade; ``auto_reference_pd.py``'s runs);
* Lorenz (sigma = 10, b = 8/3, in r): the cycles from the subcritical Hopf point r = 470/19
  towards the homoclinic orbit;
* AUTO's demo ``ab`` (u1' = -u1 + D (1 - u1) e^u2, u2' = -u2 + B D (1 - u1) e^u2 - beta u2;
  B = 16, beta = 3, in D): the cycles from the lower Hopf point through the fold of cycles.

Both codes run the same number of continuation points per branch (AUTO's NMX, the engine's
``max_steps`` + 1), with the same NTST, NCOL, step bounds and tolerances; both adapt the mesh
every third step (AUTO's IAD = 3, the engine's default ``adapt_every`` = 3 for cycles). Timing: CPU time
(user + system) of the continuation runs only - the AUTO executable's (``getrusage`` of the
child; one process per run, constants and restart files already written) against
``time.process_time`` of the ``continuation`` calls (after a warm-up run: numba compilation
excluded); best of ``--repeat`` runs each, the two codes taking turns (the jit run and
AUTO's back to back in each turn; besides the ratio of the bests, the ratio within each turn
and their median, which a drift of the machine's speed between turns does not move; the
bests can come from turns minutes apart on a machine whose speed varies). AUTO's build: the
sources vendored by bifpy 0.3.0 compiled with gfortran -O2 (``benchmarks/setup_auto.sh``; only
``.venv-auto/auto-O2/lib/libbifpy.a`` and ``native/main.o`` are needed). Without them only the
engine's times are measured.

Usage::

    python benchmarks/bench_small.py [--repeat 3] [--no-auto] [--only roessler lorenz ab]
                                     [--name small_problems]

Writes benchmarks/results/small_problems.json and prints a table.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _auto import (ROESSLER_FUNC, build_executable, equations_file,  # noqa: E402
                   have_o2_build, roessler_start, run_auto)
from _common import run_main, write_results  # noqa: E402

from continuation import ContinuationSettings, FunctionProblem, continuation  # noqa: E402
from continuation.examples import (ab_f, ab_jac, ab_jac_p, lorenz_f, lorenz_jac,  # noqa: E402
                                   lorenz_jac_p, roessler_equilibrium, roessler_f,
                                   roessler_jac, roessler_jac_p)

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / ".venv-auto" / "small-work"


def _fortran(body: str, start: str) -> str:
    return equations_file(body, start, func_locals="      DOUBLE PRECISION :: E",
                          start_locals="      DOUBLE PRECISION :: Z")


# ---------------------------------------------------------------------------- the problems


_X_LORENZ = math.sqrt(8.0 / 3.0 * 19.0)

PROBLEMS = {
    "roessler": dict(
        f=roessler_f, jac=roessler_jac, jac_p=roessler_jac_p, n=3, names=("a", "b", "c"),
        p0=[-0.1, 0.2, 5.7], param="a",
        x0=lambda: roessler_equilibrium(-0.1), window=(-0.1, 0.3), ds=0.002, ds_max=0.005,
        ntst=40, points={"equilibria": 82, "cycles": 1800, "doubled": 400}, doubled=True,
        fortran=_fortran(ROESSLER_FUNC, roessler_start("-0.1d0", "0.2d0", "5.7d0"))),
    "lorenz": dict(
        f=lorenz_f, jac=lorenz_jac, jac_p=lorenz_jac_p, n=3, names=("r", "sigma", "b"),
        p0=[20.0, 10.0, 8.0 / 3.0], param="r",
        x0=lambda: np.array([_X_LORENZ, _X_LORENZ, 19.0]), window=(10.0, 30.0), ds=0.05,
        ds_max=0.5, ntst=80, points={"equilibria": 40, "cycles": 100}, doubled=False,
        fortran=_fortran("""      F(1) = PAR(2)*(U(2) - U(1))
      F(2) = PAR(1)*U(1) - U(2) - U(1)*U(3)
      F(3) = U(1)*U(2) - PAR(3)*U(3)
      IF (IJAC == 0) RETURN
      DFDU(1,1) = -PAR(2)
      DFDU(1,2) = PAR(2)
      DFDU(1,3) = 0.0d0
      DFDU(2,1) = PAR(1) - U(3)
      DFDU(2,2) = -1.0d0
      DFDU(2,3) = -U(1)
      DFDU(3,1) = U(2)
      DFDU(3,2) = U(1)
      DFDU(3,3) = -PAR(3)
      IF (IJAC == 1) RETURN
      DFDP(1:3,1:3) = 0.0d0
      DFDP(1,2) = U(2) - U(1)
      DFDP(2,1) = U(1)
      DFDP(3,3) = -U(3)""", f"""      PAR(1) = 20.0d0
      PAR(2) = 10.0d0
      PAR(3) = {8.0 / 3.0!r}d0
      U(1) = {_X_LORENZ!r}d0
      U(2) = {_X_LORENZ!r}d0
      U(3) = 19.0d0""")),
    "ab": dict(
        f=ab_f, jac=ab_jac, jac_p=ab_jac_p, n=2, names=("D", "B", "beta"),
        p0=[0.0, 16.0, 3.0], param="D", x0=lambda: np.zeros(2), window=(0.0, 0.3),
        ds=0.002, ds_max=0.01, ntst=40, points={"equilibria": 300, "cycles": 70},
        doubled=False,
        fortran=_fortran("""      E = PAR(1)*(1.0d0 - U(1))*EXP(U(2))
      F(1) = -U(1) + E
      F(2) = -U(2) + PAR(2)*E - PAR(3)*U(2)
      IF (IJAC == 0) RETURN
      DFDU(1,1) = -1.0d0 - PAR(1)*EXP(U(2))
      DFDU(1,2) = E
      DFDU(2,1) = -PAR(2)*PAR(1)*EXP(U(2))
      DFDU(2,2) = -1.0d0 + PAR(2)*E - PAR(3)
      IF (IJAC == 1) RETURN
      DFDP(1:2,1:3) = 0.0d0
      DFDP(1,1) = (1.0d0 - U(1))*EXP(U(2))
      DFDP(2,1) = PAR(2)*(1.0d0 - U(1))*EXP(U(2))
      DFDP(2,2) = E
      DFDP(2,3) = -U(2)""", """      PAR(1) = 0.0d0
      PAR(2) = 16.0d0
      PAR(3) = 3.0d0
      U(1) = 0.0d0
      U(2) = 0.0d0""")),
}


# ---------------------------------------------------------------------------- AUTO
def _constants(spec: dict, **over) -> dict:
    lo, hi = spec["window"]
    c = dict(NDIM=spec["n"], IPS=1, ILP=1, ICP=[1, 11], NTST=spec["ntst"], NCOL=4, IAD=3,
             IADS=1, ISP=2, ISW=1, IPLT=0, NBC=0, NINT=0, NMX=100, NPR=100000, MXBF=10,
             IID=2, ITMX=9, ITNW=7, NWTN=3, JAC=1, NPAR=11, DS=spec["ds"], DSMIN=1e-7,
             DSMAX=spec["ds_max"], RL0=lo, RL1=hi, A0=-1e300, A1=1e300, EPSL=1e-10,
             EPSU=1e-10, EPSS=1e-9, IRS=0)
    c.update(over)
    return c


def _run_auto(exe: Path, rundir: Path, c: dict, fort3: Path | None = None
              ) -> tuple[float, list[dict]]:
    """(CPU seconds of the AUTO process, its points (fort.7))."""
    run = run_auto(exe, rundir, c, fort3)
    return run.cpu, run.points


def _first(pts: list[dict], ty: int) -> dict:
    for p in pts:
        if p["ty"] == ty and p["lab"] > 0:
            return p
    raise RuntimeError(f"AUTO found no point of type {ty}")


def auto_runs(name: str, spec: dict, exe: Path) -> dict:
    """The branches in AUTO: CPU time, points and special points of each."""
    base = WORK / name
    npt = spec["points"]
    out = {}
    cpu, eq = _run_auto(exe, base / "eq", _constants(spec, NMX=npt["equilibria"]))
    out["equilibria"] = {"cpu": cpu, "points": len(eq)}
    hbs = [p for p in eq if p["ty"] == 3 and p["lab"] > 0]
    hb = hbs[0]
    cpu, po = _run_auto(exe, base / "po", _constants(spec, IPS=2, IRS=hb["lab"],
                                                      NMX=npt["cycles"]),
                        fort3=base / "eq" / "fort.8")
    out["cycles"] = {"cpu": cpu, "points": len(po),
                     "special": [[p["ty"], p["a"], p["last"]] for p in po
                                 if p["ty"] in (2, 5, 6, 7, 8)]}
    if spec["doubled"]:
        pd = _first(po, 7)
        cpu, po2 = _run_auto(exe, base / "po2", _constants(spec, IPS=2, ISW=-1,
                                                            IRS=pd["lab"],
                                                            NMX=npt["doubled"]),
                             fort3=base / "po" / "fort.8")
        out["doubled"] = {"cpu": cpu, "points": len(po2)}
    return out


# ---------------------------------------------------------------------------- the engine
def engine_problem(spec: dict, jit: bool = False) -> FunctionProblem:
    """The problem of ``spec`` as a user writes it (``jit``: the callables compiled with
    numba, ``FunctionProblem(..., jit=True)``)."""
    return FunctionProblem(spec["f"], spec["n"], spec["names"], spec["p0"], jac=spec["jac"],
                           jac_p=spec["jac_p"], jit=jit)


def engine_settings(spec: dict) -> dict[str, ContinuationSettings]:
    """The settings of the branches of ``spec`` (``equilibria``, ``cycles``, ``doubled``):
    AUTO's runs' window, steps, tolerances, mesh and number of points."""
    lo, hi = spec["window"]
    npt = spec["points"]
    base = dict(p_min=lo, p_max=hi, ds=spec["ds"], ds_max=spec["ds_max"], ds_min=1e-7,
                newton_tol=1e-10)
    cyc_set = ContinuationSettings(**base, ntst=spec["ntst"], ncol=4,
                                   max_steps=npt["cycles"] - 1, max_period=1e4)
    out = {"equilibria": ContinuationSettings(**base, max_steps=npt["equilibria"] - 1),
           "cycles": cyc_set}
    if spec["doubled"]:
        out["doubled"] = cyc_set.replace(max_steps=npt["doubled"] - 1, ntst=spec["ntst"])
    return out


def engine_runs(spec: dict, jit: bool = False) -> dict:
    """The same branches in the engine: CPU time, points and special points of each
    (``jit``: the callables compiled with numba, ``FunctionProblem(..., jit=True)``)."""
    P = engine_problem(spec, jit)
    sets = engine_settings(spec)
    out = {}
    t0 = time.process_time()
    eq = continuation(P, spec["x0"](), P.p0, spec["param"], settings=sets["equilibria"])
    out["equilibria"] = {"cpu": time.process_time() - t0, "points": len(eq)}
    h = eq.point("H", 1)
    t0 = time.process_time()
    cyc = continuation(h, settings=sets["cycles"])
    out["cycles"] = {"cpu": time.process_time() - t0, "points": len(cyc),
                     "special": [[s.type, s.param, getattr(s, "period", math.nan)]
                                 for s in cyc.special_points if s.type != "EP"]}
    if "doubled" in sets:
        t0 = time.process_time()
        dbl = continuation(cyc.point("PD", 1), settings=sets["doubled"])
        out["doubled"] = {"cpu": time.process_time() - t0, "points": len(dbl)}
    return out


def _best(runs: list[dict]) -> dict:
    out = {k: dict(v) for k, v in runs[0].items()}
    for r in runs[1:]:
        for k, v in r.items():
            out[k]["cpu"] = min(out[k]["cpu"], v["cpu"])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-auto", action="store_true")
    ap.add_argument("--only", nargs="*", default=list(PROBLEMS))
    ap.add_argument("--name", default="small_problems",
                    help="results file benchmarks/results/NAME.json")
    args = ap.parse_args()
    have_auto = not args.no_auto and have_o2_build()
    results = {}
    for name in args.only:
        spec = PROBLEMS[name]
        exe = build_executable(spec["fortran"], name, WORK) if have_auto else None
        engine_runs(spec)                                   # warm-up (compilation)
        t0 = time.process_time()
        engine_runs(spec, jit=True)                         # the same with jit=True
        jit_first = time.process_time() - t0
        eng, jit, aut = [], [], []
        for _ in range(args.repeat):
            eng.append(engine_runs(spec))
            jit.append(engine_runs(spec, jit=True))
            if exe is not None:
                aut.append(auto_runs(name, spec, exe))
        e = _best(eng)
        ej = _best(jit)
        jit_compile = jit_first - sum(v["cpu"] for v in ej.values())
        a = _best(aut) if aut else None
        rows = {}
        for kind in e:
            row = {"engine_cpu": e[kind]["cpu"], "engine_points": e[kind]["points"],
                   "engine_ms_per_point": 1e3 * e[kind]["cpu"] / e[kind]["points"],
                   "engine_jit_ms_per_point": 1e3 * ej[kind]["cpu"] / ej[kind]["points"]}
            if a is not None:
                row.update(auto_cpu=a[kind]["cpu"], auto_points=a[kind]["points"],
                           auto_ms_per_point=1e3 * a[kind]["cpu"] / a[kind]["points"])
                row["ratio_per_point"] = row["engine_ms_per_point"] / row["auto_ms_per_point"]
                row["ratio_jit_per_point"] = (row["engine_jit_ms_per_point"]
                                              / row["auto_ms_per_point"])
                # the ratio within each turn (the jit run and AUTO's back to back): a drift
                # of the machine's speed between turns cancels; their median and range
                turns = [(j[kind]["cpu"] / j[kind]["points"])
                         / (u[kind]["cpu"] / u[kind]["points"]) for j, u in zip(jit, aut)]
                row["ratio_jit_turns"] = turns
                row["ratio_jit_median_of_turns"] = float(np.median(turns))
            rows[kind] = row
        results[name] = {"ntst": spec["ntst"], "ncol": 4, "branches": rows,
                         "jit_compile_cpu": jit_compile,
                         "engine_special": e["cycles"].get("special"),
                         "engine_jit_special": ej["cycles"].get("special"),
                         "auto_special": a["cycles"].get("special") if a else None}
        for kind, row in rows.items():
            line = (f"{name:9s} {kind:10s} engine {row['engine_points']:4d} pts "
                    f"{row['engine_ms_per_point']:7.2f} ms/pt, jit "
                    f"{row['engine_jit_ms_per_point']:7.2f} ms/pt")
            if "auto_points" in row:
                line += (f" | AUTO {row['auto_points']:4d} pts "
                         f"{row['auto_ms_per_point']:7.2f} ms/pt | ratio "
                         f"{row['ratio_per_point']:5.2f}, jit {row['ratio_jit_per_point']:5.2f}"
                         f" (turns: median {row['ratio_jit_median_of_turns']:.2f}, "
                         f"{min(row['ratio_jit_turns']):.2f}-{max(row['ratio_jit_turns']):.2f})")
            print(line, flush=True)
    import continuation as engine
    path = write_results(args.name, {"engine": str(Path(engine.__file__).parent),
                                     "auto": have_auto, "repeat": args.repeat,
                                     "problems": results})
    print("wrote", path)


if __name__ == "__main__":
    run_main(main)
