"""Tests for gyrograv.kalman: the filters against LSQ, against filterpy, and on bad input."""

import numpy as np
import pytest

import gyrograv as gg
from gyrograv.estimators import kalman
from gyrograv.estimators.kalman import fit_kalman, oscillator_transition
from gyrograv.model.scenario import NOMINAL as S

W0 = S.omega0


@pytest.fixture(scope="module")
def records():
    t = S.times(2.3)
    clean = gg.simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=W0, xi=S.damping, nonlinear=False)
    return clean + np.random.default_rng(4).normal(0, S.noise_sd, size=(5, t.size))


def test_static_filter_with_diffuse_prior_is_batch_lsq(records):
    kf = fit_kalman(records, 1.0, W0, noise_sd=S.noise_sd)
    lsq = gg.fit_lsq(records, 1.0, W0)
    np.testing.assert_allclose(kf.state, lsq.state, rtol=0, atol=1e-12 * np.max(np.abs(lsq.state)))
    # and every intermediate state is the LSQ estimate of that prefix
    for k in (100, 700):  # (three-sample prefixes are too ill-conditioned to compare to 1e-11)
        prefix = gg.fit_lsq(records[:, :k], 1.0, W0)
        np.testing.assert_allclose(kf.history[:, k - 1], prefix.state, rtol=0, atol=1e-11 * np.max(np.abs(prefix.state)))


def test_static_filter_with_a_prior_is_regularised_lsq_and_tends_to_lsq(records):
    """x = (P0^-1 + H^T H / s^2)^-1 (P0^-1 x0 + H^T psi / s^2), and x - x_LSQ ~ 1/prior_sd^2."""
    psi = records[0]
    H = gg.lsq.design_matrix(psi.size, W0)
    lsq = gg.fit_lsq(psi, 1.0, W0).state
    gaps = []
    for prior_sd in (1e-4, 1e-3, 1e-2):
        kf = fit_kalman(psi, 1.0, W0, noise_sd=S.noise_sd, prior_sd=prior_sd)
        P0inv = np.eye(3) / prior_sd**2
        x0 = np.array([psi[0], 0.0, 0.0])
        exact = np.linalg.solve(P0inv + H.T @ H / S.noise_sd**2, P0inv @ x0 + H.T @ psi / S.noise_sd**2)
        np.testing.assert_allclose(kf.state, exact, rtol=0, atol=1e-10 * np.max(np.abs(exact)))
        gaps.append(np.max(np.abs(kf.state - lsq)))
    slopes = np.diff(np.log(gaps)) / np.log(10)
    assert np.all(np.abs(slopes + 2) < 0.1)


@pytest.mark.parametrize("variant", ["static", "oscillator"])
def test_vectorised_linear_filters_equal_filterpy(records, variant):
    kw = dict(noise_sd=S.noise_sd, variant=variant, xi=S.damping if variant == "oscillator" else 0.0)
    a = fit_kalman(records, 1.0, W0, **kw)
    b = fit_kalman(records, 1.0, W0, engine="filterpy", **kw)
    scale = np.max(np.abs(b.history), axis=(0, 1))
    assert np.all(np.max(np.abs(a.history - b.history), axis=(0, 1)) <= 1e-9 * scale)
    np.testing.assert_allclose(a.covariance, b.covariance, rtol=1e-9, atol=1e-9 * np.max(np.abs(b.covariance)))


def test_vectorised_ukf_equals_filterpy(records):
    kw = dict(noise_sd=S.noise_sd, variant="ukf", xi=S.damping)
    a = fit_kalman(records[:3], 1.0, W0, **kw)
    b = fit_kalman(records[:3], 1.0, W0, engine="filterpy", **kw)
    diff = np.max(np.abs(a.history - b.history), axis=(0, 1)) / np.max(np.abs(b.history), axis=(0, 1))
    # The estimate R agrees to 1e-9 (measured 4e-11). The other states do not: the unscented
    # filter feeds each step's rounding (Cholesky factors and weighted sums are formed in a
    # different order by numpy and by filterpy) through a nonlinear update, and the barely
    # observable phi' and xi amplify it (measured 6e-9 for phi and omega, 2e-7 for phi', 3e-6
    # for xi over 2.3 periods). They are held to 1e-5, and this comment is why.
    assert diff[0] <= 1e-9
    assert np.all(diff[1:] <= 1e-5)


