"""Tests for gyrograv.recording: the Fit result, time stamps as logged, the refusals and warnings,
and coverage of the reported standard error on seeded records of every departure."""

import json
import math

import numpy as np
import pytest

from gyrograv.studies import departures as dp
from gyrograv.recordings.recording import Fit, fit_recording
from gyrograv.model.scenario import NOMINAL
from gyrograv.units import ARCSEC
from support import rows_without_bounds


@pytest.fixture(scope="module")
def sample():
    t, psi, period, R = dp.recordings("white", 1, seed=1)
    return t, psi[0], period, R


def test_the_result_has_every_promised_field(sample):
    t, psi, period, R = sample
    fit = fit_recording(psi, t, period=period)
    assert isinstance(fit, Fit) and fit.method == "joint" and fit.converged
    for name in ("R", "A", "beta", "omega", "xi", "period"):
        assert name in fit.parameters and math.isfinite(fit.standard_errors[name])
    assert fit.noise_model.startswith("white") and fit.warnings == ()
    assert abs(fit.R - R) < 4 * fit.standard_error
    assert fit.residual_rms == pytest.approx(NOMINAL.noise_sd, rel=0.1)
    assert abs(fit.lag1_autocorrelation) < 0.1 and fit.whiteness_p_value > 1e-3
    text = fit.summary()
    assert "''" in text and "noise model" in text and "period" in text
    assert "''" in repr(fit)
    json.dumps(fit.as_dict(), allow_nan=False)  # strict JSON


def test_fitted_curve_is_on_the_input_clock(sample):
    t, psi, period, _ = sample
    fit = fit_recording(psi, t + 1.7e9, period=period)
    resid = psi - fit.fitted(t + 1.7e9)
    assert np.sqrt(np.mean(resid**2)) == pytest.approx(fit.residual_rms, rel=1e-6)


def test_epoch_shift_leaves_R_unchanged(sample):
    t, psi, period, _ = sample
    a = fit_recording(psi, t, period=period)
    b = fit_recording(psi, t + 1.7e9, period=period)
    assert abs(a.R - b.R) < 1e-3 * a.standard_error


def test_dropping_samples_moves_R_by_well_under_its_se(sample):
    t, psi, period, _ = sample
    a = fit_recording(psi, t, period=period)
    keep = np.ones(t.size, bool)
    keep[np.random.default_rng(2).choice(np.arange(1, t.size - 1), 15, replace=False)] = False
    b = fit_recording(psi[keep], t[keep], period=period)
    assert abs(a.R - b.R) < 0.3 * a.standard_error


def test_dt_and_uniform_stamps_agree(sample):
    t, psi, period, _ = sample
    a = fit_recording(psi, dt=1.0, period=period)
    b = fit_recording(psi, t, period=period)
    assert a.R == pytest.approx(b.R, abs=1e-9 * a.standard_error)


@pytest.mark.parametrize("method", ["lsq", "cofactor", "kalman", "turning-points", "transit"])
def test_every_method_returns_a_fit(sample, method):
    t, psi, period, R = sample
    fit = fit_recording(psi, t, period=NOMINAL.precession_period, method=method)
    assert fit.method == method and abs(fit.R - R) < 30 * ARCSEC
    if method in ("lsq", "cofactor", "kalman"):
        assert math.isfinite(fit.standard_error)
        assert np.all(np.isfinite(fit.fitted(t)))
    else:
        with pytest.raises(ValueError, match="fits no curve"):
            fit.fitted(t)
    if method == "kalman":
        assert any("least squares computed recursively" in note for note in fit.notes)


def test_cofactor_refuses_uneven_stamps(sample):
    t, psi, period, _ = sample
    tj = t + np.random.default_rng(3).uniform(-2e-3, 2e-3, t.size)
    with pytest.raises(ValueError, match="needs a uniform step"):
        fit_recording(psi, tj, period=period, method="cofactor")


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(time_scale=1000.0), "milliseconds"),
        (dict(period=210.0), "disagrees with the record"),
        (dict(period=840.0), "disagrees with the record"),
        (dict(period=3.0), "too coarse"),
        (dict(stride=150), "too coarse"),
        (dict(periods=1.2, disturbance=True), "needs at least 2"),
        (dict(method="nope"), "method must be one of"),
        (dict(duplicate=True), "repeats"),
    ],
)
def test_real_mistakes_are_refused_with_a_hint(sample, change, message):
    t, psi, period, _ = sample
    kw = dict(period=change.get("period", period), method=change.get("method", "joint"),
              disturbance=change.get("disturbance", "auto"))
    if "periods" in change:
        keep = t <= change["periods"] * NOMINAL.precession_period
        t, psi = t[keep], psi[keep]
    if "stride" in change:
        t, psi = t[:: change["stride"]], psi[:: change["stride"]]
    if "duplicate" in change:
        t = t.copy()
        t[100] = t[99]
    with pytest.raises(ValueError, match=message):
        fit_recording(psi, t * change.get("time_scale", 1.0), **kw)


