"""Tests for gyrograv.noise: every whitening map against a dense Cholesky factor, the likelihoods
against dense Gaussian formulas, and the model choice on seeded noise of each kind."""

import math

import numpy as np
import pytest

from gyrograv.recordings import noise
from gyrograv.recordings.noise import NoiseModel
from gyrograv.units import ARCSEC


def uneven_grid(n=300, seed=0):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.5, 1.5, n))
    t[150:] += 40.0  # a gap
    return t - t[0]


MODELS = [NoiseModel("ar1", 30.0, 0.0, 1.0), NoiseModel("ar1+white", 30.0, 4.0, 1.0),
          NoiseModel("ar1+white", 1e4, 1e3, 1.0), NoiseModel("rw+white", 0.0, 0.05, 1.0)]


@pytest.mark.parametrize("uniform", [False, True], ids=["uneven", "uniform"])
@pytest.mark.parametrize("model", MODELS, ids=lambda m: f"{m.kind}-{m.correlation_time}-{m.ratio}")
def test_whitener_is_the_inverse_cholesky_factor(model, uniform):
    """w = L^-1 x with Sigma = L L^T, the dense route, on an uneven grid with a gap, and on a uniform
    one."""
    t = np.arange(300.0) * 0.7 if uniform else uneven_grid()
    L = np.linalg.cholesky(model.covariance(t))
    x = np.random.default_rng(1).normal(size=(3, t.size))
    assert np.max(np.abs(model.whitener(t)(x) - np.linalg.solve(L, x.T).T)) < 1e-10


def dense_likelihoods(e, t, model, J):
    """The profile and restricted log-likelihoods from the dense covariance (sd = 1: unit scale)."""
    n = t.size
    S = model.covariance(t)
    Si = np.linalg.inv(S)
    _, logdet = np.linalg.slogdet(S)
    dense = -0.5 * n * math.log(e @ Si @ e / n) - 0.5 * logdet
    p = J.shape[1]
    beta = np.linalg.solve(J.T @ Si @ J, J.T @ Si @ e)
    r = e - J @ beta
    _, logdet_J = np.linalg.slogdet(J.T @ Si @ J)
    reml = -0.5 * (n - p) * math.log(r @ Si @ r / (n - p)) - 0.5 * logdet - 0.5 * logdet_J
    return dense, reml


@pytest.mark.parametrize("uniform", [False, True], ids=["uneven", "uniform"])
@pytest.mark.parametrize("model", MODELS, ids=lambda m: f"{m.kind}-{m.correlation_time}-{m.ratio}")
def test_profile_and_restricted_likelihoods_equal_the_dense_formulas(model, uniform):
    """loglikelihood (the kernel estimate_noise's searches evaluate: the Gram matrix of the whitened
    [design, residuals] and its Cholesky factor) against the dense Gaussian formulas, on an uneven
    grid with a gap and on a uniform one (steps equal to the bit, where the AR(1) terms are one number each)."""
    t = np.arange(300.0) * 0.5 if uniform else uneven_grid()  # 0.5: steps equal to the bit
    n = t.size
    e = np.random.default_rng(2).normal(size=n)
    J = np.column_stack([np.ones(n), np.sin(0.02 * t), np.cos(0.02 * t), t / t[-1]])
    dense, reml = dense_likelihoods(e, t, model, J)
    assert noise.loglikelihood(e, t, model) == pytest.approx(dense, rel=1e-10)
    assert noise.loglikelihood(e, t, model, design=J) == pytest.approx(reml, rel=1e-9)


@pytest.mark.parametrize("uniform", [False, True], ids=["uneven", "uniform"])
def test_one_likelihood_evaluated_at_many_models_equals_the_dense_formulas(uniform):
    """The searches evaluate one _Likelihood (its stacked columns and work arrays made once) at many
    parameters and kinds in turn: each evaluation is the dense formula of its own model."""
    t = np.arange(300.0) * 0.5 if uniform else uneven_grid()  # 0.5: steps equal to the bit
    n = t.size
    e = np.random.default_rng(3).normal(size=n)
    J = np.column_stack([np.ones(n), np.sin(0.02 * t), np.cos(0.02 * t), t / t[-1]])
    like, plain = noise._Likelihood(e, t, J), noise._Likelihood(e, t)
    for model in [NoiseModel("white", sd=1.0)] + MODELS + [
            NoiseModel("ar1", 0.3, 0.0, 1.0), NoiseModel("ar1+white", 2.0, 1e-5, 1.0), NoiseModel("rw+white", 0.0, 30.0, 1.0),
            NoiseModel("ar1", 3e3, 0.0, 1.0)]:
        dense, reml = dense_likelihoods(e, t, model, J)
        args = (model.kind, model.correlation_time, model.ratio)
        assert like(*args) == pytest.approx(reml, rel=1e-9), model
        assert plain(*args) == pytest.approx(dense, rel=1e-10), model
    with pytest.raises(ValueError, match="correlation_time"):
        like("ar1+white", float("nan"), 1.0)
    with pytest.raises(ValueError, match="ratio"):
        like("rw+white", 0.0, 0.0)


