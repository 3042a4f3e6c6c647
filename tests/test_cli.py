"""Tests for the command-line tool (python -m gyrograv), run on the shipped sample recording (tested in test_sample.py)."""

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from gyrograv import sample
from gyrograv.cli import command as cli
from support import run


def run_subprocess(*args):
    return subprocess.run([sys.executable, "-m", "gyrograv", *map(str, args)], capture_output=True, text=True)


@pytest.mark.parametrize("method", cli.METHODS)
def test_every_method_on_the_sample(method, tmp_path):
    out = tmp_path / "r.json"
    fig = tmp_path / "r.png"
    p = run(sample.sample_path(), "--units", "arcsec", "--period", 420, "--method", method, "--json", out, "--plot", fig)
    assert p.returncode == 0, p.stderr
    result = json.loads(out.read_text())
    truth = sample.sample_parameters()["true_R_arcsec"]
    assert abs(result["R"] - truth) < 15  # every method within the uncompensated error budget
    assert result["n"] == 1471 and result["units"] == "arcsec" and result["method"] == method
    assert fig.stat().st_size > 1000
    assert "standard error" in p.stdout and "periods" in p.stdout


def test_joint_with_disturbance_is_close_to_the_truth(tmp_path):
    p = run(sample.sample_path(), "--units", "arcsec", "--period", 415, "--method", "joint", "--disturbance", "--json", tmp_path / "j.json")
    assert p.returncode == 0, p.stderr
    assert abs(json.loads((tmp_path / "j.json").read_text())["R"] - 60.0) < 0.5


def test_default_is_the_joint_fit_with_the_promised_fields(tmp_path):
    """The issue's command: no --method; the JSON carries what a user needs to trust the number."""
    out = tmp_path / "r.json"
    p = run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--json", out)
    assert p.returncode == 0, p.stderr
    result = json.loads(out.read_text())
    for key in ("R", "standard_error", "method", "converged", "noise_model", "warnings", "file", "tool"):
        assert key in result
    assert result["method"] == "joint" and result["converged"] is True
    assert abs(result["R"] - 60.0) < 3 * result["standard_error"] + 0.05
    assert "period" in p.stdout and "noise model" in p.stdout


@pytest.fixture(scope="module")
def fit_by_python_dash_m():
    """`python -X importtime -m gyrograv SAMPLE --period 420 --units arcsec`, run once for the two tests
    below: its report (stdout), and every module the run imported, by name (importtime's lines on stderr)."""
    p = subprocess.run([sys.executable, "-X", "importtime", "-m", "gyrograv", str(sample.sample_path()),
                        "--period", "420", "--units", "arcsec"], capture_output=True, text=True)
    imported = {line.rsplit("|", 1)[1].strip() for line in p.stderr.splitlines() if line.startswith("import time:")}
    return p, imported


def test_version_and_python_dash_m(fit_by_python_dash_m):
    p = run_subprocess("--version")
    assert p.returncode == 0 and p.stdout.startswith("gyrograv ")
    p, _ = fit_by_python_dash_m
    assert p.returncode == 0 and "method           joint" in p.stdout


def test_logger_timing_is_fitted_as_given(tmp_path):
    """Jitter, dropped samples and an epoch are fitted, not refused; R moves by well under its SE."""
    rng = np.random.default_rng(4)
    rows = np.loadtxt(sample.sample_path(), delimiter=",", skiprows=1)
    t, a = rows[:, 0], rows[:, 1]
    base = tmp_path / "base.json"
    assert run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--json", base).returncode == 0
    ref = json.loads(base.read_text())
    keep = np.ones(t.size, bool)
    keep[rng.choice(np.arange(10, t.size - 10), 6, replace=False)] = False
    variants = {"jitter": (t + rng.uniform(-0.002, 0.002, t.size), a),
                "gaps": (t[keep], a[keep]),
                "epoch": (t + 1.7e9, a)}
    for name, (tt, aa) in variants.items():
        path = write(tmp_path, "time,angle\n" + "".join(f"{x:.4f},{y:.4f}\n" for x, y in zip(tt, aa)), f"{name}.csv")
        out = tmp_path / f"{name}.json"
        p = run(path, "--period", 420, "--units", "arcsec", "--json", out)
        assert p.returncode == 0, (name, p.stderr)
        got = json.loads(out.read_text())
        assert abs(got["R"] - ref["R"]) < 0.3 * ref["standard_error"], name


