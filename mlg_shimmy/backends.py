"""The models of the CLI: the same command runs the reduced model, the multibody model or a
registered variant.

``--model`` chooses a :class:`gear.model.Model`: :class:`reduced_model.ReducedModel`,
:class:`multibody.MultibodyModel` (with ``--mass`` and ``--gyroscopic``) or a model variant
registered by name (:func:`register_model`; ``cubic-damper``, the worked variant of
docs/architecture.md, is registered here), whose constructor's keyword arguments come from
``--model-option NAME=VALUE``. Every analysis command hands the model to the study of
:mod:`analyses`, which is the same code for every model. The JSON the CLI prints has the same
keys for every model.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import math

from gear.model import Model
from reduced_model.model import ReducedModel

from ._common import CliError

__all__ = ["add_model_options", "model_from_args", "register_model", "registered_models"]

#: The built-in models (``--mass`` and ``--gyroscopic`` are the multibody model's options).
BUILTIN = ("reduced", "multibody")

#: Registered variants: name -> "module:attribute" of a callable returning a Model, imported
#: only when the variant is chosen (the CLI starts without importing any model variant).
_VARIANTS: dict[str, str] = {"cubic-damper": "reduced_model.variants:CubicDamperModel"}


def register_model(name: str, target: str) -> None:
    """Make ``--model NAME`` run a model variant (before the parser is built).

    Parameters
    ----------
    name : str
        The name on the command line (letters, digits, '-' and '_'; not 'reduced' or
        'multibody').
    target : str
        ``"package.module:Factory"``: a callable (a :class:`gear.model.Model` subclass) whose
        keyword arguments, floats, come from ``--model-option NAME=VALUE``.
    """
    if not (isinstance(name, str) and name and name.replace("-", "").replace("_", "").isalnum()):
        raise ValueError(f"model name {name!r}: give letters, digits, '-' or '_'")
    if name in BUILTIN:
        raise ValueError(f"model name {name!r} is a built-in model")
    if not (isinstance(target, str) and target.count(":") == 1 and all(target.split(":"))):
        raise ValueError(f"model target {target!r}: give 'package.module:Factory'")
    _VARIANTS[name] = target


def registered_models() -> tuple[str, ...]:
    """Every name ``--model`` accepts: the built-in models, then the variants."""
    return BUILTIN + tuple(_VARIANTS)


def add_model_options(p: argparse.ArgumentParser, note: str = "",
                      variants: bool = True) -> None:
    """--model, --mass, --gyroscopic/--no-gyroscopic and (``variants``) --model-option
    (``note``: what --model multibody computes in this command, if it differs)."""
    names = registered_models() if variants else BUILTIN
    p.add_argument("--model", choices=names, default="reduced",
                   help="which model to run (default: reduced)" + (f"; {note}" if note else ""))
    p.add_argument("--mass", choices=("matched", "physical"), default="matched",
                   help="multibody mass configuration (default: matched to I_psi, I_delta, "
                        "I_beta)")
    p.add_argument("--gyroscopic", action=argparse.BooleanOptionalAction, default=False,
                   help="multibody: include the gyroscopic effect of the wheels spinning at "
                        "V/r (default: off, as in the paper)")
    if variants:
        p.add_argument("--model-option", action="append", default=[], metavar="NAME=VALUE",
                       help="a model variant's option (repeatable), e.g. --model cubic-damper "
                            "--model-option c3=5")


def model_from_args(args: argparse.Namespace) -> Model:
    """The model chosen by --model (and its options)."""
    options = getattr(args, "model_option", None) or []
    if args.model in BUILTIN and options:
        raise CliError(f"--model-option: the {args.model} model takes none (its options are "
                       "--mass and --gyroscopic for multibody)")
    if args.model == "reduced":
        return ReducedModel()
    if args.model == "multibody":
        try:
            from multibody.backend import MultibodyModel
        except ImportError as exc:
            raise CliError(f"--model multibody is not available: {exc}") from None
        return MultibodyModel(mass=args.mass, gyroscopic=args.gyroscopic)
    return _variant(args.model, options)


def _variant(name: str, options: list[str]) -> Model:
    """The registered variant ``name`` built with ``options`` (["c3=5", ...])."""
    module, attribute = _VARIANTS[name].split(":")
    try:
        factory = getattr(importlib.import_module(module), attribute)
    except (ImportError, AttributeError) as exc:
        raise CliError(f"--model {name}: {_VARIANTS[name]} cannot be loaded: {exc}") from None
    accepted = [q.name for q in inspect.signature(factory).parameters.values()
                if q.kind in (q.POSITIONAL_OR_KEYWORD, q.KEYWORD_ONLY)]
    kwargs: dict[str, float] = {}
    for item in options:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise CliError(f"--model-option {item!r}: give NAME=VALUE")
        if key not in accepted:
            raise CliError(f"--model-option {key}: --model {name} takes "
                           f"{', '.join(accepted) or 'no option'}")
        if key in kwargs:
            raise CliError(f"--model-option {key} is given twice")
        try:
            value = float(text)
        except ValueError:
            raise CliError(f"--model-option {key}={text!r}: not a number") from None
        if not math.isfinite(value):
            raise CliError(f"--model-option {key}={text}: give a finite number")
        kwargs[key] = value
    try:
        model = factory(**kwargs)
    except ValueError as exc:           # ParameterError: the range of the option
        raise CliError(f"--model {name}: {exc}") from None
    if not isinstance(model, Model):
        raise CliError(f"--model {name}: {_VARIANTS[name]} did not return a gear model")
    return model
