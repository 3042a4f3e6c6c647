"""Tests for gyrograv.day: the files of a day combined, and the damping per period."""

import math

import numpy as np
import pytest
from scipy import stats

from gyrograv.recordings.day import AGREEMENT_LEVEL, combine, damping_per_period


def test_combine_is_the_inverse_variance_weighted_mean():
    c = combine([1.0, 2.0, 4.0], [1.0, 2.0, 2.0])
    w = np.array([1.0, 0.25, 0.25])
    mean = (1.0 + 0.5 + 1.0) / w.sum()
    assert c.mean == pytest.approx(mean, rel=1e-15) and c.standard_error == pytest.approx(1 / math.sqrt(1.5), rel=1e-15)
    chi2 = float(np.sum(w * (np.array([1.0, 2.0, 4.0]) - mean) ** 2))
    assert c.chi2 == pytest.approx(chi2, rel=1e-14) and c.dof == 2 and c.reduced_chi2 == pytest.approx(chi2 / 2)
    assert c.birge_ratio == pytest.approx(math.sqrt(chi2 / 2)) and c.p_value == pytest.approx(stats.chi2.sf(chi2, 2))
    assert c.scatter == pytest.approx(np.std([1.0, 2.0, 4.0], ddof=1)) and c.n == 3
    left = combine([1.0, math.nan, 2.0, 5.0], [1.0, 1.0, 0.0, 1.0])  # NaN R and a zero SE are left out
    assert left.n == 2 and left.mean == pytest.approx(3.0)
    one = combine([1.0], [0.5])
    assert one.agree is None and one.dof == 0 and math.isnan(one.birge_ratio)
    with pytest.raises(ValueError, match="same length"):
        combine([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="no file"):
        combine([math.nan], [1.0])


def test_the_mean_covers_and_the_agreement_test_holds_its_level():
    """4000 seeded days of 10 files with standard errors from 0.5 to 2: the mean within 2 SE of the truth
    in 95.4 % of days, and 'disagree' in 5 %, each inside its 99.9 % binomial (Wilson) interval."""
    rng = np.random.default_rng(26)
    days = 4000
    se = rng.uniform(0.5, 2.0, size=(days, 10))
    R = 60.0 + se * rng.standard_normal((days, 10))
    results = [combine(r, s) for r, s in zip(R, se)]
    covered = np.mean([abs(c.mean - 60.0) < 2 * c.standard_error for c in results])
    disagree = np.mean([not c.agree for c in results])
    for share, p in ((covered, 2 * stats.norm.cdf(2) - 1), (disagree, AGREEMENT_LEVEL)):
        low, high = wilson(p, days, z=3.29)
        assert low < share < high, (share, p)


def wilson(p, n, z):
    """The Wilson score interval of a share p on n trials, as the band a share observed from p should fall in."""
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def test_damping_per_period():
    delta, delta_se, percent, percent_se = damping_per_period(-math.log(0.95) / 420, 420.0, 1e-6)
    assert delta == pytest.approx(-math.log(0.95), rel=1e-14) and percent == pytest.approx(5.0, rel=1e-12)
    assert delta_se == pytest.approx(420e-6) and percent_se == pytest.approx(100 * 0.95 * 420e-6, rel=1e-12)