def ar1(t, sd, tau, rng):
    e = np.empty(t.size)
    e[0] = sd * rng.normal()
    for k in range(1, t.size):
        phi = math.exp(-(t[k] - t[k - 1]) / tau)
        e[k] = phi * e[k - 1] + sd * math.sqrt(1 - phi * phi) * rng.normal()
    return e


def test_model_choice_on_each_kind_of_noise():
    """White noise stays white (BIC false alarms are rare); AR(1) is found with its correlation
    time; a random walk plus white noise is told from both."""
    t = np.arange(1471.0)
    rng = np.random.default_rng(4)
    white = [noise.estimate_noise(rng.normal(0, 2 * ARCSEC, t.size), t)[0].kind for _ in range(30)]
    assert white.count("white") >= 28
    taus = []
    for _ in range(10):
        m, _ = noise.estimate_noise(ar1(t, 2 * ARCSEC, 20.0, rng) * 1.0, t)
        assert m.kind in ("ar1", "ar1+white")
        taus.append(m.correlation_time)
    assert 14 < np.median(taus) < 28
    kinds = []
    for _ in range(10):
        e = np.concatenate([[0.0], np.cumsum(rng.normal(0, 0.05 * ARCSEC, t.size - 1))]) + rng.normal(0, ARCSEC, t.size)
        kinds.append(noise.estimate_noise(e, t)[0].kind)
    assert kinds.count("rw+white") >= 7, kinds


def test_forced_kind_is_fitted_even_when_white_would_do():
    t = np.arange(500.0)
    e = np.random.default_rng(5).normal(size=t.size)
    for kind in noise.KINDS:
        m, _ = noise.estimate_noise(e, t, kinds=(kind,))
        assert m.kind == kind and math.isfinite(m.sd)
        # the estimators build their models unchecked (NoiseModel._trusted): each is one a user's check accepts
        assert NoiseModel(m.kind, m.correlation_time, m.ratio, m.sd) == m and type(m.correlation_time) is float


def test_a_trusted_model_skips_the_check_a_users_model_gets():
    with pytest.raises(ValueError, match="correlation_time must be > 0"):
        NoiseModel("ar1", correlation_time=0.0)
    assert NoiseModel._trusted("ar1", 5.0) == NoiseModel("ar1", 5.0)


def test_ljung_box_separates_white_from_correlated():
    rng = np.random.default_rng(6)
    p_white = [noise.ljung_box(rng.normal(size=1000), 20) for _ in range(200)]
    # under white noise the p-value is about uniform: its rejections at 5 % stay near 5 %
    share = np.mean(np.array(p_white) < 0.05)
    assert abs(share - 0.05) < 3 * math.sqrt(0.05 * 0.95 / 200) + 0.01
    t = np.arange(1000.0)
    assert noise.ljung_box(ar1(t, 1.0, 5.0, rng), 20) < 1e-6


def test_bad_models_are_refused():
    with pytest.raises(ValueError, match="kind must be one of"):
        NoiseModel("pink")
    with pytest.raises(ValueError, match="correlation_time"):
        NoiseModel("ar1", 0.0)
    with pytest.raises(ValueError, match="ratio"):
        NoiseModel("rw+white", 0.0, -1.0)
    with pytest.raises(ValueError, match="noise kinds"):
        noise.estimate_noise(np.ones(10), np.arange(10.0), kinds=("pink",))


@pytest.mark.parametrize("model", MODELS + [NoiseModel("white", sd=2.0)], ids=lambda m: f"{m.kind}-{m.correlation_time}-{m.ratio}")
def test_covariance_times_is_the_dense_product(model):
    """Sigma x in O(n) (issue 22: the dense covariance of the linear methods' standard error took 2.4 GB at
    12,000 samples) equals covariance(t) @ x, on an uneven grid with a gap, for one vector and a batch."""
    t = uneven_grid()
    model = NoiseModel(model.kind, model.correlation_time, model.ratio, 1.7)
    x = np.random.default_rng(5).normal(size=(2, t.size))
    dense = x @ model.covariance(t)  # symmetric: (Sigma x^T)^T
    got = model.covariance_times(t, x)
    assert np.max(np.abs(got - dense)) <= 1e-12 * np.max(np.abs(dense))
    assert np.allclose(model.covariance_times(t, x[0]), dense[0], rtol=0, atol=1e-12 * np.max(np.abs(dense)))


