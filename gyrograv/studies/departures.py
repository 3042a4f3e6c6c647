"""Recordings as real instruments and loggers write them, and how each estimator fares on them (chapter 7).

Each *departure* from the book's clean record is one thing a real recording does. All start from
the nominal scenario (:data:`gyrograv.scenario.NOMINAL`: T0 = 420 s, A = 1.5 deg, the damping and
the pendulum's nonlinearity on, R = 60'', 2'' white noise sampled at 1 s) and change one thing;
the last changes them all at once:

=================  ==================================================================================
``white``          nothing: the reference
``jitter``         time stamps jittered uniformly by +/-2 ms (a logger's clock); the signal is taken
                   at the true, jittered times
``gaps``           1 % of the samples dropped at random and one 60 s outage
``coloured``       AR(1) noise instead of white: 2'' standard deviation, 20 s correlation time
``random walk``    a drifting zero, a random walk of 0.05''/sqrt(s) from zero at the first sample,
                   plus 1'' white noise (R is the zero at the first sample: a walk has no other
                   level a record can define)
``spikes``         eight spikes of 300-800'' of random sign on the white-noise record
``quantization``   the reading rounded to 5'' (the least count of a visual gyro reading)
``transient``      a settling transient D e^{-t/tau}, D = 10'', tau = 210 s
``all at once``    jitter, gaps, AR(1) noise, spikes, 5'' quantization and the transient together
=================  ==================================================================================

**Outside the family** (:data:`OUTSIDE`, chapter 7's second part): departures that the fit's own
model family (a damped sinusoid plus an optional exponential, four noise models) does not contain,
each simulated with the truth known. The zero's level R is the zero at the first sample wherever
the zero moves (the drift, the wander):

===========================  ==========================================================================
``linear drift``             the zero drifts linearly by 3-6'' over the record (sign and size drawn per
                             record), 2'' white noise
``drift on AR(1)``           the same drift on AR(1) noise (2'', 20 s) instead of white noise
``transient on AR(1)+white`` a settling transient D = 30'', tau = 150 s on AR(1) noise (2'', 30 s)
                             plus 1'' white noise
``10 deg swing``             a swing of 10 degrees (the pendulum's sin(phi) then bends the sinusoid),
                             2'' white noise
``1/f noise``                2'' of 1/f-like noise: nine AR(1) processes of equal variance, their
                             correlation times spaced evenly in log from 3 s to 30,000 s
``slow wander``              the zero wanders as a sinusoid of 3'', its period 6-10 T0 and its phase
                             drawn per record, on 2'' white noise
===========================  ==========================================================================

**The 1/f noise's parts** (:data:`FLICKER_PARTS`): the same 1/f-like noise without its parts slower
than 1000 s (all faster than the 1365 s record: six of the nine, 1.6'' in all) or than 100 s (four,
1.3''), each part of the variance it has in the full noise. Chapter 7b fits them to ask whether the
route's error bar misses only what the record cannot show.

Every record of a case shares one time grid (drawn once from the case's seed), so the linear
estimators run as one matrix product per case; the noise is drawn per record. The estimators
are told the period 1 % off (``frequency_error``), as an engineer who knows it roughly would.

:func:`study` runs the estimators over seeded records of each case and returns one row per
(case, estimator): the RMS error, the mean reported standard error, the coverage (the share of
records with abs(R-hat - R) <= 2 SE) with its binomial interval, the share of results that carried
a warning, and the Cramer-Rao bound under the true noise model (:func:`true_bound`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from ..model.scenario import NOMINAL
from ..units import ARCSEC

__all__ = ["Departure", "CASES", "DEPARTURES", "OUTSIDE", "OUTSIDE_CASES", "FLICKER_PARTS", "FLICKER_PART_CASES", "recordings", "noise_parts", "true_bound", "study", "answers", "rows", "table",
           "ESTIMATORS", "verdict_rows"]


@dataclass(frozen=True)
class Departure:
    """What a case changes in the nominal record (angles in radians, times in seconds).

    Attributes
    ----------
    jitter, dropped, outage : float
        Half-width of the stamps' uniform jitter (s), share of samples dropped, one outage's length (s).
    white_sd, ar1_sd, ar1_time, walk, flicker_sd : float
        The noise: white and AR(1) standard deviations (rad), the AR(1) time (s), a random walk's
        density (rad/sqrt(s)), 1/f-like noise (rad: the sd of all nine of its parts, each of
        variance flicker_sd^2 / 9).
    flicker_longest : float
        The 1/f-like noise's parts whose correlation time exceeds this (s) are left out (the others
        keep their variance).
    spikes : int
    spike_range : tuple of float
        How many spikes, and the range of their sizes (rad).
    quantum : float
        The reading's quantization step (rad).
    transient : bool
    D, tau : float or None
        A settling transient, its size (rad) and time constant (s) if not the nominal ones.
    drift : tuple of float
        Range of the zero's linear drift over the record (rad).
    wander : float
    wander_periods : tuple of float
        A sinusoidal wander of the zero (rad) and its period's range (in T0).
    amplitude : float or None
        The swing (rad), if not the nominal one.

    Examples
    --------
    >>> from gyrograv.studies.departures import DEPARTURES
    >>> DEPARTURES["white"].spikes, DEPARTURES["spikes"].spikes > 0
    (0, True)
    """

    jitter: float = 0.0            # half-width of the uniform jitter of the stamps
    dropped: float = 0.0           # share of samples dropped at random
    outage: float = 0.0            # length of one outage
    white_sd: float = NOMINAL.noise_sd
    ar1_sd: float = 0.0
    ar1_time: float = 20.0
    walk: float = 0.0              # random-walk density, rad/sqrt(s)
    spikes: int = 0
    spike_range: tuple = (300 * ARCSEC, 800 * ARCSEC)
    quantum: float = 0.0
    transient: bool = False
    D: float | None = None         # the transient's size and time constant, if not the nominal ones
    tau: float | None = None
    drift: tuple = (0.0, 0.0)      # range of |the zero's linear drift over the record|, drawn per record
    wander: float = 0.0            # amplitude of a sinusoidal wander of the zero
    wander_periods: tuple = (6.0, 10.0)  # its period's range, in precession periods T0
    flicker_sd: float = 0.0        # sd of the 1/f-like noise (nine AR(1) of equal variance)
    flicker_longest: float = math.inf  # the 1/f-like noise's parts slower than this (s) left out
    amplitude: float | None = None  # the swing, if not the nominal one


DEPARTURES = {
    "white": Departure(),
    "jitter": Departure(jitter=2e-3),
    "gaps": Departure(dropped=0.01, outage=60.0),
    "coloured": Departure(white_sd=0.0, ar1_sd=2 * ARCSEC),
    "random walk": Departure(white_sd=1 * ARCSEC, walk=0.05 * ARCSEC),
    "spikes": Departure(spikes=8),
    "quantization": Departure(quantum=5 * ARCSEC),
    "transient": Departure(transient=True),
    "all at once": Departure(jitter=2e-3, dropped=0.01, outage=60.0, white_sd=0.0, ar1_sd=2 * ARCSEC, spikes=8,
                             quantum=5 * ARCSEC, transient=True),
}
CASES = tuple(DEPARTURES)

OUTSIDE = {
    "linear drift": Departure(drift=(3 * ARCSEC, 6 * ARCSEC)),
    "drift on AR(1)": Departure(white_sd=0.0, ar1_sd=2 * ARCSEC, drift=(3 * ARCSEC, 6 * ARCSEC)),
    "transient on AR(1)+white": Departure(white_sd=1 * ARCSEC, ar1_sd=2 * ARCSEC, ar1_time=30.0, transient=True,
                                          D=30 * ARCSEC, tau=150.0),
    "10 deg swing": Departure(amplitude=math.radians(10.0)),
    "1/f noise": Departure(white_sd=0.0, flicker_sd=2 * ARCSEC),
    "slow wander": Departure(wander=3 * ARCSEC),
}
"""The departures outside the fit's model family (module docstring), for chapter 7's second part."""
OUTSIDE_CASES = tuple(OUTSIDE)

FLICKER_PARTS = {
    "1/f noise, parts to 1000 s": Departure(white_sd=0.0, flicker_sd=2 * ARCSEC, flicker_longest=1000.0),
    "1/f noise, parts to 100 s": Departure(white_sd=0.0, flicker_sd=2 * ARCSEC, flicker_longest=100.0),
}
"""The 1/f noise of :data:`OUTSIDE` without its slower parts (module docstring): chapter 7b asks with them whether
the route's error bar misses only the parts slower than the record."""
FLICKER_PART_CASES = tuple(FLICKER_PARTS)
_ALL = {**DEPARTURES, **OUTSIDE, **FLICKER_PARTS}

