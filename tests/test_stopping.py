"""Stopping is clean (issue 28): Ctrl-C and SIGTERM end every worker process within seconds,
whoever receives the signal; an interrupted result never replaces a complete one."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from tests._cli import run

ROOT = Path(__file__).resolve().parents[1]
#: A small atlas: four panels on two workers, each panel a few seconds of work at least.
ATLAS = ["atlas", "--mu", "0,24,60,90", "--slices", "4", "--v-max", "150", "--fz-max", "4e5"]


def _start(argv: list[str]) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen([sys.executable, "-m", "mlg_shimmy.cli", *argv], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _workers(proc: subprocess.Popen, n: int, timeout: float = 120.0) -> list[psutil.Process]:
    """Wait until ``proc`` has ``n`` child processes (the pool) and return them."""
    t0 = time.monotonic()
    me = psutil.Process(proc.pid)
    while time.monotonic() - t0 < timeout:
        assert proc.poll() is None, proc.stderr.read().decode()
        kids = [k for k in me.children(recursive=True) if k.is_running()]
        if len(kids) >= n:
            return kids
        time.sleep(0.2)
    raise AssertionError("the pool's workers did not start")


@pytest.mark.slow
@pytest.mark.parametrize("sig, to_group, code", [
    (signal.SIGINT, True, 130), (signal.SIGTERM, True, 143),
    (signal.SIGINT, False, 130), (signal.SIGTERM, False, 143)])
def test_atlas_stops_with_its_workers(tmp_path: Path, sig, to_group: bool, code: int) -> None:
    proc = _start(ATLAS + ["--out", str(tmp_path / "atlas")])
    kids = _workers(proc, 2)
    time.sleep(3.0)                       # the workers are inside their panels
    t0 = time.monotonic()
    if to_group:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    try:
        out, err = proc.communicate(timeout=20)   # stdout/stderr closed by every process
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    took = time.monotonic() - t0
    alive = [k.pid for k in kids if k.is_running() and k.status() != psutil.STATUS_ZOMBIE]
    for pid in alive:
        os.kill(pid, signal.SIGKILL)
    assert not alive, f"workers left running: {alive}"
    assert proc.returncode == code, err.decode()
    assert took < 10.0, took
    text = err.decode()
    assert "Traceback" not in text, text
    assert "interrupted" in text.strip().splitlines()[-1], text
    assert out == b""
    # no finished panel replaced by a partial one: every mu_*.npz is a finished panel
    from analyses.atlas import load_panel
    for f in (tmp_path / "atlas").glob("mu_*.npz"):
        if ".partial" not in f.name:
            d, why = load_panel(f)
            assert d is not None, why


def test_partial_names(tmp_path: Path) -> None:
    from mlg_shimmy._common import partial_name, result_file

    assert partial_name("branches.npz") == "branches.partial.npz"
    assert partial_name("mu_0.npz") == "mu_0.partial.npz"
    (tmp_path / "branches.partial.npz").write_bytes(b"old partial")
    assert result_file(tmp_path, "branches.npz", True) == tmp_path / "branches.partial.npz"
    assert (tmp_path / "branches.partial.npz").exists()
    # a complete result removes the stale partial file of its name
    assert result_file(tmp_path, "branches.npz", False) == tmp_path / "branches.npz"
    assert not (tmp_path / "branches.partial.npz").exists()


def test_report_diagram_workers_refused(capsys) -> None:
    code, out, err = run(capsys, "report", "--diagram-workers", "0")
    assert code == 2 and "--diagram-workers" in err and "[1, 64]" in err


@pytest.mark.slow
def test_sigterm_during_branch_saves_beside(tmp_path: Path) -> None:
    from analyses.bifurcation import BifurcationDiagram

    out_dir = tmp_path / "b"
    out_dir.mkdir()
    earlier = out_dir / "branches.npz"          # stands for a complete earlier result
    earlier.write_bytes(b"a complete result of an earlier run")
    # with the isola search (several seconds of simulation after the cycles): without it
    # the whole run ended within the 0.5 s below on an idle machine, and the SIGTERM then
    # met the finished process at exit (killed, -15) instead of a run to interrupt
    proc = _start(["branch", "--mu", "0", "--fz", "2e5", "--progress",
                   "--out", str(out_dir)])
    err = bytearray()
    t0 = time.monotonic()
    while b"cycles in V" not in err:             # stderr read as it comes (progress bars)
        chunk = os.read(proc.stderr.fileno(), 4096)
        assert chunk, err.decode()
        err += chunk
        assert time.monotonic() - t0 < 240, err.decode()
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    out, rest = proc.communicate(timeout=30)
    text = (err + rest).decode()
    assert proc.returncode == 143, text
    assert "Traceback" not in text
    last = text.replace("\r", "\n").strip().splitlines()[-1]
    assert "interrupted" in last and "branches.partial.npz" in last, last
    assert earlier.read_bytes() == b"a complete result of an earlier run"
    d = BifurcationDiagram.load(str(out_dir / "branches.partial.npz"))
    assert d.status == "interrupted" and d.hopf.hopf      # the finished work is kept
