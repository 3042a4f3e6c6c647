"""Noise models for real recordings: white, coloured (AR(1) on the actual steps), and a drifting zero.

The least-squares standard error sigma sqrt((J^T J)^-1) holds only for white noise. A real
angle sensor's noise is often coloured (a slowly wandering zero, temperature, vibration), and
then that error bar is too small by a large factor (for 2'' noise with a 20 s correlation time
sampled at 1 s, about sqrt((1 + phi)/(1 - phi)) ~ 6). This module gives the noise models the
estimators use and the rule that chooses among them.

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

**Two components.** A drifting zero under a white reading error is neither: a random walk of
variance growth q per second from zero at the first sample, plus white noise of variance r
("rw+white", R is then the zero at the first sample, the only level a walk leaves a record to
define), or an AR(1) process plus white noise ("ar1+white"). Both are a scalar latent process
observed in white noise, so the whitening map is the innovation sequence of a scalar Kalman
filter, w_k = (e_k - e_hat_k) / sqrt(s_k). It is computed without a loop over samples: the
differences e_k - phi_k e_{k-1} have a tridiagonal covariance, whose banded Cholesky factor
(LAPACK, O(n)) is that filter's innovation form (``_banded_whitener``). The tests hold every
whitening map to L^-1 of a dense Cholesky factor of the covariance.

**The choice.** The models are tried simplest first, and a richer one is kept when it lowers the
Bayesian information criterion, 2 (l_rich - l_simple) > k log n for k extra parameters. Under
white noise an AR(1) false alarm has probability P(chi2_1 > log n), 0.3 % at n = 1500, and
costs little (the AR(1) fit then has phi near 0). The two-component models are tried only when
the whitened residuals of the one-component choice fail a Ljung-Box test at level
:data:`ESCALATE_ALPHA`, and the walk needs a margin of :data:`WALK_EVIDENCE` over AR(1) plus
white noise. Correlation parameters are estimated by restricted likelihood (REML:
:func:`loglikelihood` with ``design``), which corrects the downward bias that fitting the
signal first leaves in them.

Units: seconds and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.linalg import lapack as _lapack
from scipy.special import chdtrc  # the chi-square survival function (scipy.stats costs 0.3 s to import)

from .. import _validation as v
from ..units import ARCSEC

__all__ = ["NoiseModel", "WHITE", "KINDS", "loglikelihood", "bic", "criteria", "estimate_noise", "whiteness", "ljung_box",
           "hac_standard_error", "ESCALATE_ALPHA", "WALK_EVIDENCE"]


KINDS = ("white", "ar1", "rw+white", "ar1+white")
"""The noise models, simplest first: white; AR(1) on the actual steps; a random walk (from zero at
the first sample) plus white noise; AR(1) plus white noise."""

_EXTRA_PARAMETERS = {"white": 0, "ar1": 1, "rw+white": 1, "ar1+white": 2}


@dataclass(frozen=True)
class NoiseModel:
    """A noise model of a record (module docstring).

    Attributes
    ----------
    kind : {"white", "ar1", "rw+white", "ar1+white"}
    correlation_time : float
        tau_c of the AR(1) part, s (0 for white and "rw+white").
    ratio : float
        "ar1+white": variance of the AR(1) part over the white part's; "rw+white": the random
        walk's variance growth per second over the white part's variance (1/s).
    sd : float
        The scale estimated with the model, radians (NaN until estimated): the total standard
        deviation for "white" and "ar1", the white part's for "ar1+white".

    Raises
    ------
    ValueError
        An unknown kind, or a correlation time, ratio or scale out of range for it.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> model = gg.NoiseModel("ar1", correlation_time=5.0, sd=2 * gg.ARCSEC)
    >>> np.round(model.covariance(np.arange(3.0)) / model.sd**2, 4)
    array([[1.    , 0.8187, 0.6703],
           [0.8187, 1.    , 0.8187],
           [0.6703, 0.8187, 1.    ]])
    """

    kind: str = "white"
    correlation_time: float = 0.0
    ratio: float = 0.0
    sd: float = math.nan

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        if self.kind in ("ar1", "ar1+white"):
            v.positive_finite(self.correlation_time, "correlation_time")
        if self.kind in ("ar1+white", "rw+white"):
            v.positive_finite(self.ratio, "ratio")

    @classmethod
    def _trusted(cls, kind: str, correlation_time: float = 0.0, ratio: float = 0.0, sd: float = math.nan) -> NoiseModel:
        """A model the estimators here built, not checked again: a kind of :data:`KINDS` and parameters from
        bounded searches (finite and positive by construction). A user's model is checked (``__post_init__``)."""
        model = object.__new__(cls)
        for name, value in (("kind", kind), ("correlation_time", correlation_time), ("ratio", ratio), ("sd", sd)):
            object.__setattr__(model, name, value)   # as the frozen dataclass's own __init__ sets its fields
        return model

    @property
    def parameter_count(self) -> int:
        """The number of parameters this model adds to a fit's, for a criterion (BIC) that weighs signal
        and noise models together; 0 for white noise, whose scale, as every model's, is profiled out."""
        return _EXTRA_PARAMETERS[self.kind]

    def whitener(self, t):
        """The whitening map on the grid ``t``: a function of arrays (..., n) -> (..., n); None if white.

        Parameters
        ----------
        t : array_like, (n,)
            Sample times, s.

        Returns
        -------
        callable or None

        Examples
        --------
        >>> import numpy as np
        >>> import gyrograv as gg
        >>> gg.NoiseModel("white").whitener(np.arange(5.0)) is None
        True
        >>> whiten = gg.NoiseModel("ar1", correlation_time=5.0).whitener(np.arange(5.0))
        >>> whiten(np.ones((2, 5))).shape
        (2, 5)
        """
        if self.kind == "white":
            return None
        return _filter(self, np.asarray(t, dtype=float))[0]

    def covariance(self, t) -> np.ndarray:
        """The n x n noise covariance on the grid ``t`` (needs ``sd``): O(n^2) memory, for small grids
        and tests; :meth:`covariance_times` applies it in O(n).

        Parameters
        ----------
        t : array_like, (n,)
            Sample times, s.

        Returns
        -------
        numpy.ndarray, (n, n)
            rad^2.

        Raises
        ------
        ValueError
            ``sd`` not set.

        Examples
        --------
        >>> import numpy as np
        >>> import gyrograv as gg
        >>> gg.NoiseModel("white", sd=1.0).covariance(np.arange(2.0))
        array([[1., 0.],
               [0., 1.]])
        """
        t = np.asarray(t, dtype=float)
        if self.kind == "white":
            return self.sd**2 * np.eye(t.size)
        if self.kind == "rw+white":
            rel = t - t[0]
            return self.sd**2 * (np.eye(t.size) + self.ratio * np.minimum(rel[:, None], rel[None, :]))
        K = np.exp(-np.abs(t[:, None] - t[None, :]) / self.correlation_time)
        if self.kind == "ar1":
            return self.sd**2 * K
        return self.sd**2 * (np.eye(t.size) + self.ratio * K)

    def covariance_times(self, t, x) -> np.ndarray:
        """Sigma x for the n x n noise covariance on the grid ``t`` (needs ``sd``), in O(n) time and
        memory: what :meth:`covariance` gives as ``covariance(t) @ x`` without forming the matrix.

        ``x`` has shape (n,) or (..., n). The AR(1) kernel ``exp(-|t_i - t_j| / tau_c)`` is applied as
        its lower and upper triangles, each a first-order recursion along the grid; the random
        walk's min(t_i, t_j) as two cumulative sums.

        Parameters
        ----------
        t : array_like, (n,)
            Sample times, s.
        x : array_like, (n,) or (..., n)

        Returns
        -------
        numpy.ndarray
            Shaped like ``x``.

        Raises
        ------
        ValueError
            ``sd`` not set, or ``x`` of another length.

        Examples
        --------
        >>> import numpy as np
        >>> import gyrograv as gg
        >>> model, t = gg.NoiseModel("ar1", correlation_time=5.0, sd=1.0), np.arange(50.0)
        >>> x = np.sin(t)
        >>> bool(np.allclose(model.covariance_times(t, x), model.covariance(t) @ x))
        True
        """
        t = np.asarray(t, dtype=float)
        x = np.asarray(x, dtype=float)
        scale = self.sd * self.sd
        if self.kind == "white":
            return scale * x
        if self.kind == "rw+white":
            rel = t - t[0]
            below = np.cumsum(rel * x, axis=-1)                            # sum_{j <= i} r_j x_j
            above = np.sum(x, axis=-1, keepdims=True) - np.cumsum(x, axis=-1)  # sum_{j > i} x_j
            return scale * (x + self.ratio * (below + rel * above))
        g = np.exp(-np.diff(t) / self.correlation_time)
        lower = _first_order_recursion(g, g, x)                                   # sum_{j < i} K_ij x_j
        upper = _first_order_recursion(g[::-1], g[::-1], x[..., ::-1])[..., ::-1]  # sum_{j > i} K_ij x_j
        kernel = x + lower + upper
        return scale * (kernel if self.kind == "ar1" else x + self.ratio * kernel)

    def describe(self) -> str:
        """The model in words, for a result.

        Returns
        -------
        str

        Examples
        --------
        >>> import gyrograv as gg
        >>> gg.NoiseModel("ar1", correlation_time=5.0, sd=2 * gg.ARCSEC).describe()
        "AR(1) on the actual steps, correlation time 5 s, sd 2''"
        """
        def arcsec(x):
            return f"{x / ARCSEC:.3g}''"
        if self.kind == "white":
            return "white" + ("" if not math.isfinite(self.sd) else f", sd {arcsec(self.sd)}")
        if self.kind == "rw+white":
            text = "random walk (zero at the first sample) plus white noise"
            if math.isfinite(self.sd):
                text += (f": walk {arcsec(self.sd * math.sqrt(self.ratio))} per sqrt(s), white sd {arcsec(self.sd)}")
            return text
        text = f"AR(1) on the actual steps, correlation time {self.correlation_time:.3g} s"
        if self.kind == "ar1":
            return text + ("" if not math.isfinite(self.sd) else f", sd {arcsec(self.sd)}")
        text = "AR(1) plus white noise: the AR(1) part" + text[len("AR(1)"):]
        if math.isfinite(self.sd):
            text += f", AR(1) sd {arcsec(self.sd * math.sqrt(self.ratio))}, white sd {arcsec(self.sd)}"
        return text


