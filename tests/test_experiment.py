"""Tests for gyrograv.experiment: the Monte Carlo loop the chapters share, its estimators and its readers."""

import math
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest

import gyrograv as gg
from gyrograv.estimators import classical, compensation, errors
from gyrograv.studies import experiment as E
from gyrograv.estimators.joint import fit_joint_batch
from gyrograv.model.scenario import NOMINAL
from gyrograv.units import ARCSEC

SC = NOMINAL
DT = SC.sampling_step


def test_monte_carlo_is_the_loop_it_replaces():
    """Same seed, same order: the table holds exactly what the hand-written loop of the chapters computed."""
    periods = [1.5, 3.0]
    table = E.monte_carlo(SC, {"LSQ": E.LSQ(DT), "KF": E.Kalman(DT, SC.noise_sd)}, periods, records=7, seed=11)
    assert list(table.columns) == ["periods", "estimator", "record", "R", "error"] and len(table) == 2 * 2 * 7
    rng = np.random.default_rng(11)
    for P in periods:
        t, clean, omega = SC.simulate_record(P)
        batch = clean + rng.normal(0.0, SC.noise_sd, size=(7, t.size))
        rows = table[(table.periods == P) & (table.estimator == "LSQ")]
        np.testing.assert_array_equal(rows.R.to_numpy(), gg.fit_lsq(batch, DT, omega).R)
        np.testing.assert_array_equal(rows.error.to_numpy(), gg.fit_lsq(batch, DT, omega).R - SC.R)
        assert rows.record.tolist() == list(range(7))
    bias, rms = E.bias_rms(table)
    assert list(bias) == ["LSQ", "KF"] and bias["LSQ"].shape == (2,)
    np.testing.assert_allclose(rms["LSQ"], rms["KF"], rtol=1e-6)   # the static filter is LSQ
    errors_3 = table[(table.periods == 3.0) & (table.estimator == "LSQ")].error.to_numpy() / ARCSEC
    assert rms["LSQ"][1] == pytest.approx(math.sqrt(np.mean(errors_3 ** 2)), rel=1e-14)
    assert bias["LSQ"][1] == pytest.approx(np.mean(errors_3), rel=1e-12)


def test_every_executor_gives_the_same_rows():
    """The default process pool, a thread pool, a process pool passed in, and one thread: the same table to
    the bit, since the noise is drawn before any task starts and each task is one deterministic call."""
    estimators = {"LSQ": E.LSQ(DT), "turning points": E.PerRecord(classical.fit_turning_points, DT),
                  "joint": E.Joint(DT)}
    kwargs = dict(records=3, seed=4)
    default = E.monte_carlo(SC, estimators, [1.5, 3.0], **kwargs)
    with ThreadPoolExecutor(3) as threads, ProcessPoolExecutor(2) as processes, ThreadPoolExecutor(1) as one:
        for executor in (threads, processes, one):
            other = E.monte_carlo(SC, estimators, [1.5, 3.0], **kwargs, executor=executor)
            assert other.equals(default)


def test_sources_reach_the_simulation():
    table = E.monte_carlo(replace(SC, noise_sd=0.0), {"LSQ": E.LSQ(DT)}, [3.0], records=1, seed=0, sources=())
    assert abs(table.error.iloc[0]) < 1e-12   # the exact model, no noise: LSQ recovers R
    table = E.monte_carlo(replace(SC, noise_sd=0.0), {"LSQ": E.LSQ(DT)}, [3.0], records=1, seed=0)
    assert abs(table.error.iloc[0]) > 1 * ARCSEC   # every source on: biased


def test_an_estimator_that_refuses_a_record_has_no_rms_there():
    per_record = E.PerRecord(classical.fit_turning_points, DT)
    table = E.monte_carlo(SC, {"turning points": per_record}, [0.5, 3.0], records=3, seed=1)   # half a period: too few turning points
    bias, rms = E.bias_rms(table)
    assert np.isnan(bias["turning points"][0]) and np.isnan(rms["turning points"][0]) and np.isfinite(rms["turning points"][1])


