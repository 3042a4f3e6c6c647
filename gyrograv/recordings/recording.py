"""Fit a real recording: time stamps as logged, spikes rejected, the noise model chosen, one result type.

:func:`fit_recording` is the entry point for an engineer's file (the CLI calls it): it takes the
samples and their logged times, checks for the mistakes real files carry, runs one of the
estimators and returns a :class:`Fit`, the same result for every method, whose standard error
is computed under a noise model chosen from the residuals and says which one.

The pipeline for the recommended method, ``"joint"`` (module :mod:`gyrograv.joint`):

1. **Checks** that catch real mistakes (each a ``ValueError`` with a hint; the rules are in
   :mod:`gyrograv.recordings.diagnostics`, step 1): an angle that cannot be radians; fewer than
   :data:`MIN_SAMPLES_PER_PERIOD` samples per period; more than :data:`MAX_PERIODS` periods (a
   time column in milliseconds read as seconds); a record with no oscillation; a told period
   that the record's own zero crossings contradict by more than :data:`PERIOD_MISMATCH`; and a
   record too short for the model asked for (the disturbance needs
   :data:`MIN_PERIODS_DISTURBANCE` periods).
2. **Spikes** (:func:`gyrograv.spikes.find_spikes`) are removed: they become gaps in the
   time stamps, which every estimator here takes, and the result counts them.
3. **Signal and noise model, chosen together.** With ``disturbance="auto"`` two signal models
   are fitted, without and with the settling transient D e^{-t/tau} (the transient only where
   its fit converges away from the bounds of tau). For each, the noise model
   (:mod:`gyrograv.noise`: white, AR(1) on the actual steps, a random walk plus white noise,
   or AR(1) plus white noise) is chosen from the residuals of its white fit and, if coloured,
   the signal is refitted under it by generalised least squares (two-step feasible GLS). The
   pair with the lower Bayesian information criterion, -2 log L + k log n with k counting the
   signal's and the noise's parameters, is kept. Chosen together because each can mimic the
   other: a transient absorbs part of a drifting zero, and a coloured noise model absorbs part
   of a transient.
4. **The standard errors** are those of the generalised least-squares fit under the chosen
   noise model.
5. **Diagnostics and warnings** (:mod:`gyrograv.recordings.diagnostics`, steps 2 to 4): the
   residual RMS, the lag-1 autocorrelation and a Ljung-Box whiteness p-value of the (whitened)
   residuals; a warning when they are still correlated after whitening (the standard error may
   then be too small), when they have more power at long time scales than the noise model
   allows, when the residual RMS is far above the sample-to-sample noise, when the fit did not
   converge or shows no swing, and, where asked (``check_bias``) or for the classical methods,
   when the record shows the model misfit that biases them; spikes left in a joint fit's
   residuals are dropped and the record fitted again.

This module holds :func:`fit_recording`, the result type :class:`Fit` and the adapters that turn
each method's estimate into a :class:`Fit` (the joint fit through
:func:`gyrograv.recordings.selection.select`, the linear and the classical methods, and the
cross-checks of a linear or classical method against the joint fit).

Units: radians and seconds; :meth:`Fit.summary` prints arcseconds.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .. import _validation as v
from ..record import Record
from ..result import Result
from ..units import ARCSEC
from .diagnostics import (MAX_PERIODS, MIN_SAMPLES_PER_PERIOD, PERIOD_MISMATCH, WHITENESS_ALPHA, _check_angles,
                          _check_period, _check_record, crossing_period, _joint_diagnostics, _residual_diagnostics,
                          _residual_spikes)
from .noise import KINDS, NoiseModel, estimate_noise
from .selection import MIN_PERIODS_DISTURBANCE, select
from .selection import kinds as _kinds

# the checks' levels are defined with the checks (diagnostics, selection) and still found here, where they were
__all__ = ["Fit", "fit_recording", "METHODS", "MIN_SAMPLES_PER_PERIOD", "MAX_PERIODS", "PERIOD_MISMATCH",
           "MIN_PERIODS_DISTURBANCE", "WHITENESS_ALPHA"]

METHODS = ("joint", "lsq", "cofactor", "kalman", "turning-points", "transit")
"""The estimators :func:`fit_recording` runs; ``"joint"`` is the recommended one and the default."""

LINEAR_METHODS = ("lsq", "cofactor", "kalman")
"""The methods that fit the paper's linear model at the told frequency (``check_bias`` checks them)."""

