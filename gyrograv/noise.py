"""Noise models for real recordings: white, or coloured as a first-order autoregression on the actual steps.

The least-squares standard error sigma sqrt((J^T J)^-1) holds only for white noise. A real
angle sensor's noise is often coloured (a slowly wandering zero, temperature, vibration), and
then that error bar is too small by a large factor (for 2'' noise with a 20 s correlation time
sampled at 1 s, about sqrt((1 + phi)/(1 - phi)) ~ 6). This module gives the second model the
estimators use and the rule that chooses between them.

**AR(1) on the actual steps.** The noise is a stationary Ornstein-Uhlenbeck process of standard
deviation sigma and correlation time tau_c, sampled at the logged times: with
phi_k = exp(-(t_k - t_{k-1}) / tau_c),

    e_k = phi_k e_{k-1} + sqrt(1 - phi_k^2) sigma eps_k,    eps_k iid N(0, 1),

which is exact for jittered and gapped stamps (a long gap makes phi_k small: the noise forgets).
The whitening map (Prais-Winsten on uneven steps)

    w_0 = e_0,   w_k = (e_k - phi_k e_{k-1}) / sqrt(1 - phi_k^2)

turns e into white noise of variance sigma^2, so least squares on whitened data and whitened
model is generalised least squares, with an honest covariance sigma^2 (J_w^T J_w)^-1. The
log-likelihood with sigma profiled out is

    l(tau_c) = -(n/2) log(sum w_k^2 / n) - (1/2) sum_k log(1 - phi_k^2)  (+ const),

maximised over log tau_c by a bounded scalar search.

**The choice.** White is the special case tau_c -> 0. The AR(1) model is kept when it lowers the
Bayesian information criterion: 2 (l_AR1 - l_white) > log n (one extra parameter). Under white
noise that is a false alarm with probability P(chi2_1 > log n), 0.3 % at n = 1500, and the
price of a false alarm is small (the AR(1) fit then has phi near 0 and gives nearly the white
answer).

A random walk (a drifting zero) is the AR(1) limit tau_c >> the record; the model covers it
approximately, and chapter 7 measures how well.

Units: seconds and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.stats import chi2

from . import _validation as v

__all__ = ["NoiseModel", "WHITE", "ar1_loglikelihood", "estimate_noise", "whiteness", "ljung_box"]


@dataclass(frozen=True)
class NoiseModel:
    """A noise model of a record: ``"white"`` or ``"ar1"`` with its correlation time (s).

    ``sd`` is the standard deviation estimated with it (radians; NaN until estimated).
    """

    kind: str = "white"
    correlation_time: float = 0.0
    sd: float = math.nan

    def __post_init__(self):
        if self.kind not in ("white", "ar1"):
            raise ValueError(f"kind must be 'white' or 'ar1', got {self.kind!r}")
        if self.kind == "ar1":
            v.positive_finite(self.correlation_time, "correlation_time")

    def phi(self, t) -> np.ndarray:
        """phi_k = exp(-(t_k - t_{k-1}) / tau_c) for k = 1..n-1 (zeros for white noise)."""
        steps = np.diff(np.asarray(t, dtype=float))
        if self.kind == "white":
            return np.zeros_like(steps)
        return np.exp(-steps / self.correlation_time)

    def whitener(self, t):
        """The whitening map on the grid ``t``: a function of arrays (..., n) -> (..., n); None if white."""
        if self.kind == "white":
            return None
        steps = np.diff(np.asarray(t, dtype=float))
        return _whitener(np.exp(-steps / self.correlation_time), -np.expm1(-2.0 * steps / self.correlation_time))

    def describe(self) -> str:
        """The model in words, for a result."""
        sd = "" if not math.isfinite(self.sd) else f", sd {self.sd / (math.pi / 648000):.3g}''"
        if self.kind == "white":
            return f"white{sd}"
        return f"AR(1) on the actual steps, correlation time {self.correlation_time:.3g} s{sd}"


WHITE = NoiseModel()
"""White noise."""


def _whitener(phi, one_minus_phi2):
    scale = 1.0 / np.sqrt(np.maximum(one_minus_phi2, 1e-300))

    def whiten(x):
        x = np.asarray(x, dtype=float)
        out = np.empty(x.shape)
        out[..., 0] = x[..., 0]
        out[..., 1:] = (x[..., 1:] - phi * x[..., :-1]) * scale
        return out

    return whiten


def ar1_loglikelihood(residuals, t, correlation_time: float, design=None) -> float:
    """Profile log-likelihood of AR(1) noise with correlation time tau_c (module docstring), up to a constant.

    ``correlation_time = 0`` gives the white-noise value. With ``design`` (the n x p Jacobian of
    the fitted model) it is the restricted (REML) likelihood: the whitened residuals are first
    projected off the whitened design, so that they are the generalised least-squares residuals
    at this tau_c, and -(1/2) log det(J_w^T J_w) is added. Residuals are orthogonal to the
    model's columns, which removes part of the noise's slow wander; plain ML then finds the
    correlation time too short and the standard error too small, REML corrects it to first order.
    """
    e = np.asarray(residuals, dtype=float)
    n = e.size
    if correlation_time == 0.0:
        phi = np.zeros(n - 1)
        one_minus = np.ones(n - 1)
    else:
        steps = np.diff(np.asarray(t, dtype=float))
        phi = np.exp(-steps / correlation_time)
        one_minus = np.maximum(-np.expm1(-2.0 * steps / correlation_time), 1e-300)
    whiten = _whitener(phi, one_minus)
    w = whiten(e)
    logdet = 0.5 * float(np.sum(np.log(one_minus)))
    if design is None:
        return -0.5 * n * math.log(float(w @ w) / n) - logdet
    Jw = whiten(np.asarray(design, dtype=float).T).T
    q, r = np.linalg.qr(Jw)
    w = w - q @ (q.T @ w)
    p = Jw.shape[1]
    _, logdet_J = np.linalg.slogdet(r.T @ r)
    return -0.5 * (n - p) * math.log(float(w @ w) / (n - p)) - logdet - 0.5 * logdet_J


def estimate_noise(residuals, t, *, dof: int | None = None, design=None) -> tuple[NoiseModel, dict]:
    """Choose white or AR(1) noise for ``residuals`` at times ``t`` (s) by the BIC, and estimate it.

    The correlation time is searched between a tenth of the shortest step and ten record lengths,
    by restricted likelihood when ``design`` (the fitted model's n x p Jacobian) is given (see
    :func:`ar1_loglikelihood`). ``dof`` (default n) divides the whitened sum of squares for the
    sd. Returns the model and a dict of the evidence: both log-likelihoods, the BIC gain of
    AR(1) and its correlation time.
    """
    e = np.asarray(residuals, dtype=float)
    t = np.asarray(t, dtype=float)
    n = e.size
    dof = n if dof is None else int(dof)
    white_ll = ar1_loglikelihood(e, t, 0.0, design)
    steps = np.diff(t)
    lo, hi = math.log(0.1 * float(steps.min())), math.log(10.0 * float(t[-1] - t[0]))
    best = minimize_scalar(lambda u: -ar1_loglikelihood(e, t, math.exp(u), design), bounds=(lo, hi),
                           method="bounded", options={"xatol": 1e-4})
    tau_c = math.exp(best.x)
    ar_ll = -float(best.fun)
    gain = 2.0 * (ar_ll - white_ll)
    evidence = {"loglik_white": white_ll, "loglik_ar1": ar_ll, "bic_gain": gain - math.log(n),
                "correlation_time": tau_c}
    if gain > math.log(n):
        model = NoiseModel("ar1", tau_c)
        w = model.whitener(t)(e)
        return NoiseModel("ar1", tau_c, math.sqrt(float(w @ w) / dof)), evidence
    return NoiseModel("white", 0.0, math.sqrt(float(e @ e) / dof)), evidence


def ljung_box(x, lags: int) -> float:
    """p-value of the Ljung-Box test that ``x`` is white, over ``lags`` lags (small p: not white)."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    n = x.size
    lags = int(min(lags, n - 2))
    denom = float(x @ x)
    if lags < 1 or denom == 0.0:
        return math.nan
    r = np.array([float(x[k:] @ x[:-k]) / denom for k in range(1, lags + 1)])
    q = n * (n + 2) * float(np.sum(r * r / (n - np.arange(1, lags + 1))))
    return float(chi2.sf(q, lags))


def whiteness(residuals) -> dict:
    """Residual diagnostics: RMS, lag-1 autocorrelation and the Ljung-Box p-value over 20 lags (or n/5)."""
    e = np.asarray(residuals, dtype=float)
    c = e - e.mean()
    denom = float(c @ c)
    lag1 = float(c[1:] @ c[:-1]) / denom if denom > 0 else math.nan
    return {"rms": float(np.sqrt(np.mean(e * e))), "lag1_autocorrelation": lag1,
            "whiteness_p_value": ljung_box(e, min(20, max(1, e.size // 5)))}
