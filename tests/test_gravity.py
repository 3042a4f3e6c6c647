"""Tests for gyrograv.gravity: the three readings of an angle or frequency error in milligals.

Each reading is checked against an independent route to the same number (a finite difference
of the law it linearises, a brute-force maximum over headings, the library's own Lindstedt
frequency), not against typed values.
"""

import math

import numpy as np
import pytest

from gyrograv.model import gravity as gv
from gyrograv.model.pendulum import lindstedt_frequency
from gyrograv.units import ARCSEC


def test_frequency_reading_is_the_derivative_of_g_proportional_to_omega_squared():
    # g = k omega^2: the exact change of g for a relative frequency change e is g((1 + e)^2 - 1);
    # the reading is its first-order part, so the two differ by g e^2 (relative e/2)
    for e in (1e-6, -1e-5, 1e-3):
        exact = gv.G * ((1 + e) ** 2 - 1) / gv.MGAL
        assert gv.frequency_reading(e) == pytest.approx(exact, rel=abs(e))
    assert gv.frequency_reading(2e-3) == pytest.approx(2 * gv.frequency_reading(1e-3), rel=1e-15)


def test_nonisochronism_reading_is_the_lindstedt_shift_read_as_a_frequency_error():
    w0 = 2 * math.pi / 420
    for A in np.radians([0.5, 1.5, 5.0]):
        shift = (w0 - lindstedt_frequency(A, w0)) / w0     # the library's p = w0 (1 - A^2/16)
        # w0 - p cancels all but A^2/16 (>= 2e-6) of w0: the shift keeps 16 - 6 digits, so 1e-9
        assert gv.nonisochronism_reading(A) == pytest.approx(gv.frequency_reading(shift), rel=1e-9)
        assert gv.amplitude_for(gv.nonisochronism_reading(A)) == pytest.approx(A, rel=1e-12)


def test_heading_error_reading_is_the_worst_change_over_all_headings():
    headings = np.linspace(0, 2 * np.pi, 20001)
    for speed, latitude, d in ((100.0, math.radians(50), 12 * ARCSEC), (150.0, 0.3, math.radians(2.0))):
        changes = [abs(gv.eotvos(speed, latitude, a + d) - gv.eotvos(speed, latitude, a)) for a in headings]
        # the grid's worst heading is within half a step (1.6e-4 rad) of the true one: cosine error < 1.3e-8
        assert max(changes) == pytest.approx(gv.heading_error_reading(d, speed, latitude), rel=1e-7)
    # small errors: 2 Omega V cos(phi) per radian
    assert gv.heading_error_reading(ARCSEC, 100.0, 0.0) == pytest.approx(2 * gv.EARTH_RATE * 100 * ARCSEC / gv.MGAL, rel=1e-10)


def test_eotvos_is_zero_for_a_meridian_heading_at_rest_and_antisymmetric_east_west():
    assert gv.eotvos(0.0, 0.7, 1.0) == 0.0
    east, west = gv.eotvos(100.0, 0.7, math.pi / 2), gv.eotvos(100.0, 0.7, -math.pi / 2)
    assert east - west == pytest.approx(4 * gv.EARTH_RATE * 100 * math.cos(0.7) / gv.MGAL, rel=1e-12)


def test_tilt_reading_is_one_minus_cosine_and_inverts():
    for theta in (1e-2, 0.3, 2.0):   # large enough that 1 - cos keeps its digits in double precision
        assert gv.tilt_reading(theta) == pytest.approx(gv.G * (1 - math.cos(theta)) / gv.MGAL, rel=1e-12)
        assert gv.tilt_for(gv.tilt_reading(theta)) == pytest.approx(theta, rel=1e-12)
    small = 12 * ARCSEC   # there 1 - cos(theta) has lost 8 digits; the quadratic term is exact to theta^2/12
    assert gv.tilt_reading(small) == pytest.approx(gv.G * small**2 / 2 / gv.MGAL, rel=small**2)


@pytest.mark.parametrize("call, name", [
    (lambda: gv.frequency_reading(1.5), "relative_frequency_error"),
    (lambda: gv.frequency_reading(float("nan")), "relative_frequency_error"),
    (lambda: gv.nonisochronism_reading(-0.1), "A"),
    (lambda: gv.amplitude_for(-1.0), "delta_g_mgal"),
    (lambda: gv.eotvos(-1.0, 0.0, 0.0), "speed"),
    (lambda: gv.eotvos(1.0, 2.0, 0.0), "latitude"),
    (lambda: gv.heading_error_reading(float("inf"), 1.0, 0.0), "heading_error"),
    (lambda: gv.tilt_reading(0.1, g=0.0), "g"),
    (lambda: gv.tilt_for(3e6), "delta_g_mgal"),
])
def test_bad_arguments_raise_naming_them(call, name):
    with pytest.raises(ValueError, match=name):
        call()
