"""Tests for gyrograv.compensation: the paper's compensation, as told and as an instrument runs it."""

import numpy as np
import pytest

import gyrograv as gg
from gyrograv.estimators import compensation as C
from gyrograv.estimators import errors as E
from gyrograv.model.scenario import NOMINAL


def test_compensation_with_true_parameters_removes_most_of_the_error():
    s = NOMINAL
    t = s.times()
    psi = gg.simulate(t, R=s.R, A=s.amplitude, beta=s.phase, omega0=s.omega0, xi=s.damping,
                      disturbance=s.disturbance())
    raw = gg.fit_lsq(psi, s.sampling_step, s.omega_used)
    terms = E.error_terms(len(t), s.sampling_step, s.omega_used, A=s.amplitude, beta=s.phase, xi=s.damping,
                          d_omega=s.frequency_mismatch, D=s.disturbance_D, tau=s.disturbance_tau)
    compensated = gg.fit_lsq(C.compensate(psi, terms), s.sampling_step, s.omega_used)
    assert abs(compensated.R - s.R) < 0.1 * abs(raw.R - s.R)


def test_fit_compensated_runs_and_validates():
    s = NOMINAL
    psi = gg.simulate(s.times(), R=s.R, A=s.amplitude, beta=s.phase, omega0=s.omega0, xi=s.damping)
    est, terms = C.fit_compensated(psi, 1.0, s.omega0, xi=s.damping, sources=("nonlinearity", "damping", "nonisochronism"))
    assert set(terms) == {"nonlinearity", "damping", "nonisochronism"}
    assert abs(est.R - s.R) < abs(gg.fit_lsq(psi, 1.0, s.omega0).R - s.R)
    with pytest.raises(ValueError, match="unknown error sources"):
        C.fit_compensated(psi, 1.0, s.omega0, sources=("wind",))
    with pytest.raises(ValueError, match="iterations"):
        C.fit_compensated(psi, 1.0, s.omega0, iterations=0)
    with pytest.raises(ValueError, match="NaN or infinite"):
        C.fit_compensated(np.where(np.arange(psi.size) == 7, np.nan, psi), 1.0, s.omega0)


def test_fit_compensated_batch_equals_record_by_record():
    """The batch (one matrix product) and each record alone (its own QR) sum in other orders.

    Each LSQ state is a dot product x_k = sum_i W_ki psi_i, whose forward error in any order is at
    most gamma_n sum_i |W_ki psi_i| with gamma_n = n u / (1 - n u) (Higham, Accuracy and Stability
    of Numerical Algorithms, 2nd ed., sec. 3.1); two orders differ by at most twice that. The
    compensated R is the LSQ R minus first-order terms that are smooth functions of the fitted
    amplitude and phase, so R gets twice the bound again, and the terms (cubic in A at most, with
    the phase in sines and cosines) at most ten times the relative bound of the amplitude. The
    observed differences are about 5e-18 rad against a bound of about 8e-15 here: the test holds
    the bound, not today's last bits, which other BLAS and SIMD kernels move (relative 1.85e-14 to
    4.7e-15 on three of them)."""
    from gyrograv.estimators.lsq import lsq_operator

    s = NOMINAL
    t, clean, om = s.simulate_record(2.5)
    records = clean + np.random.default_rng(3).normal(0.0, s.noise_sd, size=(6, t.size))
    told = dict(xi=1.1 * s.damping, sources=("nonlinearity", "damping", "nonisochronism"))
    batch, terms = C.fit_compensated(records, 1.0, om, **told)
    u = np.finfo(float).eps / 2
    gamma = t.size * u / (1 - t.size * u)
    W = np.abs(lsq_operator(t.size, 1.0, om).weights[:3])
    for i, r in enumerate(records):
        one, one_terms = C.fit_compensated(r, 1.0, om, **told)
        bound = 2 * gamma * (W @ np.abs(r))               # two summation orders, each state
        assert abs(batch.R[i] - one.R) <= 2 * bound[0]
        amplitude = float(np.hypot(one.Ac, one.As))
        rel = 10 * max(bound[1], bound[2]) / amplitude
        assert all(terms[k][i] == pytest.approx(one_terms[k], rel=rel, abs=1e-300) for k in told["sources"])


def test_the_compensation_lives_in_its_own_module():
    """An estimator, not a formula: exported by the package from compensation, and no longer by errors."""
    assert C.fit_compensated is gg.fit_compensated
    assert not hasattr(E, "fit_compensated") and not hasattr(E, "compensate")


