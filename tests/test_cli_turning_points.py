"""``gyrograv READINGS --turning-points``: R in D°M'S" with its standard error and the Schuler means,
and the refusals (kept apart from tests/test_cli.py, which tests the recording route)."""

import re

import pytest

from gyrograv.cli import command as cli
from gyrograv.estimators import reversal as rv
from gyrograv.units import ARCSEC

DATA = str(rv.data_path())


def run(capsys, *argv):
    status = cli.main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_the_williams_belling_run(capsys):
    status, out, err = run(capsys, DATA, "--turning-points")
    assert status == 0 and err == ""
    readings = rv.read_turning_points(DATA)
    schuler, damped = rv.fit_schuler(readings), rv.fit_damped(readings)
    se = f'{schuler.standard_error / ARCSEC:.2g}"'
    assert re.search(rf"^R +{re.escape(rv.format_dms(schuler.R))} \+/- {re.escape(se)}", out, re.M)
    assert out.count("180°10'06.6\"") == 1  # the mean of the 18 Schuler means, 606.569'' past 180°
    assert re.search(rf"^R, damped model +{re.escape(rv.format_dms(damped.R))} \+/- ", out, re.M)
    # the first Schuler mean, by hand: (644516 + 2 x 652646 + 644765) / 4 = 648643.25'' = 180°10'43.25"
    assert re.search(r"^ +1  180°10'43\.25\" +\(lines 5-7\)$", out, re.M)
    assert len(re.findall(r"^ +\d+  180°", out, re.M)) == 18
    assert "WARNING: Schuler route: the residuals are not white" in out


def test_decimal_readings_with_units_and_standard_input(capsys, monkeypatch):
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO("10.5\n-10.0\n10.25\n-9.75\n10.0\n"))
    status, out, err = run(capsys, "-", "--turning-points", "--units", "arcmin")
    assert status == 0, err
    assert "5 turning points, no side column, no times" in out


@pytest.mark.parametrize("text, match", [
    ("179.01.56\n181.17.26\n179.60.05\n", "line 3: reading '179.60.05': minutes 60 must be below 60"),
    ("L 179.01.56\nL 181.17.26\nR 179.06.05\n", "line 2: side L follows L"),
    ("179.01.56\n181.17.26\n", "needs at least three"),
])
def test_refusals(capsys, tmp_path, text, match):
    path = tmp_path / "readings.txt"
    path.write_text(text)
    status, out, err = run(capsys, str(path), "--turning-points")
    assert status == 2 and out == ""
    assert re.search(match, err)
    assert err.startswith(f"gyrograv: error: {path}")


def test_options_of_the_recording_route_are_refused(capsys):
    status, out, err = run(capsys, DATA, "--turning-points", "--period", "420", "--json", "x.json")
    assert status == 2 and "--period, --json do(es) not apply to --turning-points" in err


def test_one_bad_file_among_good_ones(capsys, tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("179.01.56\n")
    status, out, err = run(capsys, DATA, str(bad), "--turning-points")
    assert status == 2 and "180°10'06.6\"" in out and "bad.txt" in err


def test_the_recording_routes_file_options_are_refused_not_ignored():
    path = str(rv.data_path())
    for extra in (["--skip-rows", "2"], ["--delimiter", ";"], ["--time-units", "min"], ["--max-rows", "10"]):
        assert cli.main([path, "--turning-points", *extra]) == 2, extra
