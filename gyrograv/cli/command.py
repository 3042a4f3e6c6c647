"""``gyrograv`` / ``python -m gyrograv``: estimate R from recorded angle-sensor files.

    gyrograv FILE [FILE ...] [--period 420] [--method joint|lsq|cofactor|kalman|turning-points|transit]
             [--time-column time] [--angle-column angle] [--units rad|deg|arcmin|arcsec]
             [--time-units s|ms|min] [--delimiter ,|;|tab|whitespace] [--decimal .|,] [--thousands ,|.|']
             [--encoding utf-8] [--max-rows 5000000]
             [--disturbance [auto|yes|no]] [--noise auto|white|ar1|rw+white|ar1+white] [--keep-spikes]
             [--json OUT.json] [--plot OUT.png] [--table OUT.csv]
             [--skip-bad-rows] [--skip-rows N] [--no-header] [--date YYYY-MM-DD] [--time-format FMT]
             [--valid-column NAME --valid-value V] [--period-uncertainty S] [--output-units UNIT]
             [--summary] [--summary-plot OUT.png]
    gyrograv READINGS [READINGS ...] --turning-points [--units deg|arcmin|arcsec|rad]

Each file needs a time column and an angle column, named in a header row or given by number (a
two-column file needs neither); the dialect (delimiter, decimal commas, BOM, comments,
date-times, times of day) is found or given (:mod:`gyrograv.csvfile`), and untidy files are read
on purpose with the options that say how. Without ``--period`` the period is taken from the
record's zero crossings. ``--summary`` and ``--summary-plot`` combine a day's files
(:mod:`gyrograv.day`). The
default method is the joint fit, the book's recommended estimator
(:func:`gyrograv.recording.fit_recording`). For one file the full report is printed: R in the
input units with its standard error, the noise model it assumes, the fitted period and damping,
diagnostics, notes and warnings. For several, one line per file, and ``--table`` writes them as
CSV, a bad file getting its row with the error. The exit status is 0 when every file was fitted
and converged, 2 when any was not, did not converge, or the arguments were wrong, 130 on Ctrl-C;
never a traceback. Outputs are checked before any file is fitted and written only at the end,
all or nothing (:mod:`gyrograv._outputs`); a run that fails leaves every output file as it was.

With ``--turning-points`` each file is instead a list of turning-point readings, one a line in
time order, as a gyro-theodolite observer writes them (``179.01.56`` or ``179°01'56"``, or
decimal with ``--units``; optionally a time and a side column): R is printed in D°M'S" with its
standard error by Schuler's multi-point weights and by the damped turning-point model, and the
three-point Schuler means (:mod:`gyrograv.reversal`).

Start-up is paid once per call: the heavy modules (pandas, scipy's optimisers, matplotlib) are
imported only when a file is read, fitted or drawn, and sympy never.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
from pathlib import Path

__all__ = ["main", "read_recording", "METHODS", "UNITS"]

# The estimators, joint first (the default); kept in step with gyrograv.recording.METHODS by a test,
# and written out here so that --help does not import the fitting code.
METHODS = ("joint", "lsq", "cofactor", "kalman", "turning-points", "transit")
from ..recordings.csvfile import ANGLE_UNITS as _UNIT_RAD  # noqa: E402 (numpy only: the reader imports pandas when it reads)

UNITS = tuple(_UNIT_RAD)
_PLOT_FORMATS = ("png", "pdf", "svg", "svgz", "ps", "eps", "jpg", "jpeg", "tif", "tiff", "webp")
_SAME_ESTIMATOR = {"kalman": "lsq", "cofactor": "lsq"}
MAX_ROWS = 5_000_000
"""The default of ``--max-rows``: well above any real recording (5 million rows are six days at 10 Hz)."""

LONG_FILE_ROWS = 200_000
"""Files longer than this get a progress bar on a terminal (reading them and fitting take seconds)."""

TABLE_COLUMNS = ("file", "method", "R", "standard_error", "units", "converged", "periods", "residual_rms",
                 "noise_model", "period", "period_se", "xi", "xi_se", "n", "rejected", "warnings", "error",
                 "start", "start_s", "log_decrement", "log_decrement_se", "damping_percent_per_period", "quality")
"""The columns of ``--table``, one row per file."""


class InputError(ValueError):
    """A problem with the user's input, reported as a message and exit status 2.

    Parameters
    ----------
    message : str
        What is wrong, for the user.

    Examples
    --------
    >>> from gyrograv.cli.command import InputError
    >>> issubclass(InputError, ValueError)
    True
    """


def read_recording(path, **options):
    """:func:`gyrograv.csvfile.read_recording` (kept here for callers of earlier versions).

    Parameters
    ----------
    path : str or os.PathLike
    **options
        As :func:`gyrograv.csvfile.read_recording`.

    Returns
    -------
    Recording

    Raises
    ------
    RecordingFileError
        As :func:`gyrograv.csvfile.read_recording`.

    Examples
    --------
    >>> import gyrograv as gg
    >>> from gyrograv.cli.command import read_recording
    >>> t, psi = read_recording(gg.sample_path(), units="arcsec")
    >>> len(t)
    1471
    """
    from ..recordings.csvfile import read_recording as read

    return read(path, **options)


def _parser():
    from .. import __version__

    p = argparse.ArgumentParser(
        prog="gyrograv",
        description="Estimate R (the offset of the angle sensor's zero from north) from recordings of a gyroscopic "
                    "gravimeter's precession, with a standard error that says what it assumes.",
        epilog="Example, on the shipped sample (true R = 60 arcsec): gyrograv \"$(gyrograv --sample)\" --period 420 "
               "--units arcsec")
    p.add_argument("recordings", nargs="+", metavar="FILE", help="delimited text files with a header row ('-' reads standard input)")
    p.add_argument("--method", default="joint", choices=METHODS,
                   help="estimator (default: joint, the recommended one: it fits the period and the damping too; "
                        "kalman and cofactor are lsq computed another way, and the output says so)")
    p.add_argument("--period", type=float, help="precession period T0, s (roughly, within a few per cent, for joint; "
                                                "not needed by turning-points and transit; default: taken from the "
                                                "record's zero crossings)")
    p.add_argument("--period-uncertainty", type=float, metavar="S",
                   help="the told period's uncertainty, s: a note says when the fitted period differs by more")
    g = p.add_argument_group("reading the files")
    g.add_argument("--time-column", default="time", help="header of the time column, or its number from 1 (default: time; "
                                                         "a two-column file needs no names)")
    g.add_argument("--angle-column", default="angle", help="header of the angle column, or its number from 1 (default: angle)")
    g.add_argument("--units", default=None, choices=UNITS, help="units of the angle column, and of the output unless "
                                                                "--output-units is given (default: rad; with "
                                                                "--turning-points, of decimal readings)")
    g.add_argument("--time-units", default="s", choices=("s", "ms", "min"), help="units of a numeric time column (default: s)")
    g.add_argument("--delimiter", help="field delimiter: ',', ';', 'tab', 'whitespace' (default: found from the header)")
    g.add_argument("--decimal", choices=(".", ","), help="decimal mark (default: found from the data)")
    g.add_argument("--thousands", choices=(",", ".", "'"),
                   help="thousands separator (default: found where a number can mean nothing else; a number such as "
                        "36,000, which reads both ways, is refused unless --decimal or --thousands says which)")
    g.add_argument("--max-rows", type=int, default=MAX_ROWS, metavar="N",
                   help=f"refuse a file of more than N data rows (default: {MAX_ROWS:,}, six days at 10 Hz; a file of "
                        "1e7 rows takes minutes and gigabytes)")
    g.add_argument("--encoding", default="utf-8", help="text encoding, e.g. cp1251 (default: utf-8; a byte-order mark is handled)")
    _untidy_options(p)
    g = p.add_argument_group("fitting")
    g.add_argument("--disturbance", nargs="?", const="yes", default=None, choices=("auto", "yes", "no"),
                   help="joint only: fit a settling transient D exp(-t/tau): auto (default: when the BIC supports it), yes, no")
    g.add_argument("--noise", default=None, choices=("auto", "white", "ar1", "rw+white", "ar1+white"),
                   help="noise model of the standard error: auto (default: chosen by the BIC from the residuals), white, "
                        "ar1 (AR(1) on the actual steps), rw+white (a random walk plus white noise), ar1+white")
    g.add_argument("--keep-spikes", action="store_true", help="do not reject spikes")
    g = p.add_argument_group("outputs (checked before any file is fitted, written when all are)")
    g.add_argument("--json", metavar="OUT.json", help="the results as strict JSON (an object for one file, a list for several)")
    g.add_argument("--plot", metavar="OUT.png", help="a figure of the data, the fit and the residuals; with several files "
                                                     "the name must contain {stem} (the file's name without extension)")
    g.add_argument("--table", metavar="OUT.csv", help="one CSV row per file: " + ", ".join(TABLE_COLUMNS))
    _day_options(g)
    p.add_argument("--turning-points", action="store_true",
                   help="each file lists turning-point readings (D.MM.SS, D°M'S\", or decimal with --units), one a line "
                        "in time order, optionally with time and side (L/R) columns: print R in D°M'S\" with its standard "
                        "error and the Schuler means")
    p.add_argument("--version", action="version", version=f"gyrograv {__version__}")
    p.add_argument("--sample", action=_SampleAction,
                   help="print the path of the shipped sample recording (true R = 60 arcsec, period 420 s) and exit")
    return p


class _SampleAction(argparse.Action):
    """``--sample``: print where the installed package keeps its sample recording, and exit."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        from ..sample import sample_path

        print(sample_path())
        parser.exit()


