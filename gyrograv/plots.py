"""Every figure of the book, drawn one way: one style, labelled axes with units.

Angles are shown in arcseconds where a reader of instrument papers expects
them; time in minutes or in precession periods. Needs matplotlib (the
``plots`` extra).
"""

from __future__ import annotations

import numpy as np

from .units import ARCSEC
"""One arcsecond in radians."""

STYLE = {
    "figure.figsize": (7.0, 3.6),
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 10,
    "legend.frameon": False,
    "lines.linewidth": 1.4,
    "figure.constrained_layout.use": True,
}


def use_book_style() -> None:
    """Apply the book's figure settings (call once at the top of a notebook).

    Examples
    --------
    >>> import matplotlib as mpl
    >>> from gyrograv.plots import use_book_style
    >>> with mpl.rc_context():
    ...     use_book_style()
    ...     mpl.rcParams["axes.spines.top"]
    False
    """
    import matplotlib as mpl

    mpl.rcParams.update(STYLE)


def record_fit(t, psi, fitted, *, title: str, angle_scale: float = ARCSEC, angle_unit: str = "arcsec",
               time_scale: float = 60.0, time_unit: str = "min"):
    """The record, the fitted model and the residuals against time.

    Angles are divided by ``angle_scale`` (default arcseconds) and times by ``time_scale``
    (default minutes). ``fitted`` may be None (a method that fits no curve): then only the
    record is drawn.

    Parameters
    ----------
    t, psi : array_like, (n,)
        Times (s) and the record (rad).
    fitted : array_like, (n,) or None
        The fitted curve at ``t``, rad.
    title : str
    angle_scale, time_scale : float
        Units of the axes, rad and s.
    angle_unit, time_unit : str
        Their names.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> t = np.arange(100.0)
    >>> fig = plots.record_fit(t, np.sin(t / 10) * 1e-3, None, title="a record")
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['angle [arcsec]', 'residual [arcsec]']
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    t = np.asarray(t) / time_scale
    psi = np.asarray(psi)
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7.0, 4.6), height_ratios=[2, 1])
    top.plot(t, psi / angle_scale, ".", ms=2, color="0.55", label="samples psi_i")
    if fitted is not None:
        fitted = np.asarray(fitted)
        top.plot(t, fitted / angle_scale, color="C0", label="fitted model")
        bottom.plot(t, (psi - fitted) / angle_scale, ".", ms=2, color="C3")
    top.set_ylabel(f"angle [{angle_unit}]")
    top.set_title(title)
    top.legend(loc="upper right")
    bottom.set_ylabel(f"residual [{angle_unit}]")
    bottom.set_xlabel(f"time [{time_unit}]")
    return fig


def recording_fit(t, psi, fit, *, title: str, angle_scale: float = ARCSEC, angle_unit: str = "arcsec"):
    """One fitted recording, for the command-line tool: the data, the fit, R, and what is left.

    ``fit`` is a :class:`gyrograv.recording.Fit`; ``t`` (s, as logged) and ``psi`` (rad) the
    record it was fitted to. The top panel draws the samples, the fitted curve (for a method that
    fits one), R as a line with its +/- standard error band, and for the turning-point and
    transit methods the readings they took off the record. The bottom panel draws the residuals,
    data minus fit, or for those two methods each averaged part (Schuler mean or per-period
    transit value) minus R, with the +/- standard error band. Samples the fit rejected as spikes
    (``fit.spikes``) are marked with crosses; both panels are scaled to the kept samples, a spike
    beyond them drawn at the panel's edge, so that spikes do not squash what is left. Time runs
    from the first sample, in s; the legend sits outside the axes so that it covers no data.

    Parameters
    ----------
    t, psi : array_like, (n,)
        Times as logged (s) and the record (rad).
    fit : Fit
    title : str
    angle_scale : float
        Unit of the angle axis, rad.
    angle_unit : str
        Its name.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> import gyrograv as gg
    >>> t = gg.sample_times(300, 1.0)
    >>> psi = gg.simulate(t, R=60 * gg.ARCSEC, A=0.02, beta=0.6, omega0=2 * np.pi / 100,
    ...                   noise_sd=2 * gg.ARCSEC, rng=np.random.default_rng(1))
    >>> fig = plots.recording_fit(t, psi, gg.fit_recording(psi, t, period=100, method="lsq"), title="lsq")
    >>> len(fig.axes)
    2
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    t = np.asarray(t, dtype=float)
    psi = np.asarray(psi, dtype=float)
    origin = t[0]
    x = t - origin
    R, se = fit.R / angle_scale, fit.standard_error / angle_scale
    band = np.isfinite(se)
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8.0, 4.8), height_ratios=[2, 1],
                                      layout="constrained")
    spiked = np.zeros(t.size, bool)
    if getattr(fit, "spikes", None) is not None and len(fit.spikes) and t.size == fit.n + fit.rejected:
        spiked[np.asarray(fit.spikes)] = True
    kept = ~spiked
    top.plot(x[kept], psi[kept] / angle_scale, ".", ms=2, color="0.6", label="samples")
    curve = None
    if not fit.marks:
        curve = fit.fitted(t)
        top.plot(x, curve / angle_scale, color="C0", lw=1.0, label="fitted model")
    from ._display import measured

    label = "R = " + (measured(R, se, " " + angle_unit) if band else f"{R:.6g} {angle_unit} (no standard error)")
    top.axhline(R, color="C1", lw=1.2, label=label)
    if band:
        top.axhspan(R - se, R + se, color="C1", alpha=0.25, lw=0, label="+/- 1 standard error")
    if fit.marks:
        rt, rv = fit.marks["readings"]
        top.plot(rt - origin, rv / angle_scale, "o", ms=5, mfc="none", color="C3", label=fit.marks["readings_label"])
        pt, pv = fit.marks["parts"]
        bottom.plot(pt - origin, pv / angle_scale - R, "o", ms=4, color="C3", label=f"{fit.marks['parts_label']} - R")
        bottom.set_ylabel(f"part - R [{angle_unit}]")
    else:
        residual = (psi - curve) / angle_scale
        bottom.plot(x[kept], residual[kept], ".", ms=2, color="C3", label="data - fit")
        bottom.set_ylabel(f"residual [{angle_unit}]")
        if spiked.any():
            _mark_spikes(bottom, x[spiked], residual[spiked], residual[kept], label=None)
    if spiked.any():
        _mark_spikes(top, x[spiked], psi[spiked] / angle_scale, psi[kept] / angle_scale,
                     label=f"rejected as spikes ({int(spiked.sum())})")
    if band and fit.marks:  # the parts scatter about R by about sqrt(K) SE; residuals of samples do not
        bottom.axhspan(-se, se, color="C1", alpha=0.25, lw=0)
    bottom.axhline(0.0, color="C1", lw=0.8)
    top.set_ylabel(f"angle [{angle_unit}]")
    top.set_title(title)
    bottom.set_xlabel("time from the first sample [s]")
    for ax in (top, bottom):
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False, borderaxespad=0.0)
    return fig


