"""Dataset objects and operations: digitised exports, metadata in comments, other
delimiters and .mat variants, band, resample, combine, and the Python-side checks."""

from __future__ import annotations

import hashlib
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from seatfit import DatasetError, datasets
from seatfit.datasets import Dataset, Metadata, Response

DATA = Path(__file__).parent / "data"


def curve(f, modulus, **fields) -> Dataset:
    return Dataset(np.asarray(f, float), (Response("transmissibility", None, modulus, **fields),))


def test_digitised_export_is_sorted_and_averaged():
    path = DATA / "digitised_unsorted.csv"
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    d = datasets.read(path)
    # 14 rows: x = 2.0 twice, x = 3.1 three times -> 11 distinct frequencies.
    expected_f = [0.51, 1.0, 2.0, 3.1, 4.05, 5.02, 6.5, 8.0, 12.5, 16.0, 20.0]
    np.testing.assert_array_equal(d.frequency_hz, expected_f)
    m = d.response("stht").modulus
    # Averages of 2 and 3 decimal values: a few ulp of rounding in the sums.
    np.testing.assert_allclose(m[2], (1.17 + 1.19) / 2, rtol=1e-15)
    np.testing.assert_allclose(m[3], (1.42 + 1.46 + 1.44) / 3, rtol=1e-15)
    assert m[0] == 1.01 and m[-1] == 0.33  # single points are kept exactly
    assert any("sorted 14 points" in h for h in d.history)
    assert any("5 points at 2 repeated frequencies" in h for h in d.history)
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before


def test_digitised_key_names_the_y_column(tmp_path):
    path = tmp_path / "am.txt"
    path.write_text("".join(f"{f} {60 - f}\n" for f in (5, 1, 3, 2, 4)))
    d = datasets.read(path, digitised_key="apparent_mass")
    assert d.keys() == ("apparent_mass",)
    np.testing.assert_array_equal(d.frequency_hz, [1, 2, 3, 4, 5])
    np.testing.assert_array_equal(d.response("apparent_mass").modulus, [59, 58, 57, 56, 55])
    with pytest.raises(DatasetError, match="unknown response 'sthtt'"):
        datasets.read(path, digitised_key="sthtt")


def test_columns_in_any_order(tmp_path):
    path = tmp_path / "o.csv"
    path.write_text(
        "stht_std,stht,frequency_hz\n" + "".join(f"0.1,{1 + f},{f}\n" for f in range(1, 6))
    )
    d = datasets.read(path)
    np.testing.assert_array_equal(d.frequency_hz, np.arange(1.0, 6.0))
    np.testing.assert_array_equal(d.response("stht").modulus, np.arange(2.0, 7.0))
    path.write_text("stht,frequency_hz\n1,1\n1,2\n1,2\n1,3\n1,4\n1,5\n")
    with pytest.raises(DatasetError, match="row 4, column 'frequency_hz'"):
        datasets.read(path)


def test_digitised_points_that_average_to_too_few(tmp_path):
    path = tmp_path / "few.csv"
    path.write_text("1,1\n2,1.1\n2,1.2\n3,1.3\n3,1.1\n4,1\n")
    with pytest.raises(DatasetError, match="only 4 distinct frequencies"):
        datasets.read(path)


def test_radians_per_second_warns():
    with pytest.warns(datasets.DatasetWarning, match=r"divide by 2 pi \(that would be 0.5-20 Hz"):
        d = datasets.read(DATA / "radians_per_second.csv")
    assert d.frequency_hz.size == 12


def test_comment_metadata_and_free_comments(tmp_path):
    path = tmp_path / "c.csv"
    path.write_text(
        "# Measured in our lab, free text without an equals sign\n"
        "# subjects = 8\n"
        '# source = "Lab report 12"\n'
        "frequency_hz,stht\n" + "".join(f"{f},{1 + f / 10}\n" for f in range(1, 7))
    )
    d = datasets.read(path)
    assert d.metadata.subjects == 8 and d.metadata.source == "Lab report 12"
    assert d.name == "c"
    (tmp_path / "c.meta.toml").write_text("subjects = 9\n")
    with pytest.raises(DatasetError, match="'subjects' differs between the comment lines"):
        datasets.read(path)


