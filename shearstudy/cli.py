"""Command line: ``shearstudy <command> ...`` (also ``python -m shearstudy``).

Each command lives in its own module under :mod:`shearstudy.commands` and
provides ``register(subparsers)``, which adds its parser and sets
``func(args) -> int``.  This file only assembles them, and owns how the
program ends:

* a user error (:class:`~shearstudy.errors.ShearstudyError`, a bad argument,
  a file that cannot be read or written) prints one line on stderr,
  ``shearstudy <command>: error: <what is wrong and what is allowed>``, and
  exits 2 — never a traceback (``SHEARSTUDY_TRACEBACK=1`` shows it, for
  debugging);
* a closed stdout (``shearstudy check --keys | head``) ends the program
  quietly with exit 0;
* Ctrl-C prints one line and exits 130.

Helpers the commands share for their arguments: :func:`load_scene` and the
argparse types made by :func:`number` (a finite number in a range, or a list of them), among them
:data:`positive_int`, :data:`positive_float` and :func:`area_fraction`.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
from pathlib import Path

from shearstudy.limits import INT_MAX

# module names under shearstudy.commands, in the order they appear in --help
COMMANDS = ["run", "deck", "check", "sweep", "sweep_summary", "theory", "steady", "hydro", "collide", "cool", "study",
            "report"]


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error: what is wrong, and where the allowed values are."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    from shearstudy import __version__

    parser = Parser(
        prog="shearstudy",
        description="Sheared 2D granular gas: LAMMPS DEM, profiles and Jenkins-Richman kinetic theory "
        "(Saitoh & Hayakawa, PRE 75, 021302, 2007).",
    )
    parser.add_argument("--version", action="version", version=f"shearstudy {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f"shearstudy.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"shearstudy.commands.{name}":
                continue  # command not built yet
            raise
        mod.register(sub)
    return parser


# -- argument helpers for the commands -----------------------------------------------------------------------


def allowed_range(lo=None, hi=None, lo_open=False, hi_open=False, symbol="x") -> str:
    """A range as the help texts write it: ``>= 1``, ``> 0``, ``0 < e <= 1``, ``any``."""
    lt_lo, lt_hi = ("<" if lo_open else "<="), ("<" if hi_open else "<=")
    lo, hi = (None if v is None else str(v) if isinstance(v, int) else f"{v:.12g}" for v in (lo, hi))
    if lo is not None and hi is not None:
        return f"{lo} {lt_lo} {symbol} {lt_hi} {hi}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo}"
    if hi is not None:
        return f"{lt_hi} {hi}"
    return "any"


def number_in(text, lo=None, hi=None, *, lo_open=False, hi_open=False, whole=False, symbol="x", what=None):
    """``text`` as a finite number (``whole``: an int) in the range, else :class:`argparse.ArgumentTypeError`
    with one line: what is expected, the allowed range and the text given (argparse adds the option's name)."""
    what = what or ("a whole number" if whole else "a finite number")
    allowed = allowed_range(lo, hi, lo_open, hi_open, symbol)
    refusal = argparse.ArgumentTypeError(f"expected {what}" + ("" if allowed == "any" else f" {allowed}")
                                         + f", got {text!r}")
    try:
        value = int(str(text).strip()) if whole else float(text)
    except (TypeError, ValueError):
        raise refusal from None
    if not math.isfinite(value):
        raise refusal
    if ((lo is not None and (value < lo or (lo_open and value == lo)))
            or (hi is not None and (value > hi or (hi_open and value == hi)))):
        raise refusal
    return value


def number(lo=None, hi=None, *, lo_open=False, hi_open=False, whole=False, symbol="x", what=None, many=False):
    """An argparse ``type``: a finite number in the range (see :func:`number_in`); ``many``: a comma-separated
    list of them (at least one).  Every numeric option of every command is declared with it, so a bad value
    is refused while the arguments are parsed, before anything runs."""
    def one(text):
        return number_in(text, lo, hi, lo_open=lo_open, hi_open=hi_open, whole=whole, symbol=symbol, what=what)

    def parse(text):
        if not many:
            return one(text)
        parts = [p for p in str(text).split(",") if p.strip()]
        try:
            if parts:
                return [one(p) for p in parts]
        except argparse.ArgumentTypeError:
            pass
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, each {allowed_range(lo, hi, lo_open, hi_open, symbol)}, "
                                         f"got {text!r}")

    parse.__name__ = "whole number" if whole else "number"
    return parse


