"""Bound flips: a coordinate held at one bound of the box, moved to the other."""

from __future__ import annotations

import numpy as np

from seatfit.fitting._flips import AT_BOUND, bound_flips


def test_each_held_coordinate_gives_one_copy_at_its_opposite_bound():
    lo, hi = np.zeros(5), np.array([1.0, 2.0, 4.0, 8.0, 16.0])
    # At lo, at hi, inside, inside by twice the tolerance, at lo to within it.
    u = np.array([0.0, 2.0, 1.5, 8.0 - 2 * AT_BOUND * 8.0, 0.5 * AT_BOUND * 16.0])
    out = bound_flips(u, lo, hi)
    expected = np.repeat(u[None], 3, axis=0)
    expected[0, 0], expected[1, 1], expected[2, 4] = 1.0, 0.0, 16.0
    np.testing.assert_array_equal(out, expected)
    np.testing.assert_array_equal(u[:2], [0.0, 2.0])  # the given point is not changed


def test_a_point_inside_the_box_has_no_flips():
    lo, hi = -np.ones(3), np.ones(3)
    assert bound_flips(np.array([0.0, 0.5, -0.5]), lo, hi).shape == (0, 3)


def test_a_coordinate_without_two_finite_distinct_bounds_is_not_flipped():
    # At its only finite bound, or on a box of zero width: nowhere opposite to go.
    lo, hi = np.array([0.0, -np.inf, 2.0]), np.array([np.inf, 0.0, 2.0])
    assert bound_flips(np.array([0.0, 0.0, 2.0]), lo, hi).shape == (0, 3)