WHITE = NoiseModel()
"""White noise."""


def _first_order_recursion(g, h, y):
    """a_0 = 0, a_{k+1} = g_k a_k + h_k y_k along the last axis of y, without a Python loop over samples
    (for :meth:`NoiseModel.covariance_times`).

    Within a block the recursion is a_j = G_j (a_b + sum_{i<j} h_i y_i / G_{i+1}) with G the running
    product of g from the block's start b; a block ends before G falls below e^-500, so nothing
    overflows, and each block carries its last value into the next.
    """
    n = y.shape[-1]
    a = np.zeros(y.shape)
    logg = np.log(np.maximum(g, 1e-200))
    C = np.concatenate([[0.0], np.cumsum(logg)])  # C[j] = sum_{i<j} log g_i
    b = 0
    carry = np.zeros(y.shape[:-1])
    while b < n - 1:
        e = int(np.searchsorted(-C, -C[b] + 500.0, side="right"))  # first j with C[j] < C[b] - 500
        e = max(min(e - 1, n - 1), b + 1)
        L = C[b:e + 1] - C[b]                                      # log G over the block, L[0] = 0
        terms = h[b:e] * y[..., b:e] * np.exp(-L[1:])
        a[..., b + 1:e + 1] = np.exp(L[1:]) * (carry[..., None] + np.cumsum(terms, axis=-1))
        carry = a[..., e]
        b = e
    return a


