"""The joint fit of one record by variable projection (:mod:`gyrograv.estimators.joint`).

:func:`fit_joint` checks what it is given and :func:`fit_joint_checked` (the default route's kernel)
trusts it; both run :func:`_fit_joint`: a coarse scan of omega (:func:`_scan_omega`), then
trust-region least squares on the projected residual and its exact Jacobian
(:class:`VariableProjection`, evaluated by :func:`_single_projection` in 2-D LAPACK calls, one
whitening of the basis and its derivatives per step). :func:`_package` turns the solution into a
:class:`gyrograv.estimators.joint.JointEstimate`: the fitted curve and the model's Jacobian from one
evaluation there (:func:`gyrograv.model.motion.joint_signal_jacobian`), whitened together, and the
covariance from that Jacobian. :func:`_batch_projection` is the same projection over many records at
once (the scan's trial frequencies, the batch path's records), tested equal to the one-record one.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.linalg import lapack as _lapack
from scipy.optimize import least_squares

from ... import _validation as v
from ...model.motion import chirp_phase, joint_signal_jacobian
from .results import JointEstimate, Start

__all__ = ["fit_joint", "fit_joint_checked", "VariableProjection", "MIN_PERIODS", "MAX_SCAN", "EPS", "SCAN_SAMPLES",
           "SCAN_BYTES", "SCAN_WORK"]


def _theta(z, omega_start, T, damping, disturbance):
    """(omega, xi, tau) from the scaled search variables z = T (omega - omega_start, xi[, 1/tau])."""
    omega = omega_start + z[0] / T
    xi = z[1] / T if damping else 0.0
    tau = T / z[-1] if disturbance else None
    return omega, xi, tau


def _search_box(T, damping, disturbance, nonnegative_damping, xi0, tau0, tau_lower=None):
    """Start z0 and bounds (lower, upper) of the scaled search variables.

    Bounds: xi >= 0 (unless ``nonnegative_damping`` is False); T/tau in [1e-2, 1e3]. Over a
    record a hundred times shorter than tau the disturbance is a straight line to 1 %, whose
    level R cannot be told from: such a fit is flagged as unidentifiable (it runs to the bound,
    or stalls within 2 % of it on the flat cost) rather than reported with a meaningless D and
    R. xi starts just inside its bound: the trust-region reflective solver crawls from a start
    on it.
    """
    tau_lower = _TAU_LOWER if tau_lower is None else tau_lower
    z0 = [0.0] + ([max(xi0 * T, 1e-3)] if damping else []) + ([T / tau0] if disturbance else [])
    lower = [-np.inf] + ([0.0 if nonnegative_damping else -np.inf] if damping else []) + ([tau_lower] if disturbance else [])
    upper = [np.inf] + ([np.inf] if damping else []) + ([_TAU_UPPER] if disturbance else [])
    lower, upper = np.array(lower), np.array(upper)
    return np.clip(z0, lower, upper), lower, upper


class VariableProjection:
    """The variable-projection residual r(z) = P_perp(theta(z)) psi of one record and its exact Jacobian.

    ``residual(z)`` and ``jacobian(z)`` are what :func:`fit_joint` hands its solver; ``theta(z)``
    turns the search variables back into (omega, xi, tau). ``psi`` is the record (whitened, with
    ``whiten``), ``t`` its times from the first sample, ``omega_start`` the frequency z[0] = 0 stands for.

    theta = (omega, xi[, 1/tau]) is scaled to z (see :func:`_theta`) so that every z is of order
    one. The evaluation is :func:`_single_projection` (:func:`_batch_projection`'s arithmetic on one
    record, in 2-D LAPACK calls); the last one is kept, since least_squares asks for r and J at the
    same z.

    Parameters
    ----------
    psi : numpy.ndarray, (n,)
        The record, radians (whitened with ``whiten``).
    t : numpy.ndarray, (n,)
        Its times from the first sample, s.
    omega_start : float
        The frequency z[0] = 0 stands for, rad/s.
    damping, disturbance, drift, harmonic : bool
        Which terms the model has (as :func:`fit_joint`).
    whiten : callable, optional
        As :func:`fit_joint`.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.joint import VariableProjection
    >>> t = np.arange(300.0)
    >>> problem = VariableProjection(np.sin(0.0628 * t), t, 0.0628, damping=True, disturbance=False)
    >>> problem.residual(np.zeros(2)).shape, problem.jacobian(np.zeros(2)).shape
    ((300,), (300, 2))
    """

    def __init__(self, psi, t, omega_start, damping, disturbance, whiten=None, drift=False, harmonic=False):
        self.harmonic = harmonic
        self.delta = 0.0
        self.psi, self.t, self.T = psi, t, t[-1]
        self.omega_start, self.damping, self.disturbance, self.drift = omega_start, damping, disturbance, drift
        self.whiten = whiten
        self._z = None

    def theta(self, z):
        """The search variables z as (omega, xi, tau).

        Parameters
        ----------
        z : array_like
            The scaled search variables.

        Returns
        -------
        tuple
            (omega, xi, tau): rad/s, 1/s, s (tau None without the disturbance).

        Examples
        --------
        >>> import numpy as np
        >>> from gyrograv.estimators.joint import VariableProjection
        >>> t = np.arange(300.0)
        >>> problem = VariableProjection(np.sin(0.0628 * t), t, 0.0628, damping=True, disturbance=False)
        >>> omega, xi, tau = problem.theta(np.zeros(2))
        >>> float(omega), float(xi), tau
        (0.0628, 0.0, None)
        """
        return _theta(z, self.omega_start, self.T, self.damping, self.disturbance)

    def _evaluate(self, z):
        if self._z is not None and np.array_equal(z, self._z):
            return
        z = np.array(z, dtype=float)
        res, coef, jac = _single_projection(self.psi, self.t, self.omega_start, self.damping, self.disturbance, z,
                                            whiten=self.whiten, drift=self.drift, harmonic=self.harmonic,
                                            delta=self.delta)
        self._z, self.res, self.coef, self.jac = z, res, coef, jac

    def residual(self, z):
        """The residual r(z) of the projected fit.

        Parameters
        ----------
        z : array_like
            The scaled search variables.

        Returns
        -------
        numpy.ndarray, (n,)
            The residual of the linear parameters' least-squares fit at theta(z).

        Examples
        --------
        A pure sine at the start frequency leaves no residual:

        >>> import numpy as np
        >>> from gyrograv.estimators.joint import VariableProjection
        >>> t = np.arange(300.0)
        >>> problem = VariableProjection(np.sin(0.0628 * t), t, 0.0628, damping=True, disturbance=False)
        >>> bool(np.abs(problem.residual(np.zeros(2))).max() < 1e-12)
        True
        """
        self._evaluate(z)
        return self.res

    def jacobian(self, z):
        """The exact Jacobian dr/dz.

        Parameters
        ----------
        z : array_like
            The scaled search variables.

        Returns
        -------
        numpy.ndarray, (n, len(z))

        Examples
        --------
        >>> import numpy as np
        >>> from gyrograv.estimators.joint import VariableProjection
        >>> t = np.arange(300.0)
        >>> problem = VariableProjection(np.sin(0.0628 * t), t, 0.0628, damping=True, disturbance=False)
        >>> problem.jacobian(np.zeros(2)).shape
        (300, 2)
        """
        self._evaluate(z)
        return self.jac


def _scan_omega(psi, t, omega_guess, omega_search, disturbance, tau0, whiten=None, raw=None, drift=False, delta=0.0):
    """Coarse scan of omega (xi = 0) in steps of a tenth of the record's frequency resolution.

    ``psi`` is the record as fitted (whitened with ``whiten``), ``raw`` the record itself. A long
    record (more than SCAN_SAMPLES samples) is scanned on every k-th raw sample, keeping at least
    16 a period: the scan only has to land in the minimum's basin, which the refinement on every
    sample then finds, and its cost would otherwise grow as n times the number of periods.
    """
    T = float(t[-1])
    if not omega_guess * T >= 2 * math.pi * MIN_PERIODS:
        raise ValueError(f"the record spans {omega_guess * T / (2 * math.pi):.3g} periods of omega_guess; the joint fit "
                         f"needs at least {MIN_PERIODS} of one to tell the frequency from the offset (check dt and "
                         "omega_guess, or fit with the frequency known: fit_lsq)")
    step = 0.1 * 2 * math.pi / T
    trials = 2 * omega_guess * omega_search / step  # Python floats: inf, not an overflow warning
    if not trials <= MAX_SCAN:
        raise ValueError(f"the record spans {omega_guess * T / (2 * np.pi):.3g} periods of omega_guess, so the frequency "
                         f"scan would need {trials:.3g} trial frequencies (at most {MAX_SCAN}): check the units of "
                         "dt (or t) and omega_guess, or narrow omega_search")
    grid = np.arange(omega_guess * (1 - omega_search), omega_guess * (1 + omega_search) + step, step)
    grid = grid[grid > 0]
    per_period = psi.size * 2 * np.pi / (omega_guess * (1 + omega_search) * T)
    # thinned to SCAN_SAMPLES samples, or to SCAN_WORK trial-samples for a wide scan, keeping >= 16 a period
    k = int(min(max(psi.size // SCAN_SAMPLES, math.ceil(psi.size * grid.size / SCAN_WORK)), per_period // 16))
    if k > 1 and raw is not None:
        psi, t, whiten = raw[::k], t[::k], None
    Z = np.tile([0.0] + ([T / tau0] if disturbance else []), (grid.size, 1))
    Z[:, 0] = (grid - grid[0]) * T                      # every grid frequency as one row of a batch
    rows = max(1, SCAN_BYTES // (8 * 8 * psi.size))     # about 8 arrays of (rows, n) doubles at a time
    cost = np.empty(grid.size)
    for lo in range(0, grid.size, rows):
        hi = min(grid.size, lo + rows)
        res, _, _ = _batch_projection(np.broadcast_to(psi, (hi - lo, psi.size)), t, float(grid[0]), False, disturbance,
                                      Z[lo:hi], whiten=whiten, drift=drift, delta=delta if k <= 1 else 0.0)
        cost[lo:hi] = np.einsum("mn,mn->m", res, res)
    return float(grid[int(np.argmin(cost))])


MIN_PERIODS = 0.25
"""Shortest record, in periods of omega_guess, that the joint fit takes on."""


MAX_SCAN = 100_000
"""Most trial frequencies of the joint fit's scan: omega_search = 5 % over about 1000 periods."""