def test_covariance_times_is_linear_in_memory():
    """200,000 samples: the dense covariance would be 320 GB; the product stays within a few arrays of n."""
    import tracemalloc

    n = 200_000
    t = np.cumsum(np.random.default_rng(6).uniform(0.5, 1.5, n))
    x = np.ones(n)
    tracemalloc.start()
    try:
        for model in MODELS:
            NoiseModel(model.kind, model.correlation_time, model.ratio, 1.0).covariance_times(t, x)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 40 * 8 * n, peak  # 40 arrays of n doubles: 64 MB


def test_hac_standard_error_is_the_bartlett_sandwich():
    """hac_standard_error against the dense sandwich e_c' (J'J)^-1 J' Omega J (J'J)^-1 e_c with the
    Bartlett-weighted Omega_kl = (1 - |k-l|/(L+1)) w_k w_l for |k-l| <= L; for white residuals it is
    near the model's sigma sqrt([(J'J)^-1]_cc) (within 15 % at n = 400: the sandwich's own scatter)."""
    from gyrograv.recordings.noise import hac_standard_error

    rng = np.random.default_rng(4)
    n = 400
    t = np.arange(n, dtype=float)
    J = np.column_stack([np.ones(n), np.sin(0.05 * t), np.cos(0.05 * t), t / n])
    w = rng.normal(0, 2.0, n)
    w = w - J @ np.linalg.lstsq(J, w, rcond=None)[0]
    G = np.linalg.inv(J.T @ J)
    for L in (0, 5, 40):
        lag = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
        omega = np.where(lag <= L, 1 - lag / (L + 1), 0.0) * np.outer(w, w)
        dense = math.sqrt((G @ J.T @ omega @ J @ G)[0, 0])
        assert hac_standard_error(w, J, lags=L) == pytest.approx(dense, rel=1e-10)
    model = math.sqrt(float(w @ w) / (n - 4) * G[0, 0])
    assert hac_standard_error(w, J) == pytest.approx(model, rel=0.15)
    with pytest.raises(ValueError, match="lags"):
        hac_standard_error(w, J, lags=-1)


def test_whitener_refuses_an_array_of_another_length():
    """A length-2n record or an (n, p) design would reshape into columns and come back scrambled."""
    t = uneven_grid()
    whiten = NoiseModel("ar1+white", 30.0, 4.0, 1.0).whitener(t)
    with pytest.raises(ValueError, match="records of 300 samples"):
        whiten(np.zeros(2 * t.size))
    with pytest.raises(ValueError, match="records of 300 samples"):
        whiten(np.zeros((t.size, 3)))
    assert whiten(np.zeros((2, 3, t.size))).shape == (2, 3, t.size)


def test_residuals_whose_squares_overflow_are_refused():
    t = np.arange(60.0)
    e = np.sin(0.3 * t)
    e[0] = 1e300
    with pytest.raises(ValueError, match="residuals reach 1e\\+300"):
        noise.estimate_noise(e, t, kinds=("white", "ar1"))


def test_low_frequency_test_keeps_its_level_on_white_noise():
    """On white noise the test's false-alarm rate is at most its level (Bonferroni over the K's makes it
    conservative). 400 seeded records of 1,471 samples: at level 0.1 the share below must stay under
    0.1 + 3 binomial standard errors, sqrt(0.1 x 0.9 / 400) = 0.015, i.e. 0.145."""
    x = np.random.default_rng(5).normal(size=(400, 1471))
    p = np.array([noise.low_frequency_p(r) for r in x])
    assert np.all((p >= 0) & (p <= 1))
    assert np.mean(p < 0.1) < 0.145
    # a test that never rejects would pass the line above: measured 0.04 here (the Bonferroni factor
    # over correlated K's halves the level); 4 of 400 or fewer has probability under 1 % at 0.04
    assert np.mean(p < 0.1) > 0.01


def test_low_frequency_test_sees_power_at_long_scales():
    """White noise plus a random walk of a tenth of its sd per sqrt(sample): the first ordinates carry
    most of the walk's power, and the test rejects at 0.1 on nearly every record of 1,471 samples (a
    power of 0.8 has a binomial sd of 0.04 over 100: the floor 0.8 is 5 sd under the 1.0 measured)."""
    rng = np.random.default_rng(6)
    x = rng.normal(size=(100, 1471)) + np.cumsum(0.1 * rng.normal(size=(100, 1471)), axis=1)
    p = np.array([noise.low_frequency_p(r) for r in x])
    assert np.mean(p < 0.1) >= 0.8


def test_low_frequency_test_on_too_short_or_constant_input_is_nan():
    assert math.isnan(noise.low_frequency_p(np.ones(1000)))
    assert math.isnan(noise.low_frequency_p(np.arange(40.0)))


