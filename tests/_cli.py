"""Running the command line in-process, for the tests."""

from __future__ import annotations

from mlg_shimmy.cli import main


def run(capsys, *argv: str) -> tuple[int, str, str]:
    """``mlg-shimmy *argv`` in this process: (exit code, stdout, stderr)."""
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = int(exc.code or 0)
    out = capsys.readouterr()
    return code, out.out, out.err
