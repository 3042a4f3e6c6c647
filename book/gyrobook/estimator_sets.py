"""The estimators that chapters 4 and 5 compare by Monte Carlo, made here so that the stored studies
(:mod:`gyrobook.stored`) and the chapters use the same ones.

A chapter calls the function of its set and prints what it got (:func:`describe`); ``make studies``
calls the same function to run the study once. Each study's file holds the description of every
estimator it ran, and a study whose estimators are described otherwise than this code describes
them is refused as made with other parameters.
"""

from __future__ import annotations

import dataclasses

from gyrograv import classical
from gyrograv.model.scenario import NOMINAL
from gyrograv.studies import experiment


def chapter4(scenario=NOMINAL, told_xi: float = 0.0) -> dict:
    """Chapter 4's five estimators: LSQ, the three Kalman filters, maximum likelihood.

    Parameters
    ----------
    scenario : gyrograv.model.scenario.Scenario
        Its sampling step and noise are what the estimators are told.
    told_xi : float
        The damping the oscillator filter is told, 1/s (0 on the exact model, the true damping on
        the nominal records).

    Returns
    -------
    dict
        Name -> estimator of :mod:`gyrograv.studies.experiment`, in the order the chapter prints them.

    Examples
    --------
    >>> from gyrobook.estimator_sets import chapter4
    >>> list(chapter4())
    ['LSQ', 'KF static', 'KF oscillator', 'UKF (omega, xi)', 'ML (omega, xi)']
    """
    dt = scenario.sampling_step
    return {
        "LSQ": experiment.LSQ(dt),
        "KF static": experiment.Kalman(dt, scenario.noise_sd),
        "KF oscillator": experiment.Kalman(dt, scenario.noise_sd, "oscillator", {"xi": told_xi}),
        "UKF (omega, xi)": experiment.Kalman(dt, scenario.noise_sd, "ukf", {"xi": 0.0, "xi_sd": 1e-4}),
        # ML: the unconstrained joint fit of chapter 5 over the batch (tested equal to joint.ml_estimate record by record)
        "ML (omega, xi)": experiment.MaximumLikelihood(dt),
    }


def chapter5(scenario=NOMINAL) -> dict:
    """Chapter 5's six estimators: the paper's LSQ with and without the compensation an instrument can
    run, the two classical methods, and the joint fit without and with the disturbance.

    Parameters
    ----------
    scenario : gyrograv.model.scenario.Scenario
        Its sampling step, and its damping (told 10 % off, as a calibration would give it).

    Returns
    -------
    dict
        Name -> estimator of :mod:`gyrograv.studies.experiment`, in the order the chapter prints them.

    Examples
    --------
    >>> from gyrobook.estimator_sets import chapter5
    >>> len(chapter5())
    6
    """
    dt = scenario.sampling_step
    told = dict(xi=1.1 * scenario.damping, sources=("nonlinearity", "damping", "nonisochronism"))  # chapter 3's instrument
    return {
        "LSQ (paper)": experiment.LSQ(dt),
        "LSQ + compensation (instrument)": experiment.Compensated(dt, told),
        "turning points": experiment.PerRecord(classical.fit_turning_points, dt),  # NaN where a record has too few turning points
        "transits": experiment.PerRecord(classical.fit_transit, dt),
        "joint (omega, xi)": experiment.Joint(dt),                                 # NaN where a fit does not converge
        # with the disturbance; without it for the records that cannot identify D and tau
        "joint (omega, xi, D, tau)": experiment.Joint(dt, {"disturbance": True}, fallback=True),
    }


SETS = {
    "chapter 4, exact model": lambda: chapter4(NOMINAL, told_xi=0.0),
    "chapter 4, nominal": lambda: chapter4(NOMINAL, told_xi=NOMINAL.damping),
    "chapter 5": lambda: chapter5(NOMINAL),
}
"""The sets by the name a stored study gives them: name -> a function of no arguments that makes the set."""


def describe(estimator) -> str:
    """An estimator as a line of text that says everything it computes with: its class and fields,
    a function by its module and name (a repr would show its address), floats exactly.

    Parameters
    ----------
    estimator : object
        An estimator of :mod:`gyrograv.studies.experiment` (a dataclass), or any callable.

    Returns
    -------
    str

    Examples
    --------
    >>> from gyrograv.studies.experiment import LSQ
    >>> from gyrobook.estimator_sets import describe
    >>> describe(LSQ(1.0))
    'LSQ(dt=1.0)'
    """
    if dataclasses.is_dataclass(estimator) and not isinstance(estimator, type):
        fields = ", ".join(f"{f.name}={_value(getattr(estimator, f.name))}" for f in dataclasses.fields(estimator))
        return f"{type(estimator).__name__}({fields})"
    return _value(estimator)


def _value(x) -> str:
    if isinstance(x, dict):
        return "{" + ", ".join(f"{k!r}: {_value(x[k])}" for k in x) + "}"
    if isinstance(x, (tuple, list)):
        inner = ", ".join(_value(y) for y in x)
        return f"({inner}{',' if len(x) == 1 else ''})" if isinstance(x, tuple) else f"[{inner}]"
    if callable(x) and hasattr(x, "__qualname__"):
        return f"{x.__module__}.{x.__qualname__}"
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return describe(x)
    return repr(x)