def _mark_spikes(ax, x, y, kept, *, label):
    """Crosses at the rejected samples, the axis scaled to the kept ones (a spike beyond them at the edge)."""
    low, high = float(np.min(kept)), float(np.max(kept))
    pad = 0.08 * (high - low) or 1.0
    low, high = low - pad, high + pad
    ax.set_ylim(low, high)
    ax.plot(x, np.clip(y, low, high), "x", ms=5, color="k", label=label, clip_on=False)


def determinant_curves(gamma, curves: dict, *, marks=()):
    """det c_{n,gamma} / n^3 against gamma/pi for several n, with vertical marks.

    Parameters
    ----------
    gamma : array_like
        omega dt, rad.
    curves : dict
        Label -> det c / n^3 at ``gamma``.
    marks : sequence of (float, str)
        Vertical marks at gamma/pi, with their labels.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> g = np.linspace(0.1, 3.0, 50)
    >>> fig = plots.determinant_curves(g, {"n = 3": np.sin(g) ** 2}, marks=[(1.0, "pi")])
    >>> len(fig.axes[0].get_lines())   # the curve and the mark
    2
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    for label, values in curves.items():
        ax.plot(np.asarray(gamma) / np.pi, values, label=label)
    for x, text in marks:
        ax.axvline(x, color="0.4", ls=":", lw=1)
        ax.annotate(text, (x, ax.get_ylim()[1]), textcoords="offset points", xytext=(3, -12), fontsize=8)
    ax.set_xlabel(r"$\gamma/\pi = \omega\Delta t/\pi$")
    ax.set_ylabel(r"$\det c_{n,\gamma}\,/\,n^3$")
    ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5))
    return fig


def error_map(n_values, gamma_values, log10_error, *, title: str, coverage_periods=0.1, levels=None):
    """log10 of a relative error over (gamma, n), with the line where the record covers a given fraction of a period.

    Parameters
    ----------
    n_values, gamma_values : array_like
        The grid.
    log10_error : array_like, (len(n_values), len(gamma_values))
    title : str
    coverage_periods : float
        The fraction of a period of the dashed line.
    levels : array_like, optional
        Contour levels (default -17 .. 0).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> n, g = np.array([3, 10, 100]), np.array([0.01, 0.1, 1.0])
    >>> fig = plots.error_map(n, g, -np.log10(n)[:, None] - np.log10(1 / g), title="demo")
    >>> fig.axes[0].get_ylabel()
    'number of samples n'
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    levels = np.arange(-17, 1) if levels is None else levels
    mesh = ax.contourf(gamma_values, n_values, np.clip(log10_error, levels[0], levels[-1]), levels=levels, cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="log10 relative error")
    g = np.asarray(gamma_values)
    ax.plot(g, 1 + coverage_periods * 2 * np.pi / g, color="w", ls="--", lw=1.2)
    ax.annotate(f"record covers {coverage_periods:g} period", (g[len(g) // 3], 1 + coverage_periods * 2 * np.pi / g[len(g) // 3]),
                color="w", fontsize=8, textcoords="offset points", xytext=(4, 4))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(min(n_values), max(n_values))
    ax.set_xlabel(r"$\gamma = \omega\Delta t$ [rad]")
    ax.set_ylabel("number of samples n")
    ax.set_title(title)
    return fig


def loglog_residual(x, y, *, slope_reference: float, xlabel: str, ylabel: str, title: str):
    """A residual against a perturbation size on log-log axes, with a reference slope through the last point.

    Parameters
    ----------
    x, y : array_like
    slope_reference : float
        Slope of the reference line.
    xlabel, ylabel, title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> x = np.array([1e-3, 1e-2, 1e-1])
    >>> fig = plots.loglog_residual(x, x**2, slope_reference=2, xlabel="size", ylabel="residual", title="demo")
    >>> [line.get_label() for line in fig.axes[0].get_lines()]
    ['measured', 'slope 2 (offset x3)']
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    fig, ax = plt.subplots()
    ax.loglog(x, y, "o-", label="measured")
    # the reference line is drawn three times higher than the last point so that it does not hide the data
    ax.loglog(x, 3 * y[-1] * (x / x[-1]) ** slope_reference, "--", color="0.5", label=f"slope {slope_reference:g} (offset x3)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    return fig


def lines(x, series: dict, *, xlabel: str, ylabel: str, title: str, logx: bool = False, logy: bool = False,
          unit: str | None = None):
    """Several curves against one x; log axes on request (absolute values on a log y axis).

    ``unit``, if given, is appended to the y label after the absolute-value bars of a log
    axis: ``ylabel="Delta R5", unit="arcsec"`` reads ``|Delta R5| [arcsec]``. Without it the
    label is used as given (a unit written into ``ylabel`` ends up inside the bars).

    Parameters
    ----------
    x : array_like
    series : dict
        Label -> values at ``x``.
    xlabel, ylabel, title : str
    logx, logy : bool
    unit : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> fig = plots.lines([1, 2, 3], {"a": [-1, 2, 3]}, xlabel="x", ylabel="Delta R5", title="demo",
    ...                   logy=True, unit="arcsec")
    >>> fig.axes[0].get_ylabel()
    '|Delta R5| [arcsec]'
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    for label, y in series.items():
        y = np.asarray(y, dtype=float)
        ax.plot(x, np.abs(y) if logy else y, label=label)
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
        ylabel = f"|{ylabel}|" if not ylabel.startswith("RMS") else ylabel
    if unit is not None:
        ylabel = f"{ylabel} [{unit}]"
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    return fig


def map2d(x, y, z, *, xlabel: str, ylabel: str, label: str, title: str):
    """A filled map z(y, x) with a colour bar (z has shape (len(y), len(x))).

    Parameters
    ----------
    x, y : array_like
    z : array_like, (len(y), len(x))
    xlabel, ylabel, label, title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> fig = plots.map2d([0, 1, 2], [0, 1], np.zeros((2, 3)), xlabel="x", ylabel="y", label="z", title="demo")
    >>> len(fig.axes)   # the map and its colour bar
    2
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    mesh = ax.pcolormesh(x, y, z, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(False)
    return fig


def ratio_panels(sweeps: dict, checks: dict, *, xlabels: dict, title: str):
    """analytic/simulated against the size of each perturbation, one panel per source (three to a row).

    Each panel has its own y axis, so that a small deviation from 1 in one source is not flattened
    by a large one in another.

    Parameters
    ----------
    sweeps : dict
        Source -> perturbation sizes.
    checks : dict
        Source -> (analytic, simulated) pairs at those sizes.
    xlabels : dict
        Source -> x label.
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> sizes = [1e-5, 1e-4]
    >>> fig = plots.ratio_panels({"damping": sizes}, {"damping": [(1.0, 1.0), (2.0, 2.01)]},
    ...                          xlabels={"damping": "xi [1/s]"}, title="demo")
    >>> fig.axes[0].get_title()
    'damping'
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    columns = min(3, len(sweeps))
    rows = -(-len(sweeps) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(9.0, 3.0 * rows), squeeze=False)
    for ax, (name, sizes) in zip(axes.flat, sweeps.items()):
        analytic, simulated = np.asarray(checks[name]).T
        ratio = analytic / simulated
        ax.semilogx(sizes, ratio, "o-")
        ax.axhline(1.0, color="0.5", lw=0.8)
        # at least +/- 1 % around 1, so that rounding-level scatter of an exact term is not blown up
        ax.set_ylim(min(ratio.min(), 0.99) - 0.002, max(ratio.max(), 1.01) + 0.002)
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.set_title(name.replace("_", " "), fontsize=9)
        ax.set_xlabel(xlabels[name], fontsize=8)
        ax.set_ylabel("analytic / simulated", fontsize=8)
    for ax in list(axes.flat)[len(sweeps):]:
        ax.set_visible(False)
    fig.suptitle(title, fontsize=9)
    return fig


def estimator_comparison(periods, rms: dict, bounds: dict, *, title: str):
    """RMS error of each estimator against observation time, with the Cramer-Rao bounds in black, one line style each.

    The estimators are drawn with distinct markers as well as colours, so that curves that coincide
    (LSQ and the static filter, say) can still be told apart; the legend sits outside the axes.

    Parameters
    ----------
    periods : array_like
        Observation times, T_C / T0.
    rms : dict
        Estimator -> RMS error (arcsec) at ``periods``.
    bounds : dict
        Case -> Cramer-Rao bound (arcsec) at ``periods``.
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> fig = plots.estimator_comparison([1, 2, 3], {"LSQ": [3.0, 2.0, 1.0]},
    ...                                  {"frequency_known": [0.3, 0.2, 0.1]}, title="demo")
    >>> [line.get_label() for line in fig.axes[0].get_lines()]
    ['LSQ', 'CRLB, frequency known']
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.0, 4.2))
    markers = "osD^vP*X"
    for k, (name, values) in enumerate(rms.items()):
        ax.semilogy(periods, values, marker=markers[k % len(markers)], ms=4 if k else 6, mfc="none" if k == 0 else None,
                    label=name)
    for style, (case, values) in zip(("--", ":", "-.", (0, (5, 1, 1, 1))), bounds.items()):
        ax.semilogy(periods, values, linestyle=style, lw=1.2, color="k", label=f"CRLB, {case.replace('_', ' ')}")
    ax.set_xlabel("observation time $T_C/T_0$")
    ax.set_ylabel("RMS error of R [arcsec]")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def cost_scaling(by_n: dict, by_m: dict, *, n_floor, floor_per_record, m_values, floor_per_batch, title: str):
    """Measured cost on log-log axes: per record against n (left), per batch against m (right), the floor dashed.

    ``by_n`` maps an estimator to (n values, seconds per record); ``by_m`` to seconds per batch
    at ``m_values``. The floor is reading every sample once (``psi.sum(axis=1)``).

    Parameters
    ----------
    by_n : dict
        Estimator -> (n values, seconds per record).
    by_m : dict
        Estimator -> seconds per batch at ``m_values``.
    n_floor, floor_per_record : array_like
        The floor per record against n.
    m_values, floor_per_batch : array_like
        The floor per batch against m.
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> fig = plots.cost_scaling({"LSQ": ([10, 100], [1e-6, 2e-6])}, {"LSQ": [1e-5, 1e-4]},
    ...                          n_floor=[10, 100], floor_per_record=[1e-7, 1e-6], m_values=[10, 100],
    ...                          floor_per_batch=[1e-6, 1e-5], title="demo")
    >>> len(fig.axes)
    2
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 4.8), gridspec_kw={"width_ratios": (1.0, 0.6)})
    for name, (n, seconds) in by_n.items():
        left.loglog(n, np.asarray(seconds) * 1e6, "o-", ms=3, label=name)
    left.loglog(n_floor, np.asarray(floor_per_record) * 1e6, "k--", label="floor: read every sample once")
    left.set_xlabel("samples per record n")
    left.set_ylabel("cost per record [µs]")
    left.legend(fontsize=7, ncol=2, loc="upper left", bbox_to_anchor=(0.0, -0.2))
    for name, seconds in by_m.items():
        right.loglog(m_values, np.asarray(seconds) * 1e6, "o-", ms=3, label=name)
    right.loglog(m_values, np.asarray(floor_per_batch) * 1e6, "k--", label="floor")
    right.set_xlabel("records per batch m")
    right.set_ylabel("cost per batch [µs]")
    right.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    return fig


