"""What the default route costs: ``.venv/bin/python tests/benchmarks/recording_costs.py [--quick] [--baseline DIR]``.

Prints, with no assertion (the times belong to the machine and the moment; the best of several
repeats is kept, in CPU time of this process on one BLAS thread):

1. the fast kernels against the plain formulations they replace, as a cost ratio and their largest
   difference: the noise likelihood that estimate_noise's searches evaluate (``noise._Likelihood``,
   against the whitening-closure formulation below, :func:`plain_loglikelihood`), the variable
   projection of one record (``joint._single_projection`` against ``joint._batch_projection`` on a
   batch of one), and the spike search's local fits (``spikes._studentized`` against
   :func:`plain_studentized`);
2. :func:`gyrograv.recording.fit_recording` per record on seeded records of every case of chapter 7
   (``departures.CASES`` and ``OUTSIDE_CASES``), warm-started from the case's mean record as
   ``departures.study`` does, and each case's cost over the white case's (issue 21's goal: AR(1)
   noise at most 2x white noise);
3. with ``--baseline DIR`` (a directory holding another version of the package, e.g.
   ``git archive main gyrograv | tar -x -C /tmp/base``), the same per-case costs of that version,
   measured in turn with this one in each round, and the ratio before/after.

``make bench`` runs the main suite (run.py); this one is separate, since part 2 takes a minute.
tests/test_benchmarks.py runs part 1 at toy sizes so that it cannot rot.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
import warnings

import numpy as np


def plain_loglikelihood(residuals, t, model, design=None) -> float:
    """The restricted likelihood as gyrograv.noise computed it before the _Likelihood kernel: the
    model's whitening closure applied to the residuals and the design (stacked), unit-scaled columns,
    numpy's Cholesky and solve. The reference the fast kernel is timed and compared against."""
    from gyrograv import noise

    e = np.asarray(residuals, dtype=float)
    t = np.asarray(t, dtype=float)
    n = e.size
    whiten, log_s = noise._filter(model, t)
    half_logdet = 0.5 * float(np.sum(log_s))
    if design is None:
        w = whiten(e)
        return -0.5 * n * math.log(float(w @ w) / n) - half_logdet
    both = whiten(np.vstack([e, np.asarray(design, dtype=float).T]))
    w, Jw = both[0], both[1:].T
    scale = np.linalg.norm(Jw, axis=0)
    scale[scale == 0] = 1.0
    Js = Jw / scale
    L = np.linalg.cholesky(Js.T @ Js)
    y = np.linalg.solve(L, Js.T @ w)
    rss = max(float(w @ w) - float(y @ y), 1e-300 * float(w @ w))
    p = Jw.shape[1]
    logdet_J = 2.0 * float(np.sum(np.log(np.diag(L)))) + 2.0 * float(np.sum(np.log(scale)))
    return -0.5 * (n - p) * math.log(rss / (n - p)) - half_logdet - 0.5 * logdet_J


def plain_studentized(tau, dy, weights):
    """spikes._studentized as it was: every power tau^r (r <= 2 DEGREE) materialised as one (9, n, K)
    array, einsum sums, and numpy's batched LU solve for the first row of each A^-1."""
    from gyrograv import spikes

    _HANKEL, DEGREE, MAX_VARIANCE_FACTOR = spikes._HANKEL, spikes.DEGREE, spikes.MAX_VARIANCE_FACTOR
    n = weights.shape[0]
    p = DEGREE + 1
    powers = np.empty((2 * DEGREE + 1,) + tau.shape)
    powers[0] = 1.0
    for r in range(1, 2 * DEGREE + 1):
        np.multiply(powers[r - 1], tau, out=powers[r])
    moments_y = powers[:p] * dy
    judged = weights.sum(axis=1) >= DEGREE + 2
    A = np.einsum("rnk,nk->nr", powers, weights)[:, _HANKEL]
    b = np.einsum("rnk,nk->nr", moments_y, weights)
    A[~judged] = np.eye(p)
    e0 = np.zeros((n, p, 1))
    e0[:, 0] = 1.0
    g = np.linalg.solve(A, e0)[..., 0]
    d = -np.einsum("np,np->n", g, b)
    h = g[:, 0]
    judged &= 1.0 + h <= MAX_VARIANCE_FACTOR
    d[~judged] = 0.0
    h[~judged] = 0.0
    return d, h, judged