@dataclass(frozen=True, repr=False)
class Fit(Result):
    """The result of fitting one recording, the same for every method (radians, seconds).

    Attributes
    ----------
    method : str
        The estimator that ran.
    R : float
        The estimate of R (the sensor zero's offset from north).
    standard_error : float
        Its standard error under ``noise_model``; NaN when it cannot be given (then a warning
        says why).
    converged : bool
        Whether the estimator met its convergence and identifiability checks.
    noise_model : str
        The noise model the standard error assumes, in words.
    parameters, standard_errors : dict
        Every estimated parameter (R first) and its standard error under ``noise_model``, the
        same keys in both: for ``"joint"`` R, A, beta, omega, xi (D, tau, r, H3s, H3c as fitted) and
        the period; for the linear methods R, A and beta (A's and beta's by the delta method on
        the covariance of (Ac, As) under the noise model); for the classical methods R alone.
        NaN where none can be given (a fit that did not converge; a warning says why).
    n, rejected : int
        Samples used, and samples rejected as spikes.
    observation_time, periods : float
        The record's span, s, and in periods (of the fitted period, else the told one; NaN if none).
    residual_rms, lag1_autocorrelation, whiteness_p_value : float
        Diagnostics of the residuals (RMS of the raw residuals; lag-1 autocorrelation and the
        Ljung-Box p-value of the whitened ones); NaN for a method without a fitted curve.
    warnings : tuple of str
        Sentences a user should read before trusting the number.
    notes : tuple of str
        What was decided along the way (the disturbance test, the noise model test, ...).
    epoch : float
        The first time stamp: :meth:`fitted` takes times on the input's clock.
    marks : dict
        For a method that reads points off the record instead of fitting a curve: ``"readings"``
        (times on the input's clock, values: the turning points or the zero crossings) and
        ``"parts"`` (times, values: the Schuler means or the per-period transit values that are
        averaged into R), with ``"readings_label"`` and ``"parts_label"``. Empty otherwise.
    spikes : numpy.ndarray of int
        The indices, in the record as given, of the samples rejected as spikes (empty if none).

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> t = 1.7e9 + np.arange(1260.0)            # logged stamps, any epoch
    >>> rng = np.random.default_rng(0)
    >>> psi = 3e-4 + 2.6e-2 * np.sin(2 * np.pi * (t - t[0]) / 420 + 0.6) + 1e-5 * rng.standard_normal(t.size)
    >>> fit = gg.fit_recording(psi, t, period=420.0, method="lsq", noise="white")
    >>> list(fit.parameters) == list(fit.standard_errors) == ["R", "A", "beta"]
    True
    >>> bool(np.sqrt(np.mean((psi - fit.fitted(t)) ** 2)) < 1.2e-5)   # fitted(t) on the stamps' clock
    True
    """

    method: str
    R: float
    standard_error: float
    converged: bool
    noise_model: str
    parameters: dict
    standard_errors: dict
    n: int
    rejected: int
    observation_time: float
    periods: float
    residual_rms: float
    lag1_autocorrelation: float
    whiteness_p_value: float
    warnings: tuple = ()
    notes: tuple = ()
    epoch: float = 0.0
    marks: dict = field(default_factory=dict, compare=False, repr=False)
    _curve: object = field(default=None, compare=False)
    spikes: object = field(default=None, compare=False, repr=False)
    _whitened: object = field(default=None, compare=False, repr=False)  # whitened residuals, for the spike rule
    _residuals: object = field(default=None, compare=False, repr=False)  # and the residuals themselves

    def __post_init__(self):
        # R first in both dicts, as the result reports it: a fit that gives R no standard error (it did not
        # converge) says so in standard_errors too
        object.__setattr__(self, "parameters", {"R": self.R, **{k: x for k, x in self.parameters.items() if k != "R"}})
        object.__setattr__(self, "standard_errors", {"R": self.standard_error, **{
            k: self.standard_errors.get(k, math.nan) for k in self.parameters if k != "R"}})

    def fitted(self, t) -> np.ndarray:
        """The fitted signal at times ``t`` (s, on the input's clock). Raises for methods without one."""
        if self._curve is None:
            raise ValueError(f"method {self.method!r} fits no curve (it reads turning points or crossings)")
        with np.errstate(over="ignore", invalid="ignore"):
            out = self._curve(v.evaluation_times(t) - self.epoch)
        return v.finite_curve(out)

    def summary(self) -> str:
        """A readable report in arcseconds (angles), seconds and 1/s.

        R and every parameter are printed with enough digits that rounding moves them by less
        than a tenth of their standard error (``gyrograv._display.to_precision``); a
        parameter without one gets six significant digits.
        """
        from .._display import lines as aligned
        from .._display import measured, parameters

        def angle(x, digits=3):
            return "n/a" if not math.isfinite(x) else f"{x / ARCSEC:.{digits}g}''"
        r = measured(self.R, self.standard_error, "''", ARCSEC)
        lines = [f"method            {self.method}" + ("" if self.converged else "  (NOT converged)"),
                 f"R                 {r}",
                 f"noise model       {self.noise_model}"]
        lines += aligned(parameters(self.parameters, self.standard_errors)).splitlines()
        rms = self.residual_rms
        lines += [f"samples           {self.n} used" + (f", {self.rejected} rejected as spikes" if self.rejected else ""),
                  f"observation time  {self.observation_time:g} s" + (f" = {self.periods:.3g} periods" if math.isfinite(self.periods) else ""),
                  (f"residual RMS      {angle(rms)}; lag-1 autocorrelation "
                   f"{self.lag1_autocorrelation:.2f}; whiteness p = {self.whiteness_p_value:.2g}"
                   if math.isfinite(rms) else "residual RMS      n/a (the method fits no curve)")]
        lines += [f"note: {s}" for s in self.notes]
        lines += [f"WARNING: {s}" for s in self.warnings]
        return "\n".join(lines)

    def __repr__(self) -> str:
        from .._display import measured

        r = measured(self.R, self.standard_error, "''", ARCSEC)
        return (f"Fit(method={self.method!r}, R={r}, "
                f"converged={self.converged}, noise_model={self.noise_model!r}, warnings={len(self.warnings)})")

    def as_dict(self) -> dict:
        """Plain data (floats, strings, lists) for JSON; non-finite numbers become None."""
        def clean(x):
            if isinstance(x, float) and not math.isfinite(x):
                return None
            return x
        return {"method": self.method, "R": clean(self.R), "standard_error": clean(self.standard_error),
                "converged": self.converged, "noise_model": self.noise_model,
                "parameters": {k: clean(float(x)) for k, x in self.parameters.items()},
                "standard_errors": {k: clean(float(x)) for k, x in self.standard_errors.items()},
                "n": self.n, "rejected": self.rejected, "observation_time": self.observation_time,
                "periods": clean(self.periods), "residual_rms": clean(self.residual_rms),
                "lag1_autocorrelation": clean(self.lag1_autocorrelation),
                "whiteness_p_value": clean(self.whiteness_p_value), "warnings": list(self.warnings),
                "notes": list(self.notes), "epoch": self.epoch}


