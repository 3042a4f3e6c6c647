"""One record, checked once: its samples, their times from the first sample, the epoch and the step.

A public function of the library checks what it is given (:mod:`gyrograv._validation`) and hands
the checked record to kernels that trust it and check nothing again, as scipy's ``curve_fit``
checks its data once and hands it to MINPACK. :class:`Record` is that checked record:
:meth:`Record.checked` builds it from what a user gives (samples, and stamps ``t`` or a step
``dt``); the default route (:func:`gyrograv.recordings.recording.fit_recording`) builds it once
and passes it on, and a record with samples dropped (spikes) is :meth:`Record.kept`, built
without a second check.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _validation as v

__all__ = ["Record"]


@dataclass(frozen=True, eq=False)
class Record:
    """A checked record (module docstring): build it with :meth:`Record.checked`.

    Attributes
    ----------
    samples : numpy.ndarray, (n,)
        The samples, radians: finite floats, read-only.
    t : numpy.ndarray, (n,)
        Their times from the first sample, s: t[0] = 0, strictly increasing, read-only.
    epoch : float
        The first sample's time on the input's clock, s (0 for a record given by its step).
    step : float or None
        The uniform step, s, where the record has one (given ``dt``, or stamps whose steps agree
        to :data:`gyrograv._validation.UNIFORM_TOLERANCE`), else None.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.record import Record
    >>> r = Record.checked(np.array([0.1, 0.2, 0.15, 0.05]), t=np.array([100.0, 101.0, 102.0, 103.0]))
    >>> r.n, r.epoch, r.step, r.t.tolist()
    (4, 100.0, 1.0, [0.0, 1.0, 2.0, 3.0])
    >>> r.kept(np.array([True, False, True, True])).t.tolist()
    [0.0, 2.0, 3.0]
    """

    samples: np.ndarray
    t: np.ndarray
    epoch: float = 0.0
    step: float | None = None

    @classmethod
    def checked(cls, psi, t=None, dt=None, *, name: str = "psi") -> Record:
        """The record of samples ``psi`` at stamps ``t`` or step ``dt`` (exactly one of them), checked.

        Parameters
        ----------
        psi : array_like, (n,)
            The samples, radians.
        t : array_like, (n,), optional
            Their stamps as logged, s: finite, strictly increasing, any epoch.
        dt : float, optional
            Instead: the uniform step, s.
        name : str
            The samples' name in error messages.

        Returns
        -------
        Record

        Raises
        ------
        ValueError
            Samples that are not one finite record of at least three, stamps that are not finite
            and strictly increasing or not one per sample, a step that is not > 0, or both or
            neither of ``t`` and ``dt``.
        """
        samples = v.checked_record(psi, name)
        if samples.ndim != 1:
            raise ValueError(f"{name} must be one record of shape (n,), got shape {samples.shape}")
        times, epoch, step = v.time_grid(samples.size, dt, t)
        return cls.trusted(samples, times, epoch, step)

    @classmethod
    def trusted(cls, samples: np.ndarray, t: np.ndarray, epoch: float = 0.0, step: float | None = None) -> Record:
        """A record from arrays already checked (a kernel's own, or :mod:`gyrograv._validation`'s): no check.

        ``samples``, ``t``, ``epoch`` and ``step`` are the fields, as the class describes them (``t``
        from the first sample). The arrays are made read-only (copies, where they were writable), so that no kernel changes a
        record another holds.
        """
        samples, t = _frozen(samples), _frozen(t)
        return cls(samples, t, float(epoch), None if step is None else float(step))

    @property
    def n(self) -> int:
        """The number of samples."""
        return int(self.samples.size)

    @property
    def stamps(self) -> np.ndarray:
        """The samples' times on the input's clock, s (``t + epoch``)."""
        return self.t + self.epoch

    def kept(self, keep) -> Record:
        """The record without the samples where ``keep`` is False, its clock starting again at its first kept
        sample (the epoch moves with it); no check, as dropping samples keeps a record valid.

        Parameters
        ----------
        keep : numpy.ndarray of bool, (n,)
            Which samples to keep (at least one).

        Returns
        -------
        Record
            The same record where every sample is kept; its step None where samples were dropped
            (a gap is no uniform step).
        """
        keep = np.asarray(keep, dtype=bool)
        if keep.all():
            return self
        t = self.t[keep]
        shift = float(t[0])
        return Record.trusted(self.samples[keep], t - shift, self.epoch + shift, None)


def _frozen(a: np.ndarray) -> np.ndarray:
    """``a`` read-only: a copy where it is writable (the caller's array is never frozen under it)."""
    a = np.asarray(a, dtype=float)
    if a.flags.writeable:
        a = a.copy()
        a.flags.writeable = False
    return a
