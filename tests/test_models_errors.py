"""Mistakes in a model file raise ModelError naming the file."""

import tomllib

import pytest

from seatfit import ModelError, models

GOOD = """
name = "chain"
reference_total_mass_kg = 60.0

[[segments]]
name = "body"
mass_fraction = 0.9

[[segments]]
name = "head"
mass_fraction = 0.1

[[links]]
lower = "seat"
upper = "body"
k_n_per_m = 60000.0
c_n_s_per_m = 2000.0

[[links]]
lower = "body"
upper = "head"
k_n_per_m = 20000.0
c_n_s_per_m = 300.0

[presets.book]
source = "A. Author (2000). A book. Publisher."
checked = false

[presets.book.values]
m_body = 50.0
m_head = 5.0
k_seat_body = 5e4
c_seat_body = 2e3
k_body_head = 2e4
c_body_head = 300.0
"""


def write(tmp_path, text, name="model.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_good_file_loads(tmp_path):
    model = models.load(write(tmp_path, GOOD))
    assert model.segments == ("body", "head")
    assert model.parameters("book")["m_head"] == 5.0
    assert tomllib.loads(GOOD)  # the variants below start from valid TOML


ARM = '\n[[segments]]\nname = "arm"\nmass_fraction = 0.1\n'
BROKEN = {
    "missing key": (GOOD.replace('name = "chain"\n', ""), "missing key 'name'"),
    "missing link value": (GOOD.replace("k_n_per_m = 20000.0\n", ""), "missing key 'k_n_per_m'"),
    "unknown node": (GOOD.replace('upper = "head"', 'upper = "haed"'), "unknown node 'haed'"),
    # An arm with no link at all, and a head linked only to that arm.
    "disconnected segment": (
        GOOD.replace("0.9", "0.8").replace("[[links]]", ARM + "[[links]]", 1),
        "segments arm are not connected to the seat",
    ),
    "disconnected pair": (
        GOOD.replace("0.9", "0.8")
        .replace("[[links]]", ARM + "[[links]]", 1)
        .replace('lower = "body"', 'lower = "arm"'),
        "segments head, arm are not connected to the seat",
    ),
    "fractions not summing to 1": (GOOD.replace("0.1", "0.2"), "mass fractions sum to 1.1, not 1"),
    "negative stiffness": (GOOD.replace("60000.0", "-60000.0"), "k_n_per_m must be positive"),
    "not TOML": (GOOD.replace("[[links]]", "[[links]", 1), "not valid TOML"),
    "non-positive reference mass": (GOOD.replace("= 60.0", "= 0.0"), "reference_total_mass_kg"),
    "segment entry not a table": (
        GOOD.split("[[segments]]")[0] + 'segments = ["body", "head"]\n',
        "must be a table",
    ),
    "preset lacks a parameter": (GOOD.replace("c_body_head = 300.0\n", ""), "lacks c_body_head"),
    "preset with a negative value": (
        GOOD.replace("m_head = 5.0", "m_head = -5.0"),
        "presets.book: parameter 'm_head' must be a positive",
    ),
    "preset with an unknown parameter": (
        GOOD.replace("m_head = 5.0", "m_haed = 5.0"),
        "no parameter 'm_haed'; did you mean 'm_head'?",
    ),
    "preset value not a number": (
        GOOD.replace("m_head = 5.0", 'm_head = "five"'),
        "key 'm_head' must be a float",
    ),
}


@pytest.mark.parametrize("case", BROKEN)
def test_model_file_errors_name_the_file(tmp_path, case):
    text, expected = BROKEN[case]
    path = write(tmp_path, text)
    with pytest.raises(ModelError) as raised:
        models.load(path)
    line = raised.value.line()
    assert str(path) in line, line
    assert expected in line, line
    assert "\n" not in line


def test_unknown_model_name():
    with pytest.raises(ModelError, match="unknown model '5dof'.*2dof, 4dof, 7dof, 11dof"):
        models.load("5dof")
