"""How control crosses the library's modules on one fit: a profiler test that fails if it grows back.

Issue 27's review counted, for fit_recording on an AR(1) record with spikes and jitter (1,681
samples), 342 calls from one gyrograv module into another (8 checks of the same record, 214
NoiseModel validations on optimiser trials). The record is now checked once at the public edge and
handed to kernels that trust it. What is left is the work itself crossing layers: the joint fit
whitening its columns through the noise model on each solver step, evaluating the model's signal
and Jacobian, and the derived standard errors of each estimate.
"""

import collections
import cProfile
import os
import pstats

import numpy as np

import gyrograv as gg
from gyrograv.recordings.recording import fit_recording
from gyrograv.studies import departures as dp

CROSS_MODULE_CEILING = 185
"""Most calls from one gyrograv module into another that one fit of :func:`_probe_record` may make:
measured 169 (343 before the record was checked once), with a tenth for other kernels' rounding to
take another solver step. The issue's goal of 100 is not reached: what is left is work crossing
layers, the joint fit whitening its columns through the noise model on each solver step (about 40),
the selection asking the noise model for each candidate (30), the model's signal and Jacobian (27),
the derived standard errors of each estimate (16)."""

VALIDATION_CEILING = 30
"""Of them, calls into :mod:`gyrograv._validation`: measured 29, of which 11 are fit_recording's own
checks of its arguments at the public edge, 12 the checked ``fitted(t)`` of the results it returns
and reads, and 8 the validation of the NoiseModels the route reports (none per optimiser trial: 214
before)."""


def _probe_record():
    """An AR(1) record with spikes and jitter, 1,681 samples (4 periods), seeded."""
    d = dp.Departure(jitter=2e-3, white_sd=0.0, ar1_sd=2 * gg.ARCSEC, spikes=8)
    rng = np.random.default_rng(1)
    t = dp._grid(d, 4.0, rng)
    sc = dp.NOMINAL
    psi = gg.simulate(t, R=sc.R, A=sc.amplitude, beta=sc.phase, omega0=sc.omega0, xi=sc.damping) \
        + dp._noise(d, t, 1, rng)[0]
    return t, psi, sc.precession_period * 1.01


def _cross_module_calls(profile) -> tuple[int, collections.Counter]:
    package = os.path.dirname(gg.__file__)

    def module(path):
        return os.path.relpath(path, package) if path.startswith(package) else None

    pairs = collections.Counter()
    for (path, _, _), (_, _, _, _, callers) in pstats.Stats(profile).stats.items():
        callee = module(path)
        if callee is None:
            continue
        for (caller_path, _, _), counts in callers.items():
            caller = module(caller_path)
            if caller is not None and caller != callee:
                pairs[(caller, callee)] += counts[0] if isinstance(counts, tuple) else counts
    return sum(pairs.values()), pairs


def test_one_fit_crosses_modules_at_most_the_ceiling():
    t, psi, period = _probe_record()
    assert t.size == 1681
    fit_recording(psi, t, period=period)   # imports and caches first
    profile = cProfile.Profile()
    profile.enable()
    fit = fit_recording(psi, t, period=period)
    profile.disable()
    assert fit.converged
    total, pairs = _cross_module_calls(profile)
    assert total <= CROSS_MODULE_CEILING, pairs.most_common(12)
    assert sum(n for (_, callee), n in pairs.items() if callee == "_validation.py") <= VALIDATION_CEILING, \
        pairs.most_common(12)


def test_the_counter_counts():
    """The counter sees a call from one module into another (a guard that it is not vacuously small)."""
    profile = cProfile.Profile()
    profile.enable()
    t, psi, period = _probe_record()
    gg.fit_recording(psi, t, period=period, method="lsq")
    profile.disable()
    total, pairs = _cross_module_calls(profile)
    assert total > 5 and any(callee == "_validation.py" for _, callee in pairs)
