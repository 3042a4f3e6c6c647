"""Tests for gyrograv.csvfile: every logger dialect reads to the same numbers, and every bad file is
refused with its line, never misread."""

import codecs
import math

import numpy as np
import pytest

from gyrograv import sample
from gyrograv.recordings import csvfile
from gyrograv.recordings.csvfile import RecordingFileError, read_recording
from gyrograv.units import ARCSEC

# A short record with negative values, many digits and a non-integer step: what a dialect could garble.
T = np.round(np.arange(40) * 0.75 + 3.25, 4)
A = np.round(5400 * np.sin(2 * np.pi * T / 420 + 0.6) - 37.123456, 6)  # arcsec


def text(rows, sep=",", decimal=".", header="time,angle", line_end="\n"):
    def f(x):
        s = repr(float(x))
        return s.replace(".", ",") if decimal == "," else s
    return header + line_end + "".join(sep.join(f(x) for x in row) + line_end for row in rows)


def write(tmp_path, content, name="rec.csv", encoding="utf-8", bom=b""):
    path = tmp_path / name
    path.write_bytes(bom + content.encode(encoding))
    return path


ROWS = list(zip(T, A))

DIALECTS = {
    "plain comma": (text(ROWS), {}),
    "Excel CSV UTF-8 (BOM)": (text(ROWS), {"bom": codecs.BOM_UTF8}),
    "space after the comma": (text(ROWS, sep=", ", header="time, angle"), {}),
    "tabs": (text(ROWS, sep="\t", header="time\tangle"), {}),
    "semicolons, decimal commas": (text(ROWS, sep=";", decimal=",", header="time;angle"), {}),
    "whitespace columns": (text(ROWS, sep="   ", header="time   angle"), {}),
    "CRLF line ends": (text(ROWS, line_end="\r\n"), {}),
    "comment lines and blank lines": ("# logger 7, station Kyiv\n#\n" + text(ROWS[:10]) + "\n# pause\n"
                                      + text(ROWS[10:], header="").lstrip("\n") + "\n", {}),
    "quoted header": (text(ROWS, header='"time","angle"'), {}),
    "extra columns": (text([(x, y, 21.5) for x, y in ROWS], header="time,angle,temperature"), {}),
    "UTF-16 (Excel Unicode text)": (text(ROWS, sep="\t", header="time\tangle", line_end="\r\n"), {"encoding": "utf-16"}),
}


@pytest.mark.parametrize("dialect", list(DIALECTS))
def test_every_dialect_reads_the_same_numbers(tmp_path, dialect):
    content, how = DIALECTS[dialect]
    path = write(tmp_path, content, encoding=how.get("encoding", "utf-8"), bom=how.get("bom", b""))
    t, psi = read_recording(path, units="arcsec")
    np.testing.assert_array_equal(t, T)
    np.testing.assert_allclose(psi / ARCSEC, A, rtol=1e-15, atol=1e-12)


def test_cp1251_russian_header_with_the_encoding_given(tmp_path):
    content = text(ROWS, sep=";", decimal=",", header="Время, с;Угол, угл.сек")
    path = write(tmp_path, content, encoding="cp1251")
    with pytest.raises(RecordingFileError, match="line 1: not valid utf-8 .*--encoding cp1251"):
        read_recording(path, time_column="Время, с", angle_column="Угол, угл.сек")
    t, psi = read_recording(path, encoding="cp1251", time_column="Время, с", angle_column="Угол, угл.сек", units="arcsec")
    np.testing.assert_array_equal(t, T)
    np.testing.assert_allclose(psi / ARCSEC, A, rtol=1e-15)


def test_explicit_dialect_options(tmp_path):
    path = write(tmp_path, text(ROWS, sep="|", decimal=",", header="time|angle"))
    rec = read_recording(path, delimiter="|", decimal=",", units="arcsec")
    np.testing.assert_array_equal(rec.t, T)
    assert "decimal commas" in rec.notes[0]


@pytest.mark.parametrize("unit, factor", [("rad", 1.0), ("deg", math.pi / 180), ("arcmin", math.pi / 10800),
                                          ("arcsec", ARCSEC)])
@pytest.mark.parametrize("time_unit, seconds", [("s", 1.0), ("ms", 1e-3), ("min", 60.0)])
def test_units(tmp_path, unit, factor, time_unit, seconds):
    path = write(tmp_path, text(ROWS))
    t, psi = read_recording(path, units=unit, time_units=time_unit)
    np.testing.assert_allclose(t, T * seconds, rtol=1e-15)
    np.testing.assert_allclose(psi, A * factor, rtol=1e-15)


