"""Spikes in a raw record: samples that a smooth signal plus the record's own noise cannot explain.

An angle-sensor record can carry isolated wild readings (a dropped bit, a bad conversion, a
knock), alone or a few in a row. The classical methods take the extreme sample of a swing and
the crossings of a level, so a single spike of a few hundred arcseconds moves their R by tens of
arcseconds; :func:`find_spikes` finds them before any model is fitted.

The idea: the precession is smooth on the scale of a few samples, so each sample is predicted
from its neighbours by a local polynomial (of degree 4, exact for any signal that is locally a
quartic, so the curvature at a turning point, which a running median misreads when the step is
coarse, costs nothing); a spike is a sample whose deviation from that prediction is many times
the scatter of all the deviations. A spike also moves the predictions of the samples around it,
so the suspects are taken the worst of each neighbourhood first and left out of the
predictions, and then those that their absence shows clean are released
(:func:`find_spikes` states the rule).
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import maximum_filter1d
from scipy.special import ndtri

from .. import _validation as v

__all__ = ["find_spikes", "DEGREE", "NEIGHBOURS", "SUSPECT_LEVEL", "FALSE_ALARM", "MAX_PASSES",
           "MAX_VARIANCE_FACTOR", "BLOCK", "BLOCK_PAD"]

DEGREE = 4
"""Degree of the local polynomial that predicts each sample from its neighbours."""

NEIGHBOURS = 12
"""Neighbours in each local fit (the nearest in time that are not suspect), within
``NEIGHBOURS + 0.5`` median steps of the sample."""

SUSPECT_LEVEL = 3.5
"""|z| above which a sample is left out of its neighbours' fits in the next pass (not yet a spike)."""

FALSE_ALARM = 1e-5
"""Default chance that a clean record of Gaussian noise has any sample flagged (see :func:`find_spikes`)."""

MAX_PASSES = 8
"""Most passes of each phase of the suspect search, nomination and release (a clean nominal
record takes about two fits in all, five at most)."""

MAX_VARIANCE_FACTOR = 10.0
"""A sample whose prediction has 1 + h above this (an extrapolation too far to judge by) is not judged."""

_RUN = 3
"""Longest run of adjacent spikes the first pass is built to see through."""


def _design(t, psi):
    """The candidate neighbours of each sample, nearest in time first, and the fixed parts of their fits.

    Returns ``(nb, index_offset, usable, tau, dy)``: ``nb`` (n, K) the candidates'
    indices, their index distance from the sample, whether each lies within the time radius,
    their scaled time lags tau (the lag over NEIGHBOURS / 2 median steps) and psi_j - psi_i.
    A weighted normal matrix of the local polynomial is then the Hankel matrix of the weighted
    sums of the powers tau^0 .. tau^(2 DEGREE), and its right-hand side the weighted sums of
    tau^p (psi_j - psi_i), p = 0 .. DEGREE (:func:`_studentized`).
    """
    n = t.size
    span = min(2 * NEIGHBOURS, n - 1)  # the pool: up to NEIGHBOURS on either side, shifted at the ends
    idx = np.arange(n)
    start = np.clip(idx - NEIGHBOURS, 0, n - (span + 1))
    window = start[:, None] + np.arange(span + 1)
    nb = window[window != idx[:, None]].reshape(n, span)
    lag = t[nb] - t[:, None]
    order = np.argsort(np.abs(lag), axis=1, kind="stable")
    nb = np.take_along_axis(nb, order, axis=1)
    lag = np.take_along_axis(lag, order, axis=1)
    step = float(np.median(np.diff(t)))
    usable = np.abs(lag) <= (NEIGHBOURS + 0.5) * step
    tau = lag / (0.5 * NEIGHBOURS * step)
    return nb, np.abs(nb - idx[:, None]), usable, tau, psi[nb] - psi[:, None]


_HANKEL = np.add.outer(np.arange(DEGREE + 1), np.arange(DEGREE + 1))


def _studentized(tau, dy, weights):
    """Deviation of each sample from the local polynomial fitted to its weighted neighbours.

    Returns ``(d, h, judged)``: the deviation psi_i - prediction_i, the variance factor h_i (the
    prediction's variance over the noise variance, so that Var d_i = sigma^2 (1 + h_i) for white
    noise) and whether the sample can be judged: DEGREE + 2 neighbours or more, and
    1 + h <= MAX_VARIANCE_FACTOR.
    """
    n = weights.shape[0]
    p = DEGREE + 1
    judged = weights.sum(axis=1) >= DEGREE + 2
    # the weighted power sums, one power at a time: the (2 DEGREE + 1, n, K) array of all the powers
    # cost more to write (fresh pages, 2.5 MB at 1500 samples) than the sums themselves
    ones = np.ones(tau.shape[1])
    sums = np.empty((n, 2 * DEGREE + 1))
    b = np.empty((n, p))
    term = weights.copy()
    rhs = weights * dy
    for r in range(2 * DEGREE + 1):
        sums[:, r] = term @ ones
        if r < p:
            b[:, r] = rhs @ ones
            rhs *= tau
        term *= tau
    A = sums[:, _HANKEL]
    A[~judged] = np.eye(p)
    d, h = _first_row_solve(A, b)
    judged &= 1.0 + h <= MAX_VARIANCE_FACTOR
    d[~judged] = 0.0
    h[~judged] = 0.0
    return d, h, judged


