"""The classical gyro methods on the same precession oscillation: turning points and transits.

Pendulous north-seeking gyros (the Wild GAK1 of Williams & Belling 1967, and Logan 1986 for the
instrument's field procedures) are read by one of two methods that need no model fit:

**Turning-point (reversal-point) method with the Schuler mean.** The scale readings u_1, u_2,
u_3, ... at successive turning points of the swing are combined three at a time,
N = (u_1 + 2 u_2 + u_3) / 4, the Schuler mean, which cancels a damping that shrinks the swing
geometrically to first order; the estimate is the average of the Schuler means. Here each
turning point is located as the extremum of a quartic fitted to the samples within a twelfth of
a period of the extreme sample (the period itself is measured from the record): a parabola
would misread a sinusoid's extreme by its x^4 term, several arcseconds for a degree-sized swing.

**Transit (timing) method.** With the scale zero within the swing, the oscillation
psi = R + a sin(theta) spends T_+ = T (pi + 2 arcsin(R/a)) / (2 pi) above the zero and
T_- = T (pi - 2 arcsin(R/a)) / (2 pi) below it in each period, so the difference of the two
durations, dt = T_+ - T_-, gives R = a sin(pi dt / (2 T)), about (pi a / 2T) dt: the classical
"N = c a dt" with c = pi / (2T). The durations come from interpolated zero crossings, the
amplitude a from the turning points, the period T from the crossings themselves. (Both
formulas are derived here from the model, so they do not rest on the citations.)

Neither method needs the frequency or the damping to be told; the transit method needs the
sensor's zero to lie within the swing (|R| < a).

Both take the record as logged: a uniform step ``dt`` or the sample times ``t`` themselves
(jitter, gaps, any epoch), and both drop spikes first (:func:`gyrograv.spikes.find_spikes`),
since a wild reading at a turning point or beside a crossing moves their R by tens of
arcseconds. Their standard errors count the turning points and crossings that neighbouring
parts share (:func:`band_mean_standard_error`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .. import _validation as v
from ..result import Result
from ..recordings.spikes import find_spikes

__all__ = ["ClassicalEstimate", "turning_points", "fit_turning_points", "fit_transit", "model_bias", "DAMPING_BIAS_LEVEL",
           "band_mean_standard_error",
           "band_matrix"]

QUARTIC_SAMPLES = 5
"""Fewest samples in a turning point's window: the quartic has five coefficients."""

SPIKE_SAMPLES_PER_PERIOD = 60
"""Fewest samples per period for which spikes are looked for (``reject_spikes``): the local
quartic of :func:`gyrograv.spikes.find_spikes` follows the swing to well within the noise up to
7 s steps at the nominal 420 s period (60 samples per period), and not at 10 s, where it flags
clean samples at the ends of the record. Coarser records are read as they are."""


