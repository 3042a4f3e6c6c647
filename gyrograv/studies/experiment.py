"""Monte Carlo experiments: a scenario, named estimators, observation times and seeds in, a tidy table out.

The chapters compare estimators the same way: for each observation time, simulate the
scenario's record once (noise-free), add a batch of seeded noise records, hand the whole batch
to every estimator, and compare each estimate of R with the truth. :func:`monte_carlo` is that
loop, once; it returns one row per (observation time, estimator, record), and
:func:`bias_rms` reduces it to the bias and RMS error per estimator and observation time.

An estimator here is any callable ``estimator(records, omega) -> R`` taking an (m, n) batch
and the frequency the scenario tells the estimator, and returning m estimates of R (NaN where
it cannot answer a record). The classes below make the book's estimators of that form from
the library's fits, so that a chapter names its estimators instead of writing them:

>>> from gyrograv.model.scenario import NOMINAL
>>> table = monte_carlo(NOMINAL, {"LSQ": LSQ(NOMINAL.sampling_step)}, [1.5, 3.0], records=20, seed=1)
>>> sorted(table.columns)
['R', 'error', 'estimator', 'periods', 'record']

The noise of observation time ``periods[i]`` is drawn from one ``numpy.random.default_rng(seed)``
in the order of ``periods`` (a batch of shape (records, n) each), so that every estimator sees
the same records and a study can be rerun exactly.

The small helpers at the end read such a study's curves: :func:`nearest` (the grid point
closest to an observation time), :func:`first_reaching` (the first observation time at which a
curve meets a target) and :func:`settled_from` (the first from which it stays there).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _validation as v
from .._display import to_uncertainty
from ..units import ARCSEC

__all__ = ["LSQ", "Kalman", "Compensated", "TrueCompensated", "PerRecord", "Joint", "MaximumLikelihood",
           "monte_carlo", "run_tasks", "bias_rms", "bias_rms_se", "to_uncertainty", "nearest", "first_reaching", "settled_from", "predicted_rms"]


@dataclass(frozen=True)
class LSQ:
    """The paper's least squares at the frequency it is told (:func:`gyrograv.fit_lsq`).

    Parameters
    ----------
    dt : float
        Sampling step, s.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> sc = gg.Scenario(precession_period=100.0)
    >>> rng = np.random.default_rng(0)
    >>> records = np.stack([sc.simulate_record(noise=True, rng=rng)[1] for _ in range(3)])
    >>> from gyrograv.studies.experiment import LSQ
    >>> R = LSQ(sc.sampling_step)(records, sc.omega_used)
    >>> R.shape
    (3,)
    """
    dt: float

    def __call__(self, records, omega):
        from ..estimators.lsq import fit_lsq
        return np.atleast_1d(fit_lsq(records, self.dt, omega).R)


@dataclass(frozen=True)
class Kalman:
    """A Kalman filter of :func:`gyrograv.kalman.fit_kalman`: ``variant`` and its options (``xi``,
    ``xi_sd``, ...) as there; the final state's R.

    Parameters
    ----------
    dt : float
        Sampling step, s.
    noise_sd : float
        The noise the filter assumes, rad.
    variant : str
        As :func:`gyrograv.kalman.fit_kalman`.
    options : dict
        Further keywords of :func:`gyrograv.kalman.fit_kalman`.

    Examples
    --------
    The static filter is least squares:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> sc = gg.Scenario(precession_period=100.0)
    >>> rng = np.random.default_rng(0)
    >>> records = np.stack([sc.simulate_record(noise=True, rng=rng)[1] for _ in range(3)])
    >>> from gyrograv.studies.experiment import LSQ, Kalman
    >>> R = Kalman(sc.sampling_step, noise_sd=sc.noise_sd)(records, sc.omega_used)
    >>> bool(np.allclose(R, LSQ(sc.sampling_step)(records, sc.omega_used), rtol=1e-9))
    True
    """
    dt: float
    noise_sd: float
    variant: str = "static"
    options: dict = field(default_factory=dict)

    def __call__(self, records, omega):
        from ..estimators.kalman import fit_kalman
        return np.atleast_1d(fit_kalman(records, self.dt, omega, noise_sd=self.noise_sd, variant=self.variant, **self.options).R)


@dataclass(frozen=True)
class Compensated:
    """LSQ with the paper's compensation as an instrument runs it (:func:`gyrograv.compensation.fit_compensated`),
    told what ``options`` say (``xi``, ``sources``, ...).

    Parameters
    ----------
    dt : float
        Sampling step, s.
    options : dict
        Keywords of :func:`gyrograv.compensation.fit_compensated`.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> sc = gg.Scenario(precession_period=100.0)
    >>> rng = np.random.default_rng(0)
    >>> records = np.stack([sc.simulate_record(noise=True, rng=rng)[1] for _ in range(3)])
    >>> from gyrograv.studies.experiment import Compensated
    >>> Compensated(sc.sampling_step, {"xi": sc.damping})(records, sc.omega_used).shape
    (3,)
    """
    dt: float
    options: dict = field(default_factory=dict)

    def __call__(self, records, omega):
        from ..estimators.compensation import fit_compensated
        return np.atleast_1d(fit_compensated(records, self.dt, omega, **self.options)[0].R)


@dataclass(frozen=True)
class TrueCompensated:
    """LSQ minus the first-order error terms evaluated with the scenario's true parameters: the ideal
    compensation the paper implies, which no instrument can run (it would need to know them).

    ``sources`` must be the sources the records were simulated with (:func:`monte_carlo`'s; default
    all of them): only their terms are subtracted, at the frequency the estimator is told.

    Parameters
    ----------
    scenario : Scenario
        The records' scenario (its true parameters).
    sources : tuple of str
        The sources the records were simulated with.

    Raises
    ------
    ValueError
        An unknown source.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> sc = gg.Scenario(precession_period=100.0)
    >>> rng = np.random.default_rng(0)
    >>> records = np.stack([sc.simulate_record(noise=True, rng=rng)[1] for _ in range(3)])
    >>> from gyrograv.studies.experiment import LSQ, TrueCompensated
    >>> ideal = TrueCompensated(sc)(records, sc.omega_used)
    >>> plain = LSQ(sc.sampling_step)(records, sc.omega_used)
    >>> bool(np.all(np.abs(ideal - sc.R) < np.abs(plain - sc.R)))
    True
    """
    scenario: Any
    sources: tuple = ("nonlinearity", "damping", "frequency_mismatch", "disturbance")

    def __post_init__(self):
        from ..model.scenario import RECORD_SOURCES
        unknown = set(self.sources) - set(RECORD_SOURCES)
        if unknown:
            raise ValueError(f"unknown sources {sorted(unknown)}; allowed: {sorted(RECORD_SOURCES)}")

    def __call__(self, records, omega):
        from ..estimators.errors import error_terms
        from ..estimators.lsq import fit_lsq
        sc, on = self.scenario, set(self.sources)
        terms = error_terms(np.shape(records)[-1], sc.sampling_step, omega, A=sc.amplitude, beta=sc.phase,
                            xi=sc.damping if "damping" in on else 0.0,
                            d_omega=sc.frequency_mismatch if "frequency_mismatch" in on else 0.0,
                            D=sc.disturbance_D if "disturbance" in on else 0.0, tau=sc.disturbance_tau)
        # the pendulum's sin(phi) ("nonlinearity" when simulating) brings both of its first-order terms
        kept = {"nonlinearity", "nonisochronism"} if "nonlinearity" in on else set()
        kept |= on & {"damping", "frequency_mismatch", "disturbance"}
        return np.atleast_1d(fit_lsq(records, sc.sampling_step, omega).R) - sum(terms[k] for k in terms if k in kept)


@dataclass(frozen=True)
class PerRecord:
    """A method that fits one record at a time, ``method(record, dt) -> result with .R`` (the classical
    turning-point and transit methods), run over a batch: NaN where it cannot answer a record
    (too few turning points, ...).

    Parameters
    ----------
    method : callable
        ``method(record, dt)`` returning a result with ``.R``.
    dt : float
        Sampling step, s.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> sc = gg.Scenario(precession_period=100.0)
    >>> rng = np.random.default_rng(0)
    >>> records = np.stack([sc.simulate_record(noise=True, rng=rng)[1] for _ in range(3)])
    >>> from gyrograv.studies.experiment import PerRecord
    >>> PerRecord(gg.fit_turning_points, sc.sampling_step)(records, sc.omega_used).shape
    (3,)
    """
    method: Any
    dt: float

    def __call__(self, records, omega):
        out = []
        for r in np.atleast_2d(records):
            try:
                out.append(self.method(r, self.dt).R)
            except ValueError:
                out.append(np.nan)
        return np.array(out)


@dataclass(frozen=True)
class Joint:
    """The warm-started joint fit of a batch (:func:`gyrograv.joint.fit_joint_batch`) with ``options``
    (``disturbance=True``, ...); NaN where a fit does not converge. With ``fallback=True`` (only
    with the disturbance modelled) every record whose fit did not converge (most often: D and tau
    cannot be identified) is fitted again without the disturbance. Every search starts from the
    fit of one reference record: the batch's mean, unless the caller passes another
    (:func:`monte_carlo` passes the mean of the whole batch, also when it fits only some records).

    Parameters
    ----------
    dt : float
        Sampling step, s.
    options : dict
        Keywords of :func:`gyrograv.joint.fit_joint_batch`.
    fallback : bool
        Refit without the disturbance where a fit with it does not converge.

    Raises
    ------
    ValueError
        ``fallback`` without ``disturbance=True`` in ``options``.

    Examples
    --------
    The joint fit estimates the damping that biases least squares:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> sc = gg.Scenario(precession_period=100.0)
    >>> rng = np.random.default_rng(0)
    >>> records = np.stack([sc.simulate_record(noise=True, rng=rng)[1] for _ in range(3)])
    >>> from gyrograv.studies.experiment import LSQ, Joint
    >>> joint = Joint(sc.sampling_step)(records, sc.omega_used)
    >>> plain = LSQ(sc.sampling_step)(records, sc.omega_used)
    >>> bool(np.all(np.abs(joint - sc.R) < np.abs(plain - sc.R)))
    True
    """
    dt: float
    options: dict = field(default_factory=dict)
    fallback: bool = False

    def __post_init__(self):
        if self.fallback and not self.options.get("disturbance"):
            raise ValueError("fallback=True falls back from disturbance=True: pass options={'disturbance': True}")

    def _fit(self, records, omega, options, reference):
        from ..estimators.joint import fit_joint_batch
        fits = fit_joint_batch(records, self.dt, omega, raise_on_failure=False, reference=reference, **options)
        return np.array([f.R if f.converged else np.nan for f in fits])

    def __call__(self, records, omega, reference=None):
        """R of each record; every search starts from the fit of ``reference`` (default the records'
        mean), the refits of the fallback too."""
        records = np.atleast_2d(records)
        if reference is None:
            reference = records.mean(axis=0)
        R = self._fit(records, omega, self.options, reference)
        failed = np.isnan(R)
        if self.fallback and failed.any():
            R[failed] = self._fit(records[failed], omega, {k: x for k, x in self.options.items() if k != "disturbance"},
                                  reference)
        return R


@dataclass(frozen=True)
class MaximumLikelihood:
    """Maximum likelihood with the frequency and the damping unknown: the joint fit of the batch without
    the constraint xi >= 0 (tested equal to :func:`gyrograv.joint.ml_estimate` record by record).

    Parameters
    ----------
    dt : float
        Sampling step, s.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> sc = gg.Scenario(precession_period=100.0)
    >>> rng = np.random.default_rng(0)
    >>> records = np.stack([sc.simulate_record(noise=True, rng=rng)[1] for _ in range(3)])
    >>> from gyrograv.studies.experiment import MaximumLikelihood
    >>> MaximumLikelihood(sc.sampling_step)(records, sc.omega_used).shape
    (3,)
    """
    dt: float

    def __call__(self, records, omega, reference=None):
        """R of each record; the searches start from the fit of ``reference`` (default the records' mean)."""
        from ..estimators.joint import fit_joint_batch
        fits = fit_joint_batch(records, self.dt, omega, nonnegative_damping=False, raise_on_failure=False,
                               reference=reference)
        return np.array([f.R if f.converged else np.nan for f in fits])


def monte_carlo(scenario, estimators: dict, periods, *, records: int, seed: int, sources=None, indices=None,
                executor=None):
    """Every estimator on the same seeded noise records of ``scenario``, at each observation time.

    Parameters
    ----------
    scenario : gyrograv.scenario.Scenario
        The motion, its noise and the frequency each estimator is told.
    estimators : dict
        Name -> callable ``(records, omega) -> R`` (the classes of this module, or any such).
    periods : sequence of float
        Observation times T_C / T0.
    records : int
        Noise records per observation time.
    seed : int
        Seed of the one generator the noise is drawn from (in the order of ``periods``).
    sources : tuple of str, optional
        The error sources switched on in the simulated motion (:meth:`Scenario.simulate_record`); default
        all of them.
    indices : sequence of int, optional
        Only these records of each observation time (0 to ``records`` - 1, each once), default
        all. The noise is drawn as for the whole study, and an estimator whose call takes a
        keyword ``reference`` (:class:`Joint`, :class:`MaximumLikelihood`: where the searches
        start) is passed the mean of the whole batch, so that a record's answer does not
        depend on which others are asked for (tested): how a stored study is checked against
        the code, a few records at a time.
    executor : concurrent.futures.Executor, optional
        Where the estimator calls run, one task per (observation time, estimator). Default: a
        process pool over the machine's cores, made and shut down by this call (the estimators
        must then pickle, as the classes of this module do; one task runs in this process). Any
        executor gives the same rows: ``ThreadPoolExecutor()`` for estimators that are closures,
        ``dask.distributed.Client().get_executor()`` for a cluster. The noise is drawn here, in
        this process, before any task starts.

    Returns
    -------
    pandas.DataFrame
        One row per observation time, estimator and record, in that order: ``periods``,
        ``estimator``, ``record`` (0 .. records-1, or the sorted ``indices``), ``R`` and ``error``
        (R - truth), both in radians.

    Examples
    --------
    Eight records of one observation time, one estimator (one task, run in this process):

    >>> import gyrograv as gg
    >>> from gyrograv.studies.experiment import LSQ, monte_carlo
    >>> sc = gg.Scenario(precession_period=100.0)
    >>> table = monte_carlo(sc, {"LSQ": LSQ(sc.sampling_step)}, [3.0], records=8, seed=1)
    >>> len(table), sorted(table.columns)
    (8, ['R', 'error', 'estimator', 'periods', 'record'])
    """
    import pandas as pd

    if not isinstance(estimators, dict) or not estimators or not all(callable(e) for e in estimators.values()):
        raise ValueError("estimators must be a non-empty dict of name -> callable(records, omega)")
    if isinstance(records, bool) or not isinstance(records, (int, np.integer)) or records < 1:
        raise ValueError(f"records must be a positive integer, got {records!r}")
    index = v.record_indices(indices, int(records))
    m = index.size
    periods = [v.positive_finite(P, "periods") for P in np.atleast_1d(np.asarray(periods, dtype=float))]
    rng = np.random.default_rng(seed)
    kwargs = {} if sources is None else {"sources": tuple(sources)}
    columns = {"periods": [], "estimator": [], "record": [], "R": []}
    tasks, labels = [], []
    for P in periods:
        t, clean, omega = scenario.simulate_record(P, **kwargs)
        batch = clean + rng.normal(0.0, scenario.noise_sd, size=(int(records), t.size))
        chosen = batch if indices is None else batch[index]
        mean = None
        for name, estimate in estimators.items():
            if _takes_reference(estimate):
                mean = batch.mean(axis=0) if mean is None else mean
                tasks.append((_with_reference, (estimate, chosen, omega, mean)))
            else:
                tasks.append((estimate, (chosen, omega)))
            labels.append((P, name))
    for (P, name), R in zip(labels, run_tasks(tasks, executor)):
        R = np.asarray(R, dtype=float)
        if R.shape != (m,):
            raise ValueError(f"estimator {name!r} returned shape {R.shape} for {m} records")
        columns["periods"].extend([P] * m)
        columns["estimator"].extend([name] * m)
        columns["record"].extend(index.tolist())
        columns["R"].extend(R)
    table = pd.DataFrame(columns)
    table["error"] = table["R"] - scenario.R
    return table


def _takes_reference(estimate) -> bool:
    """Whether ``estimate`` takes the keyword ``reference`` (the record its searches start from)."""
    import inspect

    try:
        return "reference" in inspect.signature(estimate).parameters
    except (TypeError, ValueError):   # a callable without a signature (a builtin)
        return False


def _with_reference(estimate, records, omega, reference):
    """One task of :func:`monte_carlo`: ``estimate(records, omega, reference=reference)``."""
    return estimate(records, omega, reference=reference)


def run_tasks(tasks, executor=None) -> list:
    """``[f(*args) for f, args in tasks]``, computed on ``executor``, in the order of ``tasks``.

    ``executor`` is any :class:`concurrent.futures.Executor`. With None, a process pool over the
    cores this process may run on (its CPU affinity, at most one process per task, forked so that nothing is
    imported again) is made for the call and shut down after it; a single task, or a machine of
    one core, runs in this process. Every task's callable and arguments must then pickle: an
    estimator that does not is refused with a hint, before any work starts.

    Parameters
    ----------
    tasks : sequence of (callable, tuple)
    executor : concurrent.futures.Executor, optional

    Returns
    -------
    list

    Raises
    ------
    ValueError
        A task that does not pickle, where it must.

    Examples
    --------
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> from gyrograv.studies.experiment import run_tasks
    >>> with ThreadPoolExecutor(2) as pool:
    ...     run_tasks([(max, (1, 2)), (min, (1, 2))], executor=pool)
    [2, 1]
    """
    tasks = list(tasks)
    if executor is not None:
        if not (callable(getattr(executor, "submit", None))):
            raise ValueError(f"executor must be a concurrent.futures.Executor (with submit), got {executor!r}")
        futures = [executor.submit(f, *args) for f, args in tasks]
        return [future.result() for future in futures]
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    workers = min(len(tasks), cores)
    if workers <= 1:
        return [f(*args) for f, args in tasks]
    import multiprocessing
    import pickle
    from concurrent.futures import ProcessPoolExecutor

    for f, _ in tasks:
        try:
            pickle.dumps(f)
        except (pickle.PicklingError, AttributeError, TypeError) as exc:
            raise ValueError(f"{f!r} cannot be sent to another process ({exc}); pass executor="
                             "concurrent.futures.ThreadPoolExecutor() to run it in this one") from None
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
        return run_tasks(tasks, pool)



def _errors(table, unit: float):
    """(estimator, [its errors at each observation time, in ``unit``]) for every estimator of a
    :func:`monte_carlo` table, in the table's order."""
    for name in dict.fromkeys(table["estimator"]):
        rows = table[table["estimator"] == name]
        yield name, [np.asarray(group["error"], dtype=float) / unit for _, group in rows.groupby("periods", sort=False)]

def bias_rms(table, unit: float = ARCSEC):
    """Bias and RMS error of each estimator at each observation time of a :func:`monte_carlo` table.

    Returns two dicts, estimator name -> array over the table's observation times (in the
    table's order), in ``unit`` (default arcseconds). Like the mean it is, a bias or RMS is NaN
    where any record of its batch is NaN: an estimator that refused a record has no RMS there.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`monte_carlo` table.
    unit : float
        The unit of the results, rad (default one arcsecond).

    Returns
    -------
    tuple of dict

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.studies.experiment import LSQ, bias_rms, monte_carlo
    >>> sc = gg.Scenario(precession_period=100.0)
    >>> table = monte_carlo(sc, {"LSQ": LSQ(sc.sampling_step)}, [3.0], records=8, seed=1)
    >>> bias, rms = bias_rms(table)
    >>> bool(rms["LSQ"][0] >= abs(bias["LSQ"][0]))
    True
    """
    bias, rms = {}, {}
    for name, errors in _errors(table, unit):
        bias[name] = np.array([np.mean(e) for e in errors])
        rms[name] = np.array([np.sqrt(np.mean(e ** 2)) for e in errors])
    return bias, rms


def bias_rms_se(table, unit: float = ARCSEC):
    """The Monte Carlo standard errors of :func:`bias_rms`'s bias and RMS error, per estimator and
    observation time: what the statistics would scatter by from one seed to another.

    The bias's is sd(e) / sqrt(m); the RMS's, by the delta method, sd(e^2) / (2 RMS sqrt(m)), over
    the m records of the batch (NaN where any record is NaN, as in :func:`bias_rms`). A statistic
    printed to the leading digit of its standard error (:func:`to_uncertainty`) prints the same for
    every seed's last bits and every processor's.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`monte_carlo` table.
    unit : float
        The unit of the results, rad (default one arcsecond).

    Returns
    -------
    tuple of dict
        (bias standard errors, RMS standard errors), estimator name -> array over the observation times.

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.studies.experiment import LSQ, bias_rms_se, monte_carlo
    >>> sc = gg.Scenario(precession_period=100.0)
    >>> table = monte_carlo(sc, {"LSQ": LSQ(sc.sampling_step)}, [3.0], records=8, seed=1)
    >>> bias_se, rms_se = bias_rms_se(table)
    >>> bool(0 < bias_se["LSQ"][0] < 1)
    True
    """
    bias_se, rms_se = {}, {}
    for name, errors in _errors(table, unit):
        bias_se[name] = np.array([np.std(e) / math.sqrt(e.size) for e in errors])
        rms_se[name] = np.array([np.std(e ** 2) / (2 * math.sqrt(np.mean(e ** 2)) * math.sqrt(e.size)) for e in errors])
    return bias_se, rms_se


def nearest(grid, value) -> int:
    """Index of the point of ``grid`` closest to ``value``.

    Parameters
    ----------
    grid : array_like
    value : float

    Returns
    -------
    int

    Examples
    --------
    >>> from gyrograv.studies.experiment import nearest
    >>> nearest([1.0, 2.0, 3.0], 2.4)
    1
    """
    grid = np.asarray(grid, dtype=float)
    if grid.ndim != 1 or grid.size == 0:
        raise ValueError("grid must be a non-empty 1-D array")
    return int(np.argmin(np.abs(grid - v.finite_real(value, "value"))))


def first_reaching(grid, series, target: float, where=None) -> float:
    """The first point of ``grid`` at which ``series <= target`` (only among ``where``, a boolean mask,
    if given); ``inf`` if there is none.

    Parameters
    ----------
    grid, series : array_like, (k,)
    target : float
    where : array_like of bool, (k,), optional

    Returns
    -------
    float

    Examples
    --------
    >>> from gyrograv.studies.experiment import first_reaching
    >>> first_reaching([1.0, 2.0, 3.0], [5.0, 1.0, 0.5], 1.0)
    2.0
    """
    grid, series = np.asarray(grid, dtype=float), np.asarray(series, dtype=float)
    mask = np.ones(grid.shape, bool) if where is None else np.asarray(where, dtype=bool)
    ok = np.flatnonzero(series[mask] <= target)
    return float(grid[mask][ok[0]]) if ok.size else math.inf


def settled_from(grid, series, target: float) -> float:
    """The first point of ``grid`` from which ``series`` stays finite and at or below ``target`` to the
    end of the grid; ``inf`` if it never settles there.

    Parameters
    ----------
    grid, series : array_like, (k,)
    target : float

    Returns
    -------
    float

    Examples
    --------
    >>> from gyrograv.studies.experiment import settled_from
    >>> settled_from([1.0, 2.0, 3.0], [1.0, 5.0, 0.5], 1.0)
    3.0
    """
    grid, series = np.asarray(grid, dtype=float), np.asarray(series, dtype=float)
    ok = np.isfinite(series) & (series <= target)
    for i in range(grid.size):
        if ok[i:].all():
            return float(grid[i])
    return math.inf


def predicted_rms(scenario, observation_periods: float, unit: float = ARCSEC) -> float:
    """RMS error of the uncompensated LSQ estimate predicted without simulation: the first-order bias of
    the five sources (:func:`gyrograv.errors.summed_error`) and the noise-limited spread
    sigma_R (the cofactor inverse, in 40 digits) added in quadrature, in ``unit``.

    Parameters
    ----------
    scenario : Scenario
    observation_periods : float
    unit : float
        rad (default one arcsecond).

    Returns
    -------
    float

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.studies.experiment import predicted_rms
    >>> round(predicted_rms(gg.NOMINAL, 3.0), 1)
    12.1
    """
    from ..estimators.cofactor import cramer_inverse
    from ..estimators.errors import summed_error
    sc = scenario
    n = sc.n_samples(observation_periods)
    bias = summed_error(sc, observation_periods)
    spread = sc.noise_sd * math.sqrt(cramer_inverse(n, sc.omega_used * sc.sampling_step, dps=40)[0][0, 0])
    return math.hypot(bias, spread) / unit
