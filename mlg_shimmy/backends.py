"""Model back-ends of the CLI: the same command runs the reduced or the multibody model.

A back-end provides

* ``linear(params, V, Fz)`` -> LinearAnalysis-like object with ``to_dict()``;
* ``simulate(params, V, Fz, t_end, init, impulses, progress)`` ->
  :class:`reduced_model.SimulationResult`;
* ``hopf(params, Fz, v_min, v_max, progress)`` -> :class:`reduced_model.bifurcation.HopfScan`
  (straight rolling in V and its Hopf points, the engine's
  :class:`~continuation.HopfPoint` for both models);
* ``branch(params, Fz, v_min, v_max, ...)`` -> :class:`reduced_model.bifurcation.
  BifurcationDiagram` (all periodic-orbit branches in V);
* ``diagram(params, ...)`` -> :class:`reduced_model.diagram2d.Diagram2D` (the multibody model
  gives its Hopf curves only).

The JSON the CLI prints has the same keys for both models.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol

from reduced_model import Impulse, Parameters, SimulationResult, linear_analysis, simulate

from ._common import CliError

if TYPE_CHECKING:
    from reduced_model.bifurcation import BifurcationDiagram, HopfScan
    from reduced_model.diagram2d import Diagram2D

__all__ = ["Backend", "add_model_options", "backend_from_args", "ReducedBackend"]


class Backend(Protocol):
    """What a command needs from a model."""

    name: str

    def linear(self, params: Parameters, V: float, Fz: float) -> Any: ...

    def simulate(self, params: Parameters, V: float, Fz: float, t_end: float,
                 init: Mapping[str, float] | None, impulses: Sequence[Impulse],
                 progress: bool) -> SimulationResult: ...

    def hopf(self, params: Parameters, Fz: float, v_min: float, v_max: float,
             progress: bool = False) -> HopfScan: ...

    def branch(self, params: Parameters, Fz: float, v_min: float, v_max: float, *,
               ntst: int, ncol: int, isolas: bool, max_steps: int,
               progress: bool = False) -> BifurcationDiagram: ...

    def diagram(self, params: Parameters, *, v_min: float, v_max: float, fz_min: float,
                fz_max: float, n_slices: int, ntst: int, workers: int,
                progress: bool = False) -> Diagram2D: ...


class ReducedBackend:
    """The paper's 7-state ODE model."""

    name = "reduced"

    def linear(self, params: Parameters, V: float, Fz: float) -> Any:
        return linear_analysis(params, V, Fz)

    def simulate(self, params: Parameters, V: float, Fz: float, t_end: float,
                 init: Mapping[str, float] | None, impulses: Sequence[Impulse],
                 progress: bool) -> SimulationResult:
        return simulate(params, V, Fz, t_end, init=init, impulses=impulses, progress=progress)

    def hopf(self, params: Parameters, Fz: float, v_min: float, v_max: float,
             progress: bool = False) -> HopfScan:
        from reduced_model.bifurcation import hopf_points

        return hopf_points(params, Fz, v_min, v_max, progress=progress)

    def branch(self, params: Parameters, Fz: float, v_min: float, v_max: float, *,
               ntst: int = 40, ncol: int = 4, isolas: bool = True, max_steps: int = 800,
               progress: bool = False) -> BifurcationDiagram:
        from reduced_model.bifurcation import bifurcation_diagram

        return bifurcation_diagram(params, Fz, v_min, v_max, ntst=ntst, ncol=ncol,
                                   isolas=isolas, max_steps=max_steps, progress=progress)

    def diagram(self, params: Parameters, *, v_min: float, v_max: float, fz_min: float,
                fz_max: float, n_slices: int, ntst: int, workers: int,
                progress: bool = False) -> Diagram2D:
        from reduced_model.diagram2d import two_parameter_diagram

        return two_parameter_diagram(params, v_min=v_min, v_max=v_max, fz_min=fz_min,
                                     fz_max=fz_max, n_slices=n_slices, ntst=ntst,
                                     workers=workers, progress=progress)


def add_model_options(p: argparse.ArgumentParser, note: str = "") -> None:
    """--model, --mass, --gyroscopic/--no-gyroscopic (``note``: what --model multibody
    computes in this command, if it differs)."""
    p.add_argument("--model", choices=("reduced", "multibody"), default="reduced",
                   help="which model to run (default: reduced)" + (f"; {note}" if note else ""))
    p.add_argument("--mass", choices=("matched", "physical"), default="matched",
                   help="multibody mass configuration (default: matched to I_psi, I_delta, "
                        "I_beta)")
    p.add_argument("--gyroscopic", action=argparse.BooleanOptionalAction, default=False,
                   help="multibody: include the gyroscopic effect of the wheels spinning at "
                        "V/r (default: off, as in the paper)")


def backend_from_args(args: argparse.Namespace) -> Backend:
    """The back-end chosen by --model (and its options)."""
    if args.model == "reduced":
        return ReducedBackend()
    try:
        from multibody.backend import MultibodyBackend
    except ImportError as exc:
        raise CliError(f"--model multibody is not available: {exc}") from None
    return MultibodyBackend(mass=args.mass, gyroscopic=args.gyroscopic)
