"""Synthetic data: exact responses at zero noise, the documented noise statistics, the
truth in the metadata, and the ``seatfit synth`` / ``datasets`` / ``inspect`` commands."""

from __future__ import annotations

import json

import numpy as np
import pytest

from seatfit import DatasetError, ModelError, datasets, models
from seatfit.cli import main

GRID = np.linspace(0.5, 20.0, 30)


@pytest.fixture(scope="module")
def model():
    return models.load("4dof")


def test_zero_noise_gives_the_exact_responses(model):
    d = datasets.synthesize(
        model, None, GRID, responses=("stht", "tr_pelvis", "impedance"), noise=0
    )
    theta = model.default_parameters()
    h = model.response(theta, GRID, "transmissibility")
    z = model.response(theta, GRID, "impedance")
    # noise 0: exp(0) = 1 and h * exp(0j) = h, so the values are bit-identical.
    np.testing.assert_array_equal(d.response("stht").modulus, np.abs(h[:, 3]))
    np.testing.assert_array_equal(d.response("stht").phase_deg, np.degrees(np.angle(h[:, 3])))
    np.testing.assert_array_equal(d.response("tr_pelvis").modulus, np.abs(h[:, 0]))
    np.testing.assert_array_equal(d.response("impedance").modulus, np.abs(z))
    assert all(r.std is None for r in d.responses)


def test_noise_follows_the_documented_model(model):
    f = np.linspace(0.5, 20.0, 4000)
    noise = 0.05
    d = datasets.synthesize(model, None, f, responses=("stht",), noise=noise, seed=11)
    h = model.response(model.default_parameters(), f, "transmissibility")[:, 3]
    r = d.response("stht")
    z_modulus = np.log(r.modulus / np.abs(h)) / noise
    dphi = np.angle(np.exp(1j * np.radians(r.phase_deg - np.degrees(np.angle(h)))))
    z_phase = dphi / noise
    # Standard normal draws, N = 4000: 5-sigma bounds on the sample mean (5/sqrt(N)),
    # on the sample std (5/sqrt(2N)) and on the correlation (5/sqrt(N)).
    bound = 5 / np.sqrt(f.size)
    for z in (z_modulus, z_phase):
        assert abs(z.mean()) < bound
        assert abs(z.std() - 1) < 5 / np.sqrt(2 * f.size)
    assert abs(np.corrcoef(z_modulus, z_phase)[0, 1]) < bound
    np.testing.assert_allclose(r.std, noise * np.abs(h), rtol=1e-15)


def test_seed_and_truth(model):
    a = datasets.synthesize(model, None, GRID, seed=3)
    b = datasets.synthesize(model, None, GRID, seed=3)
    c = datasets.synthesize(model, None, GRID, seed=4)
    assert a.sha256() == b.sha256() != c.sha256()
    truth = a.metadata.truth
    assert a.metadata.synthetic and truth["model"] == "4dof"
    assert truth["parameters"] == model.default_parameters()
    assert truth["noise"] == 0.03 and truth["seed"] == 3
    assert "exp(noise (e1 + j e2))" in truth["generator"]
    assert a.keys() == ("stht", "apparent_mass")
    np.testing.assert_array_equal(
        datasets.synthesize(model).frequency_hz, np.linspace(0.5, 20, 200)
    )


def test_bad_requests(model):
    with pytest.raises(DatasetError, match="noise must be"):
        datasets.synthesize(model, None, GRID, noise=-0.1)
    with pytest.raises(DatasetError, match="unknown response 'sthtt'"):
        datasets.synthesize(model, None, GRID, responses=("sthtt",))
    with pytest.raises(ModelError, match="no segment 'nose'"):
        datasets.synthesize(model, None, GRID, responses=("tr_nose",))
    with pytest.raises(ModelError, match="needs a value"):
        datasets.synthesize(model, {"m_head": 4.0}, GRID)
    with pytest.raises(DatasetError, match="seed"):
        datasets.synthesize(model, None, GRID, seed=1.5)


def test_synth_command_round_trip(tmp_path, model, capsys):
    out = tmp_path / "s.csv"
    code = main(
        ["synth", "4dof", "--set", "m_head=5", "--noise", "0", "--points", "30", "--out", str(out)]
    )
    assert code == 0 and "wrote" in capsys.readouterr().out
    d = datasets.read(out)
    expected = model.parameters(overrides={"m_head": 5.0})
    assert d.metadata.truth["parameters"] == expected
    assert d.metadata.truth["noise"] == 0.0 and d.metadata.truth["seed"] == 0
    h = model.response(expected, d.frequency_hz, "transmissibility")[:, 3]
    am = model.response(expected, d.frequency_hz, "apparent_mass")
    # CSV floats are shortest-repr, so the re-read values are the exact responses.
    np.testing.assert_array_equal(d.response("stht").modulus, np.abs(h))
    np.testing.assert_array_equal(d.response("apparent_mass").modulus, np.abs(am))


def test_synth_command_matches_python(tmp_path, model):
    out = tmp_path / "s.mat"
    argv = ["synth", "4dof", "--preset", "wan_schimmels_1995", "--seed", "7", "--noise", "0.02"]
    argv += ["--fmin", "1", "--fmax", "15", "--points", "30", "--responses", "stht,impedance"]
    assert main([*argv, "--out", str(out)]) == 0
    d = datasets.read(out)
    values = model.parameters("wan_schimmels_1995")
    same = datasets.synthesize(
        model, values, np.linspace(1, 15, 30), responses=("stht", "impedance"), noise=0.02, seed=7
    )
    assert d.sha256() == same.sha256()
    assert d.metadata.truth["parameters"] == values


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--responses", ","], "--responses is empty"),
        (["--noise", "-1"], "noise must be a finite number >= 0"),
        (["--points", "3"], "--points must be at least 5"),
        (["--set", "m_nose=3"], "no parameter 'm_nose'"),
    ],
)
def test_synth_command_errors(tmp_path, capsys, argv, message):
    out = tmp_path / "s.csv"
    assert main(["synth", "4dof", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("seatfit: error: ") and message in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_datasets_command(capsys):
    assert main(["datasets", "--json"]) == 0
    entries = json.loads(capsys.readouterr().out)
    assert [e["name"] for e in entries] == list(datasets.available())
    demo = entries[0]
    assert demo["points"] == 79 and demo["fmin_hz"] == 0.5 and demo["fmax_hz"] == 20.0
    assert demo["synthetic"] is True and demo["subjects"] == 12
    assert main(["datasets"]) == 0
    text = capsys.readouterr().out
    assert all(name in text for name in datasets.available())


def test_inspect_command(tmp_path, capsys):
    assert main(["inspect", "demo"]) == 0
    out = capsys.readouterr().out
    assert "name:       demo" in out and "points:     79, 0.5-20 Hz" in out
    path = tmp_path / "rad.csv"
    path.write_text("frequency_hz,stht\n" + "".join(f"{f},1\n" for f in (10, 50, 90, 130, 150)))
    assert main(["inspect", str(path)]) == 0
    captured = capsys.readouterr()
    assert captured.err.startswith("seatfit: warning: ") and "rad/s" in captured.err
