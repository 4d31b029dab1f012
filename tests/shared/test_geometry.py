"""The one angle wrap and the grid-cell helpers every service shares."""

import math
from fractions import Fraction

import numpy as np
import pytest

from shared.geometry import cell_centre, cell_index, wrap_angle

PI = math.pi


def wrap_reference(a: float) -> float:
    """Slow and exact: the same wrap in rational arithmetic on the float values of a and pi,
    rounded once at the end (the fast version rounds `a + pi` first, so they agree to an ulp
    of 2 pi)."""
    two_pi = 2 * Fraction(PI)
    r = (Fraction(a) + Fraction(PI)) % two_pi - Fraction(PI)
    return float(r)


def test_wrap_matches_the_exact_reference_over_many_turns():
    rng = np.random.default_rng(3)
    for a in [*rng.uniform(-40.0, 40.0, 2000), *rng.normal(0.0, 1e-3, 200)]:
        w = wrap_angle(float(a))
        assert -PI <= w < PI
        assert w == pytest.approx(wrap_reference(float(a)), abs=4 * math.ulp(2 * PI))


def test_a_heading_of_exactly_pi_wraps_to_minus_pi():
    # Two turns of 90 degrees from heading 0 add up to pi exactly in floats.
    assert PI / 2 + PI / 2 == PI
    assert wrap_angle(PI / 2 + PI / 2) == -PI
    assert wrap_angle(PI) == -PI
    assert wrap_angle(-PI) == -PI
    assert wrap_angle(3 * PI) == -PI
    assert wrap_angle(0.0) == 0.0
    assert wrap_angle(-0.0) == 0.0
    # Just below pi, a + pi rounds to 2 pi: that too is -pi (an ulp away, the same direction).
    assert wrap_angle(float(np.nextafter(PI, 0.0))) == -PI
    assert wrap_angle(float(np.nextafter(-PI, 0.0))) == float(np.nextafter(-PI, 0.0))


def test_wrap_of_an_array_equals_the_wrap_of_each_element():
    a = np.array([-7.0, -PI, -1.0, 0.0, 1.0, PI, 2 * PI, 9.5])
    out = wrap_angle(a)
    assert isinstance(out, np.ndarray)
    assert out.tolist() == [wrap_angle(float(v)) for v in a]


def test_a_cell_centre_lies_in_its_own_cell():
    assert cell_centre(2.0, 0, 0.5) == 2.25
    assert cell_centre(-1.0, 3, 1.0) == 2.5
    for i in range(-5, 40):
        assert cell_index(-3.7, cell_centre(-3.7, i, 0.3), 0.3) == i
    i = np.arange(-5, 40)
    assert (cell_index(-3.7, cell_centre(-3.7, i, 0.3), 0.3) == i).all()


def test_a_point_on_a_cell_border_belongs_to_the_cell_above_and_below_the_origin_is_negative():
    assert cell_index(0.0, 1.0, 1.0) == 1
    assert cell_index(0.0, 0.999, 1.0) == 0
    assert cell_index(0.0, -0.001, 1.0) == -1
    assert isinstance(cell_index(0.0, 0.5, 1.0), int)
    assert cell_index(0.0, np.array([-0.5, 0.5, 1.0]), 1.0).dtype == np.int64
