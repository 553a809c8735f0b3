"""The model commands of the CLI, run as a user runs them: in a subprocess."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from seatfit import models

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def command(*args):
    return [sys.executable, "-m", "seatfit.cli", *map(str, args)]


def seatfit(*args):
    return subprocess.run(command(*args), capture_output=True, text=True, timeout=300)


def seatfit_concurrently(argvs):
    """Run several commands at once (each spends ~1 s importing JAX; the CPUs overlap)."""
    running = [
        subprocess.Popen(command(*a), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for a in argvs
    ]
    done = []
    for process, argv in zip(running, argvs, strict=True):
        stdout, stderr = process.communicate(timeout=300)
        done.append(subprocess.CompletedProcess(argv, process.returncode, stdout, stderr))
    return done


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def test_models_json_follows_the_documented_schema():
    done = seatfit("models", "--json")
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout)
    assert document["schema_version"] == 1
    assert [m["name"] for m in document["models"]] == list(models.available())
    for entry in document["models"]:
        model = models.load(entry["name"])
        defaults = model.default_parameters()
        assert entry["dof"] == model.dof and entry["segments"] == list(model.segments)
        assert [tuple(entry["regions"][s]) for s in model.segments] == list(model.segment_regions)
        assert entry["title"] == model.title
        assert [(lk["lower"], lk["upper"]) for lk in entry["links"]] == [
            (lk.lower, lk.upper) for lk in model.links
        ]
        assert [p["name"] for p in entry["parameters"]] == list(model.parameter_names)
        for p in entry["parameters"]:
            assert p["unit"] == model.parameter_units[p["name"]]
            assert p["default"] == defaults[p["name"]]
        assert entry["default_total_mass_kg"] == pytest.approx(60.0, rel=1e-12)
        assert [p["name"] for p in entry["presets"]] == list(model.presets)
        for p in entry["presets"]:
            preset = model.presets[p["name"]]
            assert (p["source"], p["checked"], p["values"]) == (
                preset.source,
                preset.checked,
                dict(preset.values),
            )


def test_models_text_lists_every_model():
    done = seatfit("models")
    assert done.returncode == 0, done.stderr
    for name in models.available():
        assert f"{name}: " in done.stdout
    assert "wan_schimmels_1995 (not checked" in done.stdout


def test_simulate_writes_the_documented_columns(tmp_path):
    out, plot = tmp_path / "sim.csv", tmp_path / "sim.png"
    done = seatfit(
        "simulate", "4dof", "--preset", "wan_schimmels_1995", "--set", "m_head=4.5",
        "--fmin", "1", "--fmax", "15", "--points", "8", "--out", out, "--plot", plot,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    header, table = read_csv(out)
    model = models.load("4dof")
    expected = ["frequency_hz"]
    for segment in model.segments:
        expected += [f"tr_{segment}", f"tr_{segment}_phase_deg"]
    expected += ["apparent_mass_kg", "apparent_mass_phase_deg"]
    assert header == expected and "tr_head" in header
    frequency_hz = np.linspace(1.0, 15.0, 8)
    np.testing.assert_array_equal(table[:, 0], frequency_hz)

    params = model.parameters("wan_schimmels_1995", overrides={"m_head": 4.5})
    h = model.response(params, frequency_hz, "transmissibility")
    am = model.response(params, frequency_hz, "apparent_mass")
    # The CSV holds each float's shortest repr (exact round trip); the subprocess ran the
    # same compiled code, so only the last bit could differ.
    for i, segment in enumerate(model.segments):
        column = header.index(f"tr_{segment}")
        np.testing.assert_allclose(table[:, column], np.abs(h[:, i]), rtol=1e-14)
        np.testing.assert_allclose(
            table[:, column + 1], np.degrees(np.angle(h[:, i])), rtol=0, atol=1e-11
        )
    np.testing.assert_allclose(table[:, -2], np.abs(am), rtol=1e-14)
    np.testing.assert_allclose(table[:, -1], np.degrees(np.angle(am)), rtol=0, atol=1e-11)
    assert plot.read_bytes().startswith(PNG_SIGNATURE)


def test_simulate_accepts_a_model_file(tmp_path):
    out = tmp_path / "user.csv"
    model = models.load("2dof")
    done = seatfit("simulate", model.path, "--points", "3", "--out", out)
    assert done.returncode == 0, done.stderr
    header, table = read_csv(out)
    assert header[:3] == ["frequency_hz", "tr_head", "tr_head_phase_deg"]
    assert table.shape == (3, 1 + 2 * model.dof + 2)


@pytest.fixture(scope="module")
def drawings(tmp_path_factory):
    folder = tmp_path_factory.mktemp("draw")
    names = models.available()
    runs = seatfit_concurrently([("draw", n, "--out", folder / f"{n}.png") for n in names])
    return folder, dict(zip(names, runs, strict=True))


@pytest.mark.parametrize("name", models.available())
def test_draw_renders_each_model(drawings, name):
    folder, runs = drawings
    assert runs[name].returncode == 0, runs[name].stderr
    data = (folder / f"{name}.png").read_bytes()
    assert data.startswith(PNG_SIGNATURE)
    assert len(data) > 10_000  # a drawing, not an empty canvas


def test_draw_leaves_only_the_figures(drawings):
    folder, runs = drawings
    assert sorted(p.name for p in folder.iterdir()) == sorted(f"{n}.png" for n in runs)


BROKEN_MODEL = 'name = "x"\nreference_total_mass_kg = 60.0\nsegments = []\n'
BAD_INPUT = {
    "unknown model": (["simulate", "5dof"], "unknown model '5dof'"),
    "unknown parameter": (["simulate", "4dof", "--set", "m_hed=5"], "did you mean 'm_head'"),
    "zero value": (["simulate", "4dof", "--set", "m_head=0"], "must be a positive"),
    "negative value": (["simulate", "4dof", "--set", "k_seat_pelvis=-1e4"], "must be a positive"),
    "fmin >= fmax": (["simulate", "4dof", "--fmin", "20", "--fmax", "5"], "must be below --fmax"),
    "too few points": (["simulate", "4dof", "--points", "1"], "--points must be at least"),
    "unknown preset": (["simulate", "4dof", "--preset", "nope"], "no preset 'nope'"),
    "figure format": (["simulate", "4dof", "--plot", "{tmp}/fig.xyz"], "figure format"),
    "broken model file": (["simulate", "{tmp}/broken.toml"], "broken.toml"),
    "draw unknown model": (["draw", "5dof"], "unknown model '5dof'"),
}


@pytest.fixture(scope="module")
def bad_input_runs(tmp_path_factory):
    """Every BAD_INPUT case, each in its own folder, run concurrently."""
    folders, argvs = {}, []
    for case, (argv, _) in BAD_INPUT.items():
        folder = folders[case] = tmp_path_factory.mktemp("bad")
        (folder / "broken.toml").write_text(BROKEN_MODEL)
        argv = [a.format(tmp=folder) for a in argv]
        suffix = ".png" if argv[0] == "draw" else ".csv"
        argvs.append([*argv, "--out", folder / f"out{suffix}"])
    runs = seatfit_concurrently(argvs)
    return {case: (folders[case], run) for case, run in zip(BAD_INPUT, runs, strict=True)}


@pytest.mark.parametrize("case", BAD_INPUT)
def test_bad_input_is_one_line_and_exit_2(bad_input_runs, case):
    folder, done = bad_input_runs[case]
    expected = BAD_INPUT[case][1]
    assert done.returncode == 2, (done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seatfit: error: "), done.stderr
    assert expected in lines[0], lines[0]
    assert "Traceback" not in done.stderr and done.stdout == ""
    assert sorted(p.name for p in folder.iterdir()) == ["broken.toml"]  # nothing written


def test_missing_option_is_one_line_and_exit_2():
    done = seatfit("simulate", "4dof")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--out" in lines[0] and lines[0].startswith("seatfit: error: ")
