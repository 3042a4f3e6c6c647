"""Tests for gyrograv.plots: the figures of a fit draw what they say (no pixels compared)."""

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from gyrograv import plots
from gyrograv.model import scenario
from gyrograv.recordings.recording import fit_recording
from gyrograv.model.scenario import NOMINAL


@pytest.fixture(scope="module")
def record():
    t, psi, _ = NOMINAL.simulate_record(3.0, noise=True, rng=np.random.default_rng(4))
    return t + 1.7e9, psi  # stamps on a logger's clock


def test_one_arcsecond_is_the_scenarios():
    assert plots.ARCSEC == scenario.ARCSEC


@pytest.mark.parametrize("method", ["joint", "lsq", "turning-points"])
def test_recording_fit_draws_data_fit_and_residuals(record, method):
    t, psi = record
    fit = fit_recording(psi, t, period=420, method=method, disturbance=False)
    fig = plots.recording_fit(t, psi, fit, title=method)
    try:
        top, bottom = fig.axes
        assert top.get_title() == method and top.get_ylabel() == "angle [arcsec]"
        labels = [line.get_label() for line in top.get_lines()]
        assert "samples" in labels and labels.count("fitted model") == (0 if fit.marks else 1)
        if not fit.marks:  # the residuals are the data less the fit's own curve
            residual = bottom.get_lines()[0].get_ydata()
            np.testing.assert_allclose(residual, (psi - fit.fitted(t)) / scenario.ARCSEC)
    finally:
        plt.close(fig)


def test_record_fit_draws_any_results_fitted_curve(record):
    import gyrograv as gg

    t, psi = record
    est = gg.fit_lsq(psi, t=t, omega=NOMINAL.omega0)
    fig = plots.record_fit(t - t[0], psi, est.fitted(t), title="lsq")   # fitted on the stamps' own clock
    try:
        top, bottom = fig.axes
        assert [line.get_label() for line in top.get_lines()] == ["samples psi_i", "fitted model"]
        assert len(bottom.get_lines()) == 1
    finally:
        plt.close(fig)
    fig = plots.record_fit(t - t[0], psi, None, title="no curve")
    try:
        assert len(fig.axes[1].get_lines()) == 0
    finally:
        plt.close(fig)


def test_turning_point_run_draws_means_levels_and_half_swings():
    import math

    from gyrograv.estimators import reversal

    a = reversal.read_turning_points(reversal.data_path()).readings
    fit = reversal.fit_damped(a[6:])
    fig = plots.turning_point_run(a, reference=math.pi, title="run", printed=reversal.read_printed_table()["schuler_mean"],
                                  levels={"late": (fit.R, fit.standard_error, 7, 18)}, damped={"late": (fit, 6)})
    try:
        left, right = fig.axes
        assert left.get_ylabel() == "arcsec past 180°00'00\""
        means = left.get_lines()[0].get_ydata()
        np.testing.assert_allclose(means, (reversal.schuler_means(a) - math.pi) / scenario.ARCSEC)
        np.testing.assert_allclose(right.get_lines()[0].get_ydata(), np.abs(np.diff(a)) / scenario.ARCSEC)
        assert [line.get_label() for line in right.get_lines()] == ["half-swings", "late"]
    finally:
        plt.close(fig)


def test_rejected_spikes_are_marked_and_the_residual_panel_is_scaled_to_the_kept_samples(record):
    t, psi = record
    psi = psi.copy()
    where = [150, 640, 1000]
    psi[where] += np.array([400.0, -300.0, 500.0]) * scenario.ARCSEC
    fit = fit_recording(psi, t, period=420, disturbance=False)
    assert list(fit.spikes) == where and fit.rejected == 3
    fig = plots.recording_fit(t, psi, fit, title="spikes")
    try:
        top, bottom = fig.axes
        marked = [line for line in top.get_lines() if line.get_label() == "rejected as spikes (3)"]
        assert marked and len(marked[0].get_xdata()) == 3
        kept = np.delete((psi - fit.fitted(t)) / scenario.ARCSEC, where)
        low, high = bottom.get_ylim()
        span = kept.max() - kept.min()
        assert kept.min() - 0.1 * span < low < kept.min() and kept.max() < high < kept.max() + 0.1 * span
        np.testing.assert_allclose(bottom.get_lines()[0].get_ydata(), kept)
        legend = [text.get_text() for text in top.get_legend().get_texts()]
        assert any(text.startswith("R = ") and "+/-" in text for text in legend)
    finally:
        plt.close(fig)


def test_the_day_summary_plot_draws_each_file_and_the_mean():
    fig = plots.day_summary([0.0, 3600.0, 7200.0], [60.0, 60.1, 59.9], [0.1, 0.1, float("nan")], angle_unit="arcsec",
                            first_iso="2025-12-15T07:00:00.000+00:00", mean=(60.05, 0.07))
    try:
        (ax,) = fig.axes
        assert ax.get_xlabel() == "start time [h from 2025-12-15T07:00:00.000+00:00]"
        open_marker = [line for line in ax.get_lines() if line.get_label() == "no standard error"]
        assert list(open_marker[0].get_xdata()) == [2.0]
        assert any("weighted mean 60.05 +/- 0.07 arcsec" in t.get_text() for t in ax.get_legend().get_texts())
    finally:
        plt.close(fig)
