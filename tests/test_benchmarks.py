"""The cost measurements run (at toy sizes, so that they cannot rot) and their fast routes give the
reference routes' answers. No timing is asserted: times belong to the machine (see tests/benchmarks)."""

import pytest

from gyrobook import benchmarks as B

_BEST_TIME, _INTERLEAVED_BEST, _TIMED_BEST = B.best_time, B.interleaved_best, B.timed_best


@pytest.fixture(autouse=True)
def one_timing_each(monkeypatch, request):
    """The cost functions below time each route with best_time, interleaved_best and timed_best, which
    repeat a call until it has run for long enough and keep the best of several rounds: what a benchmark
    needs, and CPU-seconds of repetition that prove nothing here. So each route is timed by the same
    three functions, given one loop and one round (no timing is asserted: only that the routes run and
    agree); the three functions themselves, with their repetitions, are tested on their own."""
    if request.function.__name__ in ("test_best_time_is_positive_and_counts_calls",
                                     "test_interleaved_best_times_each_function_in_turn",
                                     "test_timed_best_keeps_the_first_value_and_the_best_time"):
        return
    monkeypatch.setattr(B, "best_time", lambda f, **_: _BEST_TIME(f, repeat=1, min_seconds=0.0))
    monkeypatch.setattr(B, "interleaved_best", lambda functions, **_: _INTERLEAVED_BEST(functions, rounds=1,
                                                                                         min_seconds=0.0))
    monkeypatch.setattr(B, "timed_best", lambda f, **_: _TIMED_BEST(f, repeat=1))


def test_best_time_is_positive_and_counts_calls():
    calls = []
    seconds = B.best_time(lambda: calls.append(1), repeat=3, min_seconds=1e-4)
    assert seconds > 0 and len(calls) >= 3


def test_timed_best_keeps_the_first_value_and_the_best_time():
    calls = []
    seconds, value = B.timed_best(lambda: calls.append(1) or len(calls), repeat=3)
    assert value == 1 and len(calls) == 3 and 0 < seconds < 1


def test_lsq_costs_fast_route_equals_the_loops():
    rows = B.lsq_costs((50, 400), records=20, loop_records=5, curve_fit_records=2)
    assert [r["n"] for r in rows] == [50, 400]
    for r in rows:
        assert all(r[k] > 0 for k in ("floor", "LSQ batch", "lstsq loop", "curve_fit"))
        assert r["lstsq difference"] < 1e-10        # the same least-squares problem, two solvers
        assert r["curve_fit difference"] < 1e-5      # curve_fit stops at its own tolerance (1.5e-8 relative cost)


def test_lsq_batch_scaling_and_memory():
    rows = B.lsq_batch_scaling((1, 8), n=64)
    assert [r["m"] for r in rows] == [1, 8]
    memory = B.lsq_extra_memory(m=200, n=500)
    # the batch is read in place: the extra memory is per record, far below the record itself
    assert memory["extra bytes per record"] < 0.1 * 8 * memory["n"]


def test_kalman_costs_engines_agree():
    (row,) = B.kalman_costs((300,), records=4, filterpy_records=2, ukf_filterpy_records=1)
    assert row["KF difference"] < 1e-12
    assert row["UKF R difference"] < 1e-6


def test_joint_costs_batch_finds_the_cold_minimum():
    (row,) = B.joint_costs((2.0,), records=3)
    assert row["batch difference / se"] < 1e-3
    assert row["curve_fit elsewhere"] == 0


def test_format_table_shows_ratios():
    rows = [{"n": 10, "a": 2e-6, "b": 1e-6, "d": 1e-12}]
    text = B.format_table(rows, "n", ["a", "b"], ratios={"a/b": ("a", "b")}, others=["d"])
    assert "2.00 us" in text and "2.0x" in text and "1.0e-12" in text
    with pytest.raises(KeyError):
        B.format_table(rows, "m", ["a"])


