"""Tests for gyrograv.estimators.joint (its parts: results, nonlinear, batch, ml): the joint fit by variable
projection, its batch paths, and the ML estimate."""

import numpy as np
import pytest

import gyrograv as gg
from gyrograv.estimators import crlb
from gyrograv.estimators.joint import VariableProjection, fit_joint, fit_joint_batch, ml_estimate
from gyrograv.model.scenario import NOMINAL as S
from gyrograv.units import ARCSEC


def test_joint_recovers_every_parameter_without_noise():
    t, psi, om = S.simulate_record(3, sources=("damping", "frequency_mismatch"))
    j = fit_joint(psi, 1.0, om)
    assert j.converged
    assert j.R == pytest.approx(S.R, abs=1e-6 * ARCSEC)
    assert j.omega == pytest.approx(np.sqrt(S.omega0**2 - S.damping**2), rel=1e-10)  # the damped frequency
    assert j.xi == pytest.approx(S.damping, rel=1e-6)
    assert j.A == pytest.approx(S.amplitude, rel=1e-9)


def test_joint_with_disturbance_removes_it():
    t, psi, om = S.simulate_record(3, sources=("damping", "frequency_mismatch", "disturbance"))
    j = fit_joint(psi, 1.0, om, disturbance=True, tau_guess=300.0)
    assert j.R == pytest.approx(S.R, abs=1e-4 * ARCSEC)
    assert j.D == pytest.approx(S.disturbance_D, rel=1e-4)
    assert j.tau == pytest.approx(S.disturbance_tau, rel=1e-4)


def _batch_is_fit_joint(records, batch, om, **kwargs):
    """The batch's answers are fit_joint's, on every 15th record (as test_batched_fit_finds_the_same_minimum_as_cold_fits
    holds them): so the Monte Carlo statistics of the whole batch, an eighth of the cost of a loop of
    fit_joint, are those of fit_joint to a thousandth of a standard error."""
    assert all("batched" in f.message for f in batch)  # none fell back to fit_joint
    for r, warm in list(zip(records, batch))[::15]:
        cold = fit_joint(r, 1.0, om, **kwargs)
        assert abs(warm.R - cold.R) < 1e-3 * cold.standard_errors["R"]
        np.testing.assert_allclose(warm.covariance, cold.covariance, rtol=1e-3)


def test_joint_standard_error_matches_monte_carlo_and_the_bound():
    t, clean, om = S.simulate_record(2.5, sources=("damping", "frequency_mismatch"))
    rng = np.random.default_rng(21)
    records = np.array([clean + rng.normal(0, S.noise_sd, t.size) for _ in range(150)])
    fits = fit_joint_batch(records, 1.0, om)
    _batch_is_fit_joint(records, fits, om)
    errors = np.array([f.R for f in fits]) - S.R
    bound = crlb.cramer_rao_bound(t.size, 1.0, S.omega0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd,
                                  xi=S.damping, case="frequency_and_damping_unknown")
    # MSE / CRLB within 3 Monte Carlo standard errors of 1 (sqrt(2/150) = 0.12)
    assert np.mean(errors**2) / bound == pytest.approx(1.0, abs=0.35)
    assert np.median([f.standard_errors["R"] for f in fits]) == pytest.approx(np.sqrt(bound), rel=0.15)


def test_joint_flags_an_unidentifiable_disturbance():
    t, psi, om = S.simulate_record(1.0, sources=("damping",))  # no disturbance in the data, one period
    with pytest.raises(ValueError, match="not identifiable|did not|failed"):
        fit_joint(psi + np.random.default_rng(2).normal(0, S.noise_sd, t.size), 1.0, om, disturbance=True)
    j = fit_joint(psi + np.random.default_rng(2).normal(0, S.noise_sd, t.size), 1.0, om, disturbance=True, raise_on_failure=False)
    assert not j.converged and "not identifiable" in j.message


@pytest.mark.parametrize("kwargs, message", [(dict(dt=0.0), "dt must be > 0"), (dict(omega_guess=-1.0), "omega_guess must be > 0")])
def test_joint_bad_input(kwargs, message):
    args = dict(dt=1.0, omega_guess=0.01)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        fit_joint(np.zeros(100), args["dt"], args["omega_guess"])
    with pytest.raises(ValueError, match="parameters and needs more"):
        fit_joint(np.zeros(5), 1.0, 0.01)