FLICKER_TIMES = tuple(10.0 ** (0.5 + 0.5 * k) for k in range(9))
"""The correlation times of the nine AR(1) processes whose sum is the 1/f-like noise, s (3 s to 30,000 s)."""


def _grid(d: Departure, periods: float, rng) -> np.ndarray:
    t = NOMINAL.times(periods)
    keep = np.ones(t.size, bool)
    if d.outage:
        start = rng.uniform(0.2, 0.7) * t[-1]
        keep &= ~((t > start) & (t < start + d.outage))
    if d.dropped:
        inner = np.flatnonzero(keep[1:-1]) + 1
        keep[rng.choice(inner, int(round(d.dropped * t.size)), replace=False)] = False
    t = t[keep]
    if d.jitter:
        t = t + rng.uniform(-d.jitter, d.jitter, t.size)
        t[0] = max(t[0], 0.0)
    return t


def _noise(d: Departure, t, records, rng, parts: dict | None = None) -> np.ndarray:
    """The records' noise and moving zero (records, n); each additive part also into ``parts`` by name, if given
    (the draws are the same either way)."""
    n = t.size
    e = np.zeros((records, n))

    def add(name, x):
        nonlocal e
        e = e + x
        if parts is not None:
            parts[name] = x

    if d.white_sd:
        add("white", rng.normal(0.0, d.white_sd, (records, n)))
    if d.ar1_sd:
        add("AR(1)", _ar1(t, d.ar1_sd, d.ar1_time, records, rng))
    if d.flicker_sd:
        for tau in (tau for tau in FLICKER_TIMES if tau <= d.flicker_longest):
            add(f"1/f {tau:.0f} s", _ar1(t, d.flicker_sd / 3.0, tau, records, rng))  # nine of variance sd^2 / 9
    if d.drift[1]:
        size = rng.uniform(*d.drift, records) * rng.choice([-1.0, 1.0], records)
        add("drift", size[:, None] * (t - t[0]) / (t[-1] - t[0]))
    if d.wander:
        period = rng.uniform(*d.wander_periods, records) * NOMINAL.precession_period
        phase = rng.uniform(0.0, 2 * math.pi, records)
        arg = 2 * math.pi * (t - t[0]) / period[:, None] + phase[:, None]
        add("wander", d.wander * (np.sin(arg) - np.sin(phase)[:, None]))  # the zero at the first sample is R
    if d.walk:
        steps = np.diff(t)
        walk = np.zeros((records, n))
        walk[:, 1:] = np.cumsum(rng.normal(size=(records, n - 1)) * d.walk * np.sqrt(steps), axis=1)
        add("walk", walk)
    if d.spikes:
        spikes = np.zeros((records, n))
        for i in range(records):
            where = rng.choice(n, d.spikes, replace=False)
            spikes[i, where] += rng.choice([-1.0, 1.0], d.spikes) * rng.uniform(*d.spike_range, d.spikes)
        add("spikes", spikes)
    return e