def test_a_repeated_search_on_the_same_residuals_is_answered_alike_and_kept_apart_from_others():
    """estimate_noise keeps the likelihood of recent residuals (the default route searches one record's
    residuals twice): the second search gives the first one's model and evidence to the bit, a fresh
    one (cache emptied) gives them too, and residuals changed in place are not answered from the cache."""
    t = np.arange(400.0)
    rng = np.random.default_rng(7)
    e = ar1(t, 1.0, 15.0, rng) + rng.normal(0, 0.5, t.size)
    J = np.column_stack([np.ones(t.size), np.sin(0.02 * t), np.cos(0.02 * t)])
    e = e - J @ np.linalg.lstsq(J, e, rcond=None)[0]
    noise._cache.clear()
    first = noise.estimate_noise(e, t, design=J)
    again = noise.estimate_noise(e, t, design=J)
    noise._cache.clear()
    fresh = noise.estimate_noise(e, t, design=J)
    assert first == again == fresh
    assert first[1]["chosen"] == "ar1+white"  # the two-component search ran (the costly part the cache spares)
    e[::2] *= -1.0  # another record in the same array
    changed = noise.estimate_noise(e, t, design=J)
    noise._cache.clear()
    assert changed == noise.estimate_noise(e, t, design=J) and changed != first
    assert len(noise._cache) <= noise._CACHE_SIZE


def test_the_uniform_grid_ar1_moments_equal_the_direct_whitening_over_the_whole_search_range():
    """On equal steps the AR(1) likelihood comes from moments made once (D D', D X0' + X0 D', X0 X0'): over
    the whole range estimate_noise searches (a tenth of a step to ten record lengths), and where a design
    column decays as fast as the noise (a transient of tau = 150 s), it is the direct whitening's value
    to 1e-9 absolute (measured 4e-12: rounding, against log-likelihoods of order 500)."""
    n = 1471
    t = np.arange(n, dtype=float)
    w = 2 * np.pi / 420
    rng = np.random.default_rng(1)
    J = np.column_stack([np.ones(n), np.sin(w * t), np.cos(w * t), t * np.sin(w * t), t * np.cos(w * t),
                         np.exp(-t / 150), t * np.exp(-t / 150)])
    e = np.cumsum(rng.normal(size=n)) * 0.1 + rng.normal(size=n)
    e -= J @ np.linalg.lstsq(J, e, rcond=None)[0]
    moments, direct = noise._Likelihood(e, t, J), noise._Likelihood(e, t, J)
    assert moments.step == 1.0
    direct.step = None  # the route of uneven steps: whiten every column, then their product
    for tau in list(np.geomspace(0.1, 10 * t[-1], 60)) + [149.9, 150.0, 150.1]:
        assert moments("ar1", tau) == pytest.approx(direct("ar1", tau), rel=0, abs=1e-9)


def test_bic_counts_the_signal_and_the_noise_parameters():
    t = np.arange(400.0)
    r = ar1(t, 2 * ARCSEC, 10.0, np.random.default_rng(8))
    for model in (noise.WHITE, NoiseModel("ar1", 10.0), NoiseModel("rw+white", 0.0, 0.01), NoiseModel("ar1+white", 10.0, 2.0)):
        base = -2 * noise.loglikelihood(r, t, model) + model.parameter_count * math.log(t.size)
        assert noise.bic(r, t, model) == pytest.approx(base, rel=1e-15)
        assert noise.bic(r, t, model, 5) - noise.bic(r, t, model) == pytest.approx(5 * math.log(t.size), rel=1e-9)
    assert noise.bic(r, t, NoiseModel("ar1", 10.0), 3) < noise.bic(r, t, noise.WHITE, 3)   # AR(1) residuals: AR(1) wins


def test_the_checked_estimate_hands_its_whitening_map_to_the_refit():
    """estimate_noise_checked's evidence holds the chosen model's whitening map, the same numbers as
    NoiseModel.whitener on the grid (the selection's refit uses it); the public estimate's evidence does not."""
    from gyrograv.recordings.noise import estimate_noise, estimate_noise_checked

    t = np.arange(0.0, 800.0)
    rng = np.random.default_rng(4)
    e = np.zeros(t.size)
    for k in range(1, t.size):
        e[k] = 0.95 * e[k - 1] + rng.normal(0.0, 1e-6)
    model, evidence = estimate_noise_checked(e, t, dof=t.size)
    assert model.kind != "white"
    x = rng.normal(size=(3, t.size))
    assert np.array_equal(evidence["whitener"](x), model.whitener(t)(x))
    assert "whitener" not in estimate_noise(e, t)[1]
    white, evidence = estimate_noise_checked(rng.normal(0.0, 1e-6, t.size), t, dof=t.size)
    assert white.kind == "white" and evidence["whitener"] is None
