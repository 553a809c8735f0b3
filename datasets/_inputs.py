"""What a command line's data argument names: a bundled name, a file, a folder, a glob.

The one rule, for every command and the Python API alike: a *text* that is exactly the
name of a bundled dataset (``seatfit datasets`` lists them) or of a bundled cohort
names that, even where a file or folder of the same name exists in the working
directory. Such a folder is what ``seatfit rank demo --out demo`` leaves behind, and
reading it as data the next time would fail on the ranking's own files. To name the
local file or folder, write a path that is not a bare name (``./demo``), or pass a
:class:`pathlib.Path`, which is always a path.

Commands that take several datasets (``rank``, ``cohort``, a joint ``fit``) read them
with :func:`resolve_many`: one :class:`DataInput` per data file, with a label (its
folder name under the command's output): ``<subject>_<condition>`` from the metadata's
``[extra]`` fields ``subject`` and ``condition`` when it has either, else the
dataset's ``name``, else the file name; made file-safe and unique in input order
(``name_2``, ...). A file that fails to read or validate becomes an input with its
error instead of a dataset, so that a cohort goes on without it; the same data named
twice (the same numbers) is an error of the whole command.
"""

from __future__ import annotations

import glob
import re
import warnings
from dataclasses import dataclass
from difflib import get_close_matches
from pathlib import Path

from seatfit._errors import DatasetError, SeatfitError
from seatfit.datasets._check import DatasetWarning
from seatfit.datasets._cohorts import cohort_files, cohorts
from seatfit.datasets._dataset import Dataset
from seatfit.datasets._files import TEXT_SUFFIXES, read
from seatfit.datasets._library import available, load

#: Data file suffixes a folder or a glob pattern is searched for.
DATA_SUFFIXES = (*TEXT_SUFFIXES, ".mat")


def resolve(item, **read_options) -> Dataset:
    """The dataset ``item`` names: a :class:`Dataset` as it is, a bundled dataset's name
    (the module's rule; with a :class:`DatasetWarning` where a file or folder of that
    name exists here too), else the path of a data file, read by
    :func:`~seatfit.datasets.read` with ``read_options``. A bare name that is neither
    (no folder, no suffix) is an error that names the closest bundled dataset, or says
    that a bundled cohort's name holds several datasets."""
    if isinstance(item, Dataset):
        return item
    if isinstance(item, str) and item in available():
        _warn_if_shadowed(item, "dataset")
        return load(item)
    if isinstance(item, str) and _bare(item) and not Path(item).exists():
        if item in cohorts():
            raise DatasetError(
                "is a bundled cohort (several datasets), not one dataset",
                where=item,
                fix=f"give it to seatfit cohort or seatfit rank, or name one of its files "
                f"({cohort_files(item)[0]})",
            )
        close = get_close_matches(item, (*available(), *cohorts()), n=1)
        raise DatasetError(
            "no bundled dataset or file of this name",
            where=item,
            fix=(f"did you mean '{close[0]}'? " if close else "")
            + "seatfit datasets lists the bundled ones; give a file's path with its suffix",
        )
    return read(item, **read_options)


def expand(item) -> list:
    """The datasets ``item`` names, each for :func:`resolve`: ``[item]`` for a Dataset, a
    bundled dataset's name or a file; a bundled cohort's files; a folder's data files
    (sorted); the data files a glob pattern matches (sorted), for a text with ``*?[``
    that is no existing path. A folder without data files, or a pattern matching none,
    is a :class:`~seatfit.DatasetError`: a mistake in the command, not in a file."""
    if isinstance(item, Dataset):
        return [item]
    if isinstance(item, str) and item in cohorts():
        _warn_if_shadowed(item, "cohort")
        return list(cohort_files(item))
    if isinstance(item, str) and item in available():
        return [item]
    text = str(item)
    path = Path(text)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if _is_data_file(p))
        if not files:
            raise DatasetError(
                "no data files in this folder",
                where=text,
                fix=f"put files ending in {', '.join(DATA_SUFFIXES)} there, or name the files",
            )
        return files
    if isinstance(item, str) and any(ch in text for ch in "*?[") and not path.exists():
        files = [Path(hit) for hit in sorted(glob.glob(text)) if _is_data_file(Path(hit))]
        if not files:
            raise DatasetError("the pattern matches no data file", where=text)
        return files
    return [item]


