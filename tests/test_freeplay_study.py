"""The freeplay study (issue 26, docs/freeplay.md): cycle branches in V with the speed range of
freeplay-induced shimmy, the (V, d) fold curves against the one-parameter folds, the branch
in d against a simulation, the c_psi for an amplitude bound against a simulation, and the
CLI."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from continuation import ContinuationSettings, Window, continuation
from reduced_model import Parameters
from reduced_model.freeplay_cycles import orbit_measures, simulated_cycle
from analyses.freeplay_study import (FreeplayStudy, branch_in_freeplay,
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


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mlg_shimmy.cli", "freeplay", *args],
                          capture_output=True, text=True, timeout=600)


def test_cli_freeplay(tmp_path) -> None:
    bad = _cli("--mu", "0", "--fz", "2e5", "--freeplay", "0.5,-1")
    assert bad.returncode == 2 and "--freeplay" in bad.stderr
    bad = _cli("--mu", "0", "--fz", "2e5", "--freeplay", "0.5", "--smoothing", "2")
    assert bad.returncode == 2 and "--smoothing" in bad.stderr
    r = _cli("--mu", "0", "--fz", "2e5", "--freeplay", "0.5", "--v-min", "2.5", "--v-max",
             "3.5", "--v-start", "3", "--json", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["v_linear_hopf"] is None                  # none in [2.5, 3.5] m/s
    (rng,) = out["branches"][0]["shimmy_ranges"]
    assert (rng["v_lo"], rng["v_hi"]) == (2.5, 3.5)
    assert FreeplayStudy.load(str(tmp_path / "freeplay.npz")).branches[0].d == 0.5
    # NTST 40: the multipliers of some orbits fail their check near V 3 m/s; the range stops
    # there as 'unknown', not as a bifurcation
    r = _cli("--mu", "0", "--fz", "2e5", "--freeplay", "0.5", "--v-min", "2.5", "--v-max",
             "3.5", "--v-start", "3", "--ntst", "40")
    assert r.returncode == 0, r.stderr
    assert "(unknown)" in r.stdout and "refine the mesh" in r.stdout
