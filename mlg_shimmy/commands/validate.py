"""``mlg-shimmy validate``: the paper's numbers against the project's, written into the docs.

Computes every quantity of :mod:`reduced_model.paper_numbers` with the project's API
(:mod:`analyses.validation`) and rewrites the generated tables of docs/validation.md
between their markers (the hand-written text around them is kept); with ``--readings`` also
the table of docs/model.md that shows what each model-form option changes. ``--check``
compares instead of writing and exits 1 if a committed number differs from the computed one
at the precision it is printed with.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._common import CliError, Incomplete, run_guarded

_TIERS = ("cheap", "slow", "atlas")
#: The project's source tree (its docs/ are the default documents).
_PROJECT = Path(__file__).resolve().parents[2]
_DEFAULT = "(default)"


def _document(option: str, given: str | None, name: str) -> str:
    """The document of ``option``: as given, or ``docs/<name>`` of the working directory,
    else of the project's source tree; a missing default names where it looked."""
    if given is not None and given != _DEFAULT:
        return given
    places = [Path.cwd() / "docs" / name, _PROJECT / "docs" / name]
    for p in places:
        if p.is_file():
            return str(p)
    raise CliError(f"{option}: no docs/{name} found (looked in {places[0]} and {places[1]}); "
                   f"give {option} FILE")


def _out_document(given: str | None) -> tuple[str, str]:
    """The document of ``--out DIR``, ``DIR/validation.md`` (default: docs/ of the working
    directory, else of the project's source tree), and a note for stderr. A path to a file (an
    existing one, or a ``.md`` name) is the document itself, as before ``--out`` named a
    directory like every other command's: kept working, the note says so."""
    if given is None:
        return _document("--out", None, "validation.md"), ""
    p = Path(given)
    if p.is_dir():
        doc = p / "validation.md"
        if not doc.is_file():
            raise CliError(f"--out {given}: the directory has no validation.md (--out names the "
                           "directory holding the document, e.g. docs)")
        return str(doc), ""
    if p.is_file() or p.suffix.lower() == ".md":
        return given, (f"note: --out {given} names a file, used as the document; --out names a "
                       "directory (the one holding validation.md), as for every command")
    raise CliError(f"--out {given}: no such directory (--out names the directory holding "
                   "validation.md, e.g. docs)")


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser(
        "validate", help="compute the paper's numbers and write/check docs/validation.md",
        description="Compute every quantitative statement of the paper that the project "
                    "reproduces (frequencies [Hz], velocities [m/s], forces [N], amplitudes "
                    "[deg, mm]) with the project's API, and write the paper-vs-project tables "
                    "into the generated blocks of the document (about 2 minutes; 'atlas' "
                    "rows take most of it).")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="directory of the document validation.md to update or check (default "
                        "docs/ of the working directory, else of the project's source tree; "
                        "a file path is still taken as the document, with a note)")
    p.add_argument("--tiers", default=",".join(_TIERS),
                   help="comma-separated cost tiers to compute: cheap (~1 s), slow (~10 s), "
                        "atlas (~1 min); rows of other tiers keep their printed values "
                        "(default: all)")
    p.add_argument("--readings", metavar="FILE", nargs="?", const=_DEFAULT,
                   help="also regenerate the readings table of FILE (default docs/model.md, "
                        "found as --out is; about 1 minute)")
    p.add_argument("--check", action="store_true",
                   help="do not write: exit 1 and list the rows whose printed number differs "
                        "from the computed one at its printed precision")
    p.set_defaults(run=lambda a: run_guarded("mlg-shimmy validate", lambda: _run(a), a))


def _read(option: str, path: str, blocks: tuple[str, ...]) -> str:
    """The text of a document, checked before any work: a readable UTF-8 file with every
    generated block ``blocks`` (a truncated or empty document is refused, naming them)."""
    from analyses.validation import missing_blocks

    p = Path(path)
    if not p.is_file():
        raise CliError(f"{option}: {path} is not a file")
    try:
        text = p.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CliError(f"{option} {path}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise CliError(f"{option} {path}: cannot be read ({exc.strerror or exc})") from None
    missing = missing_blocks(text, blocks)
    if missing:
        what = "is empty" if not text.strip() else "lacks generated blocks"
        raise CliError(f"{option} {path} {what} ({', '.join(missing)}: the <!-- BEGIN "
                       "GENERATED: name --> ... <!-- END GENERATED: name --> markers); "
                       "truncated, or not the project's document?")
    return text


def _run(args: argparse.Namespace) -> int:
    from analyses import validation as val
    from reduced_model.io import atomic_write_text

    tiers = tuple(t.strip() for t in args.tiers.split(",") if t.strip())
    bad = sorted(set(tiers) - set(_TIERS))
    if bad or not tiers:
        raise CliError(f"--tiers: {','.join(bad) or '(empty)'} is not a tier; choose from "
                       f"{', '.join(_TIERS)}")
    args.out, out_note = _out_document(args.out)
    if args.readings:
        args.readings = _document("--readings", args.readings, "model.md")
    text = _read("--out", args.out, val.DOCUMENT_BLOCKS)
    readings_text = (_read("--readings", args.readings, val.READINGS_BLOCKS)
                     if args.readings else None)
    if out_note:                 # after the checks: a refused document is one line
        sys.stderr.write(out_note + "\n")

    def note(name: str) -> None:
        sys.stderr.write(f"  computing {name}\n")

    values = val.compute(tiers, progress=note)
    stale = val.mismatches(text, values)
    readings = None
    if readings_text is not None:
        readings = val.reading_values(progress=note)
        stale += val.reading_mismatches(readings_text, readings)
    if args.check:
        for line in stale:
            print(line)
        if stale:
            raise Incomplete(f"{len(stale)} printed number(s) differ from the code: run "
                             "`mlg-shimmy validate` to regenerate")
        print(f"{len(values)} computed numbers agree with {args.out} at their printed "
              "precision")
        return 0
    # rows of tiers not computed keep the numbers the document prints
    merged = {**val.document_values(text), **values}
    command = "mlg-shimmy validate" + ("" if tiers == _TIERS else f" --tiers {args.tiers}")
    atomic_write_text(Path(args.out), val.update_document(text, merged, command))
    print(f"wrote {args.out} ({len(values)} numbers computed, {len(stale)} changed)")
    if readings is not None:
        atomic_write_text(Path(args.readings),
                          val.update_readings(readings_text, readings,
                                              "mlg-shimmy validate --readings"))
        print(f"wrote the readings table of {args.readings}")
    return 0