positive_int = number(1, whole=True)
positive_float = number(0, lo_open=True)
#: a count or a seed handed to LAMMPS or MPI
c_int = number(1, INT_MAX, whole=True, symbol="n")


def area_fraction(text: str) -> float:
    from shearstudy.theory.kinetic import NU_C

    return number_in(text, 0, NU_C, lo_open=True, hi_open=True, symbol="nu", what="an area fraction, a number")


def load_scene(path: str | None):
    """The scene of a SCENE argument (the embedded quick scene for None), refusing a folder or a binary file
    with one message before the scene loader sees it."""
    from shearstudy import scene as scene_mod
    from shearstudy.errors import ShearstudyError

    if path is not None:
        p = Path(path)
        allowed = "give a scene TOML file (`shearstudy check --keys` lists its keys; shearstudy/data/*.toml are examples)"
        if p.is_dir():
            raise ShearstudyError(f"{p} is a folder; {allowed}")
        if p.is_file():
            try:
                p.read_text(encoding="utf-8")
            except UnicodeDecodeError:
                raise ShearstudyError(f"{p} is not a text file; {allowed}") from None
    return scene_mod.load(path)


def writable_file(path) -> Path:
    """An output file path that is not a folder and whose folder exists."""
    from shearstudy.errors import ShearstudyError

    p = Path(path)
    if p.is_dir():
        raise ShearstudyError(f"{p} is a folder; give the file to write")
    if not p.parent.is_dir():
        raise ShearstudyError(f"cannot write {p}: the folder {p.parent} does not exist")
    return p


# -- how the program ends ------------------------------------------------------------------------------------
def one_line(message: str) -> str:
    """A possibly multi-line message (e.g. one problem per line) as one line: the problems joined by '; '."""
    lines = [ln.strip() for ln in str(message).splitlines() if ln.strip()]
    if not lines:
        return "unknown error"
    rest = [ln[2:] if ln.startswith("- ") else ln for ln in lines[1:]]
    return lines[0].rstrip(":") + (": " + "; ".join(rest) if rest else "")


def _quiet_stdout() -> None:
    """After a broken pipe: send whatever stdout still holds to /dev/null, so the exit flush cannot fail."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # stdout without a file descriptor (e.g. captured)
        pass


def _fail(prog: str, message: str) -> int:
    try:
        print(f"{prog}: error: {one_line(message)}", file=sys.stderr)
    except (BrokenPipeError, OSError):
        pass
    return 2


def main(argv: list[str] | None = None) -> int:
    from shearstudy.errors import ShearstudyError

    traceback = os.environ.get("SHEARSTUDY_TRACEBACK") not in (None, "", "0")
    prog = "shearstudy"
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help, --version, or a bad argument (already said in one line)
            sys.stdout.flush()
            return exc.code if isinstance(exc.code, int) else 2
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        prog = f"shearstudy {args.command}"
        rc = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed stdout shows here, not at interpreter exit
        return rc
    except BrokenPipeError:
        _quiet_stdout()
        return 0
    except ShearstudyError as exc:
        if traceback:
            raise
        _fail(prog, str(exc))
        return getattr(exc, "exit_code", 2)  # an interrupted run: the shell's 128 + signal
    except OSError as exc:
        if traceback or exc.filename is None:
            raise
        where = f"{exc.filename}" + (f" -> {exc.filename2}" if exc.filename2 else "")
        return _fail(prog, f"{exc.strerror or type(exc).__name__}: {where}")
    except KeyboardInterrupt:
        _fail(prog, "interrupted")
        return 130


if __name__ == "__main__":
    sys.exit(main())
