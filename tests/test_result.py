"""Tests for gyrograv.result: every result type answers R, standard_error, parameters, standard_errors,
converged, fitted(t) (on the input's clock) and summary() alike."""

import math

import numpy as np
import pytest

import gyrograv as gg
from gyrograv.estimators.joint import fit_joint_batch, fit_joint_linearised, ml_estimate
from gyrograv.model.motion import signal
from gyrograv.result import INTERFACE, Result, is_result
from gyrograv.model.scenario import NOMINAL as S
from gyrograv.units import ARCSEC


@pytest.fixture(scope="module")
def records():
    t, clean, omega = S.simulate_record(3.0, sources=("damping",))
    return t, clean, clean + np.random.default_rng(7).normal(0.0, S.noise_sd, size=(4, t.size)), omega


@pytest.fixture(scope="module")
def first_record_results(records):
    """every_result on the first record, made once for the tests that read the same results (fitted(t),
    summary() and the properties compute nothing that a later reader would see differently)."""
    t, _, psi, omega = records
    return every_result(t, psi[0], omega)


def every_result(t, psi, omega, more=True):
    """One result of every estimator on the record psi (and a batch result of the batched ones); with
    ``more`` False, without those whose result types the others already give (a second JointEstimate, a
    third KalmanResult, a second ClassicalEstimate, a second Fit), which cost most of the time."""
    batch = np.stack([psi, psi[::-1].copy()])
    if not more:
        return {name: fit() for name, fit in _results(t, psi, omega, batch).items() if name not in MORE}
    return {name: fit() for name, fit in _results(t, psi, omega, batch).items()}


MORE = ("kalman ukf", "joint batch", "ml", "transit", "recording lsq")


def _results(t, psi, omega, batch):
    return {
        "lsq": lambda: gg.fit_lsq(psi, 1.0, omega),
        "lsq batch": lambda: gg.fit_lsq(batch, 1.0, omega),
        "cofactor": lambda: gg.fit_lsq_cofactor(psi, 1.0, omega),
        "joint": lambda: gg.fit_joint(psi, 1.0, omega),
        "kalman static": lambda: gg.fit_kalman(psi, 1.0, omega, noise_sd=S.noise_sd),
        "kalman oscillator": lambda: gg.fit_kalman(psi, 1.0, omega, noise_sd=S.noise_sd, variant="oscillator", xi=S.damping),
        "kalman batch": lambda: gg.fit_kalman(batch, 1.0, omega, noise_sd=S.noise_sd),
        "kalman ukf": lambda: gg.fit_kalman(psi, 1.0, omega, noise_sd=S.noise_sd, variant="ukf", xi=S.damping),
        "joint batch": lambda: fit_joint_batch(batch, 1.0, omega)[0],
        "joint linearised": lambda: fit_joint_linearised(batch, 1.0, omega),
        "ml": lambda: ml_estimate(psi, 1.0, omega, xi_guess=0.0),
        "turning points": lambda: gg.fit_turning_points(psi, 1.0),
        "transit": lambda: gg.fit_transit(psi, 1.0),
        "recording": lambda: gg.fit_recording(psi, t, period=420.0, disturbance=False),
        "recording lsq": lambda: gg.fit_recording(psi, t, period=420.0, method="lsq"),
    }


def reading_results():
    """The results of the reversal-point reductions (turning-point readings, no record)."""
    from gyrograv import reversal as rv

    readings = rv.simulate_readings(21, rng=np.random.default_rng(3))
    return {"schuler": rv.fit_schuler(readings), "damped": rv.fit_damped(readings)}


NO_STANDARD_ERROR = {("schuler", "A"), ("schuler", "q")}
"""The (result, parameter) pairs whose standard error is NaN by design, each said in its class docstring:
the Schuler route fits the damped model's A and q only to shape the alternation of its means."""
NO_CURVE = {"turning points", "transit", "schuler", "damped"}


