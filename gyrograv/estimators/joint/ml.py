"""Fits of the joint model without the projection (:mod:`gyrograv.estimators.joint`).

:func:`ml_estimate` is MINPACK's Levenberg-Marquardt on the full model, the maximum-likelihood
estimator with which the Cramer-Rao bound is checked; :func:`_gauss_newton_reference` is the
Gauss-Newton fit of one record from which the linearised batch path starts.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from ... import _validation as v
from ...model.motion import sample_times, signal
from .nonlinear import _scan_omega
from .results import JointEstimate

__all__ = ["ml_estimate"]


def _gauss_newton_reference(psi, t, omega_guess, omega_search, *, damping, nonnegative_damping,
                            tolerance: float = 1e-7, iterations: int = 20):
    """The least-squares parameters {R, Ac, As, omega, xi, D=0, tau=inf} of one record without the
    disturbance, by Gauss-Newton on the full model from the frequency scan of :func:`fit_joint`;
    None where it does not converge (steps below ``tolerance`` standard errors within
    ``iterations``) or ends with negative damping under ``nonnegative_damping``: the caller then
    uses :func:`fit_joint`."""
    from ...model.motion import signal_gradient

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
    from ..lsq import fit_lsq
    from ...model.motion import signal_gradient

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