EPS = float(np.finfo(float).eps)
"""Smallest ``tolerance`` :func:`fit_joint` takes: scipy's least_squares disables a stopping test whose
tolerance is below the machine epsilon (and warns)."""


SCAN_SAMPLES = 20_000
"""Records longer than this are scanned on a subsample (see :func:`_scan_omega`)."""


SCAN_BYTES = 256 * 2**20
"""About the most memory the frequency scan uses at a time (it goes in chunks of trial frequencies)."""


SCAN_WORK = 20_000_000
"""Trial frequencies times samples above which the scan thins the record further (as far as 16 samples
a period allow): a wide ``omega_search`` on a long record (0.99 on 39,000 samples took 15 s) stays bounded.
The default search on records of up to 20,000 samples is below it, and scans every sample as before."""


def fit_joint(psi, dt: float | None = None, omega_guess: float | None = None, *, t=None, damping: bool = True,
              disturbance: bool = False, tau_guess: float | None = None, omega_search: float = 0.05,
              raise_on_failure: bool = True, start: JointEstimate | None = None, nonnegative_damping: bool = True,
              whiten=None, tolerance: float = 1e-15, drift: bool = False,
              longest_tau: float | None = None, harmonic: bool = False, chirp=None) -> JointEstimate:
    """Estimate R, A, beta, omega and xi (optionally D, tau, and a drift rate r) of one record by variable projection.

    Parameters
    ----------
    psi : array_like, (n,)
        One record sampled at t_i = (i-1) dt, radians.
    dt : float
        Sampling step, s.
    omega_guess : float
        Rough frequency, rad/s; the scan covers omega_guess (1 +/- omega_search).
    t : array_like, (n,), optional
        Instead of ``dt``: the sample times as logged, s (strictly increasing; jitter, gaps and
        any epoch allowed). The model is referred to the first sample, t - t[0]; the result keeps
        t[0] as its ``epoch`` and its ``fitted(t)`` takes times on this clock.
    damping : bool
        Estimate xi (else xi = 0).
    disturbance : bool
        Also estimate an exponential disturbance D e^{-t/tau} (tau starts at ``tau_guess``,
        default a third of the record).
    raise_on_failure : bool
        Raise ``ValueError`` when the fit does not converge (default); otherwise return the
        estimate with ``converged=False``.
    nonnegative_damping : bool
        Keep xi >= 0 (default: a physical pendulum is not undamped by friction). With False
        the damping estimate may take either sign, as the unconstrained maximum-likelihood
        estimator does (unbiased where the true damping is near zero; chapter 4).
    start : JointEstimate, optional
        Start the search at this estimate's omega, xi (and tau) instead of scanning omega: a
        warm start for records of the same motion (see :func:`fit_joint_batch`). It must be a
        converged fit of the same model.
    whiten : callable, optional
        A linear map along the last axis of an array that turns the noise of this record into
        white noise of one variance (e.g. :meth:`gyrograv.noise.NoiseModel.whitener`): the fit is
        then generalised least squares, and the covariance and ``residual_rms`` are those of
        that noise model (``residual_rms`` stays the RMS of the raw residuals).
    tolerance : float
        The solver's xtol, ftol and gtol (default 1e-15, as tight as double precision allows), in
        [machine epsilon 2.2e-16, 1): a smaller one disables the solver's stopping tests. 1e-10
        stops a warm start in about a third of the evaluations with R within 1e-5 of its standard
        error of the tight answer (tested); :func:`gyrograv.recording.fit_recording` uses that.
    drift : bool or int
        Also estimate a drift of the zero: True (or 1) a linear one, R + r t, so that R is the zero at the
        first sample (the only level a drifting zero leaves a record to define) and ``r`` its rate, rad/s;
        2 or 3 a curving zero, a polynomial of that degree in t (``r2`` in rad/s^2, ``r3`` in rad/s^3),
        whose R is the zero at the first sample too.
    longest_tau : float, optional
        The longest time constant of the disturbance, in units of the record's length (default
        100): a fit whose tau runs to it is flagged as not identifiable (``converged=False``).
        A "transient" much slower than the record is a straight line over it, a drift.
    harmonic : bool
        Also estimate the pendulum's third harmonic, e^{-3 xi t} (H3s sin 3 omega t + H3c cos 3 omega t):
        the first-order Lindstedt correction of the swing sin(phi) bends, of amplitude A^3/192
        (chapter 2); the fundamental's frequency shift is in omega already.
    chirp : (c, xi_c), optional
        Bend the swing's phase by the fixed delta(t) = c ((1 - e^{-2 xi_c t}) / (2 xi_c) - t)
        (``chirp_phase``): the Lindstedt frequency omega0 (1 - A^2 e^{-2 xi t} / 16) of a damped
        pendulum, whose swing speeds up as it decays, less its mean (which omega takes), with
        c = -omega0 A^2 / 16 and xi_c = xi from a first fit (:func:`gyrograv.recording.fit_recording`
        does this for a large swing). The derivatives by omega and xi treat delta as fixed.

    tau_guess : float, optional
        Start of the disturbance's time constant, s.
    omega_search : float
        Relative half-width of the frequency scan (default 0.05).

    Returns
    -------
    JointEstimate

    Raises
    ------
    ValueError
        Arguments out of range (the message names the argument), a record spanning too few
        periods of ``omega_guess``, or (with ``raise_on_failure``) a fit that does not converge.

    Examples
    --------
    The period told to 2 %, the damping unknown:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> w = 2 * np.pi / 100
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, xi=1e-3,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> fit = gg.fit_joint(psi, 1.0, 0.98 * w)
    >>> fit.converged, abs(fit.R - 60 * gg.ARCSEC) < 3 * fit.standard_error
    (True, True)
    >>> f"{fit.standard_error / gg.ARCSEC:.2f}'', period {2 * np.pi / fit.omega:.2f} s"
    "0.11'', period 100.01 s"
    """
    psi = v.checked_record(psi)
    if psi.ndim != 1:
        raise ValueError("fit_joint takes one record of shape (n,)")
    drift = _drift_degree(drift)
    v.boolean(harmonic, "harmonic")
    omega_guess, omega_search = _checked_model(psi.size, omega_guess, omega_search, damping, disturbance,
                                               nonnegative_damping, drift + 2 * harmonic)
    v.boolean(raise_on_failure, "raise_on_failure")
    tolerance = v.positive_finite(tolerance, "tolerance")
    if not EPS <= tolerance < 1.0:
        raise ValueError(f"tolerance must be in [{EPS:.3g}, 1) (a relative change of the cost, at least the machine "
                         f"epsilon, below which the solver's stopping tests are disabled), got {tolerance!r}")
    t, epoch, _ = v.time_grid(psi.size, dt, t)
    tau0 = _tau_start(t, tau_guess)
    if whiten is not None:
        whiten = _checked_whitener(whiten, psi.size)
    tau_lower = None
    if longest_tau is not None:
        longest_tau = v.positive_finite(longest_tau, "longest_tau")
        tau_lower = min(max(1.0 / longest_tau, _TAU_LOWER), 0.5 * _TAU_UPPER)
        tau0 = min(tau0, 0.9 * t[-1] / tau_lower)
    est = _fit_joint(psi, t, omega_guess, omega_search, tau0, damping=damping, disturbance=disturbance,
                     raise_on_failure=raise_on_failure, start=start, nonnegative_damping=nonnegative_damping,
                     whiten=whiten, tolerance=tolerance, drift=drift, tau_lower=tau_lower, harmonic=harmonic,
                     chirp=_checked_chirp(chirp))
    return _on_clock(est, epoch)


