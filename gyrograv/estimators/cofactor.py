"""The paper's own route to the LSQ estimate: closed-form sums (8) and Cramer's rule.

With gamma = omega dt and k = i - 1 = 0..n-1, every entry of the normal
matrix c of (6) has a closed form in n and gamma (equation (8)); the sums are
geometric series of exp(i gamma k) (derived in :mod:`gyrograv.symbolic`):

    sum sin(gamma k)          = sin(n gamma/2) sin((n-1) gamma/2) / sin(gamma/2)
    sum cos(gamma k)          = sin(n gamma/2) cos((n-1) gamma/2) / sin(gamma/2)
    sum sin^2(gamma k)        = n/2 - sin(n gamma) cos((n-1) gamma) / (2 sin gamma)
    sum cos^2(gamma k)        = n/2 + sin(n gamma) cos((n-1) gamma) / (2 sin gamma)
    sum sin(gamma k) cos(gamma k) = sin(n gamma) sin((n-1) gamma) / (2 sin gamma)

The estimate is then x = (det c)^-1 adj(c) z, z = [S1, S2, S3] with
S1 = sum psi_i, S2 = sum psi_i sin(gamma k), S3 = sum psi_i cos(gamma k);
for R this expands to the paper's form

    R = (k1 S1 + k2 S2 + k3 S3) / (n k1 - 4 sin(gamma/2) cos(gamma/2) sin^2(n gamma/2)),
    k1 = sin^2(gamma/2) (n sin gamma + sin n gamma),
    k2 = -4 sin^2(gamma/2) cos(gamma/2) sin(n gamma/2) sin((n-1) gamma/2),
    k3 = -4 sin^2(gamma/2) cos(gamma/2) sin(n gamma/2) cos((n-1) gamma/2).

Numerical accuracy. In double precision these closed forms cancel
catastrophically: the normal matrix is nearly singular when the record
covers a small part of a period (small (n-1) gamma) or when gamma is near pi,
and its entries are differences of terms of size 1/sin(gamma/2) or
1/sin(gamma). Notebook 1 measures where. :func:`fit_lsq_cofactor` therefore
evaluates the closed forms and the cofactors, which depend only on (n, gamma),
in multiple precision (mpmath), raising the precision until two evaluations
agree, rounds (det c)^-1 adj(c) to double once, and applies it to the data
sums. It then bounds the rounding error of the data sums a priori and
refuses (``ValueError``) where that bound exceeds ``COFACTOR_RTOL`` of the
estimate, so it is accurate wherever it answers.
"""

from __future__ import annotations

import math
from functools import lru_cache

import mpmath
import numpy as np

from .. import _validation as v
from .._precision import EPS, until_double_accurate
from .lsq import LSQEstimate, check_gamma, make_estimate, regressors, require_conditioning, \
    residual_standard_error

__all__ = [
    "closed_form_sums",
    "normal_matrix",
    "cramer_inverse",
    "paper_R_coefficients",
    "PAPER_READINGS",
    "paper_readings",
    "R_from_coefficients",
    "fit_lsq_cofactor",
    "cofactor_error_bound",
    "COFACTOR_RTOL",
    "naive_double_error",
    "cramer",
]

COFACTOR_RTOL = 1e-10
"""Accuracy that :func:`fit_lsq_cofactor` guarantees, or else refuses to answer.

Relative to the size of the problem, max(|R|, |Ac|, |As|, max_i |psi_i|): the
estimate for records that are nearly all noise is small, and no route can
give it to a fixed fraction of itself, only to a fraction of the data.
"""

_START_DPS = 40
_MAX_DPS = 1280


def _functions(dps):
    """sin, cos and a number constructor for double (dps None) or mpmath at dps digits."""
    if dps is None:
        return math.sin, math.cos, float
    return mpmath.sin, mpmath.cos, mpmath.mpf


