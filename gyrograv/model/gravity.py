"""From the book's angles and frequencies to milligals: three candidate readings of the paper's 10...30 mGal.

The paper claims that its five error sources cause errors of 10...30 mGal, but gives no
equation of its gyroscopic gravimeter, so how an angle or a frequency error becomes a gravity
error is not known. How g enters depends on the design. These functions turn the book's
numbers into milligals under three readings, each from the literature; none is the paper's.

(a) **g through the oscillation frequency** (:func:`frequency_reading`,
    :func:`nonisochronism_reading`, :func:`amplitude_for`). In a pendulous gyroscope the
    restoring torque that drives the precession oscillation is the pendulosity m l times g,
    so the squared frequency is proportional to g: for the north-seeking pendulous gyro
    omega0^2 = m g l Omega cos(phi) / H, for the Schuler-tuned gyro pendulum omega^2 = g / R_E
    (Magnus 1974, *The Tuning of Gyroscopic Instruments*). With g = k omega0^2, a relative
    frequency error d_omega / omega is a relative gravity error 2 d_omega / omega. The
    non-isochronism shifts the frequency by omega A^2 / 16 (the paper's p), so it reads as
    g A^2 / 8.

(b) **R as a heading error feeding the Eotvos correction** (:func:`eotvos`,
    :func:`heading_error_reading`). A moving gravimeter is corrected for the Eotvos effect
    E = 2 Omega V cos(phi) sin(alpha) + V^2 / R_E (Harlan 1968, *Eotvos corrections for
    airborne gravimetry*, J. Geophys. Res. 73, 4675), alpha the heading. If the angle R is
    the azimuth the correction uses, an error dR in it changes E by at most
    2 Omega V cos(phi) * 2 sin(dR / 2) over all headings (about 2 Omega V cos(phi) dR).

(c) **R as a tilt of the sensitivity axis** (:func:`tilt_reading`). A gravimeter whose axis
    is off the vertical by theta reads g cos(theta) (Niebauer, Blitz & Constantino 2016,
    *Off-level corrections for gravity meters*, Metrologia 53, 835): an error
    g (1 - cos theta), about g theta^2 / 2.

Units: radians, seconds, m/s and m/s^2 in, milligals (1 mGal = 1e-5 m/s^2) out.
"""

from __future__ import annotations

import math

from .. import _validation as v

__all__ = ["G", "MGAL", "EARTH_RATE", "EARTH_RADIUS", "frequency_reading", "nonisochronism_reading",
           "amplitude_for", "eotvos", "heading_error_reading", "tilt_reading", "tilt_for"]

G = 9.80665
"""Standard gravity, m/s^2 (the conventional value; the readings are relative, so its precision is moot)."""

MGAL = 1e-5
"""One milligal in m/s^2."""

EARTH_RATE = 7.292115e-5
"""The Earth's rotation rate Omega, rad/s (GRS80)."""

EARTH_RADIUS = 6.371e6
"""The Earth's mean radius, m, for the V^2 / R_E term of the Eotvos correction."""


def frequency_reading(relative_frequency_error: float, g: float = G) -> float:
    """Reading (a): the gravity error of a frequency error when g = k omega0^2, first order, mGal.

    Parameters
    ----------
    relative_frequency_error : float
        d_omega / omega (signed, abs(value) < 1).
    g : float
        Gravity, m/s^2 (default :data:`G`).

    Returns
    -------
    float
        2 g d_omega / omega in mGal (signed). The first-order term of g ((1 + e)^2 - 1); the
        second-order part is e times smaller.

    Examples
    --------
    The frequency known to one part in a million reads as about 2 mGal:

    >>> from gyrograv.model.gravity import frequency_reading
    >>> round(frequency_reading(1e-6), 3)
    1.961
    """
    e = v.finite_real(relative_frequency_error, "relative_frequency_error")
    if not abs(e) < 1:
        raise ValueError(f"relative_frequency_error must be below 1 in magnitude, got {e!r}")
    g = v.positive_finite(g, "g")
    return 2.0 * g * e / MGAL


def nonisochronism_reading(A: float, g: float = G) -> float:
    """Reading (a) of the non-isochronism: the frequency shift omega A^2 / 16 read as gravity, mGal.

    ``A`` is the amplitude in radians (0 <= A < pi). Returns g A^2 / 8 in mGal, i.e.
    :func:`frequency_reading` of A^2 / 16 (the shift is a lowering of the frequency; the
    magnitude is returned).

    Parameters
    ----------
    A : float
        Amplitude, rad.
    g : float
        Gravity, m/s^2.

    Returns
    -------
    float
        mGal.

    Examples
    --------
    >>> import math
    >>> from gyrograv.model.gravity import nonisochronism_reading
    >>> round(nonisochronism_reading(math.radians(1.5)), 1)
    84.0
    """
    A = v.nonnegative_finite(A, "A")
    if not A < math.pi:
        raise ValueError(f"A must be an amplitude below pi rad, got {A!r}")
    return frequency_reading(A**2 / 16.0, g)