def fit_joint_checked(psi, t, omega_guess: float, *, disturbance: bool, drift: bool, whiten, tolerance: float,
                      longest_tau: float | None, harmonic: bool = False, chirp=None, start=None) -> JointEstimate:
    """:func:`fit_joint` on inputs the caller has checked: the kernel of the default route.

    ``psi`` and ``t`` are a :class:`gyrograv.record.Record`'s samples and its times from the first
    sample, ``whiten`` None or a :class:`gyrograv.recordings.noise.NoiseModel`'s whitening map, and
    every setting is valid; nothing is checked again (:func:`fit_joint` checks each call's inputs,
    which a fit_recording that makes a dozen joint fits of one record paid a dozen times). The
    model is fit_joint's with its defaults (damping fitted and non-negative, omega searched over
    +/- 5 %, the disturbance's tau started at a third of the record), and a fit that does not
    converge is returned, not raised.

    Parameters
    ----------
    psi, t : numpy.ndarray, (n,)
        The record (rad) and its times from the first sample (s), checked.
    omega_guess : float
        Start of the frequency, rad/s.
    disturbance : bool
        Whether the model has the settling transient.
    drift : bool or int
        The drift of the zero, as :func:`fit_joint`'s (checked by the caller).
    whiten : callable or None
        The noise model's whitening map.
    tolerance : float
        The solver's xtol = ftol = gtol.
    longest_tau : float or None
        The longest tau, in record lengths.
    harmonic : bool
        Whether the model has the third harmonic (a large swing).
    chirp : tuple of float, optional
        The phase bend (c, xi_c) of a large decaying swing.
    start : JointEstimate or Start, optional
        Where the search starts.

    Returns
    -------
    JointEstimate
        As :func:`fit_joint` on the same record with ``t`` given, ``raise_on_failure=False``.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.joint import fit_joint_checked
    >>> t = gg.sample_times(300, 1.0)
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=2 * np.pi / 100, xi=1e-3,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> kernel = fit_joint_checked(psi, t, 2 * np.pi / 98, disturbance=False, drift=False, whiten=None,
    ...                            tolerance=1e-10, longest_tau=None)
    >>> kernel.R == gg.fit_joint(psi, t=t, omega_guess=2 * np.pi / 98, tolerance=1e-10).R
    True
    """
    _parameter_count(psi.size, True, disturbance, drift + 2 * harmonic)
    tau0 = t[-1] / 3
    tau_lower = None
    if longest_tau is not None:
        tau_lower = min(max(1.0 / longest_tau, _TAU_LOWER), 0.5 * _TAU_UPPER)
        tau0 = min(tau0, 0.9 * t[-1] / tau_lower)
    return _fit_joint(psi, t, omega_guess, 0.05, tau0, damping=True, disturbance=disturbance, raise_on_failure=False,
                      start=start, nonnegative_damping=True, whiten=whiten, tolerance=tolerance, drift=drift,
                      tau_lower=tau_lower, harmonic=harmonic, chirp=chirp)


