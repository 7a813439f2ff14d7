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
  kept;
* a panel computed with other parameters or settings than the run asks for (window, slices,
  mesh, a Table 1 field; or saved before panels recorded their settings) is computed again,
  with an :class:`AtlasWarning` naming the differences: a panel file is never reused for
  another question.

A panel whose computation was interrupted is written beside the panel's file as
``mu_<mu>.partial.npz`` (never over a finished panel) and the atlas stops.

Failures of workers
-------------------
On a Dask cluster, a task whose worker dies is given to another worker by the scheduler; the
panel job first looks for a complete panel file (on a shared file system) and returns at once
if there is one, so a panel that was saved is never computed again, and panels that were being
computed on the lost worker are simply computed elsewhere. With ``allowed_failures`` (Dask's
default 3) a panel whose workers keep dying is reported as an error.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import as_completed
from pathlib import Path

from continuation.io import atomic_write_bytes
from continuation.settings import Status
from gear.model import Model
from gear.parameters import V_MIN_DEFAULT, Parameters
from reduced_model.errors import ParameterError
from reduced_model.model import ReducedModel

from .diagram2d import (
    HOPF_CHECK_DFZ,
    Diagram2D,
    diagram_settings,
    two_parameter_diagram,
)
from .workers import WorkerPool

__all__ = ["atlas", "panel_path", "partial_panel_path", "load_panel", "PAPER_MU_LIST",
           "AtlasWarning"]

#: The side-stay angles of Figs. 11 and 12 [deg].
PAPER_MU_LIST = (0.0, 7.0, 20.0, 22.0, 24.0, 40.0, 60.0, 90.0)


class AtlasWarning(UserWarning):
    """A saved panel could not be used and is computed again."""


def panel_path(out_dir: str | Path, mu: float) -> Path:
    """File of the panel for one mu."""
    return Path(out_dir) / f"mu_{mu:g}.npz"


def partial_panel_path(out_dir: str | Path, mu: float) -> Path:
    """File of an interrupted panel (beside :func:`panel_path`)."""
    return Path(out_dir) / f"mu_{mu:g}.partial.npz"


def _differences(d: Diagram2D, expected: dict) -> list[str]:
    """What in a saved panel differs from what the run asks for (``expected``: ``params``,
    ``window``, ``settings``), each as 'name saved -> asked'."""
    out: list[str] = []
    if not d.settings:
        return ["its settings (saved before panels recorded them)"]
    want_settings = expected.get("settings", {})
    # every key of either (a panel of another model records its ``model``)
    for k in dict.fromkeys([*want_settings, *d.settings]):
        got, want = d.settings.get(k), want_settings.get(k)
        if got != want:
            out.append(f"{k} {got!r} -> {want!r}")
    win = expected.get("window")
    if win is not None:
        for k in ("a_min", "a_max", "b_min", "b_max"):
            got, want = getattr(d.window, k), getattr(win, k)
            if got != want:
                name = {"a_min": "v_min", "a_max": "v_max", "b_min": "fz_min",
                        "b_max": "fz_max"}[k]
                out.append(f"{name} {got:g} -> {want:g}")
    params = expected.get("params")
    if params is not None and d.params != params:
        a, b = d.params.to_dict(), params.to_dict()
        out += [f"{k} {a.get(k)!r} -> {b.get(k)!r}" for k in sorted(set(a) | set(b))
                if a.get(k) != b.get(k)]
    return out


def load_panel(path: str | Path, expected: dict | None = None
               ) -> tuple[Diagram2D | None, str]:
    """A saved panel, or (None, why it cannot be used): missing, unreadable (the load error),
    interrupted, or (with ``expected``: ``params``, ``window``, ``settings``) computed for
    other parameters or settings (the differences named)."""
    path = Path(path)
    if not path.exists():
        return None, "missing"
    try:
        d = Diagram2D.load(path)
    except (ValueError, OSError) as exc:          # ResultFileError is a ParameterError
        return None, f"cannot be read ({exc})"
    if getattr(d, "status", Status.COMPLETED) is Status.INTERRUPTED:
        return None, "was interrupted before it was finished"
    if expected is not None:
        diff = _differences(d, expected)
        if diff:
            return None, "was computed with other settings: " + "; ".join(diff)
    return d, ""