def test_disturbance_is_skipped_on_a_short_record_and_said_so(sample):
    t, psi, period, _ = sample
    keep = t <= 1.5 * NOMINAL.precession_period
    fit = fit_recording(psi[keep], t[keep], period=period)
    assert any("was not tried" in note for note in fit.notes) and "D" not in fit.parameters


def test_transient_is_kept_by_the_bic_and_reported():
    t, psi, period, R = dp.recordings("transient", 1, seed=3, periods=3.0)
    fit = fit_recording(psi[0], t, period=period)
    assert "D" in fit.parameters and any("kept" in note for note in fit.notes)
    assert abs(fit.parameters["D"] - NOMINAL.disturbance_D) < 4 * fit.standard_errors["D"]
    assert abs(fit.R - R) < 4 * fit.standard_error


def test_the_linear_method_warns_on_a_whole_period_damped_record():
    """The issue's case: 3.0 periods with a settling transient; LSQ was 9 SE off, with no warning."""
    t, psi, period, R = dp.recordings("transient", 1, seed=3, periods=3.0, frequency_error=0.0)
    fit = fit_recording(psi[0], t, period=period, method="lsq", check_bias=True)
    assert any("biased" in w for w in fit.warnings), fit.warnings
    plain = fit_recording(psi[0], t, period=period, method="lsq")   # the check is opt-in
    assert not any("biased" in w for w in plain.warnings) and plain.R == fit.R


def test_the_bias_check_is_opt_in_and_never_silent(monkeypatch):
    """Without check_bias the linear route makes no joint fit (it cost more than the linear fit itself); with
    it, a joint fit that is refused or does not converge is said, not swallowed."""
    from gyrograv.recordings import recording

    t, psi, period, _ = dp.recordings("white", 1, seed=3)
    calls = []
    real = recording._joint_result
    monkeypatch.setattr(recording, "_joint_result", lambda *a, **k: calls.append(1) or real(*a, **k))
    fit_recording(psi[0], t, period=period, method="lsq")
    assert calls == []
    fit_recording(psi[0], t, period=period, method="lsq", check_bias=True)
    assert calls == [1]

    def refuse(*a, **k):
        raise ValueError("no swing")

    monkeypatch.setattr(recording, "_joint_result", refuse)
    fit = fit_recording(psi[0], t, period=period, method="lsq", check_bias=True)
    assert any("bias check could not be made" in w and "no swing" in w for w in fit.warnings)
    with pytest.raises(ValueError, match="check_bias"):
        fit_recording(psi[0], t, period=period, check_bias=True)        # the joint route itself
    with pytest.raises(ValueError, match="check_bias"):
        fit_recording(psi[0], t, period=period, method="lsq", check_bias="yes")


def test_white_noise_model_on_coloured_noise_warns():
    t, psi, period, _ = dp.recordings("coloured", 1, seed=4)
    fit = fit_recording(psi[0], t, period=period, noise="white")
    assert any("still correlated" in w for w in fit.warnings)
    auto = fit_recording(psi[0], t, period=period)
    assert auto.noise_model.startswith("AR(1)") and not auto.warnings
    # The white model's own error bar is too small by sqrt((1 + phi)/(1 - phi)) ~ 6; since issue 23 its
    # whitened residuals failing whiteness widen it to the HAC sandwich, which then comes within a
    # factor 1.5 of the AR(1) model's (the sandwich's Bartlett window trades a little of it for variance)
    assert any("HAC" in note for note in fit.notes)
    assert fit.standard_error > auto.standard_error / 1.5


def test_spikes_are_rejected_and_counted():
    t, psi, period, R = dp.recordings("spikes", 1, seed=5)
    fit = fit_recording(psi[0], t, period=period)
    assert fit.rejected == 8 and abs(fit.R - R) < 4 * fit.standard_error
    kept = fit_recording(psi[0], t, period=period, reject_spikes=False)
    assert kept.rejected == 0 and kept.standard_error > 5 * fit.standard_error