def test_the_estimators_are_the_library_fits():
    t, clean, omega = SC.simulate_record(3.0)
    batch = clean + np.random.default_rng(5).normal(0.0, SC.noise_sd, size=(3, t.size))
    told = dict(xi=1.1 * SC.damping, sources=("nonlinearity", "damping", "nonisochronism"))
    np.testing.assert_array_equal(E.Compensated(DT, told)(batch, omega), compensation.fit_compensated(batch, DT, omega, **told)[0].R)
    np.testing.assert_array_equal(E.MaximumLikelihood(DT)(batch, omega),
                                  [f.R for f in fit_joint_batch(batch, DT, omega, nonnegative_damping=False)])
    np.testing.assert_array_equal(E.PerRecord(classical.fit_transit, DT)(batch, omega), [classical.fit_transit(r, DT).R for r in batch])
    joint = E.Joint(DT, {"disturbance": True}, fallback=True)(batch, omega)
    assert joint.shape == (3,) and np.all(np.abs(joint - SC.R) < 2 * ARCSEC)
    clean_true = E.TrueCompensated(SC)(clean[None, :], omega)[0] - SC.R
    assert abs(clean_true) < 0.02 * abs(gg.fit_lsq(clean, DT, omega).R - SC.R)   # the ideal compensation removes the bias


def test_monte_carlo_refuses_bad_input():
    with pytest.raises(ValueError, match="estimators"):
        E.monte_carlo(SC, {}, [1.0], records=2, seed=0)
    with pytest.raises(ValueError, match="records"):
        E.monte_carlo(SC, {"LSQ": E.LSQ(DT)}, [1.0], records=0, seed=0)
    with pytest.raises(ValueError, match="periods"):
        E.monte_carlo(SC, {"LSQ": E.LSQ(DT)}, [-1.0], records=2, seed=0)
    with pytest.raises(ValueError, match="returned shape"), ThreadPoolExecutor() as threads:
        E.monte_carlo(SC, {"good": E.LSQ(DT), "bad": lambda records, omega: np.zeros(1)}, [1.5], records=2, seed=0,
                      executor=threads)
    with pytest.raises(ValueError, match="cannot be sent to another process.*ThreadPoolExecutor"):
        E.monte_carlo(SC, {"good": E.LSQ(DT), "closure": lambda records, omega: records[:, 0]}, [1.5], records=2, seed=0)
    with pytest.raises(ValueError, match="executor must be"):
        E.monte_carlo(SC, {"LSQ": E.LSQ(DT)}, [1.5], records=2, seed=0, executor=4)
    with pytest.raises(ValueError, match="fallback"):
        E.Joint(DT, fallback=True)


def test_readers_of_a_curve():
    grid = np.array([0.5, 1.0, 1.5, 2.0, 3.0])
    series = np.array([9.0, 4.0, 6.0, 1.0, 0.5])
    assert E.nearest(grid, 2.9) == 4 and E.nearest(grid, 0.0) == 0
    assert E.first_reaching(grid, series, 5.0) == 1.0
    assert E.first_reaching(grid, series, 5.0, where=grid == np.round(grid)) == 1.0
    assert E.first_reaching(grid, series, 0.1) == math.inf
    assert E.settled_from(grid, series, 5.0) == 2.0                         # 1.0 meets it, 1.5 does not
    assert E.settled_from(grid, np.array([1, 1, np.nan, 1, 1.0]), 5.0) == 2.0   # NaN is not settled
    assert E.settled_from(grid, series, 0.1) == math.inf
    with pytest.raises(ValueError, match="grid"):
        E.nearest([], 1.0)


def test_predicted_rms_is_bias_and_spread_in_quadrature():
    quiet = replace(SC, noise_sd=0.0)
    bias = sum(errors.error_terms(SC.n_samples(2.0), DT, SC.omega_used, A=SC.amplitude, beta=SC.phase, xi=SC.damping,
                                  d_omega=SC.frequency_mismatch, D=SC.disturbance_D, tau=SC.disturbance_tau).values())
    assert E.predicted_rms(quiet, 2.0) == pytest.approx(abs(bias) / ARCSEC, rel=1e-12)
    assert E.predicted_rms(SC, 2.0) > E.predicted_rms(quiet, 2.0)


def test_true_compensation_subtracts_only_the_simulated_sources():
    quiet = replace(SC, noise_sd=0.0)
    t, exact, omega = quiet.simulate_record(3.0, sources=())
    assert E.TrueCompensated(quiet, sources=())(exact[None, :], omega)[0] == E.LSQ(DT)(exact[None, :], omega)[0]
    t, damped, omega = quiet.simulate_record(3.0, sources=("damping",))
    raw = E.LSQ(DT)(damped[None, :], omega)[0] - SC.R
    ideal = E.TrueCompensated(quiet, sources=("damping",))(damped[None, :], omega)[0] - SC.R
    assert abs(ideal) < 0.05 * abs(raw)
    with pytest.raises(ValueError, match="unknown sources"):
        E.TrueCompensated(quiet, sources=("wind",))