_LAST = list(range(1, DEGREE + 1)) + [0]  # the constant term ordered last


def _first_row_solve(A, b):
    """(-(A^-1 b)_0, (A^-1)_00) of n symmetric positive definite p x p matrices A (n, p, p) and b (n, p).

    With the constant term ordered last, A = L L^T (Cholesky, vectorised over the n matrices with
    the p x p loops in Python, each entry a contiguous array over the matrices) gives both from the
    forward solve alone: (A^-1)_00 = 1 / L_pp^2 and (A^-1 b)_0 = (L^-1 b)_p / L_pp. What
    numpy.linalg.solve computes for the first row of A^-1, in a fraction of its time (its batched LU
    of 1500 5 x 5 matrices costs more than the fits' sums). A matrix whose factorisation meets a
    pivot that is not positive and finite (not numerically positive definite) is solved by
    numpy.linalg.solve instead.
    """
    P = np.ascontiguousarray(A[:, _LAST][:, :, _LAST].transpose(1, 2, 0))  # P[i, j]: entry (i, j) of every matrix
    c = np.ascontiguousarray(b[:, _LAST].T)
    p = P.shape[0]
    L = [[None] * p for _ in range(p)]
    y = [None] * p
    ok = np.ones(P.shape[2], dtype=bool)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for j in range(p):
            pivot = P[j, j].copy()
            rhs = c[j].copy()
            for k in range(j):
                pivot -= L[j][k] * L[j][k]
                rhs -= L[j][k] * y[k]
            ok &= pivot > 0
            L[j][j] = np.sqrt(np.where(pivot > 0, pivot, 1.0))
            y[j] = rhs / L[j][j]
            for i in range(j + 1, p):
                entry = P[i, j].copy()
                for k in range(j):
                    entry -= L[i][k] * L[j][k]
                L[i][j] = entry / L[j][j]
        last = L[-1][-1]
        d, h = -y[-1] / last, 1.0 / (last * last)
    ok &= np.isfinite(d) & np.isfinite(h)
    if not ok.all():
        bad = ~ok
        e0 = np.zeros((int(bad.sum()), A.shape[1], 1))
        e0[:, 0] = 1.0
        g = np.linalg.solve(A[bad], e0)[..., 0]  # first row of A^-1 (A is symmetric)
        d[bad], h[bad] = -np.einsum("np,np->n", g, b[bad]), g[:, 0]
    return d, h


def _scale(u, tiny):
    """Robust sd of the studentized deviations ``u``: 1.4826 MAD (about 0), else sqrt(pi/2) mean |u|, else 0."""
    if u.size == 0:
        return 0.0
    s = 1.482602218505602 * float(np.median(np.abs(u)))
    if s <= tiny:
        s = float(np.sqrt(np.pi / 2) * np.mean(np.abs(u)))
    return s if s > tiny else 0.0


