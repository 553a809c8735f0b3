"""Reading and writing text tables: the seatfit CSV and headerless digitised exports."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from seatfit._errors import DatasetError
from seatfit._io import write_text
from seatfit.datasets._check import MIN_POINTS, Locator, check_points
from seatfit.datasets._columns import (
    FREQUENCY,
    column_name,
    kind_of,
    parse_column,
    resolve,
    response_key,
)
from seatfit.datasets._dataset import Dataset, Response
from seatfit.datasets._metadata import Metadata, parse_toml, to_toml
from seatfit.datasets._sniff import binary_kind

# A comment line that is TOML metadata: "# key = value" or "# [table]".
_TOML_LINE = re.compile(r"\s*(\[|[A-Za-z0-9_.\"'-]+\s*=)")
_DECIMAL_COMMA = re.compile(r"[-+]?\d+,\d+\Z")


def sidecar_path(path: Path) -> Path:
    """``NAME.meta.toml`` next to ``NAME.csv``."""
    return path.with_name(f"{path.stem}.meta.toml")


def read_text(path: Path, *, digitised_key: str = "stht") -> Dataset:
    """Read a seatfit CSV (header row) or a headerless two-column digitised export."""
    source = str(path)
    data = path.read_bytes()
    kind = binary_kind(data)
    if kind is not None:
        fix = "give it the .mat extension" if "MATLAB" in kind else "export the data as CSV text"
        raise DatasetError(f"not a text table: this is {kind}", where=source, fix=fix)
    lines = _decode(data, source).split("\n")
    lines = [line.removesuffix("\r") for line in lines]
    start = 0
    while start < len(lines) and _skipped(lines[start]):
        start += 1
    if start == len(lines):
        what = "the file is empty" if not data.strip() else "the file has only comment lines"
        raise DatasetError(what, where=source, fix="add a header row and one row per frequency")
    comments = _comment_metadata(lines[:start], source)

    delimiter = _delimiter(lines[start])
    first = _split(lines[start], delimiter)
    headerless = all(_number(cell) is not None for cell in first)
    if headerless:
        if len(first) != 2:
            raise DatasetError(
                f"a file without a header row must have two columns (x = frequency in Hz, "
                f"y = {digitised_key}), this one has {len(first)}",
                where=f"{source}, row {start + 1}",
                fix="add a header row naming the columns (see seatfit.datasets)",
            )
        key = response_key(*kind_of(digitised_key))
        names = [FREQUENCY, column_name(key, "modulus")]
        labels = {FREQUENCY: "column 1 (x)", names[1]: "column 2 (y)"}
        body = start
    else:
        names = _header(first, f"{source}, row {start + 1}")
        labels = {name: f"column '{written}'" for name, written in zip(names, first, strict=True)}
        body = start + 1
    table, rows = _rows(lines, body, names, labels, delimiter, source)
    locate = Locator(source, rows, labels)
    frequency, responses = table[:, names.index(FREQUENCY)], _responses(names, table)
    check_points(frequency, responses, locate, increasing=not headerless)
    history = ()
    if headerless:
        frequency, responses, history = _sort_and_average(frequency, responses, path.name, source)

    meta, stored_history = _metadata(path, comments)
    history = (*stored_history, *history)
    return Dataset(frequency, responses, meta, history, path=source)


def _metadata(path: Path, comments: dict) -> tuple[Metadata, tuple[str, ...]]:
    """Metadata from the comment lines and the sidecar (which must agree), and the
    sidecar's history."""
    table, history, where = metadata_table(path, comments)
    return Metadata.from_dict(table, where=where), history


def metadata_table(path: Path, comments: dict) -> tuple[dict, tuple[str, ...], str]:
    """The merged metadata table of the comment lines and the sidecar (which must
    agree; ``name`` defaults to the file's stem), the sidecar's history, and where the
    table comes from (the sidecar if there is one)."""
    sidecar = sidecar_path(path)
    if not sidecar.is_file():
        return {"name": path.stem, **comments}, (), str(path)
    table = _sidecar(sidecar)
    history = tuple(table.pop("history", ()))
    for key in comments.keys() & table.keys():
        if comments[key] != table[key]:
            raise DatasetError(
                f"metadata '{key}' differs between the comment lines and {sidecar.name}",
                where=str(path),
                fix="keep it in one place",
            )
    return {"name": path.stem, **comments, **table}, history, str(sidecar)