def test_joint_with_disturbance_attains_its_bound():
    """MSE / CRLB (frequency, damping and disturbance unknown) within Monte Carlo error of 1."""
    t, clean, om = S.simulate_record(3)
    rng = np.random.default_rng(22)
    records = np.array([clean + rng.normal(0, S.noise_sd, t.size) for _ in range(100)])
    fits = fit_joint_batch(records, 1.0, om, disturbance=True)
    _batch_is_fit_joint(records, fits, om, disturbance=True)
    errors = np.array([f.R for f in fits]) - S.R
    bound = crlb.cramer_rao_bound(t.size, 1.0, S.omega0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd, xi=S.damping,
                                  D=S.disturbance_D, tau=S.disturbance_tau, case="frequency_damping_disturbance_unknown")
    # the nonlinear pendulum's O(A^3) terms are unmodelled but far below the noise (chapter 2);
    # 3 Monte Carlo standard errors of the ratio: 3 sqrt(2/100) = 0.42
    assert np.mean(errors**2) / bound == pytest.approx(1.0, abs=0.42)


def test_projection_jacobian_matches_finite_differences():
    """The analytic variable-projection Jacobian (Golub & Pereyra) against central differences."""
    t, psi, om = S.simulate_record(2.0)
    psi = psi + np.random.default_rng(4).normal(0, S.noise_sd, t.size)
    for damping, disturbance in [(False, False), (True, False), (True, True)]:
        vp = VariableProjection(psi, t, om, damping, disturbance)
        z = np.array([0.3] + ([0.02] if damping else []) + ([2.0] if disturbance else []))
        jac = vp.jacobian(z).copy()
        for k in range(z.size):
            h = 1e-6 * max(1.0, abs(z[k]))
            up, down = z.copy(), z.copy()
            up[k] += h
            down[k] -= h
            numeric = (vp.residual(up) - vp.residual(down)) / (2 * h)
            assert np.max(np.abs(jac[:, k] - numeric)) < 1e-6 * np.max(np.abs(numeric))


def test_batched_fit_finds_the_same_minimum_as_cold_fits():
    """fit_joint_batch (one Levenberg-Marquardt over the whole batch, warm-started) against fit_joint
    (scipy's trust-region solver, per record, from the omega scan): two solvers, one minimum."""
    t, clean, om = S.simulate_record(2.5)
    records = clean + np.random.default_rng(6).normal(0, S.noise_sd, size=(10, t.size))
    for disturbance in (False, True):
        batch = fit_joint_batch(records, 1.0, om, disturbance=disturbance, chunk=4)  # several chunks
        assert all("batched" in f.message for f in batch)  # none fell back to fit_joint
        for r, warm in zip(records, batch):
            cold = fit_joint(r, 1.0, om, disturbance=disturbance)
            # the two searches stop at the same minimum to a thousandth of its standard error
            assert abs(warm.R - cold.R) < 1e-3 * cold.standard_errors["R"]
            assert abs(warm.omega - cold.omega) < 1e-3 * cold.standard_errors["omega"]
            np.testing.assert_allclose(warm.covariance, cold.covariance, rtol=1e-3)


def test_batch_and_start_validation():
    t, psi, om = S.simulate_record(2.0)
    with pytest.raises(ValueError, match="shape \\(m, n\\)"):
        fit_joint_batch(psi, 1.0, om)
    with pytest.raises(ValueError, match="chunk must be"):
        fit_joint_batch(np.vstack([psi, psi]), 1.0, om, chunk=0)
    with pytest.raises(ValueError, match="converged JointEstimate"):
        fit_joint(psi, 1.0, om, start={"omega": om})
    no_disturbance = fit_joint(psi, 1.0, om)
    with pytest.raises(ValueError, match="no disturbance time constant"):
        fit_joint(psi, 1.0, om, disturbance=True, start=no_disturbance)


