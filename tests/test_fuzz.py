"""Fuzzing the public API: every hostile argument gets a ValueError that names it, or a finite answer
that an independent route confirms. Never another exception, never NaN or inf without an error,
never a mutated input, never more than a few seconds.

Each test starts from a valid call of one public function and replaces one argument (or the
whole record) by a value drawn from a hostile strategy: arrays of every dtype and of 0 to 3
dimensions, masked arrays, NaN and inf, extreme magnitudes, integers beyond the float range,
strings, None. The outcome must be one of

- ``ValueError`` whose message names the replaced argument (or, for a record, says what is
  wrong with it: :data:`RECORD_WORDS`);
- a result whose numbers are finite, and for the linear estimators equal to the exact
  least-squares solution (40-digit mpmath) within the rounding least squares allows at that
  condition number (``agrees_with_lstsq``).

Every public argument is varied (issue 22), not only the record: numbers, booleans (which must be
True or False: "no" is not taken as true), choices, callables (``whiten``, ``disturbance``), starts,
designs, and the ``fitted(t)`` of every result type.

Profiles: ``GYROGRAV_FUZZ=ci`` (the default, used by ``make test``: 3,320 generated calls
in about 15 s on one core, derandomised so that CI is repeatable) and ``GYROGRAV_FUZZ=long``
(25 times as many, randomised; the README says how to run it). The command-line tool's hostile
files and paths are in ``tests/test_cli_outputs.py`` and ``tests/test_cli_fuzz.py``.
"""

from __future__ import annotations

import collections
import functools
import math
import time

import numpy as np
import pytest
from hypothesis import given, strategies as st
from hypothesis.extra.numpy import array_shapes, arrays

import gyrograv as gg
from gyrograv.units import ARCSEC
from support import examples

SECONDS = 5.0
"""Most CPU time any single call may take (records here have at most a few hundred samples): a guard
against a call that never ends, not a speed goal (those live in the benchmarks). It counts this
process's CPU seconds, not the wall clock, so a machine loaded by other work does not trip it."""

W = 2 * np.pi / 420.0
DT = 20.0
N = 60  # 2.9 periods at 21 samples a period: enough turning points and crossings for every method
T = np.arange(N) * DT
PSI = 60 * ARCSEC + 0.026 * np.sin(W * T + 0.6) + np.random.default_rng(0).normal(0, 1e-5, N)

RECORD_WORDS = ("psi", "record", "sample", "samples", "t must", "t[", "t is", "t holds", "t contains", "t spans")
"""What a message about a bad record (or its times) says: the argument's name, or what a record lacks."""

# --- hostile values ------------------------------------------------------------------------------

EXTREME_FLOATS = st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e-12, 1e12, 1e100, 1e300, -1e300,
                                  1.7976931348623157e308, math.inf, -math.inf, math.nan, -1.0, 3.0])
SCALARS = st.one_of(
    EXTREME_FLOATS,
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10, 10),
    st.sampled_from([10**400, -(10**400), 2**63, True, False, None, "1", "", "nan", b"1", 1 + 2j, [1.0], (),
                     np.float32(1.5), np.int8(-3), np.bool_(True), np.complex128(1j), np.array(2.0),
                     np.array([1.0, 2.0]), np.datetime64("2026-01-01"), object()]),
)

DTYPES = st.sampled_from([np.float64, np.float32, np.float16, np.int64, np.int8, np.uint8, np.bool_,
                          np.complex128, "datetime64[s]", "timedelta64[ms]", "U8", object])


@st.composite
def hostile_arrays(draw, like_n=N):
    """Arrays of any dtype and 0-3 dimensions, often of the record's length, with NaN, inf and extremes."""
    dtype = np.dtype(draw(DTYPES))
    shape = draw(st.one_of(st.just((like_n,)), st.just((2, like_n)), array_shapes(min_dims=0, max_dims=3,
                                                                                   min_side=0, max_side=8)))
    if dtype.kind == "f":
        elements = st.floats(width=dtype.itemsize * 8, allow_nan=True, allow_infinity=True)
    elif dtype.kind == "O":
        elements = st.sampled_from([1.0, 2, "x", None, 1j, True])
    else:
        elements = None
    arr = draw(arrays(dtype, shape, elements=elements)) if elements is not None else draw(arrays(dtype, shape))
    if draw(st.booleans()) and arr.ndim > 0 and dtype.kind in "fiu":
        mask = draw(arrays(np.bool_, arr.shape))
        return np.ma.masked_array(arr, mask=mask)
    return arr