@dataclass(frozen=True)
class ClassicalEstimate(Result):
    """R from a classical method, with its standard error (radians).

    Attributes
    ----------
    R : float
        The estimate, the mean of ``parts``.
    standard_error : float
        Its standard error from the scatter of the parts, allowing for the readings that
        neighbouring parts share (:func:`band_mean_standard_error`); inf for fewer than three.
    parts : numpy.ndarray
        The values averaged: Schuler means, or one R per period of transits.
    method : str
        ``"turning-points"`` or ``"transit"``.
    dof : int
        Degrees of freedom of the standard error, K - 2 for K parts (the scatter of the parts
        less a level and the alternation that damping leaves, :func:`band_mean_standard_error`):
        with few of them the standard error is itself uncertain (a 95 % interval is
        R +/- t_{0.975, dof} SE, not R +/- 2 SE), so a caller can warn when it is small.
        0 (and an infinite standard error) for fewer than three parts.
    rejected : int
        Samples dropped as spikes before the method ran.
    part_times : numpy.ndarray
        The time of each part (its middle reading), s from the first sample.
    readings_t, readings : numpy.ndarray
        What the method read off the record, s from the first sample and radians: the turning
        points, or the zero crossings (whose values are 0).

    Notes
    -----
    R is the only parameter the method estimates: ``parameters`` and ``standard_errors`` are
    ``{"R": R}`` and ``{"R": standard_error}``. ``converged`` is True: the method reads and averages,
    with nothing to iterate (a record too short for a standard error shows as an infinite one).
    ``fitted(t)`` raises: the method fits no curve.

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> t = np.arange(3000.0)
    >>> est = gg.fit_turning_points(1e-4 + 1e-2 * np.cos(2 * np.pi * t / 300), 1.0)
    >>> est.parameters == {"R": est.R}, est.converged
    (True, True)
    """

    R: float
    standard_error: float
    parts: np.ndarray
    method: str
    dof: int
    rejected: int = 0
    part_times: np.ndarray = field(default_factory=lambda: np.empty(0))
    readings_t: np.ndarray = field(default_factory=lambda: np.empty(0))
    readings: np.ndarray = field(default_factory=lambda: np.empty(0))

    @property
    def parameters(self) -> dict:
        """R alone, the only parameter the method estimates."""
        return {"R": self.R}

    @property
    def standard_errors(self) -> dict:
        """The standard error of R alone."""
        return {"R": self.standard_error}

    @property
    def converged(self) -> bool:
        """Always True, as nothing is iterated (class docstring)."""
        return True

    def fitted(self, t):
        """Not defined, at any times ``t``: the classical methods read points off the record (``readings``)
        and fit no curve. Raises ``ValueError``."""
        raise ValueError(f"method {self.method!r} fits no curve (it reads turning points or crossings)")

    def _items(self):
        from .._display import angle_pm

        return [("method", repr(self.method)), ("R", angle_pm(self.R, self.standard_error)),
                ("parts", f"{np.size(self.parts)} ({self.dof} degrees of freedom)"), ("rejected", str(self.rejected))]

    def __repr__(self) -> str:
        from .._display import call

        return call("ClassicalEstimate", self._items())

    def summary(self) -> str:
        """A readable report in arcseconds."""
        from .._display import lines

        return lines(self._items())


def _crossings(psi, t, level):
    """Interpolated times at which psi crosses ``level``, and the direction (+1 up, -1 down)."""
    d = psi - level
    below = d < 0  # a crossing joins a sample below the level to one at or above it (never 0 to -0)
    idx = np.flatnonzero(below[:-1] != below[1:])
    frac = d[idx] / (d[idx] - d[idx + 1])
    return t[idx] + frac * (t[idx + 1] - t[idx]), np.where(d[idx + 1] > d[idx], 1, -1)


def _record(psi, dt, t, name):
    """A validated record (n,), its sample times from 0, the epoch, and the uniform step or None."""
    psi = v.checked_record(psi)
    if psi.ndim != 1:
        raise ValueError(f"{name} takes one record of shape (n,), got shape {psi.shape}")
    grid, epoch, step = v.time_grid(psi.size, dt, t)
    return psi, grid, epoch, step


def _level(psi):
    """The record's largest |value| (1 for an all-zero record): the methods run on psi / level,
    so that no sum or difference of readings overflows, and their answers are scaled back."""
    level = float(np.max(np.abs(psi)))
    return level if level > 0 else 1.0


def _in_units(est: ClassicalEstimate, level: float) -> ClassicalEstimate:
    return dataclasses.replace(est, R=est.R * level, standard_error=est.standard_error * level,
                               parts=est.parts * level, readings=est.readings * level)


def _without_spikes(psi, grid, step, reject_spikes):
    """The record with the samples :func:`find_spikes` flags left out (they become gaps).

    Only where the swing is resolved (:data:`SPIKE_SAMPLES_PER_PERIOD`, the period from the
    mid-level crossings); a record too short to show a period is left to the method to refuse.
    """
    if not reject_spikes:
        return psi, grid, step, 0
    crossings, _ = _crossings(psi, grid, 0.5 * (psi.max() + psi.min()))
    if crossings.size < 2:
        return psi, grid, step, 0
    d = step if step is not None else float(np.median(np.diff(grid)))
    if 2 * np.mean(np.diff(crossings)) < SPIKE_SAMPLES_PER_PERIOD * d:
        return psi, grid, step, 0
    spikes = find_spikes(psi, grid)
    rejected = int(spikes.sum())
    if rejected == 0:
        return psi, grid, step, 0
    keep = ~spikes
    if keep.sum() < v.MIN_SAMPLES:
        raise ValueError(f"{rejected} of {psi.size} samples were judged spikes; too few are left to read")
    return psi[keep], grid[keep], None, rejected


