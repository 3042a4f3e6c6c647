"""Tests for gyrograv.departures: the simulated departures are what they say, the true-noise bound
agrees with the crlb module where both apply, and the study's rows are computed as documented."""

import math

import numpy as np
import pytest

from gyrograv.estimators import crlb
from gyrograv.studies import departures as dp
from gyrograv.model.scenario import NOMINAL
from gyrograv.units import ARCSEC
from support import rows_without_bounds


def test_each_case_is_the_departure_it_names():
    t0, white, _, R = dp.recordings("white", 2, seed=1)
    assert np.allclose(np.diff(t0), 1.0) and white.shape == (2, t0.size) and R == NOMINAL.R
    t, _, _, _ = dp.recordings("jitter", 1, seed=1)
    assert 0 < np.max(np.abs(t - np.round(t))) <= 2e-3
    t, _, _, _ = dp.recordings("gaps", 1, seed=1)
    assert t.size < t0.size - 0.01 * t0.size and np.max(np.diff(t)) > 59
    _, q, _, _ = dp.recordings("quantization", 1, seed=1)
    assert np.allclose(q / (5 * ARCSEC), np.round(q / (5 * ARCSEC)))
    _, spiky, _, _ = dp.recordings("spikes", 1, seed=1)
    _, clean, _, _ = dp.recordings("white", 1, seed=1)
    assert np.sum(np.abs(spiky[0] - clean[0]) > 250 * ARCSEC) == 8
    with pytest.raises(ValueError, match="case must be one of"):
        dp.recordings("hail", 1, seed=1)


def test_coloured_noise_has_its_correlation():
    t, psi, _, _ = dp.recordings("coloured", 40, seed=2)
    _, clean, _, _ = dp.recordings("coloured", 1, seed=2)
    from gyrograv.model.motion import simulate

    sc = NOMINAL
    e = psi - simulate(t, R=sc.R, A=sc.amplitude, beta=sc.phase, omega0=sc.omega0, xi=sc.damping)
    lag1 = np.mean(e[:, 1:] * e[:, :-1]) / np.mean(e * e)
    assert lag1 == pytest.approx(math.exp(-1 / 20), abs=0.01)
    assert np.std(e) == pytest.approx(2 * ARCSEC, rel=0.05)


def test_true_bound_equals_the_crlb_module_for_white_noise():
    """Two routes to the same bound: dense GLS information here, QR of J / sigma in gyrograv.crlb."""
    t, _, _, _ = dp.recordings("white", 1, seed=1)
    sc = NOMINAL
    ours = dp.true_bound("white", t)
    theirs = math.sqrt(crlb.cramer_rao_bound(t.size, 1.0, sc.omega0, A=sc.amplitude, beta=sc.phase, noise_sd=sc.noise_sd,
                                             xi=sc.damping, case="frequency_and_damping_unknown"))
    assert ours == pytest.approx(theirs, rel=1e-8)


def test_study_rows_are_computed_as_documented():
    rows = dp.study(cases=("white",), estimators=("lsq (paper)",), records=20, seed=3)
    (row,) = rows
    err, se = row["errors"], row["ses"]
    assert row["rms"] == pytest.approx(float(np.sqrt(np.mean(err**2))))
    assert row["coverage"] == pytest.approx(float(np.mean(np.abs(err) <= 2 * se)))
    assert row["coverage_low"] <= row["coverage"] <= row["coverage_high"]
    assert row["rms_over_bound"] == pytest.approx(row["rms"] / row["bound"])
    assert "white" in dp.table(rows) and "lsq (paper)" in dp.table(rows, case="white")


def test_the_table_s_columns_line_up_with_a_long_case_name():
    """Chapter 7b's case names (up to 24 characters) once pushed their rows' columns out of line."""
    rows = dp.study(cases=("white",), estimators=("lsq (paper)",), records=4, seed=3)
    long = [dict(rows[0], case="transient on AR(1)+white")]
    head, _, line = dp.table(rows + long).splitlines()[:3]
    assert head.index("estimator") == dp.table(long).splitlines()[2].index("lsq (paper)") == line.index("lsq (paper)")