def main(argv=None) -> int:
    """Run the tool; returns the exit status (0 all fitted and converged, 2 any failure, 130 on
    SIGINT, 128 + N on another signal that ends the run).

    Never a traceback: an unexpected exception is one line on stderr and status 2.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``); ``gyrograv --help`` lists them.

    Returns
    -------
    int
        The exit status.

    Examples
    --------
    >>> import contextlib, io
    >>> import gyrograv as gg
    >>> from gyrograv.cli.command import main
    >>> with contextlib.redirect_stdout(io.StringIO()) as out:
    ...     status = main([str(gg.sample_path()), "--units", "arcsec", "--period", "420"])
    >>> status, out.getvalue().splitlines()[4]
    (0, 'R                60.02 arcsec')
    """
    _tolerant_streams()
    previous = _signals_as_exceptions()
    try:
        return _main(argv)
    except KeyboardInterrupt:
        _error("interrupted (SIGINT); no output was written or replaced")
        return 130
    except _Terminated as exc:
        _error(f"stopped by signal {exc.signum}; no output was written or replaced")
        return 128 + exc.signum
    except Exception as exc:  # a bug: one line, not a traceback
        _error(f"internal error ({type(exc).__name__}: {exc}); please report it")
        return 2
    finally:
        _restore_signals(previous)


class _Terminated(BaseException):
    """SIGTERM or SIGHUP, raised where the run is, so that the outputs' clean-up runs."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def _signals_as_exceptions():
    import signal

    def handler(signum, frame):
        raise _Terminated(signum)

    previous = {}
    for name in ("SIGTERM", "SIGHUP"):
        number = getattr(signal, name, None)
        if number is None:
            continue
        try:
            previous[number] = signal.signal(number, handler)
        except (ValueError, OSError):  # not the main thread: the default action stays
            pass
    return previous


def _restore_signals(previous):
    import signal

    for number, old in previous.items():
        try:
            signal.signal(number, old)
        except (ValueError, OSError, TypeError):
            pass


def _tolerant_streams():
    """Printing never raises for a file name: characters the stream's encoding lacks (PYTHONIOENCODING=ascii)
    and the undecodable bytes of a non-UTF-8 name are written as backslash escapes."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError, io.UnsupportedOperation):
            pass