@pytest.mark.parametrize(
    "times, period, message",
    [
        ("ms", 420, "milliseconds"),          # a time column in ms read as s
        ("s", 210, "disagrees with the record"),  # half the true period
        ("s", 3, "too coarse"),               # a period shorter than 4 steps
    ],
)
def test_unit_and_aliasing_mistakes_are_refused(tmp_path, times, period, message):
    rows = np.loadtxt(sample.sample_path(), delimiter=",", skiprows=1)
    t = rows[:, 0] * (1000 if times == "ms" else 1)
    path = write(tmp_path, "time,angle\n" + "".join(f"{x:.1f},{y:.4f}\n" for x, y in zip(t, rows[:, 1])))
    p = run(path, "--period", period, "--units", "arcsec")
    assert p.returncode == 2 and message in p.stderr, p.stderr


def test_strict_json_without_a_standard_error(tmp_path):
    """A method that cannot give a standard error writes null, not NaN (strict JSON)."""
    t = np.arange(0, 700.0, 1.0)  # about 1.7 periods: too few Schuler means for a scatter
    a = 60 + 5400 * np.sin(2 * np.pi * t / 420 + 0.6)
    path = write(tmp_path, "time,angle\n" + "".join(f"{x:.1f},{y:.4f}\n" for x, y in zip(t, a)))
    out = tmp_path / "tp.json"
    p = run(path, "--method", "turning-points", "--units", "arcsec", "--json", out)
    text = out.read_text() if out.exists() else ""
    assert p.returncode == 0, p.stderr
    assert "NaN" not in text and "Infinity" not in text
    result = json.loads(text)
    assert result["standard_error"] is None and result["warnings"]


def write(tmp_path, text, name="rec.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "content, extra, message",
    [
        (None, [], "no such file"),
        ("t,angle,x\n0,1,0\n1,2,0\n2,3,0\n3,4,0\n", [], "no column 'time'"),
        ("time,angle\n0,1\n1,x\n2,3\n3,4\n", [], "line 3: 'angle' is not a number"),
        ("time,angle\n0,1\n1,nan\n2,3\n3,4\n", [], "must be finite"),
        ("time,angle\n0,1\n2,2\n1,3\n3,4\n", [], "line 4: the time stamp 1 goes back from 2 on line 3"),
        ("time,angle\n0,1\n1,2\n1,3\n4,4\n", [], "line 4: the time stamp 1 repeats 1"),
        ("time,angle\n0,1\n1,2\n", [], "at least 3"),
        ("time,angle\n", [], "no data rows"),
        ("time,angle\n0,1\n1,2\n2,3\n3,4\n", ["--period", "-5"], "--period must be a positive"),
        ("time,angle\n0,1\n1,2\n2,3\n3,4\n", ["--method", "lsq"], "no --period was given, and the record does not show one.*--period SECONDS"),
    ],
)
def test_bad_recordings_fail_cleanly(tmp_path, content, extra, message):
    path = tmp_path / "missing.csv" if content is None else write(tmp_path, content)
    out = tmp_path / "out.json"
    args = [path, *extra, "--json", out, "--plot", tmp_path / "out.png"]
    if "--period" not in extra and "--method" not in extra:
        args += ["--period", "420"]
    p = run(*args)
    assert p.returncode == 2
    assert "gyrograv: error:" in p.stderr
    import re

    assert re.search(message, p.stderr), p.stderr
    assert not out.exists() and not (tmp_path / "out.png").exists()
    assert not list(tmp_path.glob(".*.tmp"))


def test_too_short_for_the_method_fails_cleanly(tmp_path):
    path = write(tmp_path, "time,angle\n" + "".join(f"{k},{np.sin(k / 10):.6f}\n" for k in range(5)))
    p = run(path, "--method", "turning-points")
    assert p.returncode == 2 and "too short" in p.stderr


def test_console_script_is_installed():
    import shutil

    exe = shutil.which("gyrograv", path=str(__import__("pathlib").Path(sys.executable).parent))
    assert exe is not None
    p = subprocess.run([exe, "--help"], capture_output=True, text=True)
    assert p.returncode == 0 and "--method" in p.stdout


# --- many files, dialects, outputs (the CLI issue) ------------------------------------------------

def sample_rows():
    return np.loadtxt(sample.sample_path(), delimiter=",", skiprows=1)


def test_the_cli_lists_the_librarys_methods():
    from gyrograv.recordings import recording

    assert cli.METHODS == recording.METHODS


