"""Time-history recordings (seat and body accelerations, seat force) and their reader.

A recording file is a CSV (or a ``.mat`` file with the same variable names) with one
row per sample and these columns:

==============================  ===================================================
``time_s``                      time in s, uniform and increasing; or leave it out
                                and give a ``sample_rate_hz`` metadata entry
``seat_acceleration_m_s2``      seat acceleration in m/s², the input (required)
``head_acceleration_m_s2``      head acceleration (bite bar or headband), m/s²
``<part>_acceleration_m_s2``    acceleration of another body part (a region or group
                                of ``models/regions.toml``, or a bundled model's
                                segment), m/s²
``seat_force_n``                force under the seat plate in N
==============================  ===================================================

Metadata (``subjects``, ``posture``, ``excitation``, ``notes``; the subject's name and
mass under ``[extra]``, e.g. ``subject = "S01"``, ``mass_kg = 72.5``) sit in the same
sidecar ``NAME.meta.toml`` or ``#`` comment lines as in a dataset file, plus
``sample_rate_hz`` (Hz) when there is no time column. In a ``.mat`` file the metadata
are the char variable ``metadata_json``; ``sample_rate_hz`` may also be a scalar
variable. Every problem is a :class:`~seatfit.DatasetError` naming the file and column:
unequal column lengths, non-uniform or non-increasing time, NaN/inf, a constant (dead)
channel, unknown columns. Flat tops at a channel's extremes (clipping) give a
:class:`~seatfit.datasets.DatasetWarning`. Files are only read.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from difflib import get_close_matches
from pathlib import Path

import numpy as np

from seatfit._errors import DatasetError
from seatfit.datasets._check import DatasetWarning
from seatfit.datasets._metadata import Metadata

TIME = "time_s"
SEAT = "seat_acceleration_m_s2"
FORCE = "seat_force_n"
SAMPLE_RATE = "sample_rate_hz"
ACCELERATION_SUFFIX = "_acceleration_m_s2"

#: Time steps may differ from their mean by this fraction of it (text rounding of the
#: time stamps); more is non-uniform sampling, which the spectral estimators cannot use.
UNIFORM_RTOL = 1e-3
#: A channel with at least this many samples at its maximum (or at its minimum) has a
#: flat top: clipped by the amplifier or the converter. A band-limited random signal
#: sampled well above its band reaches its extreme once; neighbours differ there by
#: about (2 pi f_max / f_s)² / 2 of the amplitude, ~20 % at 20 Hz and 200 Hz sampling.
CLIP_SAMPLES = 4
#: Fewest samples in a recording (the estimators ask for far more, see ``_estimate``).
MIN_SAMPLES = 16


def body_parts() -> tuple[str, ...]:
    """Body-part names a ``<part>_acceleration_m_s2`` column may use."""
    from seatfit.datasets._columns import bundled_segments
    from seatfit.models import body_regions

    regions = body_regions()
    return tuple(dict.fromkeys((*regions.names, *regions.groups, *bundled_segments())))


@dataclass(frozen=True, eq=False)
class Recording:
    """One recording: channels sampled together at ``sample_rate_hz`` (Hz).

    ``seat_acceleration_m_s2`` (N,) is the input; ``accelerations_m_s2`` maps body
    parts (``head``, ``pelvis``...) to their accelerations (N,) in m/s²;
    ``seat_force_n`` (N,) the force under the seat plate in N, or ``None``. Arrays are
    float64 and read-only; construction validates them (:class:`DatasetError`) and
    warns of clipped channels (:class:`DatasetWarning`).
    """

    sample_rate_hz: float
    seat_acceleration_m_s2: np.ndarray
    accelerations_m_s2: dict = field(default_factory=dict)
    seat_force_n: np.ndarray | None = None
    metadata: Metadata = field(default_factory=Metadata)
    history: tuple[str, ...] = ()
    path: str | None = None

    def __post_init__(self):
        where = self.path or f"recording '{self.metadata.name}'"
        rate = self.sample_rate_hz
        if isinstance(rate, bool) or not isinstance(rate, int | float | np.integer | np.floating):
            raise DatasetError(f"sample rate must be a number in Hz, got {rate!r}", where=where)
        if not (math.isfinite(rate) and rate > 0):
            raise DatasetError(
                f"sample rate must be a positive number of Hz, got {rate}", where=where
            )
        object.__setattr__(self, "sample_rate_hz", float(rate))
        parts = dict(self.accelerations_m_s2)
        for part in parts:
            _check_part(part, where)
        channels = {SEAT: self.seat_acceleration_m_s2}
        channels |= {part + ACCELERATION_SUFFIX: v for part, v in parts.items()}
        if self.seat_force_n is not None:
            channels[FORCE] = self.seat_force_n
        arrays = {name: _channel(values, name, where) for name, values in channels.items()}
        _same_lengths(arrays, where)
        if arrays[SEAT].size < MIN_SAMPLES:
            raise DatasetError(
                f"only {arrays[SEAT].size} samples", where=where, fix="record longer"
            )
        if not parts and self.seat_force_n is None:
            raise DatasetError(
                "no output channel: nothing to estimate against the seat acceleration",
                where=where,
                fix=f"add head{ACCELERATION_SUFFIX}, <part>{ACCELERATION_SUFFIX} or {FORCE}",
            )
        for name, values in arrays.items():
            _check_clipping(values, name, where)
        object.__setattr__(self, "seat_acceleration_m_s2", arrays[SEAT])
        object.__setattr__(
            self, "accelerations_m_s2", {p: arrays[p + ACCELERATION_SUFFIX] for p in parts}
        )
        if self.seat_force_n is not None:
            object.__setattr__(self, "seat_force_n", arrays[FORCE])
        object.__setattr__(self, "history", tuple(str(h) for h in self.history))

    @property
    def name(self) -> str:
        return self.metadata.name

    @property
    def samples(self) -> int:
        return int(self.seat_acceleration_m_s2.size)

    @property
    def duration_s(self) -> float:
        """Length of the record in s (samples / sample rate)."""
        return self.samples / self.sample_rate_hz


def _same_lengths(columns: dict, where: str) -> None:
    lengths = {name: np.asarray(v).size for name, v in columns.items()}
    if len(set(lengths.values())) > 1:
        text = ", ".join(f"'{n}' {size}" for n, size in lengths.items())
        raise DatasetError(
            f"columns have different lengths ({text} samples)",
            where=where,
            fix="give every column one value per sample",
        )


def _check_part(part: str, where: str) -> None:
    if part in body_parts():
        return
    close = get_close_matches(str(part), body_parts(), n=1)
    hint = f"did you mean '{close[0]}{ACCELERATION_SUFFIX}'? " if close else ""
    raise DatasetError(
        f"unknown body part '{part}' (column '{part}{ACCELERATION_SUFFIX}')",
        where=where,
        fix=f"{hint}body parts are {', '.join(body_parts())}",
    )


def _channel(values, name: str, where: str) -> np.ndarray:
    try:
        array = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise DatasetError(f"column '{name}' must be numbers", where=where) from None
    if array.ndim != 1:
        raise DatasetError(
            f"column '{name}' must be one-dimensional, got shape {array.shape}", where=where
        )
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise DatasetError(
            f"column '{name}' has {bad.size} non-finite values (NaN or inf), the first at "
            f"sample {bad[0] + 1}",
            where=where,
            fix="remove the dropouts or cut the record before them",
        )
    if array.size and np.ptp(array) == 0:
        raise DatasetError(
            f"column '{name}' is constant ({array[0]:g} throughout): a dead channel",
            where=where,
            fix="check the sensor and its cable, or drop the column",
        )
    array.flags.writeable = False
    return array


def _check_clipping(values: np.ndarray, name: str, where: str) -> None:
    for label, extreme in (("maximum", values.max()), ("minimum", values.min())):
        count = int(np.count_nonzero(values == extreme))
        if count >= CLIP_SAMPLES:
            warnings.warn(
                DatasetWarning(
                    f"{where}: column '{name}' has {count} samples at its {label} "
                    f"{extreme:g}: a flat top, probably clipped (the estimate is biased "
                    "where the signal was cut); check the amplifier range"
                ),
                stacklevel=4,
            )


# ---------------------------------------------------------------- reading files


def read_recording(path: str | Path) -> Recording:
    """Read a recording file (CSV or ``.mat``, see the module docstring); only reads."""
    from seatfit.datasets._sniff import BINARY, MATLAB, binary_kind

    path = Path(path)
    source = str(path)
    if not path.is_file():
        what = "is a directory, not a recording" if path.is_dir() else "no such file"
        raise DatasetError(what, where=source, fix="give the path of a .csv or .mat recording")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise DatasetError(f"cannot read ({exc.strerror or exc})", where=source) from None
    suffix = path.suffix.lower()
    kind = binary_kind(data)
    if suffix == ".mat":
        if kind not in (MATLAB, BINARY) or not data.strip():
            raise DatasetError("not a MATLAB .mat file", where=source, fix="save it with -v7")
        columns, table, history = _mat_columns(data, source)
    elif suffix in (".csv", ".txt", ".tsv", ".dat"):
        if kind is not None:
            raise DatasetError(f"not a text table: this is {kind}", where=source)
        columns, table, history = _text_columns(path, data, source)
    else:
        raise DatasetError(
            f"unsupported recording file type '{suffix or '(no extension)'}'",
            where=source,
            fix="save the recording as CSV or MATLAB .mat",
        )
    return _recording(columns, table, history, source)


def _recording(columns: dict, table: dict, history, source: str) -> Recording:
    """A :class:`Recording` from canonical columns and the metadata table."""
    rate = table.pop(SAMPLE_RATE, None)
    if rate is not None and (isinstance(rate, bool) or not isinstance(rate, int | float)):
        raise DatasetError(f"metadata '{SAMPLE_RATE}' must be a number of Hz", where=source)
    metadata = Metadata.from_dict(table, where=source)
    _same_lengths(columns, source)
    if SEAT not in columns:
        raise DatasetError(
            f"missing column '{SEAT}' (the input)",
            where=source,
            fix=f"add the seat acceleration in m/s² as '{SEAT}'",
        )
    notes = []
    if TIME in columns:
        time_rate = _time_rate(_channel_values(columns[TIME], TIME, source), source)
        if rate is not None and abs(time_rate / rate - 1) > UNIFORM_RTOL:
            raise DatasetError(
                f"'{TIME}' gives {time_rate:g} Hz, metadata '{SAMPLE_RATE}' {rate:g} Hz",
                where=source,
                fix="keep one of them",
            )
        rate = time_rate
        notes.append(f"sample rate {rate:.6g} Hz from column '{TIME}'")
    elif rate is None:
        raise DatasetError(
            f"no column '{TIME}' and no metadata '{SAMPLE_RATE}'",
            where=source,
            fix=f"add a time column in s, or a line '# {SAMPLE_RATE} = 200' above the header",
        )
    else:
        notes.append(f"sample rate {rate:.6g} Hz from metadata '{SAMPLE_RATE}'")
    parts = {
        name.removesuffix(ACCELERATION_SUFFIX): values
        for name, values in columns.items()
        if name.endswith(ACCELERATION_SUFFIX) and name != SEAT
    }
    return Recording(
        sample_rate_hz=float(rate),
        seat_acceleration_m_s2=columns[SEAT],
        accelerations_m_s2=parts,
        seat_force_n=columns.get(FORCE),
        metadata=metadata,
        history=(*history, *notes),
        path=source,
    )


def _channel_values(values, name: str, where: str) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64).ravel()
    if not np.all(np.isfinite(array)):
        raise DatasetError(f"column '{name}' has NaN or inf values", where=where)
    return array


def _time_rate(time_s: np.ndarray, where: str) -> float:
    """Sample rate in Hz of a uniform, increasing time column, or an error."""
    if time_s.size < 2:
        raise DatasetError(f"column '{TIME}' has fewer than 2 samples", where=where)
    step = np.diff(time_s)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        raise DatasetError(
            f"column '{TIME}' is not increasing: sample {bad[0] + 2} ({time_s[bad[0] + 1]:g} s) "
            f"follows {time_s[bad[0]]:g} s",
            where=where,
            fix="sort the samples by time and remove repeated time stamps",
        )
    mean = (time_s[-1] - time_s[0]) / (time_s.size - 1)
    off = np.flatnonzero(np.abs(step - mean) > UNIFORM_RTOL * mean)
    if off.size:
        i = off[0]
        raise DatasetError(
            f"column '{TIME}' is not uniformly sampled: step {step[i]:g} s after "
            f"{time_s[i]:g} s, the mean step is {mean:g} s",
            where=where,
            fix="resample the record to a uniform rate (the spectral estimators need one) "
            "or fill the gap",
        )
    return float(1.0 / mean)


def _known_column(name: str, where: str) -> str:
    if name in (TIME, SEAT, FORCE) or name.endswith(ACCELERATION_SUFFIX):
        return name
    close = get_close_matches(name, (TIME, SEAT, FORCE, "head" + ACCELERATION_SUFFIX), n=1)
    hint = f"did you mean '{close[0]}'? " if close else ""
    raise DatasetError(
        f"unknown column '{name}'",
        where=where,
        fix=f"{hint}a recording has {TIME}, {SEAT}, <part>{ACCELERATION_SUFFIX} and {FORCE}",
    )


def _text_columns(path: Path, data: bytes, source: str):
    from seatfit.datasets._text import (
        _comment_metadata,
        _decode,
        _delimiter,
        _rows,
        _skipped,
        _split,
        metadata_table,
    )

    lines = [line.removesuffix("\r") for line in _decode(data, source).split("\n")]
    start = 0
    while start < len(lines) and _skipped(lines[start]):
        start += 1
    if start == len(lines):
        raise DatasetError("the file has no table", where=source, fix="add a header row")
    comments = _comment_metadata(lines[:start], source)
    delimiter = _delimiter(lines[start])
    names = _split(lines[start], delimiter)
    where = f"{source}, row {start + 1}"
    for name in names:
        _known_column(name, f"{where}, column '{name}'")
        if names.count(name) > 1:
            raise DatasetError(f"column '{name}' appears twice", where=where)
    labels = {name: f"column '{name}'" for name in names}
    values, _ = _rows(lines, start + 1, names, labels, delimiter, source)
    table, history, _ = metadata_table(path, comments)
    columns = {name: values[:, j] for j, name in enumerate(names)}
    return columns, table, history


def _mat_columns(data: bytes, source: str):
    from seatfit.datasets._mat import METADATA, _metadata, _vector
    from seatfit.datasets._matfile import read_variables

    variables = read_variables(data, source)
    table, history = {}, []
    if METADATA in variables:
        table, history = _metadata(variables.pop(METADATA), source)
    table.setdefault("name", Path(source).stem)
    columns = {}
    for name, value in variables.items():
        at = f"{source}, variable '{name}'"
        vector = _vector(value, at)
        if name == SAMPLE_RATE:
            if vector.size != 1:
                raise DatasetError("variable must be one number (Hz)", where=at)
            table[SAMPLE_RATE] = float(vector[0])
            continue
        columns[_known_column(name, at)] = vector
    return columns, table, tuple(history)