def closed_form_sums(n: int, gamma: float, dps: int | None = None) -> dict:
    """The five trigonometric sums of (8) over k = 0..n-1, in closed form.

    Parameters
    ----------
    n : int
        Number of samples, >= 3.
    gamma : float
        omega * dt, not a multiple of pi.
    dps : int, optional
        None evaluates in double precision (the naive route, for measuring
        its error); an integer evaluates with mpmath at that many digits
        (call inside ``mpmath.workdps``-free code: the precision is set here).

    Returns
    -------
    dict
        Keys ``"sin"``, ``"cos"``, ``"sin2"``, ``"cos2"``, ``"sincos"``.

    Raises
    ------
    ValueError
        ``n`` below 3 or ``gamma`` not finite.

    Examples
    --------
    >>> from gyrograv.estimators.cofactor import closed_form_sums
    >>> sums = closed_form_sums(3, 0.5)
    >>> round(sums["cos"], 6)   # 1 + cos 0.5 + cos 1
    2.417885
    """
    return _closed_form_sums(v.sample_count(n, "n"), v.finite_real(gamma, "gamma"), dps)


def _closed_form_sums(n, gamma, dps):
    """:func:`closed_form_sums` of a checked n and gamma."""
    if dps is None:
        return _sums(n, gamma, None)
    with mpmath.workdps(dps):
        return _sums(n, gamma, dps)


def _sums(n, gamma, dps):
    sin, cos, num = _functions(dps)
    g = num(gamma)
    N = num(n)
    half = sin(g / 2)
    dirichlet = sin(N * g / 2) / half
    double_angle = sin(N * g) / (2 * sin(g))
    return {
        "sin": dirichlet * sin((N - 1) * g / 2),
        "cos": dirichlet * cos((N - 1) * g / 2),
        "sin2": N / 2 - double_angle * cos((N - 1) * g),
        "cos2": N / 2 + double_angle * cos((N - 1) * g),
        "sincos": double_angle * sin((N - 1) * g),
    }


def normal_matrix(n: int, gamma: float, dps: int | None = None):
    """The normal matrix c of (6) from the closed forms (8), as a 3x3 nested list.

    Rows and columns are ordered (1, sin, cos), matching x = [R, Ac, As].
    Entries are floats (dps None) or mpmath numbers.

    Parameters
    ----------
    n : int
        Number of samples, >= 3.
    gamma : float
        omega dt, radians.
    dps : int, optional
        As :func:`closed_form_sums`.

    Returns
    -------
    list of list

    Raises
    ------
    ValueError
        ``n`` below 3 or ``gamma`` not finite.

    Examples
    --------
    >>> from gyrograv.estimators.cofactor import normal_matrix
    >>> c = normal_matrix(3, 0.5)
    >>> c[0][0], round(c[0][2], 6)
    (3, 2.417885)
    """
    return _normal_matrix(v.sample_count(n, "n"), v.finite_real(gamma, "gamma"), dps)


def _normal_matrix(n, gamma, dps):
    """:func:`normal_matrix` of a checked n and gamma."""
    s = _closed_form_sums(n, gamma, dps)
    N = n if dps is None else mpmath.mpf(n)
    return [
        [N, s["sin"], s["cos"]],
        [s["sin"], s["sin2"], s["sincos"]],
        [s["cos"], s["sincos"], s["cos2"]],
    ]


def _cofactors(c):
    """Cofactors A_ij of a 3x3 matrix (A_ij = (-1)^(i+j) times the minor of c_ij)."""
    def minor(i, j):
        rows = [r for r in range(3) if r != i]
        cols = [q for q in range(3) if q != j]
        a, b = rows
        p, q = cols
        return c[a][p] * c[b][q] - c[a][q] * c[b][p]

    return [[(-1) ** (i + j) * minor(i, j) for j in range(3)] for i in range(3)]


def cramer(c):
    """Cramer's rule on a 3x3 matrix ``c`` (nested lists): (c^-1 as nested lists, det c), in the arithmetic of
    its entries (floats, or mpmath numbers at the working precision). Row j of the inverse holds the
    cofactors of column j of c over det c, so that x = c^-1 z.

    Parameters
    ----------
    c : list of list
        A 3x3 matrix, floats or mpmath numbers.

    Returns
    -------
    tuple
        (c^-1 as nested lists, det c).

    Examples
    --------
    >>> from gyrograv.estimators.cofactor import cramer
    >>> inverse, det = cramer([[2.0, 0, 0], [0, 4.0, 0], [0, 0, 5.0]])
    >>> det, inverse[1][1]
    (40.0, 0.25)
    """
    A = _cofactors(c)
    det = c[0][0] * A[0][0] + c[0][1] * A[0][1] + c[0][2] * A[0][2]
    # x_j = (det c)^-1 sum_i A_ij z_i: row j of the inverse is column j of A.
    inverse = [[A[i][j] / det for i in range(3)] for j in range(3)]
    return inverse, det


