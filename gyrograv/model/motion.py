"""The observed motion of the sensing element: equations (1)-(3) of the paper.

The angle sensor reads

    psi(t) = R + delta(t) + phi(t)

where R is the angle between the sensor's zero and north (the quantity of
interest), delta(t) a distortion of the trajectory (the paper's "obstacle")
and phi(t) the precession angle, the solution of equation (1),

    phi'' + 2 xi phi' + omega0**2 sin(phi) = 0.

For small oscillations (sin phi ~ phi) the solution is equation (2),
phi(t) = A exp(-xi t) sin(omega t + beta) with omega = sqrt(omega0**2 - xi**2).

:func:`simulate` integrates (1) numerically (not (2)), so that the
nonlinearity, the damping and the amplitude dependence of the period are all
present in the simulated signal, as they are in an instrument.

The fitted signal, the one model every estimator, the Cramer-Rao bound and the command-line tool
share, is written here once: :func:`signal` evaluates it, :func:`signal_gradient`,
:func:`signal_hessian` and :func:`signal_jacobian` differentiate it in closed form, and
:func:`symbolic_signal` is the same signal in sympy (the independent route the tests hold the closed
forms to). The joint fit's signal adds a drift of the zero and the first-order Lindstedt terms of a
large swing (its third harmonic, and the phase :func:`chirp_phase` that its decaying amplitude bends):
:func:`joint_signal` evaluates it, and :func:`joint_signal_jacobian` gives it with its Jacobian in
one evaluation, what a fit needs at its solution.

Units: radians and seconds throughout.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cache

import numpy as np

from .. import _validation as v

__all__ = [
    "sample_times",
    "simulate",
    "signal",
    "signal_jacobian",
    "joint_signal",
    "joint_signal_jacobian",
    "JOINT_PARAMETERS",
    "chirp_phase",
    "symbolic_signal",
    "CASES",
    "case_name",
    "exponential_disturbance",
    "damped_frequency",
    "integrate_precession",
    "signal_gradient",
    "signal_hessian",
    "SIGNAL_PARAMETERS",
    "MAX_SIMULATED_PERIODS",
    "INTEGRATION_RTOL",
    "INTEGRATION_ATOL",
]

LINEAR_AMPLITUDE = 1e-8
"""Amplitudes (rad) below which :func:`simulate` returns the small-oscillation solution (2) itself:
the pendulum's nonlinearity there is below double precision."""

MAX_SIMULATED_PERIODS = 1000
"""Most periods of oscillation :func:`simulate` integrates (two or three seconds of work at the
tolerances below; 1000 periods of 420 s are five days); more is almost always a unit mistake
(t in ms, omega0 in rad/ms)."""

INTEGRATION_RTOL = 1e-12
"""Relative tolerance of the ODE integrator used by :func:`simulate`."""

INTEGRATION_ATOL = 1e-15
"""Absolute tolerance (radians) of the ODE integrator used by :func:`simulate`.

With these tolerances the global error of phi over 20 periods is about
1e-11 of the amplitude (7e-13 rad, 1.4e-7 arcsec, for a 3-degree swing),
far below every effect the book studies (the smallest, the third harmonic
of a 1-degree oscillation, is A**3/192 ~ 3e-8 rad). ``tests/test_model.py``
holds it below 1e-10 of the amplitude against the exact solution (2) of
the linear equation and against the conserved energy of the undamped
pendulum.
"""


def sample_times(n: int, dt: float) -> np.ndarray:
    """Sampling instants t_i = (i - 1) dt, i = 1..n (the paper's convention below (5)).

    Parameters
    ----------
    n : int
        Number of samples, >= 3 (model (4) has three unknowns).
    dt : float
        Sampling step Delta t in seconds, > 0.

    Returns
    -------
    numpy.ndarray
        Shape ``(n,)``, starting at 0.

    Examples
    --------
    >>> import gyrograv as gg
    >>> gg.sample_times(4, 0.5)
    array([0. , 0.5, 1. , 1.5])
    """
    n = v.sample_count(n, "n")
    dt = v.positive_finite(dt, "dt")
    if not math.isfinite((n - 1) * dt):
        raise ValueError(f"dt = {dt!r} makes the record's span, (n - 1) dt, overflow; dt must be a step in seconds")
    return np.arange(n, dtype=float) * dt


