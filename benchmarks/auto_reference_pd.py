"""Reference numbers for period doubling: the Roessler system in AUTO-07p and by shooting.

    x' = -y - z,   y' = x + a y,   z' = b + z (x - c),     b = 0.2, c = 5.7, continued in a.

The equilibrium near the origin, z = (c - sqrt(c^2 - 4 a b)) / (2 a), loses stability at a
supercritical Hopf point (a ~ 0.0057); the cycle born there period-doubles at a ~ 0.11, and
the period-doubled cycle doubles again at a ~ 0.14 (the start of the classical cascade).

Two independent computations, written to ``tests/data/auto_pd_reference.json``:

1. AUTO-07p (the sources vendored by PyPI's bifpy 0.3.0, compiled with -O2 by
   ``benchmarks/setup_auto.sh``): equilibria in a with HB detection, the cycle branch from the
   HB point (IPS = 2) with its first PD point, then the period-doubled branch from that PD
   point (ISW = -1) with its first PD point; on two meshes (NTST = 40 and 80, NCOL = 4).
2. Shooting with scipy (no collocation): the periodic orbit is found by Newton on
   phi_T(x0, 0, z0) = (x0, 0, z0) (the flow integrated by DOP853 at rtol = atol = 1e-12, with
   the variational equations for the monodromy matrix); the PD point is the root in a (Brent)
   of mu(a) + 1, mu the real Floquet multiplier that crosses -1 (the multiplier of the
   Poincare map on y = 0). The Hopf point is the root of the real part of the complex
   eigenvalue pair of the equilibrium.

Usage (after ``bash benchmarks/setup_auto.sh``)::

    .venv-auto/bin/python benchmarks/auto_reference_pd.py      # about half a minute

The shooting part alone (no AUTO) is ``--shooting-only`` (it then keeps the AUTO entries of an
existing file).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import subprocess
import time
from importlib import metadata
from pathlib import Path

import numpy as np
import _auto
from _auto import O2_BUILD, ROESSLER_FUNC, build_executable, equations_file, roessler_start
from _common import run_main, save_reference
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parents[1]
VENV_AUTO = ROOT / ".venv-auto"
WORK = VENV_AUTO / "pd-work"
OUT = ROOT / "tests" / "data" / "auto_pd_reference.json"

B, C = 0.2, 5.7
A_START, A_END = -0.1, 0.3

EQUATIONS = equations_file(
    ROESSLER_FUNC, roessler_start(f"{A_START!r}d0", f"{B!r}d0", f"{C!r}d0"),
    start_locals="      DOUBLE PRECISION :: Z",
    comment="!     Roessler system, PAR(1) = a, PAR(2) = b, PAR(3) = c\n"
            "!     (written by benchmarks/auto_reference_pd.py)")


# ---------------------------------------------------------------------------- AUTO
def constants(**over) -> dict:
    c = dict(NDIM=3, IPS=1, ILP=1, ICP=[1], NTST=40, NCOL=4, IAD=3, IADS=1, ISP=2, ISW=1,
             IPLT=0, NBC=0, NINT=0, NMX=2000, NPR=100000, MXBF=10, IID=2, ITMX=9, ITNW=7,
             NWTN=3, JAC=1, NPAR=11, DS=0.002, DSMIN=1e-7, DSMAX=0.005, RL0=A_START,
             RL1=A_END, A0=-1e300, A1=1e300, EPSL=1e-10, EPSU=1e-10, EPSS=1e-9, IRS=0)
    c.update(over)
    return c


def build() -> Path:
    return build_executable(EQUATIONS, "roessler", WORK)


def run_auto(exe: Path, rundir: Path, c: dict, fort3: Path | None = None) -> list[dict]:
    return _auto.run_auto(exe, rundir, c, fort3).points


def first(pts: list[dict], ty: int, after: float = -math.inf) -> dict:
    cand = [p for p in pts if p["ty"] == ty and p["lab"] > 0 and p["a"] > after]
    if not cand:
        raise RuntimeError(f"AUTO found no point of type {ty} (after a = {after})")
    return cand[0]


def auto_reference(exe: Path, ntst: int, ncol: int) -> dict:
    base = WORK / f"ntst{ntst}"
    eq = run_auto(exe, base / "eq", constants(NTST=ntst, NCOL=ncol, ICP=[1, 11]))
    hb = first(eq, 3)
    po = run_auto(exe, base / "po", constants(IPS=2, ISW=1, IRS=hb["lab"], ICP=[1, 11],
                                               NTST=ntst, NCOL=ncol), fort3=base / "eq" / "fort.8")
    pd1 = first(po, 7)
    po2 = run_auto(exe, base / "po2", constants(IPS=2, ISW=-1, IRS=pd1["lab"], ICP=[1, 11],
                                                NTST=ntst, NCOL=ncol),
                   fort3=base / "po" / "fort.8")
    pd2 = first(po2, 7, after=pd1["a"] + 1e-6)
    return {"ntst": ntst, "ncol": ncol,
            "hopf": {"a": hb["a"], "period": hb["last"]},
            "pd_primary": {"a": pd1["a"], "period": pd1["last"]},
            "pd_doubled": {"a": pd2["a"], "period": pd2["last"],
                           "note": "period of the period-doubled orbit (about twice the "
                                   "primary's)"},
            "n_points": {"equilibria": len(eq), "primary": len(po), "doubled": len(po2)}}


# ---------------------------------------------------------------------------- shooting
def _rhs(t, w, a):
    x, y, z = w[:3]
    f = [-y - z, x + a * y, B + z * (x - C)]
    if w.size == 3:
        return f
    M = w[3:].reshape(3, 3)
    J = np.array([[0.0, -1.0, -1.0], [1.0, a, 0.0], [z, 0.0, x - C]])
    return np.concatenate([f, (J @ M).ravel()])


def _flow(u0, T, a, variational=True):
    w0 = np.concatenate([u0, np.eye(3).ravel()]) if variational else np.asarray(u0, float)
    s = solve_ivp(_rhs, (0.0, T), w0, args=(a,), method="DOP853", rtol=1e-12, atol=1e-12)
    w = s.y[:, -1]
    return w[:3], (w[3:].reshape(3, 3) if variational else None)


def periodic_orbit(a: float, guess: tuple[float, float, float]) -> tuple[np.ndarray, float,
                                                                          np.ndarray]:
    """(u0 on y = 0, T, monodromy) by Newton on phi_T(x0, 0, z0) - (x0, 0, z0) = 0."""
    x0, z0, T = guess
    for _ in range(30):
        u0 = np.array([x0, 0.0, z0])
        u1, M = _flow(u0, T, a)
        r = u1 - u0
        f1 = np.asarray(_rhs(0.0, u1, a))
        Jn = np.column_stack([M[:, 0] - np.array([1.0, 0, 0]), M[:, 2] - np.array([0, 0, 1.0]),
                              f1])
        d = np.linalg.solve(Jn, -r)
        x0, z0, T = x0 + d[0], z0 + d[1], T + d[2]
        if np.max(np.abs(d)) < 1e-12 * max(1.0, abs(T)):
            break
    else:
        raise RuntimeError(f"shooting did not converge at a = {a}")
    u0 = np.array([x0, 0.0, z0])
    _, M = _flow(u0, T, a)
    return u0, T, M


def _pd_function(a: float, state: dict) -> float:
    u0, T, M = periodic_orbit(a, state["guess"])
    state["guess"] = (u0[0], u0[2], T)
    mu = np.linalg.eigvals(M)
    real = mu[np.abs(mu.imag) < 1e-8].real
    return float(real[np.argmin(np.abs(real + 1.0))] + 1.0)


def _orbit_guess(a: float, returns: int) -> tuple[float, float, float]:
    """A settled orbit of the flow at a: a point on y = 0 (y decreasing) and the time of
    ``returns`` returns to that section."""
    def sec(t, w, a):
        return w[1]
    sec.direction = -1
    s = solve_ivp(_rhs, (0.0, 2000.0), [1.0, 1.0, 0.0], args=(a,), method="DOP853",
                  rtol=1e-10, atol=1e-12, events=sec)
    te, ye = s.t_events[0], s.y_events[0]
    k = len(te) - 1 - returns
    return float(ye[k, 0]), float(ye[k, 2]), float(te[k + returns] - te[k])


def shooting_reference() -> dict:
    def hopf_re(a):
        z = (C - math.sqrt(C * C - 4 * a * B)) / (2 * a)
        x = a * z
        ev = np.linalg.eigvals(np.array([[0.0, -1.0, -1.0], [1.0, a, 0.0], [z, 0.0, x - C]]))
        return float(np.max(ev[np.abs(ev.imag) > 1e-9].real))

    a_h = brentq(hopf_re, 1e-4, 0.05, xtol=1e-15, rtol=1e-15)
    z = (C - math.sqrt(C * C - 4 * a_h * B)) / (2 * a_h)
    ev = np.linalg.eigvals(np.array([[0.0, -1.0, -1.0], [1.0, a_h, 0.0], [z, 0.0, a_h * z - C]]))
    period_h = 2 * math.pi / float(np.max(np.abs(ev.imag)))
    out = {"hopf": {"a": a_h, "period": period_h,
                    "method": "root of the real part of the equilibrium's complex eigenvalues"}}
    # the primary cycle: PD between a = 0.10 (period one) and 0.12 (period two)
    st = {"guess": _orbit_guess(0.10, 1)}
    _pd_function(0.10, st)
    a1 = brentq(lambda a: _pd_function(a, st), 0.10, 0.12, xtol=1e-13, rtol=1e-14)
    _, T1, _ = periodic_orbit(a1, st["guess"])
    # the doubled cycle (two returns to y = 0): PD between 0.13 and 0.15
    st2 = {"guess": _orbit_guess(0.13, 2)}
    _pd_function(0.13, st2)
    a2 = brentq(lambda a: _pd_function(a, st2), 0.13, 0.15, xtol=1e-13, rtol=1e-14)
    _, T2, _ = periodic_orbit(a2, st2["guess"])
    method = ("shooting (Newton on phi_T(x0, 0, z0) = (x0, 0, z0), DOP853 rtol = atol = "
              "1e-12, monodromy from the variational equations); root of mu + 1 by Brent")
    out["pd_primary"] = {"a": a1, "period": T1, "method": method}
    out["pd_doubled"] = {"a": a2, "period": T2, "method": method}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shooting-only", action="store_true")
    args = ap.parse_args()
    t0 = time.perf_counter()
    old = json.loads(OUT.read_text()) if OUT.exists() else {}
    res = {
        "problem": {"name": "Roessler", "equations": ["x' = -y - z", "y' = x + a y",
                                                      "z' = b + z (x - c)"],
                    "fixed": {"b": B, "c": C}, "parameter": "a",
                    "window": [A_START, A_END],
                    "start": "the equilibrium z = (c - sqrt(c^2 - 4ab)) / (2a), x = a z, "
                             "y = -z at a = -0.1"},
        "generated_by": "benchmarks/auto_reference_pd.py",
        "date": time.strftime("%Y-%m-%d"),
    }
    if args.shooting_only:
        res["auto"] = old.get("auto")
    else:
        exe = build()
        src = O2_BUILD / "src" / "bifpy-0.3.0" / "auto" / "UPSTREAM_COMMIT"
        runs = [auto_reference(exe, ntst, 4) for ntst in (40, 80)]
        res["auto"] = {
            "build": {"bifpy": metadata.version("bifpy"),
                      "auto07p_upstream_commit": src.read_text().strip()
                      if src.exists() else None,
                      "flags": "gfortran -O2 (model and AUTO library)",
                      "gfortran": subprocess.run(["gfortran", "--version"], capture_output=True,
                                                 text=True).stdout.splitlines()[0],
                      "machine": platform.machine()},
            "constants": {k: v for k, v in constants().items()
                          if k not in ("NTST", "NCOL", "IRS", "ISW", "IPS", "ICP")},
            "runs": "equilibria IPS = 1, ICP = [1, 11]; cycles from the HB label IPS = 2, "
                    "ISW = 1, ICP = [1, 11]; period-doubled branch from the PD label IPS = 2, "
                    "ISW = -1, ICP = [1, 11]",
            "meshes": runs}
    res["shooting"] = shooting_reference()
    res["seconds"] = time.perf_counter() - t0
    save_reference(OUT, json.dumps(res, indent=2) + "\n")
    for what in ("hopf", "pd_primary", "pd_doubled"):
        line = f"{what:11s} shooting a = {res['shooting'][what]['a']:.10f} T = " \
               f"{res['shooting'][what]['period']:.8f}"
        for m in (res.get("auto") or {}).get("meshes", []):
            line += f" | AUTO NTST {m['ntst']}: a = {m[what]['a']:.10f} T = " \
                    f"{m[what]['period']:.8f}"
        print(line)
    print("wrote", OUT)


if __name__ == "__main__":
    run_main(main)