@st.composite
def near_valid_records(draw):
    """The valid record, scaled, shifted, cut or with a few values spoiled: mostly valid, sometimes not."""
    psi = PSI.copy()
    scale = draw(st.sampled_from([1.0, 1e-6, 1e6, 1e-150, 1e150, -1.0]))
    psi = psi * scale + draw(st.sampled_from([0.0, 1.0, -1e3]))
    n = draw(st.sampled_from([N, 3, 4, 5, 10, 30]))
    psi = psi[:n]
    for _ in range(draw(st.integers(0, 2))):
        psi[draw(st.integers(0, n - 1))] = draw(EXTREME_FLOATS)
    return psi


RECORDS = st.one_of(near_valid_records(), hostile_arrays())


def stamps(x):
    """Time stamps made of a near-valid record: increasing where it is finite and not huge."""
    with np.errstate(all="ignore"):
        return np.cumsum(np.abs(x))

# --- the calls ---------------------------------------------------------------------------------

LINEAR = {"fit_lsq", "fit_lsq t", "fit_lsq_cofactor", "fit_kalman"}
"""The estimators whose R must equal numpy.linalg.lstsq's (the static Kalman filter is LSQ computed recursively)."""

LSQ_ARGUMENTS = {"psi", "dt", "omega", "t", "noise_sd", None}
"""The arguments whose change keeps a linear estimator least squares (another Kalman variant, a prior or a
damping is another estimator: only finiteness is checked then)."""

_LSQ = gg.fit_lsq(PSI, DT, W)
_JOINT = gg.fit_joint(PSI, DT, W)
_KALMAN = gg.fit_kalman(PSI, DT, W, noise_sd=1e-5)
_FIT = gg.fit_recording(PSI, T, period=420.0, method="lsq")
_FIT_JOINT = gg.fit_recording(PSI, T, period=420.0)
_BATCH = gg.fit_joint_linearised(np.stack([PSI, PSI[::-1]]), DT, W)
gg.fit_compensated(PSI, DT, W, xi=2e-5)  # derives and compiles the closed forms once (sympy), outside the timed calls