def _drop_spikes(record, reject):
    """The record without the samples :func:`gyrograv.recordings.spikes.find_spikes` flags, and their count."""
    if not reject:
        return record, 0
    from .spikes import find_spikes_checked

    bad = find_spikes_checked(record.samples, record.t)
    if not bad.any():
        return record, 0
    return record.kept(~bad), int(bad.sum())


# --- the entry point -------------------------------------------------------------------------

def fit_recording(psi, t=None, *, dt: float | None = None, period: float | None = None, method: str = "joint",
                  disturbance="auto", noise: str = "auto", reject_spikes: bool = True, start: Fit | None = None,
                  drift="auto", check_bias: bool = False) -> Fit:
    """Fit one recording and return a :class:`Fit` (module docstring for the pipeline).

    Parameters
    ----------
    psi : array_like, (n,)
        The angle-sensor samples, radians.
    t : array_like, (n,), optional
        Their times as logged, s: strictly increasing, with any jitter, gaps or epoch.
    dt : float, optional
        Instead of ``t``: a uniform step, s.
    period : float
        The precession period T0, s: roughly (within a few per cent) for ``"joint"``, exactly
        for the linear methods; not needed by ``"turning-points"`` and ``"transit"``.
    method : str
        One of :data:`METHODS`. ``"kalman"`` is the paper's static filter, which is LSQ computed
        recursively: its R and standard error are LSQ's, and the result says so.
    disturbance : "auto", True or False
        ``"joint"`` only: fit the settling transient D e^{-t/tau} if the BIC supports it
        (``"auto"``), always, or never.
    noise : {"auto", "white", "ar1", "ar1+white"}
        The noise model of the standard error (and of the GLS fit for ``"joint"``): chosen from
        the residuals (:func:`gyrograv.noise.estimate_noise`), or the one named.
    reject_spikes : bool
        Drop samples :func:`gyrograv.spikes.find_spikes` flags (default).
    start : Fit, optional
        ``"joint"`` only: a converged joint Fit of a record of the same motion (another record of
        a Monte Carlo batch, or their mean), whose period, damping and time constant start the
        search instead of the frequency scan. Where both converge, the minimum is the same;
        it saves the scan and most iterations.
    drift : "auto", True or False
        ``"joint"`` only: fit a linear drift of the zero, R + r (t - t0), if the BIC supports it
        (``"auto"``, which also weighs a slowly curving zero, the cubic R + r (t - t0) + r2 (t - t0)^2
        + r3 (t - t0)^3), always, or never. With the drift, R is the zero at the first sample.
    check_bias : bool
        The linear methods (``"lsq"``, ``"cofactor"``, ``"kalman"``) only: also make the joint fit of the
        same record and warn where the linear R differs from it by more than three of the joint fit's
        standard errors, a misfit the linear standard error does not include (off by default: it costs
        a joint fit, which then costs more than the linear one). Where the joint fit fails or does not
        converge, a warning says that the check could not be made.

    Raises
    ------
    ValueError
        For input that cannot be fitted or is almost certainly a mistake (module docstring).

    Returns
    -------
    Fit

    Examples
    --------
    Three periods of a damped swing with 2'' of noise, the period told to 2 %:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = 1000.0 + gg.sample_times(300, 1.0)          # stamps as logged, any epoch
    >>> psi = gg.simulate(t - t[0], R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=2 * np.pi / 100,
    ...                   xi=1e-3, noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> fit = gg.fit_recording(psi, t, period=98)
    >>> fit.method, fit.converged, abs(fit.R - 60 * gg.ARCSEC) < 3 * fit.standard_error
    ('joint', True, True)
    """
    try:
        return _fit_recording(psi, t, dt=dt, period=period, method=method, disturbance=disturbance, noise=noise,
                              reject_spikes=reject_spikes, start=start, drift=drift, check_bias=check_bias)
    except np.linalg.LinAlgError as exc:  # numpy's own words ("SVD did not converge") say nothing about the record
        raise ValueError(f"the fit failed numerically ({exc}): the record is degenerate for method {method!r} "
                         "(a constant, too few distinct samples, or values far out of scale)") from None


