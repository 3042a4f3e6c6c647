"""How control crosses the library's modules on one fit: a profiler test that fails if it grows back.

Issue 27's review counted, for fit_recording on an AR(1) record with spikes and jitter (1,681
samples), 342 calls from one gyrograv module into another (8 checks of the same record, 214
NoiseModel validations on optimiser trials). The record is now checked once at the public edge and
handed to kernels that trust it; a joint fit evaluates its curve and Jacobian once at its solution
and keeps its residuals, which the selection and the spike rule read instead of recomputing them.
What is left is the work itself crossing layers: the joint fit whitening its basis through the
noise model on each solver step, the selection asking the noise model for each candidate, and the
route's own checks at the public edge.
"""

import collections
import cProfile
import os
import pstats

import numpy as np

import gyrograv as gg
from gyrograv.recordings.recording import fit_recording
from gyrograv.studies import departures as dp

CROSS_MODULE_CEILING = 100
"""Most calls from one gyrograv module into another that one fit of :func:`_probe_record` may make.
Measured 98 since the curving zero (a cubic, gyrograv.recordings.selection.CURVING) became a candidate
signal model: its two fits (under white noise, and under the record's AR(1) noise) added 15 calls of the
work itself (107), and 9 went again when the selection took each candidate's BIC and whiteness test in
one call (gyrograv.recordings.noise.criteria) and the refit's whitening map from the noise estimate that
built it, leaving 2 of the 8 below for other kernels' rounding (measured under the portability variants,
Prescott and X86_V2). Before the curving zero: measured 92 (87 before the route's plausibility checks and residual diagnostics moved out of
recording.py into gyrograv.recordings.diagnostics, 343 before the record was checked once, 158
before the joint fit kept its residuals), with 8, as before, for other kernels' rounding to take a
few more solver steps (each step of a whitened fit is one call); 100 is also issue 27's goal, which
the ceiling must not pass. Of the 92: the joint fit's whitening through the noise model, 29 (21
solver steps of the four fits under coloured noise, each whitening the basis and its derivatives in
one call; 4 of the record before those searches; 4 of the Jacobian and the residuals together at
each solution); the selection's 7 joint fits and its 16 questions to the noise model (for each of 4
candidates: the noise model of a white fit's residuals, its whitening map, the BIC, the whiteness
test); per fit, one evaluation of the curve and Jacobian (7, model.motion) and one delta method for
the derived standard errors (7, lsq); fit_recording's own 9 checks of its arguments at the public
edge (_validation) and 4 uses of its Record; 5 calls into the diagnostics module (the record's
plausibility checks before the times are read, after, and once its spikes are removed; the fit's
diagnostics and warnings in one call; the search for spikes left in its residuals), which asks the
noise module 2 questions (the whiteness and the low-frequency tests); and 5 single calls (the
selection, the spike search, the reported parameters, a standard error, the reported model's check)
and 1 more question to the noise module (the model in words)."""

VALIDATION_CEILING = 11
"""Of them, calls into :mod:`gyrograv._validation`: measured 10, of which 9 are fit_recording's own checks of
its arguments at the public edge and 1 the check of the NoiseModel the route reports (its correlation
time; an AR(1)-plus-white model has two checked parameters, hence 11). None per optimiser trial (214
before), none from the results' checked ``fitted(t)`` (12 before: the route reads the fits' residuals)."""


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