CALLS = {
    # name: (function, positional argument names, baseline arguments: every public argument, valid)
    "fit_lsq": (gg.fit_lsq, ("psi", "dt", "omega"), {"psi": PSI, "dt": DT, "omega": W}),
    "fit_lsq t": (gg.fit_lsq, ("psi",), {"psi": PSI, "omega": W, "t": T + 1.7e9}),
    "fit_lsq_cofactor": (gg.fit_lsq_cofactor, ("psi", "dt", "omega"), {"psi": PSI, "dt": DT, "omega": W}),
    "fit_kalman": (gg.fit_kalman, ("psi", "dt", "omega"), {"psi": PSI, "dt": DT, "omega": W, "noise_sd": 1e-5,
                                                           "variant": "static", "prior_sd": None, "xi": 0.0,
                                                           "omega_sd": None, "xi_sd": None, "engine": "numpy"}),
    "fit_joint": (gg.fit_joint, ("psi", "dt", "omega_guess"), {"psi": PSI, "dt": DT, "omega_guess": W, "damping": True,
                                                               "disturbance": False, "tau_guess": None,
                                                               "omega_search": 0.05, "raise_on_failure": True,
                                                               "start": None, "nonnegative_damping": True,
                                                               "whiten": None, "tolerance": 1e-15}),
    "fit_joint_linearised": (gg.fit_joint_linearised, ("records", "dt", "omega_guess"),
                             {"records": np.stack([PSI, PSI]), "dt": DT, "omega_guess": W, "damping": True,
                              "disturbance": False, "tau_guess": None, "omega_search": 0.05,
                              "nonnegative_damping": True, "tolerance": 0.05}),
    "fit_turning_points": (gg.fit_turning_points, ("psi", "dt"), {"psi": PSI, "dt": DT, "reject_spikes": True}),
    "fit_transit": (gg.fit_transit, ("psi", "dt"), {"psi": PSI - PSI.mean(), "dt": DT, "reject_spikes": True}),
    "turning_points": (gg.turning_points, ("psi", "dt"), {"psi": PSI, "dt": DT}),
    "fit_recording": (gg.fit_recording, ("psi", "t"), {"psi": PSI, "t": T, "period": 420.0, "method": "lsq",
                                                       "disturbance": "auto", "noise": "auto",
                                                       "reject_spikes": True, "start": None, "check_bias": False}),
    "fit_compensated": (gg.fit_compensated, ("psi", "dt", "omega"), {"psi": PSI, "dt": DT, "omega": W, "xi": 2e-5,
                                                                     "d_omega": 0.0, "D": 0.0, "tau": math.inf,
                                                                     "sources": ("damping",), "iterations": 2}),
    "find_spikes": (gg.find_spikes, ("psi", "t"), {"psi": PSI, "t": T, "threshold": 5.0, "false_alarm": 1e-5}),
    "estimate_noise": (gg.estimate_noise, ("residuals", "t"), {"residuals": PSI - _LSQ.fitted(T), "t": T, "dof": N - 3,
                                                               "design": None, "kinds": ("white", "ar1")}),
    "simulate": (gg.simulate, ("t",), {"t": np.arange(60.0), "R": 1e-4, "A": 0.02, "beta": 0.6, "omega0": W, "xi": 0.0,
                                       "nonlinear": True, "disturbance": None, "noise_sd": 1e-6,
                                       "rng": np.random.default_rng(1)}),
    "exponential_disturbance": (gg.exponential_disturbance, ("D", "tau"), {"D": 1e-4, "tau": 100.0}),
    "sample_times": (gg.sample_times, ("n", "dt"), {"n": N, "dt": DT}),
    "error_terms": (gg.error_terms, ("n", "dt", "omega"), {"n": N, "dt": DT, "omega": W, "A": 0.02, "beta": 0.6,
                                                           "xi": 2e-5, "d_omega": 0.0, "D": 0.0, "tau": math.inf}),
    "cramer_rao_bound": (gg.cramer_rao_bound, ("n", "dt", "omega"), {"n": N, "dt": DT, "omega": W, "A": 0.02,
                                                                     "beta": 0.6, "noise_sd": 1e-5, "xi": 0.0, "D": 0.0,
                                                                     "tau": math.inf, "case": "frequency_known"}),
    "fisher_information": (gg.fisher_information, ("n", "dt", "omega"), {"n": N, "dt": DT, "omega": W, "A": 0.02,
                                                                         "beta": 0.6, "noise_sd": 1e-5, "xi": 0.0,
                                                                         "D": 0.0, "tau": math.inf,
                                                                         "case": "frequency_known"}),
    "is_solvable": (gg.is_solvable, ("n", "gamma"), {"n": N, "gamma": W * DT}),
    "LSQEstimate.fitted": (_LSQ.fitted, ("t",), {"t": T}),
    "JointEstimate.fitted": (_JOINT.fitted, ("t",), {"t": T}),
    "KalmanResult.fitted": (_KALMAN.fitted, ("t",), {"t": T}),
    "Fit.fitted": (_FIT.fitted, ("t",), {"t": T}),
    "JointBatch.fitted": (_BATCH.fitted, ("t",), {"t": T}),
}

CHOICES = {
    "variant": ("static", "oscillator", "ukf"), "engine": ("numpy",), "method": tuple(gg.METHODS),
    "noise": ("auto", "white", "ar1", "rw+white", "ar1+white"), "disturbance": ("auto", True, False),
    "case": ("frequency_known", "frequency_unknown", "frequency_and_damping_unknown"),
    "kinds": (("white",), ("white", "ar1"), ("white", "ar1", "rw+white", "ar1+white")),
    "sources": (("damping",), ("nonlinearity", "damping"), ("frequency_mismatch",)),
}
"""Arguments that take one of a set of values: drawn from the valid ones and the hostile SCALARS."""

BOOLEANS = {"damping", "raise_on_failure", "nonnegative_damping", "reject_spikes", "nonlinear", "check_bias"}
"""Arguments that are True or False only: "no", 1 and None must be refused, not taken as truthy."""

