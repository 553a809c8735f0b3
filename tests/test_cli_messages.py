"""The library's messages name its arguments; the command line prints its options."""

from __future__ import annotations

import pytest

from seatfit.cli._options import FLAGS, in_flags


@pytest.mark.parametrize(
    ("library", "command_line"),
    [
        ("starts must be at least 1, got 0", "--starts must be at least 1, got 0"),
        ("coherence_min must be in [0, 1), got 1.2", "--coherence-min must be in [0, 1), got 1.2"),
        (
            "only 3 frequencies in the band; widen `fmin_hz`/`fmax_hz`",
            "only 3 frequencies in the band; widen --fmin/--fmax",
        ),
        (
            "a.csv: seat_force_n without `platform_mass_kg`: the plate mass",
            "a.csv: seat_force_n without --platform-mass: the plate mass",
        ),
        ("x; use fewer `workers`", "x; use fewer --workers"),
        (
            "x; or correct `scheduler` / SEATFIT_SCHEDULER",
            "x; or correct --scheduler / SEATFIT_SCHEDULER",
        ),
        (
            "x; say what is common with `shared` PATTERN",
            "x; say what is common with --shared PATTERN",
        ),
        # An argument's name elsewhere in the line is a word, and stays one.
        (
            "the budget (4 starts) is smaller than one round",
            "the budget (4 starts) is smaller than one round",
        ),
        (
            "see `seatfit models` for the names; `zz` stays",
            "see `seatfit models` for the names; `zz` stays",
        ),
    ],
)
def test_arguments_become_options(library, command_line):
    assert in_flags(library) == command_line


def test_every_flag_is_an_option_of_the_command_line():
    from seatfit.cli import build_parser

    options = set()
    for action in build_parser()._subparsers._group_actions:
        for sub in action.choices.values():
            options |= {o for a in sub._actions for o in a.option_strings}
    assert set(FLAGS.values()) <= options


def test_a_data_warning_is_one_line_in_every_command(tmp_path, capsys):
    # A curve whose "Hz" column reaches 150: valid, but probably rad/s. Python would show
    # the warning with its source file, line number and code line; the command line shows
    # it as one line, once, in any command that reads the file (here one that fits
    # nothing, and one that stops at a bad option after reading it).
    from seatfit.cli import main

    path = tmp_path / "rad.csv"
    path.write_text("frequency_hz,stht\n" + "".join(f"{f},1\n" for f in (10, 50, 90, 130, 150)))
    expected = f"seatfit: warning: {path}, column 'frequency_hz': frequencies reach 150 Hz"
    assert main(["inspect", str(path)]) == 0
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(expected)
    assert main(["rank", str(path), "--response", "tr_pelvis", "--out", str(tmp_path / "o")]) == 2
    warning, error = capsys.readouterr().err.splitlines()
    assert warning.startswith(expected) and error.startswith("seatfit: error: ")
