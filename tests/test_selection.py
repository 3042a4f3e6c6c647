"""Tests for gyrograv.selection: the choice of signal and noise model together, and its model uncertainty."""

import math

import numpy as np
import pytest

from gyrograv.estimators.joint import Start, fit_joint
from gyrograv.model.scenario import NOMINAL
from gyrograv.recordings import selection
from gyrograv.recordings.noise import WHITE, NoiseModel
from gyrograv.recordings.recording import fit_recording
from gyrograv.recordings.selection import Candidate, Selection, select
from gyrograv.studies import departures as dp
from gyrograv.units import ARCSEC


def test_select_returns_every_candidate_best_first():
    t, psi, period, R = dp.recordings("white", 1, seed=4)
    s = select(psi[0], t, 2 * math.pi / period)
    assert isinstance(s, Selection) and s.candidates
    bics = [c.bic for c in s.candidates]
    assert bics == sorted(bics) and s.fit is s.candidates[0].fit
    assert len({(c.key, c.model.kind) for c in s.candidates}) == len(s.candidates)   # one per pair
    assert s.model.kind == "white" and abs(s.R - R) < 4 * s.standard_error
    assert s.whitened.shape == psi[0].shape


def test_the_route_is_select_plus_its_checks():
    """fit_recording's R, SE and noise model are select's on the same (clean) record."""
    t, psi, period, _ = dp.recordings("coloured", 1, seed=8)
    s = select(psi[0], t, 2 * math.pi / period)
    f = fit_recording(psi[0], t, period=period)
    assert (f.R, f.standard_error) == (s.R, s.standard_error) and f.noise_model == s.model.describe()


def _candidate(key, kind, bic, R, se):
    model = WHITE if kind == "white" else NoiseModel(kind, 10.0 if "ar1" in kind else 0.0, 1.0)
    return Candidate(key=key, fit=None, model=model, bic=bic, p=0.5, R=R, se=se, hac=False)


def test_a_moving_zero_kept_out_only_by_its_margin_widens_the_error_bar():
    best = _candidate((False, False), "ar1+white", 0.0, 1.0, 0.1)
    # raw: 1 worse, inside the tie; with the margin its BIC weight e^-3.5 is under MODEL_WEIGHT (no average)
    walk = _candidate((False, False), "rw+white", selection.WALK_EVIDENCE + 1.0, 0.4, 0.3)
    R, se, notes, warnings = selection._model_uncertainty([best, walk])
    assert R == 1.0 and se == pytest.approx(1.0 - (0.4 - 0.3))          # covers [0.1, 1.1]
    assert any("moves from the first sample" in n for n in notes) and not warnings
    far = _candidate((False, False), "rw+white", selection.WALK_EVIDENCE + selection.MOVING_ZERO_TIE + 0.1, 0.4, 0.3)
    assert selection._model_uncertainty([best, far]) == (1.0, 0.1, [], [])   # not tied: the best as it is
    apart = _candidate((False, False), "rw+white", selection.WALK_EVIDENCE, -1.0, 0.1)
    R, se, _, warnings = selection._model_uncertainty([best, apart])
    assert se == pytest.approx(2.1) and any("fit about equally well but put R" in w for w in warnings)
    # the best itself a moving zero: nothing to widen for
    first = _candidate((False, False), "rw+white", 0.0, 0.4, 0.3)
    assert selection._model_uncertainty([first, _candidate((False, False), "ar1", 20.0, 1.0, 0.1)]) == (0.4, 0.3, [], [])


def test_a_walking_zero_that_the_margin_kept_out_is_covered():
    """Chapter 7's drifting zero, record 51 of 200 (seed 2011): AR(1)+white noise wins by the walk's margin
    alone, and its R was 5.6 SE from the zero at the first sample, unwarned. The SE now covers both."""
    t, psi, period, R = dp.recordings("random walk", 200, seed=2011)
    start = fit_recording(psi.mean(axis=0), t, period=period)
    f = fit_recording(psi[51], t, period=period, start=start)
    assert abs(f.R - R) <= 2 * f.standard_error
    assert any("moves from the first sample" in n for n in f.notes)


def test_a_start_is_a_small_typed_value():
    t, psi, period, _ = dp.recordings("white", 1, seed=2)
    cold = fit_joint(psi[0], t=t, omega_guess=2 * math.pi / period)
    warm = fit_joint(psi[0], t=t, omega_guess=2 * math.pi / period, start=Start(cold.omega, cold.xi))
    assert warm.converged and abs(warm.R - cold.R) < 1e-4 * cold.standard_error
    with pytest.raises(ValueError, match="omega"):
        Start(-1.0, 0.0)
    with pytest.raises(ValueError, match="tau"):
        Start(0.01, 0.0, 0.0)
    with pytest.raises(ValueError, match="start must be"):
        fit_joint(psi[0], t=t, omega_guess=2 * math.pi / period, start=(cold.omega, cold.xi))


