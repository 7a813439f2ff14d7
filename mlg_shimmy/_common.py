"""Shared pieces of the command-line interface: typed options with units, one set of option
spellings for every command, checks of input and output files before any work, verdicts only
from complete work, one interruption path and the exit codes.

Exit codes
----------
0    done: the result is complete (for ``report``: every metric within its tolerance).
1    the computation failed or is incomplete (a step limit, a failed solve; ``report``: a
     metric outside its tolerance): no verdict is printed.
2    bad input (an option, a value, an input file, an output path): one line, before any work.
3    done, with named open items: the verdicts printed hold for what was found (every branch
     from a Hopf point complete), but orbits found by the isola search could not be continued
     (or their branch not to its end); each is listed ("a stable orbit of 36.7 mm near V = 219
     m/s ... was not continued: ...") in the text, the JSON (``unresolved``) and the files.
130  interrupted by Ctrl-C (SIGINT): one line saying what was finished and where it was
     saved.
141  the reader of stdout closed the pipe (``mlg-shimmy linear ... | head -1``): quietly.
143  stopped by SIGTERM (128 + 15, what a supervisor expects): handled exactly like Ctrl-C -
     the finished work is saved and the same line printed.

An interrupted result is saved beside a complete one, never over it: ``branches.npz``
becomes ``branches.partial.npz`` (and ``.json``), ``mu_0.npz`` ``mu_0.partial.npz``,
``simulation.npz`` ``simulation.partial.npz``; a complete result written later removes the
partial files of its name. Worker processes end with the run, whoever received the signal
(:mod:`analyses.workers`).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import signal
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, NoReturn

from continuation import STATUS_SEVERITY, interrupt, worst_status
from gear.parameters import (
    OPERATING_ENVELOPE,
    V_MIN_DEFAULT,
    Parameters,
    current_envelope,
    operating_envelope,
)
from reduced_model.errors import ConvergenceError, ParameterError
from continuation.io import written_files
from reduced_model.io import ResultFileError, atomic_write_text, read_json_object, to_jsonable

__all__ = ["CliError", "Interrupted", "Incomplete", "finite_float", "positive_float",
           "nonneg_float", "int_option", "mu_list", "add_geometry_options", "add_mu_list_option",
           "add_operating_point", "add_fz", "add_v_window", "add_fz_window", "check_v_window",
           "check_fz_window", "add_mesh_options", "add_max_steps_option", "check_mesh",
           "add_progress_option",
           "progress_enabled", "add_envelope_option", "check_envelope", "add_out_option",
           "add_plot_option", "add_csv_option", "write_csv_output", "check_output_dir", "check_output_file", "check_outputs",
           "parameters_from_args", "mus_from_args", "read_params_file", "status_of", "finish",
           "print_json", "write_json", "fail", "run_guarded", "EXIT_OK", "EXIT_INCOMPLETE",
           "EXIT_INPUT", "EXIT_INTERRUPTED", "EXIT_UNRESOLVED", "EXIT_TERMINATED",
           "EXIT_CLOSED_PIPE", "closed_pipe",
           "unresolved_exit",
           "interrupted_exit_code", "on_sigterm", "partial_name", "result_file",
           "outside_envelope",
           "was_interrupted",
           "NTST_DEFAULT", "NCOL_DEFAULT", "NTST_MAX", "PLOT_SUFFIXES"]

EXIT_OK, EXIT_INCOMPLETE, EXIT_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
#: stdout's reader closed the pipe (``| head``): the command ends quietly
EXIT_CLOSED_PIPE = 141
EXIT_UNRESOLVED = 3
EXIT_TERMINATED = 143

#: Set when SIGTERM stopped the run (the exit status is then :data:`EXIT_TERMINATED`).
_TERMINATED = {"flag": False}


def interrupted_exit_code() -> int:
    """130 after Ctrl-C, 143 after SIGTERM."""
    return EXIT_TERMINATED if _TERMINATED["flag"] else EXIT_INTERRUPTED


def on_sigterm(signum: int, frame: Any) -> None:
    """Handler of SIGTERM: recorded (exit 143) and handled as Ctrl-C is, by the SIGINT
    handler in force (the command's interruption scope, which saves the finished work)."""
    _TERMINATED["flag"] = True
    handler = signal.getsignal(signal.SIGINT)
    if callable(handler):
        handler(signal.SIGINT, frame)   # raises, or defers while numba compiles
        return
    raise KeyboardInterrupt


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM handled as Ctrl-C while a command runs (main thread only)."""
    try:
        previous = signal.signal(signal.SIGTERM, on_sigterm)
    except (ValueError, OSError):      # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def partial_name(name: str) -> str:
    """The file name of an interrupted result beside ``name``: ``branches.npz`` ->
    ``branches.partial.npz``."""
    p = Path(name)
    return p.stem + ".partial" + p.suffix


def result_file(out: Path, name: str, interrupted: bool) -> Path:
    """Where a result called ``name`` is written in ``out``: beside it as partial if the run
    was interrupted; a complete one removes the stale partial file of its name."""
    if interrupted:
        return out / partial_name(name)
    stale = out / partial_name(name)
    if stale.is_file():
        try:
            stale.unlink()
        except OSError:
            pass
    return out / name


def was_interrupted(result: Any) -> bool:
    """Is ``result`` interrupted (its status) or was the run (the active scope)?"""
    return status_of(result)[0] == "interrupted" or interrupt.interrupted()

#: Collocation mesh of periodic orbits, the same default in every command that takes it.
NTST_DEFAULT = 40
NCOL_DEFAULT = 4
#: Largest collocation mesh accepted: a branch of 800 points at NTST 1000, NCOL 7 already keeps
#: about 0.3 GB of orbit profiles.
NTST_MAX = 1000
#: Figure formats ``--plot`` writes (matplotlib's).
PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".svgz", ".jpg", ".jpeg", ".eps", ".ps", ".tif",
                 ".tiff", ".webp", ".pgf")
#: Suffixes that mark a file name where a directory is expected.
_FILE_SUFFIXES = {".npz", ".npy", ".json", ".csv", ".txt", ".html", ".md"} | set(PLOT_SUFFIXES)
#: Fields of Parameters that have their own option.
OWN_OPTION = {"mu": "--mu", "rho": "--rho"}


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


class Interrupted(Exception):
    """The run was interrupted: the message says what was finished and where it was saved
    (exit status 130, or 143 after SIGTERM)."""


class Incomplete(Exception):
    """The run stopped early or failed: no verdict; the message says why (exit status 1)."""


# ---------------------------------------------------------------------- typed values
def _number(option: str, unit: str, check: Callable[[float], bool], rule: str
            ) -> Callable[[str], float]:
    def parse(text: str) -> float:
        # argparse prefixes the message with "argument <option>: "
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number [{unit}]")
        if not math.isfinite(v) or not check(v):
            raise argparse.ArgumentTypeError(f"{text} {unit} must be {rule}")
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


def int_option(option: str, lo: int, hi: int) -> Callable[[str], int]:
    """Parser of an integer in [lo, hi] (``1e3`` is not an integer here)."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer")
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{v} must be in [{lo}, {hi}]")
        return v
    parse.__name__ = option
    return parse