def test_a_disturbance_longer_than_a_hundred_records_is_flagged_not_reported():
    """tau >> T makes D e^{-t/tau} a straight line whose level R cannot be told from: flagged."""
    t, psi, om = S.simulate_record(2.0, sources=("damping",))
    ramp = psi + 1e-4 * np.exp(-t / (1e4 * t[-1]))
    j = fit_joint(ramp, 1.0, om, disturbance=True, raise_on_failure=False)
    assert not j.converged and "not identifiable" in j.message


def test_batched_fit_flags_the_same_records_as_cold_fits():
    """One period cannot identify D and tau in most records: the batch must flag exactly those."""
    t, clean, om = S.simulate_record(1.0)
    records = clean + np.random.default_rng(2011).normal(0, S.noise_sd, size=(12, t.size))
    batch = fit_joint_batch(records, 1.0, om, disturbance=True, raise_on_failure=False)
    cold = [fit_joint(r, 1.0, om, disturbance=True, raise_on_failure=False) for r in records]
    assert [f.converged for f in batch] == [f.converged for f in cold]
    assert 0 < sum(f.converged for f in cold) < len(cold)  # the case is mixed, so the comparison means something
    with pytest.raises(ValueError, match="joint fit failed"):
        fit_joint_batch(records, 1.0, om, disturbance=True)


def test_unconstrained_batch_is_the_maximum_likelihood_estimate():
    """fit_joint_batch with nonnegative_damping=False against joint.ml_estimate (MINPACK on the full model,
    no projection, started from LSQ): two routes to the same unconstrained ML estimate."""
    t, clean, om = S.simulate_record(2.0, sources=())   # exact model: the true damping is 0, so about half the estimates are < 0
    records = clean + np.random.default_rng(12).normal(0, S.noise_sd, size=(12, t.size))
    batch = fit_joint_batch(records, 1.0, om, nonnegative_damping=False)
    ml = [ml_estimate(r, 1.0, om, xi_guess=0.0) for r in records]
    assert np.any([f.xi < 0 for f in batch])  # the sign is free
    for f, x in zip(batch, ml):
        assert x.names == f.names and x.converged
        assert abs(f.R - x.R) < 1e-3 * f.standard_errors["R"]
        assert abs(f.xi - x.xi) < 1e-3 * f.standard_errors["xi"]
        # the same minimum of the same sum of squares: the same covariance, sigma^2 (J'J)^-1 there (to the
        # differences of the two minima, 1e-3 SE, and of the two Jacobians' rounding)
        for k in f.names:
            assert x.standard_errors[k] == pytest.approx(f.standard_errors[k], rel=1e-3), k
    bounded = fit_joint_batch(records, 1.0, om)
    assert all(f.xi >= 0 for f in bounded)


@pytest.mark.parametrize("off", [-0.045, -0.01, 0.03, 0.045])
def test_joint_needs_the_frequency_only_to_within_its_scan(off):
    """The omega scan covers +/- 5 % of the guess: told a frequency up to 4.5 % off, the fit still finds the
    true (damped) frequency and R, one record and a batch alike."""
    t, psi, _ = S.simulate_record(2.0, sources=("damping", "frequency_mismatch"))
    j = fit_joint(psi, 1.0, S.omega0 * (1 + off))
    assert j.omega == pytest.approx(np.sqrt(S.omega0**2 - S.damping**2), rel=1e-9)
    assert j.R == pytest.approx(S.R, abs=1e-6 * ARCSEC)
    records = psi + np.random.default_rng(0).normal(0, S.noise_sd, size=(6, t.size))
    fits = fit_joint_batch(records, 1.0, S.omega0 * (1 + off))
    assert all(abs(f.R - S.R) < 5 * f.standard_errors["R"] for f in fits)


@pytest.mark.parametrize("factor", [1e-6, 1e100, 1e-200])
def test_the_joint_fit_does_not_depend_on_the_units_of_psi(factor):
    """It fits the record in units of its largest value: psi * factor gives R * factor, the same
    frequency and damping, and standard errors * factor (once the solver stopped early on small psi)."""
    t = np.arange(1471.0)
    psi = gg.simulate(t, R=3e-4, A=0.026, beta=0.6, omega0=2 * np.pi / 420, xi=2.5e-5, noise_sd=1e-5,
                      rng=np.random.default_rng(1))
    ref = gg.fit_joint(psi, 1.0, 2 * np.pi / 420)
    got = gg.fit_joint(psi * factor, 1.0, 2 * np.pi / 420)
    assert got.converged
    assert abs(got.R / factor - ref.R) < 1e-6 * ref.standard_errors["R"]
    assert abs(got.omega / ref.omega - 1) < 1e-12 and abs(got.xi - ref.xi) < 1e-6 * ref.standard_errors["xi"]
    assert abs(got.standard_errors["R"] / factor / ref.standard_errors["R"] - 1) < 1e-9


