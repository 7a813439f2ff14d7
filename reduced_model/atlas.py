"""The side-stay study: two-parameter diagrams for a list of mu values (Figs. 11 and 12).

Panels are independent, so they run in parallel: on a local process pool by default, or on a
Dask cluster (``dask.distributed``, the optional extra ``mlg-shimmy[dask]``) when a scheduler
address (or a ``Client``) is given.

Saving and resuming
-------------------
Every finished panel is written at once to ``<out>/mu_<mu>.npz``, atomically, by the process
that called :func:`atlas` (a panel is computed on a worker and sent back as the bytes of that
file, so a cluster needs no shared file system). A rerun loads the panels that exist and
computes only the others, so an interrupted atlas loses nothing that was finished:

* a panel file that cannot be read (truncated, foreign, damaged, a newer format: the load
  raises :class:`~continuation.io.ResultFileError`, a ``ValueError``, or an
  ``OSError``) is computed again, with an :class:`AtlasWarning` naming the file and the fault;
* a panel saved with status ``interrupted`` (stopped by the user) is computed again; panels
  that ran to their end with another status (``failed``, ``max_steps``) are results and are
  kept.

Failures of workers
-------------------
On a Dask cluster, a task whose worker dies is given to another worker by the scheduler; the
panel job first looks for a complete panel file (on a shared file system) and returns at once
if there is one, so a panel that was saved is never computed again, and panels that were being
computed on the lost worker are simply computed elsewhere. With ``allowed_failures`` (Dask's
default 3) a panel whose workers keep dying is reported as an error.
"""

from __future__ import annotations

import os
import tempfile
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from continuation.io import atomic_write_bytes
from continuation.settings import Status
from .diagram2d import Diagram2D, two_parameter_diagram
from .errors import ParameterError
from .parameters import Parameters

__all__ = ["atlas", "panel_path", "load_panel", "PAPER_MU_LIST", "AtlasWarning"]

#: The side-stay angles of Figs. 11 and 12 [deg].
PAPER_MU_LIST = (0.0, 7.0, 20.0, 22.0, 24.0, 40.0, 60.0, 90.0)


class AtlasWarning(UserWarning):
    """A saved panel could not be used and is computed again."""


def panel_path(out_dir: str | Path, mu: float) -> Path:
    """File of the panel for one mu."""
    return Path(out_dir) / f"mu_{mu:g}.npz"


def load_panel(path: str | Path) -> tuple[Diagram2D | None, str]:
    """A saved panel, or (None, why it cannot be used): missing, unreadable (the load error),
    or interrupted."""
    path = Path(path)
    if not path.exists():
        return None, "missing"
    try:
        d = Diagram2D.load(path)
    except (ValueError, OSError) as exc:          # ResultFileError is a ParameterError
        return None, f"cannot be read ({exc})"
    if getattr(d, "status", Status.COMPLETED) is Status.INTERRUPTED:
        return None, "was interrupted before it was finished"
    return d, ""


def _panel_job(params_dict: dict, out: str, kwargs: dict) -> bytes | None:
    """Compute one panel and return the bytes of its file; None if a usable file is already
    there (a task that is run again after its worker died, on a shared file system)."""
    d, _ = load_panel(out)
    if d is not None:
        return None
    d = two_parameter_diagram(Parameters(**params_dict), workers=1, **kwargs)
    fd, tmp = tempfile.mkstemp(suffix=".npz")
    os.close(fd)
    try:
        d.save(tmp)
        return Path(tmp).read_bytes()
    finally:
        os.unlink(tmp)