def amplitude_for(delta_g_mgal: float, g: float = G) -> float:
    """The amplitude whose non-isochronism reads as ``delta_g_mgal`` under reading (a), rad.

    The inverse of :func:`nonisochronism_reading`: A = sqrt(8 delta_g / g).

    Parameters
    ----------
    delta_g_mgal : float
        mGal, >= 0.
    g : float
        Gravity, m/s^2.

    Returns
    -------
    float
        rad.

    Examples
    --------
    >>> from gyrograv.model.gravity import amplitude_for, nonisochronism_reading
    >>> round(nonisochronism_reading(amplitude_for(1.0)), 9)
    1.0
    """
    dg = v.nonnegative_finite(delta_g_mgal, "delta_g_mgal")
    g = v.positive_finite(g, "g")
    return math.sqrt(8.0 * dg * MGAL / g)


def _speed_and_latitude(speed, latitude):
    speed = v.nonnegative_finite(speed, "speed")
    latitude = v.finite_real(latitude, "latitude")
    if not abs(latitude) <= math.pi / 2:
        raise ValueError(f"latitude must be in [-pi/2, pi/2] rad, got {latitude!r}")
    return speed, latitude


def eotvos(speed: float, latitude: float, heading: float) -> float:
    """Harlan's (1968) Eotvos correction 2 Omega V cos(phi) sin(alpha) + V^2 / R_E, mGal.

    Parameters
    ----------
    speed : float
        Ground speed V, m/s (>= 0).
    latitude : float
        phi, rad.
    heading : float
        alpha, rad clockwise from north.

    Returns
    -------
    float
        mGal.

    Examples
    --------
    Ten metres a second due east at 45 degrees:

    >>> import math
    >>> from gyrograv.model.gravity import eotvos
    >>> round(eotvos(10.0, math.radians(45), math.pi / 2), 1)
    104.7
    """
    speed, latitude = _speed_and_latitude(speed, latitude)
    heading = v.finite_real(heading, "heading")
    return (2.0 * EARTH_RATE * speed * math.cos(latitude) * math.sin(heading) + speed**2 / EARTH_RADIUS) / MGAL


def heading_error_reading(heading_error: float, speed: float, latitude: float) -> float:
    """Reading (b): the largest change of the Eotvos correction, over all headings, from a heading error, mGal.

    max over alpha of abs(E(alpha + d) - E(alpha)) = 2 Omega V cos(phi) * 2 abs(sin(d / 2)), which is
    2 Omega V cos(phi) abs(d) to first order (the worst heading is north or south, where
    sin(alpha) changes fastest). ``heading_error`` d in rad, ``speed`` in m/s, ``latitude`` in rad.

    Parameters
    ----------
    heading_error : float
        rad.
    speed : float
        m/s.
    latitude : float
        rad.

    Returns
    -------
    float
        mGal.

    Examples
    --------
    >>> import math
    >>> from gyrograv.model.gravity import heading_error_reading
    >>> round(heading_error_reading(math.radians(1), 10.0, math.radians(45)), 2)
    1.8
    """
    d = v.finite_real(heading_error, "heading_error")
    speed, latitude = _speed_and_latitude(speed, latitude)
    return 2.0 * EARTH_RATE * speed * math.cos(latitude) * 2.0 * abs(math.sin(d / 2.0)) / MGAL


def tilt_reading(theta: float, g: float = G) -> float:
    """Reading (c): the gravity error g (1 - cos theta) of a sensitivity axis tilted by theta, mGal.

    Evaluated as 2 g sin^2(theta / 2), which keeps its digits for small theta (it is
    g theta^2 / 2 to within a fraction theta^2 / 12).

    Parameters
    ----------
    theta : float
        Tilt, rad.
    g : float
        Gravity, m/s^2.

    Returns
    -------
    float
        mGal.

    Examples
    --------
    >>> from gyrograv.model.gravity import tilt_reading
    >>> round(tilt_reading(1e-4), 5)
    0.0049
    """
    theta = v.finite_real(theta, "theta")
    g = v.positive_finite(g, "g")
    return 2.0 * g * math.sin(theta / 2.0) ** 2 / MGAL


def tilt_for(delta_g_mgal: float, g: float = G) -> float:
    """The tilt whose error :func:`tilt_reading` is ``delta_g_mgal``, rad (the inverse on [0, pi]).

    Parameters
    ----------
    delta_g_mgal : float
        mGal, >= 0.
    g : float
        Gravity, m/s^2.

    Returns
    -------
    float
        rad.

    Examples
    --------
    >>> from gyrograv.model.gravity import tilt_for, tilt_reading
    >>> round(tilt_reading(tilt_for(1.0)), 9)
    1.0
    """
    dg = v.nonnegative_finite(delta_g_mgal, "delta_g_mgal")
    g = v.positive_finite(g, "g")
    if not dg * MGAL <= 2.0 * g:
        raise ValueError(f"delta_g_mgal must be at most 2 g (a tilt of pi), got {dg!r}")
    return 2.0 * math.asin(math.sqrt(dg * MGAL / (2.0 * g)))
