"""The datasets of a cohort: from files, folders, globs, bundled names and cohorts.

Each input becomes one :class:`CohortInput` with a label (its folder name under the
cohort's output): ``<subject>_<condition>`` from the metadata's ``[extra]`` fields
``subject`` and ``condition`` when it has either, else the dataset's ``name``, else the
file name; made file-safe and unique in input order (``name_2``, ...). A file that
fails to read or validate becomes an input with its error instead of a dataset, so
that one bad file does not stop the others; the same data named twice (the same
numbers) is an error of the whole command.
"""

from __future__ import annotations

import glob
import re
from dataclasses import dataclass
from pathlib import Path

from seatfit import datasets
from seatfit._errors import DatasetError, SeatfitError

#: Data file suffixes a folder is searched for.
SUFFIXES = (*datasets.TEXT_SUFFIXES, ".mat")


@dataclass(frozen=True, eq=False)
class CohortInput:
    """One dataset of a cohort, or the error that kept it out (``dataset`` None)."""

    label: str
    source: str
    dataset: datasets.Dataset | None
    error: SeatfitError | None = None


def _files_of(item) -> list:
    """What ``item`` names: Datasets, paths (files) or bundled names, in order."""
    if isinstance(item, datasets.Dataset):
        return [item]
    text = str(item)
    if text in datasets.cohorts() and not Path(text).exists():
        return list(datasets.cohort_files(text))
    if text in datasets.available() and not Path(text).exists():
        return [text]
    path = Path(text)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in SUFFIXES)
        if not files:
            raise DatasetError(
                "no data files in this folder",
                where=text,
                fix=f"put files ending in {', '.join(SUFFIXES)} there, or name the files",
            )
        return [str(p) for p in files]
    if any(ch in text for ch in "*?[") and not path.exists():
        hits = sorted(glob.glob(text))
        files = [h for h in hits if Path(h).is_file() and Path(h).suffix.lower() in SUFFIXES]
        if not files:
            raise DatasetError("the pattern matches no data file", where=text)
        return files
    return [text]


def _read(item) -> datasets.Dataset:
    if isinstance(item, datasets.Dataset):
        return item
    text = str(item)
    if text in datasets.available() and not Path(text).exists():
        return datasets.load(text)
    return datasets.read(Path(text))


def _base_label(dataset: datasets.Dataset | None, source: str) -> str:
    extra = dataset.metadata.extra if dataset is not None else {}
    parts = [str(extra[k]) for k in ("subject", "condition") if extra.get(k) not in (None, "")]
    if parts:
        text = "_".join(parts)
    elif dataset is not None and dataset.name:
        text = dataset.name
    else:
        text = Path(source).stem
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._") or "dataset"


def resolve_cohort(items) -> list[CohortInput]:
    """One :class:`CohortInput` per data file named by ``items`` (see the module).

    ``items``: Datasets, paths of files or folders, glob patterns, bundled dataset
    names or bundled cohort names (``demo_subjects``). A folder without data files or a
    pattern matching none is an error here (a mistake in the command, not in a file).
    """
    found = []
    for item in items:
        for entry in _files_of(item):
            if isinstance(entry, datasets.Dataset):
                source = entry.path or entry.name
            else:
                source = str(entry)
            try:
                found.append((source, _read(entry), None))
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
        out.append(CohortInput(label=label, source=source, dataset=dataset, error=error))
    if not out:
        raise DatasetError("no dataset given", fix="name data files, folders or demo_subjects")
    _check_distinct(out)
    return out


def _check_distinct(inputs: list[CohortInput]) -> None:
    """No dataset twice: two inputs with the same numbers (``sha256(metadata=False)``)
    are one measurement named twice (a folder and a file in it, or a copy), and counting
    it twice would bias the population statistics (an SD of 0 between the two) or give
    it double weight in a joint fit. A mistake in the command: one error for all."""
    seen: dict[str, CohortInput] = {}
    for item in inputs:
        if item.dataset is None:
            continue
        digest = item.dataset.sha256(metadata=False)
        if digest in seen:
            raise DatasetError(
                f"holds the same data as '{seen[digest].source}': one dataset named twice",
                where=item.source,
                fix="name each dataset once",
            )
        seen[digest] = item
