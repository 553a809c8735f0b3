"""Dataset metadata: provenance fields, their validation and their TOML/JSON forms.

tomllib reads TOML but cannot write it, so :func:`to_toml` is a small writer for the
values metadata holds: strings, booleans, integers, floats, lists of these, and
tables (dicts with string keys). Floats are written as their shortest ``repr``,
which reads back bit for bit.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import dataclass, field, fields
from difflib import get_close_matches

from seatfit._errors import DatasetError


@dataclass(frozen=True)
class Metadata:
    """Where a dataset comes from.

    ``subjects`` is the number of people averaged (``None`` if unknown);
    ``excitation`` the vibration magnitude as text, e.g. ``"1.0 m/s^2 rms random"``;
    ``truth`` (synthetic data only) ``{"model": name, "parameters": {name: SI value},
    "noise": float, "seed": int, "generator": text, ...}``; ``extra`` any other
    key-value information (TOML-representable values).
    """

    name: str = ""
    source: str = ""
    subjects: int | None = None
    posture: str = ""
    excitation: str = ""
    notes: str = ""
    synthetic: bool = False
    truth: dict | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        for key in ("name", "source", "posture", "excitation", "notes"):
            _expect(getattr(self, key), str, key)
        _expect(self.synthetic, bool, "synthetic")
        if self.subjects is not None:
            _expect(self.subjects, int, "subjects")
            if self.subjects < 1:
                raise DatasetError(
                    f"metadata 'subjects' must be at least 1, got {self.subjects}",
                    fix="give the number of people averaged, or leave it out",
                )
        if self.truth is not None:
            _expect(self.truth, dict, "truth")
            _expect(self.truth.get("model"), str, "truth.model")
            parameters = self.truth.get("parameters")
            _expect(parameters, dict, "truth.parameters")
            for name, value in parameters.items():
                _expect(value, float, f"truth.parameters.{name}")
            object.__setattr__(self, "truth", _plain(self.truth, "truth"))
        _expect(self.extra, dict, "extra")
        object.__setattr__(self, "extra", _plain(self.extra, "extra"))

    def to_dict(self) -> dict:
        """The fields as plain data, leaving out empty ones but the name (they read back as
        defaults)."""
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None or (value == "" or value == {}) and f.name != "name":
                continue
            out[f.name] = _plain(value, f.name)
        return out

    @classmethod
    def from_dict(cls, data: dict, where: str) -> Metadata:
        """Metadata from a parsed TOML/JSON table; unknown keys are an error."""
        names = [f.name for f in fields(cls)]
        for key in data:
            if key not in names:
                close = get_close_matches(key, names, n=1)
                hint = f"did you mean '{close[0]}'?" if close else ""
                raise DatasetError(
                    f"unknown metadata key '{key}'",
                    where=where,
                    fix=f"{hint} known keys: {', '.join(names)}; put anything else under [extra]",
                )
        try:
            return cls(**data)
        except DatasetError as exc:
            raise DatasetError(exc.what, where=where, fix=exc.fix) from None

    def to_json(self) -> str:
        """Canonical JSON (sorted keys, ASCII), used for hashing and in ``.mat`` files."""
        return json.dumps(self.to_dict(), sort_keys=True, ensure_ascii=True)


_TYPE_NAMES = {str: "a string", bool: "true or false", int: "an integer", dict: "a table"}


def _expect(value, kind: type, key: str) -> None:
    if kind is float:
        ok = isinstance(value, int | float) and not isinstance(value, bool)
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, kind)
    if not ok:
        expected = _TYPE_NAMES.get(kind, "a number")
        raise DatasetError(f"metadata '{key}' must be {expected}, got {value!r}")


def _plain(value, key: str):
    """A copy of ``value`` made of str/bool/int/float/list/dict only (tuples become lists)."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise DatasetError(f"metadata '{key}' has a non-string key {k!r}")
            out[k] = _plain(v, f"{key}.{k}")
        return out
    if isinstance(value, list | tuple):
        return [_plain(v, key) for v in value]
    if isinstance(value, bool | str):
        return value
    if isinstance(value, int | float):
        # numpy scalars become Python numbers, so that TOML and JSON can hold them.
        return int(value) if isinstance(value, int) else float(value)
    if hasattr(value, "item") and getattr(value, "ndim", None) == 0:
        return _plain(value.item(), key)
    raise DatasetError(
        f"metadata '{key}' holds {type(value).__name__}, which a data file cannot store",
        fix="use strings, numbers, booleans, lists and tables",
    )


# ---------------------------------------------------------------- TOML writing

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+\Z")
_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.match(key) else _toml_string(key)


def _toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        items = ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items())
        return "{" + items + "}" if items else "{}"
    raise DatasetError(f"cannot write {type(value).__name__} to TOML")


def to_toml(data: dict, prefix: tuple[str, ...] = ()) -> str:
    """TOML text for ``data``: plain values first, then one ``[table]`` per non-empty dict.

    Empty dicts and dicts inside lists are written inline.
    """
    lines, tables = [], []
    for key, value in data.items():
        if isinstance(value, dict) and value:
            tables.append((key, value))
        else:
            lines.append(f"{_toml_key(key)} = {_toml_value(value)}")
    text = "\n".join(lines) + ("\n" if lines else "")
    for key, value in tables:
        path = (*prefix, key)
        text += f"\n[{'.'.join(_toml_key(k) for k in path)}]\n" + to_toml(value, path)
    return text


def parse_toml(text: str, where: str) -> dict:
    """Parse TOML, turning a syntax error into a :class:`DatasetError` with its line."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        detail = str(exc)
        match = re.search(r"\(at line (\d+), column (\d+)\)", detail)
        at = f"{where}, line {match[1]}, column {match[2]}" if match else where
        reason = detail[: match.start()].strip() if match else detail
        raise DatasetError(
            f"metadata is not valid TOML: {reason}",
            where=at,
            fix='write one key = value per line, strings in double quotes (e.g. name = "my data")',
        ) from None
