"""The paper's compensation as an estimator: least squares, less the first-order error terms.

The paper removes the errors of its least-squares estimate by computing them (its (11)-(13),
derived again in :mod:`gyrograv.errors`) and subtracting them from the record,
psi_tilde = psi - sum_j Delta R_j. :func:`compensate` is that subtraction; :func:`fit_compensated`
runs it as an instrument must, with the amplitude and phase the terms need taken from the fit of
the record itself. (Both were in :mod:`gyrograv.errors`, which now holds only the formulas.)
:func:`errors_over_phases` runs both over a distribution of initial phases, with damping
calibrations off either way, so that a gain is not read at one phase.

Units: radians, seconds, rad/s, 1/s.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validation as v
from .errors import SOURCES, error_state_map
from .lsq import amplitude_phase, fit_lsq

__all__ = ["compensate", "fit_compensated", "INSTRUMENT_SOURCES", "phase_grid", "errors_over_phases"]


def compensate(psi, terms: dict):
    """The paper's compensation: psi_tilde = psi - sum_j Delta R_j (subtracted from every sample).

    Parameters
    ----------
    psi : array_like, (n,)
        One record, radians.
    terms : dict
        Source -> Delta R, radians.

    Returns
    -------
    numpy.ndarray, (n,)

    Raises
    ------
    ValueError
        A record that is not finite, or terms that are not finite.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.compensation import compensate
    >>> compensate(np.zeros(3), {"damping": 1.0, "nonlinearity": 0.5})
    array([-1.5, -1.5, -1.5])
    """
    return _compensate(v.checked_record(psi), terms)


def _compensate(psi: np.ndarray, terms: dict) -> np.ndarray:
    """:func:`compensate` on a checked record."""
    total = float(sum(terms.values()))
    if not np.isfinite(total):
        raise ValueError("the error terms must be finite")
    return psi - total


MAX_ITERATIONS = 100
"""Most iterations of the amplitude and phase taken: the map converges in a few (2 is the default);
more is a mistake that would otherwise run without end (10**400)."""


def _swing(amplitude, corrected: bool = False) -> np.ndarray:
    """The amplitude(s) fitted to the record(s), or corrected by the error terms, refused where one is pi rad
    or more, naming psi, dt and omega (a wrong step or frequency also fits a large amplitude): the error terms
    are a swing's about north, first order in A (:func:`gyrograv.error_terms` refuses such an A too), and
    A^3 of a record of 1e300 rad overflowed."""
    amplitude = np.asarray(amplitude, dtype=float)
    if not np.all(amplitude < math.pi):
        largest = float(np.max(np.where(np.isnan(amplitude), np.inf, amplitude)))
        what = ("the amplitude corrected by the error terms of the xi, d_omega, D and tau told" if corrected
                else "the fit of psi at this dt and omega has an amplitude that")
        raise ValueError(f"{what} reaches {largest:.3g} rad, not below pi, where the error terms (first order in the "
                         "amplitude of a swing about north) do not apply: is psi in radians, and are dt and omega the "
                         "record's?")
    return amplitude


def fit_compensated(psi, dt: float, omega: float, *, xi: float = 0.0, d_omega: float = 0.0,
                    D: float = 0.0, tau: float = math.inf, sources=SOURCES, iterations: int = 2):
    """LSQ with the paper's compensation psi_tilde = psi - sum_j Delta R_j, as an instrument must run it.

    The error terms need the amplitude and phase, which an instrument does not know: they are
    taken from the fit of the same record. Each iteration evaluates the state errors
    [Delta R, Delta Ac, Delta As] at the current (A, beta), corrects Ac, As by them and recomputes
    (A, beta); the last (A, beta) give the terms that are subtracted. xi, d_omega, D and tau are
    what the instrument is told; ``sources`` selects which terms are subtracted.

    ``psi`` may be one record (n,) or a batch (m, n): the closed forms are evaluated three
    times, once (:func:`error_state_map`), and the map then ``iterations`` + 1 times, whatever m is.

    Returns (estimate of the compensated record(s), the terms subtracted: floats for one
    record, arrays of shape (m,) for a batch).

    Parameters
    ----------
    psi : array_like, (n,) or (m, n)
        One record or a batch, radians.
    dt : float
        Sampling step, s.
    omega : float
        The frequency the estimator assumes, rad/s.
    xi, d_omega, D, tau : float
        What the instrument is told (1/s, rad/s, rad, s).
    sources : tuple of str
        The terms subtracted, of ``gyrograv.errors.SOURCES``.
    iterations : int
        Refinements of (A, beta).

    Returns
    -------
    tuple
        (LSQEstimate, dict of the terms subtracted).

    Raises
    ------
    ValueError
        Unknown or no sources, a record whose fitted amplitude is pi rad or more, or as
        :func:`gyrograv.fit_lsq <gyrograv.lsq.fit_lsq>`.

    Examples
    --------
    A damped swing (1e-4 1/s) biases least squares by about 5''; compensating the damping told
    to the instrument removes it:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(301, 1.0)
    >>> w0, xi = 2 * np.pi / 100, 1e-4
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w0, xi=xi)
    >>> w = np.sqrt(w0**2 - xi**2)
    >>> round(gg.fit_lsq(psi, 1.0, w).R / gg.ARCSEC, 1)
    65.3
    >>> est, terms = gg.fit_compensated(psi, 1.0, w, xi=xi, sources=("nonlinearity", "damping", "nonisochronism"))
    >>> round(est.R / gg.ARCSEC, 1), round(terms["damping"] / gg.ARCSEC, 1)
    (59.9, 5.4)
    """
    psi = v.checked_record(psi)
    if isinstance(sources, str) or not isinstance(sources, (tuple, list, set, frozenset)) \
            or not all(isinstance(x, str) for x in sources):
        raise ValueError(f"sources must be a tuple of error source names, of {list(SOURCES)}; got {sources!r:.80}")
    sources = tuple(sources)
    unknown = set(sources) - set(SOURCES)
    if unknown:
        raise ValueError(f"unknown error sources {sorted(unknown)}; allowed: {list(SOURCES)}")
    if not sources:
        raise ValueError(f"sources must name at least one error source to compensate, of {list(SOURCES)}")
    iterations = v.integer(iterations, "iterations", 1, MAX_ITERATIONS)
    raw = fit_lsq(psi, dt, omega)
    states_at = error_state_map(psi.shape[-1], dt, omega, xi=xi, d_omega=d_omega, D=D, tau=tau)
    amplitude, phase = _swing(raw.amplitude), np.asarray(raw.phase)
    for _ in range(iterations):
        states = states_at(amplitude, phase)
        total = sum(states[name] for name in sources)
        amplitude, phase = amplitude_phase(raw.Ac - total[..., 1], raw.As - total[..., 2])
        amplitude = _swing(amplitude, corrected=True)
    states = states_at(amplitude, phase)
    terms = {name: states[name][..., 0] for name in sources}
    if psi.ndim == 1:
        terms = {name: float(value) for name, value in terms.items()}
        return fit_lsq(_compensate(psi, terms), dt, omega), terms
    total = sum(terms.values()) if terms else np.zeros(psi.shape[0])
    if not np.all(np.isfinite(total)):
        raise ValueError("the error terms must be finite")
    return fit_lsq(psi - np.asarray(total)[:, None], dt, omega), terms


INSTRUMENT_SOURCES = ("nonlinearity", "damping", "nonisochronism")
"""What an instrument can compensate: the terms it can evaluate from its own fit and a damping
calibration (not the frequency mismatch, which it would simply remove, nor the disturbance)."""


def phase_grid(m: int = 36) -> np.ndarray:
    """m initial phases spread evenly over a full turn, [0, 2 pi): a uniform phase distribution.

    Parameters
    ----------
    m : int
        Number of phases, >= 1.

    Returns
    -------
    numpy.ndarray, (m,)
        Radians.

    Raises
    ------
    ValueError
        ``m`` not an integer >= 1.

    Examples
    --------
    >>> from gyrograv.estimators.compensation import phase_grid
    >>> phase_grid(4) / 3.141592653589793
    array([0. , 0.5, 1. , 1.5])
    """
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
        raise ValueError(f"m must be an integer >= 1, got {m!r}")
    return 2 * math.pi * np.arange(m) / m


def errors_over_phases(scenario, observation_periods: float, betas, *, xi_errors=(0.1,),
                       sources=INSTRUMENT_SOURCES, iterations: int = 2) -> dict:
    """Noise-free errors of R-hat at every initial phase: uncompensated, compensated with the true
    parameters, and compensated as an instrument with each relative damping-calibration error.

    One record per phase is simulated from the full pendulum (all four of the scenario's record
    sources on, no noise, :meth:`Scenario.simulate_record` with ``phase`` replaced) and fitted at
    the frequency the scenario's estimator uses. The instrument runs :func:`fit_compensated`
    told xi (1 + e) for each e of ``xi_errors`` (and no frequency error or disturbance); the
    true-parameter compensation subtracts the five first-order terms at the true A, beta, xi,
    Delta omega, D and tau (:func:`gyrograv.errors.error_state_map`).

    Parameters
    ----------
    scenario : Scenario
    observation_periods : float
        The record's length in periods.
    betas : array_like, (m,)
        Initial phases, radians.
    xi_errors : tuple of float
        Relative errors of the damping told to the instrument, each > -1.
    sources : tuple of str
        The terms the instrument subtracts.
    iterations : int
        As :func:`fit_compensated`.

    Returns
    -------
    dict
        Arrays of shape (m,), the errors of R-hat in radians, under the keys
        ``"uncompensated"``, ``"true parameters"`` and, for each e of ``xi_errors``, e (a float).

    Raises
    ------
    ValueError
        Empty or non-finite ``betas``, or an error of -1 or less.

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.compensation import errors_over_phases, phase_grid
    >>> out = errors_over_phases(gg.NOMINAL, 1.0, phase_grid(2))
    >>> list(out), [round(float(x) / gg.ARCSEC, 1) for x in out["uncompensated"]]
    (['uncompensated', 'true parameters', 0.1], [13.3, -4.7])
    """
    from dataclasses import replace

    betas = np.asarray(betas, dtype=float)
    if betas.ndim != 1 or betas.size < 1 or not np.all(np.isfinite(betas)):
        raise ValueError("betas must be a non-empty 1-d array of finite phases")
    errors_ = tuple(float(v.finite_real(e, "xi_errors")) for e in xi_errors)
    if any(e <= -1 for e in errors_):
        raise ValueError(f"xi_errors must be > -1 (a damping told >= 0), got {errors_!r}")
    sc = scenario
    records = []
    for beta in betas:
        _, psi, omega = replace(sc, phase=float(beta)).simulate_record(observation_periods)
        records.append(psi)
    records = np.array(records)
    dt = sc.sampling_step
    raw = fit_lsq(records, dt, omega)
    out = {"uncompensated": np.asarray(raw.R) - sc.R}
    states = error_state_map(records.shape[-1], dt, omega, xi=sc.damping, d_omega=sc.frequency_mismatch,
                             D=sc.disturbance_D, tau=sc.disturbance_tau)(np.full_like(betas, sc.amplitude), betas)
    out["true parameters"] = out["uncompensated"] - sum(states[name][:, 0] for name in SOURCES)
    for e in errors_:
        est, _ = fit_compensated(records, dt, omega, xi=(1 + e) * sc.damping, sources=sources, iterations=iterations)
        out[e] = np.asarray(est.R) - sc.R
    return out
