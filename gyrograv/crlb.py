"""The Cramer-Rao lower bound on the variance of R-hat: the yardstick for every estimator here.

For samples psi_i = s(t_i; theta) + white Gaussian noise of standard deviation sigma, the
Fisher information is I = J^T J / sigma^2 with J_ij = ds(t_i)/d theta_j, and any unbiased
estimator has Var(R-hat) >= (I^-1)_RR. The signal is the damped oscillation (2) on an offset,

    s(t) = R + e^{-xi t} (Ac sin(omega t) + As cos(omega t)),

and three cases differ in what is unknown:

``"known_frequency"``        theta = [R, Ac, As]            (omega and xi known: the paper's setting)
``"frequency"``              theta = [R, Ac, As, omega]      (xi known)
``"frequency_and_damping"``  theta = [R, Ac, As, omega, xi]
``"frequency_damping_disturbance"``  theta = [R, Ac, As, omega, xi, D, tau], with the
                             exponential disturbance D e^{-t/tau} added to s

The derivatives are :func:`gyrograv.model.signal_gradient`, written out in closed form and held by
the tests to sympy's derivatives of s itself (:func:`_symbolic`); the bound is
evaluated through a QR factorisation of J, which does not square its condition number.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
from scipy.linalg import solve_triangular
from scipy.optimize import least_squares

from . import _validation as v
from .lsq import fit_lsq
from .model import signal_gradient

__all__ = ["CASES", "signal_jacobian", "fisher_information", "cramer_rao_bound", "ml_estimate"]

CASES = {
    "known_frequency": ("R", "Ac", "As"),
    "frequency": ("R", "Ac", "As", "omega"),
    "frequency_and_damping": ("R", "Ac", "As", "omega", "xi"),
    "frequency_damping_disturbance": ("R", "Ac", "As", "omega", "xi", "D", "tau"),
}


@cache
def _symbolic():
    """s, its gradient and the gradient lambdified, by sympy: the independent route the tests hold
    :func:`gyrograv.model.signal_gradient` to (imported here only, so a fit never pays for sympy)."""
    import sympy as sp

    t, R, Ac, As, omega, xi, D, tau = sp.symbols("t R A_c A_s omega xi D tau", real=True)
    s = R + sp.exp(-xi * t) * (Ac * sp.sin(omega * t) + As * sp.cos(omega * t)) + D * sp.exp(-t / tau)
    params = {"R": R, "Ac": Ac, "As": As, "omega": omega, "xi": xi, "D": D, "tau": tau}
    gradient = {name: sp.diff(s, p) for name, p in params.items()}
    args = (t, R, Ac, As, omega, xi, D, tau)
    functions = {name: sp.lambdify(args, g, "numpy") for name, g in gradient.items()}
    return s, gradient, functions


def signal_jacobian(t, *, R: float, A: float, beta: float, omega: float, xi: float = 0.0,
                    D: float = 0.0, tau: float = math.inf, case: str = "known_frequency") -> np.ndarray:
    """J = ds/d theta at the samples t, shape (n, len(theta)), by sympy's derivatives of s."""
    if case not in CASES:
        raise ValueError(f"case must be one of {list(CASES)}, got {case!r}")
    t = np.asarray(t, dtype=float)
    Ac, As = A * math.cos(beta), A * math.sin(beta)
    if case == "frequency_damping_disturbance" and not (math.isfinite(tau) and tau > 0):
        raise ValueError(f"case {case!r} needs a finite disturbance time constant tau > 0, got {tau!r}")
    tau_eval = tau if math.isfinite(tau) else 1.0  # D = 0 then: the disturbance columns are not used
    gradient = signal_gradient(t, R, Ac, As, omega, xi, D, tau_eval)
    return np.column_stack([gradient[name] for name in CASES[case]]).astype(float)


