"""A joint estimator that needs no compensation: R, A, beta, omega and xi from one record.

The paper removes model-mismatch errors by computing them and subtracting them, which needs
the damping and the frequency error from somewhere. The joint estimator instead fits the
model that contains them,

    psi(t) = R + e^{-xi t} (Ac sin(omega t) + As cos(omega t))  [+ D e^{-t/tau}],

by nonlinear least squares with the linear parameters projected out (variable projection,
Golub & Pereyra): for given nonlinear parameters theta = (omega, xi[, tau]) the linear ones
(R, Ac, As[, D]) are the LSQ solution, and only theta is searched. A coarse scan of omega
around the rough guess (the projected residual has local minima a record's frequency
resolution apart) gives the start; Levenberg-Marquardt refines it. The covariance is
sigma^2 (J^T J)^-1 from the Jacobian of the full model at the solution, with sigma^2 estimated
from the residuals. It never returns a silently wrong answer: a fit that does not converge
raises ``ValueError`` (or, with ``raise_on_failure=False``, returns ``converged=False``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lapack as _lapack
from scipy.optimize import least_squares

from .. import _validation as v
from .lsq import amplitude_phase_standard_errors
from ..model.motion import chirp_phase, joint_signal, joint_signal_jacobian, sample_times, signal
from ..result import Result

__all__ = ["JointEstimate", "JointBatch", "fit_joint", "fit_joint_batch", "fit_joint_linearised",
           "ml_estimate", "VariableProjection", "LINEARISED_TOLERANCE"]


@dataclass(frozen=True)
class JointEstimate(Result):
    """Result of :func:`fit_joint` (radians, seconds, rad/s, 1/s).

    ``covariance`` is over ``names`` in that order (R, Ac, As, omega, then xi, D, tau, r, H3s,
    H3c as fitted). ``parameters`` holds every parameter the fit reports: those of ``names``, and
    A, beta and the period 2 pi / omega derived from them; ``standard_errors`` has the same keys
    (white noise, or the noise model of ``whiten``), those of A and beta by the delta method on
    the covariance of (Ac, As) (NaN when the fit did not converge: those of ``names`` are then
    inf, the covariance being unknown), the period's from omega's; ``standard_error``
    is R's. ``converged`` says whether the solver met its tolerances. ``epoch`` is the first stamp
    the fit was given (0 for ``dt``): ``fitted(t)`` takes times on that clock (``gyrograv.result``).
    A fit of one record (:func:`fit_joint`) keeps what it computed at its solution (``residuals``,
    ``whitened``, ``jacobian``); the estimates of a batch keep none of them.

    Attributes
    ----------
    R : float
        The zero, radians (with ``drift``: the zero at the first sample).
    A, beta : float
        Amplitude (radians) and phase (radians, in (-pi, pi]) of the swing at the first sample;
        ``Ac`` = A cos(beta) and ``As`` = A sin(beta) are properties.
    omega : float
        Angular frequency of the swing, rad/s.
    xi : float
        Damping, 1/s (0 where it was not fitted).
    D, tau : float
        The disturbance D exp(-t/tau): radians and seconds (0 and inf where it was not fitted).
    covariance : ndarray, shape (p, p)
        Covariance of the fitted parameters over ``names``, in their units (radians, rad/s, 1/s,
        s): white noise of the residuals' variance, or the noise model of ``whiten``. All inf
        where the fit did not converge.
    names : tuple of str
        The p fitted parameters, in the order of ``covariance``.
    standard_errors : dict
        Name -> standard error, over the keys of ``parameters`` (``names``, and A, beta and the
        period, derived as above).
    residual_rms : float
        Root mean square of the raw residuals, radians.
    converged : bool
        Whether the solver met its tolerances and the parameters are identifiable.
    message : str
        The solver's message, or why the fit is not converged.
    r : float
        Drift rate of the zero, rad/s (0 unless ``drift``).
    h3s, h3c : float
        The third harmonic's sine and cosine amplitudes at the first sample, radians (0 unless
        ``harmonic``).
    chirp : tuple of float
        The fixed phase bend (c, xi_c) of ``chirp_phase``, rad/s and 1/s ((0, 0): none).
    epoch : float
        The first stamp the fit was given, s (0 for ``dt``).
    residuals : ndarray, shape (n,), or None
        The record less the fitted curve at its times, radians (None for a batch's estimate).
    whitened : ndarray, shape (n,), or None
        The residuals whitened by the noise model of ``whiten`` (the residuals themselves under
        white noise).
    jacobian : ndarray, shape (n, p), or None
        The model's Jacobian over ``names`` at the solution, whitened the same way: ``covariance``
        is the residuals' variance times (J^T J)^-1 of it.

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> t = np.arange(900.0)
    >>> psi = 1e-4 + np.exp(-1e-3 * t) * 1e-2 * np.sin(2 * np.pi * t / 300 + 0.3)
    >>> psi = psi + 1e-6 * np.random.default_rng(0).standard_normal(t.size)
    >>> j = gg.fit_joint(psi, omega_guess=2 * np.pi / 300, t=t + 5e8)
    >>> j.converged, [k for k in j.parameters if k not in j.standard_errors]
    (True, [])
    >>> bool(np.sqrt(np.mean((psi - j.fitted(t + 5e8)) ** 2)) < 2e-6)   # fitted on the input's clock
    True
    """

    R: float
    A: float
    beta: float
    omega: float
    xi: float
    D: float
    tau: float
    covariance: np.ndarray
    names: tuple
    standard_errors: dict
    residual_rms: float
    converged: bool
    message: str
    r: float = 0.0
    h3s: float = 0.0
    h3c: float = 0.0
    chirp: tuple = (0.0, 0.0)
    epoch: float = 0.0
    residuals: np.ndarray | None = field(default=None, compare=False, repr=False)
    whitened: np.ndarray | None = field(default=None, compare=False, repr=False)
    jacobian: np.ndarray | None = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        # the derived parameters' standard errors, always recomputed from the covariance (a rescaled or
        # replaced estimate carries the new one)
        names = list(self.names)
        se = {k: float(x) for k, x in self.standard_errors.items() if k not in _DERIVED}
        if "Ac" in names and "As" in names:
            ia, ib = names.index("Ac"), names.index("As")
            C = np.asarray(self.covariance, dtype=float)
            sub = C[np.ix_([ia, ib], [ia, ib])] if C.shape == (len(names), len(names)) else np.full((2, 2), np.nan)
            if not (self.converged and np.all(np.isfinite(sub))):
                sub = np.full((2, 2), np.nan)
            se_A, se_beta = amplitude_phase_standard_errors(self.Ac, self.As, sub)
            se["A"], se["beta"] = float(se_A), float(se_beta)
        if "omega" in names:
            with np.errstate(all="ignore"):   # an estimate far out of scale has its period's inf or NaN
                se["period"] = float(2 * np.pi * np.float64(se.get("omega", math.nan)) / np.float64(self.omega) ** 2)
        object.__setattr__(self, "standard_errors", se)

    @property
    def parameters(self) -> dict:
        """Every parameter the fit reports, those of ``names`` and A, beta and the period (class docstring)."""
        values = {"R": self.R, "Ac": self.Ac, "As": self.As, "omega": self.omega, "xi": self.xi, "D": self.D,
                  "tau": self.tau, "r": self.r, "H3s": self.h3s, "H3c": self.h3c}
        out = {k: float(values[k]) for k in self.names}
        if "Ac" in out:
            out.update(A=float(self.A), beta=float(self.beta))
        if "omega" in out:
            with np.errstate(divide="ignore"):
                out["period"] = float(2 * np.pi / np.float64(self.omega))
        return out

    @property
    def standard_error(self) -> float:
        """The standard error of R (``standard_errors["R"]``; NaN where the fit gives none)."""
        return float(self.standard_errors.get("R", math.nan))

    @property
    def Ac(self) -> float:
        """A cos(beta), rad."""
        return self.A * math.cos(self.beta)

    @property
    def As(self) -> float:
        """A sin(beta), rad."""
        return self.A * math.sin(self.beta)

    def fitted(self, t) -> np.ndarray:
        """The fitted signal R + exp(-xi t) (Ac sin(omega t) + As cos(omega t)) [+ D exp(-t/tau)] [+ r t],
        t counted from the first sample, at times ``t`` (s, on the input's clock: the stamps the fit was given,
        else from the first sample)."""
        t = v.evaluation_times(t) - self.epoch
        with np.errstate(over="ignore", invalid="ignore"):  # far from the record the damped swing overflows:
            out = self.curve(t)                             # finite_curve refuses it, naming t
        return v.finite_curve(out)

    def curve(self, t: np.ndarray) -> np.ndarray:
        """:meth:`fitted` at times ``t`` from the first sample (s), for a kernel that has checked ``t``: the
        signal (:func:`gyrograv.model.motion.joint_signal`), unchecked (values that overflow come back as they are)."""
        return joint_signal(t, self.R, self.A, self.beta, self.omega, self.xi, self.D, self.tau, r=self.r,
                            h3=(self.h3s, self.h3c), chirp=self.chirp)

    def physical_parameters(self) -> tuple[dict, dict]:
        """The parameters as a user reads them, and their standard errors: two dicts over R, A, beta,
        omega, xi (then D and tau when fitted) and the period 2 pi / omega.

        The standard errors of A and beta come from those of (Ac, As) by the delta method on the
        covariance (NaN when the fit did not converge); the period's from omega's.
        """
        se = dict(self.standard_errors)   # A's and beta's by the delta method (__post_init__)
        params = {"R": self.R, "A": self.A, "beta": self.beta, "omega": self.omega, "xi": self.xi}
        ses = {"R": se["R"], "A": se["A"], "beta": se["beta"], "omega": se["omega"], "xi": se.get("xi", math.nan)}
        names = list(self.names)
        if "D" in names:
            params.update(D=self.D, tau=self.tau)
            ses.update(D=se["D"], tau=se["tau"])
        if "r" in names:
            params["r"] = self.r
            ses["r"] = se["r"]
        if "H3s" in names:
            params.update(H3s=self.h3s, H3c=self.h3c)
            ses.update(H3s=se["H3s"], H3c=se["H3c"])
        params["period"] = 2 * math.pi / self.omega
        ses["period"] = 2 * math.pi * ses["omega"] / self.omega**2
        return params, ses

    def _items(self):
        from .._display import angle, angle_pm, measured

        se = self.standard_errors
        items = [("R", angle_pm(self.R, se.get('R', math.nan))),
                 ("amplitude", angle(self.A)),
                 ("period", measured(2 * math.pi / self.omega, 2 * math.pi * se.get('omega', math.nan) / self.omega**2,
                                     " s")),
                 ("xi", measured(self.xi, se.get('xi', math.nan), " 1/s"))]
        if self.D != 0.0 or "D" in self.names:
            items += [("D", angle_pm(self.D, se.get('D', math.nan))),
                      ("tau", measured(self.tau, se.get('tau', math.nan), " s"))]
        return items

    def __repr__(self) -> str:
        from .._display import angle, call

        return call("JointEstimate", self._items()[:1] + [(k, v.split(" +/- ")[0]) for k, v in self._items()[1:]]
                    + [("residual_rms", angle(self.residual_rms)), ("converged", self.converged)])

    def summary(self) -> str:
        """A fit report: every parameter with its standard error (arcseconds, rad, seconds, 1/s); the standard
        errors are those of the noise model the fit was whitened by (white noise unless ``whiten`` was given)."""
        from .._display import angle, angle_pm, lines, parameters

        se = self.standard_errors
        return lines([("method", "joint fit" + ("" if self.converged else "  (NOT converged: " + self.message + ")")),
                      ("R", angle_pm(self.R, se.get("R", math.nan)))] + parameters(self.parameters, se)
                     + [("residual RMS", angle(self.residual_rms))])


_DERIVED = ("A", "beta", "period")
"""The parameters a :class:`JointEstimate` derives from those it fits (their standard errors too)."""


@dataclass(frozen=True)
class Start:
    """Where a joint fit's search starts: the frequency, the damping and the disturbance's time constant of a
    fit of a record of the same motion (what :func:`fit_joint`'s ``start`` takes from it).

    Parameters
    ----------
    omega : float
        Angular frequency, rad/s.
    xi : float
        Damping, 1/s.
    tau : float
        The disturbance's time constant, s (inf: none).

    Examples
    --------
    >>> from gyrograv.estimators.joint import Start
    >>> Start(omega=0.01496, xi=2.5e-5, tau=180.0).tau
    180.0
    """

    omega: float
    xi: float
    tau: float = math.inf

    def __post_init__(self):
        v.positive_finite(self.omega, "omega")
        v.nonnegative_finite(abs(self.xi), "xi")
        if not (self.tau > 0):
            raise ValueError(f"tau must be > 0 (inf: no disturbance), got {self.tau!r}")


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
    drift : bool
        Also estimate a linear drift of the zero, R + r t: R is then the zero at the first sample
        (the only level a drifting zero leaves a record to define) and ``r`` its rate, rad/s.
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
    v.boolean(drift, "drift")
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
    disturbance, drift : bool
        Whether the model has the settling transient, the drift.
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


_ANGLE_PARAMETERS = ("R", "Ac", "As", "D", "r", "H3s", "H3c")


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
    rate = float(coef[3 + int(disturbance)]) * level if drift else 0.0
    h3 = (float(coef[-2]) * level, float(coef[-1]) * level) if harmonic else (0.0, 0.0)
    tau = float(tau) if disturbance else math.inf
    if converged and not all(math.isfinite(x) for x in (R, A, D)):
        raise ValueError(f"psi reaches {level!r}: the fitted offset and amplitude overflow double precision in its units")
    names = ["R", "Ac", "As", "omega"] + (["xi"] if damping else []) + (["D", "tau"] if disturbance else []) \
        + (["r"] if drift else []) + (["H3s", "H3c"] if harmonic else [])
    with np.errstate(over="ignore", invalid="ignore"):  # a solution far out of scale: refused below as non-finite
        curve, J = joint_signal_jacobian(t, names, R, A, beta, float(omega), float(xi), D, tau, r=rate, h3=h3,
                                         chirp=chirp or (0.0, 0.0))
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
                         message=str(problem), r=rate, h3s=h3[0], h3c=h3[1], chirp=chirp or (0.0, 0.0), **arrays)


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
    covariance = sigma2 * np.linalg.inv(Js.T @ Js) / np.outer(scale, scale)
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
    if drift:  # the drift's column r t is linear and depends on no searched variable
        raw.append(np.broadcast_to(t, s.shape))
    if harmonic:  # the pendulum's third harmonic, e^{-3 xi t} (H3s sin 3 omega t + H3c cos 3 omega t)
        decay3 = decay**3
        s3, c3 = decay3 * np.sin(3 * wt), decay3 * np.cos(3 * wt)
        raw += [s3, c3, 3 * t * s3, 3 * t * c3]
    if whiten is not None:  # one call for every column: a whitening filter's set-up is paid once
        raw = list(W(np.stack(raw)))
    at = 5 + 2 * int(disturbance) + int(drift)
    cols = raw[:3] + ([raw[5]] if disturbance else []) + ([raw[at - 1]] if drift else []) \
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
    if drift:  # the drift's column r t is linear and depends on no searched variable
        rows[at - 1] = t
    if harmonic:  # the pendulum's third harmonic, e^{-3 xi t} (H3s sin 3 omega t + H3c cos 3 omega t)
        decay3 = decay**3
        np.multiply(decay3, np.sin(3 * wt), out=rows[at])
        np.multiply(decay3, np.cos(3 * wt), out=rows[at + 1])
        np.multiply(3 * t, rows[at], out=rows[at + 2])
        np.multiply(3 * t, rows[at + 1], out=rows[at + 3])
    if whiten is not None:  # one call for every column: a whitening filter's set-up is paid once
        rows = np.asarray(whiten(rows), dtype=float)
    basis = [0, 1, 2] + ([5] if disturbance else []) + ([at - 1] if drift else []) + ([at, at + 1] if harmonic else [])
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


def _batch_levenberg_marquardt(psi, t, omega_start, damping, disturbance, z0, lower, upper, max_iterations=100):
    """Projected Levenberg-Marquardt on every record at once; returns (Z, res, coef, converged)."""
    m = len(psi)
    Z = np.tile(z0, (m, 1))
    res, coef, jac = _batch_projection(psi, t, omega_start, damping, disturbance, Z)
    cost = np.einsum("mn,mn->m", res, res)
    lam = np.full(m, 1e-3)
    done = np.zeros(m, bool)
    for _ in range(max_iterations):
        idx = np.flatnonzero(~done)
        if idx.size == 0:
            break
        J = jac[idx]
        JT = np.swapaxes(J, 1, 2)
        g = (JT @ res[idx][..., None])[..., 0]
        A = JT @ J
        diag = np.einsum("mqq->mq", A)
        step = -np.linalg.solve(A + lam[idx, None, None] * (diag[:, :, None] * np.eye(len(z0))), g[..., None])[..., 0]
        Znew = np.clip(Z[idx] + step, lower, upper)
        r_new, c_new, j_new = _batch_projection(psi[idx], t, omega_start, damping, disturbance, Znew)
        cost_new = np.einsum("mn,mn->m", r_new, r_new)
        better = cost_new < cost[idx]
        moved = np.max(np.abs(Znew - Z[idx]) / (1e-12 + np.abs(Z[idx])), axis=1)
        # the cost at the minimum is known to ~n eps of itself: a decrease below 1e-12 of it moves the
        # parameters by ~1e-6 sqrt(n) of their standard errors, far below anything that matters
        predicted = -(2 * np.einsum("mq,mq->m", g, step) + np.einsum("mq,mqr,mr->m", step, A, step))
        small = (cost[idx] - cost_new <= 1e-12 * cost[idx]) | (moved <= 1e-12) | (predicted <= 1e-12 * cost[idx])
        good = idx[better]
        Z[good], res[good], coef[good], jac[good], cost[good] = Znew[better], r_new[better], c_new[better], j_new[better], cost_new[better]
        lam[good] = np.maximum(lam[good] / 10, 1e-9)
        lam[idx[~better]] *= 10
        done[idx[small & (better | (predicted <= 1e-12 * cost[idx]))]] = True
        done[idx[~better & (lam[idx] > 1e12)]] = True       # no step improves the cost: at the minimum
    return Z, res, coef, done


def _single_fits(n, t, omega_guess, omega_search, tau_guess, *, damping, disturbance, nonnegative_damping):
    """:func:`fit_joint` of single records of a checked batch on the times ``t``, its settings checked
    once: a function (record, raise_on_failure, start=None, tolerance=1e-15) -> JointEstimate.

    The records are fitted on the times :func:`fit_joint` would make of ``t`` (the batch's grid given
    as stamps), so that a record gives the answer it gives on its own.
    """
    omega_guess, omega_search = _checked_model(n, omega_guess, omega_search, damping, disturbance, nonnegative_damping)
    grid, _, _ = v.time_grid(n, None, t)
    tau0 = _tau_start(grid, tau_guess)

    def single(psi, *, raise_on_failure, start=None, tolerance=1e-15):
        return _fit_joint(psi, grid, omega_guess, omega_search, tau0, damping=damping, disturbance=disturbance,
                          raise_on_failure=raise_on_failure, start=start, nonnegative_damping=nonnegative_damping,
                          whiten=None, tolerance=tolerance, keep=False)

    return single


def fit_joint_batch(records, dt: float | None = None, omega_guess: float | None = None, *, t=None,
                    damping: bool = True, disturbance: bool = False,
                    tau_guess: float | None = None, omega_search: float = 0.05, raise_on_failure: bool = True,
                    nonnegative_damping: bool = True, chunk: int = 64) -> list:
    """:func:`fit_joint` for a batch of records of the same motion, all at once: for Monte Carlo sweeps.

    The mean of the records (noise averaged away) is fitted first by :func:`fit_joint`, with
    the omega scan; from that solution every record is then refined by one Levenberg-Marquardt
    iteration run on all records together (numpy over the batch, ``chunk`` records at a time to
    bound memory: about 8 (p + q + 2) n ``chunk`` bytes). Bounds and flags are those of
    :func:`fit_joint`; a record that does not converge within 100 iterations is fitted again
    by :func:`fit_joint` from scratch. Where both converge, the two find the same minimum to a
    small fraction of its standard error (tested record by record). Records of different
    motions (other instruments, other days) should be fitted one by one.

    Parameters
    ----------
    records : array_like, shape (m, n)
        m records of n samples at step dt (or at the shared times ``t``), radians.
    dt, omega_guess, t, damping, disturbance, tau_guess, omega_search, raise_on_failure, nonnegative_damping
        As :func:`fit_joint` (``t``: the times shared by every record).
    chunk : int
        Records refined together.

    Returns
    -------
    list of JointEstimate, one per record, in order (``fitted(t)`` on the clock of ``t``, or from the
    first sample for ``dt``).

    Raises
    ------
    ValueError
        As :func:`fit_joint`; records that are not a 2-D array.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> w = 2 * np.pi / 100
    >>> rng = np.random.default_rng(2)
    >>> records = np.stack([gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, xi=1e-3,
    ...                                 noise_sd=2 * gg.ARCSEC, rng=rng) for _ in range(4)])
    >>> fits = gg.fit_joint_batch(records, 1.0, w)
    >>> [abs(f.R - 60 * gg.ARCSEC) < 3 * f.standard_error for f in fits]
    [True, True, True, True]
    """
    batch = v.checked_record(records, "records")
    if batch.ndim != 2:
        raise ValueError(f"records must have shape (m, n), got {batch.shape}")
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    v.boolean(raise_on_failure, "raise_on_failure")
    t, epoch, _ = v.time_grid(batch.shape[1], dt, t)
    single = _single_fits(batch.shape[1], t, omega_guess, omega_search, tau_guess, damping=damping,
                          disturbance=disturbance, nonnegative_damping=nonnegative_damping)
    shared = single(batch.mean(axis=0), raise_on_failure=False)
    if not shared.converged:  # no common start: every record from scratch
        return [_on_clock(single(r, raise_on_failure=raise_on_failure), epoch) for r in batch]
    T = t[-1]
    z0, lower, upper = _search_box(T, damping, disturbance, nonnegative_damping, shared.xi, shared.tau)
    out = []
    for first in range(0, len(batch), chunk):
        psi = batch[first:first + chunk]
        Z, res, coef, done = _batch_levenberg_marquardt(psi, t, shared.omega, damping, disturbance, z0, lower, upper)
        for i in range(len(psi)):
            if not done[i]:
                out.append(single(psi[i], raise_on_failure=raise_on_failure))
                continue
            omega, xi, tau = _theta(Z[i], shared.omega, T, damping, disturbance)
            converged = not (disturbance and _at_bound(Z[i, -1]))
            out.append(_package(t, omega, xi, tau, coef[i], res[i], damping=damping, disturbance=disturbance,
                                converged=converged, message="converged (batched Levenberg-Marquardt)" if converged else _TAU_AT_BOUND,
                                raise_on_failure=raise_on_failure, psi=psi[i], keep=False))
    return [_on_clock(est, epoch) for est in out]


# --- the linearised batch path ---------------------------------------------------------------

MAX_RECORD = v.MAX_ANGLE
"""Largest absolute value of the records :func:`fit_joint_linearised` takes, rad (1e100, as fit_recording's): the
products of its step (the Jacobian's columns, amplitude times time, squared and summed over the samples)
stay finite; a record of 3e152 overflowed them."""

LINEARISED_TOLERANCE = 0.05
"""Largest second-order correction, in standard errors of each parameter, with which a record's
linearised answer is kept; above it the record is fitted on its own (:func:`fit_joint_linearised`)."""


@dataclass(frozen=True)
class JointBatch(Result):
    """The joint fit of a batch of records (:func:`fit_joint_linearised`): arrays over the records.

    ``values`` and ``value_errors`` have shape (m, p) over ``names`` (R, Ac, As, omega, then xi,
    D, tau as fitted; radians, rad/s, 1/s, s): the parameters and their standard errors (white
    noise); ``residual_rms`` (m,); ``linearised`` (m,) marks the records answered by the batch step
    (the others were fitted one by one); ``converged`` (m,). ``R`` and ``standard_error`` are R's
    column of each, shape (m,). ``parameters`` and ``standard_errors`` are dicts of columns (m,)
    over ``names`` and A, beta and the period derived from them (A's and beta's standard errors by
    the delta method on each record's covariance of (Ac, As), NaN where a record did not converge).
    ``fitted(t)`` is one fitted curve per record, (m, len(t)), at times on the input's clock
    (``epoch``, the first stamp given, 0 for ``dt``). :meth:`estimate` gives one record as a
    :class:`JointEstimate`.

    Attributes
    ----------
    names : tuple of str
        The p fitted parameters, in the order of the columns of ``values``.
    values : ndarray, shape (m, p)
        Each record's parameters over ``names``: radians (R, Ac, As, D), rad/s (omega), 1/s (xi),
        s (tau).
    value_errors : ndarray, shape (m, p)
        Their standard errors, same units (white noise of each record's residual variance).
    residual_rms : ndarray, shape (m,)
        Root mean square of each record's residuals, radians.
    linearised : ndarray of bool, shape (m,)
        True where the batch step answered the record, False where it was fitted on its own.
    converged : ndarray of bool, shape (m,)
        Whether each record's fit converged.
    covariance_unit : ndarray, shape (m, p, p)
        Each record's covariance over ``names`` divided by its noise variance sigma^2 (the
        residuals' variance, estimated from that record).
    epoch : float
        The first stamp the fit was given, s (0 for ``dt``).

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> t = np.arange(600.0)
    >>> clean = 1e-4 + 1e-2 * np.sin(2 * np.pi * t / 300 + 0.3)
    >>> batch = gg.fit_joint_linearised(clean + 1e-6 * np.random.default_rng(0).standard_normal((3, t.size)),
    ...                                 1.0, 2 * np.pi / 300)
    >>> batch.R.shape, sorted(batch.parameters) == sorted(batch.standard_errors)
    ((3,), True)
    """

    names: tuple
    values: np.ndarray
    value_errors: np.ndarray
    residual_rms: np.ndarray
    linearised: np.ndarray
    converged: np.ndarray
    covariance_unit: np.ndarray = field(repr=False)  # (m, p, p): covariance over the records' sigma^2
    epoch: float = 0.0

    def column(self, name: str) -> np.ndarray:
        """The parameter ``name`` (one of ``names``) over the records, shape (m,)."""
        return self.values[:, self.names.index(name)]

    @property
    def R(self) -> np.ndarray:
        """R of every record, shape (m,)."""
        return self.column("R")

    @property
    def standard_error(self) -> np.ndarray:
        """The standard error of R of every record, shape (m,)."""
        return self.value_errors[:, self.names.index("R")]

    @property
    def parameters(self) -> dict:
        """Every parameter over the records, (m,) each, those of ``names`` then A, beta and the period."""
        out = {name: self.values[:, i] for i, name in enumerate(self.names)}
        out["A"], out["beta"] = np.hypot(out["Ac"], out["As"]), np.arctan2(out["As"], out["Ac"])
        out["period"] = 2 * math.pi / out["omega"]
        return out

    @property
    def standard_errors(self) -> dict:
        """The standard errors of ``parameters``, (m,) each (class docstring)."""
        out = {name: self.value_errors[:, i] for i, name in enumerate(self.names)}
        ia, ib = self.names.index("Ac"), self.names.index("As")
        with np.errstate(invalid="ignore", divide="ignore"):
            sigma2 = out["R"] ** 2 / self.covariance_unit[:, 0, 0]   # each record's sigma^2
            sub = sigma2[:, None, None] * self.covariance_unit[:, [ia, ib]][:, :, [ia, ib]]
        sub = np.where((np.asarray(self.converged, bool) & np.all(np.isfinite(sub), axis=(1, 2)))[:, None, None],
                       sub, np.nan)
        out["A"], out["beta"] = amplitude_phase_standard_errors(self.column("Ac"), self.column("As"), sub)
        out["period"] = 2 * math.pi * out["omega"] / self.column("omega") ** 2
        return out

    def fitted(self, t) -> np.ndarray:
        """The fitted signal of every record at times ``t`` (s, on the input's clock), shape (m, len(t))."""
        t = v.evaluation_times(t) - self.epoch
        x = {name: self.column(name) for name in self.names}
        with np.errstate(over="ignore", invalid="ignore"):
            out = signal(t, x["R"], x["Ac"], x["As"], x["omega"], x.get("xi", 0.0), x.get("D", 0.0), x.get("tau", math.inf))
        return v.finite_curve(out)

    def estimate(self, i: int) -> JointEstimate:
        """Record ``i`` as a :class:`JointEstimate`."""
        x = dict(zip(self.names, self.values[i]))
        sigma2 = float(self.value_errors[i, 0] ** 2 / self.covariance_unit[i, 0, 0])  # the record's sigma^2
        covariance = sigma2 * self.covariance_unit[i]
        return JointEstimate(R=float(x["R"]), A=math.hypot(x["Ac"], x["As"]), beta=math.atan2(x["As"], x["Ac"]),
                             omega=float(x["omega"]), xi=float(x.get("xi", 0.0)), D=float(x.get("D", 0.0)),
                             tau=float(x.get("tau", math.inf)), covariance=covariance, names=self.names,
                             standard_errors=dict(zip(self.names, self.value_errors[i])),
                             residual_rms=float(self.residual_rms[i]), converged=bool(self.converged[i]),
                             message="linearised batch step" if self.linearised[i] else "fitted on its own",
                             epoch=self.epoch)

    def __repr__(self) -> str:
        from .._display import angle, call

        return call("JointBatch", [("records", str(self.values.shape[0])), ("R", angle(self.R)),
                                   ("linearised", f"{int(self.linearised.sum())} of {self.linearised.size}")])

    def summary(self) -> str:
        """A fit report over the records: each parameter's mean (to the precision of its median standard error),
        spread and median standard error (arcseconds, rad, seconds, 1/s; white noise)."""
        from .._display import angle, angle_pm, lines, parameters

        ses = self.standard_errors
        items = [("method", "joint fit, linearised batch"), ("records", str(self.values.shape[0])),
                 ("linearised", f"{int(self.linearised.sum())} (the rest fitted one by one)"),
                 ("R", angle_pm(self.R, ses["R"])),
                 ("standard error", angle(ses["R"]))]
        return lines(items + parameters(self.parameters, ses))


def _gauss_newton_reference(psi, t, omega_guess, omega_search, *, damping, nonnegative_damping,
                            tolerance: float = 1e-7, iterations: int = 20):
    """The least-squares parameters {R, Ac, As, omega, xi, D=0, tau=inf} of one record without the
    disturbance, by Gauss-Newton on the full model from the frequency scan of :func:`fit_joint`;
    None where it does not converge (steps below ``tolerance`` standard errors within
    ``iterations``) or ends with negative damping under ``nonnegative_damping``: the caller then
    uses :func:`fit_joint`."""
    from ..model.motion import signal_gradient

    level = float(np.max(np.abs(psi)))
    if not level > 0 or not math.isfinite(level):
        return None
    y = psi / level
    omega = _scan_omega(y, t, omega_guess, omega_search, False, math.inf, None, raw=y)
    H = np.column_stack([np.ones(t.size), np.sin(omega * t), np.cos(omega * t)])
    R, Ac, As = np.linalg.lstsq(H, y, rcond=None)[0]
    x = np.array([R, Ac, As, omega] + ([0.0] if damping else []))
    names = ["R", "Ac", "As", "omega"] + (["xi"] if damping else [])
    for _ in range(iterations):
        xi = x[4] if damping else 0.0
        with np.errstate(over="ignore", invalid="ignore"):  # a step to a huge damping: not converging, say None
            g = signal_gradient(t, x[0], x[1], x[2], x[3], xi, 0.0, math.inf)
            J = np.column_stack([g[k] for k in names])
            r = y - signal(t, x[0], x[1], x[2], x[3], xi)
            if not (np.all(np.isfinite(J)) and np.all(np.isfinite(r))):
                return None
            scale = np.linalg.norm(J, axis=0)
        if not np.all(np.isfinite(scale)) or not np.all(scale > 0):
            return None
        q, rr = np.linalg.qr(J / scale)
        step = np.linalg.solve(rr, q.T @ r) / scale
        x = x + step
        sigma = math.sqrt(max(float(r @ r) - float((q.T @ r) @ (q.T @ r)), 0.0) / max(t.size - len(names), 1))
        se = sigma * np.linalg.norm(np.linalg.inv(rr), axis=1) / scale
        if not np.all(np.isfinite(x)):
            return None
        if np.all(np.abs(step) <= tolerance * np.maximum(se, 1e-300)):
            break
    else:
        return None
    if damping and nonnegative_damping and x[4] < 0:
        return None
    return {"R": x[0] * level, "Ac": x[1] * level, "As": x[2] * level, "omega": float(x[3]),
            "xi": float(x[4]) if damping else 0.0, "D": 0.0, "tau": math.inf}


def _linearised_batch(records, dt, t, tolerance):
    """The checks of :func:`fit_joint_linearised`: (batch (m, n), times from 0, epoch, tolerance)."""
    batch = v.real_array(records, "records", "an array of real numbers (radians)")
    if batch.ndim != 2 or batch.shape[0] < 1 or batch.shape[1] < v.MIN_SAMPLES:
        raise ValueError(f"records must have shape (m, n) with m >= 1 and n >= {v.MIN_SAMPLES}, got {batch.shape}")
    tolerance = v.positive_finite(tolerance, "tolerance")
    t, epoch, _ = v.time_grid(batch.shape[1], dt, t)
    if not np.all(np.isfinite(np.einsum("mn->m", batch))):  # one pass: a NaN or inf anywhere makes its row's sum one
        v.checked_record(batch, "records")                   # raises, naming the first NaN or infinite sample
    v.bounded_angles(batch, "records", "the linearised step's sums of squares overflow")
    return batch, t, epoch, tolerance


def _linearised_reference(batch, t, single, omega_guess, omega_search, *, damping, disturbance, nonnegative_damping):
    """The parameters of the batch's reference record, from which the linearised step starts: (theta dict, the
    reference's JointEstimate or None where Gauss-Newton found it, the reference record)."""
    m = batch.shape[0]
    # The reference record: the sample-by-sample median of up to 31 records spread over the batch, which
    # a minority of outlying records (another motion, a jump) does not move as they would move a mean.
    reference = np.median(batch[np.linspace(0, m - 1, min(m, 31)).astype(int)], axis=0)
    # Without the disturbance the reference's minimum is found by Gauss-Newton from the frequency scan
    # of fit_joint (a tenth of fit_joint's cost; the same minimum of the same sum of squares); where
    # that does not converge cleanly, and with the disturbance, by fit_joint itself.
    theta = None if disturbance else _gauss_newton_reference(reference, t, omega_guess, omega_search, damping=damping,
                                                             nonnegative_damping=nonnegative_damping)
    if theta is not None:
        return theta, None, reference
    shared = single(reference, raise_on_failure=False, tolerance=1e-8)
    if not shared.converged:
        raise ValueError(f"the fit of the batch's reference (median) record did not converge ({shared.message}); the records do "
                         "not share one motion closely enough for a linearised batch: fit them one by one")
    theta = {"R": shared.R, "Ac": shared.A * math.cos(shared.beta), "As": shared.A * math.sin(shared.beta),
             "omega": shared.omega, "xi": shared.xi, "D": shared.D, "tau": shared.tau}
    return theta, shared, reference


def fit_joint_linearised(records, dt: float | None = None, omega_guess: float | None = None, *, t=None,
                         damping: bool = True, disturbance: bool = False, tau_guess: float | None = None,
                         omega_search: float = 0.05, nonnegative_damping: bool = True,
                         tolerance: float = LINEARISED_TOLERANCE) -> JointBatch:
    """The joint fit of m records of one motion at the cost of a few matrix products over the batch.

    Records of one motion differ only by noise, so their parameters lie within a few standard
    errors of the fit of a typical one. From the fit theta_0 of a reference record (the
    sample-by-sample median of up to 31 records spread over the batch, which a minority of
    outlying records does not move; fitted by Gauss-Newton from :func:`fit_joint`'s frequency scan,
    or by :func:`fit_joint` itself where that does not converge cleanly and with the disturbance) each record's least-squares answer is theta_0 + delta with::

        delta_1 = J^+ (psi - s(theta_0))                         (one product over the batch)
        delta   = delta_1 + (J'J)^-1 [ sum_l delta_l H_.l' r_1 - 1/2 J' H(delta_1, delta_1) ]

    the Gauss-Newton step with the Jacobian J fixed at theta_0, corrected to second order: H are
    the second derivatives of the signal (``gyrograv.model.signal_hessian``), r_1 the residual
    of the linear step. The second-order term is the check: a record whose correction exceeds
    ``tolerance`` standard errors in any parameter, or whose damping or time constant leaves the
    bounds of :func:`fit_joint`, is fitted on its own by :func:`fit_joint` (warm-started at theta_0),
    and ``linearised`` says which. The neglected third-order term is then of the order of the
    correction squared over the step, far below 0.01 standard error (tested record by record
    against :func:`fit_joint`, with outlying records in the batch). Standard errors assume white
    noise, as :func:`fit_joint`'s, with J'J taken at each record's own parameters to first order.

    Parameters
    ----------
    records : array_like, shape (m, n)
        m records of one motion, n samples each at step dt (or at the shared times ``t``), radians.
    dt, omega_guess, t, damping, disturbance, tau_guess, omega_search, nonnegative_damping
        As :func:`fit_joint_batch`.
    tolerance : float
        The largest second-order correction, in standard errors, that a record answered by the
        batch step may have, > 0 (default ``LINEARISED_TOLERANCE`` = 0.05).

    Returns
    -------
    JointBatch

    Raises
    ------
    ValueError
        As :func:`fit_joint_batch`; ``tolerance`` not positive; records beyond ``MAX_RECORD`` (1e100) rad.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> w = 2 * np.pi / 100
    >>> rng = np.random.default_rng(2)
    >>> records = np.stack([gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, xi=1e-3,
    ...                                 noise_sd=2 * gg.ARCSEC, rng=rng) for _ in range(4)])
    >>> batch = gg.fit_joint_linearised(records, 1.0, w)
    >>> batch.names
    ('R', 'Ac', 'As', 'omega', 'xi')
    >>> bool(np.all(np.abs(batch.R - 60 * gg.ARCSEC) < 3 * batch.standard_error)), int(batch.linearised.sum())
    (True, 4)
    """
    from scipy.linalg import solve_triangular

    from ..model.motion import signal_gradient, signal_hessian

    batch, t, epoch, tolerance = _linearised_batch(records, dt, t, tolerance)
    m, n = batch.shape
    # 1e-8: the reference fit is only the point the step starts from; the step and its correction land
    # on each record's own minimum (the answers agree with fit_joint's to 0.01 SE and better, tested)
    single = _single_fits(n, t, omega_guess, omega_search, tau_guess, damping=damping, disturbance=disturbance,
                          nonnegative_damping=nonnegative_damping)
    theta, shared, reference = _linearised_reference(batch, t, single, omega_guess, omega_search, damping=damping,
                                                     disturbance=disturbance, nonnegative_damping=nonnegative_damping)
    names = ["R", "Ac", "As", "omega"] + (["xi"] if damping else []) + (["D", "tau"] if disturbance else [])
    p = len(names)
    tau_eval = theta["tau"] if disturbance else math.inf
    g = signal_gradient(t, *(theta[k] for k in ("R", "Ac", "As", "omega", "xi", "D")), tau_eval)
    J = np.column_stack([g[k] for k in names])
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    q, r = np.linalg.qr(J / scale)
    rinv = solve_triangular(r, np.eye(p))
    pinv = (q @ rinv.T) / scale                          # n x p: delta = residual @ pinv
    normal_inv = (rinv @ rinv.T) / np.outer(scale, scale)  # (J'J)^-1
    mean_curve = signal(t, theta["R"], theta["Ac"], theta["As"], theta["omega"], theta["xi"], theta["D"], tau_eval)
    hess = {k: h for k, h in signal_hessian(t, *(theta[k] for k in ("R", "Ac", "As", "omega", "xi", "D")),
                                            tau_eval).items() if k[0] in names and k[1] in names}
    pairs = list(hess)
    Hmat = np.column_stack([hess[k] for k in pairs])     # n x (pairs)
    C = pinv.T @ Hmat                                    # p x pairs: (J'J)^-1 J' H_jl
    index = {name: i for i, name in enumerate(names)}
    X = np.column_stack([pinv, Hmat])
    products = np.empty((m, X.shape[1]))
    squares = np.empty(m)
    rows = max(1, 2**17 // n)  # records whose residuals stay in cache between their two uses
    for lo in range(0, m, rows):
        residual = batch[lo:lo + rows] - mean_curve
        products[lo:lo + rows] = residual @ X            # the one product over the batch
        squares[lo:lo + rows] = np.einsum("mn,mn->m", residual, residual)
    delta1 = products[:, :p]
    W = products[:, p:] - delta1 @ (J.T @ Hmat)          # m x pairs: H_jl' r_1, r_1 = residual - J delta_1
    r1_squared = np.maximum(squares - np.einsum("mp,pq,mq->m", delta1, J.T @ J, delta1), 0.0)
    quad = np.zeros((m, p))
    coupling = np.zeros((m, p))
    for c, (a, b) in enumerate(pairs):
        ia, ib = index[a], index[b]
        weight = 1.0 if a == b else 2.0                  # H(d, d) counts an off-diagonal pair twice
        quad += weight * (delta1[:, ia] * delta1[:, ib])[:, None] * C[:, c]
        coupling[:, ia] += W[:, c] * delta1[:, ib]       # (sum_l delta_l H_jl' r_1)_j
        if a != b:
            coupling[:, ib] += W[:, c] * delta1[:, ia]
    correction = coupling @ normal_inv - 0.5 * quad
    values = np.array([theta[k] for k in names]) + delta1 + correction
    dof = n - p
    sigma = np.sqrt(r1_squared / dof)
    # J'J at each record's own parameters, to first order: J_k(theta) = J_k + sum_l delta_l H_kl, so
    # d(J'J)_jk = sum_l delta_l (H_jl' J_k + J_j' H_kl)
    T = Hmat.T @ J                                       # pairs x p: H_jl' J_k
    gram = np.broadcast_to(J.T @ J, (m, p, p)).copy()
    for c, (a, b) in enumerate(pairs):
        ia, ib = index[a], index[b]
        for j, col in (((ia, ib), (ib, ia)) if a != b else ((ia, ib),)):
            update = delta1[:, col, None] * T[c][None, :]  # delta_l H_jl' J_k over k
            gram[:, j, :] += update
            gram[:, :, j] += update
    with np.errstate(all="ignore"):
        cov_unit = np.linalg.inv(gram)
    variances = np.diagonal(cov_unit, axis1=1, axis2=2)
    # a first-order J'J that is not positive definite gives no standard error: NaN sends the record to fit_joint
    se = sigma[:, None] * np.sqrt(np.where(variances > 0, variances, np.nan))
    rms = np.sqrt(r1_squared / n)
    keep = np.all(np.abs(correction) <= tolerance * se, axis=1) & np.all(np.isfinite(values), axis=1) \
        & np.all(np.isfinite(se), axis=1)
    if damping and nonnegative_damping:
        keep &= values[:, index["xi"]] >= 0
    if disturbance:
        T = float(t[-1])
        ratio = T / values[:, index["tau"]]
        keep &= (ratio > 1.02 * _TAU_LOWER) & (ratio < 0.98 * _TAU_UPPER)
    converged = np.ones(m, dtype=bool)
    fallback = np.flatnonzero(~keep)
    if fallback.size and shared is None:   # the start of the records fitted on their own
        shared = single(reference, raise_on_failure=False, tolerance=1e-8)
    for i in fallback:
        j = single(batch[i], raise_on_failure=False, start=shared if shared.converged else None)
        if not j.converged:
            j = single(batch[i], raise_on_failure=False)
        values[i] = [j.R, j.A * math.cos(j.beta), j.A * math.sin(j.beta), j.omega] + \
            ([j.xi] if damping else []) + ([j.D, j.tau] if disturbance else [])
        se[i] = [j.standard_errors[k] for k in names]
        rms[i] = j.residual_rms
        converged[i] = j.converged
        s2 = se[i, 0] ** 2 / j.covariance[0, 0] if j.converged and j.covariance[0, 0] > 0 else 1.0
        cov_unit[i] = j.covariance / s2
    return JointBatch(names=tuple(names), values=values, value_errors=se, residual_rms=rms, linearised=keep,
                      converged=converged, covariance_unit=cov_unit, epoch=epoch)


def ml_estimate(psi, dt: float, omega_guess: float, *, xi_guess: float | None = None) -> JointEstimate:
    """Maximum-likelihood (nonlinear least-squares) estimate of R, Ac, As, omega (and xi) of one record.

    The model of :func:`fit_joint` (without the disturbance) fitted another way: MINPACK's
    Levenberg-Marquardt on the full model (:func:`gyrograv.model.signal`), no projection, no bound
    on the damping, started from least squares at ``omega_guess``. The estimator that attains the
    Cramer-Rao bound asymptotically, used to check the bound by Monte Carlo and as a second route
    to :func:`fit_joint_batch` with ``nonnegative_damping=False``. With ``xi_guess`` None the damping
    is not estimated (fixed at 0).

    Parameters
    ----------
    psi : array_like, (n,)
        One record at t_i = (i-1) dt, radians.
    dt : float
        Sampling step, s.
    omega_guess : float
        Start of the frequency, rad/s.
    xi_guess : float, optional
        Start of the damping, 1/s; None fixes it at 0.

    Returns
    -------
    JointEstimate
        ``names`` R, Ac, As, omega (and xi); the covariance sigma-hat^2 (J^T J)^-1 from the model's
        Jacobian at the solution (:func:`gyrograv.model.signal_gradient`), sigma-hat^2 the residuals'
        sum of squares over n - p, as :func:`fit_joint`'s. The vector the solver returned (what this
        function returned before it returned a result) is ``[est.parameters[k] for k in est.names]``.

    Raises
    ------
    ValueError
        A record that is not one finite record of shape (n,), dt or omega_guess not > 0, or a solver
        that does not converge.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.joint import ml_estimate
    >>> t = np.arange(600.0)
    >>> psi = 1e-4 + 1e-2 * np.sin(2 * np.pi * t / 300 + 0.3) + 1e-6 * np.random.default_rng(0).standard_normal(t.size)
    >>> est = ml_estimate(psi, 1.0, 2 * np.pi / 300 * 1.001)
    >>> est.names, bool(abs(est.R - 1e-4) < 4 * est.standard_error)
    (('R', 'Ac', 'As', 'omega'), True)
    """
    from .lsq import fit_lsq
    from ..model.motion import signal_gradient

    psi = v.checked_record(psi)
    if psi.ndim != 1:
        raise ValueError("ml_estimate takes one record of shape (n,)")
    dt = v.positive_finite(dt, "dt")
    omega_guess = v.positive_finite(omega_guess, "omega_guess")
    t = sample_times(psi.size, dt)
    start = fit_lsq(psi, dt, omega_guess)
    x0 = [start.R, start.Ac, start.As, omega_guess] + ([] if xi_guess is None else [v.nonnegative_finite(xi_guess, "xi_guess")])

    def residual(x):
        xi = x[4] if len(x) == 5 else 0.0
        return signal(t, x[0], x[1], x[2], x[3], xi) - psi

    scale = np.array([1.0, 1.0, 1.0, 1.0 / max(t[-1], dt)] + ([1.0 / max(t[-1], dt)] if len(x0) == 5 else []))
    fit = least_squares(residual, x0, x_scale=scale, xtol=1e-14, ftol=1e-14, gtol=1e-14, method="lm")
    if not fit.success:
        raise ValueError(f"the maximum-likelihood fit did not converge: {fit.message}")
    x = [float(value) for value in fit.x]
    names = ("R", "Ac", "As", "omega") + (("xi",) if len(x) == 5 else ())
    R, Ac, As, omega = x[:4]
    xi = x[4] if len(x) == 5 else 0.0
    gradient = signal_gradient(t, R, Ac, As, omega, xi, 0.0, 1.0)
    J = np.column_stack([gradient[k] for k in names])
    res = residual(fit.x)
    sigma2 = float(res @ res) / max(psi.size - len(names), 1) if psi.size > len(names) else math.nan
    colscale = np.linalg.norm(J, axis=0)
    colscale[colscale == 0] = 1.0
    with np.errstate(all="ignore"):
        try:
            covariance = sigma2 * np.linalg.inv((J / colscale).T @ (J / colscale)) / np.outer(colscale, colscale)
        except np.linalg.LinAlgError:
            covariance = np.full((len(names), len(names)), math.inf)
    se = dict(zip(names, np.sqrt(np.maximum(np.diag(covariance), 0.0))))
    return JointEstimate(R=R, A=math.hypot(Ac, As), beta=math.atan2(As, Ac), omega=omega, xi=xi, D=0.0, tau=math.inf,
                         covariance=covariance, names=names, standard_errors=se,
                         residual_rms=float(np.sqrt(np.mean(res**2))), converged=True,
                         message=f"maximum likelihood (MINPACK): {fit.message}")
