"""The interface every result here shares: ``R``, ``standard_error``, ``fitted(t)`` and ``summary()``.

Each estimator returns its own result type, with what only it knows (the Kalman filter's state
history, the joint fit's covariance, the classical methods' readings), and every one of them
also answers the same four questions in the same words, so that code written for one estimator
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
``fitted(t)``
    The fitted signal at the times ``t`` (s), through the one model of :mod:`gyrograv.model`
    (:func:`gyrograv.model.signal`): shape (len(t),) for one record, (m, len(t)) for a batch.
    Methods that fit no curve (the turning-point and transit methods) raise ``ValueError``.
``summary()``
    A readable report in arcseconds.

:class:`Result` is the base class that says so; :func:`is_result` checks an object against it.
"""

from __future__ import annotations

__all__ = ["Result", "is_result", "INTERFACE"]

INTERFACE = ("R", "standard_error", "fitted", "summary")
"""The names every result has (module docstring)."""


class Result:
    """The shared interface of the results (module docstring): ``R``, ``standard_error``,
    ``fitted(t)`` and ``summary()``. Subclasses define all four; this class holds no data."""

    __slots__ = ()

    def fitted(self, t):
        """The fitted signal at times ``t`` (s)."""
        raise NotImplementedError(f"{type(self).__name__} does not define fitted(t)")

    def summary(self) -> str:
        """A readable report in arcseconds."""
        raise NotImplementedError(f"{type(self).__name__} does not define summary()")


def is_result(obj) -> bool:
    """Whether ``obj`` answers the shared interface: it has every name of :data:`INTERFACE`, with
    ``fitted`` and ``summary`` callable.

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