def _fit_recording(psi, t=None, *, dt: float | None = None, period: float | None = None, method: str = "joint",
                   disturbance="auto", noise: str = "auto", reject_spikes: bool = True, start: Fit | None = None,
                   drift="auto", check_bias: bool = False) -> Fit:
    psi = v.checked_record(psi)
    if psi.ndim != 1:
        raise ValueError("fit_recording takes one record of shape (n,); fit a batch with the estimators' batch paths")
    method = v.choice(method, METHODS, "method")
    disturbance = v.choice(disturbance, ("auto", True, False), "disturbance")  # "no" is not False, nor 1 True
    noise = v.choice(noise, ("auto", *KINDS), "noise")
    reject_spikes = v.boolean(reject_spikes, "reject_spikes")
    drift = v.choice(drift, ("auto", True, False), "drift")
    check_bias = v.boolean(check_bias, "check_bias")
    if check_bias and method not in LINEAR_METHODS:
        raise ValueError(f"check_bias checks a linear method ({', '.join(LINEAR_METHODS)}) against the joint fit; "
                         f"method {method!r} is not one")
    _check_angles(psi)
    times, epoch, step = v.time_grid(psi.size, dt, t)
    if period is None and method not in ("turning-points", "transit"):
        raise ValueError(f"period (the precession period T0, s) is required for method {method!r}")
    if period is not None:
        period = v.positive_finite(period, "period")
    _check_record(psi, times, period, method, disturbance)
    if method == "joint" and start is not None and (not isinstance(start, Fit) or start.method != "joint"
                                                    or not start.converged):
        raise ValueError("start must be a converged Fit of method 'joint' (of a record of the same motion)")
    record = Record.trusted(psi, times, epoch, step)   # checked above, once: the kernels below trust it
    fit, kept = _fit_after_checks(record, period, method, disturbance, noise, reject_spikes, start, drift, check_bias)
    return _with_spikes(fit, record.stamps, kept)   # the rejected samples named by their times as given