def normalised_errors(rows: list, *, title: str, shown: int = 200):
    """(R-hat - R) / SE of each estimator's records on one case, as a strip, with the +/-2 band.

    ``rows`` are rows of :func:`gyrograv.departures.study` for one case (each with ``errors`` and
    ``ses`` in arcseconds). A point inside the band is a record whose +/-2 SE interval covers the
    truth; the share inside is the coverage printed beside each strip. Records without a
    standard error are left out (and counted as not covered in the share). The axis is linear
    within +/-4 and logarithmic beyond, so that a confident error of hundreds of SE still shows.

    Parameters
    ----------
    rows : list of dict
        Each with ``estimator``, ``errors``, ``ses`` and ``coverage``.
    title : str
    shown : int
        Records drawn per estimator.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> rows = [{"estimator": "joint", "errors": [0.1, -0.3, 2.0], "ses": [0.1, 0.2, 0.1], "coverage": 2 / 3}]
    >>> fig = plots.normalised_errors(rows, title="demo")
    >>> [t.get_text() for t in fig.axes[0].get_xticklabels()]
    ['joint']
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 3.0))
    rng = np.random.default_rng(0)  # horizontal jitter of the points only
    for k, row in enumerate(rows):
        z = np.asarray(row["errors"][:shown]) / np.asarray(row["ses"][:shown])
        z = z[np.isfinite(z)]
        inside = np.abs(z) <= 2
        x = k + rng.uniform(-0.25, 0.25, z.size)
        ax.plot(x[inside], z[inside], ".", ms=3, color="C0")
        ax.plot(x[~inside], z[~inside], ".", ms=3, color="C3")
        ax.annotate(f"{row['coverage']:.0%}", (k, 1.0), xycoords=("data", "axes fraction"), ha="center", va="bottom",
                    fontsize=8)
    ax.axhspan(-2, 2, color="0.85", zorder=0)
    ax.set_yscale("symlog", linthresh=4)
    ax.set_xticks(range(len(rows)), [row["estimator"] for row in rows], fontsize=8)
    ax.set_ylabel(r"$(\hat R - R)\,/\,\mathrm{SE}$")
    ax.set_title(title, fontsize=9, pad=14)
    return fig


def coverage_overview(rows: list, *, title: str):
    """Coverage of +/-2 SE (left, with 95 % Wilson intervals) and RMS error over the true-noise bound (right), by case.

    ``rows`` are all rows of :func:`gyrograv.departures.study`.

    Parameters
    ----------
    rows : list of dict
        Each with ``case``, ``estimator``, ``coverage``, ``coverage_low``, ``coverage_high`` and
        ``rms_over_bound``.
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> rows = [{"case": "white", "estimator": "joint", "coverage": 0.95, "coverage_low": 0.9,
    ...          "coverage_high": 0.98, "rms_over_bound": 1.0}]
    >>> fig = plots.coverage_overview(rows, title="demo")
    >>> [t.get_text() for t in fig.axes[0].get_yticklabels()]
    ['white']
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    cases = list(dict.fromkeys(r["case"] for r in rows))
    estimators = list(dict.fromkeys(r["estimator"] for r in rows))
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 4.2), sharey=True)
    markers = "osD^vP"
    for j, name in enumerate(estimators):
        mine = {r["case"]: r for r in rows if r["estimator"] == name}
        y = np.arange(len(cases)) + (j - (len(estimators) - 1) / 2) * 0.16
        cov = np.array([mine[c]["coverage"] for c in cases])
        err = np.maximum(0.0, [[mine[c]["coverage"] - mine[c]["coverage_low"] for c in cases],
                        [mine[c]["coverage_high"] - mine[c]["coverage"] for c in cases]])
        left.errorbar(cov, y, xerr=err, fmt=markers[j % len(markers)], ms=4, lw=1, label=name)
        right.semilogx([mine[c]["rms_over_bound"] for c in cases], y, markers[j % len(markers)], ms=4, label=name)
    left.axvline(0.95, color="k", ls="--", lw=1)
    left.axvline(0.90, color="k", ls=":", lw=1)
    right.axvline(1.5, color="k", ls=":", lw=1)
    right.axvline(1.0, color="k", ls="--", lw=1)
    left.set_yticks(range(len(cases)), cases)
    left.invert_yaxis()
    left.set_xlabel("share of records with |error| <= 2 SE")
    right.set_xlabel("RMS error / Cramér–Rao bound (true noise)")
    right.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(title, fontsize=10)
    return fig


