"""Hostile files through the command-line tool: exit 0 with finite numbers in strict JSON, or exit 2
with a message, and never a traceback, an internal error, a changed input or a leftover file.

The files are drawn from a grammar of what loggers and people write (delimiters, decimal marks,
quotes, comments, blank lines, BOMs, date-times, units, short and long rows, garbage, random
bytes), over a valid recording, so that many are readable and many are almost readable. The
profile follows tests/test_fuzz.py (GYROGRAV_FUZZ).
"""

import contextlib
import io
import json
import math

import numpy as np
from hypothesis import given, strategies as st

from gyrograv.cli import command as cli
from support import examples

T = np.arange(0, 1300, 10.0)
A = 60 + 5400 * np.sin(2 * np.pi * T / 420 + 0.6)

SEPARATORS = st.sampled_from([",", ",", ";", "\t", " ", ", ", " ;", "|", ",,"])
DECIMALS = st.sampled_from([".", ","])


def number(x, decimal, style):
    text = {"plain": repr(float(x)), "fixed": f"{x:.4f}", "exp": f"{x:.6e}", "int": str(int(round(x)))}[style]
    return text.replace(".", ",") if decimal == "," else text


@st.composite
def files(draw):
    sep, decimal = draw(SEPARATORS), draw(DECIMALS)
    style = draw(st.sampled_from(["plain", "fixed", "exp", "int"]))
    header = draw(st.sampled_from(["time{s}angle", "time{s}angle", "time{s}angle", "time{s}angle{s}temp", '"time"{s}"angle"', "Время{s}Угол",
                                   "time{s}time", "angle{s}time", "t{s}a", "", "time"])).format(s=sep)
    n = draw(st.sampled_from([len(T), len(T), len(T), 3, 4, 10, 50]))
    rows = []
    for k in range(n):
        fields = [number(T[k], decimal, style), number(A[k], decimal, style)]
        if "temp" in header:
            fields.append("21.5")
        rows.append(sep.join(fields))
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 2, 3]))):  # spoil a few rows, in half the files
        k = draw(st.integers(0, n - 1))
        rows[k] = draw(st.sampled_from(["", "# comment", "nan,nan", "1e999,1", "x", rows[k] + sep + "9",
                                        rows[k].split(sep)[0], rows[max(k - 1, 0)], "2026-12-15T10:00:00" + sep + "1",
                                        "\x00\x01", "   ", '"1' + sep + '2"', "-" + rows[k]]))
    body = "\n".join([header] + rows) + draw(st.sampled_from(["\n", "", "\r\n", "\n\n# end\n"]))
    encoding = draw(st.sampled_from(["utf-8", "utf-8", "utf-8", "utf-8-sig", "cp1251", "utf-16"]))
    try:
        data = body.encode(encoding)
    except UnicodeEncodeError:
        data = body.encode("utf-8")
    if draw(st.integers(0, 19)) == 0:
        data = draw(st.binary(max_size=300))
    return data


OPTIONS = st.lists(st.sampled_from([["--units", "arcsec"], ["--units", "arcsec"], ["--units", "arcsec"], ["--units", "deg"], ["--method", "lsq"],
                                    ["--method", "turning-points"], ["--method", "transit"], ["--method", "cofactor"],
                                    ["--method", "kalman"], ["--delimiter", ";"], ["--decimal", ","],
                                    ["--encoding", "cp1251"], ["--time-units", "ms"], ["--keep-spikes"],
                                    ["--noise", "white"], ["--period", "1e-300"], ["--period", "inf"],
                                    ["--time-column", "Время"], ["--angle-column", "Угол"]]), max_size=2)


@examples(200)
@given(data=files(), options=OPTIONS)
def test_cli_on_hostile_files(tmp_path_factory, data, options):
    folder = tmp_path_factory.mktemp("fuzz")
    rec = folder / "rec.csv"
    rec.write_bytes(data)
    out = folder / "out.json"
    args = [str(rec), "--period", "420", *[x for o in options for x in o], "--json", str(out)]
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            code = cli.main(args)
        except SystemExit as exc:  # argparse refusing an option combination
            code = exc.code
    err = stderr.getvalue()
    assert code in (0, 2), (code, err)
    assert "Traceback" not in err and "internal error" not in err, err
    assert rec.read_bytes() == data
    if code == 0:
        result = json.loads(out.read_text())  # strict JSON: NaN or Infinity would not parse
        assert math.isfinite(result["R"])
        assert result["standard_error"] is None and result["warnings"] or math.isfinite(result["standard_error"])
    else:
        assert "error:" in err and not out.exists()
    assert sorted(p.name for p in folder.iterdir()) == sorted(["rec.csv"] + (["out.json"] if code == 0 else []))