def _main(argv) -> int:
    args = _parser().parse_args(argv)
    if sys.stdout is None:  # run with stdout closed (>&-)
        _error("standard output is closed, so the report has nowhere to go; redirect it (e.g. > /dev/null)")
        return 2
    if args.turning_points:
        return _turning_points_main(args)
    args.units = args.units or "rad"
    try:
        outputs = _check_arguments(args)
    except InputError as exc:
        _error(str(exc))
        return 2
    results = _fit_all(args)
    many = len(args.recordings) > 1
    failed = sum(r["error"] is not None for r in results)
    unconverged = sum(r["error"] is None and not r["fit"].converged for r in results)
    if not _print_results(results, args, outputs, failed, unconverged):
        return 2
    # A batch writes its outputs with a row for each file that failed; a single file that failed
    # writes nothing, so that an earlier result is not replaced by an empty one.
    if outputs and (many or not (failed or unconverged)) and not _write_outputs(outputs, results, args):
        return 2
    return 2 if failed or unconverged else 0


def _fit_all(args) -> list:
    """Read and fit each file in turn (a progress bar on a terminal): a result row each, every joint fit
    warm-started from the last one that converged."""
    from .. import __version__

    results = []
    progress = _progress(args.recordings)
    start = None
    for path in progress:
        results.append(_one(path, args, __version__, start=start))
        start = _warm_start(results[-1], start)
    return results


def _print_results(results, args, outputs, failed, unconverged) -> bool:
    """Print the results and the errors; False when standard output cannot take them (a message says
    why). A reader that leaves (``gyrograv ... | head``) is not a failure: the outputs are still written."""
    try:
        _print_report(results, args, outputs, failed, unconverged)
        sys.stdout.flush()
    except BrokenPipeError:  # `gyrograv ... | head`: the reader left; the outputs are still written
        _silence_stdout()
    except OSError as exc:  # e.g. a full disk behind stdout: say so, and nothing more at exit
        _silence_stdout()
        _error(f"cannot print the results: {exc.strerror or exc}")
        return False
    return True


def _print_report(results, args, outputs, failed, unconverged):
    """The full report of one file or a line for each of several, the day's summary, each file's error,
    and the count of files fitted."""
    many = len(args.recordings) > 1
    if many:
        print(_lines(results, args.output_units))
    elif results[0]["error"] is None:
        print(_report(results[0]["fit"], args.output_units, results[0]))
    if args.summary:
        print(_day_text(results, args.output_units))
    for r in results:
        if r["error"] is not None:
            named = r["error"].startswith((r["file"], "no such file"))
            _error(f"{r['file']}: {r['error']}" if many and not named else r["error"])
    if not many and unconverged:
        _error("the fit did not converge: its R is not an estimate" + ("; no output was written" if outputs else ""))
    if many:
        fitted = len(results) - failed - unconverged
        print(f"{fitted} of {len(results)} files fitted" + (f", {failed} failed" if failed else "")
              + (f", {unconverged} did not converge" if unconverged else ""))


