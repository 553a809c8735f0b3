"""Bad arguments to ``python -m seatfit.benchmarks`` stop before anything is measured."""

from __future__ import annotations

from usage_errors import usage_error

from seatfit.benchmarks import main


def test_unknown_workload_is_one_line_and_exit_2(capsys):
    line = usage_error(main, ["--only", "warm_fit,bogus"], capsys)
    assert "unknown workload bogus" in line and "step_profile" in line


def test_out_that_is_a_file_is_one_line_and_exit_2(tmp_path, capsys):
    taken = tmp_path / "results"
    taken.write_text("keep me\n")
    line = usage_error(main, ["--quick", "--out", str(taken)], capsys)
    assert "--out" in line and str(taken) in line and "writable folder" in line
    assert taken.read_text() == "keep me\n"
