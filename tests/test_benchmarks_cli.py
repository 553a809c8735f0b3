"""Bad arguments to ``python -m seatfit.benchmarks`` stop before anything is measured."""

from __future__ import annotations

import pytest

from seatfit.benchmarks import main


def error_line(capsys) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[0].startswith("usage:")  # argparse's usage, then one line of error
    assert len(lines) == 2, lines
    return lines[1]


def test_unknown_workload_is_one_line_and_exit_2(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--only", "warm_fit,bogus"])
    assert stop.value.code == 2
    line = error_line(capsys)
    assert "unknown workload bogus" in line and "step_profile" in line


def test_out_that_is_a_file_is_one_line_and_exit_2(tmp_path, capsys):
    taken = tmp_path / "results"
    taken.write_text("keep me\n")
    with pytest.raises(SystemExit) as stop:
        main(["--quick", "--out", str(taken)])
    assert stop.value.code == 2
    line = error_line(capsys)
    assert "--out" in line and str(taken) in line and "writable folder" in line
    assert taken.read_text() == "keep me\n"
