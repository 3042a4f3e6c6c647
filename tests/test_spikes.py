"""Tests for gyrograv.spikes: no clean sample flagged, every spike found, the blocks of a long record."""

import dataclasses

import numpy as np
import pytest
from scipy.signal import lfilter

from gyrograv.model.motion import simulate
from gyrograv.model.scenario import NOMINAL as S
from gyrograv.units import ARCSEC
from gyrograv.recordings.spikes import find_spikes


def nominal_at(t):
    """The nominal noise-free record (every source on) at the instants t (>= 0)."""
    return simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=S.omega0, xi=S.damping,
                    disturbance=S.disturbance())


def _clean_cases():
    """(name, t, noise-free record, noise maker) for the false-alarm test."""
    t, clean, _ = S.simulate_record(3.5)
    white = lambda r: r.normal(0, S.noise_sd, t.size)  # noqa: E731
    yield "nominal", t, clean, white
    t5, clean5, _ = dataclasses.replace(S, sampling_step=5.0).simulate_record(3.5)
    yield "dt 5 s", t5, clean5, lambda r: r.normal(0, S.noise_sd, t5.size)
    _, clean3, _ = dataclasses.replace(S, amplitude=np.radians(3.0)).simulate_record(3.5)
    yield "3 deg", t, clean3, white
    phi = np.exp(-1.0 / 20.0)  # e_k = phi e_{k-1} + sqrt(1 - phi^2) 2'' N(0, 1)
    yield "AR(1), 20 s", t, clean, lambda r: S.noise_sd * _ar1(r, t.size, phi)
    yield "random walk", t, clean, lambda r: np.cumsum(r.normal(0, 0.05 * ARCSEC, t.size)) + r.normal(0, ARCSEC, t.size)
    yield "quantized 1''", t, clean, "quantized"
    rng = np.random.default_rng(99)
    tj = t + rng.normal(0, 0.002, t.size)
    tj[0] = 0.0
    keep = np.ones(t.size, dtype=bool)
    keep[rng.choice(np.arange(5, t.size - 5), 20, replace=False)] = False
    keep[600:630] = False  # a 30 s gap
    tj = tj[keep]
    yield "jitter and gaps", tj + 1.7e9, nominal_at(tj), lambda r: r.normal(0, S.noise_sd, tj.size)


def _ar1(r, n, phi):
    """Unit-variance AR(1), started stationary: e_k = phi e_{k-1} + sqrt(1 - phi^2) N(0, 1)."""
    e = r.normal(0, 1, n)
    out = np.empty(n)
    out[0] = e[0]
    out[1:] = lfilter([np.sqrt(1 - phi**2)], [1, -phi], e[1:], zi=[phi * e[0]])[0]
    return out


CLEAN_CASES = list(_clean_cases())


@pytest.mark.parametrize("name, t, clean, noise", CLEAN_CASES, ids=[c[0] for c in CLEAN_CASES])
def test_no_clean_sample_is_flagged(name, t, clean, noise):
    """200 seeded clean records of each kind: not one sample flagged (the rule's false-alarm
    chance is 1e-5 per Gaussian record; the largest |z| seen in these records is 4.7 < 5.79)."""
    for seed in range(200):
        r = np.random.default_rng(seed)
        if noise == "quantized":
            psi = np.round((clean + r.normal(0, S.noise_sd, clean.size)) / ARCSEC) * ARCSEC
        else:
            psi = clean + noise(r)
        flags = find_spikes(psi, t)
        assert not flags.any(), f"{name}, seed {seed}: samples {np.flatnonzero(flags)} flagged"


def test_ar1_noise_is_what_the_brief_says():
    """The AR(1) maker: stationary sd 2'' and lag-one correlation exp(-1/20)."""
    e = S.noise_sd * _ar1(np.random.default_rng(0), 200_000, np.exp(-1 / 20))
    assert np.std(e) == pytest.approx(S.noise_sd, rel=0.03)
    assert np.corrcoef(e[:-1], e[1:])[0, 1] == pytest.approx(np.exp(-1 / 20), abs=0.005)


@pytest.mark.parametrize("dt, noise", [(1.0, "white"), (5.0, "white"), (1.0, "AR(1)")])
def test_isolated_spikes_and_runs_of_up_to_three_are_found(dt, noise):
    """Six runs of 1-3 spikes of 15 noise sd (30''), random signs, at least 8 samples from the
    ends and 17 apart: every spike flagged, nothing else."""
    t, clean, _ = dataclasses.replace(S, sampling_step=dt).simulate_record(3.5)
    for seed in range(30):
        r = np.random.default_rng(1000 + seed)
        e = S.noise_sd * _ar1(r, t.size, np.exp(-dt / 20)) if noise == "AR(1)" else r.normal(0, S.noise_sd, t.size)
        psi = clean + e
        truth = np.zeros(t.size, dtype=bool)
        for start in r.choice(np.arange(8, t.size - 11, 20), 6, replace=False):
            length = r.integers(1, 4)
            truth[start:start + length] = True
            psi[start:start + length] += r.choice([-1, 1], length) * 15 * S.noise_sd
        flags = find_spikes(psi, t)
        assert np.array_equal(flags, truth), f"seed {seed}: missed {np.flatnonzero(truth & ~flags)}, extra {np.flatnonzero(flags & ~truth)}"


