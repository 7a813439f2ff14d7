"""Benchmark of the continuation engine against AUTO-07p (issue 3, "Benchmark against a peer").

Run with the separate environment that ``benchmarks/setup_auto.sh`` makes (the project itself
does not depend on bifpy or gfortran)::

    bash benchmarks/setup_auto.sh
    .venv-auto/bin/python benchmarks/bench_auto.py [--ntst 40 --ncol 4] [--mesh2 20x4]
                                                  [--repeat 3] [--rounds 3] [--skip-shipped]

What runs, at mu = 0, Fz = 4e5 N, Table 1 parameters, V in [0.05, 350] m/s
---------------------------------------------------------------------------
1. Straight rolling continued in V, with its Hopf points.
2. The periodic orbits from the Hopf point at V ~ 3.108 (psi-shimmy) and from V ~ 7.927
   (delta-shimmy), NTST x NCOL collocation in both codes, with their TR and LPC points.

AUTO-07p (the copy vendored by PyPI's bifpy 0.3.0) runs in two builds:

* "AUTO (bifpy)": bifpy's documented native path, ``bifpy.auto.run/restart(transpile=True)``.
  bifpy traces a Python ``func`` symbolically and prints one Fortran expression per output
  (no common subexpressions); the Jacobian callback given here returns sympy's exact
  derivatives. bifpy compiles the model and the AUTO library with gfortran's default
  optimisation level (none).
* "AUTO -O2": the same AUTO sources compiled with ``-O2`` (as AUTO-07p's own build does), and an
  equations file written by this script: sympy's common-subexpression elimination of f and
  forward-mode derivatives through that straight-line program (exact df/du, df/dV, df/dFz),
  compiled with ``-O2``. This is the fair peer: an AUTO user writes a compact FUNC.

Both AUTO builds read the same constants (fort.2) and restart files (fort.3) and must produce
the same special points; they differ only in speed.

Timing
------
Wall time and CPU time (user + system: ``time.process_time`` for the project, the child's
``getrusage`` for AUTO - on a machine shared with other jobs the CPU time is the steadier
measure) of the continuation runs only: for AUTO the AUTO executable (one process per run,
started by this script, constants and restart files already written); for the project the
calls of ``continuation`` (equilibria; cycles from the located Hopf point) after a
warm-up call (numba compilation excluded). Code generation and compilation of the AUTO
equations file and the numba warm-up are one-off costs and are reported separately. The
project's straight-rolling run is timed twice: as the users run it (with each Hopf point's
mode labels) and without the labels (``equilibria_unlabelled``, compared with AUTO's run,
which has none; not in the total). The two codes take turns: ``--rounds`` times (default 3)
the project's whole sequence, then AUTO's, each run ``--repeat`` times; every timing is the
best over all rounds, and the CPU-time ratios of each round are printed and stored too (on a
shared machine a slow spell then falls on both codes, and the scatter of single rounds is in
the record). The shipped bifpy build runs in the first round only, once unless
``--shipped-repeat`` says otherwise: it is tens of times slower.

Writes benchmarks/results/auto.json and prints a table.
"""

from __future__ import annotations

import argparse
import gc
import itertools
import math
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import sympy as sp

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _auto  # noqa: E402
from _auto import equations_file  # noqa: E402
from _common import run_main, write_results  # noqa: E402

from reduced_model import Geometry, MLGSystem, Parameters  # noqa: E402
from _engine import (MLGProblem, cycles_from_hopf, equilibria as eq_branch,  # noqa: E402
                     hopf_near, special_points)
from reduced_model.kernel_layout import K_NAMES, kernel_vector  # noqa: E402
from reduced_model.symbolic import build_symbolic_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
VENV_AUTO = ROOT / ".venv-auto"
O2_BUILD = VENV_AUTO / "auto-O2"  # libbifpy.a, main.o and include/ built by setup_auto.sh
WORK = VENV_AUTO / "bench-work"

MU, FZ = 0.0, 4e5
V_MIN, V_MAX = 0.05, 350.0
DS, DS_MAX = 0.05, 3.0
# Starting Hopf points of the two branches (approximate V; the exact values come from each code)
BRANCH_STARTS = {"psi": 3.108, "delta": 7.927}
# AUTO's Hopf test misses a Hopf point when another complex pair is nearer the imaginary axis
# at both ends of a step (see docs/performance_auto.md); a second, finer run over this window
# (restarted from a user point at its left end) finds it.
REFINE_WINDOW = (2.5, 4.0)
REFINE_DSMAX = 0.05

AUTO_TYPES = {1: "BP", 2: "LP", 3: "H", 4: "", -4: "UZ", 5: "LPC", 6: "BP", 7: "PD", 8: "TR",
              9: "EP", -9: "MX"}


# --------------------------------------------------------------------------- model in sympy

