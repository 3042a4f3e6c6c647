"""The lost error analysis: first-order estimation errors from five sources, (9)-(13) of the paper.

The paper expands the true motion about the frequency the estimator uses (its (9)), substitutes
into the functional (5) and solves the resulting normal equations by Cramer's rule; its (11)-(13),
the error Delta R of each source, did not survive. We derive them again
(:func:`gyrograv.symbolic.first_order_perturbations` and
:func:`gyrograv.symbolic.error_right_hand_sides`):

=================== ======================================================= ==================
source              perturbation e(t) of the signal, first order             parameters
=================== ======================================================= ==================
nonlinearity        (A^3/192) sin 3(omega t + beta)                         A, beta
damping             -xi t A sin(omega t + beta)                             xi
nonisochronism      -(omega A^2/16) t A cos(omega t + beta)                 A
frequency_mismatch  Delta_omega t A cos(omega t + beta)                     d_omega
disturbance         D exp(-t/tau)  (exact: the signal is linear in D)       D, tau
=================== ======================================================= ==================

with omega the frequency the estimator uses and Delta_omega = omega_true - omega. The error of
the LSQ state [R, Ac, As] is c^-1 f with c the normal matrix (6) and f = [sum e, sum e sin(gamma k),
sum e cos(gamma k)], every sum in closed form (sums of k^m w^k), as the paper's (8). Like the
cofactor route, the closed forms are evaluated in multiple precision, raising it until two
evaluations agree, so the cancellation of the closed forms does no harm.

The last section weighs the record length against the sizes of damping and mismatch (the paper's
"at least 3 T0"): :func:`summed_error` for a scenario's record, :func:`whole_period_error` (what
whole periods leave) and :func:`crossing_scale` (where two record lengths trade places).

Units: radians, seconds, rad/s, 1/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache, cache
from types import MappingProxyType

import mpmath
import numpy as np
import sympy as sp

from .. import _validation as v
from ..model import symbolic as S
from .._precision import EPS, until_double_accurate
from .cofactor import cramer, normal_matrix
from .lsq import check_gamma, fit_lsq
from ..model.motion import exponential_disturbance

__all__ = [
    "SOURCES",
    "error_terms",
    "error_states",
    "perturbations",
    "projected_error_states_by_length",
    "projected_error_states",
    "disturbance_error_states",
    "ErrorStateMap",
    "error_state_map",
    "one_source_check",
    "summed_error",
    "whole_period_error",
    "with_damping_and_mismatch_scaled",
    "crossing_scale",
]

SOURCES = S.SOURCES

_START_DPS = 30
_MAX_DPS = 960

def _parameters(n, dt, omega, A, beta, xi, d_omega, D, tau):
    n = v.sample_count(n, "n")
    dt = v.positive_finite(dt, "dt")
    omega = v.positive_finite(omega, "omega")
    gamma = check_gamma(n, dt, omega)
    A = v.nonnegative_finite(A, "A")
    if not A < math.pi:
        raise ValueError(f"A must be an amplitude below pi rad (a swing about north), got A={A!r}")
    beta = v.finite_real(beta, "beta")
    xi = v.nonnegative_finite(xi, "xi")
    if xi >= omega:
        raise ValueError(f"xi must be < omega for an oscillation (the error terms assume one), got xi={xi!r}, omega={omega!r}")
    d_omega = v.finite_real(d_omega, "d_omega")
    if not abs(d_omega) < omega:
        raise ValueError(f"d_omega must be a frequency mismatch smaller than the told frequency, |d_omega| < omega = "
                         f"{omega!r} rad/s (the true frequency omega + d_omega is positive, and the terms are first "
                         f"order in d_omega), got d_omega={d_omega!r}")
    D = v.angle(D, "D")
    tau = v.time_constant(tau, "tau")
    return n, dt, gamma, dict(A=A, beta=beta, xi=xi, d_omega=d_omega, D=D, tau=tau)


@cache
def _rhs_functions():
    s, e = S.symbols(), S.error_symbols()
    args = (s.n, s.gamma, s.A, s.beta, s.xi, e["dt"], e["d_omega"], e["D"], e["tau"])
    # one function per source for its three sums, their common subexpressions (the same sines, cosines and
    # powers of w) evaluated once: the same closed forms at 2.3x the speed, equal to the working precision
    return {name: sp.lambdify(args, list(exprs), "mpmath", cse=True)
            for name, exprs in S.error_right_hand_sides().items()}


@cache
def _perturbation_functions():
    s, e = S.symbols(), S.error_symbols()
    _, terms = S.first_order_perturbations()
    args = (s.k, s.gamma, s.A, s.beta, s.xi, e["dt"], e["d_omega"], e["D"], e["tau"])
    return {name: sp.lambdify(args, expr, "numpy") for name, expr in terms.items()}


def _state_errors(n, dt, gamma, p, dps):
    """c^-1 f for every source, all in mpmath at dps digits, rounded to double at the end."""
    with mpmath.workdps(dps):
        inverse, _ = cramer(normal_matrix(n, gamma, dps))
        mp = mpmath.mpf
        args = (n, mp(gamma), mp(p["A"]), mp(p["beta"]), mp(p["xi"]), mp(dt), mp(p["d_omega"]), mp(p["D"]))
        out = {}
        for name, sums in _rhs_functions().items():
            if name == "disturbance" and (p["D"] == 0.0 or math.isinf(p["tau"])):
                # A constant offset D is absorbed by R exactly; D = 0 is no disturbance.
                out[name] = np.array([p["D"], 0.0, 0.0])
                continue
            f = [mpmath.re(value) for value in sums(*args, mp(p["tau"]))]
            out[name] = np.array([float(mpmath.fsum(inverse[j][i] * f[i] for i in range(3))) for j in range(3)])
        return out


def error_states(n: int, dt: float, omega: float, *, A: float, beta: float, xi: float = 0.0,
                 d_omega: float = 0.0, D: float = 0.0, tau: float = math.inf) -> dict:
    """First-order errors [Delta R, Delta Ac, Delta Ac] of the LSQ estimate from each source.

    Parameters
    ----------
    n, dt : int, float
        Number of samples and sampling step (s) of the record, t_i = (i-1) dt.
    omega : float
        Frequency the estimator uses, rad/s.
    A, beta : float
        Amplitude (rad) and phase (rad) of the precession oscillation.
    xi : float
        Damping parameter, 1/s (>= 0).
    d_omega : float
        Frequency mismatch omega_true - omega, rad/s, ``abs(d_omega) < omega``.
    D, tau : float
        Exponential disturbance D exp(-t/tau): D in rad (``abs(D) <= 1e100``), tau in s (> 0; ``math.inf`` for none).

    Returns
    -------
    dict
        Keys as :data:`SOURCES`; each an array [Delta R, Delta Ac, Delta As] in radians.

    Raises
    ------
    ValueError
        Arguments out of range (the message names the argument), or omega dt a multiple of pi.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.errors import error_states
    >>> states = error_states(301, 1.0, 2 * np.pi / 100, A=0.02, beta=0.6, xi=1e-4)
    >>> np.round(states["damping"] / gg.ARCSEC, 2)
    array([  5.39, -49.22, -32.29])
    """
    n, dt, gamma, p = _parameters(n, dt, omega, A, beta, xi, d_omega, D, tau)
    return _error_states(n, dt, gamma, p)


def _error_states(n, dt, gamma, p) -> dict:
    """:func:`error_states` on checked parameters (those of :func:`_parameters`)."""
    return until_double_accurate(
        lambda dps: _state_errors(n, dt, gamma, p, dps),
        agree=lambda a, b: all(np.all(np.abs(b[k] - a[k]) <= 4 * EPS * np.max(np.abs(b[k]))) for k in b),
        start_dps=_START_DPS, max_dps=_MAX_DPS,
        failure=f"the closed-form error terms cannot be evaluated accurately at n={n}, gamma={gamma!r}",
    )


def error_terms(n: int, dt: float, omega: float, *, A: float, beta: float, xi: float = 0.0,
                d_omega: float = 0.0, D: float = 0.0, tau: float = math.inf) -> dict:
    """First-order error Delta R of the LSQ estimate of R from each of the five sources (the lost (11)-(13)).

    Same parameters as :func:`error_states`. Returns a dict with exactly the keys
    ``"nonlinearity"``, ``"damping"``, ``"nonisochronism"``, ``"frequency_mismatch"``,
    ``"disturbance"``, each a float in radians. To first order the error of R-hat on a signal
    with all sources present is the sum of the five.

    Parameters
    ----------
    n, dt, omega, A, beta, xi, d_omega, D, tau
        As :func:`error_states`.

    Returns
    -------
    dict
        Source -> Delta R, radians.

    Raises
    ------
    ValueError
        As :func:`error_states`.

    Examples
    --------
    Three 100 s periods, a swing of 0.02 rad, damping 1e-4 1/s and the frequency 1e-5 rad/s off:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> terms = gg.error_terms(301, 1.0, 2 * np.pi / 100, A=0.02, beta=0.6, xi=1e-4, d_omega=1e-5)
    >>> {name: round(dR / gg.ARCSEC, 2) + 0.0 for name, dR in terms.items()}
    {'nonlinearity': 0.0, 'damping': 5.39, 'nonisochronism': -0.06, 'frequency_mismatch': 0.37, 'disturbance': 0.0}
    """
    checked = _parameters(n, dt, omega, A, beta, xi, d_omega, D, tau)
    try:
        states = _error_states(*checked)
    except ZeroDivisionError:  # the normal matrix is singular even in multiple precision
        raise ValueError(f"the normal matrix of (6) is numerically singular at n = {n!r}, gamma = omega*dt = "
                         f"{omega * dt!r}: the record covers too small a fraction of a period") from None
    return {name: float(states[name][0]) for name in SOURCES}


def perturbations(n: int, dt: float, omega: float, *, A: float, beta: float, xi: float = 0.0,
                  d_omega: float = 0.0, D: float = 0.0, tau: float = math.inf) -> dict:
    """The first-order perturbation e_j(t_i) of the signal from each source, as arrays of shape (n,).

    ``beta`` may be an array of shape (m,), giving arrays of shape (m, n).

    Parameters
    ----------
    n, dt, omega, A, beta, xi, d_omega, D, tau
        As :func:`error_states`.

    Returns
    -------
    dict
        Source -> numpy.ndarray of shape (n,) or (m, n), radians.

    Raises
    ------
    ValueError
        As :func:`error_states`.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.errors import perturbations
    >>> e = perturbations(301, 1.0, 2 * np.pi / 100, A=0.02, beta=0.6, xi=1e-4)
    >>> e["damping"].shape, perturbations(301, 1.0, 0.0628, A=0.02, beta=np.zeros(4))["damping"].shape
    ((301,), (4, 301))
    """
    beta_arr = np.asarray(beta, dtype=float)
    _, _, gamma, p = _parameters(n, dt, omega, A, float(beta_arr.flat[0]) if beta_arr.size else 0.0, xi, d_omega, D, tau)
    if not np.all(np.isfinite(beta_arr)):
        raise ValueError("beta must be finite")
    k = np.arange(n, dtype=float)
    b = beta_arr[..., None] if beta_arr.ndim else beta_arr
    out = {}
    for name, fn in _perturbation_functions().items():
        if name == "disturbance" and math.isinf(p["tau"]):
            value = np.full(n, p["D"])
        else:
            value = fn(k, gamma, p["A"], b, p["xi"], dt, p["d_omega"], p["D"], p["tau"])
        out[name] = np.broadcast_to(value, np.broadcast_shapes(np.shape(b), (n,))).astype(float)
    return out


def _wanted_sources(sources) -> tuple:
    """The sources a ``sources=`` argument names (None: all of :data:`SOURCES`), checked."""
    if sources is None:
        return tuple(SOURCES)
    wanted = (sources,) if isinstance(sources, str) else tuple(sources)
    unknown = [name for name in wanted if name not in SOURCES]
    if unknown or not wanted:
        raise ValueError(f"sources must be names of {tuple(SOURCES)}, got {sources!r}")
    return wanted


def projected_error_states(n: int, dt: float, omega: float, *, sources=None, **parameters) -> dict:
    """The same errors by direct numerical projection: (H^T H)^-1 H^T applied to each perturbation.

    An independent route to :func:`error_states` (no closed forms): the perturbations are
    sampled and fitted by :func:`gyrograv.fit_lsq`. ``beta`` may be an array (vectorised), so
    this is also the fast route for maps. Returns arrays of shape (3,) or (m, 3).

    Parameters
    ----------
    n, dt, omega
        As :func:`error_states`.
    sources : sequence of str, optional
        Only these sources (names of :data:`SOURCES`), each fitted as it would be among all of
        them; default every source. A sweep that needs one source pays for one fit, not five.
    **parameters
        A, beta, xi, d_omega, D, tau as :func:`error_states`.

    Returns
    -------
    dict
        Source -> numpy.ndarray, (3,) or (m, 3), radians.

    Raises
    ------
    ValueError
        As :func:`error_states`, or a source that is not one of :data:`SOURCES`.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.errors import error_states, projected_error_states
    >>> closed, projected = error_states(301, 1.0, 2 * np.pi / 100, A=0.02, beta=0.6, xi=1e-4), projected_error_states(301, 1.0, 2 * np.pi / 100, A=0.02, beta=0.6, xi=1e-4)
    >>> bool(np.allclose(closed["damping"], projected["damping"], rtol=1e-8))
    True
    """
    wanted = _wanted_sources(sources)
    out = {}
    for name, e in perturbations(n, dt, omega, **parameters).items():
        if name in wanted:
            out[name] = fit_lsq(e, dt, omega).state
    return out


def projected_error_states_by_length(n_values, dt: float, omega: float, *, sources=None, **parameters) -> dict:
    """:func:`projected_error_states` for many record lengths at once: each source's state error for each n.

    The perturbations e_j(t_i) do not depend on the record's length, so they are sampled once on the
    longest record and each length is fitted on its first n samples (:func:`gyrograv.fit_lsq`), which is
    what :func:`projected_error_states` computes per length (tested equal to the last bit). Chapter 3's
    phase map is one call.

    Parameters
    ----------
    n_values : sequence of int
        The record lengths, samples.
    dt, omega, sources, **parameters
        As :func:`projected_error_states` (``beta`` may be an array).

    Returns
    -------
    dict
        Source -> numpy.ndarray, (len(n_values), 3) or (len(n_values), m, 3), radians.

    Raises
    ------
    ValueError
        No lengths, a length that is no sample count, or as :func:`projected_error_states`.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.errors import projected_error_states, projected_error_states_by_length
    >>> w = 2 * np.pi / 100
    >>> by_n = projected_error_states_by_length([151, 301], 1.0, w, A=0.02, beta=0.6, xi=1e-4)
    >>> by_n["damping"].shape
    (2, 3)
    >>> bool(np.array_equal(by_n["damping"][1], projected_error_states(301, 1.0, w, A=0.02, beta=0.6, xi=1e-4)["damping"]))
    True
    """
    if isinstance(n_values, (str, bytes)) or np.ndim(n_values) != 1 or len(n_values) == 0:
        raise ValueError(f"n_values must be a non-empty sequence of sample counts, got {n_values!r:.80}")
    lengths = [v.sample_count(n, "n") for n in n_values]
    wanted = _wanted_sources(sources)
    longest = perturbations(max(lengths), dt, omega, **parameters)
    return {name: np.array([fit_lsq(e[..., :n], dt, omega).state for n in lengths])
            for name, e in longest.items() if name in wanted}


def disturbance_error_states(n_values, dt: float, omega: float, *, D: float, taus) -> np.ndarray:
    """The disturbance's state error [Delta R, Delta Ac, Delta As] for many record lengths and time constants.

    The same projection as :func:`projected_error_states` with ``sources=("disturbance",)``, one
    (n, tau) at a time (tested equal to it): for each n the perturbations D exp(-t/tau) of every tau
    are one batch, fitted by one :func:`gyrograv.fit_lsq`, so a sweep pays for one least-squares
    operator per record length instead of one call per (n, tau). The disturbance is free of A and
    beta, and exactly linear in D.

    Parameters
    ----------
    n_values : sequence of int
        Record lengths, samples (each >= 3).
    dt, omega : float
        Sampling step (s) and the estimator's frequency (rad/s), as :func:`error_states`.
    D : float
        Size of the disturbance, rad.
    taus : sequence of float
        Its time constants, s (each as :func:`error_states` takes ``tau``).

    Returns
    -------
    numpy.ndarray, (len(taus), len(n_values), 3)
        Radians.

    Raises
    ------
    ValueError
        As :func:`error_states`, for any n or tau.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.errors import disturbance_error_states, projected_error_states
    >>> w = 2 * np.pi / 100
    >>> sweep = disturbance_error_states([150, 301], 1.0, w, D=1e-4, taus=[20.0, 50.0])
    >>> one = projected_error_states(301, 1.0, w, A=0.0, beta=0.0, D=1e-4, tau=50.0, sources=("disturbance",))
    >>> sweep.shape, bool(np.allclose(sweep[1, 1], one["disturbance"], rtol=1e-12, atol=1e-20))
    ((2, 2, 3), True)
    """
    n_values = [v.sample_count(n, "n") for n in np.atleast_1d(n_values)]
    taus = np.array([v.time_constant(t, "taus") for t in np.atleast_1d(taus)], dtype=float)
    if not taus.size:
        raise ValueError("taus must hold at least one time constant")
    disturbance = _perturbation_functions()["disturbance"]
    out = np.empty((taus.size, len(n_values), 3))
    for i, n in enumerate(n_values):
        _, _, gamma, p = _parameters(n, dt, omega, 0.0, 0.0, 0.0, 0.0, D, float(taus[0]))
        k = np.arange(n, dtype=float)
        batch = np.broadcast_to(disturbance(k, gamma, 0.0, 0.0, 0.0, dt, 0.0, p["D"], taus[:, None]),
                                (taus.size, n)).astype(float)
        out[:, i] = fit_lsq(batch, dt, omega).state
    return out


@dataclass(frozen=True, eq=False)
class ErrorStateMap:
    """The first-order state errors of every source as a function of (A, beta), for one (n, dt, omega, ...).

    The perturbations are linear in (Ac, As) for damping and frequency mismatch, A^2 times
    linear in (Ac, As) for nonisochronism, A^3 times linear in (cos 3 beta, sin 3 beta) for the
    nonlinearity, and free of (A, beta) for the disturbance (table above). So three closed-form
    evaluations (A = 1 and beta = 0, pi/2, pi/6) give the errors at every (A, beta): a batch of
    m records costs O(m) after them. Built by :func:`error_state_map`; equal to
    :func:`error_states` to rounding (tested).

    Attributes
    ----------
    n, dt, omega : int, float, float
        The record the map is for: samples, sampling step (s) and the estimator's frequency
        (rad/s), as :func:`error_state_map` was given them.
    at_beta_0 : mapping
        :func:`error_states` at A = 1, beta = 0, every source: the errors per unit Ac of damping,
        frequency mismatch and (per unit A^2 Ac) nonisochronism, per unit A^3 cos 3 beta of the
        nonlinearity, and the disturbance's own.
    per_unit_As : mapping
        Damping, nonisochronism and frequency mismatch only: their errors per unit As = A sin beta
        (nonisochronism's per unit A^2 As): the evaluation at beta = pi/2 less its part along Ac
        (cos(pi/2) is 6e-17 in double precision, not 0). Formerly ``at_beta_90``.
    per_unit_sin3beta : mapping
        The nonlinearity only: its errors per unit A^3 sin 3 beta, from the evaluation at beta = pi/6
        less its part along cos 3 beta. Formerly ``at_beta_30``.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.errors import error_state_map, error_states
    >>> errors_at = error_state_map(301, 1.0, 2 * np.pi / 100, xi=1e-4)
    >>> bool(np.allclose(errors_at(0.02, 0.6)["damping"], error_states(301, 1.0, 2 * np.pi / 100, A=0.02, beta=0.6, xi=1e-4)["damping"], rtol=1e-8))
    True
    """

    n: int
    dt: float
    omega: float
    at_beta_0: MappingProxyType
    per_unit_As: MappingProxyType
    per_unit_sin3beta: MappingProxyType

    def __call__(self, A, beta) -> dict:
        """Errors [Delta R, Delta Ac, Delta As] of each source: arrays of shape (3,) or (m, 3)."""
        A = np.asarray(A, dtype=float)
        beta = np.asarray(beta, dtype=float)
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(beta))) or np.any(A < 0):
            raise ValueError("A must be finite and >= 0 and beta finite")
        A, beta = np.broadcast_arrays(A, beta)
        Ac, As = (A * np.cos(beta))[..., None], (A * np.sin(beta))[..., None]
        c3, s3 = np.cos(3 * beta)[..., None], np.sin(3 * beta)[..., None]
        A = A[..., None]
        z, q, s = self.at_beta_0, self.per_unit_As, self.per_unit_sin3beta
        linear = {name: Ac * z[name] + As * q[name] for name in _LINEAR_SOURCES}
        return {
            "nonlinearity": A**3 * (c3 * z["nonlinearity"] + s3 * s["nonlinearity"]),
            "damping": linear["damping"],
            "nonisochronism": A**2 * linear["nonisochronism"],
            "frequency_mismatch": linear["frequency_mismatch"],
            "disturbance": np.broadcast_to(z["disturbance"], Ac.shape[:-1] + (3,)).copy(),
        }


_LINEAR_SOURCES = ("damping", "nonisochronism", "frequency_mismatch")  # linear in (Ac, As), up to A^2


def error_state_map(n: int, dt: float, omega: float, *, xi: float = 0.0, d_omega: float = 0.0,
                    D: float = 0.0, tau: float = math.inf) -> ErrorStateMap:
    """The map (A, beta) -> first-order state errors of every source (see :class:`ErrorStateMap`).

    Validates as :func:`error_states`. The last 64 maps are memoised; they are immutable
    (read-only arrays in read-only mappings), so the memo changes only the cost of a repeat.

    Parameters
    ----------
    n, dt, omega, xi, d_omega, D, tau
        As :func:`error_states`.

    Returns
    -------
    ErrorStateMap

    Raises
    ------
    ValueError
        As :func:`error_states`.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.errors import error_state_map
    >>> errors_at = error_state_map(301, 1.0, 2 * np.pi / 100, xi=1e-4)
    >>> errors_at([0.01, 0.02], [0.0, 0.6])["damping"].shape
    (2, 3)
    """
    n, dt, gamma, p = _parameters(n, dt, omega, 0.0, 0.0, xi, d_omega, D, tau)
    return _error_state_map(n, dt, float(omega), gamma, p["xi"], p["d_omega"], p["D"], p["tau"])


@lru_cache(maxsize=64)
def _error_state_map(n, dt, omega, gamma, xi, d_omega, D, tau) -> ErrorStateMap:
    at = {}
    for beta in (0.0, math.pi / 2, math.pi / 6):
        at[beta] = _error_states(n, dt, gamma, dict(A=1.0, beta=beta, xi=xi, d_omega=d_omega, D=D, tau=tau))
    zero = at[0.0]
    # cos(pi/2) and cos(3 pi/6) are 6e-17, not 0, in double precision: remove that part exactly.
    # The angle that multiplies (Ac, As) is beta for the linear terms and 3 beta for the nonlinearity.
    per_unit_As = {name: (at[math.pi / 2][name] - math.cos(math.pi / 2) * zero[name]) / math.sin(math.pi / 2)
                   for name in _LINEAR_SOURCES}
    angle = 3 * (math.pi / 6)
    per_unit_sin3beta = {"nonlinearity": (at[math.pi / 6]["nonlinearity"] - math.cos(angle) * zero["nonlinearity"])
                         / math.sin(angle)}
    for states in (zero, per_unit_As, per_unit_sin3beta):
        for array in states.values():
            array.flags.writeable = False
    return ErrorStateMap(n=n, dt=dt, omega=omega, at_beta_0=MappingProxyType(zero),
                         per_unit_As=MappingProxyType(per_unit_As),
                         per_unit_sin3beta=MappingProxyType(per_unit_sin3beta))


def one_source_check(source: str, size: float, *, scenario, observation_periods: float) -> tuple[float, float]:
    """Delta R of one error source: (first-order closed form, measured on a simulated record).

    The record is simulated noise-free from equation (1) with only ``source`` switched on, at
    strength ``size``, and fitted by LSQ; the measured error is R-hat - R. What "only" means:

    - ``"damping"``: linear pendulum, xi = size, fitted at the damped frequency sqrt(omega0^2 - xi^2);
    - ``"frequency_mismatch"``: linear pendulum, fitted at omega0 - size (size = Delta omega);
    - ``"nonlinearity"``: the full pendulum with amplitude ``size``, fitted at its exact
      frequency, so that the third harmonic is the only mismatch;
    - ``"nonisochronism"``: a linear oscillator at the Lindstedt frequency p of amplitude
      ``size``, fitted at omega0 (the frequency shift alone, without the harmonic);
    - ``"disturbance"``: linear pendulum plus D exp(-t/tau) with D = size and the scenario's tau.

    Other parameters (T0, beta, dt, R) come from ``scenario``; for the two nonlinear sources the
    amplitude and phase of the Lindstedt form are matched to the simulation's initial conditions.

    Parameters
    ----------
    source : str
        One of :data:`SOURCES`.
    size : float
        Its strength (xi in 1/s, Delta omega in rad/s, the amplitude in rad, D in rad).
    scenario : Scenario
        Everything else of the record.
    observation_periods : float
        The record's length in periods.

    Returns
    -------
    tuple of float
        (closed form, measured), radians.

    Raises
    ------
    ValueError
        An unknown source or arguments out of range.

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.errors import one_source_check
    >>> predicted, measured = one_source_check("damping", 1e-4, scenario=gg.NOMINAL, observation_periods=1.0)
    >>> abs(measured - predicted) < 0.05 * abs(predicted)
    True
    """
    from ..model.motion import simulate
    from ..model.pendulum import exact_frequency, lindstedt_frequency, match_initial_conditions, turning_amplitude

    if source not in SOURCES:
        raise ValueError(f"unknown error source {source!r}; allowed: {list(SOURCES)}")
    size = v.finite_real(size, "size")
    sc = scenario
    t = sc.times(observation_periods)
    n, dt, w0, A, beta = len(t), sc.sampling_step, sc.omega0, sc.amplitude, sc.phase
    base = dict(R=sc.R, beta=beta, omega0=w0)
    if source == "damping":
        omega = math.sqrt(w0**2 - size**2)
        psi = simulate(t, A=A, xi=size, nonlinear=False, **base)
        analytic = error_terms(n, dt, omega, A=A, beta=beta, xi=size)[source]
    elif source == "frequency_mismatch":
        omega = w0 - size
        psi = simulate(t, A=A, nonlinear=False, **base)
        analytic = error_terms(n, dt, omega, A=A, beta=beta, d_omega=size)[source]
    elif source == "nonlinearity":
        omega = exact_frequency(turning_amplitude(size, beta, w0), w0)
        psi = simulate(t, A=size, nonlinear=True, **base)
        A0, b0 = match_initial_conditions(size, beta, w0)
        analytic = error_terms(n, dt, omega, A=A0, beta=b0)[source]
    elif source == "nonisochronism":
        omega = w0
        psi = simulate(t, A=size, nonlinear=False, **dict(base, omega0=lindstedt_frequency(size, w0)))
        analytic = error_terms(n, dt, omega, A=size, beta=beta)[source]
    else:
        omega = w0
        psi = simulate(t, A=A, nonlinear=False, disturbance=exponential_disturbance(size, sc.disturbance_tau), **base)
        analytic = error_terms(n, dt, omega, A=A, beta=beta, D=size, tau=sc.disturbance_tau)[source]
    return analytic, fit_lsq(psi, dt, omega).R - sc.R


# --- record length against the sizes of damping and mismatch (the paper's "at least 3 T0") ------


def summed_error(scenario, observation_periods: float) -> float:
    """First-order error of R-hat summed over the five sources, for a record of a scenario, rad (signed).

    The record is ``scenario.times(observation_periods)``, fitted at the frequency the scenario's
    estimator uses (``scenario.omega_used``), with the scenario's A, beta, xi, Delta omega, D and
    tau. The terms come by the projection route (:func:`projected_error_states`: equal to the
    closed forms of :func:`error_terms` to 1e-10, and fast enough to scan with).

    Parameters
    ----------
    scenario : Scenario
    observation_periods : float
        The record's length in periods.

    Returns
    -------
    float
        Radians.

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.errors import summed_error
    >>> round(summed_error(gg.NOMINAL, 3.0) / gg.ARCSEC, 2)
    12.08
    """
    sc = scenario
    states = projected_error_states(sc.n_samples(observation_periods), sc.sampling_step, sc.omega_used,
                                    A=sc.amplitude, beta=sc.phase, xi=sc.damping, d_omega=sc.frequency_mismatch,
                                    D=sc.disturbance_D, tau=sc.disturbance_tau)
    return float(sum(state[0] for state in states.values()))


def whole_period_error(A: float, omega: float, xi: float = 0.0, d_omega: float = 0.0) -> float:
    """Largest error of R-hat from damping and frequency mismatch over the initial phase, on whole periods, rad.

    Over a whole number of periods the constant is orthogonal to sin and cos, so Delta R is the
    mean of the two ramps -xi t A sin(omega t + beta) and Delta_omega t A cos(omega t + beta):
    A (xi cos beta + Delta_omega sin beta) / omega, the same for every number of periods. Its
    largest magnitude over beta is (A / omega) sqrt(xi^2 + Delta_omega^2). Exact in continuous
    time; for sampled records, counted in periods of omega0 rather than of omega, approximate
    (tested against the closed forms).

    Parameters
    ----------
    A : float
        Amplitude, rad.
    omega : float
        Frequency, rad/s.
    xi : float
        Damping, 1/s.
    d_omega : float
        Frequency mismatch, rad/s.

    Returns
    -------
    float
        Radians, >= 0.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.errors import whole_period_error
    >>> round(whole_period_error(0.02, 2 * np.pi / 100, xi=1e-4) / gg.ARCSEC, 2)
    6.57
    """
    A = v.nonnegative_finite(A, "A")
    omega = v.positive_finite(omega, "omega")
    xi = v.nonnegative_finite(xi, "xi")
    if xi >= omega:
        raise ValueError(f"xi must be < omega for an oscillation (the error terms assume one), got xi={xi!r}, omega={omega!r}")
    d_omega = v.finite_real(d_omega, "d_omega")
    return A / omega * math.hypot(xi, d_omega)


def with_damping_and_mismatch_scaled(scenario, scale: float):
    """The scenario with its damping xi and frequency mismatch Delta omega both multiplied by ``scale`` (>= 0).

    ``scale = 0`` is the paper's working assumptions (no damping, the frequency known: the
    estimator then uses omega0); the other three sources are left as the scenario has them.

    Parameters
    ----------
    scenario : Scenario
    scale : float
        >= 0.

    Returns
    -------
    Scenario

    Raises
    ------
    ValueError
        A negative ``scale``.

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.errors import with_damping_and_mismatch_scaled
    >>> paper = with_damping_and_mismatch_scaled(gg.NOMINAL, 0.0)
    >>> paper.damping, paper.omega_used == paper.omega0
    (0.0, True)
    """
    scale = v.nonnegative_finite(scale, "scale")
    return replace(scenario, damping=scale * scenario.damping, frequency_mismatch=scale * scenario.frequency_mismatch)


def crossing_scale(scenario, longer: float, shorter: float) -> float:
    """The factor s on damping and mismatch at which a record of ``longer`` periods stops beating one of ``shorter``.

    Solves abs(summed_error) (``longer`` periods) = abs(summed_error) (``shorter`` periods) for s in
    [0, 1] on :func:`with_damping_and_mismatch_scaled` (Brent's method). Raises ValueError
    unless the longer record has the smaller error at s = 0 and the larger at s = 1, so that
    the two lengths change places in between.

    Parameters
    ----------
    scenario : Scenario
    longer, shorter : float
        The two record lengths, in periods.

    Returns
    -------
    float
        s in [0, 1].

    Raises
    ------
    ValueError
        The two lengths do not change places in [0, 1].

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.errors import crossing_scale
    >>> round(crossing_scale(gg.NOMINAL, 3.0, 2.5), 3)
    0.037
    """
    longer = v.positive_finite(longer, "longer")
    shorter = v.positive_finite(shorter, "shorter")
    from scipy.optimize import brentq

    def excess(s):
        scaled = with_damping_and_mismatch_scaled(scenario, s)
        return abs(summed_error(scaled, longer)) - abs(summed_error(scaled, shorter))

    at_0, at_1 = excess(0.0), excess(1.0)
    if not (at_0 < 0.0 < at_1):
        raise ValueError(f"{longer:g} periods must beat {shorter:g} at s = 0 and lose at s = 1 "
                         f"(|error| differences {at_0:.3g} and {at_1:.3g} rad)")
    return float(brentq(excess, 0.0, 1.0, xtol=1e-12, rtol=1e-12))