def test_many_files_one_table_and_a_bad_file_does_not_stop_the_batch(tmp_path):
    good = sample.sample_path()
    bad = write(tmp_path, "time,angle\n0,1\n1,2\n", "bad.csv")
    rows = sample_rows()
    rng = np.random.default_rng(12)
    jitter = write(tmp_path, "time,angle\n" + "".join(f"{x + rng.uniform(-2e-3, 2e-3):.4f},{y:.4f}\n" for x, y in rows), "jitter.csv")
    table, out = tmp_path / "t.csv", tmp_path / "all.json"
    p = run(good, bad, jitter, "--period", 420, "--units", "arcsec", "--table", table, "--json", out)
    assert p.returncode == 2                           # one file failed
    assert "2 of 3 files fitted, 1 failed" in p.stdout and "FAILED" in p.stdout
    assert "bad.csv" in p.stderr and "at least 3" in p.stderr
    import csv

    with table.open(newline="") as fh:
        got = list(csv.DictReader(fh))
    assert [r["file"] for r in got] == [str(good), str(bad), str(jitter)]
    assert list(got[0]) == list(cli.TABLE_COLUMNS)
    for r in (got[0], got[2]):
        assert r["method"] == "joint" and r["converged"] == "True" and r["error"] == ""
        assert abs(float(r["R"]) - 60.0) < 3 * float(r["standard_error"]) + 0.05
        assert abs(float(r["period"]) - 420) < 0.1 and float(r["xi_se"]) > 0 and r["noise_model"]
    assert got[1]["R"] == "" and "at least 3" in got[1]["error"]
    payload = json.loads(out.read_text())
    assert [d["file"] for d in payload] == [str(good), str(bad), str(jitter)] and payload[1]["error"]


def test_dialects_through_the_cli_give_the_same_R(tmp_path):
    """A cp1251 file with a Russian header, semicolons, decimal commas, ms and arcmin, comments: the same fit."""
    rows = sample_rows()
    base = tmp_path / "base.json"
    assert run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--json", base).returncode == 0
    ref = json.loads(base.read_text())
    body = "".join(f"{x * 1000:.0f};{y / 60:.9f}\n".replace(".", ",") for x, y in rows)
    path = tmp_path / "ru.csv"
    path.write_bytes(("# регистратор 3\nвремя, мс;угол, мин\n" + body).encode("cp1251"))
    out = tmp_path / "ru.json"
    p = run(path, "--period", 420, "--encoding", "cp1251", "--time-column", "время, мс", "--angle-column", "угол, мин",
            "--time-units", "ms", "--units", "arcmin", "--json", out)
    assert p.returncode == 0, p.stderr
    got = json.loads(out.read_text())
    assert got["units"] == "arcmin"
    assert abs(got["R"] * 60 - ref["R"]) < 1e-3 * ref["standard_error"]
    assert "semicolon-delimited with decimal commas" in p.stdout


def test_printed_report_and_json_carry_what_a_user_needs(tmp_path):
    out = tmp_path / "r.json"
    p = run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--json", out)
    assert p.returncode == 0
    from gyrograv import __version__

    for text in (f"file             {sample.sample_path()}", f"tool             gyrograv {__version__}",
                 "method           joint", "converged        yes", "noise model", "period ", " +/- ", "xi "):
        assert text in p.stdout, text
    d = json.loads(out.read_text())
    assert d["tool"] == f"gyrograv {__version__}" and d["same_estimator_as"] is None
    assert d["parameters"]["period"] > 0 and d["standard_errors"]["period"] > 0 and d["standard_errors"]["xi"] > 0


@pytest.mark.parametrize("method", ["kalman", "cofactor"])
def test_a_second_route_to_the_same_estimator_says_so(tmp_path, method):
    out = tmp_path / "r.json"
    p = run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--method", method, "--json", out)
    assert p.returncode == 0
    assert "(the same estimator as lsq)" in p.stdout
    assert json.loads(out.read_text())["same_estimator_as"] == "lsq"


@pytest.mark.parametrize("fmt, magic", [("pdf", b"%PDF"), ("svg", b"<?xml"), ("png", b"\x89PNG")])
def test_plot_formats(tmp_path, fmt, magic):
    fig = tmp_path / f"f.{fmt}"
    p = run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--plot", fig)
    assert p.returncode == 0 and fig.read_bytes().startswith(magic)


