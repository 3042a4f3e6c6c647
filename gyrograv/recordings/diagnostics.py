"""Plausibility checks and residual diagnostics: what the recording route refuses, and what it warns of.

A least-squares fit returns an R for whatever it is given: a record in degrees, a time column in
milliseconds, a period told twice too long, a constant. And a fit that converged can still rest
on a model the record does not follow. This module holds the rules by which
:func:`gyrograv.recordings.recording.fit_recording` refuses the first and warns of the second, so
that an engineer who asks why a file was refused or a result came with a warning reads them in one
place; :mod:`gyrograv.recordings.recording` runs the estimators and assembles the result. The
route calls them in a few coarse calls (the checks of the record before and after its spikes are
removed, one call per fit for its diagnostics and warnings): ``tests/test_architecture.py``
counts the calls between modules on one fit. Public here is what serves any fit,
:func:`residual_diagnostics` and its :class:`Diagnostics`; the checks are the route's own, and
private.

1. **Plausibility checks** of the record at the public edge (each a ``ValueError`` with a hint):
   an angle out of range for radians (beyond :data:`MAX_ANGLE` or below :data:`MIN_ANGLE`, or a
   swing over :data:`MAX_SWING`); fewer than :data:`MIN_SAMPLES_PER_PERIOD` samples per period
   (at two per period, omega dt = pi, the samples cannot tell sin from cos, and near it a period
   aliases onto another; four per period is the least at which a record still pins the phase of
   every swing, and it is far coarser than any gyro logger); more than :data:`MAX_PERIODS`
   periods (a time column in milliseconds read as seconds gives a thousand times the periods); a
   record too short for the model asked for (the disturbance needs
   :data:`gyrograv.recordings.selection.MIN_PERIODS_DISTURBANCE` periods); a record with no
   oscillation (a constant, or a straight line to :data:`LINE_TOLERANCE`); and, once spikes are
   removed, a told period that the record's own crossings of its mid-level contradict by more
   than :data:`PERIOD_MISMATCH` (half or twice the true period, which the fit would
   otherwise lock onto).
2. **Diagnostics of a fit's residuals** (:func:`residual_diagnostics`, for any fit): the RMS, the
   lag-1 autocorrelation and a Ljung-Box whiteness p-value of the whitened residuals, with a
   warning when they are still correlated (p below :data:`WHITENESS_ALPHA`: the standard error may
   be too small), when they have more power at the record's longest time scales than the noise
   model allows (:func:`gyrograv.recordings.noise.low_frequency_p` below
   :data:`LOW_FREQUENCY_ALPHA`), and when the raw residuals' RMS is more than
   :data:`RMS_OVER_NOISE` times the sample-to-sample noise (a model that does not describe the
   record).
3. **The joint fit's own checks**: a residual RMS over the fitted swing is refused (not a record
   of a swinging pendulum in radians); an amplitude under :data:`MIN_SWING_SE` of its standard
   errors is no swing, and the fit is not reported as converged; a swing whose next Lindstedt
   order exceeds :data:`gyrograv.recordings.selection.LINEAR_SWING_FRACTION` of the SE of R is
   warned of.
4. **Spikes in the residuals**: after a converged joint fit, a second look for the spikes the
   raw-record search (:mod:`gyrograv.recordings.spikes`) missed, which the route then drops and
   fits around.

Units: radians and seconds; the warnings print arcseconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from ..units import ARCSEC
from .noise import low_frequency_p, whiteness
from .selection import LINEAR_SWING_FRACTION, MIN_PERIODS_DISTURBANCE

__all__ = ["Diagnostics", "residual_diagnostics", "MIN_SAMPLES_PER_PERIOD", "MAX_PERIODS", "PERIOD_MISMATCH",
           "LINE_TOLERANCE", "MAX_ANGLE", "MIN_ANGLE", "MAX_SWING", "WHITENESS_ALPHA", "LOW_FREQUENCY_ALPHA",
           "RMS_OVER_NOISE", "MIN_SWING_SE", "crossing_period"]

MIN_SAMPLES_PER_PERIOD = 4.0
"""Fewest samples per period accepted (module docstring, step 1)."""

MAX_PERIODS = 1000.0
"""Most periods accepted in one record: more suggests a time column in ms read as s."""

PERIOD_MISMATCH = 0.2
"""Largest relative difference between the told period and the one the zero crossings give."""

MAX_ANGLE, MIN_ANGLE = v.MAX_ANGLE, 1e-100
"""Largest and smallest (nonzero) max |psi| :func:`gyrograv.recordings.recording.fit_recording` takes, rad: far outside any angle,
and inside the range where squares and products of the residuals stay finite and normal."""

MAX_SWING = math.pi
"""Largest half-range of a record (1st to 99th percentile) :func:`gyrograv.recordings.recording.fit_recording` takes, rad: a swing
over pi rad is not a pendulum about north, and almost always an angle in other units read as radians."""

LINE_TOLERANCE = 1e-9
"""Residual RMS of a straight-line fit, relative to the record's range, at or below which the record
is a line to rounding (a constant, a drift, the time column written as the angle): nothing oscillates."""

WHITENESS_ALPHA = 1e-3
"""A Ljung-Box p-value below this on the whitened residuals gives the 'still correlated' warning."""

LOW_FREQUENCY_ALPHA = 0.1
"""Level of :func:`gyrograv.recordings.noise.low_frequency_p` on the whitened residuals below which a fit is warned
that its noise has more power at long time scales than its model (1/f-like noise, a slow wander). Measured
on seeded records (chapter 7b): it flags about half of the 1/f records and about 5 % of white ones (the
test is conservative under the fitted models, whose residuals are orthogonal to the slow columns); a
warning on a sound fit costs a reader a look, a small error bar that lies costs more."""

RMS_OVER_NOISE = 10.0
"""Residual RMS, in units of the sample-to-sample noise, above which a result warns of misfit."""

MIN_SWING_SE = 5.0
"""Fewest standard errors of its own by which the joint fit's amplitude A must exceed zero for the fit
to count as converged: below it the record shows no swing (a noisy ramp gave A = 1.2 SE, and an R)."""


# --- checks of the record (module docstring, step 1) ---------------------------------------

def _check_angles(psi):
    """Refuse values that cannot be a pendulum's angles in radians (the first of step 1, before the times are read)."""
    largest = float(np.max(np.abs(psi)))
    if largest > MAX_ANGLE or 0 < largest < MIN_ANGLE:
        raise ValueError(f"psi must be in radians: its largest |value| is {largest:.3g}, outside "
                         f"[{MIN_ANGLE:g}, {MAX_ANGLE:g}] rad, where the noise models' sums of squares over- or "
                         "underflow (scale the record, and its result, yourself if it is right)")
    low, high = np.percentile(psi, [1.0, 99.0])
    if 0.5 * (high - low) > MAX_SWING:
        raise ValueError(f"psi must be in radians: it swings by +/-{0.5 * (high - low):.4g} (half its 1st-99th percentile "
                         f"range), more than pi rad, which no pendulum swinging about north does; is the angle in degrees, "
                         "arcminutes or arcseconds? Convert it to radians (the command-line tool: --units deg|arcmin|arcsec)")