def _filter(model, t):
    """(whiten, log_s): the whitening map and the log innovation variances (unit scale) of a model on t."""
    n = t.size
    steps = np.diff(t)
    if model.kind == "white":
        return (lambda x: np.asarray(x, dtype=float)), np.zeros(n)
    if model.kind == "rw+white":
        phi = np.ones(n - 1)
        increment = model.ratio * steps         # walk variance added over each step, in white-variance units
        p0 = 0.0                                 # the walk starts at zero at the first sample
    else:
        phi = np.exp(-steps / model.correlation_time)
        one_minus = np.maximum(-np.expm1(-2.0 * steps / model.correlation_time), 1e-300)
        increment = model.ratio * one_minus
        p0 = model.ratio
    if model.kind == "ar1":
        scale = 1.0 / np.sqrt(one_minus)

        def whiten(x):
            x = np.asarray(x, dtype=float)
            out = np.empty(x.shape)
            out[..., 0] = x[..., 0]
            out[..., 1:] = (x[..., 1:] - phi * x[..., :-1]) * scale
            return out

        return whiten, np.concatenate([[0.0], np.log(one_minus)])
    # a latent first-order process plus unit white noise, whitened through a banded Cholesky factor
    return _banded_whitener(phi, increment, p0)


def _banded_whitener(phi, increment, p0):
    """(whiten, log_s) of a latent first-order process observed in unit white noise, in LAPACK at O(n).

    The latent x_k = phi_k x_{k-1} + u_k (var u_k = ``increment[k-1]``, var x_0 = ``p0``) plus white
    noise v_k of unit variance. Differencing, z = B e with z_0 = e_0 and z_k = e_k - phi_k e_{k-1},
    makes the covariance tridiagonal: T = B Sigma B^T = diag(p0, increment) + B B^T, where B B^T has
    1, then 1 + phi_k^2, on its diagonal and -phi_k beside it. The banded Cholesky factor
    T = L L^T (LAPACK pbtrf) gives the whitening map W = L^-1 B, lower triangular with a positive
    diagonal and W^T W = Sigma^-1: the unique such factor, and so the innovations of the scalar
    Kalman filter (s_k = L_kk^2), applied as one banded triangular solve (LAPACK tbtrs) to every
    column at once. log det Sigma = log det T = sum log s_k, since det B = 1.
    """
    n = phi.size + 1
    ab = np.empty((2, n))                      # lower banded storage: the diagonal, then the subdiagonal
    ab[0, 0] = p0 + 1.0
    ab[0, 1:] = increment + 1.0 + phi * phi
    ab[1, :-1] = -phi
    ab[1, -1] = 0.0
    factor, info = _lapack.dpbtrf(ab, lower=1)
    if info != 0:  # T is positive definite by construction; only a non-finite model gets here
        raise ValueError(f"the noise model's covariance is not positive definite (LAPACK pbtrf info {info})")

    def whiten(x):
        x = np.asarray(x, dtype=float)
        if x.ndim == 0 or x.shape[-1] != n:
            raise ValueError(f"the whitening map is for records of {n} samples along the last axis, got shape {x.shape}")
        cols = x.reshape(-1, n)
        z = np.empty((n, cols.shape[0]), order="F")
        z[0] = cols[:, 0]
        z[1:] = (cols[:, 1:] - phi * cols[:, :-1]).T
        w, info = _lapack.dtbtrs(factor, z, uplo="L", overwrite_b=1)
        if info != 0:
            raise ValueError(f"the noise model's whitening failed (LAPACK tbtrs info {info})")
        return w.T.reshape(x.shape)

    return whiten, 2.0 * np.log(factor[0])


def loglikelihood(residuals, t, model: NoiseModel, design=None) -> float:
    """Profile log-likelihood of a noise model for ``residuals`` at times ``t``, up to a constant.

    The scale is profiled out. With ``design`` (the n x p Jacobian of the fitted model) it is the
    restricted (REML) likelihood: the whitened residuals are first projected off the whitened
    design, so that they are the generalised least-squares residuals under this model, and
    -(1/2) log det(J_w^T J_w) is added. Residuals are orthogonal to the model's columns, which
    removes part of the noise's slow wander; plain ML then finds the correlation too short and
    the standard error too small, and REML corrects that to first order.

    Parameters
    ----------
    residuals : array_like, (n,)
        Radians.
    t : array_like, (n,)
        Their times, s.
    model : NoiseModel
    design : array_like, (n, p), optional
        The fitted model's Jacobian, for the restricted likelihood.

    Returns
    -------
    float

    Examples
    --------
    White residuals are likelier under the white model than under a long correlation:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> from gyrograv.recordings.noise import loglikelihood
    >>> t = np.arange(500.0)
    >>> r = np.random.default_rng(0).normal(0.0, 1e-6, 500)
    >>> bool(loglikelihood(r, t, gg.NoiseModel("white")) > loglikelihood(r, t, gg.NoiseModel("ar1", correlation_time=20.0)))
    True
    """
    return _Likelihood(residuals, t, design)(model.kind, model.correlation_time, model.ratio)


def bic(residuals, t, model: NoiseModel, signal_parameters: int = 0) -> float:
    """The Bayesian information criterion of a fit's residuals under a noise model, -2 l + k log n: l the profile
    log-likelihood of :func:`loglikelihood` (the scale profiled out), k the fit's ``signal_parameters`` and the
    model's own (:attr:`NoiseModel.parameter_count`), n the number of residuals. Lower is better; it weighs
    signal and noise models together (:mod:`gyrograv.recordings.selection`).

    Parameters
    ----------
    residuals : array_like, (n,)
        A fit's residuals, radians.
    t : array_like, (n,)
        Their times, s.
    model : NoiseModel
    signal_parameters : int
        The parameters the fit estimated.

    Returns
    -------
    float

    Examples
    --------
    >>> import math, numpy as np
    >>> import gyrograv as gg
    >>> from gyrograv.recordings.noise import bic, loglikelihood
    >>> t = np.arange(500.0)
    >>> r = np.random.default_rng(0).normal(0.0, 1e-6, 500)
    >>> model = gg.NoiseModel("ar1", correlation_time=20.0)
    >>> bic(r, t, model, 3) == -2 * loglikelihood(r, t, model) + (3 + 1) * math.log(500)
    True
    """
    k = signal_parameters + model.parameter_count
    return -2.0 * loglikelihood(residuals, t, model) + k * math.log(np.size(residuals))


