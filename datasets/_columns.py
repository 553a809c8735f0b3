"""Column names of the seatfit CSV (and variable names of the ``.mat`` format).

A response is named by its *key*: ``stht`` (seat-to-head transmissibility, the
``head`` segment), ``tr_<segment>`` (transmissibility of any other segment),
``apparent_mass`` or ``impedance``. Each response has up to five columns, its
*fields*: the modulus and optional phase, standard deviation and lower/upper range.
"""

from __future__ import annotations

from difflib import get_close_matches
from functools import cache

from seatfit._errors import DatasetError
from seatfit.models._keys import is_transmissibility_key, kind_of, response_key

FREQUENCY = "frequency_hz"
FIELDS = ("modulus", "phase_deg", "std", "lower", "upper")
UNITS = {"transmissibility": "dimensionless", "apparent_mass": "kg", "impedance": "N s/m"}

#: Unit suffix of the modulus, std and range columns of each kind ("" for none).
_UNIT_SUFFIX = {"transmissibility": "", "apparent_mass": "_kg", "impedance": "_n_s_per_m"}
_TR_SUFFIX = {"phase_deg": "_phase_deg", "std": "_std", "lower": "_lower", "upper": "_upper"}


def column_name(key: str, field: str) -> str:
    """The column holding ``field`` of response ``key``, e.g. ``apparent_mass_std_kg``."""
    kind, _ = kind_of(key)
    if kind == "transmissibility":
        return key if field == "modulus" else key + _TR_SUFFIX[field]
    unit = _UNIT_SUFFIX[kind]
    if field == "modulus":
        return key + unit
    if field == "phase_deg":
        return f"{key}_phase_deg"
    return f"{key}_{field}{unit}"


def parse_column(name: str) -> tuple[str, str] | None:
    """``(response key, field)`` of a column name, ``None`` if it is not one.

    ``tr_head`` and its suffixed forms are read as ``stht``. A transmissibility
    segment name may be any lower-case identifier that does not itself end in one of
    the suffixes ``_phase_deg``, ``_std``, ``_lower``, ``_upper``.
    """
    for kind in ("apparent_mass", "impedance"):
        for field in FIELDS:
            if name == column_name(kind, field):
                return kind, field
    for field, suffix in _TR_SUFFIX.items():
        base = name[: -len(suffix)]
        if name.endswith(suffix) and is_transmissibility_key(base):
            return response_key(*kind_of(base)), field
    if is_transmissibility_key(name):
        return response_key(*kind_of(name)), "modulus"
    return None


@cache
def bundled_segments() -> tuple[str, ...]:
    """Segment names of the bundled models (for suggestions)."""
    from seatfit import models

    names = [s for name in models.available() for s in models.load(name).segments]
    return tuple(dict.fromkeys(names))


def known_columns() -> list[str]:
    """Every valid column name for the bundled models' segments (for suggestions)."""
    keys = ["stht", "apparent_mass", "impedance"]
    keys += [f"tr_{s}" for s in bundled_segments() if s != "head"]
    names = [FREQUENCY]
    for key in keys:
        names += [column_name(key, field) for field in FIELDS]
    return names


def resolve(name: str, where: str, word: str = "column") -> str:
    """The canonical column name of ``name`` (``tr_head`` -> ``stht``), or a
    :class:`DatasetError` at ``where`` suggesting the closest valid name."""
    if name == FREQUENCY:
        return name
    parsed = parse_column(name)
    if parsed is not None:
        near = _misspelt_suffix(parsed[0]) if parsed[1] == "modulus" else None
        if near is None:
            return column_name(*parsed)
        hint = f"did you mean '{near}'?"
    elif "rad" in name.lower() or "omega" in name.lower():
        hint = "seatfit reads frequencies in Hz: divide rad/s by 2 pi, name it frequency_hz"
    else:
        hint = suggestion(name)
    raise DatasetError(f"unknown {word} '{name}'", where=f"{where}, {word} '{name}'", fix=hint)


def _misspelt_suffix(key: str) -> str | None:
    """``tr_pelvis_phase`` parses as the modulus of segment ``pelvis_phase``; when a
    segment is a bundled one plus something close to a suffix, the intended name."""
    segment = key[3:] if key.startswith("tr_") else ""
    if segment in bundled_segments():
        return None
    for known in bundled_segments():
        if segment.startswith(f"{known}_"):
            rest = segment[len(known) + 1 :]
            close = get_close_matches(rest, [s[1:] for s in _TR_SUFFIX.values()], n=1, cutoff=0.6)
            if close:
                return response_key("transmissibility", known) + "_" + close[0]
    return None


def suggestion(name: str) -> str:
    """``did you mean 'x'?`` for a misspelt column, or the list of the main names."""
    lowered = name.strip().lower()
    if lowered in ("apparent_mass", "impedance"):
        return f"did you mean '{column_name(lowered, 'modulus')}'?"
    close = get_close_matches(lowered, known_columns(), n=1, cutoff=0.6)
    if close:
        return f"did you mean '{close[0]}'?"
    return (
        "valid names are frequency_hz, stht, tr_<segment>, apparent_mass_kg, "
        "impedance_n_s_per_m, each with _phase_deg, _std, _lower, _upper variants "
        "(see seatfit.datasets)"
    )
