"""Tests for gyrograv.result: every result type answers R, standard_error, fitted(t) and summary() alike."""

import math

import numpy as np
import pytest

import gyrograv as gg
from gyrograv.estimators.joint import fit_joint_linearised
from gyrograv.model.motion import signal
from gyrograv.result import Result, is_result
from gyrograv.model.scenario import NOMINAL as S
from gyrograv.units import ARCSEC


@pytest.fixture(scope="module")
def records():
    t, clean, omega = S.simulate_record(3.0, sources=("damping",))
    return t, clean, clean + np.random.default_rng(7).normal(0.0, S.noise_sd, size=(4, t.size)), omega


def every_result(t, psi, omega):
    """One result of every estimator on the record psi (and a batch result of the batched ones)."""
    batch = np.stack([psi, psi[::-1].copy()])
    return {
        "lsq": gg.fit_lsq(psi, 1.0, omega),
        "lsq batch": gg.fit_lsq(batch, 1.0, omega),
        "cofactor": gg.fit_lsq_cofactor(psi, 1.0, omega),
        "joint": gg.fit_joint(psi, 1.0, omega),
        "kalman static": gg.fit_kalman(psi, 1.0, omega, noise_sd=S.noise_sd),
        "kalman oscillator": gg.fit_kalman(psi, 1.0, omega, noise_sd=S.noise_sd, variant="oscillator", xi=S.damping),
        "kalman batch": gg.fit_kalman(batch, 1.0, omega, noise_sd=S.noise_sd),
        "turning points": gg.fit_turning_points(psi, 1.0),
        "recording": gg.fit_recording(psi, t, period=420.0, disturbance=False),
    }


def test_every_result_has_the_shared_interface(records):
    t, _, psi, omega = records
    for name, result in every_result(t, psi[0], omega).items():
        assert isinstance(result, Result) and is_result(result), name
        shape = np.shape(result.R)
        assert np.shape(result.standard_error) == shape, name
        assert np.all(np.isfinite(result.standard_error)) and np.all(np.asarray(result.standard_error) > 0), name
        assert "''" in result.summary(), name
        if name == "turning points":
            with pytest.raises(ValueError, match="fits no curve"):
                result.fitted(t)
            continue
        curve = result.fitted(t)
        assert curve.shape == shape + t.shape and np.all(np.isfinite(curve)), name


def test_the_fitted_curves_are_the_models(records):
    t, _, psi, omega = records
    r = every_result(t, psi[0], omega)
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
    # a recording's Fit takes times on the input's clock, the estimators from the first sample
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


from hypothesis import given, strategies as st  # noqa: E402
from support import examples  # noqa: E402


@examples(300)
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


def test_every_summary_prints_R_and_the_parameters_to_their_precision(records):
    """The issue's case: R = 1923.48'' +/- 0.091'' printed as 1923''. Every 'x +/- se' in every summary,
    on records scaled over 8 orders of magnitude, is within a tenth of its se of the value it shows."""
    import re

    t, _, psi, omega = records
    pair = re.compile(r"(-?[\d.]+(?:e[-+]?\d+)?)(?:'')? \+/- ([\d.]+(?:e[-+]?\d+)?)")
    fit = gg.fit_recording(psi[0] + 1923.48 * ARCSEC, t, period=420.0, disturbance=False)
    assert re.search(r"^R\s+19\d\d\.\d\d'' \+/- 0\.0\d+''$", fit.summary(), re.M), fit.summary()  # not 1983''
    # up to 1e2: fit_recording refuses a swing over pi rad as an angle in other units (1.5 deg * 1e6 is one)
    for scale in (1e-6, 1.0, 1e2):
        results = every_result(t, psi[0] * scale, omega)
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