def cramer_inverse(n: int, gamma: float, dps: int | None = None) -> tuple[np.ndarray, float]:
    """(det c)^-1 adj(c) and det c by Cramer's rule on the closed-form matrix (8).

    Returns the 3x3 matrix M with x = M z (row j holds the cofactors of
    column j of c divided by det c) and det c, both rounded to double.
    ``dps=None`` computes everything in double precision (the naive route);
    an integer computes in mpmath at that many digits.

    Parameters
    ----------
    n : int
        Number of samples, >= 3.
    gamma : float
        omega dt, radians.
    dps : int, optional
        None for double precision, else mpmath digits.

    Returns
    -------
    tuple
        (numpy.ndarray of shape (3, 3), float).

    Raises
    ------
    ValueError
        ``n`` below 3, ``gamma`` not finite, or a singular matrix.

    Examples
    --------
    >>> from gyrograv.estimators.cofactor import cramer_inverse
    >>> M, det = cramer_inverse(300, 0.05, dps=40)
    >>> M.shape, f"{det:.4g}"
    ((3, 3), '6.535e+06')
    """
    return _cramer_inverse(v.sample_count(n, "n"), v.finite_real(gamma, "gamma"), dps)


def _cramer_inverse(n, gamma, dps):
    """:func:`cramer_inverse` of a checked n and gamma."""
    if dps is None:
        c = _normal_matrix(n, gamma, None)
        A = _cofactors(c)
        if c[0][0] * A[0][0] + c[0][1] * A[0][1] + c[0][2] * A[0][2] == 0.0:
            raise ValueError(
                f"det c evaluated to exactly 0 in double precision at n={n}, gamma={gamma!r}: "
                "the closed forms cancelled completely"
            )
        inverse, det = cramer(c)
        return np.array(inverse, dtype=float), float(det)
    with mpmath.workdps(dps):
        inverse, det = cramer(_normal_matrix(n, gamma, dps))
        return np.array([[float(e) for e in row] for row in inverse]), float(det)


@lru_cache(maxsize=4096)
def _accurate_inverse(n: int, gamma: float) -> np.ndarray:
    """M = c^-1 correct to double precision, raising the mpmath precision until it is.

    Memoised (read-only; a pure function of n and gamma, so the memo changes no result): the
    multiple-precision evaluation costs milliseconds, and a study or a map asks again for the same
    (n, gamma), once per record or once for the naive route's error and once for the fit.
    """
    M = until_double_accurate(
        lambda dps: _cramer_inverse(n, gamma, dps)[0],
        agree=lambda a, b: bool(np.all(np.abs(b - a) <= 4 * EPS * np.abs(b))),
        start_dps=_START_DPS, max_dps=_MAX_DPS,
        failure=(f"the closed forms (8) cannot be evaluated accurately at n={n}, gamma={gamma!r} "
                 f"even with {_MAX_DPS} digits; use fit_lsq"),
    )
    M.flags.writeable = False
    return M


@lru_cache(maxsize=4096)
def _closed_form_condition(n: int, gamma: float) -> float:
    """kappa(H) = sqrt(kappa_2(c)) = sqrt(||c|| ||c^-1||), both norms accurate from the closed forms (memoised)."""
    C = np.array(_normal_matrix(n, gamma, _START_DPS), dtype=float)
    return float(np.sqrt(np.linalg.norm(C, 2) * np.linalg.norm(_accurate_inverse(n, gamma), 2)))


