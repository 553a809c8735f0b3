"""Validation of a dataset's numbers, with errors that point at the file row and column.

The same checks run on a dataset built in Python (locations are point numbers) and
on a file being read (locations are the file's line numbers, counting every line,
the header and comment lines included, from 1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from seatfit._errors import DatasetError, SeatfitWarning
from seatfit.datasets._columns import FREQUENCY, column_name

#: Fewest frequency points a dataset may have. A resonance needs points below, at
#: and above the peak, and the smallest model (2 DOF) has 6 parameters; the fitting
#: layer checks the count against the free parameters of the fit it is asked for.
MIN_POINTS = 5

#: Highest plausible frequency in Hz of whole-body vibration data: the ISO 2631-1 range
#: ends at 80 Hz and most curves at 20 Hz, while the same 0-20 Hz curve in rad/s ends at
#: 2 pi x 20 = 125.7. A "Hz" column reaching beyond this limit gets a warning.
RADIANS_LIMIT_HZ = 100.0


class DatasetWarning(SeatfitWarning):
    """Data that is valid but probably not what was meant (e.g. rad/s labelled Hz)."""


@dataclass(frozen=True)
class Locator:
    """Turns (point index, canonical column name) into a place a person can find.

    ``rows`` holds the file line number of each point; without them points are
    counted from 1 as ``point_word`` (``point 3``, ``element 3``). ``labels`` maps
    canonical column names to how the source names them.
    """

    source: str
    rows: Sequence[int] | None = None
    labels: Mapping[str, str] = field(default_factory=dict)
    point_word: str = "point"

    def row(self, index: int) -> str:
        if self.rows is None:
            return f"{self.point_word} {index + 1}"
        return f"row {self.rows[index]}"

    def column(self, name: str) -> str:
        return self.labels.get(name, f"column '{name}'")

    def where(self, index: int | None = None, column: str | None = None) -> str:
        parts = [self.source]
        if index is not None:
            parts.append(self.row(index))
        if column is not None:
            parts.append(self.column(column))
        return ", ".join(parts)


def check_points(frequency_hz: np.ndarray, responses, locate: Locator, *, increasing=True):
    """Raise :class:`DatasetError` for the first invalid value, in row order.

    ``increasing=False`` skips the strictly-increasing test (digitised exports are
    sorted after this check, so that its row numbers are those of the file).
    """
    problems = []  # (point index, column order, column, message, fix)

    def first(mask, order, column, message, fix):
        bad = np.flatnonzero(mask)
        if bad.size:
            problems.append((int(bad[0]), order, column, message, fix))

    columns = [(FREQUENCY, frequency_hz)]
    for r in responses:
        for name in ("modulus", "phase_deg", "std", "lower", "upper"):
            values = getattr(r, name)
            if values is not None:
                columns.append((column_name(r.key, name), values))
    for order, (column, values) in enumerate(columns):
        first(
            ~np.isfinite(values),
            order,
            column,
            lambda v: f"value {v} is not a finite number",
            "fill in a measured value or delete the row",
        )
    f = np.where(np.isfinite(frequency_hz), frequency_hz, 1.0)
    first(
        f <= 0,
        0,
        FREQUENCY,
        lambda v: f"frequency {v} Hz is not positive",
        "frequencies must be above 0 Hz; drop the static (0 Hz) point",
    )
    order = {name: i for i, (name, _) in enumerate(columns)}
    for r in responses:
        _check_response(r, order, first)
    if problems:
        index, _, column, message, fix = min(problems, key=lambda p: (p[0], p[1]))
        values = dict(columns)[column]
        raise DatasetError(message(values[index]), where=locate.where(index, column), fix=fix)
    if increasing:
        _check_increasing(frequency_hz, locate)
    if frequency_hz.size < MIN_POINTS:
        raise DatasetError(
            f"only {frequency_hz.size} frequency point(s); a fit needs at least {MIN_POINTS}",
            where=locate.source,
            fix="provide the whole curve (typically 0.5-20 Hz)",
        )


def _check_response(r, order, first) -> None:
    def finite(values):
        return np.where(np.isfinite(values), values, 1.0)

    name = column_name(r.key, "modulus")
    modulus = finite(r.modulus)
    first(
        modulus < 0,
        order[name],
        name,
        lambda v: f"modulus {v} is negative",
        "a modulus is |H| >= 0; put the sign into the phase column",
    )
    first(
        modulus == 0,
        order[name],
        name,
        lambda v: "modulus is 0",
        "a measured modulus is never exactly 0 and resampling interpolates its logarithm; "
        "drop the point",
    )
    if r.std is not None:
        name = column_name(r.key, "std")
        first(
            finite(r.std) < 0,
            order[name],
            name,
            lambda v: f"standard deviation {v} is negative",
            "a standard deviation is >= 0",
        )
    if r.lower is not None:
        name = column_name(r.key, "lower")
        upper = column_name(r.key, "upper")
        first(
            finite(r.lower) > np.where(np.isfinite(r.upper), r.upper, np.inf),
            order[name],
            name,
            lambda v: f"lower bound {v} is above the upper bound in column '{upper}'",
            "swap the range columns or correct the value",
        )


def _check_increasing(frequency_hz: np.ndarray, locate: Locator) -> None:
    step = np.diff(frequency_hz)
    bad = np.flatnonzero(step <= 0)
    if not bad.size:
        return
    i = int(bad[0]) + 1
    f, previous = frequency_hz[i], frequency_hz[i - 1]
    if f == previous:
        message = f"frequency {f} Hz repeats the one at {locate.row(i - 1)}"
        fix = "remove or average the duplicate rows"
    else:
        message = f"frequency {f} Hz is below the {previous} Hz at {locate.row(i - 1)}"
        fix = "sort the rows by increasing frequency"
    raise DatasetError(message, where=locate.where(i, FREQUENCY), fix=fix)


def radians_hint(frequency_hz: np.ndarray) -> str | None:
    """A warning text if the frequencies look like rad/s, else ``None``.

    Heuristic: the highest frequency exceeds :data:`RADIANS_LIMIT_HZ` (100 Hz), which
    a 16-20 Hz (or wider) curve given in rad/s does.
    """
    top = float(np.max(frequency_hz))
    if top <= RADIANS_LIMIT_HZ:
        return None
    low, high = float(np.min(frequency_hz)) / (2 * math.pi), top / (2 * math.pi)
    return (
        f"frequencies reach {top:g} Hz, beyond the {RADIANS_LIMIT_HZ:g} Hz that whole-body "
        f"vibration data rarely exceed; if they are in rad/s, divide by 2 pi "
        f"(that would be {low:.3g}-{high:.3g} Hz)"
    )