def test_warm_starts_hold_tau_inside_the_longest():
    t, psi, period, _ = dp.recordings("transient", 1, seed=3)
    f = fit_recording(psi[0], t, period=period)
    starts = selection.warm_starts(f, float(t[-1]))
    assert set(starts) == {(False, False), (True, False), (False, True), (True, True), (False, selection.CURVING)}
    assert all(isinstance(s, Start) for s in starts.values())
    assert starts[(True, False)].tau <= 0.9 * selection.LONGEST_TAU * float(t[-1])
    assert math.isinf(starts[(False, False)].tau)


def test_a_noise_model_knows_its_parameter_count():
    assert [NoiseModel(k, 10.0, 1.0).parameter_count for k in ("ar1", "rw+white", "ar1+white")] == [1, 1, 2]
    assert WHITE.parameter_count == 0


def test_candidate_keys_follow_the_arguments():
    keys, notes = selection.candidate_keys("auto", "auto", 3.5)
    assert keys == [(False, False), (False, True), (True, False), (False, selection.CURVING)] and not notes
    # the curving zero only where the drift is weighed, and never with a transient asked for
    assert (False, selection.CURVING) not in selection.candidate_keys("auto", True, 3.5)[0]
    assert (False, selection.CURVING) not in selection.candidate_keys(True, "auto", 3.5)[0]
    keys, notes = selection.candidate_keys("auto", "auto", 1.5)
    assert keys == [(False, False)] and "fewer than the 2" in notes[0]
    assert selection.candidate_keys(True, True, 3.5)[0] == [(True, True)]
    assert NOMINAL.precession_period > 0 and ARCSEC > 0 and np.isfinite(ARCSEC)


def _wander(index):
    """Record ``index`` of chapter 7b's slow wander (200 records, seed 2011, 3.25 periods), with the study's start."""
    t, psi, period, R = dp.recordings("slow wander", 200, seed=2011, periods=3.25)
    return t, psi[index], period, R, fit_recording(psi.mean(axis=0), t, period=period)


def test_a_slowly_wandering_zero_is_fitted_as_a_curving_zero_and_covered():
    """Record 10 of chapter 7b's slow wander: the drift R + r t on white noise puts R, the zero at the first
    sample, 11 SE off. The cubic beats it by more than its margin, and covers."""
    t, psi, period, R, start = _wander(10)
    s = select(psi, t, 2 * math.pi / period, start=start)
    best = s.candidates[0]
    assert best.key == (False, selection.CURVING) and best.model.kind == "white"
    assert set(best.fit.names) >= {"r", "r2", "r3"}
    drift = next(c for c in s.candidates if c.key == (False, True) and c.model.kind == "white")
    assert drift.bic - best.bic > 0 and abs(drift.R - R) > 5 * drift.se          # the drift alone: 5+ SE off
    f = fit_recording(psi, t, period=period, start=start)
    assert abs(f.R - R) <= 2 * f.standard_error
    assert any("curving zero" in n and "zero at the first sample" in n for n in f.notes)


def test_the_curving_zero_carries_its_margin_and_only_one_component_noise():
    curving = _candidate((False, selection.CURVING), "white", 0.0, 0.0, 0.1)
    assert selection._slow(curving) and selection._margin(curving.key, "ar1") == selection.CURVING_EVIDENCE
    assert selection._margin((False, True), "white") == 0.0
    assert selection._margin((False, False), "rw+white") == selection.WALK_EVIDENCE
    # a record with AR(1) plus white noise: the two-component models are tried, never with the cubic
    t, psi, period, _ = dp.recordings("transient on AR(1)+white", 1, seed=5, periods=3.25)
    s = select(psi[0], t, 2 * math.pi / period)
    assert any(c.model.kind in ("ar1+white", "rw+white") for c in s.candidates)
    assert all(c.model.kind in ("white", "ar1") for c in s.candidates if c.key[1] == selection.CURVING)


