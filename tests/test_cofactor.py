"""Tests for gyrograv.cofactor: the closed-form sums (8) and the Cramer/cofactor route."""

import mpmath
import numpy as np
import pytest

import gyrograv as g
from gyrograv.estimators.cofactor import (
    COFACTOR_RTOL,
    closed_form_sums,
    cramer_inverse,
    normal_matrix,
    paper_R_coefficients,
)
from gyrograv.estimators.lsq import design_matrix

from support import random_well_conditioned_cases


def relative_difference(a, b, psi):
    """max |a - b| over R, Ac, As, relative to max(|R|, |Ac|, |As|, max |psi|) of b."""
    scale = max(abs(b.R), abs(b.Ac), abs(b.As), float(np.max(np.abs(psi))))
    return max(abs(a.R - b.R), abs(a.Ac - b.Ac), abs(a.As - b.As)) / scale


@pytest.mark.parametrize("n", [3, 4, 5, 17, 1000])
@pytest.mark.parametrize("gamma", [1e-3, 0.2, 1.3, 3.0])
def test_closed_form_sums_equal_explicit_sums(n, gamma):
    """Independent route: the explicit sums over k, in 40-digit arithmetic."""
    sums = closed_form_sums(n, gamma, dps=40)
    with mpmath.workdps(40):
        g_ = mpmath.mpf(gamma)
        s = [mpmath.sin(g_ * k) for k in range(n)]
        c = [mpmath.cos(g_ * k) for k in range(n)]
        explicit = {
            "sin": mpmath.fsum(s), "cos": mpmath.fsum(c),
            "sin2": mpmath.fsum(x * x for x in s), "cos2": mpmath.fsum(x * x for x in c),
            "sincos": mpmath.fsum(x * y for x, y in zip(s, c)),
        }
        for key, value in explicit.items():
            assert abs(sums[key] - value) <= mpmath.mpf(10) ** -30 * max(1, abs(value))