# --- coverage ---------------------------------------------------------------------------------
# The promise: |R-hat - R| <= 2 SE in about 95 % of records. With m seeded records the share
# has binomial standard deviation sqrt(0.95 * 0.05 / m); the test allows 3 of them below 95 %
# (m = 100: 88.5 %). A standard error too large would pass that, so the mean reported SE must
# also lie within 30 % of the RMS error actually made (the RMS of 100 errors is itself known to
# about 7 %, and the SE varies from record to record).
#
# The route's answers on the 100 seeded records of each case (300 fits, some 30 CPU-seconds) are made
# by `make studies` and stored with a digest of the code (book/studies/unit-joint-coverage.json,
# gyrobook.stored): loading them refuses answers that other code made, and three records of every
# case are fitted again here and must agree with the stored answers (stored.TOLERANCE, 1e-4 SE). The
# claim is tested on the same records as when the fixture fitted them all, by the same code.

COVERAGE_STUDY = "unit-joint-coverage"
COVERAGE_RECORDS = 100
COVERAGE_CASES = ("white", "coloured", "all at once")
# Three departures, white, coloured and all of them at once, to keep the unit tests quick; chapter 7
# runs every departure on 200 records and asserts the same goals there (it is executed by nbval
# and by the book build). The drifting zero, where the route misses the goal, is asserted there.


@pytest.fixture(scope="module")
def coverage_rows():
    from gyrobook import stored

    spec = stored.STUDIES[COVERAGE_STUDY]
    assert (spec["records"], spec["cases"], spec["estimators"], spec["seed"]) == (COVERAGE_RECORDS, COVERAGE_CASES,
                                                                                 ("joint",), 7)
    found = stored.load(COVERAGE_STUDY)
    check = stored.check(COVERAGE_STUDY, found)
    assert check.agree, (str(check), check.largest)
    # the bounds left NaN: this test reads coverage, mean_se and rms, which they do not enter (see
    # tests/test_departures.py, rows_without_bounds)
    return {row["case"]: row for row in rows_without_bounds(found, spec)}


@pytest.mark.parametrize("case", COVERAGE_CASES)
def test_coverage_of_the_joint_fit(coverage_rows, case):
    row = coverage_rows[case]
    assert row["records"] == COVERAGE_RECORDS
    floor = 0.95 - 3 * math.sqrt(0.95 * 0.05 / COVERAGE_RECORDS)
    assert row["coverage"] >= floor, row
    assert 0.7 < row["mean_se"] / row["rms"] < 1.3, row


def test_a_record_the_model_cannot_describe_is_warned_of(sample):
    """A jump of 200'' half way (a knock, a relevelled instrument): the residual RMS is far above the
    sample-to-sample noise, and the result says so instead of passing the number on silently."""
    t, psi, period, _ = sample
    jumped = psi + np.where(t > t[-1] / 2, 200 * ARCSEC, 0.0)
    fit = fit_recording(jumped, t, period=period)
    assert any("sample-to-sample noise" in w for w in fit.warnings), fit.warnings
    clean = fit_recording(psi, t, period=period)
    assert not any("sample-to-sample noise" in w for w in clean.warnings)


def test_the_route_s_solver_tolerance_costs_nothing_in_R(sample):
    """fit_recording stops its joint fits at 1e-10 (selection.SOLVER_TOLERANCE); the tight 1e-15
    answer is within 1e-5 of a standard error of it."""
    from gyrograv import selection

    t, psi, period, _ = sample
    loose = fit_recording(psi, t, period=period)
    tight_value = selection.SOLVER_TOLERANCE
    try:
        selection.SOLVER_TOLERANCE = 1e-15
        tight = fit_recording(psi, t, period=period)
    finally:
        selection.SOLVER_TOLERANCE = tight_value
    assert abs(loose.R - tight.R) < 1e-5 * tight.standard_error
    assert loose.standard_error == pytest.approx(tight.standard_error, rel=1e-6)