def damped_frequency(omega0: float, xi: float = 0.0) -> float:
    """Circular frequency of the damped oscillation, omega = sqrt(omega0**2 - xi**2) (below (2)).

    Raises ``ValueError`` unless 0 <= xi < omega0 (otherwise there is no oscillation).

    Parameters
    ----------
    omega0 : float
        Circular frequency of small undamped oscillations, rad/s, > 0.
    xi : float
        Damping parameter, 1/s, 0 <= xi < omega0.

    Returns
    -------
    float
        omega, rad/s.

    Raises
    ------
    ValueError
        omega0 not finite and positive, or xi not in [0, omega0).

    Examples
    --------
    >>> from gyrograv.model.motion import damped_frequency
    >>> round(damped_frequency(0.05, 0.03), 12)
    0.04
    """
    omega0 = v.positive_finite(omega0, "omega0")
    xi = v.nonnegative_finite(xi, "xi")
    if xi >= omega0:
        raise ValueError(
            f"xi must be < omega0 for the sensing element to oscillate "
            f"(xi >= omega0 is aperiodic motion); got xi={xi!r}, omega0={omega0!r}"
        )
    return float(np.sqrt((omega0 - xi) * (omega0 + xi)))


def exponential_disturbance(D: float, tau: float) -> Callable[[np.ndarray], np.ndarray]:
    """The paper's fifth error source: delta(t) = D exp(-t / tau).

    Parameters
    ----------
    D : float
        Magnitude at t = 0, radians (any sign).
    tau : float
        Time constant, seconds, > 0.

    Returns
    -------
    callable
        ``delta(t)`` accepting an array of times.

    Raises
    ------
    ValueError
        D not a finite real, or tau not finite and positive.

    Examples
    --------
    >>> import gyrograv as gg
    >>> delta = gg.exponential_disturbance(10 * gg.ARCSEC, tau=200.0)
    >>> [round(float(d / gg.ARCSEC), 3) for d in delta([0.0, 200.0])]
    [10.0, 3.679]
    """
    D = v.finite_real(D, "D")
    tau = v.positive_finite(tau, "tau")

    def delta(t):
        return D * np.exp(-np.asarray(t, dtype=float) / tau)

    delta.D = D
    delta.tau = tau
    delta.__doc__ = f"Exponential disturbance delta(t) = {D!r} * exp(-t / {tau!r})."
    return delta


SIGNAL_PARAMETERS = ("R", "Ac", "As", "omega", "xi", "D", "tau")
"""The parameters of the fitted signal

    s(t) = R + exp(-xi t) (Ac sin(omega t) + As cos(omega t)) + D exp(-t / tau),

in the order of :func:`signal_gradient` (Ac = A cos beta, As = A sin beta)."""


def signal(t, R, Ac, As, omega, xi=0.0, D=0.0, tau=math.inf) -> np.ndarray:
    """The fitted signal s(t) = R + exp(-xi t) (Ac sin(omega t) + As cos(omega t)) + D exp(-t / tau).

    The model of every estimator here (model (4) of the paper is xi = 0, D = 0; the joint fit's
    is the whole of it). ``t`` in seconds from the first sample; a ``tau`` of ``math.inf`` or a
    ``D`` of 0 is no disturbance. Parameters that are arrays of shape (m,) (a batch's estimates,
    one per record) give an array of shape (m, len(t)), one fitted curve per record. Nothing is
    validated: this is the inner loop of the fits.

    Parameters
    ----------
    t : array_like, (n,)
        Times from the first sample, s.
    R, Ac, As : float or array_like, (m,)
        Offset and the oscillation's sine and cosine components, rad.
    omega : float or array_like, (m,)
        Circular frequency, rad/s.
    xi : float or array_like, (m,)
        Damping, 1/s.
    D, tau : float or array_like, (m,)
        The disturbance's magnitude (rad) and time constant (s).

    Returns
    -------
    numpy.ndarray
        Shape (n,), or (m, n) for parameters of shape (m,).

    Examples
    --------
    >>> from gyrograv.model.motion import signal
    >>> signal([0.0, 1.0], R=1.0, Ac=0.0, As=2.0, omega=0.0)
    array([3., 3.])
    >>> signal([0.0], R=[0.0, 1.0], Ac=0.0, As=1.0, omega=1.0).shape
    (2, 1)
    """
    t = np.asarray(t, dtype=float)
    if not any(np.ndim(p) for p in (R, Ac, As, omega, xi, D, tau)):
        out = R + np.exp(-xi * t) * (Ac * np.sin(omega * t) + As * np.cos(omega * t))
        if D != 0.0 and math.isfinite(tau):
            out = out + D * np.exp(-t / tau)
        return out
    R, Ac, As, omega, xi, D, tau = (np.asarray(p, dtype=float)[..., None] for p in (R, Ac, As, omega, xi, D, tau))
    out = R + np.exp(-xi * t) * (Ac * np.sin(omega * t) + As * np.cos(omega * t))
    finite = np.isfinite(tau)
    settle = np.where(finite, np.exp(-t / np.where(finite, tau, 1.0)), 0.0)
    return out + np.where(D != 0.0, D, 0.0) * settle


