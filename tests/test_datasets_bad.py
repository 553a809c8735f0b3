"""The corpus of broken files in tests/data/bad/: each gives its own one-line message
naming the place of the problem, through the Python API and through ``seatfit
inspect``, and is left byte-identical.

Rows are file line numbers counted from 1 (the header is row 1).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from seatfit import DatasetError, datasets

BAD = Path(__file__).parent / "data" / "bad"

#: file -> fragments its message must contain (problem, then row/column where known).
EXPECTED = {
    "empty.csv": ["the file is empty"],
    "header_only.csv": ["row 1", "no data rows after the header"],
    "misspelt_column.csv": ["row 1", "column 'sthtt'", "unknown column", "did you mean 'stht'?"],
    "missing_frequency.csv": ["row 1", "missing column 'frequency_hz'"],
    "radians_column.csv": ["row 1", "column 'frequency_rad_s'", "divide rad/s by 2 pi"],
    "duplicate_column.csv": ["row 1", "column 'tr_head'", "same column as 'stht'"],
    "orphan_std.csv": ["row 1", "'stht_std' has no modulus column 'stht'"],
    "lower_without_upper.csv": ["row 1", "'stht_lower' needs 'stht_upper'"],
    "non_numeric.csv": ["row 4", "column 'stht'", "'1.4x' is not a number"],
    "empty_cell.csv": ["row 4", "column 'stht'", "empty cell"],
    "decimal_comma.csv": ["row 4", "column 'stht'", "'1,45' is not a number", "decimal"],
    "ragged.csv": ["row 4", "row has 2 cells, the header has 3 columns"],
    "nan_value.csv": ["row 5", "column 'stht_std'", "nan is not a finite number"],
    "inf_value.csv": ["row 3", "column 'stht'", "inf is not a finite number"],
    "zero_frequency.csv": ["row 2", "column 'frequency_hz'", "0.0 Hz is not positive"],
    "duplicate_frequency.csv": ["row 5", "column 'frequency_hz'", "3.0 Hz repeats", "row 4"],
    "decreasing_frequency.csv": ["row 5", "column 'frequency_hz'", "3.0 Hz is below", "sort"],
    "negative_modulus.csv": ["row 4", "column 'stht'", "modulus -1.45 is negative"],
    "zero_modulus.csv": ["row 6", "column 'stht'", "modulus is 0"],
    "negative_std.csv": ["row 6", "column 'stht_std'", "standard deviation -0.07 is negative"],
    "lower_above_upper.csv": ["row 3", "column 'stht_lower'", "above the upper bound"],
    "too_few_points.csv": ["only 3 frequency point(s)", "at least 5"],
    "digitised_three_columns.csv": ["row 1", "without a header row must have two columns"],
    "comment_metadata.csv": ["line 2, column 14", "not valid TOML"],
    "malformed_sidecar.csv": ["malformed_sidecar.meta.toml, line 2, column 12", "not valid TOML"],
    "unknown_metadata_key.csv": ["unknown_metadata_key.meta.toml", "'subject'", "'subjects'?"],
    "subjects_not_integer.csv": ["subjects_not_integer.meta.toml", "'subjects' must be an integer"],
    "latin1.csv": ["row 1", "not UTF-8 text (byte 0xb2)"],
    "spreadsheet_named.csv": ["not a text table", "ZIP archive"],
    "unsupported.xlsx": ["unsupported file type '.xlsx'"],
    "text_named.mat": ["not a MATLAB .mat file", "text file", ".csv extension"],
    "hdf5_v73.mat": ["v7.3 (HDF5)", "-v7"],
    "corrupt.mat": ["damaged or unsupported MATLAB .mat file"],
    "missing_variable.mat": ["missing variable 'frequency_hz'"],
    "complex_variable.mat": ["variable 'stht'", "is complex"],
    "length_mismatch.mat": ["variable 'stht'", "5 values, 'frequency_hz' has 6"],
}


def _digest(name: str) -> dict[str, str]:
    """SHA-256 of the file and of its sidecar, if any."""
    paths = [BAD / name, BAD / f"{Path(name).stem}.meta.toml"]
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in paths if p.exists()}


def test_the_corpus_is_complete():
    data_files = {p.name for p in BAD.iterdir() if not p.name.endswith(".meta.toml")}
    assert data_files == set(EXPECTED)
    assert len(EXPECTED) >= 15


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_python_api_names_the_problem(name):
    before = _digest(name)
    with pytest.raises(DatasetError) as info:
        datasets.read(BAD / name)
    line = info.value.line()
    assert "\n" not in line
    assert Path(name).stem in line  # the file (or its sidecar) is named
    for fragment in EXPECTED[name]:
        assert fragment in line, f"{fragment!r} not in {line!r}"
    assert _digest(name) == before


@pytest.fixture(scope="module")
def cli_results():
    """``seatfit inspect`` on every corpus file, run a few at a time (each start imports
    JAX, about a second)."""

    def run(name):
        before = _digest(name)
        done = subprocess.run(
            [sys.executable, "-m", "seatfit.cli", "inspect", str(BAD / name)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        return done, before, _digest(name)

    with ThreadPoolExecutor(max_workers=min(4, os.cpu_count() or 1)) as pool:
        return dict(zip(sorted(EXPECTED), pool.map(run, sorted(EXPECTED)), strict=True))


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_inspect_prints_one_line_and_exits_2(cli_results, name):
    done, before, after = cli_results[name]
    assert done.returncode == 2, done.stderr
    assert done.stdout == ""
    assert "Traceback" not in done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("seatfit: error: ")
    for fragment in EXPECTED[name]:
        assert fragment in lines[0]
    assert after == before