HOSTILE_STRINGS = st.sampled_from(["no", "yes", "", "static ", "WHITE", "auto\n", "joint\x00", "ä" * 3, "1"])

STARTS = {"fit_joint": _JOINT, "fit_recording": _FIT_JOINT}
"""A valid ``start`` for each function that takes one (a hostile value is any other)."""


def _hostile_whiten(kind):
    """Whitening maps that break their promise: a wrong shape, NaN, a non-array, an exception."""
    return {"shape": lambda x: np.asarray(x)[..., :-1], "nan": lambda x: np.asarray(x) * np.nan,
            "list": lambda x: list(np.ravel(x)), "scalar": lambda x: 1.0, "identity": lambda x: np.asarray(x, float),
            "strings": lambda x: np.full(np.shape(x), "x")}[kind]


def _hostile_disturbance(kind):
    return {"valid": gg.exponential_disturbance(1e-4, 100.0), "shape": lambda t: np.zeros(3), "nan": lambda t: t * np.nan,
            "scalar": lambda t: 0.5, "string": lambda t: "x"}[kind]


def value_for(data, name, replaced):
    """A hostile (or valid but unusual) value for the argument ``replaced`` of the call ``name``."""
    if replaced in ("psi", "records", "residuals"):
        return data.draw(RECORDS, label=replaced)
    if replaced == "t":
        return data.draw(st.one_of(hostile_arrays(), near_valid_records().map(stamps)), label="t")
    if replaced == "rng":
        return data.draw(st.one_of(SCALARS, st.just(np.random.default_rng(2))), label="rng")
    if replaced in CHOICES:
        return data.draw(st.one_of(st.sampled_from(CHOICES[replaced]), HOSTILE_STRINGS, SCALARS), label=replaced)
    if replaced in BOOLEANS or replaced == "disturbance" and name.startswith("fit_joint"):
        return data.draw(st.one_of(st.sampled_from([True, False, np.bool_(False)]), HOSTILE_STRINGS, SCALARS),
                         label=replaced)
    if replaced == "whiten":
        return data.draw(st.one_of(st.sampled_from(["shape", "nan", "list", "scalar", "identity", "strings"])
                                   .map(_hostile_whiten), SCALARS), label="whiten")
    if replaced == "disturbance":  # simulate's callable
        return data.draw(st.one_of(st.sampled_from(["valid", "shape", "nan", "scalar", "string"])
                                   .map(_hostile_disturbance), SCALARS), label="disturbance")
    if replaced == "start":
        return data.draw(st.one_of(st.sampled_from([STARTS[name], _LSQ, _FIT, None]), SCALARS), label="start")
    if replaced == "design":
        return data.draw(st.one_of(st.just(np.column_stack([np.ones(N), np.sin(W * T), np.cos(W * T)])),
                                   hostile_arrays()), label="design")
    if replaced in ("iterations", "dof", "n"):
        return data.draw(st.one_of(SCALARS, st.integers(-5, 200), st.sampled_from([10**400, 2**62])),
                         label=replaced)
    return data.draw(SCALARS, label=replaced)


RECORD_ARGUMENTS = {"psi", "t", "records", "residuals"}
"""Arguments whose errors may describe the record instead of naming the argument."""

READS_THE_RECORD = {"fit_recording", "fit_transit", "fit_turning_points", "fit_joint", "fit_joint_linearised",
                    "turning_points"}
"""Functions that may refuse any argument for what it does to the record (too few turning points or
crossings, a period the record contradicts, a scan too long for it): their messages name the
record's problem, which the test cannot map back to one argument."""

ALIASES = {"omega": ("omega", "gamma", "periods"), "dt": ("dt", "gamma", "step", "periods", "span"),
           "omega_guess": ("omega_guess",), "omega0": ("omega0", "omega", "frequency", "periods"), "period": ("period",),
           "noise_sd": ("noise_sd",), "n": ("n must", "n=", "samples", "n is"), "gamma": ("gamma",),
           "rng": ("rng",), "t": RECORD_WORDS, "psi": RECORD_WORDS, "xi": ("xi",), "tau": ("tau",), "D": ("D ", "D must"),
           "prior_sd": ("prior_sd",), "A": ("A ", "A must"), "beta": ("beta",)}
"""What a message about each argument contains: its name, or the quantity it makes (omega * dt is gamma)."""