def model_expressions():
    """f(u, V, Fz) with the Table 1 numbers substituted; symbols named as AUTO's arrays."""
    m = build_symbolic_model()
    geom = Geometry.from_parameters(Parameters(mu=MU))
    kv = kernel_vector(geom, 1.0, FZ)
    u = [sp.Symbol(f"u({j + 1})", real=True) for j in range(7)]
    V, Fz = sp.Symbol("par(1)", real=True), sp.Symbol("par(2)", real=True)
    sub = {s: (V if n == "V" else Fz if n == "Fz" else sp.Float(float(kv[i])))
           for i, (s, n) in enumerate(zip(m.k, K_NAMES))}
    sub.update(dict(zip(m.x, u)))
    F = [_fortran_safe(sp.sympify(e).xreplace(sub)) for e in m.f]
    return u, V, Fz, F


def _fortran_safe(e):
    """pi as a double literal; the 0 of the |alpha| > alpha_m branch as 0.0d0 (gfortran's merge()
    needs both branches real)."""
    e = e.xreplace({sp.pi: sp.Float(math.pi)})
    return e.replace(lambda a: isinstance(a, sp.Piecewise),
                     lambda a: sp.Piecewise(*[(v if v != 0 else sp.Float(0.0), c)
                                              for v, c in a.args]))


def _print(target, expr) -> str:
    return sp.fcode(_fortran_safe(sp.sympify(expr)), assign_to=target, source_format="free",
                    standard=95)


def cse_equations_file(u, V, Fz, F) -> str:
    """An AUTO-07p equations file: FUNC as a CSE'd straight-line program with exact derivatives
    propagated through it in forward mode (directions u1..u7, PAR(1) = V, PAR(2) = Fz)."""
    repl, red = sp.cse(F, symbols=sp.numbered_symbols("w"), optimizations="basic")
    directions = list(u) + [V, Fz]
    tangents = {s: {d: sp.Integer(1)} for d, s in enumerate(directions)}
    deriv_lines: list[tuple] = []
    pnames = (sp.Symbol(f"p{i}") for i in itertools.count())
    declared: list[str] = []

    def propagate(expr, name):
        acc: dict = {}
        for a in sorted(expr.free_symbols, key=lambda s: s.name):
            ta = tangents.get(a)
            if not ta:
                continue
            dg = sp.diff(expr, a)
            if dg == 0:
                continue
            if not dg.is_Number:
                p = next(pnames)
                deriv_lines.append((p, dg))
                declared.append(p.name)
                dg = p
            for d, td in ta.items():
                acc[d] = acc.get(d, sp.Integer(0)) + dg * td
        out = {}
        for d, e in acc.items():
            if e == 0:
                continue
            if e.is_Symbol or e.is_Number:
                out[d] = e
            else:
                t = sp.Symbol(f"t{name}_{d}")
                deriv_lines.append((t, e))
                declared.append(t.name)
                out[d] = t
        return out

    for w, g in repl:
        declared.append(w.name)
        t = propagate(g, w.name)
        if t:
            tangents[w] = t
    f_tan = [propagate(e, f"f{i + 1}") for i, e in enumerate(red)]

    body = [_print(s.name, g) for s, g in repl]
    body += [_print(f"f({i + 1})", e) for i, e in enumerate(red)]
    body.append("IF (IJAC == 0) RETURN")
    body += [_print(s.name, g) for s, g in deriv_lines]
    body.append("DFDU(1:NDIM,1:NDIM) = 0.0d0")
    for i, t in enumerate(f_tan):
        for d in range(7):
            if d in t:
                body.append(_print(f"dfdu({i + 1},{d + 1})", t[d]))
    body.append("IF (IJAC == 1) RETURN")
    for i, t in enumerate(f_tan):
        for col, d in ((1, 7), (2, 8)):
            body.append(_print(f"dfdp({i + 1},{col})", t.get(d, sp.Float(0.0))))
    decl = [f"DOUBLE PRECISION :: {', '.join(declared[i:i + 8])}"
            for i in range(0, len(declared), 8)]
    indent = lambda lines: "\n".join("      " + ln for blk in lines for ln in blk.split("\n"))
    return equations_file(
        indent(body), f"      U(1:NDIM) = 0.0d0\n      PAR(1) = {V_MIN!r}d0\n"
                      f"      PAR(2) = {FZ!r}d0", func_locals=indent(decl),
        comment="!     Generated by benchmarks/bench_auto.py from reduced_model/symbolic.py\n"
                f"!     (mu = {MU}, Table 1); PAR(1) = V [m/s], PAR(2) = Fz [N].")


