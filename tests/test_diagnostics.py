"""Tests for gyrograv.recordings.diagnostics: the public residual diagnostics, against the route's own.

The plausibility checks and the joint fit's checks are the route's, private, and tested through
fit_recording (tests/test_recording.py: the refusals, the warnings); here the public face, which
must give what the route reports, refuse what it cannot read, and warn only where it should.
"""

import math

import numpy as np
import pytest

import gyrograv as gg
from gyrograv.recordings import noise
from gyrograv.recordings.diagnostics import Diagnostics, residual_diagnostics


def _record(n=1260, period=420.0, sd=1e-5, seed=0):
    t = 1.7e9 + np.arange(float(n))
    rng = np.random.default_rng(seed)
    psi = 3e-4 + 2.6e-2 * np.sin(2 * np.pi * (t - t[0]) / period + 0.6) + sd * rng.standard_normal(n)
    return t, psi


def test_white_residuals_give_the_noise_module_s_figures_and_no_warning():
    e = np.random.default_rng(3).normal(scale=2e-5, size=2000)
    d = residual_diagnostics(e, e)
    w = noise.whiteness(e)
    assert isinstance(d, Diagnostics)
    assert (d.rms, d.lag1_autocorrelation, d.whiteness_p_value) == (w["rms"], w["lag1_autocorrelation"],
                                                                    w["whiteness_p_value"])
    assert d.low_frequency_p_value == noise.low_frequency_p(e)
    assert d.warnings == ()


def test_a_linear_fit_s_diagnostics_are_the_route_s():
    """method='lsq' under white noise reports the diagnostics of its residuals: the public function gives the
    same numbers, to the bit, and the same warnings (here a period 5 % off, which all three tests see)."""
    t, psi = _record()
    for period in (420.0, 441.0):
        fit = gg.fit_recording(psi, t, period=period, method="lsq", noise="white")
        d = residual_diagnostics(psi - fit.fitted(t))
        assert (d.rms, d.lag1_autocorrelation, d.whiteness_p_value) == \
            (fit.residual_rms, fit.lag1_autocorrelation, fit.whiteness_p_value)
        assert set(d.warnings) <= set(fit.warnings)
    assert len(d.warnings) == 2 and any("still correlated" in w for w in d.warnings)
    # with the raw residuals the misfit test runs too: the RMS is far above the sample-to-sample noise
    misfit = residual_diagnostics(psi - fit.fitted(t), psi - fit.fitted(t)).warnings
    assert misfit[:2] == d.warnings and "sample-to-sample noise" in misfit[2]


def test_a_joint_fit_s_residual_warnings_are_among_the_route_s():
    t, psi = _record(n=1300, period=420.0, sd=2e-5, seed=4)
    fit = gg.fit_recording(psi, t, period=425.0)
    d = residual_diagnostics(fit._whitened, fit._residuals, residual_rms=fit.residual_rms)
    assert fit.converged
    assert (d.lag1_autocorrelation, d.whiteness_p_value) == (fit.lag1_autocorrelation, fit.whiteness_p_value)
    assert set(d.warnings) <= set(fit.warnings)


def test_the_misfit_test_compares_the_rms_given():
    e = np.random.default_rng(5).normal(scale=1e-5, size=500)
    assert residual_diagnostics(e, e).warnings == ()
    # the same residuals said to have an RMS 12 times their sample-to-sample noise: a misfit (over 10); 9 times: none
    floor = 1.4826 * float(np.median(np.abs(np.diff(e) - np.median(np.diff(e))))) / math.sqrt(2.0)
    (warning,) = residual_diagnostics(e, e, residual_rms=12 * floor).warnings
    assert "is 12 times the sample-to-sample noise" in warning
    assert residual_diagnostics(e, e, residual_rms=9 * floor).warnings == ()


@pytest.mark.parametrize("args, kwargs, match", [
    (([0.0, math.nan, 1.0, 2.0],), {}, "whitened contains 1 NaN"),
    ((np.zeros((2, 5)),), {}, r"whitened must be one record of shape \(n,\)"),
    (([1.0, 2.0],), {}, "whitened has 2 samples"),
    ((np.ones(10), [1.0, math.inf, 0.0]), {}, "residuals contains 1 NaN or infinite"),
    ((np.ones(10),), {"residual_rms": 1.0}, "give residuals with it"),
    ((np.ones(10), np.ones(10)), {"residual_rms": -1.0}, "residual_rms must be >= 0"),
])
def test_refusals_name_the_argument(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        residual_diagnostics(*args, **kwargs)