MADE = collections.Counter()
"""Calls made, by function name (for the count of generated inputs)."""


def run(f, positional, kwargs):
    """Call f, timing it and checking that no array argument was changed; returns ("ok", result) or
    ("ValueError", message). Any other exception fails the test with the call that raised it."""
    kwargs = dict(kwargs)
    args = [kwargs.pop(k) for k in positional if k in kwargs]
    snapshot = [a.copy() if isinstance(a, np.ndarray) else a for a in [*args, *kwargs.values()]]
    start = time.process_time()
    try:
        outcome = ("ok", f(*args, **kwargs))
    except ValueError as exc:
        outcome = ("ValueError", str(exc))
    except Exception as exc:  # the promise is broken
        shown = ", ".join(f"{type(a).__name__}{getattr(a, 'shape', '')}" for a in args)
        raise AssertionError(f"{f.__name__}({shown}, {kwargs!r:.300}) raised {type(exc).__name__}: {exc}") from exc
    elapsed = time.process_time() - start
    assert elapsed < SECONDS, f"{f.__name__} took {elapsed:.1f} CPU-seconds"
    for before, after in zip(snapshot, [*args, *kwargs.values()]):
        if isinstance(before, np.ndarray):
            assert before.shape == after.shape and before.dtype == after.dtype, f"{f.__name__} changed an input"
            same = (np.ma.getdata(before).tobytes() == np.ma.getdata(after).tobytes() if before.dtype.kind != "O"
                    else all(x is y or x == y for x, y in zip(before.flat, after.flat)))
            assert same, f"{f.__name__} mutated its input"
            if isinstance(before, np.ma.MaskedArray):
                assert np.array_equal(np.ma.getmaskarray(before), np.ma.getmaskarray(after))
    return outcome


def numbers(result):
    """Every number a result carries, for the finiteness check."""
    if isinstance(result, (bool, np.bool_)):
        return []
    if isinstance(result, (int, float, np.floating, np.integer)):
        return [float(result)]
    if isinstance(result, np.ndarray):
        return [] if result.dtype == bool else [float(x) for x in np.ravel(result)]
    if isinstance(result, dict):
        return [x for v in result.values() for x in numbers(v)]
    if isinstance(result, tuple):
        return [x for v in result for x in numbers(v)]
    return [x for key in ("R", "Ac", "As", "amplitude", "phase", "A", "beta", "omega", "xi", "sd") if hasattr(result, key)
            for x in numbers(getattr(result, key))]


def check(name, kwargs, replaced=None):
    MADE[name] += 1
    f, positional, _ = CALLS[name]
    kind, payload = run(f, positional, kwargs)
    if kind == "ValueError":
        assert payload.strip(), f"{name}: an empty ValueError message"
        if replaced is not None and replaced not in RECORD_ARGUMENTS and name not in READS_THE_RECORD:
            words = ALIASES.get(replaced, (replaced,))
            if replaced == "t" and name.endswith(".fitted"):
                words = ("t",)
            assert any(w in payload for w in words), f"{name}: the message for a bad {replaced} does not name it: {payload}"
        return kind
    values = numbers(payload)
    if name == "fit_recording":
        values = [payload.R]  # its standard error may be unknown (NaN), but then a warning says why
        assert math.isfinite(payload.standard_error) or payload.warnings
    assert all(math.isfinite(x) for x in values), f"{name} returned non-finite numbers ({replaced} replaced)"
    if name in LINEAR and replaced in LSQ_ARGUMENTS:
        agrees_with_lstsq(name, payload, kwargs)
    return kind