CHECK_PROGRAM = """      PROGRAM CHECKFUNC
!     Reads n, then n lines of U(1:7) V Fz; prints F, DFDU (column-major) and DFDP(:,1).
      IMPLICIT NONE
      INTEGER :: N, I, ICP(11)
      DOUBLE PRECISION :: U(7), PAR(40), F(7), DFDU(7,7), DFDP(7,40)
      ICP = 0
      ICP(1) = 1
      ICP(2) = 11
      PAR = 0.0d0
      READ(*,*) N
      DO I = 1, N
         READ(*,*) U, PAR(1), PAR(2)
         DFDP = 0.0d0
         CALL FUNC(7, U, ICP, PAR, 2, F, DFDU, DFDP)
         WRITE(*,'(64ES25.16E3)') F, DFDU, DFDP(:,1)
      END DO
      END PROGRAM CHECKFUNC
"""


def check_equations(source: Path, workdir: Path, states: np.ndarray, vs: np.ndarray,
                    flags: list[str]) -> dict:
    """Compile FUNC of ``source`` into a small test program and compare f, df/du and df/dV with
    the project's compiled kernels at the given states. Relative to the largest entry."""
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "check.f90").write_text(CHECK_PROGRAM)
    exe = workdir / "check_exe"
    subprocess.run(["gfortran", *flags, "-o", str(exe), str(workdir / "check.f90"), str(source)],
                   check=True, capture_output=True, text=True)
    lines = [str(len(states))] + [" ".join(repr(float(v)) for v in (*x, V, FZ))
                                  for x, V in zip(states, vs)]
    out = subprocess.run([str(exe)], input="\n".join(lines) + "\n", check=True,
                         capture_output=True, text=True).stdout.split("\n")
    sysm = MLGSystem(Parameters(mu=MU))
    worst = {"f": 0.0, "dfdu": 0.0, "dfdV": 0.0}
    for x, V, ln in zip(states, vs, out):
        vals = np.array([float(t) for t in ln.split()])
        f_ref, J_ref, Jp_ref = sysm.f_and_jacobians(x, V, FZ)
        got = {"f": vals[:7], "dfdu": vals[7:56].reshape(7, 7, order="F"), "dfdV": vals[56:63]}
        ref = {"f": f_ref, "dfdu": J_ref, "dfdV": Jp_ref[:, 0]}
        for k in worst:
            worst[k] = max(worst[k], float(np.max(np.abs(got[k] - ref[k]))
                                           / max(np.max(np.abs(ref[k])), 1e-300)))
    return worst


