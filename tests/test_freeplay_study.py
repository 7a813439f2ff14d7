"""The freeplay study (issue 26, docs/freeplay.md): cycle branches in V with the speed range of
freeplay-induced shimmy, the (V, d) fold curves against the one-parameter folds, the branch
in d against a simulation, the c_psi for an amplitude bound against a simulation, and the
CLI."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from continuation import ContinuationSettings, Window, continuation
from reduced_model import Parameters
from reduced_model.freeplay_cycles import orbit_measures, simulated_cycle
from analyses.freeplay_study import (DampingBound, FreeplayStudy, branch_in_freeplay,
                                          damping_for_amplitude, freeplay_branch)

P0 = Parameters(mu=0.0)
FZ = 2e5
V_HOPF = 4.477522803090502      # the linear gear's first Hopf point at mu 0, Fz 2e5


@pytest.fixture(scope="module")
def branch_d05():
    keep: list = []
    b = freeplay_branch(P0, 0.5, Fz=FZ, v_min=1.3, v_max=3.0, v_start=3.0, ntst=60,
                        v_linear_hopf=V_HOPF, keep_branches=keep)
    return b, keep


def test_branch_folds_and_shimmy_ranges(branch_d05, tmp_path) -> None:
    """d 0.5, eps 0.05 deg: the fold pair and torus point of docs/freeplay.md (NTST 100:
    1.5447, 1.6078, 1.5910 m/s) at NTST 60 to 1e-6 (mesh convergence; measured 3e-10), and
    the shimmy ranges ending at them: [window 1.3, TR] on the lower sheet, [LPC, 3 m/s]."""
    b, _ = branch_d05
    sp = {(s.type, round(s.param, 4)) for s in b.special}
    assert {("LPC", 1.5447), ("LPC", 1.6078), ("TR", 1.591)} <= sp
    lpc = sorted(s.param for s in b.special if s.type == "LPC")
    assert lpc[0] == pytest.approx(1.5446563915565, abs=1e-6)
    assert lpc[1] == pytest.approx(1.6078418974968, abs=1e-6)
    r = b.ranges
    assert len(r) == 2
    assert (r[0].lo_kind, r[0].hi_kind, r[1].lo_kind, r[1].hi_kind) == ("window", "TR", "LPC",
                                                                        "window")
    assert r[0].v_lo == 1.3 and r[1].v_hi == 3.0
    assert r[1].v_lo == pytest.approx(lpc[0], abs=1e-12)
    assert r[1].amplitude_max == pytest.approx(1.32555, rel=1e-4)   # the V 3 m/s cycle
    st = FreeplayStudy("reduced", 0.0, FZ, 1.3, 3.0, 3.0, 0.1, 60, V_HOPF, (b,), (),
                       P0.to_dict())
    st.save(str(tmp_path / "s.npz"))
    back = FreeplayStudy.load(str(tmp_path / "s.npz"))
    assert json.dumps(back.summary()) == json.dumps(st.summary())
    assert (back.branches[0].V == b.V).all()


def test_fold_curve_point_is_the_fold_of_the_branch_at_that_d(branch_d05) -> None:
    """A point (V_k, d_k) of the LPC curve in (V, d) (eps fixed at 0.05 deg) is the LPC of
    the one-parameter branch in V computed at d_k from its own simulated cycle, to 1e-6."""
    _, keep = branch_d05
    down = keep[0]
    pt = min(down.points("LPC"), key=lambda s: s.param)            # the lower fold
    curve = continuation(pt, ("V", "freeplay_psi"), settings=ContinuationSettings(
        window=Window(1.3, 3.0, 0.3, 1.0), max_steps=6, ntst=60))
    v_k, d_k = float(curve.a[-1]), float(curve.b[-1])
    assert d_k > 0.51                                              # moved off the start
    b = freeplay_branch(P0, d_k, Fz=FZ, v_min=1.3, v_max=3.0, v_start=3.0, ntst=60,
                        smoothing=0.05 / d_k, v_linear_hopf=V_HOPF)
    lpc = [s.param for s in b.special if s.type == "LPC"]
    assert min(abs(v - v_k) for v in lpc) < 1e-6


@pytest.mark.slow
def test_branch_in_d_and_damping_against_simulation() -> None:
    """The branch in d at V 3 m/s (eps 0.05 deg fixed) ends on the window d = 1 deg with the
    amplitude a simulation there gives (1e-5), and shrinks to a Hopf point in d below 0.05
    deg (eps / d -> 1: nearly the linear spring); the c_psi found for a 0.75 deg bound at
    d 0.5 deg gives that amplitude in a simulation (1e-5)."""
    up, down = branch_in_freeplay(P0, V=3.0, Fz=FZ, d_start=0.5, d_min=0.01, d_max=1.0,
                                  eps=0.05, ntst=60)
    assert up.param[-1] == 1.0 and up.stable.all()
    a_branch = orbit_measures(up, up.param.size - 1).amplitude
    m, _ = simulated_cycle(Parameters(mu=0.0, freeplay_psi=1.0, freeplay_smoothing=0.05), 3.0,
                           FZ, t_settle=30.0, t_measure=1.0, init={"psi": 2.5})
    assert abs(a_branch - m.amplitude) / m.amplitude < 1e-5
    assert any(s.type == "H" and s.param < 0.05 for s in down.special_points)
    x = damping_for_amplitude(P0, 0.5, V=3.0, Fz=FZ, bound=0.75, ntst=60)
    assert x.found and x.amplitude == pytest.approx(0.75, abs=1e-7)
    assert 600.0 < x.c_psi < 700.0                                # measured 647.47
    m2, _ = simulated_cycle(Parameters(mu=0.0, freeplay_psi=0.5, freeplay_smoothing=0.05,
                                       c_psi=x.c_psi), 3.0, FZ, t_settle=30.0, t_measure=1.0,
                            init={"psi": 1.25})
    assert abs(m2.amplitude - 0.75) / 0.75 < 1e-5


def test_damping_line_says_when_the_cycle_is_already_within_the_bound() -> None:
    # d = 0.25 deg at c_psi = 300: the cycle is at 0.6646 deg, below a bound of 0.75 deg;
    # the line used to read "psi amplitude 0.75 deg at c_psi = 300.00" as if it were met there
    within = DampingBound(3.0, 0.25, 0.75, 300.0, 0.6646, 300.0, 0.6646, True, "")
    assert within.line() == ("d = 0.25 deg, V = 3 m/s: psi amplitude 0.6646 deg at c_psi = "
                             "300 N m s/rad, already within the bound 0.75 deg: no more "
                             "torsional damping needed")
    met = DampingBound(3.0, 0.5, 0.75, 647.47, 0.75, 300.0, 1.3255, True, "")
    assert "psi amplitude 0.75 deg at c_psi = 647.47" in met.line()
    assert "psi 1.3255 deg at c_psi = 300" in met.line()
    missed = DampingBound(3.0, 0.5, 0.1, math.nan, 0.2, 300.0, 1.3, False, "why")
    assert missed.line() == "d = 0.5 deg, V = 3 m/s: bound 0.1 deg not reached: why"


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mlg_shimmy.cli", "freeplay", *args],
                          capture_output=True, text=True, timeout=600)


def test_cli_freeplay(tmp_path) -> None:
    bad = _cli("--mu", "0", "--fz", "2e5", "--freeplay", "0.5,-1")
    assert bad.returncode == 2 and "--freeplay" in bad.stderr
    bad = _cli("--mu", "0", "--fz", "2e5", "--freeplay", "0.5", "--smoothing", "2")
    assert bad.returncode == 2 and "--smoothing" in bad.stderr
    bad = _cli("--mu", "0", "--fz", "2e5", "--freeplay", "0.5", "--curves", "3e5,4e5")
    assert bad.returncode == 2 and "--curves" in bad.stderr and "contain --fz" in bad.stderr
    bad = _cli("--mu", "0", "--fz", "2e5", "--freeplay", "0.5", "--curves", "4e5,3e5")
    assert bad.returncode == 2 and "--curves" in bad.stderr
    r = _cli("--mu", "0", "--fz", "2e5", "--freeplay", "0.5", "--v-min", "2.5", "--v-max",
             "3.5", "--v-start", "3", "--json", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["v_linear_hopf"] is None                  # none in [2.5, 3.5] m/s
    (rng,) = out["branches"][0]["shimmy_ranges"]
    assert (rng["v_lo"], rng["v_hi"]) == (2.5, 3.5)
    assert FreeplayStudy.load(str(tmp_path / "freeplay.npz")).branches[0].d == 0.5
    # NTST 40: the multipliers of some orbits near V 3 m/s fail their check on their own
    # mesh; the engine takes them from the orbit solved again on a finer mesh (docs/engine.md),
    # so the range is the same as at NTST 100 and no end is 'unknown'
    r = _cli("--mu", "0", "--fz", "2e5", "--freeplay", "0.5", "--v-min", "2.5", "--v-max",
             "3.5", "--v-start", "3", "--ntst", "40", "--json")
    assert r.returncode == 0, r.stderr
    (rng40,) = json.loads(r.stdout)["branches"][0]["shimmy_ranges"]
    assert (rng40["v_lo"], rng40["v_hi"]) == (2.5, 3.5)
    assert "unknown" not in (rng40.get("lo_kind"), rng40.get("hi_kind"))


# ------------------------------------------------------------------ curves, cusp, fold pair
def _branch_at(keep, name: str, value: float, v_min: float = 1.3):
    """The cycle branch in V (downwards from 3 m/s, [v_min, 3]) at ``name`` = ``value``,
    reached from the V 3 m/s orbit of the d 0.5 deg branch by a one-parameter continuation in
    ``name`` at V 3 m/s (independent of the curve code)."""
    from continuation import OrbitGuess
    from analyses.freeplay_study import _settings

    up = keep[1]
    prob = up.problem
    p0 = float(up.orbit_at(0).p[prob.index(name)])
    lo, hi = sorted((p0, value))
    step = (hi - lo) / 20.0                          # parameter units (N or deg)
    st = ContinuationSettings(ntst=60, p_min=lo, p_max=hi, max_steps=400, ds=step,
                              ds_max=step)
    br = continuation(_as_guess(up, 0, name), settings=st, direction=1 if value > p0 else -1)
    assert br.param[-1] == pytest.approx(value, rel=1e-12), br.message
    k = br.param.size - 1
    t, X = br.orbit(k, 300)
    T = float(br.period[k])
    p = np.array(br.orbit_at(k).p, dtype=float)
    return continuation(OrbitGuess(prob, T, t / T, X, p, "V"),
                        settings=_settings(60, v_min, 3.0, 1500), direction=-1)


def _as_guess(branch, k: int, name: str):
    from continuation import OrbitGuess

    t, X = branch.orbit(k, 300)
    T = float(branch.period[k])
    return OrbitGuess(branch.problem, T, t / T, X, np.array(branch.orbit_at(k).p, float), name)


@pytest.mark.slow
def test_v_fz_curves_are_the_folds_and_torus_points_at_other_fz(branch_d05) -> None:
    """The (V, Fz) curves of the fold pair and the torus point (d 0.5, eps 0.05 deg): a point
    (V_k, Fz_k) of each, a few steps from Fz 2e5 N, is the LPC / TR of the one-parameter
    branch in V at Fz_k (reached by continuation in Fz at V 3 m/s, not by the curve code) to
    1e-6 m/s."""
    from continuation import Window
    from analyses.freeplay_curves import special_point_curves

    _, keep = branch_d05
    res = special_point_curves(keep, ("V", "Fz"), Window(1.3, 3.0, 1.5e5, 2.5e5), max_steps=10)
    kinds = sorted(c.type for c in res.curves)
    assert kinds == ["LPC", "LPC", "TR"] and not res.failures
    for c in res.curves:
        i0 = int(np.argmin(np.abs(c.b - FZ)))
        assert c.b[i0] == FZ and c.a[i0] == pytest.approx(c.start, abs=1e-9)
    checks = [(c.type, c.a[k], c.b[k]) for c in res.curves if c.type == "TR"
              for k in (-1,)]
    lpc = [c for c in res.curves if c.type == "LPC"]
    checks.append(("LPC", lpc[0].a[0], lpc[0].b[0]))
    for kind, v_k, fz_k in checks:
        assert abs(fz_k - FZ) > 2e3                                # another Fz
        br = _branch_at(keep, "Fz", float(fz_k))
        found = [float(s.param) for s in br.special_points if s.type == kind]
        assert found and min(abs(v - v_k) for v in found) < 1e-6, (kind, v_k, found)


@pytest.mark.slow
def test_fold_curves_in_v_d_end_in_a_cusp(branch_d05) -> None:
    """The two fold curves in (V, d) (eps 0.05 deg) meet in a cusp of folds of cycles at
    (1.60997 m/s, 0.12740 deg) (measured at NTST 60 and 100: 1.609968, 0.127402): both end
    there with a message, not as a failure; the one-parameter branch in V has the fold pair at
    d 0.14 deg (1.60647 and 1.60836 m/s) and none at d 0.12 deg."""
    from analyses.freeplay_study import fold_curves_v_d

    _, keep = branch_d05
    res = fold_curves_v_d(keep, v_window=(1.3, 3.0), d_window=(0.1, 0.6))
    assert len(res.curves) == 2 and len(res.cusps) == 1
    (x,) = res.cusps
    assert x.a == pytest.approx(1.609968, abs=1e-5) and x.b == pytest.approx(0.127402, abs=1e-5)
    assert x.alignment > 0.99 and x.gap_b < 1e-5
    for c in res.curves:
        assert "cusp" in c.ends and "failed" not in c.ends
        assert any("cusp of folds of cycles" in m for m in c.messages)
    assert res.complete
    above = _branch_at(keep, "freeplay_psi", 0.14, v_min=1.5)
    lpc = sorted(float(s.param) for s in above.special_points if s.type == "LPC")
    assert len(lpc) == 2 and max(abs(v - x.a) for v in lpc) < 5e-3     # 1.60647, 1.60836
    below = _branch_at(keep, "freeplay_psi", 0.12, v_min=1.5)
    assert not [s for s in below.special_points if s.type == "LPC"]


@pytest.mark.slow
def test_small_fold_pair_at_d1_is_found_and_real() -> None:
    """d 1 deg, eps 0.1 deg: the study's steps (DS_MAX_FREEPLAY 0.005) find the tiny fold
    pair at 2.139293 / 2.142414 m/s (NTST 100 and 160 agree to 1e-6; steps 0.02 step over
    it), and it is real: at V 2.141 m/s simulations from the two stable sheets settle on two
    different cycles (psi 1.63638 and 1.62424 deg), the continuation's two stable orbits
    there (1e-7)."""
    from analyses.freeplay_study import freeplay_branch

    keep: list = []
    b = freeplay_branch(P0, 1.0, Fz=FZ, v_min=2.05, v_max=2.3, v_start=2.2, ntst=60,
                        keep_branches=keep)
    lpc = sorted(s.param for s in b.special if s.type == "LPC")
    assert len(lpc) == 2
    assert lpc[0] == pytest.approx(2.139293, abs=1e-5)
    assert lpc[1] == pytest.approx(2.142414, abs=1e-5)
    down = keep[0]
    V, vt = down.param, 2.141
    prm = Parameters(mu=0.0, freeplay_psi=1.0, freeplay_smoothing=0.1)
    amps = []
    # the stable orbits next to V 2.141 on either side of the unstable middle segment
    unstable = np.nonzero(down.n_unstable > 0)[0]
    assert unstable.size > 0
    for k0 in (int(unstable[0]) - 1, int(unstable[-1]) + 1):
        assert down.n_unstable[k0] == 0
        sub = continuation(down.orbit_at(k0), settings=ContinuationSettings(
            ntst=60, p_min=min(vt, V[k0]), p_max=max(vt, V[k0]), max_steps=50, ds=0.001,
            ds_max=0.001), direction=1 if vt > V[k0] else -1)
        j = sub.param.size - 1
        assert sub.param[j] == pytest.approx(vt, abs=1e-12) and sub.n_unstable[j] == 0
        c = orbit_measures(sub, j)
        t, X = sub.orbit(j, 400)
        m, _ = simulated_cycle(prm, vt, FZ, t_settle=20.0, t_measure=1.0, x0=X[0])
        assert m.drift < 1e-8
        assert abs(m.amplitude - c.amplitude) / c.amplitude < 1e-7
        amps.append(m.amplitude)
    assert abs(amps[0] - amps[1]) / amps[1] > 5e-3                # two distinct cycles