def test_large_spikes_are_found_even_on_the_end_samples():
    t, clean, _ = S.simulate_record(3.5)
    psi = clean + np.random.default_rng(3).normal(0, S.noise_sd, t.size)
    for k in (0, 1, t.size - 1):
        spiked = psi.copy()
        spiked[k] += 300 * ARCSEC
        assert np.array_equal(np.flatnonzero(find_spikes(spiked, t)), [k])


def test_a_scale_of_zero_falls_back_to_the_mean_absolute_deviation():
    """A quantized record that mostly repeats one value has MAD 0: the mean absolute deviation
    takes over, and a record with no deviation at all flags nothing."""
    t = np.arange(300.0)
    flat = np.zeros(300)
    assert not find_spikes(flat, t).any()
    spiked = flat.copy()
    spiked[[50, 51, 200]] = [5.0, 5.0, -3.0]
    assert np.array_equal(np.flatnonzero(find_spikes(spiked, t)), [50, 51, 200])
    ramp = 1e-3 * (t - 150.0) ** 2  # exact for the local quartic: deviations are rounding only
    assert not find_spikes(ramp, t).any()


def test_find_spikes_input_validation():
    t = np.arange(100.0)
    with pytest.raises(ValueError, match="shape \\(n,\\)"):
        find_spikes(np.zeros((2, 100)), t)
    with pytest.raises(ValueError, match="strictly increasing"):
        find_spikes(np.zeros(100), t[::-1])
    with pytest.raises(ValueError, match="threshold must be > 0"):
        find_spikes(np.zeros(100), t, threshold=0.0)
    with pytest.raises(ValueError, match="false_alarm must be in"):
        find_spikes(np.zeros(100), t, false_alarm=1.0)
    with pytest.raises(ValueError, match="NaN"):
        find_spikes(np.full(100, np.nan), t)
    assert not find_spikes(np.array([0.0, 1.0, 0.0, 5.0]), np.arange(4.0)).any()  # too short to judge


def test_a_long_record_is_judged_in_blocks_as_it_would_be_whole(monkeypatch):
    """Blocks bound the memory; the flags are those of the whole-record rule, spikes at block edges included."""
    from gyrograv.recordings import spikes

    rng = np.random.default_rng(21)
    n = 45_000
    t = np.arange(n) * 1.0 + rng.uniform(-0.01, 0.01, n)
    psi = 0.026 * np.sin(2 * np.pi * t / 420 + 0.6) + rng.normal(0, 2 * ARCSEC, n)
    # isolated spikes (17 or more samples apart), three of them at a block's edge
    where = np.array([20, spikes.BLOCK - 1, spikes.BLOCK + 20, 2 * spikes.BLOCK, 31_337, n - 30])
    psi[where] += 60 * ARCSEC * np.where(np.arange(where.size) % 2, 1, -1)
    blocked = find_spikes(psi, t)
    monkeypatch.setattr(spikes, "BLOCK", 10**9)
    whole = find_spikes(psi, t)
    np.testing.assert_array_equal(blocked, whole)
    np.testing.assert_array_equal(np.flatnonzero(blocked), np.sort(where))


def test_the_local_fits_equal_the_dense_least_squares_of_each_sample():
    """_studentized (power sums one power at a time, the first row of A^-1 from a Cholesky forward solve)
    against the plain route it replaces: for each sample, the weighted least-squares quartic through its
    neighbours by numpy.linalg.lstsq, its prediction's deviation d and variance factor h = [(X'WX)^-1]_00;
    on jittered stamps with random neighbour weights (some samples left with too few to be judged)."""
    from gyrograv import spikes

    rng = np.random.default_rng(3)
    n = 200
    t = np.cumsum(rng.uniform(0.7, 1.3, n))
    psi = np.sin(0.05 * t) + rng.normal(0, 0.01, n)
    nb, _, usable, tau, dy = spikes._design(t - t[0], psi)
    weights = (usable & (rng.uniform(size=usable.shape) < 0.6)).astype(float)
    weights[:5] = 0.0  # never judged
    d, h, judged = spikes._studentized(tau, dy, weights)
    assert not judged[:5].any() and judged.sum() > 150
    for i in np.flatnonzero(judged):
        w = weights[i] > 0
        X = tau[i, w][:, None] ** np.arange(spikes.DEGREE + 1)
        coef = np.linalg.lstsq(X, dy[i, w], rcond=None)[0]   # psi_j - psi_i = poly(tau_j): prediction - psi_i = coef[0]
        assert d[i] == pytest.approx(-coef[0], rel=1e-9, abs=1e-12)
        assert h[i] == pytest.approx(np.linalg.inv(X.T @ X)[0, 0], rel=1e-9)


def test_the_first_row_solve_equals_numpy_solve_and_falls_back_where_not_positive_definite():
    from gyrograv import spikes

    rng = np.random.default_rng(4)
    M = rng.normal(size=(50, 5, 8))
    A = M @ np.swapaxes(M, 1, 2)
    A[7] = np.diag([1.0, -2.0, 3.0, 1.0, 1.0]) + 0.1  # symmetric, indefinite: Cholesky fails, the LU solve does not
    b = rng.normal(size=(50, 5))
    d, h = spikes._first_row_solve(A, b)
    g = np.linalg.solve(A, np.eye(5)[None, :, :1].repeat(50, axis=0))[..., 0]
    assert np.allclose(d, -np.einsum("np,np->n", g, b), rtol=1e-10, atol=0)
    assert np.allclose(h, g[:, 0], rtol=1e-10, atol=0)