def paper_R_coefficients(n: int, gamma: float, dps: int | None = None):
    """The paper's k1, k2, k3 and denominator K, with R = (k1 S1 + k2 S2 + k3 S3) / K.

    k1 = sin^2(gamma/2) (n sin gamma + sin n gamma),
    k2 = -4 sin^2(gamma/2) cos(gamma/2) sin(n gamma/2) sin((n-1) gamma/2),
    k3 = -4 sin^2(gamma/2) cos(gamma/2) sin(n gamma/2) cos((n-1) gamma/2),
    K  = n k1 - 4 sin(gamma/2) cos(gamma/2) sin^2(n gamma/2).

    Derived (and checked equal to Cramer's rule) in :mod:`gyrograv.symbolic`.
    Floats for ``dps=None``, mpmath numbers otherwise.

    Parameters
    ----------
    n : int
        Number of samples, >= 3.
    gamma : float
        omega dt, radians.
    dps : int, optional
        None for double precision, else mpmath digits.

    Returns
    -------
    tuple
        (k1, k2, k3, K).

    Raises
    ------
    ValueError
        ``n`` below 3 or ``gamma`` not finite.

    Examples
    --------
    >>> from gyrograv.estimators.cofactor import paper_R_coefficients
    >>> k1, k2, k3, K = paper_R_coefficients(300, 0.05)
    >>> f"{k1:.4g} {K:.4g}"
    '0.009775 2.845'
    """
    n = v.sample_count(n, "n")
    gamma = v.finite_real(gamma, "gamma")

    def compute():
        sin, cos, num = _functions(dps)
        g, N = num(gamma), num(n)
        h = g / 2
        k1 = sin(h) ** 2 * (N * sin(g) + sin(N * g))
        common = -4 * sin(h) ** 2 * cos(h) * sin(N * h)
        k2 = common * sin((N - 1) * h)
        k3 = common * cos((N - 1) * h)
        K = N * k1 - 4 * sin(h) * cos(h) * sin(N * h) ** 2
        return k1, k2, k3, K

    if dps is None:
        return compute()
    with mpmath.workdps(dps):
        return compute()


PAPER_READINGS = ("derived", "k2, k3 without 4 cos(gamma/2)", "K without sin(gamma/2)", "K without sin^2(n gamma/2)")
"""The readings of the damaged tokens of the paper's k2, k3 and K that chapter 1 tests (:func:`paper_readings`)."""


def paper_readings(n: int, gamma: float, dps: int = 40) -> dict:
    """(k1, k2, k3, K) as derived, and as the damaged tokens read literally, with what they do not show left out.

    "derived" is :func:`paper_R_coefficients` (computed in ``dps`` digits, rounded to double);
    "k2, k3 without 4 cos(gamma/2)" divides k2 and k3 by that factor; "K without sin(gamma/2)"
    and "K without sin^2(n gamma/2)" drop one of the two sines of K's second term. Returns
    {reading: (k1, k2, k3, K)} in the order of :data:`PAPER_READINGS`.

    Parameters
    ----------
    n : int
        Number of samples, >= 3.
    gamma : float
        omega dt, radians.
    dps : int
        mpmath digits for the derived coefficients.

    Returns
    -------
    dict
        Reading -> (k1, k2, k3, K), floats.

    Examples
    --------
    >>> from gyrograv.estimators.cofactor import paper_readings
    >>> list(paper_readings(300, 0.05))[:2]
    ['derived', 'k2, k3 without 4 cos(gamma/2)']
    """
    k1, k2, k3, K = (float(q) for q in paper_R_coefficients(n, gamma, dps=dps))
    h = gamma / 2
    readings = {
        "derived": (k1, k2, k3, K),
        "k2, k3 without 4 cos(gamma/2)": (k1, k2 / (4 * np.cos(h)), k3 / (4 * np.cos(h)), K),
        "K without sin(gamma/2)": (k1, k2, k3, n * k1 - 4 * np.cos(h) * np.sin(n * h) ** 2),
        "K without sin^2(n gamma/2)": (k1, k2, k3, n * k1 - 4 * np.sin(h) * np.cos(h)),
    }
    return {name: tuple(float(q) for q in ks) for name, ks in readings.items()}