def atlas(mu_list: Sequence[float] = PAPER_MU_LIST, out_dir: str | Path = "atlas", *,
          base: Parameters | None = None, scheduler: str | None = None, workers: int = 2,
          n_slices: int = 16, progress: bool = False, client=None,
          on_saved: Callable[[float, Path], None] | None = None,
          **diagram_kwargs) -> list[Diagram2D]:
    """Compute (or load) the (V, Fz) diagram for every mu in ``mu_list`` [deg].

    Parameters
    ----------
    mu_list : sequence of float
        Side-stay angles [deg].
    out_dir : path
        Directory of the panel files (created if needed); see the module docstring for what
        is loaded and what is computed again.
    base : Parameters, optional
        Parameters other than mu (default Table 1).
    scheduler : str, optional
        Address of a Dask scheduler (e.g. ``tcp://host:8786``); needs ``dask.distributed``.
        Every worker needs the project installed (``pip install 'mlg-shimmy[dask]'``).
    workers : int
        Local processes when no scheduler is given.
    n_slices : int
        One-parameter slices per panel (default 16, a slice every 6 % of the Fz window; the
        single-panel default of :func:`two_parameter_diagram` is 24).
    progress : bool
        Show a progress bar over panels.
    client : dask.distributed.Client, optional
        An existing client to submit to (instead of ``scheduler``).
    on_saved : callable, optional
        ``on_saved(mu, path)`` after each panel file is written.
    **diagram_kwargs
        Passed to :func:`two_parameter_diagram` (window, ntst, cycles, ...).

    Returns
    -------
    list of Diagram2D
        In the order of ``mu_list``.
    """
    base = base or Parameters()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    mus = [float(m) for m in mu_list]
    if not mus:
        raise ParameterError("mu_list is empty")
    panels: dict[float, Diagram2D] = {}
    todo: list[float] = []
    for m in dict.fromkeys(mus):
        d, why = load_panel(panel_path(out, m))
        if d is not None:
            panels[m] = d
            continue
        if why != "missing":
            warnings.warn(f"atlas: the saved panel {panel_path(out, m)} {why}; it is computed "
                          "again", AtlasWarning, stacklevel=2)
        todo.append(m)
    kwargs = dict(diagram_kwargs, n_slices=n_slices)
    jobs = {m: (base.replace(mu=m).to_dict(), str(panel_path(out, m)), kwargs) for m in todo}
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(panels) + len(todo), initial=len(panels), desc="atlas",
                   unit="panel")

    def save(m: float, data: bytes | None) -> None:
        path = panel_path(out, m)
        if data is not None:
            atomic_write_bytes(path, data)
            if on_saved is not None:
                on_saved(m, path)
        d, why = load_panel(path)
        if d is None:
            raise RuntimeError(f"atlas: panel mu = {m:g} deg was computed but {path} {why}")
        panels[m] = d
        if bar is not None:
            bar.update(1)

    try:
        if todo and (scheduler or client is not None):
            _run_dask(todo, jobs, save, scheduler, client)
        elif todo and workers > 1 and len(todo) > 1:
            with ProcessPoolExecutor(max_workers=min(workers, len(todo))) as ex:
                futs = {ex.submit(_panel_job, *jobs[m]): m for m in todo}
                for fut in as_completed(futs):
                    save(futs[fut], fut.result())
        else:
            for m in todo:
                save(m, _panel_job(*jobs[m]))
    finally:
        if bar is not None:
            bar.close()
    return [panels[m] for m in mus]


def _run_dask(todo: list[float], jobs: dict, save, scheduler: str | None, client) -> None:
    try:
        from dask.distributed import Client, as_completed as dask_completed
    except ImportError as exc:
        raise ParameterError("--scheduler needs dask.distributed: pip install "
                             "'mlg-shimmy[dask]'") from exc
    own = client is None
    if own:
        client = Client(scheduler)
    try:
        futs = {client.submit(_panel_job, *jobs[m], pure=False, key=f"atlas-panel-{m:g}-"
                              f"{os.getpid()}-{id(jobs)}"): m for m in todo}
        for fut in dask_completed(list(futs)):
            m = futs[fut]
            save(m, fut.result())
            fut.release()                # the result is on disk: Dask need not keep it
    finally:
        if own:
            client.close()