@pytest.mark.parametrize("noise", ["white", "ar1", "auto"])
def test_linear_standard_error_under_each_noise_model(sample, noise):
    """The paper's LSQ at the true frequency on white noise, no damping: its standard error under any
    noise model is finite and, on white noise, sigma sqrt((H^T H)^-1)_00 as the classical formula has it."""
    t, _, _, _ = sample
    sc = NOMINAL
    rng = np.random.default_rng(9)
    psi = sc.R + sc.amplitude * np.sin(sc.omega0 * t + sc.phase) + rng.normal(0, sc.noise_sd, t.size)
    fit = fit_recording(psi, t, period=sc.precession_period, method="lsq", noise=noise)
    H = np.column_stack([np.ones(t.size), np.sin(sc.omega0 * t), np.cos(sc.omega0 * t)])
    r = psi - fit.fitted(t)
    classical = math.sqrt(float(r @ r) / (t.size - 3) * np.linalg.inv(H.T @ H)[0, 0])
    assert math.isfinite(fit.standard_error)
    assert fit.standard_error == pytest.approx(classical, rel=0.3 if noise == "ar1" else 1e-6)


@pytest.mark.parametrize("method", ["lsq", "cofactor", "kalman"])
def test_no_standard_error_is_claimed_without_residual_degrees_of_freedom(method):
    t = np.array([0.0, 100.0, 200.0])
    with pytest.raises(ValueError, match="no residual is left"):
        fit_recording(np.array([1.0, 2.0, 0.5]) * 1e-3, t, period=420, method=method)


@pytest.mark.parametrize("method", ["joint", "lsq", "kalman", "cofactor", "turning-points", "transit"])
@pytest.mark.parametrize("case, message", [
    ("constant", "psi is constant"), ("zeros", "psi is constant"), ("ramp", "straight line"),
    ("time as angle", "straight line|must be in radians"),  # 0..1300 "rad": refused as a swing over pi rad first
])
def test_a_record_with_nothing_to_fit_is_refused(method, case, message):
    """Issue 22 item 7: a constant gave 'converged yes' with an SE of 2e-14 arcsec, a ramp an R with exit 0."""
    t = np.arange(0, 1300, 1.0)
    psi = {"constant": np.full(t.size, 60 * ARCSEC), "zeros": np.zeros(t.size), "ramp": 1e-6 * t,
           "time as angle": t.copy()}[case]
    with pytest.raises(ValueError, match=message):
        fit_recording(psi, t, period=420.0, method=method)


def test_a_short_arc_is_not_taken_for_a_line():
    """The line test is to rounding: a tenth of a period of a noise-free swing still fits."""
    t = np.arange(0, 42.0, 1.0)
    psi = 60 * ARCSEC + 0.02 * np.sin(2 * np.pi * t / 420 + 0.3)
    fit = fit_recording(psi, t, period=420.0, method="lsq")
    assert abs(fit.R - 60 * ARCSEC) < 1e-9


@pytest.mark.parametrize("method", ["lsq", "kalman", "cofactor"])
def test_the_linear_standard_error_never_forms_the_dense_covariance(sample, method, monkeypatch):
    """Issue 22 item 8: 12,000 rows of coloured noise took 2.4 GB; the product is O(n) (test_noise.py)."""
    from gyrograv.recordings.noise import NoiseModel

    def dense(self, t):
        raise AssertionError("the n x n covariance was formed")
    monkeypatch.setattr(NoiseModel, "covariance", dense)
    t, psi, period, _ = sample
    fit = fit_recording(psi, t, period=period, method=method, noise="ar1")
    assert fit.noise_model.startswith("AR(1)") and math.isfinite(fit.standard_error) and fit.standard_error > 0


# --- issue 23: outside the fit's own model family ------------------------------------------------

def test_a_linear_drift_is_fitted_and_r_is_the_zero_at_the_first_sample():
    t, psi, period, R = dp.recordings("linear drift", 1, seed=8, periods=3.25)
    fit = fit_recording(psi[0], t, period=period)
    assert "r" in fit.parameters and any("zero at the first sample" in note for note in fit.notes)
    assert abs(fit.R - R) < 3 * fit.standard_error
    off = fit_recording(psi[0], t, period=period, drift=False, disturbance=False)
    assert "r" not in off.parameters
    with pytest.raises(ValueError, match="drift must be"):
        fit_recording(psi[0], t, period=period, drift="yes")


