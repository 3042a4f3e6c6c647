"""Input checks shared by every public function.

Each check raises :class:`ValueError` with a message that names the argument,
says what was received and what is allowed, so that nothing downstream ever
returns NaN silently.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

MIN_SAMPLES = 3
"""Fewest samples for which model (4) can be identified (three unknowns)."""

MAX_SAMPLES = 10**9
"""Most samples a count ``n`` may give: the arrays of a larger record would not fit in memory."""


def positive_finite(value, name: str) -> float:
    """Return ``value`` as a float, requiring a finite number > 0."""
    x = _real_scalar(value, name)
    if not x > 0.0:
        raise ValueError(f"{name} must be > 0, got {x!r}")
    return x


def finite_real(value, name: str) -> float:
    """Return ``value`` as a float, requiring a finite real number."""
    return _real_scalar(value, name)


def nonnegative_finite(value, name: str) -> float:
    """Return ``value`` as a float, requiring a finite number >= 0."""
    x = _real_scalar(value, name)
    if x < 0.0:
        raise ValueError(f"{name} must be >= 0, got {x!r}")
    return x


def sample_count(value, name: str = "n") -> int:
    """Return ``value`` as an int, requiring an integer >= 3."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer >= {MIN_SAMPLES}, got {value!r}")
    n = int(value)
    if n > MAX_SAMPLES:
        raise ValueError(f"{name} must be at most {MAX_SAMPLES:.0e} samples (about a year at 10 Hz), got a number of "
                         f"{len(str(n))} digits")
    if n < MIN_SAMPLES:
        raise ValueError(
            f"{name} must be >= {MIN_SAMPLES}: model (4) has three unknowns "
            f"(R, Ac, As), got {name}={n}"
        )
    return n


def checked_record(psi, name: str = "psi") -> np.ndarray:
    """Return ``psi``, a record or a batch of records, checked, as a float array of shape ``(n,)`` or ``(m, n)``.

    Requires at least three samples per record, at least one record, and
    only finite values.
    """
    arr = real_array(psi, name, "an array of real numbers (radians)")
    if arr.ndim not in (1, 2):
        raise ValueError(
            f"{name} must be one record of shape (n,) or a batch of shape (m, n), "
            f"got an array with shape {arr.shape}"
        )
    if arr.size == 0:
        raise ValueError(f"{name} is empty (shape {arr.shape}); a record needs >= {MIN_SAMPLES} samples")
    n = arr.shape[-1]
    if n < MIN_SAMPLES:
        raise ValueError(
            f"{name} has {n} samples per record; model (4) has three unknowns and "
            f"needs >= {MIN_SAMPLES}"
        )
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))
        raise ValueError(
            f"{name} contains {len(bad)} NaN or infinite sample(s), first at index "
            f"{tuple(int(i) for i in bad[0])}; every sample must be finite"
        )
    return arr


MAX_ANGLE = 1e100
"""Largest absolute value of a record, rad, that the estimators which do not rescale it take (and
:func:`gyrograv.recordings.recording.fit_recording`): far outside any angle, and where the squares
and products of their sums (of readings times times, over the samples) stay finite."""


def bounded_angles(arr: np.ndarray, name: str, where: str) -> np.ndarray:
    """``arr``, a finite array already checked, refused with a ValueError naming ``name`` if its largest
    absolute value exceeds :data:`MAX_ANGLE` rad (``where``: what overflows beyond it)."""
    largest = max(float(arr.max()), -float(arr.min())) if arr.size else 0.0
    if largest > MAX_ANGLE:
        raise ValueError(f"{name} must be in radians: the largest |value| is {largest:.3g}, beyond {MAX_ANGLE:g} rad, "
                         f"where {where} (scale it, and the result, yourself if it is right)")
    return arr


def angle(value, name: str) -> float:
    """Return ``value`` as a float, requiring a finite angle of at most :data:`MAX_ANGLE` rad in magnitude
    (an amplitude such as a disturbance's D: beyond it its products with the times overflow)."""
    x = _real_scalar(value, name)
    if not abs(x) <= MAX_ANGLE:
        raise ValueError(f"{name} must be an angle in radians, |{name}| <= {MAX_ANGLE:g}, got {x!r}")
    return x