def signal_gradient(t, R: float, Ac: float, As: float, omega: float, xi: float = 0.0, D: float = 0.0,
                    tau: float = 1.0) -> dict:
    """The derivatives of s(t) by each of :data:`SIGNAL_PARAMETERS`, at the times ``t``, in closed form.

    Returns a dict name -> array shaped like ``t``. Written out by hand so that a fit does not
    import sympy; ``tests/test_model.py`` holds it to sympy's derivatives of s taken symbolically.
    A ``tau`` of ``math.inf`` (no disturbance) gives zero columns for D and tau. Overflow of
    exp(-xi t) for a negative ``xi`` is left to the caller (it gives inf, not an exception).

    Parameters
    ----------
    t : array_like
        Times from the first sample, s.
    R, Ac, As, omega, xi, D, tau : float
        The point of :func:`signal` at which to differentiate.

    Returns
    -------
    dict
        Parameter name -> derivative, an array shaped like ``t``.

    Examples
    --------
    >>> from gyrograv.model.motion import signal_gradient
    >>> g = signal_gradient([0.0, 1.0], R=0.0, Ac=1.0, As=0.0, omega=0.5)
    >>> list(g)
    ['R', 'Ac', 'As', 'omega', 'xi', 'D', 'tau']
    >>> g["As"]
    array([1.        , 0.87758256])
    """
    t = np.asarray(t, dtype=float)
    with np.errstate(over="ignore"):
        decay = np.exp(-xi * t)
        sin, cos = np.sin(omega * t), np.cos(omega * t)
        settle = np.exp(-t / tau) if np.isfinite(tau) else np.zeros_like(t)
        oscillation = Ac * sin + As * cos
        return {"R": np.ones_like(t), "Ac": decay * sin, "As": decay * cos,
                "omega": t * decay * (Ac * cos - As * sin), "xi": -t * decay * oscillation,
                "D": settle, "tau": D * t / tau**2 * settle if np.isfinite(tau) else np.zeros_like(t)}


def signal_hessian(t, R: float, Ac: float, As: float, omega: float, xi: float = 0.0, D: float = 0.0,
                   tau: float = 1.0) -> dict:
    """The second derivatives of s(t) (:data:`SIGNAL_PARAMETERS`) that are not zero, in closed form.

    Returns a dict (name, name) -> array shaped like ``t``, each pair once, in the order of
    :data:`SIGNAL_PARAMETERS` (s is linear in R, Ac, As and D, so only pairs with omega, xi or tau
    appear). ``tests/test_model.py`` holds them to sympy's. A ``tau`` of ``math.inf`` leaves out the
    disturbance's pairs.

    Parameters
    ----------
    t : array_like
        Times from the first sample, s.
    R, Ac, As, omega, xi, D, tau : float
        The point of :func:`signal` at which to differentiate.

    Returns
    -------
    dict
        (name, name) -> second derivative, an array shaped like ``t``.

    Examples
    --------
    >>> from gyrograv.model.motion import signal_hessian
    >>> sorted(signal_hessian([0.0, 1.0], R=0.0, Ac=1.0, As=0.0, omega=0.5))[:3]
    [('Ac', 'omega'), ('Ac', 'xi'), ('As', 'omega')]
    """
    t = np.asarray(t, dtype=float)
    with np.errstate(over="ignore"):
        decay = np.exp(-xi * t)
        sin, cos = np.sin(omega * t), np.cos(omega * t)
        swing = Ac * sin + As * cos         # its omega-derivative over t is Ac cos - As sin
        turn = Ac * cos - As * sin
        tt = t * t
        out = {("Ac", "omega"): t * decay * cos, ("Ac", "xi"): -t * decay * sin,
               ("As", "omega"): -t * decay * sin, ("As", "xi"): -t * decay * cos,
               ("omega", "omega"): -tt * decay * swing, ("omega", "xi"): -tt * decay * turn,
               ("xi", "xi"): tt * decay * swing}
        if np.isfinite(tau):
            settle = np.exp(-t / tau)
            out[("D", "tau")] = t / tau**2 * settle
            out[("tau", "tau")] = D * (t * t / tau**4 - 2.0 * t / tau**3) * settle
    return out