def turning_points(psi, dt=None, *, t=None) -> tuple[np.ndarray, np.ndarray]:
    """Times and readings of the turning points of one record.

    Crossings of the record's mid-level split it into half-swings; in each, the extreme sample
    is refined as the extremum of a quartic fitted, in time, to the samples within +/- h of it,
    h a twelfth of the period measured from the crossings (rounded to a whole number of
    sampling steps, and at least three; the median step when the steps vary). The partial
    half-swings at either end count when the whole window lies inside the record.

    Parameters
    ----------
    psi : array_like, shape (n,)
        The record, radians.
    dt : float, optional
        Uniform sampling step, s (positional, as before).
    t : array_like, shape (n,), optional
        The sample times as logged, s, strictly increasing: jitter, gaps and any epoch are
        allowed. Give exactly one of ``dt`` and ``t``.

    Returns
    -------
    times, readings : numpy.ndarray
        The turning points' times (on the clock of ``t``; from the first sample for ``dt``)
        and the readings there, radians.

    Raises
    ------
    ValueError
        If ``psi`` reaches beyond ``MAX_ANGLE`` (1e100 rad), where the quartics'
        coefficients overflow; if the record has no complete half-swing, if a turning point's window holds fewer
        than five samples (a gap at a turning point: the quartic cannot be fitted), or if a
        turning point inside the record cannot be located (the sequence of turning points
        would otherwise skip one and the Schuler means pair the wrong readings).

    Examples
    --------
    Four periods of 100 s have eight turning points, 50 s apart:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(400, 1.0)
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=2 * np.pi / 100,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> times, readings = gg.turning_points(psi, 1.0)
    >>> len(times), [round(float(s)) for s in np.diff(times)[:3]]
    (8, [50, 50, 50])
    """
    psi, grid, epoch, step = _record(psi, dt, t, "turning_points")
    v.bounded_angles(psi, "psi", "the quartics' coefficients overflow")  # fit_turning_points and fit_transit rescale
    times, u = _turning_points(psi, grid, step, epoch)
    return times + epoch, u


def _turning_points(psi, t, step, epoch=0.0):
    """:func:`turning_points` on validated input: ``t`` increasing, ``step`` the uniform step or None."""
    d = step if step is not None else float(np.median(np.diff(t)))
    mid = 0.5 * (psi.max() + psi.min())
    times, _ = _crossings(psi, t, mid)
    if times.size < 2:
        raise ValueError("the record contains no complete half-swing (fewer than two mid-level crossings); it is too short")
    period = 2 * np.mean(np.diff(times))
    half_window = max(3, int(round(period / 12 / d)))  # in steps; the window itself is in time
    half = half_window * d
    tol = 1e-9 * d  # the stamps' rounding: a sample exactly h away is in the window
    edges = np.concatenate([[t[0] - d], times, [t[-1] + d]])
    tp_t, tp_u = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        inside = np.flatnonzero((t > a) & (t < b))
        if inside.size < 3:
            continue
        k = inside[np.argmax(np.abs(psi[inside] - mid))]
        if t[k] - half < t[0] - tol or t[k] + half > t[-1] + tol:
            continue  # the extreme of a partial half-swing at an end of the record
        window = np.flatnonzero(np.abs(t - t[k]) <= half + tol)
        if window.size < QUARTIC_SAMPLES:
            raise ValueError(
                f"the turning point near t = {epoch + t[k]:.9g} s has {window.size} sample(s) within +/- {half:.6g} s "
                f"(a twelfth of the period) and the quartic needs >= {QUARTIC_SAMPLES}: the record has a gap there")
        tau = (t[window] - t[k]) / (half_window * d)
        coeffs = np.polyfit(tau, psi[window], 4)
        roots = np.roots(np.polyder(coeffs))
        real = roots[np.abs(roots.imag) < 1e-9].real
        real = real[np.abs(real) <= 1.0]
        if real.size == 0:
            raise ValueError(f"the turning point near t = {epoch + t[k]:.9g} s could not be located: the quartic "
                             "fitted around it has no extremum within its window")
        x = real[np.argmin(np.abs(real))]
        tp_t.append(t[k] + x * half_window * d)
        tp_u.append(float(np.polyval(coeffs, x)))
    if not tp_u:
        raise ValueError("no turning point could be located in the record")
    return np.array(tp_t), np.array(tp_u)