def _on_clock(est: JointEstimate, epoch: float) -> JointEstimate:
    """The estimate with ``fitted(t)`` on the input's clock, whose first stamp is ``epoch`` (:mod:`gyrograv.result`)."""
    return est if epoch == 0.0 else dataclasses.replace(est, epoch=float(epoch))


def _checked_chirp(chirp):
    """``chirp`` as None or a pair of finite floats (c, xi_c)."""
    if chirp is None:
        return None
    try:
        c, xi_c = (float(x) for x in chirp)
    except (TypeError, ValueError):
        raise ValueError(f"chirp must be None or a pair (c, xi_c) of numbers, got {chirp!r:.80}") from None
    if not (math.isfinite(c) and math.isfinite(xi_c)):
        raise ValueError(f"chirp must be finite, got {chirp!r:.80}")
    return c, xi_c


def _checked_whitener(whiten, n):
    """``whiten`` wrapped so that what it returns is checked: a finite float array of the shape given."""
    if not callable(whiten):
        raise ValueError(f"whiten must be a callable that whitens an array of shape (n,) or (k, n), got {whiten!r:.80}")

    def checked(x):
        x = np.asarray(x)
        try:
            out = np.asarray(whiten(x), dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"whiten failed on an array of shape {x.shape}: {exc}") from None
        if out.shape != x.shape:
            raise ValueError(f"whiten must return an array of the shape it is given, {x.shape}; got {out.shape}")
        if not np.all(np.isfinite(out)):
            raise ValueError("whiten returned NaN or infinite values")
        return out
    return checked