@pytest.mark.parametrize(
    ("suffix", "delimiter"), [(".tsv", "\t"), (".txt", " "), (".dat", ";"), (".csv", ", ")]
)
def test_delimiters(tmp_path, suffix, delimiter):
    path = tmp_path / f"d{suffix}"
    rows = [delimiter.join(["frequency_hz", "apparent_mass_kg"])]
    rows += [delimiter.join([str(f), str(60.0 + f)]) for f in range(1, 8)]
    path.write_text("\r\n".join(rows) + "\r\n")
    d = datasets.read(path)
    np.testing.assert_array_equal(d.response("apparent_mass").modulus, 60.0 + np.arange(1, 8))


def test_mat_variants_from_scipy(tmp_path):
    f = np.arange(1.0, 9.0)
    path = tmp_path / "c.mat"
    # Compressed (MATLAB -v7 style), row vectors, integer storage class.
    scipy.io.savemat(
        path,
        {
            "frequency_hz": f[None, :],
            "stht": np.full(8, 1.5),
            "apparent_mass_kg": np.arange(50, 58, dtype=np.int16),
        },
        do_compression=True,
    )
    d = datasets.read(path)
    np.testing.assert_array_equal(d.frequency_hz, f)
    np.testing.assert_array_equal(d.response("apparent_mass").modulus, np.arange(50, 58))
    assert d.name == "c"
    scipy.io.savemat(path, {"frequency_hz": f, "stht": np.ones(8), "info": {"a": 1.0}})
    with pytest.raises(DatasetError, match="variable 'info'"):
        datasets.read(path)
    scipy.io.savemat(path, {"frequency_hz": f, "stht": np.r_[1, 1, -1, np.ones(5)]})
    with pytest.raises(DatasetError, match=r"c.mat, element 3, variable 'stht': modulus -1"):
        datasets.read(path)
    scipy.io.savemat(path, {"frequency_hz": f, "stht": np.ones((8, 2))})
    with pytest.raises(DatasetError, match=r"variable 'stht'.*matrix, not a vector"):
        datasets.read(path)


@pytest.mark.parametrize(
    ("header", "suggested"),
    [
        ("Frequency_Hz,stht", "frequency_hz"),
        ("frequency_hz,apparent_mass", "apparent_mass_kg"),
        ("frequency_hz,stht_sd", "stht_std"),
        ("frequency_hz,impedance", "impedance_n_s_per_m"),
        ("frequency_hz,tr_pelvis_phase", "tr_pelvis_phase_deg"),
        ("frequency_hz,tr_head_sd", "stht_std"),
    ],
)
def test_misspelt_columns_get_the_closest_name(tmp_path, header, suggested):
    path = tmp_path / "m.csv"
    path.write_text(header + "\n1,1\n2,1\n3,1\n4,1\n5,1\n")
    with pytest.raises(DatasetError, match=f"did you mean '{suggested}'"):
        datasets.read(path)


def test_custom_segment_columns_are_accepted(tmp_path):
    # A user's own model may have any segment; only near-misses of suffixes are refused.
    path = tmp_path / "c.csv"
    path.write_text(
        "frequency_hz,tr_chest,tr_chest_std,tr_pelvis_left\n"
        + "".join(f"{f},1,0.1,1\n" for f in range(1, 6))
    )
    assert datasets.read(path).keys() == ("tr_chest", "tr_pelvis_left")


def test_files_that_are_not_there(tmp_path):
    with pytest.raises(DatasetError, match="no such file"):
        datasets.read(tmp_path / "absent.csv")
    with pytest.raises(DatasetError, match="is a directory"):
        datasets.read(tmp_path)
    with pytest.raises(DatasetError, match="cannot write '.txt'"):
        datasets.write(curve(range(1, 6), np.ones(5)), tmp_path / "out.txt")


