"""Tests for gyrograv.scenario: the nominal scenario, its validation and the records it simulates."""

import dataclasses

import numpy as np
import pytest

from gyrograv.estimators import errors
from gyrograv.model.motion import simulate
from gyrograv.model.scenario import NOMINAL, RECORD_SOURCES
from gyrograv.units import ARCSEC


def test_scenario_is_validated_and_describes_itself():
    from dataclasses import replace

    assert NOMINAL.n_samples() == 1261
    assert "T0 = 7 min" in NOMINAL.describe()
    with pytest.raises(ValueError):
        replace(NOMINAL, precession_period=-1.0)
    assert NOMINAL.noise_sd == pytest.approx(2 * ARCSEC)


def test_times_and_frequencies():
    assert NOMINAL.omega0 == pytest.approx(2 * np.pi / 420.0)
    assert NOMINAL.omega_used == NOMINAL.omega0 - NOMINAL.frequency_mismatch
    t = NOMINAL.times(2.0)
    assert t.size == NOMINAL.n_samples(2.0) == 841 and t[0] == 0.0 and t[1] == NOMINAL.sampling_step


def test_simulated_record_switches_on_exactly_the_sources_asked_for():
    t, psi, omega = NOMINAL.simulate_record(1.5, sources=("damping",))
    assert omega == NOMINAL.omega0  # no frequency mismatch: the estimator is told omega0
    expected = simulate(t, R=NOMINAL.R, A=NOMINAL.amplitude, beta=NOMINAL.phase, omega0=NOMINAL.omega0,
                        xi=NOMINAL.damping, nonlinear=False)
    assert np.array_equal(psi, expected)
    _, _, told = NOMINAL.simulate_record(1.5, sources=("frequency_mismatch",))
    assert told == NOMINAL.omega_used
    _, noisy, _ = NOMINAL.simulate_record(1.5, sources=(), noise=True, rng=np.random.default_rng(1))
    _, clean, _ = NOMINAL.simulate_record(1.5, sources=())
    assert np.std(noisy - clean) == pytest.approx(NOMINAL.noise_sd, rel=0.1)
    with pytest.raises(ValueError, match="unknown sources \\['wind'\\]"):
        NOMINAL.simulate_record(1.5, sources=("wind",))


def test_the_source_vocabulary_is_the_error_analysis_one():
    assert set(RECORD_SOURCES) <= set(errors.SOURCES)
    assert RECORD_SOURCES[0] == "nonlinearity"
    new = NOMINAL.simulate_record(1.5, sources=("nonlinearity", "damping"))
    with pytest.raises(ValueError, match="unknown sources \\['nonlinear'\\]"):   # one name for each source
        NOMINAL.simulate_record(1.5, sources=("nonlinear", "damping"))
    assert not hasattr(NOMINAL, "record")   # a "record" is the data; simulating one is simulate_record
    linear = NOMINAL.simulate_record(1.5, sources=("damping",))[1]
    assert not np.array_equal(new[1], linear)


def test_replace_keeps_the_validation():
    with pytest.raises(ValueError, match="noise_sd must be >= 0"):
        dataclasses.replace(NOMINAL, noise_sd=-ARCSEC)
