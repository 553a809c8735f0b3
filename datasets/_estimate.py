"""Frequency-response curves estimated from recordings, with their random error.

For each output channel y (a body part's acceleration, or the seat force less the
plate's inertia) against the seat acceleration x, from Welch-averaged spectra of n_d
segments of ``nperseg = round(sample_rate / resolution)`` samples (window ``window``,
overlap ``overlap``, each segment detrended as ``detrend`` says), all computed by
``scipy.signal.welch`` and ``scipy.signal.csd`` with the same settings:

* H1 = G_xy / G_xx (default; unbiased with noise on the output), H2 = G_yy / G_yx
  (unbiased with noise on the input), with ``G_xy = csd(x, y)`` (conj(X) Y: a lag of
  y is a negative phase).
* Coherence g² = |G_xy|² / (G_xx G_yy), what ``scipy.signal.coherence`` computes with
  the same settings (a test checks that), so that H1 / H2 = g².
* Random error of the modulus (Bendat & Piersol): eps = sqrt(1 - g²) / (|g| sqrt(2 n_d)),
  written as the curve's standard deviation ``eps |H|`` (the ``_std`` column), so a fit
  weights each point by it. n_d counts the overlapping segments as scipy averages them;
  with 50 % overlap of a Hann window the segments are slightly correlated, which makes
  the true error about 3 % larger than this (Welch 1967), a calibration test bounds it.
* Apparent mass from ``seat_force_n``: the force cell also carries the seat plate
  above it, so ``F_body = F - m_plate x`` first (``platform_mass_kg``), then the same
  estimator: the apparent mass in kg.
* Masking: with ``coherence_min > 0`` a frequency where any curve's coherence is below
  the threshold is dropped (for every curve, since a dataset's curves share their
  frequencies), noted in the history.

The settings and each curve's coherence are kept in ``metadata.extra["estimate"]``.
Several recordings are estimated alike and combined into their mean and SD
(:func:`~seatfit.datasets.combine`), or returned one dataset each.
"""

from __future__ import annotations

import hashlib
import warnings
from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np

from seatfit._errors import DatasetError
from seatfit.datasets._check import MIN_POINTS, DatasetWarning
from seatfit.datasets._columns import response_key
from seatfit.datasets._combine import combine
from seatfit.datasets._dataset import Dataset, Response
from seatfit.datasets._recording import Recording, read_recording

ESTIMATORS = ("h1", "h2")
DETRENDS = ("constant", "linear", "none")
#: Fewest averages (segments) an estimate may rest on: with 8 the random error of the
#: modulus at a coherence of 0.9 is already 8 %.
MIN_AVERAGES = 8
#: Fewest samples per segment: below this a window is a handful of points.
MIN_SEGMENT = 16


@dataclass(frozen=True)
class Settings:
    """How the spectra are estimated (see the module docstring); frequencies in Hz."""

    estimator: str = "h1"
    resolution_hz: float = 0.25
    fmin_hz: float = 0.5
    fmax_hz: float = 20.0
    window: str = "hann"
    overlap: float = 0.5
    detrend: str = "linear"
    coherence_min: float = 0.0
    platform_mass_kg: float | None = None

    def __post_init__(self):
        if self.estimator not in ESTIMATORS:
            raise DatasetError(
                f"unknown estimator '{self.estimator}'", fix="use h1 (default) or h2"
            )
        if self.detrend not in DETRENDS:
            raise DatasetError(f"unknown detrend '{self.detrend}'", fix=f"use one of {DETRENDS}")
        if not (np.isfinite(self.resolution_hz) and self.resolution_hz > 0):
            raise DatasetError(
                f"resolution_hz must be a positive number of Hz, got {self.resolution_hz}"
            )
        if not (0 < self.fmin_hz < self.fmax_hz and np.isfinite(self.fmax_hz)):
            raise DatasetError(
                f"the band {self.fmin_hz:g}-{self.fmax_hz:g} Hz is empty or not positive",
                fix="give 0 < `fmin_hz` < `fmax_hz`",
            )
        if not 0 <= self.overlap < 1:
            raise DatasetError(
                f"overlap must be a fraction in [0, 1), got {self.overlap}", fix="e.g. 0.5"
            )
        if not 0 <= self.coherence_min < 1:
            raise DatasetError(
                f"coherence_min must be in [0, 1), got {self.coherence_min}", fix="e.g. 0.8"
            )
        if self.platform_mass_kg is not None and not (
            np.isfinite(self.platform_mass_kg) and self.platform_mass_kg >= 0
        ):
            raise DatasetError(
                f"platform_mass_kg must be a mass >= 0 in kg, got {self.platform_mass_kg}"
            )
        import scipy.signal  # here, not at the top: see estimate_curves

        try:
            scipy.signal.get_window(self.window, 16)
        except (ValueError, TypeError):
            raise DatasetError(
                f"unknown window '{self.window}'",
                fix="use a scipy.signal.get_window name: hann (default), hamming, boxcar...",
            ) from None