def test_normal_matrix_is_HtH():
    n, gamma = 40, 0.37
    H = design_matrix(n, gamma)
    np.testing.assert_allclose(np.array(normal_matrix(n, gamma), dtype=float), H.T @ H, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("n, gamma", [(3, 1.0), (10, 0.3), (1000, 0.01), (7, 2.9)])
def test_cramer_inverse_is_the_inverse(n, gamma):
    M, det = cramer_inverse(n, gamma, dps=50)
    C = np.array(normal_matrix(n, gamma), dtype=float)
    np.testing.assert_allclose(M @ C, np.eye(3), atol=1e-9)
    assert det == pytest.approx(np.linalg.det(C), rel=1e-6)


@pytest.mark.parametrize("n, gamma", [(3, 1.0), (10, 0.3), (1000, 0.01), (7, 2.9), (12345, 0.002)])
def test_paper_R_form_equals_first_row_of_cramer(n, gamma):
    k1, k2, k3, K = paper_R_coefficients(n, gamma, dps=60)
    M, _ = cramer_inverse(n, gamma, dps=60)
    np.testing.assert_allclose([float(k1 / K), float(k2 / K), float(k3 / K)], M[0], rtol=1e-13)


@pytest.mark.parametrize("n, gamma, rng", random_well_conditioned_cases(300, seed=21))
def test_cofactor_agrees_with_qr_over_the_users_range(n, gamma, rng):
    """The contract: 1e-9 relative wherever the record covers >= 0.1 period, n in 3..1e5,
    gamma in [1e-4, pi - 0.01], with offsets, amplitudes and noise over several decades."""
    dt = float(rng.uniform(0.01, 10.0))
    omega = gamma / dt
    t = g.sample_times(n, dt)
    R = float(rng.choice([-1, 1]) * 10 ** rng.uniform(-4, 0))
    A = float(10 ** rng.uniform(-4, -0.5))
    psi = R + A * np.sin(omega * t + rng.uniform(0, 2 * np.pi)) + 10 ** rng.uniform(-8, -3) * rng.standard_normal(n)
    assert relative_difference(g.fit_lsq_cofactor(psi, dt, omega), g.fit_lsq(psi, dt, omega), psi) < 1e-9


@pytest.mark.parametrize("n, gamma", [(3, np.pi - 1e-3), (10, np.pi - 1e-3), (4, 0.25), (5000, 2e-4)])
def test_naive_double_closed_form_fails_where_the_guarded_one_does_not(n, gamma):
    """Measured: in double precision the closed forms lose more than 1e-9 here (inside the
    user's range), while the multiple-precision route still agrees with QR."""
    M_double, _ = cramer_inverse(n, gamma, dps=None)
    M_exact, _ = cramer_inverse(n, gamma, dps=80)
    naive_error = np.max(np.abs(M_double - M_exact)) / np.max(np.abs(M_exact))
    psi = 0.01 + 0.05 * np.sin(gamma * np.arange(n) + 0.7)
    guarded = relative_difference(g.fit_lsq_cofactor(psi, 1.0, gamma), g.fit_lsq(psi, 1.0, gamma), psi)
    assert guarded < 1e-12
    if (n, gamma) in [(3, np.pi - 1e-3), (10, np.pi - 1e-3)]:
        assert naive_error > 1e-9


def test_naive_double_route_breaks_down_completely_at_tiny_gamma():
    with pytest.raises(ValueError, match="cancelled completely"):
        cramer_inverse(3, 1e-4, dps=None)


@pytest.mark.parametrize("n, gamma", [(3, 0.1), (100, 1e-3), (4, np.pi - 1e-5)])
def test_ill_conditioned_records_are_refused_not_answered_wrongly(n, gamma):
    psi = 0.01 + 0.05 * np.sin(gamma * np.arange(n) + 0.7)
    with pytest.raises(ValueError, match="cannot guarantee"):
        g.fit_lsq_cofactor(psi, 1.0, gamma)
    g.fit_lsq(psi, 1.0, gamma)  # QR still answers: it does not square the condition number


def test_batch_equals_single_records():
    rng = np.random.default_rng(8)
    n, gamma = 300, 0.05
    batch = 0.01 + 0.05 * np.sin(gamma * np.arange(n) + rng.uniform(0, 6, size=(5, 1))) + rng.normal(0, 1e-4, (5, n))
    est = g.fit_lsq_cofactor(batch, 1.0, gamma)
    assert np.shape(est.R) == (5,)
    for j in range(5):
        one = g.fit_lsq_cofactor(batch[j], 1.0, gamma)
        assert one.R == pytest.approx(est.R[j], rel=1e-13)
        assert one.phase == pytest.approx(est.phase[j], rel=1e-13)


def test_zero_record_gives_zero():
    est = g.fit_lsq_cofactor(np.zeros(10), 1.0, 0.5)
    assert (est.R, est.Ac, est.As) == (0.0, 0.0, 0.0)


def test_rtol_constant_is_below_the_contract():
    assert COFACTOR_RTOL <= 1e-9


def test_paper_readings_and_R_from_coefficients():
    """The derived coefficients are the cofactor solution (R of LSQ); each literal reading changes what it says it changes."""
    from gyrograv.estimators import cofactor
    n, gamma = 1081, 2 * np.pi / 360
    readings = cofactor.paper_readings(n, gamma)
    assert tuple(readings) == cofactor.PAPER_READINGS
    derived = readings["derived"]
    assert derived == tuple(float(q) for q in cofactor.paper_R_coefficients(n, gamma, dps=40))
    psi = 1e-4 + 0.05 * np.sin(gamma * np.arange(n) + 0.6) + 1e-6 * np.random.default_rng(2).standard_normal(n)
    assert cofactor.R_from_coefficients(psi, gamma, derived) == pytest.approx(g.fit_lsq(psi, 1.0, gamma).R, rel=1e-9)
    k1, k2, k3, K = derived
    assert readings["k2, k3 without 4 cos(gamma/2)"] == pytest.approx((k1, k2 / (4 * np.cos(gamma / 2)), k3 / (4 * np.cos(gamma / 2)), K))
    assert readings["K without sin(gamma/2)"][:3] == derived[:3] and readings["K without sin(gamma/2)"][3] != K


def test_memoised_coefficients_change_no_result():
    """fit_lsq_cofactor keeps (det c)^-1 adj c and kappa(H) per (n, gamma): read-only, the same numbers as a
    fresh multiple-precision evaluation, and a repeated fit gives identical estimates and standard errors."""
    from gyrograv.estimators import cofactor

    n, gamma = 401, 0.37
    cofactor._accurate_inverse.cache_clear()
    cofactor._closed_form_condition.cache_clear()
    fresh = cofactor._accurate_inverse.__wrapped__(n, gamma)
    M = cofactor._accurate_inverse(n, gamma)
    assert M is cofactor._accurate_inverse(n, gamma) and not M.flags.writeable
    np.testing.assert_array_equal(M, fresh)
    rng = np.random.default_rng(5)
    psi = 0.01 + 0.05 * np.sin(gamma * np.arange(n) + 0.4) + 1e-5 * rng.standard_normal(n)
    first, second = g.fit_lsq_cofactor(psi, 1.0, gamma), g.fit_lsq_cofactor(psi, 1.0, gamma)
    assert (first.R, first.Ac, first.As, first.standard_error) == (second.R, second.Ac, second.As, second.standard_error)
    qr = g.fit_lsq(psi, 1.0, gamma)
    # the residual standard error from the regressors fit_lsq_cofactor already formed equals the QR fit's: the two
    # estimates differ by dx <= COFACTOR_RTOL * 0.06 rad, and since the residual is orthogonal to H the residual sum
    # of squares moves by |H dx|^2 only, a relative ~ (1e-11 / 1e-5)^2 = 1e-12 here; 1e-9 leaves room for rounding
    assert first.standard_error == pytest.approx(qr.standard_error, rel=1e-9)
    with pytest.raises(ValueError):
        M[0, 0] = 1.0