def test_every_result_has_the_shared_interface(records, first_record_results):
    t, _, psi, omega = records
    results = first_record_results | reading_results()
    for name, result in results.items():
        assert isinstance(result, Result) and is_result(result), name
        shape = np.shape(result.R)
        assert np.shape(result.standard_error) == shape, name
        assert np.all(np.isfinite(result.standard_error)) and np.all(np.asarray(result.standard_error) > 0), name
        assert "''" in result.summary(), name
        # parameters: R first and equal to R; a standard error for each, R's the result's own
        params, ses = result.parameters, result.standard_errors
        assert list(params)[0] == "R" and list(ses) == list(params), (name, list(params), list(ses))
        np.testing.assert_array_equal(params["R"], result.R)
        np.testing.assert_array_equal(ses["R"], result.standard_error)
        for key in params:
            assert np.shape(params[key]) == shape and np.shape(ses[key]) == shape, (name, key)
            if (name, key) in NO_STANDARD_ERROR:
                assert np.all(np.isnan(ses[key])), (name, key)
            else:
                assert np.all(np.isfinite(ses[key])) and np.all(np.asarray(ses[key]) > 0), (name, key, ses[key])
        assert np.all(result.converged) and np.shape(result.converged) in ((), shape), name
        # the report names every parameter
        labels = [line.split("  ")[0] for line in result.summary().splitlines()]
        assert all(("r (drift)" if k == "r" else k) in labels for k in params), (name, labels)
        if name in NO_CURVE:
            with pytest.raises(ValueError, match="fit no curve|fits no curve"):
                result.fitted(t)
            continue
        curve = result.fitted(t)
        assert curve.shape == shape + t.shape and np.all(np.isfinite(curve)), name


def _duck(names: dict, as_fields: bool):
    """An object with ``names``: all on its class, or the data ones as fields of the instance (as a dataclass
    field without a default is)."""
    methods = {k: x for k, x in names.items() if k in ("fitted", "summary")}
    data = {k: x for k, x in names.items() if k not in methods}
    obj = type("Duck", (), methods if as_fields else names)()
    if as_fields:
        obj.__dict__.update(data)
    return obj


@pytest.mark.parametrize("missing", INTERFACE)
def test_a_result_without_one_of_the_names_is_not_a_result(missing):
    names = {"R": 0.0, "standard_error": 1.0, "parameters": {}, "standard_errors": {}, "converged": True,
             "fitted": lambda self, t: t, "summary": lambda self: ""}
    for as_fields in (False, True):
        assert is_result(_duck(names, as_fields))
        partial = {k: x for k, x in names.items() if k != missing}
        assert not is_result(_duck(partial, as_fields)), (missing, as_fields)


def test_the_fitted_curves_are_the_models(records, first_record_results):
    t, _, psi, omega = records
    r = first_record_results
    lsq, joint = r["lsq"], r["joint"]
    np.testing.assert_array_equal(lsq.fitted(t), signal(t, lsq.R, lsq.Ac, lsq.As, omega))
    np.testing.assert_array_equal(joint.fitted(t), signal(t, joint.R, joint.Ac, joint.As, joint.omega, joint.xi))
    np.testing.assert_allclose(r["cofactor"].fitted(t), lsq.fitted(t), rtol=0, atol=1e-9 * ARCSEC)
    # the static filter is least squares computed recursively: its curve is LSQ's
    np.testing.assert_allclose(r["kalman static"].fitted(t), lsq.fitted(t), rtol=0, atol=1e-6 * ARCSEC)
    # the oscillator filter's curve passes through its final state, and is the damped oscillation
    osc = r["kalman oscillator"]
    assert osc.fitted(t)[-1] == pytest.approx(osc.state[0] + osc.state[1], abs=1e-9 * ARCSEC)
    assert np.sqrt(np.mean((osc.fitted(t) - joint.fitted(t)) ** 2)) < 0.5 * S.noise_sd
    # a recording's Fit takes times on the input's clock, as every estimator does
    fit = gg.fit_recording(psi[0], t + 1e9, period=420.0, disturbance=False)
    np.testing.assert_allclose(fit.fitted(t + 1e9), r["recording"].fitted(t), rtol=0, atol=1e-6 * ARCSEC)


