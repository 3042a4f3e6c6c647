"""Tests for gyrograv.classical (turning points, transits); the spike finder is tested in test_spikes.py.

Three themes: records given by their logged time stamps, spikes found in a raw record and
dropped, and a standard error that counts the readings neighbouring parts share.
"""

import dataclasses

import numpy as np
import pytest
from scipy import stats

from gyrograv._validation import MAX_ANGLE
from gyrograv.estimators import classical as C
from gyrograv.model.motion import simulate
from gyrograv.model.scenario import NOMINAL as S
from gyrograv.units import ARCSEC

N_NOMINAL = S.n_samples(3.5)  # 1471 samples at 1 s


def nominal_at(t):
    """The nominal noise-free record (every source on) at the instants t (>= 0)."""
    return simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=S.omega0, xi=S.damping,
                    disturbance=S.disturbance())


# --- the classical methods ----------------------------------------------------------------------

def test_turning_points_are_the_extremes():
    t, psi, _ = S.simulate_record(3, sources=())
    times, u = C.turning_points(psi, 1.0)
    assert u.size == 6
    assert np.allclose(np.abs(u - S.R), S.amplitude, rtol=1e-5)  # quartic fit: x^6 term left, ~0.05 arcsec
    # extremes of R + A sin(w t + beta) at w t + beta = pi/2 + k pi
    expected = ((np.pi / 2 - S.phase) % np.pi + np.pi * np.arange(6)) / S.omega0
    np.testing.assert_allclose(times, expected, atol=1e-3)


def test_schuler_mean_cancels_damping_and_transit_recovers_R():
    t, psi, _ = S.simulate_record(3, sources=("damping",))
    assert C.fit_turning_points(psi, 1.0).R == pytest.approx(S.R, abs=0.01 * ARCSEC)
    # The transit method is not immune to damping: in a decaying swing the durations above and
    # below the zero are not those of a steady one (measured 0.32 arcsec at the nominal damping
    # over three periods), so it is held to 0.5 arcsec here, against 7.5 arcsec for LSQ.
    assert C.fit_transit(psi, 1.0).R == pytest.approx(S.R, abs=0.5 * ARCSEC)
    plain = np.mean(C.turning_points(psi, 1.0)[1])  # a plain mean of turning points is biased by damping
    assert abs(plain - S.R) > 10 * ARCSEC


def test_classical_methods_need_enough_swings():
    t, psi, _ = S.simulate_record(0.8, sources=())
    with pytest.raises(ValueError, match=">= 3 turning points|no complete"):
        C.fit_turning_points(psi, 1.0)
    with pytest.raises(ValueError, match="zero must lie"):
        C.fit_transit(psi + 1.0, 1.0)  # the zero outside the swing


# --- 1. time stamps as logged ------------------------------------------------------------------

@pytest.mark.parametrize("dt, tp_R, transit_R, tp_time, tp_reading", [
    # computed by the previous version (uniform step only, no spike rejection), seed 5
    (1.0, 0.0002970047100783961, 0.0002988266366268727, 274.83781558234085, -0.02569551426297493),
    (5.0, 0.00029830009903671626, 0.00029244604259325604, 274.70028254333664, -0.025696597085411922),
])
def test_positional_dt_calls_give_the_previous_numbers(dt, tp_R, transit_R, tp_time, tp_reading):
    _, psi, _ = dataclasses.replace(S, sampling_step=dt).simulate_record(3.5, noise=True, rng=np.random.default_rng(5))
    times, u = C.turning_points(psi, dt)
    assert (times[1], u[1]) == (pytest.approx(tp_time, rel=1e-12), pytest.approx(tp_reading, rel=1e-12))
    tp, transit = C.fit_turning_points(psi, dt), C.fit_transit(psi, dt)
    assert tp.R == pytest.approx(tp_R, rel=1e-12) and transit.R == pytest.approx(transit_R, rel=1e-12)
    assert tp.rejected == transit.rejected == 0  # a clean record loses nothing to the spike search


@pytest.fixture(scope="module")
def noisy_nominal():
    t, clean, _ = S.simulate_record(3.5)
    return t, clean + np.random.default_rng(8).normal(0, S.noise_sd, t.size)


