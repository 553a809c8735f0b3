"""``read`` and ``write``: choosing the format from the file extension."""

from __future__ import annotations

import warnings
from pathlib import Path

from seatfit._errors import DatasetError
from seatfit._io import output_file
from seatfit.datasets._check import DatasetWarning, radians_hint
from seatfit.datasets._dataset import Dataset
from seatfit.datasets._mat import read_mat, write_mat
from seatfit.datasets._text import read_text, write_csv

TEXT_SUFFIXES = (".csv", ".txt", ".tsv", ".dat")


def read(path: str | Path, *, digitised_key: str = "stht") -> Dataset:
    """Read a data file: a seatfit CSV or a digitised export (``.csv``, ``.txt``,
    ``.tsv``, ``.dat``), or a MATLAB ``.mat`` file. The file is only read.

    ``digitised_key`` names the response held by the y column of a headerless
    two-column export (default ``stht``). Frequencies that look like rad/s give a
    :class:`DatasetWarning`; every problem raises :class:`DatasetError`.
    """
    given, path = str(path), Path(path)  # the message keeps the spelling given (./demo)
    if not path.is_file():
        what = "is a directory, not a data file" if path.is_dir() else "no such file"
        raise DatasetError(what, where=given, fix="give the path of a .csv or .mat file")
    suffix = path.suffix.lower()
    try:
        if suffix == ".mat":
            dataset = read_mat(path)
        elif suffix in TEXT_SUFFIXES:
            dataset = read_text(path, digitised_key=digitised_key)
        else:
            raise DatasetError(
                f"unsupported file type '{suffix or '(no extension)'}'",
                where=str(path),
                fix="save the data as CSV (.csv, .txt, .tsv, .dat) or MATLAB .mat",
            )
    except OSError as exc:
        raise DatasetError(f"cannot read ({exc.strerror or exc})", where=str(path)) from None
    hint = radians_hint(dataset.frequency_hz)
    if hint is not None:
        warnings.warn(DatasetWarning(f"{path}, column 'frequency_hz': {hint}"), stacklevel=2)
    return dataset


def write(dataset: Dataset, path: str | Path) -> Path:
    """Write a seatfit CSV and its ``NAME.meta.toml`` sidecar (or ``.mat`` by extension).

    The round trip through :func:`read` gives identical arrays, metadata and history.
    A path that cannot be written (:func:`seatfit._io.output_file`) fails before either
    file is.
    """
    suffix = output_file(path).suffix.lower()
    if suffix == ".mat":
        return write_mat(dataset, path)
    if suffix != ".csv":
        raise DatasetError(
            f"cannot write '{suffix or '(no extension)'}' files",
            where=str(path),
            fix="name the output .csv (seatfit CSV) or .mat",
        )
    return write_csv(dataset, path)