def test_iso_datetimes_become_seconds_from_the_first_stamp(tmp_path):
    stamps = np.datetime64("2026-12-15T09:59:58.500") + (T * 1e6).astype("timedelta64[us]")
    content = "time,angle\n" + "".join(f"{s}+03:00,{a!r}\n" for s, a in zip(stamps, A.tolist()))
    rec = read_recording(write(tmp_path, content), units="arcsec")
    np.testing.assert_allclose(rec.t, T - T[0], rtol=0, atol=1e-9)
    assert rec.start.startswith("2026-12-15T07:00:01.75") and "ISO 8601" in rec.notes[1]
    with pytest.raises(RecordingFileError, match="--time-units applies to a numeric"):
        read_recording(write(tmp_path, content), time_units="ms")


def test_a_day_boundary_and_a_space_separated_datetime(tmp_path):
    content = "time;angle\n2026-12-15 23:59:59;1,5\n2026-12-16 00:00:00;1,6\n2026-12-16 00:00:01,5;1,7\n"
    # the last stamp's fraction has a decimal comma: not ISO 8601, refused with its line
    with pytest.raises(RecordingFileError, match="line 4: 'time' is not an ISO 8601"):
        read_recording(write(tmp_path, content))
    rec = read_recording(write(tmp_path, content.replace("01,5;", "01.5;")))
    np.testing.assert_allclose(rec.t, [0.0, 1.0, 2.5])


@pytest.mark.parametrize(
    "content, message",
    [
        # decimal commas in a comma-delimited file: refused, not read as other numbers
        ("time,angle\n0,0,0149\n1,0,0150\n2,0,0151\n", r"line 2: 3 fields where the header has 2; if the numbers use decimal commas"),
        ("time,angle,angle\n0,60,465\n1,61,466\n2,62,467\n", r"line 1: the column name 'angle' appears twice"),
        ("time,angle,temp\n0,1,20\n1,2\n2,3,20\n", r"line 3: 2 fields where the header has 3"),
        ("# head\ntime,angle\n0,1\n1,2\n\n2,3,4\n", r"line 6: 3 fields where the header has 2"),
        ("time,angle\n0,1\n1,\n2,3\n", r"line 3: no value for 'angle'"),
        ("time;angle\n0;1\n1;2,5x\n2;3\n", r"line 3: 'angle' is not a number: '2,5x'"),
        ("time,angle\n0,1\n1,inf\n2,3\n", r"line 3: 'angle' is 'inf'; every value must be finite"),
        ("time\tangle\n0\t1\n1\t1,5\n2\t2\n", None),  # decimal comma found and read: not an error
        ("time;angle\n0;1.5\n1;1,5\n2;2\n", r"line 3: 'angle' is not a number: '1,5' \(decimal commas\? give --decimal ,\)"),
        ("time,angle\n# only comments\n", "no data rows"),
        ("\n# nothing\n\n", "is empty"),
        ("time,angle\n0,1\n1,2\n", "at least 3"),
        ("time,angle\n0,1\n2,2\n1,3\n3,4\n", "line 4: the time stamp 1 goes back from 2 on line 3"),
        ("time,angle\n0,1\n1,2\n1,3\n4,4\n", "line 4: the time stamp 1 repeats 1 on line 3"),
        ("t,a,b\n0,1,0\n1,2,0\n2,3,0\n", r"no column 'time'; its columns are \['t', 'a', 'b'\]"),  # two columns would be read unnamed
    ],
)
def test_bad_files_are_refused_with_their_line(tmp_path, content, message):
    path = write(tmp_path, content)
    if message is None:
        t, psi = read_recording(path)
        np.testing.assert_array_equal(psi, [1.0, 1.5, 2.0])
        return
    with pytest.raises(RecordingFileError, match=message):
        read_recording(path)


def test_bad_options_and_paths(tmp_path):
    path = write(tmp_path, text(ROWS))
    for kwargs, message in [({"units": "grad"}, "units must be one of"), ({"time_units": "h"}, "time units"),
                            ({"decimal": ";"}, "decimal mark"), ({"delimiter": "ab"}, "delimiter must be"),
                            ({"encoding": "klingon"}, "unknown encoding"),
                            ({"delimiter": ",", "decimal": ","}, "both the delimiter and the decimal mark")]:
        with pytest.raises(RecordingFileError, match=message):
            read_recording(path, **kwargs)
    with pytest.raises(RecordingFileError, match="no such file"):
        read_recording(tmp_path / "absent.csv")
    with pytest.raises(RecordingFileError, match="is a directory"):
        read_recording(tmp_path)


