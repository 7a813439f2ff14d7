"""The models of the CLI: the same command runs the reduced or the multibody model.

``--model`` chooses a :class:`gear.model.Model` (:class:`reduced_model.ReducedModel` or
:class:`multibody.MultibodyModel` with ``--mass`` and ``--gyroscopic``); every analysis
command hands it to the study of :mod:`analyses`, which is the same code for both models.
The JSON the CLI prints has the same keys for both models.
"""

from __future__ import annotations

import argparse

from gear.model import Model
from reduced_model.model import ReducedModel

from ._common import CliError

__all__ = ["add_model_options", "model_from_args"]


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


def model_from_args(args: argparse.Namespace) -> Model:
    """The model chosen by --model (and its options)."""
    if args.model == "reduced":
        return ReducedModel()
    try:
        from multibody.backend import MultibodyModel
    except ImportError as exc:
        raise CliError(f"--model multibody is not available: {exc}") from None
    return MultibodyModel(mass=args.mass, gyroscopic=args.gyroscopic)