def test_a_transient_slower_than_the_record_is_not_kept():
    """tau is bounded by LONGEST_TAU record lengths: on a drifting zero the transient's fit runs to that
    bound (it would report an asymptote far outside the record) and the drift describes it instead."""
    from gyrograv.recordings.selection import LONGEST_TAU

    t, psi, period, _ = dp.recordings("linear drift", 1, seed=9, periods=3.25)
    fit = fit_recording(psi[0], t, period=period)
    assert "tau" not in fit.parameters or fit.parameters["tau"] <= LONGEST_TAU * fit.observation_time


def test_an_angle_in_other_units_is_refused_with_a_hint_naming_units():
    t, psi, period, _ = dp.recordings("white", 1, seed=1)
    with pytest.raises(ValueError, match="--units"):
        fit_recording(psi[0] / ARCSEC, t, period=period)  # arcseconds read as radians
    # (a noise above the swing is refused after the fit, but such records are refused before it by
    # the period check: their crossings contradict the told period; that refusal is tested elsewhere)


def test_the_spike_rule_keeps_its_false_alarm_rate_on_clean_coloured_records():
    """Clean records of AR(1) noise (20 s, and 30 s plus white noise) and a drift on AR(1): the stated
    false-alarm rate is 1e-5 per record, so in 8 records of each any rejection is a failure of the rule
    (before issue 23 the residual rule rejected 1-4 samples in most of them)."""
    for case in ("coloured", "drift on AR(1)"):
        t, psi, period, _ = dp.recordings(case, 8, seed=11, periods=3.25)
        assert all(fit_recording(p, t, period=period).rejected == 0 for p in psi), case


def test_a_large_swing_is_fitted_with_the_pendulums_nonlinearity():
    """A 10 degree swing: the third harmonic A^3/192 (5.7'') is far above half the SE of R, so the route
    fits the Lindstedt solution, says so, and covers; the nominal 1.5 degree swing keeps the linear model;
    a 40 degree swing, where the fifth harmonic A^5/20480 (0.9'') is above half the SE, is warned."""
    from gyrograv.model.motion import simulate

    t, psi, period, R = dp.recordings("10 deg swing", 1, seed=2, periods=3.25)
    fit = fit_recording(psi[0], t, period=period)
    assert "H3s" in fit.parameters and any("Lindstedt" in note for note in fit.notes)
    assert abs(fit.R - R) < 3 * fit.standard_error and not any("Lindstedt" in w for w in fit.warnings)
    t, psi, period, _ = dp.recordings("white", 1, seed=2, periods=3.25)
    assert "H3s" not in fit_recording(psi[0], t, period=period).parameters
    sc = NOMINAL
    big = simulate(t, R=sc.R, A=math.radians(40.0), beta=sc.phase, omega0=sc.omega0, xi=sc.damping, noise_sd=sc.noise_sd,
                   rng=np.random.default_rng(5))
    fit = fit_recording(big, t, period=period * 1.03)  # the period of a 40 degree swing is 3 % longer
    assert any("first-order Lindstedt model supports" in w for w in fit.warnings)


def test_model_average_adds_the_spread_between_models():
    from gyrograv.recordings.selection import model_average

    R, se, w = model_average([10.0, 10.0], [0.0, 10.0], [1.0, 1.0])  # equally good, 10 SE apart
    assert R == pytest.approx(5.0) and se == pytest.approx(math.sqrt(1 + 25)) and w == pytest.approx([0.5, 0.5])
    R, se, w = model_average([0.0, 20.0], [0.0, 10.0], [1.0, 2.0])  # a BIC margin of 20: weight e^-10
    assert w[1] == pytest.approx(math.exp(-10) / (1 + math.exp(-10))) and R == pytest.approx(10 * w[1])
    assert se == pytest.approx(math.sqrt(w[0] * (1 + R**2) + w[1] * (4 + (10 - R) ** 2)))
    with pytest.raises(ValueError, match="one length"):
        model_average([0.0], [1.0, 2.0], [1.0, 1.0])


def test_model_uncertainty_is_not_hidden_by_a_choice():
    """Where a rival candidate of BIC weight >= 5 % disagrees with the best on R by more than their two
    standard errors, R is the models' average and a note names the rival: seeds of the transient on
    AR(1)+white noise, where the transient and a walk or drift from its first level nearly tie (records
    2, 34 and 53 of chapter 7b's 60 are such: the disagreement is beyond twice the SEs, and warned)."""
    t, psi, period, R = dp.recordings("transient on AR(1)+white", 60, seed=2011, periods=3.25)
    for i in (2, 34, 53):
        f = fit_recording(psi[i], t, period=period)
        note = next(note for note in f.notes if "BIC-weighted average" in note)
        assert "disagrees on R by more than their standard errors" in note and math.isfinite(f.standard_error)
        assert any("disagree on R" in w and "BIC-weighted average" in w for w in f.warnings)
        assert abs(f.R - R) <= 2 * f.standard_error  # the averaged interval covers the truth