def test_rows_do_not_depend_on_the_executor(monkeypatch):
    """The default process pool, a thread pool and one worker give the same rows to the bit: every task
    draws its records from the case's seed, and the joint route's start from the whole case's mean.

    Nothing in the claim depends on the chunk's size or the records' length, only on a case being
    cut into several chunks: CHUNK is set to 2 and each case has 5 records of 1.5 periods, so the
    per-record estimators (the joint route, turning points) run in three tasks per case (2, 2 and a
    short last one) beside one batch task (the paper's LSQ) and the bound, in study()'s cost order.
    (It was 7 records of 2 periods in chunks of 3: the same three tasks per case, at 40 % more
    CPU-seconds of fits that prove nothing more.)
    The same rows come out again with CHUNK = 50 (one chunk per case) on two threads: the work shared
    out otherwise, which a start taken from a chunk's mean instead of the case's would fail."""
    from concurrent.futures import ThreadPoolExecutor

    monkeypatch.setattr(dp, "CHUNK", 2)
    kwargs = dict(cases=("white", "gaps"), estimators=("lsq (paper)", "joint", "turning points"), records=5, seed=1,
                  periods=1.5)
    a = dp.study(**kwargs)
    with ThreadPoolExecutor(1) as one:
        b = dp.study(**kwargs, executor=one)
    monkeypatch.setattr(dp, "CHUNK", 50)
    with ThreadPoolExecutor(2) as two:
        c = dp.study(**kwargs, executor=two)
    for other in (b, c):
        assert [(r["case"], r["estimator"]) for r in a] == [(r["case"], r["estimator"]) for r in other]
        assert all(np.array_equal(x["errors"], y["errors"], equal_nan=True) for x, y in zip(a, other))
        assert all(np.array_equal(x["ses"], y["ses"], equal_nan=True) and x["bound"] == y["bound"] for x, y in zip(a, other))
    assert len(a) == 6 and all(r["records"] == 5 for r in a)


def test_study_refuses_unknown_names():
    with pytest.raises(ValueError, match="case must be one of"):
        dp.study(cases=("hail",), records=2)
    with pytest.raises(ValueError, match="estimator must be one of"):
        dp.study(cases=("white",), estimators=("oracle",), records=2)
    with pytest.raises(ValueError, match="records must be a positive integer"):
        dp.study(cases=("white",), records=0)
    with pytest.raises(ValueError, match="executor must be"):
        dp.study(cases=("white",), estimators=("lsq (paper)",), records=2, executor="two")


# --- the per-record answers that a stored study is made of and checked with ---------------------

def test_study_is_the_rows_of_its_answers():
    # records of 1.5 periods: what is compared (the rows, the bound on the case's grid) does not depend
    # on their length, and the dense true-noise bound costs an eighth of 3.5 periods'
    kwargs = dict(cases=("white", "spikes"), estimators=("lsq (paper)", "turning points"), records=6, seed=4,
                  periods=1.5)
    direct = dp.study(**kwargs)
    found = dp.answers(**kwargs)
    again = dp.rows(found, seed=4, periods=1.5)
    assert [(r["case"], r["estimator"]) for r in direct] == [(r["case"], r["estimator"]) for r in again]
    assert all(np.array_equal(x["errors"], y["errors"], equal_nan=True) and x["bound"] == y["bound"]
               for x, y in zip(direct, again))
    assert found["white"]["lsq (paper)"]["index"].tolist() == list(range(6))