def _ar1(t, sd, time, records, rng):
    """Stationary AR(1) noise of ``sd`` and correlation ``time`` on the grid ``t``, (records, n)."""
    n = t.size
    steps = np.diff(t)
    phi = np.exp(-steps / time)
    c = sd * np.sqrt(-np.expm1(-2 * steps / time))
    z = rng.normal(size=(records, n))
    out = np.empty((records, n))
    x = sd * z[:, 0]
    out[:, 0] = x
    for k in range(1, n):
        x = phi[k - 1] * x + c[k - 1] * z[:, k]
        out[:, k] = x
    return out


def _transient(d: Departure):
    from ..model.motion import exponential_disturbance

    if not d.transient:
        return None
    sc = NOMINAL
    return exponential_disturbance(sc.disturbance_D if d.D is None else d.D, sc.disturbance_tau if d.tau is None else d.tau)


def _case_grid(case: str, seed: int, periods: float):
    """(the case's Departure, its seeded generator after the grid's draws, the grid): where the records of
    :func:`recordings` and :func:`noise_parts` start, the same draws for both."""
    if case not in _ALL:
        raise ValueError(f"case must be one of {tuple(_ALL)}, got {case!r}")
    d = _ALL[case]
    rng = np.random.default_rng([seed, tuple(_ALL).index(case)])
    return d, rng, _grid(d, periods, rng)


def recordings(case: str, records: int, *, seed: int, periods: float = 3.5, frequency_error: float = 0.01):
    """Seeded records of one case (of :data:`DEPARTURES` or :data:`OUTSIDE`): ``(t, psi (records, n),
    told_period, true_R)``; true_R is the zero at the first sample where the zero moves.

    Parameters
    ----------
    case : str
        A key of :data:`DEPARTURES`, :data:`OUTSIDE` or :data:`FLICKER_PARTS`.
    records : int
    seed : int
    periods : float
        The record's length in nominal periods.
    frequency_error : float
        Relative error of the period told.

    Returns
    -------
    tuple
        (t (n,) in s, psi (records, n) in rad, the period told in s, the true R in rad).

    Raises
    ------
    ValueError
        An unknown case.

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.studies.departures import recordings
    >>> t, psi, told, R = recordings("white", 2, seed=1, periods=1.5)
    >>> psi.shape, round(told, 1), round(R / gg.ARCSEC)
    ((2, 631), 424.2, 60)
    """
    from ..model.motion import simulate

    d, rng, t = _case_grid(case, seed, periods)
    sc = NOMINAL
    clean = simulate(t, R=sc.R, A=sc.amplitude if d.amplitude is None else d.amplitude, beta=sc.phase,
                     omega0=sc.omega0, xi=sc.damping, disturbance=_transient(d))
    psi = clean + _noise(d, t, records, rng)
    if d.quantum:
        psi = np.round(psi / d.quantum) * d.quantum
    return t, psi, sc.precession_period * (1 + frequency_error), sc.R


