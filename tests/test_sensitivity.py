"""Tests for gyrograv.sensitivity: the first-order quantities behind the scenario-dependent verdicts."""

import math
from dataclasses import replace

import numpy as np
import pytest

from gyrograv.estimators import compensation as C
from gyrograv.estimators import errors
from gyrograv.studies import sensitivity as S
from gyrograv.estimators.cofactor import cramer_inverse
from gyrograv.model.scenario import NOMINAL


@pytest.fixture(scope="module")
def nominal():
    return S.quantities(NOMINAL)


def test_three_periods_and_noise_ratio_are_the_summed_errors_of_the_errors_module(nominal):
    sc = NOMINAL
    e3, e25 = errors.summed_error(sc, 3.0), errors.summed_error(sc, 2.5)
    assert nominal["three-periods"] == pytest.approx(abs(e3) / abs(e25), rel=1e-9)
    sigma_r = sc.noise_sd * math.sqrt(cramer_inverse(sc.n_samples(3.0), sc.omega_used * sc.sampling_step, dps=40)[0][0, 0])
    # sigma_R in double (inv of H^T H, condition ~1e3) against 40 digits: agree to 1e-10
    assert nominal["noise-ratio"] == pytest.approx(abs(e3) / sigma_r, rel=1e-9)


def test_first_order_gain_over_phases_matches_the_simulated_instrument():
    # the cheap stand-in against the full noise-free simulation it replaces (36 pendulum records);
    # the first-order route leaves out the second-order remainders and the terms' evaluation at the
    # fitted rather than the true amplitude and phase: a few per cent at the nominal scenario
    sc = NOMINAL
    betas = C.phase_grid(36)
    sim = C.errors_over_phases(sc, 3.0, betas, xi_errors=(0.1, -0.1))
    for e in (0.1, -0.1):
        simulated = math.sqrt(np.mean(sim["uncompensated"] ** 2) / np.mean(sim[e] ** 2))
        assert S.quantities(sc, xi_error=e, monotone=False)["twofold-gain"] == pytest.approx(simulated, rel=0.05)


def test_monotone_count_moves_with_tau_only():
    long = S.quantities(replace(NOMINAL, disturbance_tau=2 * NOMINAL.precession_period))
    short = S.quantities(replace(NOMINAL, disturbance_tau=0.05 * NOMINAL.precession_period))
    assert long["monotonic-disturbance"] == 0 and short["monotonic-disturbance"] > 10
    assert S.quantities(replace(NOMINAL, damping=0.0))["monotonic-disturbance"] == S.quantities(NOMINAL)["monotonic-disturbance"]


def test_flips_names_the_grid_interval_where_the_check_changes():
    q = S.Quantity("x", "a ratio", 2.0, False)
    assert S.flips((0, 1, 2), (3.0, 2.5, 2.1), q) == "holds throughout"
    assert S.flips((0, 1, 2), (1.0, 1.5, 1.9), q) == "fails throughout"
    assert S.flips((0, 1, 2, 3), (1.0, 3.0, 3.0, 1.0), q) == "flips between 0 and 1; between 2 and 3"
    assert S.Quantity("y", "", 1.0, True).holds(0.5) and not S.Quantity("y", "", 1.0, True).holds(1.5)


def test_table_leaves_out_parameters_a_quantity_does_not_depend_on():
    sweeps = {p: S.sweep(p) for p in ("sigma", "tau")}
    text = S.table(sweeps, S.quantities(NOMINAL))
    rows = [line for line in text.splitlines()[2:]]
    # the noise moves the gain and the noise ratio but not the three-periods ratio; tau moves the disturbance count
    assert any(r.startswith("| twofold-gain |") and "noise [arcsec]" in r for r in rows)
    assert not any(r.startswith("| three-periods |") and "noise [arcsec]" in r for r in rows)
    assert any(r.startswith("| monotonic-disturbance |") and "flips between 0.25 and 0.5" in r for r in rows)


def test_format_has_two_significant_digits_and_no_exponent():
    assert [S._fmt(x) for x in (214.0, 1134.0, 0.0654, 1.0, 0.0001, -0.3)] == ["210", "1100", "0.065", "1", "0.0001", "-0.3"]


def test_unknown_parameter_is_refused():
    with pytest.raises(ValueError, match="parameter"):
        S.sweep("period")


def test_ranges_lists_every_grid_with_its_reason():
    text = S.ranges()
    assert text.count("\n") == len(S.GRIDS) - 1
    for label, _values, why in S.GRIDS.values():
        assert f"**{label}**" in text and why in text
