"""Reading model descriptions from TOML files (``models/library/*.toml`` or a user's)."""

from __future__ import annotations

import tomllib
from functools import cache
from pathlib import Path

from seatfit._errors import ModelError
from seatfit.models._model import SEAT, Link, Model, Preset
from seatfit.models._regions import body_regions

LIBRARY = Path(__file__).parent / "library"


def available() -> tuple[str, ...]:
    """Names of the bundled models, by number of degrees of freedom."""
    names = [p.stem for p in LIBRARY.glob("*.toml")]
    return tuple(sorted(names, key=lambda n: (len(n), n)))


def load(name_or_path: str | Path) -> Model:
    """A bundled model by name (``"4dof"``) or a model file by path (``"my.toml"``)."""
    text = str(name_or_path)
    if text in available():
        return _load_file(str(LIBRARY / f"{text}.toml"))
    path = Path(text)
    if path.suffix == ".toml" and path.is_file():
        return _load_file(str(path.resolve()))
    raise ModelError(
        f"unknown model '{text}'",
        fix=f"use one of: {', '.join(available())}, or the path of a model .toml file",
    )


@cache
def _load_file(path: str) -> Model:
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"not valid TOML ({exc})", where=path) from None
    return parse(data, where=path)


def _require(table: dict, key: str, kind: type, where: str):
    if not isinstance(table, dict):
        raise ModelError(f"must be a table of keys, got {table!r}", where=where)
    if key not in table:
        raise ModelError(f"missing key '{key}'", where=where, fix="see models/library/4dof.toml")
    value = table[key]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind):
        raise ModelError(f"key '{key}' must be a {kind.__name__}, got {value!r}", where=where)
    return value


def parse(data: dict, where: str = "<model>") -> Model:
    """Build a :class:`Model` from the parsed TOML table, validating every entry."""
    name = _require(data, "name", str, where)
    segments_table = _require(data, "segments", list, where)
    segments, fractions, regions = [], [], []
    for i, seg in enumerate(segments_table):
        at = f"{where}, segments[{i}]"
        segments.append(_require(seg, "name", str, at))
        fraction = _require(seg, "mass_fraction", float, at)
        if not fraction > 0:
            raise ModelError(f"mass_fraction must be positive, got {fraction}", where=at)
        fractions.append(fraction)
        regions.append(_regions(seg, segments[-1], at))
    if len(set(segments)) != len(segments) or SEAT in segments:
        raise ModelError("segment names must be unique and not 'seat'", where=where)
    held = [r for rs in regions for r in rs]
    twice = sorted({r for r in held if held.count(r) > 1})
    if twice:
        raise ModelError(
            f"region {', '.join(twice)} is in the `regions` of two segments",
            where=where,
            fix="give each body region to one segment",
        )
    if abs(sum(fractions) - 1.0) > 1e-9:
        raise ModelError(
            f"mass fractions sum to {sum(fractions):.6g}, not 1",
            where=where,
            fix="make the body-mass split add up to the whole seated mass",
        )

    links, reference = [], {}
    for i, entry in enumerate(_require(data, "links", list, where)):
        at = f"{where}, links[{i}]"
        lower, upper = _require(entry, "lower", str, at), _require(entry, "upper", str, at)
        for node in (lower, upper):
            if node != SEAT and node not in segments:
                raise ModelError(f"unknown node '{node}'", where=at, fix="use 'seat' or a segment")
        if upper == SEAT or lower == upper:
            raise ModelError("'upper' must be a segment other than 'lower'", where=at)
        link = Link(lower=lower, upper=upper, note=_text(entry, "note", at))
        for key, pname in (("k_n_per_m", link.stiffness_name), ("c_n_s_per_m", link.damping_name)):
            value = _require(entry, key, float, at)
            if not value > 0:
                raise ModelError(f"{key} must be positive, got {value}", where=at)
            reference[pname] = value
        links.append(link)
    if len({(lk.lower, lk.upper) for lk in links}) != len(links):
        raise ModelError("two links join the same pair of nodes", where=where)
    _check_connected(segments, links, where)

    model_kwargs = dict(
        name=name,
        title=_text(data, "title", where) or name,
        description=_text(data, "description", where),
        topology_rationale=_text(data, "topology_rationale", where),
        segments=tuple(segments),
        links=tuple(links),
        mass_fractions=tuple(fractions),
        reference_total_mass_kg=_positive(data, "reference_total_mass_kg", where),
        reference_link_values=reference,
        mass_split_source=_text(data, "mass_split_source", where),
        path=where,
        segment_regions=tuple(regions),
    )
    model = Model(**model_kwargs, presets={})
    presets = {}
    for pname, table in _require({"presets": {}} | data, "presets", dict, where).items():
        at = f"{where}, presets.{pname}"
        table_values = _require(table, "values", dict, at)
        values = {key: _require(table_values, key, float, at) for key in table_values}
        for key, value in values.items():
            try:
                model.check_value(key, value)
            except ModelError as exc:
                raise ModelError(exc.what, where=at, fix=exc.fix) from None
        missing = [n for n in model.parameter_names if n not in values]
        if missing:
            raise ModelError(f"preset lacks {', '.join(missing)}", where=at)
        presets[pname] = Preset(
            name=pname,
            source=_require(table, "source", str, at),
            checked=_require(table, "checked", bool, at),
            values=values,
            notes=_text(table, "notes", at),
        )
    return Model(**model_kwargs, presets=presets)


def _regions(segment: dict, name: str, where: str) -> tuple[str, ...]:
    """A segment's body regions: its ``regions`` list, else what its name denotes
    (a region or a group of ``models/regions.toml``), else none."""
    vocabulary = body_regions()
    if "regions" not in segment:
        known = name in vocabulary.mass_fractions or name in vocabulary.groups
        return vocabulary.part(name) if known else ()
    listed = _require(segment, "regions", list, where)
    for region in listed:
        if region not in vocabulary.mass_fractions:
            raise ModelError(
                f"unknown body region {region!r} in `regions`",
                where=where,
                fix=f"use names from models/regions.toml: {', '.join(vocabulary.names)}",
            )
    if len(set(listed)) != len(listed):
        raise ModelError("a region is listed twice in `regions`", where=where)
    return tuple(listed)


def _text(table: dict, key: str, where: str) -> str:
    """An optional string entry, stripped; empty when absent."""
    return _require(table, key, str, where).strip() if key in table else ""


def _positive(table: dict, key: str, where: str) -> float:
    value = _require(table, key, float, where)
    if not value > 0:
        raise ModelError(f"key '{key}' must be positive, got {value}", where=where)
    return value


def _check_connected(segments, links, where):
    """Every segment must reach the seat through links, or K is singular."""
    reached, frontier = {SEAT}, [SEAT]
    while frontier:
        node = frontier.pop()
        for link in links:
            for a, b in ((link.lower, link.upper), (link.upper, link.lower)):
                if a == node and b not in reached:
                    reached.add(b)
                    frontier.append(b)
    loose = [s for s in segments if s not in reached]
    if loose:
        raise ModelError(
            f"segments {', '.join(loose)} are not connected to the seat",
            where=where,
            fix="add links so every segment reaches 'seat'",
        )