def criteria(residuals, whitened, t, model: NoiseModel, signal_parameters: int) -> tuple[float, float]:
    """The two numbers a fit's candidate model is weighed by, in one call: the BIC of its ``residuals`` under
    ``model`` with ``signal_parameters`` (:func:`bic`), and the Ljung-Box p-value of the residuals ``whitened``
    under that model (:func:`whiteness`). For a kernel whose inputs are checked (the selection's candidates).

    Parameters
    ----------
    residuals, whitened : numpy.ndarray, (n,)
        A fit's residuals, and the same whitened under ``model``.
    t : numpy.ndarray, (n,)
        Their times, s.
    model : NoiseModel
    signal_parameters : int

    Returns
    -------
    (float, float)
        (BIC, p-value).

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.recordings.noise import WHITE, bic, criteria, whiteness
    >>> t = np.arange(500.0)
    >>> r = np.random.default_rng(0).normal(0.0, 1e-6, 500)
    >>> criteria(r, r, t, WHITE, 3) == (bic(r, t, WHITE, 3), whiteness(r)["whiteness_p_value"])
    True
    """
    return bic(residuals, t, model, signal_parameters), whiteness(whitened)["whiteness_p_value"]


class _Likelihood:
    """:func:`loglikelihood` of one record's residuals (and design) as a function of the noise
    parameters, for the searches of :func:`estimate_noise`, which evaluate it a hundred times.

    What does not depend on the noise parameters is done once: the design's columns and the
    residuals stacked as the rows of one (p + 1, n) array X, their first differences (the random
    walk's differencing, phi = 1), the steps, and whether they are all equal. An evaluation then
    whitens X in one pass and forms the Gram matrix G = X_w X_w^T, with the residuals last. Under
    the covariance Sigma, G = X Sigma^-1 X^T, and for the two-component models it is Z T^-1 Z^T
    with Z = B X^T the differenced columns and T the tridiagonal covariance of
    :func:`_banded_whitener`, solved by LAPACK's tridiagonal LDL^T (pttrf/pttrs; D holds the
    innovation variances s_k, so log det Sigma = sum log D_k). The Cholesky factor of G, its
    columns scaled to unit length as :func:`loglikelihood` did with J_w, holds everything the
    restricted likelihood needs: its leading p x p block is the factor of J_w^T J_w, and its last
    pivot squared is the GLS residual sum of squares w^T w - y^T y. No NoiseModel is built per
    evaluation (nor validated), and no whitening closure.

    Each value is kept (``_values``, by kind and parameters): Nelder-Mead's trials beyond the
    clamps of :func:`_fit_ar1_white` land on one clamped model again, and :func:`_cached_likelihood`
    hands the same object to the searches of one record's residuals when they run again (the
    default route tries the one-component models, then all four, on the same residuals; then the
    walk alone). A kept value is the value the evaluation gives, to the bit.

    The tests hold every evaluation to the dense Gaussian formulas (tests/test_noise.py).
    """

    def __init__(self, residuals, t, design=None):
        e = np.asarray(residuals, dtype=float)
        t = np.asarray(t, dtype=float)
        n = e.size
        J = None if design is None else np.asarray(design, dtype=float)
        p = 0 if J is None else J.shape[1]
        X = np.empty((p + 1, n))
        if p:
            X[:p] = J.T
        X[p] = e
        self.X, self.n, self.p = X, n, p
        self.steps = np.diff(t)
        # equal steps (a uniform grid): phi and the innovation terms are one number each
        self.step = float(self.steps[0]) if n > 1 and bool(np.all(self.steps == self.steps[0])) else None
        self._differences = None
        self._moments = None
        self._Z = np.empty((p + 1, n))
        self._values = {}

    def _uniform_ar1(self, tau):
        """(G, half log det Sigma) of the AR(1) on equal steps h, from moments made once.

        With a = 1 - phi = -expm1(-h / tau), the whitened rows are (D + a X_0) / sqrt(1 - phi^2),
        D = X_1 - X_0 the differenced columns and X_0, X_1 the columns without their last and first
        sample, so that G = x_0 x_0^T + (D D^T + a (D X_0^T + X_0 D^T) + a^2 X_0 X_0^T) / (1 - phi^2):
        three p + 1 square matrices, made on the first evaluation, replace an (p + 1, n) pass per
        trial. The terms do not cancel (D and a X_0 would have to be opposite to many digits, a
        column decaying as the noise does to the bit), so G keeps the direct product's accuracy; the
        tests hold it to the dense formulas.
        """
        if self._moments is None:
            X = self.X
            D = np.diff(X, axis=1)
            X0 = X[:, :-1]
            cross = D @ X0.T
            self._moments = (np.outer(X[:, 0], X[:, 0]), D @ D.T, cross + cross.T, X0 @ X0.T)
        first, DD, DX, XX = self._moments
        a = -math.expm1(-self.step / tau)
        one_minus = max(-math.expm1(-2.0 * self.step / tau), 1e-300)
        G = first + (DD + a * DX + (a * a) * XX) * (1.0 / one_minus)
        return G, 0.5 * (self.n - 1) * math.log(one_minus)

    def __call__(self, kind, correlation_time=0.0, ratio=0.0) -> float:
        key = (kind, correlation_time, ratio)
        value = self._values.get(key)
        if value is None:
            value = self._values[key] = self._evaluate(kind, correlation_time, ratio)
        return value

    def _ar1_terms(self, tau):
        """phi_k and 1 - phi_k^2 (floored at 1e-300) of the AR(1) on the steps, as in :func:`_filter`."""
        h = self.steps if self.step is None else self.step
        if self.step is None:
            phi = np.exp(-h / tau)
            one_minus = np.maximum(-np.expm1(-2.0 * h / tau), 1e-300)
        else:
            phi = math.exp(-h / tau)
            one_minus = max(-math.expm1(-2.0 * h / tau), 1e-300)
        return phi, one_minus

    def _evaluate(self, kind, correlation_time, ratio) -> float:
        if kind == "white":
            G, half_logdet = self.X @ self.X.T, 0.0
        elif kind == "ar1":
            G, half_logdet = self._gram_ar1(correlation_time)
        elif kind in ("rw+white", "ar1+white"):
            G, half_logdet = self._gram_two_component(kind, correlation_time, ratio)
        else:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        return self._profile(G, half_logdet)

    def _gram_ar1(self, correlation_time):
        """The whitened Gram matrix of [design; residuals] under AR(1) noise, and half its log-determinant."""
        if not (correlation_time > 0 and math.isfinite(correlation_time)):
            v.positive_finite(correlation_time, "correlation_time")
        if self.step is not None:
            return self._uniform_ar1(correlation_time)
        X = self.X
        phi, one_minus = self._ar1_terms(correlation_time)
        Xw = self._Z
        Xw[:, 0] = X[:, 0]
        np.multiply(phi, X[:, :-1], out=Xw[:, 1:])
        np.subtract(X[:, 1:], Xw[:, 1:], out=Xw[:, 1:])
        Xw[:, 1:] *= 1.0 / np.sqrt(one_minus)
        return Xw @ Xw.T, 0.5 * float(np.sum(np.log(one_minus)))

    def _gram_two_component(self, kind, correlation_time, ratio):
        """The Gram matrix under the random walk or AR(1) plus white noise (a tridiagonal T, LAPACK pttrf/pttrs)."""
        if not (ratio > 0 and math.isfinite(ratio)):
            v.positive_finite(ratio, "ratio")
        X, n = self.X, self.n
        Z = self._Z
        Z[:, 0] = X[:, 0]
        d = np.empty(n)
        if kind == "rw+white":
            if self._differences is None:
                self._differences = np.diff(X, axis=1)
            Z[:, 1:] = self._differences
            d[0] = 1.0                                    # p0 = 0: the walk starts at zero
            d[1:] = ratio * self.steps + 2.0              # increment + 1 + phi^2, phi = 1
            off = np.full(n - 1, -1.0)
        else:
            if not (correlation_time > 0 and math.isfinite(correlation_time)):
                v.positive_finite(correlation_time, "correlation_time")
            phi, one_minus = self._ar1_terms(correlation_time)
            np.multiply(phi, X[:, :-1], out=Z[:, 1:])
            np.subtract(X[:, 1:], Z[:, 1:], out=Z[:, 1:])
            d[0] = ratio + 1.0                            # p0 = ratio: the stationary AR(1) part
            d[1:] = ratio * one_minus + 1.0 + phi * phi
            off = np.broadcast_to(-phi, (n - 1,)).copy() if self.step is not None else -phi
        dd, ee, info = _lapack.dpttrf(d, off)
        if info != 0:  # T is positive definite by construction; only a non-finite model gets here
            raise ValueError(f"the noise model's covariance is not positive definite (LAPACK pttrf info {info})")
        S, info = _lapack.dpttrs(dd, ee, Z.T)             # T^-1 Z^T, (n, p + 1)
        if info != 0:
            raise ValueError(f"the noise model's whitening failed (LAPACK pttrs info {info})")
        return Z @ S, 0.5 * float(np.sum(np.log(dd)))

    def _profile(self, G, half_logdet) -> float:
        """The profile (restricted, with a design) log-likelihood from the whitened Gram matrix."""
        n, p = self.n, self.p
        ww = float(G[p, p])
        if p == 0:
            return -0.5 * n * math.log(ww / n) - half_logdet
        scale = np.sqrt(np.diagonal(G)[:p].copy())
        scale[scale == 0] = 1.0
        full = np.append(scale, 1.0)
        c, info = _lapack.dpotrf(G / np.outer(full, full), lower=1)
        if 0 < info <= p:
            raise np.linalg.LinAlgError("Matrix is not positive definite")  # the design is singular
        diag = np.diagonal(c)
        rss = max(float(diag[p]) ** 2 if info == 0 else 0.0, 1e-300 * ww)
        logdet_J = 2.0 * float(np.sum(np.log(diag[:p]))) + 2.0 * float(np.sum(np.log(scale)))
        return -0.5 * (n - p) * math.log(rss / (n - p)) - half_logdet - 0.5 * logdet_J


