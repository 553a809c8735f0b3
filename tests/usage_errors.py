"""A command-line tool's bad argument: exit 2, argparse's usage, then one error line."""

from __future__ import annotations

import pytest


def usage_error(main, argv, capsys) -> str:
    """Run ``main(argv)``, which must stop on a bad argument before doing anything:
    exit code 2, argparse's usage (possibly wrapped), then exactly one line of error,
    last. Returns that line."""
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[0].startswith("usage:"), lines
    assert [i for i, x in enumerate(lines) if "error:" in x] == [len(lines) - 1], lines
    return lines[-1]
