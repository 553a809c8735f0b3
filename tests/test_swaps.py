"""Series swaps: the exchanges of the two links around a segment held in series."""

from __future__ import annotations

import numpy as np
import pytest

from seatfit import models
from seatfit.fitting._swaps import series_swaps, swapped


def in_series(model) -> dict[str, tuple]:
    """segment -> (the one link holding it, the one link it carries)."""
    out = {}
    for segment in model.segments:
        held = [link for link in model.links if link.upper == segment]
        carried = [link for link in model.links if link.lower == segment]
        if len(held) == 1 and len(carried) == 1:
            out[segment] = (held[0], carried[0])
    return out


@pytest.mark.parametrize("name", models.available())
def test_every_segment_in_series_gives_its_damping_stiffness_and_both_swaps(name):
    model = models.load(name)
    free = [p for p in model.parameter_names if not p.startswith("m_")]
    moves = series_swaps(model.links, free)
    expected = set()
    for below, above in in_series(model).values():
        c = (free.index(below.damping_name), free.index(above.damping_name))
        k = (free.index(below.stiffness_name), free.index(above.stiffness_name))
        expected |= {(c,), (k,), (c, k)}
    assert set(moves) == expected and len(moves) == len(expected) > 0


def test_the_demo_curves_near_copy_of_7dof_is_one_of_the_moves():
    # On the demo curve 7 DOF's two lowest optima differ only in which of the
    # diaphragm's two links carries the damping.
    model = models.load("7dof")
    free = [p for p in model.parameter_names if not p.startswith("m_")]
    pair = (free.index("c_abdomen_diaphragm"), free.index("c_diaphragm_thorax"))
    assert (pair,) in series_swaps(model.links, free)


def test_a_fixed_parameter_leaves_only_the_moves_without_it():
    model = models.load("4dof")
    free = [p for p in model.parameter_names if p.startswith("c_")]  # every k fixed
    moves = series_swaps(model.links, free)
    assert len(moves) == len(in_series(model)) and all(len(m) == 1 for m in moves)
    assert series_swaps((), free) == ()  # a problem without links (a joint fit's view)


def test_swapped_exchanges_exactly_the_pairs_of_each_move():
    u = np.arange(6.0)
    moves = (((0, 3),), ((1, 2), (4, 5)))
    out = swapped(u, moves)
    np.testing.assert_array_equal(out[0], [3.0, 1.0, 2.0, 0.0, 4.0, 5.0])
    np.testing.assert_array_equal(out[1], [0.0, 2.0, 1.0, 3.0, 5.0, 4.0])
    np.testing.assert_array_equal(u, np.arange(6.0))  # the given point is not changed