_CACHE_SIZE = 4
_cache: dict = {}


def _cached_likelihood(e, t, design) -> _Likelihood:
    """The :class:`_Likelihood` of these residuals, times and design: one kept from a recent call
    with the same arrays (to the bit), else a new one. The last :data:`_CACHE_SIZE` are kept (about
    a third of a megabyte each at 1500 samples)."""
    e = np.ascontiguousarray(e, dtype=float)
    t = np.ascontiguousarray(t, dtype=float)
    design = None if design is None else np.ascontiguousarray(design, dtype=float)
    key = (e.shape, e.tobytes(), t.tobytes(), None if design is None else (design.shape, design.tobytes()))
    like = _cache.pop(key, None)
    if like is None:
        like = _Likelihood(e, t, design)
        while len(_cache) >= _CACHE_SIZE:
            _cache.pop(next(iter(_cache)))
    _cache[key] = like  # most recent last
    return like


def _fit_ar1(e, t, design, lo, hi, like=None):
    like = _Likelihood(e, t, design) if like is None else like
    best = minimize_scalar(lambda u: -like("ar1", math.exp(u)), bounds=(lo, hi),
                           method="bounded", options={"xatol": 1e-2})
    return NoiseModel._trusted("ar1", math.exp(best.x)), -float(best.fun)


