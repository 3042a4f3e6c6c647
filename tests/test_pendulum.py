"""Tests for gyrograv.pendulum: the Lindstedt solution against the integrated equation (1)."""

import numpy as np
import pytest
from scipy.special import ellipk

import gyrograv as gg
from gyrograv.model import pendulum as P
from gyrograv.model import symbolic as S

OMEGA0 = 2 * np.pi / 420.0


def test_lindstedt_derivation():
    r = S.lindstedt_poincare()
    a = r["a"]
    assert r["q"] == sp_rational(-1, 8)
    assert r["solves"]
    assert (r["frequency"] - (1 - a**2 / 16)).expand() == 0
    assert (r["exact_series"] - (1 - a**2 / 16 + a**4 / 3072)).expand() == 0


def sp_rational(p, q):
    import sympy as sp

    return sp.Rational(p, q)


def test_exact_frequency_is_the_elliptic_integral_and_its_series():
    for a in (0.01, 0.1, 0.5):
        assert P.exact_frequency(a, OMEGA0) == pytest.approx(OMEGA0 * np.pi / (2 * ellipk(np.sin(a / 2) ** 2)), rel=1e-15)
        assert P.exact_frequency(a, OMEGA0) / OMEGA0 == pytest.approx(1 - a**2 / 16 + a**4 / 3072, abs=2 * a**6 / 1000)


@pytest.mark.parametrize("A", [0.02, 0.05, 0.1, 0.2])
def test_lindstedt_solution_error_scales_like_A5(A):
    """First order leaves O(A^5) (the A^4 frequency term times A over the record): the error over
    three periods divided by A^5 stays constant (measured 0.0177 to 0.018 for A = 0.01 to 0.2)."""
    t = np.linspace(0, 3 * 420.0, 2001)
    A0, b0 = P.match_initial_conditions(A, 0.6, OMEGA0)
    phi, _ = gg.model.integrate_precession(t, A=A, beta=0.6, omega0=OMEGA0)
    error = np.max(np.abs(phi - P.lindstedt_solution(t, A0=A0, beta0=b0, omega0=OMEGA0)))
    assert 0.015 < error / A**5 < 0.021


def test_matched_initial_conditions_reproduce_simulate():
    A0, b0 = P.match_initial_conditions(0.1, 1.0, OMEGA0)
    phi = P.lindstedt_solution([0.0], A0=A0, beta0=b0, omega0=OMEGA0)
    assert phi[0] == pytest.approx(0.1 * np.sin(1.0), rel=1e-13)


def test_turning_amplitude_from_energy():
    a = P.turning_amplitude(0.2, 0.3, OMEGA0)
    t = np.linspace(0, 420.0, 20001)
    phi, _ = gg.model.integrate_precession(t, A=0.2, beta=0.3, omega0=OMEGA0)
    assert np.max(phi) == pytest.approx(a, rel=1e-7)


def test_bad_input():
    with pytest.raises(ValueError):
        P.exact_frequency(4.0, OMEGA0)
    with pytest.raises(ValueError):
        P.turning_amplitude(2.5, 0.0, OMEGA0)  # phi'(0)^2 / 2 > 2 omega0^2: it rotates
    with pytest.raises(ValueError):
        P.lindstedt_frequency(0.1, 0.0)
