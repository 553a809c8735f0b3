"""Combining curves (e.g. one per subject) into a group mean with a standard deviation."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from seatfit._errors import DatasetError
from seatfit.datasets._dataset import Dataset, Response
from seatfit.datasets._metadata import Metadata


def combine(datasets: Iterable[Dataset], name: str | None = None) -> Dataset:
    """The point-wise mean of several datasets with the same frequencies and responses.

    Each dataset counts as one subject. For every response: the arithmetic mean of the
    modulus, its sample standard deviation (``ddof=1``) as ``std``, and the mean of the
    unwrapped phase where every dataset has a phase. The inputs' own ``std`` and ranges
    are not used: the result describes the spread between the datasets. Frequencies
    must be identical (resample first, see :meth:`Dataset.resample`).
    """
    datasets = tuple(datasets)
    if len(datasets) < 2:
        raise DatasetError(
            f"combining needs at least two datasets, got {len(datasets)}",
            fix="pass one dataset per subject",
        )
    first = datasets[0]
    for other in datasets[1:]:
        if not np.array_equal(other.frequency_hz, first.frequency_hz):
            raise DatasetError(
                f"dataset '{other.name}' has other frequencies than '{first.name}'",
                fix="resample every dataset to the same frequencies first (Dataset.resample)",
            )
        if set(other.keys()) != set(first.keys()):
            raise DatasetError(
                f"dataset '{other.name}' has responses {other.keys()}, "
                f"'{first.name}' has {first.keys()}",
                fix="combine datasets with the same responses",
            )
    responses = []
    for key in first.keys():
        curves = [d.response(key) for d in datasets]
        modulus = np.stack([r.modulus for r in curves])
        phase = None
        if all(r.phase_deg is not None for r in curves):
            phases = np.stack([np.unwrap(r.phase_deg, period=360.0) for r in curves])
            phase = phases.mean(axis=0)
        responses.append(
            Response(
                curves[0].kind,
                curves[0].segment,
                modulus.mean(axis=0),
                phase_deg=phase,
                std=modulus.std(axis=0, ddof=1),
            )
        )
    names = [d.name for d in datasets]
    metas = [d.metadata for d in datasets]

    def common(key: str) -> str:
        values = {getattr(m, key) for m in metas}
        return values.pop() if len(values) == 1 else ""

    metadata = Metadata(
        name=name or f"mean of {len(datasets)} datasets",
        source=f"mean of {len(datasets)} datasets: {', '.join(names)}",
        subjects=len(datasets),
        posture=common("posture"),
        excitation=common("excitation"),
        synthetic=all(m.synthetic for m in metas),
    )
    note = (
        f"combined {len(datasets)} datasets ({', '.join(names)}): mean and sample standard "
        "deviation (ddof=1) of the modulus per point, mean of the unwrapped phase"
    )
    return Dataset(first.frequency_hz, tuple(responses), metadata, (note,))