def _fit_ar1_white(e, t, design, lo, hi, start_tau, like=None):
    """AR(1) plus white noise by restricted likelihood over (log tau_c, log ratio), Nelder-Mead.

    It starts from the AR(1) fit's correlation time and from the variance split that the lag-1
    differences suggest (their variance is about twice the white part's when tau_c spans
    several steps); only if that search runs to the longest correlation time is it started again
    from there, and the better end point kept.
    """
    from scipy.optimize import minimize

    like = _Likelihood(e, t, design) if like is None else like

    def cost(u):
        tau, rho = math.exp(min(max(u[0], lo), hi)), math.exp(min(max(u[1], -12.0), 12.0))
        return -like("ar1+white", tau, rho)

    white = 0.5 * float(np.mean(np.diff(e) ** 2))
    total = float(np.mean(e * e))
    ratio0 = max(total / max(white, 1e-300) - 1.0, 1e-3)
    best = None
    for u0 in ([math.log(max(start_tau, 2.0 * float(np.median(np.diff(t))))), math.log(ratio0)], [hi - 1.0, -3.0]):
        # 5 % in tau_c and in the ratio moves a standard error by about 2 %; the log-likelihood to 0.05
        r = minimize(cost, u0, method="Nelder-Mead", options={"xatol": 5e-2, "fatol": 5e-2, "maxiter": 200})
        if best is None or r.fun < best.fun:
            best = r
        if hi - best.x[0] > 0.5:  # not run to the longest correlation time: the first start suffices
            break
    tau, rho = math.exp(min(max(best.x[0], lo), hi)), math.exp(min(max(best.x[1], -12.0), 12.0))
    return NoiseModel._trusted("ar1+white", tau, rho), -float(best.fun)


def _fit_rw_white(e, t, design, like=None):
    span = float(t[-1] - t[0])
    lo, hi = math.log(1e-8 / span), math.log(1e4 / float(np.diff(t).min()))
    like = _cached_likelihood(e, t, design) if like is None else like
    best = minimize_scalar(lambda u: -like("rw+white", 0.0, math.exp(u)),
                           bounds=(lo, hi), method="bounded", options={"xatol": 1e-2})
    return NoiseModel._trusted("rw+white", 0.0, math.exp(best.x)), -float(best.fun)


def estimate_noise(residuals, t, *, dof: int | None = None, design=None, kinds=KINDS) -> tuple[NoiseModel, dict]:
    """Choose a noise model for ``residuals`` at times ``t`` (s) and estimate it (module docstring).

    The models in ``kinds`` are tried simplest first; a richer one replaces the current choice
    when it lowers the BIC (2 delta-loglik > log n per extra parameter). The two-component
    models are tried, both, only when the one-component choice's whitened residuals fail the
    Ljung-Box test at level :data:`ESCALATE_ALPHA` ("ar1+white" costs a two-parameter search). Correlation times are searched
    between a tenth of the shortest step and ten record lengths, by restricted likelihood when
    ``design`` (the fitted model's n x p Jacobian) is given. ``dof`` (default n) divides the
    whitened sum of squares for the scale. Returns the model and the evidence (log-likelihoods,
    BIC values).

    Parameters
    ----------
    residuals : array_like, (n,)
        Radians.
    t : array_like, (n,)
        Their times, s.
    dof : int, optional
        Degrees of freedom for the scale (default n).
    design : array_like, (n, p), optional
        The fitted model's Jacobian.
    kinds : tuple of str
        The models tried, of ``KINDS``.

    Returns
    -------
    tuple
        (NoiseModel, dict of the evidence: ``"loglik"``, ``"bic"``, ``"chosen"``).

    Raises
    ------
    ValueError
        Residuals or times that are not finite or not of one length, or an unknown kind.

    Examples
    --------
    AR(1) noise with a correlation of 0.9 per second (a correlation time of 9.5 s):

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> rng = np.random.default_rng(0)
    >>> e = np.zeros(2000)
    >>> for i in range(1, 2000):
    ...     e[i] = 0.9 * e[i - 1] + 1e-6 * rng.normal()
    >>> model, evidence = gg.estimate_noise(e, np.arange(2000.0))
    >>> model.kind, 5 < model.correlation_time < 15
    ('ar1', True)
    """
    e = v.checked_record(residuals, "residuals")
    if e.ndim != 1:
        raise ValueError(f"residuals must be one record of shape (n,), got shape {e.shape}")
    if float(np.max(np.abs(e))) > MAX_RESIDUAL:
        raise ValueError(f"residuals reach {float(np.max(np.abs(e))):.3g}, beyond {MAX_RESIDUAL:g}, where their sums of "
                         "squares overflow: scale them (and the noise model's sd) yourself")
    n = e.size
    t = v.times(t, n)
    dof = n if dof is None else v.integer(dof, "dof", 1, n)
    if isinstance(kinds, str) or not isinstance(kinds, (tuple, list)) or not kinds \
            or not all(isinstance(k, str) and k in KINDS for k in kinds):
        raise ValueError(f"noise kinds must be a non-empty tuple of names among {KINDS}, got {kinds!r:.80}")
    if design is not None:
        design = v.real_array(design, "design", "an (n, p) array of real numbers (the fitted model's Jacobian)")
        if design.ndim != 2 or design.shape[0] != n or not 0 < design.shape[1] < n or not np.all(np.isfinite(design)):
            raise ValueError(f"design must be a finite ({n}, p) array with 0 < p < {n}, got shape {design.shape}")
    model, evidence = estimate_noise_checked(e, t, dof=dof, design=design, kinds=tuple(kinds))
    del evidence["whitener"]
    return model, evidence