def real_array(value, name: str, what: str) -> np.ndarray:
    """``value`` as a float array, refusing what would be silently misread as numbers.

    Refused with a ``ValueError`` naming ``name``: a masked array with masked entries (the mask
    would be ignored: drop those samples, and give the others' times with ``t``); complex numbers
    (the imaginary part would be dropped); booleans, date-times, time deltas and strings (they
    convert to numbers that mean something else); anything that does not convert.
    """
    if isinstance(value, np.ma.MaskedArray):
        masked = int(np.ma.count_masked(value))
        if masked:
            raise ValueError(f"{name} is a masked array with {masked} masked value(s): the mask would be ignored; "
                             "drop those samples and pass the times of the others with t= (a gap is fitted as one)")
        value = np.ma.getdata(value)
    arr = np.asarray(value) if not isinstance(value, (list, tuple)) else None
    if arr is None:
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError) as exc:  # ragged nesting
            raise ValueError(f"{name} must be {what}: {exc}") from None
    kind = arr.dtype.kind
    if kind == "c":
        raise ValueError(f"{name} is complex ({arr.dtype}); it must be {what} (the imaginary part would be dropped)")
    if kind in "bMmUSV":
        label = {"b": "booleans", "M": "date-times", "m": "time deltas", "U": "strings", "S": "bytes",
                 "V": "structured records"}[kind]
        raise ValueError(f"{name} holds {label} ({arr.dtype}); it must be {what}")
    if kind == "O":
        if any(isinstance(x, (bool, np.bool_, complex, str, bytes)) for x in arr.flat):
            raise ValueError(f"{name} holds non-real objects; it must be {what}")
    try:
        with np.errstate(over="raise"):
            return np.asarray(arr, dtype=float)
    except (TypeError, ValueError, OverflowError, FloatingPointError) as exc:
        raise ValueError(f"{name} must be {what}: {exc}") from None


def _real_scalar(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        arr = np.asarray(value) if not isinstance(value, (str, bytes)) else None
        if arr is None or arr.shape != () or not np.issubdtype(arr.dtype, np.number) or np.iscomplexobj(arr) \
                or arr.dtype.kind == "b":
            raise ValueError(f"{name} must be a real number, got {value!r:.80}")
        value = arr.item()
    try:
        x = float(value)
    except OverflowError:
        raise ValueError(f"{name} must be finite, got an integer of {len(str(abs(int(value))))} digits") from None
    if not np.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x!r}")
    return x


UNIFORM_TOLERANCE = 1e-9
"""Relative spread of the steps below which a time grid counts as uniform (see :func:`time_grid`);
the rounding of the stamps themselves (8 units in the last place of the largest) is allowed on top."""


def times(t, n: int, name: str = "t") -> np.ndarray:
    """Return sample times ``t`` as a float array of shape ``(n,)``, strictly increasing.

    Refuses, with the index of the first offending sample, non-finite times and times that
    decrease or repeat (a logger that wrote a line twice, or a clock that jumped back): those
    cannot be fitted. Gaps, jitter and any epoch are allowed.
    """
    arr = real_array(t, name, "an array of real times in seconds")
    if arr.ndim != 1 or arr.size != n:
        raise ValueError(f"{name} must be one time per sample, shape ({n},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        i = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise ValueError(f"{name}[{i}] is {float(arr[i])!r}; every time must be finite")
    steps = np.diff(arr)
    if steps.size and not np.all(steps > 0):
        i = int(np.flatnonzero(~(steps > 0))[0])
        what = "repeats" if steps[i] == 0 else "goes back from"
        raise ValueError(
            f"{name} must be strictly increasing: {name}[{i + 1}] = {float(arr[i + 1])!r} {what} "
            f"{name}[{i}] = {float(arr[i])!r}; duplicated or decreasing time stamps cannot be fitted"
        )
    return arr


def time_grid(n: int, dt=None, t=None) -> tuple[np.ndarray, float, float | None]:
    """The sampling instants of a record given either a step ``dt`` or the stamps ``t``.

    Returns ``(times, epoch, step)``: ``times`` start at 0 (the stamps less their first value,
    the paper's t_1 = 0, so that a large epoch costs no precision in sin(omega t)), ``epoch`` is
    the first stamp (0 for ``dt``), and ``step`` is the uniform step when there is one (``dt``
    itself, or the mean step of stamps whose steps agree to :data:`UNIFORM_TOLERANCE`), else
    ``None``. Exactly one of ``dt`` and ``t`` must be given.
    """
    if (dt is None) == (t is None):
        raise ValueError("give either dt (a uniform sampling step, s) or t (the sample times, s), not both or neither")
    if t is None:
        dt = positive_finite(dt, "dt")
        if not np.isfinite(max(n - 1, 0) * dt):
            raise ValueError(f"dt = {dt!r} makes the record's span, (n - 1) dt, overflow; dt must be a step in seconds")
        return np.arange(n, dtype=float) * dt, 0.0, dt   # gyrograv.model.sample_times, without its checks again
    stamps = times(t, n)
    epoch = float(stamps[0])
    rel = stamps - epoch
    if n < 2:
        return rel, epoch, None
    steps = np.diff(rel)
    step = float(rel[-1] / (n - 1))
    # the stamps' own rounding (a large epoch leaves fewer digits for the fraction) is not jitter
    tolerance = UNIFORM_TOLERANCE * step + 8 * float(np.spacing(np.max(np.abs(stamps))))
    if np.max(np.abs(steps - step)) <= tolerance:
        return np.arange(n, dtype=float) * step, epoch, step
    return rel, epoch, None


def boolean(value, name: str) -> bool:
    """Return ``value`` as a bool, requiring ``True`` or ``False`` (a NumPy bool too).

    A truthy string such as ``"no"``, a number or None is refused: ``if value`` would read
    ``"no"`` as yes.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name} must be True or False, got {value!r:.80}")


def choice(value, options, name: str):
    """Return ``value`` if it is one of ``options`` (compared by type and value, so that 1 is not True
    and an array is not compared element by element); else a ValueError listing them."""
    for option in options:
        if isinstance(option, bool):
            if isinstance(value, (bool, np.bool_)) and bool(value) is option:
                return option
        elif isinstance(option, str):
            if isinstance(value, str) and value == option:
                return option
        elif type(value) is type(option) and value == option:
            return option
    raise ValueError(f"{name} must be one of {list(options)}, got {value!r:.80}")


def integer(value, name: str, low: int, high: int) -> int:
    """Return ``value`` as an int in [low, high]; booleans, floats and strings are refused."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r:.80}")
    k = int(value)
    if not low <= k <= high:
        shown = f"an integer of {len(str(abs(k)))} digits" if abs(k) > 10**12 else str(k)
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {shown}")
    return k



