"""``mlg-shimmy``: the command-line interface. Each subcommand lives in
:mod:`mlg_shimmy.commands` and is a thin layer over the Python API."""

from __future__ import annotations

import argparse
import importlib
import os
import re
import signal
import sys
from typing import NoReturn

__all__ = ["main", "build_parser", "COMMANDS"]

#: Subcommand name -> module in mlg_shimmy.commands (each defines ``register(subparsers)``).
COMMANDS = {
    "linear": "linear",
    "simulate": "simulate",
    "hopf": "hopf",
    "branch": "branch",
    "diagram": "diagram",
    "atlas": "diagram",
    "report": "report",
    "path": "operations",
    "damper": "operations",
    "validate": "validate",
    "freeplay": "freeplay",
    "show": "runs",
    "continue": "runs",
    "plot": "runs",
}


#: Arguments that are negative numbers, not options: ``--fz -2e5``, ``--mu -10``, ``-inf``.
_NEGATIVE_NUMBER = re.compile(r"^-(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf|infinity|nan)$",
                              re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line error messages (``prog: error: ...``, exit status 2), and
    negative numbers in any notation (``-2e5``) read as values, not as options."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with all subcommands."""
    parser = _Parser(
        prog="mlg-shimmy",
        description="Shimmy analysis of a dual-wheel aircraft main landing gear "
                    "(Howcroft et al. 2013): reduced model, multibody model, comparison.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in dict.fromkeys(COMMANDS.values()):
        importlib.import_module(f"mlg_shimmy.commands.{module}").register(sub)
    return parser


class _Startup:
    """SIGINT while the modules load (before a command's own interruption scope exists):
    recorded, also when it lands where Python can only report it as "Exception ignored"."""

    def __init__(self) -> None:
        self.interrupted = self.terminated = False
        self._handler = self._hook = self._term = None

    def _on_signal(self, signum, frame) -> None:
        self.interrupted = True
        self.terminated = self.terminated or signum == signal.SIGTERM
        raise KeyboardInterrupt

    def _on_unraisable(self, info) -> None:
        if info.exc_type is not None and issubclass(info.exc_type, KeyboardInterrupt):
            self.interrupted = True
            return
        (self._hook or sys.__unraisablehook__)(info)

    def __enter__(self) -> "_Startup":
        try:
            self._handler = signal.getsignal(signal.SIGINT)
            if self._handler is not signal.SIG_IGN:
                signal.signal(signal.SIGINT, self._on_signal)
            self._term = signal.signal(signal.SIGTERM, self._on_signal)
        except ValueError:          # pragma: no cover - not the main thread
            self._handler = self._term = None
        self._hook, sys.unraisablehook = sys.unraisablehook, self._on_unraisable
        return self

    def __exit__(self, *exc) -> None:
        sys.unraisablehook = self._hook
        if self._handler is not None and self._handler is not signal.SIG_IGN:
            signal.signal(signal.SIGINT, self._handler)
        if self._term is not None:
            signal.signal(signal.SIGTERM, self._term)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script.

    Returns (or exits with) 0 when done, 1 when the computation failed or is incomplete, 2
    for bad input, 3 when done with named open items, 130 when interrupted (143 when stopped
    by SIGTERM; see :mod:`mlg_shimmy._common`).
    """
    try:
        with _Startup() as startup:
            parser = build_parser()
            args = parser.parse_args(argv)
            if startup.interrupted:
                raise KeyboardInterrupt
    except Exception as exc:        # noqa: BLE001 - re-raised unless it follows a SIGINT
        # a SIGINT that lands while an extension module initialises (numpy importing
        # datetime) reaches us as that module's ImportError: an interrupt all the same
        if not startup.interrupted:
            raise
        _startup_interrupted(argv, startup)
    except KeyboardInterrupt:
        _startup_interrupted(argv, startup)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        code = int(args.run(args) or 0)
        if argv is None:
            sys.stdout.flush()      # a closed pipe shows here, not at the interpreter's exit
            # the command has finished and written its files: a SIGINT from here on (while
            # the interpreter shuts down) would only turn a finished run into a killed one
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        return code
    except SystemExit as exc:
        if exc.code in (130, 143):
            _exit_interrupted(argv, int(exc.code))
        raise
    except BrokenPipeError:
        from ._common import closed_pipe
        closed_pipe()
    except KeyboardInterrupt:       # landed between the command's own handling and here
        sys.stderr.write(f"mlg-shimmy {args.command}: interrupted\n")
        _exit_interrupted(argv, _code())


def _startup_interrupted(argv: list[str] | None, startup: _Startup) -> NoReturn:
    sys.stderr.write("mlg-shimmy: interrupted while starting; nothing computed\n")
    _exit_interrupted(argv, 143 if startup.terminated else 130)


def _code() -> int:
    from ._common import interrupted_exit_code
    return interrupted_exit_code()


def _exit_interrupted(argv: list[str] | None, code: int = 130) -> NoReturn:
    """Exit with status ``code`` (130, or 143 after SIGTERM) after an interrupt.

    As the process entry point (``argv`` None) leave directly once the output is flushed: a
    KeyboardInterrupt that passed through an extension module's own evaluation of Python
    code leaves CPython's "unhandled KeyboardInterrupt" flag set, and the interpreter would
    then end by killing itself with SIGINT instead of returning 130. Files are written
    atomically before this point, so nothing is lost.
    """
    if argv is None:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    raise SystemExit(code)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
