"""Where the time of a one-parameter cycle branch goes, and what each change gains (issue 11,
target 1).

Branches (each timed best of ``--repeat`` rounds that alternate the variants, numba
compilation excluded):

* Fig. 9b (mu = 0, Fz = 4e5 N): the psi- and delta-shimmy branches from the Hopf points near
  V = 3.108 and 7.927, DS = 0.05, DSMAX = 3, V in [0.05, 350], NTST 40, NCOL 4 (the branches
  of ``bench_auto.py``);
* Fig. 13 (mu = 24 deg, Fz = 5e5 N): the branches from the Hopf points of straight rolling
  and the psi-shimmy isola continued both ways from a simulated orbit at V = 30 m/s (the
  settings of ``bifurcation_diagram``; the simulation is not timed).

Variants, in the same run:

* ``previous`` - the collocation kernels before issue 11: numpy assembly
  (``Discretisation.residual_jacobian_reference``), the one-pass elimination without kept
  factors (``CollocationJacobian.solve_bordered_once``) and the monodromy matrix by a second
  condensation (``monodromy_once``);
* ``full`` - the fused compiled assembly, the factorisation kept per Jacobian (tangent
  and multipliers from the Newton factors), the monodromy from the factors, on the full
  collocation system (the engine before the kinematic reduction);
* ``current`` - the same with the kinematic equations eliminated first
  (``continuation/_kinematic.py``: 19 x 28 interval blocks instead of 28 x 37);
(Until commit e173a7a the script also emulated changes of palc.py and problem.py from outside
- no re-evaluation of the Jacobian after an unchanged ``accept``, cached Parameters/MLGSystem,
no mode family at branch ends; their measured effect is in docs/performance.md. The engine
has since taken over the last two and kept the re-evaluation on purpose: the tangent and the
Floquet multipliers are taken at the accepted point itself.)

Times are CPU times (``time.process_time``: on a machine shared with other jobs the steadier
measure; the wall time of the best run is stored too). Every variant is profiled by wrapping
the kernels: the model (``f_fx_fp``), assembly,
factorisation, substitutions, multipliers (monodromy + eigenvalues + matching), remeshing,
branch post-processing (``cycles._assemble``: observables on 512 samples per orbit,
classification) and the rest (the Python driver). Special points of every variant are
compared with ``current``.

Usage: python benchmarks/bench_branches.py [--repeat 3] [--only fig9b|fig13]
Writes benchmarks/results/branches.json.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import CallTimer, run_main, write_results  # noqa: E402
from _engine import MLGProblem, cycles_from_hopf, hopf_near, settings, special_points  # noqa: E402

import continuation._babd as babd  # noqa: E402
import continuation._kinematic as kin  # noqa: E402
import continuation.collocation as col  # noqa: E402
import continuation.cycles as cycles  # noqa: E402
from reduced_model import Parameters  # noqa: E402

V_MIN, V_MAX, DS, DS_MAX = 0.05, 350.0, 0.05, 3.0


# ---------------------------------------------------------------------------- instrumentation
def Profile() -> CallTimer:
    """CPU time and call counts of wrapped functions (exclusive of wrapped callees)."""
    return CallTimer()


@contextlib.contextmanager
def patched(targets):
    """Temporarily set attributes: targets = [(obj, name, value)]."""
    old = [(o, nm, o.__dict__[nm] if isinstance(o, type) else getattr(o, nm))
           for o, nm, _ in targets]
    try:
        for o, nm, v in targets:
            setattr(o, nm, v)
        yield
    finally:
        for o, nm, v in reversed(old):
            setattr(o, nm, v)


def _full_system(disc, y):
    """The cycles' Jacobian without the kinematic reduction (through whatever
    ``residual_jacobian`` the variant has)."""
    return disc.residual_jacobian(y, arranged=True)


def variant_patches(name: str, prof: CallTimer, problem_cls) -> list:
    P = []
    if name == "previous":
        def reference(disc, y, arranged=False):
            # (the kernels before issue 11 had one block layout: the cycles' request of the
            # condensation's column order does not apply to them)
            return col.Discretisation.residual_jacobian_reference(disc, y)

        P += [(col.Discretisation, "residual_jacobian", prof.wrap(reference, "assembly")),
              (col.Discretisation, "residual_jacobian_reduced", _full_system),
              (col.CollocationJacobian, "solve_bordered",
               prof.wrap(col.CollocationJacobian.solve_bordered_once, "factorisation")),
              (col.CollocationJacobian, "monodromy",
               prof.wrap(col.CollocationJacobian.monodromy_once, "multipliers"))]
    else:
        if name == "full":
            P += [(col.Discretisation, "residual_jacobian_reduced", _full_system)]
        else:
            P += [(col.Discretisation, "residual_jacobian_reduced",
                   prof.wrap(col.Discretisation.residual_jacobian_reduced, "assembly"))]
        P += [(col.Discretisation, "residual_jacobian",
               prof.wrap(col.Discretisation.residual_jacobian, "assembly")),
              (babd.BABDFactors, "__init__", prof.wrap(babd.BABDFactors.__init__,
                                                       "factorisation")),
              # the branch's Jacobian factorises its blocks in place before bordering them
              (col, "factor_blocks", prof.wrap(col.factor_blocks, "factorisation")),
              (kin, "factor_blocks", prof.wrap(kin.factor_blocks, "factorisation")),
              (kin, "reduce_border", prof.wrap(kin.reduce_border, "factorisation")),
              (babd.BABDFactors, "solve", prof.wrap(babd.BABDFactors.solve, "substitution")),
              (kin, "reduced_solve", prof.wrap(kin.reduced_solve, "substitution")),
              (col.CollocationJacobian, "monodromy",
               prof.wrap(col.CollocationJacobian.monodromy, "multipliers")),
              (kin.ReducedJacobian, "monodromy",
               prof.wrap(kin.ReducedJacobian.monodromy, "multipliers"))]
    P += [(problem_cls, "f_fx_fp", prof.wrap(problem_cls.f_fx_fp, "model kernel")),
          (problem_cls, "f", prof.wrap(problem_cls.f, "model kernel")),
          (col.Discretisation, "residual", prof.wrap(col.Discretisation.residual,
                                                     "residual (chord)")),
          (cycles, "_multipliers", prof.wrap(cycles._multipliers, "multipliers")),
          (cycles, "match_eigenvalues", prof.wrap(cycles.match_eigenvalues, "multipliers")),
          (col.Discretisation, "remesh", prof.wrap(col.Discretisation.remesh, "remesh")),
          (col.Discretisation, "adapted_mesh", prof.wrap(col.Discretisation.adapted_mesh,
                                                         "remesh")),
          (cycles, "_assemble", prof.wrap(cycles._assemble, "post-processing")),
          (cycles, "_terminal_hopf", prof.wrap(cycles._terminal_hopf, "post-processing"))]
    return P


# ---------------------------------------------------------------------------- branches
def fig9b_jobs():
    prob = MLGProblem(Parameters(mu=0.0))
    kw = dict(ds=DS, ds_max=DS_MAX, p_min=V_MIN, p_max=V_MAX, max_steps=800)
    jobs = []
    for name, v0 in (("psi", 3.108), ("delta", 7.927)):
        p = prob.with_values(V=v0, Fz=4e5)
        h = hopf_near(prob, np.zeros(7), p, "V")
        jobs.append((f"fig9b {name} (H {h.param:.4f})",
                     lambda h=h, p=p: cycles_from_hopf(prob, h, p, "V", **kw)))
    return prob, jobs


def fig13_jobs():
    from reduced_model import simulate
    from continuation import OrbitGuess, continuation
    from _engine import equilibria

    prob = MLGProblem(Parameters(mu=24.0))
    fz = 5e5
    kw = dict(ds=DS, ds_min=1e-8, ds_max=DS_MAX, p_min=V_MIN, p_max=V_MAX, max_steps=800)
    eq = equilibria(prob, np.zeros(7), prob.with_values(V=V_MIN, Fz=fz), "V", ds=DS,
                    ds_max=DS_MAX, p_min=V_MIN, p_max=V_MAX, max_steps=3000)
    jobs = []
    for h in eq.hopf_points():
        jobs.append((f"fig13 from H {h.param:.4f}",
                     lambda h=h: continuation(h, settings=settings(ntst=40, ncol=4, **kw),
                                              problem=prob)))
    run = simulate(Parameters(mu=24.0), 30.0, fz, 15.0, init={"psi": 10.0}, sample_rate=2000.0)
    m = run.t >= 12.0
    guess = OrbitGuess.from_samples(prob, run.t[m], run.x[m], prob.with_values(V=30.0, Fz=fz),
                                    "V")
    st = settings(ntst=40, ncol=4, **dict(kw, ds=0.5))
    jobs.append(("fig13 psi isola (both ways from V = 30)",
                 lambda: continuation(guess, settings=st, direction="both")))
    return prob, jobs


def run_variant(variant: str, jobs, problem_cls, repeat: int) -> dict:
    out = {}
    for label, fn in jobs:
        best = None
        for _ in range(repeat):
            prof = Profile()
            with patched(variant_patches(variant, prof, problem_cls)):
                t0, c0 = time.perf_counter(), time.process_time()
                br = fn()
                wall, total = time.perf_counter() - t0, time.process_time() - c0
            if best is None or total < best["total_s"]:
                parts = dict(prof.t)
                parts["driver and the rest"] = total - sum(parts.values())
                best = {"total_s": total, "wall_s": wall, "parts_s": parts,
                        "calls": dict(prof.n),
                        "n_points": int(len(br.param)),
                        "special_points": [{k: d[k] for k in ("type", "v", "period")}
                                           for d in special_points(br)]}
        out[label] = best
    return out


def compare_points(a: list[dict], b: list[dict]) -> float:
    """Largest relative difference of the parameter values of same-type special points."""
    worst = 0.0
    ta = [d for d in a if d["type"] in ("H", "TR", "LPC", "PD", "BP")]
    tb = [d for d in b if d["type"] in ("H", "TR", "LPC", "PD", "BP")]
    if [d["type"] for d in ta] != [d["type"] for d in tb]:
        return math.inf
    for x, y in zip(ta, tb):
        worst = max(worst, abs(x["v"] - y["v"]) / abs(y["v"]))
    return worst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", choices=("fig9b", "fig13"))
    ap.add_argument("--variants", default="previous,full,current")
    args = ap.parse_args()
    variants = args.variants.split(",")
    res: dict = {"variants": {}, "setup": {"ds": DS, "ds_max": DS_MAX, "v_window": [V_MIN, V_MAX],
                                           "ntst": 40, "ncol": 4, "repeat": args.repeat}}
    sets = []
    if args.only in (None, "fig9b"):
        sets.append(("fig9b",) + fig9b_jobs())
    if args.only in (None, "fig13"):
        sets.append(("fig13",) + fig13_jobs())
    for _, prob, jobs in sets:           # warm-up: numba compilation of every path
        for v in variants:
            with patched(variant_patches(v, Profile(), type(prob))):
                jobs[0][1]()
    # the variants alternated, one run of each per round (a load burst on a shared machine
    # then hits every variant alike); each keeps its best run
    for setname, prob, jobs in sets:
        for _ in range(args.repeat):
            for v in variants:
                r = run_variant(v, jobs, type(prob), 1)
                mine = res["variants"].setdefault(v, {})
                for label, best in r.items():
                    if label not in mine or best["total_s"] < mine[label]["total_s"]:
                        mine[label] = best
    cur = res["variants"].get("current", {})
    print(f"CPU time [s]\n{'branch':42s} " + " ".join(f"{v:>11s}" for v in variants)
          + "   points")
    for label in cur:
        row = [res["variants"][v][label]["total_s"] for v in variants]
        pts = "/".join(str(res["variants"][v][label]["n_points"]) for v in variants)
        print(f"{label:42s} " + " ".join(f"{t:11.3f}" for t in row) + f"   {pts}")
        for v in variants:
            d = compare_points(res["variants"][v][label]["special_points"],
                               cur[label]["special_points"])
            res["variants"][v][label]["special_points_rel_diff_to_current"] = d
    for setname in ("fig9b", "fig13"):
        labels = [lb for lb in cur if lb.startswith(setname)]
        if not labels:
            continue
        tot = {v: sum(res["variants"][v][lb]["total_s"] for lb in labels) for v in variants}
        res.setdefault("totals_s", {})[setname] = tot
        print(f"{setname + ' total':42s} " + " ".join(f"{tot[v]:11.3f}" for v in variants))
    print("\nwhere the time goes (s, summed over the branches):")
    keys = sorted({k for v in variants for lb in cur for k in res["variants"][v][lb]["parts_s"]})
    print(f"{'':24s}" + " ".join(f"{v:>11s}" for v in variants))
    for k in keys:
        vals = [sum(res["variants"][v][lb]["parts_s"].get(k, 0.0) for lb in cur)
                for v in variants]
        print(f"{k:24s}" + " ".join(f"{x:11.3f}" for x in vals))
    calls = {v: collections.Counter() for v in variants}
    for v in variants:
        for lb in cur:
            calls[v].update(res["variants"][v][lb]["calls"])
    res["calls_total"] = {v: dict(c) for v, c in calls.items()}
    print("calls:", {v: dict(c) for v, c in calls.items()})
    worst = {v: max(res["variants"][v][lb]["special_points_rel_diff_to_current"] for lb in cur)
             for v in variants}
    res["worst_special_point_rel_diff_to_current"] = worst
    print("largest special-point difference to 'current':", worst)
    print("wrote", write_results("branches", res))


if __name__ == "__main__":
    run_main(main)
