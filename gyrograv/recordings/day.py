"""A day of recordings in one view: the files' R combined, and the damping in an engineer's terms.

:func:`combine` takes the R and standard error of each file and gives their inverse-variance
weighted mean, its standard error, the scatter, and the Birge ratio: the chi-square of the
files about the mean over its degrees of freedom says whether they agree within their
standard errors (about 1 when they do; well above 1 when the day drifts or the standard
errors are too small). :func:`damping_per_period` turns the fitted damping rate xi (1/s) into
the logarithmic decrement per period and the per cent of amplitude lost per period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Combined", "combine", "damping_per_period", "AGREEMENT_LEVEL"]

AGREEMENT_LEVEL = 0.05
"""The files are said to disagree when the chi-square of their R about the weighted mean has an
upper-tail probability below this."""


@dataclass(frozen=True)
class Combined:
    """R combined over files (radians, like the inputs).

    Attributes
    ----------
    n : int
        Files combined (those with a finite R and a positive finite standard error).
    mean, standard_error : float
        The inverse-variance weighted mean of R and its standard error, 1/sqrt(sum of weights):
        right when the files' standard errors are and the files measure one R.
    scatter : float
        The (unweighted) standard deviation of the files' R (NaN for one file).
    chi2, dof : float, int
        sum((R_i - mean)^2 / se_i^2), and n - 1.
    reduced_chi2, birge_ratio : float
        chi2 / dof, and its square root (the factor by which the scatter exceeds the standard errors).
    p_value : float
        The upper-tail probability of chi2 with dof degrees of freedom.
    agree : bool or None
        Whether p_value >= :data:`AGREEMENT_LEVEL` (None with fewer than two files).

    Examples
    --------
    >>> from gyrograv.recordings.day import combine
    >>> day = combine([1.0, 1.2, 0.9], [0.1, 0.1, 0.2])
    >>> day.n, round(day.mean, 4), round(day.standard_error, 4), day.agree
    (3, 1.0778, 0.0667, True)
    """

    n: int
    mean: float
    standard_error: float
    scatter: float
    chi2: float
    dof: int
    reduced_chi2: float
    birge_ratio: float
    p_value: float
    agree: bool | None


def combine(R, standard_error) -> Combined:
    """Combine the files' R by inverse-variance weighting (module docstring).

    Parameters
    ----------
    R, standard_error : array_like, (m,)
        Each file's estimate and its standard error (any one unit). Files whose R is not finite or
        whose standard error is not positive and finite are left out (``n`` counts the rest).

    Raises
    ------
    ValueError
        If the shapes differ or no file can be combined.

    Returns
    -------
    Combined

    Examples
    --------
    >>> from gyrograv.recordings.day import combine
    >>> day = combine([1.0, 1.2, 0.9], [0.1, 0.1, 0.2])
    >>> day.dof, round(day.chi2, 3), round(day.p_value, 3)
    (2, 2.889, 0.236)
    """
    from scipy.special import chdtrc

    r = np.asarray(R, dtype=float).ravel()
    s = np.asarray(standard_error, dtype=float).ravel()
    if r.shape != s.shape:
        raise ValueError(f"R and standard_error must have the same length, got {r.size} and {s.size}")
    use = np.isfinite(r) & np.isfinite(s) & (s > 0)
    if not use.any():
        raise ValueError("no file has a finite R with a positive finite standard error to combine")
    r, s = r[use], s[use]
    w = 1.0 / s**2
    mean = float(np.sum(w * r) / np.sum(w))
    se = float(1.0 / math.sqrt(float(np.sum(w))))
    n = int(r.size)
    if n < 2:
        return Combined(n, mean, se, math.nan, 0.0, 0, math.nan, math.nan, math.nan, None)
    chi2 = float(np.sum(w * (r - mean) ** 2))
    dof = n - 1
    p = float(chdtrc(dof, chi2))
    return Combined(n, mean, se, float(np.std(r, ddof=1)), chi2, dof, chi2 / dof, math.sqrt(chi2 / dof), p,
                    p >= AGREEMENT_LEVEL)


def damping_per_period(xi, period, xi_se=math.nan):
    """The damping per period: (log decrement, its SE, per cent of amplitude lost per period, its SE).

    The logarithmic decrement is delta = xi T (the amplitude falls by exp(-delta) each period);
    the loss per period is 100 (1 - exp(-delta)) %. The standard error of delta is T se(xi): the
    period's relative error is orders of magnitude below xi's on any record that measures the
    damping, and is left out.

    Parameters
    ----------
    xi : float
        Damping, 1/s.
    period : float
        s.
    xi_se : float
        Standard error of xi, 1/s (NaN: unknown).

    Returns
    -------
    tuple of float

    Examples
    --------
    >>> from gyrograv.recordings.day import damping_per_period
    >>> [round(x, 4) for x in damping_per_period(2.5e-5, 420.0, 1e-6)]
    [0.0105, 0.0004, 1.0445, 0.0416]
    """
    xi, period, xi_se = float(xi), float(period), float(xi_se)
    delta = xi * period
    delta_se = period * xi_se
    return delta, delta_se, 100.0 * -math.expm1(-delta), 100.0 * math.exp(-delta) * delta_se
