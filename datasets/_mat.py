"""MATLAB ``.mat`` files (the MATLAB 5 format of -v6 and -v7 saves).

The variables carry the CSV column names (``frequency_hz``, ``stht``,
``stht_std``...), each a real numeric vector; the metadata and history are one char
variable ``metadata_json`` (the JSON of the sidecar fields, plus ``"history"``).
Reading uses the strict parser in ``_matfile.py``; writing uses scipy.io.savemat.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from seatfit._errors import DatasetError
from seatfit._io import atomic_path
from seatfit.datasets._check import Locator, check_points
from seatfit.datasets._columns import FREQUENCY, column_name, kind_of, parse_column, resolve
from seatfit.datasets._dataset import Dataset, Response
from seatfit.datasets._matfile import Unsupported, read_variables
from seatfit.datasets._metadata import Metadata
from seatfit.datasets._sniff import BINARY, MATLAB, binary_kind

METADATA = "metadata_json"


def read_mat(path: Path) -> Dataset:
    """Read a ``.mat`` file written by :func:`write_mat` or by hand in MATLAB."""
    source = str(path)
    data = path.read_bytes()
    kind = binary_kind(data)
    if not data.strip():
        raise DatasetError("the file is empty", where=source, fix="save the data again")
    if kind not in (MATLAB, BINARY):
        what = "a text file" if kind is None else kind
        fix = "save it with save(..., '-v7')" if "MATLAB" in what else "give a .mat file"
        if kind is None:
            fix = "a text table needs the .csv extension"
        raise DatasetError(f"not a MATLAB .mat file: this is {what}", where=source, fix=fix)
    variables = read_variables(data, source)

    meta, history = {}, []
    if METADATA in variables:
        meta, history = _metadata(variables.pop(METADATA), source)
    names, arrays = [], []
    for name, value in variables.items():
        at = f"{source}, variable '{name}'"
        names.append(resolve(name, source, "variable"))
        arrays.append(_vector(value, at))
    if FREQUENCY not in names:
        raise DatasetError(f"missing variable '{FREQUENCY}'", where=source, fix="add it, in Hz")
    frequency = arrays[names.index(FREQUENCY)]
    fields: dict[str, dict[str, np.ndarray]] = {}
    for name, values in zip(names, arrays, strict=True):
        if values.shape != frequency.shape:
            raise DatasetError(
                f"variable has {values.size} values, '{FREQUENCY}' has {frequency.size}",
                where=f"{source}, variable '{name}'",
                fix="give every variable one value per frequency",
            )
        if name != FREQUENCY:
            key, field = parse_column(name)
            fields.setdefault(key, {})[field] = values
    if not fields:
        raise DatasetError("no response variable", where=source, fix="add e.g. stht")
    responses = []
    for key, values in fields.items():
        if "modulus" not in values:
            raise DatasetError(
                f"missing variable '{column_name(key, 'modulus')}'",
                where=source,
                fix=f"a response's modulus is needed with its other variables ({key})",
            )
        try:
            responses.append(Response(*kind_of(key), **values))
        except DatasetError as exc:
            raise DatasetError(exc.what, where=source, fix=exc.fix) from None
    labels = {name: f"variable '{name}'" for name in names}
    check_points(frequency, responses, Locator(source, None, labels, "element"))
    meta.setdefault("name", path.stem)
    metadata = Metadata.from_dict(meta, where=f"{source}, variable '{METADATA}'")
    return Dataset(frequency, tuple(responses), metadata, tuple(history), path=source)


def _vector(value, where: str) -> np.ndarray:
    if isinstance(value, Unsupported):
        raise DatasetError(
            f"variable is a MATLAB {value.class_name}, not a numeric vector", where=where
        )
    if isinstance(value, str):
        raise DatasetError("variable is text, not numbers", where=where)
    if np.iscomplexobj(value):
        raise DatasetError(
            "variable is complex",
            where=where,
            fix="store the modulus (abs) and the phase in degrees as separate variables",
        )
    if value.ndim > 2 or (value.ndim == 2 and min(value.shape) > 1):
        raise DatasetError(f"variable is a {value.shape} matrix, not a vector", where=where)
    return value.astype(np.float64).ravel()


def _metadata(value, source: str) -> tuple[dict, list]:
    where = f"{source}, variable '{METADATA}'"
    if not isinstance(value, str):
        raise DatasetError("variable must be a JSON string (a char array)", where=where)
    try:
        meta = json.loads(value)
    except json.JSONDecodeError as exc:
        raise DatasetError(f"variable is not valid JSON ({exc})", where=where) from None
    if not isinstance(meta, dict):
        raise DatasetError("variable must hold a JSON object", where=where)
    history = meta.pop("history", [])
    if not (isinstance(history, list) and all(isinstance(h, str) for h in history)):
        raise DatasetError("'history' must be a list of strings", where=where)
    return meta, history


def write_mat(dataset: Dataset, path: str | Path) -> Path:
    """Write ``dataset`` to a MATLAB v5 ``.mat`` file (atomically); returns the path."""
    import scipy.io

    path = Path(path)
    meta = dataset.metadata.to_dict()
    meta["history"] = list(dataset.history)
    variables = {name: np.array(values) for name, values in dataset.columns().items()}
    variables[METADATA] = json.dumps(meta, sort_keys=True, ensure_ascii=True)
    try:
        with atomic_path(path) as tmp:
            scipy.io.savemat(str(tmp), variables, oned_as="column")
    except OSError as exc:
        raise DatasetError(f"cannot write ({exc.strerror or exc})", where=str(path)) from None
    return path
