"""Tests for gyrograv.lsq: fit_lsq, is_solvable, the phase rule and input validation."""

import numpy as np
import pytest

import gyrograv as g
from gyrograv.estimators.lsq import MAX_CONDITION, amplitude_phase, design_matrix, lsq_operator, regressors
from gyrograv.model.motion import sample_times, signal
from support import random_well_conditioned_cases


def model4(n, dt, omega, R, Ac, As):
    """Model (4) sampled through the model's own signal (not the regressors fit_lsq builds)."""
    return signal(sample_times(n, dt), R, Ac, As, omega)


@pytest.mark.parametrize("n, gamma, rng", random_well_conditioned_cases(60, seed=11))
def test_exact_recovery_on_noise_free_model(n, gamma, rng):
    dt = float(rng.uniform(0.05, 5.0))
    omega = gamma / dt
    R, Ac, As = rng.normal(0, 0.05, size=3)
    est = g.fit_lsq(model4(n, dt, omega, R, Ac, As), dt, omega)
    scale = max(abs(R), abs(Ac), abs(As))
    # Tolerance: the regressors of model4 are built from the rounded product omega*t,
    # whose error grows like n*eps; 1e-10 covers n = 1e5 with margin.
    assert max(abs(est.R - R), abs(est.Ac - Ac), abs(est.As - As)) < 1e-10 * scale


@pytest.mark.parametrize("n, gamma, rng", random_well_conditioned_cases(40, seed=12))
def test_fit_lsq_matches_svd_least_squares(n, gamma, rng):
    """Independent route: numpy's SVD-based lstsq on noisy data."""
    dt = 1.0
    psi = model4(n, dt, gamma, 0.02, 0.03, -0.01) + rng.normal(0, 1e-3, size=n)
    est = g.fit_lsq(psi, dt, gamma)
    x, *_ = np.linalg.lstsq(design_matrix(n, gamma), psi, rcond=None)
    np.testing.assert_allclose([est.R, est.Ac, est.As], x, rtol=0, atol=1e-11 * np.max(np.abs(x)))


def test_batch_equals_single_records():
    rng = np.random.default_rng(5)
    n, dt, omega = 200, 1.0, 2 * np.pi / 60
    batch = model4(n, dt, omega, 0.01, 0.04, 0.02) + rng.normal(0, 1e-3, size=(7, n))
    est = g.fit_lsq(batch, dt, omega)
    for field in ("R", "Ac", "As", "amplitude", "phase"):
        assert np.shape(getattr(est, field)) == (7,)
    for j in range(7):
        one = g.fit_lsq(batch[j], dt, omega)
        assert isinstance(one.R, float)
        for field in ("R", "Ac", "As", "amplitude", "phase"):
            assert getattr(one, field) == pytest.approx(getattr(est, field)[j], rel=1e-12, abs=1e-15)
    assert est.state.shape == (7, 3)


@pytest.mark.parametrize("beta", np.linspace(-np.pi / 2 + 1e-3, 3 * np.pi / 2, 25))
def test_phase_rule_is_the_papers(beta):
    A = 0.05
    Ac, As = A * np.cos(beta), A * np.sin(beta)
    amplitude, phase = amplitude_phase(Ac, As)
    paper = np.arcsin(As / A) if Ac >= 0 else np.pi - np.arcsin(As / A)
    assert amplitude == pytest.approx(A, rel=1e-14)
    assert phase == pytest.approx(paper, abs=1e-7)  # arcsin itself loses accuracy near |As/A| = 1
    assert phase == pytest.approx(beta, abs=1e-12)
    assert -np.pi / 2 < phase <= 3 * np.pi / 2


def test_phase_of_zero_amplitude_is_zero_not_nan():
    est = g.fit_lsq(np.full(10, 0.3), 1.0, 0.5)
    assert est.amplitude == pytest.approx(0.0, abs=1e-15)
    assert np.isfinite(est.phase)


def test_simulated_record_recovers_state():
    """End to end: a linear, undamped simulation is model (4) with Ac = A cos beta, As = A sin beta."""
    omega0 = 2 * np.pi / 360
    t = g.sample_times(1081, 1.0)
    psi = g.simulate(t, R=1e-3, A=0.05, beta=2.0, omega0=omega0, nonlinear=False)
    est = g.fit_lsq(psi, 1.0, omega0)
    assert est.R == pytest.approx(1e-3, abs=1e-12)
    assert est.amplitude == pytest.approx(0.05, rel=1e-10)
    assert est.phase == pytest.approx(2.0, abs=1e-10)