def R_from_coefficients(psi, gamma: float, coefficients) -> float:
    """R = (k1 S1 + k2 S2 + k3 S3) / K for a record on a uniform grid, with the sums S1 = sum psi_k,
    S2 = sum psi_k sin(gamma k), S3 = sum psi_k cos(gamma k) and ``coefficients`` = (k1, k2, k3, K),
    e.g. one reading of :func:`paper_readings`.

    Parameters
    ----------
    psi : array_like, (n,)
        One record, radians.
    gamma : float
        omega dt, radians.
    coefficients : tuple of float
        (k1, k2, k3, K).

    Returns
    -------
    float
        R, radians.

    Examples
    --------
    A constant record is its own R:

    >>> import numpy as np
    >>> from gyrograv.estimators.cofactor import R_from_coefficients, paper_readings
    >>> derived = paper_readings(300, 0.05)["derived"]
    >>> round(float(R_from_coefficients(np.full(300, 1e-4), 0.05, derived)), 12)
    0.0001
    """
    psi = np.asarray(psi, dtype=float)
    k1, k2, k3, K = coefficients
    k = np.arange(psi.size)
    return (k1 * psi.sum() + k2 * (psi * np.sin(gamma * k)).sum() + k3 * (psi * np.cos(gamma * k)).sum()) / K


def _data_sums(batch: np.ndarray, s: np.ndarray, c: np.ndarray) -> np.ndarray:
    """z = [S1, S2, S3] per record by numpy's pairwise summation along the sample axis."""
    return np.stack([batch.sum(axis=1), (batch * s).sum(axis=1), (batch * c).sum(axis=1)], axis=1)


def cofactor_error_bound(M: np.ndarray, batch: np.ndarray, s: np.ndarray, c: np.ndarray) -> np.ndarray:
    """A priori bound on the rounding error of x = M z, per record, shape (m, 3).

    M is c^-1 rounded once (relative error eps per entry). Each data sum is
    formed by pairwise summation of products with regressors accurate to a
    few ulps, so abs(dz_j) <= (log2(n) + 30) eps sum_i abs(h_ij psi_i) (numpy's
    pairwise sum works in blocks of 128 with 8 partial sums, hence the
    constant). Then abs(dx) <= abs(M) abs(dz) + 3 eps abs(M) abs(z), entry by entry.

    Parameters
    ----------
    M : numpy.ndarray, (3, 3)
        c^-1, rounded to double.
    batch : numpy.ndarray, (m, n)
        The records, radians.
    s, c : numpy.ndarray, (n,)
        The regressors sin(gamma k) and cos(gamma k).

    Returns
    -------
    numpy.ndarray, (m, 3)
        Bounds on the errors of R, Ac and As, radians.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv.estimators.cofactor import cofactor_error_bound, cramer_inverse
    >>> M, _ = cramer_inverse(300, 0.05, dps=40)
    >>> k = np.arange(300)
    >>> bound = cofactor_error_bound(M, np.full((1, 300), 1e-4), np.sin(0.05 * k), np.cos(0.05 * k))
    >>> bound.shape, bool(bound.max() < 1e-17)
    ((1, 3), True)
    """
    n = batch.shape[1]
    with np.errstate(over="ignore"):  # a bound beyond double range is inf, and the record is refused
        a = np.abs(batch)
        magnitude = np.stack([a.sum(axis=1), (a * np.abs(s)).sum(axis=1), (a * np.abs(c)).sum(axis=1)], axis=1)
        growth = (np.log2(n) + 30.0) * EPS
        return magnitude @ np.abs(M).T * (growth + 3 * EPS)