@pytest.mark.parametrize("estimator", ["lsq (paper)", "kalman (UKF)", "turning points", "joint"])
def test_a_record_s_answer_does_not_depend_on_which_records_are_asked_for(estimator):
    """What lets a few records check a stored study: the answers for some indices are the whole
    study's answers for those records. The batch methods (LSQ, the UKF) then run on fewer records
    at once, so BLAS may sum in another order: 1e-9 SE is far above that rounding and far below
    any change a different computation would make. The unscented filter (departures.CHAOTIC) turns
    such a rounding into a different path on some records (on this machine 1e-7 SE on these, up to
    0.35 SE between kernels), so it is held to the tolerance a stored study's check gives it."""
    case = "all at once"
    whole = dp.answers((case,), (estimator,), records=5, seed=9)[case][estimator]
    some = dp.answers((case,), (estimator,), records=5, seed=9, indices=[4, 1])[case][estimator]
    assert some["index"].tolist() == [1, 4]
    se = whole["se"][[1, 4]]
    R_tol, se_tol = (1.0, 0.1) if estimator in dp.CHAOTIC else (1e-9, 1e-9)
    assert np.all(np.abs(some["R"] - whole["R"][[1, 4]]) <= R_tol * se)
    assert np.allclose(some["se"], se, rtol=se_tol)
    assert np.array_equal(some["warned"], whole["warned"][[1, 4]])


@pytest.mark.parametrize("indices, message", [([], "non-empty"), ([0.5], "integers"), ([[1]], "non-empty"),
                                               ([5], "distinct records 0 to 4"), ([-1], "distinct records"),
                                               ([1, 1], "distinct records")])
def test_answers_refuse_bad_indices(indices, message):
    with pytest.raises(ValueError, match=message):
        dp.answers(("white",), ("lsq (paper)",), records=5, seed=1, indices=indices)


def test_rows_refuse_answers_of_unequal_length():
    found = dp.answers(("white",), ("lsq (paper)",), records=3, seed=1)
    found["white"]["lsq (paper)"]["se"] = found["white"]["lsq (paper)"]["se"][:2]
    with pytest.raises(ValueError, match="three arrays of one length"):
        dp.rows(found, seed=1)
    with pytest.raises(ValueError, match="case must be one of"):
        dp.rows({"hail": {}}, seed=1)


# --- issue 23: the departures outside the fit's own model family ---------------------------------

def test_each_outside_case_is_the_departure_it_names():
    from gyrograv.model.motion import simulate

    sc = NOMINAL
    t, psi, _, R = dp.recordings("linear drift", 30, seed=1, periods=3.25)
    e = psi - simulate(t, R=sc.R, A=sc.amplitude, beta=sc.phase, omega0=sc.omega0, xi=sc.damping)
    slope = np.polyfit(t, e.T, 1)[0] * t[-1] / ARCSEC            # the drift over the record, arcsec
    assert R == sc.R and np.all((np.abs(slope) > 2.5) & (np.abs(slope) < 6.5))
    t, psi, _, _ = dp.recordings("1/f noise", 40, seed=2, periods=3.25)
    e = psi - simulate(t, R=sc.R, A=sc.amplitude, beta=sc.phase, omega0=sc.omega0, xi=sc.damping)
    assert np.std(e) == pytest.approx(2 * ARCSEC, rel=0.25)      # nine AR(1) of variance (2'')^2 / 9
    t, psi, _, _ = dp.recordings("slow wander", 3, seed=3, periods=3.25)
    e = psi - simulate(t, R=sc.R, A=sc.amplitude, beta=sc.phase, omega0=sc.omega0, xi=sc.damping)
    assert np.all(np.abs(e[:, 0]) < 8 * ARCSEC)                  # the zero at the first sample is R (plus noise)
    assert 0 < dp.true_bound("slow wander", t) and 0 < dp.true_bound("linear drift", t)


@pytest.mark.parametrize("case", ["white", "coloured", "random walk", "spikes", "drift on AR(1)",
                                  "transient on AR(1)+white", "1/f noise", "slow wander"])
