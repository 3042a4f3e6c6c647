"""The interface every result here shares: ``R``, ``standard_error``, ``parameters``, ``standard_errors``,
``converged``, ``fitted(t)`` and ``summary()``.

Each estimator returns its own result type, with what only it knows (the Kalman filter's state
history, the joint fit's covariance, the classical methods' readings), and every one of them
also answers the same questions in the same words, so that code written for one estimator
runs on any other:

``R``
    The estimate of R, radians: a float for one record, an array of shape (m,) for a batch
    (one row per record).
``standard_error``
    Its standard error, radians, shaped like ``R``, computed by the estimator that made the
    result and under the assumption that estimator states (white noise for least squares and
    the joint fit, the told noise for the Kalman filter, the scatter of the parts for the
    classical methods, the noise model chosen from the residuals for
    :class:`gyrograv.recording.Fit`); NaN or inf where none can be given.
``parameters``
    A dict, name -> value, of every parameter the result reports, R first (radians, seconds,
    rad/s, 1/s; a batch gives arrays of shape (m,)).
``standard_errors``
    A dict with the same keys as ``parameters``: each parameter's standard error, under the same
    assumption as ``standard_error`` (``standard_errors["R"]`` is ``standard_error``). NaN where
    none can exist, and each result type's docstring says where and why.
``converged``
    Whether the estimator met its own checks (a bool, or an array (m,) for a batch). An
    estimator with nothing to iterate (least squares, the filters, the classical reductions)
    reports True: its failures raise instead.
``fitted(t)``
    The fitted signal at the times ``t`` (s), through the one model of :mod:`gyrograv.model`
    (:func:`gyrograv.model.signal`): shape (len(t),) for one record, (m, len(t)) for a batch.
    Methods that fit no curve (the turning-point and transit methods) raise ``ValueError``.
``summary()``
    A readable report in the manner of lmfit's ``fit_report``: every parameter with its
    standard error, each value printed to the digits its standard error supports
    (:func:`gyrograv._display.measured`), angles in arcseconds.

**One clock.** ``fitted(t)`` takes times on the *input's* clock: the clock of the times the
estimator was given. An estimator given the stamps ``t`` (any epoch) keeps their first value as
the result's ``epoch`` and takes stamps on that same clock, so ``psi - result.fitted(t)`` are the
residuals for every estimator, whatever the epoch. An estimator given only a step ``dt`` counts
seconds from the first sample (epoch 0). The model inside is always referred to the first
sample (t - epoch): Ac and As are the oscillation's components there.

:class:`Result` is the base class that says so; :func:`is_result` checks an object against it.
"""

from __future__ import annotations

__all__ = ["Result", "is_result", "INTERFACE"]

INTERFACE = ("R", "standard_error", "parameters", "standard_errors", "converged", "fitted", "summary")
"""The names every result has (module docstring)."""


class Result:
    """The shared interface of the results (module docstring): ``R``, ``standard_error``,
    ``parameters``, ``standard_errors``, ``converged``, ``fitted(t)`` and ``summary()``.

    Subclasses define all of them (as fields or properties); this class holds no data.

    Attributes
    ----------
    R : float or ndarray
        The estimate of R, radians: a float for one record, shape (m,) for a batch of m.
    standard_error : float or ndarray
        Its standard error, radians, shaped like ``R``, under the assumption of the estimator
        that made the result (module docstring); NaN or inf where none can be given.
    parameters : dict
        Name -> value of every parameter the result reports, R first (radians, seconds, rad/s,
        1/s; arrays (m,) for a batch).
    standard_errors : dict
        The same keys: each parameter's standard error, in its units (NaN where none exists).
    converged : bool or ndarray of bool
        Whether the estimator met its own checks (True for one with nothing to iterate).

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> from gyrograv.result import is_result
    >>> t = np.arange(300.0)
    >>> est = gg.fit_lsq(1e-4 + 1e-2 * np.sin(2 * np.pi * t / 100), 1.0, 2 * np.pi / 100)
    >>> is_result(est), sorted(est.parameters) == sorted(est.standard_errors)
    (True, True)
    """

    __slots__ = ()

    def fitted(self, t):
        """The fitted signal at times ``t`` (s, on the input's clock: module docstring)."""
        raise NotImplementedError(f"{type(self).__name__} does not define fitted(t)")

    def summary(self) -> str:
        """A readable report: every parameter with its standard error, angles in arcseconds."""
        raise NotImplementedError(f"{type(self).__name__} does not define summary()")


def is_result(obj) -> bool:
    """Whether ``obj`` answers the shared interface: it has every name of :data:`INTERFACE`, with
    ``fitted`` and ``summary`` callable.

    The names are looked up on the type (or the instance's own fields), so that asking does not
    compute a lazy property such as a batch's standard error.

    Parameters
    ----------
    obj : object

    Returns
    -------
    bool

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> from gyrograv.result import is_result
    >>> t = np.arange(10.0)
    >>> is_result(gg.fit_lsq(np.sin(t), 1.0, 1.0)), is_result(1.0)
    (True, False)
    """
    kind = type(obj)   # looked up on the type: reading a property (a lazy standard error) would compute it
    return all(hasattr(kind, name) or name in getattr(obj, "__dict__", {}) for name in INTERFACE) \
        and callable(getattr(kind, "fitted", None)) and callable(getattr(kind, "summary", None))