def random_states(n: int, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """States of shimmy size, on both sides of |alpha| = alpha_m."""
    rng = np.random.default_rng(seed)
    prm = Parameters(mu=MU)
    X = np.empty((n, 7))
    X[:, :3] = rng.uniform(-0.05, 0.05, (n, 3))
    X[:, 3:6] = rng.uniform(-3.0, 3.0, (n, 3))
    X[:, 6] = prm.L * np.tan(rng.uniform(-0.3, 0.3, n))
    return X, rng.uniform(1.0, 300.0, n)


# --------------------------------------------------------------------------- running AUTO

def constants(**over) -> dict:
    c = dict(NDIM=7, IPS=1, ILP=1, NTST=40, NCOL=4, IAD=3, IADS=1, ISP=2, IPLT=0, NBC=0,
             NINT=0, NMX=3000, NPR=100000, MXBF=10, IID=2, ITMX=9, ITNW=7, NWTN=3, JAC=1,
             NPAR=11, DS=DS, DSMIN=1e-6, DSMAX=DS_MAX, RL0=V_MIN, RL1=V_MAX, A0=-1e300,
             A1=1e300, EPSL=1e-9, EPSU=1e-9, EPSS=1e-6, ISW=1, IRS=0, ICP=[1])
    c.update(over)
    return c


def run_auto(exe: Path, rundir: Path, c: dict, fort3: Path | None = None,
             repeat: int = 1) -> tuple[float, list[dict]]:
    """Run the AUTO executable ``exe`` in ``rundir`` with constants ``c`` (and restart file
    ``fort3``); return (best wall time [s], points of fort.7, PAR(1) as ``V``)."""
    run = _auto.run_auto(exe, rundir, c, fort3, repeat, par="V")
    LAST_CPU[0] = run.cpu
    return run.wall, run.points


#: CPU time (user + system) of the last run_auto call's best run [s]
LAST_CPU = [math.nan]


def labelled(pts: list[dict], ty: int) -> list[dict]:
    return [p for p in pts if p["ty"] == ty and p["lab"] > 0]


def cycle_special_points(pts: list[dict]) -> tuple[list[dict], dict | None]:
    """TR/LPC/PD/BP of an AUTO periodic-orbit branch up to the point where the orbit has shrunk
    to the equilibrium (AUTO does not stop there: it carries on along zero-amplitude orbits,
    where its test functions mean nothing). Returns (special points, first collapsed point)."""
    amp = [max(abs(p["u"][0]), abs(p["u"][1])) for p in pts]
    grown, end = False, None
    for i, a in enumerate(amp):
        grown = grown or a > 1e-3
        if grown and a < 1e-8:
            end = i
            break
    upto = pts if end is None else pts[:end]
    sps = [{"type": AUTO_TYPES[p["ty"]], "v": p["V"], "period": p["last"]}
           for p in upto if p["ty"] in (5, 6, 7, 8) and p["lab"] > 0]
    return sps, (None if end is None else pts[end])


class AutoBuild:
    """One way of building the AUTO executables: the equilibrium and periodic-orbit runs can
    use different executables (bifpy compiles one per call), or one for both."""

    def __init__(self, name: str, eq_exe: Path, cyc_exe: Path, compile_s: float, check: dict):
        self.name, self.eq_exe, self.cyc_exe = name, eq_exe, cyc_exe
        self.compile_s, self.check = compile_s, check


def auto_sequence(build: AutoBuild, ntst: int, ncol: int, repeat: int, tag: str) -> dict:
    """Hopf points of straight rolling, then the two periodic-orbit branches, in AUTO."""
    base = WORK / f"{build.name}-{tag}"
    times = {}
    cpu = {}
    uzr = {"UZR": {1: [REFINE_WINDOW[0]]}} if REFINE_WINDOW else {}
    t, eq1 = run_auto(build.eq_exe, base / "eq1", constants(NTST=ntst, NCOL=ncol, **uzr),
                      repeat=repeat)
    times["equilibria"] = t
    cpu["equilibria"] = LAST_CPU[0]
    hopf = [{"v": p["V"], "period": p["last"], "run": "eq1", "lab": p["lab"]}
            for p in labelled(eq1, 3)]
    in_window = [h for h in hopf if REFINE_WINDOW and
                 REFINE_WINDOW[0] < h["v"] < REFINE_WINDOW[1]]
    missed = None
    if REFINE_WINDOW and not in_window:
        # Finer run over the window, restarted from the user point at its left end.
        uz = [p for p in eq1 if p["ty"] == -4 and p["lab"] > 0][0]
        t, eq2 = run_auto(build.eq_exe, base / "eq2",
                          constants(NTST=ntst, NCOL=ncol, IRS=uz["lab"], DSMAX=REFINE_DSMAX,
                                    RL0=REFINE_WINDOW[0] - 0.5, RL1=REFINE_WINDOW[1]),
                          fort3=base / "eq1" / "fort.8", repeat=repeat)
        times["equilibria_refine"] = t
        cpu["equilibria"] += LAST_CPU[0]
        found = [{"v": p["V"], "period": p["last"], "run": "eq2", "lab": p["lab"]}
                 for p in labelled(eq2, 3)]
        missed = [h["v"] for h in found]
        hopf = sorted(hopf + found, key=lambda h: h["v"])
    branches = {}
    for name, v0 in BRANCH_STARTS.items():
        h = min(hopf, key=lambda h: abs(h["v"] - v0))
        if abs(h["v"] - v0) > 1e-3 * v0:
            print(f"warning: AUTO has no HB near V = {v0} (nearest {h['v']:.6g})")
        c = constants(IPS=2, ISW=-1, IRS=h["lab"], ICP=[1, 11], NTST=ntst, NCOL=ncol, NMX=800,
                      EPSL=1e-8, EPSU=1e-8)
        t, pts = run_auto(build.cyc_exe, base / f"po-{name}", c,
                          fort3=base / h["run"] / "fort.8", repeat=repeat)
        times[f"branch_{name}"] = t
        cpu[f"branch_{name}"] = LAST_CPU[0]
        sps, collapse = cycle_special_points(pts)
        branches[name] = {"start_hopf_v": h["v"], "special_points": sps, "n_points": len(pts),
                          "collapse_v": None if collapse is None else collapse["V"]}
    times["total"] = sum(times.values())
    cpu["total"] = sum(cpu.values())
    return {"hopf": [{"v": h["v"], "period": h["period"]} for h in hopf],
            "hopf_found_only_by_refinement": missed, "branches": branches, "times_s": times,
            "cpu_times_s": cpu}


# --------------------------------------------------------------------------- AUTO builds

def build_o2(u, V, Fz, F, states, vs) -> AutoBuild:
    d = WORK / "o2-build"
    d.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    src = d / "mlg.f90"
    src.write_text(cse_equations_file(u, V, Fz, F))
    t_gen = time.perf_counter() - t0
    lib = O2_BUILD / "lib" / "libbifpy.a"
    main = O2_BUILD / "native" / "main.o"
    if not lib.exists():
        raise SystemExit(f"{lib} missing: run benchmarks/setup_auto.sh first")
    t0 = time.perf_counter()
    subprocess.run(["gfortran", "-O2", "-c", "-o", str(d / "mlg.o"), str(src)], check=True,
                   cwd=d)
    subprocess.run(["gfortran", "-O2", "-o", str(d / "auto_mlg"), str(main), str(d / "mlg.o"),
                    str(lib)], check=True, cwd=d)
    t_cc = time.perf_counter() - t0
    check = check_equations(src, d / "check", states, vs, ["-O2"])
    print(f"AUTO -O2: equations file {src.stat().st_size / 1e3:.0f} kB, generated in "
          f"{t_gen:.1f} s, compiled in {t_cc:.1f} s; RHS check {check}")
    return AutoBuild("o2", d / "auto_mlg", d / "auto_mlg", t_gen + t_cc, check)


def build_shipped(u, V, Fz, F, states, vs, ntst, ncol) -> tuple[AutoBuild, dict]:
    """bifpy's documented path: auto.run / auto.restart with transpile=True. Returns the build
    (the executables bifpy compiled, kept) and bifpy's own results of those two calls."""
    from bifpy import auto

    usyms = list(u)
    J = [[_fortran_safe(sp.diff(e, s)) for s in usyms] for e in F]
    FV = [_fortran_safe(sp.diff(e, V)) for e in F]

    def rep_of(state, par):
        rep = {usyms[j]: state[j].expr for j in range(7)}
        rep[V], rep[Fz] = par[0].expr, par[1].expr
        return rep

    def func(state, par):
        rep = rep_of(state, par)
        return [e.xreplace(rep) for e in F]

    def make_jac(icu):
        # Exact derivatives from sympy. (bifpy's AUTO_JACOBIAN would derive the same, but its
        # Piecewise derivative prints merge(..., 0, ...), which gfortran rejects.)
        def jac(state, par):
            rep = rep_of(state, par)
            return ([[d.xreplace(rep) for d in row] for row in J],
                    [[FV[i].xreplace(rep) if k == 1 else sp.Float(0.0) for k in icu]
                     for i in range(7)])
        return jac

    def stpnt(state, par, t):
        for j in range(7):
            state[j] = 0.0
        par[0], par[1] = V_MIN, FZ

    c = constants(NTST=ntst, NCOL=ncol)
    settings = {k.lower(): v for k, v in c.items() if k not in ("ICP", "IRS", "ISW")}
    t0 = time.perf_counter()
    eq = auto.run(func, stpnt, settings, icu=[1], transpile=True, jac=make_jac([1]),
                  keep_output=True)
    t_eq = time.perf_counter() - t0
    hb = [p for b in eq.branches for p in b.points
          if p.point_type == auto.PointType.HOPF_BIFURCATION]
    h = min(hb, key=lambda p: abs(p.parameters[0] - BRANCH_STARTS["delta"]))
    cs = dict(settings, ips=auto.IPS_PERIODIC_ORBIT, nmx=800, epsl=1e-8, epsu=1e-8)
    t0 = time.perf_counter()
    cy = auto.restart(func, cs, h, icu=[1, auto.PERIOD_INDEX],
                      isw=auto.ISW_HOPF_TO_PERIODIC_ORBIT, source_ips=auto.IPS_EQUILIBRIUM,
                      transpile=True, jac=make_jac([1, auto.PERIOD_INDEX]), keep_output=True)
    t_cy = time.perf_counter() - t0
    eq_dir, cy_dir = Path(eq.output_directory), Path(cy.output_directory)
    own = {"hopf_v": [p.parameters[0] for p in hb],
           "delta_branch_special_points": [
               {"type": p.point_type.name, "v": p.parameters[0]}
               for b in cy.branches for p in b.points
               if p.is_labeled and p.point_type != auto.PointType.REGULAR],
           "call_wall_s": {"run_equilibria": t_eq, "restart_delta_branch": t_cy}}
    d = WORK / "shipped-build"
    d.mkdir(parents=True, exist_ok=True)
    for sub, out in ((eq_dir, "eq"), (cy_dir, "cyc")):
        shutil.copy(sub / "model_exe", d / f"auto_{out}")
        shutil.copy(sub / "model.f90", d / f"model_{out}.f90")
        shutil.rmtree(sub, ignore_errors=True)
    # One-off cost of bifpy's path: the two calls minus the AUTO runs inside them (timed again
    # below with the same executables); reported as an upper bound.
    check = check_equations(d / "model_cyc.f90", d / "check", states, vs, [])
    src_kb = (d / "model_cyc.f90").stat().st_size / 1e3
    print(f"AUTO (bifpy): calls took {t_eq:.0f} s + {t_cy:.0f} s (tracing, compiling, running); "
          f"model file {src_kb:.0f} kB; RHS check {check}")
    return AutoBuild("shipped", d / "auto_eq", d / "auto_cyc", t_eq + t_cy, check), own


# --------------------------------------------------------------------------- the project

def project_sequence(ntst: int, ncol: int, repeat: int) -> dict:
    prob = MLGProblem(Parameters(mu=MU))
    cont = dict(ds=DS, ds_max=DS_MAX, p_min=V_MIN, p_max=V_MAX, max_steps=3000)
    cyc = dict(ds=DS, ds_max=DS_MAX, p_min=V_MIN, p_max=V_MAX, max_steps=800)

    def equilibria(labels=True):
        return eq_branch(prob, np.zeros(7), prob.with_values(V=V_MIN, Fz=FZ), "V",
                         labels=labels, **cont)

    def located(v0):
        p = prob.with_values(V=v0, Fz=FZ)
        return hopf_near(prob, np.zeros(7), p, "V"), p

    def branch(start):
        # from the located Hopf point, as AUTO's run starts from the H label of the
        # equilibrium run (locating it again, with its mode family, is not timed)
        h, p = start
        return cycles_from_hopf(prob, h, p, "V", ntst=ntst, ncol=ncol, **cyc)

    cpu = {}

    def best(fn, key):
        out, tb, tc = None, math.inf, math.inf
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            out = fn()
            tb = min(tb, time.perf_counter() - t0)
            tc = min(tc, time.process_time() - c0)
        cpu[key] = tc
        return tb, out

    # the benchmark's own objects (sympy's expressions of the AUTO equations, tens of
    # thousands) would otherwise be traversed by every full garbage collection the timed
    # runs trigger: the project is timed as it runs in a process of its own
    gc.collect()
    gc.freeze()
    t0 = time.perf_counter()
    equilibria()
    starts = {name: located(v0) for name, v0 in BRANCH_STARTS.items()}
    branch(next(iter(starts.values())))  # warm-up: numba compilation (cached on disk)
    warm = time.perf_counter() - t0
    times = {}
    times["equilibria"], eq = best(equilibria, "equilibria")
    # the same run without the mode labels of the Hopf points (AUTO computes none); not part
    # of the total
    t_unlab, _ = best(lambda: equilibria(False), "equilibria_unlabelled")
    hopf = [{"v": d["v"], "period": d["period"]} for d in special_points(eq) if d["type"] == "H"]
    branches = {}
    for name, start in starts.items():
        times[f"branch_{name}"], br = best(lambda: branch(start), f"branch_{name}")
        sps = []
        for d in special_points(br):
            mu = d.pop("multipliers", None)
            if d["type"] == "TR" and mu is not None:
                # distance of the nearest non-trivial multiplier from the unit circle at the
                # located point (0 for a genuine torus point)
                mu = np.delete(mu, np.argmin(np.abs(mu - 1.0)))
                d["min_abs_mu_minus_1"] = float(np.min(np.abs(np.abs(mu) - 1.0)))
            sps.append(d)
        branches[name] = {"start_hopf_v": sps[0]["v"] if sps and sps[0]["type"] == "H" else None,
                          "special_points": [s for s in sps[1:] if s["type"] not in ("H", "EP")],
                          "end_hopf_v": sps[-1]["v"] if sps[-1]["type"] == "H" else None,
                          "n_points": len(br.param)}
    times["total"] = sum(times.values())
    cpu["total"] = sum(v for k, v in cpu.items() if k != "equilibria_unlabelled")
    times["equilibria_unlabelled"] = t_unlab
    return {"hopf": hopf, "branches": branches, "times_s": times, "cpu_times_s": cpu,
            "warmup_s": warm}


def best_of_rounds(runs: list[dict]) -> dict:
    """The first round's results with every time (wall and CPU) the best over all rounds and
    the totals the sums of those bests (``equilibria_unlabelled`` not in the total)."""
    out = dict(runs[0])
    for key in ("times_s", "cpu_times_s"):
        best = {k: min(r[key][k] for r in runs) for k in runs[0][key] if k != "total"}
        best["total"] = sum(v for k, v in best.items() if k != "equilibria_unlabelled")
        out[key] = best
    return out


# --------------------------------------------------------------------------- comparison

def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def compare(proj: dict, au: dict) -> list[dict]:
    """Pair every H, TR, LPC (and PD, BP) point of the project with AUTO's nearest of the same
    type."""
    rows = []
    a_h = [h["v"] for h in au["hopf"]]
    for h in proj["hopf"]:
        m = min(a_h, key=lambda v: abs(v - h["v"])) if a_h else None
        rows.append({"what": "H (straight rolling)", "project": h["v"], "auto": m,
                     "rel_diff": None if m is None else rel(m, h["v"])})
    for name, pb in proj["branches"].items():
        ab = au["branches"][name]
        rows.append({"what": f"{name} branch: start H", "project": pb["start_hopf_v"],
                     "auto": ab["start_hopf_v"], "rel_diff": rel(ab["start_hopf_v"],
                                                                 pb["start_hopf_v"])})
        used = set()
        for s in pb["special_points"]:
            cands = [(i, a) for i, a in enumerate(ab["special_points"])
                     if a["type"] == s["type"] and i not in used]
            if cands:
                i, a = min(cands, key=lambda ia: abs(ia[1]["v"] - s["v"]))
                used.add(i)
                rows.append({"what": f"{name} branch: {s['type']}", "project": s["v"],
                             "auto": a["v"], "rel_diff": rel(a["v"], s["v"])})
            else:
                rows.append({"what": f"{name} branch: {s['type']}", "project": s["v"],
                             "auto": None, "rel_diff": None})
            if "min_abs_mu_minus_1" in s:
                rows[-1]["project_min_abs_mu_minus_1"] = s["min_abs_mu_minus_1"]
        for i, a in enumerate(ab["special_points"]):
            if i not in used:
                rows.append({"what": f"{name} branch: {a['type']}", "project": None,
                             "auto": a["v"], "rel_diff": None})
        if pb["end_hopf_v"] is not None:
            # AUTO's branch does not stop at the Hopf point: compare with AUTO's Hopf point of
            # straight rolling nearest to where its orbits collapse.
            end = min(a_h, key=lambda v: abs(v - (ab["collapse_v"] or pb["end_hopf_v"])))
            rows.append({"what": f"{name} branch: end H", "project": pb["end_hopf_v"],
                         "auto": end, "rel_diff": rel(end, pb["end_hopf_v"]),
                         "auto_collapse_v": ab["collapse_v"]})
    return rows


def fmt(v, p=6):
    return "-" if v is None else f"{v:.{p}f}"


#: The AUTO timing a project timing is compared with, where the keys differ (the unlabelled
#: straight-rolling run against AUTO's, which has no labels either).
AUTO_KEY = {"equilibria_unlabelled": "equilibria"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ntst", type=int, default=40)
    ap.add_argument("--ncol", type=int, default=4)
    ap.add_argument("--mesh2", default="20x4", help="second mesh NTSTxNCOL ('' to skip)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3,
                    help="alternate the project's and AUTO's runs this many times; each row "
                         "keeps its best time over all rounds (default 3)")
    ap.add_argument("--shipped-repeat", type=int, default=1)
    ap.add_argument("--skip-shipped", action="store_true",
                    help="skip bifpy's transpile=True build (slow to compile and to run)")
    ap.add_argument("--figure", choices=("9b", "13"), default="9b",
                    help="9b: mu = 0, Fz = 4e5 (default); 13: mu = 24, Fz = 5e5, the branches "
                         "from the three Hopf points (not the isola, which no Hopf point "
                         "reaches)")
    args = ap.parse_args()
    if args.rounds < 1 or args.repeat < 1:
        ap.error(f"--rounds ({args.rounds}) and --repeat ({args.repeat}) must be >= 1")
    global MU, FZ, BRANCH_STARTS, REFINE_WINDOW, WORK
    if args.figure == "13":
        if not args.skip_shipped:
            raise SystemExit("--figure 13 runs the -O2 build only: add --skip-shipped")
        MU, FZ = 24.0, 5e5
        BRANCH_STARTS = {"H2.722": 2.7222, "H10.511": 10.5113, "H184.08": 184.0761}
        REFINE_WINDOW = None
        WORK = VENV_AUTO / "bench-work" / "fig13"

    WORK.mkdir(parents=True, exist_ok=True)
    u, V, Fz, F = model_expressions()
    states, vs = random_states(20)
    meshes = [(args.ntst, args.ncol)]
    if args.mesh2:
        n2, c2 = (int(t) for t in args.mesh2.lower().split("x"))
        meshes.append((n2, c2))

    builds = [build_o2(u, V, Fz, F, states, vs)]
    shipped_own = None
    if not args.skip_shipped:
        b, shipped_own = build_shipped(u, V, Fz, F, states, vs, args.ntst, args.ncol)
        builds.append(b)

    git = lambda *a: subprocess.run(["git", *a], cwd=ROOT, capture_output=True,
                                    text=True).stdout.strip()
    results = {"figure": args.figure, "project_commit": git("rev-parse", "HEAD"),
               "project_uncommitted_engine_changes": git("status", "--porcelain", "reduced_model"),
               "setup": {"mu": MU, "Fz": FZ, "v_window": [V_MIN, V_MAX], "ds": DS,
                         "ds_max": DS_MAX, "auto_constants_equilibria": constants(),
                         "auto_constants_cycles": constants(IPS=2, ISW=-1, ICP=[1, 11], NMX=800,
                                                            EPSL=1e-8, EPSU=1e-8),
                         "refine_window": REFINE_WINDOW, "refine_dsmax": REFINE_DSMAX,
                         "repeat": args.repeat, "rounds": args.rounds,
                         "shipped_repeat": args.shipped_repeat},
               "auto_builds": {b.name: {"one_off_s": b.compile_s, "rhs_check_rel": b.check}
                               for b in builds},
               "bifpy_own_results": shipped_own, "meshes": []}
    for ntst, ncol in meshes:
        tag = f"{ntst}x{ncol}"
        print(f"\n=== NTST = {ntst}, NCOL = {ncol} ===")
        # the two codes alternate, round after round: a slow spell of the (shared) machine
        # then falls on both, and each row keeps its best time over all rounds
        proj_rounds, auto_rounds = [], []
        for rnd in range(args.rounds):
            proj_rounds.append(project_sequence(ntst, ncol, args.repeat))
            autos_r = {}
            for b in builds:
                if b.name == "shipped" and ((ntst, ncol) != meshes[0] or rnd > 0):
                    continue
                rep = args.shipped_repeat if b.name == "shipped" else args.repeat
                autos_r[b.name] = auto_sequence(b, ntst, ncol, rep, tag)
            auto_rounds.append(autos_r)
        proj = best_of_rounds(proj_rounds)
        autos = {n: best_of_rounds([a[n] for a in auto_rounds if n in a])
                 for n in auto_rounds[0]}
        per_round = [{k: pr["cpu_times_s"][k] / ar["o2"]["cpu_times_s"][AUTO_KEY.get(k, k)]
                      for k in pr["cpu_times_s"]} for pr, ar in zip(proj_rounds, auto_rounds)]
        rows = compare(proj, autos["o2"])
        if "shipped" in autos:
            for r, r2 in zip(rows, compare(proj, autos["shipped"])):
                r["auto_shipped"], r["rel_diff_shipped"] = r2["auto"], r2["rel_diff"]
        entry = {"ntst": ntst, "ncol": ncol, "project": proj, "auto": autos, "comparison": rows,
                 "cpu_ratio_per_round": per_round}
        results["meshes"].append(entry)

        print(f"{'special point':28s} {'project V':>12s} {'AUTO V':>12s} {'rel diff':>9s}"
              "   (TR: project's min ||mu|-1| there)")
        for r in rows:
            rd = "-" if r["rel_diff"] is None else f"{r['rel_diff']:.1e}"
            tr = r.get("project_min_abs_mu_minus_1")
            tr = "" if tr is None else f"   {tr:.1e}"
            print(f"{r['what']:28s} {fmt(r['project']):>12s} {fmt(r['auto']):>12s} {rd:>9s}{tr}")
        print(f"\n{'wall time [s]':22s} {'project':>9s} " +
              " ".join(f"{'AUTO ' + n:>13s}" for n in autos) + "  ratio project/AUTO-O2")
        for k in proj["times_s"]:
            pa = proj["times_s"][k]
            ka = AUTO_KEY.get(k, k)
            cols = " ".join(f"{autos[n]['times_s'].get(ka, math.nan):13.3f}" for n in autos)
            ao = autos["o2"]["times_s"].get(ka)
            ratio = f"{pa / ao:.2f}" if ao else "-"
            print(f"{k:22s} {pa:9.3f} {cols}  {ratio}")
        print(f"\n{'CPU time [s]':22s} {'project':>9s} " +
              " ".join(f"{'AUTO ' + n:>13s}" for n in autos) + "  ratio project/AUTO-O2")
        for k in proj["cpu_times_s"]:
            pa = proj["cpu_times_s"][k]
            ka = AUTO_KEY.get(k, k)
            cols = " ".join(f"{autos[n]['cpu_times_s'].get(ka, math.nan):13.3f}" for n in autos)
            ao = autos["o2"]["cpu_times_s"].get(ka)
            ratio = f"{pa / ao:.2f}" if ao else "-"
            print(f"{k:22s} {pa:9.3f} {cols}  {ratio}")
        print(f"\nCPU ratio project/AUTO-O2 in each of the {args.rounds} rounds:")
        for k in proj["cpu_times_s"]:
            print(f"{k:22s} " + " ".join(f"{r[k]:6.2f}" for r in per_round))
        for n in autos:
            if "equilibria_refine" in autos[n]["times_s"]:
                print(f"  (AUTO {n}: + {autos[n]['times_s']['equilibria_refine']:.3f} s for the "
                      f"finer run that finds H {autos[n]['hopf_found_only_by_refinement']})")
        worst = max((r["rel_diff"] for r in rows if r["rel_diff"] is not None), default=None)
        entry["worst_rel_diff"] = worst
        entry["unmatched"] = [r for r in rows if r["rel_diff"] is None]
        print(f"worst relative difference: {worst:.1e}; unmatched: {len(entry['unmatched'])}")
    path = write_results("auto" if args.figure == "9b" else "auto_fig13", results)
    print(f"\nwrote {path}")


if __name__ == "__main__":
    run_main(main)
