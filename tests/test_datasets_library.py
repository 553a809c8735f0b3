"""The bundled datasets: they load, validate, carry provenance, are what the code
makes (byte for byte), and the demo curve looks like typical seated-human data."""

from __future__ import annotations

import numpy as np
import pytest

from seatfit import datasets, models
from seatfit.datasets import LIBRARY
from seatfit.datasets._library import SYNTHETIC_NOISE

SYNTHETIC = tuple(n for n in datasets.available() if n != "iso5982_stht_mean")


def test_available():
    expected = ("demo", *(f"synthetic_{m}" for m in models.available()), "iso5982_stht_mean")
    assert datasets.available() == expected


@pytest.mark.parametrize("name", SYNTHETIC)
def test_bundled_dataset_has_provenance(name):
    d = datasets.load(name)
    m = d.metadata
    assert d.name == name and d.frequency_hz[0] == 0.5 and d.frequency_hz[-1] == 20.0
    assert m.synthetic and m.source and m.notes and d.history
    truth = m.truth
    for key in ("model", "parameters", "noise", "seed", "generator"):
        assert key in truth
    # The truth's parameter set is complete for its model.
    model = models.load(LIBRARY / truth["model_file"]) if "model_file" in truth else None
    model = model or models.load(truth["model"])
    assert model.name == truth["model"]
    assert list(truth["parameters"]) == list(model.parameter_names)
    for r in d.responses:
        assert r.std is not None and np.all(r.std > 0) and r.phase_deg is not None


@pytest.mark.parametrize("name", models.available())
def test_synthetic_dataset_is_its_truth_plus_noise(name):
    d = datasets.load(f"synthetic_{name}")
    model = models.load(name)
    truth = d.metadata.truth
    assert truth["parameters"] == model.default_parameters() and truth["noise"] == SYNTHETIC_NOISE
    h = model.response(truth["parameters"], d.frequency_hz, "transmissibility")[
        :, model.segment_index("head")
    ]
    am = model.response(truth["parameters"], d.frequency_hz, "apparent_mass")
    z = (
        np.concatenate(
            [
                np.log(d.response("stht").modulus / np.abs(h)),
                np.log(d.response("apparent_mass").modulus / np.abs(am)),
            ]
        )
        / SYNTHETIC_NOISE
    )
    # 200 standard normal draws: 5-sigma bounds on their mean and standard deviation.
    assert abs(z.mean()) < 5 / np.sqrt(z.size)
    assert abs(z.std() - 1) < 5 / np.sqrt(2 * z.size)
    # std = noise |H|, up to the 9-digit rounding of the stored values: 5e-9 relative in
    # the std itself, and 5e-9 in the frequency, times |d ln|H| / d ln f| (below 4 on
    # these curves, the steepest roll-off after the resonance): 2.5e-8 in all.
    np.testing.assert_allclose(d.response("stht").std, SYNTHETIC_NOISE * np.abs(h), rtol=2.5e-8)


def test_regenerating_gives_the_same_bytes(tmp_path):
    written = datasets.build_library(tmp_path)

    def files(root):
        return sorted(
            str(p.relative_to(root))
            for p in root.rglob("*")
            if p.is_file() and p.name != "demo_5dof.toml"
        )

    shipped, made = files(LIBRARY), files(tmp_path)
    cohort_files = sum(len(datasets.cohort_files(c)) for c in datasets.cohorts())
    assert made == shipped and len(written) == len(datasets.available()) + cohort_files
    for name in made:
        assert (tmp_path / name).read_bytes() == (LIBRARY / name).read_bytes(), name


def test_demo_subjects_are_the_demo_curves_subjects():
    subjects = datasets.load_cohort("demo_subjects")
    assert datasets.cohorts() == ("demo_subjects",) and len(subjects) == 12
    assert [s.metadata.extra["subject"] for s in subjects] == [
        f"subject_{i:02d}" for i in range(1, 13)
    ]
    demo = datasets.load("demo")
    stack = np.array([s.response("stht").modulus for s in subjects])
    # The demo is the mean of the unrounded subjects, each file rounded to 9 digits:
    # the mean of the rounded ones differs by at most 5e-9 relative per value.
    np.testing.assert_allclose(stack.mean(axis=0), demo.response("stht").modulus, rtol=2e-8)
    np.testing.assert_allclose(stack.std(axis=0, ddof=1), demo.response("stht").std, rtol=1e-6)


def test_demo_looks_like_typical_data():
    d = datasets.load("demo")
    assert d.metadata.subjects == 12 and "12 simulated subjects" in d.metadata.notes
    f, r = d.frequency_hz, d.response("stht")
    np.testing.assert_array_equal(f, np.arange(0.5, 20.01, 0.25))
    peak = int(np.argmax(r.modulus))
    # domain.md: about 1 at 0.5 Hz, principal resonance 4-6 Hz with modulus about
    # 1.5-2, attenuation above about 10 Hz.
    assert 0.95 < r.modulus[0] < 1.1
    assert 4.0 <= f[peak] <= 6.0 and 1.5 <= r.modulus[peak] <= 2.0
    assert np.all(r.modulus[f >= 10.0] < 1.0)
    assert np.all(r.std > 0)
    am = d.response("apparent_mass").modulus
    assert 50 < am[0] < 70  # about the 60 kg seated mass at 0.5 Hz


def test_demo_model_is_not_a_ranked_model():
    truth = datasets.load("demo").metadata.truth
    reference = models.load(LIBRARY / truth["model_file"])
    assert reference.name not in models.available()
    for name in models.available():
        ranked = models.load(name)
        assert (ranked.segments, ranked.links) != (reference.segments, reference.links)
    assert truth["parameters"] == reference.default_parameters()