def _checked(n, dt, omega, A, beta, xi, noise_sd):
    n = v.sample_count(n, "n")
    dt = v.positive_finite(dt, "dt")
    omega = v.positive_finite(omega, "omega")
    A = v.nonnegative_finite(A, "A")
    beta = v.finite_real(beta, "beta")
    xi = v.nonnegative_finite(xi, "xi")
    noise_sd = v.positive_finite(noise_sd, "noise_sd")
    if not A < math.pi:
        raise ValueError(f"A must be an amplitude below pi rad (a swing about north), got A={A!r}")
    if not (math.isfinite((n - 1) * dt) and math.isfinite(omega * ((n - 1) * dt))):
        raise ValueError(f"(n - 1) dt = {n - 1} * {dt!r} s, or its phase at omega = {omega!r}, overflows: the record's "
                         "span and phase must be finite")
    if not (math.isfinite(noise_sd * noise_sd) and noise_sd * noise_sd > 0):
        raise ValueError(f"noise_sd = {noise_sd!r} squares out of double precision's range")
    return n, dt, omega, A, beta, xi, noise_sd


def fisher_information(n: int, dt: float, omega: float, *, A: float, beta: float, noise_sd: float,
                       xi: float = 0.0, D: float = 0.0, tau: float = math.inf, case: str = "known_frequency") -> np.ndarray:
    """I = J^T J / sigma^2 for n samples at t_i = (i-1) dt (R does not enter J)."""
    n, dt, omega, A, beta, xi, noise_sd = _checked(n, dt, omega, A, beta, xi, noise_sd)
    J = signal_jacobian(np.arange(n) * dt, R=0.0, A=A, beta=beta, omega=omega, xi=xi, D=D, tau=tau, case=case)
    return J.T @ J / (noise_sd * noise_sd)


def cramer_rao_bound(n: int, dt: float, omega: float, *, A: float, beta: float, noise_sd: float,
                     xi: float = 0.0, D: float = 0.0, tau: float = math.inf, case: str = "known_frequency") -> float:
    """Lower bound on Var(R-hat), rad^2, for an unbiased estimator (see the module docstring).

    Raises ``ValueError`` where the Fisher information is singular (e.g. A = 0 with the frequency
    unknown: a vanishing oscillation says nothing about its frequency).
    """
    n, dt, omega, A, beta, xi, noise_sd = _checked(n, dt, omega, A, beta, xi, noise_sd)
    J = signal_jacobian(np.arange(n) * dt, R=0.0, A=A, beta=beta, omega=omega, xi=xi, D=D, tau=tau, case=case)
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


def ml_estimate(psi, dt: float, omega_guess: float, *, xi_guess: float | None = None) -> np.ndarray:
    """Maximum-likelihood (nonlinear least-squares) estimate of [R, Ac, As, omega(, xi)] of one record.

    The estimator that attains the bound asymptotically, used here to check the bound by Monte
    Carlo. With ``xi_guess`` None the damping is not estimated (fixed at 0). Starts from LSQ at
    ``omega_guess``; raises ``ValueError`` if the solver does not converge.
    """
    psi = v.record(psi)
    if psi.ndim != 1:
        raise ValueError("ml_estimate takes one record of shape (n,)")
    dt = v.positive_finite(dt, "dt")
    omega_guess = v.positive_finite(omega_guess, "omega_guess")
    t = np.arange(psi.size) * dt
    start = fit_lsq(psi, dt, omega_guess)
    x0 = [start.R, start.Ac, start.As, omega_guess] + ([] if xi_guess is None else [v.nonnegative_finite(xi_guess, "xi_guess")])

    def residual(x):
        xi = x[4] if len(x) == 5 else 0.0
        return x[0] + np.exp(-xi * t) * (x[1] * np.sin(x[3] * t) + x[2] * np.cos(x[3] * t)) - psi

    scale = np.array([1.0, 1.0, 1.0, 1.0 / max(t[-1], dt)] + ([1.0 / max(t[-1], dt)] if len(x0) == 5 else []))
    fit = least_squares(residual, x0, x_scale=scale, xtol=1e-14, ftol=1e-14, gtol=1e-14, method="lm")
    if not fit.success:
        raise ValueError(f"the maximum-likelihood fit did not converge: {fit.message}")
    return fit.x