def band_mean_standard_error(parts) -> tuple[float, int]:
    """Standard error and degrees of freedom of the mean of K parts that share readings as Schuler means do.

    Parameters
    ----------
    parts : array_like, shape (K,)
        N_k = (u_k + 2 u_{k+1} + u_{k+2}) / 4, k = 1..K, from K + 2 readings u_j (turning
        points; for the transit method, the crossing times with alternate signs, below).

    Returns
    -------
    standard_error : float
        inf for K < 3.
    dof : int
        K - 2 (0 for K < 3).

    Notes
    -----
    Consecutive Schuler means share two of their three turning points, so they are correlated,
    and std(N) / sqrt(K), which treats them as independent, is too small: 0.55 of the truth
    for K = 5, tending to sqrt(3/8) = 0.61 for long records.

    *The variance.* Let each reading u_j carry an independent error e_j of variance s^2 (each
    turning point is read from its own samples, half a period from the next). With M the
    K x (K + 2) band matrix whose row k holds 1, 2, 1 in columns k, k+1, k+2, N = M u / 4 and

        R-hat = mean(N) = c' u,   c = M' 1 / (4 K),   Var R-hat = s^2 c'c,

    c = (1, 3, 4, ..., 4, 3, 1) / (4 K) for K >= 2, so c'c = (16 K - 12) / (16 K^2).

    *The plain scatter.* The signal is the same in every N_k, so N - Nbar 1 = P M e / 4 with
    P = I - 1 1' / K, and E[sum_k (N_k - Nbar)^2] = (s^2 / 16) trace(P M M' P)
    = (s^2 / 16) trace(P M M'), with trace(P M M') = 6 K - 16 + 12 / K. So
    s1^2 = 16 sum_k (N_k - Nbar)^2 / trace(P M M') is unbiased, and so is
    SE1^2 = s1^2 c'c = 3.3 std(N)^2 / K for K = 5. But that sum of squares is not a scaled
    chi-square (P M M' P is not a multiple of P): its Satterthwaite degrees of freedom are
    2.25 for K = 5, not K - 1 = 4, and R-hat +/- 2 SE1 covers R in 84.8 % of records
    (simulated), against the 88.4 % that t with 4 degrees of freedom promises.

    *What is used.* The covariance of N is known up to s^2, Cov N = s^2 Sigma,
    Sigma = M M' / 16, so the scatter is measured in its metric instead: with the generalized
    least-squares fit of N by X b and residual r = N - X b-hat,

        s^2-hat = r' Sigma^-1 r / (K - p),   SE = s-hat sqrt(c'c),

    which is exactly s^2 chi^2_{K-p} / (K - p) for Gaussian errors, so R-hat +/- t SE with
    K - p degrees of freedom has its stated coverage (R-hat stays the classical mean of the
    Schuler means; only s is estimated this way). X holds a level and the alternation
    (-1)^k (p = 2): the damping leaves exactly such a pattern in the Schuler means,
    N_k - R = (-1)^k A r^k (1 - r)^2 / 4 for a swing that shrinks by r per half period
    (0.04 arcsec at the nominal damping), and the metric Sigma^-1 weights an alternating
    pattern heavily (it is one that independent readings hardly make), so with the level
    alone (p = 1) the nominal damping made the standard error 5.6 times too large over 10.5
    periods (K = 19).
    The degrees of freedom are therefore K - 2.

    *Transit parts* have the same structure: part_j = a sin(pi (T_+ - T_-) / (2 T)) with
    T_+ - T_- = -/+ (t_j - 2 t_{j+1} + t_{j+2}), the sign alternating with the direction of
    crossing j, so to first order its error is proportional to f_j + 2 f_{j+1} + f_{j+2} with
    f_j = (-1)^(j+1) e_j, e_j the independent errors of the crossing times (of nearly equal
    variance: linear interpolation between two samples).

    Examples
    --------
    >>> from gyrograv.estimators.classical import band_mean_standard_error
    >>> se, dof = band_mean_standard_error([1.0, 2.0, 1.5, 1.2, 1.8])
    >>> round(se, 3), dof
    (0.629, 3)
    """
    parts = np.asarray(parts, dtype=float)
    K = parts.size
    if K < 3:
        return float("inf"), 0
    M = band_matrix(K)
    c = M.sum(axis=0) / (4 * K)
    G = np.linalg.inv(M @ M.T / 16)  # the inverse covariance of the parts, over s^2
    X = np.column_stack([np.ones(K), (-1.0) ** np.arange(K)])  # level, and the alternation damping leaves
    r = parts - X @ np.linalg.solve(X.T @ G @ X, X.T @ G @ parts)
    s2 = float(r @ G @ r) / (K - 2)
    return float(np.sqrt(s2 * (c @ c))), K - 2