def test_plots_of_several_files_need_a_stem(tmp_path):
    a = write(tmp_path, sample.sample_path().read_text(), "a.csv")
    b = write(tmp_path, sample.sample_path().read_text(), "b.csv")
    p = run(a, b, "--period", 420, "--plot", tmp_path / "fig.png")
    assert p.returncode == 2 and "{stem}" in p.stderr and not (tmp_path / "fig.png").exists()
    p = run(a, b, "--period", 420, "--units", "arcsec", "--plot", str(tmp_path / "fig_{stem}.png"))
    assert p.returncode == 0 and (tmp_path / "fig_a.png").exists() and (tmp_path / "fig_b.png").exists()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--plot", "out.xyz"], "cannot tell the figure format"),
        (["--plot", "nodir/p.png"], "does not exist"),
        (["--json", "{rec}"], "is one of the input recordings"),
        (["--json", "same.json", "--table", "same.json"], "name the same file"),
    ],
)
def test_outputs_are_checked_before_any_work_and_nothing_is_replaced(tmp_path, monkeypatch, extra, message):
    monkeypatch.chdir(tmp_path)
    rec = write(tmp_path, sample.sample_path().read_text(), "rec.csv")
    before = rec.read_bytes()
    pre = tmp_path / "pre.json"
    pre.write_text('{"earlier": true}\n')
    args = [a.replace("{rec}", str(rec)) for a in extra]
    p = run(rec, "--period", 420, "--json", pre, *args) if "--json" not in extra else run(rec, "--period", 420, *args)
    assert p.returncode == 2 and message in p.stderr, p.stderr
    assert p.stdout == ""                                       # refused before fitting anything
    assert rec.read_bytes() == before and pre.read_text() == '{"earlier": true}\n'
    assert sorted(x.name for x in tmp_path.iterdir()) == ["pre.json", "rec.csv"]


def test_without_matplotlib_plot_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now raises ImportError
    p = run(sample.sample_path(), "--period", 420, "--plot", tmp_path / "f.png")
    assert p.returncode == 2 and "needs matplotlib" in p.stderr and "gyrograv[plots]" in p.stderr
    assert p.stdout == "" and not (tmp_path / "f.png").exists()


def test_no_progress_bar_when_stderr_is_not_a_terminal(tmp_path):
    a = write(tmp_path, sample.sample_path().read_text(), "a.csv")
    b = write(tmp_path, sample.sample_path().read_text(), "b.csv")
    p = run(a, b, "--period", 420, "--units", "arcsec")
    assert p.returncode == 0 and p.stderr == ""


def test_start_up_imports_neither_sympy_nor_matplotlib(fit_by_python_dash_m):
    # the whole run of the tool on a record, exit included, as importtime lists it (the subprocess the
    # test above shares: one interpreter start-up for both)
    p, imported = fit_by_python_dash_m
    assert p.returncode == 0, p.stderr
    assert {"gyrograv.cli.command", "numpy"} <= imported     # the list is the run's imports
    assert sorted(m for m in ("sympy", "matplotlib", "scipy.stats") if m in imported) == []


def test_the_library_face():
    """Every estimator from the package itself, results that print in arcseconds."""
    import gyrograv as gg

    for name in ("fit_joint", "fit_joint_batch", "fit_kalman", "fit_lsq", "fit_lsq_cofactor", "fit_turning_points",
                 "fit_transit", "cramer_rao_bound", "error_terms", "simulate", "fit_recording", "sample_path"):
        assert callable(getattr(gg, name)), name
    t, psi = cli.read_recording(gg.sample_path(), units="arcsec")
    w = 2 * np.pi / 420
    for result in (gg.fit_lsq(psi, 1.0, w), gg.fit_joint(psi, 1.0, w), gg.fit_kalman(psi, 1.0, w, noise_sd=1e-5),
                   gg.fit_turning_points(psi, 1.0), gg.fit_recording(psi, t, period=420),
                   gg.fit_lsq(np.stack([psi, psi]), 1.0, w)):
        for text in (repr(result), result.summary()):
            assert "''" in text and "np.float64" not in text and "array(" not in text, text
    with pytest.raises(AttributeError, match="no attribute 'fit_everything'"):
        gg.fit_everything  # noqa: B018 - the failing attribute access is what is tested


def test_sample_option_prints_the_installed_sample():
    p = run("--sample")
    assert p.returncode == 0 and p.stdout.strip() == str(sample.sample_path())


def test_a_progress_bar_on_a_terminal(tmp_path, monkeypatch):
    import io

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    a = write(tmp_path, sample.sample_path().read_text(), "a.csv")
    b = write(tmp_path, sample.sample_path().read_text(), "b.csv")
    err = Terminal()
    monkeypatch.setattr(sys, "stderr", err)
    import contextlib

    with contextlib.redirect_stdout(io.StringIO()):
        assert cli.main([str(a), str(b), "--period", "420", "--units", "arcsec"]) == 0
    assert "0/2" in err.getvalue() and "file" in err.getvalue(), repr(err.getvalue())


@pytest.mark.parametrize("extra, message", [
    (["--method", "lsq", "--disturbance", "yes"], "--disturbance applies to --method joint only"),
    (["--method", "kalman", "--disturbance"], "--disturbance applies to --method joint only"),
    (["--method", "turning-points", "--noise", "ar1"], "--noise does not apply to --method turning-points"),
])
def test_options_a_method_would_ignore_are_refused(extra, message):
    p = run(sample.sample_path(), "--period", 420, *extra)
    assert p.returncode == 2 and message in p.stderr and p.stdout == ""


