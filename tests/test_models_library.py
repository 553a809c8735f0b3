"""The four shipped model files: load, units, defaults, presets, resonance claim."""

import numpy as np
import pytest

from seatfit import models

# Segment names of the source study (Alphin et al. 2012), as the issue lists them.
SEGMENTS = {
    "2dof": {"head", "main_body"},
    "4dof": {"pelvis", "lower_torso", "upper_torso", "head"},
    "7dof": {"pelvis", "abdomen", "diaphragm", "thorax", "torso", "back", "head"},
    "11dof": {
        "pelvis",
        "abdomen",
        "diaphragm",
        "thorax",
        "torso",
        "upper_arm",
        "lower_arm",
        "lumbar_spine",
        "thoracic_spine",
        "neck",
        "head",
    },
}
UNITS = {"m": "kg", "k": "N/m", "c": "N s/m"}


def test_the_four_models_are_shipped():
    assert models.available() == ("2dof", "4dof", "7dof", "11dof")


@pytest.mark.parametrize("name", models.available())
def test_model_file_loads_with_units_and_positive_defaults(name):
    model = models.load(name)
    assert model.name == name
    assert set(model.segments) == SEGMENTS[name] and model.dof == len(SEGMENTS[name])
    assert model.topology_rationale and model.mass_split_source  # documented assumptions
    assert model.path.endswith(f"{name}.toml")
    by_path = models.load(model.path)
    assert (by_path.segments, by_path.parameter_names) == (model.segments, model.parameter_names)

    assert len(model.parameter_names) == model.dof + 2 * len(model.links)
    assert len(set(model.parameter_names)) == len(model.parameter_names)
    defaults = model.default_parameters()
    assert list(defaults) == list(model.parameter_names)
    for parameter in model.parameter_names:
        assert model.parameter_units[parameter] == UNITS[parameter[0]], parameter
        assert np.isfinite(defaults[parameter]) and defaults[parameter] > 0, parameter
    # The default body-mass split is of a 60 kg seated mass.
    assert sum(defaults[m] for m in model.mass_names) == pytest.approx(60.0, rel=1e-12)


#: The bundled models that ship literature presets (4dof's; the others have none).
WITH_PRESETS = [n for n in models.available() if models.load(n).presets]


@pytest.mark.parametrize("name", WITH_PRESETS)
def test_presets_have_source_and_checked(name):
    model = models.load(name)
    for preset in model.presets.values():
        assert isinstance(preset.source, str) and len(preset.source) > 20, preset.name
        assert isinstance(preset.checked, bool), preset.name
        assert set(preset.values) == set(model.parameter_names), preset.name
        assert all(v > 0 for v in preset.values.values()), preset.name
        if not preset.checked:
            # The docs must not present an unchecked set as a reference.
            assert "not checked" in preset.notes.lower(), preset.name


@pytest.mark.parametrize("name", models.available())
def test_default_seat_to_head_resonance_is_in_4_to_6_hz(name):
    """The claim every model file makes about its default set (domain.md, typical data)."""
    model = models.load(name)
    frequency_hz = np.arange(0.5, 20.0 + 1e-9, 0.01)
    head = np.abs(
        model.response(model.default_parameters(), frequency_hz)[:, model.segment_index("head")]
    )
    peak = np.argmax(head)
    assert 4.0 <= frequency_hz[peak] <= 6.0, frequency_hz[peak]
    # A principal resonance with moderate damping: near 1 at 0.5 Hz, peak 1.5-2.5,
    # attenuation at 20 Hz.
    assert abs(head[0] - 1.0) < 0.05
    assert 1.5 <= head[peak] <= 2.5
    assert head[-1] < 1.0