def mu_list(option: str = "--mu") -> Callable[[str], tuple[float, ...]]:
    """Parser of side-stay angles [deg] in [-90, 90], comma-separated (``0,7,20``)."""
    def parse(text: str) -> tuple[float, ...]:
        out = []
        for item in text.split(","):
            item = item.strip()
            if not item:
                continue
            try:
                v = float(item)
            except ValueError:
                raise argparse.ArgumentTypeError(f"{item!r} is not a number [deg]")
            if not (math.isfinite(v) and -90.0 <= v <= 90.0):
                raise argparse.ArgumentTypeError(f"{item} deg must be in [-90, 90] deg")
            out.append(v)
        if not out:
            raise argparse.ArgumentTypeError(f"{text!r} holds no angle [deg]")
        return tuple(out)
    parse.__name__ = option
    return parse


# ---------------------------------------------------------------------- option groups
def add_geometry_options(p: argparse.ArgumentParser, *, mu_required: bool = True,
                         mu: bool = True) -> None:
    """--mu DEG (unless ``mu`` is False), --rho, --param NAME=VALUE, --params FILE and
    --outside-envelope."""
    if mu:
        p.add_argument("--mu", type=finite_float("--mu", "deg", -90, 90), required=mu_required,
                       default=None if mu_required else 0.0,
                       help="side-stay orientation angle mu [deg], 0 = perpendicular to "
                            "travel")
    p.add_argument("--rho", type=finite_float("--rho", "deg", -80, 80), default=None,
                   help="attachment-point inclination rho [deg] (default Table 1: 0)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="override a Table 1 field other than mu and rho (they have their own "
                        "options), e.g. c_psi=600 [N m s/rad], phi0=5 [deg]; units as in "
                        "`Parameters` (repeatable)")
    p.add_argument("--params", metavar="FILE", default=None,
                   help="JSON file of parameters (as written by Parameters.save) to start from")
    add_envelope_option(p)


def add_mu_list_option(p: argparse.ArgumentParser, *, default: Sequence[float] | None,
                       what: str = "side-stay angles") -> None:
    """--mu DEG[,DEG...] (also space-separated): several side-stay angles [deg]. ``--mu-list``
    is accepted as the old spelling."""
    help_default = ("required" if default is None
                    else "default " + ",".join(f"{m:g}" for m in default))
    p.add_argument("--mu", dest="mu", type=mu_list("--mu"), nargs="+",
                   required=default is None, metavar="DEG[,DEG...]",
                   default=None if default is None else [tuple(default)],
                   help=f"{what} mu [deg] in [-90, 90], comma- or space-separated "
                        f"({help_default})")
    if default is not None:       # the old spelling of atlas and report
        p.add_argument("--mu-list", dest="mu", type=mu_list("--mu-list"), nargs="+",
                       default=argparse.SUPPRESS, help=argparse.SUPPRESS)


def add_operating_point(p: argparse.ArgumentParser) -> None:
    """--v [m/s] and --fz [N], both required."""
    env = OPERATING_ENVELOPE
    p.add_argument("--v", type=positive_float("--v", "m/s"), required=True,
                   help=f"forward velocity V [m/s] (envelope [{env.v_min:g}, {env.v_max:g}])")
    add_fz(p, f"envelope [{env.fz_min:g}, {env.fz_max:g}]")


def add_fz(p: argparse.ArgumentParser, allowed: str = ">= 0") -> None:
    """--fz [N], required: the vertical force of a study at one Fz."""
    p.add_argument("--fz", type=nonneg_float("--fz", "N"), required=True,
                   help=f"vertical force Fz [N] ({allowed})")


def add_v_window(p: argparse.ArgumentParser, v_min: float = V_MIN_DEFAULT,
                 v_max: float = 350.0, what: str = "") -> None:
    """--v-min and --v-max [m/s]: the window in V (defaults 0.05 and 350)."""
    p.add_argument("--v-min", type=positive_float("--v-min", "m/s"), default=v_min,
                   help=f"{what}lower end of V [m/s] (default {v_min:g}; V = 0 is singular)")
    p.add_argument("--v-max", type=positive_float("--v-max", "m/s"), default=v_max,
                   help=f"{what}upper end of V [m/s] (default {v_max:g})")


def add_fz_window(p: argparse.ArgumentParser, fz_min: float = 0.0, fz_max: float = 1e6,
                  what: str = "") -> None:
    """--fz-min and --fz-max [N]: the window in Fz (defaults 0 and 1e6)."""
    p.add_argument("--fz-min", type=nonneg_float("--fz-min", "N"), default=fz_min,
                   help=f"{what}lower end of Fz [N] (default {fz_min:g})")
    p.add_argument("--fz-max", type=positive_float("--fz-max", "N"), default=fz_max,
                   help=f"{what}upper end of Fz [N] (default {fz_max:g})")


def check_v_window(args: argparse.Namespace) -> None:
    """Raise :class:`CliError` unless --v-min < --v-max, both inside the envelope."""
    if args.v_min >= args.v_max:
        raise CliError(f"--v-min {args.v_min:g} m/s must be below --v-max {args.v_max:g} m/s")
    check_envelope("--v-min", v=args.v_min)
    check_envelope("--v-max", v=args.v_max)


def check_fz_window(args: argparse.Namespace) -> None:
    """Raise :class:`CliError` unless --fz-min < --fz-max, both inside the envelope."""
    if args.fz_min >= args.fz_max:
        raise CliError(f"--fz-min {args.fz_min:g} N must be below --fz-max {args.fz_max:g} N")
    check_envelope("--fz-min", fz=args.fz_min)
    check_envelope("--fz-max", fz=args.fz_max)


def add_mesh_options(p: argparse.ArgumentParser, *, ntst: int = NTST_DEFAULT,
                     ncol: bool = True, why: str = "") -> None:
    """--ntst (and --ncol): the collocation mesh of periodic orbits."""
    p.add_argument("--ntst", type=int_option("--ntst", 4, NTST_MAX), default=ntst,
                   help=f"collocation mesh intervals of periodic orbits, 4..{NTST_MAX} "
                        f"(default {ntst}{why})")
    if ncol:
        p.add_argument("--ncol", type=int_option("--ncol", 2, 7), default=NCOL_DEFAULT,
                       help=f"collocation points per interval, 2..7 (default {NCOL_DEFAULT})")


def add_max_steps_option(p: argparse.ArgumentParser, default: int = 800) -> None:
    """--max-steps N: the step limit of every branch (a branch that reaches it is
    incomplete)."""
    p.add_argument("--max-steps", type=int_option("--max-steps", 1, 100_000), default=default,
                   help=f"continuation steps per branch, 1..100000 (default {default}); a "
                        "branch that reaches the limit makes the result incomplete (exit 1)")


def check_mesh(args: argparse.Namespace) -> None:
    """Bounds of --ntst/--ncol (already checked by their parsers; kept for API callers)."""
    if not 4 <= args.ntst <= NTST_MAX:
        raise CliError(f"--ntst {args.ntst} must be in [4, {NTST_MAX}]")
    if hasattr(args, "ncol") and not 2 <= args.ncol <= 7:
        raise CliError(f"--ncol {args.ncol} must be in [2, 7]")


def add_progress_option(p: argparse.ArgumentParser) -> None:
    """--progress/--no-progress (default: shown when stderr is a terminal)."""
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show progress bars on stderr (default: on when stderr is a terminal)")


def progress_enabled(args: argparse.Namespace) -> bool:
    """The --progress choice, or whether stderr is a terminal."""
    choice = getattr(args, "progress", None)
    if choice is not None:
        return bool(choice)
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def add_envelope_option(p: argparse.ArgumentParser) -> None:
    """--outside-envelope: lift the operating envelope (research)."""
    p.add_argument("--outside-envelope", action="store_true",
                   help=f"research: accept operating points outside the envelope "
                        f"{OPERATING_ENVELOPE.describe()}")


def check_envelope(option: str, *, v: float | None = None, fz: float | None = None) -> None:
    """Raise :class:`CliError` naming ``option`` if V [m/s] or Fz [N] is outside the active
    envelope."""
    env = current_envelope()
    if env is None:
        return
    for name, x, lo, hi, unit in (("V", v, env.v_min, env.v_max, "m/s"),
                                  ("Fz", fz, env.fz_min, env.fz_max, "N")):
        if x is not None and not lo <= x <= hi:
            raise CliError(f"{option} {x:g} {unit} is outside the operating envelope "
                           f"{env.describe()} (--outside-envelope lifts it for research)")


def add_out_option(p: argparse.ArgumentParser, files: str, *, required: bool = False,
                   default: str | None = None,
                   replaced: str = "files of these names are replaced") -> None:
    """--out DIR: the directory the command writes ``files`` into."""
    p.add_argument("--out", metavar="DIR", required=required, default=default,
                   help=f"directory to write {files} into (created if needed; {replaced}"
                        + (f"; default {default}" if default else "") + ")")


def add_csv_option(p: argparse.ArgumentParser, what: str, flag: str = "--csv") -> None:
    """``--csv FILE``: the result's table as CSV (units in the header, ``V [m/s]``)."""
    p.add_argument(flag, dest="csv_out", metavar="FILE",
                   help=f"write {what} as CSV, one row per point, units in the header "
                        f"('V [m/s]', 'psi_max [deg]'; written only for a complete result)")
    p.set_defaults(csv_flag=flag)


def write_csv_output(args: argparse.Namespace, result: Any) -> None:
    """Write ``result.to_csv`` to the ``--csv`` file of the command, if one was given."""
    target = getattr(args, "csv_out", None)
    if target:
        result.to_csv(str(target))


def add_plot_option(p: argparse.ArgumentParser, what: str) -> None:
    """--plot FILE: a figure."""
    p.add_argument("--plot", metavar="FILE",
                   help=f"{what} ({', '.join(s[1:] for s in PLOT_SUFFIXES[:4])}, ...)")


# ---------------------------------------------------------------------- files
def _nearest_existing(p: Path) -> Path:
    q = p
    while not q.exists() and q != q.parent:
        q = q.parent
    return q


def _check_writable_dir(option: str, given: str, d: Path) -> None:
    if not d.is_dir():
        raise CliError(f"{option} {given!r}: {str(d)!r} is not a directory")
    try:
        with tempfile.TemporaryFile(dir=d):
            pass
    except OSError as exc:
        raise CliError(f"{option} {given!r}: cannot write in {str(d)!r} "
                       f"({exc.strerror or exc})") from None


def check_output_dir(option: str, path: str, names: Sequence[str] = ()) -> Path:
    """Check, before any work, that ``path`` can be (or is) a writable directory in which the
    files ``names`` can be written.

    Raises
    ------
    CliError
        One line naming the option and the fault (an existing file, no permission, ...).
    """
    if not path or not str(path).strip():
        raise CliError(f"{option}: give a directory")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise CliError(f"{option} {path!r} is an existing file; {option} names a directory")
    if not p.exists() and p.suffix.lower() in _FILE_SUFFIXES:
        raise CliError(f"{option} {path!r} looks like a file name; {option} names a directory "
                       f"(the command writes {', '.join(names) or 'its files'} into it)")
    _check_writable_dir(option, path, p if p.exists() else _nearest_existing(p))
    for name in names:
        q = p / name
        if q.exists() and not q.is_file():
            raise CliError(f"{option} {path!r}: {str(q)!r} exists and is not a file")
    return p


def check_output_file(option: str, path: str, suffixes: Sequence[str] = PLOT_SUFFIXES) -> Path:
    """Check, before any work, that a file can be written at ``path`` with one of
    ``suffixes`` (an existing file is replaced).

    Raises
    ------
    CliError
        One line naming the option and the fault.
    """
    if not path or not str(path).strip():
        raise CliError(f"{option}: give a file name")
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in suffixes:
        raise CliError(f"{option} {path!r}: unknown extension {p.suffix or '(none)'!r}; use "
                       f"one of {', '.join(suffixes)}")
    if p.exists():
        if p.is_dir():
            raise CliError(f"{option} {path!r} is a directory, not a file")
        if not p.is_file():
            raise CliError(f"{option} {path!r} exists and is not a regular file")
        if not os.access(p, os.W_OK):
            raise CliError(f"{option} {path!r}: the existing file is not writable")
    _check_writable_dir(option, path, _nearest_existing(p.parent) if not p.parent.exists()
                        else p.parent)
    return p


def check_outputs(args: argparse.Namespace, out_names: Sequence[str] = ()) -> None:
    """Check --out (a directory receiving ``out_names``) and --plot, if given."""
    if getattr(args, "out", None) is not None:
        check_output_dir("--out", args.out, out_names)
    if getattr(args, "plot", None):
        check_output_file("--plot", args.plot)
    if getattr(args, "csv_out", None):
        check_output_file(getattr(args, "csv_flag", "--csv"), args.csv_out, (".csv",))


def read_params_file(path: str) -> Parameters:
    """Parameters from a JSON file written by ``Parameters.save``.

    Raises
    ------
    CliError
        One line naming the file and the fault (missing, a directory, not UTF-8, not JSON,
        not an object, unknown names, values out of range).
    """
    try:
        data = read_json_object(path, what="--params",
                                holds="an object of parameter names and values")
        return Parameters.from_dict(data)
    except ResultFileError as exc:
        raise CliError(f"--params {path!r}: {exc.fault}") from None
    except (ParameterError, TypeError) as exc:
        raise CliError(f"--params {path!r}: {exc}") from None


def parameters_from_args(args: argparse.Namespace) -> Parameters:
    """Build the parameter set of a command from --params, --param, --mu and --rho.

    Raises
    ------
    CliError
        For a malformed or repeated ``--param``, one for ``mu``/``rho`` (they have their own
        options), an unknown name or a value out of range.
    """
    base = read_params_file(args.params) if getattr(args, "params", None) else Parameters()
    changes: dict[str, float | str] = {}
    for item in getattr(args, "param", []) or []:
        if "=" not in item:
            raise CliError(f"--param {item!r}: expected NAME=VALUE, e.g. c_psi=600")
        name, value = (s.strip() for s in item.split("=", 1))
        if name in OWN_OPTION:
            raise CliError(f"--param {item!r}: {name} has its own option; use "
                           f"{OWN_OPTION[name]} {value}")
        if name in changes:
            raise CliError(f"--param {item!r}: {name} is given twice")
        if isinstance(getattr(base, name, None), str):     # a model-form choice
            changes[name] = value
            continue
        try:
            v = float(value)
        except ValueError:
            raise CliError(f"--param {item!r}: {value!r} is not a number") from None
        changes[name] = v
    mu = getattr(args, "mu", None)
    if mu is not None and not isinstance(mu, (list, tuple)):
        changes["mu"] = mu
    if getattr(args, "rho", None) is not None:
        changes["rho"] = args.rho
    try:
        return base.replace(**changes)
    except ParameterError as exc:
        raise CliError(f"--param: {exc}") from None


def mus_from_args(args: argparse.Namespace) -> list[float]:
    """The side-stay angles [deg] of a list option (``--mu 0,24`` or ``--mu 0 24``), in order,
    without repeats."""
    out: list[float] = []
    for group in args.mu:
        for m in (group if isinstance(group, (list, tuple)) else (group,)):
            if m not in out:
                out.append(float(m))
    return out


# ---------------------------------------------------------------------- verdicts
def _statuses(obj: Any, depth: int = 2) -> list[str]:
    """Statuses of the parts of a result (branches, curves, equilibria), ``depth`` levels
    down."""
    out: list[str] = []
    if depth < 0 or obj is None:
        return out
    if isinstance(obj, (list, tuple)):
        for x in obj:
            out += _statuses(x, depth)
        return out
    if not (dataclasses.is_dataclass(obj) and not isinstance(obj, type)):
        return out
    st = getattr(obj, "status", None)
    if isinstance(st, str):
        out.append(str(st))
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name, None)
        if dataclasses.is_dataclass(v) or (isinstance(v, (list, tuple)) and v
                                           and dataclasses.is_dataclass(v[0])):
            out += _statuses(v, depth - 1)
    return out


