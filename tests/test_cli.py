"""Tests for the command-line tool (python -m gyrograv) and the shipped sample recording."""

import json
import subprocess
import sys

import numpy as np
import pytest

from gyrograv import cli, sample


def run(*args):
    """The tool in this process (the import is paid once for the whole file), as a subprocess would see it."""
    import contextlib
    import io
    import types

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main([str(a) for a in args])
        except SystemExit as exc:  # argparse: --help, --version, bad options
            code = exc.code if isinstance(exc.code, int) else 2
    return types.SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


def run_subprocess(*args):
    return subprocess.run([sys.executable, "-m", "gyrograv", *map(str, args)], capture_output=True, text=True)


def test_sample_files_are_what_the_code_generates():
    csv_text, json_text = sample.make_sample()
    assert sample.sample_path().read_text() == csv_text
    assert sample.sample_parameters() == json.loads(json_text)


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


def test_version_and_python_dash_m():
    p = run_subprocess("--version")
    assert p.returncode == 0 and p.stdout.startswith("gyrograv ")
    p = run_subprocess(sample.sample_path(), "--period", 420, "--units", "arcsec")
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
        ("t,angle\n0,1\n1,2\n2,3\n3,4\n", [], "no column 'time'"),
        ("time,angle\n0,1\n1,x\n2,3\n3,4\n", [], "line 3: 'angle' is not a number"),
        ("time,angle\n0,1\n1,nan\n2,3\n3,4\n", [], "must be finite"),
        ("time,angle\n0,1\n2,2\n1,3\n3,4\n", [], "line 4: the time stamp 1 goes back from 2 on line 3"),
        ("time,angle\n0,1\n1,2\n1,3\n4,4\n", [], "line 4: the time stamp 1 repeats 1"),
        ("time,angle\n0,1\n1,2\n", [], "at least 3"),
        ("time,angle\n", [], "no data rows"),
        ("time,angle\n0,1\n1,2\n2,3\n3,4\n", ["--period", "-5"], "--period must be a positive"),
        ("time,angle\n0,1\n1,2\n2,3\n3,4\n", ["--method", "lsq"], "--period .* is required"),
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
