"""Cost measurements: what each estimator costs per record, against the floor and the obvious alternatives.

Speed goals live here and in ``tests/benchmarks`` (``make bench``), never in timed tests: the
numbers depend on the machine and on what else it is doing, so nothing asserts on them.
Chapter 6 of the book runs a small version of the same measurements while it is built.

Every function returns plain data (lists of dicts, seconds per record) so that the table and
the figures are made from what was measured. The reference points:

- **floor**: ``psi.sum(axis=1)``, reading every sample once. No estimator that uses every
  sample can be cheaper than that, so the batched LSQ is judged by its ratio to it;
- **lstsq loop**: a Python loop over :func:`numpy.linalg.lstsq` with the design matrix built
  once (the obvious way to fit many records);
- **curve_fit**: :func:`scipy.optimize.curve_fit` per record on the same model (the obvious
  way to fit a nonlinear model);
- **filterpy**: the per-record filterpy loop, against the vectorised Kalman filter.

Alongside each cost it records how far the fast path's answers are from the reference's, so
that a speed-up is never bought with a different result.
"""

from __future__ import annotations

import os
import math
import time
import tracemalloc

import numpy as np

from gyrograv.model.motion import sample_times, signal

__all__ = [
    "best_time",
    "interleaved_best",
    "timed_best",
    "lsq_costs",
    "lsq_batch_scaling",
    "kalman_costs",
    "joint_costs",
    "stamped_costs",
    "lsq_extra_memory",
    "format_table",
    "report",
]

_OMEGA = 2 * np.pi / 420.0  # the nominal scenario's precession frequency, dt = 1 s
_MAX_BATCH_SAMPLES = 8_000_000  # 64 MB of float64: far beyond the caches, well within memory
_DT = 1.0


def best_time(f, *, repeat: int = 5, min_seconds: float = 0.02) -> float:
    """Seconds per call of ``f()``: the best of ``repeat`` timings, each looping until >= min_seconds.

    The best (not the mean) is the usual estimate of a cost on a machine doing other things:
    interference only ever adds time.
    """
    loops = 1
    while True:
        start = time.perf_counter()
        for _ in range(loops):
            f()
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds or loops >= 1 << 20:
            break
        loops *= 2
    best = elapsed / loops
    for _ in range(repeat - 1):
        start = time.perf_counter()
        for _ in range(loops):
            f()
        best = min(best, (time.perf_counter() - start) / loops)
    return best


def _timed_once(f):
    """(seconds, value) of one call ``f()``: for a run too slow to repeat, whose value is also needed."""
    start = time.perf_counter()
    value = f()
    return time.perf_counter() - start, value


def timed_best(f, *, repeat: int = 2) -> tuple:
    """(seconds, value): the best of ``repeat`` timed calls of ``f()``, and the value of the first.

    For a call too slow to loop (best_time with ``min_seconds=0``) whose answer is also needed: the run
    that gives the answer is one of the timed ones, instead of a run of its own before them.
    """
    start = time.perf_counter()
    value = f()
    best = time.perf_counter() - start
    for _ in range(repeat - 1):
        start = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - start)
    return best, value


def _joint_by_curve_fit(r, t, dt, omega):
    """The joint model (R, Ac, As, omega, xi) of one record by scipy's curve_fit, started from the LSQ
    state at ``omega``: the alternative a user would pick, against which the joint fits are timed."""
    from scipy.optimize import curve_fit

    from gyrograv.estimators.lsq import fit_lsq

    def model(t, R, Ac, As, w, xi):
        return signal(t, R, Ac, As, w, xi)

    start = fit_lsq(r, dt, omega)
    return curve_fit(model, t, r, p0=(start.R, start.Ac, start.As, omega, 0.0))[0]


def _records(m: int, n: int, seed: int) -> np.ndarray:
    """m records of model (4) plus noise (the estimators' cost does not depend on the values)."""
    from gyrograv.estimators.lsq import regressors

    s, c = regressors(n, _OMEGA * _DT)
    clean = 1e-4 + 0.02 * s + 0.01 * c
    return clean + np.random.default_rng(seed).normal(0.0, 1e-5, size=(m, n))