def status_of(result: Any) -> tuple[str, str]:
    """(status, message) of a result: its own ``status`` and ``message`` if it has them,
    else the worst status of its parts (``completed`` if none has one)."""
    st = getattr(result, "status", None)
    if st is not None:
        return str(st), str(getattr(result, "message", "") or "")
    severity = [str(s) for s in STATUS_SEVERITY]
    worst = str(worst_status(s for s in _statuses(result)
                             if s in severity))          # other vocabularies: ignored
    return worst, ("" if worst == "completed" else f"a part of the result stopped with "
                                                   f"status {worst}")


def finish(result: Any, *, finished: str, saved: str = "") -> None:
    """Decide whether ``result`` may give a verdict; return only if it may.

    Parameters
    ----------
    result : object
        The analysis result (with ``status``/``message``, or parts that have them).
    finished : str
        What was finished, for the interruption line (e.g. ``'2 of 3 branches'``).
    saved : str
        Where the partial result was saved (empty: nothing saved).

    Raises
    ------
    Interrupted
        If the user interrupted the run (its status, or an interrupt seen by the scope).
    Incomplete
        If the result stopped early or failed.
    """
    status, message = status_of(result)
    if status == "interrupted" or interrupt.interrupted():
        where = f"; partial result saved to {saved}" if saved else "; nothing saved"
        raise Interrupted(f"interrupted: {finished}{where}")
    if status != "completed":
        where = f"; partial result saved to {saved}" if saved else ""
        raise Incomplete(f"incomplete ({status}): {message or 'stopped early'}; no verdict"
                         f"{where}")