def test_batch_results_have_one_row_per_record(records):
    t, _, psi, omega = records
    lsq = gg.fit_lsq(psi, 1.0, omega)
    assert lsq.fitted(t).shape == (4, t.size) and lsq.standard_error.shape == (4,)
    for i in range(4):
        one = gg.fit_lsq(psi[i], 1.0, omega)
        assert lsq.standard_error[i] == pytest.approx(one.standard_error, rel=1e-12)
        np.testing.assert_allclose(lsq.fitted(t)[i], one.fitted(t), rtol=0, atol=1e-9 * ARCSEC)
    batch = fit_joint_linearised(psi, 1.0, omega)
    assert batch.R.shape == batch.standard_error.shape == (4,) and batch.fitted(t).shape == (4, t.size)
    for i in range(4):
        one = batch.estimate(i)
        assert batch.standard_error[i] == one.standard_error
        np.testing.assert_allclose(batch.fitted(t)[i], one.fitted(t), rtol=0, atol=1e-9 * ARCSEC)
    kalman = gg.fit_kalman(psi, 1.0, omega, noise_sd=S.noise_sd, variant="oscillator", xi=S.damping)
    assert kalman.fitted(t).shape == (4, t.size) and kalman.standard_error.shape == (4,)


def test_the_standard_errors_are_the_estimators_own(records):
    t, clean, psi, omega = records
    lsq = gg.fit_lsq(psi[0], 1.0, omega)
    residual = psi[0] - lsq.fitted(t)
    op = gg.lsq.lsq_operator(t.size, 1.0, omega)
    sigma = math.sqrt(residual @ residual / (t.size - 3))
    assert lsq.standard_error == pytest.approx(op.standard_error(noise_sd=sigma), rel=1e-9)
    assert gg.fit_lsq_cofactor(psi[0], 1.0, omega).standard_error == pytest.approx(lsq.standard_error, rel=1e-9)
    assert op.standard_error(covariance=np.eye(t.size) * sigma**2) == pytest.approx(op.standard_error(noise_sd=sigma))
    # with the true noise, least squares' standard error is the bound with the frequency known
    bound = gg.cramer_rao_bound(t.size, 1.0, omega, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd)
    assert op.standard_error(noise_sd=S.noise_sd) == pytest.approx(math.sqrt(bound), rel=1e-9)
    kalman = gg.fit_kalman(psi[0], 1.0, omega, noise_sd=S.noise_sd)
    assert kalman.standard_error == math.sqrt(kalman.covariance[0, 0])
    assert kalman.standard_error == pytest.approx(op.standard_error(noise_sd=S.noise_sd), rel=1e-6)
    joint = gg.fit_joint(psi[0], 1.0, omega)
    assert joint.standard_error == joint.standard_errors["R"]
    with pytest.raises(ValueError, match="give either noise_sd"):
        op.standard_error()


def test_no_residual_no_standard_error():
    est = gg.fit_lsq(np.array([0.1, 0.2, 0.15]), 1.0, 1.0)
    assert math.isnan(est.standard_error)
    assert np.isnan(gg.fit_lsq(np.array([[0.1, 0.2, 0.15]] * 2), 1.0, 1.0).standard_error).all()


def test_the_joint_fits_physical_parameters_are_what_a_recording_reports(records):
    t, _, psi, omega = records
    j = gg.fit_joint(psi[0], 1.0, omega)
    params, ses = j.physical_parameters()
    assert list(params) == ["R", "A", "beta", "omega", "xi", "period"] and list(ses) == list(params)
    assert params["period"] == 2 * math.pi / j.omega and ses["R"] == j.standard_error
    assert 0 < ses["A"] < 10 * S.noise_sd and 0 < ses["beta"] < 1e-2


def test_is_result_does_not_compute_a_lazy_standard_error():
    import gyrograv as gg
    from gyrograv.result import is_result

    batch = 0.01 + 1e-4 * np.random.default_rng(1).standard_normal((4, 300))
    est = gg.fit_lsq(batch, 1.0, 2 * np.pi / 100)
    assert is_result(est) and callable(est._standard_error)   # still to be computed