# --- solvability ----------------------------------------------------------------------------

@pytest.mark.parametrize("n", [3, 4, 7, 50])
@pytest.mark.parametrize("k", [1, 2, 3, 10])
def test_multiples_of_pi_are_not_solvable(n, k):
    assert not g.is_solvable(n, k * np.pi)
    # and the numerical rank agrees: the sin column vanishes or aliases the constant
    H = design_matrix(n, k * np.pi)
    s = np.linalg.svd(H, compute_uv=False)
    assert s[-1] < 1e-12 * s[0]


def test_gamma_zero_and_small_n_are_not_solvable():
    assert not g.is_solvable(5, 0.0)
    assert not g.is_solvable(2, 1.0)
    assert not g.is_solvable(0, 1.0)


@pytest.mark.parametrize("gamma", [0.1, 1.0, np.pi / 2, 2.5, np.pi - 1e-6, np.pi + 0.3, 5.0, 2 * np.pi + 1.0])
@pytest.mark.parametrize("n", [3, 4, 11])
def test_other_gammas_are_solvable_and_full_rank(n, gamma):
    """Includes pi/2, excluded by the reconstructed second condition (7): it is not singular."""
    assert g.is_solvable(n, gamma)
    assert np.linalg.matrix_rank(design_matrix(n, gamma)) == 3


def test_is_solvable_rejects_non_integer_n_and_nonfinite_gamma():
    with pytest.raises(ValueError):
        g.is_solvable(3.0, 1.0)
    with pytest.raises(ValueError):
        g.is_solvable(3, np.nan)


# --- bad input -------------------------------------------------------------------------------

FITS = [g.fit_lsq, g.fit_lsq_cofactor]


@pytest.mark.parametrize("fit", FITS)
@pytest.mark.parametrize(
    "psi, dt, omega, message",
    [
        ([0.1, 0.2], 1.0, 0.5, "needs >= 3"),
        ([], 1.0, 0.5, "empty"),
        (np.zeros((4, 0)), 1.0, 0.5, "empty"),
        (np.zeros((0, 5)), 1.0, 0.5, "empty"),
        ([0.1, np.nan, 0.2, 0.3], 1.0, 0.5, "NaN or infinite"),
        ([0.1, np.inf, 0.2, 0.3], 1.0, 0.5, "NaN or infinite"),
        (np.zeros((2, 3, 4)), 1.0, 0.5, "shape \\(n,\\) or a batch"),
        ([[0.1, 0.2, 0.3], [0.1, 0.2]], 1.0, 0.5, "array of real numbers"),
        (["a", "b", "c"], 1.0, 0.5, "array of real numbers"),
        (np.zeros(5), 0.0, 0.5, "dt must be > 0"),
        (np.zeros(5), -1.0, 0.5, "dt must be > 0"),
        (np.zeros(5), np.nan, 0.5, "dt must be finite"),
        (np.zeros(5), 1.0, 0.0, "omega must be > 0"),
        (np.zeros(5), 1.0, -2.0, "omega must be > 0"),
        (np.zeros(5), 1.0, np.inf, "omega must be finite"),
        (np.zeros(5), 1.0, np.pi, "singular"),
        (np.zeros(5), 0.5, 4 * np.pi, "singular"),
    ],
)
def test_bad_input_raises(fit, psi, dt, omega, message):
    with pytest.raises(ValueError, match=message):
        fit(psi, dt, omega)


@pytest.mark.parametrize("fit", FITS)
def test_numerically_singular_gamma_raises(fit):
    """gamma within 1e-14 of pi is solvable on paper but numerically singular."""
    gamma = np.pi * (1 + 2e-14)
    assert g.is_solvable(5, gamma)
    with pytest.raises(ValueError, match="numerically singular"):
        fit(np.arange(5.0), 1.0, gamma)


@pytest.mark.parametrize("fit", FITS)
def test_overflowing_samples_raise_instead_of_nan(fit):
    with pytest.raises(ValueError, match="non-finite"):
        fit(np.full(4, 1.7e308), 1.0, 1.0)


def test_max_condition_is_documented_value():
    assert 1e12 < MAX_CONDITION < 1e13


def test_regressors_are_accurate_for_long_records():
    """Against mpmath: the split product keeps sin(gamma k) to a few ulps even at k ~ 1e5."""
    import mpmath

    n, gamma = 100_001, 0.0123456789
    s, c = regressors(n, gamma)
    with mpmath.workdps(40):
        for k in (0, 1, 777, 54321, 100_000):
            arg = mpmath.mpf(gamma) * k
            assert abs(s[k] - float(mpmath.sin(arg))) <= 4 * np.spacing(1.0)
            assert abs(c[k] - float(mpmath.cos(arg))) <= 4 * np.spacing(1.0)