def best_cpu(fn, repeat: int = 5, min_seconds: float = 0.05) -> float:
    """Least CPU seconds per call of ``fn`` over ``repeat`` rounds of at least ``min_seconds`` each."""
    fn()
    best = math.inf
    for _ in range(repeat):
        calls, start = 0, time.process_time()
        while True:
            fn()
            calls += 1
            spent = time.process_time() - start
            if spent >= min_seconds:
                break
        best = min(best, spent / calls)
    return best


def kernel_costs(n: int = 1471, repeat: int = 5, min_seconds: float = 0.05) -> list:
    """Part 1: one row per kernel, {"kernel", "plain", "fast" (s per call), "ratio", "difference"}."""
    from gyrograv import joint, noise, spikes  # module names that hold in either layout of the package
    joint = getattr(joint, "nonlinear", joint)  # the one-record fit's module, since joint became a package

    NoiseModel = noise.NoiseModel
    rows = []
    rng = np.random.default_rng(5)
    for grid in ("uniform", "jittered"):
        t = np.arange(n, dtype=float) if grid == "uniform" else np.sort(np.arange(n) + rng.uniform(-0.2, 0.2, n))
        t = t - t[0]
        w = 2 * math.pi / 420.0
        J = np.column_stack([np.ones(n), np.sin(w * t), np.cos(w * t), t * np.sin(w * t), t * np.cos(w * t),
                             -t * np.exp(-1e-4 * t) * np.sin(w * t), np.exp(-t / 150.0)])
        e = rng.normal(size=n)
        e -= J @ np.linalg.lstsq(J, e, rcond=None)[0]
        like = noise._Likelihood(e, t, J)
        for model in (NoiseModel("white"), NoiseModel("ar1", 20.0), NoiseModel("ar1+white", 30.0, 4.0),
                      NoiseModel("rw+white", 0.0, 2.5e-3)):
            args = (model.kind, model.correlation_time, model.ratio)
            plain = best_cpu(lambda: plain_loglikelihood(e, t, model, J), repeat, min_seconds)
            fast = best_cpu(lambda: like._evaluate(*args), repeat, min_seconds)  # the evaluation, not the kept value
            diff = abs(like._evaluate(*args) - plain_loglikelihood(e, t, model, J))
            rows.append({"kernel": f"REML likelihood, {model.kind}, {grid} steps", "plain": plain, "fast": fast,
                         "ratio": plain / fast, "difference": diff})
    t = np.arange(n, dtype=float)
    psi = 1e-3 + 5e-3 * np.exp(-1e-4 * t) * np.sin(2 * math.pi / 420 * t + 0.3) + rng.normal(0, 1e-5, n)
    psi /= np.max(np.abs(psi))
    whiten = NoiseModel("ar1+white", 30.0, 4.0).whitener(t)
    for disturbance, whitener in ((False, None), (True, None), (False, whiten)):
        z = np.array([0.3, 0.5] + ([3.0] if disturbance else []))
        target = psi if whitener is None else whitener(psi)

        def batch():
            return joint._batch_projection(target[None], t, 2 * math.pi / 420, True, disturbance, z[None], whiten=whitener)

        def single():
            return joint._single_projection(target, t, 2 * math.pi / 420, True, disturbance, z, whiten=whitener)

        plain, fast = best_cpu(batch, repeat, min_seconds), best_cpu(single, repeat, min_seconds)
        diff = max(float(np.max(np.abs(a[0] - b)) / np.max(np.abs(a[0]))) for a, b in zip(batch(), single()))
        rows.append({"kernel": "variable projection of one record" + (", transient" if disturbance else "")
                     + (", whitened (AR(1)+white)" if whitener is not None else ""),
                     "plain": plain, "fast": fast, "ratio": plain / fast, "difference": diff})
    NEIGHBOURS = spikes.NEIGHBOURS
    _, _, usable, tau, dy = spikes._design(t, psi)
    weights = (usable & (np.cumsum(usable, axis=1) <= NEIGHBOURS)).astype(float)
    plain = best_cpu(lambda: plain_studentized(tau, dy, weights), repeat, min_seconds)
    fast = best_cpu(lambda: spikes._studentized(tau, dy, weights), repeat, min_seconds)
    a, b = plain_studentized(tau, dy, weights), spikes._studentized(tau, dy, weights)
    diff = max(float(np.max(np.abs(a[0] - b[0]))) / float(np.max(np.abs(a[0]))), float(np.max(np.abs(a[1] - b[1]))))
    rows.append({"kernel": "spike search: local quartic fits of every sample", "plain": plain, "fast": fast,
                 "ratio": plain / fast, "difference": diff})
    return rows


