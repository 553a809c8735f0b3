"""The :class:`Dataset` and :class:`Response` objects and the operations on them."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace

import numpy as np

from seatfit._errors import DatasetError
from seatfit.datasets._check import Locator, check_points
from seatfit.datasets._columns import FIELDS, FREQUENCY, UNITS, column_name, response_key
from seatfit.datasets._metadata import Metadata
from seatfit.models import KINDS

_OPTIONAL = ("phase_deg", "std", "lower", "upper")


def _frozen(values, name: str) -> np.ndarray:
    try:
        array = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise DatasetError(f"'{name}' must be numbers") from None
    if array.ndim != 1:
        raise DatasetError(f"'{name}' must be one-dimensional, got shape {array.shape}")
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class Response:
    """One measured curve at the dataset's frequencies.

    ``kind`` is ``transmissibility`` (dimensionless, of ``segment``, default
    ``head``), ``apparent_mass`` (kg) or ``impedance`` (N s/m). ``modulus``,
    ``phase_deg`` (degrees), ``std`` (standard deviation of the modulus) and the
    range ``lower``/``upper`` (of the modulus) are float64 arrays of shape (F,),
    read-only; the optional ones may be ``None`` (``lower`` and ``upper`` together).
    """

    kind: str
    segment: str | None
    modulus: np.ndarray
    phase_deg: np.ndarray | None = None
    std: np.ndarray | None = None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise DatasetError(f"unknown response kind '{self.kind}'", fix=f"use {KINDS}")
        if self.kind == "transmissibility":
            object.__setattr__(self, "segment", self.segment or "head")
        elif self.segment is not None:
            raise DatasetError(f"a {self.kind} response has no segment, got '{self.segment}'")
        object.__setattr__(self, "modulus", _frozen(self.modulus, self.key))
        for name in _OPTIONAL:
            values = getattr(self, name)
            if values is not None:
                values = _frozen(values, column_name(self.key, name))
                if values.shape != self.modulus.shape:
                    raise DatasetError(
                        f"'{column_name(self.key, name)}' has {values.size} values, "
                        f"the modulus {self.modulus.size}"
                    )
                object.__setattr__(self, name, values)
        if (self.lower is None) != (self.upper is None):
            present, absent = ("lower", "upper") if self.upper is None else ("upper", "lower")
            raise DatasetError(
                f"'{column_name(self.key, present)}' needs '{column_name(self.key, absent)}'",
                fix="give both ends of the range, or neither",
            )

    @property
    def key(self) -> str:
        """``stht`` (head), ``tr_<segment>``, ``apparent_mass`` or ``impedance``."""
        return response_key(self.kind, self.segment)

    @property
    def unit(self) -> str:
        """Unit of the modulus, std and range: ``dimensionless``, ``kg`` or ``N s/m``."""
        return UNITS[self.kind]

    def fields(self) -> tuple[str, ...]:
        """The fields present, from ``modulus, phase_deg, std, lower, upper``."""
        return tuple(name for name in FIELDS if getattr(self, name) is not None)

    def _map(self, fn) -> Response:
        return replace(self, **{name: fn(name, getattr(self, name)) for name in self.fields()})


@dataclass(frozen=True, eq=False)
class Dataset:
    """Frequency responses measured (or simulated) at common frequencies.

    ``frequency_hz`` (F,) is strictly increasing and positive, in Hz; every response
    has F points. ``history`` lists what was done to the data since it was first read
    (sorting, averaging, banding, resampling...). ``path`` is the file it was read
    from, if any. Construction validates every value (:class:`DatasetError`).
    """

    frequency_hz: np.ndarray
    responses: tuple[Response, ...]
    metadata: Metadata = field(default_factory=Metadata)
    history: tuple[str, ...] = ()
    path: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "frequency_hz", _frozen(self.frequency_hz, FREQUENCY))
        object.__setattr__(self, "responses", tuple(self.responses))
        object.__setattr__(self, "history", tuple(str(h) for h in self.history))
        if not isinstance(self.metadata, Metadata):
            raise DatasetError("metadata must be a seatfit.datasets.Metadata")
        if not self.responses:
            raise DatasetError("a dataset needs at least one response")
        keys = [r.key for r in self.responses]
        for r in self.responses:
            if not isinstance(r, Response):
                raise DatasetError(f"responses must be Response objects, got {type(r).__name__}")
            if keys.count(r.key) > 1:
                raise DatasetError(f"response '{r.key}' appears twice")
            if r.modulus.shape != self.frequency_hz.shape:
                raise DatasetError(
                    f"response '{r.key}' has {r.modulus.size} points, "
                    f"the frequencies {self.frequency_hz.size}"
                )
        check_points(self.frequency_hz, self.responses, Locator(f"dataset '{self.name}'"))

    @property
    def name(self) -> str:
        return self.metadata.name

    def keys(self) -> tuple[str, ...]:
        """The response keys, in order, e.g. ``("stht", "apparent_mass")``."""
        return tuple(r.key for r in self.responses)

    def response(self, key: str) -> Response:
        """The response with ``key`` (``tr_head`` is accepted for ``stht``)."""
        for r in self.responses:
            if r.key == key or (key == "tr_head" and r.key == "stht"):
                return r
        raise DatasetError(
            f"dataset '{self.name}' has no response '{key}'",
            fix=f"it has: {', '.join(self.keys())}",
        )

    def columns(self) -> dict[str, np.ndarray]:
        """Every array under its column name, in file order (frequency first)."""
        out = {FREQUENCY: self.frequency_hz}
        for r in self.responses:
            for name in r.fields():
                out[column_name(r.key, name)] = getattr(r, name)
        return out

    def to_dataframe(self):
        """A pandas DataFrame with one column per :meth:`columns` entry."""
        import pandas as pd

        return pd.DataFrame({name: np.array(values) for name, values in self.columns().items()})

    def sha256(self, *, metadata: bool = True) -> str:
        """Hex digest of the numbers (little-endian float64, columns sorted by name) and,
        unless ``metadata`` is false, the canonical metadata JSON. History and path are
        not part of it. Without the metadata it names the measurement alone: a copy of a
        file under another name (and so another ``name``) has the same digest."""
        digest = hashlib.sha256()
        columns = self.columns()
        for name in sorted(columns):
            digest.update(name.encode() + b"\0")
            digest.update(np.ascontiguousarray(columns[name], dtype="<f8").tobytes())
        if metadata:
            digest.update(self.metadata.to_json().encode())
        return digest.hexdigest()

    def _derived(self, frequency_hz, responses, note: str) -> Dataset:
        return Dataset(
            frequency_hz=frequency_hz,
            responses=tuple(responses),
            metadata=self.metadata,
            history=(*self.history, note),
            path=self.path,
        )

    def band(self, fmin_hz: float, fmax_hz: float) -> Dataset:
        """The points with ``fmin_hz <= f <= fmax_hz`` (Hz), noted in the history."""
        if not fmin_hz < fmax_hz:
            raise DatasetError(f"band {fmin_hz}-{fmax_hz} Hz is empty", fix="give fmin below fmax")
        keep = (self.frequency_hz >= fmin_hz) & (self.frequency_hz <= fmax_hz)
        responses = [r._map(lambda _, v: v[keep]) for r in self.responses]
        note = f"band {fmin_hz:g}-{fmax_hz:g} Hz: kept {int(keep.sum())} of {keep.size} points"
        try:
            return self._derived(self.frequency_hz[keep], responses, note)
        except DatasetError as exc:
            raise DatasetError(
                f"band {fmin_hz:g}-{fmax_hz:g} Hz of dataset '{self.name}': {exc.what}",
                fix="widen the band",
            ) from None

    def resample(self, frequency_hz) -> Dataset:
        """The dataset at other frequencies (Hz) inside its band, no extrapolation.

        Interpolation is linear in log frequency for: the log modulus; the std and the
        range as ratios to the modulus (so zeros stay finite); the unwrapped phase.
        """
        target = _frozen(frequency_hz, FREQUENCY)
        f = self.frequency_hz
        if target.size and (target.min() < f[0] or target.max() > f[-1]):
            raise DatasetError(
                f"resampling to {target.min():g}-{target.max():g} Hz leaves the data band "
                f"{f[0]:g}-{f[-1]:g} Hz",
                fix="resample inside the band (seatfit does not extrapolate)",
            )
        x, xt = np.log(f), np.log(target)

        def interpolate(r: Response) -> Response:
            modulus = np.exp(np.interp(xt, x, np.log(r.modulus)))
            values = {"modulus": modulus}
            if r.phase_deg is not None:
                values["phase_deg"] = np.interp(xt, x, np.unwrap(r.phase_deg, period=360.0))
            for name in ("std", "lower", "upper"):
                if getattr(r, name) is not None:
                    values[name] = modulus * np.interp(xt, x, getattr(r, name) / r.modulus)
            return replace(r, **values)

        note = (
            f"resampled to {target.size} points, {target.min():g}-{target.max():g} Hz "
            "(linear in log frequency; log modulus, std and range relative to the modulus)"
        )
        return self._derived(target, [interpolate(r) for r in self.responses], note)

    def summary(self) -> str:
        """Several lines: name, points, band, responses, metadata and history."""
        f = self.frequency_hz
        m = self.metadata
        lines = [f"name:       {self.name or '(unnamed)'}"]
        if self.path:
            lines.append(f"file:       {self.path}")
        lines.append(f"points:     {f.size}, {f[0]:g}-{f[-1]:g} Hz")
        for i, r in enumerate(self.responses):
            label = "responses: " if i == 0 else "           "
            peak = int(np.argmax(r.modulus))
            what = r.kind if r.kind != "transmissibility" else f"transmissibility ({r.segment})"
            lines.append(
                f"{label} {r.key}: {what}, {r.unit}, modulus {r.modulus.min():.4g}-"
                f"{r.modulus.max():.4g} (peak at {f[peak]:g} Hz); "
                f"columns: {', '.join(column_name(r.key, n) for n in r.fields())}"
            )
        for key in ("source", "subjects", "posture", "excitation", "notes"):
            value = getattr(m, key)
            if value not in (None, ""):
                lines.append(f"{key + ':':11} {' '.join(str(value).split())}")
        if m.synthetic:
            truth = m.truth or {}
            told = ", ".join(f"{k} {truth[k]}" for k in ("model", "noise", "seed") if k in truth)
            lines.append(f"synthetic:  yes{f' (truth: {told})' if told else ''}")
        else:
            lines.append("synthetic:  no")
        for key, value in m.extra.items():
            text = str(value)
            # Long tables (an estimate's coherence arrays) are shortened: see the file.
            lines.append(f"{key + ':':11} {text if len(text) <= 300 else text[:297] + '...'}")
        for i, note in enumerate(self.history):
            lines.append(f"{'history:' if i == 0 else '':11} {note}")
        lines.append(f"sha256:     {self.sha256()}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        f = self.frequency_hz
        return (
            f"Dataset({self.name!r}, points={f.size}, band={f[0]:g}-{f[-1]:g} Hz, "
            f"responses={self.keys()})"
        )
