"""Kalman filters for the angle-sensor signal: the paper's second estimator, which it does not describe.

Three filters a careful engineer would try, each in two implementations that must agree: a
per-record reference built on filterpy, and a numpy filter vectorised over the record axis of
a batch (m, n), so that Monte Carlo runs cost one filter pass, not m.

``"static"``
    The paper's setting: the state x = [R, Ac, As] of model (4) is constant (F = I, Q = 0) and
    sample k is measured through H_k = [1, sin(omega t_k), cos(omega t_k)]. With a Gaussian prior
    N(x0, P0) this is recursive least squares: after sample k the state is the minimiser of
    sum_i (psi_i - H_i x)^2 / sigma^2 + (x - x0)^T P0^-1 (x - x0), i.e.

        x_k = (P0^-1 + H^T H / sigma^2)^-1 (P0^-1 x0 + H^T psi / sigma^2),

    so as the prior widens (P0 -> infinity) it tends to the batch LSQ estimate of the first k
    samples, the difference falling like 1/prior_sd^2.
``"oscillator"``
    The state follows the oscillator: x = [R, phi, phi'] with the exact discretised transition of
    the damped linear oscillator phi'' + 2 xi phi' + omega^2 phi = 0 over dt, and H = [1, 1, 0].
    Damping is modelled rather than being an error source (xi must be given). On a non-uniform
    grid the transition is taken over each step's own length.
``"ukf"``
    An unscented filter with the frequency and the damping in the state,
    x = [R, phi, phi', omega, xi], for when they are known only roughly (prior standard
    deviations ``omega_sd`` and ``xi_sd``).

Sampling: a uniform step ``dt`` (t_k = k dt), or the logged times ``t`` (any epoch, jitter,
gaps; strictly increasing). The epoch is shifted out, so the state refers to the first sample
(t = 0 there), as on the uniform grid; stamps that are uniform to rounding run the uniform path.

Numerics: each filter starts exactly, in information form, over the first period of the assumed
frequency, and continues in covariance form (the form filterpy implements). Where that start is
ill-conditioned (a record shorter than a period, a frequency near a multiple of the Nyquist one)
the normal equations of the information form and the covariance recursion after it lose about
twice the digits least squares loses; there the linear filters run in square-root information
form (orthogonal updates of the triangular factor of the information matrix, which is recursive
QR least squares) over the whole record, and the unscented filter over its start. "static" refuses
exactly the records :func:`gyrograv.fit_lsq` refuses (design matrix condition number above
:data:`gyrograv.lsq.MAX_CONDITION`), with the same message.

Units: radians, seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_triangular

from .. import _validation as v
from .lsq import check_gamma, regressors, require_conditioning
from ..model.motion import signal
from ..result import Result

__all__ = ["KalmanResult", "fit_kalman", "VARIANTS", "STATE_NAMES", "oscillator_transition", "initial_samples"]

VARIANTS = ("static", "oscillator", "ukf")

STATE_NAMES = {"static": ("R", "Ac", "As"), "oscillator": ("R", "phi", "dphi"),
               "ukf": ("R", "phi", "dphi", "omega", "xi")}
"""The entries of each variant's state: R, Ac, As of model (4) at the first sample ("static"); R and the
oscillator's phi and phi' at the last sample ("oscillator"), with omega and xi ("ukf")."""

START_CONDITION = 1e4
"""Largest condition number of the information matrix at the end of the information-form start
(in the prior's units, see :func:`_well_conditioned`) with which the filter goes on in covariance
form; beyond it the filter stays in square-root information form. The information matrix is the
square of a design matrix, so this admits designs of condition number up to 100, where the normal
equations lose at most about 100 times what least squares loses. Fuzzed (3000 uniform and jittered
records, n = 3..400, omega dt anywhere including near multiples of pi): on the covariance path the
static filter agrees with least squares to 2.3e-12 relative, on the square-root path to within the
cond * eps that least squares itself is uncertain by."""


@dataclass(frozen=True)
class KalmanResult(Result):
    """Result of :func:`fit_kalman`.

    Attributes
    ----------
    R : float or ndarray (m,)
        Final estimate of R, radians.
    history : ndarray, (n, d) or (m, n, d)
        The state after every sample (d = 3 for "static" and "oscillator", 5 for "ukf").
    covariance : ndarray, (d, d) or (m, d, d)
        The final state covariance.
    variant : str
        Which filter ran.
    omega, xi : float
        The frequency (rad/s) and damping (1/s) the filter was told (for "ukf", the means of
        their priors; its estimates are the last two entries of the state).
    duration : float
        The time of the last sample from the first, s (the final state is the state there).
    epoch : float
        The first time stamp the filter was given, s (0 for ``dt``): ``fitted(t)`` takes that clock.

    ``standard_error`` is the filter's own standard deviation of R, sqrt of the final covariance's
    (0, 0) entry: right when the ``noise_sd`` the filter was told is. ``parameters`` is the final
    state by name, ``STATE_NAMES`` of the variant: R, Ac, As (rad, at the first sample) for
    "static"; R, phi (rad) and dphi (phi', rad/s) at the last sample for "oscillator", and the
    estimates of omega (rad/s) and xi (1/s) too for "ukf". ``standard_errors`` are the square
    roots of the final covariance's diagonal, on the same assumption. ``converged`` is True: a
    filter has nothing to iterate, and one that diverges raises. ``fitted(t)`` is the signal
    the final state implies at times ``t`` (s, on the input's clock; 0 at the first sample): model
    (4) at ``omega`` for "static"; for "oscillator" and "ukf" the damped oscillation through the
    final [phi, phi'], R + exp(-xi t) (Ac sin(omega_d t) + As cos(omega_d t)) with
    omega_d = sqrt(omega^2 - xi^2) (with the filter's estimates of omega and xi for "ukf").

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> t = np.arange(600.0)
    >>> psi = 1e-4 + 1e-2 * np.sin(2 * np.pi * t / 200) + 1e-6 * np.random.default_rng(0).standard_normal(t.size)
    >>> k = gg.fit_kalman(psi, omega=2 * np.pi / 200, t=t + 1e9, noise_sd=1e-6)
    >>> list(k.parameters), bool(abs(k.R - 1e-4) < 4 * k.standard_error)
    (['R', 'Ac', 'As'], True)
    >>> bool(np.allclose(psi - k.fitted(t + 1e9), 0, atol=5e-6))
    True
    """

    R: np.ndarray | float
    history: np.ndarray
    covariance: np.ndarray
    variant: str
    omega: float = math.nan
    xi: float = 0.0
    duration: float = math.nan
    epoch: float = 0.0

    @property
    def names(self) -> tuple:
        """The names of the state's entries (``STATE_NAMES`` of the variant)."""
        return STATE_NAMES[self.variant]

    @property
    def converged(self) -> bool:
        """Always True, as a filter has nothing to iterate (one that diverges raises instead)."""
        return True

    @property
    def parameters(self) -> dict:
        """The final state by name (class docstring), floats, or arrays (m,) for a batch."""
        x = self.state
        return {name: (float(x[..., i]) if x.ndim == 1 else x[..., i]) for i, name in enumerate(self.names)}

    @property
    def standard_errors(self) -> dict:
        """The filter's own standard deviations of ``parameters``, the square roots of the final covariance's diagonal."""
        sd = np.sqrt(np.maximum(np.diagonal(np.asarray(self.covariance), axis1=-2, axis2=-1), 0.0))
        return {name: (float(sd[..., i]) if sd.ndim == 1 else sd[..., i]) for i, name in enumerate(self.names)}

    @property
    def state(self) -> np.ndarray:
        """The final state (d,) or (m, d)."""
        return self.history[..., -1, :]

    @property
    def standard_error(self):
        """The filter's standard deviation of R, as the class docstring says; a float, or an array (m,) for a batch."""
        sd = np.sqrt(np.maximum(np.asarray(self.covariance)[..., 0, 0], 0.0))
        return float(sd) if sd.ndim == 0 else sd

    def fitted(self, t) -> np.ndarray:
        """The signal the final state implies at times ``t`` (s, on the input's clock; class docstring):
        shape (len(t),), or (m, len(t)) for a batch."""
        t = v.evaluation_times(t) - self.epoch
        x = self.state
        if self.variant == "static":
            return signal(t, x[..., 0], x[..., 1], x[..., 2], self.omega)
        if self.variant == "ukf":  # as the filter propagates them (_ukf_fx)
            omega0 = np.abs(x[..., 3])
            xi = np.clip(x[..., 4], 0.0, 0.999 * omega0)
        else:
            omega0, xi = self.omega, self.xi
        # back from the last sample to the first along the oscillator, then phi = exp(-xi t) (Ac sin + As cos)
        F = oscillator_transition(omega0, xi, -self.duration)
        phi0 = F[..., 0, 0] * x[..., 1] + F[..., 0, 1] * x[..., 2]
        dphi0 = F[..., 1, 0] * x[..., 1] + F[..., 1, 1] * x[..., 2]
        omega_d = np.sqrt((omega0 - xi) * (omega0 + xi))
        with np.errstate(over="ignore", invalid="ignore"):
            out = signal(t, x[..., 0], (dphi0 + xi * phi0) / omega_d, phi0, omega_d, xi)
        return v.finite_curve(out)

    def _items(self):
        from .._display import angle_pm

        sd = np.sqrt(np.maximum(np.asarray(self.covariance)[..., 0, 0], 0.0))
        return [("variant", repr(self.variant)), ("R", f"{angle_pm(self.R, sd)} (the filter's own covariance)"),
                ("samples", str(np.shape(self.history)[-2]))]

    def __repr__(self) -> str:
        from .._display import call

        items = self._items()
        return call("KalmanResult", [items[0], ("R", items[1][1].split(" (")[0]), items[2]])

    def summary(self) -> str:
        """A fit report: the final state, each entry with the filter's own standard deviation (which is
        right only when the noise_sd given to the filter is); angles in arcseconds."""
        from .._display import lines, parameters

        items = self._items()
        return lines([("method", "Kalman filter")] + items[:2] + parameters(self.parameters, self.standard_errors)
                     + items[2:])


def oscillator_transition(omega, xi, dt):
    """Exact transition matrix of [phi, phi'] for phi'' + 2 xi phi' + omega0^2 phi = 0 over dt.

    ``omega`` is omega0 (undamped); xi < omega. Arrays (``dt`` too) broadcast: returns shape
    (..., 2, 2).

    Parameters
    ----------
    omega : float or array_like
        omega0, rad/s.
    xi : float or array_like
        Damping, 1/s, below omega.
    dt : float or array_like
        Time step, s.

    Returns
    -------
    numpy.ndarray, (..., 2, 2)

    Examples
    --------
    A quarter period, undamped, turns the angle into the rate:

    >>> import numpy as np
    >>> from gyrograv.estimators.kalman import oscillator_transition
    >>> np.round(oscillator_transition(0.5, 0.0, np.pi), 12) + 0.0
    array([[ 0. ,  2. ],
           [-0.5,  0. ]])
    """
    omega = np.asarray(omega, dtype=float)
    xi = np.asarray(xi, dtype=float)
    wd = np.sqrt(omega**2 - xi**2)
    e = np.exp(-xi * dt)
    c, s = np.cos(wd * dt), np.sin(wd * dt)
    sinc = s / wd
    out = np.empty(np.broadcast_shapes(omega.shape, xi.shape, np.shape(dt)) + (2, 2))
    out[..., 0, 0] = e * (c + xi * sinc)
    out[..., 0, 1] = e * sinc
    out[..., 1, 0] = -e * omega**2 * sinc
    out[..., 1, 1] = e * (c - xi * sinc)
    return out


def _linear_setup(variant, times, step, omega, xi):
    """Per-step measurement rows H (n, 3) and the transition F of a linear variant.

    On a uniform grid (``step`` given) F is one (3, 3) matrix; otherwise ("oscillator") F has
    shape (n-1, 3, 3), F[k-1] taking the state from sample k-1 to sample k. "static" has F = I.
    """
    n = times.size
    if step is not None:  # the uniform grid: regressors accurate to a few ulps, one transition
        if variant == "static":
            s, c = regressors(n, omega * step)
            return np.column_stack([np.ones(n), s, c]), np.eye(3)
        F = np.eye(3)
        F[1:, 1:] = oscillator_transition(omega, xi, step)
        return np.tile([1.0, 1.0, 0.0], (n, 1)), F
    if variant == "static":
        phase = omega * times
        return np.column_stack([np.ones(n), np.sin(phase), np.cos(phase)]), np.eye(3)
    F = np.zeros((n - 1, 3, 3))
    F[:, 0, 0] = 1.0
    F[:, 1:, 1:] = oscillator_transition(omega, xi, np.diff(times))
    return np.tile([1.0, 1.0, 0.0], (n, 1)), F


def _step(F, k):
    """The transition into sample k: F itself on a uniform grid, else F[k-1]."""
    return F if F.ndim == 2 else F[k - 1]


def _require_static_conditioning(H, gamma):
    """Refuse, as :func:`gyrograv.fit_lsq` does and with its message, a design matrix [1, sin, cos]
    whose condition number exceeds MAX_CONDITION (computed as there: the singular values of the
    triangular factor of a QR factorisation, so that on a uniform grid the two refuse the same
    records)."""
    _, tri = np.linalg.qr(H)
    sv = np.linalg.svd(tri, compute_uv=False)
    condition = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    require_conditioning(condition, H.shape[0], gamma)


def initial_samples(times, omega, step=None):
    """How many samples the exact (information-form) start covers: up to and including the first
    sample at or after one period 2 pi / omega of the assumed frequency, counted in time (a gap
    counts for the time it spans), at least three, so that the covariance recursion that follows
    starts well conditioned. On a uniform grid t_k >= 2 pi / omega exactly when
    k >= 2 pi / (omega dt).

    Parameters
    ----------
    times : numpy.ndarray, (n,)
        Sample times from the first, s.
    omega : float
        Assumed frequency, rad/s.
    step : float, optional
        The uniform step, s, if there is one.

    Returns
    -------
    int

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.kalman import initial_samples
    >>> int(initial_samples(np.arange(300.0), 2 * np.pi / 100, step=1.0))
    101
    """
    n = times.size
    if step is not None:
        k = np.ceil(2 * np.pi / (omega * step))
    else:
        k = np.searchsorted(times, 2 * np.pi / omega, side="left")
    return int(min(n, max(3, k + 1)))


def _information_start(batch, H, F, x0, P0inv, r, n0):
    """The first n0 steps in information form, exact for any prior, including a diffuse one.

    Lambda_k = F_k^-T Lambda_{k-1} F_k^-1 + h_k h_k^T / r and eta_k likewise; the state after
    sample k is Lambda_k^-1 eta_k (the minimum-norm solution while Lambda_k is singular, i.e.
    before three samples under a diffuse prior). Returns (history (m, n0, 3), Lambda_{n0-1}); the
    caller checks Lambda's conditioning (:func:`_well_conditioned`) before inverting it.
    """
    m = batch.shape[0]
    Finv = np.linalg.inv(F if F.ndim == 2 else F[: max(n0 - 1, 0)])
    Lam = P0inv.copy()
    eta = x0 @ P0inv
    history = np.empty((m, n0, 3))
    for k in range(n0):
        if k:
            Fk_inv = _step(Finv, k)
            Lam = Fk_inv.T @ Lam @ Fk_inv
            eta = eta @ Fk_inv
        h = H[k]
        Lam = Lam + np.outer(h, h) / r
        eta = eta + np.outer(batch[:, k], h) / r
        if np.linalg.matrix_rank(Lam) < 3:
            history[:, k] = eta @ np.linalg.pinv(Lam, hermitian=True)
        else:
            history[:, k] = np.linalg.solve(Lam, eta.T).T
    return history, Lam


def _well_conditioned(Lam, scale):
    """Whether the information matrix at the end of the start, in the units of the prior
    (R, Ac, As for "static"; R, phi, phi'/omega for the oscillator: ``scale`` = [1, 1, omega]),
    has a condition number of at most START_CONDITION.

    Not equilibrated further: the start's solves are only normwise accurate, so a component the
    data barely determine (sin(omega t_k) all tiny, omega dt near a multiple of pi) must count.
    After the start, information only accumulates (and in these units the oscillator's transition
    is nearly a rotation), so the smallest eigenvalue does not shrink and the covariance
    recursion stays about as well conditioned as its start.
    """
    Lam = Lam * np.outer(scale, scale)
    return bool(np.linalg.cond(Lam) <= START_CONDITION)


def _square_root_information(batch, H, F, x0, P0inv, r, count):
    """The linear filter over the first ``count`` samples in square-root information form.

    Keeps an upper triangular S with S^T S = Lambda (the information matrix) and z = S x, shared
    by the records (S does not depend on the data). Step k stacks the predicted factor
    S F_k^-1 (Lambda F-transformed, as in :func:`_information_start`) on the new row h_k / sigma,
    and the z's on psi_k / sigma, and re-triangularises the whole block by one Householder QR:
    orthogonal transformations only, so the normal equations (which square the condition number)
    are never formed, and the covariance P = S^-1 S^-T is positive semi-definite by construction.
    For "static" (F = I) this is recursive QR least squares, as accurate as :func:`gyrograv.fit_lsq`.
    ``P0inv`` is diagonal (zero for the diffuse prior). Returns (history (m, count, 3), P (3, 3)).
    """
    m = batch.shape[0]
    sigma = np.sqrt(r)
    diffuse = not np.any(P0inv)
    Finv = np.linalg.inv(F if F.ndim == 2 else F[: max(count - 1, 0)])
    S = np.diag(np.sqrt(np.diag(P0inv)))
    z = S @ x0.T  # (3, m)
    history = np.empty((m, count, 3))
    block = np.empty((4, 3 + m))
    for k in range(count):
        block[:3, :3] = S @ _step(Finv, k) if k else S
        block[:3, 3:] = z
        block[3, :3] = H[k] / sigma
        block[3, 3:] = batch[:, k] / sigma
        tri = np.linalg.qr(block, mode="r")
        S, z = tri[:3, :3], tri[:3, 3:]
        if diffuse and k < 2:  # fewer samples than unknowns: the minimum-norm state
            history[:, k] = (np.linalg.pinv(S) @ z).T
        else:  # back substitution, vectorised over the records
            x2 = z[2] / S[2, 2]
            x1 = (z[1] - S[1, 2] * x2) / S[1, 1]
            history[:, k, 0] = (z[0] - S[0, 1] * x1 - S[0, 2] * x2) / S[0, 0]
            history[:, k, 1], history[:, k, 2] = x1, x2
    Sinv = solve_triangular(S, np.eye(3), check_finite=False)
    P = Sinv @ Sinv.T
    return history, 0.5 * (P + P.T)


def _linear_numpy(batch, H, F, x, P, r, start):
    """Vectorised covariance-form KF from sample ``start`` on (Joseph form, as filterpy): the gains
    do not depend on the data, so one covariance recursion serves every record."""
    m, n = batch.shape
    eye = np.eye(3)
    history = np.empty((m, n - start, 3))
    for k in range(start, n):
        Fk = _step(F, k)
        x = x @ Fk.T
        P = Fk @ P @ Fk.T
        h = H[k]
        PHT = P @ h
        S = h @ PHT + r
        K = PHT / S
        x = x + np.outer(batch[:, k] - x @ h, K)
        IKH = eye - np.outer(K, h)
        P = IKH @ P @ IKH.T + r * np.outer(K, K)
        history[:, k - start] = x
    return history, P


def _linear_filterpy(record, H, F, x, P, r, start):
    """The same filter, record by record, with filterpy's KalmanFilter (the reference)."""
    from filterpy.kalman import KalmanFilter

    kf = KalmanFilter(dim_x=3, dim_z=1)
    kf.x = np.array(x, dtype=float).reshape(3, 1)
    kf.P = P.copy()
    kf.F = F.copy() if F.ndim == 2 else np.eye(3)
    kf.Q = np.zeros((3, 3))
    kf.R = np.array([[r]])
    history = np.empty((record.size - start, 3))
    for k in range(start, record.size):
        if F.ndim == 3:
            kf.F = F[k - 1].copy()
        kf.predict()
        kf.update(np.array([[record[k]]]), H=H[k].reshape(1, 3))
        history[k - start] = kf.x[:, 0]
    return history, kf.P.copy()


# --- the unscented filter ---------------------------------------------------------------------

_UKF_ALPHA, _UKF_BETA, _UKF_KAPPA = 0.1, 2.0, 0.0
_DIM_UKF = 5


def _ukf_weights():
    d = _DIM_UKF
    lam = _UKF_ALPHA**2 * (d + _UKF_KAPPA) - d
    c = 0.5 / (d + lam)
    Wm = np.full(2 * d + 1, c)
    Wc = np.full(2 * d + 1, c)
    Wc[0] = lam / (d + lam) + (1 - _UKF_ALPHA**2 + _UKF_BETA)
    Wm[0] = lam / (d + lam)
    return Wm, Wc, lam


def _ukf_fx(sigmas, dt):
    """Propagate states [R, phi, phi', omega, xi] (..., 5) over dt with each one's own omega, xi."""
    out = sigmas.copy()
    omega = np.abs(sigmas[..., 3])
    xi = np.clip(sigmas[..., 4], 0.0, 0.999 * omega)
    T = oscillator_transition(omega, xi, dt)
    out[..., 1] = T[..., 0, 0] * sigmas[..., 1] + T[..., 0, 1] * sigmas[..., 2]
    out[..., 2] = T[..., 1, 0] * sigmas[..., 1] + T[..., 1, 1] * sigmas[..., 2]
    return out


def _sigma_points(x, P, lam):
    """Merwe scaled sigma points for states x (m, d), covariances P (m, d, d): (m, 2d+1, d)."""
    d = x.shape[-1]
    L = np.linalg.cholesky((lam + d) * P)  # lower; the rows of scipy's upper factor are its columns
    cols = np.swapaxes(L, -1, -2)
    return np.concatenate([x[:, None, :], x[:, None, :] + cols, x[:, None, :] - cols], axis=1)


def _ukf_numpy(batch, dt, x, P, r, Q, start):
    """The unscented filter from sample ``start`` on, vectorised over the records. ``dt`` is the
    uniform step or the steps (n-1,), each prediction then spanning its own step."""
    m, n = batch.shape
    Wm, Wc, lam = _ukf_weights()
    x, P = x.copy(), P.copy()
    history = np.empty((m, n - start, _DIM_UKF))
    for k in range(start, n):
        f = _ukf_fx(_sigma_points(x, P, lam), dt if np.ndim(dt) == 0 else dt[k - 1])
        x = np.einsum("s,msd->md", Wm, f)
        y = f - x[:, None, :]
        P = np.einsum("s,msi,msj->mij", Wc, y, y) + Q
        sigmas_f = _sigma_points(x, P, lam)
        h = sigmas_f[..., 0] + sigmas_f[..., 1]
        zp = h @ Wm
        dz = h - zp[:, None]
        S = dz**2 @ Wc + r
        Pxz = np.einsum("s,msd,ms->md", Wc, sigmas_f - x[:, None, :], dz)
        K = Pxz / S[:, None]
        x = x + K * (batch[:, k] - zp)[:, None]
        P = P - S[:, None, None] * K[:, :, None] * K[:, None, :]
        history[:, k - start] = x
    return history, P


def _ukf_filterpy(record, dt, x0, P0, r, Q, start):
    """The same with filterpy's UnscentedKalmanFilter (``predict(dt=...)`` per step when ``dt``
    holds the steps)."""
    from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

    uniform = np.ndim(dt) == 0
    points = MerweScaledSigmaPoints(_DIM_UKF, alpha=_UKF_ALPHA, beta=_UKF_BETA, kappa=_UKF_KAPPA)
    ukf = UnscentedKalmanFilter(dim_x=_DIM_UKF, dim_z=1, dt=dt if uniform else float(dt[0]),
                                hx=lambda s: np.array([s[0] + s[1]]),
                                fx=lambda s, dt: _ukf_fx(s, dt), points=points)
    ukf.x = np.array(x0, dtype=float)
    ukf.P = P0.copy()
    ukf.Q = Q.copy()
    ukf.R = np.array([[r]])
    history = np.empty((record.size - start, _DIM_UKF))
    for k in range(start, record.size):
        if uniform:
            ukf.predict()
        else:
            ukf.predict(dt=float(dt[k - 1]))
        ukf.update(np.array([record[k]]))
        history[k - start] = ukf.x
    return history, ukf.P.copy()


# --- the public entry point -------------------------------------------------------------------

def fit_kalman(psi, dt: float | None = None, omega: float | None = None, *, t=None, noise_sd: float,
               variant: str = "static", prior_sd: float | None = None, xi: float = 0.0,
               omega_sd: float | None = None, xi_sd: float | None = None,
               engine: str = "numpy") -> KalmanResult:
    """Estimate R (and the rest of the state) with a Kalman filter; see the module docstring.

    Parameters
    ----------
    psi : array_like, (n,) or (m, n)
        One record or a batch (the records of a batch share their sample times), radians.
    dt : float, optional
        Uniform sampling step, s: the samples are at t_i = (i-1) dt. Give this or ``t``.
    omega : float
        Frequency the filter assumes (for "ukf", the prior mean of omega0), rad/s. Required.
    t : array_like, (n,), optional
        The sample times as logged, s: strictly increasing, any epoch, gaps and jitter allowed.
        The first time is the epoch: the state refers to it (sin(omega (t - t[0])), the
        oscillator's phase at t[0]). Stamps uniform to rounding (see
        :func:`gyrograv._validation.time_grid`) give the same result as their ``dt``.
    noise_sd : float
        Standard deviation of the angle-sensor noise, rad (> 0): the measurement variance.
    variant : {"static", "oscillator", "ukf"}
    prior_sd : float, optional
        Prior standard deviation of R and of the oscillation's state (rad; for phi', rad times
        omega), around R = psi_0 and no oscillation. None (the default) is the diffuse prior, the
        limit of an infinitely broad one, with which "static" is exactly batch LSQ.
    xi : float
        Damping, 1/s ("oscillator": known; "ukf": prior mean).
    omega_sd, xi_sd : float
        "ukf" only: prior standard deviations of omega (default 1 % of omega) and of xi
        (default omega/100).
    engine : {"numpy", "filterpy"}
        "numpy" runs one filter vectorised over the records; "filterpy" runs filterpy's filter
        record by record (the reference the tests compare against). Where the filter stays in
        square-root information form (module docstring) both engines share that numpy code.

    Raises
    ------
    ValueError
        Bad arguments; neither or both of ``dt`` and ``t``; times that are not finite or not
        strictly increasing (the message names the first offending index); for "static", a
        record least squares refuses (omega dt a multiple of pi, or a design matrix condition
        number above :data:`gyrograv.lsq.MAX_CONDITION`); a filter that diverged.

    Returns
    -------
    KalmanResult
        Floats for one record, arrays of shape (m,) for a batch.

    Examples
    --------
    The static filter with a diffuse prior is least squares; the oscillator filter, told the
    damping, allows for it:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> w = 2 * np.pi / 100
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, xi=1e-3,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> static = gg.fit_kalman(psi, 1.0, w, noise_sd=2 * gg.ARCSEC)
    >>> abs(static.R - gg.fit_lsq(psi, 1.0, w).R) < 1e-9 * gg.ARCSEC
    True
    >>> osc = gg.fit_kalman(psi, 1.0, w, noise_sd=2 * gg.ARCSEC, variant="oscillator", xi=1e-3)
    >>> abs(osc.R - 60 * gg.ARCSEC) < 3 * osc.standard_error
    True
    """
    psi = v.checked_record(psi)
    single = psi.ndim == 1
    batch = np.atleast_2d(psi)
    n = batch.shape[1]
    times, epoch, step = v.time_grid(n, dt, t)
    if omega is None:
        raise ValueError("omega, the frequency the filter assumes (rad/s), must be given")
    omega = v.positive_finite(omega, "omega")
    noise_sd = v.positive_finite(noise_sd, "noise_sd")
    prior_sd = None if prior_sd is None else v.positive_finite(prior_sd, "prior_sd")
    xi = v.nonnegative_finite(xi, "xi")
    variant = v.choice(variant, VARIANTS, "variant")
    engine = v.choice(engine, ("numpy", "filterpy"), "engine")
    if xi >= omega:
        raise ValueError(f"xi must be < omega for an oscillation, got xi={xi!r}, omega={omega!r}")
    level, batch, noise_sd, prior_sd, r = _scaled(batch, noise_sd, prior_sd)
    # the step the transitions span: the uniform one, or each step's own
    steps = step if step is not None else np.diff(times)
    H, F = _linear_setup("static" if variant == "static" else "oscillator", times, step, omega, xi)
    if variant == "static":
        if step is not None:
            check_gamma(n, step, omega)
        _require_static_conditioning(H, omega * (step if step is not None else times[-1] / (n - 1)))
    x0, P0inv = _prior(batch, prior_sd, omega, variant)
    # The exact start: information form over the first period, then the covariance filter; where
    # that start is ill-conditioned, square-root information form instead (module docstring).
    n0 = initial_samples(times, omega, step)
    omega_sd = 0.01 * omega if omega_sd is None else v.positive_finite(omega_sd, "omega_sd")
    xi_sd = omega / 100 if xi_sd is None else v.positive_finite(xi_sd, "xi_sd")
    # a filter that overflows or divides by zero ends in non-finite values, refused below
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            history, P = _run_filter(batch, H, F, x0, P0inv, r, n0, steps=steps, variant=variant, engine=engine,
                                     omega=omega, xi=xi, omega_sd=omega_sd, xi_sd=xi_sd)
    except np.linalg.LinAlgError as exc:  # numpy's words ("Eigenvalues did not converge") say nothing of the cause
        raise ValueError(f"the filter's matrices are numerically degenerate ({exc}): check noise_sd = {noise_sd * level!r} "
                         f"and prior_sd against the record's scale (largest |psi| {level!r})") from None
    if not np.all(np.isfinite(history)):
        raise ValueError("the filter diverged to non-finite values; check noise_sd and the priors")
    history[..., :3] *= level  # back to the record's units (the UKF's omega and xi are not scaled)
    P = P.copy()
    P[..., :3, :3] *= level * level
    P[..., :3, 3:] *= level
    P[..., 3:, :3] *= level
    R = history[:, -1, 0]
    told = dict(omega=omega, xi=xi, duration=float(times[-1]), epoch=epoch)
    if single:
        return KalmanResult(float(R[0]), history[0], P[0], variant, **told)
    return KalmanResult(R, history, P, variant, **told)


def _scaled(batch, noise_sd, prior_sd):
    """The filter is linear in the record's scale: (level, the record in units of its largest value,
    noise_sd and prior_sd in those units, the measurement variance), so that its information
    matrices (1/noise_sd^2 times psi) neither overflow nor underflow; variances that are not
    finite and > 0 in those units are refused."""
    level = float(np.max(np.abs(batch)))
    level = level if level > 0.0 else 1.0
    batch = batch / level
    noise_sd = noise_sd / level
    prior_sd = None if prior_sd is None else prior_sd / level
    r = noise_sd * noise_sd  # products, not **: 1e300**2 raises OverflowError, 1e300*1e300 is inf
    p2 = None if prior_sd is None else prior_sd * prior_sd
    if not (math.isfinite(r) and r > 0.0) or (p2 is not None and not (math.isfinite(p2) and p2 > 0.0
                                                                       and math.isfinite(1.0 / p2))):
        raise ValueError(f"noise_sd (or prior_sd) is {noise_sd * level!r} for a record whose largest |psi| is {level!r}: "
                         "the filter's variances, in units of that, must be finite and > 0 in double precision")
    return level, batch, noise_sd, prior_sd, r


def _prior(batch, prior_sd, omega, variant):
    """(x0 of each record, the prior information P0^-1): the diffuse prior (no information), or
    ``prior_sd`` on R and the oscillation's state around R = psi_0 and no oscillation."""
    x0 = np.zeros((batch.shape[0], 3))
    if prior_sd is None:
        return x0, np.zeros((3, 3))
    scales = [prior_sd, prior_sd, prior_sd * (omega if variant != "static" else 1.0)]
    x0[:, 0] = batch[:, 0]
    return x0, np.diag(1.0 / np.square(scales))


def _run_filter(batch, H, F, x0, P0inv, r, n0, *, steps, variant, engine, omega, xi, omega_sd, xi_sd):
    """(state history, covariance) of each record, in the scaled units: information form over the
    first n0 samples, then the covariance filter (linear, or the UKF); where that start is
    ill-conditioned, square-root information form (over the whole record for the linear filters,
    over the start for the UKF)."""
    m, n = batch.shape
    start_history, Lam = _information_start(batch, H, F, x0, P0inv, r, n0)
    covariance_form = _well_conditioned(Lam, [1.0, 1.0, 1.0 if variant == "static" else omega])
    linear = variant in ("static", "oscillator")
    if linear and not covariance_form:
        history, P = _square_root_information(batch, H, F, x0, P0inv, r, n)
        return history, np.broadcast_to(P, (m, 3, 3)).copy()
    if covariance_form:
        P_start = np.linalg.inv(Lam)
        x_start, P_start = start_history[:, -1].copy(), 0.5 * (P_start + P_start.T)
    else:
        start_history, P_start = _square_root_information(batch, H, F, x0, P0inv, r, n0)
        x_start = start_history[:, -1].copy()
    if linear:
        rest, P = _linear_rest(batch, H, F, x_start, P_start, r, n0, engine)
    else:
        x5, P5 = _ukf_prior(x_start, P_start, omega, xi, omega_sd, xi_sd)
        rest, P = _ukf_rest(batch, steps, x5, P5, r, n0, engine)
        start_history = np.concatenate([start_history, np.broadcast_to([omega, xi], (m, n0, 2))], axis=2)
    return np.concatenate([start_history, rest], axis=1), P


def _linear_rest(batch, H, F, x_start, P_start, r, n0, engine):
    """The linear covariance filter from sample n0 on: (history, covariance of each record)."""
    m, n = batch.shape
    if engine == "numpy":
        rest, P = _linear_numpy(batch, H, F, x_start, P_start, r, n0)
        return rest, np.broadcast_to(P, (m, 3, 3)).copy()
    runs = [_linear_filterpy(batch[j], H, F, x_start[j], P_start, r, n0) for j in range(m)]
    return np.stack([h for h, _ in runs]).reshape(m, n - n0, 3), np.stack([p for _, p in runs])


def _ukf_prior(x_start, P_start, omega, xi, omega_sd, xi_sd):
    """The UKF's start (x, P): the linear start's state and covariance, and the priors on omega and xi."""
    m = x_start.shape[0]
    x5 = np.concatenate([x_start, np.tile([omega, xi], (m, 1))], axis=1)
    P5 = np.zeros((m, _DIM_UKF, _DIM_UKF))
    P5[:, :3, :3] = P_start
    P5[:, 3, 3], P5[:, 4, 4] = omega_sd * omega_sd, xi_sd * xi_sd
    return x5, P5


def _ukf_rest(batch, steps, x5, P5, r, n0, engine):
    """The UKF from sample n0 on (no process noise): (history, covariance of each record)."""
    m, n = batch.shape
    Q = np.zeros((_DIM_UKF, _DIM_UKF))
    if engine == "numpy":
        return _ukf_numpy(batch, steps, x5, P5, r, Q, n0)
    runs = [_ukf_filterpy(batch[j], steps, x5[j], P5[j], r, Q, n0) for j in range(m)]
    return np.stack([h for h, _ in runs]).reshape(m, n - n0, _DIM_UKF), np.stack([p for _, p in runs])
