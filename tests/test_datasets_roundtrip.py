"""Write then read gives back the same dataset, bit for bit, through CSV and .mat."""

from __future__ import annotations

import tempfile
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from seatfit import DatasetError, datasets
from seatfit.datasets import Dataset, Metadata, Response
from seatfit.datasets._metadata import to_toml


def assert_same(a: Dataset, b: Dataset) -> None:
    """Identical arrays (bitwise, via the bytes), keys, metadata and history."""
    assert a.keys() == b.keys()
    ca, cb = a.columns(), b.columns()
    assert list(ca) == list(cb)
    for name in ca:
        assert ca[name].dtype == cb[name].dtype == np.float64
        assert ca[name].tobytes() == cb[name].tobytes(), name
    assert a.metadata == b.metadata
    assert a.history == b.history
    assert a.sha256() == b.sha256()


def full_dataset() -> Dataset:
    f = np.linspace(0.5, 20.0, 40)
    rng = np.random.default_rng(1)
    modulus = 1.0 + rng.random(40)
    return Dataset(
        f,
        (
            Response("transmissibility", "head", modulus, -f * 3.1, 0.1 * modulus),
            Response("transmissibility", "pelvis", modulus * 1.1, lower=modulus, upper=2 * modulus),
            Response("apparent_mass", None, 60 * modulus, std=np.full(40, 2.5)),
            Response("impedance", None, 900 * modulus, phase_deg=np.full(40, 45.0)),
        ),
        Metadata(
            name='lab "quoted" data\nwith a newline, tab\t and ü',
            source="Doe J (2020). A study. J Sound Vib 1:1-2.",
            subjects=12,
            posture="erect, no backrest",
            excitation="1.0 m/s^2 rms random",
            notes="mean of 12",
            synthetic=True,
            truth={"model": "4dof", "parameters": {"m_head": 4.2, "k_x": 1e5}, "seed": 3},
            extra={"lab": "B12", "temperature_c": 21.5, "flags": [1, 2.5, "x", True], "t": {}},
        ),
        history=("band 0.5-20 Hz: kept 40 of 40 points",),
    )


@pytest.mark.parametrize("suffix", [".csv", ".mat"])
def test_round_trip_keeps_everything(tmp_path, suffix):
    original = full_dataset()
    path = datasets.write(original, tmp_path / f"data{suffix}")
    back = datasets.read(path)
    assert_same(original, back)
    assert back.path == str(path)
    # The column for the head is written as stht, whatever alias was read.
    assert back.response("stht").segment == "head"
    assert np.array_equal(back.response("tr_head").modulus, back.response("stht").modulus)