def test_the_sample_reads_as_its_generator_wrote_it():
    t, psi = read_recording(sample.sample_path(), units="arcsec")
    rows = np.loadtxt(sample.sample_path(), delimiter=",", skiprows=1)
    np.testing.assert_array_equal(t, rows[:, 0])
    np.testing.assert_allclose(psi, rows[:, 1] * ARCSEC, rtol=1e-15)
    assert csvfile.ANGLE_UNITS["arcsec"] == ARCSEC


# --- issue 22 item 6: a comma that reads both as a decimal comma and as a thousands separator -------

INTEGERS = np.round(36000 + 5400 * np.sin(2 * np.pi * T / 420 + 0.6)).astype(int)  # arcsec, all >= 1,000


def grouped(rows, header="time;angle"):
    return header + "\n" + "".join(f"{t:g};{a:,}\n" for t, a in rows)


def test_a_field_that_reads_both_ways_is_refused_with_the_options_that_settle_it(tmp_path):
    """`36,000` in a ';' file gave R = 36 arcsec (truth 36,000) with no warning."""
    path = write(tmp_path, grouped(zip(range(len(T)), INTEGERS)))
    with pytest.raises(RecordingFileError, match=r"line 2: '\d\d,\d\d\d' reads as .* --decimal , .* --thousands ,"):
        read_recording(path, units="arcsec")
    thousands = read_recording(path, units="arcsec", thousands=",")
    assert np.array_equal(thousands.psi, INTEGERS * ARCSEC) and "',' as the thousands separator" in thousands.notes[0]
    decimal = read_recording(path, units="arcsec", decimal=",")
    assert np.allclose(decimal.psi, INTEGERS / 1000 * ARCSEC, rtol=1e-15, atol=0)


def test_values_on_both_sides_of_a_thousand_are_refused_too(tmp_path):
    """`999` and `1,000` in one column gave R = -0.60'' for a truth of 60''."""
    times = np.arange(0, 1300, 10)
    angles = np.round(60 + 5400 * np.sin(2 * np.pi * times / 420 + 0.6)).astype(int)
    assert (np.abs(angles) < 1000).any() and (np.abs(angles) >= 1000).any()
    path = write(tmp_path, grouped(zip(times, angles)))
    with pytest.raises(RecordingFileError, match="reads as"):
        read_recording(path, units="arcsec")
    assert np.array_equal(read_recording(path, units="arcsec", thousands=",").psi, angles * ARCSEC)


@pytest.mark.parametrize("other, decimal", [
    ("0,5", ","),         # a decimal comma that cannot be a separator: the file uses decimal commas
    ("0.5", "."),         # a decimal point: the comma cannot be the decimal mark
    ("1,234,567", "."),   # two groups: a separator
    ("1,234.5", "."),     # a separator and a point
])
def test_another_field_of_the_file_settles_it(tmp_path, other, decimal):
    rows = grouped(zip(range(len(T)), INTEGERS))
    content = "\n".join(line + (";other" if k == 0 else f";{other}") for k, line in enumerate(rows.splitlines())) + "\n"
    got = read_recording(write(tmp_path, content), units="arcsec")
    expect = INTEGERS if decimal == "." else INTEGERS / 1000
    assert np.allclose(got.psi, expect * ARCSEC, rtol=1e-15, atol=0), other


def test_a_thousands_separator_in_the_wrong_place_is_refused(tmp_path):
    path = write(tmp_path, "time;angle\n0;1,000\n1;2,5\n2;3,000\n3;1,000\n")
    with pytest.raises(RecordingFileError, match="line 3: 'angle' is '2,5', not a number with ',' separating groups"):
        read_recording(path, thousands=",")
    with pytest.raises(RecordingFileError, match="both the decimal mark and the thousands separator"):
        read_recording(path, thousands=",", decimal=",")
    with pytest.raises(RecordingFileError, match="thousands separator must be one of"):
        read_recording(path, thousands=" ")


def test_european_thousands_points_and_decimal_commas(tmp_path):
    path = write(tmp_path, "time;angle\n0;1.234,5\n1;-2.000,25\n2;999,5\n")
    assert np.allclose(read_recording(path, thousands=".").psi, [1234.5, -2000.25, 999.5], rtol=1e-15, atol=0)


# --- untidy files, read on purpose (issue 26) ------------------------------------------------------