def test_oscillator_filter_removes_the_damping_bias():
    """With xi known and modelled, the oscillator filter has no damping error; LSQ has one
    (7.5 arcsec at three whole periods, against a noise-limited spread of 0.06 arcsec)."""
    t = S.times(3)
    clean = gg.simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=W0, xi=S.damping, nonlinear=False)
    records = clean + np.random.default_rng(5).normal(0, S.noise_sd, size=(20, t.size))
    spread = S.noise_sd / np.sqrt(t.size)
    lsq = gg.fit_lsq(records, 1.0, W0).R
    osc = fit_kalman(records, 1.0, W0, noise_sd=S.noise_sd, variant="oscillator", xi=S.damping).R
    assert abs(np.mean(osc) - S.R) < 3 * spread
    assert abs(np.mean(lsq) - S.R) > 50 * spread


def test_ukf_learns_the_frequency():
    t = S.times(3)
    psi = gg.simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=W0, nonlinear=False) + \
        np.random.default_rng(9).normal(0, S.noise_sd, t.size)
    kf = fit_kalman(psi, 1.0, W0 * (1 + 2e-3), noise_sd=S.noise_sd, variant="ukf", omega_sd=5e-3 * W0, xi_sd=1e-5)
    # It reduces a 2e-3 frequency error at least fivefold in three periods (measured: to 2.5e-4;
    # the ML fit gets 1e-6, so the filter is far from efficient here, see notebook 4).
    assert abs(kf.state[3] / W0 - 1) < 4e-4
    assert kf.history.shape == (t.size, 5) and kf.covariance.shape == (5, 5)


def test_transition_matches_the_ode():
    from scipy.linalg import expm

    w, xi, dt = 0.02, 1e-3, 3.0
    A = np.array([[0.0, 1.0], [-w**2, -2 * xi]])
    np.testing.assert_allclose(oscillator_transition(w, xi, dt), expm(A * dt), rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(noise_sd=0.0), "noise_sd must be > 0"),
        (dict(noise_sd=1e-5, variant="ekf"), "variant must be one of"),
        (dict(noise_sd=1e-5, engine="torch"), "engine must be"),
        (dict(noise_sd=1e-5, prior_sd=-1.0), "prior_sd must be > 0"),
        (dict(noise_sd=1e-5, xi=-1.0), "xi must be >= 0"),
        (dict(noise_sd=1e-5, variant="oscillator", xi=1.0), "xi must be < omega"),
        (dict(noise_sd=1e-5, variant="ukf", omega_sd=0.0), "omega_sd must be > 0"),
    ],
)
def test_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        fit_kalman(np.zeros(50), 1.0, 0.1, **kwargs)


@pytest.mark.parametrize("psi, message", [([0.0, 1.0], "needs >= 3"), ([0.0, np.nan, 1.0], "NaN"), ([], "empty")])
def test_bad_records(psi, message):
    with pytest.raises(ValueError, match=message):
        fit_kalman(psi, 1.0, 0.1, noise_sd=1e-5)


def test_singular_gamma_is_rejected_by_the_static_filter():
    with pytest.raises(ValueError, match="singular"):
        fit_kalman(np.zeros(10), 1.0, np.pi, noise_sd=1e-5)


# --- sample times: t instead of dt ------------------------------------------------------------

def _logged_times(periods, seed):
    """Times as a logger writes them: 1 s steps jittered by up to 2 ms, a 150 s gap, a 10 s gap
    and 40 single samples dropped."""
    rng = np.random.default_rng(seed)
    t = S.times(periods)
    t = t + rng.uniform(-2e-3, 2e-3, t.size)
    keep = np.ones(t.size, bool)
    keep[300:450] = keep[700:710] = False
    keep[rng.choice(t.size, 40, replace=False)] = False
    keep[0] = True
    return np.abs(t[keep])  # t[0] is within 2 ms of 0; simulate wants t >= 0