def test_csv_layout_and_sidecar(tmp_path):
    path = datasets.write(full_dataset(), tmp_path / "data.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[:4] == ["frequency_hz", "stht", "stht_phase_deg", "stht_std"]
    assert "tr_pelvis_lower" in header and "apparent_mass_std_kg" in header
    assert "impedance_n_s_per_m" in header and "impedance_phase_deg" in header
    meta = tomllib.loads((tmp_path / "data.meta.toml").read_text())
    assert meta["subjects"] == 12 and meta["truth"]["parameters"]["k_x"] == 1e5
    assert meta["history"] == ["band 0.5-20 Hz: kept 40 of 40 points"]


def test_simulate_output_is_readable(tmp_path):
    from seatfit.cli import main

    out = tmp_path / "sim.csv"
    assert main(["simulate", "4dof", "--points", "20", "--out", str(out)]) == 0
    data = datasets.read(out)
    model = __import__("seatfit.models", fromlist=["load"]).load("4dof")
    h = model.response(model.default_parameters(), data.frequency_hz)
    assert data.keys() == ("tr_pelvis", "tr_lower_torso", "tr_upper_torso", "stht", "apparent_mass")
    # simulate writes shortest-repr floats, so the values are the model's exactly.
    np.testing.assert_array_equal(data.response("stht").modulus, np.abs(h[:, 3]))


def test_sha256_depends_on_numbers_and_metadata_only():
    a = full_dataset()
    b = Dataset(a.frequency_hz, a.responses, a.metadata, history=())
    assert a.sha256() == b.sha256()
    c = Dataset(a.frequency_hz, a.responses, Metadata(name="other"))
    assert c.sha256() != a.sha256()
    bumped = a.responses[0].modulus.copy()
    bumped[7] = np.nextafter(bumped[7], 10.0)  # one ulp
    d = Dataset(a.frequency_hz, (Response("transmissibility", "head", bumped),), a.metadata)
    e = Dataset(
        a.frequency_hz, (Response("transmissibility", "head", a.responses[0].modulus),), a.metadata
    )
    assert d.sha256() != e.sha256()


def test_toml_writer_reads_back():
    data = {
        "s": 'a"b\\c\n\x01\x7f é',
        "i": -3,
        "f": [0.1, 1e-300, 5e-324, 1.7976931348623157e308, -0.0, float("inf")],
        "b": False,
        "nested": {"weird key": 1, "deeper": {"x": "y"}, "empty": {}},
    }
    assert tomllib.loads(to_toml(data)) == data


def test_metadata_rejects_what_files_cannot_hold():
    with pytest.raises(DatasetError, match="subjects"):
        Metadata(subjects=0)
    with pytest.raises(DatasetError, match="cannot store"):
        Metadata(extra={"x": object()})
    with pytest.raises(DatasetError, match="truth.parameters"):
        Metadata(truth={"model": "4dof", "parameters": {"m_head": "heavy"}})


# ---------------------------------------------------------------- property tests

_positive = st.floats(min_value=1e-300, max_value=1e300, allow_nan=False, allow_infinity=False)
_finite = st.floats(allow_nan=False, allow_infinity=False)
_text = st.text(max_size=30)


@st.composite
def random_datasets(draw):
    n = draw(st.integers(datasets.MIN_POINTS, 25))
    f = draw(st.lists(_positive, min_size=n, max_size=n, unique=True))
    f = np.sort(np.array(f))
    kinds = draw(
        st.lists(
            st.sampled_from(["stht", "tr_pelvis", "tr_neck", "apparent_mass", "impedance"]),
            min_size=1,
            max_size=3,
            unique=True,
        )
    )
    responses = []
    for key in kinds:
        kind, segment = datasets._columns.kind_of(key)
        arrays = {"modulus": np.array(draw(st.lists(_positive, min_size=n, max_size=n)))}
        if draw(st.booleans()):
            arrays["phase_deg"] = np.array(draw(st.lists(_finite, min_size=n, max_size=n)))
        if draw(st.booleans()):
            arrays["std"] = np.array(
                draw(st.lists(_positive | st.just(0.0), min_size=n, max_size=n))
            )
        if draw(st.booleans()):
            low = np.array(draw(st.lists(_positive, min_size=n, max_size=n)))
            arrays["lower"], arrays["upper"] = low, low * 2
        responses.append(Response(kind, segment, **arrays))
    metadata = Metadata(
        name=draw(_text),
        source=draw(_text),
        subjects=draw(st.none() | st.integers(1, 10**6)),
        notes=draw(_text),
        synthetic=draw(st.booleans()),
        extra=draw(st.dictionaries(st.text(min_size=1, max_size=8), _finite | _text, max_size=3)),
    )
    history = tuple(draw(st.lists(_text, max_size=2)))
    return Dataset(f, tuple(responses), metadata, history)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_datasets(), st.sampled_from([".csv", ".mat"]))
def test_random_datasets_round_trip(dataset, suffix):
    with tempfile.TemporaryDirectory() as tmp:
        path = datasets.write(dataset, Path(tmp) / f"d{suffix}")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            back = datasets.read(path)
    assert_same(dataset, back)
    # The rad/s warning comes exactly when the highest frequency passes the limit.
    warned = [w for w in caught if issubclass(w.category, datasets.DatasetWarning)]
    assert len(warned) == int(dataset.frequency_hz[-1] > datasets.RADIANS_LIMIT_HZ)
