"""``python -m gyrograv`` / ``gyrograv``: estimate R from a recorded angle-sensor signal.

    gyrograv RECORDING.csv --period 420 [--method joint|lsq|cofactor|kalman|turning-points|transit]
             [--time-column time] [--angle-column angle] [--units rad|deg|arcsec]
             [--disturbance [auto|yes|no]] [--noise auto|white|ar1|rw+white|ar1+white] [--keep-spikes]
             [--json OUT.json] [--plot OUT.png]

The CSV needs a header row with a time column (seconds as logged: jitter, gaps and any epoch
are fitted as they are; only decreasing or repeated stamps are refused) and an angle column
(in ``--units``, radians by default). The default method is the joint fit, the book's
recommended estimator (:func:`gyrograv.recording.fit_recording`). The estimate of R is printed
in the input units with its standard error, the noise model that standard error assumes, the
diagnostics and any warnings. Errors in the input give a message and exit status 2, and no
output file is left half-written.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["main", "read_recording"]

UNITS = {"rad": 1.0, "deg": math.pi / 180.0, "arcsec": math.pi / (180.0 * 3600.0)}
from .recording import METHODS  # noqa: E402  (joint first: the default)


class InputError(ValueError):
    """A problem with the user's input, reported as a message and exit status 2."""


def read_recording(path, *, time_column: str = "time", angle_column: str = "angle", units: str = "rad"):
    """Read and check a recording: returns (times in s as logged, angles in rad)."""
    path = Path(path)
    if units not in UNITS:
        raise InputError(f"--units must be one of {sorted(UNITS)}, got {units!r}")
    if not path.is_file():
        raise InputError(f"no such file: {path}")
    try:
        with path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"cannot read {path} as CSV: {exc}") from None
    if not rows:
        raise InputError(f"{path} has no data rows")
    for column in (time_column, angle_column):
        if column not in rows[0]:
            raise InputError(f"{path} has no column {column!r}; its columns are {list(rows[0])}")

    def numbers(column):
        out = []
        for line, row in enumerate(rows, start=2):
            text = (row.get(column) or "").strip()
            try:
                value = float(text)
            except ValueError:
                raise InputError(f"{path}, line {line}: {column!r} is not a number: {text!r}") from None
            if not math.isfinite(value):
                raise InputError(f"{path}, line {line}: {column!r} is {text!r}; every value must be finite")
            out.append(value)
        return np.array(out)

    t = numbers(time_column)
    psi = numbers(angle_column) * UNITS[units]
    if t.size < 3:
        raise InputError(f"{path} has {t.size} samples; at least 3 are needed (the model has three unknowns)")
    steps = np.diff(t)
    if not np.all(steps > 0):
        k = int(np.argmax(steps <= 0))
        what = "repeats" if steps[k] == 0 else "goes back from"
        raise InputError(f"{path}, line {k + 3}: the time stamp {t[k + 1]:.10g} {what} {t[k]:.10g} on line {k + 2}; "
                         "time stamps must be strictly increasing (duplicated or decreasing times cannot be fitted)")
    return t, psi