def test_stamped_costs_run_and_the_grids_agree():
    row = B.stamped_costs(records=2)
    assert all(row[k] > 0 for k in row if k.startswith(("lsq", "joint,", "recording")))
    assert row["joint dt vs t difference / se"] < 1e-6   # the same uniform grid given as dt or as t


def _forked_tool(args, *, check=False, capture_output=False, env=None):
    """subprocess.run for ``python -m gyrograv ARGS``, with the tool's main() in a forked child process.

    The two tests below check that the CLI benchmarks run: that they write files the tool takes, give
    it arguments it accepts (an exit status other than 0 raises, as check=True does) and make their
    rows of the times and the child's CPU-seconds. A fresh interpreter for each call (some 1.5
    CPU-seconds of imports, four calls) proves none of that; the forked child is still a child
    process (its CPU-seconds are in RUSAGE_CHILDREN) that runs main() on the same arguments, with its
    output discarded. ``python -m gyrograv`` itself is run as a true subprocess in tests/test_cli.py
    (test_version_and_python_dash_m) and tests/test_cli_outputs.py."""
    import multiprocessing
    import subprocess
    import sys

    assert list(args[:3]) == [sys.executable, "-m", "gyrograv"] and capture_output and env["OPENBLAS_NUM_THREADS"] == "1"

    def child():
        import os

        from gyrograv.cli import command

        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.dup2(null, 2)
        sys.exit(command.main([str(a) for a in args[3:]]))

    process = multiprocessing.get_context("fork").Process(target=child)
    process.start()
    process.join()
    if check and process.exitcode != 0:
        raise subprocess.CalledProcessError(process.exitcode, args)
    return subprocess.CompletedProcess(args, process.exitcode)


@pytest.fixture
def forked_tool(monkeypatch):
    import subprocess

    from gyrograv.cli import command  # noqa: F401  (imported once here, not in each child)

    monkeypatch.setattr(subprocess, "run", _forked_tool)


def test_cli_batch_costs_run(forked_tool):
    row = B.cli_batch_costs(files=1, separate=1)
    assert row["files"] == 1 and row["one call, per file"] > 0 and row["separate calls, per file"] > 0


def test_cli_day_costs_run(forked_tool):
    row = B.cli_day_costs(files=1, separate=1)
    assert row["files"] == 1 and row["one call"] > 0 and row["separate calls, cpu"] > 0


def test_linearised_costs_run_and_agree():
    row = B.linearised_costs(records=20, compare=3)
    assert row["linearised batch"] > 0 and row["curve_fit"] > 0 and row["joint cold"] > 0
    assert row["difference / se"] < 0.01 and row["linearised share"] == 1.0


def test_interleaved_best_times_each_function_in_turn():
    calls = []
    best = B.interleaved_best({"a": lambda: calls.append("a"), "b": lambda: calls.append("b")}, rounds=3, min_seconds=0.0)
    assert set(best) == {"a", "b"} and all(0 < x < 1 for x in best.values())
    timed = calls[2:]   # after one calibrating call each, the rounds alternate a, b
    assert timed == ["a", "b"] * 3


def test_recording_kernels_benchmark_runs_and_its_kernels_agree_with_the_plain_ones():
    """tests/benchmarks/recording_costs.py part 1, each kernel timed once: every fast kernel is timed
    against the plain formulation it replaced, and gives its answer. Log-likelihoods (of order 1e3-1e4 at
    the record's 1471 samples) to 1e-8 absolute: two summation orders of one Gram matrix, whose rounding
    the Cholesky factor multiplies by the scaled design's condition number (about 1e4; the differences
    measured are 1e-11 and below); the projection and the spike fits to 1e-9 relative (measured 1e-11)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent / "benchmarks"))
    try:
        import recording_costs
    finally:
        sys.path.pop(0)
    rows = recording_costs.kernel_costs(repeat=1, min_seconds=1e-4)
    assert len(rows) == 12
    for r in rows:
        assert r["plain"] > 0 and r["fast"] > 0
        assert r["difference"] < (1e-8 if r["kernel"].startswith("REML") else 1e-9), r
