"""Tests for gyrograv.sample: the shipped sample recording is what the code generates."""

import json

import numpy as np

from gyrobook import sample as generator
from gyrograv import sample
from gyrograv.model.scenario import NOMINAL, RECORD_SOURCES
from gyrograv.units import ARCSEC


def test_sample_files_are_what_the_code_generates():
    csv_text, json_text = generator.make_sample()
    assert sample.sample_path().read_text() == csv_text
    assert sample.sample_parameters() == json.loads(json_text)


def test_sample_parameters_say_what_the_record_is():
    p = sample.sample_parameters()
    assert p["seed"] == generator.SEED and p["observation_periods"] == generator.OBSERVATION_PERIODS
    assert p["true_R_arcsec"] == NOMINAL.R / ARCSEC and p["sources"] == list(RECORD_SOURCES)
    rows = np.loadtxt(sample.sample_path(), delimiter=",", skiprows=1)
    assert rows.shape == (NOMINAL.n_samples(generator.OBSERVATION_PERIODS), 2)