def _silence_stdout():
    """Point stdout at /dev/null, so that the interpreter's flush at exit does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, io.UnsupportedOperation):  # no real file descriptor (a test's StringIO)
        pass


def _error(message):
    if sys.stderr is None:  # closed (2>&-): print(file=None) would write to stdout
        return
    try:
        print(f"gyrograv: error: {message}", file=sys.stderr)
    except OSError:
        pass


def _progress(paths):
    if len(paths) < 2 or not _is_terminal(sys.stderr):
        return paths
    try:
        from tqdm import tqdm
    except ImportError:  # an install without tqdm: no bar, the same results
        return paths
    return tqdm(paths, unit="file", file=sys.stderr, leave=False)


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # closed (None) or detached
        return False


def _check_arguments(args) -> dict:
    """Every argument that can be checked before reading a file: returns {(kind, name): Target} of the outputs."""
    _check_fit_options(args)
    outputs = _named_outputs(args)
    if "plot" in outputs:
        _check_plot(outputs["plot"], len(args.recordings) > 1)
    return _output_targets(outputs, args.recordings)


def _check_fit_options(args):
    """The options of the reading and the fit, each against the others; sets the defaults of
    --disturbance and --noise."""
    if args.period is not None and not (math.isfinite(args.period) and args.period > 0):
        raise InputError(f"--period must be a positive number of seconds, got {args.period!r}")
    _check_day_arguments(args)
    if args.disturbance is not None and args.method != "joint":
        raise InputError(f"--disturbance applies to --method joint only (the transient is part of the joint model); "
                         f"--method {args.method} does not fit it")
    if args.noise is not None and args.method in ("turning-points", "transit"):
        raise InputError(f"--noise does not apply to --method {args.method}: its standard error comes from the scatter "
                         "of the parts it averages, not from a noise model")
    args.disturbance = args.disturbance or "auto"
    args.noise = args.noise or "auto"
    if args.max_rows < 3:
        raise InputError(f"--max-rows must be at least 3 (the model has three unknowns), got {args.max_rows}")
    if args.recordings.count("-") > 1:
        raise InputError("standard input ('-') can be read once")


def _named_outputs(args) -> dict:
    """{kind: name} of the outputs asked for (--json, --plot, --table, --summary-plot); an empty name is refused."""
    outputs = {}
    for kind in ("json", "plot", "table", "summary-plot"):
        value = getattr(args, kind.replace("-", "_"))
        if value is None:
            continue
        if value == "":
            raise InputError(f"--{kind} needs a file name")
        outputs[kind] = value
    return outputs


def _check_plot(name, many):
    """--plot: a {stem} in its name for several files, a format matplotlib writes, and matplotlib itself."""
    if many and "{stem}" not in name:
        raise InputError("--plot with several files needs {stem} in its name (e.g. --plot 'fits/{stem}.png'), "
                         "so that each file gets its own figure")
    suffix = Path(name).suffix.lower().lstrip(".")
    if suffix not in _PLOT_FORMATS:
        raise InputError(f"--plot: cannot tell the figure format from {name!r}; end the name with one of "
                         + ", ".join("." + f for f in _PLOT_FORMATS))
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise InputError("--plot needs matplotlib, which is not installed: pip install 'gyrograv[plots]' "
                         "(or run without --plot)") from None


def _output_targets(outputs, recordings) -> dict:
    """{(kind, name): Target}: each output file planned (:func:`gyrograv.cli.outputs.plan`), none of them
    an input or another output."""
    from .outputs import OutputError, plan

    inputs = list(recordings)  # "-" stands for the file behind standard input
    targets, seen = {}, {}
    try:
        for kind, value in outputs.items():
            names = [value.replace("{stem}", Path(r).stem) for r in recordings] if kind == "plot" else [value]
            for name in names:
                target = plan(name, f"--{kind}", inputs)
                if target.key in seen:  # by inode: two hard links of one file are one file
                    raise InputError(f"--{kind} and --{seen[target.key]} name the same file {name!r}")
                seen[target.key] = kind
                targets[(kind, name)] = target
    except OutputError as exc:
        raise InputError(str(exc)) from None
    return targets


def _one(path, args, version, start=None) -> dict:
    """Read and fit one file: a result row with the Fit, or with the error that stopped it."""
    row = {"file": str(path), "tool": f"gyrograv {version}", "fit": None, "error": None, "record": None}
    try:
        from ..recordings.csvfile import read_recording as read
        from ..recordings.recording import LINEAR_METHODS, fit_recording

        bar = _FileProgress(path)
        try:
            record = read(path, time_column=args.time_column, angle_column=args.angle_column, units=args.units,
                          time_units=args.time_units, delimiter=args.delimiter, decimal=args.decimal,
                          encoding=args.encoding, thousands=args.thousands, max_rows=args.max_rows, progress=bar,
                          **_untidy_reading(args))
            bar.fitting(record.t.size, args.method)
            disturbance = {"auto": "auto", "yes": True, "no": False}[args.disturbance]
            period, period_notes = _period_for(record, args, disturbance)
            # the tool checks a linear method against the joint fit (the library leaves it to the caller)
            fit = fit_recording(record.psi, record.t, period=period, method=args.method, disturbance=disturbance,
                                noise=args.noise, reject_spikes=not args.keep_spikes, start=_start_for(start, period),
                                check_bias=args.method in LINEAR_METHODS)
            fit = _with_period_notes(fit, period_notes, args)
        finally:
            bar.close()
    except ValueError as exc:  # the reader's and the library's own validation errors
        row["error"] = str(exc)
        return row
    except MemoryError:
        row["error"] = "not enough memory to fit this file"
        return row
    except Exception as exc:  # a bug: reported as one, without a traceback, and the batch goes on
        row["error"] = f"internal error ({type(exc).__name__}: {exc}); please report it with the file"
        return row
    row["fit"], row["record"] = fit, record
    return row


class _FileProgress:
    """A progress bar for a long file on a terminal: rows read, then a line while it is fitted."""

    def __init__(self, path):
        self.path, self.bar, self.status = str(path), None, False

    def __call__(self, done, expected):
        if self.bar is None:
            if expected <= LONG_FILE_ROWS or not _is_terminal(sys.stderr):
                return
            try:
                from tqdm import tqdm
            except ImportError:
                return
            self.bar = tqdm(total=expected, unit="row", unit_scale=True, file=sys.stderr, leave=False,
                            desc=f"reading {Path(self.path).name}")
        self.bar.update(done - self.bar.n)

    def fitting(self, n, method):
        self.close()
        if n > LONG_FILE_ROWS and _is_terminal(sys.stderr):
            sys.stderr.write(f"\rfitting {n:,} samples of {Path(self.path).name} ({method})...")
            sys.stderr.flush()
            self.status = True

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        if self.status:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()
            self.status = False


def _scaled(name, value, scale):
    """A value in the output units (angles divided by the unit), None where not finite."""
    if value is None:
        return None
    value = float(value)
    if not math.isfinite(value):
        return None
    return value / scale if name in _ANGLES else value


_ANGLES = {"R", "A", "D", "Ac", "As", "residual_rms", "standard_error", "H3s", "H3c", "r", "r2", "r3"}  # r, r2, r3: the unit per s, s^2, s^3


def _report(fit, unit, row) -> str:
    from .._display import measured, to_precision

    scale = _UNIT_RAD[unit]

    def angle(x, digits=3):
        return "n/a" if not math.isfinite(x) else f"{x / scale:.{digits}g} {unit}"

    same = _SAME_ESTIMATOR.get(fit.method)
    se = fit.standard_error
    lines = [f"file             {row['file']}",
             f"tool             {row['tool']}",
             f"method           {fit.method}" + (f"  (the same estimator as {same})" if same else ""),
             f"converged        {'yes' if fit.converged else 'NO'}",
             "R                " + ("n/a" if not math.isfinite(fit.R) else f"{to_precision(fit.R / scale, se / scale)} {unit}"),
             f"standard error   {angle(se, 2)}",
             f"noise model      {_in_unit(fit.noise_model, unit)}"]
    for name, unit_text in (("period", " s"), ("xi", " 1/s"), ("D", ""), ("tau", " s")):
        if name in fit.parameters:
            value, err = fit.parameters[name], fit.standard_errors.get(name, math.nan)
            if name in _ANGLES:
                lines.append(f"{name:<16} {measured(value, err, ' ' + unit, scale)}")
            else:
                lines.append(f"{name:<16} {measured(value, err, unit_text)}")
        if name == "xi" and "xi" in fit.parameters and "period" in fit.parameters:
            delta, delta_se, percent, percent_se = _damping(fit)
            lines.append(f"damping          log decrement {measured(delta, delta_se)} per period "
                         f"({measured(percent, percent_se, ' %')} of the amplitude per period)")
    start_iso, start_s = _start(row)
    lines += ["start            " + (f"{start_iso} ({start_s:.15g} s)" if start_iso else f"{start_s:.15g} s on the file's clock"),
              f"samples n        {fit.n}" + (f" ({fit.rejected} rejected as spikes)" if fit.rejected else ""),
              f"observation time {fit.observation_time:g} s" + (f" = {fit.periods:.3g} periods" if math.isfinite(fit.periods) else ""),
              "residual RMS     " + (angle(fit.residual_rms) if math.isfinite(fit.residual_rms) else "n/a (no fitted curve)")]
    notes = list(row["record"].notes) + list(fit.notes)
    lines += [f"note: {_in_unit(s, unit)}" for s in notes]
    lines += [f"WARNING: {s}" for s in _warnings(fit, unit)]
    return "\n".join(lines)


def _warnings(fit, unit):
    out = [_in_unit(w, unit) for w in fit.warnings]
    scale = _UNIT_RAD[unit]
    for name, value in (("R", fit.R), ("standard error", fit.standard_error)):
        if math.isfinite(value) and not math.isfinite(value / scale):
            out.append(f"the {name} overflows in {unit}; it is written as null")
    if not math.isfinite(fit.R):
        out.append("R is not a finite number; it is written as null")
    return out


def _row(r, unit) -> dict:
    """One --table row (and the data of the one-line listing)."""
    fit = r["fit"]
    scale = _UNIT_RAD[unit]
    out = dict.fromkeys(TABLE_COLUMNS)
    out.update(file=r["file"], method=None if fit is None else fit.method, units=unit, error=r["error"])
    if fit is None:
        out["quality"] = _quality(r)
        return out
    period = fit.parameters.get("period")
    out.update(R=_scaled("R", fit.R, scale), standard_error=_scaled("standard_error", fit.standard_error, scale),
               converged=fit.converged, periods=_scaled("periods", fit.periods, scale),
               residual_rms=_scaled("residual_rms", fit.residual_rms, scale), noise_model=fit.noise_model,
               period=_scaled("period", period, scale),
               period_se=_scaled("period", fit.standard_errors.get("period"), scale) if period is not None else None,
               xi=_scaled("xi", fit.parameters.get("xi"), scale),
               xi_se=_scaled("xi", fit.standard_errors.get("xi"), scale) if "xi" in fit.parameters else None,
               n=fit.n, rejected=fit.rejected, warnings=" | ".join(_warnings(fit, unit)))
    out["start"], out["start_s"] = _start(r)
    if "xi" in fit.parameters and "period" in fit.parameters:
        delta, delta_se, percent, _ = _damping(fit)
        out.update(log_decrement=_scaled("xi", delta, 1), log_decrement_se=_scaled("xi", delta_se, 1),
                   damping_percent_per_period=_scaled("xi", percent, 1))
    out["quality"] = _quality(r)
    return out


def _lines(results, unit) -> str:
    """One line per file, for a batch."""
    width = min(max(len(r["file"]) for r in results), 60)
    out = []
    for r in results:
        name = r["file"] if len(r["file"]) <= width else "..." + r["file"][-(width - 3):]
        if r["error"] is not None:
            out.append(f"{name:<{width}}  FAILED: {r['error']}")
            continue
        from .._display import measured

        fit = r["fit"]
        scale = _UNIT_RAD[unit]
        flags = "" if fit.converged else "  NOT converged"
        out.append(f"{name:<{width}}  {fit.method}  R = {measured(fit.R, fit.standard_error, ' ' + unit, scale)}{flags}")
        out += [f"{'':<{width}}    WARNING: {w}" for w in _warnings(fit, unit)]
    return "\n".join(out)


def _payload(r, unit) -> dict:
    fit = r["fit"]
    scale = _UNIT_RAD[unit]
    if fit is None:
        return {"file": r["file"], "tool": r["tool"], "units": unit, "quality": "failed", "error": r["error"]}
    d = fit.as_dict()
    d["R"] = _scaled("R", fit.R, scale)
    d["standard_error"] = _scaled("standard_error", fit.standard_error, scale)
    d["residual_rms"] = _scaled("residual_rms", fit.residual_rms, scale)
    d["parameters"] = {k: _scaled(k, x, scale) for k, x in fit.parameters.items()}
    d["standard_errors"] = {k: _scaled(k, x, scale) for k, x in fit.standard_errors.items()}
    d["warnings"] = _warnings(fit, unit)
    d["notes"] = list(r["record"].notes) + list(fit.notes)
    d["notes"] = [_in_unit(s, unit) for s in d["notes"]]
    d["noise_model"] = _in_unit(fit.noise_model, unit)
    same = _SAME_ESTIMATOR.get(fit.method)
    d["same_estimator_as"] = same
    d["start"], d["epoch"] = _start(r)
    d["clock"] = "unix" if d["start"] is not None else "file"
    if "xi" in fit.parameters and "period" in fit.parameters:
        delta, delta_se, percent, _ = _damping(fit)
        d["damping"] = {"log_decrement": _scaled("xi", delta, 1), "log_decrement_se": _scaled("xi", delta_se, 1),
                        "percent_per_period": _scaled("xi", percent, 1)}
    d["quality"] = _quality(r)
    return {"file": r["file"], "tool": r["tool"], "units": unit, **d, "error": None}


def _write_outputs(targets, results, args) -> bool:
    """Render every output to memory, then write them all (:mod:`gyrograv._outputs`); False and a
    message if any cannot be written, with no existing file replaced."""
    from .outputs import WriteFailure, write_all

    rendered = []
    try:
        if args.json is not None:
            payloads = [_payload(r, args.output_units) for r in results]
            body = payloads[0] if len(results) == 1 else payloads
            text = json.dumps(body, indent=2, allow_nan=False) + "\n"
            rendered.append((targets[("json", args.json)], text.encode()))  # ASCII: non-ASCII names are escaped
        if args.table is not None:
            buffer = io.StringIO()
            writer = csv.DictWriter(buffer, fieldnames=TABLE_COLUMNS, lineterminator="\n")
            writer.writeheader()
            for r in results:
                writer.writerow({k: ("" if v is None else v) for k, v in _row(r, args.output_units).items()})
            # a file name that is not UTF-8 (its bytes held as surrogates) is written back as those bytes
            rendered.append((targets[("table", args.table)], buffer.getvalue().encode("utf-8", "surrogateescape")))
        if args.plot is not None:
            for r in results:
                if r["fit"] is None:
                    continue
                name = args.plot.replace("{stem}", Path(r["file"]).stem)
                rendered.append((targets[("plot", name)], _figure(r, args.output_units, Path(name).suffix.lower().lstrip("."))))
        if args.summary_plot is not None:
            fmt = Path(args.summary_plot).suffix.lower().lstrip(".")
            rendered.append((targets[("summary-plot", args.summary_plot)], _day_figure(results, args.output_units, fmt)))
    except ValueError as exc:  # e.g. a value that strict JSON cannot hold
        _error(f"cannot render the outputs: {exc}")
        return False
    try:
        write_all(rendered)
    except WriteFailure as exc:
        what = f"cannot write {exc.filename or 'an output'}: {exc.strerror or exc}"
        if exc.changed:
            _error(f"{what}; the other file outputs were put back as they were, but these had been written, or could "
                   f"not be restored: {', '.join(exc.changed)}")
        else:
            _error(f"{what}; no existing output was replaced")
        return False
    return True


def _figure(r, unit, fmt) -> bytes:
    """The figure of one fit, rendered to bytes in the format ``fmt``."""
    import matplotlib

    matplotlib.use("Agg")

    from ..plots import recording_fit

    record, fit = r["record"], r["fit"]
    fig = recording_fit(record.t, record.psi, fit, angle_scale=_UNIT_RAD[unit], angle_unit=unit,
                        title=f"{Path(r['file']).name}: {fit.method}")
    return _figure_bytes(fig, fmt)


# --- turning-point readings (--turning-points) -------------------------------------------------

def _turning_points_main(args) -> int:
    """``--turning-points``: reduce each file of readings; 0 when every file was reduced, 2 otherwise."""
    given = [name for name, value in (("--period", args.period), ("--json", args.json), ("--plot", args.plot),
                                      ("--table", args.table), ("--disturbance", args.disturbance),
                                      ("--noise", args.noise)) if value is not None]
    given += ["--method"] if args.method != "joint" else []
    given += ["--keep-spikes"] if args.keep_spikes else []
    given += [name for name, value in (("--summary", args.summary), ("--summary-plot", args.summary_plot),
                                       ("--period-uncertainty", args.period_uncertainty),
                                       ("--output-units", args.output_units)) if value]
    defaults = _parser().parse_args([args.recordings[0]])  # options of the recording route left at their defaults
    given += ["--" + name.replace("_", "-") for name in ("time_column", "angle_column", "time_units", "delimiter",
                                                           "decimal", "thousands", "skip_bad_rows", "skip_rows",
                                                           "no_header", "date", "time_format", "valid_column",
                                                           "valid_value", "max_rows")
              if hasattr(args, name) and getattr(args, name) != getattr(defaults, name, None)]
    if given:
        _error(f"{', '.join(given)} do(es) not apply to --turning-points (readings are reduced by the reversal-point "
               "method; it has no period, noise model, spikes or file outputs)")
        return 2
    if args.recordings.count("-") > 1:
        _error("standard input ('-') can be read once")
        return 2
    from .. import __version__
    from ..estimators.reversal import fit_damped, fit_schuler, read_turning_points

    failed, blocks = 0, []
    for path in args.recordings:
        try:
            source = sys.stdin.read() + "\n" if path == "-" else path
            readings = read_turning_points(source, units=args.units, encoding=args.encoding,
                                           name="standard input" if path == "-" else None)
            schuler = fit_schuler(readings)
            damped = fit_damped(readings) if len(readings) >= 4 else None
        except ValueError as exc:
            failed += 1
            message = str(exc)
            _error(message if message.startswith((path, "standard input", "no such file")) else f"{path}: {message}")
            continue
        blocks.append(_turning_points_report(path, readings, schuler, damped, __version__))
    try:
        if blocks:
            print("\n\n".join(blocks))
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
    except OSError as exc:
        _silence_stdout()
        _error(f"cannot print the results: {exc.strerror or exc}")
        return 2
    return 2 if failed else 0


def _turning_points_report(path, readings, schuler, damped, version) -> str:
    from ..estimators.reversal import format_dms
    from ..units import ARCSEC

    def se(x):
        return "n/a" if not math.isfinite(x) else f'{x / ARCSEC:.2g}"'

    n = len(readings)
    sides = "sides L/R alternating" if readings.sides else "no side column"
    times = "with times" if readings.times is not None else "no times"
    lines = [f"file             {path}",
             f"tool             gyrograv {version}",
             f"readings         {n} turning points, {sides}, {times}",
             f"R                {format_dms(schuler.R)} +/- {se(schuler.standard_error)}  (Schuler's multi-point weights "
             f"1, 3, 4, ..., 4, 3, 1: the mean of the {n - 2} Schuler means)"]
    if damped is not None:
        lines.append(f"R, damped model  {format_dms(damped.R)} +/- {se(damped.standard_error)}  (a_k = R + (-1)^k A q^k, "
                     f"A = {abs(damped.parameters['A']) / ARCSEC:.0f}\", q = {damped.parameters['q']:.4f})")
    lines.append(f"Schuler means    (a_k + 2 a_k+1 + a_k+2) / 4 of readings k, k+1, k+2; each +/- "
                 f"{se(float(schuler.schuler_se[0]))}")
    for k, value in enumerate(schuler.schuler):
        lines.append(f"  {k + 1:3d}  {format_dms(float(value), 2)}   (lines {readings.lines[k]}-{readings.lines[k + 2]})")
    lines += [f"WARNING: Schuler route: {w}" for w in schuler.warnings]
    lines += [f"WARNING: damped model: {w}" for w in (damped.warnings if damped is not None else ())]
    return "\n".join(lines)


# --- untidy files, the period from the record, a day in one view (issue 26) -----------------------

def _untidy_options(p):
    g = p.add_argument_group("untidy files, read on purpose")
    g.add_argument("--skip-bad-rows", action="store_true",
                   help="skip rows that cannot be read (wrong number of fields, a value that is not a number, a time "
                        "stamp that repeats or goes back), counted with their line numbers in the notes "
                        "(default: refuse the file)")
    g.add_argument("--skip-rows", type=int, default=0, metavar="N", help="ignore the first N lines (a logger's preamble)")
    g.add_argument("--no-header", action="store_true",
                   help="the file has no header row: give the columns by number (--time-column 1 --angle-column 2; "
                        "a two-column file needs neither)")
    g.add_argument("--date", metavar="YYYY-MM-DD", help="the day of time-of-day stamps (06:31:02.250)")
    g.add_argument("--time-format", metavar="FORMAT",
                   help="a strftime layout of the time column, e.g. '%%d.%%m.%%Y %%H:%%M:%%S,%%f' (with --date: of the "
                        "time of day only)")
    g.add_argument("--valid-column", metavar="NAME", help="a status-flag column (name or number): only rows whose value "
                                                          "is --valid-value are read, the others counted")
    g.add_argument("--valid-value", metavar="V", help="the value of --valid-column that marks a good row")


def _day_options(g):
    g.add_argument("--output-units", choices=UNITS, help="units of every angle in the outputs and the printed report, "
                                                         "the noise model's too (default: --units)")
    g.add_argument("--summary", action="store_true",
                   help="print the day's summary: the weighted mean of R over the files with its standard error, their "
                        "scatter, chi2/dof and the Birge ratio, and whether they agree within their standard errors")
    g.add_argument("--summary-plot", metavar="OUT.png", help="a figure of each file's R +/- standard error against its "
                                                             "start time, with the weighted mean")


def _untidy_reading(args) -> dict:
    return {"skip_bad_rows": args.skip_bad_rows, "skip_rows": args.skip_rows, "header": not args.no_header,
            "date": args.date, "time_format": args.time_format, "valid_column": args.valid_column,
            "valid_value": args.valid_value}


def _check_day_arguments(args):
    """The options of issue 26 that can be checked before any file is read."""
    from ..recordings.csvfile import RecordingFileError, _untidy_arguments

    try:
        _untidy_arguments(args.skip_rows, args.date, args.time_format, args.valid_column, args.valid_value)
    except RecordingFileError as exc:
        raise InputError(str(exc)) from None
    if args.period_uncertainty is not None:
        if args.period is None:
            raise InputError("--period-uncertainty is the told period's: give --period too")
        if not (math.isfinite(args.period_uncertainty) and args.period_uncertainty > 0):
            raise InputError(f"--period-uncertainty must be a positive number of seconds, got {args.period_uncertainty!r}")
    args.output_units = args.output_units or args.units
    if args.summary_plot:
        suffix = Path(args.summary_plot).suffix.lower().lstrip(".")
        if suffix not in _PLOT_FORMATS:
            raise InputError(f"--summary-plot: cannot tell the figure format from {args.summary_plot!r}; end the name "
                             "with one of " + ", ".join("." + f for f in _PLOT_FORMATS))
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise InputError("--summary-plot needs matplotlib, which is not installed: pip install 'gyrograv[plots]'") from None


def _period_for(record, args, disturbance):
    """The period to fit from, and notes: the told one, or the record's zero crossings' (refined by a joint fit
    for the linear methods, which take it as exact)."""
    if args.period is not None or args.method in ("turning-points", "transit"):
        return args.period, []
    from ..recordings.diagnostics import crossing_period
    from ..recordings.recording import fit_recording

    measured = crossing_period(record.psi, record.t - record.t[0])
    if measured is None:
        raise ValueError("no --period was given, and the record does not show one (it crosses its mid-level fewer "
                         "than three times): give the period with --period SECONDS")
    notes = [f"no --period given: the period was taken from the record's zero crossings, about {measured:.4g} s, "
             "and the fit started from there" + (" (if the time column is not in seconds, give --time-units)"
                                                  if measured < 60 else "")]
    if args.method == "joint":
        return measured, notes
    joint = fit_recording(record.psi, record.t, period=measured, method="joint", disturbance="auto", noise=args.noise,
                          reject_spikes=not args.keep_spikes)
    if not joint.converged:
        raise ValueError(f"no --period was given and the joint fit that would measure it for --method {args.method} "
                         "did not converge: give the period with --period SECONDS")
    period = joint.parameters["period"]
    notes.append(f"--method {args.method} takes the period as exact: it is the joint fit's, {period:.7g} s")
    return period, notes


def _start_for(start, period):
    """A previous file's converged joint fit, as the warm start of this one's, when its period is within 5 % of
    this file's (told or measured): the search then skips the frequency scan; where both converge, the minimum is
    the same (fit_recording)."""
    if start is None or period is None or abs(start.parameters["period"] / period - 1.0) > 0.05:
        return None
    return start


def _warm_start(result, start):
    fit = result["fit"]
    if fit is not None and fit.method == "joint" and fit.converged and "period" in fit.parameters:
        return fit
    return start


def _with_period_notes(fit, notes, args):
    """The fit with the notes on where its period came from, and one when the fitted period differs from the told
    one by more than --period-uncertainty."""
    import dataclasses

    from .._display import measured

    extra = list(notes)
    if args.period is not None and args.period_uncertainty is not None and "period" in fit.parameters:
        fitted, se = fit.parameters["period"], fit.standard_errors.get("period", math.nan)
        if abs(fitted - args.period) > args.period_uncertainty:
            extra.append(f"the fitted period, {measured(fitted, se, ' s')}, differs from the told {args.period:g} +/- "
                         f"{args.period_uncertainty:g} s by {fitted - args.period:+.3g} s, more than the told period's "
                         "uncertainty")
    return dataclasses.replace(fit, notes=tuple(extra) + tuple(fit.notes)) if extra else fit


_ARCSEC_FIGURE = r"(?<![\w.])([-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?)''"
"""An angle in a library sentence: arcseconds, written 12.3''."""


def _in_unit(text, unit):
    """A sentence of the library's (angles in arcseconds, written 12.3'') with its angles in ``unit``."""
    import re

    from ..units import ARCSEC

    scale = ARCSEC / _UNIT_RAD[unit]
    text = re.sub(r"method='([\w-]+)'", r"--method \1", text)  # the option, where the library names its argument
    return re.sub(_ARCSEC_FIGURE, lambda m: f"{float(m.group(1)) * scale:.3g} {unit}", text)