def _drift_degree(drift) -> int:
    """The degree of the zero's polynomial a ``drift=`` argument asks for: False/0 none, True/1 a linear drift,
    2 or 3 a curving zero."""
    if isinstance(drift, (bool, np.bool_)):
        return int(drift)
    if isinstance(drift, (int, np.integer)) and 0 <= drift <= 3:
        return int(drift)
    raise ValueError(f"drift must be True, False or a degree 0-3 of the zero's polynomial in t, got {drift!r}")


def _checked_model(n, omega_guess, omega_search, damping, disturbance, nonnegative_damping=True, drift=0):
    """The checks of :func:`fit_joint` on the model asked for: (omega_guess, omega_search) as floats."""
    v.boolean(damping, "damping")
    v.boolean(disturbance, "disturbance")
    v.boolean(nonnegative_damping, "nonnegative_damping")
    if omega_guess is None:
        raise ValueError("omega_guess (a rough circular frequency, rad/s) is required")
    omega_guess = v.positive_finite(omega_guess, "omega_guess")
    omega_search = v.positive_finite(omega_search, "omega_search")
    if not omega_search < 1.0:
        raise ValueError(f"omega_search must be < 1 (the scan covers omega_guess (1 +/- omega_search), which must stay "
                         f"above 0), got {omega_search!r}")
    _parameter_count(n, damping, disturbance, drift)
    return omega_guess, omega_search


def _parameter_count(n, damping, disturbance, drift):
    """Refuse a record of ``n`` samples that has no more samples than the joint model has parameters."""
    n_linear = 3 + (1 if disturbance else 0) + int(drift)  # drift: the count of extra linear columns
    n_params = n_linear + 1 + (1 if damping else 0) + (1 if disturbance else 0)
    if n <= n_params:
        raise ValueError(f"psi has {n} samples; the joint model has {n_params} parameters and needs more")


def _tau_start(t, tau_guess):
    """The disturbance's starting time constant: ``tau_guess`` (checked), or a third of the record."""
    return t[-1] / 3 if tau_guess is None else v.positive_finite(tau_guess, "tau_guess")


def _fit_joint(psi, t, omega_guess, omega_search, tau0, *, damping, disturbance, raise_on_failure, start,
               nonnegative_damping, whiten, tolerance, drift=False, tau_lower=None, harmonic=False,
               chirp=None, keep=True) -> JointEstimate:
    """:func:`fit_joint` on a checked record (n,), its times from 0 and checked settings (``keep``: as
    :func:`_package`)."""
    T = t[-1]
    # The solver's tolerances are absolute in parts of the cost: fit the record in units of its own
    # largest value, so that the answer does not depend on the units of psi (radians, or psi * 1e-6).
    level = float(np.max(np.abs(psi)))
    level = level if level > 0 else 1.0
    y = psi / level
    target = y if whiten is None else whiten(y)
    delta = 0.0 if chirp is None else chirp_phase(t, *chirp)

    if start is None:
        omega0, xi0 = _scan_omega(target, t, omega_guess, omega_search, disturbance, tau0, whiten, raw=y, drift=drift,
                                  delta=delta), 0.0
    else:
        if isinstance(start, JointEstimate):
            if not start.converged:
                raise ValueError("start must be a converged JointEstimate (or a Start)")
        elif not isinstance(start, Start):
            raise ValueError("start must be a converged JointEstimate (or a Start)")
        if disturbance and not math.isfinite(start.tau):
            raise ValueError("start has no disturbance time constant; fit it with disturbance=True")
        omega0, xi0 = start.omega, (start.xi if damping else 0.0)
        tau0 = start.tau if disturbance else tau0
    z0, lower, upper = _search_box(T, damping, disturbance, nonnegative_damping, xi0, tau0, tau_lower)
    vp = VariableProjection(target, t, omega0, damping, disturbance, whiten, drift, harmonic)
    vp.delta = delta

    fit = least_squares(vp.residual, z0, jac=vp.jacobian, bounds=(lower, upper),
                        xtol=tolerance, ftol=tolerance, gtol=tolerance, max_nfev=200 * len(z0))
    omega, xi, tau = vp.theta(fit.x)
    res, coef = vp.residual(fit.x), vp.coef
    converged = bool(fit.success) and fit.status > 0 and bool(np.isfinite(res).all())
    problem = "" if converged else f"the solver stopped without converging ({fit.message})"
    if converged and disturbance and (fit.active_mask[-1] != 0 or _at_bound(fit.x[-1], tau_lower)):
        converged, problem = False, _TAU_AT_BOUND
    return _package(t, omega, xi, tau, coef, res, damping=damping, disturbance=disturbance, converged=converged,
                   message=str(fit.message) if converged else problem, raise_on_failure=raise_on_failure,
                   psi=psi, level=level, whiten=whiten, drift=drift, harmonic=harmonic, chirp=chirp, keep=keep)