# --- issue 22: fits of nothing, and never a traceback --------------------------------------------------

def test_a_fit_of_nothing_is_refused_and_a_batch_says_so(tmp_path):
    t = np.arange(0, 1300, 1.0)
    constant = write(tmp_path, "time,angle\n" + "".join(f"{x:g},60\n" for x in t), "constant.csv")
    ramp = write(tmp_path, "time,angle\n" + "".join(f"{x:g},{x:g}\n" for x in t), "ramp.csv")
    for path in (constant, ramp):
        p = run(path, "--period", 420, "--units", "arcsec")
        assert p.returncode == 2 and "no oscillation to fit" in p.stderr and p.stdout == ""
    p = run(constant, ramp, "--period", 420, "--units", "arcsec")
    assert p.returncode == 2 and "0 of 2 files fitted, 2 failed" in p.stdout


def test_a_fit_that_did_not_converge_exits_non_zero(tmp_path):
    """A noisy ramp: the joint fit does not converge. Exit 2, the count says so, and a single file writes nothing."""
    t = np.arange(0, 1300, 4.0)
    angle = 0.2 * t + np.random.default_rng(0).normal(0, 0.2, t.size)  # arcsec: a drift and noise, no swing
    ramp = write(tmp_path, "time,angle\n" + "".join(f"{x:g},{y:.4f}\n" for x, y in zip(t, angle)), "drift.csv")
    out = tmp_path / "r.json"
    p = run(ramp, "--period", 420, "--units", "arcsec", "--json", out)
    assert p.returncode == 2 and "converged        NO" in p.stdout and "did not converge" in p.stderr, p.stderr
    assert not out.exists()
    p = run(sample.sample_path(), ramp, "--period", 420, "--units", "arcsec", "--json", out)
    assert p.returncode == 2 and "1 of 2 files fitted, 1 did not converge" in p.stdout
    assert [d["converged"] for d in json.loads(out.read_text())] == [True, False]


def main_with(monkeypatch, argv, stdout=None, stderr=None):
    """cli.main with sys.stdout and sys.stderr as given (None: closed, as Python sets them for >&- and 2>&-)."""
    import io

    out = io.StringIO() if stdout == "capture" else stdout
    err = io.StringIO() if stderr == "capture" else stderr
    monkeypatch.setattr(sys, "stdout", out)
    monkeypatch.setattr(sys, "stderr", err)
    return cli.main([str(a) for a in argv]), out, err


def test_closed_standard_streams_are_not_tracebacks(monkeypatch):
    code, _, err = main_with(monkeypatch, [sample.sample_path(), "--period", 420, "--units", "arcsec"], stdout=None, stderr="capture")
    assert code == 2 and err.getvalue() == ("gyrograv: error: standard output is closed, so the report has nowhere to "
                                            "go; redirect it (e.g. > /dev/null)\n")
    code, out, _ = main_with(monkeypatch, [sample.sample_path(), sample.sample_path(), "--period", 420, "--units", "arcsec"],
                             stdout="capture", stderr=None)
    assert code == 0 and "2 of 2 files fitted" in out.getvalue()  # stderr closed: nothing to say there, no AttributeError
    code, out, _ = main_with(monkeypatch, ["no-such.csv", "--period", 420], stdout="capture", stderr=None)
    assert code == 2 and out.getvalue() == ""  # the error has nowhere to go; it is not printed on stdout instead


def test_a_name_the_terminal_cannot_encode_is_escaped(monkeypatch, tmp_path):
    """PYTHONIOENCODING=ascii and a file named in Cyrillic: UnicodeEncodeError before; now backslash escapes."""
    import io

    rec = write(tmp_path, sample.sample_path().read_text(), "запись.csv")
    out = io.TextIOWrapper(io.BytesIO(), encoding="ascii")
    err = io.TextIOWrapper(io.BytesIO(), encoding="ascii")
    code, _, _ = main_with(monkeypatch, [rec, "--period", 420, "--units", "arcsec"], stdout=out, stderr=err)
    out.flush()
    assert code == 0 and "\\u0437\\u0430\\u043f" in out.buffer.getvalue().decode("ascii")


def test_a_file_name_that_is_not_utf8_goes_into_the_table_as_its_bytes(tmp_path):
    name = os.fsdecode(b"rec\xff.csv")  # a Latin-1 name on a UTF-8 system: held as a surrogate
    rec = tmp_path / name
    rec.write_bytes(sample.sample_path().read_bytes())
    table, out = tmp_path / "t.csv", tmp_path / "t.json"
    p = run(rec, sample.sample_path(), "--period", 420, "--units", "arcsec", "--table", table, "--json", out)
    assert p.returncode == 0, p.stderr
    assert b"rec\xff.csv" in table.read_bytes() and json.loads(out.read_text())[0]["file"] == str(rec)