# --- the batched linear map ------------------------------------------------------------------


def test_every_non_finite_sample_is_caught_by_the_one_pass_check():
    """The check rides on the product (the row of ones sums each record): a NaN, +inf or -inf at any
    position of any record, including +inf and -inf together, must make fit_lsq raise."""
    rng = np.random.default_rng(8)
    n, m = 64, 5
    base = rng.normal(0, 1e-3, size=(m, n))
    for bad in (np.nan, np.inf, -np.inf):
        for i, j in [(0, 0), (m - 1, n - 1), (2, 17)]:
            psi = base.copy()
            psi[i, j] = bad
            with pytest.raises(ValueError, match=f"NaN or infinite sample.*first at index \\({i}, {j}\\)"):
                g.fit_lsq(psi, 1.0, 0.3)
    psi = base.copy()
    psi[1, 3], psi[1, 40] = np.inf, -np.inf
    with pytest.raises(ValueError, match="NaN or infinite"):
        g.fit_lsq(psi, 1.0, 0.3)


def test_operator_is_the_least_squares_map():
    op = lsq_operator(500, 2.0, 0.011)
    H = design_matrix(500, 0.022)
    np.testing.assert_allclose(op.weights[:3] @ H, np.eye(3), atol=1e-13)  # W H = I
    np.testing.assert_allclose(op.weights[:3], np.linalg.pinv(H), rtol=0, atol=1e-13 * np.abs(op.weights).max())
    assert op.condition == pytest.approx(np.linalg.cond(H), rel=1e-10)
    with pytest.raises(ValueError):
        op.weights[0, 0] = 1.0  # read-only: a memoised operator cannot be corrupted by a caller
    with pytest.raises(ValueError, match=r"shape \(500,\) or \(m, 500\)"):
        op.apply(np.zeros(499))
    assert lsq_operator(500, 2.0, 0.011) is op  # memoised


def test_operator_accepts_non_contiguous_and_integer_batches():
    rng = np.random.default_rng(9)
    psi = rng.normal(size=(300, 8)).T  # (8, 300), Fortran-ordered
    est = g.fit_lsq(psi, 1.0, 0.05)
    for j in range(8):
        assert est.R[j] == pytest.approx(g.fit_lsq(np.ascontiguousarray(psi[j]), 1.0, 0.05).R, rel=1e-12, abs=1e-15)
    ints = g.fit_lsq(np.arange(30), 1.0, 0.4)
    assert ints.R == pytest.approx(g.fit_lsq(np.arange(30.0), 1.0, 0.4).R)


def test_the_operator_memo_is_bounded_in_bytes():
    from gyrograv.estimators import lsq

    lsq.clear_operator_memo()
    n = 200_000  # 6.4 MB of weights each
    for k in range(32):
        lsq.lsq_operator(n, 1.0 + k * 1e-3, 2 * np.pi / 420)
    memo = lsq.memoised_operators()
    held = sum(op.nbytes for op in memo.values())
    assert 0 < held <= lsq.OPERATOR_MEMO_BYTES and len(memo) < 32
    assert lsq._memo_bytes == held   # the running count the eviction reads is the memo's true size
    again = lsq.lsq_operator(n, 1.0 + 31e-3, 2 * np.pi / 420)
    assert again is lsq.memoised_operators()[(n, 1.0 + 31e-3, 2 * np.pi / 420)]  # the most recent is kept
    lsq.clear_operator_memo()
    assert lsq.memoised_operators() == {} and lsq._memo_bytes == 0


def test_a_batch_changed_in_place_before_its_standard_error_is_read_is_refused():
    """The batch's standard errors are computed lazily from the caller's array: reusing that buffer
    (as a Monte Carlo loop might) must not yield the standard errors of other data."""
    n, dt, omega = 600, 1.0, 2 * np.pi / 200
    rng = np.random.default_rng(4)
    batch = 0.01 + 0.03 * np.sin(omega * np.arange(n)) + 1e-4 * rng.standard_normal((5, n))
    kept = g.fit_lsq(batch.copy(), dt, omega)
    reused = g.fit_lsq(batch, dt, omega)
    np.testing.assert_array_equal(reused.standard_error, kept.standard_error)   # untouched: read as usual
    changed = g.fit_lsq(batch, dt, omega)
    batch[:] = 0.01 + 1e-4 * rng.standard_normal((5, n))                         # the next batch, in place
    with pytest.raises(ValueError, match="changed in place after the fit"):
        changed.standard_error  # noqa: B018 - reading it is what is tested
    own = g.fit_lsq(batch, dt, omega)
    own.R[:] -= 1.0                                    # the caller changes the estimate, not the records:
    np.testing.assert_array_equal(own.standard_error, g.fit_lsq(batch.copy(), dt, omega).standard_error)  # no refusal
    single = g.fit_lsq(batch[0], dt, omega)                                      # one record: computed at once
    se = single.standard_error
    batch[0] = 0.0
    assert single.standard_error == se


