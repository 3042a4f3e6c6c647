"""gyrograv: state estimation of a gyroscopic gravimeter, after Bezvesilnaya & Gura (2011).

The library behind the book. Modules follow the paper:

- :mod:`gyrograv.model`: the observed motion psi(t) = R + delta(t) + phi(t), equations (1)-(3);
- :mod:`gyrograv.lsq`: least squares for model (4), functional (5), normal equations (6),
  solvability (7);
- :mod:`gyrograv.cofactor`: the closed-form sums (8) and the Cramer/cofactor solution;
- :mod:`gyrograv.symbolic`: the sympy derivations that the notebooks show and the tests check;
- :mod:`gyrograv.pendulum`: the nonlinear pendulum, the paper's Lindstedt solution;
- :mod:`gyrograv.errors`: the five first-order error terms (the lost (11)-(13)) and compensation;
- :mod:`gyrograv.scenario`: the nominal parameters, each with its reason;
- :mod:`gyrograv.kalman`: the Kalman filters (static, oscillator, unscented);
- :mod:`gyrograv.crlb`: the Cramer-Rao bound, the yardstick;
- :mod:`gyrograv.recording`: a real recording (stamps as logged, spikes, the noise model) fitted
  by any method into one result type, :class:`Fit`; :mod:`gyrograv.noise` holds the noise models.

Units: radians and seconds.
"""

from .cofactor import fit_lsq_cofactor
from .crlb import cramer_rao_bound
from .errors import error_terms
from .kalman import KalmanResult, fit_kalman
from .lsq import LSQEstimate, fit_lsq, is_solvable
from .model import exponential_disturbance, sample_times, simulate
from .recording import Fit, fit_recording
from .sample import sample_path

__all__ = [
    "Fit",
    "KalmanResult",
    "LSQEstimate",
    "cramer_rao_bound",
    "error_terms",
    "exponential_disturbance",
    "fit_kalman",
    "fit_lsq",
    "fit_lsq_cofactor",
    "fit_recording",
    "is_solvable",
    "sample_path",
    "sample_times",
    "simulate",
]

__version__ = "0.1.0"
