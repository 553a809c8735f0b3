"""Figure rendering shortcuts: one layout for both formats, the numpy segment curves."""

from __future__ import annotations

import numpy as np
import pytest

from seatfit import models
from seatfit.models import dense_transmissibility
from seatfit.reports import correlation_figure, figure_bytes, figure_files, schematic_figure


def test_figure_files_draw_what_separate_saves_draw():
    model = models.load("7dof")
    figure = schematic_figure(model)
    engine = figure.get_layout_engine()
    files = figure_files(figure)
    # The layout engine is back, so the figure lays itself out again when redrawn.
    assert figure.get_layout_engine() is engine
    # The PNG of one layout shared by both formats is the PNG a plain save makes.
    assert files["png"] == figure_bytes(schematic_figure(model), "png")
    assert files["svg"].startswith(b"<?xml")


def test_figure_files_keep_a_colorbar_layout():
    """A colorbar ties the constrained layout to the figure: detaching and restoring
    the engine must not fail on it."""

    class Result:
        model = "4dof"
        free_names = ("k_a", "c_a", "k_b")
        correlation = np.array([[1.0, 0.3, np.nan], [0.3, 1.0, -0.2], [np.nan, -0.2, 1.0]])

    figure = correlation_figure(Result())
    files = figure_files(figure)
    assert files["png"] == figure_bytes(correlation_figure(Result()), "png")


@pytest.mark.parametrize("name", models.available())
def test_dense_transmissibility_is_the_model_response(name):
    model = models.load(name)
    theta = model.vector(model.default_parameters())
    rng = np.random.default_rng(7)
    theta = theta * np.exp(rng.normal(0.0, 0.5, theta.size))
    f = np.linspace(0.5, 20.0, 37)
    dense = dense_transmissibility(model, theta, f)
    exact = model.response(theta, f, "transmissibility")
    assert dense.shape == exact.shape == (f.size, model.dof)
    # Both solve the same complex system in float64: they agree to the conditioning of
    # K - w^2 M + i w C times the machine epsilon (x 100 for the two algorithms' own
    # rounding), relative to the largest response at that frequency.
    M, K, C, _, _ = model.matrices(theta)
    w = 2 * np.pi * f
    cond = np.array([np.linalg.cond(K - wi**2 * M + 1j * wi * C) for wi in w])
    scale = np.abs(exact).max(axis=1)
    error = np.abs(dense - exact).max(axis=1)
    assert np.all(error <= 100 * cond * np.finfo(float).eps * scale)