# --- numbers printed to their precision (issue 26) -------------------------------------------------

def _printed_step(text):
    """The power of ten of the last digit printed in ``text`` (None for an integer without a point)."""
    mantissa, _, exponent = text.lower().partition("e")
    if "." not in mantissa:
        return None
    return 10.0 ** ((int(exponent) if exponent else 0) - len(mantissa.split(".")[1]))


from hypothesis import example, given, strategies as st  # noqa: E402
from support import examples  # noqa: E402


@examples(300)
# value = se = 9.68e-05 printed "0.0001": the rounding carried into a new leading digit, and the last digit
# printed was ten times coarser than a fifth of the SE (found when this test ran after others)
@example(log_value=-4.859375, log_ratio=0.0, mantissa=7.0, negative=False)
@given(st.floats(-15, 15), st.floats(-9, 3), st.floats(1.0, 9.99), st.booleans())
def test_a_value_is_printed_to_a_tenth_of_its_standard_error_at_every_magnitude(log_value, log_ratio, mantissa, negative):
    from gyrograv._display import to_precision

    value = (-1 if negative else 1) * mantissa * 10.0 ** log_value
    se = abs(value) * 10.0 ** log_ratio
    text = to_precision(value, se)
    assert abs(float(text) - value) <= se / 10 * (1 + 1e-9), (value, se, text)
    step = _printed_step(text)
    if step is not None:  # no more digits than the bound needs: the last one is within a factor 10 of se/5
        assert se / 50 < step * (1 + 1e-9) and step <= se / 5 * (1 + 1e-9), (value, se, text)


def test_every_summary_prints_R_and_the_parameters_to_their_precision(records, first_record_results):
    """The issue's case: R = 1923.48'' +/- 0.091'' printed as 1923''. Every 'x +/- se' in every summary,
    on records scaled over 8 orders of magnitude, is within a tenth of its se of the value it shows."""
    import re

    t, _, psi, omega = records
    pair = re.compile(r"(-?[\d.]+(?:e[-+]?\d+)?)(?:'')? \+/- ([\d.]+(?:e[-+]?\d+)?)")
    fit = gg.fit_recording(psi[0] + 1923.48 * ARCSEC, t, period=420.0, disturbance=False)
    assert re.search(r"^R\s+19\d\d\.\d\d'' \+/- 0\.0\d+''$", fit.summary(), re.M), fit.summary()  # not 1983''
    # up to 1e2: fit_recording refuses a swing over pi rad as an angle in other units (1.5 deg * 1e6 is one)
    for scale in (1e-6, 1.0, 1e2):
        if scale == 1.0:  # psi[0] * 1.0 is psi[0] to the bit: the same fits as the shared ones
            results = {k: r for k, r in first_record_results.items() if k not in MORE}
        else:
            results = every_result(t, psi[0] * scale, omega, more=False)
            results["recording"] = gg.fit_recording(psi[0] * scale, t, period=420.0, disturbance=False)
        for name, result in results.items():
            R_text = result.summary().split("\nR ", 1)[1].split("\n")[0]
            if np.ndim(result.R):  # a batch: its mean to a tenth of the median standard error
                mean, se = (float(x) for x in re.search(r"mean (\S+)'', .* median standard error (\S+)''", R_text).groups())
                assert abs(mean * ARCSEC - np.mean(result.R)) <= se * ARCSEC / 10 * (1 + 1e-6), (name, scale, R_text)
                continue
            found = pair.findall(result.summary())
            shown, se = (float(x) for x in pair.search(R_text).groups())
            assert abs(shown * ARCSEC - result.R) <= se * ARCSEC / 10 * (1 + 1e-6), (name, scale, shown)
            for value, err in found:  # each printed value's last digit is at most a fifth of its se
                step = _printed_step(value)
                assert step is None or step <= float(err) / 5 * (1 + 1e-6), (name, value, err)


# --- one clock (issue 27): fitted(t) takes the input's times ---------------------------------------