def test_a_transient_that_the_curving_zero_puts_elsewhere_is_warned_and_covered():
    """Record 9 of chapter 7b's slow wander: the settling transient wins on white noise, and its asymptote is
    2.4'' (24 of its own SE) from the zero at the first sample; the curving zero, better by its BIC once its
    margin is set aside, puts R within its SE of the truth. The warning names both, and the SE covers both
    models' intervals, so the truth is inside +/-2 SE; it stays silent, and the SE as it was, where they agree."""
    t, psi, period, R, start = _wander(9)
    f = fit_recording(psi, t, period=period, start=start)
    assert any("slowly curving zero" in w and "cannot tell which R" in w and "covers both" in w for w in f.warnings)
    s = select(psi, t, 2 * math.pi / period, start=start)
    best = s.candidates[0]
    assert best.key[0] and abs(best.R - R) > 5 * best.se                          # the transient, far off alone
    assert abs(f.R - R) <= 2 * f.standard_error and f.standard_error > 10 * best.se
    best = _candidate((True, False), "white", 0.0, 1.0, 0.1)
    near = _candidate((False, selection.CURVING), "white", selection.CURVING_EVIDENCE, 1.2, 0.2)
    assert selection._transient_or_curving([best, near]) == ([], [])               # within 2 (0.1 + 0.2)
    apart = _candidate((False, selection.CURVING), "white", selection.CURVING_EVIDENCE, 2.0, 0.2)
    rivals, warnings = selection._transient_or_curving([best, apart])
    assert rivals == [apart] and len(warnings) == 1
    assert math.isclose(selection._covering(1.0, 0.1, rivals), 1.2)                # 0.9 .. 2.2 about 1.0
    beyond = _candidate((False, selection.CURVING), "white", 1.5 * selection.CURVING_EVIDENCE + 0.1, 2.0, 0.2)
    assert selection._transient_or_curving([best, beyond]) == ([], [])             # kept out by more than its tie


def test_a_drift_under_ar1_noise_within_its_tie_widens_the_error_bar():
    """DRIFT_TIE: a drift under AR(1) noise that keeps a BIC weight of at least 10 % against the stationary model
    (a BIC difference under 2 log 9) widens the SE to cover both models' intervals; beyond it, or against a best
    model that is itself a drift or has the transient, nothing changes."""
    assert selection.DRIFT_TIE == pytest.approx(2 * math.log(9.0))
    best = _candidate((False, False), "ar1", 0.0, -2.2, 0.36)          # chapter 7b's drift on AR(1), record 7
    drift = _candidate((False, True), "ar1", selection.DRIFT_TIE - 0.1, -1.3, 0.7)
    R, se, notes, warnings = selection._model_uncertainty([best, drift])
    assert R == -2.2 and se == pytest.approx(-1.3 + 0.7 + 2.2) and not warnings   # covers [-2.56, -0.6]
    assert any("drift of the zero under ar1 noise" in n and "widened" in n for n in notes)
    beyond = _candidate((False, True), "ar1", selection.DRIFT_TIE + 0.1, -1.3, 0.7)
    assert selection._model_uncertainty([best, beyond]) == (-2.2, 0.36, [], [])
    white = _candidate((False, True), "white", 1.0, -1.3, 0.7)          # under white noise the drift is no tie
    assert selection._model_uncertainty([_candidate((False, False), "white", 0.0, -2.2, 0.36), white])[1] == 0.36
    transient = _candidate((True, False), "ar1", 0.0, -2.2, 0.36)
    assert selection._model_uncertainty([transient, drift])[1] == 0.36


def test_a_curvature_the_record_cannot_rule_out_widens_a_drift_s_error_bar():
    """_curvature: a chosen linear drift, and the curving zero within CURVING_EVIDENCE of it once its margin is set
    aside and more than CURVING_SHIFT SEs away: the SE covers the cubic's interval. Not beyond the window, not
    when the cubic agrees, not when the best is no drift; and on chapter 7b's slow wander record 91 (the drift
    5.4 SE off, unwarned) the route now covers."""
    margin = selection.CURVING_EVIDENCE
    best = _candidate((False, True), "white", 0.0, 0.0, 0.1)
    cubic = _candidate((False, selection.CURVING), "white", margin + 9.0, 0.5, 0.25)      # raw +9, 5 SE away
    R, se, notes, warnings = selection._model_uncertainty([best, cubic])
    assert R == 0.0 and se == pytest.approx(0.75) and not warnings
    assert any("curving zero" in n and "cannot rule out a curvature" in n for n in notes)
    beyond = _candidate((False, selection.CURVING), "white", 2 * margin + 0.1, 0.5, 0.25)
    assert selection._model_uncertainty([best, beyond])[1] == 0.1
    agrees = _candidate((False, selection.CURVING), "white", margin + 9.0, 0.25, 0.25)   # 2.5 SE: under the shift
    assert selection._model_uncertainty([best, agrees])[1] == 0.1
    stationary = _candidate((False, False), "white", 0.0, 0.0, 0.1)
    assert selection._model_uncertainty([stationary, cubic])[1] == 0.1
    t, psi, period, truth, start = _wander(91)
    f = fit_recording(psi, t, period=period, start=start)
    assert "r" in f.parameters and "r2" not in f.parameters          # the linear drift was chosen
    assert abs(f.R - truth) <= 2 * f.standard_error
    assert any("cannot rule out a curvature" in n for n in f.notes)