def _damping(fit):
    from ..recordings.day import damping_per_period

    return damping_per_period(fit.parameters["xi"], fit.parameters["period"], fit.standard_errors.get("xi", math.nan))


def _start(r):
    """(ISO 8601 of the first sample fitted or None, its time in s): Unix seconds for date-time columns and for
    numeric ones of 1e8 s or more (after March 1973), else seconds on the file's own clock."""
    from datetime import UTC, datetime

    fit, record = r["fit"], r["record"]
    if fit is None:
        return None, None
    seconds = (record.origin or 0.0) + fit.epoch
    if record.origin is None and not seconds >= 1e8:
        return None, seconds
    return datetime.fromtimestamp(seconds, tz=UTC).isoformat(timespec="milliseconds"), seconds


def _quality(r):
    """One word for the table: failed, not converged, no standard error, warnings, ok."""
    fit = r["fit"]
    if fit is None:
        return "failed"
    if not fit.converged:
        return "not converged"
    if not math.isfinite(fit.standard_error):
        return "no standard error"
    return "warnings" if fit.warnings else "ok"


def _combinable(results):
    return [r for r in results if r["fit"] is not None and r["fit"].converged
            and math.isfinite(r["fit"].standard_error) and r["fit"].standard_error > 0 and math.isfinite(r["fit"].R)]