def interleaved_best(functions: dict, *, rounds: int = 25, min_seconds: float = 0.005) -> dict:
    """Seconds per call of each of ``functions`` (name -> f), timed in turn within each of ``rounds``
    rounds, the minimum over the rounds for each.

    For a ratio of two costs on a machine whose memory bandwidth is shared and noisy: timed
    one after the other, each f meets the same interference in every round, where timed in two
    separate runs one of them may get a quiet minute and the other not. Each timing loops f
    until it takes ``min_seconds``.
    """
    loops = {}
    for name, f in functions.items():
        count = 1
        while True:
            start = time.perf_counter()
            for _ in range(count):
                f()
            if time.perf_counter() - start >= min_seconds or count >= 1 << 20:
                break
            count *= 2
        loops[name] = count
    best = dict.fromkeys(functions, math.inf)
    for _ in range(rounds):
        for name, f in functions.items():
            start = time.perf_counter()
            for _ in range(loops[name]):
                f()
            best[name] = min(best[name], (time.perf_counter() - start) / loops[name])
    return best


def lsq_costs(n_values=(100, 300, 1000, 3000, 10000), *, records: int = 1000, loop_records: int = 100,
              curve_fit_records: int = 20, rounds: int = 25, seed: int = 0) -> list:
    """Seconds per record of the batched LSQ, the floor, the lstsq loop and curve_fit, for each n.

    The batch holds ``records`` records (fewer for long records: at most 64 MB of samples, which
    is far beyond any cache, so the floor is the memory's); the loops run on the first ``loop_records`` and
    ``curve_fit_records`` of them (their cost per record does not depend on the batch). The floor
    and the batched LSQ are timed in turn in each of ``rounds`` rounds (:func:`interleaved_best`).
    Each row also holds the largest difference in R between the batched LSQ and the loops' answers,
    relative to the largest |R|.
    """
    from scipy.optimize import curve_fit

    from gyrograv.estimators.lsq import design_matrix, fit_lsq

    rows = []
    for n in n_values:
        m = min(records, max(8, _MAX_BATCH_SAMPLES // n))  # at most ~64 MB of samples per batch
        psi = _records(m, n, seed)
        H = design_matrix(n, _OMEGA * _DT)
        t = sample_times(n, _DT)
        fit_lsq(psi[:1], _DT, _OMEGA)  # build the cached operator once: its cost is per (n, omega), not per record

        def model(t, R, Ac, As):
            return signal(t, R, Ac, As, _OMEGA)

        loop = psi[:loop_records]
        few = psi[:curve_fit_records]
        batch_R = fit_lsq(psi, _DT, _OMEGA).R
        lstsq_R = np.array([np.linalg.lstsq(H, r, rcond=None)[0][0] for r in loop])
        cf_R = np.array([curve_fit(model, t, r, p0=(0.0, 0.01, 0.01))[0][0] for r in few])
        scale = np.max(np.abs(batch_R))
        paired = interleaved_best({"floor": lambda: psi.sum(axis=1), "LSQ batch": lambda: fit_lsq(psi, _DT, _OMEGA)},
                                  rounds=rounds)
        rows.append({
            "n": n,
            "records": m,
            "floor": paired["floor"] / m,
            "LSQ batch": paired["LSQ batch"] / m,
            "lstsq loop": best_time(lambda: [np.linalg.lstsq(H, r, rcond=None) for r in loop], repeat=3) / len(loop),
            "curve_fit": best_time(lambda: [curve_fit(model, t, r, p0=(0.0, 0.01, 0.01)) for r in few], repeat=2) / len(few),
            "lstsq difference": float(np.max(np.abs(batch_R[:loop_records] - lstsq_R)) / scale),
            "curve_fit difference": float(np.max(np.abs(batch_R[:curve_fit_records] - cf_R)) / scale),
        })
    return rows


def lsq_batch_scaling(m_values=(1, 10, 100, 1000, 10000), *, n: int = 1000, rounds: int = 25, seed: int = 0) -> list:
    """Seconds per batch of the batched LSQ and of the floor as the number of records m grows (the two
    timed in turn in each of ``rounds`` rounds, :func:`interleaved_best`)."""
    from gyrograv.estimators.lsq import fit_lsq

    rows = []
    for m in m_values:
        psi = _records(m, n, seed)
        fit_lsq(psi, _DT, _OMEGA)
        paired = interleaved_best({"floor": lambda: psi.sum(axis=1), "LSQ batch": lambda: fit_lsq(psi, _DT, _OMEGA)},
                                  rounds=rounds)
        rows.append({"m": m, "n": n, **paired})
    return rows


def lsq_extra_memory(m: int = 2000, n: int = 2000, seed: int = 0) -> dict:
    """Bytes that fit_lsq allocates beyond its input, for a float64 batch of m x n (tracemalloc peak).

    The data are read in place, never copied: the extra memory is the (m, 4) product and the
    (m,)-sized fields of the result, a few dozen bytes per record whatever n is.
    """
    from gyrograv.estimators.lsq import fit_lsq

    psi = _records(m, n, seed)
    fit_lsq(psi, _DT, _OMEGA)  # the cached operator is not counted: it is per (n, omega)
    tracemalloc.start()
    try:
        fit_lsq(psi, _DT, _OMEGA)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return {"m": m, "n": n, "data bytes": psi.nbytes, "extra bytes": peak, "extra bytes per record": peak / m}


def kalman_costs(n_values=(420, 1260, 2520), *, records: int = 200, filterpy_records: int = 10,
                 ukf: bool = True, ukf_filterpy_records: int = 3, seed: int = 5) -> list:
    """Seconds per record of the vectorised Kalman filters against filterpy's per-record loop, for each n.

    The static filter (the paper's) and, with ``ukf``, the unscented one. Each row also holds
    the largest difference of the two engines' final states relative to the largest |state|: the
    same filter in two implementations, so it must be at rounding level (the UKF's R is held to
    less, see chapter 4). The states after the first two or three samples, fitted to almost
    nothing, differ by more (1e-9 relative); the difference decays to rounding within a few
    dozen samples.
    """
    from gyrograv.estimators.kalman import fit_kalman

    sd = 1e-5
    rows = []
    for n in n_values:
        psi = _records(records, n, seed)
        few, fewer = psi[:filterpy_records], psi[:ukf_filterpy_records]
        # each record's filter is its own (the batch only runs them side by side), so the timed run over
        # the batch gives the states of the records that filterpy's loop runs on
        seconds_fast, fast = timed_best(lambda: fit_kalman(psi, _DT, _OMEGA, noise_sd=sd).state, repeat=3)
        fast = fast[:filterpy_records]
        # filterpy's loop is timed on the same runs whose final states are compared: it is the slow
        # part of this benchmark, and a second run would only repeat it
        seconds, slow = _timed_once(lambda: np.stack([fit_kalman(r, _DT, _OMEGA, noise_sd=sd, engine="filterpy").state
                                                      for r in few]))
        row = {
            "n": n,
            "floor": best_time(lambda: psi.sum(axis=1)) / records,
            "KF vectorised": seconds_fast / records,
            "KF filterpy loop": seconds / len(few),
            "KF difference": float(np.max(np.abs(fast - slow)) / np.max(np.abs(slow))),
        }
        if ukf:
            options = dict(noise_sd=sd, variant="ukf")
            seconds_fast, fast = timed_best(lambda: fit_kalman(psi, _DT, _OMEGA, **options).state, repeat=2)
            fast = fast[:ukf_filterpy_records]
            seconds, slow = _timed_once(lambda: np.stack([fit_kalman(r, _DT, _OMEGA, engine="filterpy", **options).state
                                                          for r in fewer]))
            row.update({
                "UKF vectorised": seconds_fast / records,
                "UKF filterpy loop": seconds / len(fewer),
                "UKF R difference": float(np.max(np.abs(fast[:, 0] - slow[:, 0])) / np.max(np.abs(slow[:, 0]))),
            })
        rows.append(row)
    return rows


def joint_costs(periods=(1.5, 3.0, 6.0), *, records: int = 30, seed: int = 3) -> list:
    """Seconds per record of the joint estimator (omega, xi): cold (fit_joint per record), batched (fit_joint_batch) and curve_fit.

    Records are the nominal scenario (every error source, 2'' noise). curve_fit fits the same
    five-parameter model psi = R + e^{-xi t}(Ac sin omega t + As cos omega t) from the LSQ state
    and the told frequency; the row holds the largest |R| difference of each route from the
    cold fits and how many curve_fit runs ended elsewhere (more than 1e-3 of a standard error
    away).
    """

    from gyrograv.estimators.joint import fit_joint, fit_joint_batch
    from gyrograv.model.scenario import NOMINAL as sc

    rows = []
    for P in periods:
        t, clean, omega = sc.simulate_record(P)
        psi = clean + np.random.default_rng(seed).normal(0.0, sc.noise_sd, size=(records, t.size))
        dt = sc.sampling_step

        def by_curve_fit(r):
            return _joint_by_curve_fit(r, t, dt, omega)

        def cold_fits():
            return [fit_joint(r, dt, omega) for r in psi]

        seconds_cold, cold = timed_best(cold_fits)
        seconds_batch, warm = timed_best(lambda: fit_joint_batch(psi, dt, omega))
        seconds_cf, cf = timed_best(lambda: [by_curve_fit(r) for r in psi])
        se = np.array([f.standard_errors["R"] for f in cold])
        cold_R = np.array([f.R for f in cold])
        rows.append({
            "periods": P,
            "n": t.size,
            "joint cold": seconds_cold / records,
            "joint batch": seconds_batch / records,
            "curve_fit": seconds_cf / records,
            "batch difference / se": float(np.max(np.abs(np.array([f.R for f in warm]) - cold_R) / se)),
            "curve_fit elsewhere": int(np.sum(np.abs(np.array([p[0] for p in cf]) - cold_R) > 1e-3 * se)),
        })
    return rows


def linearised_costs(records: int = 1000, *, periods: float = 3.0, compare: int = 40, seed: int = 4) -> dict:
    """Seconds per record of the linearised batch joint fit (:func:`gyrograv.joint.fit_joint_linearised`)
    on ``records`` nominal records, against curve_fit and fit_joint per record (timed on ``compare``
    of them), and the largest difference from fit_joint in standard errors over those."""

    from gyrograv.estimators.joint import fit_joint, fit_joint_linearised
    from gyrograv.model.scenario import NOMINAL as sc

    t, clean, omega = sc.simulate_record(periods)
    psi = clean + np.random.default_rng(seed).normal(0.0, sc.noise_sd, size=(records, t.size))
    dt = sc.sampling_step

    def by_curve_fit(r):
        return _joint_by_curve_fit(r, t, dt, omega)

    some = psi[:compare]
    seconds_batch, batch = timed_best(lambda: fit_joint_linearised(psi, dt, omega), repeat=3)
    seconds_cold, cold = timed_best(lambda: [fit_joint(r, dt, omega) for r in some])
    diff = max(abs(batch.R[i] - f.R) / f.standard_errors["R"] for i, f in enumerate(cold))
    return {"records": records, "n": t.size,
            "linearised batch": seconds_batch / records,
            "curve_fit": best_time(lambda: [by_curve_fit(r) for r in some], repeat=2, min_seconds=0.0) / compare,
            "joint cold": seconds_cold / compare,
            "linearised share": float(batch.linearised.mean()), "difference / se": float(diff)}


def stamped_costs(periods: float = 3.5, *, records: int = 20, seed: int = 5) -> dict:
    """Seconds per record of each route on a uniform grid (``dt``) and on logged stamps (``t``, 2 ms jitter).

    Routes: ``fit_lsq`` on a batch sharing one grid (one linear map either way); ``fit_lsq`` on
    single records, each with its own stamps (the stamped map is built for every record, while
    the uniform one is memoised); ``fit_joint`` per record; ``fit_recording`` (the whole route:
    spikes, noise model, both signal models) per record; and ``fit_recording`` on coloured
    (AR(1)) noise, where the noise models cost most. Also the largest difference in R between
    the two grids' answers, in standard errors of the joint fit.
    """
    from gyrograv.studies import departures
    from gyrograv.estimators.joint import fit_joint
    from gyrograv.estimators.lsq import fit_lsq
    from gyrograv.recordings.recording import fit_recording
    from gyrograv.model.scenario import NOMINAL as sc

    t, psi, period, _ = departures.recordings("white", records, seed=seed, periods=periods)
    rng = np.random.default_rng(seed)
    stamps = t + rng.uniform(-2e-3, 2e-3, size=t.size)
    omega = 2 * np.pi / period
    out = {"n": t.size, "records": records}

    def per_record(f):
        return best_time(f, repeat=3, min_seconds=0.0) / records

    out["lsq batch, dt"] = per_record(lambda: fit_lsq(psi, sc.sampling_step, omega))
    out["lsq batch, t"] = per_record(lambda: fit_lsq(psi, omega=omega, t=stamps))
    out["lsq single, dt"] = per_record(lambda: [fit_lsq(r, sc.sampling_step, omega) for r in psi])
    out["lsq single, t"] = per_record(lambda: [fit_lsq(r, omega=omega, t=stamps + 1e-9 * i) for i, r in enumerate(psi)])
    out["joint, dt"] = per_record(lambda: [fit_joint(r, sc.sampling_step, omega) for r in psi])
    out["joint, t"] = per_record(lambda: [fit_joint(r, omega_guess=omega, t=stamps) for r in psi])
    out["recording, dt"] = per_record(lambda: [fit_recording(r, dt=sc.sampling_step, period=period) for r in psi])
    out["recording, t"] = per_record(lambda: [fit_recording(r, stamps, period=period) for r in psi])
    out["recording, no spike search"] = per_record(lambda: [fit_recording(r, stamps, period=period, reject_spikes=False)
                                                            for r in psi])
    out["recording, white noise only"] = per_record(lambda: [fit_recording(r, stamps, period=period, noise="white")
                                                             for r in psi])
    tc, psic, _, _ = departures.recordings("coloured", records, seed=seed, periods=periods)
    out["recording, coloured"] = per_record(lambda: [fit_recording(r, tc, period=period) for r in psic])
    a = [fit_joint(r, sc.sampling_step, omega) for r in psi]
    b = [fit_joint(r, omega_guess=omega, t=t) for r in psi]
    out["joint dt vs t difference / se"] = float(max(abs(x.R - y.R) / x.standard_errors["R"] for x, y in zip(a, b)))
    return out


def cli_batch_costs(files: int = 200, *, separate: int = 10, method: str = "joint") -> dict:
    """Seconds per file of the command-line tool: ``files`` files in one call against separate calls.

    Writes ``files`` copies of the shipped sample (1471 samples each) to a temporary folder, runs
    ``python -m gyrograv`` once on all of them, and ``separate`` times on one file each (the
    separate calls are timed on fewer files: each costs the same start-up, so their mean per file
    is what 200 separate calls would cost per file). The ratio is what a user gains by passing a
    day's files to one call: the start-up (Python, numpy, scipy, pandas) is paid once.
    """
    import shutil
    import subprocess
    import sys
    import tempfile

    from gyrograv.sample import sample_path

    folder = tempfile.mkdtemp(prefix="gyrograv-bench-")
    try:
        paths = []
        for k in range(files):
            paths.append(os.path.join(folder, f"rec{k:04d}.csv"))
            shutil.copyfile(sample_path(), paths[-1])
        base = [sys.executable, "-m", "gyrograv", "--period", "420", "--units", "arcsec", "--method", method]
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")

        def run(args):
            start = time.perf_counter()
            subprocess.run(base + args, check=True, capture_output=True, env=env)
            return time.perf_counter() - start

        batch = run(paths)
        one = [run([p]) for p in paths[:separate]]
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return {"files": files, "method": method, "one call, per file": batch / files,
            "separate calls, per file": float(np.mean(one)), "separate calls, min": float(np.min(one))}


def cli_day_costs(files: int = 50, *, separate: int = 5) -> dict:
    """A day of ``files`` files: one call with ``--table``, ``--summary`` and ``--summary-plot`` against separate calls.

    The files are the shipped sample with its angles perturbed by seeded white noise of 1'' and
    its R moved by up to +/-0.2'' (distinct records of one instrument), stamped in ISO 8601 half
    an hour apart, and fitted without ``--period`` (taken from each record). The one call writes
    the table, prints the summary and draws the summary plot. The separate calls are what a user
    without the batch would run: one call per file (``--json``), timed on ``separate`` files and
    scaled to ``files`` (each costs the same start-up and fit); the summary and its plot, which
    no single-file call gives, are not added to them, so the ratio is a lower bound. Both wall
    and CPU seconds (of the child processes, which a loaded machine disturbs less) are reported.
    """
    import resource
    import shutil
    import subprocess
    import sys
    import tempfile

    from gyrograv.sample import sample_path

    rows = np.loadtxt(sample_path(), delimiter=",", skiprows=1)
    rng = np.random.default_rng(26)
    folder = tempfile.mkdtemp(prefix="gyrograv-day-")
    try:
        paths = []
        for k in range(files):
            stamps = (np.datetime64("2025-12-15T06:00:00", "ms") + np.timedelta64(1800 * k, "s")
                      + (rows[:, 0] * 1000).astype("timedelta64[ms]")).astype(str)
            angles = rows[:, 1] + rng.uniform(-0.2, 0.2) + rng.normal(0.0, 1.0, rows.shape[0])
            paths.append(os.path.join(folder, f"day{k:03d}.csv"))
            with open(paths[-1], "w") as fh:
                fh.write("time,angle\n" + "".join(f"{a},{y:.4f}\n" for a, y in zip(stamps, angles)))
        base = [sys.executable, "-m", "gyrograv", "--units", "arcsec"]
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")

        def run(args):
            cpu = resource.getrusage(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            subprocess.run(base + args, check=True, capture_output=True, env=env)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            return (time.perf_counter() - start,
                    (after.ru_utime - cpu.ru_utime) + (after.ru_stime - cpu.ru_stime))

        one = run(paths + ["--table", os.path.join(folder, "day.csv"), "--summary",
                           "--summary-plot", os.path.join(folder, "day.png")])
        each = [run([p, "--json", os.path.join(folder, f"one{k}.json")]) for k, p in enumerate(paths[:separate])]
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return {"files": files, "one call": one[0], "one call, cpu": one[1],
            "separate calls": files * float(np.mean([w for w, _ in each])),
            "separate calls, cpu": files * float(np.mean([c for _, c in each]))}


def format_table(rows: list, key: str, costs: list, *, ratios: dict | None = None, others: list = ()) -> str:
    """A plain-text table: ``key`` (n, m or periods), ``costs`` in microseconds, ``ratios`` and ``others`` as measured.

    ``ratios`` maps a heading to (numerator cost, denominator cost); ``others`` are keys shown
    as numbers (the differences between routes).
    """
    ratios = ratios or {}
    head = [key] + list(costs) + list(ratios) + list(others)
    width = max(14, *(len(h) for h in head))
    lines = ["  ".join(f"{h:>{width}}" for h in head)]
    for row in rows:
        cells = [f"{row[key]:>{width}g}"]
        cells += [f"{row[c] * 1e6:>{width - 3}.2f} us" for c in costs]
        cells += [f"{row[a] / row[b]:>{width - 1}.1f}x" for a, b in ratios.values()]
        cells += [f"{row[o]:>{width}.1e}" if isinstance(row[o], float) else f"{row[o]!s:>{width}}" for o in others]
        lines.append("  ".join(cells))
    return "\n".join(lines)


def _goal(value: float, goal: str) -> str:
    """'goal <= 2: met' or 'goal <= 2: missed on this run' for a goal written as '<= x' or '>= x'."""
    if not goal:
        return ""
    op, bound = goal.split()
    met = value <= float(bound) if op == "<=" else value >= float(bound)
    return f"goal {goal}: {'met' if met else 'missed on this run'}"


def report(results: dict) -> str:
    """The measured ratios (against the goals), then one table per estimator: what ``make bench`` prints.

    ``results`` has the keys "lsq", "lsq_m", "memory", "kalman", "joint" and "stamped": the outputs
    of :func:`lsq_costs`, :func:`lsq_batch_scaling`, :func:`lsq_extra_memory`, :func:`kalman_costs`,
    :func:`joint_costs` and :func:`stamped_costs`.
    """
    lsq = {row["n"]: row for row in results["lsq"]}
    at = lsq.get(2000) or lsq[max(lsq)]
    big = [row for row in results["lsq"] if 1000 <= row["n"] <= 30000] or [row for row in results["lsq"] if row["n"] >= 1000]
    huge = [row for row in results["lsq"] if row["n"] > 30000]
    kf = results["kalman"]
    joint = results["joint"]
    ratios = [
        (f"batched LSQ / floor (interleaved), worst over {big[0]['n']} <= n <= {big[-1]['n']}",
         max(r["LSQ batch"] / r["floor"] for r in big), "<= 1.5"),
        *[(f"batched LSQ / floor (interleaved) at n = {r['n']} (BLAS packing; no goal)", r["LSQ batch"] / r["floor"], "")
          for r in huge],
        (f"lstsq loop / batched LSQ at n = {at['n']}", at["lstsq loop"] / at["LSQ batch"], ">= 20"),
        (f"curve_fit / batched LSQ at n = {at['n']}", at["curve_fit"] / at["LSQ batch"], ""),
        ("filterpy loop / vectorised KF, worst over n", min(r["KF filterpy loop"] / r["KF vectorised"] for r in kf), ">= 30"),
        ("filterpy loop / vectorised UKF, worst over n", min(r["UKF filterpy loop"] / r["UKF vectorised"] for r in kf), ""),
        ("vectorised KF / floor, worst over n", max(r["KF vectorised"] / r["floor"] for r in kf), ""),
        ("cold / batched joint, worst over T_C", min(r["joint cold"] / r["joint batch"] for r in joint), ""),
        ("curve_fit / batched joint, worst over T_C", min(r["curve_fit"] / r["joint batch"] for r in joint), ""),
    ]
    st = results.get("stamped")
    if st:
        ratios += [
            ("stamps / uniform, LSQ batch on one grid", st["lsq batch, t"] / st["lsq batch, dt"], "<= 3"),
            ("stamps / uniform, LSQ single records (no memo)", st["lsq single, t"] / st["lsq single, dt"], "<= 3"),
            ("stamps / uniform, joint fit per record", st["joint, t"] / st["joint, dt"], "<= 3"),
            ("stamps / uniform, fit_recording per record", st["recording, t"] / st["recording, dt"], "<= 3"),
            ("fit_recording, coloured / white noise", st["recording, coloured"] / st["recording, dt"], ""),
            ("fit_recording: the spike search's share (with / without)", st["recording, t"] / st["recording, no spike search"], ""),
            ("fit_recording: the noise-model search's share (auto / white)", st["recording, t"] / st["recording, white noise only"], ""),
        ]
    lin = results.get("linearised")
    if lin:
        ratios += [(f"curve_fit / linearised batch joint, {lin['records']} records", lin["curve_fit"] / lin["linearised batch"],
                    ">= 100"),
                   ("per-record joint / linearised batch joint", lin["joint cold"] / lin["linearised batch"], "")]
    cli = results.get("cli")
    if cli:
        ratios.append((f"CLI: {cli['files']} separate calls / one call ({cli['method']})",
                       cli["separate calls, per file"] / cli["one call, per file"], ">= 10"))
    day = results.get("day")
    if day:
        ratios += [(f"CLI day: {day['files']} separate calls / one call with --table --summary --summary-plot (wall)",
                    day["separate calls"] / day["one call"], ">= 10"),
                   ("CLI day: the same, CPU seconds", day["separate calls, cpu"] / day["one call, cpu"], ">= 10")]
    width = max(len(r[0]) for r in ratios)
    out = ["MEASURED RATIOS (best of repeats; > 1 means the first is slower)",
           *(f"  {name:<{width}}  {value:9.1f}x   {_goal(value, goal)}" for name, value, goal in ratios),
           f"  largest relative difference in R, batched LSQ vs lstsq loop: {max(r['lstsq difference'] for r in results['lsq']):.1e}, "
           f"vs curve_fit: {max(r['curve_fit difference'] for r in results['lsq']):.1e}",
           f"  largest relative difference, vectorised KF vs filterpy (final states): {max(r['KF difference'] for r in kf):.1e}",
           *([f"  per record on {st['n']} samples: fit_recording {st['recording, dt'] * 1e3:.1f} ms (white), "
              f"{st['recording, coloured'] * 1e3:.1f} ms (AR(1) noise), on stamps {st['recording, t'] * 1e3:.1f} ms, "
              f"{st['recording, no spike search'] * 1e3:.1f} ms without the spike search, "
              f"{st['recording, white noise only'] * 1e3:.1f} ms with white noise only; joint fit on dt and on the same uniform t differ by "
              f"{st['joint dt vs t difference / se']:.1e} SE"] if st else []),
           *([f"  linearised batch joint fit: {lin['linearised batch'] * 1e6:.1f} us a record, "
              f"{lin['linearised share']:.1%} of records answered by the batch step, R within "
              f"{lin['difference / se']:.1e} SE of fit_joint"] if lin else []),
           *([f"  CLI per file: {cli['one call, per file'] * 1e3:.0f} ms in one call of {cli['files']} files, "
              f"{cli['separate calls, per file'] * 1e3:.0f} ms as a call of its own (start-up included)"] if cli else []),
           f"  extra memory of fit_lsq on {results['memory']['m']} x {results['memory']['n']} records: "
           f"{results['memory']['extra bytes per record']:.0f} bytes per record (the data: {8 * results['memory']['n']})",
           "", "LSQ: cost per record against n (batch of records)",
           format_table(results["lsq"], "n", ["floor", "LSQ batch", "lstsq loop", "curve_fit"],
                          ratios={"LSQ/floor": ("LSQ batch", "floor"), "loop/LSQ": ("lstsq loop", "LSQ batch")}),
           "", "LSQ: cost per batch against m (n = 1000)",
           format_table(results["lsq_m"], "m", ["floor", "LSQ batch"], ratios={"LSQ/floor": ("LSQ batch", "floor")}),
           "", "Kalman filters: cost per record against n",
           format_table(kf, "n", ["floor", "KF vectorised", "KF filterpy loop", "UKF vectorised", "UKF filterpy loop"],
                          ratios={"filterpy/KF": ("KF filterpy loop", "KF vectorised"), "filterpy/UKF": ("UKF filterpy loop", "UKF vectorised")},
                          others=["KF difference", "UKF R difference"]),
           "", "Joint estimator (omega, xi), nominal scenario: cost per record against observation time",
           format_table(joint, "periods", ["joint cold", "joint batch", "curve_fit"],
                          ratios={"cold/batch": ("joint cold", "joint batch"), "curve_fit/batch": ("curve_fit", "joint batch")},
                          others=["batch difference / se", "curve_fit elsewhere"])]
    return "\n".join(out)