@pytest.fixture(scope="module")
def logged():
    t = _logged_times(2.3, 1)
    clean = gg.simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=W0, xi=S.damping, nonlinear=False)
    return t, clean + np.random.default_rng(4).normal(0, S.noise_sd, size=(3, t.size))


def _kw(variant, **extra):
    return dict(noise_sd=S.noise_sd, variant=variant, xi=S.damping if variant != "static" else 0.0, **extra)


@pytest.mark.parametrize("engine", ["numpy", "filterpy"])
@pytest.mark.parametrize("variant", ["static", "oscillator", "ukf"])
def test_times_on_a_uniform_grid_give_the_dt_result(records, variant, engine, monkeypatch):
    kw = _kw(variant, engine=engine)
    # filterpy's engine runs a filter of its own, in Python, per record: one record shows how it takes the
    # stamps (the numpy engine, which filters the records side by side, gets two)
    psi = records[:2] if engine == "numpy" else records[:1]
    a = fit_kalman(psi, 1.0, W0, **kw)
    n0 = kalman.initial_samples(np.arange(psi.shape[1]) * 1.0, W0, 1.0)

    def same(b, history_from=0):
        scale = np.max(np.abs(a.history), axis=(0, 1))
        diff = np.max(np.abs(a.history[:, history_from:] - b.history[:, history_from:]), axis=(0, 1))
        assert np.all(diff <= 1e-12 * scale)
        np.testing.assert_allclose(b.covariance, a.covariance, rtol=0, atol=1e-12 * np.max(np.abs(a.covariance)))

    # stamps at an epoch, uniform: recognised as such, the uniform path (measured: bit-identical)
    same(fit_kalman(psi, omega=W0, t=1.7e9 + np.arange(psi.shape[1]), **kw))
    # the general (per-step) path forced on the same grid. Measured: identical for "oscillator" and
    # "ukf"; for "static" 1e-15 from the first period on, but up to 1e-7 before it, where sin(omega
    # t) (here) and the exact-product regressors (uniform path) differ in the last bit and the
    # minimum-norm states of the first samples, ill-conditioned, amplify that.
    real = kalman.v.time_grid
    monkeypatch.setattr(kalman.v, "time_grid", lambda n, dt=None, t=None: (*real(n, dt, t)[:2], None))
    same(fit_kalman(psi, omega=W0, t=np.arange(psi.shape[1]) * 1.0, **kw), history_from=n0)


@pytest.mark.parametrize("variant", ["static", "oscillator"])
def test_stamps_uniform_to_rounding_run_the_uniform_path(records, variant):
    t = 12345.6 + 0.7 * np.arange(records.shape[1])  # the step 0.7 s is not a double: rounding
    a = fit_kalman(records, 0.7, W0, **_kw(variant))
    b = fit_kalman(records, omega=W0, t=t, **_kw(variant))
    np.testing.assert_allclose(b.state, a.state, rtol=0, atol=1e-12 * np.max(np.abs(a.state)))  # measured 7e-15


@pytest.mark.parametrize("variant", ["static", "oscillator", "ukf"])
def test_the_epoch_does_not_matter(logged, variant):
    t, psi = logged
    a = fit_kalman(psi, omega=W0, t=t, **_kw(variant))
    b = fit_kalman(psi, omega=W0, t=t + 1.7e9, **_kw(variant))  # a Unix time: stamps rounded to 2.4e-7 s
    sd = np.sqrt(a.covariance[:, 0, 0])
    # Measured: 2e-6 SD for the linear filters, 2e-4 for the unscented one, which amplifies the
    # stamps' rounding as it does every rounding (see test_vectorised_ukf_equals_filterpy).
    assert np.all(np.abs(b.R - a.R) < (1e-4 if variant != "ukf" else 1e-2) * sd)


def test_static_filter_on_jittered_and_gapped_times_is_lstsq(logged):
    t, psi = logged
    kf = fit_kalman(psi, omega=W0, t=t, noise_sd=S.noise_sd)
    H = np.column_stack([np.ones(t.size), np.sin(W0 * (t - t[0])), np.cos(W0 * (t - t[0]))])
    for k in (100, 500, t.size):  # measured: 6e-14, 2e-15, 2e-15
        ref = np.linalg.lstsq(H[:k], psi[:, :k].T, rcond=None)[0].T
        np.testing.assert_allclose(kf.history[:, k - 1], ref, rtol=0, atol=1e-9 * np.max(np.abs(ref)))
    # the epoch is the first sample: the same fit from t + 1000 s
    shifted = fit_kalman(psi, omega=W0, t=t + 1000.0, noise_sd=S.noise_sd)
    np.testing.assert_allclose(shifted.state, kf.state, rtol=0, atol=1e-9 * np.max(np.abs(kf.state)))