def test_a_drift_chosen_where_a_transient_on_coloured_noise_puts_R_elsewhere_is_warned():
    """Chapter 7's "all at once" (a transient on AR(1) noise, with every other departure): on records 35 and
    95 of its 200 the drift under AR(1)+white noise wins, and R, the zero at the first sample, is 7-8 SE
    from the transient's asymptote. They went unwarned before; the warning names both values."""
    t, psi, period, R = dp.recordings("all at once", 200, seed=2011, periods=3.5)
    start = fit_recording(psi.mean(axis=0), t, period=period)
    for i in (35, 95):
        f = fit_recording(psi[i], t, period=period, start=start)
        assert "r" in f.parameters and abs(f.R - R) > 5 * f.standard_error  # the case the warning is for
        assert any("a drift and a settling transient" in w and "cannot tell which R" in w for w in f.warnings)


def test_1f_noise_is_warned_of_on_most_records():
    """1/f-like noise (chapter 7b) leaves power at the record's longest scales that the four noise models do
    not take: the low-frequency test warns on about 65 % of its records (measured on 60). Tolerance: at
    least 4 of 12; at a true rate of 0.65 fewer happen with probability 0.6 %."""
    t, psi, period, _ = dp.recordings("1/f noise", 12, seed=41, periods=3.25)
    warned = [any("longest time scales" in w for w in fit_recording(r, t, period=period).warnings) for r in psi]
    assert sum(warned) >= 4


def test_the_record_is_checked_once_per_fit():
    """fit_recording checks its record once at its edge (gyrograv.record.Record) and hands it to kernels that
    trust it: on chapter 7's "all at once" (AR(1) noise, spikes, jitter, gaps), checked_record and time_grid run
    once (they ran 8 and 7 times before)."""
    import cProfile
    import pstats

    t, psi, period, _ = dp.recordings("all at once", 1, seed=4)
    fit_recording(psi[0], t, period=period)
    profile = cProfile.Profile()
    profile.enable()
    fit_recording(psi[0], t, period=period)
    profile.disable()
    calls = {fn: nc for (_, _, fn), (_, nc, *_rest) in pstats.Stats(profile).stats.items()}
    assert calls.get("time_grid", 0) == 1 and calls.get("sample_times", 0) == 0
    assert calls.get("checked_record", 0) == 1


def test_a_record_is_read_only_and_never_freezes_the_callers_array():
    from gyrograv.record import Record

    psi = np.array([0.1, 0.3, 0.2, 0.0])
    r = Record.checked(psi, dt=2.0)
    assert psi.flags.writeable and not r.samples.flags.writeable and not r.t.flags.writeable
    assert (r.epoch, r.step, r.t.tolist()) == (0.0, 2.0, [0.0, 2.0, 4.0, 6.0])
    with pytest.raises(ValueError, match="either dt"):
        Record.checked(psi)
    with pytest.raises(ValueError, match="one record"):
        Record.checked(np.zeros((2, 4)), dt=1.0)
    assert r.kept(np.ones(4, bool)) is r


@pytest.mark.parametrize("noise_over_swing", [1.2, 5.0])
def test_a_record_whose_noise_is_above_its_swing_is_refused(noise_over_swing):
    """Issue 23, item 5: a fitted noise above the swing is no record of a swinging pendulum. Such a record
    crosses zero far more often than the told period implies, and the period check refuses it before any fit
    (the refusal on the fitted noise, with its hint naming --units, stands behind it)."""
    t = np.arange(0.0, 1470.0, 1.0)
    A = 10 * ARCSEC
    psi = _swing_with_noise(t, A, noise_over_swing * A)
    with pytest.raises(ValueError, match="disagrees with the record|exceeds the swing"):
        fit_recording(psi, t, period=424.0)


def _swing_with_noise(t, A, noise_sd):
    from gyrograv import simulate

    return simulate(t, R=60 * ARCSEC, A=A, beta=0.6, omega0=2 * math.pi / 420, xi=2.5e-5, noise_sd=noise_sd,
                    rng=np.random.default_rng(3))