def turning_point_run(readings, *, reference: float, title: str, printed=None, levels=None, damped=None):
    """A run of turning-point readings (rad): its Schuler means and its half-swings.

    Left, the three-point Schuler means in arcseconds past ``reference`` (rad) against the number
    of the mean, with the ``printed`` ones (rad, NaN where missing) as open circles, and each of
    ``levels`` ({label: (R, standard_error, first, last)}, rad, means numbered from 1) as a line
    with its +/-2 SE band over the means it spans. Right, the half-swings abs(a_{k+1} - a_k) in
    arcseconds on a log axis, with the geometric decay abs(A) q^k (1 + q) of each ``damped`` fit
    ({label: (TurningPointEstimate, first reading index)}) over the readings it fitted.

    Parameters
    ----------
    readings : array_like
        Turning-point readings, rad.
    reference : float
        The level the left axis counts from, rad.
    title : str
    printed : array_like, optional
        Printed Schuler means to compare, rad (NaN where lost).
    levels : dict, optional
        Label -> (R, SE, first, last) drawn as a level over those means.
    damped : dict, optional
        Label -> (TurningPointEstimate, first reading) drawn on the half-swings.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> import math
    >>> from gyrograv import reversal
    >>> a = reversal.read_turning_points(reversal.data_path()).readings
    >>> fig = plots.turning_point_run(a, reference=math.pi, title="run")
    >>> len(fig.axes)
    2
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    from .estimators.reversal import format_dms, schuler_means

    a = np.asarray(readings, dtype=float)
    N = (schuler_means(a) - reference) / ARCSEC
    k = np.arange(1, N.size + 1)
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.8))
    left.plot(k, N, "o-", color="C0", label="Schuler means, recomputed", zorder=3)
    if printed is not None:
        p = (np.asarray(printed, dtype=float)[:N.size] - reference) / ARCSEC
        left.plot(k[:p.size], p, "o", mfc="none", mec="k", ms=9, label="as printed")
    for i, (label, (R, se, first, last)) in enumerate((levels or {}).items()):
        x = np.array([first - 0.4, last + 0.4])
        y = (R - reference) / ARCSEC
        left.plot(x, [y, y], color=f"C{i + 1}", label=label)
        if np.isfinite(se):
            left.fill_between(x, y - 2 * se / ARCSEC, y + 2 * se / ARCSEC, color=f"C{i + 1}", alpha=0.15, lw=0)
    left.set_xlabel("Schuler mean number")
    left.set_ylabel(f"arcsec past {format_dms(reference, 0)}")
    left.legend(fontsize=7, loc="best")
    h = np.abs(np.diff(a)) / ARCSEC
    right.semilogy(np.arange(1, h.size + 1), h, "o", color="C0", label="half-swings")
    for i, (label, (est, first)) in enumerate((damped or {}).items()):
        count = est.residuals.size - 1
        j = np.arange(count)
        A, q = abs(est.parameters["A"]), est.parameters["q"]
        right.semilogy(first + 1 + j, A * q ** j * (1 + q) / ARCSEC, color=f"C{i + 1}", label=label)
    right.set_xlabel("half-swing number")
    right.set_ylabel("half-swing [arcsec]")
    right.legend(fontsize=7, loc="best")
    fig.suptitle(title)
    return fig


def day_summary(start_s, R, standard_error, *, angle_unit: str, first_iso: str | None = None, mean=None):
    """A day of files: each file's R +/- its standard error against its start time.

    ``start_s`` are the files' start times in s (Unix seconds when ``first_iso``, the first file's
    start in ISO 8601, is given; else on the files' clock); ``R`` and ``standard_error`` in
    ``angle_unit``; ``mean``, optional, the (weighted mean, its standard error) drawn as a line
    and band. A file without a standard error is drawn as an open marker without a bar. Time runs
    in hours from the first file's start.

    Parameters
    ----------
    start_s : array_like
        Each file's start, s.
    R, standard_error : array_like
        Each file's R and SE, in ``angle_unit``.
    angle_unit : str
    first_iso : str, optional
        The first start as ISO 8601, for the axis label.
    mean : tuple of float, optional
        (weighted mean, its SE).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gyrograv import plots
    >>> fig = plots.day_summary([0.0, 3600.0], [60.0, 60.1], [0.1, 0.1], angle_unit="arcsec", mean=(60.05, 0.07))
    >>> fig.axes[0].get_ylabel()
    'R [arcsec]'
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    x = np.asarray(start_s, dtype=float)
    R = np.asarray(R, dtype=float)
    se = np.asarray(standard_error, dtype=float)
    hours = (x - (x[0] if x.size else 0.0)) / 3600.0
    fig, ax = plt.subplots(figsize=(8.0, 3.6), layout="constrained")
    ok = np.isfinite(se)
    ax.errorbar(hours[ok], R[ok], yerr=se[ok], fmt="o", ms=4, color="C0", capsize=2, lw=1, label="R +/- SE of each file")
    if (~ok).any():
        ax.plot(hours[~ok], R[~ok], "o", ms=4, mfc="none", color="C3", label="no standard error")
    if mean is not None:
        from ._display import measured

        m, s = mean
        ax.axhline(m, color="C1", lw=1.2, label=f"weighted mean {measured(m, s, ' ' + angle_unit)}")
        ax.axhspan(m - s, m + s, color="C1", alpha=0.25, lw=0, label="+/- its standard error")
    ax.set_xlabel("start time [h" + (f" from {first_iso}]" if first_iso else " from the first file's start]"))
    ax.set_ylabel(f"R [{angle_unit}]")
    ax.set_title(f"R over the day: {R.size} file{'s' * (R.size != 1)}")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False, borderaxespad=0.0)
    return fig
