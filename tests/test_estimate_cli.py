"""``seatfit estimate`` end to end: files in, dataset out; every bad input one line and
exit status 2 with the input untouched; the plate mass; recordings -> estimate -> fit
recovers the generating 4dof parameters."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from recording_sim import recording, write_csv

from seatfit import datasets, models
from seatfit.cli import main
from seatfit.fitting import FitResult

PLATE_KG = 10.0


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> Path:
    """A 40 s, 200 Hz 2dof recording with a 10 kg plate under the force cell: 19
    averages at 0.25 Hz."""
    folder = tmp_path_factory.mktemp("recordings")
    rec = recording("2dof", 40.0, 11, output_noise=0.2, platform_mass_kg=PLATE_KG)
    write_csv(folder / "good.csv", rec)
    return folder / "good.csv"


def _digest(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir()}


def _lines(good: Path) -> list[str]:
    return good.read_text().splitlines()


def _run(args, capsys) -> tuple[int, str, str]:
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _bad_csv(good: Path, folder: Path, case: str) -> tuple[Path, list[str]]:
    """A broken copy of the good recording and the extra options of the case."""
    lines = _lines(good)
    header, rows = lines[0], lines[1:]
    options = ["--platform-mass", str(PLATE_KG)]
    col = header.split(",").index("head_acceleration_m_s2")

    def set_cell(row: int, value: str) -> None:
        cells = rows[row].split(",")
        cells[col] = value
        rows[row] = ",".join(cells)

    if case == "unequal_lengths":
        rows[3000] = ",".join(rows[3000].split(",")[:-1])
    elif case == "non_uniform_time":
        del rows[4000]
    elif case == "non_increasing_time":
        rows[100], rows[101] = rows[101], rows[100]
    elif case == "nan":
        set_cell(2500, "nan")
    elif case == "inf":
        set_cell(2500, "inf")
    elif case == "dead_channel":
        for i in range(len(rows)):
            set_cell(i, "0.0")
    elif case == "nyquist":
        options += ["--fmax", "120"]
    elif case == "too_short":
        rows = rows[:2000]  # 10 s: 4 averages of 4 s at 0.25 Hz
    elif case == "missing_input":
        header = header.replace("seat_acceleration_m_s2", "seat_accel")
    elif case == "unknown_part":
        header = header.replace("head_acceleration", "hed_acceleration")
    elif case == "no_time_no_rate":
        header = header.replace("time_s", "t")
    path = folder / f"{case}.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    return path, options


BAD = (
    ("unequal_lengths", "cells"),
    ("non_uniform_time", "not uniformly sampled"),
    ("non_increasing_time", "not increasing"),
    ("nan", "non-finite"),
    ("inf", "non-finite"),
    ("dead_channel", "dead channel"),
    ("nyquist", "Nyquist"),
    ("too_short", "too short"),
    ("missing_input", "unknown column 'seat_accel'"),
    ("unknown_part", "did you mean 'head_acceleration_m_s2'"),
    ("no_time_no_rate", "unknown column 't'"),
)


@pytest.mark.parametrize(("case", "message"), BAD)
def test_bad_input_is_one_line_exit_2_and_untouched(good, tmp_path, capsys, case, message):
    inputs = tmp_path / "in"
    inputs.mkdir()
    path, options = _bad_csv(good, inputs, case)
    before = _digest(inputs)
    out = tmp_path / "out" / "est.csv"
    code, stdout, stderr = _run(["estimate", str(path), "--out", str(out), *options], capsys)
    assert code == 2
    lines = stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("seatfit: error: "), stderr
    assert message in lines[0], lines[0]
    assert "Traceback" not in stderr and stdout == ""
    assert _digest(inputs) == before
    assert not (tmp_path / "out").exists()


def _mat(good: Path, path: Path, cut: int = 0) -> datasets.Recording:
    """The good recording's seat and head channels as a .mat file (the head ``cut``
    samples short), with the sample rate as a variable."""
    rec = datasets.read_recording(good)
    head = rec.accelerations_m_s2["head"]
    scipy.io.savemat(
        path,
        {
            "sample_rate_hz": rec.sample_rate_hz,
            "seat_acceleration_m_s2": rec.seat_acceleration_m_s2,
            "head_acceleration_m_s2": head[: head.size - cut],
        },
    )
    return rec


def test_mat_channels_of_unequal_length(good, tmp_path, capsys):
    path = tmp_path / "rec.mat"
    _mat(good, path, cut=5)
    before = path.read_bytes()
    code, _, stderr = _run(["estimate", str(path), "--out", str(tmp_path / "e.csv")], capsys)
    assert code == 2 and len(stderr.splitlines()) == 1
    assert "different lengths" in stderr and path.read_bytes() == before


def test_mat_recording_reads_like_its_csv(good, tmp_path):
    path = tmp_path / "rec.mat"
    rec = _mat(good, path)
    a = datasets.estimate(path)
    b = datasets.estimate(
        datasets.Recording(
            rec.sample_rate_hz, rec.seat_acceleration_m_s2, {"head": rec.accelerations_m_s2["head"]}
        )
    )
    np.testing.assert_array_equal(a.response("stht").modulus, b.response("stht").modulus)


def test_output_never_overwrites_an_input(good, tmp_path, capsys):
    copy = tmp_path / "rec.csv"
    copy.write_bytes(good.read_bytes())
    before = copy.read_bytes()
    code, _, stderr = _run(["estimate", str(copy), "--out", str(copy)], capsys)
    assert code == 2 and "overwrite an input" in stderr and copy.read_bytes() == before


def test_clipping_and_uncancelled_plate_are_warnings(good, tmp_path, capsys):
    lines = _lines(good)
    names = lines[0].split(",")
    table = np.array([[float(v) for v in row.split(",")] for row in lines[1:]])
    col = names.index("head_acceleration_m_s2")
    top = np.quantile(table[:, col], 0.995)
    table[:, col] = np.minimum(table[:, col], top)  # a flat top: 40 samples at the maximum
    path = tmp_path / "clipped.csv"
    path.write_text(
        "\n".join([lines[0], *(",".join(f"{v:.10g}" for v in row) for row in table)]) + "\n"
    )
    before = path.read_bytes()
    out = tmp_path / "est.csv"
    code, _, stderr = _run(["estimate", str(path), "--out", str(out)], capsys)
    assert code == 0 and out.is_file() and path.read_bytes() == before
    warnings = stderr.splitlines()
    assert len(warnings) == 2 and all(w.startswith("seatfit: warning: ") for w in warnings)
    assert "clipped" in warnings[0] and "head_acceleration_m_s2" in warnings[0]
    assert "not cancelled" in warnings[1]


def test_platform_mass_is_cancelled(tmp_path, capsys):
    total_kg = sum(models.load("2dof").default_parameters()[n] for n in ("m_head", "m_main_body"))
    rec = recording("2dof", 60.0, 12, output_noise=0.05, platform_mass_kg=PLATE_KG)
    write_csv(tmp_path / "rec.csv", rec)
    low = {}
    for label, options in (("cancelled", ["--platform-mass", str(PLATE_KG)]), ("not", [])):
        out = tmp_path / f"{label}.csv"
        code, _, _ = _run(
            ["estimate", str(tmp_path / "rec.csv"), "--out", str(out), *options], capsys
        )
        assert code == 0
        d = datasets.read(out)
        am = d.response("apparent_mass")
        # At 0.5 Hz, the lowest bin, the 2dof apparent mass is 1.0 % above its static
        # value (60.62 kg of 60); the estimate's random error there is a few 0.1 %.
        assert d.frequency_hz[0] == 0.5 and am.std[0] < 0.005 * am.modulus[0]
        low[label] = float(am.modulus[0])
    assert abs(low["cancelled"] / total_kg - 1) < 0.02, low
    assert abs(low["not"] / (total_kg + PLATE_KG) - 1) < 0.02, low


def test_several_recordings_mean_each_and_plot(tmp_path, capsys):
    folder = tmp_path / "in"
    folder.mkdir()
    for i in range(3):
        rec = recording("2dof", 20.0, 30 + i, output_noise=0.2, force=False)
        write_csv(folder / f"s{i}.csv", rec, time_column=i != 2)
    files = sorted(str(p) for p in folder.iterdir())
    before = _digest(folder)
    code, _, _ = _run(
        [
            "estimate",
            *files,
            "--out",
            str(tmp_path / "mean.csv"),
            "--resolution",
            "0.5",
            "--coherence-min",
            "0.5",
            "--plot",
            str(tmp_path / "mean.png"),
        ],
        capsys,
    )
    assert code == 0 and (tmp_path / "mean.png").stat().st_size > 10_000
    mean = datasets.read(tmp_path / "mean.csv")
    assert mean.metadata.subjects == 3 and mean.name == "mean"
    assert set(mean.metadata.extra["estimate"]["coherence"]) == {"s0", "s1", "s2"}
    code, _, _ = _run(
        [
            "estimate",
            *files,
            "--each",
            "--out",
            str(tmp_path / "each"),
            "--resolution",
            "0.5",
            "--coherence-min",
            "0.5",
        ],
        capsys,
    )
    each = [datasets.read(tmp_path / "each" / f"s{i}.csv") for i in range(3)]
    assert code == 0 and _digest(folder) == before
    # Masking drops a frequency for every recording when one is below the threshold
    # (the head's coherence falls where its response does, above ~16 Hz here), so the
    # mean is point by point the mean of the per-recording curves.
    assert mean.frequency_hz.size < 40 and any("dropped" in h for h in mean.history)
    assert np.array_equal(mean.frequency_hz, each[0].frequency_hz)
    np.testing.assert_allclose(
        mean.response("stht").modulus,
        np.mean([d.response("stht").modulus for d in each], axis=0),
        rtol=1e-12,
    )
    for d in each:
        assert "estimated by H1" in d.metadata.notes and d.response("stht").std is not None


def test_recordings_to_fit_recover_the_4dof_parameters(tmp_path, capsys):
    model = models.load("4dof")
    truth = model.default_parameters()
    rec = recording(model, 90.0, 21, output_noise=0.3, platform_mass_kg=PLATE_KG)
    write_csv(tmp_path / "rec.csv", rec)
    code, _, _ = _run(
        [
            "estimate",
            str(tmp_path / "rec.csv"),
            "--out",
            str(tmp_path / "est.csv"),
            "--platform-mass",
            str(PLATE_KG),
        ],
        capsys,
    )
    assert code == 0
    keys = ["stht", *(f"tr_{s}" for s in model.segments if s != "head"), "apparent_mass"]
    code, _, _ = _run(
        [
            "fit",
            str(tmp_path / "est.csv"),
            "4dof",
            "--starts",
            "2",
            "--response",
            ",".join(keys),
            "--out",
            str(tmp_path / "fit"),
        ],
        capsys,
    )
    assert code == 0
    result = FitResult.load(tmp_path / "fit" / "fit.json")
    determined = [e for e in result.estimates if e.vary and not e.flagged]
    # Every segment and the apparent mass observed: all 12 parameters are determined.
    assert len(determined) == len(model.parameter_names)
    misses = [e.name for e in determined if not e.lower95 <= truth[e.name] <= e.upper95]
    # 95 % intervals of 12 parameters: one miss is a 46 % event, two 12 %, as in the
    # fitting recovery test allow one.
    assert len(misses) <= 1, (misses, result.report())
    # Weighted by the estimated random error, the residuals are noise-sized.
    assert 0.7 < result.criteria.reduced_chi_square < 1.3


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--resolution", "50"], "segments of 4 samples"),
        (["--overlap", "1.5"], "--overlap must be a fraction"),
        (["--window", "nonsense"], "unknown window 'nonsense'"),
        (["--fmin", "5", "--fmax", "2"], "is empty or not positive"),
        (["--coherence-min", "1.2"], "--coherence-min must be in [0, 1)"),
        (["--platform-mass", "-3"], "--platform-mass must be a mass >= 0"),
        (["--estimator", "h3"], "invalid choice: 'h3'"),
        (["--plot", "never.xyz"], "cannot tell the figure format from the name 'never.xyz'"),
    ],
)
def test_bad_options_are_one_line(good, tmp_path, capsys, options, message):
    before = good.read_bytes()
    out = tmp_path / "est.csv"
    try:
        code = main(["estimate", str(good), "--out", str(out), *options])
    except SystemExit as exc:  # argparse's own errors (a choice), also one line
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and message in err, err
    assert good.read_bytes() == before and not out.exists()


@pytest.mark.parametrize("each", [False, True])
def test_a_recording_given_twice_is_one_line(good, tmp_path, capsys, each):
    # The same path twice, or a copy of it: averaged as two recordings, the SD between
    # them would be 0 at every frequency.
    copy = tmp_path / "copy.csv"
    copy.write_bytes(good.read_bytes())
    out = tmp_path / ("each" if each else "est.csv")
    for second in (good, copy):
        argv = ["estimate", str(good), str(second), "--out", str(out)]
        code, _, err = _run([*argv, *(["--each"] if each else [])], capsys)
        assert code == 2 and len(err.splitlines()) == 1, err
        assert f"{second}: holds the same seat acceleration as '{good}'" in err
        assert not out.exists()


def test_an_each_folder_that_is_a_file_is_one_line_before_reading(tmp_path, capsys):
    taken = tmp_path / "notes"
    taken.write_text("keep me\n")
    # The recording does not exist: the folder is refused first, before any is read.
    argv = ["estimate", str(tmp_path / "absent.csv"), "--each", "--out", str(taken)]
    code, _, err = _run(argv, capsys)
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"seatfit: error: {taken}: is a file, not a folder;")
    assert taken.read_text() == "keep me\n"


def test_an_out_file_under_a_file_is_one_line_before_reading(tmp_path, capsys):
    taken = tmp_path / "notes"
    taken.write_text("keep me\n")
    # The recording does not exist: the output is refused first, before any is read.
    argv = ["estimate", str(tmp_path / "absent.csv"), "--out", str(taken / "est.csv")]
    code, _, err = _run(argv, capsys)
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"seatfit: error: {taken / 'est.csv'}: cannot make its folder:")
    assert taken.read_text() == "keep me\n"