def _with_spikes(fit, given, kept):
    """The fit with the indices of the rejected samples: the given times that no kept sample has (each kept
    time is the given one to a few ulps after the shifts of the origin; the steps are far larger)."""
    if not fit.rejected:
        return dataclasses.replace(fit, spikes=np.zeros(0, int))
    k = np.clip(np.searchsorted(given, kept), 1, given.size - 1)
    nearest = np.where(np.abs(given[k - 1] - kept) <= np.abs(given[k] - kept), k - 1, k)
    mask = np.ones(given.size, bool)
    mask[nearest] = False
    return dataclasses.replace(fit, spikes=np.flatnonzero(mask))


def _fit_after_checks(record, period, method, disturbance, noise, reject_spikes, start, drift, check_bias):
    """The fit of a checked :class:`gyrograv.record.Record` (spikes dropped, then the method), and the kept
    samples' times as given."""
    record, rejected = _drop_spikes(record, reject_spikes)   # the kept record starts at its first kept sample
    _check_period(record.samples, record.t, period)
    notes = []
    if rejected:
        notes.append(f"{rejected} sample(s) rejected as spikes (samples standing far off their neighbours) and "
                     "fitted around as gaps")
    psi, times, epoch = record.samples, record.t, record.epoch
    if method == "joint":
        fit = _joint_result(psi, times, epoch, period, disturbance, noise, rejected, notes, start, drift)
        if reject_spikes and fit.converged:
            late = _residual_spikes(fit._residuals, fit._whitened)
            if late.any():  # spikes the raw-record search missed: drop them too and fit again
                rejected += int(late.sum())
                record = record.kept(~late)
                notes = [f"{rejected} sample(s) rejected as spikes ({int(late.sum())} of them in the residuals of a first "
                         "fit) and fitted around as gaps"]
                fit = _joint_result(record.samples, record.t, record.epoch, period, disturbance, noise, rejected, notes,
                                    fit, drift)
        return fit, record.stamps
    if method in ("turning-points", "transit"):
        return _classical_result(psi, times, epoch, period, method, rejected, notes), record.stamps
    return _linear_result(psi, times, epoch, period, method, noise, rejected, notes, check_bias), record.stamps


def _joint_result(psi, t, epoch, period, disturbance, noise, rejected, notes, start=None, drift="auto"):
    chosen = select(psi, t, 2 * math.pi / period, disturbance=disturbance, noise=noise, start=start, drift=drift)
    j, model, wres, R, standard_error = chosen.fit, chosen.model, chosen.whitened, chosen.R, chosen.standard_error
    notes = notes + list(chosen.notes)
    params, ses = j.physical_parameters()
    params["R"], ses["R"] = R, standard_error
    d, converged, more = _joint_diagnostics(j, wres, params, ses, standard_error)
    warnings = list(chosen.warnings) + more
    if not converged:
        standard_error = math.nan
        warnings.append("no standard error: the fit did not converge")
    T = float(t[-1])
    return Fit(method="joint", R=R, standard_error=standard_error, converged=converged,
               noise_model=model.describe(), parameters=params, standard_errors=ses, n=int(psi.size),
               rejected=rejected, observation_time=T, periods=T / params["period"], residual_rms=j.residual_rms,
               lag1_autocorrelation=d.lag1_autocorrelation, whiteness_p_value=d.whiteness_p_value,
               warnings=tuple(warnings), notes=tuple(notes), epoch=epoch, _curve=j.curve, _whitened=wres,
               _residuals=j.residuals)