def unresolved_exit(prog: str, lines: Sequence[str],
                    noun: str = "unresolved probe(s)") -> int:
    """The exit status of a complete result with ``lines`` open items (unresolved probes):
    :data:`EXIT_OK` if there are none, else :data:`EXIT_UNRESOLVED` after one line on stderr
    naming how many and the first."""
    if not lines:
        return EXIT_OK
    more = f" (and {len(lines) - 1} more)" if len(lines) > 1 else ""
    sys.stderr.write(f"{prog}: complete except {len(lines)} {noun}: "
                     f"{lines[0]}{more}\n")
    return EXIT_UNRESOLVED


#: The inputs of the running command outside the operating envelope (set by
#: :func:`run_guarded` under ``--outside-envelope``; every answer then carries the mark).
_OUTSIDE: list[str] = []

#: Options holding an operating point or a window end: (option, attribute, quantity).
_ENVELOPE_OPTIONS = (("--v", "v", "V"), ("--fz", "fz", "Fz"), ("--v-min", "v_min", "V"),
                     ("--v-max", "v_max", "V"), ("--fz-min", "fz_min", "Fz"),
                     ("--fz-max", "fz_max", "Fz"))


def outside_envelope(args: argparse.Namespace) -> list[str]:
    """The options of ``args`` whose value lies outside :data:`OPERATING_ENVELOPE` (each as
    ``'--v 500 m/s > 400'``)."""
    env = OPERATING_ENVELOPE
    out = []
    for option, attr, q in _ENVELOPE_OPTIONS:
        x = getattr(args, attr, None)
        if not isinstance(x, (int, float)) or isinstance(x, bool):
            continue
        lo, hi, unit = ((env.v_min, env.v_max, "m/s") if q == "V"
                        else (env.fz_min, env.fz_max, "N"))
        if x < lo:
            out.append(f"{option} {x:g} {unit} < {lo:g}")
        elif x > hi:
            out.append(f"{option} {x:g} {unit} > {hi:g}")
    return out