_ANGLE_PARAMETERS = ("R", "Ac", "As", "D", "r", "r2", "r3", "H3s", "H3c")


_TAU_LOWER, _TAU_UPPER = 1e-2, 1e3  # bounds of T / tau
_TAU_AT_BOUND = ("the disturbance's time constant ran to its bound: D and tau are not identifiable from "
                 "this record (it is too short, or there is no disturbance); fit without disturbance=True")


def _at_bound(t_over_tau: float, tau_lower: float | None = None) -> bool:
    lower = _TAU_LOWER if tau_lower is None else tau_lower
    return bool(t_over_tau <= 1.02 * lower or t_over_tau >= 0.98 * _TAU_UPPER)


def _package(t, omega, xi, tau, coef, res, *, damping, disturbance, converged, message, raise_on_failure,
             psi, level=1.0, whiten=None, drift=False, harmonic=False, chirp=None, keep=True):
    """A JointEstimate from the solution, in the record's units.

    ``coef`` and ``res`` are the linear parameters and the (whitened, with ``whiten``) residuals of the
    projected fit of the record divided by ``level``; ``psi`` is the record itself. The fitted curve and the
    model's Jacobian come from one evaluation at the solution (:func:`gyrograv.model.motion.joint_signal_jacobian`),
    whitened together in one call; the covariance is sigma^2 (J^T J)^-1 of that Jacobian. With ``keep`` the
    estimate holds its residuals, their whitened form and the whitened Jacobian (a batch's estimates do not).
    """
    R, Ac, As = coef[:3]
    A, beta = math.hypot(Ac, As), math.atan2(As, Ac)
    R, A = float(R) * level, A * level
    D = float(coef[3]) * level if disturbance else 0.0
    # the drift's coefficients, of the columns t (t/T)^(k-1) (:func:`_single_projection`), as r, r2, r3
    T = float(t[-1])
    rates = [float(coef[3 + int(disturbance) + k]) * level / T**k if k < int(drift) else 0.0 for k in range(3)]
    rate = rates[0]
    h3 = (float(coef[-2]) * level, float(coef[-1]) * level) if harmonic else (0.0, 0.0)
    tau = float(tau) if disturbance else math.inf
    if converged and not all(math.isfinite(x) for x in (R, A, D)):
        raise ValueError(f"psi reaches {level!r}: the fitted offset and amplitude overflow double precision in its units")
    names = ["R", "Ac", "As", "omega"] + (["xi"] if damping else []) + (["D", "tau"] if disturbance else []) \
        + ["r", "r2", "r3"][:int(drift)] + (["H3s", "H3c"] if harmonic else [])
    with np.errstate(over="ignore", invalid="ignore"):  # a solution far out of scale: refused below as non-finite
        curve, J = joint_signal_jacobian(t, names, R, A, beta, float(omega), float(xi), D, tau, r=rate, r2=rates[1],
                                         r3=rates[2], h3=h3, chirp=chirp or (0.0, 0.0))
        raw = psi - curve
    white = raw
    if whiten is not None:  # one call whitens the Jacobian and the residuals
        stacked = whiten(np.vstack([J.T, raw]))
        J, white = stacked[:-1].T, stacked[-1]
    # in the units of the fit (the record over level): the angles' columns as they are, the others over level
    f = np.array([level if name in _ANGLE_PARAMETERS else 1.0 for name in names])
    finite = all(math.isfinite(float(x)) for x in (*coef, omega, xi))
    covariance, converged, problem = _covariance(J * (f / level), res, names, converged, message, finite)
    if not converged and raise_on_failure:
        raise ValueError(f"the joint fit failed: {problem}")
    se = {name: float(value) * fk for name, value, fk in zip(names, np.sqrt(np.diag(covariance)), f)}
    with np.errstate(over="ignore", invalid="ignore"):
        covariance = covariance * np.outer(f, f)
    rms = float(np.sqrt(np.mean(res**2))) * level if whiten is None else float(np.sqrt(np.mean(raw**2)))
    arrays = dict(residuals=raw, whitened=white, jacobian=J) if keep else {}
    return JointEstimate(R=R, A=A, beta=beta, omega=float(omega), xi=float(xi), D=D, tau=tau, covariance=covariance,
                         names=tuple(names), standard_errors=se, residual_rms=rms, converged=converged,
                         message=str(problem), r=rate, r2=rates[1], r3=rates[2], h3s=h3[0], h3c=h3[1], chirp=chirp or (0.0, 0.0), **arrays)