def noise_parts(case: str, records: int, *, seed: int, periods: float = 3.5) -> tuple:
    """The additive parts of the noise (and the moving zero) of :func:`recordings`' records, each by name.

    The same draws as :func:`recordings` with the same arguments: the parts add up to the records' noise,
    psi minus the clean signal (before any quantization, which rounds their sum). Chapter 7b uses them to
    ask which part of the 1/f noise an error came from.

    Parameters
    ----------
    case : str
        A key of :data:`DEPARTURES`, :data:`OUTSIDE` or :data:`FLICKER_PARTS`.
    records : int
    seed : int
    periods : float
        The record's length in nominal periods.

    Returns
    -------
    tuple
        (t (n,) in s, a dict of (records, n) arrays in rad: ``"white"``, ``"AR(1)"``, ``"1/f <tau> s"`` for
        each of :data:`FLICKER_TIMES` (tau rounded to the second), ``"drift"``, ``"wander"``, ``"walk"``, ``"spikes"``, those the case has).

    Raises
    ------
    ValueError
        An unknown case.

    Examples
    --------
    >>> from gyrograv.studies.departures import noise_parts
    >>> t, parts = noise_parts("drift on AR(1)", 2, seed=1, periods=1.5)
    >>> sorted(parts), parts["drift"].shape == (2, t.size)
    (['AR(1)', 'drift'], True)
    >>> list(noise_parts("1/f noise", 1, seed=1, periods=1.5)[1])[::2]
    ['1/f 3 s', '1/f 32 s', '1/f 316 s', '1/f 3162 s', '1/f 31623 s']
    """
    records = v.integer(records, "records", 1, 10**6)
    d, rng, t = _case_grid(case, seed, periods)
    parts = {}
    _noise(d, t, records, rng, parts)
    return t, parts


def _covariance(d: Departure, t) -> np.ndarray:
    n = t.size
    S = (d.white_sd**2 + d.quantum**2 / 12) * np.eye(n)
    if d.ar1_sd:
        S += d.ar1_sd**2 * np.exp(-np.abs(t[:, None] - t[None, :]) / d.ar1_time)
    if d.walk:
        rel = t - t[0]
        S += d.walk**2 * np.minimum(rel[:, None], rel[None, :])
    for tau in (tau for tau in FLICKER_TIMES if tau <= d.flicker_longest) if d.flicker_sd else ():
        S += d.flicker_sd**2 / 9.0 * np.exp(-np.abs(t[:, None] - t[None, :]) / tau)
    if d.wander:
        # a random-phase sinusoid less its value at the first sample, its period uniform over the range
        # (the average over nine periods across it): a(sin(w t + p) - sin p), p uniform
        rel = t - t[0]
        for period in np.linspace(*d.wander_periods, 9) * NOMINAL.precession_period:
            w = 2 * math.pi / period
            S += d.wander**2 / 2 / 9 * (np.cos(w * (rel[:, None] - rel[None, :])) - np.cos(w * rel)[:, None]
                                         - np.cos(w * rel)[None, :] + 1.0)
    return S


def true_bound(case: str, t) -> float:
    """The Cramer-Rao bound on the standard deviation of R-hat (rad) under the case's true noise model.

    The model is the joint one with the frequency and the damping unknown (and the transient
    where the case has one, and the drift's rate where the zero drifts linearly); the noise covariance is
    the true one (the quantization as white noise of variance q^2/12; the spikes left out, as a
    robust fit that finds them removes them; the slow wander as a random-phase sinusoid). For the
    large swing the Jacobian is the small-oscillation model's at that amplitude.

    Parameters
    ----------
    case : str
        A key of :data:`DEPARTURES`, :data:`OUTSIDE` or :data:`FLICKER_PARTS`.
    t : array_like, (n,)
        The records' times, s.

    Returns
    -------
    float
        rad.

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.studies.departures import recordings, true_bound
    >>> t, psi, told, R = recordings("white", 1, seed=1, periods=1.5)
    >>> 0 < true_bound("white", t) < gg.ARCSEC
    True
    """
    from ..model.motion import signal_jacobian

    d = _ALL[case]
    sc = NOMINAL
    t = np.asarray(t, dtype=float)
    case_ = "frequency_damping_disturbance_unknown" if d.transient else "frequency_and_damping_unknown"
    delta = _transient(d)
    J = signal_jacobian(t, R=sc.R, A=sc.amplitude if d.amplitude is None else d.amplitude, beta=sc.phase,
                        omega=sc.omega0, xi=sc.damping, D=delta.D if delta else 0.0, tau=delta.tau if delta else math.inf,
                        case=case_)
    if d.drift[1]:
        J = np.column_stack([J, t - t[0]])
    L = np.linalg.cholesky(_covariance(d, t))
    Jw = np.linalg.solve(L, J)
    scale = np.linalg.norm(Jw, axis=0)
    inv = np.linalg.inv((Jw / scale).T @ (Jw / scale)) / np.outer(scale, scale)
    return float(math.sqrt(inv[0, 0]))


