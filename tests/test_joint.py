"""Joint fits with shared parameters: one 4 DOF subject at three vibration magnitudes.

Data generated two ways, seat-to-head transmissibility and apparent mass at 50
frequencies with 1 % noise: (a) one subject, so the masses are common, with the
stiffnesses scaled by 1.25, 1 and 0.8 (softening as the magnitude rises); (b) the same
stiffnesses but the masses scaled by 0.8, 1 and 1.25 too, as if three people had been
measured. The joint fit shares the masses (``--shared 'm_*'``). On (a) it recovers
the truth within its intervals and AICc prefers it to three separate fits; on (b)
AICc prefers the separate fits.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from seatfit import datasets, models
from seatfit._errors import FitError
from seatfit.cli import main
from seatfit.fitting import FitResult, fit, joint_fit, separate_criteria

RESPONSES = ("stht", "apparent_mass")
#: One search round of 4 starts (budget = STARTS): the data are the model's own, so the
#: design's starts reach the truth's basin; later rounds' hops wander along the shared
#: masses' flat valley without converging (see the search's notes on issue 12).
STARTS = 4
STIFFNESS = (1.25, 1.0, 0.8)


def magnitudes(mass_factors, folder):
    model = models.load("4dof")
    center = model.default_parameters()
    frequency_hz = np.linspace(0.5, 20.0, 50)
    paths, truths = [], []
    for i, (mass, stiffness) in enumerate(zip(mass_factors, STIFFNESS, strict=True)):
        factor = {"m": mass, "k": stiffness, "c": 1.0}
        values = {n: v * factor[n[0]] for n, v in center.items()}
        d = datasets.synthesize(
            model, values, frequency_hz, responses=RESPONSES, noise=0.01, seed=40 + i,
            name=f"mag{i + 1}",
        )  # fmt: skip
        paths.append(str(datasets.write(d, folder / f"mag{i + 1}.csv")))
        truths.append(values)
    return paths, truths


@pytest.fixture(scope="module")
def one_subject(tmp_path_factory):
    """The joint fit of data (a) by ``seatfit fit DATA1 DATA2 DATA3 4dof --shared 'm_*'``."""
    paths, truths = magnitudes((1.0, 1.0, 1.0), tmp_path_factory.mktemp("one"))
    out = tmp_path_factory.mktemp("joint") / "out"
    argv = ["fit", *paths, "4dof", "--shared", "m_*", "--response", ",".join(RESPONSES),
            "--starts", str(STARTS), "--budget", str(STARTS), "--out", str(out)]  # fmt: skip
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(argv) == 0
    return paths, truths, FitResult.load(out / "fit.json"), out, printed.getvalue()


def truth_of(name: str, truths) -> float:
    base, _, label = name.partition("[")
    return truths[int(label[3]) - 1 if label else 0][base]


def test_joint_fit_recovers_the_truth(one_subject):
    _, truths, result, _, _ = one_subject
    assert result.success
    names = [e.name for e in result.estimates]
    assert names[:4] == ["m_pelvis", "m_lower_torso", "m_upper_torso", "m_head"]
    assert len(names) == 4 + 8 * 3 and result.criteria.free_parameters == 28
    free = [e for e in result.estimates if e.vary]
    dof = result.criteria.points - len(free)
    # 28 intervals of 95 % each miss one or two by chance (binomial mean 1.4, P(> 5) =
    # 0.006); all of them hold the truth with probability 0.95 when each is widened to
    # the family's level (Bonferroni, 0.05 / 28), in log space as they were computed.
    widen = scipy.stats.t.ppf(1 - 0.025 / len(free), dof) / scipy.stats.t.ppf(0.975, dof)
    misses = 0
    for e in free:
        truth = truth_of(e.name, truths)
        misses += not (e.lower95 <= truth <= e.upper95)
        lower = e.value * (e.lower95 / e.value) ** widen
        upper = e.value * (e.upper95 / e.value) ** widen
        assert lower <= truth <= upper, (e.name, lower, truth, upper)
    assert misses <= 5


def test_per_dataset_and_joint_criteria(one_subject):
    _, _, result, _, _ = one_subject
    parts = result.extra["joint"]["datasets"]
    assert [p["label"] for p in parts] == ["mag1", "mag2", "mag3"]
    assert result.extra["joint"]["shared"] == [
        "m_pelvis",
        "m_lower_torso",
        "m_upper_torso",
        "m_head",
    ]
    assert sum(p["points"] for p in parts) == result.criteria.points == 3 * 2 * 50
    assert sum(p["chi_square"] for p in parts) == pytest.approx(
        result.criteria.chi_square, rel=1e-9
    )
    assert all(p["free_parameters"] == 12 for p in parts)
    # Goodness of fit of every dataset's every curve.
    assert [g.response for g in result.goodness] == [
        f"{key}[mag{i}]" for i in (1, 2, 3) for key in RESPONSES
    ]
    assert all(g.fit_percent > 80 for g in result.goodness)


def separate(paths):
    return separate_criteria(
        [fit("4dof", p, responses=RESPONSES, starts=STARTS, budget=STARTS) for p in paths]
    )


def test_aicc_prefers_the_joint_model_on_one_subject(one_subject):
    paths, _, result, _, _ = one_subject
    apart = separate(paths)
    assert apart.free_parameters == 36 and apart.points == result.criteria.points
    assert result.criteria.aicc < apart.aicc, (result.criteria.aicc, apart.aicc)


def test_aicc_prefers_separate_fits_when_the_masses_differ(tmp_path):
    paths, _ = magnitudes((0.8, 1.0, 1.25), tmp_path)
    result = joint_fit(
        "4dof", paths, shared=["m_*"], responses=RESPONSES, starts=STARTS, budget=STARTS
    )
    apart = separate(paths)
    assert apart.aicc < result.criteria.aicc, (result.criteria.aicc, apart.aicc)


def test_cli_joint_fit_writes_its_outputs(one_subject):
    out, printed = one_subject[3:]
    assert (out / "parameters.csv").is_file() and (out / "fit.png").is_file()
    # The table printed: per dataset and joint points and free parameters.
    assert "| joint | 300 | 28 |" in printed and "| mag2 | 100 | 12 |" in printed
    text = (out / "parameters.csv").read_text(encoding="utf-8")
    assert "k_seat_pelvis[mag2]" in text and "\nm_head," in text


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["DATA1", "4dof", "--shared", "m_*"], "needs at least 2 datasets"),
        (["DATA1", "DATA2", "4dof"], "nothing shared"),
        (["DATA1", "DATA2", "4dof", "--shared", "q_*"], "matches no parameter"),
        (["DATA1", "DATA2", "4dof", "--shared", "m_*", "--refine", "0.3"], "--refine"),
    ],
)
def test_joint_mistakes_are_one_line(one_subject, argv, message, tmp_path, capsys):
    paths = one_subject[0]
    argv = [paths[0] if a == "DATA1" else paths[1] if a == "DATA2" else a for a in argv]
    assert main(["fit", *argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("seatfit: error: ") and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "out").exists()


def test_a_dataset_named_twice_is_refused(one_subject, tmp_path, capsys):
    # A copy under another name is the same measurement: a joint fit would weigh it twice.
    first = Path(one_subject[0][0])
    copy = tmp_path / "copy.csv"
    copy.write_bytes(first.read_bytes())
    argv = ["fit", str(first), str(copy), "4dof", "--shared", "m_*", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == (
        f"seatfit: error: {copy}: holds the same data as '{first}': one dataset named twice; "
        "name each dataset once\n"
    )
    assert not (tmp_path / "o").exists()


def test_different_frequency_grids_are_refused(one_subject, tmp_path):
    paths = one_subject[0]
    cut = datasets.read(paths[1]).band(1.0, 20.0)
    other = datasets.write(cut, tmp_path / "cut.csv")
    with pytest.raises(FitError, match="same frequencies"):
        joint_fit("4dof", [paths[0], str(other)], shared=["m_*"], responses=RESPONSES)