CASES = {
    "frequency_known": ("R", "Ac", "As"),
    "frequency_unknown": ("R", "Ac", "As", "omega"),
    "frequency_and_damping_unknown": ("R", "Ac", "As", "omega", "xi"),
    "frequency_damping_disturbance_unknown": ("R", "Ac", "As", "omega", "xi", "D", "tau"),
}
"""What is unknown, by name: the parameters (of :data:`SIGNAL_PARAMETERS`) that a fit estimates, in
the order of the columns of :func:`signal_jacobian` (R first; the joint fit's covariance is over the
same order). ``"frequency_known"`` is the paper's setting (omega and xi told); the others add the
frequency, then the damping, then the disturbance D exp(-t / tau) to the unknowns."""

def case_name(case: str) -> str:
    """``case`` itself if it names a case of :data:`CASES`; raises ``ValueError`` listing the names otherwise.

    Parameters
    ----------
    case : str
        A key of :data:`CASES`.

    Returns
    -------
    str
        ``case``.

    Raises
    ------
    ValueError
        ``case`` is not a key of :data:`CASES`.

    Examples
    --------
    >>> from gyrograv.model.motion import case_name
    >>> case_name("frequency_known")
    'frequency_known'
    """
    if not isinstance(case, str) or case not in CASES:
        raise ValueError(f"case must be one of {list(CASES)}, got {case!r}")
    return case


def signal_jacobian(t, *, R: float, A: float, beta: float, omega: float, xi: float = 0.0,
                    D: float = 0.0, tau: float = math.inf, case: str = "frequency_known") -> np.ndarray:
    """J = ds/d theta at the samples t, shape (n, len(theta)), theta the unknowns of ``case`` (:data:`CASES`).

    The columns are :func:`signal_gradient`'s, in the order of ``CASES[case]``; Ac = A cos beta and
    As = A sin beta. The disturbance case needs a finite tau > 0.

    Parameters
    ----------
    t : array_like, (n,)
        Times from the first sample, s.
    R, A, beta, omega, xi, D, tau : float
        The point at which to differentiate (rad, rad, rad, rad/s, 1/s, rad, s).
    case : str
        Which parameters are unknown, a key of :data:`CASES`.

    Returns
    -------
    numpy.ndarray, (n, len(CASES[case]))

    Raises
    ------
    ValueError
        An unknown ``case``, or the disturbance case with a tau that is not finite and positive.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.model.motion import signal_jacobian
    >>> J = signal_jacobian(np.arange(5.0), R=0.0, A=0.01, beta=0.3, omega=0.1, case="frequency_unknown")
    >>> J.shape
    (5, 4)
    """
    case = case_name(case)
    t = np.asarray(t, dtype=float)
    Ac, As = A * math.cos(beta), A * math.sin(beta)
    if case == "frequency_damping_disturbance_unknown" and not (math.isfinite(tau) and tau > 0):
        raise ValueError(f"case {case!r} needs a finite disturbance time constant tau > 0, got {tau!r}")
    tau_eval = tau if math.isfinite(tau) else 1.0  # D = 0 then: the disturbance columns are not used
    gradient = signal_gradient(t, R, Ac, As, omega, xi, D, tau_eval)
    return np.column_stack([gradient[name] for name in CASES[case]]).astype(float)


def chirp_phase(t, c: float, xi_c: float):
    """delta(t) = c ((1 - e^{-2 xi_c t}) / (2 xi_c) - t), c t^2 xi_c to first order (0 where c is 0):
    the phase that a damped pendulum's amplitude-dependent frequency adds to a constant-frequency
    swing (see :func:`gyrograv.estimators.joint.fit_joint`'s ``chirp``).

    Parameters
    ----------
    t : array_like
        Times from the first sample, s.
    c : float
        Rate, rad/s (c = -omega0 A^2 / 16 for the pendulum).
    xi_c : float
        Damping of the amplitude, 1/s.

    Returns
    -------
    numpy.ndarray
        delta(t), radians, shaped like ``t``.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.model.motion import chirp_phase
    >>> [round(float(d), 6) + 0.0 for d in chirp_phase(np.array([0.0, 100.0]), -1e-3, 1e-3)]
    [0.0, 0.009365]
    """
    if c == 0.0:
        return 0.0
    t = np.asarray(t, dtype=float)
    if xi_c == 0.0:
        return np.zeros_like(t)
    return c * (-np.expm1(-2 * xi_c * t) / (2 * xi_c) - t)