def _decode(data: bytes, source: str) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        row = data[: exc.start].count(b"\n") + 1
        raise DatasetError(
            f"not UTF-8 text (byte 0x{data[exc.start]:02x})",
            where=f"{source}, row {row}",
            fix="save the file as UTF-8 text",
        ) from None


def _skipped(line: str) -> bool:
    return not line.strip() or line.lstrip().startswith("#")


def _delimiter(line: str) -> str | None:
    """Tab, semicolon or comma, in that order of preference; ``None``: whitespace."""
    for delimiter in ("\t", ";", ","):
        if delimiter in line:
            return delimiter
    return None


def _split(line: str, delimiter: str | None) -> list[str]:
    cells = line.split(delimiter) if delimiter else line.split()
    return [cell.strip().strip('"').strip() for cell in cells]


def _number(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None


def _comment_metadata(lines: list[str], source: str) -> dict:
    """TOML ``key = value`` lines among the leading ``#`` comments; others are free text.

    The TOML text keeps the file's line and column positions, so parse errors point
    at the right place.
    """
    toml = []
    for line in lines:
        body = line.lstrip()
        content = body[1:] if body.startswith("#") else ""
        keep = _TOML_LINE.match(content)
        toml.append(" " * (len(line) - len(body) + 1) + content if keep else "")
    text = "\n".join(toml)
    return parse_toml(text, source) if text.strip() else {}


def _sidecar(sidecar: Path) -> dict:
    data = sidecar.read_bytes()
    kind = binary_kind(data)
    if kind is not None:
        raise DatasetError(f"not a TOML text file: this is {kind}", where=str(sidecar))
    table = parse_toml(_decode(data, str(sidecar)), str(sidecar))
    history = table.get("history", [])
    if not (isinstance(history, list) and all(isinstance(h, str) for h in history)):
        raise DatasetError("'history' must be a list of strings", where=str(sidecar))
    return table


def _header(cells: list[str], where: str) -> list[str]:
    """Canonical column names of a header row, validated."""
    names = []
    for j, cell in enumerate(cells):
        at = f"{where}, column {j + 1}"
        if not cell:
            raise DatasetError("empty column name", where=at, fix="name every column")
        name = resolve(cell, where)
        if name in names:
            other = cells[names.index(name)]
            same = "appears twice" if other == cell else f"is the same column as '{other}'"
            raise DatasetError(f"column '{cell}' {same}", where=f"{where}, column '{cell}'")
        names.append(name)
    if FREQUENCY not in names:
        raise DatasetError(
            f"missing column '{FREQUENCY}'",
            where=where,
            fix="add a column frequency_hz with the frequencies in Hz",
        )
    keys = {parse_column(n)[0]: n for n in names if n != FREQUENCY}
    for key, name in keys.items():
        modulus = column_name(key, "modulus")
        if modulus not in names:
            raise DatasetError(
                f"column '{name}' has no modulus column '{modulus}'",
                where=where,
                fix=f"add the '{modulus}' column",
            )
        lower, upper = column_name(key, "lower"), column_name(key, "upper")
        if (lower in names) != (upper in names):
            present, absent = (lower, upper) if lower in names else (upper, lower)
            raise DatasetError(
                f"column '{present}' needs '{absent}'",
                where=where,
                fix="give both ends of the range, or neither",
            )
    if not keys:
        raise DatasetError(
            "no response column", where=where, fix="add e.g. stht or apparent_mass_kg"
        )
    return names


def _rows(lines, body, names, labels, delimiter, source) -> tuple[np.ndarray, list[int]]:
    """The numeric table (R, C) and the file line number of each of its rows."""
    values, rows = [], []
    for i in range(body, len(lines)):
        if _skipped(lines[i]):
            continue
        cells = _split(lines[i], delimiter)
        where = f"{source}, row {i + 1}"
        if len(cells) != len(names):
            raise DatasetError(
                f"row has {len(cells)} cells, the header has {len(names)} columns",
                where=where,
                fix="give one value per column (look for a missing or extra delimiter)",
            )
        row = []
        for cell, name in zip(cells, names, strict=True):
            number = _number(cell)
            if number is None:
                what = "empty cell" if not cell else f"'{cell}' is not a number"
                fix = "fill in the value or delete the row"
                if _DECIMAL_COMMA.match(cell):
                    fix = "write decimals with a point (1.5, not 1,5)"
                raise DatasetError(what, where=f"{where}, {labels[name]}", fix=fix)
            row.append(number)
        values.append(row)
        rows.append(i + 1)
    if not values:
        raise DatasetError(
            "no data rows after the header",
            where=f"{source}, row {body}",
            fix="add one row per frequency",
        )
    return np.array(values, dtype=np.float64), rows


def _responses(names: list[str], table: np.ndarray) -> list[Response]:
    fields: dict[str, dict[str, np.ndarray]] = {}
    for j, name in enumerate(names):
        if name != FREQUENCY:
            key, field = parse_column(name)
            fields.setdefault(key, {})[field] = table[:, j]
    return [Response(*kind_of(key), **values) for key, values in fields.items()]


def _sort_and_average(frequency, responses, name, source):
    """Sort a digitised curve by frequency and average repeated frequencies."""
    (r,) = responses
    notes = [f"{name}: digitised export read as x = frequency_hz, y = {r.key}"]
    order = np.argsort(frequency, kind="stable")
    if np.any(order != np.arange(order.size)):
        notes.append(f"sorted {order.size} points by frequency")
    f, inverse, counts = np.unique(frequency[order], return_inverse=True, return_counts=True)
    modulus = np.bincount(inverse, weights=r.modulus[order]) / counts
    repeated = counts > 1
    if repeated.any():
        notes.append(
            f"averaged {int(counts[repeated].sum())} points at {int(repeated.sum())} "
            f"repeated frequencies into one point each ({order.size} -> {f.size} points)"
        )
    if f.size < MIN_POINTS:
        raise DatasetError(
            f"only {f.size} distinct frequencies; a fit needs at least {MIN_POINTS}",
            where=source,
            fix="digitise more points along the curve",
        )
    return f, [Response(r.kind, r.segment, modulus)], tuple(notes)


def write_csv(dataset: Dataset, path: str | Path) -> Path:
    """Write ``dataset`` as a seatfit CSV plus ``NAME.meta.toml`` (atomically each).

    Numbers are written as their shortest ``repr``, which reads back bit for bit.
    The sidecar is written first, so a CSV never appears without its metadata.
    """
    path = Path(path)
    meta = dataset.metadata.to_dict()
    if dataset.history:
        meta["history"] = list(dataset.history)
    header = f"# seatfit dataset metadata for {path.name} (see seatfit.datasets)\n"
    try:
        write_text(sidecar_path(path), header + to_toml(meta))
    except OSError as exc:
        raise DatasetError(f"cannot write ({exc.strerror or exc})", where=str(path)) from None
    return write_table(path, dataset.columns())


def write_table(path: str | Path, columns: dict[str, np.ndarray]) -> Path:
    """Write equal-length columns (name -> (F,) array) as a CSV table, atomically.

    The header is the column names; numbers are written as their shortest ``repr``,
    which reads back bit for bit.
    """
    path = Path(path)
    lines = [",".join(columns)]
    lines += [",".join(repr(float(v)) for v in row) for row in zip(*columns.values(), strict=True)]
    try:
        return write_text(path, "\n".join(lines) + "\n")
    except OSError as exc:
        raise DatasetError(f"cannot write ({exc.strerror or exc})", where=str(path)) from None