# --- the linearised batch path -----------------------------------------------------------------

def _as_vector(j, names):
    x = {"R": j.R, "Ac": j.A * np.cos(j.beta), "As": j.A * np.sin(j.beta), "omega": j.omega, "xi": j.xi,
         "D": j.D, "tau": j.tau}
    return np.array([x[k] for k in names])


def _records(m, seed, periods=3.0):
    t, clean, omega = S.simulate_record(periods)
    return t, clean + np.random.default_rng(seed).normal(0.0, S.noise_sd, size=(m, t.size)), omega


def _check_record_by_record(batch, psi, t, omega, se_rtol=1e-3, **model):
    """Every record's parameters within 0.01 of its standard error of fit_joint's, and its standard
    errors within se_rtol of fit_joint's (a standard error is itself uncertain by about 2 % here,
    1 / sqrt(2 dof), so 1e-3 is far inside what matters)."""
    for i, record in enumerate(psi):
        ref = fit_joint(record, omega_guess=omega, t=t, **model)
        se = np.array([ref.standard_errors[k] for k in batch.names])
        gap = np.abs(batch.values[i] - _as_vector(ref, batch.names)) / se
        assert np.all(gap < 0.01), (i, batch.linearised[i], dict(zip(batch.names, gap)))
        np.testing.assert_allclose(batch.value_errors[i], se, rtol=se_rtol)
        for k in ("A", "beta", "period"):  # the derived parameters' too, by the same delta method
            assert batch.standard_errors[k][i] == pytest.approx(ref.standard_errors[k], rel=se_rtol), (i, k)


def test_linearised_batch_equals_the_per_record_fits():
    from gyrograv.estimators.joint import fit_joint_linearised

    t, psi, omega = _records(60, seed=11)
    batch = fit_joint_linearised(psi, omega_guess=omega, t=t)
    assert batch.linearised.all() and batch.converged.all()
    _check_record_by_record(batch, psi, t, omega)
    one = batch.estimate(3)
    assert one.converged and abs(one.R - batch.R[3]) == 0 and one.standard_errors["R"] == batch.value_errors[3, 0]


def test_outlying_records_are_fitted_on_their_own_and_still_agree():
    """A record of another motion (the period 2 % off, another swing) fails the second-order check
    and goes through fit_joint; the batch's other records keep the linearised answer."""
    from gyrograv.estimators.joint import fit_joint_linearised
    from gyrograv.model.motion import simulate

    t, psi, omega = _records(30, seed=12)
    rng = np.random.default_rng(5)
    for i, (factor, amplitude) in enumerate([(1.02, S.amplitude), (1.0, 0.5 * S.amplitude), (0.985, 1.3 * S.amplitude)]):
        psi[7 * i + 2] = simulate(t, R=S.R + 20 * ARCSEC, A=amplitude, beta=S.phase + 0.4, omega0=S.omega0 * factor,
                                  xi=S.damping, noise_sd=S.noise_sd, rng=rng)
    batch = fit_joint_linearised(psi, omega_guess=omega, t=t)
    outliers = [2, 9, 16]
    assert not batch.linearised[outliers].any()
    assert batch.linearised[[k for k in range(30) if k not in outliers]].all()
    _check_record_by_record(batch, psi, t, omega)


def test_linearised_batch_with_the_disturbance():
    from gyrograv.estimators.joint import fit_joint_linearised

    t, psi, omega = _records(20, seed=13, periods=3.5)
    batch = fit_joint_linearised(psi, omega_guess=omega, t=t, disturbance=True)
    # tau is the least well determined and most nonlinear parameter: about half the records need a
    # second-order correction above LINEARISED_TOLERANCE in it and are fitted on their own (measured 11 of 20)
    assert batch.names[-2:] == ("D", "tau") and batch.linearised.any()
    # tau's standard error moves with tau to second order, which the first-order J'J leaves out:
    # measured 0.24 % off fit_joint's on a linearised record, hence 1 % here
    _check_record_by_record(batch, psi, t, omega, se_rtol=1e-2, disturbance=True)