def test_python_construction_is_validated():
    with pytest.raises(DatasetError, match=r"point 3.*repeats the one at point 2"):
        curve([1, 2, 2, 3, 4], np.ones(5))
    with pytest.raises(DatasetError, match="point 2, column 'stht_std'.*negative"):
        curve([1, 2, 3, 4, 5], np.ones(5), std=[0, -1, 0, 0, 0])
    with pytest.raises(DatasetError, match="has 4 values"):
        curve([1, 2, 3, 4, 5], np.ones(5), std=[0, 0, 0, 0])
    with pytest.raises(DatasetError, match="'stht_lower' needs 'stht_upper'"):
        curve([1, 2, 3, 4, 5], np.ones(5), lower=np.ones(5))
    r = Response("transmissibility", "head", np.ones(5))
    with pytest.raises(DatasetError, match="response 'stht' appears twice"):
        Dataset(np.arange(1.0, 6.0), (r, r))
    with pytest.raises(DatasetError, match="no segment"):
        Response("apparent_mass", "head", np.ones(5))


def test_arrays_are_read_only_copies():
    m = np.ones(5)
    d = curve([1, 2, 3, 4, 5], m)
    m[0] = 7.0
    assert d.response("stht").modulus[0] == 1.0
    with pytest.raises(ValueError):
        d.frequency_hz[0] = 3.0


def test_response_lookup_and_keys():
    f = np.arange(1.0, 6.0)
    d = Dataset(
        f,
        (
            Response("transmissibility", "head", np.ones(5)),
            Response("transmissibility", "pelvis", np.ones(5)),
            Response("impedance", None, np.ones(5)),
        ),
    )
    assert d.keys() == ("stht", "tr_pelvis", "impedance")
    assert d.response("tr_head") is d.response("stht")
    assert d.response("impedance").unit == "N s/m"
    with pytest.raises(DatasetError, match="it has: stht, tr_pelvis, impedance"):
        d.response("apparent_mass")


def test_band_keeps_the_closed_interval_and_notes_it():
    d = curve(np.arange(1.0, 21.0), np.linspace(1, 2, 20))
    b = d.band(4.0, 10.0)
    np.testing.assert_array_equal(b.frequency_hz, np.arange(4.0, 11.0))
    np.testing.assert_array_equal(b.response("stht").modulus, d.response("stht").modulus[3:10])
    assert b.history[-1] == "band 4-10 Hz: kept 7 of 20 points"
    with pytest.raises(DatasetError, match="band 4-6 Hz.*only 3 frequency point"):
        d.band(4.0, 6.0)
    with pytest.raises(DatasetError, match="empty"):
        d.band(6.0, 4.0)