def _harmonic(t, omega, xi, h3s, h3c, delta=0.0):
    """The third harmonic e^{-3 xi t} (h3s sin 3 theta + h3c cos 3 theta), theta = omega t + delta (0 when both are 0)."""
    if h3s == 0.0 and h3c == 0.0:
        return 0.0
    t = np.asarray(t, dtype=float)
    theta = omega * t + delta
    return np.exp(-3 * xi * t) * (h3s * np.sin(3 * theta) + h3c * np.cos(3 * theta))


JOINT_PARAMETERS = ("R", "Ac", "As", "omega", "xi", "D", "tau", "r", "r2", "r3", "H3s", "H3c")
"""The parameters of the joint fit's signal (:func:`joint_signal`): those of :data:`SIGNAL_PARAMETERS`,
the zero's drift rate r and its curvature's r2 and r3 (a zero R + r t + r2 t^2 + r3 t^3), and the third
harmonic's H3s and H3c, in the order of the joint fit's covariance."""


def joint_signal(t, R: float, A: float, beta: float, omega: float, xi: float = 0.0, D: float = 0.0,
                 tau: float = math.inf, *, r: float = 0.0, r2: float = 0.0, r3: float = 0.0, h3=(0.0, 0.0),
                 chirp=(0.0, 0.0)) -> np.ndarray:
    """The joint fit's signal: :func:`signal` with a drift of the zero r t (and a curving zero's r2 t^2 + r3 t^3),
    the pendulum's third harmonic
    e^{-3 xi t} (H3s sin 3 theta + H3c cos 3 theta), and the swing's phase theta = omega t + delta(t) bent by
    the chirp (c, xi_c) of :func:`chirp_phase` (the first-order Lindstedt solution of a large swing).

    Ac = A cos beta and As = A sin beta, as in :func:`signal_jacobian`. Nothing is validated (the
    fitted curve of :class:`gyrograv.estimators.joint.JointEstimate`, and its residuals in the fit).

    Parameters
    ----------
    t : numpy.ndarray
        Times from the first sample, s.
    R, A, beta, omega, xi, D, tau : float
        As :func:`signal`, with the oscillation's amplitude and phase (rad, rad).
    r : float
        The drift's rate, rad/s.
    r2, r3 : float
        The zero's quadratic and cubic coefficients, rad/s^2 and rad/s^3.
    h3 : (float, float)
        The third harmonic's (H3s, H3c), rad.
    chirp : (float, float)
        The phase bend's (c, xi_c) (:func:`chirp_phase`); (0, 0) bends nothing.

    Returns
    -------
    numpy.ndarray
        Shaped like ``t``.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.model.motion import joint_signal, signal
    >>> t = np.arange(5.0)
    >>> bool(np.array_equal(joint_signal(t, 1.0, 2.0, 0.0, 0.3), signal(t, 1.0, 2.0, 0.0, 0.3)))
    True
    >>> (joint_signal(t, 0.0, 0.0, 0.0, 0.3, r=0.5) - t / 2).tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0]
    """
    delta = chirp_phase(t, *chirp)
    Ac, As = A * math.cos(beta), A * math.sin(beta)
    if np.ndim(delta):  # the swing's phase bent by the pendulum's decaying amplitude
        decay = np.exp(-xi * t)
        out = R + decay * (Ac * np.sin(omega * t + delta) + As * np.cos(omega * t + delta))
        if D != 0.0 and math.isfinite(tau):
            out = out + D * np.exp(-t / tau)
    else:
        out = signal(t, R, Ac, As, omega, xi, D, tau)
    out = out + r * t if r != 0.0 else out
    out = out + t * t * (r2 + r3 * t) if (r2 != 0.0 or r3 != 0.0) else out
    with np.errstate(over="ignore", invalid="ignore"):
        return out + _harmonic(t, omega, xi, h3[0], h3[1], delta)