def estimate_noise_checked(e: np.ndarray, t: np.ndarray, *, dof: int, design=None, kinds=KINDS) -> tuple[NoiseModel, dict]:
    """:func:`estimate_noise` on inputs its caller has checked (a fit's residuals of a checked record, its
    Jacobian, valid kinds): the same model and evidence, with nothing checked again.

    Parameters
    ----------
    e, t : numpy.ndarray, (n,)
        The residuals and their times, s.
    dof : int
        Divides the whitened sum of squares for the scale.
    design : numpy.ndarray, (n, p), optional
        The fitted model's Jacobian (restricted likelihood).
    kinds : tuple of str
        The models to choose among.

    Returns
    -------
    NoiseModel, dict
        As :func:`estimate_noise`, the dict with the chosen model's whitening map on ``t`` too (``"whitener"``,
        what :meth:`NoiseModel.whitener` gives; None for white noise), which its caller's refit under the model uses.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.recordings.noise import estimate_noise, estimate_noise_checked
    >>> t = np.arange(500.0)
    >>> e = np.random.default_rng(3).normal(0.0, 1e-5, t.size)
    >>> estimate_noise_checked(e, t, dof=500)[0] == estimate_noise(e, t)[0]
    True
    """
    n = e.size
    lo, hi = math.log(0.1 * float(np.diff(t).min())), math.log(10.0 * float(t[-1] - t[0]))
    like = _cached_likelihood(e, t, design)  # the searches below evaluate it about a hundred times
    ll = {"white": like("white")}
    models = {"white": WHITE}
    if "ar1" in kinds:
        models["ar1"], ll["ar1"] = _fit_ar1(e, t, design, lo, hi, like)
    bic = {k: -2.0 * ll[k] + _EXTRA_PARAMETERS[k] * math.log(n) for k in ll}
    candidates = [k for k in ll if k in kinds] or ["white"]
    chosen = min(candidates, key=lambda k: bic[k])
    forced = tuple(kinds) if len(kinds) == 1 else None

    def still_correlated(kind):
        return ljung_box(_filter(models[kind], t)[0](e), min(20, max(1, n // 5))) < ESCALATE_ALPHA

    # the two-component models only when the one-component choice leaves the residuals correlated;
    # then both, since a random walk from zero and a decaying transient on AR(1) noise look alike
    # at the start of a record, and the criterion decides
    if forced or still_correlated(chosen):
        if "rw+white" in kinds:
            models["rw+white"], ll["rw+white"] = _fit_rw_white(e, t, design, like)
        if "ar1+white" in kinds:
            start = models["ar1"].correlation_time if "ar1" in models else math.exp(0.5 * (lo + hi))
            models["ar1+white"], ll["ar1+white"] = _fit_ar1_white(e, t, design, lo, hi, start, like)
        for kind in ("rw+white", "ar1+white"):
            if kind in ll:
                bic[kind] = -2.0 * ll[kind] + _EXTRA_PARAMETERS[kind] * math.log(n)
        chosen = forced[0] if forced else min(bic, key=bic.get)
        if not forced and chosen == "rw+white" and "ar1+white" in bic and bic["ar1+white"] - bic["rw+white"] < WALK_EVIDENCE:
            chosen = min((k for k in bic if k != "rw+white"), key=bic.get)
    model = models[chosen]
    whiten = _filter(model, t)[0]
    w = whiten(e)
    model = NoiseModel._trusted(model.kind, model.correlation_time, model.ratio, math.sqrt(float(w @ w) / dof))
    evidence = {"loglik": ll, "bic": bic, "chosen": chosen, "whitener": None if chosen == "white" else whiten}
    return model, evidence


MAX_RESIDUAL = 1e150
"""Largest |residual| :func:`estimate_noise` takes: beyond it a sum of n squares can overflow."""

ESCALATE_ALPHA = 0.01
"""Ljung-Box level below which :func:`estimate_noise` tries the two-component models."""

WALK_EVIDENCE = 6.0
"""BIC margin by which the random walk must beat AR(1) plus white noise to be chosen: 'strong'
evidence on the scale of Kass & Raftery (1995). The two are often nearly tied on a few periods of
record, and they define R differently (the walk's zero at the first sample, against the mean
level of a stationary process): a settling transient on AR(1) noise is then easily read as the
first steps of a walk, and R as the transient's starting level (chapter 7 measures both cases)."""


def ljung_box(x, lags: int) -> float:
    """p-value of the Ljung-Box test that ``x`` is white, over ``lags`` lags (small p: not white).

    Parameters
    ----------
    x : array_like, (n,)
    lags : int
        >= 1.

    Returns
    -------
    float

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.recordings.noise import ljung_box
    >>> x = np.random.default_rng(0).normal(size=2000)
    >>> bool(ljung_box(x, 20) > 0.05), bool(ljung_box(np.cumsum(x), 20) < 1e-6)
    (True, True)
    """
    x = np.asarray(x, dtype=float) - np.mean(x)
    n = x.size
    lags = int(min(lags, n - 2))
    denom = float(x @ x)
    if lags < 1 or denom == 0.0:
        return math.nan
    r = np.array([float(x[k:] @ x[:-k]) / denom for k in range(1, lags + 1)])
    q = n * (n + 2) * float(np.sum(r * r / (n - np.arange(1, lags + 1))))
    return float(chdtrc(lags, q))


LOW_FREQUENCY_ORDERS = (1, 2, 3, 4, 6, 8, 12)
"""The lowest Fourier frequencies (k / n cycles per sample, k = 1..K) whose summed power
:func:`low_frequency_p` tests, for each K here."""


def low_frequency_p(x) -> float:
    """p-value of the test that ``x`` (whitened residuals) has no more power at the record's
    longest time scales than white noise: small p says it has.

    For white x of variance s^2 the periodogram ordinates I_k = |sum_j x_j e^(-2 pi i jk/n)|^2 / n,
    k = 1..n/2-1, are independent, each s^2 times an exponential variable of mean 1, so
    S_K = sum_{k<=K} I_k / s^2 is Gamma(K, 1) and P(Gamma(K) >= S_K) is exact to O(1/n). Noise
    with more power at long scales than its model allows (1/f-like noise, a wander of the zero
    slower than the record) lifts the first few ordinates; the test takes the smallest of these
    p-values over K in :data:`LOW_FREQUENCY_ORDERS`, times their number (Bonferroni: the level
    holds for any correlation between them). The Ljung-Box test over 20 lags hardly sees a
    correlation that spans hundreds of samples; this one is made for it. Residuals of a fit are
    orthogonal to the fitted constant, drift and transient, whose power sits at the lowest
    frequencies, so under the model the test is conservative (chapter 7 measures its false-alarm
    rate).

    Parameters
    ----------
    x : array_like, (n,)
        Whitened residuals (non-finite entries are dropped); at least 4 x 12 of them.

    Returns
    -------
    float
        The p-value, in [0, 1]; NaN for fewer than 48 samples or a constant ``x``.

    Examples
    --------
    White noise, and the same with a slow random walk added:

    >>> import numpy as np
    >>> from gyrograv.recordings.noise import low_frequency_p
    >>> rng = np.random.default_rng(6)
    >>> x = rng.normal(size=1471)
    >>> low_frequency_p(x) > 0.1, low_frequency_p(x + np.cumsum(0.1 * rng.normal(size=1471))) < 0.01
    (True, True)
    """
    from scipy.special import gammaincc

    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    n = x.size
    kmax = max(LOW_FREQUENCY_ORDERS)
    if n < 4 * kmax:
        return math.nan
    c = x - x.mean()
    s2 = float(c @ c) / n
    if not s2 > 0.0:
        return math.nan
    power = np.abs(np.fft.rfft(c)[1:kmax + 1]) ** 2 / (n * s2)
    cumulative = np.cumsum(power)
    p = min(float(gammaincc(K, cumulative[K - 1])) for K in LOW_FREQUENCY_ORDERS)
    return min(1.0, len(LOW_FREQUENCY_ORDERS) * p)


def whiteness(residuals) -> dict:
    """Residual diagnostics: RMS, lag-1 autocorrelation and the Ljung-Box p-value over 20 lags (or n/5).

    Parameters
    ----------
    residuals : array_like, (n,)

    Returns
    -------
    dict
        ``"rms"``, ``"lag1_autocorrelation"``, ``"whiteness_p_value"``.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.recordings.noise import whiteness
    >>> d = whiteness(np.random.default_rng(0).normal(size=2000))
    >>> sorted(d), abs(d["lag1_autocorrelation"]) < 0.1
    (['lag1_autocorrelation', 'rms', 'whiteness_p_value'], True)
    """
    e = np.asarray(residuals, dtype=float)
    c = e - e.mean()
    denom = float(c @ c)
    lag1 = float(c[1:] @ c[:-1]) / denom if denom > 0 else math.nan
    return {"rms": float(np.sqrt(np.mean(e * e))), "lag1_autocorrelation": lag1,
            "whiteness_p_value": ljung_box(e, min(20, max(1, e.size // 5)))}


def hac_standard_error(whitened_residuals, whitened_design, *, column: int = 0, lags: int | None = None) -> float:
    """A heteroscedasticity- and autocorrelation-consistent (HAC, Newey-West) standard error of one
    parameter of a generalised least-squares fit, from its whitened residuals and design.

    If the noise model is right the whitened residuals w are white and the model's standard error
    sigma sqrt([(J_w^T J_w)^-1]_cc) holds. If it is not (1/f-like noise, a slow wander the four
    models do not describe), w keeps a correlation, and the estimate x_c = g^T w (g = J_w
    (J_w^T J_w)^-1 e_c, applied to the whitened data) has the variance
    sum_k sum_l g_k g_l E[w_k w_l]. Newey-West's estimate of it, with Bartlett weights
    1 - h/(L+1) over lags h <= L, is

        V = sum_h (1 - abs(h)/(L+1)) sum_k u_k u_{k+h},     u_k = g_k w_k,

    a sandwich that is consistent for any short-memory correlation left in w, and non-negative.
    ``lags`` L defaults to ceil(2 sqrt(n)): wider than the textbook n^(1/4) rule, because the
    correlation the models miss is the slow kind (with 1/f noise the residual correlation decays
    slowly, and a short window leaves the error bar too small; chapter 7 measures the coverage).

    Parameters
    ----------
    whitened_residuals : array_like, (n,)
    whitened_design : array_like, (n, p)
    column : int
        The parameter (0: R).
    lags : int, optional
        The Bartlett window L >= 0.

    Returns
    -------
    float
        The HAC standard error, in the units of the residuals over those of the column.

    Examples
    --------
    For white residuals and a mean, it is near sigma / sqrt(n):

    >>> import numpy as np
    >>> from gyrograv.recordings.noise import hac_standard_error
    >>> w = np.random.default_rng(0).normal(size=2000)
    >>> se = hac_standard_error(w, np.ones((2000, 1)))
    >>> bool(0.7 < se * np.sqrt(2000) < 1.3)
    True
    """
    w = np.asarray(whitened_residuals, dtype=float)
    J = np.asarray(whitened_design, dtype=float)
    n = w.size
    if J.ndim != 2 or J.shape[0] != n:
        raise ValueError(f"whitened_design must have shape (n, p) with n = {n}, got {J.shape}")
    L = int(math.ceil(2.0 * math.sqrt(n))) if lags is None else int(lags)
    if L < 0:
        raise ValueError(f"lags must be >= 0, got {lags!r}")
    L = min(L, n - 1)
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    Js = J / scale
    e = np.zeros(J.shape[1])
    e[column] = 1.0
    g = Js @ np.linalg.solve(Js.T @ Js, e) / scale[column]
    u = g * w
    var = float(u @ u)
    for h in range(1, L + 1):
        var += 2.0 * (1.0 - h / (L + 1.0)) * float(u[h:] @ u[:-h])
    return math.sqrt(max(var, 0.0))