def _outside_mark() -> dict:
    return {"note": "outside the operating envelope (--outside-envelope): research only",
            "envelope": OPERATING_ENVELOPE.describe(), "inputs": list(_OUTSIDE)}


def print_json(obj: Any) -> None:
    """Print an object as JSON on stdout. Under ``--outside-envelope`` with inputs outside
    the envelope, an object (or every object of a list) gets ``outside_envelope``: a note, the
    envelope and those inputs."""
    data = to_jsonable(obj)
    if _OUTSIDE:
        if isinstance(data, dict):
            data = {**data, "outside_envelope": _outside_mark()}
        elif isinstance(data, list):
            data = [{**x, "outside_envelope": _outside_mark()} if isinstance(x, dict) else x
                    for x in data]
    json.dump(data, sys.stdout, indent=2)
    sys.stdout.write("\n")


def write_json(path: Path, obj: Any) -> None:
    """Write an object as indented JSON (atomically)."""
    atomic_write_text(path, json.dumps(to_jsonable(obj), indent=2))


def closed_pipe() -> NoReturn:
    """The reader of stdout went away (``mlg-shimmy linear ... | head -1``): end quietly with
    status 141 (128 + SIGPIPE, what the shell reports for a program a closed pipe stopped);
    stdout is pointed at /dev/null so that the interpreter's own flush at exit cannot fail
    again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    raise SystemExit(EXIT_CLOSED_PIPE)


def fail(prog: str, message: str, status: int = EXIT_INPUT) -> NoReturn:
    """Print ``prog: error: message`` on stderr and exit."""
    sys.stderr.write(f"{prog}: error: {message}\n")
    raise SystemExit(status)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


@contextlib.contextmanager
def _held_warnings() -> Iterator[None]:
    """Hold the warnings of a command back until it ends: shown after a result (as before),
    but a numerical warning (RuntimeWarning: an overflow, an invalid value) of a run that ends
    in an error is dropped - the one-line error says what failed."""
    failed = False
    caught: list = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            try:
                yield
            except BaseException:
                failed = True
                raise
    finally:
        for w in caught:
            if not (failed and issubclass(w.category, RuntimeWarning)):
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)


@contextlib.contextmanager
def _envelope_for(args: argparse.Namespace | None) -> Iterator[None]:
    if args is not None and getattr(args, "outside_envelope", False):
        with operating_envelope(None):
            yield
    else:
        yield


def run_guarded(prog: str, func: Callable[[], int | None],
                args: argparse.Namespace | None = None) -> int:
    """Run a command: user errors become one line and exit 2, failed or incomplete work exit
    1, an interruption exit 130 (143 after SIGTERM; see the module docstring); never a
    traceback for these.

    Parameters
    ----------
    prog : str
        ``'mlg-shimmy <command>'``, the prefix of every message.
    func : callable
        The command; returns its exit status (None: 0).
    args : argparse.Namespace, optional
        Its options (``--outside-envelope`` lifts the operating envelope for the run).
    """
    _OUTSIDE[:] = (outside_envelope(args) if args is not None
                   and getattr(args, "outside_envelope", False) else [])
    scope = None
    n_written = len(written_files())
    try:
        with interrupt.InterruptScope() as scope, _sigterm_as_interrupt(), \
                _envelope_for(args), _held_warnings():
            code = int(func() or 0)
        if _OUTSIDE and not getattr(args, "json", False):
            print(f"note: outside the operating envelope {OPERATING_ENVELOPE.describe()} "
                  f"({'; '.join(_OUTSIDE)}; --outside-envelope): research only")
        if scope.interrupted:
            sys.stderr.write(f"{prog}: interrupted\n")
            raise SystemExit(interrupted_exit_code())
        return code
    except SystemExit:
        raise
    except Interrupted as exc:
        sys.stderr.write(f"{prog}: {exc}\n")
        raise SystemExit(interrupted_exit_code()) from None
    except Incomplete as exc:
        sys.stderr.write(f"{prog}: {exc}\n")
        raise SystemExit(EXIT_INCOMPLETE) from None
    except (CliError, ParameterError) as exc:
        fail(prog, _one_line(exc), EXIT_INPUT)
    except ConvergenceError as exc:
        fail(prog, f"numerical failure: {_one_line(exc)}", EXIT_INCOMPLETE)
    except (KeyboardInterrupt, SystemError, ImportError) as exc:
        if not interrupt.is_interrupt(exc, scope):
            raise
        saved = written_files(n_written)
        if saved:
            # (the interrupt came after the command had written complete files)
            names = ("... " if len(saved) > 3 else "") + ", ".join(saved[-3:])
            plural = "s" if len(saved) > 1 else ""
            sys.stderr.write(f"{prog}: interrupted after saving {len(saved)} complete "
                             f"file{plural} ({names})\n")
        else:
            sys.stderr.write(f"{prog}: interrupted before a result was finished; "
                             "nothing saved\n")
        raise SystemExit(interrupted_exit_code()) from None
    except MemoryError:
        fail(prog, "out of memory; reduce the size of the run (--t-end, --ntst, --slices)",
             EXIT_INCOMPLETE)
    except (OverflowError, FloatingPointError, ZeroDivisionError) as exc:
        fail(prog, f"numerical failure: {type(exc).__name__}: {_one_line(exc)}",
             EXIT_INCOMPLETE)
    except BrokenPipeError:
        closed_pipe()
    except OSError as exc:
        fail(prog, f"cannot write {exc.filename or 'the output'}: {exc.strerror or exc}",
             EXIT_INPUT)