def test_linearised_batch_refuses_bad_records():
    from gyrograv.estimators.joint import fit_joint_linearised

    t, psi, omega = _records(4, seed=14)
    psi[2, 100] = np.nan
    with pytest.raises(ValueError, match=r"records contains 1 NaN or infinite sample\(s\), first at index \(2, 100\)"):
        fit_joint_linearised(psi, omega_guess=omega, t=t)
    with pytest.raises(ValueError, match="records must have shape"):
        fit_joint_linearised(psi[0], omega_guess=omega, t=t)
    with pytest.raises(ValueError, match="tolerance must be > 0"):
        fit_joint_linearised(psi[:2, :], omega_guess=omega, t=t, tolerance=0.0)


def test_the_gauss_newton_reference_is_fit_joints_minimum():
    """The linearised batch starts from the reference record's minimum found by Gauss-Newton (a tenth
    of fit_joint's cost): it must be the minimum fit_joint finds, to far below a standard error."""
    from gyrograv.estimators.joint.ml import _gauss_newton_reference

    t, psi, omega = _records(5, seed=21)
    for record in psi:
        gn = _gauss_newton_reference(record, t, omega, 0.05, damping=True, nonnegative_damping=True)
        ref = fit_joint(record, omega_guess=omega, t=t, tolerance=1e-12)
        se = ref.standard_errors
        assert gn is not None
        assert abs(gn["R"] - ref.R) < 1e-5 * se["R"] and abs(gn["omega"] - ref.omega) < 1e-5 * se["omega"]
        assert abs(gn["xi"] - ref.xi) < 1e-5 * se["xi"]


def test_the_gauss_newton_reference_gives_way_to_fit_joint():
    """Where Gauss-Newton cannot give the reference (negative damping under the constraint, or no
    convergence), it says so and the batch's reference comes from fit_joint: the answers still agree."""
    from gyrograv.estimators.joint import fit_joint_linearised
    from gyrograv.estimators.joint.ml import _gauss_newton_reference
    from gyrograv.model.motion import simulate

    t, _, omega = _records(1, seed=22)
    rng = np.random.default_rng(23)
    undamped = np.array([simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=S.omega0, xi=0.0, noise_sd=S.noise_sd,
                                  rng=rng) for _ in range(12)])
    median = np.median(undamped, axis=0)
    free = _gauss_newton_reference(median, t, omega, 0.05, damping=True, nonnegative_damping=False)
    assert free["xi"] < 0   # this seed's reference has negative damping (measured -1.1e-8 1/s) ...
    assert _gauss_newton_reference(median, t, omega, 0.05, damping=True, nonnegative_damping=True) is None  # refused
    assert _gauss_newton_reference(median, t, omega, 0.05, damping=True, nonnegative_damping=False, iterations=1) is None
    batch = fit_joint_linearised(undamped, omega_guess=omega, t=t)
    _check_record_by_record(batch, undamped, t, omega)


def test_a_wide_frequency_scan_of_a_long_record_is_bounded(monkeypatch):
    """Issue 22: fit_joint(omega_search=0.99) on 39,000 samples took 15 s in its scan (1,840 trials x
    39,000 samples). The scan now works on at most SCAN_WORK trial-samples where 16 samples a period
    allow, and still lands within a grid step of the frequency. Shown at a tenth of the scale, with
    SCAN_WORK lowered to match (the mechanism is the same; the real case costs seconds)."""
    import math

    from gyrograv.estimators.joint import nonlinear as joint   # where the scan and its constants live

    monkeypatch.setattr(joint, "SCAN_WORK", 100_000)
    n, w = 6_000, 2 * np.pi / 420
    t = np.arange(n, dtype=float)
    psi = 1e-4 + 0.02 * np.sin(w * t + 0.6) + np.random.default_rng(0).normal(0, 1e-5, n)
    work = []
    real = joint._batch_projection

    def counted(batch, *args, **kwargs):
        work.append(batch.shape[0] * batch.shape[1])
        return real(batch, *args, **kwargs)
    monkeypatch.setattr(joint, "_batch_projection", counted)
    omega = joint._scan_omega(psi, t, w, 0.5, False, math.inf, None, raw=psi)
    assert sum(work) <= joint.SCAN_WORK * 1.05, sum(work)  # unthinned: 143 trials x 6,000 samples = 860,000
    assert abs(omega - w) <= 0.1 * 2 * np.pi / t[-1]