def joint_signal_jacobian(t, names, R: float, A: float, beta: float, omega: float, xi: float = 0.0, D: float = 0.0,
                          tau: float = math.inf, *, r: float = 0.0, r2: float = 0.0, r3: float = 0.0,
                          h3=(0.0, 0.0), chirp=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """:func:`joint_signal` and its Jacobian over ``names`` at one point, in one evaluation: what a fit
    needs at its solution (the residuals, and the covariance from the Jacobian).

    The columns are :func:`signal_gradient`'s (as :func:`signal_jacobian`'s, the same numbers where the
    signal has neither the harmonic nor the chirp), with the drift's columns t, t^2 and t^3, the harmonic's columns and
    its share of the omega and xi columns; with the chirp, the swing's columns are taken at the bent
    phase and its derivatives by omega and xi treat delta(t) as fixed. Nothing is validated; overflow
    (a damping far out of scale) is left in the values, as inf or NaN, for the caller to refuse.

    Parameters
    ----------
    t : numpy.ndarray, (n,)
        Times from the first sample, s.
    names : sequence of str
        The parameters of the columns, of :data:`JOINT_PARAMETERS`.
    R, A, beta, omega, xi, D, tau, r, r2, r3, h3, chirp
        As :func:`joint_signal`.

    Returns
    -------
    curve : numpy.ndarray, (n,)
    jacobian : numpy.ndarray, (n, len(names))

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.model.motion import joint_signal_jacobian, signal_jacobian
    >>> t = np.arange(5.0)
    >>> curve, J = joint_signal_jacobian(t, ("R", "Ac", "As", "omega"), 0.0, 0.01, 0.3, 0.1)
    >>> bool(np.array_equal(J, signal_jacobian(t, R=0.0, A=0.01, beta=0.3, omega=0.1, case="frequency_unknown")))
    True
    """
    curve = joint_signal(t, R, A, beta, omega, xi, D, tau, r=r, r2=r2, r3=r3, h3=h3, chirp=chirp)
    Ac, As = A * math.cos(beta), A * math.sin(beta)
    g = signal_gradient(t, R, Ac, As, omega, xi, D, tau if math.isfinite(tau) else 1.0)
    delta = chirp_phase(t, *chirp)
    with np.errstate(over="ignore", invalid="ignore"):
        if np.ndim(delta):  # the swing's columns at the bent phase omega t + delta
            decay = np.exp(-xi * t)
            sn, cs = np.sin(omega * t + delta), np.cos(omega * t + delta)
            g.update(Ac=decay * sn, As=decay * cs, omega=t * decay * (Ac * cs - As * sn),
                     xi=-t * decay * (Ac * sn + As * cs))
        g["r"], g["r2"], g["r3"] = t, t * t, t * t * t
        if "H3s" in names:
            d3 = np.exp(-3 * xi * t)
            s3, c3 = d3 * np.sin(3 * (omega * t + delta)), d3 * np.cos(3 * (omega * t + delta))
            g["omega"] = g["omega"] + 3 * t * (h3[0] * c3 - h3[1] * s3)
            g["xi"] = g["xi"] - 3 * t * (h3[0] * s3 + h3[1] * c3)
            g["H3s"], g["H3c"] = s3, c3
    return curve, np.column_stack([g[name] for name in names]).astype(float)


@cache
def symbolic_signal():
    """The signal s(t) in sympy, its gradient, and the gradient lambdified (numpy), as (s, gradient, functions).

    ``gradient`` and ``functions`` are keyed by :data:`SIGNAL_PARAMETERS`; each function takes
    (t, R, Ac, As, omega, xi, D, tau). The symbols are t, R, A_c, A_s, omega, xi, D, tau. The
    independent route the tests hold :func:`signal_gradient` and :func:`signal_hessian` to; sympy
    is imported here only, so that a fit never pays for it.

    Returns
    -------
    tuple
        (s, a sympy expression; gradient, a dict of sympy expressions; functions, a dict of
        numpy functions), computed once and memoised.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.model.motion import signal_gradient, symbolic_signal
    >>> s, gradient, functions = symbolic_signal()
    >>> gradient["D"]
    exp(-t/tau)
    >>> t = np.linspace(0.0, 300.0, 7)
    >>> x = (1e-4, 0.01, 0.005, 2 * np.pi / 100, 1e-3, 2e-4, 50.0)   # R, Ac, As, omega, xi, D, tau
    >>> g = signal_gradient(t, *x)
    >>> all(np.allclose(functions[k](t, *x), g[k], rtol=1e-12, atol=1e-15) for k in g)
    True
    """
    import sympy as sp

    t, R, Ac, As, omega, xi, D, tau = sp.symbols("t R A_c A_s omega xi D tau", real=True)
    s = R + sp.exp(-xi * t) * (Ac * sp.sin(omega * t) + As * sp.cos(omega * t)) + D * sp.exp(-t / tau)
    params = {"R": R, "Ac": Ac, "As": As, "omega": omega, "xi": xi, "D": D, "tau": tau}
    gradient = {name: sp.diff(s, p) for name, p in params.items()}
    args = (t, R, Ac, As, omega, xi, D, tau)
    functions = {name: sp.lambdify(args, g, "numpy") for name, g in gradient.items()}
    return s, gradient, functions


def _times(t) -> np.ndarray:
    t = v.real_array(t, "t", "an array of real times in seconds")
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"t must be a non-empty 1-D array of times, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("t contains NaN or infinite values; every time must be finite")
    if t[0] < 0.0:
        raise ValueError(f"t must start at or after 0 (the initial conditions are at t = 0), got t[0]={t[0]!r}")
    if t.size > 1 and not np.all(np.diff(t) > 0.0):
        raise ValueError("t must be strictly increasing")
    return t


def integrate_precession(
    t,
    *,
    A: float,
    beta: float,
    omega0: float,
    xi: float = 0.0,
    nonlinear: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate equation (1) and return (phi(t), phi'(t)).

    The initial conditions are those of the small-oscillation solution (2) at
    t = 0: phi(0) = A sin(beta), phi'(0) = A (omega cos(beta) - xi sin(beta)),
    omega = sqrt(omega0**2 - xi**2). With ``nonlinear=False`` the restoring
    term is omega0**2 phi and the result is (2) itself, up to the integration
    error; with ``nonlinear=True`` it is omega0**2 sin(phi).

    Integration: scipy's DOP853 with ``rtol=INTEGRATION_RTOL`` and
    ``atol=INTEGRATION_ATOL``, output by its dense interpolant.

    Parameters
    ----------
    t : array_like, (n,)
        Times, s, strictly increasing, from >= 0.
    A, beta : float
        Amplitude (rad, below pi) and initial phase (rad) of (2).
    omega0 : float
        Circular frequency of small undamped oscillations, rad/s.
    xi : float
        Damping, 1/s, 0 <= xi < omega0.
    nonlinear : bool
        Restoring term sin(phi) (True) or phi (False).

    Returns
    -------
    tuple of numpy.ndarray
        phi(t) (rad) and phi'(t) (rad/s), each of shape (n,).

    Raises
    ------
    ValueError
        Times that are not increasing or start before 0, an amplitude of pi or more, xi >= omega0,
        or more than ``MAX_SIMULATED_PERIODS`` periods.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.model.motion import integrate_precession
    >>> phi, rate = integrate_precession([0.0, 25.0], A=0.01, beta=0.0, omega0=2 * np.pi / 100)
    >>> [round(float(x), 6) for x in phi]
    [0.0, 0.01]
    """
    t = _times(t)
    A = v.finite_real(A, "A")
    if not abs(A) < np.pi:
        raise ValueError(f"A must be an amplitude below pi rad (a swing about north; beyond pi the element turns "
                         f"over), got A={A!r}")
    beta = v.finite_real(beta, "beta")
    omega = damped_frequency(omega0, xi)
    omega0 = float(omega0)
    xi = float(xi)
    if not omega > 0.0 or not math.isfinite(2.0 * np.pi / omega):
        raise ValueError(f"omega0 = {omega0!r} (with xi = {xi!r}) gives an oscillation frequency that underflows "
                         "to zero in double precision")
    if t.size and float(t[-1]) * omega / (2.0 * np.pi) > MAX_SIMULATED_PERIODS:
        raise ValueError(f"t spans {float(t[-1]) * omega / (2.0 * np.pi):.3g} periods of the oscillation; the "
                         f"integrator steps through every one (at least 8 steps a period), so simulate() refuses more "
                         f"than {MAX_SIMULATED_PERIODS}: check the units of t and omega0")
    y0 = [A * np.sin(beta), A * (omega * np.cos(beta) - xi * np.sin(beta))]
    w2 = omega0 * omega0
    restoring = np.sin if nonlinear else (lambda x: x)

    def rhs(_, y):
        return [y[1], -2.0 * xi * y[1] - w2 * restoring(y[0])]

    if A == 0.0:
        zeros = np.zeros_like(t)
        return zeros, zeros.copy()
    if abs(A) < LINEAR_AMPLITUDE:
        # sin(phi) = phi to within A^2 / 6 < 1e-17 of itself: equation (2) is the exact solution in double
        # precision (and integrating amplitudes near the underflow would divide by zero in the error norm)
        decay = np.exp(-xi * t)
        phase = omega * t + beta
        return A * decay * np.sin(phase), A * decay * (omega * np.cos(phase) - xi * np.sin(phase))
    t_end = float(t[-1])
    if t_end == 0.0:
        return np.full_like(t, y0[0]), np.full_like(t, y0[1])
    from scipy.integrate import solve_ivp  # here: a fit never needs the integrator

    # max_step bounds the step to a fraction of a period so that no
    # oscillation can be stepped over; DOP853's error control does the rest.
    period = 2.0 * np.pi / omega
    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        y0,
        method="DOP853",
        t_eval=t,
        rtol=INTEGRATION_RTOL,
        atol=INTEGRATION_ATOL * max(1.0, abs(A)),
        max_step=period / 8.0,
    )
    if not sol.success:  # pragma: no cover - DOP853 does not fail on this smooth problem
        raise RuntimeError(f"integration of equation (1) failed: {sol.message}")
    return sol.y[0].copy(), sol.y[1].copy()


def simulate(
    t,
    *,
    R: float,
    A: float,
    beta: float,
    omega0: float,
    xi: float = 0.0,
    nonlinear: bool = True,
    disturbance: Callable[[np.ndarray], np.ndarray] | None = None,
    noise_sd: float = 0.0,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """Simulate the angle-sensor signal psi(t) = R + delta(t) + phi(t).

    phi comes from integrating equation (1) (see :func:`integrate_precession`
    for the initial conditions and the integration tolerance).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sampling instants in seconds, strictly increasing, starting at >= 0
        (use :func:`sample_times`).
    R : float
        Angle between the sensor's zero and north, radians (R^N of the paper).
    A, beta : float
        Amplitude (radians) and initial phase (radians) of (2).
    omega0 : float
        Circular frequency of small undamped oscillations, rad/s, > 0.
    xi : float
        Damping parameter, 1/s, 0 <= xi < omega0.
    nonlinear : bool
        Restoring term sin(phi) (True, the pendulum (1)) or phi (False).
    disturbance : callable, optional
        delta(t), evaluated on the array ``t``; e.g. :func:`exponential_disturbance`.
    noise_sd : float
        Standard deviation of white Gaussian angle-sensor noise, radians, >= 0.
    rng : numpy.random.Generator
        Source of the noise; required when ``noise_sd > 0`` (no hidden randomness).

    Returns
    -------
    numpy.ndarray, shape (n,)

    Raises
    ------
    ValueError
        Arguments out of range (the message names the argument), ``noise_sd > 0`` without
        ``rng``, or a ``disturbance`` that does not return finite values shaped like ``t``.

    Examples
    --------
    A record of three 100 s periods, 2 arcsec of noise, seeded:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=2 * np.pi / 100,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> psi.shape
    (300,)
    >>> round(float(psi.mean() / gg.ARCSEC))
    60
    """
    R = v.finite_real(R, "R")
    noise_sd = v.nonnegative_finite(noise_sd, "noise_sd")
    if noise_sd > 0.0 and not isinstance(rng, np.random.Generator):
        raise ValueError(
            "noise_sd > 0 needs rng, a numpy.random.Generator (e.g. numpy.random.default_rng(seed)); "
            f"got rng={rng!r}"
        )
    nonlinear = v.boolean(nonlinear, "nonlinear")
    if disturbance is not None and not callable(disturbance):
        raise ValueError(f"disturbance must be a callable delta(t), got {disturbance!r:.80}")
    phi, _ = integrate_precession(t, A=A, beta=beta, omega0=omega0, xi=xi, nonlinear=nonlinear)
    t = np.asarray(t, dtype=float)
    psi = R + phi
    if disturbance is not None:
        try:
            d = np.asarray(disturbance(t), dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"disturbance(t) must return real numbers: {exc}") from None
        if d.shape != t.shape:
            d = np.broadcast_to(d, t.shape) if d.ndim == 0 else d
        if d.shape != t.shape:
            raise ValueError(f"disturbance(t) must return shape {t.shape}, got {d.shape}")
        if not np.all(np.isfinite(d)):
            raise ValueError("disturbance(t) returned NaN or infinite values")
        psi = psi + d
    if noise_sd > 0.0:
        with np.errstate(over="ignore"):
            psi = psi + rng.normal(0.0, noise_sd, size=t.shape)
    if not np.all(np.isfinite(psi)):
        raise ValueError(f"the simulated record overflows double precision (R = {R!r}, noise_sd = {noise_sd!r}): "
                         "R and noise_sd must be angles in radians")
    return psi