# --- the estimators, each on a whole case -----------------------------------------------------

def _lsq(t, psi, period):
    """The paper's LSQ at the told frequency, with its white-noise standard error (the residual RMS)."""
    from ..estimators.lsq import stamped_operator

    omega = 2 * math.pi / period
    op = stamped_operator(t - t[0], omega)
    W = op.weights[:3]                                     # x = W psi, for every record at once
    est = psi @ W.T
    res = psi - est @ op.design().T
    sigma = np.sqrt(np.einsum("mn,mn->m", res, res) / (t.size - 3))
    se = sigma * math.sqrt(float(W[0] @ W[0]))             # (H^T H)^-1_00 = |row 0 of W|^2
    return est[:, 0], se, np.zeros(len(psi), bool)


def _ukf(t, psi, period):
    """The unscented Kalman filter with the frequency and the damping in its state, told the nominal noise."""
    from ..estimators.kalman import fit_kalman

    kf = fit_kalman(psi, omega=2 * math.pi / period, t=t, noise_sd=NOMINAL.noise_sd, variant="ukf")
    return np.asarray(kf.R), np.sqrt(kf.covariance[:, 0, 0]), np.zeros(len(psi), bool)


def _turning_points(t, psi, period):
    from ..estimators.classical import fit_turning_points

    R, se = np.full(len(psi), np.nan), np.full(len(psi), np.nan)
    for i, record in enumerate(psi):
        try:
            fit = fit_turning_points(record, t=t)
        except ValueError:  # a turning point it cannot locate: the method refuses the record
            continue
        R[i], se[i] = fit.R, fit.standard_error
    return R, se, np.zeros(len(psi), bool)


def _joint(t, psi, period, reference=None):
    """The recommended route: :func:`gyrograv.recording.fit_recording` with its defaults, per record.

    Each record's search starts from the fit of ``reference`` (default: the mean record of
    ``psi``), as a Monte Carlo run over records of one motion may; the minima are those of a
    cold start (tested). :func:`study` passes the mean of the whole case, so that its answer
    does not depend on how the records are shared out.
    """
    from ..recordings.recording import fit_recording

    R, se, warned = np.empty(len(psi)), np.empty(len(psi)), np.zeros(len(psi), bool)
    mean = fit_recording(psi.mean(axis=0) if reference is None else reference, t, period=period)
    start = mean if mean.converged else None
    for i, record in enumerate(psi):
        try:
            fit = fit_recording(record, t, period=period, start=start)
        except ValueError:  # the route refuses the record (no swing it can see, ...): refused, not covered
            R[i], se[i] = math.nan, math.nan
            continue
        R[i], se[i], warned[i] = fit.R, fit.standard_error, bool(fit.warnings)
    return R, se, warned


ESTIMATORS = {"lsq (paper)": _lsq, "kalman (UKF)": _ukf, "turning points": _turning_points, "joint": _joint}
"""The estimators :func:`study` compares, by name: each takes (t, psi (m, n), told period) and
returns (R-hat, standard error, warned) arrays of length m."""