@pytest.mark.parametrize("chirp, message", [(0.1, "pair"), ((0.1,), "pair"), (("a", 1.0), "pair"),
                                            ((float("nan"), 1e-5), "finite")])
def test_a_chirp_that_is_not_a_pair_of_finite_numbers_is_refused(chirp, message):
    t, clean, omega = S.simulate_record(3.0)
    with pytest.raises(ValueError, match=f"chirp must be.*{message}"):
        fit_joint(clean, t=t, omega_guess=omega, chirp=chirp)


@pytest.mark.parametrize("whitened", [False, True], ids=["white", "whitened"])
def test_single_record_projection_equals_the_batch_projection(whitened):
    """_single_projection (what the least-squares search of fit_joint evaluates: 2-D LAPACK calls) gives
    _batch_projection's residuals, linear parameters and Jacobian on a batch of one, for every
    combination of the model's parts, on uneven stamps, plain and through a whitening filter."""
    from gyrograv import noise
    from gyrograv.estimators.joint import nonlinear as joint

    NoiseModel = noise.NoiseModel
    t, psi, om = S.simulate_record(3.0)
    rng = np.random.default_rng(8)
    t = np.sort(t + rng.uniform(-0.2, 0.2, t.size))
    t -= t[0]
    psi = psi + rng.normal(0, S.noise_sd, t.size)
    psi = psi / np.max(np.abs(psi))
    whiten = NoiseModel("ar1+white", 30.0, 4.0).whitener(t) if whitened else None
    target = psi if whiten is None else whiten(psi)
    delta = joint.chirp_phase(t, -1e-4, 2e-4)
    for damping, disturbance, drift, harmonic in [(False, False, False, False), (True, False, False, False),
                                                  (True, True, False, False), (False, True, True, False),
                                                  (True, False, True, True), (True, True, True, True),
                                                  (True, False, 3, False), (True, True, 3, True)]:
        z = np.array([0.3] + ([0.02] if damping else []) + ([2.0] if disturbance else []))
        batch = joint._batch_projection(target[None], t, om, damping, disturbance, z[None], whiten=whiten, drift=drift,
                                        harmonic=harmonic, delta=delta)
        single = joint._single_projection(target, t, om, damping, disturbance, z, whiten=whiten, drift=drift,
                                          harmonic=harmonic, delta=delta)
        for b, s in zip(batch, single):
            # two summation orders of the same QR and products: equal to a few hundred ulps of the largest entry
            assert s.shape == b[0].shape
            assert np.max(np.abs(s - b[0])) <= 1e-12 * np.max(np.abs(b[0]))


# --- reproducers of the long fuzz profile (tests/test_fuzz.py, GYROGRAV_FUZZ=long) ----------------

_FUZZ_W, _FUZZ_DT = 2 * np.pi / 420.0, 20.0
_FUZZ_T = np.arange(60) * _FUZZ_DT
_FUZZ_PSI = 60 * ARCSEC + 0.026 * np.sin(_FUZZ_W * _FUZZ_T + 0.6) + np.random.default_rng(0).normal(0, 1e-5, 60)


