"""The joint fit of a batch of records of one motion, for Monte Carlo sweeps (:mod:`gyrograv.estimators.joint`).

:func:`fit_joint_batch` refines every record from the fit of their mean by Levenberg-Marquardt run on
all of them at once; :func:`fit_joint_linearised` answers each record by one Gauss-Newton step from a
reference record, corrected to second order, and fits on its own any record the step does not answer.
"""

from __future__ import annotations

import math

import numpy as np

from ... import _validation as v
from ...model.motion import signal
from .ml import _gauss_newton_reference
from .nonlinear import (_TAU_AT_BOUND, _TAU_LOWER, _TAU_UPPER, _at_bound, _batch_projection, _checked_model, _fit_joint,
                        _on_clock, _package, _search_box, _tau_start, _theta)
from .results import JointBatch

__all__ = ["fit_joint_batch", "fit_joint_linearised", "MAX_RECORD", "LINEARISED_TOLERANCE"]


def _batch_levenberg_marquardt(psi, t, omega_start, damping, disturbance, z0, lower, upper, max_iterations=100):
    """Projected Levenberg-Marquardt on every record at once; returns (Z, res, coef, converged)."""
    m = len(psi)
    Z = np.tile(z0, (m, 1))
    res, coef, jac = _batch_projection(psi, t, omega_start, damping, disturbance, Z)
    cost = np.einsum("mn,mn->m", res, res)
    lam = np.full(m, 1e-3)
    done = np.zeros(m, bool)
    for _ in range(max_iterations):
        idx = np.flatnonzero(~done)
        if idx.size == 0:
            break
        J = jac[idx]
        JT = np.swapaxes(J, 1, 2)
        g = (JT @ res[idx][..., None])[..., 0]
        A = JT @ J
        diag = np.einsum("mqq->mq", A)
        step = -np.linalg.solve(A + lam[idx, None, None] * (diag[:, :, None] * np.eye(len(z0))), g[..., None])[..., 0]
        Znew = np.clip(Z[idx] + step, lower, upper)
        r_new, c_new, j_new = _batch_projection(psi[idx], t, omega_start, damping, disturbance, Znew)
        cost_new = np.einsum("mn,mn->m", r_new, r_new)
        better = cost_new < cost[idx]
        moved = np.max(np.abs(Znew - Z[idx]) / (1e-12 + np.abs(Z[idx])), axis=1)
        # the cost at the minimum is known to ~n eps of itself: a decrease below 1e-12 of it moves the
        # parameters by ~1e-6 sqrt(n) of their standard errors, far below anything that matters
        predicted = -(2 * np.einsum("mq,mq->m", g, step) + np.einsum("mq,mqr,mr->m", step, A, step))
        small = (cost[idx] - cost_new <= 1e-12 * cost[idx]) | (moved <= 1e-12) | (predicted <= 1e-12 * cost[idx])
        good = idx[better]
        Z[good], res[good], coef[good], jac[good], cost[good] = Znew[better], r_new[better], c_new[better], j_new[better], cost_new[better]
        lam[good] = np.maximum(lam[good] / 10, 1e-9)
        lam[idx[~better]] *= 10
        done[idx[small & (better | (predicted <= 1e-12 * cost[idx]))]] = True
        done[idx[~better & (lam[idx] > 1e12)]] = True       # no step improves the cost: at the minimum
    return Z, res, coef, done


def _single_fits(n, t, omega_guess, omega_search, tau_guess, *, damping, disturbance, nonnegative_damping):
    """:func:`fit_joint` of single records of a checked batch on the times ``t``, its settings checked
    once: a function (record, raise_on_failure, start=None, tolerance=1e-15) -> JointEstimate.

    The records are fitted on the times :func:`fit_joint` would make of ``t`` (the batch's grid given
    as stamps), so that a record gives the answer it gives on its own.
    """
    omega_guess, omega_search = _checked_model(n, omega_guess, omega_search, damping, disturbance, nonnegative_damping)
    grid, _, _ = v.time_grid(n, None, t)
    tau0 = _tau_start(grid, tau_guess)

    def single(psi, *, raise_on_failure, start=None, tolerance=1e-15):
        return _fit_joint(psi, grid, omega_guess, omega_search, tau0, damping=damping, disturbance=disturbance,
                          raise_on_failure=raise_on_failure, start=start, nonnegative_damping=nonnegative_damping,
                          whiten=None, tolerance=tolerance, keep=False)

    return single


