"""Least-squares estimation of the state of model (4): equations (4)-(7) of the paper.

Model (4), sampled at t_i = (i - 1) dt with gamma = omega dt:

    psi_i = R + Ac sin(gamma (i-1)) + As cos(gamma (i-1)),   i = 1..n,

with Ac = A cos(beta), As = A sin(beta). The least-squares functional (5)
is minimised by the solution of the normal equations (6), c x = z. This
module solves the same problem with a numerically stable route (a QR
factorisation of the n x 3 design matrix, never forming c), which is the
reference for the paper's own closed-form route in :mod:`gyrograv.cofactor`.

Solvability (our derivation; see notebook 1): the columns 1, sin(gamma k),
cos(gamma k), k = 0..n-1, span the same space as 1, z**k, conj(z)**k with
z = exp(i gamma). These are three columns of a Vandermonde matrix with
nodes 1, z, conj(z); with n >= 3 rows it has full rank exactly when the
nodes are distinct, i.e. when z != 1 and z != conj(z). Hence (6) has a
unique solution if and only if

    n >= 3  and  gamma is not an integer multiple of pi.

This is the paper's first condition (7), alpha != k pi; its second
condition is implied by the first (see :func:`is_solvable`).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_triangular

from .. import _validation as v
from .._precision import EPS
from ..model.motion import signal
from ..result import Result

__all__ = [
    "LSQEstimate",
    "LSQOperator",
    "lsq_operator",
    "is_solvable",
    "fit_lsq",
    "stamped_operator",
    "design_matrix",
    "regressors",
    "amplitude_phase",
    "amplitude_phase_standard_errors",
    "MAX_CONDITION",
    "require_conditioning",
    "check_gamma",
    "make_estimate",
    "residual_standard_error",
    "memoised_operators",
    "clear_operator_memo",
]

MAX_CONDITION = 1.0 / (1e3 * EPS)
"""Largest 2-norm condition number of the design matrix that :func:`fit_lsq` accepts (~4.5e12).