@pytest.mark.parametrize("jitter", [False, True])
def test_fitted_takes_the_inputs_clock_for_every_estimator(jitter):
    """Stamps at an epoch of 1.7e9 s (a Unix time): every estimator given them returns a curve on that
    clock, so psi - fitted(stamps) are its residuals (noise, 1''), and each is the same curve as the
    estimator's own given times from the first sample (a wrong clock would leave residuals of the
    swing's size, 1.5 degrees). Estimators of one model agree with each other."""
    t = S.times(3.0)
    omega = S.omega0
    grid = t + (np.random.default_rng(4).uniform(-0.05, 0.05, t.size) if jitter else 0.0)
    stamps = 1.7e9 + (grid - grid[0])
    grid = stamps - stamps[0]   # exactly (Sterbenz): the times from the first sample the estimators see
    # model (4) exactly, at the stamps: every estimator's model holds
    clean = signal(grid, S.R, S.amplitude * math.cos(S.phase), S.amplitude * math.sin(S.phase), omega)
    psi = clean + np.random.default_rng(8).normal(0.0, S.noise_sd, size=(3, t.size))
    one, batch = psi[0], psi[:3]
    on_stamps = {
        "lsq": (gg.fit_lsq(one, omega=omega, t=stamps), gg.fit_lsq(one, omega=omega, t=grid)),
        "lsq batch": (gg.fit_lsq(batch, omega=omega, t=stamps), gg.fit_lsq(batch, omega=omega, t=grid)),
        "joint": (gg.fit_joint(one, omega_guess=omega, t=stamps), gg.fit_joint(one, omega_guess=omega, t=grid)),
        "joint batch": (fit_joint_batch(batch, omega_guess=omega, t=stamps)[1],
                        fit_joint_batch(batch, omega_guess=omega, t=grid)[1]),
        "joint linearised": (fit_joint_linearised(batch, omega_guess=omega, t=stamps),
                             fit_joint_linearised(batch, omega_guess=omega, t=grid)),
        "kalman static": (gg.fit_kalman(one, omega=omega, t=stamps, noise_sd=S.noise_sd),
                          gg.fit_kalman(one, omega=omega, t=grid, noise_sd=S.noise_sd)),
        "kalman oscillator": (gg.fit_kalman(one, omega=omega, t=stamps, noise_sd=S.noise_sd, variant="oscillator"),
                              gg.fit_kalman(one, omega=omega, t=grid, noise_sd=S.noise_sd, variant="oscillator")),
        "recording": (gg.fit_recording(one, stamps, period=420.0, disturbance=False),
                      gg.fit_recording(one, grid, period=420.0, disturbance=False)),
    }
    curves = {}
    for name, (stamped, relative) in on_stamps.items():
        assert stamped.epoch == 1.7e9 and relative.epoch == 0.0, name
        curve = stamped.fitted(stamps)
        # the same curve as on times from the first sample (to rounding: the two fits see the same times)
        np.testing.assert_allclose(curve, relative.fitted(grid), rtol=0, atol=1e-6 * ARCSEC, err_msg=name)
        rms = np.sqrt(np.mean((np.atleast_2d(psi[:np.atleast_2d(curve).shape[0]]) - np.atleast_2d(curve)) ** 2, axis=-1))
        assert np.all(rms < 1.2 * S.noise_sd), (name, rms / ARCSEC)
        curves[name] = np.atleast_2d(curve)[0]
    # least squares three ways (QR, batch, the static filter) is one curve; the joint fits are one curve
    for name in ("lsq batch", "kalman static"):
        np.testing.assert_allclose(curves[name], curves["lsq"], rtol=0, atol=1e-6 * ARCSEC, err_msg=name)
    for name in ("joint batch", "joint linearised", "recording"):
        if name == "joint batch":
            continue  # its record 1 is another record than the single fits' record 0
        assert np.max(np.abs(curves[name] - curves["joint"])) < 0.05 * S.noise_sd, name


# --- the standard errors of A and beta mean what they say (issue 27) ---------------------------------