def fit_joint_batch(records, dt: float | None = None, omega_guess: float | None = None, *, t=None,
                    damping: bool = True, disturbance: bool = False,
                    tau_guess: float | None = None, omega_search: float = 0.05, raise_on_failure: bool = True,
                    nonnegative_damping: bool = True, chunk: int = 64, reference=None) -> list:
    """:func:`fit_joint` for a batch of records of the same motion, all at once: for Monte Carlo sweeps.

    The mean of the records (noise averaged away), or the record ``reference``, is fitted first
    by :func:`fit_joint`, with the omega scan; from that solution every record is then refined by one Levenberg-Marquardt
    iteration run on all records together (numpy over the batch, ``chunk`` records at a time to
    bound memory: about 8 (p + q + 2) n ``chunk`` bytes). Bounds and flags are those of
    :func:`fit_joint`; a record that does not converge within 100 iterations is fitted again
    by :func:`fit_joint` from scratch. Where both converge, the two find the same minimum to a
    small fraction of its standard error (tested record by record). Records of different
    motions (other instruments, other days) should be fitted one by one.

    Parameters
    ----------
    records : array_like, shape (m, n)
        m records of n samples at step dt (or at the shared times ``t``), radians.
    dt, omega_guess, t, damping, disturbance, tau_guess, omega_search, raise_on_failure, nonnegative_damping
        As :func:`fit_joint` (``t``: the times shared by every record).
    chunk : int
        Records refined together.
    reference : array_like, shape (n,), optional
        The record whose fit starts every record's refinement, default the mean of ``records``.
        A Monte Carlo study that fits some of its records again passes the mean of all of them,
        so that a record's answer does not depend on which others are fitted with it.

    Returns
    -------
    list of JointEstimate, one per record, in order (``fitted(t)`` on the clock of ``t``, or from the
    first sample for ``dt``).

    Raises
    ------
    ValueError
        As :func:`fit_joint`; records that are not a 2-D array.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> w = 2 * np.pi / 100
    >>> rng = np.random.default_rng(2)
    >>> records = np.stack([gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, xi=1e-3,
    ...                                 noise_sd=2 * gg.ARCSEC, rng=rng) for _ in range(4)])
    >>> fits = gg.fit_joint_batch(records, 1.0, w)
    >>> [abs(f.R - 60 * gg.ARCSEC) < 3 * f.standard_error for f in fits]
    [True, True, True, True]
    """
    batch = v.checked_record(records, "records")
    if batch.ndim != 2:
        raise ValueError(f"records must have shape (m, n), got {batch.shape}")
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    v.boolean(raise_on_failure, "raise_on_failure")
    t, epoch, _ = v.time_grid(batch.shape[1], dt, t)
    if reference is None:
        reference = batch.mean(axis=0)
    else:
        reference = v.checked_record(reference, "reference")
        if reference.shape != batch.shape[1:]:
            raise ValueError(f"reference must be one record of {batch.shape[1]} samples, got shape {reference.shape}")
    single = _single_fits(batch.shape[1], t, omega_guess, omega_search, tau_guess, damping=damping,
                          disturbance=disturbance, nonnegative_damping=nonnegative_damping)
    shared = single(reference, raise_on_failure=False)
    if not shared.converged:  # no common start: every record from scratch
        return [_on_clock(single(r, raise_on_failure=raise_on_failure), epoch) for r in batch]
    T = t[-1]
    z0, lower, upper = _search_box(T, damping, disturbance, nonnegative_damping, shared.xi, shared.tau)
    out = []
    for first in range(0, len(batch), chunk):
        psi = batch[first:first + chunk]
        Z, res, coef, done = _batch_levenberg_marquardt(psi, t, shared.omega, damping, disturbance, z0, lower, upper)
        for i in range(len(psi)):
            if not done[i]:
                out.append(single(psi[i], raise_on_failure=raise_on_failure))
                continue
            omega, xi, tau = _theta(Z[i], shared.omega, T, damping, disturbance)
            converged = not (disturbance and _at_bound(Z[i, -1]))
            out.append(_package(t, omega, xi, tau, coef[i], res[i], damping=damping, disturbance=disturbance,
                                converged=converged, message="converged (batched Levenberg-Marquardt)" if converged else _TAU_AT_BOUND,
                                raise_on_failure=raise_on_failure, psi=psi[i], keep=False))
    return [_on_clock(est, epoch) for est in out]