@pytest.mark.parametrize("method", [C.fit_turning_points, C.fit_transit])
def test_an_epoch_leaves_R_unchanged_and_t_matches_dt(noisy_nominal, method):
    t, psi = noisy_nominal
    by_dt = method(psi, 1.0)
    for stamps in (t, t + 1.7e9, t + 123.25):  # a Unix-time epoch shifts out in time_grid
        by_t = method(psi, t=stamps)
        assert abs(by_t.R - by_dt.R) <= 1e-9 * by_dt.standard_error
        assert by_t.standard_error == pytest.approx(by_dt.standard_error, rel=1e-9)
    times_dt, u_dt = C.turning_points(psi, 1.0)
    times_t, u_t = C.turning_points(psi, t=t + 1.7e9)  # on the clock of t
    np.testing.assert_allclose(times_t - 1.7e9, times_dt, atol=1e-6)
    np.testing.assert_allclose(u_t, u_dt, rtol=1e-12)


@pytest.mark.parametrize("method", [C.fit_turning_points, C.fit_transit])
def test_jitter_and_dropped_samples_move_R_well_under_its_standard_error(method):
    """2 ms timing jitter and 12 dropped samples (one of them a run of three), the same noise."""
    rng = np.random.default_rng(30)
    t = np.arange(N_NOMINAL, dtype=float)
    jittered = t + rng.normal(0, 0.002, t.size)
    jittered[0] = 0.0
    noise = rng.normal(0, S.noise_sd, t.size)
    keep = np.ones(t.size, dtype=bool)
    keep[rng.choice(np.arange(10, t.size - 10), 9, replace=False)] = False
    keep[700:703] = False
    uniform = method(nominal_at(t) + noise, 1.0)
    logged = method((nominal_at(jittered) + noise)[keep], t=jittered[keep] + 1.7e9)
    assert logged.rejected == 0
    assert abs(logged.R - uniform.R) < 0.2 * uniform.standard_error


def test_a_window_with_too_few_samples_for_the_quartic_is_refused():
    t = np.arange(N_NOMINAL, dtype=float)
    peak = ((np.pi / 2 - S.phase) % np.pi + 2 * np.pi) / S.omega0  # the third turning point, ~485 s
    sparse = np.abs(t - peak) < 100
    keep = ~sparse | (np.round(t) % 25 == 0)  # one sample in 25 within 100 s of it
    with pytest.raises(ValueError, match="quartic needs >= 5"):
        C.fit_turning_points(nominal_at(t)[keep], t=t[keep])


def test_time_input_validation():
    t, psi = np.arange(500.0), np.zeros(500)
    with pytest.raises(ValueError, match="give either dt"):
        C.fit_turning_points(psi, 1.0, t=t)
    with pytest.raises(ValueError, match="give either dt"):
        C.turning_points(psi)
    with pytest.raises(ValueError, match="one time per sample"):
        C.fit_transit(psi, t=t[:-1])
    with pytest.raises(ValueError, match="strictly increasing"):
        C.fit_transit(psi, t=t[::-1])
    with pytest.raises(ValueError, match="shape \\(n,\\)"):
        C.fit_turning_points(np.zeros((2, 500)), 1.0)


# --- 2. spikes (the finder itself is tested in test_spikes.py) ----------------------------------

@pytest.mark.parametrize("method", [C.fit_turning_points, C.fit_transit])
def test_eight_large_spikes_no_longer_bias_the_classical_methods(method):
    """Eight spikes of 300-800'' (random signs and places) in the nominal 3.5-period record.
    Without rejection the previous version was off by tens to hundreds of arcseconds (turning
    points: -5.5'' mean, 346'' RMS over 100 such records, transits +69'' and 332''), mostly where
    a spike made it skip a turning point and pair the wrong ones; that is now refused instead,
    and the rest are still off by more than 2 SE in half (turning points) and a quarter
    (transits) of the records. With rejection R moves by a few hundredths of its standard
    error (measured over 100 records: bias -0.0003'' and RMS 0.014'' for turning points,
    -0.004'' and 0.026'' for transits, against standard errors of 1.2'' and 0.9'')."""
    t, clean, _ = S.simulate_record(3.5)
    shifts, se, raw = [], [], []
    for seed in range(40):
        r = np.random.default_rng(seed)
        psi = clean + r.normal(0, S.noise_sd, t.size)
        spiked = psi.copy()
        spiked[r.choice(t.size, 8, replace=False)] += r.choice([-1, 1], 8) * r.uniform(300, 800, 8) * ARCSEC
        fit = method(spiked, 1.0)
        assert fit.rejected == 8
        base = method(psi, 1.0)
        shifts.append(fit.R - base.R)
        se.append(base.standard_error)
        try:
            raw.append(method(spiked, 1.0, reject_spikes=False).R - base.R)
        except ValueError:
            raw.append(np.inf)  # a turning point that cannot be located: refused
    shifts, se, raw = map(np.array, (shifts, se, raw))
    assert abs(np.mean(shifts)) < 0.05 * np.median(se)
    assert np.sqrt(np.mean(shifts**2)) < 0.1 * np.median(se)
    assert np.mean(np.abs(raw) > 2 * se) >= 0.2  # without rejection (measured: 50 % and 25 % of the records)


