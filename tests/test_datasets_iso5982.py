"""The bundled ISO 5982:2001 mean seat-to-head curve: the values the issue quotes, its
provenance, and that it validates and ranks like any other dataset."""

from __future__ import annotations

import json

import numpy as np

from seatfit import datasets
from seatfit.datasets._iso5982 import iso5982_stht

NAME = "iso5982_stht_mean"


def test_rational_function_gives_the_quoted_values():
    # The issue (from the public implementation): 1.000 at 0 Hz, 1.472 at 4 Hz, 1.465 at
    # 5 Hz, 0.495 at 20 Hz. H(0) = K B1 B2 B3 / (D1 D2 D3 D4) = 1.000198, so 1e-3 holds.
    modulus = np.abs(iso5982_stht([0.0, 4.0, 5.0, 20.0]))
    np.testing.assert_allclose(modulus, [1.000, 1.472, 1.465, 0.495], atol=1e-3)
    # The standard's Table 3 quotes 1.45 and 1.47; the transcription agrees within 0.05.
    np.testing.assert_allclose(modulus[1:3], [1.45, 1.47], atol=0.05)


def test_bundled_curve_is_the_function_on_a_quarter_hertz_grid():
    d = datasets.load(NAME)
    np.testing.assert_array_equal(d.frequency_hz, np.arange(0.5, 20.01, 0.25))
    h = iso5982_stht(d.frequency_hz)
    r = d.response("stht")
    # Stored to 9 significant digits: 5e-9 relative (modulus), 5e-9 of |phase| degrees.
    np.testing.assert_allclose(r.modulus, np.abs(h), rtol=6e-9)
    np.testing.assert_allclose(r.phase_deg, np.degrees(np.angle(h)), rtol=6e-9, atol=1e-12)
    i4, i5 = np.searchsorted(d.frequency_hz, [4.0, 5.0])
    assert abs(r.modulus[i4] - 1.472) < 1e-3 and abs(r.modulus[i5] - 1.465) < 1e-3
    # A lag: the phase is negative over the band (seat-to-head lags the seat).
    assert np.all(r.phase_deg < 0) and r.std is None


def test_metadata_says_what_the_curve_is():
    d = datasets.load(NAME)
    m = d.metadata
    assert m.synthetic is False and m.truth is None
    assert "ISO 5982:2001" in m.source and "Annex C" in m.source
    assert "no backrest" in m.posture and "1-5 m/s^2" in m.excitation
    assert "49-93 kg" in m.extra["population"]
    assert m.extra["checked_against_standard_text"] is False
    assert "NOT checked against the standard's text" in m.notes
    assert m.extra["coefficients"] == {
        "K": 275.0,
        "A": [13.16, 4.24, 3.62],
        "B": [149.65, 38.0, 9.83],
        "C": [28.21, 10.69, 3.67, 3.78],
        "D": [324.0, 121.0, 30.25, 12.96],
    }


def test_reads_back_from_its_file_and_validates(tmp_path):
    d = datasets.load(NAME)
    copy = datasets.read(datasets.LIBRARY / f"{NAME}.csv")
    assert copy.sha256() == d.sha256()
    written = datasets.write(d, tmp_path / f"{NAME}.csv")
    assert datasets.read(written).sha256() == d.sha256()


def test_ranks(tmp_path, capsys):
    from seatfit.cli import main

    out = tmp_path / "rank"
    code = main(
        [
            "rank",
            NAME,
            "--models",
            "2dof",
            "--starts",
            "2",
            "--holdout-bands",
            "2",
            "--workers",
            "1",
            "--out",
            str(out),
        ]
    )
    capsys.readouterr()
    assert code == 0 and (out / "report.html").is_file()
    ranking = json.loads((out / "ranking.json").read_text())
    assert ranking["dataset"]["name"] == NAME and ranking["dataset"]["synthetic"] is False
    assert [r["model"] for r in ranking["rows"]] == ["2dof"]
    # Fitted, the model follows the curve far better than its mean does.
    assert all(r["fit_percent"] > 50 for r in ranking["rows"])