# --- the linearised batch path ---------------------------------------------------------------

MAX_RECORD = v.MAX_ANGLE
"""Largest absolute value of the records :func:`fit_joint_linearised` takes, rad (1e100, as fit_recording's): the
products of its step (the Jacobian's columns, amplitude times time, squared and summed over the samples)
stay finite; a record of 3e152 overflowed them."""


LINEARISED_TOLERANCE = 0.05
"""Largest second-order correction, in standard errors of each parameter, with which a record's
linearised answer is kept; above it the record is fitted on its own (:func:`fit_joint_linearised`)."""


def _linearised_batch(records, dt, t, tolerance):
    """The checks of :func:`fit_joint_linearised`: (batch (m, n), times from 0, epoch, tolerance)."""
    batch = v.real_array(records, "records", "an array of real numbers (radians)")
    if batch.ndim != 2 or batch.shape[0] < 1 or batch.shape[1] < v.MIN_SAMPLES:
        raise ValueError(f"records must have shape (m, n) with m >= 1 and n >= {v.MIN_SAMPLES}, got {batch.shape}")
    tolerance = v.positive_finite(tolerance, "tolerance")
    t, epoch, _ = v.time_grid(batch.shape[1], dt, t)
    if not np.all(np.isfinite(np.einsum("mn->m", batch))):  # one pass: a NaN or inf anywhere makes its row's sum one
        v.checked_record(batch, "records")                   # raises, naming the first NaN or infinite sample
    v.bounded_angles(batch, "records", "the linearised step's sums of squares overflow")
    return batch, t, epoch, tolerance


def _linearised_reference(batch, t, single, omega_guess, omega_search, *, damping, disturbance, nonnegative_damping):
    """The parameters of the batch's reference record, from which the linearised step starts: (theta dict, the
    reference's JointEstimate or None where Gauss-Newton found it, the reference record)."""
    m = batch.shape[0]
    # The reference record: the sample-by-sample median of up to 31 records spread over the batch, which
    # a minority of outlying records (another motion, a jump) does not move as they would move a mean.
    reference = np.median(batch[np.linspace(0, m - 1, min(m, 31)).astype(int)], axis=0)
    # Without the disturbance the reference's minimum is found by Gauss-Newton from the frequency scan
    # of fit_joint (a tenth of fit_joint's cost; the same minimum of the same sum of squares); where
    # that does not converge cleanly, and with the disturbance, by fit_joint itself.
    theta = None if disturbance else _gauss_newton_reference(reference, t, omega_guess, omega_search, damping=damping,
                                                             nonnegative_damping=nonnegative_damping)
    if theta is not None:
        return theta, None, reference
    shared = single(reference, raise_on_failure=False, tolerance=1e-8)
    if not shared.converged:
        raise ValueError(f"the fit of the batch's reference (median) record did not converge ({shared.message}); the records do "
                         "not share one motion closely enough for a linearised batch: fit them one by one")
    theta = {"R": shared.R, "Ac": shared.A * math.cos(shared.beta), "As": shared.A * math.sin(shared.beta),
             "omega": shared.omega, "xi": shared.xi, "D": shared.D, "tau": shared.tau}
    return theta, shared, reference