def test_some_records_alone_get_the_answers_the_whole_study_gives_them():
    """monte_carlo(indices=) draws the noise as the whole study does and starts the joint fits (and the
    fallback's refits) from the fit of the whole batch's mean: the chosen records' rows are the study's.
    The joint fits and the per-record methods agree to the bit; LSQ and the filters, whose products over a
    batch of another size may round otherwise, to 1e-9'' (measured: 9e-13'')."""
    estimators = {"LSQ": E.LSQ(DT), "KF": E.Kalman(DT, SC.noise_sd), "turning points": E.PerRecord(classical.fit_turning_points, DT),
                  "ML": E.MaximumLikelihood(DT), "joint D tau": E.Joint(DT, {"disturbance": True}, fallback=True)}
    with ThreadPoolExecutor(2) as threads:
        full = E.monte_carlo(SC, estimators, [1.0, 3.0], records=12, seed=5, executor=threads)
        some = E.monte_carlo(SC, estimators, [1.0, 3.0], records=12, seed=5, executor=threads, indices=[9, 2, 5])
    assert some.record.tolist() == [2, 5, 9] * 10 and list(some.columns) == list(full.columns)
    for name in estimators:
        for P in (1.0, 3.0):
            a = full[(full.estimator == name) & (full.periods == P) & full.record.isin([2, 5, 9])].R.to_numpy()
            b = some[(some.estimator == name) & (some.periods == P)].R.to_numpy()
            if name in ("LSQ", "KF"):
                np.testing.assert_allclose(b, a, rtol=0, atol=1e-9 * ARCSEC)
            else:
                np.testing.assert_array_equal(b, a)
    for bad in ([], [12], [1, 1], [0.5]):
        with pytest.raises(ValueError, match="indices must"):
            E.monte_carlo(SC, {"LSQ": E.LSQ(DT)}, [1.5], records=12, seed=0, indices=bad)


def test_the_standard_errors_of_bias_and_rms_mean_what_they_say():
    """Over 40 seeds, the bias and the RMS of 50 exact-model records scatter as bias_rms_se says: the sd
    of each over the seeds within 30 % of the mean reported SE (the sd of 40 draws is known to about
    11 %, so this is near 3 sigma); and the formulas are those the docstring states."""
    estimators = {"LSQ": E.LSQ(DT)}
    tables = [E.monte_carlo(SC, estimators, [3.0], records=50, seed=s, sources=()) for s in range(40)]
    biases, rmses, bias_ses, rms_ses = [], [], [], []
    for table in tables:
        (b, r), (bs, rs) = E.bias_rms(table), E.bias_rms_se(table)
        biases.append(b["LSQ"][0]), rmses.append(r["LSQ"][0]), bias_ses.append(bs["LSQ"][0]), rms_ses.append(rs["LSQ"][0])
    assert np.std(biases, ddof=1) == pytest.approx(np.mean(bias_ses), rel=0.3)
    assert np.std(rmses, ddof=1) == pytest.approx(np.mean(rms_ses), rel=0.3)
    e = tables[0].error.to_numpy() / ARCSEC
    assert bias_ses[0] == pytest.approx(np.std(e) / math.sqrt(50), rel=1e-12)
    assert rms_ses[0] == pytest.approx(np.std(e ** 2) / (2 * math.sqrt(np.mean(e ** 2)) * math.sqrt(50)), rel=1e-12)
    assert E.to_uncertainty(11.9023, 0.004) == "11.902" and E.to_uncertainty(1.0912, 0.11) == "1.1"


def test_a_joint_batch_starts_from_the_reference_it_is_given():
    t, clean, omega = SC.simulate_record(3.0)
    batch = clean + np.random.default_rng(8).normal(0.0, SC.noise_sd, size=(4, t.size))
    default = [f.R for f in fit_joint_batch(batch, DT, omega)]
    assert [f.R for f in fit_joint_batch(batch, DT, omega, reference=batch.mean(axis=0))] == default
    other = [f.R for f in fit_joint_batch(batch, DT, omega, reference=clean)]   # another start, the same minima
    np.testing.assert_allclose(other, default, rtol=0, atol=1e-4 * 0.1 * ARCSEC)
    with pytest.raises(ValueError, match="reference must be one record of"):
        fit_joint_batch(batch, DT, omega, reference=clean[:-1])
