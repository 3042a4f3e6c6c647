"""The nominal scenario: one place for the parameters every figure of the error analysis uses.

The paper gives no numbers (no period, amplitude, damping, noise or disturbance). These are our
choices, each with its reason; instruments of this class (north-seeking pendulous gyros read by
an angle sensor) have precession periods of minutes, amplitudes of a degree or two and reading
noise of arcseconds. Every figure states which scenario it shows; change a value with
``dataclasses.replace(NOMINAL, ...)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from ..units import ARCSEC
from .motion import exponential_disturbance, sample_times

__all__ = ["Scenario", "NOMINAL", "ARCSEC", "RECORD_SOURCES"]

RECORD_SOURCES = ("nonlinearity", "damping", "frequency_mismatch", "disturbance")
"""The error sources :meth:`Scenario.simulate_record` can switch on (the vocabulary of
:data:`gyrograv.errors.SOURCES`; the pendulum's nonlinearity brings its non-isochronism with it)."""


@dataclass(frozen=True)
class Scenario:
    """Parameters of a simulated gyro-gravimeter record (SI units: s, rad, rad/s, 1/s).

    Attributes
    ----------
    precession_period : float
        T0 = 2 pi / omega0, s. Nominal 420 s (7 min): the Wild GAK1 pendulous gyro observed by
        Williams & Belling (1967) made 45 turning points (22 periods) in about two and a half
        hours of observing, a period of about 7 minutes.
    amplitude : float
        A, rad. Nominal 1.5 degrees: Williams & Belling kept the oscillation range to 3 degrees
        or less.
    phase : float
        beta, rad. Nominal 0.6 rad, arbitrary; the maps sweep it.
    damping : float
        xi, 1/s. Nominal 2.5e-5 1/s: the amplitude falls by 10 % in 10 periods, so that over the
        paper's 3 T0 the damping is a perturbation (xi T_C ~ 0.03). Our choice: no source gives it.
    frequency_mismatch : float
        Delta omega = omega_true - omega_used, rad/s. Nominal 1e-3 omega0: the period known to
        0.1 % (0.4 s in 7 min). Our choice.
    disturbance_D, disturbance_tau : float
        delta(t) = D exp(-t/tau): nominal D = 10 arcsec and tau = T0/2, a settling transient after
        the gyro is released. Our choice.
    sampling_step : float
        dt, s. Nominal 1 s (a digital angle sensor read at 1 Hz). Our choice.
    noise_sd : float
        Angle-sensor noise, rad. Nominal 2 arcsec: the visual reading of the GAK1 had a least
        count of about 5 arcsec (Williams & Belling 1967); a digital sensor is taken somewhat better.
    R : float
        The true offset R^N, rad. Nominal 60 arcsec, arbitrary (the estimators are equivariant in R).
    observation_periods : float
        T_C / T0. Nominal 3, the paper's recommended minimum.

    Raises
    ------
    ValueError
        A period, step, time constant or observation length that is not finite and positive; an
        amplitude, damping or noise that is negative; any value that is not finite.

    Examples
    --------
    >>> import gyrograv as gg
    >>> short = gg.Scenario(precession_period=100.0, observation_periods=2.0)
    >>> short.n_samples()
    201
    >>> round(gg.NOMINAL.R / gg.ARCSEC)
    60
    """

    precession_period: float = 420.0
    amplitude: float = math.radians(1.5)
    phase: float = 0.6
    damping: float = math.log(1 / 0.9) / (10 * 420.0)
    frequency_mismatch: float = 1e-3 * 2 * math.pi / 420.0
    disturbance_D: float = 10 * ARCSEC
    disturbance_tau: float = 210.0
    sampling_step: float = 1.0
    noise_sd: float = 2 * ARCSEC
    R: float = 60 * ARCSEC
    observation_periods: float = 3.0

    def __post_init__(self):
        for name in ("precession_period", "sampling_step", "disturbance_tau", "observation_periods"):
            v.positive_finite(getattr(self, name), name)
        for name in ("amplitude", "damping", "noise_sd"):
            v.nonnegative_finite(getattr(self, name), name)
        for name in ("phase", "frequency_mismatch", "disturbance_D", "R"):
            v.finite_real(getattr(self, name), name)

    @property
    def omega0(self) -> float:
        """Small-oscillation circular frequency of the gyro, 2 pi / T0, rad/s.

        Examples
        --------
        >>> import gyrograv as gg
        >>> f"{gg.NOMINAL.omega0:.4g}"
        '0.01496'
        """
        return 2 * math.pi / self.precession_period

    @property
    def omega_used(self) -> float:
        """Frequency the estimator assumes, omega0 - Delta omega, rad/s.

        Examples
        --------
        >>> import gyrograv as gg
        >>> f"{gg.NOMINAL.omega_used / gg.NOMINAL.omega0:.4f}"
        '0.9990'
        """
        return self.omega0 - self.frequency_mismatch

    def n_samples(self, observation_periods: float | None = None) -> int:
        """n = T_C / dt + 1 for an observation of the given number of periods (default: nominal).

        Parameters
        ----------
        observation_periods : float, optional
            T_C / T0, > 0; default ``observation_periods``.

        Returns
        -------
        int

        Examples
        --------
        >>> import gyrograv as gg
        >>> gg.NOMINAL.n_samples(), gg.NOMINAL.n_samples(1.0)
        (1261, 421)
        """
        periods = self.observation_periods if observation_periods is None else v.positive_finite(observation_periods, "observation_periods")
        return int(round(periods * self.precession_period / self.sampling_step)) + 1

    def times(self, observation_periods: float | None = None) -> np.ndarray:
        """Sampling instants of an observation of the given number of periods.

        Parameters
        ----------
        observation_periods : float, optional
            T_C / T0, > 0; default ``observation_periods``.

        Returns
        -------
        numpy.ndarray, (n,)
            t_i = (i-1) dt, s.

        Examples
        --------
        >>> import gyrograv as gg
        >>> t = gg.NOMINAL.times(1.0)
        >>> float(t[-1])
        420.0
        """
        return sample_times(self.n_samples(observation_periods), self.sampling_step)

    def disturbance(self):
        """The exponential disturbance delta(t) of this scenario.

        Returns
        -------
        callable
            ``delta(t)``, as :func:`gyrograv.model.exponential_disturbance` returns.

        Examples
        --------
        >>> import gyrograv as gg
        >>> round(float(gg.NOMINAL.disturbance()(0.0) / gg.ARCSEC), 6)
        10.0
        """
        return exponential_disturbance(self.disturbance_D, self.disturbance_tau)

    def simulate_record(self, observation_periods: float | None = None, *,
                        sources=("nonlinearity", "damping", "frequency_mismatch", "disturbance"),
                        noise: bool = False, rng: np.random.Generator | None = None):
        """A simulated record of this scenario with the chosen error sources on.

        ``sources`` is any subset of ``RECORD_SOURCES``: ``"nonlinearity"`` (the pendulum's
        sin phi, so the error sources ``"nonlinearity"`` and ``"nonisochronism"`` of
        ``gyrograv.errors.SOURCES`` together, as they come physically), ``"damping"``,
        ``"frequency_mismatch"`` (the estimator is then told ``omega_used``) and
        ``"disturbance"``. Returns
        (t, psi, omega the estimator should use).

        Parameters
        ----------
        observation_periods : float, optional
            T_C / T0, > 0; default ``observation_periods``.
        sources : iterable of str
            The error sources to switch on, a subset of ``RECORD_SOURCES`` (default all).
        noise : bool
            Add the scenario's white noise (then ``rng`` is required).
        rng : numpy.random.Generator, optional
            Source of the noise.

        Returns
        -------
        tuple
            ``(t, psi, omega)``: times (s), the record (rad) and the frequency the estimator is told (rad/s).

        Raises
        ------
        ValueError
            An unknown source, or ``noise=True`` without ``rng``.

        Examples
        --------
        >>> import numpy as np
        >>> import gyrograv as gg
        >>> t, psi, omega = gg.NOMINAL.simulate_record(1.0, noise=True, rng=np.random.default_rng(0))
        >>> len(t), omega == gg.NOMINAL.omega_used
        (421, True)
        """
        from .motion import simulate

        sources = set(sources)
        unknown = sources - set(RECORD_SOURCES)
        if unknown:
            raise ValueError(f"unknown sources {sorted(unknown)}; allowed: {sorted(RECORD_SOURCES)}")
        t = self.times(observation_periods)
        psi = simulate(t, R=self.R, A=self.amplitude, beta=self.phase, omega0=self.omega0,
                       xi=self.damping if "damping" in sources else 0.0, nonlinear="nonlinearity" in sources,
                       disturbance=self.disturbance() if "disturbance" in sources else None,
                       noise_sd=self.noise_sd if noise else 0.0, rng=rng)
        return t, psi, self.omega_used if "frequency_mismatch" in sources else self.omega0

    def describe(self) -> str:
        """One line for a figure caption.

        Returns
        -------
        str

        Examples
        --------
        >>> import gyrograv as gg
        >>> gg.NOMINAL.describe()
        "T0 = 7 min, A = 1.5 deg, beta = 0.6 rad, xi = 2.5e-05 1/s, dw/w0 = 0.001, D = 10'', tau = 210 s, dt = 1 s, noise = 2''"
        """
        return (f"T0 = {self.precession_period / 60:g} min, A = {math.degrees(self.amplitude):g} deg, "
                f"beta = {self.phase:g} rad, xi = {self.damping:.2g} 1/s, dw/w0 = {self.frequency_mismatch / self.omega0:.1g}, "
                f"D = {self.disturbance_D / ARCSEC:g}'', tau = {self.disturbance_tau:g} s, dt = {self.sampling_step:g} s, "
                f"noise = {self.noise_sd / ARCSEC:g}''")


NOMINAL = Scenario()
"""The book's nominal scenario (see :class:`Scenario` for each value's reason)."""
