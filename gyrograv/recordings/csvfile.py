"""Reading a recording from a logger's text file: the dialects real files come in.

:func:`read_recording` takes a delimited text file with a header row, a time column and an
angle column, and returns the time stamps (s, as logged) and the angles (rad). It accepts what
loggers and spreadsheets write:

- any encoding (``encoding``, UTF-8 by default); a UTF-8 byte-order mark (Excel's "CSV UTF-8")
  is dropped, a UTF-16 one (Excel's "Unicode text") is read as UTF-16;
- comma, semicolon, tab or whitespace delimiters, found from the header when not given, with
  whitespace after a delimiter tolerated;
- decimal commas (``decimal=","``), found when the delimiter is not a comma and the numbers
  carry commas and no points; thousands separators (``thousands=","``, ``"."`` or ``"'"``),
  found where a field such as ``1,234.5`` or ``1,234,567`` can mean nothing else. A field that
  reads both ways (``36,000``: 36 with a decimal comma, 36000 with a thousands separator) is
  refused, naming its line, unless another field of the file settles it (``0,5`` is a decimal
  comma, ``0.5`` means the comma is not one) or ``decimal``/``thousands`` says which;
- ``#`` comment lines and trailing ``#`` comments, and blank lines;
- a time column of numbers in s, ms or min (``time_units``), or of ISO 8601 date-times
  (``2026-12-15T10:00:00.25``, with or without a zone offset), converted to seconds from the
  first stamp;
- angles in rad, deg, arcmin or arcsec (``units``).

It refuses, naming the line: a duplicated column name (which column would be meant?), a row
whose number of fields differs from the header's (the sign of decimal commas in a
comma-delimited file, which would otherwise be read as other numbers), a value that is not a
finite number, and time stamps that repeat or go back. Every refusal is a
:class:`RecordingFileError`, a ``ValueError``.

The fields are split by ``pandas.read_csv`` (its C tokenizer: quoting, line endings and speed
handled by a well-kept reader); this module decides the dialect and checks what it read.
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..units import ARCSEC

__all__ = ["read_recording", "Recording", "RecordingFileError", "ANGLE_UNITS", "TIME_UNITS", "DELIMITERS"]

ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0, "arcmin": math.pi / (180.0 * 60.0), "arcsec": ARCSEC}
"""Angle units of the file, in radians each."""

TIME_UNITS = {"s": 1.0, "ms": 1e-3, "min": 60.0}
"""Units of a numeric time column, in seconds each."""

DELIMITERS = {",": ",", "comma": ",", ";": ";", "semicolon": ";", "\\t": "\t", "\t": "\t", "tab": "\t",
              "space": r"\s+", "whitespace": r"\s+", " ": r"\s+"}
"""The names a delimiter may be given by; whitespace means any run of spaces and tabs."""

_DECIMAL_COMMA = re.compile(r"[-+]?\d*,\d+([eE][-+]?\d+)?")
_DECIMAL_POINT = re.compile(r"[-+]?\d*\.\d+([eE][-+]?\d+)?")
_SNIFF_LINES = 200


class RecordingFileError(ValueError):
    """The file cannot be read as a recording; the message says where and why.

    A :class:`ValueError`, so that code catching the library's errors catches it too.

    Parameters
    ----------
    message : str
        The file, the line and the reason.

    Examples
    --------
    >>> import gyrograv as gg
    >>> issubclass(gg.RecordingFileError, ValueError)
    True
    """


@dataclass(frozen=True)
class Recording:
    """A recording as read: ``t`` (s as logged, or from the first stamp for date-times), ``psi`` (rad).

    It unpacks as ``t, psi = read_recording(...)``. ``notes`` says how the file was read (the
    dialect found, the units, a date-time origin).

    Attributes
    ----------
    t : numpy.ndarray, (n,)
        Times, s.
    psi : numpy.ndarray, (n,)
        Angles, rad.
    notes : tuple of str
        How the file was read.
    start : str or None
        The first stamp, ISO 8601 in UTC, for a date-time column.
    origin : float or None
        Unix seconds of t = 0, for a date-time column.

    Examples
    --------
    >>> import gyrograv as gg
    >>> recording = gg.read_recording(gg.sample_path(), units="arcsec")
    >>> t, psi = recording
    >>> len(t), recording.notes
    (1471, ('read as comma-delimited with decimal points, angles in arcsec, times in s',))
    """

    t: np.ndarray
    psi: np.ndarray
    notes: tuple = ()
    start: str | None = field(default=None)  # the first stamp, ISO 8601 in UTC, for a date-time column
    origin: float | None = field(default=None)  # Unix seconds of t = 0 for a date-time column

    def __iter__(self):
        return iter((self.t, self.psi))


def read_recording(path, *, time_column: str | int = "time", angle_column: str | int = "angle", units: str = "rad",
                   time_units: str = "s", delimiter: str | None = None, decimal: str | None = None,
                   encoding: str = "utf-8", skip_bad_rows: bool = False, skip_rows: int = 0, header: bool = True,
                   date: str | None = None, time_format: str | None = None, valid_column: str | int | None = None,
                   valid_value: str | None = None, thousands: str | None = None, max_rows: int | None = None,
                   progress=None) -> Recording:
    """Read and check a recording file (``"-"`` reads standard input).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    time_column, angle_column : str or int
        Header names of the two columns (surrounding spaces and quotes ignored), or their numbers
        counted from 1 (an int, or a string of digits that is not a column name). A file of exactly
        two columns, neither named like the defaults, is read as time then angle (a note says so).
    units : str
        Unit of the angle column: one of ``ANGLE_UNITS`` (rad, deg, arcmin, arcsec).
    time_units : str
        Unit of a numeric time column: one of ``TIME_UNITS`` (s, ms, min; date-times are always seconds).
    delimiter : str, optional
        ``","``, ``";"``, ``"tab"``, ``"whitespace"`` (or any single character); found from the
        header when None.
    decimal : str, optional
        ``"."`` or ``","``; found from the data when None.
    encoding : str
        The file's text encoding (``"cp1251"`` for a Russian Windows logger).
    skip_bad_rows : bool
        Skip rows that cannot be read (a wrong number of fields, a value that is not a finite
        number or stamp, a time stamp that repeats or goes back) instead of refusing the file;
        the notes count them and give their line numbers. Default: refuse (strict).
    skip_rows : int
        Lines at the top of the file to ignore before the header (a logger's preamble).
    header : bool
        False for a file without a header row: the columns are then named by their numbers, 1, 2, ...
    date : str, optional
        ``YYYY-MM-DD``, the day of time-of-day stamps (``06:31:02.250``); a stamp that goes back by
        more than 12 h is taken as the next day.
    time_format : str, optional
        A ``strftime`` layout of the time column, e.g. ``"%d.%m.%Y %H:%M:%S,%f"``; with ``date``,
        a layout of the time of day only.
    valid_column, valid_value : str or int, optional
        A status-flag column and the value that marks a good row: the other rows are dropped (counted).
    thousands : str, optional
        The thousands separator, ``","``, ``"."`` or ``"'"``; None: found from the data where a
        field can mean nothing else, and a field that reads both as a decimal comma and as a
        thousands separator refused.
    max_rows : int, optional
        Refuse a file with more data rows than this (the command-line tool's ``--max-rows``);
        None: no limit.
    progress : callable, optional
        Called as ``progress(rows_read, rows_expected)`` after each chunk of ``CHUNK_ROWS``
        rows (the tool's progress bar); ``rows_expected`` counts the lines left after the header.

    Returns
    -------
    Recording
        Times in s and angles in rad; unpacks into ``(t, psi)``.

    Raises
    ------
    RecordingFileError
        With the file, the line and the reason.

    Examples
    --------
    The shipped sample (seconds and arcseconds):

    >>> import gyrograv as gg
    >>> t, psi = gg.read_recording(gg.sample_path(), units="arcsec")
    >>> len(t), float(t[1] - t[0]), round(float(psi[0] / gg.ARCSEC), 3)
    (1471, 1.0, 3117.103)

    A semicolon-delimited file with decimal commas, in degrees, is recognised as such:

    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
    >>> _ = path.write_text("time;angle\\n0,0;1,5\\n1,0;1,6\\n2,0;1,7\\n")
    >>> recording = gg.read_recording(path, units="deg")
    >>> recording.notes
    ('read as semicolon-delimited with decimal commas, angles in deg, times in s',)

    A row that is not a number is refused with its line:

    >>> _ = path.write_text("time,angle\\n0,1\\n1,x\\n")
    >>> try:
    ...     gg.read_recording(path)
    ... except gg.RecordingFileError as exc:
    ...     print(str(exc).split("log.csv, ")[1])
    line 3: 'angle' is not a number: 'x'; --skip-bad-rows skips such rows
    >>> import shutil
    >>> shutil.rmtree(path.parent)
    """
    skip_rows, has_header, sep, max_rows = _check_options(
        units, time_units, decimal, thousands, skip_rows, header, date, time_format, valid_column, valid_value,
        delimiter, max_rows, progress)
    name, text = _read_text(path, encoding, skip_rows)
    untidy = []  # notes on what was read on purpose
    header_line, header_end, names, sep = _find_header(text, name, sep, has_header, time_column, angle_column, untidy)
    body = text[header_end:]
    decimal, thousands = _decide_marks(body, sep, decimal, thousands, name, header_line)
    columns = _pick_columns(names, name, header_line, text, sep, time_column, angle_column, valid_column, untidy)
    if skip_bad_rows:  # rows of the wrong width become blank lines, counted
        body, wrong_width = _blank_wrong_widths(body, sep, len(names), header_line)
    else:
        wrong_width = []
    layout = _Layout(name, sep, decimal, thousands, names, header_line, *columns, _line_numbers(body, header_line))
    parsed = _parse_rows(body, layout, valid_value=valid_value, time_units=time_units, date=date,
                         time_format=time_format, lenient=skip_bad_rows, max_rows=max_rows, progress=progress)
    logged, psi, rows = _joined(parsed, layout, valid_value, untidy)
    psi = psi * ANGLE_UNITS[units]
    if parsed.clock:
        logged, days = _unwrap_midnight(logged)
        if days:
            untidy.append(f"the time of day passes midnight {days} time(s): read as the next day")
    backwards = []
    if skip_bad_rows and logged.size:
        logged, psi, rows, backwards = _drop_backwards(logged, psi, rows)
    skipped = _skipped_note(wrong_width, parsed.unreadable, backwards, layout.line_of)
    if skipped:
        untidy.append(skipped)
    t, start, origin, time_note = _seconds(logged, parsed.iso, parsed.clock, time_format, time_units)
    if t.size < 3:
        raise RecordingFileError(f"{name} has {t.size} samples; at least 3 are needed (the model has three unknowns)")
    _check_stamps(logged, rows, parsed.iso, name, layout.line_of)
    notes = [_dialect_note(sep, decimal, thousands, units, time_units, start), *untidy]
    if time_note:
        notes.append(time_note)
    return Recording(t=t, psi=psi, notes=tuple(notes), start=start, origin=origin)


# --- the stages of read_recording, in the order they run

def _check_options(units, time_units, decimal, thousands, skip_rows, header, date, time_format, valid_column,
                   valid_value, delimiter, max_rows, progress):
    """Check the options before the file is read; returns (skip_rows, has_header, sep or None, max_rows)."""
    if units not in ANGLE_UNITS:
        raise RecordingFileError(f"units must be one of {list(ANGLE_UNITS)}, got {units!r}")
    if time_units not in TIME_UNITS:
        raise RecordingFileError(f"time units must be one of {list(TIME_UNITS)}, got {time_units!r}")
    if decimal not in (None, ".", ","):
        raise RecordingFileError(f"the decimal mark must be '.' or ',', got {decimal!r}")
    if thousands not in (None,) + THOUSANDS:
        raise RecordingFileError(f"the thousands separator must be one of {list(THOUSANDS)} or None, got {thousands!r}")
    if thousands is not None and thousands == decimal:
        raise RecordingFileError(f"{thousands!r} cannot be both the decimal mark and the thousands separator")
    skip_rows = _untidy_arguments(skip_rows, date, time_format, valid_column, valid_value)
    has_header = bool(header)
    sep = _delimiter(delimiter)
    if max_rows is not None:
        from .._validation import integer

        max_rows = integer(max_rows, "max_rows", 3, 10**12)
    if progress is not None and not callable(progress):
        raise RecordingFileError(f"progress must be a callable (rows_read, rows_expected), got {progress!r:.80}")
    return skip_rows, has_header, sep, max_rows


def _read_text(path, encoding, skip_rows):
    """(the file's name in messages, its text); the first ``skip_rows`` lines are blanked."""
    name = "standard input" if str(path) == "-" else str(path)
    text = _decode(_read_bytes(path, name), encoding, name)
    if skip_rows:  # the skipped lines become blank, so that every line keeps its number
        text = _blank_first_lines(text, skip_rows, name)
    return name, text


def _find_header(text, name, sep, has_header, time_column, angle_column, untidy):
    """(header line, where the data begin in ``text``, the column names, the delimiter, sniffed when None).

    Without a header row (``has_header`` False, or a first line of numbers: a note goes to
    ``untidy``), the first line is data and the columns are numbered from 1."""
    header_line, header_end, header = _header(text, name)
    if sep is None:
        sep = _sniff_delimiter(header)
    names = _split_header(header, sep, name, header_line)
    if has_header and _all_numbers(names) and not {str(time_column), str(angle_column)} & set(names):
        has_header = False  # a first line of numbers is data, not names
        untidy.append("the first line holds numbers, not column names: read as data (no header row)")
    if not has_header:  # the first data line is data: the columns are numbered
        header_end -= len(text[:header_end].splitlines(keepends=True)[-1])
        header_line -= 1
        names = [str(k + 1) for k in range(len(names))]
    return header_line, header_end, names, sep


def _decide_marks(body, sep, decimal, thousands, name, header_line):
    """(decimal, thousands): as given, or sniffed from the data; refused where they clash with the delimiter."""
    if thousands is not None and thousands == sep:
        raise RecordingFileError(f"{name}: {thousands!r} cannot be both the delimiter and the thousands separator")
    if decimal is None:
        decimal, thousands = _sniff_marks(body, sep, thousands, name, header_line)
    if decimal == "," and sep == ",":
        raise RecordingFileError(f"{name}: a comma cannot be both the delimiter and the decimal mark; "
                                 "give the delimiter with --delimiter")
    return decimal, thousands


def _pick_columns(names, name, header_line, text, sep, time_column, angle_column, valid_column, untidy):
    """(time, angle, status or None): the columns' indices. A two-column file with a default name
    missing is read as time, then angle (a note goes to ``untidy``)."""
    columns = {}
    for wanted, role in ((time_column, "time"), (angle_column, "angle")):
        columns[role] = _column_index(wanted, role, names, name, header_line, text, sep, time_column, angle_column)
    if None in columns.values():  # a two-column file with a default name missing: time, then angle
        named = [x for x in columns.values() if x is not None]
        columns = {k: (x if x is not None else (1 - named[0] if named else k == "angle")) for k, x in columns.items()}
        columns = {k: int(x) for k, x in columns.items()}
        untidy.append(f"the file has two columns, {names[columns['time']]!r} and {names[columns['angle']]!r}: read "
                      "as time and angle (name them with --time-column, --angle-column)")
    valid = None
    if valid_column is not None:
        valid = _column_index(valid_column, "valid", names, name, header_line, text, sep, time_column, angle_column)
    return columns["time"], columns["angle"], valid


@dataclass(frozen=True)
class _Layout:
    """What the header and the options settled: how the data rows are split and read."""

    name: str  # the file, in messages
    sep: str
    decimal: str
    thousands: str | None
    names: list  # the column names (numbers from 1 without a header row)
    header_line: int
    time: int  # the columns' indices
    angle: int
    valid: int | None
    line_of: object  # data row index -> its line in the file


@dataclass
class _Parsed:
    """The numbers read from the data rows, chunk by chunk (data row indices count from 0)."""

    times: list = field(default_factory=list)  # the stamps as logged: numbers, or int64 ns for date-times
    angles: list = field(default_factory=list)  # in the file's unit
    rows: list = field(default_factory=list)  # the data row index of each kept value
    unreadable: list = field(default_factory=list)  # rows skipped as unreadable (skip_bad_rows)
    filtered: int = 0  # rows dropped by the status filter
    iso: bool | None = None  # date-times? (None until the first row is read)
    clock: bool | None = None  # times of day?


def _parse_rows(body, layout, *, valid_value, time_units, date, time_format, lenient, max_rows, progress):
    """The numbers of the data rows, CHUNK_ROWS at a time, with the row limit and the progress reports."""
    parsed = _Parsed()
    expected = body.count("\n") + (not body.endswith("\n")) if progress is not None else 0
    offset = 0
    for frame in _chunks(body, layout.sep, layout.name, layout.header_line, len(layout.names), layout.line_of):
        keep = _status_keep(frame, layout.valid, valid_value)
        parsed.filtered += int((~keep).sum())
        if not keep.any():
            offset += len(frame)
            continue
        _parse_chunk(frame, keep, offset, layout, parsed, time_units=time_units, date=date, time_format=time_format,
                     lenient=lenient)
        offset += len(frame)
        if max_rows is not None and offset > max_rows:
            raise RecordingFileError(f"{layout.name} has more than {max_rows:,} data rows (the limit; give a larger "
                                     "--max-rows if this is right, or split the file)")
        if progress is not None:
            progress(offset, expected)
    return parsed


def _status_keep(frame, valid, valid_value):
    """The rows of a chunk that the status filter keeps (all of them without a filter)."""
    keep = np.ones(len(frame), bool)
    if valid is not None:
        keep &= (frame[valid].str.strip().str.strip("\"'") == str(valid_value)).to_numpy()
    return keep


def _parse_chunk(frame, keep, offset, layout, parsed, *, time_units, date, time_format, lenient):
    """Read the kept rows of one chunk into ``parsed``: the angles, then the stamps (their kind
    found from the first stamp of the file)."""
    sub = frame[keep] if not keep.all() else frame
    index = offset + np.flatnonzero(keep)
    lines_of_sub = _sub_line_numbers(layout.line_of, index)
    width = len(layout.names)
    time_label, angle_label = layout.names[layout.time], layout.names[layout.angle]
    a = _numbers(sub[layout.angle], layout.decimal, layout.name, angle_label, lines_of_sub, width, 0, lenient=lenient,
                 thousands=layout.thousands)
    if parsed.iso is None:
        first = sub[layout.time].iloc[0].strip()
        parsed.iso, parsed.clock = _time_kind(first, time_format, date, layout.decimal, layout.name, time_label,
                                              layout.line_of(int(index[0])))
        if parsed.iso and time_units != "s":
            raise RecordingFileError(f"{layout.name}: the time column holds date-times; --time-units applies to a "
                                     "numeric one (leave it out)")
    if parsed.iso:
        tt = _datetimes(sub[layout.time], layout.name, time_label, lines_of_sub, 0, date=date, time_format=time_format,
                        clock=parsed.clock, lenient=lenient)
        good = tt != _NAT
    else:
        tt = _numbers(sub[layout.time], layout.decimal, layout.name, time_label, lines_of_sub, width, 0,
                      lenient=lenient, time=True, thousands=layout.thousands)
        good = np.isfinite(tt)
    good &= np.isfinite(a)
    if not good.all():
        parsed.unreadable.extend(int(x) for x in index[~good])
    parsed.times.append(tt[good])
    parsed.angles.append(a[good])
    parsed.rows.append(index[good])


def _joined(parsed, layout, valid_value, untidy):
    """(stamps, angles, rows) of the whole file; the status filter's count goes to ``untidy``, and
    a filter that keeps no row is refused."""
    if layout.valid is not None:
        label = layout.names[layout.valid]
        untidy.append(f"{parsed.filtered} row(s) dropped by the status filter {label!r} == {valid_value!r} "
                      "(--valid-column, --valid-value)")
        if not parsed.rows:
            raise RecordingFileError(f"{layout.name}: no row has {label!r} == {valid_value!r}; "
                                     f"check --valid-value")
    return np.concatenate(parsed.times), np.concatenate(parsed.angles), np.concatenate(parsed.rows)


def _drop_backwards(logged, psi, rows):
    """Drop each stamp that does not pass every stamp before it; returns them and the rows dropped."""
    ahead = np.concatenate([[True], logged[1:] > np.maximum.accumulate(logged)[:-1]])
    if ahead.all():
        return logged, psi, rows, []
    return logged[ahead], psi[ahead], rows[ahead], [int(x) for x in rows[~ahead]]


def _skipped_note(wrong_width, unreadable, backwards, line_of):
    """The note on the rows skipped by skip_bad_rows (lines of the file), or None when there were none."""
    skipped = len(wrong_width) + len(unreadable) + len(backwards)
    if not skipped:
        return None
    parts = [f"{what}: {_line_list(lines)}" for what, lines in (
        ("a wrong number of fields", wrong_width), ("a value that is not a number", [line_of(k) for k in unreadable]),
        ("a time stamp that repeats or goes back", [line_of(k) for k in backwards])) if lines]
    return f"{skipped} bad row(s) skipped (--skip-bad-rows), with " + "; ".join(parts)


def _seconds(logged, iso, clock, time_format, time_units):
    """(t in s, the first stamp in ISO 8601, its Unix seconds, a note): date-times count from the first stamp."""
    if not iso:
        return logged * TIME_UNITS[time_units], None, None, None
    start = str(np.datetime_as_string(logged[0].astype("datetime64[ns]"), unit="auto")) + "+00:00"
    origin = int(logged[0]) / 1e9
    t = (logged - logged[0]).astype(float) / 1e9  # int64 nanoseconds: the differences are exact
    what = "times of day" if clock else ("date-times in the layout " + repr(time_format) if time_format
                                        else "ISO 8601 date-times")
    return t, start, origin, f"time column read as {what}; t = 0 s at {start}"


def _check_stamps(logged, rows, iso, name, line_of):
    """Refuse stamps that repeat or go back, naming both lines."""
    steps = np.diff(logged)
    if np.all(steps > 0):
        return
    k = int(np.argmax(~(steps > 0)))
    what = "repeats" if steps[k] == 0 else "goes back from"
    raise RecordingFileError(
        f"{name}, line {line_of(int(rows[k + 1]))}: the time stamp {_shown_stamp(logged[k + 1], iso)} {what} "
        f"{_shown_stamp(logged[k], iso)} on line {line_of(int(rows[k]))}; time stamps must be strictly increasing "
        "(duplicated or decreasing times cannot be fitted; --skip-bad-rows skips such rows)")


def _shown_stamp(x, iso):
    return str(np.datetime_as_string(x.astype("datetime64[ns]"), unit="auto")) if iso else f"{x:.10g}"


def _dialect_note(sep, decimal, thousands, units, time_units, start):
    """The first note: how the file was read."""
    shown_sep = {",": "comma", ";": "semicolon", "\t": "tab", r"\s+": "whitespace"}.get(sep, repr(sep))
    return (f"read as {shown_sep}-delimited with decimal {'commas' if decimal == ',' else 'points'}"
            + (f" and {thousands!r} as the thousands separator" if thousands else "")
            + f", angles in {units}" + ("" if start else f", times in {time_units}"))


def _delimiter(delimiter):
    if delimiter is None:
        return None
    if delimiter in DELIMITERS:
        return DELIMITERS[delimiter]
    if len(delimiter) == 1 and delimiter not in "\"'.#\r\n" and not delimiter.isalnum():
        return delimiter
    raise RecordingFileError(f"the delimiter must be one of ',', ';', 'tab', 'whitespace' or another single "
                             f"punctuation character, got {delimiter!r}")


def _read_bytes(path, name) -> bytes:
    if str(path) == "-":
        return sys.stdin.buffer.read()
    p = Path(path)
    try:
        if p.is_dir():
            raise RecordingFileError(f"{name} is a directory, not a recording file")
        with p.open("rb") as fh:
            return fh.read()
    except FileNotFoundError:
        raise RecordingFileError(f"no such file: {name}") from None
    except OSError as exc:
        raise RecordingFileError(f"cannot read {name}: {exc.strerror or exc}") from None


def _decode(data: bytes, encoding: str, name: str) -> str:
    import codecs

    try:
        codec = codecs.lookup(encoding).name
    except LookupError:
        raise RecordingFileError(f"unknown encoding {encoding!r} (try utf-8, cp1251, latin-1)") from None
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        codec = "utf-16"
    elif codec == "utf-8":
        codec = "utf-8-sig"  # drops Excel's byte-order mark
    try:
        return data.decode(codec)
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        hint = " (a Russian Windows logger writes cp1251: --encoding cp1251)" if codec.startswith("utf") else ""
        raise RecordingFileError(f"{name}, line {line}: not valid {encoding} text{hint}") from None


def _data_lines(text, first_line):
    """(line number, line) of each line that holds data: not blank, not a # comment."""
    for number, line in enumerate(text.splitlines(), start=first_line):
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            yield number, line


def _header(text, name):
    offset = 0
    for number, line in enumerate(text.splitlines(keepends=True), start=1):
        offset += len(line)
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            return number, offset, line.rstrip("\r\n")
    raise RecordingFileError(f"{name} is empty: it needs a header row and data rows")


def _sniff_delimiter(header):
    for candidate in ("\t", ";", ","):
        if candidate in header:
            return candidate
    return r"\s+"


MAX_COLUMNS = 10_000
"""Most columns a header may have: a logger writes a few; 200,000 (a 10 MB file of 50 rows) stalled
the reader for minutes. Refused at once, before the rows are split."""


def _split_header(header, sep, name, line):
    import csv

    count = len(header.split()) if sep == r"\s+" else header.count(sep) + 1  # an upper bound (quotes aside)
    if count > MAX_COLUMNS:
        raise RecordingFileError(f"{name}, line {line}: the header has about {count:,} columns, more than the "
                                 f"{MAX_COLUMNS:,} a recording file may have; write the time and angle columns to a "
                                 "file of their own")
    # the csv module, not pandas: one long header line took pandas 7 s of CPU at 200,000 fields
    try:
        row = header.split() if sep == r"\s+" else next(csv.reader([header], delimiter=sep, skipinitialspace=True))
    except csv.Error as exc:
        raise RecordingFileError(f"{name}, line {line}: cannot read the header: {exc}") from None
    names = [str(x).strip().strip("\"'").strip() for x in row]
    seen = set()
    for x in names:
        if x in seen:
            raise RecordingFileError(f"{name}, line {line}: the column name {x!r} appears twice in the header "
                                     f"{names}; rename one so that it is clear which is meant, or read past the header by "
                                     f"number (--skip-rows {line} --no-header --time-column N --angle-column M)")
        seen.add(x)
    return names


THOUSANDS = (",", ".", "'")
"""The thousands separators a file may use (given, or found where nothing else can be meant)."""

_GROUPED = re.compile(r"[-+]?\d{1,3}(,\d{3})+")                        # 36,000: reads both ways
_GROUPED_ONLY = re.compile(r"[-+]?\d{1,3}(,\d{3}){2,}|[-+]?\d{1,3}(,\d{3})+\.\d*([eE][-+]?\d+)?")  # 1,234,567 or 1,234.5


def _sniff_marks(body, sep, thousands, name, header_line):
    """(decimal, thousands) from the first lines of data.

    With ``thousands`` given, the decimal mark is the other one ('.' for ',', ',' for '.').
    Otherwise: ',' when some field has a decimal comma that cannot be a thousands separator
    (``0,5``, ``1234,5``) and none a point; ',' as the thousands separator when some field can
    mean nothing else (``1,234,567``, ``1,234.5``), or when the file's points are decimal points;
    and a refusal when every comma-bearing number reads both ways (``36,000``).
    """
    if thousands == ",":
        return ".", thousands
    if thousands == ".":
        return ",", thousands
    if sep == ",":
        return ".", thousands
    commas = points = grouped_only = 0
    both = None
    for _, (number, line) in zip(range(_SNIFF_LINES), _data_lines(body, header_line + 1)):
        fields = line.split("#", 1)[0].split() if sep == r"\s+" else line.split("#", 1)[0].split(sep)
        for f in fields:
            f = f.strip().strip("\"'")
            if _GROUPED.fullmatch(f):
                both = both or (number, f)
            elif _DECIMAL_COMMA.fullmatch(f):
                commas += 1
            points += bool(_DECIMAL_POINT.fullmatch(f))
            grouped_only += bool(_GROUPED_ONLY.fullmatch(f))
    if thousands is not None:  # "'": the decimal mark is found as usual
        return ("," if commas and not points else "."), thousands
    if commas and not points:
        return ",", None
    if both is None and not grouped_only:
        return ".", None
    if grouped_only or points:
        return ".", ","
    line, field = both
    raise RecordingFileError(
        f"{name}, line {line}: {field!r} reads as {field.replace(',', '.')} with a decimal comma or as "
        f"{field.replace(',', '')} with ',' separating thousands, and no number in the first {_SNIFF_LINES} lines "
        "settles which; say which: --decimal , (decimal commas) or --thousands , (thousands separators)")


CHUNK_ROWS = 100_000
"""Rows read at a time: the text of a chunk is converted to numbers before the next is read, so
the memory of reading stays near the size of the numbers however long the file."""


def _chunks(body, sep, name, header_line, width, line_of):
    """The data rows as DataFrames of strings, CHUNK_ROWS at a time, each checked for its field count."""
    import pandas as pd
    from io import BytesIO

    data = BytesIO(body.encode("utf-8"))  # one byte a character for pandas, not StringIO's four
    del body
    offset, any_rows = 0, False
    try:
        reader = pd.read_csv(data, sep=sep, header=None, dtype=str, keep_default_na=False, na_filter=False,
                             skipinitialspace=True, comment="#", skip_blank_lines=True, engine="c", encoding="utf-8",
                             chunksize=CHUNK_ROWS)
        for frame in reader:
            if frame.shape[0] == 0:
                continue
            any_rows = True
            if frame.shape[1] != width:
                raise RecordingFileError(f"{name}, line {line_of(offset)}: {frame.shape[1]} fields where the header "
                                         f"has {width}" + _comma_hint(sep, frame.shape[1], width))
            _short_rows(frame, sep, name, width, line_of, offset, data, header_line + 1)
            yield frame
            offset += frame.shape[0]
    except pd.errors.EmptyDataError:
        pass
    except pd.errors.ParserError as exc:
        found = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", str(exc))
        if not found:
            raise RecordingFileError(f"{name}: cannot split the rows into fields: {exc}") from None
        saw = int(found.group(3))
        raise RecordingFileError(f"{name}, line {header_line + int(found.group(2))}: {saw} fields where the header "
                                 f"has {width}" + _comma_hint(sep, saw, width)) from None
    if not any_rows:
        raise RecordingFileError(f"{name} has no data rows")


def _short_rows(frame, sep, name, width, line_of, offset, data, first):
    """A short row reads as empty trailing fields; an empty field written as such ("1,,3") is
    legitimate in a column that is not used. Count the fields of the raw line to tell them apart."""
    suspects = np.flatnonzero((frame.iloc[:, -1] == "").to_numpy())
    if not suspects.size:
        return
    lines = data.getvalue().decode("utf-8").splitlines()  # body line 0 is file line `first`
    for k in suspects:
        number = line_of(offset + int(k))
        count = _field_count(lines[number - first], sep)
        if count < width:
            raise RecordingFileError(f"{name}, line {number}: {count} field{'s' * (count != 1)} "
                                     f"where the header has {width}; --skip-bad-rows skips such rows")


def _field_count(line, sep):
    import csv

    line = line.split("#", 1)[0]
    if sep == r"\s+":
        return len(line.split())
    return len(next(csv.reader([line], delimiter=sep, skipinitialspace=True), []))


def _comma_hint(sep, saw, width):
    if sep == "," and saw > width:
        return ("; if the numbers use decimal commas, a comma cannot also separate the fields: "
                "the logger must use another delimiter (then --delimiter ';' --decimal ,); if only some rows are "
                "broken, --skip-bad-rows skips them")
    return "; --skip-bad-rows skips such rows"


def _line_numbers(body, header_line):
    """A function: data row index -> its line in the file (computed only when a message needs it)."""
    cache = []

    def line_of(k):
        if not cache:
            cache.extend(number for number, _ in _data_lines(body, header_line + 1))
        return cache[k] if k < len(cache) else header_line + 1 + k
    return line_of


def _numbers(column, decimal, name, label, line_of, width, offset=0, *, lenient=False, time=False, thousands=None):
    """The column as floats; a value that is not a finite number is refused, or NaN when ``lenient``."""
    import pandas as pd

    text = column.str.strip()
    if thousands is not None:
        grouped = text.str.contains(thousands, regex=False).to_numpy()
        if grouped.any():
            t, d = re.escape(thousands), re.escape(decimal)
            pattern = rf"[-+]?\d{{1,3}}({t}\d{{3}})+({d}\d*)?([eE][-+]?\d+)?"
            wrong = grouped & ~text.str.fullmatch(pattern).to_numpy(dtype=bool)
            if wrong.any():
                k = int(np.argmax(wrong))
                raise RecordingFileError(f"{name}, line {line_of(offset + k)}: {label!r} is {column.iloc[k].strip()!r}, "
                                         f"not a number with {thousands!r} separating groups of three digits")
            text = text.str.replace(thousands, "", regex=False)
    if decimal == ",":
        text = text.str.replace(",", ".", regex=False)
    values = pd.to_numeric(text, errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if bad.any() and lenient:
        values = np.where(bad, np.nan, values)
        return values
    if bad.any():
        skip = "; --skip-bad-rows skips such rows"
        k = int(np.argmax(bad))
        raw = column.iloc[k].strip()
        line = line_of(offset + k)
        if raw == "":
            raise RecordingFileError(f"{name}, line {line}: no value for {label!r} (an empty field, or fewer fields "
                                     f"than the header's {width}){skip}")
        if np.isnan(values[k]) and raw.lower() not in ("nan", "-nan", "+nan"):
            hint = ""
            if decimal == "." and _GROUPED.fullmatch(raw):
                hint = " (thousands separators? give --thousands , ; decimal commas? give --decimal ,)"
            elif decimal == "." and re.fullmatch(r"[-+]?\d+,\d+", raw):
                hint = " (decimal commas? give --decimal ,)"
            elif time:
                hint = (". The time column may hold numbers (s, ms or min: --time-units), ISO 8601 date-times "
                        "(2025-12-15T06:31:02.25), times of day with --date 2025-12-15, or another layout with "
                        "--time-format (e.g. '%d.%m.%Y %H:%M:%S,%f')")
            raise RecordingFileError(f"{name}, line {line}: {label!r} is not a number: {raw!r}{hint}{skip}")
        raise RecordingFileError(f"{name}, line {line}: {label!r} is {raw!r}; every value must be finite{skip}")
    return values


def _looks_like_datetime(text):
    return re.match(r"^\d{4}-\d{2}-\d{2}([T ]\d{2}:\d{2}(:\d{2}(\.\d*)?)?)?", text) is not None


def _datetimes(column, name, label, line_of, offset=0, *, date=None, time_format=None, clock=False, lenient=False):
    """Date-times as int64 nanoseconds since 1970 in UTC (naive stamps are taken as UTC): ISO 8601,
    or in ``time_format``, or times of day (``clock``) on ``date``; a bad stamp is refused, or
    :data:`_NAT` when ``lenient``."""
    import pandas as pd

    text = column.str.strip()
    if time_format is not None:
        layout = ("%Y-%m-%d " + time_format) if date else time_format
        stamps = pd.to_datetime((date + " " + text) if date else text, format=layout, utc=True, errors="coerce")
        what = f"a date-time in the layout {time_format!r} (--time-format)"
    elif clock:
        stamps = pd.to_datetime(date + "T" + text.str.replace(",", ".", regex=False), format="ISO8601", utc=True,
                                errors="coerce")
        what = "a time of day (hh:mm:ss.sss)"
    else:
        stamps = pd.to_datetime(text, format="ISO8601", utc=True, errors="coerce")
        what = "an ISO 8601 date-time"
    bad = stamps.isna().to_numpy()
    out = stamps.dt.tz_convert(None).to_numpy(dtype="datetime64[ns]").astype(np.int64)
    if bad.any() and lenient:
        out[bad] = _NAT
    elif bad.any():
        k = int(np.argmax(bad))
        hint = "" if time_format else "; another layout can be given with --time-format (e.g. '%d.%m.%Y %H:%M:%S,%f')"
        raise RecordingFileError(f"{name}, line {line_of(offset + k)}: {label!r} is not {what}: "
                                 f"{text.iloc[k]!r}{hint}; --skip-bad-rows skips such rows")
    return out


_NAT = np.iinfo(np.int64).min
"""A stamp that could not be read (numpy's NaT as int64)."""

_CLOCK = re.compile(r"\d{1,2}:\d{2}(:\d{2}([.,]\d*)?)?")
_NUMBER = re.compile(r"[-+]?(\d+([.,]\d*)?|[.,]\d+)([eE][-+]?\d+)?")
_DATE = re.compile(r"\d{4}-\d{2}-\d{2}")


# --- untidy files, read on purpose (skip_rows, header=False, columns by number, time of day, status flags)

def _untidy_arguments(skip_rows, date, time_format, valid_column, valid_value):
    """Check the options for untidy files; returns skip_rows as an int."""
    if isinstance(skip_rows, bool) or not isinstance(skip_rows, (int, np.integer)) or skip_rows < 0:
        raise RecordingFileError(f"skip_rows (--skip-rows) must be a whole number >= 0, got {skip_rows!r}")
    if date is not None and not (isinstance(date, str) and _DATE.fullmatch(date)):
        raise RecordingFileError(f"date (--date) must be YYYY-MM-DD, e.g. 2025-12-15, got {date!r}")
    if time_format is not None and not (isinstance(time_format, str) and "%" in time_format):
        raise RecordingFileError(f"time_format (--time-format) must be a strftime layout such as "
                                 f"'%d.%m.%Y %H:%M:%S,%f', got {time_format!r}")
    if (valid_column is None) != (valid_value is None):
        raise RecordingFileError("the status filter needs both a column (--valid-column) and the value that marks a "
                                 "good row (--valid-value)")
    return int(skip_rows)


def _blank_first_lines(text, n, name):
    lines = text.splitlines(keepends=True)
    if n >= len(lines):
        raise RecordingFileError(f"{name} has {len(lines)} line(s); --skip-rows {n} leaves none to read")
    return "\n" * n + "".join(lines[n:])


def _all_numbers(fields):
    return bool(fields) and all(_NUMBER.fullmatch(f.strip()) for f in fields)


def _column_index(wanted, role, names, name, header_line, text, sep, time_column, angle_column):
    """The index of a column named or numbered (from 1) ``wanted``; None for a default name in a two-column file."""
    option = f"--{role}-column"
    number = wanted if isinstance(wanted, (int, np.integer)) and not isinstance(wanted, bool) else None
    if number is None and isinstance(wanted, str) and wanted.strip().isdigit() and wanted not in names:
        number = int(wanted.strip())
    if number is not None:
        if not 1 <= number <= len(names):
            raise RecordingFileError(f"{name} has {len(names)} column(s); {option} {number} is not one of them "
                                     "(columns are counted from 1)")
        return int(number) - 1
    if wanted in names:
        return names.index(wanted)
    default = {"time": "time", "angle": "angle"}.get(role)
    if wanted == default and len(names) == 2 and "time" not in names and "angle" not in names:
        return None
    hints = []
    others = [c for c in (",", ";", "\t") if len(names) == 1 and c in names[0]]
    if others:
        shown = {"\t": "tab"}.get(others[0], others[0])
        hints.append(f"the header holds one field with {shown!r} in it: the delimiter is probably {shown!r} "
                     f"(--delimiter '{shown}')")
    if _all_numbers(names):
        hints.append("the first line holds numbers: if the file has no header row, give --no-header and the columns "
                     f"by number ({option} 1)")
    else:
        for k, line in zip(range(60), text.splitlines()):
            fields = [f.strip("\"'") for f in re.split(r"[,;\t ]+", line.strip())]  # any delimiter: the sniffed one may be wrong
            if k + 1 > header_line and str(time_column) in fields and str(angle_column) in fields:
                hints.append(f"line {k + 1} holds the names {str(time_column)!r} and {str(angle_column)!r}: skip the "
                             f"lines above it with --skip-rows {k}")
                break
    return _refuse_column(name, wanted, names, header_line, hints, option)


def _refuse_column(name, wanted, names, header_line, hints, option):
    raise RecordingFileError(f"{name} has no column {wanted!r}; its columns are {names} (line {header_line}). "
                             + "".join(h[0].upper() + h[1:] + ". " for h in hints)
                             + f"Choose the column with {option} NAME, or by its number counted from 1")


def _blank_wrong_widths(body, sep, width, header_line):
    """The body with each data line whose field count is not ``width`` blanked; and their line numbers."""
    out, bad = [], []
    for number, line in enumerate(body.splitlines(keepends=True), start=header_line + 1):
        stripped = line.strip()
        if stripped and not stripped.startswith("#") and _field_count(line.rstrip("\r\n"), sep) != width:
            bad.append(number)
            out.append("\n")
        else:
            out.append(line)
    return "".join(out), bad


def _sub_line_numbers(line_of, index):
    return lambda k: line_of(int(index[k]))


def _time_kind(first, time_format, date, decimal, name, label, line):
    """(date-times?, times of day?) from the first time stamp and the options."""
    if time_format is not None:
        return True, date is not None
    if _looks_like_datetime(first):
        if date is not None:
            raise RecordingFileError(f"{name}: the time column holds full date-times ({first!r}); --date applies to "
                                     "times of day only (leave it out)")
        return True, False
    if _CLOCK.fullmatch(first):
        if date is None:
            raise RecordingFileError(f"{name}, line {line}: {label!r} holds times of day ({first!r}) without a date: "
                                     "give the day with --date YYYY-MM-DD (e.g. --date 2025-12-15)")
        return True, True
    if date is not None:
        raise RecordingFileError(f"{name}, line {line}: --date applies to times of day (hh:mm:ss), but {label!r} "
                                 f"starts with {first!r}; leave --date out, or give --time-format")
    return False, False


def _unwrap_midnight(logged):
    """Times of day that go back by more than 12 h continue on the next day; returns the stamps and the count."""
    steps = np.diff(logged)
    wrap = steps < -12 * 3600 * 10**9
    if not wrap.any():
        return logged, 0
    out = logged.copy()
    out[1:] += np.cumsum(wrap).astype(np.int64) * (86400 * 10**9)
    return out, int(wrap.sum())


def _line_list(lines, shown=10):
    lines = sorted(lines)
    text = ", ".join(f"line {k}" if i == 0 else str(k) for i, k in enumerate(lines[:shown]))
    return text + (f" and {len(lines) - shown} more" if len(lines) > shown else "")