def band_matrix(K):
    """The K x (K + 2) band matrix with rows [1 2 1].

    Parameters
    ----------
    K : int
        Number of rows (parts).

    Returns
    -------
    numpy.ndarray, (K, K + 2)

    Examples
    --------
    >>> from gyrograv.estimators.classical import band_matrix
    >>> band_matrix(2)
    array([[1., 2., 1., 0.],
           [0., 1., 2., 1.]])
    """
    M = np.zeros((K, K + 2))
    for k in range(K):
        M[k, k:k + 3] = (1.0, 2.0, 1.0)
    return M


def fit_turning_points(psi, dt=None, *, t=None, reject_spikes: bool = True) -> ClassicalEstimate:
    """R by the turning-point method: the mean of the Schuler means (u_k + 2 u_{k+1} + u_{k+2}) / 4.

    Needs at least three turning points (a record of somewhat more than one period), and five
    (three Schuler means) for a finite standard error.

    Parameters
    ----------
    psi : array_like, shape (n,)
        The record, radians.
    dt : float, optional
        Uniform sampling step, s (positional, as before).
    t : array_like, shape (n,), optional
        The sample times as logged, s (jitter, gaps, any epoch). Give exactly one of ``dt``, ``t``.
    reject_spikes : bool
        Drop the samples :func:`gyrograv.spikes.find_spikes` flags first (default); they
        become gaps, and ``rejected`` says how many. Done only for records with at least
        :data:`SPIKE_SAMPLES_PER_PERIOD` = 60 samples per period (steps up to 7 s at the
        nominal 420 s period); coarser ones are read as they are.

    Returns
    -------
    ClassicalEstimate
        With the standard error of :func:`band_mean_standard_error`.

    Raises
    ------
    ValueError
        As :func:`turning_points`, and for fewer than three turning points.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(400, 1.0)
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=2 * np.pi / 100,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> est = gg.fit_turning_points(psi, 1.0)
    >>> len(est.parts), est.dof, abs(est.R - 60 * gg.ARCSEC) < 3 * est.standard_error
    (6, 4, True)
    """
    psi, grid, epoch, step = _record(psi, dt, t, "fit_turning_points")
    level = _level(psi)
    psi = psi / level
    psi, grid, step, rejected = _without_spikes(psi, grid, step, reject_spikes)
    tp, u = _turning_points(psi, grid, step, epoch)
    if u.size < 3:
        raise ValueError(f"the turning-point method needs >= 3 turning points, the record has {u.size}; observe longer")
    schuler = (u[:-2] + 2 * u[1:-1] + u[2:]) / 4
    se, dof = band_mean_standard_error(schuler)
    return _in_units(ClassicalEstimate(float(np.mean(schuler)), se, schuler, "turning-points", dof, rejected,
                                       part_times=tp[1:-1], readings_t=tp, readings=u), level)


