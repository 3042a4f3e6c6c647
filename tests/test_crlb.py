"""Tests for gyrograv.crlb: the bound against a numerical Fisher information and Monte Carlo."""

import numpy as np
import pytest

import gyrograv as gg
from gyrograv.estimators import crlb
from gyrograv.estimators.cofactor import cramer_inverse
from gyrograv.estimators.joint import ml_estimate
from gyrograv.model.motion import CASES, sample_times, signal
from gyrograv.model.scenario import NOMINAL as S

W0 = S.omega0


def numerical_fisher(n, dt, omega, A, beta, xi, noise_sd, names, D=S.disturbance_D, tau=S.disturbance_tau):
    """Central differences of the signal itself: an independent route to J."""
    t = sample_times(n, dt)
    theta = {"R": 0.0, "Ac": A * np.cos(beta), "As": A * np.sin(beta), "omega": omega, "xi": xi, "D": D, "tau": tau}
    cols = []
    for name in names:
        h = 1e-6 * max(abs(theta[name]), 1e-3 if name != "xi" else 1e-6)
        up, down = dict(theta), dict(theta)
        up[name] += h
        down[name] -= h
        cols.append((signal(t, **up) - signal(t, **down)) / (2 * h))
    J = np.column_stack(cols)
    return J.T @ J / noise_sd**2


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("periods, beta", [(1.0, 0.3), (2.7, 2.0), (3.0, 0.6)])
def test_fisher_information_against_finite_differences(case, periods, beta):
    n = S.n_samples(periods)
    kw = dict(A=S.amplitude, beta=beta, noise_sd=S.noise_sd, xi=S.damping, D=S.disturbance_D, tau=S.disturbance_tau)
    analytic = crlb.fisher_information(n, 1.0, W0, case=case, **kw)
    numeric = numerical_fisher(n, 1.0, W0, S.amplitude, beta, S.damping, S.noise_sd, CASES[case])
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-6 * np.max(np.abs(analytic)))
    bound = crlb.cramer_rao_bound(n, 1.0, W0, case=case, **kw)
    assert bound == pytest.approx(np.linalg.inv(numeric)[0, 0], rel=1e-4)


def test_known_frequency_bound_is_the_lsq_variance():
    n = S.n_samples(3)
    bound = crlb.cramer_rao_bound(n, 1.0, W0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd)
    assert bound == pytest.approx(S.noise_sd**2 * cramer_inverse(n, W0, dps=40)[0][0, 0], rel=1e-12)


def test_bounds_are_ordered():
    n = S.n_samples(2.3)
    b = [crlb.cramer_rao_bound(n, 1.0, W0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd, xi=S.damping,
                               D=S.disturbance_D, tau=S.disturbance_tau, case=c) for c in CASES]
    assert b[0] <= b[1] <= b[2] <= b[3]


def test_lsq_is_efficient_on_the_exact_model():
    """MSE / CRLB within Monte Carlo error of 1 (2000 records: the ratio's s.d. is about 0.03)."""
    t = S.times(2.3)
    clean = gg.simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=W0, nonlinear=False)
    records = clean + np.random.default_rng(12).normal(0, S.noise_sd, size=(2000, t.size))
    mse = np.mean((gg.fit_lsq(records, 1.0, W0).R - S.R) ** 2)
    bound = crlb.cramer_rao_bound(t.size, 1.0, W0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd)
    assert mse / bound == pytest.approx(1.0, abs=3 * np.sqrt(2 / 2000))


def test_ml_attains_the_unknown_frequency_bound():
    t = S.times(2.3)
    clean = gg.simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=W0, nonlinear=False)
    rng = np.random.default_rng(13)
    est = np.array([ml_estimate(clean + rng.normal(0, S.noise_sd, t.size), 1.0, W0 * (1 + 1e-3)).R for _ in range(300)])
    bound = crlb.cramer_rao_bound(t.size, 1.0, W0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd,
                                  case="frequency_unknown")
    assert np.mean((est - S.R) ** 2) / bound == pytest.approx(1.0, abs=3 * np.sqrt(2 / 300))


def test_bad_input():
    with pytest.raises(ValueError, match="case must be"):
        crlb.cramer_rao_bound(100, 1.0, W0, A=0.02, beta=0.1, noise_sd=1e-5, case="everything")
    with pytest.raises(ValueError, match="singular"):
        crlb.cramer_rao_bound(100, 1.0, W0, A=0.0, beta=0.1, noise_sd=1e-5, case="frequency_unknown")
    with pytest.raises(ValueError, match="finite disturbance time constant"):
        crlb.cramer_rao_bound(100, 1.0, W0, A=0.02, beta=0.1, noise_sd=1e-5, case="frequency_damping_disturbance_unknown")
    with pytest.raises(ValueError, match="noise_sd must be > 0"):
        crlb.cramer_rao_bound(100, 1.0, W0, A=0.02, beta=0.1, noise_sd=0.0)
    with pytest.raises(ValueError, match="n must be >= 3"):
        crlb.fisher_information(2, 1.0, W0, A=0.02, beta=0.1, noise_sd=1e-5)


def test_the_cases_say_what_is_unknown():
    assert CASES["frequency_unknown"] == ("R", "Ac", "As", "omega")
    with pytest.raises(ValueError, match="case must be one of"):
        crlb.cramer_rao_bound(10, 1.0, W0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd, case="frequency")


# --- reproducers of the long fuzz profile (tests/test_fuzz.py, GYROGRAV_FUZZ=long) ----------------

@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("function", [crlb.cramer_rao_bound, crlb.fisher_information])
def test_a_disturbance_beyond_the_angle_bound_is_refused(function):
    """D = 1.8e308 (the fuzz's draw) made D t / tau^2 in the Jacobian inf, and 0 * inf NaN (a
    RuntimeWarning): |D| is bounded by 1e100 rad, and refused naming D; at the bound, with a time
    constant of 1 s as in the fuzz's call and every case, the answer is finite."""
    base = dict(A=0.02, beta=0.6, noise_sd=1e-5)
    with pytest.raises(ValueError, match=r"D must be an angle in radians, \|D\| <= 1e\+100, got 1.797"):
        function(60, 20.0, 2 * np.pi / 420.0, D=1.7976931348623157e308, **base)
    with pytest.raises(ValueError, match=r"D must be an angle"):
        function(60, 20.0, 2 * np.pi / 420.0, D=-1.0000000000000002e100, tau=1.0, **base)
    for case in CASES:
        for D in (1e100, -1e100):
            out = function(60, 20.0, 2 * np.pi / 420.0, D=D, tau=1.0, case=case, **base)
            assert np.all(np.isfinite(out))