def _linear_result(psi, t, epoch, period, method, noise, rejected, notes, check_bias=False):
    from ..estimators.lsq import amplitude_phase_standard_errors, fit_lsq, stamped_operator

    omega = 2 * math.pi / period
    if psi.size <= 3:
        raise ValueError(f"the record has {psi.size} samples and the linear model 3 parameters: no residual is left "
                         "to measure the noise by, so no standard error could be given; a record needs at least 4 "
                         "samples (and a useful standard error many more)")
    warnings = []
    uniform = np.allclose(np.diff(t), t[1] if t.size > 1 else 0.0, rtol=v.UNIFORM_TOLERANCE, atol=0.0)
    if method == "cofactor":
        if not uniform:
            raise ValueError("the cofactor route (the paper's closed-form sums (8)) needs a uniform step; these "
                             "time stamps are not uniform (jitter or gaps): use method='lsq', the same estimator on any stamps")
        from ..estimators.cofactor import fit_lsq_cofactor

        est = fit_lsq_cofactor(psi, float(t[1]), omega)
        notes.append("the cofactor route is least squares solved in closed form (the paper's sums (8)): the same "
                     "estimator as method 'lsq', so its R and standard error are lsq's to rounding, not a second opinion")
    else:
        est = fit_lsq(psi, omega=omega, t=t)
        if method == "kalman":
            notes.append("the static Kalman filter of the paper is least squares computed recursively (chapter 4): "
                         "its R and standard error are those of method 'lsq'")
    op = stamped_operator(t, omega)                      # the estimator as a linear map: x = W psi
    r = psi - est.fitted(t)
    dof = psi.size - 3
    if noise == "white":
        model = NoiseModel("white", sd=math.sqrt(float(r @ r) / dof))
    else:
        model, _ = estimate_noise(r, t, dof=dof, design=op.design(), kinds=_kinds(noise))
    # the standard error of R-hat = W_0 psi under the noise model: sqrt(W_0 Sigma W_0^T), with Sigma W_0^T
    # applied in O(n) (a dense n x n covariance took 2.4 GB at 12,000 samples)
    w0 = op.weights[0]
    se = op.standard_error(noise_sd=model.sd) if model.kind == "white" else \
        math.sqrt(max(float(w0 @ model.covariance_times(t, w0)), 0.0))
    # A's and beta's from the covariance of (Ac, As) under the same noise model, W_1:3 Sigma W_1:3^T, by the
    # delta method (:func:`gyrograv.lsq.amplitude_phase_standard_errors`)
    w = op.weights[1:3]
    C = model.sd * model.sd * (w @ w.T) if model.kind == "white" else w @ model.covariance_times(t, w).T
    se_A, se_beta = amplitude_phase_standard_errors(est.Ac, est.As, 0.5 * (C + C.T))
    whiten = model.whitener(t)
    d = _residual_diagnostics(r if whiten is None else whiten(r))
    warnings += d.warnings
    if check_bias:
        warnings += _bias_check(psi, t, epoch, period, noise, rejected, est.R)
    T = float(t[-1])
    return Fit(method=method, R=float(est.R), standard_error=se, converged=True, noise_model=model.describe(),
               parameters={"R": float(est.R), "A": float(est.amplitude), "beta": float(est.phase)},
               standard_errors={"R": se, "A": float(se_A), "beta": float(se_beta)}, n=int(psi.size), rejected=rejected,
               observation_time=T, periods=T / period, residual_rms=d.rms,
               lag1_autocorrelation=d.lag1_autocorrelation, whiteness_p_value=d.whiteness_p_value,
               warnings=tuple(warnings), notes=tuple(notes), epoch=epoch, _curve=est.fitted)