def find_spikes(psi, t, *, threshold: float = 5.0, false_alarm: float = FALSE_ALARM) -> np.ndarray:
    """Mask of the samples of a raw record that are spikes.

    No model is fitted and nothing about the signal needs to be told; it must only be smooth on
    the scale of a dozen samples. For the nominal swing (420 s period) that holds for steps up
    to 7 s, 60 samples per period (the largest ``|z|`` in clean records stays below 4.8 there, for
    swings up to 3 degrees and noise down to 1 arcsec); at 10 s steps the local quartic no
    longer follows the swing at the ends of the record and clean samples there are flagged.

    Parameters
    ----------
    psi : array_like, shape (n,)
        The record (any unit; radians here), finite.
    t : array_like, shape (n,)
        Its sample times in seconds, strictly increasing; any epoch, jitter and gaps.
    threshold : float
        Least flag level for ``|z|`` (step 5 below), > 0. Default 5.
    false_alarm : float
        In (0, 1): the flag level is raised above ``threshold`` so that a clean record of
        Gaussian noise has this chance of any flag at all (Bonferroni over its samples).

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        True for the samples judged to be spikes.

    Notes
    -----
    The rule, exactly:

    1. *Prediction.* A sample i is predicted by a polynomial of degree ``DEGREE`` = 4 in time,
       fitted by least squares to ``NEIGHBOURS`` = 12 other samples: the nearest to t_i in
       time among those allowed (below), within 12.5 median steps of t_i (so the fit is
       one-sided at the ends of the record and a gap widens it). Its deviation is
       d_i = psi_i - prediction_i and its variance factor h_i = [(X'X)^-1]_00, so that for
       white noise of sd sigma, Var d_i = sigma^2 (1 + h_i). A sample with fewer than
       DEGREE + 2 = 6 allowed neighbours, or with 1 + h_i > ``MAX_VARIANCE_FACTOR`` = 10 (an
       extrapolation too far), is not judged in that pass.
    2. *Scale.* z_i = d_i / (s sqrt(1 + h_i)) with one scale s for the record:
       s = 1.4826 median ``|d_i / sqrt(1 + h_i)|`` over the judged samples (the MAD about 0, which
       spikes hardly move); if that is 0, as when most samples of a quantized record repeat a
       value exactly, s = sqrt(pi/2) mean ``|d_i / sqrt(1 + h_i)|``; if that is 0 too, nothing is
       flagged. (Scales below 1e-10 of max ``|psi|`` are float rounding and count as 0.)
    3. *Nomination* (repeated until it adds nothing, at most ``MAX_PASSES`` = 8 times). Each
       sample is predicted from non-suspect samples at least three samples away from it in
       index, so that no run of up to three spikes that contains it is in its own fit (where
       that prediction cannot be judged, in the first and last few samples, from the nearest
       non-suspect samples instead). Each non-suspect sample with ``|z|`` > ``SUSPECT_LEVEL`` = 3.5
       whose ``|z|`` is the largest among the non-suspect samples within 12 samples of it becomes
       a suspect, and with it every sample within two of it that has ``|z|`` > 3.5 (the rest of
       its run). Only the worst of each neighbourhood is taken, because a spike also moves
       the predictions of the samples around it.
    4. *Release* (repeated until it releases nothing, at most 8 times). Each sample is
       predicted from its nearest non-suspect samples (itself left out); a suspect judged
       with ``|z|`` <= 3.5 is cleared.
    5. *Decision.* With the z of the last release pass, a sample is a spike if ``|z_i|`` > c,
       c = max(threshold, Phi^-1(1 - false_alarm / (2 m))) for m judged samples:
       c = 5.79 for m = 1471 at the default false_alarm = 1e-5.

    False alarms: for Gaussian white noise and a signal that the local quartic follows, z_i of a
    clean sample is standard normal up to the error of s (a few per cent), so a clean record is
    flagged anywhere with a chance of about ``false_alarm`` (1 in 100,000 records). The plain
    ``threshold`` of 5 would flag 5.7e-7 of all samples, one nominal record in about 1,200.
    Correlated noise (an AR(1) of 20 s correlation time at 1 s steps), a slow random walk,
    quantization to half the noise sd and jittered or gappy time stamps keep z close to normal,
    because s is the scatter of the same deviations: in 200 seeded clean records of each (and
    of 5 s steps and a 3 degree swing) the largest ``|z|`` was 4.7, and no sample was flagged
    (``tests/test_classical.py``).

    Detection: isolated spikes of 15 noise sd or more, and runs of two or three adjacent ones,
    at least eight samples from either end of the record and 17 from other spikes, are
    flagged (z ~ 15 / sqrt(1 + h) ~ 12.7 for an isolated one in the interior). Nearer the ends
    the predictions are extrapolations (1 + h up to 7.8 for the end sample): isolated spikes of
    some 150 sd (300 arcsec in 2 arcsec noise) are still found on the end sample itself, but a
    run there may be missed, and a clean sample beside it flagged instead.

    Cost: a few batched 5 x 5 solves per sample and pass, a few milliseconds for 1500 samples.

    Raises
    ------
    ValueError
        Records or times that are not finite, not of one length, or times not increasing;
        ``threshold`` or ``false_alarm`` out of range.

    Examples
    --------
    Two spikes of 100'' on a swing with 2'' of noise:

    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(301, 1.0)
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=2 * np.pi / 100,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(3))
    >>> psi[[50, 200]] += 100 * gg.ARCSEC
    >>> np.flatnonzero(gg.find_spikes(psi, t))
    array([ 50, 200])
    """
    psi = v.checked_record(psi)
    if psi.ndim != 1:
        raise ValueError(f"find_spikes takes one record of shape (n,), got shape {psi.shape}")
    stamps = v.times(t, psi.size)
    threshold = v.positive_finite(threshold, "threshold")
    false_alarm = v.positive_finite(false_alarm, "false_alarm")
    if not false_alarm < 1.0:
        raise ValueError(f"false_alarm must be in (0, 1), got {false_alarm!r}")
    return find_spikes_checked(psi, stamps, threshold=threshold, false_alarm=false_alarm)