def test_sigint_is_exit_130_and_one_line(monkeypatch, tmp_path, ctrl_c):
    import signal

    pre = tmp_path / "pre.json"
    pre.write_text("{}\n")
    monkeypatch.setattr(cli, "_one", lambda *a, **k: os.kill(os.getpid(), signal.SIGINT))  # Ctrl-C during the fit
    p = run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--json", pre)
    assert p.returncode == 130 and p.stderr == "gyrograv: error: interrupted (SIGINT); no output was written or replaced\n"
    assert pre.read_text() == "{}\n"


def test_an_unexpected_exception_is_one_line(monkeypatch):
    def bug(*args):
        raise AttributeError("a bug")
    monkeypatch.setattr(cli, "_check_arguments", bug)
    p = run(sample.sample_path(), "--period", 420, "--units", "arcsec")
    assert p.returncode == 2 and p.stderr == "gyrograv: error: internal error (AttributeError: a bug); please report it\n"


def test_thousands_separators_are_refused_or_read_as_told(tmp_path):
    """Issue 22 item 6 through the tool: `36,000` gave R 35.9999 arcsec, exit 0; now exit 2 with the options."""
    t = np.arange(0, 1300, 10.0)
    angle = np.round(36000 + 5400 * np.sin(2 * np.pi * t / 420 + 0.6)).astype(int)
    rec = write(tmp_path, "time;angle\n" + "".join(f"{x:g};{y:,}\n" for x, y in zip(t, angle)))
    p = run(rec, "--period", 420, "--units", "arcsec")
    assert p.returncode == 2 and "--decimal ," in p.stderr and "--thousands ," in p.stderr and p.stdout == ""
    out = tmp_path / "r.json"
    p = run(rec, "--period", 420, "--units", "arcsec", "--thousands", ",", "--json", out)
    assert p.returncode == 0, p.stderr
    got = json.loads(out.read_text())
    assert abs(got["R"] - 36000) < 1.0  # integer rounding of the values is +/-0.5 arcsec


def test_max_rows_refuses_a_longer_file(tmp_path):
    p = run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--max-rows", 1000)
    assert p.returncode == 2 and "more than 1,000 data rows" in p.stderr and "--max-rows" in p.stderr
    assert run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--max-rows", 1471).returncode == 0  # the sample's 1,471 rows
    p = run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--max-rows", 2)
    assert p.returncode == 2 and "--max-rows must be at least 3" in p.stderr
    assert cli.MAX_ROWS == 5_000_000 and f"{cli.MAX_ROWS:,}" in cli._parser().format_help().replace("\n", " ")


def test_a_progress_bar_for_a_long_file_on_a_terminal(monkeypatch):
    import contextlib
    import io

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(cli, "LONG_FILE_ROWS", 100)  # the sample's 1,471 rows count as long here
    err = Terminal()
    monkeypatch.setattr(sys, "stderr", err)
    with contextlib.redirect_stdout(io.StringIO()):
        assert cli.main([str(sample.sample_path()), "--period", "420", "--units", "arcsec"]) == 0
    text = err.getvalue()
    assert "reading sample_recording.csv" in text and "row" in text, repr(text)
    assert "fitting 1,471 samples of sample_recording.csv (joint)..." in text and text.endswith("\r\033[K")


def test_a_very_wide_file_is_refused_at_once(tmp_path):
    """200,000 columns x 50 rows stalled in pandas' header split; the header is counted first."""
    header = "time," + ",".join(f"c{i}" for i in range(20_000)) + ",angle\n"
    rec = write(tmp_path, header + "0," + ",".join(["1"] * 20_000) + ",1\n")
    p = run(rec, "--period", 420)
    assert p.returncode == 2 and "the header has about 20,002 columns, more than the 10,000" in p.stderr


