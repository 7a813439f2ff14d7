"""Shared pieces of the command-line interface: typed options with units, parameter sets,
JSON output and one-line error messages."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from typing import Any, NoReturn

from reduced_model.errors import ConvergenceError, ParameterError
from reduced_model.io import to_jsonable
from reduced_model.parameters import Parameters

__all__ = ["CliError", "finite_float", "positive_float", "nonneg_float", "add_geometry_options",
           "add_operating_point", "add_v_window", "check_v_window", "parameters_from_args", "print_json", "fail",
           "run_guarded"]


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def _number(option: str, unit: str, check: Callable[[float], bool], rule: str
            ) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option}: {text!r} is not a number [{unit}]")
        if not math.isfinite(v) or not check(v):
            raise argparse.ArgumentTypeError(f"{option}: {text} {unit} must be {rule}")
        return v
    parse.__name__ = option
    return parse


def finite_float(option: str, unit: str, lo: float | None = None, hi: float | None = None
                 ) -> Callable[[str], float]:
    """Parser of a finite float within [lo, hi] (either end optional)."""
    rule = "finite"
    if lo is not None and hi is not None:
        rule = f"in [{lo:g}, {hi:g}] {unit}"
    elif lo is not None:
        rule = f">= {lo:g} {unit}"
    elif hi is not None:
        rule = f"<= {hi:g} {unit}"
    return _number(option, unit, lambda v: (lo is None or v >= lo) and (hi is None or v <= hi),
                   rule)


def positive_float(option: str, unit: str) -> Callable[[str], float]:
    """Parser of a finite float > 0."""
    return _number(option, unit, lambda v: v > 0, f"> 0 {unit}")


def nonneg_float(option: str, unit: str) -> Callable[[str], float]:
    """Parser of a finite float >= 0."""
    return _number(option, unit, lambda v: v >= 0, f">= 0 {unit}")


def add_geometry_options(p: argparse.ArgumentParser, *, mu_required: bool = True) -> None:
    """--mu, --rho, --param NAME=VALUE and --params FILE."""
    p.add_argument("--mu", type=finite_float("--mu", "deg", -90, 90), required=mu_required,
                   default=None if mu_required else 0.0,
                   help="side-stay orientation angle mu [deg], 0 = perpendicular to travel")
    p.add_argument("--rho", type=finite_float("--rho", "deg", -80, 80), default=None,
                   help="attachment-point inclination rho [deg] (default Table 1: 0)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="override any Table 1 field, e.g. c_psi=600 [N m s/rad], phi0=5 [deg]; "
                        "units as in `Parameters` (repeatable)")
    p.add_argument("--params", metavar="FILE", default=None,
                   help="JSON file of parameters (as written by Parameters.save) to start from")


def add_operating_point(p: argparse.ArgumentParser) -> None:
    """--v [m/s] and --fz [N], both required."""
    p.add_argument("--v", type=positive_float("--v", "m/s"), required=True,
                   help="forward velocity V [m/s] (> 0)")
    p.add_argument("--fz", type=nonneg_float("--fz", "N"), required=True,
                   help="vertical force Fz [N] (>= 0)")


def add_v_window(p: argparse.ArgumentParser) -> None:
    """--v-min and --v-max [m/s] (defaults 0.05 and 350)."""
    from reduced_model.parameters import V_MIN_DEFAULT

    p.add_argument("--v-min", type=positive_float("--v-min", "m/s"), default=V_MIN_DEFAULT,
                   help=f"lower end of V [m/s] (default {V_MIN_DEFAULT}; V = 0 is singular)")
    p.add_argument("--v-max", type=positive_float("--v-max", "m/s"), default=350.0,
                   help="upper end of V [m/s] (default 350)")


def check_v_window(args: argparse.Namespace) -> None:
    """Raise :class:`CliError` unless --v-min < --v-max."""
    if args.v_min >= args.v_max:
        raise CliError(f"--v-min {args.v_min:g} m/s must be below --v-max {args.v_max:g} m/s")


def parameters_from_args(args: argparse.Namespace) -> Parameters:
    """Build the parameter set of a command from its geometry options."""
    base = Parameters.load(args.params) if getattr(args, "params", None) else Parameters()
    changes: dict[str, float] = {}
    for item in getattr(args, "param", []) or []:
        if "=" not in item:
            raise CliError(f"--param {item!r}: expected NAME=VALUE, e.g. c_psi=600")
        name, value = item.split("=", 1)
        try:
            changes[name.strip()] = float(value)
        except ValueError:
            raise CliError(f"--param {item!r}: {value!r} is not a number") from None
    if getattr(args, "mu", None) is not None:
        changes["mu"] = args.mu
    if getattr(args, "rho", None) is not None:
        changes["rho"] = args.rho
    try:
        return base.replace(**changes)
    except ParameterError as exc:
        raise CliError(f"--param: {exc}") from None


def print_json(obj: Any) -> None:
    """Print an object as JSON on stdout."""
    json.dump(to_jsonable(obj), sys.stdout, indent=2)
    sys.stdout.write("\n")


def fail(prog: str, message: str, status: int = 2) -> NoReturn:
    """Print ``prog: error: message`` on stderr and exit."""
    sys.stderr.write(f"{prog}: error: {message}\n")
    raise SystemExit(status)


def run_guarded(prog: str, func: Callable[[], int | None]) -> int:
    """Run a command, turning user errors into one-line messages (exit 2) and numerical
    failures into one-line messages (exit 3)."""
    try:
        return int(func() or 0)
    except (CliError, ParameterError) as exc:
        fail(prog, str(exc), 2)
    except ConvergenceError as exc:
        fail(prog, f"numerical failure: {exc}", 3)
    except KeyboardInterrupt:
        fail(prog, "interrupted", 130)