@pytest.mark.parametrize("variant", ["static", "oscillator", "ukf"])
def test_engines_agree_on_logged_times(logged, variant):
    t, psi = logged
    a = fit_kalman(psi[:2], omega=W0, t=t, **_kw(variant))
    b = fit_kalman(psi[:2], omega=W0, t=t, engine="filterpy", **_kw(variant))
    diff = np.max(np.abs(a.history - b.history), axis=(0, 1)) / np.max(np.abs(b.history), axis=(0, 1))
    # measured: 1e-16 for the linear filters; for the unscented one 3e-13 (R) up to 7e-9 (xi),
    # for the reason given in test_vectorised_ukf_equals_filterpy
    assert diff[0] <= 1e-9
    assert np.all(diff[1:] <= (1e-9 if variant != "ukf" else 1e-5))
    np.testing.assert_allclose(a.covariance, b.covariance, rtol=0, atol=1e-7 * np.max(np.abs(b.covariance)))


def test_oscillator_filter_tracks_a_damped_oscillation_across_gaps():
    """Gaps of 150 s and 400 s (about a period) in three periods: the transition over each step's
    own length carries the state across, and the damping costs nothing, unlike in LSQ."""
    t = S.times(3)
    keep = np.ones(t.size, bool)
    keep[200:350] = keep[600:1000] = False
    t = t[keep]
    clean = gg.simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=W0, xi=S.damping, nonlinear=False)
    psi = clean + np.random.default_rng(5).normal(0, S.noise_sd, size=(20, t.size))
    spread = S.noise_sd / np.sqrt(t.size)
    kf = fit_kalman(psi, omega=W0, t=t, noise_sd=S.noise_sd, variant="oscillator", xi=S.damping)
    H = np.column_stack([np.ones(t.size), np.sin(W0 * t), np.cos(W0 * t)])
    lsq = np.linalg.lstsq(H, psi.T, rcond=None)[0][0]
    assert abs(np.mean(kf.R) - S.R) < 3 * spread  # measured 0.4
    assert abs(np.mean(lsq) - S.R) > 50 * spread  # measured 355
    error = kf.history[:, :, 1] - (clean - S.R)  # the filtered phi against the simulated one
    after_a_period = t > S.precession_period
    assert np.sqrt(np.mean(error[:, after_a_period] ** 2)) < 0.2 * S.noise_sd  # measured 0.085
    first_after_long_gap = np.searchsorted(t, 1000.0)
    assert np.sqrt(np.mean(error[:, first_after_long_gap] ** 2)) < 0.5 * S.noise_sd  # measured 0.06


@pytest.mark.parametrize(
    "t, message",
    [
        (np.r_[0.0, 1.0, 2.0, 3.0, 4.0, 4.0, 6.0], r"t\[5\] = 4\.0 repeats t\[4\] = 4\.0"),
        (np.r_[0.0, 1.0, 2.0, 1.5, 4.0, 5.0, 6.0], r"t\[3\] = 1\.5 goes back from t\[2\] = 2\.0"),
        (np.r_[0.0, 1.0, np.nan, 3.0, 4.0, 5.0, 6.0], r"t\[2\] is nan"),
        (np.arange(6.0), r"one time per sample, shape \(7,\)"),
    ],
)
def test_bad_times_are_refused(t, message):
    for variant in ("static", "oscillator"):
        with pytest.raises(ValueError, match=message):
            fit_kalman(np.zeros((2, 7)), omega=0.1, t=t, noise_sd=1e-5, variant=variant)