def fit_transit(psi, dt=None, *, t=None, reject_spikes: bool = True) -> ClassicalEstimate:
    """R by the transit method from the durations above and below the sensor's zero (module docstring).

    Needs the zero within the swing and at least three zero crossings (one full period), and
    five (three parts) for a finite standard error. Parameters as :func:`fit_turning_points`; the standard error allows for the crossings that
    consecutive parts share (:func:`band_mean_standard_error`).

    Parameters
    ----------
    psi, dt, t, reject_spikes
        As :func:`fit_turning_points`.

    Returns
    -------
    ClassicalEstimate

    Raises
    ------
    ValueError
        A swing that does not cross the zero, fewer than three crossings, or as
        :func:`turning_points`.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(400, 1.0)
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=2 * np.pi / 100,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> est = gg.fit_transit(psi, 1.0)
    >>> est.method, abs(est.R - 60 * gg.ARCSEC) < 3 * est.standard_error
    ('transit', True)
    """
    psi, grid, epoch, step = _record(psi, dt, t, "fit_transit")
    level = _level(psi)
    psi = psi / level
    psi, grid, step, rejected = _without_spikes(psi, grid, step, reject_spikes)
    times, direction = _crossings(psi, grid, 0.0)
    if times.size < 3:
        raise ValueError("the transit method needs >= 3 crossings of the sensor's zero (the zero must lie "
                         f"within the swing, |R| < amplitude); the record has {times.size}")
    _, u = _turning_points(psi, grid, step, epoch)
    parts, middles = [], []
    for j in range(times.size - 2):
        first, second = times[j + 1] - times[j], times[j + 2] - times[j + 1]
        above, below = (first, second) if direction[j] > 0 else (second, first)
        period = first + second
        # the amplitude of this swing: half the range of the turning points around it
        near = u[np.argsort(np.abs(np.arange(u.size) - (j + 1)))[:2]] if u.size >= 2 else u
        a = 0.5 * abs(near.max() - near.min()) if near.size == 2 else np.nan
        if not np.isfinite(a) or a == 0:
            continue
        parts.append(a * np.sin(np.pi * (above - below) / (2 * period)))
        middles.append(times[j + 1])
    if not parts:
        raise ValueError("no complete period of transits with a measured amplitude in the record")
    parts = np.array(parts)
    se, dof = band_mean_standard_error(parts)
    return _in_units(ClassicalEstimate(float(np.mean(parts)), se, parts, "transit", dof, rejected,
                                       part_times=np.array(middles), readings_t=times, readings=np.zeros_like(times)),
                     level)


DAMPING_BIAS_LEVEL = 0.5
"""A model bias above this many standard errors gives the damping warning of :func:`model_bias`
(at half a standard error, +/-2 SE covers the truth with probability 93 % instead of 95 %)."""


def model_bias(method: str, curve, t, R: float) -> float:
    """The error of a classical method on the noiseless record ``curve`` (rad, at times ``t``) whose R is ``R``.

    The turning-point and transit methods assume an undamped swing of constant amplitude: the
    transit method takes each swing's amplitude from the turning points around it, and the
    durations above and below the zero from crossings of a decaying swing. On a damped record
    both are biased, by an amount noise does not average away. Run on the fitted model of the
    record (the joint fit's curve, noise-free), the method's result minus the model's R is that
    bias, to first order in the misfit. ``method`` is ``"transit"`` or ``"turning-points"``.
    Returns NaN where the method cannot run on the curve.

    Parameters
    ----------
    method : {"transit", "turning-points"}
    curve : array_like, (n,)
        A noiseless record, radians.
    t : array_like, (n,)
        Its times, s.
    R : float
        The curve's R, radians.

    Returns
    -------
    float
        Radians (NaN where the method cannot run).

    Examples
    --------
    On a swing damped by 1e-3 1/s the transit method is biased by a few arcseconds, the
    turning-point method far less:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.classical import model_bias
    >>> t = gg.sample_times(400, 1.0)
    >>> curve = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=2 * np.pi / 100, xi=1e-3)
    >>> [round(model_bias(m, curve, t, 60 * gg.ARCSEC) / gg.ARCSEC, 1) for m in ("turning-points", "transit")]
    [0.1, 3.2]
    """
    if method not in ("transit", "turning-points"):
        raise ValueError(f"method must be 'transit' or 'turning-points', got {method!r}")
    run = fit_transit if method == "transit" else fit_turning_points
    try:
        return float(run(np.asarray(curve, dtype=float), t=np.asarray(t, dtype=float), reject_spikes=False).R) - float(R)
    except ValueError:
        return float("nan")
