"""gyrograv: state estimation of a gyroscopic gravimeter, after Bezvesilnaya & Gura (2011).

The library behind the book. Modules follow the paper:

- :mod:`gyrograv.model`: the observed motion psi(t) = R + delta(t) + phi(t), equations (1)-(3), and
  the one fitted signal every estimator, the bound and the tool share (with its derivatives);
- :mod:`gyrograv.lsq`: least squares for model (4), functional (5), normal equations (6),
  solvability (7);
- :mod:`gyrograv.cofactor`: the closed-form sums (8) and the Cramer/cofactor solution;
- :mod:`gyrograv.symbolic`: the sympy derivations that the notebooks show and the tests check;
- :mod:`gyrograv.pendulum`: the nonlinear pendulum, the paper's Lindstedt solution;
- :mod:`gyrograv.errors`: the five first-order error terms (the lost (11)-(13));
- :mod:`gyrograv.compensation`: the paper's compensation, least squares less those terms;
- :mod:`gyrograv.scenario`: the nominal parameters, each with its reason;
- :mod:`gyrograv.kalman`: the Kalman filters (static, oscillator, unscented);
- :mod:`gyrograv.joint`: the joint fit of R, the period and the damping (the recommended estimator);
- :mod:`gyrograv.classical`: the turning-point and transit methods of the instrument's practice;
- :mod:`gyrograv.reversal`: the reversal-point method on turning-point readings as an observer
  writes them (Schuler means, Schuler's multi-point weights, the damped turning-point model);
- :mod:`gyrograv.crlb`: the Cramer-Rao bound, the yardstick;
- :mod:`gyrograv.result`: the interface every result shares (``R``, ``standard_error``,
  ``parameters``, ``standard_errors``, ``converged``, ``fitted(t)`` on the input's clock, ``summary()``);
- :mod:`gyrograv.csvfile`: reading a logger's file, in the dialects real files come in;
- :mod:`gyrograv.recording`: a real recording (stamps as logged, spikes, the noise model) fitted
  by any method into one result type, :class:`Fit`; :mod:`gyrograv.noise` holds the noise models,
  :mod:`gyrograv.spikes` the spike finder.

Every public estimator, result type and check is importable from the package itself
(``gyrograv.fit_joint``, ``gyrograv.fit_kalman``, ...). They are imported on first use, so that
``import gyrograv`` (and the command-line tool) does not pay for sympy or for modules it does not
call.

Units: radians and seconds.
"""

from importlib import import_module

__version__ = "0.1.0"

# name -> module that defines it (imported when the name is first used, PEP 562)
_EXPORTS = {
    "Fit": "recording", "fit_recording": "recording", "METHODS": "recording",
    "read_recording": "csvfile", "Recording": "csvfile", "RecordingFileError": "csvfile",
    "LSQEstimate": "lsq", "fit_lsq": "lsq", "is_solvable": "lsq",
    "fit_lsq_cofactor": "cofactor",
    "JointEstimate": "joint", "fit_joint": "joint", "fit_joint_batch": "joint",
    "JointBatch": "joint", "fit_joint_linearised": "joint",
    "KalmanResult": "kalman", "fit_kalman": "kalman",
    "ClassicalEstimate": "classical", "fit_turning_points": "classical", "fit_transit": "classical",
    "turning_points": "classical",
    "read_turning_points": "reversal", "fit_schuler": "reversal", "fit_damped": "reversal",
    "schuler_means": "reversal", "TurningPointReadings": "reversal", "TurningPointEstimate": "reversal",
    "cramer_rao_bound": "crlb", "fisher_information": "crlb",
    "error_terms": "errors", "fit_compensated": "compensation",
    "exponential_disturbance": "model", "sample_times": "model", "simulate": "model",
    "NoiseModel": "noise", "estimate_noise": "noise",
    "find_spikes": "spikes",
    "sample_path": "sample", "sample_parameters": "sample",
    "NOMINAL": "scenario", "Scenario": "scenario", "ARCSEC": "scenario",
}

__all__ = sorted(_EXPORTS)  # noqa: PLE0605 - built from the one table of exports above


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'gyrograv' has no attribute {name!r}")
    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