def study(cases=CASES, estimators=tuple(ESTIMATORS), *, records: int = 200, seed: int = 2011,
          periods: float = 3.5, frequency_error: float = 0.01, executor=None) -> list:
    """Run ``estimators`` on ``records`` seeded records of each case; one row (a dict) per (case, estimator).

    The same as ``rows(answers(...))``: :func:`answers` runs the estimators record by record,
    and :func:`rows` makes the statistics of their answers.

    Row keys: ``case``, ``estimator``, ``rms``, its standard error over the records ``rms_se`` and
    ``mean_se`` (arcsec), ``coverage`` (share with
    abs(R-hat - R) <= 2 SE; a NaN SE counts as not covering), ``coverage_low``/``coverage_high``
    (the 95 % Wilson interval of that share), ``warned`` (share of results with a warning),
    ``bound`` (the true-noise Cramer-Rao bound, arcsec), ``rms_over_bound``, ``records``,
    ``answered`` (the share of records the estimator did not refuse: the RMS is over those, and
    a refused record counts as not covered), ``far_unwarned`` (results more than 5 SE off that
    carried no warning), and the per-record ``errors`` and ``ses`` (arcsec
    arrays, for figures; NaN where refused).

    The work runs on ``executor`` (any :class:`concurrent.futures.Executor`; default a process
    pool over the machine's cores, see :func:`gyrograv.experiment.run_tasks`), one task per
    case and estimator, and the per-record methods in chunks of :data:`CHUNK` records. Every
    task draws its case's records from the case's own seed, so the rows do not depend on the
    executor or on how the work is shared out (tested).

    Parameters
    ----------
    cases : tuple of str
    estimators : tuple of str
        Keys of :data:`ESTIMATORS`.
    records : int
        Records per case.
    seed : int
    periods, frequency_error : float
        As :func:`recordings`.
    executor : concurrent.futures.Executor, optional

    Returns
    -------
    list of dict

    Examples
    --------
    Four records of one case and one estimator (one task, run in this process):

    >>> from gyrograv.studies.departures import study
    >>> rows = study(cases=("white",), estimators=("lsq (paper)",), records=4, seed=1, periods=1.5)
    >>> rows[0]["case"], rows[0]["estimator"], rows[0]["records"]
    ('white', 'lsq (paper)', 4)
    """
    found = answers(cases, estimators, records=records, seed=seed, periods=periods,
                    frequency_error=frequency_error, executor=executor)
    return rows(found, seed=seed, periods=periods, frequency_error=frequency_error, executor=executor)


def answers(cases=CASES, estimators=tuple(ESTIMATORS), *, records: int = 200, seed: int = 2011,
            periods: float = 3.5, frequency_error: float = 0.01, indices=None, executor=None) -> dict:
    """Each estimator's answer on each record of each case: what :func:`study` makes its statistics of.

    The records are those of :func:`recordings` (``records`` of each case, drawn from ``seed``);
    ``indices`` picks some of them (default all). A record's answer does not depend on which
    other records are asked for, so the answers for a few indices are those the whole study
    gives these records (tested; it is how a stored study is checked against the code).

    Parameters
    ----------
    cases : tuple of str
    estimators : tuple of str
        Keys of :data:`ESTIMATORS`.
    records : int
        Records per case (the joint fit's searches start from the fit of their mean record).
    seed : int
    periods, frequency_error : float
        As :func:`recordings`.
    indices : sequence of int, optional
        Which records of each case (0 to ``records`` - 1, each once), default all.
    executor : concurrent.futures.Executor, optional
        As :func:`study`.

    Returns
    -------
    dict
        ``{case: {estimator: {"index": int array, "R": array, "se": array, "warned": bool
        array}}}``: R-hat and its standard error in radians (NaN where the estimator refused
        the record), in the order of the indices, sorted.

    Raises
    ------
    ValueError
        An unknown case or estimator, ``records`` not a positive integer, an index out of range
        or repeated.

    Examples
    --------
    >>> from gyrograv.studies.departures import answers
    >>> found = answers(("white",), ("lsq (paper)",), records=4, seed=1, periods=1.5, indices=[3, 1])
    >>> found["white"]["lsq (paper)"]["index"].tolist()
    [1, 3]
    """
    from .experiment import run_tasks

    _check_study(cases, estimators, records)
    records = int(records)
    index = v.record_indices(indices, records)
    tasks, labels = [], []
    for case in cases:
        for name in estimators:
            step = CHUNK if name in _PER_RECORD else index.size
            for lo in range(0, index.size, step):
                tasks.append((_estimate, (case, name, records, seed, periods, frequency_error, index[lo:lo + step])))
                labels.append((case, name))
    # the costly tasks first, so that the workers of a pool finish together
    order = sorted(range(len(tasks)), key=lambda i: -_cost(*labels[i]))
    done = dict(zip(order, run_tasks([tasks[i] for i in order], executor)))
    found = {}
    for case in cases:
        found[case] = {}
        for name in estimators:
            parts = [done[i] for i in range(len(tasks)) if labels[i] == (case, name)]
            R, se, warned = (np.concatenate([p[k] for p in parts]) for k in range(3))
            found[case][name] = {"index": index.copy(), "R": R, "se": se, "warned": warned}
    return found