def _atomic_write(path: Path, write) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _plot(path, t, psi, fitted, scale, unit, title):
    """The data, the fit (if the method has a curve) and the residuals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plots import record_fit

    fig = record_fit(t, psi, fitted, title=title, angle_scale=scale, angle_unit=unit, time_scale=1.0, time_unit="s")
    fig.set_layout_engine("constrained")
    try:
        _atomic_write(Path(path), lambda tmp: fig.savefig(tmp, format=Path(path).suffix.lstrip(".") or "png"))
    finally:
        plt.close(fig)


def main(argv=None) -> int:
    from . import __version__
    from .recording import fit_recording

    parser = argparse.ArgumentParser(prog="gyrograv", description="Estimate R (the offset of the angle sensor's zero from north) from a recording.")
    parser.add_argument("recording", help="CSV file with a header row")
    parser.add_argument("--method", default="joint", choices=METHODS,
                        help="estimator (default: joint, the recommended one: it fits the period and the damping too)")
    parser.add_argument("--period", type=float, help="precession period T0, s (roughly, within a few per cent, for joint)")
    parser.add_argument("--time-column", default="time")
    parser.add_argument("--angle-column", default="angle")
    parser.add_argument("--units", default="rad", choices=sorted(UNITS), help="units of the angle column and of the output")
    parser.add_argument("--disturbance", nargs="?", const="yes", default="auto", choices=("auto", "yes", "no"),
                        help="joint: fit a settling transient D exp(-t/tau): auto (default: when the BIC supports it), yes, no")
    parser.add_argument("--noise", default="auto", choices=("auto", "white", "ar1", "rw+white", "ar1+white"),
                        help="noise model of the standard error: auto (default: chosen by the BIC from the residuals), "
                             "white, ar1 (AR(1) on the actual steps), rw+white (a random walk plus white noise), ar1+white")
    parser.add_argument("--keep-spikes", action="store_true", help="do not reject spikes")
    parser.add_argument("--json", metavar="FILE", help="also write the result as JSON")
    parser.add_argument("--plot", metavar="FILE", help="write a figure of the data, the fit and the residuals")
    parser.add_argument("--version", action="version", version=f"gyrograv {__version__}")
    args = parser.parse_args(argv)
    try:
        if args.period is not None and not (math.isfinite(args.period) and args.period > 0):
            raise InputError(f"--period must be a positive number of seconds, got {args.period!r}")
        if args.period is None and args.method not in ("turning-points", "transit"):
            raise InputError(f"--period (the precession period T0 in seconds) is required for --method {args.method}")
        scale = UNITS[args.units]
        t, psi = read_recording(args.recording, time_column=args.time_column, angle_column=args.angle_column, units=args.units)
        disturbance = {"auto": "auto", "yes": True, "no": False}[args.disturbance]
        fit = fit_recording(psi, t, period=args.period, method=args.method, disturbance=disturbance, noise=args.noise,
                            reject_spikes=not args.keep_spikes)
    except ValueError as exc:  # InputError and the library's own validation errors
        print(f"gyrograv: error: {exc}", file=sys.stderr)
        return 2
    unit = args.units
    print(_report(fit, scale, unit))
    payload = _payload(fit, scale, unit, args.recording, __version__)
    try:
        if args.json:
            text = json.dumps(payload, indent=2, allow_nan=False) + "\n"
            _atomic_write(Path(args.json), lambda tmp: Path(tmp).write_text(text))
        if args.plot:
            curve = fit.fitted(t) if fit.method not in ("turning-points", "transit") else None
            _plot(args.plot, t - t[0], psi, curve, scale, unit, f"{Path(args.recording).name}: {fit.method}")
    except OSError as exc:
        print(f"gyrograv: error: cannot write output: {exc}", file=sys.stderr)
        return 2
    return 0


_ANGLES = {"R", "A", "D", "Ac", "As"}


def _in_units(name, value, scale):
    if value is None or not math.isfinite(value):
        return None
    return value / scale if name in _ANGLES else value


def _report(fit, scale, unit) -> str:
    def angle(x):
        return "n/a" if not math.isfinite(x) else f"{x / scale:.6g} {unit}"
    lines = [f"method           {fit.method}" + ("" if fit.converged else "  (NOT converged)"),
             f"R                {angle(fit.R)}",
             f"standard error   {'n/a' if not math.isfinite(fit.standard_error) else f'{fit.standard_error / scale:.3g} {unit}'}",
             f"noise model      {fit.noise_model}"]
    for name in ("period", "xi", "D", "tau"):
        if name in fit.parameters:
            value, se = fit.parameters[name], fit.standard_errors.get(name, math.nan)
            shown = angle(value) if name in _ANGLES else f"{value:.6g}"
            err = (f"{se / scale:.2g} {unit}" if name in _ANGLES else f"{se:.2g}") if math.isfinite(se) else "n/a"
            lines.append(f"{name:<16} {shown} +/- {err}" + {"period": " s", "xi": " 1/s", "tau": " s"}.get(name, ""))
    lines += [f"samples n        {fit.n}" + (f" ({fit.rejected} rejected as spikes)" if fit.rejected else ""),
              f"observation time {fit.observation_time:g} s" + (f" = {fit.periods:.3g} periods" if math.isfinite(fit.periods) else ""),
              "residual RMS     " + (angle(fit.residual_rms) if math.isfinite(fit.residual_rms) else "n/a (no fitted curve)")]
    lines += [f"note: {s}" for s in fit.notes]
    lines += [f"WARNING: {s}" for s in fit.warnings]
    return "\n".join(lines)


def _payload(fit, scale, unit, path, version) -> dict:
    d = fit.as_dict()
    d["R"] = _in_units("R", fit.R, scale)
    d["standard_error"] = _in_units("R", fit.standard_error, scale)
    d["residual_rms"] = _in_units("R", fit.residual_rms, scale)
    d["parameters"] = {k: _in_units(k, x, scale) for k, x in fit.parameters.items()}
    d["standard_errors"] = {k: _in_units(k, x, scale) for k, x in fit.standard_errors.items()}
    return {"file": str(path), "tool": f"gyrograv {version}", "units": unit, **d}
