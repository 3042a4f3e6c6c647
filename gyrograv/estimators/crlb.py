"""The Cramer-Rao lower bound on the variance of R-hat: the yardstick for every estimator here.

For samples psi_i = s(t_i; theta) + white Gaussian noise of standard deviation sigma, the
Fisher information is I = J^T J / sigma^2 with J_ij = ds(t_i)/d theta_j, and any unbiased
estimator has Var(R-hat) >= (I^-1)_RR. The signal is the one model of :mod:`gyrograv.model`
(:func:`gyrograv.model.signal`), the damped oscillation (2) on an offset,

    s(t) = R + e^{-xi t} (Ac sin(omega t) + As cos(omega t)),

and the cases (:data:`gyrograv.model.CASES`) differ in what is unknown:

``"frequency_known"``                        theta = [R, Ac, As]        (omega and xi known: the paper's setting)
``"frequency_unknown"``                      theta = [R, Ac, As, omega]  (xi known)
``"frequency_and_damping_unknown"``          theta = [R, Ac, As, omega, xi]
``"frequency_damping_disturbance_unknown"``  theta = [R, Ac, As, omega, xi, D, tau], with the
                                             exponential disturbance D e^{-t/tau} added to s

The Jacobian is
:func:`gyrograv.model.signal_jacobian`, written out in closed form and held by the tests to sympy's
derivatives of s itself (:func:`gyrograv.model.symbolic_signal`); the bound is evaluated through a
QR factorisation of J, which does not square its condition number. The maximum-likelihood
estimator that attains it is :func:`gyrograv.joint.ml_estimate`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_triangular

from .. import _validation as v
from ..model.motion import sample_times, signal_jacobian

__all__ = ["fisher_information", "cramer_rao_bound"]

def _checked(n, dt, omega, A, beta, xi, noise_sd, D=0.0, tau=math.inf):
    n = v.sample_count(n, "n")
    dt = v.positive_finite(dt, "dt")
    omega = v.positive_finite(omega, "omega")
    A = v.nonnegative_finite(A, "A")
    beta = v.finite_real(beta, "beta")
    xi = v.nonnegative_finite(xi, "xi")
    noise_sd = v.positive_finite(noise_sd, "noise_sd")
    v.angle(D, "D")
    v.time_constant(tau, "tau")
    if not A < math.pi:
        raise ValueError(f"A must be an amplitude below pi rad (a swing about north), got A={A!r}")
    if not xi < omega:
        raise ValueError(f"xi must be < omega for an oscillation, got xi={xi!r}, omega={omega!r}")
    if not (math.isfinite((n - 1) * dt) and math.isfinite(omega * ((n - 1) * dt))):
        raise ValueError(f"(n - 1) dt = {n - 1} * {dt!r} s, or its phase at omega = {omega!r}, overflows: the record's "
                         "span and phase must be finite")
    if not (math.isfinite(noise_sd * noise_sd) and noise_sd * noise_sd > 0):
        raise ValueError(f"noise_sd = {noise_sd!r} squares out of double precision's range")
    return n, dt, omega, A, beta, xi, noise_sd


def fisher_information(n: int, dt: float, omega: float, *, A: float, beta: float, noise_sd: float,
                       xi: float = 0.0, D: float = 0.0, tau: float = math.inf, case: str = "frequency_known") -> np.ndarray:
    """I = J^T J / sigma^2 for n samples at t_i = (i-1) dt (R does not enter J).

    Parameters
    ----------
    n : int
        Number of samples, >= 3.
    dt : float
        Sampling step, s, > 0.
    omega : float
        Circular frequency, rad/s, > 0.
    A, beta : float
        Amplitude and initial phase of the oscillation, rad.
    noise_sd : float
        Standard deviation of the white noise, rad, > 0.
    xi : float
        Damping, 1/s.
    D, tau : float
        The disturbance D exp(-t / tau) (rad, ``abs(D) <= 1e100``; s); ``tau = inf`` for none.
    case : str
        Which parameters are unknown, a key of ``gyrograv.model.CASES``.

    Returns
    -------
    numpy.ndarray, (p, p)
        Over the unknowns of ``case``, in its order (R first), in their units.

    Raises
    ------
    ValueError
        Arguments out of range (the message names the argument).

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> info = gg.fisher_information(300, 1.0, 2 * np.pi / 100, A=0.02, beta=0.6, noise_sd=2 * gg.ARCSEC)
    >>> info.shape, round(float(info[0, 0] * (2 * gg.ARCSEC) ** 2), 9)
    ((3, 3), 300.0)
    """
    n, dt, omega, A, beta, xi, noise_sd = _checked(n, dt, omega, A, beta, xi, noise_sd, D, tau)
    D, tau = float(D), float(tau)
    J = signal_jacobian(sample_times(n, dt), R=0.0, A=A, beta=beta, omega=omega, xi=xi, D=D, tau=tau, case=case)
    return J.T @ J / (noise_sd * noise_sd)


def cramer_rao_bound(n: int, dt: float, omega: float, *, A: float, beta: float, noise_sd: float,
                     xi: float = 0.0, D: float = 0.0, tau: float = math.inf, case: str = "frequency_known") -> float:
    """Lower bound on Var(R-hat), rad^2, for an unbiased estimator (see the module docstring).

    Raises ``ValueError`` where the Fisher information is singular (e.g. A = 0 with the frequency
    unknown: a vanishing oscillation says nothing about its frequency).

    Parameters
    ----------
    n, dt, omega, A, beta, noise_sd, xi, D, tau, case
        As :func:`fisher_information`.

    Returns
    -------
    float
        The bound on the variance of R, rad^2; its square root is the smallest standard error.

    Raises
    ------
    ValueError
        Arguments out of range, or a singular Fisher information.

    Examples
    --------
    With the frequency known the bound is that of a mean, sigma / sqrt(n) here (whole periods);
    estimating the frequency and the damping too costs little:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> w = 2 * np.pi / 100
    >>> known = gg.cramer_rao_bound(300, 1.0, w, A=0.02, beta=0.6, noise_sd=2 * gg.ARCSEC)
    >>> f"{np.sqrt(known) / gg.ARCSEC:.4f}''"
    "0.1155''"
    >>> unknown = gg.cramer_rao_bound(300, 1.0, w, A=0.02, beta=0.6, noise_sd=2 * gg.ARCSEC, xi=1e-3,
    ...                               case="frequency_and_damping_unknown")
    >>> f"{np.sqrt(unknown) / gg.ARCSEC:.3f}''"
    "0.120''"
    """
    n, dt, omega, A, beta, xi, noise_sd = _checked(n, dt, omega, A, beta, xi, noise_sd, D, tau)
    D, tau = float(D), float(tau)
    J = signal_jacobian(sample_times(n, dt), R=0.0, A=A, beta=beta, omega=omega, xi=xi, D=D, tau=tau, case=case)
    scale = np.linalg.norm(J, axis=0)
    if np.any(scale == 0):
        raise ValueError(f"the Fisher information is singular for case {case!r} (A = {A!r}; the record, n = {n} "
                         f"samples at dt = {dt!r} s, covers {omega * (n - 1) * dt / (2 * math.pi):.3g} periods)")
    _, r = np.linalg.qr(J / scale)
    d = np.abs(np.diag(r))
    if d.min() <= 1e-13 * d.max():
        raise ValueError(f"the Fisher information is numerically singular for case {case!r} (the record, n = {n} "
                         f"samples at dt = {dt!r} s, covers {omega * (n - 1) * dt / (2 * math.pi):.3g} periods)")
    # (J^T J)^-1_00 = || R^-T e_0 ||^2 / scale_0^2
    e0 = np.zeros(J.shape[1])
    e0[0] = 1.0
    w = solve_triangular(r, e0, trans="T")
    return float(noise_sd * noise_sd * (w @ w) / scale[0] ** 2)