def fit_joint_linearised(records, dt: float | None = None, omega_guess: float | None = None, *, t=None,
                         damping: bool = True, disturbance: bool = False, tau_guess: float | None = None,
                         omega_search: float = 0.05, nonnegative_damping: bool = True,
                         tolerance: float = LINEARISED_TOLERANCE) -> JointBatch:
    """The joint fit of m records of one motion at the cost of a few matrix products over the batch.

    Records of one motion differ only by noise, so their parameters lie within a few standard
    errors of the fit of a typical one. From the fit theta_0 of a reference record (the
    sample-by-sample median of up to 31 records spread over the batch, which a minority of
    outlying records does not move; fitted by Gauss-Newton from :func:`fit_joint`'s frequency scan,
    or by :func:`fit_joint` itself where that does not converge cleanly and with the disturbance) each record's least-squares answer is theta_0 + delta with::

        delta_1 = J^+ (psi - s(theta_0))                         (one product over the batch)
        delta   = delta_1 + (J'J)^-1 [ sum_l delta_l H_.l' r_1 - 1/2 J' H(delta_1, delta_1) ]

    the Gauss-Newton step with the Jacobian J fixed at theta_0, corrected to second order: H are
    the second derivatives of the signal (``gyrograv.model.signal_hessian``), r_1 the residual
    of the linear step. The second-order term is the check: a record whose correction exceeds
    ``tolerance`` standard errors in any parameter, or whose damping or time constant leaves the
    bounds of :func:`fit_joint`, is fitted on its own by :func:`fit_joint` (warm-started at theta_0),
    and ``linearised`` says which. The neglected third-order term is then of the order of the
    correction squared over the step, far below 0.01 standard error (tested record by record
    against :func:`fit_joint`, with outlying records in the batch). Standard errors assume white
    noise, as :func:`fit_joint`'s, with J'J taken at each record's own parameters to first order.

    Parameters
    ----------
    records : array_like, shape (m, n)
        m records of one motion, n samples each at step dt (or at the shared times ``t``), radians.
    dt, omega_guess, t, damping, disturbance, tau_guess, omega_search, nonnegative_damping
        As :func:`fit_joint_batch`.
    tolerance : float
        The largest second-order correction, in standard errors, that a record answered by the
        batch step may have, > 0 (default ``LINEARISED_TOLERANCE`` = 0.05).

    Returns
    -------
    JointBatch

    Raises
    ------
    ValueError
        As :func:`fit_joint_batch`; ``tolerance`` not positive; records beyond ``MAX_RECORD`` (1e100) rad.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> w = 2 * np.pi / 100
    >>> rng = np.random.default_rng(2)
    >>> records = np.stack([gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, xi=1e-3,
    ...                                 noise_sd=2 * gg.ARCSEC, rng=rng) for _ in range(4)])
    >>> batch = gg.fit_joint_linearised(records, 1.0, w)
    >>> batch.names
    ('R', 'Ac', 'As', 'omega', 'xi')
    >>> bool(np.all(np.abs(batch.R - 60 * gg.ARCSEC) < 3 * batch.standard_error)), int(batch.linearised.sum())
    (True, 4)
    """
    from scipy.linalg import solve_triangular

    from ...model.motion import signal_gradient, signal_hessian

    batch, t, epoch, tolerance = _linearised_batch(records, dt, t, tolerance)
    m, n = batch.shape
    # 1e-8: the reference fit is only the point the step starts from; the step and its correction land
    # on each record's own minimum (the answers agree with fit_joint's to 0.01 SE and better, tested)
    single = _single_fits(n, t, omega_guess, omega_search, tau_guess, damping=damping, disturbance=disturbance,
                          nonnegative_damping=nonnegative_damping)
    theta, shared, reference = _linearised_reference(batch, t, single, omega_guess, omega_search, damping=damping,
                                                     disturbance=disturbance, nonnegative_damping=nonnegative_damping)
    names = ["R", "Ac", "As", "omega"] + (["xi"] if damping else []) + (["D", "tau"] if disturbance else [])
    p = len(names)
    tau_eval = theta["tau"] if disturbance else math.inf
    g = signal_gradient(t, *(theta[k] for k in ("R", "Ac", "As", "omega", "xi", "D")), tau_eval)
    J = np.column_stack([g[k] for k in names])
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    q, r = np.linalg.qr(J / scale)
    rinv = solve_triangular(r, np.eye(p))
    pinv = (q @ rinv.T) / scale                          # n x p: delta = residual @ pinv
    normal_inv = (rinv @ rinv.T) / np.outer(scale, scale)  # (J'J)^-1
    mean_curve = signal(t, theta["R"], theta["Ac"], theta["As"], theta["omega"], theta["xi"], theta["D"], tau_eval)
    hess = {k: h for k, h in signal_hessian(t, *(theta[k] for k in ("R", "Ac", "As", "omega", "xi", "D")),
                                            tau_eval).items() if k[0] in names and k[1] in names}
    pairs = list(hess)
    Hmat = np.column_stack([hess[k] for k in pairs])     # n x (pairs)
    C = pinv.T @ Hmat                                    # p x pairs: (J'J)^-1 J' H_jl
    index = {name: i for i, name in enumerate(names)}
    X = np.column_stack([pinv, Hmat])
    products = np.empty((m, X.shape[1]))
    squares = np.empty(m)
    rows = max(1, 2**17 // n)  # records whose residuals stay in cache between their two uses
    for lo in range(0, m, rows):
        residual = batch[lo:lo + rows] - mean_curve
        products[lo:lo + rows] = residual @ X            # the one product over the batch
        squares[lo:lo + rows] = np.einsum("mn,mn->m", residual, residual)
    delta1 = products[:, :p]
    W = products[:, p:] - delta1 @ (J.T @ Hmat)          # m x pairs: H_jl' r_1, r_1 = residual - J delta_1
    r1_squared = np.maximum(squares - np.einsum("mp,pq,mq->m", delta1, J.T @ J, delta1), 0.0)
    quad = np.zeros((m, p))
    coupling = np.zeros((m, p))
    for c, (a, b) in enumerate(pairs):
        ia, ib = index[a], index[b]
        weight = 1.0 if a == b else 2.0                  # H(d, d) counts an off-diagonal pair twice
        quad += weight * (delta1[:, ia] * delta1[:, ib])[:, None] * C[:, c]
        coupling[:, ia] += W[:, c] * delta1[:, ib]       # (sum_l delta_l H_jl' r_1)_j
        if a != b:
            coupling[:, ib] += W[:, c] * delta1[:, ia]
    correction = coupling @ normal_inv - 0.5 * quad
    values = np.array([theta[k] for k in names]) + delta1 + correction
    dof = n - p
    sigma = np.sqrt(r1_squared / dof)
    # J'J at each record's own parameters, to first order: J_k(theta) = J_k + sum_l delta_l H_kl, so
    # d(J'J)_jk = sum_l delta_l (H_jl' J_k + J_j' H_kl)
    T = Hmat.T @ J                                       # pairs x p: H_jl' J_k
    gram = np.broadcast_to(J.T @ J, (m, p, p)).copy()
    for c, (a, b) in enumerate(pairs):
        ia, ib = index[a], index[b]
        for j, col in (((ia, ib), (ib, ia)) if a != b else ((ia, ib),)):
            update = delta1[:, col, None] * T[c][None, :]  # delta_l H_jl' J_k over k
            gram[:, j, :] += update
            gram[:, :, j] += update
    with np.errstate(all="ignore"):
        cov_unit = np.linalg.inv(gram)
    variances = np.diagonal(cov_unit, axis1=1, axis2=2)
    # a first-order J'J that is not positive definite gives no standard error: NaN sends the record to fit_joint
    se = sigma[:, None] * np.sqrt(np.where(variances > 0, variances, np.nan))
    rms = np.sqrt(r1_squared / n)
    keep = np.all(np.abs(correction) <= tolerance * se, axis=1) & np.all(np.isfinite(values), axis=1) \
        & np.all(np.isfinite(se), axis=1)
    if damping and nonnegative_damping:
        keep &= values[:, index["xi"]] >= 0
    if disturbance:
        T = float(t[-1])
        ratio = T / values[:, index["tau"]]
        keep &= (ratio > 1.02 * _TAU_LOWER) & (ratio < 0.98 * _TAU_UPPER)
    converged = np.ones(m, dtype=bool)
    fallback = np.flatnonzero(~keep)
    if fallback.size and shared is None:   # the start of the records fitted on their own
        shared = single(reference, raise_on_failure=False, tolerance=1e-8)
    for i in fallback:
        j = single(batch[i], raise_on_failure=False, start=shared if shared.converged else None)
        if not j.converged:
            j = single(batch[i], raise_on_failure=False)
        values[i] = [j.R, j.A * math.cos(j.beta), j.A * math.sin(j.beta), j.omega] + \
            ([j.xi] if damping else []) + ([j.D, j.tau] if disturbance else [])
        se[i] = [j.standard_errors[k] for k in names]
        rms[i] = j.residual_rms
        converged[i] = j.converged
        s2 = se[i, 0] ** 2 / j.covariance[0, 0] if j.converged and j.covariance[0, 0] > 0 else 1.0
        cov_unit[i] = j.covariance / s2
    return JointBatch(names=tuple(names), values=values, value_errors=se, residual_rms=rms, linearised=keep,
                      converged=converged, covariance_unit=cov_unit, epoch=epoch)