@dataclass(frozen=True)
class Curves:
    """One recording's estimates at the FFT bins of the band: frequencies (Hz), complex
    response, coherence and modulus SD per response key, and the segment count."""

    recording: Recording
    frequency_hz: np.ndarray
    response: dict  # key -> complex (F,)
    coherence: dict  # key -> (F,)
    std: dict  # key -> (F,)
    averages: int
    nperseg: int
    noverlap: int


def _segments(recording: Recording, settings: Settings) -> tuple[int, int, int]:
    """``(nperseg, noverlap, averages)``, checking the record is long enough and the
    band below Nyquist."""
    fs = recording.sample_rate_hz
    where = recording.path or f"recording '{recording.name}'"
    if settings.fmax_hz >= fs / 2:
        raise DatasetError(
            f"sample rate {fs:g} Hz is too low for `fmax_hz` {settings.fmax_hz:g} Hz "
            f"(Nyquist frequency {fs / 2:g} Hz)",
            where=where,
            fix=f"record at more than {2 * settings.fmax_hz:g} Hz or lower `fmax_hz`",
        )
    nperseg = int(round(fs / settings.resolution_hz))
    if nperseg < MIN_SEGMENT:
        raise DatasetError(
            f"`resolution_hz` {settings.resolution_hz:g} Hz gives segments of {nperseg} samples "
            f"at {fs:g} Hz",
            where=where,
            fix=f"ask for a resolution of at most {fs / MIN_SEGMENT:g} Hz",
        )
    # At least one new sample per segment, whatever the rounding of the overlap.
    noverlap = min(int(round(settings.overlap * nperseg)), nperseg - 1)
    step = nperseg - noverlap
    averages = (recording.samples - noverlap) // step if recording.samples >= nperseg else 0
    if averages < MIN_AVERAGES:
        needed = ((MIN_AVERAGES - 1) * step + nperseg) / fs
        raise DatasetError(
            f"the record is {recording.duration_s:g} s long: too short for "
            f"{settings.resolution_hz:g} Hz resolution with at least {MIN_AVERAGES} "
            f"averages ({averages} segments of {nperseg / fs:g} s with "
            f"{settings.overlap:g} overlap fit)",
            where=where,
            fix=f"record at least {needed:g} s, or coarsen `resolution_hz`",
        )
    return nperseg, noverlap, averages


def _outputs(recording: Recording, settings: Settings) -> dict[str, np.ndarray]:
    """Output channels by response key: accelerations, then the body's seat force."""
    out = {
        response_key("transmissibility", part): y
        for part, y in recording.accelerations_m_s2.items()
    }
    if recording.seat_force_n is not None:
        mass = settings.platform_mass_kg or 0.0
        out["apparent_mass"] = recording.seat_force_n - mass * recording.seat_acceleration_m_s2
    return out


