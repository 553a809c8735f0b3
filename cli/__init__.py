"""The ``seatfit`` command: a thin layer over the Python API.

Each subcommand lives in its own module of this package, which states ``HELP`` (its
line in ``seatfit --help``) and, where the first line of its docstring will not do,
``DESCRIPTION``, and defines ``add_arguments(parser)`` and ``run(args) -> int``;
:func:`build_parser` makes its parser from them.
A :class:`~seatfit.SeatfitError` becomes one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys
import warnings

from seatfit import __version__
from seatfit._errors import SeatfitError, SeatfitWarning
from seatfit.cli import _cache
from seatfit.cli._options import in_flags

#: What ``seatfit --help`` tells users (the module docstring above is for developers).
DESCRIPTION = (
    "Fit lumped-parameter models (2, 4, 7 and 11 DOF) of the seated human to vibration "
    "measurements, and rank them."
)
EPILOG = "Start with `seatfit demo --out out`; `seatfit COMMAND --help` describes a command."

#: Subcommand modules, in the order ``seatfit --help`` lists them.
COMMANDS = (
    "models",
    "simulate",
    "draw",
    "datasets",
    "inspect",
    "synth",
    "estimate",
    "fit",
    "rank",
    "evaluate",
    "cohort",
    "report",
    "demo",
)


class _Parser(argparse.ArgumentParser):
    """argparse with seatfit's one-line errors (argparse's own already exit 2)."""

    def error(self, message):
        self.exit(2, f"seatfit: error: {message}; see `{self.prog} --help`\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="seatfit", description=DESCRIPTION, epilog=EPILOG)
    parser.add_argument("--version", action="version", version=f"seatfit {__version__}")
    parser.add_argument(
        "--no-cache",
        action="store_true",
        help="do not use the persistent compilation cache (see SEATFIT_CACHE_DIR)",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        command = importlib.import_module(f"seatfit.cli._{name}")
        description = getattr(command, "DESCRIPTION", command.__doc__.splitlines()[0])
        p = sub.add_parser(name, help=command.HELP, description=description)
        command.add_arguments(p)
        p.set_defaults(func=command.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with _cache.persistent(disabled=args.no_cache), _warnings_as_lines():
            code = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return code
    except BrokenPipeError:
        # The reader stopped early (``seatfit inspect FILE | head``): what was left to
        # print goes nowhere, and Python's own flush at exit must not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except SeatfitError as exc:
        print(f"seatfit: error: {in_flags(exc.line())}", file=sys.stderr)
        return 2
    except OSError as exc:
        # A file that could not be read or written after the checks passed (a full disk,
        # a folder removed meanwhile, a system folder that refuses files): one line
        # too. Outputs are atomic, so nothing half-written is left.
        print(f"seatfit: error: {exc.filename or 'a file'}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("seatfit: interrupted; nothing partial was written", file=sys.stderr)
        return 130


@contextlib.contextmanager
def _warnings_as_lines():
    """Show each :class:`SeatfitWarning` as ``seatfit: warning: <line>`` on stderr, in the
    command line's words and once per distinct message, where Python would print its
    source file, line number and code; other warnings as Python shows them."""
    shown = set()
    default = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if not issubclass(category, SeatfitWarning):
            return default(message, category, filename, lineno, file, line)
        text = in_flags(" ".join(str(message).split()))
        if text not in shown:
            shown.add(text)
            print(f"seatfit: warning: {text}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.simplefilter("always", SeatfitWarning)
        warnings.showwarning = show
        yield


if __name__ == "__main__":
    sys.exit(main())
