"""Hostile input and interruption (issue 14): no wrong verdict, no traceback, nothing lost.

Every case drives the command line and checks the exit code (0 done, 1 incomplete or failed,
2 bad input, 130 interrupted), that stderr is one line without a traceback, and that no output
claims a verdict. Bad input is refused before any work (in-process runs of ``main``); SIGINT is
sent to real processes at several moments of ``simulate``, ``branch`` and ``path``, and the
same run repeated without the interrupt gives the known result, of which the saved partial
result is the beginning.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from _cli import run

from gear.parameters import operating_envelope, validate_operating_point
from reduced_model import Impulse, Parameters, linear_analysis, simulate
from reduced_model.errors import ParameterError
from reduced_model.io import ResultFileError
from gear.timeseries import SimulationResult

# the take-off path of tests/test_operations.py: one stable psi-shimmy interval from the Hopf
# point at V = 4.4775228 m/s (Fz = 2e5 N) to the end of the path
PATH_CSV = "V_mps,Fz_N\n1,1.5e5\n4.4775228030905,2e5\n60,2e5\n"


def one_line(err: str) -> str:
    """The message of a failed command (asserting it is one line, without a traceback)."""
    lines = [ln for ln in err.replace("\r", "\n").splitlines() if ln.strip()]
    assert "Traceback" not in err, err
    assert len(lines) == 1, err
    return lines[0]


# ------------------------------------------------------------------------- refused inputs
@pytest.fixture
def files(tmp_path: Path) -> Path:
    """Input files a hostile user might give."""
    (tmp_path / "exists.txt").write_text("not a directory\n")
    (tmp_path / "dir").mkdir()
    (tmp_path / "dir.png").mkdir()
    (tmp_path / "trunc.json").write_text('{"mu": 3.0, "c_psi": 3')
    (tmp_path / "latin1.json").write_bytes('{"mu": 3.0, "c_psi": "\xe9"}'.encode("latin-1"))
    (tmp_path / "list.json").write_text("[1, 2, 3]")
    (tmp_path / "text.json").write_text('{"c_psi": "abc"}')
    (tmp_path / "unknown.json").write_text('{"c_psy": 300}')
    (tmp_path / "swapped.csv").write_text("200000,4\n250000,60\n")
    (tmp_path / "latin1.csv").write_bytes("V [m/s],Fz [N]\n1,2e5\n\xb5,3e5\n".encode("latin-1"))
    (tmp_path / "empty.csv").write_text("# nothing\n\n")
    (tmp_path / "units.csv").write_text("V [mph],Fz [N]\n1,2e5\n10,2e5\n")
    (tmp_path / "big.csv").write_text("V_mps,Fz_N\n" + "".join(
        f"{1 + i * 1e-3:.4f},{2e5 + (i % 7) * 1e3:g}\n" for i in range(10_001)))
    r = simulate(Parameters(), 40.0, 2e5, 1.0, sample_rate=100.0)
    r.save(str(tmp_path / "run.npz"))
    raw = (tmp_path / "run.npz").read_bytes()
    (tmp_path / "trunc.npz").write_bytes(raw[: len(raw) // 2])
    np.savez(tmp_path / "foreign.npz", a=np.zeros(3))
    (tmp_path / "pickled.npz").write_bytes(b"\x80\x04\x95" + os.urandom(40))
    return tmp_path


SIM = ["simulate", "--mu", "0", "--v", "40", "--fz", "2e5", "--t-end", "3"]
TAKEOFF = ["path", "--mu", "0", "--takeoff", "--static-load", "3e5", "--vr", "70"]

REFUSED = [
    # operating envelope, numbers, types of option values
    (["linear", "--mu", "0", "--v", "1e-20", "--fz", "2e5"], "operating envelope"),
    (["linear", "--mu", "0", "--v", "40", "--fz", "1e9"], "operating envelope"),
    (["linear", "--mu", "0", "--v", "40", "--fz", "1e300"], "operating envelope"),
    (["linear", "--mu", "0", "--v", "1e-300", "--fz", "2e5"], "operating envelope"),
    (["linear", "--mu", "0", "--v", "40", "--fz", "-2e5"], "must be >= 0"),
    (["linear", "--mu", "0", "--v", "-inf", "--fz", "2e5"], "must be > 0"),
    (["linear", "--mu", "0", "--v", "40", "--fz", "nan"], "--fz"),
    (["linear", "--mu", "-95", "--v", "40", "--fz", "2e5"], "--mu"),
    (SIM + ["--param", "mu=200"], "use --mu"),
    (SIM + ["--param", "rho=5"], "use --rho"),
    (SIM + ["--param", "c_psi=1", "--param", "c_psi=2"], "twice"),
    (SIM + ["--param", "c_psi=abc"], "not a number"),
    (SIM + ["--init", "psi=5", "--init", "psi=5"], "twice"),
    (SIM + ["--impulse", "psi:1:1:1e-20"], "shorter than the simulation resolves"),
    (SIM[:-1] + ["10", "--impulse", "delta:9.99:10"], "--t-end"),
    (SIM[:-1] + ["0.5"], "--t-end"),
    (SIM[:-1] + ["1e5"], "--max-memory"),
    (SIM[:-1] + ["1e9"], "--max-memory"),
    (["branch", "--mu", "0", "--fz", "2e5", "--ntst", "1e9"], "--ntst"),
    (["branch", "--mu", "0", "--fz", "2e5", "--ntst", "1000000000"], "--ntst"),
    (["branch", "--mu", "0", "--fz", "2e5", "--v-max", "500"], "operating envelope"),
    (["diagram", "--mu", "0", "--fz-max", "2e7"], "operating envelope"),
    (["atlas", "--mu", "0,100", "--out", "{tmp}/atlas"], "--mu"),
    (["damper", "--mu", "0", "--param", "mu=3"], "use --mu"),
    (TAKEOFF[:-2] + ["--vr", "900"], "operating envelope"),
    # (report takes --rho/--param/--params like the other commands since issue 10; out of
    # range they are refused before any work as elsewhere)
    (["report", "--mu", "0", "--rho", "95", "--out", "{tmp}/rep"], "--rho: 95 deg must be in"),
    # output paths, before any work
    (SIM + ["--out", "{tmp}/exists.txt"], "is an existing file"),
    (SIM + ["--out", "{tmp}/run2.npz"], "names a directory"),
    (SIM + ["--out", "/proc/mlg-shimmy-test"], "cannot write"),
    (SIM + ["--plot", "{tmp}/dir"], "unknown extension"),
    (SIM + ["--plot", "{tmp}/dir.png"], "is a directory"),
    (SIM + ["--plot", "{tmp}/fig.txt"], "unknown extension"),
    (SIM + ["--plot", "{tmp}/exists.txt/fig.png"], "is not a directory"),
    (TAKEOFF + ["--out", "{tmp}/exists.txt"], "is an existing file"),
    (["diagram", "--mu", "0", "--out", "{tmp}/exists.txt"], "is an existing file"),
    # input files
    (SIM + ["--params", "{tmp}/missing.json"], "no such file"),
    (SIM + ["--params", "{tmp}/dir"], "is a directory"),
    (SIM + ["--params", "{tmp}/trunc.json"], "not valid JSON"),
    (SIM + ["--params", "{tmp}/latin1.json"], "not UTF-8"),
    (SIM + ["--params", "{tmp}/list.json"], "not an object"),
    (SIM + ["--params", "{tmp}/text.json"], "is not a number"),
    (SIM + ["--params", "{tmp}/unknown.json"], "unknown parameter"),
    (["path", "--mu", "0", "--csv", "{tmp}/swapped.csv"], "swapped"),
    (["path", "--mu", "0", "--csv", "{tmp}/latin1.csv"], "not UTF-8"),
    (["path", "--mu", "0", "--csv", "{tmp}/empty.csv"], "no (V, Fz) rows"),
    (["path", "--mu", "0", "--csv", "{tmp}/units.csv"], "'mph'"),
    (["path", "--mu", "0", "--csv", "{tmp}/big.csv"], "more than 10000 rows"),
    (["path", "--mu", "0", "--csv", "{tmp}/dir"], "is a directory"),
    (TAKEOFF + ["--diagram", "{tmp}/trunc.npz"], "truncated or corrupted"),
    (TAKEOFF + ["--diagram", "{tmp}/foreign.npz"], "not a result saved by mlg-shimmy"),
    (TAKEOFF + ["--diagram", "{tmp}/pickled.npz"], "not an .npz archive"),
    (TAKEOFF + ["--diagram", "{tmp}/run.npz"], "holds a SimulationResult"),
]


@pytest.mark.parametrize("argv,fragment", REFUSED, ids=[f"{a[0]}-{f}-{i}" for i, (a, f)
                                                         in enumerate(REFUSED)])
def test_refused_before_work(capsys, files: Path, argv: list[str], fragment: str) -> None:
    before = sorted(p.name for p in files.iterdir())
    code, out, err = run(capsys, *[a.replace("{tmp}", str(files)) for a in argv])
    assert code == 2
    assert fragment in one_line(err)
    assert out == ""                                     # no verdict, no partial output
    assert sorted(p.name for p in files.iterdir()) == before   # nothing written


def test_envelope_lifted_for_research(capsys) -> None:
    code, out, err = run(capsys, "linear", "--mu", "0", "--v", "600", "--fz", "2e5",
                         "--outside-envelope", "--json")
    assert code == 0, err
    assert len(json.loads(out)["eigenvalues"]) == 7
    with pytest.raises(ParameterError, match=r"V in \[0.05, 400\] m/s, Fz in \[0, 1e\+07\] N"):
        validate_operating_point(600.0, 2e5)
    with operating_envelope(None):
        assert validate_operating_point(600.0, 2e5) == (600.0, 2e5)


# ------------------------------------------------------------------------- no verdict
def test_incomplete_branch_gives_no_verdict(capsys, tmp_path: Path) -> None:
    out_dir = tmp_path / "b"
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--no-isolas",
                         "--max-steps", "5", "--out", str(out_dir))
    assert code == 1
    assert one_line(err).startswith("mlg-shimmy branch: incomplete (max_steps)")
    assert out.startswith("INCOMPLETE") and "stable" not in out
    from analyses.bifurcation import BifurcationDiagram
    d = BifurcationDiagram.load(str(out_dir / "branches.npz"))
    assert d.status == "max_steps" and not d.status.complete
    assert json.loads((out_dir / "branches.json").read_text())["status"] == "max_steps"
    code, out, err = run(capsys, "branch", "--mu", "0", "--fz", "2e5", "--no-isolas",
                         "--max-steps", "5", "--json")
    assert code == 1 and out == "" and "incomplete" in one_line(err)


def test_incomplete_path_gives_no_verdict(capsys, tmp_path: Path) -> None:
    csv = tmp_path / "p.csv"
    csv.write_text(PATH_CSV)
    code, out, err = run(capsys, "path", "--mu", "0", "--csv", str(csv), "--no-isolas",
                         "--max-steps", "3")
    assert code == 1
    assert "incomplete" in one_line(err)
    assert "no shimmy risk" not in out and "risk table" not in out
    code, out, err = run(capsys, "path", "--mu", "0", "--csv", str(csv), "--no-isolas",
                         "--max-steps", "3", "--json")
    assert code == 1 and out == ""


# ------------------------------------------------------------------------- API types
def test_api_number_types() -> None:
    p = Parameters()
    for bad in (True, np.True_, "3", b"3", None, [3.0], 1 + 0j):
        with pytest.raises(ParameterError, match="is not a number"):
            Parameters(mu=bad)
        with pytest.raises(ParameterError, match="is not a number"):
            validate_operating_point(bad, 2e5)
        with pytest.raises(ParameterError, match="is not a number"):
            simulate(p, 40.0, 2e5, bad)
        with pytest.raises(ParameterError, match="is not a number"):
            Impulse("psi", bad, 1e3)
    assert Parameters(mu=np.int64(7), c_psi=np.float32(600.0)).mu == 7.0
    la = linear_analysis(p, np.int64(40), np.float64(2e5))
    assert la.leading().dominant_dof == "psi"
    run_ = simulate(p, np.float32(40.0), np.int64(200_000), np.int64(2),
                    impulses=[Impulse("delta", np.int64(1), np.float64(1e3))])
    assert run_.t[-1] == 2.0 and run_.status == "completed"
    with pytest.raises(ParameterError, match="at least"):
        run_.steady_state(min_duration=3.0)


def test_saved_results_are_checked(tmp_path: Path) -> None:
    r = simulate(Parameters(), 40.0, 2e5, 1.0, sample_rate=200.0)
    bad = SimulationResult(t=r.t, x=np.where(r.t[:, None] > 0.5, np.nan, r.x), params=r.params,
                           V=r.V, Fz=r.Fz, stats=r.stats)
    bad.save(str(tmp_path / "nan.npz"))
    with pytest.raises(ResultFileError, match="nan.npz.*finite"):
        SimulationResult.load(str(tmp_path / "nan.npz"))
    short = SimulationResult(t=r.t, x=r.x[:-3], params=r.params, V=r.V, Fz=r.Fz, stats=r.stats)
    short.save(str(tmp_path / "shape.npz"))
    with pytest.raises(ResultFileError, match=r"shape"):
        SimulationResult.load(str(tmp_path / "shape.npz"))
    r.save(str(tmp_path / "ok.npz"))
    with np.load(tmp_path / "ok.npz") as z:
        meta, arrays = json.loads(str(z["__meta__"])), {k: z[k] for k in z.files}
    assert meta["__class__"] == "SimulationResult" and meta["__format__"] == 1
    for key, value, fault in (("__format__", 99, "newer"), ("__class__", "HopfScan", "holds a")):
        arrays["__meta__"] = np.array(json.dumps({**meta, key: value}))
        np.savez(tmp_path / "edited.npz", **arrays)
        with pytest.raises(ResultFileError, match=fault):
            SimulationResult.load(str(tmp_path / "edited.npz"))
    arrays["__meta__"] = np.array(json.dumps(meta))
    arrays["x"] = arrays["x"] * 1.0001                      # a changed value
    np.savez(tmp_path / "edited.npz", **arrays)
    with pytest.raises(ResultFileError, match="checksum"):
        SimulationResult.load(str(tmp_path / "edited.npz"))
    back = SimulationResult.load(str(tmp_path / "ok.npz"))
    assert np.array_equal(back.x, r.x) and back.status == "completed"


# ------------------------------------------------------------------------- interruption
def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


class _Process:
    """A CLI process whose stderr is collected while it runs."""

    def __init__(self, argv: list[str]) -> None:
        self.t0 = time.perf_counter()
        # SIGINT at its default in the child even where this run inherited it ignored (a
        # background job of a non-interactive shell): Python then installs its handler
        self.p = subprocess.Popen([sys.executable, "-m", "mlg_shimmy.cli", *argv],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  preexec_fn=_default_sigint)
        self.err = bytearray()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        while chunk := self.p.stderr.read1(4096):
            self.err += chunk

    def wait_for(self, marker: bytes, timeout: float = 60.0) -> None:
        while marker not in self.err:
            assert self.p.poll() is None, f"finished before {marker!r}: {self.err.decode()}"
            assert time.perf_counter() - self.t0 < timeout, self.err.decode()
            time.sleep(0.005)

    def wait_for_imports(self, timeout: float = 60.0) -> None:
        """Until the child's Python imports numpy (its SIGINT handler is installed before any
        import): a signal sent earlier, on a loaded machine, kills the interpreter while it
        starts, before any of the program runs. Where /proc is missing, 0.3 s."""
        maps = Path(f"/proc/{self.p.pid}/maps")
        if not maps.exists():
            time.sleep(0.3)
            return
        while True:
            try:
                if "numpy" in maps.read_text():
                    return
            except OSError:
                return                                   # finished: interrupt() reports it
            assert time.perf_counter() - self.t0 < timeout, self.err.decode()
            time.sleep(0.002)

    def interrupt(self) -> tuple[int, str, str]:
        self.p.send_signal(signal.SIGINT)
        out = self.p.stdout.read().decode()
        code = self.p.wait(timeout=120)
        self._reader.join(timeout=10)
        return code, out, self.err.decode()


def _interrupted(argv: list[str], marker: bytes | None, delay: float) -> str:
    """Run the CLI, send SIGINT ``delay`` s after ``marker`` appears on stderr (after the
    child's Python began importing its modules if None); assert exit 130, no traceback, no output on stdout; return the last line of
    stderr. (On a machine fast enough to finish first the run must have ended normally:
    then '' is returned and the caller checks the complete result.)"""
    proc = _Process(argv)
    if marker is not None:
        proc.wait_for(marker)
    else:
        proc.wait_for_imports()
    time.sleep(delay)
    code, out, err = proc.interrupt()
    assert "Traceback" not in err, err
    lines = [ln for ln in err.replace("\r", "\n").splitlines() if ln.strip()]
    if code == 0:
        assert "interrupted" not in err, err
        return ""
    assert code == 130, err
    assert out == ""
    assert "interrupted" in lines[-1], err
    return lines[-1]


@pytest.mark.slow
def test_interrupted_report(tmp_path: Path) -> None:
    # during the comparison's simulations (reduced and multibody, whose tyre force is an
    # Exudyn user function): exit 130, one line, no report
    for k, delay in enumerate((2.0, 5.0)):
        out_dir = tmp_path / f"r{k}"
        line = _interrupted(["report", "--mu", "0", "--progress", "--out", str(out_dir)],
                            b"cross-validation report", delay)
        if line:
            assert line.startswith("mlg-shimmy report: interrupted before the report was "
                                   "written"), line
            assert not (out_dir / "summary.json").exists()


@pytest.mark.slow
def test_interrupted_simulate(capsys, tmp_path: Path) -> None:
    args = ["simulate", "--mu", "0", "--v", "40", "--fz", "2e5", "--t-end", "400"]
    # while the modules load (as numpy loads, almost surely: on a fast, warm machine the run
    # may already be integrating, and then it must end as an interrupted run does)
    line = _interrupted(args + ["--out", str(tmp_path / "s0")], None, 0.0)
    if line.endswith("while starting; nothing computed"):
        assert line == "mlg-shimmy: interrupted while starting; nothing computed"
        assert not (tmp_path / "s0").exists()
    elif "partial result saved" in line:     # beside the complete result's name
        assert json.loads((tmp_path / "s0" / "simulation.partial.json").read_text()
                          )["status"] == "interrupted"
    elif "interrupted after saving" in line:     # the interrupt came after the save
        assert json.loads((tmp_path / "s0" / "simulation.json").read_text()
                          )["status"] == "completed"
    else:
        assert "nothing saved" in line and not (tmp_path / "s0" / "simulation.json").exists()
    # during the integration (in the compiled integrator, almost surely)
    out_dir = tmp_path / "s1"
    line = _interrupted(args + ["--progress", "--out", str(out_dir)], b"simulate V=", 0.15)
    partials = []
    if not line:
        assert json.loads((out_dir / "simulation.json").read_text())["status"] == "completed"
    elif "partial result saved" in line:
        assert json.loads((out_dir / "simulation.partial.json").read_text())["status"] == \
            "interrupted"
        partials.append(SimulationResult.load(str(out_dir / "simulation.partial.npz")))
    elif "interrupted after saving" in line:
        assert json.loads((out_dir / "simulation.json").read_text())["status"] == "completed"
    else:
        assert "nothing saved" in line and not (out_dir / "simulation.json").exists()
    # the same run, uninterrupted, into the same directory: the known answer (Fig. 7), and
    # the partial run is its beginning
    full_dir = out_dir
    code, out, err = run(capsys, *args, "--out", str(full_dir), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["status"] == "completed" and d["dominant_dof"] == "psi"
    assert d["psi_amplitude_deg"] == pytest.approx(8.98, abs=0.01)
    assert d["dominant_freq_hz"]["psi"] == pytest.approx(10.61, abs=0.01)
    full = SimulationResult.load(str(full_dir / "simulation.npz"))
    assert full.status == "completed" and full.t[-1] == 400.0
    assert json.loads((full_dir / "simulation.json").read_text())["status"] == "completed"
    for part in partials:
        assert part.status == "interrupted" and 0 < part.t.size < full.t.size
        np.testing.assert_allclose(part.x, full.x[:part.t.size], rtol=1e-9, atol=1e-12)


@pytest.mark.slow
def test_interrupted_branch(capsys, tmp_path: Path) -> None:
    from analyses.bifurcation import BifurcationDiagram

    args = ["branch", "--mu", "0", "--fz", "2e5", "--no-isolas"]
    partials = []
    for k, (marker, delay) in enumerate(((b"equilibria in V", 0.0), (b"cycles in V", 0.3))):
        out_dir = tmp_path / f"b{k}"
        line = _interrupted(args + ["--progress", "--out", str(out_dir)], marker, delay)
        if not line:
            assert BifurcationDiagram.load(str(out_dir / "branches.npz")).status == "completed"
        elif "partial result saved" in line:     # beside the complete result's name
            assert "branches.partial.npz" in line
            d = BifurcationDiagram.load(str(out_dir / "branches.partial.npz"))
            assert d.status == "interrupted"
            assert json.loads((out_dir / "branches.partial.json").read_text())["status"] == \
                "interrupted"
            assert not (out_dir / "branches.npz").exists()
            partials.append(d)
        elif "interrupted after saving" in line:   # the interrupt came after the save
            assert str(out_dir / "branches.npz") in line
            assert BifurcationDiagram.load(str(out_dir / "branches.npz")).status == "completed"
        else:
            assert "nothing saved" in line and not (out_dir / "branches.npz").exists()
    out_dir = tmp_path / "b1"
    code, out, err = run(capsys, *args, "--out", str(out_dir), "--json")
    assert code == 0, err
    (b,) = json.loads(out)["branches"]
    assert [s["type"] for s in b["special_points"]] == ["H", "H"]
    ((v0, v1, dof),) = b["stable_intervals"]
    assert (v0, v1, dof) == (pytest.approx(4.4775, abs=1e-4), pytest.approx(128.352, abs=1e-3),
                             "psi")
    full = BifurcationDiagram.load(str(out_dir / "branches.npz"))
    assert full.status == "completed"
    assert not (out_dir / "branches.partial.npz").exists()     # superseded
    for part in partials:
        for pb, fb in zip(part.branches, full.branches):
            n = pb.param.size
            np.testing.assert_allclose(pb.param, fb.param[:n], rtol=1e-9)


@pytest.mark.slow
def test_interrupted_path(capsys, tmp_path: Path) -> None:
    csv = tmp_path / "p.csv"
    csv.write_text(PATH_CSV)
    args = ["path", "--mu", "0", "--csv", str(csv), "--no-isolas"]
    for k, (marker, delay) in enumerate(((b"equilibria in s", 0.0), (b"cycles in s", 0.05))):
        out_dir = tmp_path / f"p{k}"
        line = _interrupted(args + ["--progress", "--out", str(out_dir)], marker, delay)
        saved = out_dir / "risk.json"
        if not line:
            assert json.loads(saved.read_text())["status"] == "completed"
            continue
        if saved.exists():           # what was saved says it is partial
            assert json.loads(saved.read_text())["status"] == "interrupted"
        assert ("partial result saved" in line) == (out_dir / "risk.npz").exists()
    out_dir = tmp_path / "p1"
    code, out, err = run(capsys, *args, "--out", str(out_dir), "--json")
    assert code == 0, err
    (sh,) = [r for r in json.loads(out) if r["kind"] == "stable_shimmy"]
    assert sh["v_start"] == pytest.approx(4.4775228, abs=1e-6) and sh["dominant_dof"] == "psi"
    assert json.loads((out_dir / "risk.json").read_text())["status"] == "completed"


def test_interrupt_inside_compiled_code_is_recognised() -> None:
    from continuation.interrupt import InterruptScope, check, is_interrupt

    def chained(*excs: BaseException, explicit: bool = True) -> BaseException:
        # the last exception, raised from (or, explicit=False, while handling) the one before
        for prev, nxt in zip(excs, excs[1:]):
            if explicit:
                nxt.__cause__ = prev
            else:
                nxt.__context__ = prev
        return excs[-1]

    dispatcher = "CPUDispatcher(<function dopri5>) returned a result with an exception set"
    assert is_interrupt(chained(KeyboardInterrupt(), SystemError(dispatcher)))
    assert not is_interrupt(SystemError("unrelated")) and not is_interrupt(ValueError())
    # an extension that runs a Python callback (Exudyn's user functions) raises its own
    # error *from* the interrupt; an error merely raised while one was handled is not one
    user = "Error in Python USER FUNCTION"
    assert is_interrupt(chained(KeyboardInterrupt(), RuntimeError(user)))
    # ... also through a SystemError in between (the tyre's user function: Python reports
    # "returned a result with an exception set", Exudyn raises its ModelError from that)
    assert is_interrupt(chained(KeyboardInterrupt(), SystemError(
        "<function lambda_rate> returned a result with an exception set"), RuntimeError(user)))
    assert not is_interrupt(chained(KeyboardInterrupt(), RuntimeError("a later failure"),
                                    explicit=False))
    with InterruptScope() as scope:
        check()                                   # nothing happened yet
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10_000):               # the handler runs between bytecodes
                math.sqrt(2.0)
                time.sleep(0.001)
        assert scope.interrupted
        with pytest.raises(KeyboardInterrupt):
            check()                               # later loops stop too
    check()                                       # outside the scope: nothing


def test_interrupt_during_an_extension_import_at_startup(monkeypatch) -> None:
    """SIGINT while numpy's C extension imports ``datetime`` reaches the CLI as an
    ImportError (PyCapsule_Import swallows the KeyboardInterrupt): exit 130 with the
    startup message, not a traceback; an ImportError with no interrupt stays an error."""
    from mlg_shimmy import cli

    def interrupted_import() -> None:
        try:
            signal.raise_signal(signal.SIGINT)
            for _ in range(10_000):               # the handler runs between bytecodes
                time.sleep(0.0001)
        except KeyboardInterrupt:
            raise ImportError('PyCapsule_Import could not import module "datetime"') from None

    monkeypatch.setattr(cli, "build_parser", interrupted_import)
    with pytest.raises(SystemExit) as stop:
        cli.main(["linear"])
    assert stop.value.code == 130

    def broken_import() -> None:
        raise ImportError("no module named nothing")

    monkeypatch.setattr(cli, "build_parser", broken_import)
    with pytest.raises(ImportError, match="nothing"):
        cli.main(["linear"])
