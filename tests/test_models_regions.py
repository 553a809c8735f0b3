"""Body regions: how a model predicts a curve measured on a part it does not have.

The checks are exact identities: a part within one segment is that segment's column
of ``H``; the whole body's centre-of-mass motion is ``AM / M`` (apparent mass over the
total mass, computed by a different path); a group of whole segments is the
mass-weighted mean of their columns.
"""

from __future__ import annotations

import numpy as np
import pytest

from seatfit import models
from seatfit._errors import ModelError

FREQUENCY_HZ = np.linspace(0.5, 20.0, 25)


@pytest.mark.parametrize("name", models.available())
def test_bundled_segments_partition_the_body(name):
    model = models.load(name)
    held = [r for regions in model.segment_regions for r in regions]
    assert sorted(held) == sorted(models.body_regions().names)


@pytest.mark.parametrize("name", models.available())
def test_segment_names_mean_what_the_vocabulary_says(name):
    """A segment named like a group holds exactly the group; like a region, holds it."""
    vocabulary = models.body_regions()
    model = models.load(name)
    for segment, regions in zip(model.segments, model.segment_regions, strict=True):
        if segment in vocabulary.groups:
            assert regions == vocabulary.groups[segment]
        else:
            assert segment in regions


def response(model):
    theta = model.vector(model.default_parameters())
    return theta, np.asarray(models.transmissibility(model, theta, FREQUENCY_HZ))


@pytest.mark.parametrize("name", models.available())
def test_own_segment_and_parts_inside_one_segment_are_its_column(name):
    model = models.load(name)
    theta, h = response(model)
    for j, regions in enumerate(model.segment_regions):
        for part in (model.segments[j], *regions):
            got = np.asarray(models.part_transmissibility(model, h, theta, part))
            np.testing.assert_array_equal(got, h[:, j])


@pytest.mark.parametrize("name", models.available())
def test_whole_trunk_below_the_head_moves_as_its_centre_of_mass(name):
    """``main_body`` is every region but the head: its motion is (AM - m_h H_h) / (M - m_h)."""
    model = models.load(name)
    theta, h = response(model)
    masses = theta[model.structure.mass_index]
    head = model.segment_index("head")
    am = np.asarray(models.apparent_mass(model, theta, FREQUENCY_HZ))
    expected = (am - masses[head] * h[:, head]) / (masses.sum() - masses[head])
    got = np.asarray(models.part_transmissibility(model, h, theta, "main_body"))
    # Sums of at most 11 terms of size <= ~3 in float64: a few ulps of the total.
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-13)


def test_part_spanning_segments_shares_their_masses_by_reference_fractions():
    """7 DOF's ``back`` (lumbar + thoracic spine) in the 4 DOF chain: 0.3 of the lower
    torso's mass and 7/44 of the upper torso's, by the regions' reference fractions."""
    model = models.load("4dof")
    theta, h = response(model)
    fractions = models.body_regions().mass_fractions
    lower = fractions["lumbar_spine"] / sum(
        fractions[r] for r in ("abdomen", "diaphragm", "lumbar_spine")
    )
    upper = fractions["thoracic_spine"] / sum(
        fractions[r]
        for r in ("thorax", "torso", "upper_arm", "lower_arm", "thoracic_spine", "neck")
    )
    assert model.part_weights("back") == pytest.approx((0.0, lower, upper, 0.0), abs=1e-15)
    m = theta[model.structure.mass_index]
    w = np.array([0.0, lower * m[1], upper * m[2], 0.0])
    expected = h @ (w / w.sum())
    got = np.asarray(models.part_transmissibility(model, h, theta, "back"))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)


def test_unknown_part_is_one_clear_error():
    model = models.load("4dof")
    with pytest.raises(ModelError, match="neither a body region nor a group"):
        model.part_weights("tail")


def test_model_without_the_region_says_which_is_missing():
    table = {
        "name": "arms",
        "segments": [
            {"name": "pelvis", "mass_fraction": 0.7},
            {"name": "head", "mass_fraction": 0.3},
        ],
        "links": [
            {"lower": "seat", "upper": "pelvis", "k_n_per_m": 1e5, "c_n_s_per_m": 1e3},
            {"lower": "pelvis", "upper": "head", "k_n_per_m": 1e5, "c_n_s_per_m": 1e3},
        ],
        "reference_total_mass_kg": 60.0,
    }
    model = models.parse(table)
    assert model.segment_regions == (("pelvis",), ("head",))
    with pytest.raises(ModelError, match="holds region upper_arm"):
        model.part_weights("upper_arm")


@pytest.mark.parametrize(
    ("regions", "message"),
    [
        ([["pelvis", "neck"], ["head", "neck"]], "in the `regions` of two segments"),
        ([["pelvis", "spleen"], ["head"]], "unknown body region 'spleen'"),
    ],
)
def test_bad_regions_lists_are_refused(regions, message):
    table = {
        "name": "bad",
        "segments": [
            {"name": "pelvis", "mass_fraction": 0.7, "regions": regions[0]},
            {"name": "head", "mass_fraction": 0.3, "regions": regions[1]},
        ],
        "links": [
            {"lower": "seat", "upper": "pelvis", "k_n_per_m": 1e5, "c_n_s_per_m": 1e3},
            {"lower": "pelvis", "upper": "head", "k_n_per_m": 1e5, "c_n_s_per_m": 1e3},
        ],
        "reference_total_mass_kg": 60.0,
    }
    with pytest.raises(ModelError, match=message):
        models.parse(table, where="bad.toml")