def test_dt_or_t_and_omega_are_required():
    with pytest.raises(ValueError, match="give either dt"):
        fit_kalman(np.zeros(7), 1.0, 0.1, t=np.arange(7.0), noise_sd=1e-5)
    with pytest.raises(ValueError, match="give either dt"):
        fit_kalman(np.zeros(7), omega=0.1, noise_sd=1e-5)
    with pytest.raises(ValueError, match="omega.*must be given"):
        fit_kalman(np.zeros(7), t=np.arange(7.0), noise_sd=1e-5)


def test_static_filter_refuses_logged_times_lsq_cannot_resolve():
    """A record spanning 1e-7 of a period: [1, sin, cos] is numerically singular."""
    t = 1e-7 * np.r_[0.0, 1.1, 1.9, 3.2, 4.0, 5.05, 6.0, 7.3, 8.0, 9.0]
    with pytest.raises(ValueError, match="numerically singular"):
        fit_kalman(np.zeros(10), omega=1.0, t=t, noise_sd=1e-5)


# --- numerical robustness (found by fuzzing) --------------------------------------------------

def _exact_lsq(psi, gamma, r, prior_sd=None):
    """State and covariance (P0^-1 + H^T H / r)^-1 of model (4) at 60 digits (gamma taken as the
    double), with the filter's prior N([psi_0, 0, 0], prior_sd^2 I) or none."""
    mp = pytest.importorskip("mpmath")
    with mp.workdps(60):
        g = mp.mpf(gamma)
        H = mp.matrix([[1, mp.sin(g * k), mp.cos(g * k)] for k in range(len(psi))])
        y = mp.matrix([mp.mpf(float(p)) for p in psi])
        P0inv = mp.zeros(3, 3) if prior_sd is None else mp.eye(3) / mp.mpf(prior_sd) ** 2
        N = P0inv + H.T * H / r
        x = mp.lu_solve(N, P0inv * mp.matrix([mp.mpf(float(psi[0])), 0, 0]) + H.T * y / r)
        P = mp.inverse(N)
        return np.array([float(x[i]) for i in range(3)]), np.array([[float(P[i, j]) for j in range(3)] for i in range(3)])


@pytest.mark.parametrize(
    "n, gamma",
    [
        (10, 1e-4),  # 1.6e-5 of a period per sample: was R = 0.182 (a minimum-norm split) for 0.2897
        (50, 1e-6),  # was a covariance with negative variances
        (8, np.pi - 1.26e-8),  # sin(omega t_k) all ~1e-8: was 18 % off
        (150, 2 * np.pi - 5.2e-8),  # aliased to a vanishing frequency: the start saw three equal samples
    ],
)
def test_static_filter_is_lsq_where_the_design_is_ill_conditioned(n, gamma):
    """Where [1, sin, cos] is ill-conditioned (LSQ still accepts it), the normal equations of the
    information-form start and the covariance recursion lose twice the digits LSQ loses; the
    filter then stays in square-root information form and is as accurate as LSQ: both within a
    few times cond * eps of the exact (60-digit) solution."""
    noise_sd = 1e-9
    psi = 0.3 + 0.1 * np.sin(gamma * np.arange(n) + 0.7) + np.random.default_rng(0).normal(0, noise_sd, n)
    kf = fit_kalman(psi, 1.0, gamma, noise_sd=noise_sd)
    lsq = gg.fit_lsq(psi, 1.0, gamma)
    x, P = _exact_lsq(psi, gamma, noise_sd**2)
    bound = 5 * gg.lsq.lsq_operator(n, 1.0, gamma).condition * np.finfo(float).eps
    # measured: kf 0.3, 0.4, 0.2, 0.5 and LSQ 0.4, 0.2, 1.4, 0.6 times cond * eps
    assert np.max(np.abs(kf.state - x)) <= bound * np.max(np.abs(x))
    assert np.max(np.abs(lsq.state - x)) <= bound * np.max(np.abs(x))
    # the covariance: positive variances, r (H^T H)^-1 to the same accuracy (measured <= 2.4)
    assert np.all(np.diag(kf.covariance) > 0)
    np.testing.assert_allclose(kf.covariance, P, rtol=0, atol=bound * np.max(np.abs(P)))


