"""The atlas on a Dask cluster that loses a worker in the middle of the run, and the atlas
with a damaged panel file (tiny panels of straight-rolling slices, so that it stays fast)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from analyses.atlas import AtlasWarning, atlas, load_panel, panel_path
from continuation.settings import Status

KW = dict(cycles=False, curves=False, n_slices=8, v_max=60.0, fz_max=3e5)


def _start_worker(address: str, log) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                             "--nthreads", "1", "--no-nanny", "--no-dashboard",
                             "--death-timeout", "60"], stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def test_atlas_survives_a_killed_worker(tmp_path) -> None:
    distributed = pytest.importorskip("dask.distributed")
    mus = [0.0, 20.0, 40.0, 60.0, 90.0]
    atlas([0.0], tmp_path, workers=1, **KW)              # one panel saved before the run
    before = panel_path(tmp_path, 0.0).stat().st_mtime_ns
    writes: dict[float, int] = {}
    stamps: dict[float, int] = {}
    killed: dict = {}
    kill_first_box: list = [None]

    def on_saved(m, path):
        writes[m] = writes.get(m, 0) + 1
        stamps[m] = path.stat().st_mtime_ns
        if kill_first_box[0] is not None and "pid" not in killed:
            kill_first_box[0]()

    log = open(tmp_path / "workers.log", "wb")
    with distributed.LocalCluster(n_workers=0, processes=True, dashboard_address=":0",
                                  host="127.0.0.1", scheduler_port=0) as cluster, \
            distributed.Client(cluster.scheduler_address) as client:
        procs = [_start_worker(cluster.scheduler_address, log) for _ in range(2)]
        try:
            client.wait_for_workers(2, timeout=60)
            pid_of = client.run(os.getpid)              # worker address -> process id

            def kill_first():
                # when the first panel of this run is saved (in the client, before the next
                # result is taken): kill a worker that holds a panel still to be computed
                # (the scheduler assigns the panels to the workers at once; a thread polling
                # for a running panel lost the race to fast panels)
                busy = [ws for ws in client.processing().items() if ws[1]]
                addr = busy[0][0] if busy else next(iter(pid_of))
                killed["running"] = list(busy[0][1]) if busy else []
                os.kill(pid_of[addr], signal.SIGKILL)
                killed["pid"] = pid_of[addr]

            kill_first_box[0] = kill_first
            ds = atlas(mus, tmp_path, client=client, on_saved=on_saved, **KW)
        finally:
            for p in procs:
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGTERM)
            forced = set()          # a worker that does not shut down on SIGTERM in 20 s
            for p in procs:
                try:
                    p.wait(20)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait(20)
                    forced.add(p.pid)
            log.close()
    assert killed.get("pid") in [p.pid for p in procs] and killed["running"]
    # exactly one worker died of the test's SIGKILL during the run
    assert [p.pid for p in procs if p.returncode == -signal.SIGKILL
            and p.pid not in forced] == [killed["pid"]]
    # the run finished, every panel is complete, on disk and as returned
    assert [d.params.mu for d in ds] == mus
    for m in mus:
        d, why = load_panel(panel_path(tmp_path, m))
        assert d is not None, why
        assert d.status is Status.COMPLETED and len(d.slices) == KW["n_slices"]
    # nothing saved was computed again: the panel saved before is untouched, every other
    # panel was written exactly once (a recomputed panel would be written a second time)
    assert panel_path(tmp_path, 0.0).stat().st_mtime_ns == before and 0.0 not in writes
    assert writes == {m: 1 for m in mus[1:]}
    assert all(panel_path(tmp_path, m).stat().st_mtime_ns == stamps[m] for m in mus[1:])


def test_damaged_panel_is_computed_again_with_a_warning(tmp_path) -> None:
    good = atlas([40.0], tmp_path, workers=1, **KW)[0]
    path = panel_path(tmp_path, 40.0)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])                # truncated
    with pytest.warns(AtlasWarning, match="cannot be read"):
        (again,) = atlas([40.0], tmp_path, workers=1, **KW)
    def same(d):
        return {k: v for k, v in d.to_json().items() if k != "timings"}
    assert same(again) == same(good)
    assert load_panel(path)[0] is not None
    path.write_bytes(b"not a panel at all")               # foreign: detected the same way
    assert "cannot be read" in load_panel(path)[1]