def fit_lsq_cofactor(psi, dt: float, omega: float) -> LSQEstimate:
    """LSQ estimate of model (4) by the paper's route: closed-form sums (8) and Cramer's rule.

    R = (det c)^-1 (A11 z1 + A21 z2 + A31 z3), Ac and As likewise, with A_ij
    the cofactors of the closed-form normal matrix c_{n,gamma} of (8). The
    coefficients, which depend only on n and gamma, are evaluated in multiple
    precision so that the catastrophic cancellation of the closed forms does
    no harm (module docstring); the data sums are formed in double.

    Parameters and return value as :func:`gyrograv.fit_lsq <gyrograv.lsq.fit_lsq>`.

    Parameters
    ----------
    psi : array_like, shape (n,) or (m, n)
        One record, or a batch of m records on one grid, radians.
    dt : float
        Sampling step, s, > 0.
    omega : float
        Circular frequency the estimator assumes, rad/s, > 0.

    Returns
    -------
    LSQEstimate
        Floats for one record, arrays of shape (m,) for a batch.

    Raises
    ------
    ValueError
        Every case :func:`gyrograv.fit_lsq <gyrograv.lsq.fit_lsq>` rejects, and records for which the
        a priori rounding bound of the normal-equation route exceeds
        ``COFACTOR_RTOL`` times ``max(|R|, |Ac|, |As|, max |psi_i|)``: the normal equations
        square the condition number, so where the problem is ill conditioned
        this route cannot be accurate and says so instead of answering.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> w = 2 * np.pi / 100
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=w, nonlinear=False,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> paper, qr = gg.fit_lsq_cofactor(psi, 1.0, w), gg.fit_lsq(psi, 1.0, w)
    >>> abs(paper.R - qr.R) < 1e-12 * abs(qr.R)
    True
    """
    psi = v.checked_record(psi)
    single = psi.ndim == 1
    batch = np.ascontiguousarray(np.atleast_2d(psi))
    n = batch.shape[1]
    gamma = check_gamma(n, dt, omega)
    try:
        M = _accurate_inverse(n, gamma)
    except ZeroDivisionError:  # the normal matrix is singular even in multiple precision
        require_conditioning(math.inf, n, gamma)
    require_conditioning(_closed_form_condition(n, gamma), n, gamma)
    s, c = regressors(n, gamma)
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is caught just below
        x = _data_sums(batch, s, c) @ M.T
    if not np.all(np.isfinite(x)):
        make_estimate(x, single)  # raises the overflow error
    bound = cofactor_error_bound(M, batch, s, c)
    scale = np.maximum(np.max(np.abs(x), axis=1), np.max(np.abs(batch), axis=1))
    worst = np.max(bound, axis=1)
    failing = np.flatnonzero(~(worst <= COFACTOR_RTOL * scale))
    if failing.size:
        i = int(failing[0])
        where = "" if single else f" (record {i} and {failing.size - 1} more)"
        raise ValueError(
            f"the closed-form route cannot guarantee {COFACTOR_RTOL:g} relative accuracy at "
            f"n={n}, gamma=omega*dt={gamma!r}{where}: its rounding bound is "
            f"{worst[i] / max(scale[i], np.finfo(float).tiny):.2g} of the estimate and data because the "
            "normal equations square the condition number; use fit_lsq (QR) for this record"
        )
    # computed now: the closed-form route keeps no linear map to recheck a changed batch against
    return make_estimate(x, single, omega=float(omega), unit_covariance=M,
                         standard_error=residual_standard_error(psi, x, np.column_stack([np.ones(n), s, c]), float(M[0, 0])))


def naive_double_error(n: int, gamma: float) -> float:
    """Relative error of (det c)^-1 adj(c) evaluated in plain double precision.

    Measures the catastrophic cancellation of the closed forms (8): the
    largest entry error of the double-precision Cramer inverse, relative to
    the largest entry of the accurate one. ``inf`` where det c came out as
    exactly 0 (total cancellation). For the notebook's map; the estimator
    itself never takes this route.

    Parameters
    ----------
    n : int
        Number of samples, >= 3.
    gamma : float
        omega dt, radians.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        ``n`` below 3 or ``gamma`` not finite.

    Examples
    --------
    The closed forms lose digits as gamma shrinks:

    >>> from gyrograv.estimators.cofactor import naive_double_error
    >>> naive_double_error(300, 1e-2) < 1e-14, naive_double_error(300, 1e-4) > 1e-9
    (True, True)
    """
    n, gamma = v.sample_count(n, "n"), v.finite_real(gamma, "gamma")
    exact = _accurate_inverse(n, gamma)
    try:
        naive, _ = _cramer_inverse(n, gamma, None)
    except ValueError:
        return float("inf")
    return float(np.max(np.abs(naive - exact)) / np.max(np.abs(exact)))