def agrees_with_lstsq(name, result, kwargs):
    """R equals the exact least-squares solution (the design [1, sin, cos] and the normal equations
    in 40-digit mpmath) within the rounding a backward-stable solver is allowed, the perturbation
    bound of least squares (Wedin):

        |R - R_exact| <= c eps kappa (|x| + kappa |r| / |H|) (1 + the largest phase),

    kappa = cond(H), x = [R, Ac, As], r the exact residual, c = 100, and n times that for the
    Kalman filter, whose recursion rounds at every one of its n steps; plus c eps kappa |psi| /
    sigma_min(H), the rounding of applying the estimator as an explicit linear map x = H^+ psi,
    which fit_lsq does (the randomised profile found a record on logged stamps 1.06 times over the
    bound without this term, the CI profile none); the factor of the phase
    is the rounding of forming a phase that large in double precision. (numpy.linalg.lstsq was
    the first reference; on ill-conditioned records its own error, of the same bound, was larger
    than the term without kappa^2, so the exact solution replaced it.)"""
    import mpmath

    psi = np.asarray(np.ma.getdata(kwargs["psi"]), dtype=float)
    omega = float(kwargs["omega"])
    n = psi.shape[-1]
    records = np.atleast_2d(psi)
    if "t" in kwargs:
        H, normal, largest, kappa, sv = _exact_design(omega, n, None, np.asarray(kwargs["t"], dtype=float).tobytes())
    else:
        H, normal, largest, kappa, sv = _exact_design(omega, n, float(kwargs["dt"]), None)
    with mpmath.workdps(40):
        exact, residual = [], []
        for y in records:
            ym = mpmath.matrix([mpmath.mpf(float(v)) for v in y])
            x = mpmath.lu_solve(normal, H.T * ym)
            exact.append([float(v) for v in x])
            residual.append(float(mpmath.norm(ym - H * x)))
    exact, residual = np.array(exact), np.array(residual)
    with np.errstate(over="ignore"):  # records near 1e150: a bound beyond double range bounds nothing
        norm_psi = np.linalg.norm(records, axis=1)
        bound = 100 * np.finfo(float).eps * kappa * (np.max(np.abs(exact), axis=1) + kappa * residual / sv[0]
                                                     + norm_psi / sv[-1])
        bound = bound * (1 + largest) * (n if name == "fit_kalman" else 1)
    error = np.abs(np.atleast_1d(result.R) - exact[:, 0])
    assert np.all(error <= bound + 1e-300), (name, result.R, exact[:, 0], bound)


@functools.cache
def _exact_design(omega, n, dt, t_bytes):
    """agrees_with_lstsq's 40-digit design H = [1, sin, cos] on the record's grid (dt, or the stamps t
    as bytes), its normal matrix, the largest phase, and cond(H) and the singular values of H in
    double precision. Most of the calls that reach agrees_with_lstsq share a few grids: each is
    made once, at the same 40 digits, so the same numbers come out as if made again (each solve
    works on a copy of the normal matrix: nothing cached is changed)."""
    import mpmath

    with mpmath.workdps(40):
        if t_bytes is not None:
            t = np.frombuffer(t_bytes, dtype=float)
            phases = [mpmath.mpf(omega) * (mpmath.mpf(float(x)) - mpmath.mpf(float(t[0]))) for x in t]
        else:
            gamma = mpmath.mpf(omega * dt)
            phases = [gamma * k for k in range(n)]
        H = mpmath.matrix([[1, mpmath.sin(p), mpmath.cos(p)] for p in phases])
        normal = H.T * H
        largest = float(max(abs(p) for p in phases))
        Hf = np.array(H.tolist(), dtype=float)
    kappa = np.linalg.cond(Hf)
    with np.errstate(over="ignore"):
        sv = np.linalg.svd(Hf, compute_uv=False)
    return H, normal, largest, kappa, sv


# --- the properties ------------------------------------------------------------------------------

@pytest.mark.parametrize("name", list(CALLS))
@examples(120)
@given(data=st.data())
def test_one_hostile_argument(name, data):
    base = CALLS[name][2]
    replaced = data.draw(st.sampled_from(sorted(base)), label="argument")
    value = value_for(data, name, replaced)
    kwargs = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in base.items()}
    kwargs[replaced] = value
    check(name, kwargs, replaced)


@pytest.mark.parametrize("name", sorted(LINEAR))
@examples(80)
@given(psi=near_valid_records(), dt=st.sampled_from([1e-3, 0.5, 20.0, 100.0, 209.0, 210.0]))
def test_linear_estimators_agree_with_lstsq_or_refuse(name, psi, dt):
    kwargs = dict(CALLS[name][2], psi=psi)
    if "t" in kwargs:
        kwargs["t"] = np.arange(psi.size) * dt + 1.7e9
    else:
        kwargs["dt"] = dt
    check(name, kwargs)