@pytest.mark.filterwarnings("error")
def test_a_tolerance_below_the_machine_epsilon_is_refused():
    """least_squares warns, and disables its stopping tests, for a tolerance below the machine epsilon:
    fit_joint refuses it, naming tolerance (the fuzz drew 1e-300); the epsilon itself is taken."""
    with pytest.raises(ValueError, match=r"tolerance must be in \[2.22e-16, 1\)"):
        fit_joint(_FUZZ_PSI, _FUZZ_DT, _FUZZ_W, tolerance=1e-300)
    with pytest.raises(ValueError, match="tolerance must be in"):
        fit_joint(_FUZZ_PSI, _FUZZ_DT, _FUZZ_W, tolerance=np.nextafter(np.finfo(float).eps, 0))
    assert fit_joint(_FUZZ_PSI, _FUZZ_DT, _FUZZ_W, tolerance=np.finfo(float).eps).converged


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("index, value", [(1, 2.9980751e152), (40, 4.35661076e152)])
def test_linearised_batch_refuses_records_whose_squares_overflow(index, value):
    """Zeros with one sample near 3e152 (the fuzz's draws) overflowed the linearised step's products
    (RuntimeWarning in matmul and norm): refused, naming records; at the bound, 1e100, the step's
    numbers stay finite."""
    from gyrograv.estimators.joint import MAX_RECORD, fit_joint_linearised

    records = np.zeros((2, 60))
    records[0, index] = value
    with pytest.raises(ValueError, match=r"records must be in radians: the largest \|value\| is [34](\.\d+)?e\+152"):
        fit_joint_linearised(records, _FUZZ_DT, _FUZZ_W)
    records[0, index] = MAX_RECORD
    assert np.all(np.isfinite(fit_joint_linearised(records, _FUZZ_DT, _FUZZ_W).values))
    at_bound = np.stack([_FUZZ_PSI, _FUZZ_PSI[::-1]]) * (MAX_RECORD / np.max(np.abs(_FUZZ_PSI)))
    assert np.all(np.isfinite(fit_joint_linearised(at_bound, _FUZZ_DT, _FUZZ_W).values))


@pytest.mark.filterwarnings("error")
def test_fitted_far_before_the_record_is_refused_naming_t():
    """At t = -3.45e26 s (the fuzz's draw) exp(-xi t) of the fitted damping overflowed with a
    RuntimeWarning: the curve is computed with overflow ignored and its non-finite values refused,
    naming t; at the record's own times it is the curve as before. The fitted xi of this degenerate
    record differs between BLAS kernels (under OpenBLAS's Prescott kernels the draw no longer
    overflows), so the time is taken where exp(-xi t) = e^1000 overflows for this fit's own xi."""
    fit = fit_joint(_FUZZ_PSI, _FUZZ_DT, _FUZZ_W)
    assert fit.xi > 0
    with pytest.raises(ValueError, match="the fitted curve overflows at some of the times t"):
        fit.fitted(np.full(60, -1000.0 / fit.xi))
    assert np.array_equal(fit.fitted(_FUZZ_T), fit.curve(_FUZZ_T))


def test_a_curving_zero_is_fitted_to_the_cubic_and_refused_beyond_it():
    """drift=3: the zero R + r t + r2 t^2 + r3 t^3, R the zero at the first sample; each coefficient within
    4 SE of the truth on a seeded record (a chance of about 1e-4 each), and the fitted curve holds the cubic."""
    import gyrograv as gg

    t = np.arange(0.0, 1400.0)
    w = 2 * np.pi / 420
    truth = dict(r=2e-3 * gg.ARCSEC, r2=-4e-6 * gg.ARCSEC, r3=2e-9 * gg.ARCSEC)
    zero = truth["r"] * t + truth["r2"] * t**2 + truth["r3"] * t**3
    psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.5, omega0=w, xi=2e-5) + zero \
        + np.random.default_rng(11).normal(0.0, 2 * gg.ARCSEC, t.size)
    f = fit_joint(psi, t=t, omega_guess=1.01 * w, drift=3)
    assert f.names[-3:] == ("r", "r2", "r3")
    assert abs(f.R - 60 * gg.ARCSEC) < 4 * f.standard_error
    for name, value in truth.items():
        assert abs(f.parameters[name] - value) < 4 * f.standard_errors[name], name
    np.testing.assert_allclose(f.fitted(t), psi - f.residuals, rtol=0, atol=1e-12 * np.max(np.abs(psi)))
    assert fit_joint(psi, t=t, omega_guess=1.01 * w, drift=True).names[-1] == "r"
    for bad in (4, -1, 1.5, "yes"):
        with pytest.raises(ValueError, match="drift must be"):
            fit_joint(psi, t=t, omega_guess=w, drift=bad)
