"""The gear's special points (H, LPC, TR, PD) of the Fig. 9b (mu = 0, Fz = 4e5 N) and Fig. 13
(mu = 24 deg, Fz = 5e5 N) diagrams, to check that an engine change does not move them.

    PYTHONPATH=<tree> python benchmarks/gear_special_points.py OUT.json
    python benchmarks/gear_special_points.py --compare REF.json NEW.json

The first form dumps every special point (straight rolling's Hopf points with omega [rad/s];
each branch's H, LPC, TR and PD points with V [m/s] and period [s]) of
``bifurcation_diagram`` at its defaults; run it with PYTHONPATH at a worktree of a reference
commit and at the tree under test. The second prints the largest relative difference.
"""

from __future__ import annotations

import json
import sys


def dump(path: str) -> None:
    from reduced_model import Parameters
    try:
        from analyses.bifurcation import bifurcation_diagram
    except ImportError:                  # trees before the move to analyses/
        from reduced_model.bifurcation import bifurcation_diagram

    out = {}
    for name, mu, Fz in (("9b", 0.0, 4e5), ("13", 24.0, 5e5)):
        d = bifurcation_diagram(Parameters(mu=mu), Fz)
        rows = [["scan", "H", float(h.param), float(h.omega)] for h in d.hopf.hopf]
        for k, (br, org) in enumerate(zip(d.branches, d.origins)):
            rows += [[f"b{k}:{org}", s.type, float(s.param), float(s.period)]
                     for s in br.special_points if s.type in ("H", "LPC", "TR", "PD")]
        out[name] = {"rows": rows, "n_branches": len(d.branches)}
    with open(path, "w") as fh:
        json.dump(out, fh, indent=1)


def compare(ref: str, new: str) -> None:
    a, b = json.load(open(ref)), json.load(open(new))
    for fig in a:
        ra, rb = a[fig]["rows"], b[fig]["rows"]
        if [r[:2] for r in ra] != [r[:2] for r in rb]:
            print(f"Fig. {fig}: the special points differ in number or type")
            continue
        rel = max((abs(u - v) / max(abs(u), 1e-300) for x, y in zip(ra, rb)
                   for u, v in zip(x[2:], y[2:])), default=0.0)
        same = sum(u == v for x, y in zip(ra, rb) for u, v in zip(x[2:], y[2:]))
        print(f"Fig. {fig}: {len(ra)} special points, {same} of {2 * len(ra)} numbers "
              f"bit-identical, largest relative difference {rel:.1e}")


if __name__ == "__main__":
    if sys.argv[1] == "--compare":
        compare(sys.argv[2], sys.argv[3])
    else:
        dump(sys.argv[1])