def rows(found: dict, *, seed: int = 2011, periods: float = 3.5, frequency_error: float = 0.01,
         executor=None) -> list:
    """The rows of :func:`study`, made from the per-record answers of :func:`answers`.

    Each case's Cramer-Rao bound under its true noise (:func:`true_bound`) is computed on the
    case's grid, which ``seed``, ``periods`` and ``frequency_error`` give: they must be those the
    answers were made with.

    Parameters
    ----------
    found : dict
        As :func:`answers` returns it (``{case: {estimator: {"R", "se", "warned", ...}}}``).
    seed : int
    periods, frequency_error : float
    executor : concurrent.futures.Executor, optional
        As :func:`study`, for the bounds.

    Returns
    -------
    list of dict
        As :func:`study`.

    Raises
    ------
    ValueError
        An unknown case or estimator, or answers whose arrays are not of one length.

    Examples
    --------
    >>> from gyrograv.studies.departures import answers, rows
    >>> found = answers(("white",), ("lsq (paper)",), records=4, seed=1, periods=1.5)
    >>> rows(found, seed=1, periods=1.5)[0]["records"]
    4
    """
    from .experiment import run_tasks

    cases = tuple(found)
    for case in cases:
        _check_study((case,), tuple(found[case]), 1)
        for name, answer in found[case].items():
            shapes = {np.shape(answer[key]) for key in ("R", "se", "warned")}
            if len(shapes) != 1 or len(next(iter(shapes))) != 1:
                raise ValueError(f"the answers of {name!r} on {case!r} must be three arrays of one length, "
                                 f"got shapes {sorted(shapes)}")
    bounds = run_tasks([(_bound, (case, seed, periods, frequency_error)) for case in cases], executor)
    out = []
    R = NOMINAL.R
    for case, bound in zip(cases, bounds):
        for name, answer in found[case].items():
            est = np.asarray(answer["R"], dtype=float)
            out.append(_row(case, name, est - R, np.asarray(answer["se"], dtype=float),
                            np.asarray(answer["warned"], dtype=bool), bound))
    return out


def _check_study(cases, estimators, records):
    for case in cases:
        if case not in _ALL:
            raise ValueError(f"case must be one of {tuple(_ALL)}, got {case!r}")
    for name in estimators:
        if name not in ESTIMATORS:
            raise ValueError(f"estimator must be one of {tuple(ESTIMATORS)}, got {name!r}")
    if isinstance(records, bool) or not isinstance(records, (int, np.integer)) or records < 1:
        raise ValueError(f"records must be a positive integer, got {records!r}")


CHUNK = 50
"""Records per task of the per-record methods in :func:`answers` (the batch methods take a case at once)."""

_PER_RECORD = ("joint", "turning points")

_COST = {"random walk": 4.0, "transient": 3.5, "all at once": 4.0, "coloured": 1.5, "drift on AR(1)": 3.0,
         "transient on AR(1)+white": 4.0, "1/f noise": 4.0, "slow wander": 2.0}
"""Relative cost of a case's joint fits (the two-component noise models), to order the work."""


def _cost(case, name):
    return _COST.get(case, 1.0) * {"joint": 10.0, "bound": 0.5}.get(name, 1.0)


def _bound(case, seed, periods, frequency_error):
    t, _, _, _ = recordings(case, 1, seed=seed, periods=periods, frequency_error=frequency_error)  # the case's grid
    return true_bound(case, t)


def _estimate(case, name, records, seed, periods, frequency_error, index):
    """One task of :func:`answers`: estimator ``name`` on the records ``index`` of ``case``."""
    t, psi, period, _ = recordings(case, records, seed=seed, periods=periods, frequency_error=frequency_error)
    if name == "joint":
        return _joint(t, psi[index], period, reference=psi.mean(axis=0))
    return ESTIMATORS[name](t, psi[index], period)


def _row(case, name, err, se, warned, bound) -> dict:
    covered = np.abs(err) <= 2 * np.where(np.isfinite(se), se, -1.0)
    k, m = int(covered.sum()), len(err)
    low, high = _wilson(k, m)
    answered = np.isfinite(err)
    rms = float(np.sqrt(np.mean(err[answered] ** 2))) if answered.any() else math.nan
    far = answered & (np.abs(err) > 5 * np.where(np.isfinite(se), se, 0.0))   # more than 5 SE off
    # the RMS's standard error over the records, by the delta method: sd(e^2) / (2 RMS sqrt(m))
    squares = err[answered] ** 2
    rms_se = float(np.std(squares) / (2 * rms * math.sqrt(squares.size))) if squares.size > 1 and rms > 0 else math.nan
    return {"case": case, "estimator": name, "rms": rms / ARCSEC, "rms_se": rms_se / ARCSEC,
            "far_unwarned": int(np.sum(far & ~warned)),
            "mean_se": float(np.nanmean(se)) / ARCSEC if np.isfinite(se).any() else math.nan,
            "coverage": k / m, "coverage_low": low, "coverage_high": high,
            "warned": float(np.mean(warned)), "bound": bound / ARCSEC, "rms_over_bound": rms / bound,
            "records": m, "answered": float(np.mean(answered)), "errors": err / ARCSEC, "ses": se / ARCSEC}


