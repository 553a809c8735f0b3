"""One function turns a model, parameters, frequencies and response keys into curves."""

from __future__ import annotations

import subprocess
import sys

import jax
import numpy as np
import pytest

from seatfit import models
from seatfit._errors import DatasetError, ModelError

KEYS = ("stht", "tr_back", "tr_pelvis", "apparent_mass", "impedance")


@pytest.mark.parametrize("name", ["2dof", "4dof", "7dof"])
def test_the_paths_agree(name):
    model = models.load(name)
    theta = model.vector(model.default_parameters())
    f = np.linspace(0.5, 20.0, 41)
    keys = KEYS if name != "2dof" else ("stht", "apparent_mass", "impedance")
    traced = jax.jit(lambda t, ff: models.response_curves(model, t, ff, keys))(theta, f)
    dense = models.response_curves(model, theta, f, keys, backend="numpy")
    exact = models.curves_of(model, theta, f, keys)
    assert list(dense) == list(exact) == list(keys)
    for key in keys:
        np.testing.assert_allclose(dense[key], np.asarray(traced[key]), rtol=1e-11)
        np.testing.assert_allclose(exact[key], np.asarray(traced[key]), rtol=1e-11)
    # The kinds are what Model.response computes; a part is its centre-of-mass motion.
    h = model.response(theta, f, "transmissibility")
    np.testing.assert_array_equal(exact["stht"], h[:, model.segment_index("head")])
    np.testing.assert_array_equal(exact["impedance"], model.response(theta, f, "impedance"))
    if "tr_back" in keys:
        a = np.asarray(model.part_weights("back")) * theta[model.structure.mass_index]
        np.testing.assert_allclose(exact["tr_back"], h @ (a / a.sum()), rtol=1e-13)


def test_the_numpy_path_loads_no_jax():
    code = (
        "import sys; from seatfit import models; m = models.load('4dof'); "
        "c = models.response_curves(m, m.default_parameters(), [1.0, 5.0], "
        "['stht', 'apparent_mass'], backend='numpy'); "
        "assert c['stht'].shape == (2,) and 'jax' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_an_unknown_key_or_backend_is_refused():
    model = models.load("2dof")
    with pytest.raises(ModelError, match="knee"):
        models.curves_of(model, model.default_parameters(), [1.0], ["tr_knee"])
    with pytest.raises(DatasetError, match="unknown response 'sthtt'"):
        models.curves_of(model, model.default_parameters(), [1.0], ["sthtt"])
    with pytest.raises(ValueError, match="backend"):
        models.response_curves(model, model.default_parameters(), [1.0], ["stht"], backend="x")