def test_compensate_validates_its_record_and_its_terms():
    with pytest.raises(ValueError, match="NaN or infinite"):
        C.compensate(np.array([0.0, np.nan, 1.0, 2.0]), {"damping": 1e-6})
    with pytest.raises(ValueError, match="error terms must be finite"):
        C.compensate(np.zeros(10), {"damping": np.inf})
    assert np.array_equal(C.compensate(np.zeros(4), {"damping": 1.0, "disturbance": 0.5}), np.full(4, -1.5))


def test_fit_compensated_needs_a_source():
    with pytest.raises(ValueError, match="at least one error source"):
        C.fit_compensated(np.zeros((2, 50)) + 1e-3, 1.0, 2 * np.pi / 40, sources=())


def test_errors_over_phases_are_the_single_record_fits_at_each_phase():
    from dataclasses import replace

    s = NOMINAL
    betas = np.array([0.6, 2.09])
    over = C.errors_over_phases(s, 3.0, betas, xi_errors=(0.1, -0.3))
    for j, beta in enumerate(betas):
        t, psi, omega = replace(s, phase=float(beta)).simulate_record(3.0)
        assert over["uncompensated"][j] == pytest.approx(gg.fit_lsq(psi, s.sampling_step, omega).R - s.R, rel=1e-9)
        for e in (0.1, -0.3):
            est, _ = C.fit_compensated(psi, s.sampling_step, omega, xi=(1 + e) * s.damping, sources=C.INSTRUMENT_SOURCES)
            assert over[e][j] == pytest.approx(est.R - s.R, rel=1e-9)
    # with the true parameters only second-order remainders are left: far below the uncompensated error
    assert np.all(np.abs(over["true parameters"]) < 0.05 * np.abs(over["uncompensated"]))


def test_phase_grid_and_bad_arguments():
    assert C.phase_grid(4) == pytest.approx([0, np.pi / 2, np.pi, 3 * np.pi / 2])
    with pytest.raises(ValueError, match="m must"):
        C.phase_grid(0)
    with pytest.raises(ValueError, match="betas"):
        C.errors_over_phases(NOMINAL, 3.0, [])
    with pytest.raises(ValueError, match="xi_errors"):
        C.errors_over_phases(NOMINAL, 3.0, [0.6], xi_errors=(-1.0,))


# --- reproducers of the long fuzz profile (tests/test_fuzz.py, GYROGRAV_FUZZ=long) ----------------

@pytest.mark.filterwarnings("error")
def test_a_record_whose_fitted_amplitude_is_not_below_pi_is_refused():
    """The fuzz's record (2.9 periods, 60 samples at 20 s) with its first sample 1e300 fitted an amplitude
    of 3.6e298 rad, whose cube overflowed the nonlinearity term (a RuntimeWarning): the error terms are
    those of a swing about north, so an amplitude of pi rad or more is refused naming psi, dt and omega,
    for one record and in a batch; so is the amplitude the terms correct it to (a step that aliases the
    swing, dt = 154322 s, the fuzz's next draw: 3.27 rad after the first correction). The record itself is
    compensated as before."""
    w, dt = 2 * np.pi / 420.0, 20.0
    t = np.arange(60) * dt
    psi = 60 * gg.ARCSEC + 0.026 * np.sin(w * t + 0.6) + np.random.default_rng(0).normal(0, 1e-5, 60)
    spoiled = psi.copy()
    spoiled[0] = 1e300
    with pytest.raises(ValueError, match=r"the fit of psi at this dt and omega has an amplitude that reaches 3.55e\+298 rad"):
        gg.fit_compensated(spoiled, dt, w, xi=2e-5)
    with pytest.raises(ValueError, match=r"the fit of psi at this dt and omega has an amplitude that reaches"):
        gg.fit_compensated(np.stack([psi, spoiled]), dt, w, xi=2e-5)
    with pytest.raises(ValueError, match=r"the amplitude corrected by the error terms .* reaches 3.\d+ rad, not below pi.*"
                                         r"are dt and omega the record's"):
        gg.fit_compensated(psi, 154322.0, w, xi=2e-5)
    est, terms = gg.fit_compensated(psi, dt, w, xi=2e-5)
    assert np.isfinite(est.R) and all(np.isfinite(list(terms.values())))