def _wilson(k: int, m: int, z: float = 1.959964) -> tuple[float, float]:
    p = k / m
    centre = (p + z * z / (2 * m)) / (1 + z * z / m)
    half = z * math.sqrt(p * (1 - p) / m + z * z / (4 * m * m)) / (1 + z * z / m)
    return centre - half, centre + half


def table(rows: list, case: str | None = None) -> str:
    """The rows of :func:`study` (or of one case) as a fixed-width text table, arcseconds.

    Each Monte Carlo statistic is printed to the digits its own uncertainty supports: the RMS and
    RMS/CRLB to the leading digit of the RMS's standard error over the records (``rms_se``), the
    mean SE to three significant digits (it varies little between records), and the estimators
    of :data:`CHAOTIC` to two significant digits throughout. The coverage is a count of records
    and is printed as it is. The full values are in the rows.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`study`.
    case : str, optional
        Only this case's rows.

    Returns
    -------
    str

    Examples
    --------
    >>> from gyrograv.studies.departures import study, table
    >>> rows = study(cases=("white",), estimators=("lsq (paper)",), records=4, seed=1, periods=1.5)
    >>> table(rows).split()[:4]
    ['case', 'estimator', 'RMS', 'mean']
    """
    from .._display import significant, to_uncertainty

    chosen = [r for r in rows if case is None or r["case"] == case]
    wide = max([13] + [len(r["case"]) for r in chosen])   # the case column fits the longest name
    head = (f"{'case':<{wide}} {'estimator':<15} {'RMS':>8} {'mean SE':>8} {'coverage':>9} {'95 % interval':>14} "
            f"{'warned':>7} {'refused':>8} {'CRLB':>7} {'RMS/CRLB':>9}")
    lines = [head, "-" * len(head)]
    for r in chosen:
        if r["estimator"] in CHAOTIC:
            rms, ratio, mean_se = (significant(r[k]) for k in ("rms", "rms_over_bound", "mean_se"))
        else:
            rms = to_uncertainty(r["rms"], r["rms_se"])
            ratio = to_uncertainty(r["rms_over_bound"], r["rms_se"] / r["bound"])
            mean_se = significant(r["mean_se"], 3)
        lines.append(f"{r['case']:<{wide}} {r['estimator']:<15} {rms:>8} {mean_se:>8} {r['coverage']:9.1%} "
                     f"{r['coverage_low']:6.1%}-{r['coverage_high']:6.1%} {r['warned']:7.0%} {1 - r['answered']:8.0%} "
                     f"{significant(r['bound'], 3):>7} {ratio:>9}")
    return "\n".join(lines)


CHAOTIC = ("kalman (UKF)",)
"""Estimators whose answer on a record can take another path on the last bit of a BLAS or SIMD
kernel: the unscented filter, told a frequency 1 % off, follows it on some records along a path
that a rounding difference at one step can change, so its RMS over a case moves in its fourth
significant digit from one processor to another. :func:`table` prints its statistics to two."""


def verdict_rows(rows: list, *, coverage: float = 0.90, rms_over_bound: float = 1.5) -> list:
    """For chapter 7's verdicts: per row, whether the goals hold, (case, coverage, its Wilson lower
    bound, RMS/CRLB, results more than 5 SE off without a warning, met). A goal on coverage is met
    by the point estimate; the Wilson lower bound is reported beside it, not hidden.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`study`.
    coverage : float
        The goal for the coverage.
    rms_over_bound : float
        The goal for RMS/CRLB.

    Returns
    -------
    list of dict

    Examples
    --------
    >>> from gyrograv.studies.departures import study, verdict_rows
    >>> rows = study(cases=("white",), estimators=("lsq (paper)",), records=4, seed=1, periods=1.5)
    >>> sorted(verdict_rows(rows)[0])
    ['case', 'coverage', 'coverage_low', 'far_unwarned', 'met', 'rms_over_bound']
    """
    out = []
    for r in rows:
        met = r["coverage"] >= coverage and r["rms_over_bound"] <= rms_over_bound and r.get("far_unwarned", 0) == 0
        out.append({"case": r["case"], "coverage": r["coverage"], "coverage_low": r["coverage_low"],
                    "rms_over_bound": r["rms_over_bound"], "far_unwarned": r.get("far_unwarned", 0), "met": met})
    return out
