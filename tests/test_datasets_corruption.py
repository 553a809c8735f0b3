"""Random damage to a valid file never makes the reader fail with anything but
seatfit's own DatasetError (or, if the damage is harmless, a valid dataset)."""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from seatfit import DatasetError, datasets


def _valid_bytes(suffix: str) -> dict[str, bytes]:
    """A small valid dataset written as ``d<suffix>`` (+ sidecar), as bytes per file name."""
    f = np.linspace(1.0, 20.0, 8)
    data = datasets.Dataset(
        f,
        (
            datasets.Response("transmissibility", "head", 1 + f / 20, -f, 0.05 + 0 * f),
            datasets.Response("apparent_mass", None, 60 - f, lower=50 - f, upper=70 - f),
        ),
        datasets.Metadata(name="valid", subjects=3, truth={"model": "2dof", "parameters": {}}),
        history=("a note",),
    )
    with tempfile.TemporaryDirectory() as tmp:
        datasets.write(data, Path(tmp) / f"d{suffix}")
        return {p.name: p.read_bytes() for p in Path(tmp).iterdir()}


VALID = {suffix: _valid_bytes(suffix) for suffix in (".csv", ".mat")}


@st.composite
def corruptions(draw, original: bytes) -> bytes:
    data = bytearray(original)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["flip", "truncate", "insert", "delete"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if kind == "flip" and data:
            data[at] ^= draw(st.integers(1, 255))
        elif kind == "truncate":
            del data[at:]
        elif kind == "insert":
            junk = draw(
                st.binary(max_size=12)
                | st.sampled_from([b",", b"\n", b"nan", b"-1", b"#", b"=", b"[", b'"', b"\0"])
            )
            data[at:at] = junk
        elif data:
            del data[at : at + draw(st.integers(1, 20))]
    return bytes(data)


def _read_corrupted(name: str, files: dict[str, bytes], damaged: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for file_name, content in files.items():
            (Path(tmp) / file_name).write_bytes(damaged if file_name == name else content)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", datasets.DatasetWarning)
                result = datasets.read(Path(tmp) / [n for n in files if n.startswith("d.")][0])
        except DatasetError as exc:
            line = exc.line()
            assert line and "\n" not in line
        else:
            assert isinstance(result, datasets.Dataset)


_SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.parametrize(
    ("suffix", "name"), [(".csv", "d.csv"), (".csv", "d.meta.toml"), (".mat", "d.mat")]
)
@_SETTINGS
@given(st.data())
def test_a_damaged_file_gives_dataset_error_or_dataset(suffix, name, data):
    files = VALID[suffix]
    damaged = data.draw(corruptions(files[name]))
    _read_corrupted(name, files, damaged)


@pytest.mark.parametrize("suffix", [".csv", ".mat"])
def test_the_undamaged_file_reads(suffix):
    # The property tests above would pass trivially if the base file were unreadable.
    files = VALID[suffix]
    with tempfile.TemporaryDirectory() as tmp:
        for name, content in files.items():
            (Path(tmp) / name).write_bytes(content)
        assert datasets.read(Path(tmp) / f"d{suffix}").metadata.subjects == 3