def _check_record(psi, t, period, method, disturbance):
    """Refuse the mistakes of step 1 of the module docstring on a record and its times from the first sample
    (all but the angles', made first, and the period check, which runs after spikes are removed)."""
    _check(psi, t, period, method, disturbance)
    _check_oscillates(psi, t)


def _check(psi, t, period, method, disturbance):
    """Refuse the mistakes of step 1 of the module docstring (all but the period check, which runs
    after spikes are removed); returns the record's length in periods (NaN without a period)."""
    steps = np.diff(t)
    span = float(t[-1])
    if period is None:
        return math.nan
    periods = span / period
    if periods > MAX_PERIODS:
        raise ValueError(
            f"the record spans {periods:.3g} periods of {period:g} s ({span:g} s); more than {MAX_PERIODS:g} "
            "suggests a unit mistake: is the time column in milliseconds? It must be in seconds "
            "(on the command line: --time-units ms).")
    step = float(np.median(steps))
    if period < MIN_SAMPLES_PER_PERIOD * step:
        raise ValueError(
            f"the sampling is too coarse for the period: a typical step of {step:g} s gives "
            f"{period / step:.3g} samples per period of {period:g} s; at least {MIN_SAMPLES_PER_PERIOD:g} are needed "
            "(at two per period omega*dt = pi and the samples cannot tell sin from cos, and near it one period "
            "aliases onto another). Is --period in seconds, and the time column?")
    if method == "joint" and disturbance is True and periods < MIN_PERIODS_DISTURBANCE:
        raise ValueError(
            f"the record spans {periods:.2g} periods; fitting the disturbance D exp(-t/tau) needs at least "
            f"{MIN_PERIODS_DISTURBANCE:g} (over a shorter record its decay and the damping trade off and the "
            "fit finds false minima): observe longer, or fit without the disturbance")
    return periods