def test_one_record_on_its_own_stamps_is_the_stamped_operator():
    """fit_lsq of one record on stamps solves R x = Q^T psi without forming the 3 x n map: the same
    estimate as the map to rounding, the same standard error, the same refusals."""
    rng = np.random.default_rng(8)
    t = np.cumsum(rng.uniform(0.9, 1.1, 900))
    omega = 2 * np.pi / 300
    psi = 1e-3 + 0.02 * np.sin(omega * t + 0.3) + 1e-5 * rng.standard_normal(t.size)
    one = g.fit_lsq(psi, omega=omega, t=t)
    op = g.lsq.stamped_operator(t - t[0], omega)
    mapped = op.apply(psi)
    for name in ("R", "Ac", "As"):
        assert getattr(one, name) == pytest.approx(getattr(mapped, name), rel=1e-12, abs=1e-15)
    assert one.standard_error == pytest.approx(mapped.standard_error, rel=1e-10)
    assert one.standard_error == pytest.approx(op.standard_error(noise_sd=1.0) * np.sqrt(
        np.sum((psi - one.fitted(t)) ** 2) / (t.size - 3)), rel=1e-10)   # fitted on the stamps' own clock
    # the operator was given times from the first sample: its clock is those; the same curve, the same covariance
    np.testing.assert_allclose(mapped.fitted(t - t[0]), one.fitted(t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(one.covariance, mapped.covariance, rtol=1e-9, atol=0)
    bad = psi.copy()
    bad[5] = np.nan
    with pytest.raises(ValueError, match="NaN or infinite"):
        g.fit_lsq(bad, omega=omega, t=t)
    with pytest.raises(ValueError, match="numerically singular"):
        g.fit_lsq(psi[:4], omega=omega, t=t[:4] * 1e-9)


def test_the_blocked_batch_product_is_the_plain_product():
    """A batch larger than PRODUCT_BLOCK_BYTES is multiplied a cache-sized block of rows at a time:
    the same estimates as one product, to rounding."""
    n, omega = 1500, 2 * np.pi / 300
    rows = g.lsq.PRODUCT_BLOCK_BYTES // (8 * n)
    batch = 1e-3 + 1e-4 * np.random.default_rng(9).standard_normal((3 * rows + 5, n))
    est = g.fit_lsq(batch, 1.0, omega)
    plain = batch @ lsq_operator(n, 1.0, omega).weights.T
    np.testing.assert_allclose(est.R, plain[:, 0], rtol=1e-12, atol=1e-15 * np.abs(batch).max())
    np.testing.assert_allclose(est.As, plain[:, 2], rtol=1e-12, atol=1e-15 * np.abs(batch).max())


def test_stamped_batches_share_one_memoised_map():
    rng = np.random.default_rng(10)
    t = np.cumsum(rng.uniform(0.9, 1.1, 700))
    omega = 2 * np.pi / 250
    batch = 0.02 * np.sin(omega * t) + 1e-5 * rng.standard_normal((6, t.size))
    g.lsq.clear_operator_memo()
    first = g.fit_lsq(batch, omega=omega, t=t)
    held = [k for k in g.lsq.memoised_operators() if k[0] == "stamps"]
    again = g.fit_lsq(batch, omega=omega, t=t + 0.0)
    assert len(held) == 1 and [k for k in g.lsq.memoised_operators() if k[0] == "stamps"] == held
    np.testing.assert_array_equal(first.R, again.R)
    g.fit_lsq(batch, omega=omega, t=t * (1 + 1e-9))            # other stamps: another map
    assert len([k for k in g.lsq.memoised_operators() if k[0] == "stamps"]) == 2
    op = g.lsq.memoised_operators()[held[0]]
    assert op.nbytes == op.weights.nbytes + op.design_matrix.nbytes + op.times.nbytes