def estimate_curves(recording: Recording, settings: Settings) -> Curves:
    """The estimates of one recording at every FFT bin in the band (no masking)."""
    # Imported where it is used: scipy.signal takes over a second to import, and every
    # command that reads a dataset (``seatfit inspect``) imports this module.
    import scipy.signal

    nperseg, noverlap, averages = _segments(recording, settings)
    common = dict(
        fs=recording.sample_rate_hz,
        window=settings.window,
        nperseg=nperseg,
        noverlap=noverlap,
        detrend=False if settings.detrend == "none" else settings.detrend,
    )
    x = recording.seat_acceleration_m_s2
    f, gxx = scipy.signal.welch(x, **common)
    keep = (f >= settings.fmin_hz - 1e-9) & (f <= settings.fmax_hz + 1e-9) & (f > 0)
    if int(keep.sum()) < MIN_POINTS:
        raise DatasetError(
            f"only {int(keep.sum())} frequencies of {f[1]:g} Hz spacing in "
            f"{settings.fmin_hz:g}-{settings.fmax_hz:g} Hz",
            fix=f"widen the band or refine `resolution_hz` (at least {MIN_POINTS} points)",
        )
    response, coherence, std = {}, {}, {}
    for key, y in _outputs(recording, settings).items():
        _, gyy = scipy.signal.welch(y, **common)
        _, gxy = scipy.signal.csd(x, y, **common)
        gxx_b, gyy_b, gxy_b = gxx[keep], gyy[keep], gxy[keep]
        g2 = np.clip(np.abs(gxy_b) ** 2 / (gxx_b * gyy_b), 0.0, 1.0)
        h = gxy_b / gxx_b if settings.estimator == "h1" else gyy_b / np.conj(gxy_b)
        with np.errstate(divide="ignore"):
            eps = np.sqrt(1.0 - g2) / (np.sqrt(g2) * np.sqrt(2.0 * averages))
        response[key], coherence[key], std[key] = h, g2, eps * np.abs(h)
    return Curves(recording, f[keep], response, coherence, std, averages, nperseg, noverlap)


def _mask(all_curves: list[Curves], threshold: float) -> tuple[np.ndarray, list[str]]:
    """Bins kept (every curve of every recording at or above the threshold) and notes."""
    keep = np.ones(all_curves[0].frequency_hz.size, bool)
    notes = []
    if threshold <= 0:
        return keep, notes
    for curves in all_curves:
        for key, g2 in curves.coherence.items():
            low = g2 < threshold
            if low.any():
                notes.append(
                    f"{curves.recording.name}: {key} coherence below {threshold:g} at "
                    f"{int(low.sum())} of {low.size} frequencies"
                )
            keep &= ~low
    if keep.sum() < MIN_POINTS:
        raise DatasetError(
            f"coherence >= {threshold:g} at only {int(keep.sum())} frequencies",
            fix="lower `coherence_min`, record longer or with less noise",
        )
    dropped = int((~keep).sum())
    if dropped:
        notes.append(
            f"dropped {dropped} of {keep.size} frequencies where a coherence was below "
            f"{threshold:g} (coherence_min)"
        )
    return keep, notes


def _settings_record(settings: Settings, curves: Curves) -> dict:
    fs = curves.recording.sample_rate_hz
    record = {
        "estimator": settings.estimator,
        "window": settings.window,
        "overlap": float(settings.overlap),
        "detrend": settings.detrend,
        "segment_samples": curves.nperseg,
        "overlap_samples": curves.noverlap,
        "averages": curves.averages,
        "resolution_hz": fs / curves.nperseg,
        "sample_rate_hz": fs,
        "coherence_min": float(settings.coherence_min),
    }
    if settings.platform_mass_kg is not None:
        record["platform_mass_kg"] = float(settings.platform_mass_kg)
    return record