def _check_oscillates(psi, t):
    """Refuse a record with no oscillation in it: a constant, or a straight line to rounding. Model (4)
    fitted to one returns an R (the mean) with a standard error of rounding, or a period of noise."""
    span = float(np.max(psi) - np.min(psi))
    if span == 0.0:
        raise ValueError(f"psi is constant ({float(psi[0]):.6g} rad in all {psi.size} samples): there is no "
                         "oscillation to fit R from (is the angle column the right one?)")
    tc = (t - t.mean()) / (t[-1] - t[0])
    design = np.column_stack([np.ones_like(tc), tc])
    coef = np.linalg.lstsq(design, psi, rcond=None)[0]
    rms = float(np.sqrt(np.mean((psi - design @ coef) ** 2)))
    if rms <= LINE_TOLERANCE * span:
        raise ValueError(f"psi is a straight line in time to rounding (residual RMS {rms:.2g} rad of a range of "
                         f"{span:.3g} rad): there is no oscillation to fit R from (a drift, or the time column "
                         "read as the angle?)")


def crossing_period(psi, t):
    """The period from the record's crossings of its mid-level, with hysteresis (None with fewer than three).

    A crossing counts only once the signal has gone from below the mid-level less a tenth of the
    half range to above it plus a tenth, or back: noise and a spike near a crossing cannot add
    crossings. The mid-level and the range come from the 1st and 99th percentiles, which a few
    spikes do not move. The told period is checked against it (:data:`PERIOD_MISMATCH`), and the
    CLI and the classical methods start from it where no period is told.

    Parameters
    ----------
    psi : numpy.ndarray, (n,)
        A checked record, radians.
    t : numpy.ndarray, (n,)
        Its times, s, increasing.

    Returns
    -------
    float or None
        Twice the median interval between crossings, s; None where the record crosses fewer than three times.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.recordings.diagnostics import crossing_period
    >>> t = np.arange(0.0, 1000.0)
    >>> round(crossing_period(np.sin(2 * np.pi * t / 200.0), t))
    200
    >>> crossing_period(t * 1e-6, t) is None
    True
    """
    low, high = np.percentile(psi, [1.0, 99.0])
    mid, band = 0.5 * (low + high), 0.1 * 0.5 * (high - low)
    if not band > 0:
        return None
    d = (psi - mid).tolist()
    tt = t.tolist()
    state, times = 0, []
    for k, x in enumerate(d):
        if x > band and state <= 0:
            if state < 0:
                times.append(tt[k])
            state = 1
        elif x < -band and state >= 0:
            if state > 0:
                times.append(tt[k])
            state = -1
    if len(times) < 3:
        return None
    return 2.0 * float(np.median(np.diff(times)))


def _check_period(psi, t, period):
    """Refuse a told period that the record's own crossings contradict (after spikes are removed)."""
    measured = None if period is None else crossing_period(psi, t)
    if measured is not None and abs(period / measured - 1.0) > PERIOD_MISMATCH:
        raise ValueError(
            f"the told period {period:g} s disagrees with the record: its zero crossings give about "
            f"{measured:.4g} s (a ratio of {period / measured:.2f}); a fit would lock onto the wrong period. "
            f"Give a period within {PERIOD_MISMATCH:.0%} of the true one" + _time_unit_hint(period / measured) + ".")


def _time_unit_hint(ratio):
    """When a told/measured period ratio is that of a time column in minutes or milliseconds, say so."""
    for factor, unit, word in ((60.0, "min", "minutes"), (1e-3, "ms", "milliseconds")):
        if abs(ratio / factor - 1.0) < PERIOD_MISMATCH:
            return (f", or, since the ratio is about {factor:g}, is the time column in {word}? It must be in seconds "
                    f"(on the command line: --time-units {unit})")
    return ""


# --- diagnostics of a fit (module docstring, steps 2 to 4) ---------------------------------

@dataclass(frozen=True)
class Diagnostics:
    """What a fit's residuals say about it: their whiteness, their slow power, and the warnings these give.

    Attributes
    ----------
    rms : float
        RMS of the whitened residuals (those the tests read), in their units.
    lag1_autocorrelation : float
        Their lag-1 autocorrelation; NaN for constant residuals.
    whiteness_p_value : float
        The Ljung-Box p-value over 20 lags (or n/5) (:func:`gyrograv.recordings.noise.whiteness`).
    low_frequency_p_value : float
        The p-value of the test for power at the record's longest time scales
        (:func:`gyrograv.recordings.noise.low_frequency_p`); NaN under 48 samples.
    warnings : tuple of str
        The sentences a user should read (module docstring, step 2), empty if none.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.recordings.diagnostics import residual_diagnostics
    >>> d = residual_diagnostics(np.random.default_rng(0).normal(size=1000))
    >>> d.warnings, bool(d.whiteness_p_value > 1e-3)
    ((), True)
    """

    rms: float
    lag1_autocorrelation: float
    whiteness_p_value: float
    low_frequency_p_value: float
    warnings: tuple = ()