def _day_text(results, unit):
    """The --summary block: the files' R combined (gyrograv.day.combine)."""
    import numpy as np

    from .._display import measured
    from ..recordings.day import AGREEMENT_LEVEL, combine

    scale = _UNIT_RAD[unit]
    use = _combinable(results)
    if not use:
        return "summary: no file has R with a standard error to combine"
    c = combine([r["fit"].R / scale for r in use], [r["fit"].standard_error / scale for r in use])
    left = len(results) - len(use)
    lines = [f"summary: {c.n} of {len(results)} files combined by inverse-variance weights"
             + (f" ({left} left out: failed, not converged or without a standard error)" if left else ""),
             f"  weighted mean R   {measured(c.mean, c.standard_error, ' ' + unit)}"]
    if c.n < 2:
        return "\n".join(lines + ["  (one file: no scatter to compare with its standard error)"])
    typical = float(np.median([r["fit"].standard_error / scale for r in use]))
    lines += [f"  scatter of R      sd {c.scatter:.2g} {unit} over the files (their median standard error {typical:.2g} {unit})",
              f"  chi2/dof          {c.reduced_chi2:.3g} ({c.chi2:.4g} on {c.dof}); Birge ratio {c.birge_ratio:.3g}; "
              f"p = {c.p_value:.2g}"]
    if c.agree:
        lines.append(f"  the files agree within their standard errors (p >= {AGREEMENT_LEVEL:g})")
    else:
        lines.append(f"  the files do NOT agree within their standard errors (p < {AGREEMENT_LEVEL:g}): they scatter "
                     f"{c.birge_ratio:.2g} times as much as their standard errors allow (a drift over the day, or "
                     f"standard errors too small); scaled by the Birge ratio the mean's standard error is "
                     f"{c.standard_error * c.birge_ratio:.2g} {unit}")
    return "\n".join(lines)