def test_bad_rows_are_refused_by_default_and_skipped_on_request_with_their_lines(tmp_path):
    text = "time,angle\n0,1\n1,\n2,nan\n3,4,5\n4,4\n4,4.5\n3.5,5\n5,6\n"
    path = write(tmp_path, text)
    with pytest.raises(RecordingFileError, match="--skip-bad-rows"):
        read_recording(path)
    rec = read_recording(path, skip_bad_rows=True)
    np.testing.assert_array_equal(rec.t, [0, 4, 5])
    np.testing.assert_array_equal(rec.psi, [1, 4, 6])
    note = next(n for n in rec.notes if "skipped" in n)
    assert note.startswith("5 bad row(s) skipped (--skip-bad-rows)")
    assert "wrong number of fields: line 5" in note and "not a number: line 3, 4" in note
    assert "repeats or goes back: line 7, 8" in note


def test_a_preamble_is_named_and_skipped(tmp_path):
    path = write(tmp_path, "Logger GX-3 v2.1\nserial 1234\ntime,angle\n0,1\n1,2\n2,3\n")
    with pytest.raises(RecordingFileError, match="--skip-rows 2"):
        read_recording(path)
    rec = read_recording(path, skip_rows=2)
    np.testing.assert_array_equal(rec.psi, [1, 2, 3])


def test_no_header_columns_by_number_and_two_unnamed_columns(tmp_path):
    three = write(tmp_path, "0,7,1\n1,7,2\n2,7,3\n", "three.csv")
    with pytest.raises(RecordingFileError, match="--no-header"):
        read_recording(three)
    rec = read_recording(three, header=False, time_column=1, angle_column="3")
    np.testing.assert_array_equal(rec.t, [0, 1, 2]) and np.testing.assert_array_equal(rec.psi, [1, 2, 3])
    two = write(tmp_path, "0,1\n1,2\n2,3\n", "two.csv")   # no header at all: the first line is data
    rec = read_recording(two)
    np.testing.assert_array_equal(rec.psi, [1, 2, 3])
    assert any("not column names" in n for n in rec.notes) and any("read as time and angle" in n for n in rec.notes)
    named = write(tmp_path, "sec;psi\n0;1\n1;2\n2;3\n", "named.csv")
    np.testing.assert_array_equal(read_recording(named).psi, [1, 2, 3])
    with pytest.raises(RecordingFileError, match="--angle-column 4 is not one of them"):
        read_recording(three, header=False, time_column=1, angle_column=4)


def test_times_of_day_need_a_date_and_local_layouts_a_format(tmp_path):
    clock = write(tmp_path, "time,angle\n23:59:59.5,1\n23:59:59.750,2\n00:00:00,3\n", "clock.csv")
    with pytest.raises(RecordingFileError, match="--date YYYY-MM-DD"):
        read_recording(clock)
    rec = read_recording(clock, date="2025-12-15")
    np.testing.assert_allclose(rec.t, [0, 0.25, 0.5], atol=0)
    assert rec.start == "2025-12-15T23:59:59.500+00:00" and any("midnight" in n for n in rec.notes)
    assert rec.origin == pytest.approx(1765843199.5, abs=1e-6)
    local = write(tmp_path, "time;angle\n15.12.2025 06:31:02,250;1,5\n15.12.2025 06:31:02,750;2,5\n"
                            "15.12.2025 06:31:03,250;3,5\n", "local.csv")
    with pytest.raises(RecordingFileError, match="--time-format"):
        read_recording(local)
    rec = read_recording(local, time_format="%d.%m.%Y %H:%M:%S,%f")
    np.testing.assert_array_equal(rec.t, [0, 0.5, 1.0])
    np.testing.assert_array_equal(rec.psi, [1.5, 2.5, 3.5])
    assert rec.start.startswith("2025-12-15T06:31:02.25")


def test_a_status_flag_filter_keeps_the_good_rows_and_counts_the_rest(tmp_path):
    path = write(tmp_path, "time,angle,status\n0,1,OK\n1,99,ERR\n2,2,OK\n3,3,OK\n")
    rec = read_recording(path, valid_column="status", valid_value="OK")
    np.testing.assert_array_equal(rec.psi, [1, 2, 3])
    assert any(n.startswith("1 row(s) dropped by the status filter 'status' == 'OK'") for n in rec.notes)
    with pytest.raises(RecordingFileError, match="--valid-value"):
        read_recording(path, valid_column="status", valid_value="GOOD")
    with pytest.raises(RecordingFileError, match="--valid-value"):
        read_recording(path, valid_column="status")


def test_a_delimiter_that_does_not_split_the_header_is_named(tmp_path):
    path = write(tmp_path, "time,angle,x\n0,1,0\n1,2,0\n2,3,0\n")
    with pytest.raises(RecordingFileError, match="--delimiter ','"):
        read_recording(path, delimiter=";")