def record_indices(indices, records: int) -> np.ndarray:
    """The records a study is asked for (``indices``: distinct integers 0 to records - 1), sorted, as
    int64; all of them for None (:func:`gyrograv.studies.experiment.monte_carlo`,
    :func:`gyrograv.studies.departures.answers`)."""
    if indices is None:
        return np.arange(records)
    index = np.asarray(indices)
    if index.ndim != 1 or index.size == 0 or index.dtype.kind not in "iu":
        raise ValueError(f"indices must be a non-empty sequence of integers, got {indices!r}")
    index = np.sort(index.astype(np.int64))
    if index[0] < 0 or index[-1] >= records or np.any(np.diff(index) == 0):
        raise ValueError(f"indices must be distinct records 0 to {records - 1}, got {indices!r}")
    return index

MIN_TIME_CONSTANT, MAX_TIME_CONSTANT = 1e-100, 1e150
"""Shortest and longest finite time constant tau, s, taken: t / tau^2, the derivative's factor, must stay
finite for any record's times (1e-300 made it inf, and 0 * inf NaN); math.inf means no decay."""


def time_constant(value, name: str = "tau") -> float:
    """Return ``value`` as a float > 0: a finite time constant in [:data:`MIN_TIME_CONSTANT`,
    :data:`MAX_TIME_CONSTANT`] s, or ``math.inf`` (no decay)."""
    allowed = f"{name} must be a time constant in [{MIN_TIME_CONSTANT:g}, {MAX_TIME_CONSTANT:g}] s, or math.inf for no decay"
    if isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)) and abs(int(value)) > 10**300:
        raise ValueError(f"{allowed}, got an integer of {len(str(abs(int(value))))} digits")
    if isinstance(value, (float, np.floating)) and np.isposinf(value):
        return math.inf
    try:
        x = _real_scalar(value, name)
    except ValueError:
        raise ValueError(f"{allowed}, got {value!r:.80}") from None
    if not MIN_TIME_CONSTANT <= x <= MAX_TIME_CONSTANT:
        raise ValueError(f"{allowed}, got {x!r}")
    return x


def evaluation_times(t, name: str = "t") -> np.ndarray:
    """Times at which a fitted curve is evaluated: a finite real scalar or 1-D array, s."""
    arr = real_array(t, name, "a real time or an array of real times in seconds")
    if arr.ndim > 1:
        raise ValueError(f"{name} must be a time or a 1-D array of times, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} holds NaN or infinite times; every time must be finite")
    return arr


def finite_curve(values, name: str = "t") -> np.ndarray:
    """``values`` of a fitted curve, refused where they overflow (times ``name`` far outside the record,
    where a damped or decaying term grows without bound)."""
    if not np.all(np.isfinite(values)):
        raise ValueError(f"the fitted curve overflows at some of the times {name}: they lie too far from the record "
                         "(a damped oscillation grows without bound backwards in time)")
    return values