Above it a double-precision solution has fewer than about three correct
digits: gamma is then numerically a multiple of pi, or the record covers a
vanishing fraction of a period, and the fit raises ``ValueError``.
"""

_SOLVABILITY_ULPS = 8.0


@dataclass(frozen=True)
class LSQEstimate(Result):
    """State estimate x = [R, Ac, As] of model (4), with amplitude and phase, and their standard errors.

    For one record every field is a float; for a batch of m records every
    field is an array of shape (m,).

    Attributes
    ----------
    R : float or ndarray
        Estimate of R^N, radians.
    Ac, As : float or ndarray
        Estimates of A cos(beta) and A sin(beta), radians, at the first sample.
    amplitude : float or ndarray
        A-hat = sqrt(Ac**2 + As**2), radians.
    phase : float or ndarray
        beta-hat by the paper's rule: arcsin(As/A) if Ac >= 0, pi - arcsin(As/A)
        if Ac < 0; it lies in (-pi/2, 3 pi/2]. Where the amplitude is exactly 0
        the phase is undefined and reported as 0.
    omega : float
        The frequency the estimator assumed, rad/s (NaN where it was not given).
    epoch : float
        The first time stamp the estimator was given, s (0 for a step ``dt``): :meth:`fitted` takes
        times on that clock (``gyrograv.result``).

    Notes
    -----
    The standard errors assume white noise whose variance is estimated from the record's own
    residuals, sigma-hat^2 = RSS / (n - 3) (NaN for n = 3, where no residual is left):
    ``covariance`` is sigma-hat^2 (H^T H)^-1 over [R, Ac, As], ``standard_error`` is R's. For one
    record it is computed with the fit; for a batch, when first asked for, from the records the
    estimate was made from (which the estimate holds, not a copy: a batch fit stays one pass over
    the data when only R is wanted). A batch changed in place before its standard error is read is
    detected, and reading it then raises ``ValueError``.

    ``parameters`` are R, Ac, As, A and beta; the standard errors of A and beta come from the
    covariance of (Ac, As) by the delta method (the Jacobian of A = hypot(Ac, As), beta =
    atan2(As, Ac)). They mean what they say while A is many standard errors above zero (tested by
    Monte Carlo); near A = 0 the amplitude's distribution is Rician and the phase's nearly uniform,
    so no standard error describes them, and at A = 0 exactly they are NaN. ``converged`` is True:
    least squares has nothing to iterate, and a record it cannot solve raises instead.

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> t = np.arange(600.0)
    >>> psi = 1e-4 + 1e-2 * np.sin(2 * np.pi * t / 200 + 0.3)
    >>> psi = psi + 1e-6 * np.random.default_rng(0).standard_normal(t.size)
    >>> est = gg.fit_lsq(psi, omega=2 * np.pi / 200, t=t + 1e9)   # stamps on a clock of their own
    >>> bool(abs(est.R - 1e-4) < 4 * est.standard_error), list(est.parameters)
    (True, ['R', 'Ac', 'As', 'A', 'beta'])
    >>> bool(np.allclose(psi - est.fitted(t + 1e9), 0, atol=1e-5))   # fitted on the input's clock
    True
    """

    R: np.ndarray | float
    Ac: np.ndarray | float
    As: np.ndarray | float
    amplitude: np.ndarray | float
    phase: np.ndarray | float
    omega: float = math.nan
    _standard_error: object = field(default=math.nan, compare=False, repr=False)  # a value, or a function giving it
    epoch: float = 0.0
    _unit_covariance: object = field(default=None, compare=False, repr=False)  # (H^T H)^-1, 3 x 3

    @property
    def standard_error(self):
        """The standard error of R under white noise of the residuals' variance, as the class docstring
        says; a float, or an array of shape (m,) for a batch."""
        se = self._standard_error
        if callable(se):
            se = se()
            object.__setattr__(self, "_standard_error", se)
        return se

    def __getstate__(self):
        # pickled with its standard error computed, not with the record it would be computed from
        state = dict(self.__dict__)
        state["_standard_error"] = self.standard_error
        return state

    @property
    def state(self) -> np.ndarray:
        """The state vector [R, Ac, As] (shape (3,) or (m, 3))."""
        return np.stack([np.asarray(self.R), np.asarray(self.Ac), np.asarray(self.As)], axis=-1)

    @property
    def converged(self) -> bool:
        """Always True, as least squares has nothing to iterate (a record it cannot solve raises instead)."""
        return True

    @property
    def covariance(self) -> np.ndarray:
        """The covariance of [R, Ac, As] under white noise of the residuals' variance, sigma-hat^2 (H^T H)^-1,
        shape (3, 3), or (m, 3, 3) for a batch (NaN where the estimate does not hold (H^T H)^-1, or n = 3)."""
        unit = self._unit_covariance
        if unit is None:
            unit = np.full((3, 3), math.nan)
        unit = np.asarray(unit, dtype=float)
        se = np.asarray(self.standard_error, dtype=float)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            sigma2 = se * se / unit[0, 0]   # se = sigma-hat sqrt([(H^T H)^-1]_00)
            return sigma2[..., None, None] * unit

    @property
    def parameters(self) -> dict:
        """R, Ac, As, A and beta (radians; arrays (m,) for a batch)."""
        return {"R": self.R, "Ac": self.Ac, "As": self.As, "A": self.amplitude, "beta": self.phase}

    @property
    def standard_errors(self) -> dict:
        """The standard errors of ``parameters`` under white noise (class docstring).

        Those of R, Ac and As come from ``covariance``, those of A and beta from it by the delta method."""
        C = self.covariance
        single = np.ndim(self.R) == 0
        se_A, se_beta = amplitude_phase_standard_errors(self.Ac, self.As, C[..., 1:, 1:])
        ses = {"R": self.standard_error, "Ac": np.sqrt(C[..., 1, 1]), "As": np.sqrt(C[..., 2, 2]),
               "A": se_A, "beta": se_beta}
        return {k: float(x) if single else np.asarray(x) for k, x in ses.items()}

    def fitted(self, t) -> np.ndarray:
        """The fitted model (4), R + Ac sin(omega (t - epoch)) + As cos(omega (t - epoch)), at times ``t``
        (s, on the input's clock: the stamps the fit was given, else from the first sample):
        shape (len(t),), or (m, len(t)) for a batch."""
        if not math.isfinite(self.omega):
            raise ValueError("this estimate does not know the frequency it assumed, so it has no fitted curve")
        t = v.evaluation_times(t) - self.epoch
        return signal(t, self.R, self.Ac, self.As, self.omega)

    def _items(self):
        from .._display import angle, number

        return [("R", angle(self.R)), ("amplitude", angle(self.amplitude)), ("phase", number(self.phase, " rad", 4))]

    def __repr__(self) -> str:
        from .._display import call

        return call("LSQEstimate", self._items())

    def summary(self) -> str:
        """A fit report: R, Ac, As, A and beta, each with its standard error (arcseconds; a batch as its mean
        and spread). The standard errors assume white noise; :func:`gyrograv.recording.fit_recording` gives
        them under a noise model chosen from the data."""
        from .._display import angle_pm, lines, parameters

        try:
            ses = self.standard_errors
        except ValueError:  # a lazy standard error whose record has since been reused
            ses = {k: math.nan * np.ones(np.shape(self.R)) for k in self.parameters}
        items = [("method", "least squares, model (4)"), ("R", angle_pm(self.R, ses["R"]) + " (white noise)")]
        return lines(items + parameters(self.parameters, ses))


def amplitude_phase_standard_errors(Ac, As, covariance):
    """The standard errors of A = hypot(Ac, As) and beta = atan2(As, Ac) from the covariance of (Ac, As),
    shape (2, 2) or (m, 2, 2), by the delta method: Var(A) = g_A C g_A^T with g_A = (Ac, As) / A, and
    Var(beta) = g_b C g_b^T with g_b = (-As, Ac) / A^2. NaN where A = 0 (the phase is undefined there).

    Parameters
    ----------
    Ac, As : float or array_like, (m,)
        The sine and cosine components, rad.
    covariance : array_like, (2, 2) or (m, 2, 2)
        Their covariance, rad^2.

    Returns
    -------
    se_A, se_beta : float or numpy.ndarray
        rad, and rad.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.lsq import amplitude_phase_standard_errors
    >>> se_A, se_beta = amplitude_phase_standard_errors(3.0, 4.0, np.eye(2) * 0.01)
    >>> round(float(se_A), 6), round(float(se_beta), 6)
    (0.1, 0.02)
    """
    Ac, As = np.asarray(Ac, dtype=float), np.asarray(As, dtype=float)
    C = np.asarray(covariance, dtype=float)
    c11, c12, c22 = C[..., 0, 0], C[..., 0, 1], C[..., 1, 1]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore", under="ignore"):
        A2 = Ac * Ac + As * As
        var_A = (Ac * Ac * c11 + 2 * Ac * As * c12 + As * As * c22) / A2
        var_b = (As * As * c11 - 2 * Ac * As * c12 + Ac * Ac * c22) / (A2 * A2)
        se_A = np.sqrt(np.where(A2 > 0, np.maximum(var_A, 0.0), math.nan))
        se_b = np.sqrt(np.where(A2 > 0, np.maximum(var_b, 0.0), math.nan))
    return se_A, se_b


def amplitude_phase(Ac, As):
    """Amplitude and initial phase from (Ac, As) by the paper's rule (below (8)).

    beta = arcsin(As/A) when Ac >= 0 and pi - arcsin(As/A) when Ac < 0. This
    is computed as atan2(As, Ac) mapped into (-pi/2, 3 pi/2], which is the
    same angle but does not lose accuracy where abs(As/A) is near 1.

    Parameters
    ----------
    Ac, As : float or array_like
        A cos(beta) and A sin(beta), radians.

    Returns
    -------
    tuple of numpy.ndarray
        The amplitude A >= 0 and the phase beta in (-pi/2, 3 pi/2], radians.

    Examples
    --------
    >>> from gyrograv.estimators.lsq import amplitude_phase
    >>> A, beta = amplitude_phase(-1.0, 0.0)
    >>> float(A), round(float(beta), 6)
    (1.0, 3.141593)
    """
    Ac = np.asarray(Ac, dtype=float)
    As = np.asarray(As, dtype=float)
    amplitude = np.hypot(Ac, As)
    phase = np.arctan2(As, Ac)
    phase = np.where(phase < -np.pi / 2, phase + 2 * np.pi, phase)
    return amplitude, phase


def is_solvable(n: int, gamma: float) -> bool:
    """Whether the normal equations (6) have a unique solution.

    Condition (our derivation, module docstring): n >= 3 and gamma = omega dt
    is not an integer multiple of pi. The reconstructed conditions (7) of the
    paper are alpha != k pi and alpha != (1/2 + 2k) pi; the first is ours, the
    second is not a zero of the Gram determinant (at alpha = pi/2 and n = 3 it
    equals -2), so it is not a condition at all (notebook 1).

    gamma is taken to be a multiple of pi when it lies within a few units in
    the last place of k*pi, so that ``numpy.pi`` and ``2*numpy.pi`` count as
    the multiples they stand for; beyond 2**52, where doubles are spaced by 1 or
    more and the phase gamma k is unknown modulo 2 pi, nothing is solvable.

    Parameters
    ----------
    n : int
        Number of samples (any integer; n < 3 is simply not solvable).
    gamma : float
        omega * dt, radians (finite).

    Returns
    -------
    bool

    Raises
    ------
    ValueError
        ``n`` not an integer, or ``gamma`` not a finite real.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> gg.is_solvable(300, 0.5), gg.is_solvable(300, np.pi), gg.is_solvable(2, 0.5)
    (True, False, False)
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise ValueError(f"n must be an integer, got {n!r}")
    gamma = v.finite_real(gamma, "gamma")
    if n < v.MIN_SAMPLES:
        return False
    if abs(gamma) >= 2.0**52:  # doubles there are 1 or more apart: gamma k is unknown modulo 2 pi
        return False
    k = np.round(gamma / np.pi)
    nearest = k * np.pi
    tolerance = _SOLVABILITY_ULPS * np.spacing(max(abs(nearest), np.pi))
    return bool(abs(gamma - nearest) > tolerance)


def check_gamma(n: int, dt: float, omega: float) -> float:
    """gamma = omega * dt, checked: dt > 0, omega > 0, gamma finite and > 0, and the normal equations (6)
    solvable for n samples (:func:`is_solvable`); raises ``ValueError`` saying which fails.

    Parameters
    ----------
    n : int
        Number of samples.
    dt : float
        Sampling step, s.
    omega : float
        Circular frequency, rad/s.

    Returns
    -------
    float
        gamma = omega dt, radians.

    Raises
    ------
    ValueError
        Any of the conditions above fails (the message says which).

    Examples
    --------
    >>> from gyrograv.estimators.lsq import check_gamma
    >>> check_gamma(300, 2.0, 0.25)
    0.5
    """
    dt = v.positive_finite(dt, "dt")
    omega = v.positive_finite(omega, "omega")
    gamma = omega * dt
    if not np.isfinite(gamma) or gamma == 0.0:
        raise ValueError(f"omega * dt = {gamma!r} must be a finite number > 0")
    if not is_solvable(n, gamma):
        k = np.round(gamma / np.pi)
        multiple = f"{int(k)}*pi" if k < 1e6 else f"numerically a multiple of pi ({gamma / np.pi:.3g} pi)"
        raise ValueError(
            f"the normal matrix of (6) is singular: gamma = omega*dt = {gamma!r} is {multiple} "
            "(at a multiple of pi the samples of sin(omega t) are all zero or the sampling "
            "cannot tell sin from cos); choose dt so that omega*dt is not a multiple of pi"
        )
    return gamma


def regressors(n: int, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """sin(gamma k) and cos(gamma k) for k = 0..n-1, accurate to a few ulps.

    The product gamma*k is formed exactly as a sum of two doubles (gamma is
    split into a 26-bit head and a tail, Dekker's splitting), so the rounding
    of gamma*k, which grows like k*eps*gamma, does not enter the regressors.

    Parameters
    ----------
    n : int
        Number of samples.
    gamma : float
        omega dt, radians.

    Returns
    -------
    tuple of numpy.ndarray
        sin(gamma k) and cos(gamma k), each of shape (n,).

    Examples
    --------
    >>> from gyrograv.estimators.lsq import regressors
    >>> s, c = regressors(3, 0.5)
    >>> s
    array([0.        , 0.47942554, 0.84147098])
    """
    k = np.arange(n, dtype=float)
    if n <= 2**27:
        c = 134217729.0  # 2**27 + 1
        big = c * gamma
        head = big - (big - gamma)
        tail = gamma - head
        a = head * k  # exact: 26 bits times <= 27 bits
        b = tail * k  # exact to within one rounding of a term ~2**-26 smaller than a
        sa, ca = np.sin(a), np.cos(a)
        sb, cb = np.sin(b), np.cos(b)
        return sa * cb + ca * sb, ca * cb - sa * sb
    theta = gamma * k
    return np.sin(theta), np.cos(theta)


def design_matrix(n: int, gamma: float) -> np.ndarray:
    """The n x 3 design matrix H of model (4): columns 1, sin(gamma k), cos(gamma k).

    Parameters
    ----------
    n : int
        Number of samples, >= 3.
    gamma : float
        omega dt, radians.

    Returns
    -------
    numpy.ndarray, (n, 3)

    Raises
    ------
    ValueError
        ``n`` below 3 or ``gamma`` not finite.

    Examples
    --------
    >>> from gyrograv.estimators.lsq import design_matrix
    >>> design_matrix(4, 0.5).shape
    (4, 3)
    """
    n = v.sample_count(n, "n")
    gamma = v.finite_real(gamma, "gamma")
    s, c = regressors(n, gamma)
    return np.column_stack([np.ones(n), s, c])


def make_estimate(x: np.ndarray, single: bool, *, omega: float = math.nan, standard_error=math.nan,
                  unit_covariance=None, epoch: float = 0.0) -> LSQEstimate:
    """Package states x of shape (m, 3) as an LSQEstimate (floats if ``single``); refuse anything non-finite.

    ``omega`` is the frequency the estimator assumed; ``standard_error`` the standard error of R,
    or a function of no arguments that computes it when it is first asked for; ``unit_covariance``
    (H^T H)^-1 (3 x 3), from which with it the covariance of the state follows; ``epoch`` the
    first stamp of the input's clock.

    Parameters
    ----------
    x : numpy.ndarray, (m, 3)
        States [R, Ac, As], radians.
    single : bool
        Return floats (one record) rather than arrays of shape (m,).
    omega : float
        The frequency the estimator assumed, rad/s.
    standard_error : float, numpy.ndarray or callable
        The standard error of R, or a function of no arguments returning it.
    unit_covariance : numpy.ndarray, (3, 3), optional
        (H^T H)^-1 of the design, from which with the noise the state's covariance follows.
    epoch : float
        The first stamp of the input's clock, s (``fitted(t)`` subtracts it).

    Returns
    -------
    LSQEstimate

    Raises
    ------
    ValueError
        A non-finite state.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.lsq import make_estimate
    >>> est = make_estimate(np.array([[1e-4, 0.0, 0.01]]), True, omega=0.05)
    >>> est.R, est.amplitude
    (0.0001, 0.01)
    """
    if not np.all(np.isfinite(x)):
        raise ValueError(
            "the estimate overflowed to a non-finite value; the samples are too large "
            "for double precision"
        )
    amplitude, phase = amplitude_phase(x[:, 1], x[:, 2])
    fields = (x[:, 0], x[:, 1], x[:, 2], amplitude, phase)
    if single:
        fields = tuple(float(f[0]) for f in fields)
    if unit_covariance is not None:
        unit_covariance = np.array(unit_covariance, dtype=float)
        unit_covariance.flags.writeable = False
    return LSQEstimate(*fields, omega=float(omega), _standard_error=standard_error, epoch=float(epoch),
                       _unit_covariance=unit_covariance)


RESIDUAL_BLOCK_BYTES = 2**18
"""About the most memory :func:`residual_standard_error` uses at a time for the residuals of a batch."""


def residual_standard_error(psi: np.ndarray, states: np.ndarray, design: np.ndarray, w00: float, *,
                            weights: np.ndarray | None = None, products: np.ndarray | None = None):
    """The white-noise standard error of R of least-squares states: sigma-hat sqrt(w00).

    sigma-hat^2 = RSS / (n - 3) from the residuals psi - states H^T (H = ``design``, n x 3), and
    w00 = [(H^T H)^-1]_00. ``psi`` (n,) or (m, n) and ``states`` (3,) or (m, 3), checked already;
    a float, or an array (m,). NaN for n = 3, where no residual is left. The residuals are formed
    a block of records at a time, so that no copy of a batch is made.

    A batch's standard error is computed when first asked for, from the caller's array, which may
    have been changed in place since the fit (a Monte Carlo loop reusing its buffer). With
    ``weights`` (the 4 x n map of the fit) and ``products`` (what it gave, (m, 4)), each block's
    products are computed again and compared: a record that no longer gives its own estimate
    raises ``ValueError`` instead of yielding the standard error of other data.

    Parameters
    ----------
    psi : numpy.ndarray, (n,) or (m, n)
        The records, radians.
    states : numpy.ndarray, (3,) or (m, 3)
        Their least-squares states [R, Ac, As].
    design : numpy.ndarray, (n, 3)
        The design matrix H.
    w00 : float
        [(H^T H)^-1]_00.
    weights, products : numpy.ndarray, optional
        The fit's map and what it gave, for the check described above.

    Returns
    -------
    float or numpy.ndarray, (m,)
        Radians.

    Raises
    ------
    ValueError
        Records changed in place since the fit (with ``weights`` and ``products``).

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> w = 2 * np.pi / 100
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, nonlinear=False,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> from gyrograv.estimators.lsq import lsq_operator, residual_standard_error
    >>> op = lsq_operator(300, 1.0, w)
    >>> est = op.apply(psi)
    >>> se = residual_standard_error(psi, np.array([est.R, est.Ac, est.As]), op.design(), op.w00)
    >>> abs(se - est.standard_error) < 1e-9 * se
    True
    """
    batch = np.atleast_2d(psi)
    x = np.atleast_2d(states)
    m, n = batch.shape
    rss = np.empty(m)
    rows = max(1, RESIDUAL_BLOCK_BYTES // (8 * n))
    for lo in range(0, m, rows):
        block = batch[lo:lo + rows]
        with np.errstate(over="ignore", invalid="ignore"):
            if weights is not None:
                again = block @ weights.T
                # the same products up to the rounding of an n-term dot product (blocking may differ)
                bound = 8 * n * EPS * (np.abs(block) @ np.abs(weights).T)
                if not np.all(np.abs(again - products[lo:lo + rows]) <= bound):
                    raise ValueError("the records were changed in place after the fit, so their standard errors "
                                     "cannot be computed any more: read standard_error before reusing the array, "
                                     "or fit a copy")
            r = block - x[lo:lo + rows] @ design.T
            rss[lo:lo + rows] = np.einsum("mn,mn->m", r, r)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        se = np.sqrt(rss / (n - 3) * w00) if n > 3 else np.full(m, math.nan)
    return float(se[0]) if np.ndim(psi) == 1 else se


@dataclass(frozen=True, eq=False)
class LSQOperator:
    """The least-squares estimator of model (4) for fixed n and gamma, as a linear map.

    For given n, dt and omega the estimate is x = W psi with W = (H^T H)^-1 H^T, a fixed 3 x n
    matrix (computed once, by QR, never forming H^T H). Applying it to a batch of m records
    is one matrix product: every sample is read once, which is the floor for any estimator.
    :func:`fit_lsq` builds (and memoises) one of these; build one yourself with
    :func:`lsq_operator` for a Monte Carlo sweep.

    Attributes
    ----------
    n : int
        Samples per record.
    dt, omega : float
        Sampling step (s) and the frequency the estimator assumes (rad/s).
    gamma : float
        omega * dt.
    weights : ndarray, shape (4, n), read-only
        Rows 0-2 are W (the estimates of R, Ac, As are ``weights[:3] @ psi``); row 3 is all
        ones: the same product then also sums each record, which is how :meth:`apply` checks
        the data without a second pass (a NaN or infinity anywhere makes that sum non-finite).
    condition : float
        2-norm condition number of the design matrix H.
    times : ndarray, shape (n,), or None
        The sample times of an operator built from stamps (:func:`stamped_operator`), s, as it
        was given them; None for a uniform step (the samples are then at k dt).
    design_matrix : ndarray, shape (n, 3), or None
        H, read-only, kept from the build; None: :meth:`design` builds it again.
    unit_covariance : ndarray, shape (3, 3), or None
        (H^T H)^-1 = W W^T, read-only, kept from the build: the covariance of [R, Ac, As] per
        unit variance of white noise; None: :meth:`normal_inverse` computes it from the weights.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> w = 2 * np.pi / 100
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, nonlinear=False,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> from gyrograv.estimators.lsq import lsq_operator
    >>> op = lsq_operator(300, 1.0, w)
    >>> batch = op.apply(np.stack([psi, psi + 10 * gg.ARCSEC]))
    >>> [round(float(r / gg.ARCSEC), 1) for r in batch.R]
    [59.8, 69.8]
    """

    n: int
    dt: float
    omega: float
    gamma: float
    weights: np.ndarray
    condition: float
    times: np.ndarray | None = field(default=None, repr=False)  # the sample times of a stamped operator
    design_matrix: np.ndarray | None = field(default=None, repr=False)  # H, kept from the build (read-only)
    unit_covariance: np.ndarray | None = field(default=None, repr=False)  # (H^T H)^-1 = W W^T, 3 x 3 (read-only)

    def apply(self, psi) -> LSQEstimate:
        """The estimate for one record (n,) or a batch (m, n) of records sampled at dt.

        Raises ``ValueError`` for a record of another length, non-finite samples (located
        only when the one-pass check fails) and overflow of the estimate.

        Parameters
        ----------
        psi : array_like, (n,) or (m, n)
            One record or a batch, radians.

        Returns
        -------
        LSQEstimate
            Floats for one record, arrays of shape (m,) for a batch.

        Raises
        ------
        ValueError
            As above.

        Examples
        --------
        >>> import numpy as np
        >>> import gyrograv as gg
        >>> t = gg.sample_times(300, 1.0)
        >>> w = 2 * np.pi / 100
        >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, nonlinear=False,
        ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
        >>> from gyrograv.estimators.lsq import lsq_operator
        >>> est = lsq_operator(300, 1.0, w).apply(psi)
        >>> abs(est.R - 60 * gg.ARCSEC) < 3 * est.standard_error
        True
        """
        return self._apply(v.real_array(psi, "psi", "an array of real numbers (radians)"))

    def _apply(self, arr: np.ndarray, epoch: float = 0.0) -> LSQEstimate:
        """:meth:`apply` on a float array; its samples are checked by the product itself. ``epoch`` is
        the first stamp of the caller's clock (the result's :meth:`LSQEstimate.fitted` takes that clock)."""
        if arr.ndim not in (1, 2) or arr.shape[-1] != self.n or arr.size == 0:
            raise ValueError(
                f"psi must have shape ({self.n},) or (m, {self.n}) for this estimator, "
                f"got an array with shape {arr.shape}"
            )
        single = arr.ndim == 1
        x = self._product(np.atleast_2d(arr))
        if not np.all(np.isfinite(x)):
            v.checked_record(arr)  # non-finite samples: raises with the index of the first one
            raise ValueError(
                "the estimate overflowed to a non-finite value; the samples are too large "
                "for double precision"
            )
        states = x[:, :3]
        unit = self.normal_inverse()
        if single:   # one record: computed now, at a cost far below the fit's own checks
            return make_estimate(states, single, omega=self.omega, unit_covariance=unit, epoch=epoch,
                                 standard_error=residual_standard_error(arr, states, self.design(), self.w00))
        # the guard compares against copies: the estimate's R, Ac, As are views of x, which a caller may change
        kept = x.copy()
        return make_estimate(states, single, omega=self.omega, unit_covariance=unit, epoch=epoch,
                             standard_error=lambda: residual_standard_error(arr, kept[:, :3], self.design(), self.w00,
                                                                            weights=self.weights, products=kept))

    def _product(self, batch: np.ndarray) -> np.ndarray:
        """batch @ weights^T, (m, 4): one pass over the samples.

        BLAS packs its operand before multiplying; on a batch far larger than the cache that costs
        a second trip through memory (measured 2x the read-once floor). A block of rows of about
        PRODUCT_BLOCK_BYTES stays in the cache while it is packed and used, which brings the
        product to 1.0-1.3x the floor for n <= 10000 (``make bench``). Rows longer than
        PRODUCT_BLOCKED_MAX_N samples gain nothing from it and take the plain product.
        """
        m, n = batch.shape
        with np.errstate(over="ignore", invalid="ignore"):
            if m == 1 or n > PRODUCT_BLOCKED_MAX_N:
                return batch @ self.weights.T
            rows = max(8, PRODUCT_BLOCK_BYTES // (8 * n))
            if rows >= m:
                return batch @ self.weights.T
            out = np.empty((m, self.weights.shape[0]))
            wt = self.weights.T
            for lo in range(0, m, rows):
                np.matmul(batch[lo:lo + rows], wt, out=out[lo:lo + rows])
            return out

    def normal_inverse(self) -> np.ndarray:
        """(H^T H)^-1 = W W^T (3 x 3): the covariance of [R, Ac, As] per unit variance of white noise."""
        if self.unit_covariance is not None:
            return self.unit_covariance
        w = self.weights[:3]
        return w @ w.T

    @property
    def w00(self) -> float:
        """The variance of R-hat per unit variance of white noise, [(H^T H)^-1]_00 = |W_0|^2.

        Examples
        --------
        Over whole periods it is 1/n, that of a mean:

        >>> import numpy as np
        >>> from gyrograv.estimators.lsq import lsq_operator
        >>> round(lsq_operator(300, 1.0, 2 * np.pi / 100).w00 * 300, 9)
        1.0
        """
        w = self.weights[0]
        return float(w @ w)

    def design(self) -> np.ndarray:
        """The n x 3 design matrix H: columns 1, sin(omega t), cos(omega t) at this operator's samples.

        Returns
        -------
        numpy.ndarray, (n, 3)
            Read-only where the operator kept it.

        Examples
        --------
        >>> import numpy as np
        >>> from gyrograv.estimators.lsq import lsq_operator
        >>> lsq_operator(300, 1.0, 2 * np.pi / 100).design().shape
        (300, 3)
        """
        if self.design_matrix is not None:
            return self.design_matrix
        if self.times is None:
            return design_matrix(self.n, self.gamma)
        return _stamped_design(self.times, self.omega)

    @property
    def nbytes(self) -> int:
        """The memory the operator holds in bytes, that of its weights, its design matrix and its times.

        Examples
        --------
        >>> import numpy as np
        >>> from gyrograv.estimators.lsq import lsq_operator
        >>> lsq_operator(300, 1.0, 2 * np.pi / 100).nbytes   # 56 bytes a sample
        16800
        """
        return self.weights.nbytes + sum(a.nbytes for a in (self.design_matrix, self.times) if a is not None)

    def standard_error(self, noise_sd: float | None = None, covariance=None) -> float:
        """The standard error of R-hat = W_0 psi under noise of standard deviation ``noise_sd`` (white)
        or of covariance matrix ``covariance`` (n x n): sqrt(W_0 Sigma W_0^T). Give exactly one.

        Parameters
        ----------
        noise_sd : float, optional
            Standard deviation of white noise, radians.
        covariance : array_like, (n, n), optional
            Covariance matrix of the noise, rad^2.

        Returns
        -------
        float
            Radians.

        Raises
        ------
        ValueError
            Both or neither of ``noise_sd`` and ``covariance``.

        Examples
        --------
        >>> import numpy as np
        >>> import gyrograv as gg
        >>> from gyrograv.estimators.lsq import lsq_operator
        >>> se = lsq_operator(300, 1.0, 2 * np.pi / 100).standard_error(2 * gg.ARCSEC)
        >>> f"{se / gg.ARCSEC:.4f}''"
        "0.1155''"
        """
        if (noise_sd is None) == (covariance is None):
            raise ValueError("give either noise_sd (white noise) or covariance (an n x n matrix), not both or neither")
        w = self.weights[0]
        if covariance is None:
            return noise_sd * math.sqrt(float(w @ w))
        return math.sqrt(float(w @ covariance @ w))


PRODUCT_BLOCK_BYTES = 2**20
"""Bytes of records per block of the batched product (:meth:`LSQOperator.apply`): half the 2 MiB
second-level cache per core of the machine it was measured on, where 1 MiB gave the best ratio to
the read-once floor."""

PRODUCT_BLOCKED_MAX_N = 30000
"""Records longer than this take the product unblocked (a block would hold too few rows)."""

OPERATOR_MEMO_BYTES = 64 * 2**20
"""Most bytes of operators (weights and design matrix, 56 bytes a sample) :func:`lsq_operator` keeps
memoised (the least recently used go first; an operator larger than this is not kept): 64 MiB,
about 1.2 million samples of grid."""

_memo: OrderedDict[tuple, LSQOperator] = OrderedDict()
_memo_lock = threading.Lock()
_memo_bytes = 0   # sum of nbytes over _memo, kept with it under _memo_lock (a sum over the memo per insertion was quadratic)


def memoised_operators() -> dict:
    """The operators :func:`lsq_operator` keeps memoised, {(n, dt, omega): operator}, least recently used first
    (a copy of the memo: changing it changes nothing).

    Returns
    -------
    dict
        (n, dt, omega) -> :class:`LSQOperator`.

    Examples
    --------
    >>> from gyrograv.estimators.lsq import clear_operator_memo, lsq_operator, memoised_operators
    >>> clear_operator_memo()
    >>> op = lsq_operator(10, 1.0, 0.5)
    >>> list(memoised_operators())
    [(10, 1.0, 0.5)]
    """
    with _memo_lock:
        return dict(_memo)


def clear_operator_memo() -> None:
    """Forget every memoised operator (they are rebuilt when next asked for; no result changes).

    Examples
    --------
    >>> from gyrograv.estimators.lsq import clear_operator_memo, memoised_operators
    >>> clear_operator_memo()
    >>> memoised_operators()
    {}
    """
    global _memo_bytes
    with _memo_lock:
        _memo.clear()
        _memo_bytes = 0


def _operator(n: int, dt: float, omega: float) -> LSQOperator:
    """The memoised operator: built once for each (n, dt, omega), kept within OPERATOR_MEMO_BYTES."""
    return _memoised((n, dt, omega), lambda: _build_operator(n, dt, omega))


def _stamped_memoised(t: np.ndarray, omega: float) -> LSQOperator:
    """:func:`stamped_operator`, memoised like the uniform ones: keyed by a digest of the stamps'
    bytes (a pass over t, far cheaper than the QR it saves), so that batches fitted again and
    again on one logged grid (a Monte Carlo study, many files of one logger) build its map once."""
    import hashlib

    t = np.ascontiguousarray(t, dtype=float)
    key = ("stamps", t.size, hashlib.blake2b(t.tobytes(), digest_size=16).digest(), float(omega))
    return _memoised(key, lambda: stamped_operator(t, omega))


def _memoised(key, build) -> LSQOperator:
    global _memo_bytes
    with _memo_lock:
        op = _memo.get(key)
        if op is not None:
            _memo.move_to_end(key)
            return op
    op = build()
    if op.nbytes <= OPERATOR_MEMO_BYTES:
        with _memo_lock:
            replaced = _memo.pop(key, None)   # another thread may have built it meanwhile
            if replaced is not None:
                _memo_bytes -= replaced.nbytes
            _memo[key] = op
            _memo_bytes += op.nbytes
            while _memo_bytes > OPERATOR_MEMO_BYTES:
                _, evicted = _memo.popitem(last=False)
                _memo_bytes -= evicted.nbytes
    return op


def _build_operator(n: int, dt: float, omega: float) -> LSQOperator:
    gamma = check_gamma(n, dt, omega)
    H = design_matrix(n, gamma)
    q, r = np.linalg.qr(H)
    sv = np.linalg.svd(r, compute_uv=False)
    condition = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    require_conditioning(condition, n, gamma)
    weights = np.empty((4, n))
    weights[:3] = solve_triangular(r, q.T, check_finite=False)
    weights[3] = 1.0
    weights.flags.writeable = False
    H.flags.writeable = False
    return LSQOperator(n=n, dt=dt, omega=omega, gamma=gamma, weights=weights, condition=condition, design_matrix=H,
                       unit_covariance=_normal_inverse(r))


def lsq_operator(n: int, dt: float, omega: float) -> LSQOperator:
    """The LSQ estimator of model (4) for n samples at step dt and frequency omega, as a linear map.

    Validates exactly as :func:`fit_lsq` (n >= 3, dt > 0, omega > 0, omega*dt not a multiple
    of pi, condition number <= MAX_CONDITION). The operators last used are memoised, up to
    :data:`OPERATOR_MEMO_BYTES` of weights and design matrices: they are immutable (their weights are read-only), so
    the memo changes no result, only the cost of a repeated call.

    Parameters
    ----------
    n : int
        Number of samples, >= 3.
    dt : float
        Sampling step, s, > 0.
    omega : float
        Circular frequency the estimator assumes, rad/s, > 0.

    Returns
    -------
    LSQOperator

    Raises
    ------
    ValueError
        As :func:`fit_lsq`.

    Examples
    --------
    >>> from gyrograv.estimators.lsq import lsq_operator
    >>> op = lsq_operator(300, 1.0, 0.05)
    >>> op.weights.shape, op is lsq_operator(300, 1.0, 0.05)
    ((4, 300), True)
    """
    n = v.sample_count(n, "n")
    dt = v.positive_finite(dt, "dt")
    omega = v.positive_finite(omega, "omega")
    return _operator(n, dt, omega)


def fit_lsq(psi, dt: float | None = None, omega: float | None = None, *, t=None) -> LSQEstimate:
    """Least-squares estimate of model (4) (the minimiser of functional (5)).

    The estimate is the linear map of :func:`lsq_operator` (built by a Householder QR
    factorisation of the design matrix, which is backward stable and never squares the
    condition number as the normal equations (6) do) applied to the samples: a batch of m
    records costs one matrix product, one pass over the data, and the checks of the data ride
    on that same pass.

    Parameters
    ----------
    psi : array_like, shape (n,) or (m, n)
        One record of n angle-sensor samples, or a batch of m records on one time grid, radians.
    dt : float
        Sampling step, seconds, > 0: the samples are taken at t_i = (i-1) dt.
    omega : float
        Circular frequency the estimator assumes, rad/s, > 0.
    t : array_like, shape (n,), optional
        Instead of ``dt``: the sample times as logged, s (strictly increasing; jitter, gaps and
        any epoch allowed). The model is referred to the first sample (t - t[0]), so Ac and As
        are the oscillation's components at the first sample and an epoch does not change R.
        Stamps with a uniform step take the same fast path as ``dt``. The result keeps the first
        stamp as its ``epoch``: its ``fitted(t)`` takes times on these stamps' clock.

    Returns
    -------
    LSQEstimate
        Floats for one record, arrays of shape (m,) for a batch.

    Raises
    ------
    ValueError
        Fewer than 3 samples, an empty record, NaN or infinite samples, a
        record that is not 1-D or 2-D, dt <= 0, omega <= 0, omega*dt a
        multiple of pi, decreasing or repeated times, or a design matrix so
        ill-conditioned (condition number > MAX_CONDITION) that no
        double-precision answer is meaningful.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> w = 2 * np.pi / 100
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, nonlinear=False,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> est = gg.fit_lsq(psi, 1.0, w)
    >>> abs(est.R - 60 * gg.ARCSEC) < 3 * est.standard_error
    True
    >>> round(est.R / gg.ARCSEC, 1), round(est.amplitude, 4)
    (59.8, 0.02)

    Times as logged, with an epoch, give the same R:

    >>> round(gg.fit_lsq(psi, t=t + 1000.0, omega=w).R / gg.ARCSEC, 1)
    59.8
    """
    arr = v.real_array(psi, "psi", "an array of real numbers (radians)")
    if arr.ndim not in (1, 2) or arr.size == 0 or arr.shape[-1] < v.MIN_SAMPLES:
        v.checked_record(arr)  # raises the shape message
    if omega is None:
        raise ValueError("omega (the circular frequency the estimator assumes, rad/s) is required")
    times, epoch, step = v.time_grid(arr.shape[-1], dt, t)
    if step is not None:
        return _operator(arr.shape[-1], step, v.positive_finite(omega, "omega"))._apply(arr, epoch)
    if arr.ndim == 1:   # one record on stamps of its own: nothing to memoise, so no n x 3 map is formed
        return _fit_stamped_record(arr, times, omega, epoch)
    return _stamped_memoised(times, v.positive_finite(omega, "omega"))._apply(arr, epoch)


def _fit_stamped_record(psi: np.ndarray, t: np.ndarray, omega, epoch: float = 0.0) -> LSQEstimate:
    """:func:`fit_lsq` of one record (n,) on its own times t (from 0), refused exactly as
    :func:`stamped_operator` refuses, without forming its 3 x n weights: Householder QR of H
    (LAPACK dgeqrf), Q^T psi applied from the reflectors (dormqr), x = R^-1 (Q^T psi)[:3], and the
    residual sum of squares |(Q^T psi)[3:]|^2, exact, without forming the residuals."""
    from scipy.linalg import lapack

    omega = v.positive_finite(omega, "omega")
    n = t.size
    H = np.empty((n, 3), order="F")
    H[:, 0] = 1.0
    phase = omega * t
    np.sin(phase, out=H[:, 1])
    np.cos(phase, out=H[:, 2])
    reflectors, tau, _, info = lapack.dgeqrf(H, overwrite_a=True)
    if info != 0:
        raise ValueError(f"the QR factorisation of the design matrix failed (LAPACK info {info})")
    r = np.triu(reflectors[:3, :3])
    sv = np.linalg.svd(r, compute_uv=False)
    condition = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    require_conditioning(condition, n, omega * float((t[-1] - t[0]) / (n - 1)))
    with np.errstate(over="ignore", invalid="ignore"):
        c, _, info = lapack.dormqr("L", "T", reflectors, tau, psi.reshape(-1, 1).copy(order="F"), 1, overwrite_c=True)
        c = c[:, 0]
        x = solve_triangular(r, c[:3], check_finite=False)
        rss = float(c[3:] @ c[3:])
    if info != 0 or not np.all(np.isfinite(x)) or not math.isfinite(rss):
        v.checked_record(psi)  # non-finite samples: raises with the index of the first one
        raise ValueError("the estimate overflowed to a non-finite value; the samples are too large for double precision")
    (r00, r01, r02), (_, r11, r12), (_, _, r22) = r.tolist()
    # [(H^T H)^-1]_00 = |row 0 of R^-1|^2, that row written out for the 3 x 3 upper triangle
    w00 = (1.0 / r00) ** 2 + (r01 / (r00 * r11)) ** 2 + ((r01 * r12 - r02 * r11) / (r00 * r11 * r22)) ** 2
    se = math.sqrt(rss / (n - 3) * w00) if n > 3 else math.nan
    return make_estimate(x[None, :], True, omega=omega, standard_error=se, unit_covariance=_normal_inverse(r),
                         epoch=epoch)

def stamped_operator(t, omega: float) -> LSQOperator:
    """The LSQ estimator of model (4) on arbitrary sample times ``t`` (s, from 0), as a linear map.

    The design matrix has columns 1, sin(omega t_i), cos(omega t_i); it is factorised by QR and
    refused, as on a uniform grid, when its condition number exceeds MAX_CONDITION. The
    operator's ``dt`` is the mean step and ``gamma`` is omega times it (for information only).

    Parameters
    ----------
    t : array_like, (n,)
        Sample times, s, from 0.
    omega : float
        Circular frequency the estimator assumes, rad/s, > 0.

    Returns
    -------
    LSQOperator

    Raises
    ------
    ValueError
        ``omega`` not positive, fewer than 3 samples, or a condition number above MAX_CONDITION.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.lsq import stamped_operator
    >>> op = stamped_operator(np.array([0.0, 1.0, 2.5, 3.0, 4.2]), 0.5)
    >>> op.n, round(op.dt, 6)
    (5, 1.05)
    """
    t = np.asarray(t, dtype=float)
    omega = v.positive_finite(omega, "omega")
    n = t.size
    v.sample_count(n, "n")
    H = _stamped_design(t, omega)
    q, r = np.linalg.qr(H)
    sv = np.linalg.svd(r, compute_uv=False)
    condition = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    dt = float((t[-1] - t[0]) / (n - 1))
    require_conditioning(condition, n, omega * dt)
    weights = np.empty((4, n))
    weights[:3] = solve_triangular(r, q.T, check_finite=False)
    weights[3] = 1.0
    weights.flags.writeable = False
    H.flags.writeable = False
    return LSQOperator(n=n, dt=dt, omega=omega, gamma=omega * dt, weights=weights, condition=condition, times=t,
                       design_matrix=H, unit_covariance=_normal_inverse(r))


def _normal_inverse(r: np.ndarray) -> np.ndarray:
    """(H^T H)^-1 = R^-1 R^-T from the triangular factor R of H = QR (3 x 3, read-only)."""
    rinv = solve_triangular(r, np.eye(r.shape[0]), check_finite=False)
    out = rinv @ rinv.T
    out.flags.writeable = False
    return out


def _stamped_design(t: np.ndarray, omega: float) -> np.ndarray:
    n = t.size
    return np.column_stack([np.ones(n), np.sin(omega * t), np.cos(omega * t)])


def require_conditioning(condition: float, n: int, gamma: float) -> None:
    """Raise ``ValueError`` when the design matrix's condition number exceeds MAX_CONDITION.

    Shared by every LSQ route so that they refuse the same records.

    Parameters
    ----------
    condition : float
        The design matrix's condition number.
    n : int
        Number of samples (for the message).
    gamma : float
        omega dt, radians (for the message).

    Raises
    ------
    ValueError
        ``condition`` above MAX_CONDITION (or NaN).

    Examples
    --------
    >>> from gyrograv.estimators.lsq import require_conditioning
    >>> require_conditioning(10.0, 300, 0.5)   # returns None: well conditioned
    """
    if not condition <= MAX_CONDITION:
        raise ValueError(
            f"the least-squares problem is numerically singular (condition number "
            f"{condition:.3g} > {MAX_CONDITION:.3g}) for n={n}, gamma=omega*dt={gamma!r}: "
            "gamma is too close to a multiple of pi, or the record covers too small a "
            "fraction of a period"
        )