def test_run_with_stdout_closed_by_the_shell():
    """`gyrograv rec.csv --period 420 >&-` raised AttributeError at sys.stdout.flush."""
    p = subprocess.run(["sh", "-c", f'exec "{sys.executable}" -m gyrograv "$0" --period 420 >&-', str(sample.sample_path())],
                       capture_output=False, stderr=subprocess.PIPE, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.strip() == "gyrograv: error: standard output is closed, so the report has nowhere to go; redirect it (e.g. > /dev/null)"


# --- an engineer's day (issue 26) --------------------------------------------------------------------

def day_files(tmp_path, shifts=(0.0, 0.0, 0.0), stamps="iso"):
    """Copies of the sample, R shifted by `shifts` arcsec, started an hour apart (ISO stamps or Unix seconds)."""
    rows = sample_rows()
    paths = []
    for k, shift in enumerate(shifts):
        t0 = 1765782000.0 + 3600.0 * k  # 2025-12-15T07:00:00Z
        if stamps == "iso":
            times = (np.datetime64("2025-12-15T07:00:00", "ms") + np.timedelta64(3600 * k, "s")
                     + (rows[:, 0] * 1000).astype("timedelta64[ms]")).astype(str)
        else:
            times = [f"{t0 + x:.3f}" for x in rows[:, 0]]
        body = "".join(f"{a},{y + shift:.4f}\n" for a, y in zip(times, rows[:, 1]))
        paths.append(write(tmp_path, "time,angle\n" + body, f"day{k}.csv"))
    return paths


def test_a_day_in_one_call_table_summary_and_plot(tmp_path):
    import csv

    files = day_files(tmp_path, shifts=(0.0, 0.0, 3.0))
    table, fig, out = tmp_path / "day.csv", tmp_path / "day.png", tmp_path / "day.json"
    p = run(*files, "--units", "arcsec", "--table", table, "--summary", "--summary-plot", fig, "--json", out)
    assert p.returncode == 0, p.stderr
    with table.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["start"] for r in rows] == ["2025-12-15T07:00:00.000+00:00", "2025-12-15T08:00:00.000+00:00",
                                          "2025-12-15T09:00:00.000+00:00"]
    assert [float(r["start_s"]) for r in rows] == [1765782000.0, 1765785600.0, 1765789200.0]
    for r in rows:
        xi, period = float(r["xi"]), float(r["period"])
        assert float(r["log_decrement"]) == pytest.approx(xi * period, rel=1e-12)
        assert float(r["damping_percent_per_period"]) == pytest.approx(100 * (1 - np.exp(-xi * period)), rel=1e-12)
        assert r["quality"] in ("ok", "warnings")
    payload = json.loads(out.read_text())
    assert [d["epoch"] for d in payload] == [float(r["start_s"]) for r in rows]
    assert payload[0]["start"] == rows[0]["start"] and payload[0]["clock"] == "unix"
    # the summary: the third file is 3'' off, about 40 of its standard errors: the files disagree
    R = np.array([float(r["R"]) for r in rows])
    se = np.array([float(r["standard_error"]) for r in rows])
    w = 1 / se**2
    mean = float(np.sum(w * R) / np.sum(w))
    assert "summary: 3 of 3 files combined" in p.stdout and "do NOT agree" in p.stdout
    chi2 = float(np.sum(w * (R - mean) ** 2))
    assert f"({chi2:.4g} on 2)" in p.stdout
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_numeric_unix_stamps_get_the_same_epoch_and_iso_start(tmp_path):
    files = day_files(tmp_path, shifts=(0.0,), stamps="unix")
    out = tmp_path / "r.json"
    assert run(*files, "--units", "arcsec", "--period", 420, "--json", out).returncode == 0
    d = json.loads(out.read_text())
    assert d["epoch"] == 1765782000.0 and d["start"] == "2025-12-15T07:00:00.000+00:00" and d["clock"] == "unix"


def test_a_batch_prints_each_warning(tmp_path):
    rows = sample_rows()
    short = write(tmp_path, "time,angle\n" + "".join(f"{x},{y}\n" for x, y in rows[:700]), "short.csv")
    p = run(short, sample.sample_path(), "--units", "arcsec", "--method", "transit")
    warned = [line for line in p.stdout.splitlines() if "WARNING:" in line]
    assert len(warned) >= 2 and any("too few parts" in w for w in warned) and "warning(s)" not in p.stdout


def test_the_report_is_in_the_output_units_noise_sd_included(tmp_path):
    out = tmp_path / "r.json"
    p = run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--output-units", "deg", "--json", out)
    assert p.returncode == 0, p.stderr
    assert "''" not in p.stdout and "arcsec" not in p.stdout.replace("angles in arcsec", "")
    sd = float(re.search(r"^noise model\s+white, sd (\S+) deg$", p.stdout, re.M).group(1))
    assert sd == pytest.approx(1.98 / 3600, rel=0.01)
    d = json.loads(out.read_text())
    assert d["units"] == "deg" and d["R"] == pytest.approx(60.0 / 3600, abs=3 * d["standard_error"] + 1e-5)


