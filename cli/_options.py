"""Argument parsing shared by several subcommands."""

from __future__ import annotations

import argparse
import re

from seatfit._environment import default_workers
from seatfit._errors import SeatfitError
from seatfit._io import output_folder

#: Arguments of the library and the options that set them. A library message names the
#: argument it checks first (``starts must be at least 1``) and quotes any other it
#: mentions in backticks (``widen `fmin_hz`/`fmax_hz```); the command line prints the
#: option in both places (``--starts must be at least 1``, ``widen --fmin/--fmax``).
FLAGS = {
    "starts": "--starts",
    "budget": "--budget",
    "budget_s": "--budget",
    "bootstrap": "--bootstrap",
    "refine": "--refine",
    "workers": "--workers",
    "holdout_bands": "--holdout-bands",
    "scheduler": "--scheduler",
    "shared": "--shared",
    "free": "--free",
    "fmin_hz": "--fmin",
    "fmax_hz": "--fmax",
    "resolution_hz": "--resolution",
    "overlap": "--overlap",
    "coherence_min": "--coherence-min",
    "platform_mass_kg": "--platform-mass",
    "each": "--each",
}

_QUOTED = re.compile(r"`(\w+)`")


def in_flags(line: str) -> str:
    """A library message in the command line's words: an argument of :data:`FLAGS` that
    opens the line, or one in backticks anywhere, becomes its option."""
    line = _QUOTED.sub(lambda m: FLAGS.get(m[1], m[0]), line)
    name, space, rest = line.partition(" ")
    return f"{FLAGS[name]} {rest}" if space and name in FLAGS else line


def add_out_folder(parser: argparse.ArgumentParser) -> None:
    """``--out DIR``: the folder a command writes into, checked as the command line is
    read (:func:`seatfit._io.output_folder`), before any data is read or fitted."""
    parser.add_argument(
        "--out", required=True, type=_out_folder, metavar="DIR", help="output folder"
    )


def _out_folder(text: str):
    try:
        return output_folder(text)
    except SeatfitError as exc:
        raise argparse.ArgumentTypeError(exc.line()) from None


def add_workers(parser: argparse.ArgumentParser) -> None:
    """``--workers N``: processes that fit models side by side (default: one per core)."""
    parser.add_argument(
        "--workers",
        type=int,
        default=default_workers(),
        metavar="N",
        help="processes fitting models side by side (default: one per CPU core, "
        f"{default_workers()} here; 1 fits in this process)",
    )


def add_fit_workers(parser: argparse.ArgumentParser) -> None:
    """``--workers N``: processes sharing each search round of one fit (default 1)."""
    parser.add_argument(
        "--workers",
        type=int,
        default=1,
        metavar="N",
        help="processes sharing each search round's runs (default 1: this process "
        "alone; the result is the same for any N, each extra process takes a few "
        f"seconds to start; {default_workers()} CPU cores here)",
    )


def add_frequency_grid(parser: argparse.ArgumentParser, points: int = 200) -> None:
    """``--fmin``, ``--fmax`` (Hz) and ``--points`` of a log-free linear grid."""
    parser.add_argument("--fmin", type=float, default=0.5, help="lowest frequency, Hz")
    parser.add_argument("--fmax", type=float, default=20.0, help="highest frequency, Hz")
    parser.add_argument("--points", type=int, default=points, help="number of frequencies")


def frequency_grid(args: argparse.Namespace, minimum_points: int = 2):
    """The linear frequency grid in Hz asked for by ``--fmin/--fmax/--points``."""
    import numpy as np

    if not (args.fmin > 0 and np.isfinite(args.fmax)):
        raise SeatfitError(f"--fmin must be a positive frequency in Hz, got {args.fmin}")
    if args.fmin >= args.fmax:
        raise SeatfitError(
            f"--fmin ({args.fmin} Hz) must be below --fmax ({args.fmax} Hz)",
            fix="swap or correct the band",
        )
    if args.points < minimum_points:
        raise SeatfitError(
            f"--points must be at least {minimum_points}, got {args.points}",
            fix="ask for more frequencies",
        )
    return np.linspace(args.fmin, args.fmax, args.points)


def add_model_parameters(parser: argparse.ArgumentParser) -> None:
    """``MODEL`` and its parameter set: ``--preset NAME`` and repeated ``--set``."""
    parser.add_argument("model", metavar="MODEL", help="bundled model name or a model .toml file")
    add_parameter_overrides(parser)


def model_parameters(args: argparse.Namespace):
    """``(model, values)``: the model ``MODEL`` and its parameter set in SI units."""
    from seatfit import models

    model = models.load(args.model)
    return model, model.parameters(args.preset, overrides=parameter_overrides(args.overrides))


def add_holdout_bands(parser: argparse.ArgumentParser) -> None:
    """``--holdout-bands K`` of a ranking, read as ``args.holdout_bands``."""
    parser.add_argument(
        "--holdout-bands",
        type=int,
        default=5,
        metavar="K",
        help="frequency bands left out in turn for the hold-out error (default 5; 0: no "
        "hold-out error, and none of its refits)",
    )


def add_data(parser: argparse.ArgumentParser, help: str) -> None:
    """The positional ``DATA...`` (one or more), read as ``args.data``."""
    parser.add_argument("data", nargs="+", metavar="DATA", help=help)


def add_parameter_overrides(parser: argparse.ArgumentParser) -> None:
    """``--preset NAME`` and repeated ``--set NAME=VALUE``."""
    parser.add_argument("--preset", default=None, help="parameter preset (default: 'default')")
    add_overrides(parser, "override one parameter in SI units, e.g. --set m_head=5.2 (repeatable)")


def add_overrides(parser: argparse.ArgumentParser, help: str) -> None:
    """Repeated ``--set NAME=VALUE``, read as ``args.overrides`` (:func:`parameter_overrides`)."""
    parser.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE", help=help
    )


def parameter_overrides(items: list[str]) -> dict[str, float]:
    """Parse ``NAME=VALUE`` strings into a dict, with one-line errors."""
    values = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise SeatfitError(f"--set expects NAME=VALUE, got '{item}'", fix="e.g. --set m_head=5")
        try:
            values[name.strip()] = float(text)
        except ValueError:
            raise SeatfitError(
                f"--set {name}: '{text}' is not a number", fix="give the value in SI units"
            ) from None
    return values