def test_the_ci_profile_generated_enough_calls():
    """The issue's goal: at least 3,000 generated inputs per CI run, counted as they were made (this
    test runs last in the file; it is skipped when only some of the fuzz tests were selected)."""
    if set(MADE) != set(CALLS):
        pytest.skip("only some of the fuzz tests ran")
    assert sum(MADE.values()) >= 3000, dict(MADE)  # the goal per run (a long profile may end early where
    # Hypothesis exhausts a small argument space)


# --- issue 22 item 10: each reproducer, refused with a ValueError naming the argument -------------

REPRODUCERS = {
    "cramer_rao_bound tau=1e300": (lambda: gg.cramer_rao_bound(N, DT, W, A=0.02, beta=0.6, noise_sd=1e-5, tau=1e300), "tau"),
    "cramer_rao_bound D=None": (lambda: gg.cramer_rao_bound(N, DT, W, A=0.02, beta=0.6, noise_sd=1e-5, D=None), "D"),
    "fisher_information tau=1e300": (lambda: gg.fisher_information(N, DT, W, A=0.02, beta=0.6, noise_sd=1e-5, tau=1e300),
                                     "tau"),
    "error_terms tau=10**400": (lambda: gg.error_terms(N, DT, W, A=0.02, beta=0.6, tau=10**400), "tau"),
    "fit_compensated tau=10**400": (lambda: gg.fit_compensated(PSI, DT, W, tau=10**400), "tau"),
    "fit_compensated sources=None": (lambda: gg.fit_compensated(PSI, DT, W, sources=None), "sources"),
    "fit_compensated iterations=10**400": (lambda: gg.fit_compensated(PSI, DT, W, iterations=10**400), "iterations"),
    "fit_kalman prior_sd=5e-324": (lambda: gg.fit_kalman(PSI, DT, W, noise_sd=1e-5, prior_sd=5e-324), "prior_sd"),
    "fit_kalman prior_sd=1e300": (lambda: gg.fit_kalman(PSI, DT, W, noise_sd=1e-5, prior_sd=1e300), "prior_sd"),
    "estimate_noise kinds=None": (lambda: gg.estimate_noise(PSI, T, kinds=None), "kinds"),
    "estimate_noise dof=inf": (lambda: gg.estimate_noise(PSI, T, dof=math.inf), "dof"),
    "estimate_noise 3-D": (lambda: gg.estimate_noise(PSI.reshape(3, 4, 5), T), "residuals"),
    "estimate_noise all NaN": (lambda: gg.estimate_noise(np.full(N, np.nan), T), "residuals"),
    "fitted(None)": (lambda: _LSQ.fitted(None), "t"),
    "fitted(nan)": (lambda: _JOINT.fitted(math.nan), "t"),
    "fitted(inf)": (lambda: _FIT.fitted(math.inf), "t"),
    "fit_joint tolerance=10**400": (lambda: gg.fit_joint(PSI, DT, W, tolerance=10**400), "tolerance"),
    "fit_joint whiten of the wrong shape": (lambda: gg.fit_joint(PSI, DT, W, whiten=lambda x: np.asarray(x)[..., 1:]),
                                            "whiten"),
    "fit_joint omega_search=1.5": (lambda: gg.fit_joint(PSI, DT, W, omega_search=1.5), "omega_search"),
    'fit_joint disturbance="no"': (lambda: gg.fit_joint(PSI, DT, W, disturbance="no"), "disturbance"),
    'fit_joint damping=1': (lambda: gg.fit_joint(PSI, DT, W, damping=1), "damping"),
    'fit_recording reject_spikes="no"': (lambda: gg.fit_recording(PSI, T, period=420.0, reject_spikes="no"),
                                         "reject_spikes"),
    "fit_recording disturbance=1": (lambda: gg.fit_recording(PSI, T, period=420.0, disturbance=1), "disturbance"),
    'simulate nonlinear="no"': (lambda: gg.simulate(T, R=0.0, A=0.02, beta=0.6, omega0=W, nonlinear="no"), "nonlinear"),
}


@pytest.mark.parametrize("case", list(REPRODUCERS))
def test_the_issues_reproducers_are_value_errors_naming_the_argument(case):
    call, name = REPRODUCERS[case]
    with pytest.raises(ValueError, match=name):
        call()