def _description(settings: Settings, curves: Curves) -> str:
    fs = curves.recording.sample_rate_hz
    what = "H1 = G_xy / G_xx" if settings.estimator == "h1" else "H2 = G_yy / G_yx"
    text = (
        f"estimated by {what} (scipy.signal welch/csd) against the seat acceleration: "
        f"{curves.averages} averages of {curves.nperseg} samples ({curves.nperseg / fs:g} s, "
        f"resolution {fs / curves.nperseg:.6g} Hz), {settings.window} window, "
        f"{settings.overlap:g} overlap, {settings.detrend} detrend per segment; std = "
        "Bendat & Piersol random error sqrt(1 - g^2) / (|g| sqrt(2 n_d)) |H|"
    )
    if "apparent_mass" in curves.response:
        mass = settings.platform_mass_kg
        text += (
            f"; apparent mass from seat_force_n less {mass:g} kg x seat acceleration "
            "(platform mass cancelled)"
            if mass is not None
            else "; apparent mass from seat_force_n, platform mass NOT cancelled"
        )
    return text


def _dataset(curves: Curves, keep: np.ndarray, settings: Settings, notes) -> Dataset:
    responses = []
    for key, h in curves.response.items():
        kind = "apparent_mass" if key == "apparent_mass" else "transmissibility"
        segment = None if kind == "apparent_mass" else (key[3:] if key != "stht" else "head")
        std = curves.std[key][keep]
        if not np.all(np.isfinite(std)):
            raise DatasetError(
                f"{curves.recording.name}: {key} has zero coherence at some frequency, so "
                "its random error is infinite",
                fix="set `coherence_min` above 0 to drop those frequencies",
            )
        responses.append(
            Response(
                kind,
                segment,
                np.abs(h[keep]),
                phase_deg=np.degrees(np.angle(h[keep])),
                std=std,
            )
        )
    recording = curves.recording
    record = _settings_record(settings, curves)
    record["method"] = _description(settings, curves)
    record["coherence"] = {k: [float(v) for v in g2[keep]] for k, g2 in curves.coherence.items()}
    metadata = replace(
        recording.metadata,
        extra={**recording.metadata.extra, "estimate": record},
        notes=" ".join(filter(None, [recording.metadata.notes, _description(settings, curves)])),
    )
    source = f"estimated from recording {recording.path or recording.name}"
    metadata = replace(metadata, source=metadata.source or source)
    history = (*recording.history, f"{source}: {_description(settings, curves)}", *notes)
    return Dataset(curves.frequency_hz[keep], tuple(responses), metadata, history)