def residual_diagnostics(whitened, residuals=None, *, residual_rms: float | None = None) -> Diagnostics:
    """The diagnostics and warnings of a fit's residuals (module docstring, step 2), for any fit.

    The whiteness and low-frequency tests read the whitened residuals (the residuals themselves,
    for a fit under white noise); with the raw ``residuals``, the misfit test also compares their
    RMS with the noise seen from one sample to the next (1.4826 MAD of their differences over
    sqrt(2)), which no slow misfit, coloured wander or drift can hide.

    Parameters
    ----------
    whitened : array_like, (n,)
        The residuals whitened by the fit's noise model, finite.
    residuals : array_like, (m,), optional
        The raw residuals, finite, radians: with them, the misfit test too.
    residual_rms : float, optional
        The RMS the misfit test compares (the fit's own figure), radians; by default that of
        ``residuals``.

    Returns
    -------
    Diagnostics

    Raises
    ------
    ValueError
        For residuals that are not one finite record of at least three samples, or a negative or
        non-finite ``residual_rms``.

    Examples
    --------
    A sine fitted at a period 5 % off leaves a slow residual that all three tests see (still correlated,
    power at the longest time scales, an RMS far above the sample-to-sample noise):

    >>> import numpy as np
    >>> from gyrograv.recordings.diagnostics import residual_diagnostics
    >>> t = np.arange(1200.0)
    >>> psi = 0.02 * np.sin(2 * np.pi * t / 420) + 1e-5 * np.random.default_rng(1).normal(size=t.size)
    >>> design = np.column_stack([np.ones_like(t), np.sin(2 * np.pi * t / 441), np.cos(2 * np.pi * t / 441)])
    >>> r = psi - design @ np.linalg.lstsq(design, psi, rcond=None)[0]
    >>> d = residual_diagnostics(r, r)
    >>> len(d.warnings), bool(d.whiteness_p_value < 1e-3)
    (3, True)
    """
    whitened = _one_record(whitened, "whitened")
    if residuals is not None:
        residuals = _one_record(residuals, "residuals")
        residual_rms = float(np.sqrt(np.mean(residuals**2))) if residual_rms is None else \
            v.nonnegative_finite(residual_rms, "residual_rms")
    elif residual_rms is not None:
        raise ValueError("residual_rms is the RMS of the raw residuals: give residuals with it")
    return _residual_diagnostics(whitened, residuals, residual_rms)


def _one_record(x, name):
    arr = v.checked_record(x, name)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one record of shape (n,), got shape {arr.shape}")
    return arr


def _residual_diagnostics(wres, residuals=None, rms=None) -> Diagnostics:
    """:func:`residual_diagnostics` on checked residuals (the route's, which are)."""
    d = whiteness(wres)
    warnings = []
    if math.isfinite(d["whiteness_p_value"]) and d["whiteness_p_value"] < WHITENESS_ALPHA:
        warnings.append(f"the residuals are still correlated after whitening (Ljung-Box p = {d['whiteness_p_value']:.1g}, "
                        f"lag-1 autocorrelation {d['lag1_autocorrelation']:.2f}): the noise or the model is not what the "
                        "standard error assumes, which may then be too small")
    low = low_frequency_p(wres)
    if math.isfinite(low) and low < LOW_FREQUENCY_ALPHA:
        warnings.append(f"the whitened residuals have more power at the record's longest time scales than the noise model "
                        f"allows (low-frequency test p = {low:.1g}): 1/f-like noise or a wander of the zero slower than the "
                        "record; such noise also moves the zero over scales longer than the record, which no fit of it "
                        "can tell from R, and the standard error, which does not include it, may be several times too small")
    if residuals is not None:
        warnings += _misfit_warning(residuals, rms)
    return Diagnostics(rms=d["rms"], lag1_autocorrelation=d["lag1_autocorrelation"],
                       whiteness_p_value=d["whiteness_p_value"], low_frequency_p_value=low, warnings=tuple(warnings))


def _sample_to_sample_noise(residuals) -> float:
    """The noise seen from one sample to the next, 1.4826 MAD(diff(r)) / sqrt(2): what no slow misfit,
    coloured wander or drift can hide (for white noise it is the noise's sd)."""
    d = np.diff(np.asarray(residuals, dtype=float))
    return 1.4826 * float(np.median(np.abs(d - np.median(d)))) / math.sqrt(2.0)


