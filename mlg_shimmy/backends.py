"""Model back-ends of the CLI: the same command runs the reduced or the multibody model.

A back-end provides ``linear(params, V, Fz)`` -> LinearAnalysis-like object with
``to_dict()``, and ``simulate(params, V, Fz, t_end, init, impulses, progress)`` ->
:class:`reduced_model.SimulationResult`; the JSON the CLI prints has the same keys for both.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from typing import Any, Protocol

from reduced_model import Impulse, Parameters, SimulationResult, linear_analysis, simulate

from ._common import CliError

__all__ = ["Backend", "add_model_options", "backend_from_args", "ReducedBackend"]


class Backend(Protocol):
    """What a command needs from a model."""

    name: str

    def linear(self, params: Parameters, V: float, Fz: float) -> Any: ...

    def simulate(self, params: Parameters, V: float, Fz: float, t_end: float,
                 init: Mapping[str, float] | None, impulses: Sequence[Impulse],
                 progress: bool) -> SimulationResult: ...

    def hopf(self, params: Parameters, Fz: float, v_min: float, v_max: float,
             progress: bool = False) -> list[dict]: ...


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
             progress: bool = False) -> list[dict]:
        from reduced_model.bifurcation import hopf_points

        scan = hopf_points(params, Fz, v_min, v_max, progress=progress)
        return HopfRecords(scan.summary(), status=str(scan.status), message=scan.message)


class HopfRecords(list):
    """Hopf records (dicts) with the ``status`` and ``message`` of the scan behind them
    (only a ``completed`` scan lists every Hopf point of the window)."""

    def __init__(self, records: Sequence[dict], *, status: str = "completed",
                 message: str = "") -> None:
        super().__init__(records)
        self.status = status
        self.message = message


def add_model_options(p: argparse.ArgumentParser) -> None:
    """--model, --mass, --gyroscopic/--no-gyroscopic."""
    p.add_argument("--model", choices=("reduced", "multibody"), default="reduced",
                   help="which model to run (default: reduced)")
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
