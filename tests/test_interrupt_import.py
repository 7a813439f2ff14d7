"""An interrupt that lands while an extension module initialises reaches the command line as
an ImportError with no chained cause (measured: SIGINT 0.05 s into `import exudyn` gives
"Exudyn could not import its compiled module ... initialization failed"): after an interrupt
it is an interrupted run (exit 130, one line), without one a genuine import failure."""

from __future__ import annotations

import pytest

from continuation import interrupt
from mlg_shimmy._common import run_guarded


def test_import_error_after_an_interrupt_is_an_interruption(capsys) -> None:
    def command() -> int:
        interrupt.note_interrupt()          # what the scope's SIGINT handler records
        raise ImportError("Exudyn could not import its compiled module: initialization "
                          "failed")

    with pytest.raises(SystemExit) as exc:
        run_guarded("mlg-shimmy report", command)
    assert exc.value.code == 130
    err = capsys.readouterr().err
    assert err == "mlg-shimmy report: interrupted before a result was finished; nothing saved\n"


def test_import_error_without_an_interrupt_is_raised() -> None:
    def command() -> int:
        raise ImportError("No module named 'exudynCPP'")

    with pytest.raises(ImportError, match="exudynCPP"):
        run_guarded("mlg-shimmy report", command)


def test_is_interrupt_reads_an_import_error_by_its_scope() -> None:
    err = ImportError("initialization failed")
    assert not interrupt.is_interrupt(err)
    with interrupt.InterruptScope() as scope:
        assert not interrupt.is_interrupt(err)          # no interrupt recorded yet
        interrupt.note_interrupt()
        assert interrupt.is_interrupt(err)              # the active scope recorded one
    assert not interrupt.is_interrupt(err)              # the scope has ended...
    assert interrupt.is_interrupt(err, scope)           # ...but it says what happened
    assert not interrupt.is_interrupt(ValueError("x"), scope)


def test_an_interrupt_after_the_result_was_saved_says_what_was_saved(capsys, tmp_path) -> None:
    """A SIGINT that lands after the command wrote its complete result (seen once on an idle
    machine: test_interrupted_branch's run had saved branches.npz when the interrupt came)
    names the files written, instead of 'nothing saved'; one written before the command
    began is not counted."""
    from continuation.io import atomic_write_text

    atomic_write_text(tmp_path / "before.json", "{}")

    def command() -> int:
        atomic_write_text(tmp_path / "branches.json", "{}")
        atomic_write_text(tmp_path / "branches.npz", "x")
        raise KeyboardInterrupt

    with pytest.raises(SystemExit) as exc:
        run_guarded("mlg-shimmy branch", command)
    assert exc.value.code == 130
    err = capsys.readouterr().err
    assert err == (f"mlg-shimmy branch: interrupted after saving 2 complete files "
                   f"({tmp_path / 'branches.json'}, {tmp_path / 'branches.npz'})\n")