def test_resample_is_exact_for_power_laws():
    # Linear interpolation in log-log space reproduces a power law and a phase linear
    # in log f exactly, up to rounding of log/exp (a few ulp, hence rtol 1e-13).
    f = np.geomspace(0.5, 20.0, 15)
    d = curve(f, 3.0 * f**-1.5, phase_deg=-30.0 * np.log(f), std=0.1 * f**-1.5)
    target = np.linspace(0.5, 20.0, 40)
    r = d.resample(target).response("stht")
    np.testing.assert_allclose(r.modulus, 3.0 * target**-1.5, rtol=1e-13)
    np.testing.assert_allclose(r.phase_deg, -30.0 * np.log(target), rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(r.std / r.modulus, 0.1 / 3.0, rtol=1e-13)
    assert "resampled to 40 points" in d.resample(target).history[-1]
    with pytest.raises(DatasetError, match="does not extrapolate"):
        d.resample(np.linspace(0.4, 20.0, 10))


def test_resample_unwraps_the_phase():
    f = np.arange(1.0, 9.0)
    phase = np.array([-150.0, -170.0, 170.0, 150.0, 130.0, 110.0, 90.0, 70.0])  # wraps at -180
    r = curve(f, np.ones(8), phase_deg=phase).resample([2.5, 3, 4, 5, 6]).response("stht")
    # Between -170 (f=2) and -190 (f=3, unwrapped) in log f, then unwrapped onwards.
    w = np.log(2.5 / 2.0) / np.log(3.0 / 2.0)
    np.testing.assert_allclose(r.phase_deg, [-170.0 - 20.0 * w, -190, -210, -230, -250], rtol=1e-14)


def test_combine_gives_mean_and_sample_std():
    f = np.arange(1.0, 6.0)
    a = Dataset(
        f, (Response("transmissibility", None, np.full(5, 1.0), np.zeros(5)),), Metadata("a")
    )
    b = Dataset(
        f, (Response("transmissibility", None, np.full(5, 2.0), np.full(5, 10.0)),), Metadata("b")
    )
    c = Dataset(
        f, (Response("transmissibility", None, np.full(5, 3.0), np.full(5, 20.0)),), Metadata("c")
    )
    g = datasets.combine([a, b, c], name="group")
    r = g.response("stht")
    np.testing.assert_array_equal(r.modulus, 2.0)
    np.testing.assert_array_equal(r.std, 1.0)  # sqrt(((1-2)^2 + 0 + (3-2)^2) / (3 - 1))
    np.testing.assert_array_equal(r.phase_deg, 10.0)
    assert g.metadata.subjects == 3 and g.name == "group"
    assert "a, b, c" in g.metadata.source
    with pytest.raises(DatasetError, match="other frequencies"):
        datasets.combine([a, curve(f + 1, np.ones(5))])
    am = Dataset(f, (Response("apparent_mass", None, np.ones(5)),))
    with pytest.raises(DatasetError, match="responses"):
        datasets.combine([a, am])
    with pytest.raises(DatasetError, match="at least two"):
        datasets.combine([a])


def test_dataframe_and_summary():
    d = datasets.load("synthetic_2dof")
    frame = d.to_dataframe()
    assert list(frame.columns) == list(d.columns())
    np.testing.assert_array_equal(frame["stht"].to_numpy(), d.response("stht").modulus)
    text = d.summary()
    for fragment in (
        "synthetic_2dof",
        "100, 0.5-20 Hz",
        "stht",
        "apparent_mass",
        "source:",
        "truth",
    ):
        assert fragment in text
    assert d.sha256() in text


def test_reading_leaves_no_warnings_for_plain_data(tmp_path):
    path = datasets.write(curve(np.arange(1.0, 8.0), np.ones(7)), tmp_path / "p.csv")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        datasets.read(path)


def _mat_element(name: str, values: np.ndarray, storage: int, dtype: str) -> bytes:
    """A MAT-5 double-class matrix element whose data is stored as ``storage`` (e.g.
    miUINT8 = 2), as MATLAB does for doubles with small integer values."""
    import struct

    def sub(kind: int, data: bytes) -> bytes:
        return struct.pack("<II", kind, len(data)) + data + b"\0" * (-len(data) % 8)

    body = sub(6, struct.pack("<II", 6, 0))  # array flags: class 6 = double
    body += sub(5, struct.pack("<ii", values.size, 1))  # dimensions (F, 1)
    body += sub(1, name.encode())
    body += sub(storage, values.astype(dtype).tobytes())
    return struct.pack("<II", 14, len(body)) + body


def test_mat_doubles_stored_as_small_integers(tmp_path):
    header = b"MATLAB 5.0 MAT-file, written by hand for a test".ljust(124) + b"\0\x01IM"
    f = np.arange(1, 9)
    data = header + _mat_element("frequency_hz", f, 2, "u1")
    data += _mat_element("apparent_mass_kg", 60 - f, 3, "<i2")
    path = tmp_path / "matlab.mat"
    path.write_bytes(data)
    d = datasets.read(path)
    np.testing.assert_array_equal(d.frequency_hz, f)
    np.testing.assert_array_equal(d.response("apparent_mass").modulus, 60 - f)
    path.write_bytes(data[:-3])  # a cut-off last element
    with pytest.raises(DatasetError, match="damaged or unsupported MATLAB .mat file"):
        datasets.read(path)