def _covariance(J, res, names, converged, problem, finite):
    """sigma^2 (J^T J)^-1 of the fit's Jacobian ``J`` and whitened residuals ``res`` (in the fit's units), and
    whether the fit still counts as converged (the parameters finite and identifiable), with the problem if not."""
    p = len(names)
    sigma2 = float(res @ res) / (res.size - p)
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    finite = finite and bool(np.all(np.isfinite(J)))
    sv = np.linalg.svd(J / scale, compute_uv=False) if finite else np.array([1.0, 0.0])
    if converged and not finite:
        converged, problem = False, "the fit ran to non-finite parameters (the record is far out of scale or degenerate)"
    if not converged:
        return np.full((p, p), np.inf), converged, problem
    if sv[-1] <= 1e-10 * sv[0]:
        return np.full((p, p), np.inf), False, (
            f"the parameters {names} are not identifiable from this record (condition number "
            f"{sv[0] / max(sv[-1], 1e-300):.1e}); fit fewer of them or use a longer record")
    Js = J / scale
    try:
        covariance = sigma2 * np.linalg.inv(Js.T @ Js) / np.outer(scale, scale)
    except np.linalg.LinAlgError:  # J^T J squares the condition: exactly singular on some kernels (Prescott)
        covariance = np.full((p, p), np.nan)
    if not (np.all(np.isfinite(covariance)) and np.all(np.diag(covariance) >= 0)):
        return np.full((p, p), np.inf), False, ("the covariance of the parameters came out non-finite or negative: "
                                                "they are not identifiable")
    return covariance, converged, problem


def _batch_projection(psi, t, omega_start, damping, disturbance, Z, whiten=None, drift=False, harmonic=False,
                      delta=0.0):
    """The projected residuals (m, n), linear parameters (m, p) and exact Jacobians (m, n, q) of m records.

    Golub & Pereyra's Jacobian: dr/dz_k = -(P_perp dPhi_k c + Phi^+T dPhi_k^T r) / T with
    Phi = Q R (thin QR), so one evaluation costs a QR factorisation of the n x p basis, not
    p + 1 of them as finite differences would. Row i of Z holds record i's search variables.

    ``whiten``, if given, is a linear map along the last axis that turns the noise into white
    noise of one variance (generalised least squares): it is applied to the basis and its
    derivatives, and ``psi`` must be passed already whitened; the residuals are then whitened.
    """
    T = t[-1]
    W = (lambda x: x) if whiten is None else whiten
    omega = omega_start + Z[:, 0] / T
    xi = Z[:, 1] / T if damping else np.zeros(len(Z))
    decay = np.exp(-xi[:, None] * t)
    wt = omega[:, None] * t + delta
    s, c = decay * np.sin(wt), decay * np.cos(wt)
    raw = [np.broadcast_to(1.0, s.shape), s, c, t * s, t * c]
    if disturbance:
        e = np.exp(-(Z[:, -1] / T)[:, None] * t)
        raw += [e, t * e]
    column = t
    for k in range(int(drift)):  # the drift's columns t (t/T)^k are linear, on no searched variable
        column = t if k == 0 else column * (t / T)
        raw.append(np.broadcast_to(column, s.shape))
    if harmonic:  # the pendulum's third harmonic, e^{-3 xi t} (H3s sin 3 omega t + H3c cos 3 omega t)
        decay3 = decay**3
        s3, c3 = decay3 * np.sin(3 * wt), decay3 * np.cos(3 * wt)
        raw += [s3, c3, 3 * t * s3, 3 * t * c3]
    if whiten is not None:  # one call for every column: a whitening filter's set-up is paid once
        raw = list(W(np.stack(raw)))
    at = 5 + 2 * int(disturbance) + int(drift)
    cols = raw[:3] + ([raw[5]] if disturbance else []) + raw[at - int(drift):at] \
        + (raw[at:at + 2] if harmonic else [])
    ts, tc = raw[3], raw[4]
    te = raw[6] if disturbance else None
    q, r = np.linalg.qr(np.stack(cols, axis=-1))                     # (m, n, p), (m, p, p)
    qT = np.swapaxes(q, 1, 2)
    qpsi = (qT @ psi[..., None])[..., 0]
    coef = np.linalg.solve(r, qpsi[..., None])[..., 0]
    res = psi - (q @ qpsi[..., None])[..., 0]
    Ac, As = coef[:, 1:2], coef[:, 2:3]
    zero = np.zeros(len(Z))

    def dots(u):
        return np.einsum("mn,mn->m", u, res)

    extra = [zero] * (int(disturbance) + int(drift))
    derivs = [Ac * tc - As * ts]
    h_omega, h_xi, after_d = [], [], [zero] * (int(drift) + 2 * int(harmonic))
    if harmonic:
        H3s, H3c = coef[:, -2:-1], coef[:, -1:]
        ts3, tc3 = raw[at + 2], raw[at + 3]       # 3 t s3, 3 t c3
        derivs[0] = derivs[0] + H3s * tc3 - H3c * ts3
        h_omega, h_xi = [dots(tc3), -dots(ts3)], [-dots(ts3), -dots(tc3)]
    rows = [np.stack([zero, dots(tc), -dots(ts)] + extra + h_omega, axis=-1)]
    if damping:
        derivs.append(-(Ac * ts + As * tc) - ((H3s * ts3 + H3c * tc3) if harmonic else 0.0))
        rows.append(np.stack([zero, -dots(ts), -dots(tc)] + extra + h_xi, axis=-1))
    if disturbance:
        derivs.append(-coef[:, 3:4] * te)
        rows.append(np.stack([zero, zero, zero, -dots(te)] + after_d, axis=-1))
    rT = np.swapaxes(r, 1, 2)
    jac = np.empty(res.shape + (len(derivs),))
    for k, (a, g) in enumerate(zip(derivs, rows)):
        qa = qT @ a[..., None]
        w = np.linalg.solve(rT, g[..., None])
        jac[..., k] = -(a - (q @ qa)[..., 0]) - (q @ w)[..., 0]
    return res, coef, jac / T