def _day_figure(results, unit, fmt) -> bytes:
    """The --summary-plot figure, rendered to bytes."""
    import matplotlib

    matplotlib.use("Agg")

    from ..recordings.day import combine
    from ..plots import day_summary

    scale = _UNIT_RAD[unit]
    use = [r for r in results if r["fit"] is not None and math.isfinite(r["fit"].R)]
    starts = [_start(r) for r in use]
    c = None
    good = _combinable(results)
    if good:
        c = combine([r["fit"].R / scale for r in good], [r["fit"].standard_error / scale for r in good])
    fig = day_summary([s for _, s in starts], [r["fit"].R / scale for r in use],
                      [r["fit"].standard_error / scale for r in use], angle_unit=unit,
                      first_iso=starts[0][0] if starts and all(iso for iso, _ in starts) else None,
                      mean=None if c is None else (c.mean, c.standard_error))
    return _figure_bytes(fig, fmt)


def _figure_bytes(fig, fmt: str) -> bytes:
    """A matplotlib figure rendered in ``fmt`` (png, pdf, svg), closed after."""
    import matplotlib.pyplot as plt

    try:
        buffer = io.BytesIO()
        fig.savefig(buffer, format=fmt)
        return buffer.getvalue()
    finally:
        plt.close(fig)
