"""The side-stay study: two-parameter diagrams for a list of mu values (Figs. 11 and 12).

Panels are independent, so they run in parallel: on a local process pool by default, or on a
Dask cluster (``dask.distributed``, an optional extra) when a scheduler address is given.
Every finished panel is saved at once to ``<out>/mu_<mu>.npz`` (atomically); a rerun loads the
panels that exist and computes only the missing ones, so an interrupted atlas loses nothing
that was finished.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from .diagram2d import Diagram2D, two_parameter_diagram
from .errors import ParameterError
from .parameters import Parameters

__all__ = ["atlas", "panel_path", "PAPER_MU_LIST"]

#: The side-stay angles of Figs. 11 and 12 [deg].
PAPER_MU_LIST = (0.0, 7.0, 20.0, 22.0, 24.0, 40.0, 60.0, 90.0)


def panel_path(out_dir: str | Path, mu: float) -> Path:
    """File of the panel for one mu."""
    return Path(out_dir) / f"mu_{mu:g}.npz"


def _panel_job(params_dict: dict, out: str, kwargs: dict) -> str:
    d = two_parameter_diagram(Parameters(**params_dict), workers=1, **kwargs)
    d.save(out)
    return out


def atlas(mu_list: Sequence[float] = PAPER_MU_LIST, out_dir: str | Path = "atlas", *,
          base: Parameters | None = None, scheduler: str | None = None, workers: int = 2,
          n_slices: int = 16, progress: bool = False, **diagram_kwargs) -> list[Diagram2D]:
    """Compute (or load) the (V, Fz) diagram for every mu in ``mu_list`` [deg].

    Parameters
    ----------
    mu_list : sequence of float
        Side-stay angles [deg].
    out_dir : path
        Directory of the panel files (created if needed).
    base : Parameters, optional
        Parameters other than mu (default Table 1).
    scheduler : str, optional
        Address of a Dask scheduler (e.g. ``tcp://host:8786``); needs ``dask.distributed``.
    workers : int
        Local processes when no scheduler is given.
    n_slices : int
        One-parameter slices per panel (default 16, a slice every 6 % of the Fz window; the
        single-panel default of :func:`two_parameter_diagram` is 24).
    progress : bool
        Show a progress bar over panels.
    **diagram_kwargs
        Passed to :func:`two_parameter_diagram` (window, n_slices, ntst, ...).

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
    todo = [m for m in mus if not panel_path(out, m).exists()]
    kwargs = dict(diagram_kwargs, n_slices=n_slices)
    jobs = {m: (base.replace(mu=m).to_dict(), str(panel_path(out, m)), kwargs) for m in todo}
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(mus), initial=len(mus) - len(todo), desc="atlas", unit="panel")
    try:
        if todo and scheduler:
            try:
                from dask.distributed import Client, as_completed as dask_completed
            except ImportError as exc:
                raise ParameterError("--scheduler needs dask.distributed: pip install "
                                     "'mlg-shimmy[dask]'") from exc
            with Client(scheduler) as client:
                futs = [client.submit(_panel_job, *jobs[m], pure=False) for m in todo]
                for fut in dask_completed(futs):
                    fut.result()
                    if bar is not None:
                        bar.update(1)
        elif todo and workers > 1 and len(todo) > 1:
            with ProcessPoolExecutor(max_workers=workers) as ex:
                futs = [ex.submit(_panel_job, *jobs[m]) for m in todo]
                for fut in as_completed(futs):
                    fut.result()
                    if bar is not None:
                        bar.update(1)
        else:
            for m in todo:
                _panel_job(*jobs[m])
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return [Diagram2D.load(panel_path(out, m)) for m in mus]