def _is_data_file(path: Path) -> bool:
    return path.is_file() and path.suffix.lower() in DATA_SUFFIXES


def _bare(text: str) -> bool:
    """A name without a folder or a suffix: what a bundled name looks like."""
    path = Path(text)
    return path.name == text and not path.suffix


def _warn_if_shadowed(name: str, kind: str) -> None:
    if Path(name).exists():
        warnings.warn(
            DatasetWarning(
                f"'{name}' is the bundled {kind}; the file or folder '{name}' here is not "
                f"read (write ./{name} for it)"
            ),
            stacklevel=3,
        )


@dataclass(frozen=True, eq=False)
class DataInput:
    """One dataset a command was given, or the error that kept it out (``dataset``
    None); ``label`` is its folder name under the command's output, ``source`` the
    file or name it came from."""

    label: str
    source: str
    dataset: Dataset | None
    error: SeatfitError | None = None


def resolve_many(items, *, strict: bool = False) -> list[DataInput]:
    """One :class:`DataInput` per dataset ``items`` name (see the module): each item
    through :func:`expand`, then :func:`resolve`.

    ``items``: Datasets, paths of files or folders, glob patterns, bundled dataset
    names or bundled cohort names (``demo_subjects``). An empty list, a folder without
    data files, a pattern matching none or one dataset named twice is a
    :class:`~seatfit.DatasetError` here (a mistake in the command, not in a file).
    ``strict``: a file that fails to read raises its error (the first in input order),
    for commands that need every dataset; otherwise it is the input's ``error``.
    """
    found = []
    for item in items:
        for entry in expand(item):
            source = (entry.path or entry.name) if isinstance(entry, Dataset) else str(entry)
            try:
                found.append((source, resolve(entry), None))
            except SeatfitError as exc:
                found.append((source, None, exc))
    labels: list[str] = []
    out = []
    for source, dataset, error in found:
        base = _base_label(dataset, source)
        label, n = base, 1
        while label in labels:
            n += 1
            label = f"{base}_{n}"
        labels.append(label)
        out.append(DataInput(label=label, source=source, dataset=dataset, error=error))
    if not out:
        raise DatasetError("no dataset given", fix="name data files, folders or demo_subjects")
    for item in out if strict else ():
        if item.error is not None:
            raise item.error
    _check_distinct(out)
    return out


def _base_label(dataset: Dataset | None, source: str) -> str:
    extra = dataset.metadata.extra if dataset is not None else {}
    parts = [str(extra[k]) for k in ("subject", "condition") if extra.get(k) not in (None, "")]
    if parts:
        text = "_".join(parts)
    elif dataset is not None and dataset.name:
        text = dataset.name
    else:
        text = Path(source).stem
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._") or "dataset"


def _check_distinct(inputs: list[DataInput]) -> None:
    """No dataset twice: two inputs with the same numbers (``sha256(metadata=False)``)
    are one measurement named twice (a folder and a file in it, or a copy). Counting it
    twice would bias a cohort's population statistics (an SD of 0 between the two), give
    it double weight in a joint fit, or rank it twice. One error for the command."""
    seen: dict[str, DataInput] = {}
    for item in inputs:
        if item.dataset is None:
            continue
        digest = item.dataset.sha256(metadata=False)
        if digest in seen:
            first = seen[digest].source
            raise DatasetError(
                "is named twice"
                if Path(first).resolve() == Path(item.source).resolve()
                else f"holds the same data as '{first}': one dataset named twice",
                where=item.source,
                fix="name each dataset once",
            )
        seen[digest] = item