def _single_projection(psi, t, omega_start, damping, disturbance, z, whiten=None, drift=False, harmonic=False,
                       delta=0.0):
    """:func:`_batch_projection` of one record: the projected residuals (n,), linear parameters (p,) and
    exact Jacobian (n, q) at the search variables ``z`` (q,), ``psi`` already whitened with ``whiten``.

    The same arithmetic on 2-D arrays: the basis and its derivatives as the rows of one array
    (whitened in one call), one Householder QR (LAPACK geqrf/orgqr), triangular solves with R and R^T
    (trtrs) in place of the general solves, and every derivative column of the Jacobian in one
    product, J = -(A - Q Q^T A) - Q R^-T G. The least-squares search evaluates it once per step;
    on a batch of one, :func:`_batch_projection`'s batched calls cost several times as much
    (tests/test_joint.py holds the two equal).
    """
    T = t[-1]
    omega = omega_start + z[0] / T
    xi = z[1] / T if damping else 0.0
    n = t.size
    at = 5 + 2 * int(disturbance) + int(drift)
    rows = np.empty((at + (4 if harmonic else 0), n))
    wt = omega * t + delta
    decay = np.exp(-xi * t)
    rows[0] = 1.0
    np.multiply(decay, np.sin(wt), out=rows[1])
    np.multiply(decay, np.cos(wt), out=rows[2])
    np.multiply(t, rows[1], out=rows[3])
    np.multiply(t, rows[2], out=rows[4])
    if disturbance:
        rows[5] = np.exp(-(z[-1] / T) * t)
        np.multiply(t, rows[5], out=rows[6])
    for k in range(int(drift)):  # the drift's columns t (t/T)^k are linear, on no searched variable
        rows[at - int(drift) + k] = t if k == 0 else rows[at - int(drift) + k - 1] * (t / T)
    if harmonic:  # the pendulum's third harmonic, e^{-3 xi t} (H3s sin 3 omega t + H3c cos 3 omega t)
        decay3 = decay**3
        np.multiply(decay3, np.sin(3 * wt), out=rows[at])
        np.multiply(decay3, np.cos(3 * wt), out=rows[at + 1])
        np.multiply(3 * t, rows[at], out=rows[at + 2])
        np.multiply(3 * t, rows[at + 1], out=rows[at + 3])
    if whiten is not None:  # one call for every column: a whitening filter's set-up is paid once
        rows = np.asarray(whiten(rows), dtype=float)
    basis = [0, 1, 2] + ([5] if disturbance else []) + list(range(at - int(drift), at)) \
        + ([at, at + 1] if harmonic else [])
    p = len(basis)
    qr, tau, _, info = _lapack.dgeqrf(rows[basis].T)               # (n, p), Fortran order
    if info != 0:
        raise np.linalg.LinAlgError(f"QR factorisation failed (LAPACK geqrf info {info})")
    r = np.triu(qr[:p])
    q, _, info = _lapack.dorgqr(qr, tau)
    if info != 0:
        raise np.linalg.LinAlgError(f"QR factorisation failed (LAPACK orgqr info {info})")
    qpsi = psi @ q
    coef = _triangular_solve(r, qpsi, trans=0)
    res = psi - q @ qpsi
    Ac, As = coef[1], coef[2]
    ts, tc = rows[3], rows[4]
    zero = [0.0] * (int(disturbance) + int(drift))
    derivs = [Ac * tc - As * ts]
    h_omega, h_xi, after_d = [], [], [0.0] * (int(drift) + 2 * int(harmonic))
    if harmonic:
        H3s, H3c = coef[-2], coef[-1]
        ts3, tc3 = rows[at + 2], rows[at + 3]      # 3 t s3, 3 t c3
        derivs[0] = derivs[0] + H3s * tc3 - H3c * ts3
        h_omega, h_xi = [float(tc3 @ res), -float(ts3 @ res)], [-float(ts3 @ res), -float(tc3 @ res)]
    dts, dtc = float(ts @ res), float(tc @ res)
    g = [[0.0, dtc, -dts] + zero + h_omega]
    if damping:
        derivs.append(-(Ac * ts + As * tc) - ((H3s * ts3 + H3c * tc3) if harmonic else 0.0))
        g.append([0.0, -dts, -dtc] + zero + h_xi)
    if disturbance:
        derivs.append(-coef[3] * rows[6])
        g.append([0.0, 0.0, 0.0, -float(rows[6] @ res)] + after_d)
    A = np.array(derivs).T                                          # (n, q)
    w = _triangular_solve(r, np.array(g).T, trans=1)                # R^-T G, (p, q)
    jac = -(A - q @ (q.T @ A)) - q @ w
    return res, coef, jac / T


def _triangular_solve(r, b, trans):
    """R^-1 b (``trans`` 0) or R^-T b (1) for the upper triangular p x p R of a QR factor (LAPACK trtrs)."""
    x, info = _lapack.dtrtrs(r, b, lower=0, trans=trans)
    if info != 0:  # a zero on R's diagonal: the basis is singular there, which the general solve refused too
        raise np.linalg.LinAlgError("Singular matrix")
    return x