# --- 3. the standard error ---------------------------------------------------------------------

@pytest.mark.parametrize("K", range(2, 9))
def test_band_matrix_closed_forms(K):
    M = C.band_matrix(K)
    c = M.sum(axis=0) / (4 * K)
    assert c @ c == pytest.approx((16 * K - 12) / (16 * K**2))
    P = np.eye(K) - 1.0 / K
    assert np.trace(P @ M @ M.T) == pytest.approx(6 * K - 16 + 12 / K)


def test_standard_error_is_exact_for_independent_readings():
    """Readings u_j ~ N(0, 1) iid, K = 5 Schuler means: E[SE^2] = Var R-hat, and R-hat +/- 2 SE
    covers as t with K - 2 = 3 degrees of freedom (0.861), within 3 binomial sd."""
    K, draws = 5, 4000
    u = np.random.default_rng(1).normal(size=(draws, K + 2))
    N = (u[:, :-2] + 2 * u[:, 1:-1] + u[:, 2:]) / 4
    se = np.array([C.band_mean_standard_error(n)[0] for n in N])
    R = N.mean(axis=1)
    var = (16 * K - 12) / (16 * K**2)  # s^2 c'c with s = 1
    assert np.mean(se**2) / var == pytest.approx(1.0, abs=3 * np.sqrt(2 / (K - 2) / draws) * 1.5)
    assert np.var(R) / var == pytest.approx(1.0, abs=3 * np.sqrt(2 / draws))
    p = 2 * stats.t.cdf(2, K - 2) - 1
    assert abs(np.mean(np.abs(R) <= 2 * se) - p) <= 3 * np.sqrt(p * (1 - p) / draws)
    assert C.band_mean_standard_error(N[0])[1] == K - 2
    assert C.band_mean_standard_error(N[0, :2]) == (float("inf"), 0)


def _coverage(method, reject_spikes=False):
    """R errors, standard errors, the previous (independent-parts) standard errors and dof over
    400 white-noise records of the nominal 3.5-period swing with no other error source, the case
    in which both methods are unbiased (checked below). The spike search flags nothing in such
    records (test_no_clean_sample_is_flagged), so it is left out here to keep the test short."""
    t, clean, _ = S.simulate_record(3.5, sources=())
    err, se, old, dof = [], [], [], set()
    for seed in range(400):
        fit = method(clean + np.random.default_rng(seed).normal(0, S.noise_sd, t.size), 1.0, reject_spikes=reject_spikes)
        err.append(fit.R - S.R)
        se.append(fit.standard_error)
        old.append(np.std(fit.parts, ddof=1) / np.sqrt(fit.parts.size))
        dof.add(fit.dof)
    return np.array(err), np.array(se), np.array(old), dof


@pytest.mark.parametrize("method", [C.fit_turning_points, C.fit_transit])
def test_two_standard_errors_cover_as_t_says_and_the_old_formula_undercovers(method):
    """Share of 400 records with |R-hat - R| <= 2 SE, against p = P(|t_dof| <= 2) (0.861 for the
    5 parts and 3 degrees of freedom of 3.5 periods): |share - p| <= 3 sqrt(p (1 - p) / 400),
    three binomial standard deviations (0.052). Measured: turning points 0.863, transits 0.858;
    with std(parts) / sqrt(K), 0.608 and 0.650."""
    err, se, old, dof = _coverage(method)
    assert dof == {3}
    assert abs(np.mean(err)) < 3 * np.std(err) / np.sqrt(err.size)  # unbiased in this case
    p = 2 * stats.t.cdf(2, 3) - 1
    tolerance = 3 * np.sqrt(p * (1 - p) / err.size)
    assert abs(np.mean(np.abs(err) <= 2 * se) - p) <= tolerance
    assert np.mean(np.abs(err) <= 2 * old) < p - tolerance  # the parts are not independent
    assert np.median(se / old) > 1.5