def case_costs(records: int = 10, seed: int = 5, cases=None) -> dict:
    """Part 2: CPU ms per fit_recording of each case (warm-started from the case's mean record)."""
    from gyrograv import departures as dp, fit_recording

    out = {}
    for case in cases or list(dp.CASES) + list(dp.OUTSIDE_CASES):
        t, psi, period, _ = dp.recordings(case, records, seed=seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mean = fit_recording(psi.mean(axis=0), t, period=period)
            start = time.process_time()
            for record in psi:
                try:
                    fit_recording(record, t, period=period, start=mean)
                except ValueError:  # refused, as departures.study counts it
                    pass
        out[case] = (time.process_time() - start) / records * 1e3
    return out


def _case_costs_of(path, records, seed):
    """Part 2 in a fresh interpreter that imports gyrograv from ``path`` (None: this one)."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    if path is not None:
        env["PYTHONPATH"] = os.path.abspath(path)
    else:
        env["PYTHONPATH"] = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
    here = os.path.dirname(os.path.abspath(__file__))
    code = (f"import json, sys; sys.path.insert(0, {here!r}); import recording_costs as rc; "
            f"print(json.dumps(rc.case_costs({int(records)}, {int(seed)})))")
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
                          cwd="/")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and records")
    parser.add_argument("--baseline", metavar="DIR", help="a directory holding another gyrograv to compare with")
    parser.add_argument("--rounds", type=int, default=None, help="rounds of part 2 (the least time of each case is kept)")
    args = parser.parse_args(argv)
    repeat, records = (3, 5) if args.quick else (5, 10)
    rounds = args.rounds or (1 if args.quick else 3)
    print("1. fast kernels against the plain formulations they replace (CPU per call; difference: largest,"
          " relative for the projection and the fits' deviations, absolute for a log-likelihood)")
    for r in kernel_costs(repeat=repeat):
        print(f"   {r['kernel']:58s} {r['plain'] * 1e6:7.0f} -> {r['fast'] * 1e6:6.0f} us  {r['ratio']:5.2f}x"
              f"   difference {r['difference']:.1e}")
    print(f"\n2. fit_recording, CPU ms per record ({records} seeded records of each case, warm-started, best of {rounds})")
    this, base = {}, {}
    for _ in range(rounds):
        for path, acc in ((None, this),) + (((args.baseline, base),) if args.baseline else ()):
            for case, ms in _case_costs_of(path, records, 5).items():
                acc[case] = min(acc.get(case, math.inf), ms)
    white = this["white"]
    header = f"   {'case':28s} {'ms/record':>9s} {'over white':>10s}"
    print(header + (f" {'baseline':>9s} {'before/after':>12s}" if base else ""))
    for case, ms in this.items():
        line = f"   {case:28s} {ms:9.0f} {ms / white:10.2f}"
        if base:
            line += f" {base[case]:9.0f} {base[case] / ms:11.2f}x"
        print(line)
    total = sum(this.values())
    print(f"   {'all cases, summed':28s} {total:9.0f}" + (f" {'':10s} {sum(base.values()):9.0f} "
                                                          f"{sum(base.values()) / total:11.2f}x" if base else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
