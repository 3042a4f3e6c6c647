"""gyrograv: state estimation of a gyroscopic gravimeter, after Bezvesilnaya & Gura (2011).

The library behind the book, in three layers and two users of them:

- :mod:`gyrograv.model`: what is observed. ``model.motion``: the motion psi(t) = R + delta(t) +
  phi(t), equations (1)-(3), and the one fitted signal every estimator, the bound and the tool
  share (with its derivatives); ``model.pendulum``: the nonlinear pendulum, the paper's Lindstedt
  solution; ``model.symbolic``: the sympy derivations that the notebooks show and the tests
  check; ``model.scenario``: the nominal parameters, each with its reason; ``model.gravity``:
  angle and frequency errors read in milligals;
- :mod:`gyrograv.estimators`: what is estimated from a record. ``lsq`` (least squares for model
  (4), functional (5), normal equations (6), solvability (7)), ``cofactor`` (the closed-form sums
  (8), the Cramer/cofactor solution), ``errors`` (the five first-order error terms, the lost
  (11)-(13)), ``compensation`` (the paper's, least squares less those terms), ``kalman`` (static,
  oscillator, unscented), ``joint`` (R, the period and the damping together: the recommended
  estimator), ``classical`` (turning points and transits), ``reversal`` (the reversal-point
  method on turning-point readings as an observer writes them), ``crlb`` (the Cramer-Rao bound,
  the yardstick);
- :mod:`gyrograv.recordings`: a real recording. ``csvfile`` (a logger's file, in the dialects real
  files come in), ``spikes`` (the spike finder), ``noise`` (the noise models), ``diagnostics``
  (the plausibility checks of a record, the diagnostics and warnings of a fit's residuals),
  ``selection`` (the signal and noise model chosen together, and the model uncertainty),
  ``recording`` (stamps as logged, spikes, the noise model, any method, one result type
  :class:`Fit`), ``day`` (a day of files combined);
- :mod:`gyrograv.studies`: Monte Carlo for researchers. ``experiment`` (the studies of chapters
  3-5, ``run_tasks``), ``departures`` (records outside the model's family), ``sensitivity`` (how
  the scenario-dependent verdicts move with the scenario);
- :mod:`gyrograv.cli`: the command-line tool (``cli.command``) and its all-or-nothing outputs
  (``cli.outputs``).

Alongside them: :mod:`gyrograv.result` (the interface every result shares: ``R``,
``standard_error``, ``fitted(t)``, ``summary()``), :mod:`gyrograv.units` (``ARCSEC``),
:mod:`gyrograv.plots` (the figures), :mod:`gyrograv.sample` (the shipped sample recording). The
book's own tooling (typesetting, the scorecard, the benchmarks, the sample's generator) is not
part of the library: it is the package ``gyrobook`` in ``book/gyrobook``.

Every public estimator, result type and check is importable from the package itself
(``gyrograv.fit_joint``, ``gyrograv.fit_kalman``, ...), and so is every module under the name it
had before the layers (``from gyrograv import joint, departures``). They are imported on first
use, so that ``import gyrograv`` (and the command-line tool) does not pay for sympy or for
modules it does not call.

Units: radians and seconds.
"""

from importlib import import_module

__version__ = "0.1.0"

# name -> module that defines it (imported when the name is first used, PEP 562)
_EXPORTS = {
    "Fit": "recordings.recording", "fit_recording": "recordings.recording", "METHODS": "recordings.recording",
    "read_recording": "recordings.csvfile", "Recording": "recordings.csvfile", "RecordingFileError": "recordings.csvfile",
    "LSQEstimate": "estimators.lsq", "fit_lsq": "estimators.lsq", "is_solvable": "estimators.lsq",
    "fit_lsq_cofactor": "estimators.cofactor",
    "JointEstimate": "estimators.joint.results", "fit_joint": "estimators.joint.nonlinear",
    "fit_joint_batch": "estimators.joint.batch", "JointBatch": "estimators.joint.results",
    "fit_joint_linearised": "estimators.joint.batch",
    "KalmanResult": "estimators.kalman", "fit_kalman": "estimators.kalman",
    "ClassicalEstimate": "estimators.classical", "fit_turning_points": "estimators.classical", "fit_transit": "estimators.classical",
    "turning_points": "estimators.classical",
    "read_turning_points": "estimators.reversal", "fit_schuler": "estimators.reversal", "fit_damped": "estimators.reversal",
    "schuler_means": "estimators.reversal", "TurningPointReadings": "estimators.reversal", "TurningPointEstimate": "estimators.reversal",
    "cramer_rao_bound": "estimators.crlb", "fisher_information": "estimators.crlb",
    "error_terms": "estimators.errors", "fit_compensated": "estimators.compensation",
    "exponential_disturbance": "model.motion", "sample_times": "model.motion", "simulate": "model.motion",
    "NoiseModel": "recordings.noise", "estimate_noise": "recordings.noise",
    "find_spikes": "recordings.spikes",
    "sample_path": "sample", "sample_parameters": "sample",
    "NOMINAL": "model.scenario", "Scenario": "model.scenario", "ARCSEC": "units",
}

# module name before the layers -> where the module is now (``from gyrograv import joint`` still works)
_MODULES = {
    "model": "model", "pendulum": "model.pendulum", "symbolic": "model.symbolic", "scenario": "model.scenario",
    "gravity": "model.gravity",
    "lsq": "estimators.lsq", "cofactor": "estimators.cofactor", "kalman": "estimators.kalman",
    "classical": "estimators.classical", "joint": "estimators.joint", "compensation": "estimators.compensation",
    "errors": "estimators.errors", "crlb": "estimators.crlb", "reversal": "estimators.reversal",
    "csvfile": "recordings.csvfile", "spikes": "recordings.spikes", "noise": "recordings.noise",
    "recording": "recordings.recording", "day": "recordings.day", "selection": "recordings.selection",
    "experiment": "studies.experiment", "departures": "studies.departures", "sensitivity": "studies.sensitivity",
    "cli": "cli", "_outputs": "cli.outputs",
}

# book tooling that left the library: a clear error for code written before
_BOOK_TOOLING = ("book", "scorecard", "benchmarks")

__all__ = sorted(_EXPORTS)  # noqa: PLE0605 - built from the one table of exports above


def __getattr__(name):
    if name in _MODULES:
        value = import_module(f".{_MODULES[name]}", __name__)
    elif name in _EXPORTS:
        value = getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
    elif name in _BOOK_TOOLING:
        raise AttributeError(f"module 'gyrograv' has no attribute {name!r}: it is book tooling, "
                             f"now gyrobook.{name} (book/gyrobook)")
    else:
        raise AttributeError(f"module 'gyrograv' has no attribute {name!r}")
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS) | set(_MODULES))
