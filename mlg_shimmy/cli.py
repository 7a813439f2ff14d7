"""``mlg-shimmy``: the command-line interface. Each subcommand lives in
:mod:`mlg_shimmy.commands` and is a thin layer over the Python API."""

from __future__ import annotations

import argparse
import importlib
import sys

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
}


class _Parser(argparse.ArgumentParser):
    """argparse with one-line error messages (``prog: error: ...``, exit status 2)."""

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


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    return int(args.run(args) or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