def find_spikes_checked(psi: np.ndarray, stamps: np.ndarray, *, threshold: float = 5.0,
                        false_alarm: float = FALSE_ALARM) -> np.ndarray:
    """:func:`find_spikes` on a record its caller has checked (a :class:`gyrograv.record.Record`'s samples
    and times): the same mask, with nothing checked again.

    Parameters
    ----------
    psi, stamps : numpy.ndarray, (n,)
        The samples and their (strictly increasing, finite) times, s.
    threshold, false_alarm : float
        As :func:`find_spikes`, valid.

    Returns
    -------
    numpy.ndarray of bool, (n,)

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.recordings.spikes import find_spikes, find_spikes_checked
    >>> t = np.arange(200.0)
    >>> psi = 0.01 * np.sin(2 * np.pi * t / 50) + 1e-5 * np.random.default_rng(0).normal(size=t.size)
    >>> psi[80] += 1e-3
    >>> np.flatnonzero(find_spikes_checked(psi, t)).tolist(), bool((find_spikes(psi, t) == find_spikes_checked(psi, t)).all())
    ([80], True)
    """
    n = psi.size
    flags = np.zeros(n, dtype=bool)
    if n < DEGREE + 3:
        return flags  # no sample can have DEGREE + 2 neighbours
    level = float(np.max(np.abs(psi)))  # z is scale-free: judge psi / level, where no power overflows
    with np.errstate(all="ignore"):  # time lags far out of scale: those samples cannot be judged (below)
        z, judged = _blocked_scores(psi / level if level > 0 else psi, stamps - stamps[0])
    z = np.where(np.isfinite(z), z, 0.0)
    if judged == 0:
        return flags
    level = max(threshold, float(-ndtri(false_alarm / (2 * judged))))
    return np.abs(z) > level


BLOCK = 20_000
"""Records longer than this are judged in blocks of this many samples (each with ``BLOCK_PAD``
more on either side, whose scores are dropped), so that the memory of the search stays near
60 MB however long the record: every step of the rule looks at most a few dozen samples away,
and each block has its own scale s (step 2), the noise level of its own stretch of record."""

BLOCK_PAD = 200
"""Samples added on either side of a block and dropped from its scores (see :data:`BLOCK`)."""


def _blocked_scores(psi, t):
    """:func:`_scores` over the whole record, in blocks for a long one; returns (z, judged count)."""
    n = psi.size
    if n <= BLOCK + 2 * BLOCK_PAD:
        z, judged, _ = _scores(psi, t)
        return z, int(judged.sum())
    z = np.zeros(n)
    judged = 0
    for start in range(0, n, BLOCK):
        lo, hi = max(0, start - BLOCK_PAD), min(n, start + BLOCK + BLOCK_PAD)
        zb, jb, _ = _scores(psi[lo:hi], t[lo:hi])
        keep = slice(start - lo, min(start + BLOCK, n) - lo)
        z[start:start + BLOCK] = zb[keep]
        judged += int(jb[keep].sum())
    return z, judged


def _scores(psi, t):
    """The decision's studentized deviations z, which samples it judged (a mask), and the passes run."""
    n = psi.size
    nb, offset, usable, tau, dy = _design(t, psi)
    tiny = 1e-10 * float(np.max(np.abs(psi)))

    def fit(available):
        weights = (available & (np.cumsum(available, axis=1) <= NEIGHBOURS)).astype(float)
        d, h, judged = _studentized(tau, dy, weights)
        u = d / np.sqrt(1.0 + h)
        s = _scale(u[judged], tiny)
        if s == 0:
            return np.zeros(n), np.zeros(n, dtype=bool)
        return np.where(judged, u / s, 0.0), judged

    suspects = np.zeros(n, dtype=bool)
    companions = np.ones(2 * _RUN - 1)
    passes = 0
    for _ in range(MAX_PASSES):  # nominate: the worst sample of each neighbourhood, with its run
        passes += 1
        clean = usable & ~suspects[nb]
        z, judged = fit(clean)
        z_run, judged_run = fit(clean & (offset >= _RUN))
        size = np.where(suspects, 0.0, np.abs(np.where(judged_run, z_run, z)))
        high = size > SUSPECT_LEVEL
        peaks = high & (size >= maximum_filter1d(size, 2 * NEIGHBOURS + 1, mode="constant"))
        new = peaks | (high & (np.convolve(peaks, companions, mode="same") > 0))
        if not new.any():
            break
        suspects |= new
    else:
        z, judged = fit(usable & ~suspects[nb])
    for _ in range(MAX_PASSES):  # release: the suspects that the others' absence shows clean
        cleared = suspects & judged & (np.abs(z) <= SUSPECT_LEVEL)
        if not cleared.any():
            break
        suspects &= ~cleared
        passes += 1
        z, judged = fit(usable & ~suspects[nb])
    return z, judged, passes
