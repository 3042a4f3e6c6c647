"""Choosing the signal and the noise model of a recording together, and the model uncertainty.

The default route (:func:`gyrograv.recording.fit_recording`, method ``"joint"``) fits every
candidate signal model (with or without the settling transient D exp(-t/tau), with or without a
drift of the zero R + r t, or a curving zero R + r t + r2 t^2 + r3 t^3) under every candidate noise model of :mod:`gyrograv.noise`, scores each
pair by the BIC of signal and noise model together, and reports the best one's R, or the
BIC-weighted average where close rivals disagree (:func:`model_average`). :func:`select` does
that on a checked record and returns a :class:`Selection`; :mod:`gyrograv.recording` turns it into
a :class:`gyrograv.recording.Fit`, with the checks and warnings of :mod:`gyrograv.recordings.diagnostics`.

The rules, each where it is applied below:

- the transient, the drift and the curving zero (a cubic, :data:`CURVING`) are candidates only on records of
  at least :data:`MIN_PERIODS_DISTURBANCE` periods, a transient with a drift only when asked for, and the
  curving zero only where the drift is weighed by the criterion (``drift="auto"``);
- the transient's time constant is at most :data:`LONGEST_TAU` record lengths (a slower
  "transient" is a drift, and its asymptote is not determined by the record);
- a swing whose third harmonic exceeds :data:`LINEAR_SWING_FRACTION` of the SE of R is fitted with
  the first-order Lindstedt solution;
- the two-component noise models are tried only when no one-component description leaves white
  residuals (Ljung-Box p >= :data:`ADEQUATE_P`); the random walk is always a candidate of the
  signal model without the transient;
- a zero that moves from the first sample (the walk, or the drift under two-component noise) needs
  a BIC margin of :data:`gyrograv.noise.WALK_EVIDENCE`, the curving zero one of :data:`CURVING_EVIDENCE`,
  and the curving zero is fitted under the one-component noise models only; where such a zero ties with
  a stationary best without its margin (:data:`MOVING_ZERO_TIE`), or the linear drift under AR(1) noise
  with the best without a drift (:data:`DRIFT_TIE`), or the curving zero within its margin of a chosen
  linear drift and :data:`CURVING_SHIFT` SEs from its R, the SE covers both models' intervals;
- where the whitened residuals fail the whiteness test, the SE is the larger of the model's and the
  HAC sandwich's (:func:`gyrograv.noise.hac_standard_error`);
- a rival of BIC weight >= :data:`MODEL_WEIGHT` that disagrees on R by more than the two SEs makes R
  the models' average; by more than twice that, a warning names both; a drift chosen under
  coloured noise where a settling transient puts R more than twice the two SEs away is warned of; a
  settling transient where the curving zero, within half its margin, does so is warned of, and the SE
  covers both models' intervals (a warning that the record cannot tell which R is meant, beside an
  error bar that covers one of them, would leave the number's interval wrong).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..estimators.joint.nonlinear import _TAU_AT_BOUND, fit_joint_checked
from ..estimators.joint.results import JointEstimate, Start
from ..model.motion import signal_jacobian
from .noise import (KINDS, WALK_EVIDENCE, WHITE, NoiseModel, _fit_rw_white, criteria, estimate_noise_checked,
                    hac_standard_error)
from ..units import ARCSEC

__all__ = ["Selection", "Candidate", "select", "model_average", "warm_starts", "LONGEST_TAU", "MODEL_WEIGHT", "CURVING",
           "CURVING_EVIDENCE", "CURVING_SHIFT", "DRIFT_TIE", "MOVING_ZERO_TIE",
           "ADEQUATE_P", "MIN_PERIODS_DISTURBANCE", "SOLVER_TOLERANCE", "LINEAR_SWING_FRACTION"]

CURVING = 3
"""The degree of the curving zero's polynomial, R + r t + r2 t^2 + r3 t^3: the signal model the default route
weighs beside the linear drift for a zero that wanders slowly. A cubic, not a quadratic: R is the zero at the
first sample, an end of the record, where a polynomial's error is largest. A sinusoidal wander of period at
least 1.8 record lengths (chapter 7's, 6-10 T0 over 3.25 T0) leaves a quadratic's fit off at the first sample
by up to 27 % of its amplitude (2 of its SE at 3'' over 2'' white noise), a cubic's by under 7 %."""

CURVING_EVIDENCE = 10.0
"""BIC margin by which the curving zero must beat the other signal models to be chosen: 'very strong'
evidence on the scale of Kass & Raftery (1995). It is outside the instrument's own model, and its cubic
follows a settling transient's decay from the transient's first level, so that R (the zero at the first
sample) lands a transient's size D from its asymptote: with the random walk's margin of 6 it won one of
chapter 7's 200 transient records (R 2'' off after the average, against a bound of 0.08''). It is fitted
under the one-component noise models only (white, AR(1)): a two-component model's slow part already
describes a slowly moving zero, and a cubic on AR(1) plus white noise outscored a 30'' transient."""

DRIFT_TIE = 2.0 * math.log(9.0)
"""BIC difference (4.39) under which the linear drift under AR(1) noise counts as tied with a better-scoring
stationary model (no transient, no drift): the drift keeps a BIC weight of at least 10 % against it (odds of
1 to 9 or better, under equal priors). A drift of a few arcseconds over a record and the slow part of AR(1)
noise trade off, and the two define R differently (the zero at the first sample, a mean level); where they
tie, the SE covers both models' intervals (:func:`_moving_zero`). Chapter 7b's drift on AR(1): the stationary
model beat the drift by 2-8 on most of the records it missed, R there half the drift off. The price is paid
on stationary AR(1) records, where the tie widens the SE several times on about one in ten; a tie of 6 would
widen it on more than a quarter."""

CURVING_SHIFT = 3.0
"""How far, in the reported standard errors of R, a curving zero the record cannot rule out must put R from a
chosen linear drift's for the SE to be widened to cover it (:func:`_curvature`)."""

MIN_PERIODS_DISTURBANCE = 2.0
"""Shortest record, in periods, on which the settling transient D e^{-t/tau} is fitted: over one
period its decay and the oscillation's damping trade off, and fits converge to false minima
with standard errors far below the Cramer-Rao bound at the truth."""

SOLVER_TOLERANCE = 1e-10
"""xtol, ftol and gtol of the joint fits here: R within 1e-5 of a standard error of the tightest
solution (tests/test_recording.py), in about a third of the solver's evaluations."""

LONGEST_TAU = 1.0 / 3.0
"""Longest time constant of the settling transient the default route fits, in record lengths: a
"transient" slower than this decays by less than e^-1 over the record and is, to the record, a
drift of the zero (the drift model R + r t describes it with one parameter fewer); its fit is then
not kept, so that no asymptote the record cannot determine is reported."""

MODEL_WEIGHT = 0.05
"""BIC weight at or above which a rival candidate model that disagrees with the best on R by more
than their standard errors (their sum: the two +/-1 SE intervals do not overlap) makes R the models'
BIC-weighted average; by more than twice their sum, a warning names both (for two nested models that
both hold, under 1 % of records)."""

MOVING_ZERO_TIE = 2.0
"""BIC difference, without the moving zero's WALK_EVIDENCE margin, under which a candidate whose zero
moves from the first sample counts as tied with a better-scoring stationary one (2: "not worth more
than a bare mention", Kass & Raftery 1995); the SE then covers both (:func:`select`)."""

ADEQUATE_P = 0.05
"""Ljung-Box p-value of the whitened residuals at or above which the best one-component noise model
(white or AR(1)) is taken as adequate and the two-component models are not tried."""

LINEAR_SWING_FRACTION = 0.5
"""The small-oscillation model is used while the pendulum's third harmonic A^3/192 (chapter 2) is
at most this fraction of R's standard error (at 2'' noise over 3.5 periods of 1 s samples, up to a
swing of about 2.4 degrees); above it the joint fit takes the first-order Lindstedt solution
(the harmonic, and the phase bent by the frequency that rises as the swing decays), and a result
warns where the next order, a fifth harmonic of about A^5/20480, exceeds that fraction of the SE
(from about 30 degrees at 2'' noise)."""


@dataclass(frozen=True)
class Candidate:
    """One signal x noise model the criterion weighed.

    Attributes
    ----------
    key : tuple
        (transient, drift): whether the signal model has the settling transient (bool), and the degree of
        its zero's polynomial (False none, True a linear drift, :data:`CURVING` the curving zero).
    fit : JointEstimate
        The joint fit under this noise model (generalised least squares where it is coloured).
    model : NoiseModel
        The noise model.
    bic : float
        The BIC of signal and noise model together (with the margin a moving zero needs).
    p : float
        The Ljung-Box p-value of the whitened residuals.
    R, se : float
        R and its standard error (the larger of the model's and the HAC sandwich's, ``hac``).
    hac : bool
        Whether the HAC sandwich set the standard error.

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> from gyrograv.recordings.selection import select
    >>> t = np.arange(0.0, 1470.0, 1.0)
    >>> psi = gg.simulate(t, R=1e-4, A=0.02, beta=0.5, omega0=2 * np.pi / 420, xi=2e-5, noise_sd=1e-5,
    ...                   rng=np.random.default_rng(1))
    >>> best = select(psi, t, 2 * np.pi / 424).candidates[0]
    >>> best.name, best.model.kind
    ('no transient', 'white')
    """

    key: tuple
    fit: JointEstimate
    model: NoiseModel
    bic: float
    p: float
    R: float
    se: float
    hac: bool

    @property
    def name(self) -> str:
        """The signal model in words."""
        return _signal_name(self.key)


@dataclass(frozen=True)
class Selection:
    """What :func:`select` chose.

    Attributes
    ----------
    fit : JointEstimate
        The best candidate's joint fit.
    model : NoiseModel
        Its noise model, with the scale of the fit's whitened residuals.
    whitened : ndarray
        The fit's residuals whitened under ``model``.
    R, standard_error : float
        The reported R and its standard error: the best candidate's, or the BIC-weighted average
        over the candidates where a close rival disagrees (:func:`model_average`).
    candidates : tuple of Candidate
        Every candidate weighed, best first (empty where no joint fit converged).
    notes, warnings : tuple of str
        What the choice says about itself.

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> from gyrograv.recordings.selection import select
    >>> t = np.arange(0.0, 1470.0, 1.0)
    >>> psi = gg.simulate(t, R=1e-4, A=0.02, beta=0.5, omega0=2 * np.pi / 420, xi=2e-5, noise_sd=1e-5,
    ...                   rng=np.random.default_rng(1))
    >>> s = select(psi, t, 2 * np.pi / 424)
    >>> len(s.candidates) >= 2, s.warnings
    (True, ())
    """

    fit: JointEstimate
    model: NoiseModel
    whitened: np.ndarray
    R: float
    standard_error: float
    candidates: tuple
    notes: tuple
    warnings: tuple


def _signal_name(key) -> str:
    """A signal model (transient, drift) in words."""
    transient, drift = key
    return {(False, False): "no transient", (True, False): "transient D exp(-t/tau)",
            (False, True): "drift R + r t", (True, True): "transient and drift",
            (False, CURVING): "curving zero R + r t + r2 t^2 + r3 t^3"}[key]


def _design(t, j: JointEstimate, model: NoiseModel = WHITE) -> np.ndarray:
    """The Jacobian with which the noise criteria weigh a fit's residuals (the restricted likelihood of
    :func:`gyrograv.noise.estimate_noise`, the HAC sandwich), whitened as the fit was under ``model``: the
    fit's own (``j.jacobian``, from its one evaluation at the solution). For a large swing, whose fit has
    the Lindstedt terms, the Jacobian of the small-oscillation signal (with the drift's column where it has
    one), as these criteria have always taken it there."""
    if "H3s" not in j.names:
        return j.jacobian
    disturbance = math.isfinite(j.tau)
    case = "frequency_damping_disturbance_unknown" if disturbance else "frequency_and_damping_unknown"
    J = signal_jacobian(t, R=j.R, A=j.A, beta=j.beta, omega=j.omega, xi=j.xi, D=j.D,
                        tau=j.tau if disturbance else math.inf, case=case)
    J = np.column_stack([J] + [t**k for k, name in enumerate(("r", "r2", "r3"), 1) if name in j.names])
    whiten = model.whitener(t)
    return J if whiten is None else whiten(J.T).T


def warm_starts(start, T: float) -> dict:
    """:class:`gyrograv.joint.Start` values for each signal model (keyed (transient, drift)), from a converged
    fit of a record of the same motion (anything with a ``parameters`` dict of omega, xi and, where it has the
    transient, tau: a :class:`gyrograv.recording.Fit`): its frequency and damping, and its time constant (or
    T/3) held inside :data:`LONGEST_TAU`.

    Parameters
    ----------
    start : Fit
        The converged fit (checked by the caller).
    T : float
        The record's length, s.

    Returns
    -------
    dict
        (transient, drift) -> :class:`gyrograv.estimators.joint.Start`.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from gyrograv.recordings.selection import warm_starts
    >>> starts = warm_starts(SimpleNamespace(parameters={"omega": 0.015, "xi": 2e-5, "tau": 2000.0}), 1470.0)
    >>> starts[(True, False)].tau, starts[(False, False)].tau
    (441.0, inf)
    """
    p = start.parameters
    tau = min(p.get("tau", T / 3), 0.9 * LONGEST_TAU * T)
    plain, slow = Start(p["omega"], p["xi"]), Start(p["omega"], p["xi"], tau)
    return {(False, False): plain, (True, False): slow, (False, True): plain, (True, True): slow, (False, CURVING): plain}


def candidate_keys(disturbance, drift, periods: float):
    """The signal models (transient, drift) to try, and the notes that say why some were not.

    Parameters
    ----------
    disturbance, drift : "auto", True or False
        As :func:`select` ("auto" drift: the linear drift and the curving zero of degree :data:`CURVING`).
    periods : float
        The record's length in told periods.

    Returns
    -------
    keys : list of tuple of bool
    notes : list of str

    Examples
    --------
    >>> from gyrograv.recordings.selection import candidate_keys
    >>> candidate_keys("auto", "auto", 3.5)
    ([(False, False), (False, True), (True, False), (False, 3)], [])
    """
    notes = []
    long_enough = periods >= MIN_PERIODS_DISTURBANCE
    transients = [True] if disturbance is True else [False] if disturbance is False else \
        ([False, True] if long_enough else [False])
    drifts = [True] if drift is True else [False] if drift is False else ([False, True] if long_enough else [False])
    if not long_enough and "auto" in (disturbance, drift):
        notes.append(f"the disturbance D exp(-t/tau) was not tried, nor the drift r t: the record spans {periods:.2g} "
                     f"periods, fewer than the {MIN_PERIODS_DISTURBANCE:g} they need")
    keys = [(d, r) for d in transients for r in drifts
            if not (d and r and disturbance == "auto" and drift == "auto")]  # both at once only when asked for
    if drift == "auto" and long_enough and disturbance is not True:
        keys.append((False, CURVING))   # the curving zero, weighed where the drift is
    return keys, notes


def kinds(noise) -> tuple:
    """The noise models a ``noise=`` argument allows: "auto" all of them, else exactly the one named.

    Parameters
    ----------
    noise : str
        "auto" or a name of :data:`gyrograv.recordings.noise.KINDS`.

    Returns
    -------
    tuple of str

    Examples
    --------
    >>> from gyrograv.recordings.selection import kinds
    >>> kinds("ar1"), len(kinds("auto"))
    (('ar1',), 4)
    """
    return KINDS if noise == "auto" else (noise,)


class _Fitter:
    """The joint fits of one record: one signal model under one whitening map, warm-started where it can be."""

    def __init__(self, psi, t, omega):
        self.psi, self.t, self.omega = psi, t, omega
        self.n = psi.size
        self.harmonic, self.chirp = False, None   # the pendulum's nonlinearity, where the swing needs it

    def fit(self, key, whiten, start) -> JointEstimate:
        # the record is checked (select's caller): the joint fits go to the kernel, which checks nothing again
        common = dict(disturbance=key[0], drift=key[1], whiten=whiten, tolerance=SOLVER_TOLERANCE,
                      longest_tau=LONGEST_TAU, harmonic=self.harmonic, chirp=self.chirp)
        j = fit_joint_checked(self.psi, self.t, self.omega, start=start, **common) if start is not None else None
        if j is None or not j.converged:
            j = fit_joint_checked(self.psi, self.t, self.omega, **common)
        return j

    def noise_refit(self, key, j, allowed, walk):
        """The fit of one signal model under the noise chosen among ``allowed`` from its white fit's residuals
        (feasible GLS in two steps), or under the walk plus white noise with ``walk``; None where it fails."""
        # j is a fit under white noise: its residuals and its Jacobian as they are
        if walk:
            model, _ = _fit_rw_white(j.residuals, self.t, _design(self.t, j))
            whiten = model.whitener(self.t)
        elif allowed != ("white",):
            model, evidence = estimate_noise_checked(j.residuals, self.t, dof=self.n - len(j.names),
                                                     design=_design(self.t, j), kinds=allowed)
            if model.kind == "white":
                return (None, None) if j.message.startswith("at the bound") else (j, WHITE)
            whiten = evidence["whitener"]   # model.whitener(t), as the estimate built it
        else:
            return (None, None) if j.message.startswith("at the bound") else (j, WHITE)
        j = self.fit(key, whiten, j)
        return (j, model) if j.converged else (None, None)

    def candidate(self, key, j, allowed, walk=False) -> Candidate | None:
        """A candidate of one signal model under the noise chosen among ``allowed`` (with ``walk``: under the random
        walk plus white noise, whatever its evidence)."""
        j, model = self.noise_refit(key, j, allowed, walk)
        if j is None:
            return None
        t, raw, w = self.t, j.residuals, j.whitened   # the fit's residuals, and whitened under its noise model
        score, p = criteria(raw, w, t, model, len(j.names))
        se = model_se = float(j.standard_errors["R"])
        if math.isfinite(p) and p < ADEQUATE_P:
            # the whitened residuals are not white: the model's standard error may be too small, and the
            # HAC sandwich on them (gyrograv.noise.hac_standard_error) is taken where it is larger
            se = max(se, hac_standard_error(w, _design(t, j, model)))
        # A zero that moves from the first sample needs WALK_EVIDENCE more than the rest: the walk (as in
        # gyrograv.noise: a settling transient on AR(1) noise reads as the first steps of a walk), and the drift
        # under a two-component noise model, whose slow part already describes a slowly moving zero (there a
        # settling transient on coloured noise reads as a drift, and R as the transient's starting level), and
        # the curving zero, whose cubic follows a settling transient's decay from its first level (_moves)
        score = score + _margin(key, model.kind)
        return Candidate(key=key, fit=j, model=model, bic=score, p=p, R=float(j.R), se=se, hac=se > model_se)


def _white_fits(fitter, keys, starts) -> dict:
    """Each signal model's fit under white noise (the start of its fits under coloured noise)."""
    fits = {}
    for key in keys:
        j = fitter.fit(key, None, starts.get(key) if starts else None)
        if j.converged:
            fits[key] = j
        elif key[0] and j.message == _TAU_AT_BOUND and np.all(np.isfinite([j.R, j.A, j.omega, j.xi, j.D, j.tau])):
            # Under white noise a transient on coloured noise can run to the longest tau (its slow noise
            # pulls tau out): no candidate under white noise, but the start of its fits under coloured noise
            fits[key] = dataclasses.replace(j, converged=True, message="at the bound of tau under white noise")
    return fits


def _large_swing(fitter, white_fits, notes) -> dict:
    """Where the swing needs the pendulum's nonlinearity (its third harmonic over LINEAR_SWING_FRACTION of the
    SE of R), the white fits again with the first-order Lindstedt solution; else the white fits."""
    plain = white_fits.get((False, False)) or next(iter(white_fits.values()), None)
    if plain is None or not plain.A**3 / 192.0 > LINEAR_SWING_FRACTION * plain.standard_error:
        return white_fits
    # A large swing: the small-oscillation model's misfit (the third harmonic A^3/192 and the frequency
    # that rises as the swing decays) is fitted, from the first fit's amplitude, frequency and damping
    fitter.harmonic, fitter.chirp = True, (-plain.omega * plain.A**2 / 16.0, plain.xi)
    notes.append(f"the swing of {math.degrees(plain.A):.3g} degrees needs the pendulum's nonlinearity "
                 f"(its third harmonic A^3/192 = {plain.A**3 / 192.0 / ARCSEC:.3g}'' exceeds "
                 f"{LINEAR_SWING_FRACTION:g} SE of R): fitted with the first-order Lindstedt solution, "
                 "its third harmonic and its phase bent as the decaying swing speeds up")
    refits = {key: fitter.fit(key, None, j) for key, j in white_fits.items()}
    return {key: j for key, j in refits.items() if j.converged}


def _candidates(fitter, white_fits, noise) -> list:
    """Every candidate signal x noise model, best first, one per (signal model, noise model)."""
    allowed = kinds(noise)
    one = tuple(k for k in allowed if k in ("white", "ar1")) if noise == "auto" else allowed
    options = [o for o in (fitter.candidate(d, j, one) for d, j in white_fits.items()
                           if d[1] != CURVING or set(one) <= {"white", "ar1"}) if o is not None]
    # The two-component noise models (a two-parameter search each) only when no signal model's best
    # one-component description leaves white residuals (Ljung-Box p >= ADEQUATE_P): then for every
    # signal model, since a walk can stand in for a transient and the criterion must compare them.
    if noise == "auto" and (not options or min(options, key=lambda o: o.bic).p < ADEQUATE_P):
        options += [o for o in (fitter.candidate(d, j, allowed) for d, j in white_fits.items() if d[1] != CURVING)
                    if o is not None]
    # A wandering zero that the residuals' whiteness test does not see (a slow curve under the noise) is
    # what the walk describes, with R as the zero at the first sample: the walk is always a candidate
    # of the signal model without the transient, so that the criterion weighs it against a drift.
    if noise == "auto" and "rw+white" in allowed and (False, False) in white_fits \
            and not any(o.key == (False, False) and o.model.kind == "rw+white" for o in options):
        walk = fitter.candidate((False, False), white_fits[(False, False)], allowed, walk=True)
        options += [walk] if walk is not None else []
    options.sort(key=lambda o: o.bic)
    seen, unique = set(), []
    for o in options:  # one candidate per (signal model, noise model): the best-scoring fit of it
        if (o.key, o.model.kind) not in seen:
            seen.add((o.key, o.model.kind))
            unique.append(o)
    return unique


def _choice_notes(options, keys, disturbance) -> list:
    """What the notes say of the signal models tried and of the one chosen."""
    best, notes = options[0], []
    if len(keys) > 1:
        tried = [_signal_name(k) for k in keys]
        dropped = [_signal_name(k) for k in keys if not any(o.key == k for o in options)]
        notes.append(f"signal models tried: {', '.join(tried)}" + (
            f" ({', '.join(dropped)}: not supported by this record, whose fit did not settle or whose tau ran to "
            f"the longest the record can tell from a drift, {LONGEST_TAU:g} record length)" if dropped else "")
            + f"; the best by the BIC of signal and noise model together: {best.name}")
        other = [o for o in options if o.key[0] != best.key[0]]
        if disturbance == "auto" and other:
            notes.append(f"disturbance D exp(-t/tau) {'kept' if best.key[0] else 'not kept'}: the BIC of signal and "
                         f"noise model together is lower by {other[0].bic - best.bic:.3g} "
                         f"{'with' if best.key[0] else 'without'} it")
    if best.key[1] == CURVING:
        notes.append("R is the zero at the first sample (the model's curving zero R + r (t - t0) + r2 (t - t0)^2 + "
                     "r3 (t - t0)^3 has no other level a record can define)")
    elif best.key[1]:
        notes.append("R is the zero at the first sample (the model's drift R + r (t - t0) has no other level a record "
                     "can define)")
    elif best.key[0]:
        notes.append("R is the asymptote of the transient D exp(-t/tau), which the record determines: tau is at most "
                     f"{LONGEST_TAU:g} record length")
    return notes


def _model_uncertainty(options):
    """R and its SE with the model uncertainty (the rule): BIC weights over the candidates; where a rival of
    weight >= MODEL_WEIGHT disagrees with the best on R by more than their standard errors together, R and its
    SE are the BIC-weighted average with the spread between the models added (:func:`model_average`); by more
    than twice that, a warning also names both. Where the candidates agree within their errors, the best one's
    R and SE are reported (averaging them then only mixes in the less precise models' noise).
    Returns (R, SE, notes, warnings)."""
    best = options[0]
    bics, values, ses = [o.bic for o in options], [o.R for o in options], [o.se for o in options]
    _, _, weights = model_average(bics, values, ses)
    rivals = [(o, w) for o, w in zip(options[1:], weights[1:])
              if w >= MODEL_WEIGHT and abs(o.R - best.R) > o.se + best.se]
    if not rivals:
        se, notes, warnings = _moving_zero(options, best.R, best.se)
        se, more_notes = _curvature(options, best.R, se)
        return best.R, se, notes + more_notes, warnings
    R, standard_error, _ = model_average(bics, values, ses)
    o, w = max(rivals, key=lambda x: x[1])
    warnings = []
    if abs(o.R - best.R) > 2 * (o.se + best.se):
        warnings.append(
            f"two models fit this record almost equally well but disagree on R: {best.name} with "
            f"{best.model.kind} noise gives {best.R / ARCSEC:.4g}'' +/- {best.se / ARCSEC:.2g}'' (BIC weight "
            f"{weights[0]:.2f}), {o.name} with {o.model.kind} noise {o.R / ARCSEC:.4g}'' +/- "
            f"{o.se / ARCSEC:.2g}'' (weight {w:.2f}); R and its standard error are their BIC-weighted average "
            "with the spread between them added")
    notes = [f"R is the BIC-weighted average over {len(options)} candidate signal x noise models "
             f"(weight {weights[0]:.2f} on the best): a rival of weight {w:.2f} ({o.name}, "
             f"{o.model.kind} noise) disagrees on R by more than their standard errors; the spread between "
             "them is added to the variance"]
    standard_error, more_notes, more_warnings = _moving_zero(options, R, standard_error)
    standard_error, curving_notes = _curvature(options, R, standard_error)
    return R, standard_error, notes + more_notes + curving_notes, warnings + more_warnings


def _moving_zero(options, R: float, se: float):
    """R's SE, widened where a moving zero was kept out only by its margin, or a drift under AR(1) noise only by
    less than DRIFT_TIE: (SE, notes, warnings).

    A zero that moves from the first sample (the walk, the drift under two-component noise) must beat the
    rest by WALK_EVIDENCE (a prior against it, for the opposite mistake's sake). Where such a candidate
    would have scored within MOVING_ZERO_TIE of the best without that margin, the record does not
    decide between them, and their R differ in meaning (the zero at the first sample against a mean
    level); where the best has no settling transient (which describes the start itself), the reported
    interval about R (the best's, or the models' average) is then widened to cover
    the tied candidates' +/-1 SE intervals and the best's, its half-width the SE, and a note names the
    rival. Chapter 7's drifting zero: 3 of 200 records more than 5 SE off without a warning were such
    (the walk's R within its own SE of the truth).
    """
    best = options[0]
    stationary = best.key == (False, False)   # a drift is tied with the model without one (DRIFT_TIE)
    tied = [o for o in options[1:] if (_slow(o) and o.bic - _margin(o.key, o.model.kind) - best.bic < MOVING_ZERO_TIE
                                       or stationary and _coloured_drift(o) and o.bic - best.bic < DRIFT_TIE)
            and math.isfinite(o.se)]
    if not tied or _slow(best) or best.key[0] or not math.isfinite(se):
        # a best model with the settling transient describes the start itself: a walk tied with it is the
        # confusion the margin is for (a transient on AR(1) noise read as the first steps of a walk), and
        # covering the walk's R there would widen the SE by the transient's D, 20-40'' in chapter 7
        return se, [], []
    wide = _covering(R, se, [best] + tied)
    if wide <= se:
        return se, [], []
    o = min(tied, key=lambda o: o.bic)
    margin = _margin(o.key, o.model.kind)
    notes = [f"a drift of the zero under {o.model.kind} noise (R the zero at the first sample, {o.R / ARCSEC:.4g}'' "
             f"+/- {o.se / ARCSEC:.2g}'') scores within {DRIFT_TIE:g} of the best on the BIC ({o.bic - best.bic:+.2g}): "
             "the standard error is widened to cover both models' intervals, as the record cannot tell a drift from "
             "the slow part of its coloured noise"] if not _slow(o) else [f"a zero that moves from the first sample ({o.name}, {o.model.kind} noise: R {o.R / ARCSEC:.4g}'' +/- "
             f"{o.se / ARCSEC:.2g}'') fits about as well as the best once its margin of {margin:g} is set aside "
             f"(BIC {o.bic - margin - best.bic:+.2g}): the standard error is widened to cover both models' "
             "intervals, as the record cannot tell a moving zero from a stationary wander"]
    warnings = []
    if abs(o.R - best.R) > 2 * (o.se + best.se):
        warnings.append(f"a zero moving from the first sample ({o.name}, {o.model.kind} noise) and the best model "
                        f"({best.name}, {best.model.kind} noise) fit about equally well but put R at "
                        f"{o.R / ARCSEC:.4g}'' and {best.R / ARCSEC:.4g}''; the standard error covers both")
    return wide, notes, warnings


def _curvature(options, R: float, se: float):
    """R's SE, widened where the linear drift was chosen and a curvature of the zero that the record cannot rule
    out moves R: (SE, notes).

    The curving zero needs a margin of CURVING_EVIDENCE; where, that margin set aside, it scores within
    CURVING_EVIDENCE of a chosen drift R + r t (no transient) and puts R, the zero at the first sample, more than
    CURVING_SHIFT of the reported standard errors away, the record cannot rule out a curvature too small for the
    criterion to pay for yet large enough to move the line's end, and the interval about R is widened to cover
    the curving zero's +/-1 SE interval (as :func:`_moving_zero` does for a tied moving zero). Chapter 7b's slow
    wander: the drift won 59 of 200 records and missed 25 of them, most by 3-5 of its SE; the curving zero covered
    nearly all of those. On its linear drift, where the drift is right, the rule widens about one record in 20.
    """
    best = options[0]
    if best.key != (False, True) or not math.isfinite(se):
        return se, []
    raw = best.bic - _margin(best.key, best.model.kind)
    tied = [o for o in options[1:] if o.key[1] == CURVING and math.isfinite(o.se)
            and o.bic - _margin(o.key, o.model.kind) - raw < CURVING_EVIDENCE and abs(o.R - R) > CURVING_SHIFT * se]
    if not tied:
        return se, []
    o = min(tied, key=lambda o: o.bic)
    wide = _covering(R, se, [o])
    return wide, [f"a curving zero ({o.model.kind} noise: R {o.R / ARCSEC:.4g}'' +/- {o.se / ARCSEC:.2g}'') scores within "
                  f"{CURVING_EVIDENCE:g} of the drift once its margin is set aside (BIC "
                  f"{o.bic - _margin(o.key, o.model.kind) - raw:+.2g}) and puts R, the zero at the first sample, "
                  f"{abs(o.R - R) / se:.2g} standard errors away: the standard error is widened to cover both models' "
                  "intervals, as the record cannot rule out a curvature that moves its first sample"]


def _covering(R: float, se: float, candidates) -> float:
    """The half-width about R of the interval that covers R +/- se and each candidate's R +/- its SE."""
    lo = min([R - se] + [o.R - o.se for o in candidates])
    hi = max([R + se] + [o.R + o.se for o in candidates])
    return max(se, R - lo, hi - R)


def _coloured_drift(o) -> bool:
    """Whether a candidate is the linear drift under the AR(1) noise model (whose slow part trades off with a drift)."""
    return o.key == (False, True) and o.model.kind == "ar1"


def _slow(o) -> bool:
    """Whether a candidate's zero moves from the first sample (its BIC carries the WALK_EVIDENCE margin)."""
    return _moves(o.key, o.model.kind)


def _margin(key, kind: str) -> float:
    """The BIC margin a candidate's zero needs (:func:`_moves`): CURVING_EVIDENCE for the curving zero,
    WALK_EVIDENCE for the other moving zeros, 0 for the rest."""
    return CURVING_EVIDENCE if key[1] == CURVING else WALK_EVIDENCE if _moves(key, kind) else 0.0


def _moves(key, kind: str) -> bool:
    """Whether the zero of a signal model (transient, drift) under a noise model ``kind`` moves from the first
    sample in a way a settling transient can pass for, and so needs the WALK_EVIDENCE margin: the walk, the drift
    under a two-component noise model (whose slow part already describes a slowly moving zero), and the curving
    zero under any (a cubic follows a transient's decay from its first level)."""
    return kind == "rw+white" or key[1] == CURVING or bool(key[1] and kind == "ar1+white")


def _drift_or_transient(options, white_fits) -> list:
    """The warning where a drift under coloured noise was chosen and a settling transient puts R elsewhere.

    A settling transient on coloured noise and a drift on it are the pair the criterion confuses
    most (chapter 7's "all at once": the drift wins some records, and R, then the zero at the
    first sample, lands 4-6'' from the transient's asymptote, 7-9 SE). The transient's fit often
    runs to the longest tau there, so it is no candidate of the average; its R, where it differs
    from the drift's by more than twice their standard errors together, is named in a warning.
    """
    best = options[0]
    if not best.key[1] or best.model.kind == "white":
        return []
    rivals = [(o.R, o.se, f"{o.model.kind} noise") for o in options if o.key[0] and not o.key[1]]
    j = white_fits.get((True, False))
    if j is not None and not any(o.key == (True, False) for o in options):
        se = float(j.standard_errors.get("R", math.nan))
        rivals.append((float(j.R), se if math.isfinite(se) else best.se, "white noise, tau at its longest"))
    far = [r for r in rivals if abs(r[0] - best.R) > 2.0 * (r[1] + best.se)]
    if not far:
        return []
    R, se, how = max(far, key=lambda r: abs(r[0] - best.R))
    return [f"a drift and a settling transient describe this record's slow part about equally well but put R apart: "
            f"the drift (R the zero at the first sample, {best.model.kind} noise) gives {best.R / ARCSEC:.4g}'' "
            f"+/- {best.se / ARCSEC:.2g}'', a transient D exp(-t/tau) ({how}) its asymptote at {R / ARCSEC:.4g}'' "
            f"+/- {se / ARCSEC:.2g}''; the record cannot tell which R is meant (a longer record, or the instrument's "
            "known settling, can)"]


def _transient_or_curving(options):
    """The warning, and the interval to cover, where a settling transient was chosen and the curving zero, kept
    out by less than one and a half times its margin, puts R elsewhere: (rivals, warnings), the first a list
    holding that curving zero's candidate, empty with the second where nothing is warned of.

    A segment of a slow wander of the zero reads as a settling transient on white noise (chapter 7's slow
    wander: the transient won 7 of 200 records, R its asymptote 2.4-5.6'' from the zero at the first sample,
    up to 25 SE). The curving zero describes the same records about as well: its BIC less its margin of
    CURVING_EVIDENCE is within half that margin of the transient's (on 5 of those 7 it is lower). Where its
    R then differs from the transient's by more than twice their standard errors together, a warning names
    both, as the record cannot tell which R is meant, and :func:`select` widens the SE to cover both
    models' +/-1 SE intervals. The price is paid where the transient is right: on 1 % of chapter 7's
    transient records (2 of 200) the SE then grows from 0.08'' to 9'', most of the transient's size D = 10''
    (a whole margin of 10 would warn on 4.5 %).
    """
    best = options[0]
    if not best.key[0]:
        return [], []
    far = [o for o in options if o.key[1] == CURVING and o.bic - CURVING_EVIDENCE - best.bic < CURVING_EVIDENCE / 2
           and abs(o.R - best.R) > 2.0 * (o.se + best.se)]
    if not far:
        return [], []
    o = min(far, key=lambda o: o.bic)
    return [o], [
            f"a settling transient and a slowly curving zero describe this record's slow part about equally well but "
            f"put R apart: the transient D exp(-t/tau) ({best.model.kind} noise) its asymptote at {best.R / ARCSEC:.4g}'' "
            f"+/- {best.se / ARCSEC:.2g}'', the curving zero (R the zero at the first sample, {o.model.kind} noise) "
            f"{o.R / ARCSEC:.4g}'' +/- {o.se / ARCSEC:.2g}'' (BIC {o.bic - CURVING_EVIDENCE - best.bic:+.2g} without its "
            f"margin of {CURVING_EVIDENCE:g}); the record cannot tell which R is meant, and the standard error covers "
            "both (a longer record, or the instrument's known settling, can tell)"]


def select(psi, t, omega: float, *, disturbance="auto", noise: str = "auto", start=None, drift="auto") -> Selection:
    """The joint fits of every candidate signal x noise model of a checked record, and their combination.

    Parameters
    ----------
    psi : ndarray, (n,)
        The record, radians, checked (:func:`gyrograv._validation.checked_record`): this function trusts it.
    t : ndarray, (n,)
        Its times from the first sample, s, strictly increasing.
    omega : float
        The told angular frequency, rad/s.
    disturbance, drift : "auto", True or False
        Whether the signal models have the settling transient, the drift: weighed by the BIC, or always, or never.
    noise : str
        "auto" (every model of :data:`gyrograv.noise.KINDS`, chosen by the BIC) or the one named.
    start : Fit, optional
        A converged joint fit of a record of the same motion (checked by the caller): the search starts
        from its frequency, damping and time constant (:func:`warm_starts`).

    Returns
    -------
    Selection

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> from gyrograv.recordings.selection import select
    >>> t = np.arange(0.0, 1470.0, 1.0)
    >>> psi = gg.simulate(t, R=1e-4, A=0.02, beta=0.5, omega0=2 * np.pi / 420, xi=2e-5)
    >>> psi = psi + np.random.default_rng(1).normal(0.0, 2 * gg.ARCSEC, t.size)
    >>> s = select(psi, t, 2 * np.pi / 424)
    >>> s.model.kind, abs(s.R - 1e-4) < 3 * s.standard_error
    ('white', True)
    """
    periods = float(t[-1]) * omega / (2 * math.pi)
    keys, notes = candidate_keys(disturbance, drift, periods)
    fitter = _Fitter(psi, t, omega)
    starts = None if start is None else warm_starts(start, float(t[-1]))
    white_fits = _large_swing(fitter, _white_fits(fitter, keys, starts), notes)
    options = _candidates(fitter, white_fits, noise)
    if not options:
        j = fitter.fit(keys[0], None, None)
        return Selection(fit=j, model=WHITE, whitened=j.residuals, R=float(j.R), standard_error=math.nan, candidates=(),
                         notes=tuple(notes), warnings=(f"the joint fit did not converge: {j.message}",))
    best = options[0]
    notes += _choice_notes(options, keys, disturbance)
    R, standard_error, more_notes, warnings = _model_uncertainty(options)
    notes += more_notes
    rivals, warned = _transient_or_curving(options)
    if rivals and math.isfinite(standard_error):
        standard_error = _covering(R, standard_error, rivals)
    warnings += _drift_or_transient(options, white_fits) + warned
    if best.hac:
        notes.append("the whitened residuals fail the whiteness test (Ljung-Box p < "
                     f"{ADEQUATE_P:g}): the standard error is the larger of the noise model's and the HAC sandwich's")
    model, wres = best.model, best.fit.whitened   # the best fit's residuals whitened under its noise model
    rss = float(wres @ wres)
    model = NoiseModel(model.kind, model.correlation_time, model.ratio,
                       math.sqrt(rss / max(psi.size - len(best.fit.names), 1)))
    if noise == "auto":
        notes.append("noise model chosen by the BIC from the residuals among " + ", ".join(KINDS))
    return Selection(fit=best.fit, model=model, whitened=wres, R=R, standard_error=standard_error,
                     candidates=tuple(options), notes=tuple(notes), warnings=tuple(warnings))


def model_average(bics, values, standard_errors):
    """Bayesian model averaging with BIC weights: (value, standard error, weights).

    w_i = exp(-(BIC_i - BIC_min)/2) / sum_j exp(-(BIC_j - BIC_min)/2) (the BIC approximation of each
    model's posterior probability under equal priors); the value is sum w_i x_i and its variance
    sum w_i (SE_i^2 + (x_i - x)^2): each model's own variance plus the spread between the models,
    so that models that fit almost equally well but disagree widen the interval to cover both.

    Parameters
    ----------
    bics, values, standard_errors : array_like, (m,)
        Each candidate model's BIC, estimate and standard error.

    Returns
    -------
    value, standard_error : float
    weights : ndarray, (m,)

    Raises
    ------
    ValueError
        If the three are not 1-D arrays of one length >= 1.

    Examples
    --------
    >>> from gyrograv.recordings.selection import model_average
    >>> value, se, w = model_average([10.0, 10.0], [0.0, 10.0], [1.0, 1.0])
    >>> value, round(se, 3), w.tolist()
    (5.0, 5.099, [0.5, 0.5])
    """
    bics = np.asarray(bics, dtype=float)
    x = np.asarray(values, dtype=float)
    se = np.asarray(standard_errors, dtype=float)
    if not (bics.ndim == 1 and bics.size >= 1 and bics.shape == x.shape == se.shape):
        raise ValueError("bics, values and standard_errors must be 1-D arrays of one length >= 1")
    w = np.exp(-0.5 * (bics - bics.min()))
    w /= w.sum()
    mean = float(w @ x)
    return mean, math.sqrt(float(w @ (se**2 + (x - mean) ** 2))), w