def test_the_alternation_damping_leaves_does_not_inflate_the_standard_error():
    """Noise-free, damped, 10.5 periods: the Schuler means alternate by ~0.04'' about R. Scatter
    measured in the parts' metric with a level alone would read that as noise (0.56''); fitted
    as a nuisance it is not (0.005'')."""
    t, psi, _ = S.simulate_record(10.5, sources=("nonlinearity", "damping"))
    fit = C.fit_turning_points(psi, 1.0)
    assert fit.standard_error < 0.02 * ARCSEC and fit.dof == fit.parts.size - 2
    K = fit.parts.size
    M = C.band_matrix(K)
    G = np.linalg.inv(M @ M.T / 16)
    one = np.ones(K)
    r = fit.parts - (one @ G @ fit.parts) / (one @ G @ one)
    c = M.sum(axis=0) / (4 * K)
    assert np.sqrt(r @ G @ r / (K - 1) * (c @ c)) > 0.2 * ARCSEC


def test_model_bias_is_zero_on_an_undamped_swing_and_found_on_a_damped_one():
    """The transit method on noiseless records: no bias without damping (to the interpolation of the
    crossings), a bias of arcseconds at 5 % damping per period, which fit_recording warns of."""
    import math

    from gyrograv import fit_recording
    from gyrograv.estimators.classical import model_bias
    from gyrograv.model.motion import signal

    t = np.arange(0.0, 6 * 420.0, 1.0)
    omega = 2 * math.pi / 420
    xi = -math.log(0.95) / 420
    flat = signal(t, 60 * ARCSEC, 1800 * ARCSEC, 1200 * ARCSEC, omega, 0.0)
    damped = signal(t, 60 * ARCSEC, 1800 * ARCSEC, 1200 * ARCSEC, omega, xi)
    assert abs(model_bias("transit", flat, t, 60 * ARCSEC)) < 0.05 * ARCSEC
    assert abs(model_bias("transit", damped, t, 60 * ARCSEC)) > 1.0 * ARCSEC
    noise = np.random.default_rng(3).normal(0, 2 * ARCSEC, t.size)
    assert not any("biased" in w for w in fit_recording(flat + noise, t, method="transit").warnings)
    warned = [w for w in fit_recording(damped + noise, t, method="transit").warnings if "biased" in w]
    assert warned and "5.0% of the amplitude per period" in warned[0]
    with pytest.raises(ValueError, match="method must be"):
        model_bias("lsq", flat, t, 0.0)


# --- reproducers of the long fuzz profile (tests/test_fuzz.py, GYROGRAV_FUZZ=long) ----------------

@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("index, value", [(2, 1.7976931348623157e308), (0, 1e300)])
def test_turning_points_refuse_a_record_beyond_the_angle_bound(index, value):
    """The fuzz's record (2.9 periods, 60 samples at 20 s) with one sample of 1.8e308 overflowed the
    quartic's derivative (RuntimeWarning in polyder): turning_points, which does not rescale the record,
    refuses any beyond 1e100 rad naming psi; at the bound its turning points are those of the record
    unscaled. fit_turning_points and fit_transit divide by the record's largest value first, and take
    a record of 1e150 rad."""
    w, dt = 2 * np.pi / 420.0, 20.0
    t = np.arange(60) * dt
    psi = 60 * ARCSEC + 0.026 * np.sin(w * t + 0.6) + np.random.default_rng(0).normal(0, 1e-5, 60)
    spoiled = psi.copy()
    spoiled[index] = value
    with pytest.raises(ValueError, match=r"psi must be in radians: the largest \|value\| is 1(\.8)?e\+30\d, beyond 1e\+100"):
        C.turning_points(spoiled, dt)
    scale = MAX_ANGLE / np.max(np.abs(psi))
    times, readings = C.turning_points(psi * scale, dt)
    plain_times, plain_readings = C.turning_points(psi, dt)
    np.testing.assert_allclose(times, plain_times, rtol=1e-12)
    np.testing.assert_allclose(readings / scale, plain_readings, rtol=1e-12)
    assert np.isfinite(C.fit_turning_points(psi * 1e150 / 0.03, dt).R)
    assert np.isfinite(C.fit_transit((psi - psi.mean()) * 1e150 / 0.03, dt).R)
