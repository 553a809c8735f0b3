"""Bundled cohorts: several datasets (one per subject or condition) under one name.

A bundled cohort is a folder ``library/<name>/`` of seatfit CSV files (with their
sidecars), written by :func:`~seatfit.datasets.build_library` and compared byte for
byte by the tests like every bundled file. ``demo_subjects`` holds the 12 simulated
subjects whose mean is the ``demo`` curve.
"""

from __future__ import annotations

from difflib import get_close_matches

from seatfit._errors import DatasetError
from seatfit.datasets._dataset import Dataset
from seatfit.datasets._files import read
from seatfit.datasets._library import LIBRARY


def cohorts() -> tuple[str, ...]:
    """Names of the bundled cohorts (folders of ``library/`` holding data files)."""
    return tuple(sorted(p.name for p in LIBRARY.iterdir() if p.is_dir() and any(p.glob("*.csv"))))


def cohort_files(name: str) -> tuple:
    """The data files of bundled cohort ``name``, sorted by name."""
    if name not in cohorts():
        close = get_close_matches(str(name), cohorts(), n=1)
        hint = f"did you mean '{close[0]}'? " if close else ""
        raise DatasetError(
            f"no bundled cohort '{name}'", fix=f"{hint}use one of: {', '.join(cohorts())}"
        )
    return tuple(sorted((LIBRARY / name).glob("*.csv")))


def load_cohort(name: str) -> tuple[Dataset, ...]:
    """The datasets of bundled cohort ``name`` (see :func:`cohorts`), in file-name order."""
    return tuple(read(path) for path in cohort_files(name))