def test_static_filter_with_a_prior_on_an_ill_conditioned_design():
    """The square-root form starts from the prior's factor: still the regularised LSQ solution
    (information matrix condition number 2e13; measured 1.6e-10 and 2.2e-10)."""
    psi = 0.3 + 0.1 * np.sin(1e-4 * np.arange(10) + 0.7) + np.random.default_rng(0).normal(0, 1e-9, 10)
    kf = fit_kalman(psi, 1.0, 1e-4, noise_sd=1e-9, prior_sd=1e-3)
    x, P = _exact_lsq(psi, 1e-4, 1e-18, prior_sd=1e-3)
    np.testing.assert_allclose(kf.state, x, rtol=0, atol=1e-8 * np.max(np.abs(x)))
    np.testing.assert_allclose(kf.covariance, P, rtol=0, atol=1e-8 * np.max(np.abs(P)))


def test_static_filter_is_as_accurate_as_lsq_in_the_fuzzed_case():
    """A record over 1e-3 rad of phase (cond(H) about 1e8): both routes round at about 1e-9. Held
    against the 60-digit solution rather than against each other (the filter, run on the record in
    units of its largest value, is measured 6.1e-10 from it, LSQ 9.6e-10)."""
    import mpmath

    psi = 0.3 + 0.1 * np.sin(1e-4 * np.arange(10) + 0.7) + np.random.default_rng(0).normal(0, 1e-9, 10)
    with mpmath.workdps(60):
        H = mpmath.matrix([[1, mpmath.sin(mpmath.mpf(1e-4) * k), mpmath.cos(mpmath.mpf(1e-4) * k)] for k in range(10)])
        y = mpmath.matrix([mpmath.mpf(float(x)) for x in psi])
        exact = float(mpmath.lu_solve(H.T * H, H.T * y)[0])
    kf = fit_kalman(psi, 1.0, 1e-4, noise_sd=1e-9)
    lsq = gg.fit_lsq(psi, 1.0, 1e-4)
    assert abs(kf.R - exact) <= max(2 * abs(lsq.R - exact), 1e-12)
    assert abs(kf.R - exact) <= 1e-8 * abs(exact)


@pytest.mark.parametrize("n, gamma", [(10, 3e-7), (400, 2 * np.pi + 1e-10)])
def test_static_filter_refuses_what_lsq_refuses(n, gamma):
    psi = np.random.default_rng(0).normal(0, 1.0, n)
    with pytest.raises(ValueError) as lsq:
        gg.fit_lsq(psi, 1.0, gamma)
    with pytest.raises(ValueError) as kf:
        fit_kalman(psi, 1.0, gamma, noise_sd=1e-9)
    assert str(kf.value) == str(lsq.value)
    assert "numerically singular" in str(kf.value)


def test_oscillator_filter_on_a_short_record_is_batch_lsq():
    """Its diffuse-prior state is the LSQ fit of psi_k = R + [Phi(t_k - t_n) (phi_n, phi'_n)]_0,
    the oscillator seen backwards from the last sample. Over a 160th of a period, logged
    unevenly, that fit is ill-conditioned (cond 3e4 in the prior's units): the filter stays in
    square-root form (measured 4e-12; the covariance form after the start gave 3e-7)."""
    w, xi = 0.01, 1e-4
    t = np.cumsum(np.r_[0.0, np.random.default_rng(2).uniform(0.5, 1.5, 39)]) * 0.1
    psi = 0.3 + 0.1 * np.exp(-xi * t) * np.sin(np.sqrt(w**2 - xi**2) * t + 0.7) \
        + np.random.default_rng(3).normal(0, 1e-7, t.size)
    Phi = oscillator_transition(np.full(t.size, w), xi, t - t[-1])
    D = np.column_stack([np.ones(t.size), Phi[:, 0, 0], Phi[:, 0, 1]])
    ref = np.linalg.lstsq(D, psi, rcond=None)[0]
    kf = fit_kalman(psi, omega=w, t=t, noise_sd=1e-7, variant="oscillator", xi=xi)
    units = np.array([1.0, 1.0, 1.0 / w])  # phi' in rad times omega, as the prior scales it
    assert np.max(np.abs((kf.state - ref) * units)) <= 1e-10 * np.max(np.abs(ref * units))
    assert np.all(np.diag(kf.covariance) > 0)