@pytest.mark.parametrize("unit", ["rad", "deg", "arcsec"])
def test_the_printed_R_is_within_a_tenth_of_its_standard_error(tmp_path, unit):
    out = tmp_path / "r.json"
    p = run(sample.sample_path(), "--period", 420, "--units", "arcsec", "--output-units", unit, "--json", out)
    d = json.loads(out.read_text())
    shown = float(re.search(rf"^R\s+(\S+) {unit}$", p.stdout, re.M).group(1))
    assert abs(shown - d["R"]) <= d["standard_error"] / 10


def test_the_period_is_taken_from_the_record_and_a_told_one_checked(tmp_path):
    out = tmp_path / "r.json"
    p = run(sample.sample_path(), "--units", "arcsec", "--json", out)
    assert p.returncode == 0, p.stderr
    assert "no --period given: the period was taken from the record's zero crossings, about 42" in p.stdout
    assert abs(json.loads(out.read_text())["R"] - 60) < 0.5
    p = run(sample.sample_path(), "--units", "arcsec", "--period", 419, "--period-uncertainty", 0.5)
    assert "differs from the told 419 +/- 0.5 s by +1.02 s" in p.stdout
    p = run(sample.sample_path(), "--units", "arcsec", "--period", 420, "--period-uncertainty", 0.5)
    assert "differs from the told" not in p.stdout
    assert "--period-uncertainty" in run(sample.sample_path(), "--period-uncertainty", 1).stderr


@pytest.mark.parametrize("factor, time_units, hint", [(1 / 60, None, "--time-units min"), (1000, None, "--time-units ms")])
def test_a_time_column_in_other_units_gets_the_option_that_reads_it(tmp_path, factor, time_units, hint):
    rows = sample_rows()
    path = write(tmp_path, "time,angle\n" + "".join(f"{x * factor:.8g},{y}\n" for x, y in rows))
    p = run(path, "--period", 420, "--units", "arcsec")
    assert p.returncode == 2 and hint in p.stderr, p.stderr
    unit = "min" if factor < 1 else "ms"
    assert run(path, "--period", 420, "--units", "arcsec", "--time-units", unit).returncode == 0


def test_untidy_files_through_the_cli(tmp_path):
    rows = sample_rows()
    lines = [f"{x:g};{y:.4f};{'OK' if k % 50 else 'ERR'}".replace(".", ",") for k, (x, y) in enumerate(rows)]
    lines[10] = "oops"
    lines[20] = lines[19]       # a logger's duplicated row
    path = write(tmp_path, "Logger X\n" + "\n".join(lines) + "\n")
    p = run(path, "--period", 420, "--units", "arcsec")
    assert p.returncode == 2
    p = run(path, "--period", 420, "--units", "arcsec", "--skip-rows", 1, "--no-header", "--skip-bad-rows",
            "--time-column", 1, "--angle-column", 2,
            "--valid-column", 3, "--valid-value", "OK")
    assert p.returncode == 0, p.stderr
    assert re.search(r"2 bad row\(s\) skipped \(--skip-bad-rows\), with a wrong number of fields: line 12; a time "
                     r"stamp that repeats or goes back: line 22", p.stdout), p.stdout
    assert "row(s) dropped by the status filter '3' == 'OK'" in p.stdout
    clock = write(tmp_path, "time,angle\n" + "".join(f"{6 + int(x) // 3600:02d}:{int(x) % 3600 // 60:02d}:{x % 60:06.3f},{y}\n"
                                                     for x, y in rows), "clock.csv")
    assert "--date" in run(clock, "--period", 420).stderr
    out = tmp_path / "c.json"
    assert run(clock, "--period", 420, "--units", "arcsec", "--date", "2025-12-15", "--json", out).returncode == 0
    assert json.loads(out.read_text())["start"] == "2025-12-15T06:00:00.000+00:00"
    bad = write(tmp_path, "time;angle\n0;1\n1;2\n2;3\n3;4\n", "semi.csv")
    assert "--delimiter ';'" in run(bad, "--period", 420, "--delimiter", ",").stderr


def test_a_batch_warm_started_from_the_previous_file_finds_each_files_own_minimum(tmp_path):
    """The batch starts each joint fit from the previous file's; the answer is the one a call of its own gives."""
    files = day_files(tmp_path, shifts=(0.0, 0.5, -0.7))
    batch = tmp_path / "all.json"
    assert run(*files, "--units", "arcsec", "--period", 420, "--json", batch).returncode == 0
    together = json.loads(batch.read_text())
    for path, d in zip(files, together):
        alone = tmp_path / "one.json"
        assert run(path, "--units", "arcsec", "--period", 420, "--json", alone).returncode == 0
        e = json.loads(alone.read_text())
        assert abs(d["R"] - e["R"]) < 1e-3 * e["standard_error"], (path, d["R"], e["R"])
        assert d["noise_model"] == e["noise_model"]