def estimate(
    recordings,
    *,
    estimator: str = "h1",
    resolution_hz: float = 0.25,
    fmin_hz: float = 0.5,
    fmax_hz: float = 20.0,
    window: str = "hann",
    overlap: float = 0.5,
    detrend: str = "linear",
    coherence_min: float = 0.0,
    platform_mass_kg: float | None = None,
    each: bool = False,
    name: str | None = None,
):
    """Transmissibility and apparent-mass curves from time-history recordings.

    ``recordings``: one or several :class:`~seatfit.datasets.Recording` objects or
    recording file paths (see ``seatfit.datasets._recording``). Returns a
    :class:`Dataset`: the estimate of a single recording (with its random error as
    ``std``), or the mean and SD of several (:func:`combine`); with ``each=True`` a
    tuple of one dataset per recording. Settings as in the module docstring; a force
    channel without ``platform_mass_kg`` gives a :class:`DatasetWarning`.
    """
    if isinstance(recordings, Recording | str) or hasattr(recordings, "__fspath__"):
        recordings = [recordings]
    items = [r if isinstance(r, Recording) else read_recording(r) for r in _listed(recordings)]
    if not items:
        raise DatasetError("no recording given", fix="pass one or more recording files")
    _check_distinct(items)
    settings = Settings(
        estimator=estimator,
        resolution_hz=float(resolution_hz),
        fmin_hz=float(fmin_hz),
        fmax_hz=float(fmax_hz),
        window=str(window),
        overlap=float(overlap),
        detrend=str(detrend),
        coherence_min=float(coherence_min),
        platform_mass_kg=None if platform_mass_kg is None else float(platform_mass_kg),
    )
    all_curves = [estimate_curves(r, settings) for r in items]
    first = all_curves[0]
    for curves in all_curves[1:]:
        if not np.array_equal(curves.frequency_hz, first.frequency_hz) or set(
            curves.response
        ) != set(first.response):
            raise DatasetError(
                f"recordings '{curves.recording.name}' and '{first.recording.name}' give "
                "different frequencies or channels (sample rates or columns differ)",
                fix="estimate them separately (`each`) or record them alike",
            )
    for curves in all_curves:
        if "apparent_mass" in curves.response and settings.platform_mass_kg is None:
            warnings.warn(
                DatasetWarning(
                    f"{curves.recording.path or curves.recording.name}: seat_force_n without "
                    "`platform_mass_kg`: the plate mass above the force cell is not cancelled, "
                    "so the apparent mass includes it"
                ),
                stacklevel=2,
            )
    keep, notes = _mask(all_curves, settings.coherence_min)
    estimated = tuple(_dataset(c, keep, settings, notes) for c in all_curves)
    if each:
        return estimated
    if len(estimated) == 1:
        dataset = estimated[0]
        return replace(dataset, metadata=replace(dataset.metadata, name=name or dataset.name))
    return combine_estimates(estimated, name=name)


def _check_distinct(items: list[Recording]) -> None:
    """No recording twice: two recordings with the same sample rate and bit-identical
    seat acceleration are one recording given twice (the same path, or a copy), since
    a measured signal never repeats to the last bit. Averaged as two, the SD between
    recordings would shrink towards 0, and a fit would weight the curve by it."""
    seen: dict[tuple, Recording] = {}
    for recording in items:
        x = recording.seat_acceleration_m_s2
        key = (recording.sample_rate_hz, x.size, hashlib.sha256(x.tobytes()).digest())
        if key in seen:
            earlier = seen[key]
            raise DatasetError(
                f"holds the same seat acceleration as "
                f"'{earlier.path or earlier.name}': the same recording given twice",
                where=recording.path or f"recording '{recording.name}'",
                fix="give each recording once",
            )
        seen[key] = recording


def combine_estimates(estimated, name: str | None = None) -> Dataset:
    """The mean and SD of several recordings' estimates (:func:`combine`), with their
    settings and every recording's coherence in ``metadata.extra["estimate"]``.

    ``subjects`` counts the distinct ``extra.subject`` entries of the recordings when
    every one has one (repeats of one person are one subject), else the recordings.
    """
    estimated = tuple(estimated)
    group = combine(estimated, name=name)
    first = estimated[0].metadata.extra["estimate"]
    record = {k: v for k, v in first.items() if k != "coherence"}
    record["coherence"] = {d.name: d.metadata.extra["estimate"]["coherence"] for d in estimated}
    subjects = {d.metadata.extra.get("subject") for d in estimated}
    how = first.get("method", "")
    metadata = replace(
        group.metadata,
        subjects=len(subjects) if None not in subjects else group.metadata.subjects,
        notes=f"mean and SD (between recordings) of {len(estimated)} recordings; each {how}",
        extra={"estimate": record, "recordings": [d.name for d in estimated]},
    )
    masked = [h for h in estimated[0].history if h.startswith("dropped ")]
    return replace(group, metadata=metadata, history=(*group.history, *masked))


def _listed(recordings) -> list:
    if not isinstance(recordings, Iterable):
        raise DatasetError(
            f"recordings must be files or Recording objects, got {type(recordings).__name__}"
        )
    return list(recordings)