def test_the_lsq_standard_errors_of_every_parameter_cover_as_they_say():
    """4000 seeded records of model (4) with white noise, fitted as one (m, n) batch: the share of records
    whose R, Ac, As, A and beta lie within +/-2 of their own standard errors of the truth is the share the
    t distribution with n - 3 degrees of freedom gives (0.954 at n = 300). Tolerance: the Wilson interval
    at z = 3.29 (99.9 %) of the observed share must contain it, about +/-0.011 at m = 4000: a standard
    error off by 5 % moves the share by about 0.011 (measured on these records: 0.942 and 0.963), so
    one off by more fails. A's and beta's standard errors are the delta
    method's, which is exact to first order in noise / A (here 1e-3)."""
    from scipy.special import stdtr

    n, m, dt = 300, 4000, 1.0
    omega = 2 * np.pi / 120.0
    R, A, beta = 20 * ARCSEC, 0.02, 0.7
    truth = {"R": R, "Ac": A * math.cos(beta), "As": A * math.sin(beta), "A": A, "beta": beta}
    clean = signal(np.arange(n) * dt, R, truth["Ac"], truth["As"], omega)
    psi = clean + 2 * ARCSEC * np.random.default_rng(2027).standard_normal((m, n))
    est = gg.fit_lsq(psi, dt, omega)
    expected = 2 * stdtr(n - 3, 2.0) - 1
    z = 3.29
    for name, se in est.standard_errors.items():
        inside = np.abs(est.parameters[name] - truth[name]) <= 2 * se
        k = int(inside.sum())
        p = k / m
        centre = (p + z * z / (2 * m)) / (1 + z * z / m)
        half = z * math.sqrt(p * (1 - p) / m + z * z / (4 * m * m)) / (1 + z * z / m)
        assert centre - half <= expected <= centre + half, (name, p, expected)
    # and the batch's standard errors are each record's own
    first = gg.fit_lsq(psi[0], dt, omega)
    for name, se in first.standard_errors.items():
        assert est.standard_errors[name][0] == pytest.approx(se, rel=1e-9), name


def test_a_recordings_lsq_fit_gives_the_standard_errors_of_A_and_beta(records):
    """fit_recording(method="lsq") reported NaN for A and beta; now their standard errors under the noise
    model it chose: under white noise exactly the LSQ estimate's (the same sigma-hat), and finite under a
    coloured one."""
    t, _, psi, omega = records
    white = gg.fit_recording(psi[0], t, period=420.0, method="lsq", noise="white")
    est = gg.fit_lsq(psi[0], omega=2 * np.pi / 420.0, t=t)
    for name in ("R", "A", "beta"):
        assert white.standard_errors[name] == pytest.approx(est.standard_errors[name], rel=1e-9), name
    ar1 = gg.fit_recording(psi[0], t, period=420.0, method="lsq", noise="ar1")
    assert all(math.isfinite(ar1.standard_errors[k]) and ar1.standard_errors[k] > 0 for k in ("R", "A", "beta"))


def test_no_amplitude_no_phase_standard_error():
    """At A = 0 exactly the phase is undefined: the delta method has no gradient there, and says NaN."""
    from gyrograv.estimators.lsq import amplitude_phase_standard_errors

    se_A, se_beta = amplitude_phase_standard_errors(0.0, 0.0, np.eye(2))
    assert math.isnan(se_A) and math.isnan(se_beta)
    se_A, se_beta = amplitude_phase_standard_errors(3.0, 4.0, np.eye(2) * 0.01)
    assert se_A == pytest.approx(0.1) and se_beta == pytest.approx(0.1 / 5)


def test_a_fit_that_did_not_converge_says_so_in_standard_errors_too():
    """A noisy ramp, no swing: the recording's joint fit does not converge and gives R no standard error
    (NaN); standard_errors["R"] says the same, as the interface promises."""
    from gyrograv.units import ARCSEC as arcsec

    t = np.arange(0, 1300, 4.0)
    ramp = (0.2 * t + np.random.default_rng(0).normal(0, 0.2, t.size)) * arcsec
    fit = gg.fit_recording(ramp, t, period=420.0)
    assert not fit.converged and math.isnan(fit.standard_error)
    assert list(fit.standard_errors) == list(fit.parameters) and math.isnan(fit.standard_errors["R"])
