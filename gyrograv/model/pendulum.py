"""The nonlinear pendulum (1): the paper's Lindstedt-Poincare solution and the exact frequency.

With sin phi ~ phi - phi^3/6 the paper takes the solution of (1) as

    phi(t) = A0 e^{-xi t} sin(p t + beta0) + A1 e^{-3 xi t} sin 3(p t + beta0),
    p = omega0 (1 - A0^2/16),  A1 = A0^3/192,

derived in :func:`gyrograv.symbolic.lindstedt_poincare` for xi = 0. The exact frequency of the
undamped pendulum of turning-point amplitude a is omega0 pi / (2 K(sin^2(a/2))), K the complete
elliptic integral of the first kind, whose series 1 - a^2/16 + a^4/3072 + ... shows what the
first order leaves out.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import fsolve
from scipy.special import ellipk

from .. import _validation as v

__all__ = [
    "lindstedt_frequency",
    "third_harmonic_amplitude",
    "lindstedt_solution",
    "exact_frequency",
    "turning_amplitude",
    "match_initial_conditions",
]


def lindstedt_frequency(A0: float, omega0: float) -> float:
    """p = omega0 (1 - A0^2/16): the amplitude-dependent frequency (non-isochronism).

    Parameters
    ----------
    A0 : float
        Amplitude, rad.
    omega0 : float
        Small-oscillation frequency, rad/s.

    Returns
    -------
    float
        rad/s.

    Examples
    --------
    >>> from gyrograv.model.pendulum import lindstedt_frequency
    >>> round(lindstedt_frequency(0.1, 1.0), 12)
    0.999375
    """
    A0 = v.finite_real(A0, "A0")
    return v.positive_finite(omega0, "omega0") * (1.0 - A0 * A0 / 16.0)


def third_harmonic_amplitude(A0: float) -> float:
    """A1 = A0^3/192: amplitude of the third harmonic that sin phi ~ phi - phi^3/6 produces.

    Parameters
    ----------
    A0 : float
        Amplitude, rad.

    Returns
    -------
    float
        rad.

    Examples
    --------
    >>> from gyrograv.model.pendulum import third_harmonic_amplitude
    >>> f"{third_harmonic_amplitude(0.1):.4g}"
    '5.208e-06'
    """
    A0 = v.finite_real(A0, "A0")
    return A0**3 / 192.0


def lindstedt_solution(t, *, A0: float, beta0: float, omega0: float, xi: float = 0.0,
                       refined: bool = False) -> np.ndarray:
    """The paper's approximate solution of (1), with its damping factors e^{-xi t} and e^{-3 xi t}.

    With ``refined=True`` two things the paper's form leaves out are put back: the linear
    frequency is the damped one, omega = sqrt(omega0^2 - xi^2), and the amplitude correction
    follows the decaying amplitude, p(t) = omega - omega0 A0^2 e^{-2 xi t}/16, whose phase
    integral is omega t - omega0 A0^2 (1 - e^{-2 xi t}) / (32 xi). The paper keeps
    p = omega0 (1 - A0^2/16) constant.
    ``t`` may be complex (used for complex-step derivatives).

    Parameters
    ----------
    t : array_like
        Times, s (real or complex).
    A0, beta0 : float
        Amplitude and phase of the Lindstedt form, rad.
    omega0 : float
        Small-oscillation frequency, rad/s.
    xi : float
        Damping, 1/s.
    refined : bool
        Put back the damped frequency and the decaying amplitude correction.

    Returns
    -------
    numpy.ndarray
        phi(t), rad, shaped like ``t``.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.model.pendulum import lindstedt_solution
    >>> phi = lindstedt_solution(np.array([0.0, 100.0]), A0=0.02, beta0=0.6, omega0=2 * np.pi / 420)
    >>> np.round(phi, 6)
    array([0.011293, 0.017305])
    """
    t = np.asarray(t)
    A0 = v.finite_real(A0, "A0")
    omega0 = v.positive_finite(omega0, "omega0")
    xi = v.nonnegative_finite(xi, "xi")
    beta0 = v.finite_real(beta0, "beta0")
    if refined and xi > 0:
        omega = np.sqrt((omega0 - xi) * (omega0 + xi))
        phase = omega * t - omega0 * A0**2 * (-np.expm1(-2 * xi * t)) / (32 * xi) + beta0
    else:
        phase = lindstedt_frequency(A0, omega0) * t + beta0
    return A0 * np.exp(-xi * t) * np.sin(phase) + third_harmonic_amplitude(A0) * np.exp(-3 * xi * t) * np.sin(3 * phase)


def exact_frequency(amplitude: float, omega0: float) -> float:
    """Exact circular frequency of the undamped pendulum with turning-point amplitude ``amplitude`` (< pi).

    Parameters
    ----------
    amplitude : float
        Turning-point amplitude, rad, 0 <= amplitude < pi.
    omega0 : float
        Small-oscillation frequency, rad/s.

    Returns
    -------
    float
        rad/s.

    Raises
    ------
    ValueError
        An amplitude outside [0, pi) or omega0 not positive.

    Examples
    --------
    The Lindstedt frequency is right to O(A^4):

    >>> from gyrograv.model.pendulum import exact_frequency, lindstedt_frequency
    >>> f"{exact_frequency(0.1, 1.0) - lindstedt_frequency(0.1, 1.0):.2g}"
    '3.3e-08'
    """
    a = abs(v.finite_real(amplitude, "amplitude"))
    if a >= np.pi:
        raise ValueError(f"amplitude must be < pi for an oscillation, got {amplitude!r}")
    return v.positive_finite(omega0, "omega0") * np.pi / (2.0 * ellipk(np.sin(a / 2.0) ** 2))


def turning_amplitude(A: float, beta: float, omega0: float) -> float:
    """Turning-point amplitude of the undamped pendulum started as :func:`gyrograv.simulate` starts it.

    phi(0) = A sin(beta), phi'(0) = A omega0 cos(beta); energy conservation gives
    1 - cos(phi_max) = phi'(0)^2 / (2 omega0^2) + 1 - cos(phi(0)).

    Parameters
    ----------
    A, beta : float
        The amplitude and phase :func:`gyrograv.simulate` is given, rad.
    omega0 : float
        Small-oscillation frequency, rad/s.

    Returns
    -------
    float
        rad.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.model.pendulum import turning_amplitude
    >>> round(turning_amplitude(0.02, 0.6, 2 * np.pi / 420), 7)
    0.0200003
    """
    A = v.finite_real(A, "A")
    beta = v.finite_real(beta, "beta")
    omega0 = v.positive_finite(omega0, "omega0")
    phi0, dphi0 = A * np.sin(beta), A * omega0 * np.cos(beta)
    one_minus_cos = dphi0**2 / (2 * omega0**2) + 2 * np.sin(phi0 / 2) ** 2
    if one_minus_cos >= 2.0:
        raise ValueError("these initial conditions make the pendulum rotate, not oscillate")
    return float(2 * np.arcsin(np.sqrt(one_minus_cos / 2)))


def match_initial_conditions(A: float, beta: float, omega0: float, xi: float = 0.0,
                             refined: bool = False) -> tuple[float, float]:
    """(A0, beta0) for which :func:`lindstedt_solution` starts as :func:`gyrograv.simulate` does.

    Solves phi(0) = A sin(beta), phi'(0) = A (omega cos(beta) - xi sin(beta)),
    omega = sqrt(omega0^2 - xi^2), for the Lindstedt form (its derivative by complex step);
    A0, beta0 differ from A, beta by O(A^3).

    Parameters
    ----------
    A, beta : float
        The amplitude and phase :func:`gyrograv.simulate` is given, rad.
    omega0 : float
        Small-oscillation frequency, rad/s.
    xi : float
        Damping, 1/s.
    refined : bool
        As :func:`lindstedt_solution`.

    Returns
    -------
    tuple of float
        (A0, beta0), rad.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.model.pendulum import match_initial_conditions
    >>> A0, beta0 = match_initial_conditions(0.02, 0.6, 2 * np.pi / 420)
    >>> round(A0, 7), round(beta0, 5)
    (0.0200003, 0.59999)
    """
    A = v.finite_real(A, "A")
    beta = v.finite_real(beta, "beta")
    omega0 = v.positive_finite(omega0, "omega0")
    xi = v.nonnegative_finite(xi, "xi")
    omega = np.sqrt(omega0**2 - xi**2)
    target = np.array([A * np.sin(beta), A * (omega * np.cos(beta) - xi * np.sin(beta)) / omega0])
    h = 1e-30

    def residual(x):
        kw = dict(A0=float(x[0]), beta0=float(x[1]), omega0=omega0, xi=xi, refined=refined)
        phi0 = float(lindstedt_solution(np.array([0.0]), **kw)[0].real)
        dphi0 = float(lindstedt_solution(np.array([1j * h]), **kw)[0].imag / h)
        return np.array([phi0, dphi0 / omega0]) - target

    solution, _, _, message = fsolve(residual, [A, beta], full_output=True, xtol=1e-15)
    if np.max(np.abs(residual(solution))) > 1e-12 * max(abs(A), 1e-300):
        raise ValueError(f"could not match the initial conditions: {message}")
    return float(solution[0]), float(solution[1])