def _expected(params: Parameters, kwargs: dict) -> dict:
    """What a panel of these parameters and :func:`two_parameter_diagram` arguments records
    (the settings, and for a model other than the reduced one its ``model`` description)."""
    from continuation import Window
    defaults = dict(v_min=V_MIN_DEFAULT, v_max=350.0, fz_min=0.0, fz_max=1e6, n_slices=24,
                    ntst=20, curves=True, cycles=True, slice_v_factor=3.0,
                    hopf_check_dfz=HOPF_CHECK_DFZ)
    k = {**defaults, **{n: v for n, v in kwargs.items() if n in defaults}}
    return {"params": params,
            "window": Window(float(k["v_min"]), float(k["v_max"]), float(k["fz_min"]),
                             float(k["fz_max"])),
            "settings": {**diagram_settings(n_slices=k["n_slices"], ntst=k["ntst"],
                                            curves=k["curves"], cycles=k["cycles"],
                                            slice_v_factor=k["slice_v_factor"],
                                            hopf_check_dfz=k["hopf_check_dfz"]),
                         **_model_setting(kwargs.get("model"))}}


def _model_setting(model: Model | None) -> dict:
    """The ``model`` entry of a panel's settings: none for the reduced model (so that the
    panels saved before models were recorded stay valid), its description for another."""
    if model is None or isinstance(model, ReducedModel):
        return {}
    return {"model": model.describe()}


def _panel_job(params_dict: dict, out: str, kwargs: dict) -> bytes | None:
    """Compute one panel and return the bytes of its file; None if a usable file is already
    there (a task that is run again after its worker died, on a shared file system)."""
    d, _ = load_panel(out, _expected(Parameters(**params_dict), kwargs))
    if d is not None:
        return None
    d = two_parameter_diagram(Parameters(**params_dict), workers=1, **kwargs)
    extra = _model_setting(kwargs.get("model"))
    if extra:       # the model's diagram with the settings it was asked for
        d = dataclasses.replace(d, settings=_expected(d.params, kwargs)["settings"])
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
          model: Model | None = None, **diagram_kwargs) -> list[Diagram2D]:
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
    model : Model, optional
        The model (:class:`gear.model.Model`; default the reduced model); for another
        model a panel holds its Hopf curves with their codimension-two points only (see
        :func:`two_parameter_diagram`) and records the model's description in its settings
        (a panel is never reused for another model).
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
    kwargs = dict(diagram_kwargs, n_slices=n_slices)
    if model is not None and not isinstance(model, ReducedModel):
        kwargs["model"] = model
    for m in dict.fromkeys(mus):
        d, why = load_panel(panel_path(out, m), _expected(base.replace(mu=m), kwargs))
        if d is not None:
            panels[m] = d
            continue
        if why != "missing":
            warnings.warn(f"atlas: the saved panel {panel_path(out, m)} {why}; it is computed "
                          "again", AtlasWarning, stacklevel=2)
        todo.append(m)
    jobs = {m: (base.replace(mu=m).to_dict(), str(panel_path(out, m)), kwargs) for m in todo}
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(panels) + len(todo), initial=len(panels), desc="atlas",
                   unit="panel")

    def save(m: float, data: bytes | None) -> None:
        path = panel_path(out, m)
        if data is not None:
            # written as partial first; moved over the panel's file only if it is finished
            part = partial_panel_path(out, m)
            atomic_write_bytes(part, data)
            d, _ = load_panel(part)
            if d is None:          # interrupted: kept beside, the atlas stops
                raise KeyboardInterrupt(f"panel mu = {m:g} deg interrupted; kept as {part}")
            os.replace(part, path)
            if on_saved is not None:
                on_saved(m, path)
        d, why = load_panel(path, _expected(base.replace(mu=m), kwargs))
        if d is None:
            raise RuntimeError(f"atlas: panel mu = {m:g} deg was computed but {path} {why}")
        panels[m] = d
        if bar is not None:
            bar.update(1)

    try:
        if todo and (scheduler or client is not None):
            _run_dask(todo, jobs, save, scheduler, client)
        elif todo and workers > 1 and len(todo) > 1:
            with WorkerPool(min(workers, len(todo))) as ex:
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
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed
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


def atlas_csv(diagrams, path: str | Path) -> None:
    """The curves of every panel one under the other (a first column ``mu [deg]``), as
    :meth:`Diagram2D.to_csv` writes one panel's, atomically."""
    from continuation.branch import stacked_columns, write_csv

    from gear.observables import table_units

    parts = []
    for d in sorted(diagrams, key=lambda d: d.params.mu):
        curves = ([("hopf", c) for c in d.hopf_curves] + [("lpc", c) for c in d.lpc_curves]
                  + [("tr", c) for c in d.tr_curves]
                  + [("pd", c) for c in getattr(d, "pd_curves", ())])
        parts += [({"mu": float(d.params.mu), "curve": k, "type": t}, c)
                  for k, (t, c) in enumerate(curves)]
    table = stacked_columns(parts)
    write_csv(table, path, table_units(table))