def _bias_check(psi, t, epoch, period, noise, rejected, R_linear) -> list:
    """The misfit that biases the linear model: the warning where the joint fit of the same record puts R more
    than three of its standard errors away, or where that fit could not be made (never silent)."""
    try:
        joint = _joint_result(psi, t, epoch, period, "auto", noise, rejected, [])
    except ValueError as exc:
        return [f"the bias check could not be made: the joint fit of this record was refused ({exc})"]
    if not (joint.converged and math.isfinite(joint.standard_error)):
        return ["the bias check could not be made: the joint fit of this record did not converge, so the linear "
                "model's misfit on it is unknown"]
    # The joint model contains the linear one; if the linear one were right, the two estimates would differ
    # by at most about the joint fit's standard error (the difference of an estimator and a more efficient
    # one has the variance of their difference, here at most Var(joint)): three of them flag a misfit.
    gap = R_linear - joint.R
    if abs(gap) <= 3 * joint.standard_error:
        return []
    periods = float(t[-1]) / period
    whole = abs(periods - round(periods)) < 0.15 and joint.parameters["xi"] > 2 * joint.standard_errors["xi"]
    return [f"the linear model is biased on this record: its R differs from the joint fit's by "
            f"{gap / ARCSEC:.3g}'' ({abs(gap) / joint.standard_error:.1f} standard errors of the joint fit), which "
            "its own standard error does not include" + ("; the record spans a whole number of periods and the "
                                                          "oscillation is damped, where the paper's linear model is worst"
                                                          if whole else "") + "; use method='joint'"]


def _classical_result(psi, t, epoch, period, method, rejected, notes):
    from scipy.special import stdtr  # Student's t distribution function (scipy.stats is slow to import)

    from ..estimators.classical import fit_transit, fit_turning_points

    fit = (fit_turning_points if method == "turning-points" else fit_transit)(psi, t=t, reject_spikes=False)
    warnings = []
    dof = getattr(fit, "dof", len(fit.parts) - 1)
    if dof < 1 or not math.isfinite(fit.standard_error):
        warnings.append("no standard error: too few parts to measure their scatter")
        se = math.nan
    else:
        se = float(fit.standard_error)
        coverage = 2 * stdtr(dof, 2.0) - 1
        if dof < 10:
            warnings.append(f"the standard error rests on {len(fit.parts)} parts ({dof} degrees of freedom): "
                            f"+/-2 SE covers the truth with probability {coverage:.0%}, not 95 %")
    warnings += _classical_bias_warning(psi, t, epoch, period, method, fit.R, se)
    T = float(t[-1])
    what = "Schuler means" if method == "turning-points" else "per-period transit values"
    origin = epoch + float(t[0])  # the classical routines count time from the first sample they get
    marks = {"readings": (origin + fit.readings_t, fit.readings.copy()),
             "readings_label": "turning points" if method == "turning-points" else "zero crossings",
             "parts": (origin + fit.part_times, fit.parts.copy()), "parts_label": what}
    return Fit(method=method, R=float(fit.R), standard_error=se, converged=True,
               noise_model=f"scatter of the {what} (independent reading errors)",
               parameters={"R": float(fit.R)}, standard_errors={"R": se}, n=int(psi.size), rejected=rejected,
               observation_time=T, periods=T / period if period else math.nan, residual_rms=math.nan,
               lag1_autocorrelation=math.nan, whiteness_p_value=math.nan, warnings=tuple(warnings),
               notes=tuple(notes), epoch=epoch, marks=marks, _curve=None)


def _classical_bias_warning(psi, t, epoch, period, method, R, se):
    """The warning the linear methods give, for the classical ones: their bias on the joint fit's noiseless
    curve of this record (:func:`gyrograv.classical.model_bias`), when above DAMPING_BIAS_LEVEL standard errors."""
    from ..estimators.classical import DAMPING_BIAS_LEVEL, model_bias

    guess = period or crossing_period(psi, t)
    if guess is None or not math.isfinite(se):
        return []
    try:
        joint = _joint_result(psi, t, epoch, guess, "auto", "white", 0, [])
    except ValueError:
        return []
    if not joint.converged or "xi" not in joint.parameters:
        return []
    bias = model_bias(method, joint.fitted(t + epoch), t, joint.R)
    if not (math.isfinite(bias) and abs(bias) > DAMPING_BIAS_LEVEL * se):
        return []
    delta = joint.parameters["xi"] * joint.parameters["period"]
    return [f"the {method} method is biased on this record: the oscillation is damped ({-math.expm1(-delta):.1%} of "
            f"the amplitude per period) and the method assumes a constant swing; on the joint fit's model of the "
            f"record it is off by {bias / ARCSEC:.3g}'' ({abs(bias) / se:.1f} standard errors), which its standard "
            "error does not include; use method='joint'"]