def test_the_noise_parts_add_up_to_the_records_noise(case):
    """noise_parts makes the same draws as recordings: its parts sum to psi less the clean signal."""
    from gyrograv.model.motion import simulate

    t, psi, _, _ = dp.recordings(case, 4, seed=8, periods=3.25)
    t2, parts = dp.noise_parts(case, 4, seed=8, periods=3.25)
    d = dp._ALL[case]
    sc = NOMINAL
    clean = simulate(t, R=sc.R, A=sc.amplitude, beta=sc.phase, omega0=sc.omega0, xi=sc.damping,
                     disturbance=dp._transient(d))
    assert np.array_equal(t, t2)
    assert np.allclose(sum(parts.values()), psi - clean, rtol=0, atol=1e-12 * ARCSEC)
    if case == "1/f noise":
        assert list(parts) == [f"1/f {tau:.0f} s" for tau in dp.FLICKER_TIMES]


def test_noise_parts_refuse_bad_arguments():
    with pytest.raises(ValueError, match="case must be one of"):
        dp.noise_parts("hail", 2, seed=1)
    with pytest.raises(ValueError, match="records must be an integer"):
        dp.noise_parts("white", 0, seed=1)


# Coverage per case outside the family: 20 seeded records of 3.25 periods each, the period told 1 % off.
# Binomial tolerance: at least 16 of 20 inside +/-2 SE; a route whose true coverage is 95 % fails that
# with probability 1.6 %, one at 90 % (the goal) with 4.3 %. The cases the route is still short on
# (chapter 7b's verdict names them) are strict xfails where they fail here: the test fails as soon as
# they start to pass. At 20 records a floor of 16 cannot tell 80 % from 90 % (it passes 80 % with
# probability 0.63): the test is a guard against regressions, and the chapter gives the verdict.
SHORT = {"1/f noise": "the record holds no measure of the 1/f noise's slowest parts, and the noise models have one "
                      "correlation time where it has many: its SE is too small",
         "slow wander": "a wander that the criterion takes for a transient or a white-noise drift"}
SHORT_COVERAGE = ("1/f noise",)   # the slow wander, at 76 % over chapter 7b's 200 records, passes the floor here


# The route's answers on those 120 records (some 15 CPU-seconds of fits) are made by `make studies` and
# stored with a digest of the code (book/studies/unit-outside-coverage.json, gyrobook.stored): loading
# them refuses answers that other code made, and three records of every case are fitted again here and
# must agree with the stored ones (stored.TOLERANCE, 1e-4 SE): the same records and the same code as
# when the fixture fitted them all.
OUTSIDE_STUDY = "unit-outside-coverage"


@pytest.fixture(scope="module")
def outside_rows():
    from gyrobook import stored

    spec = stored.STUDIES[OUTSIDE_STUDY]
    assert (spec["cases"], spec["estimators"], spec["records"], spec["seed"], spec["periods"]) == (
        "OUTSIDE_CASES", ("joint",), 20, 23, 3.25)
    found = stored.load(OUTSIDE_STUDY)
    check = stored.check(OUTSIDE_STUDY, found)
    assert check.agree, (str(check), check.largest)
    return {r["case"]: r for r in rows_without_bounds(found, spec)}



@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=SHORT[c]))
                                  if c in SHORT_COVERAGE else c for c in dp.OUTSIDE_CASES])
def test_coverage_outside_the_family(outside_rows, case):
    row = outside_rows[case]
    assert row["records"] == 20
    assert round(row["coverage"] * row["records"]) >= 16, dp.table([row])


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=SHORT[c]))
                                  if c in SHORT else c for c in dp.OUTSIDE_CASES])
def test_a_result_more_than_5_se_off_always_carries_a_warning(outside_rows, case):
    assert outside_rows[case]["far_unwarned"] == 0


def test_a_record_the_route_refuses_is_refused_not_the_whole_study():
    """fit_recording refuses a record with nothing to fit; the study counts it as refused (NaN, not covered)."""
    t, psi, period, _ = dp.recordings("white", 2, seed=1)
    psi = psi.copy()
    psi[1] = 60 * ARCSEC                                   # a constant: no swing
    R, se, warned = dp._joint(t, psi, period, reference=dp.recordings("white", 2, seed=1)[1].mean(axis=0))
    assert np.isfinite(R[0]) and np.isnan(R[1]) and np.isnan(se[1]) and not warned[1]