def _misfit_warning(residuals, rms):
    floor = _sample_to_sample_noise(residuals)
    if floor > 0 and rms > RMS_OVER_NOISE * floor:
        return [f"the residual RMS ({rms / ARCSEC:.3g}'') is {rms / floor:.0f} times the sample-to-sample noise "
                f"({floor / ARCSEC:.3g}''): the model does not describe this record (a wrong period, a jump, "
                "unrejected spikes?)"]
    return []


def _joint_diagnostics(j, whitened, params, ses, standard_error):
    """The diagnostics and warnings of a joint fit in one call (module docstring, steps 2 and 3): those of its
    residuals, then its own checks of the swing. ``params`` and ``ses`` are its reported parameters and standard
    errors, ``standard_error`` that of R. Returns ``(Diagnostics, converged, warnings)``: whether the fit counts
    as converged (a fit without a visible swing does not), and all the warnings, the residuals' first."""
    d = _residual_diagnostics(whitened, j.residuals, j.residual_rms)
    warnings = list(d.warnings)
    if j.converged and j.residual_rms > params["A"]:
        raise ValueError(f"the noise ({j.residual_rms:.3g} rad, the residual RMS) exceeds the swing ({params['A']:.3g} "
                         "rad): this is not a record of a swinging pendulum in radians. Is the angle column the right one, "
                         "and its unit? (the command-line tool: --angle-column, --units)")
    converged = j.converged
    if converged and not params["A"] > MIN_SWING_SE * ses.get("A", math.inf):
        # A record without a swing the fit can see (a noisy ramp, a drift alone): its R is no equilibrium of a
        # pendulum, so the fit of it is not reported as converged (issue 22: a fit of nothing)
        converged = False
        warnings.append(f"no swing to fit: the fitted amplitude, {params['A'] / ARCSEC:.3g}'' +/- "
                        f"{ses.get('A', math.nan) / ARCSEC:.2g}'', is under {MIN_SWING_SE:g} of its standard errors; "
                        "R of a record without an oscillation is not the equilibrium of a swing")
    fifth = params["A"] ** 5 / 20480.0
    if j.converged and "H3s" in params and fifth > LINEAR_SWING_FRACTION * standard_error:
        warnings.append(f"the swing of {math.degrees(params['A']):.3g} degrees is beyond what the first-order Lindstedt "
                        f"model supports: the next order (a fifth harmonic of about A^5/20480 = {fifth / ARCSEC:.2g}'') "
                        f"exceeds {LINEAR_SWING_FRACTION:g} SE of R and is not in the model; R may be biased beyond "
                        "its standard error")
    return d, converged, warnings


def _residual_spikes(r, w=None):
    """Samples whose residual stands off the median of its 7 nearest (itself among them) by more than
    the spike module's flag level in units of 1.4826 MAD of those deviations: a second look, after
    the fit, that also sees the first and last samples (where a raw-record predictor is one-sided).

    With ``w``, the residuals whitened by the chosen noise model, a sample is flagged only if its
    whitened residual also stands off their median by more than the flag level in units of 1.4826
    MAD: under that noise model w is white, so a clean record is flagged anywhere with a chance of
    at most about :data:`gyrograv.recordings.spikes.FALSE_ALARM` (Bonferroni over the samples), as for white
    noise. (The raw residuals of coloured noise wander, and their windowed deviations are
    heavy-tailed: alone, that rule flagged 1-4 clean samples per record of AR(1) noise.) A spike's
    echo in w (the next sample's whitened residual, -phi times it) is not flagged, as its raw
    residual is clean."""
    from scipy.special import ndtri

    from .spikes import FALSE_ALARM

    n = r.size
    if n < 14:
        return np.zeros(n, bool)
    start = np.clip(np.arange(n) - 3, 0, n - 7)
    windows = r[start[:, None] + np.arange(7)]
    d = r - np.median(windows, axis=1)
    scale = 1.4826 * float(np.median(np.abs(d)))
    if not scale > 1e-10 * float(np.max(np.abs(r))):
        return np.zeros(n, bool)
    level = max(5.0, float(-ndtri(FALSE_ALARM / (2 * n))))
    bad = np.abs(d) > level * scale
    if w is not None and bad.any():
        dw = np.asarray(w, dtype=float) - float(np.median(w))
        scale_w = 1.4826 * float(np.median(np.abs(dw)))
        bad &= np.abs(dw) > level * scale_w
    return bad
