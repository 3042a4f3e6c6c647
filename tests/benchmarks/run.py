"""The benchmark suite: ``make bench`` (or ``.venv/bin/python tests/benchmarks/run.py [--quick]``).

Prints one table of measured cost ratios, then how cost grows with the record length n and
the batch size m, for every estimator against the floor (reading the data once) and the
obvious alternatives. It asserts nothing: the times belong to the machine and the moment
(run it on an idle machine; the best of several repeats is reported). ``--json FILE`` also
writes every measurement. The goals it reports on (issue "Performance"):

- batched LSQ within 2x of the floor for n >= 1000, and >= 20x a loop over numpy.linalg.lstsq
  at n = 2000;
- the vectorised Kalman filter >= 30x filterpy's per-record loop, with identical results;
- the joint estimator's cost per record, cold and warm-started, against scipy's curve_fit.

Not collected by pytest (no test_ prefix); tests/test_benchmarks.py runs the same code at toy
sizes so that it cannot rot.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

from gyrograv import benchmarks as B


def suite(quick: bool) -> dict:
    n_lsq = (100, 300, 1000, 2000, 10000) if quick else (30, 100, 300, 1000, 2000, 3000, 10000, 30000, 100000)
    return {
        "lsq": B.lsq_costs(n_lsq, records=200 if quick else 2000, loop_records=50 if quick else 200,
                           curve_fit_records=10 if quick else 40),
        "lsq_m": B.lsq_batch_scaling((1, 10, 100, 1000) if quick else (1, 10, 100, 1000, 10000, 30000), n=1000),
        "memory": B.lsq_extra_memory(),
        "kalman": B.kalman_costs((420, 1260) if quick else (420, 1260, 2520, 5040), records=100 if quick else 400,
                                 filterpy_records=5 if quick else 20, ukf_filterpy_records=2 if quick else 5),
        "joint": B.joint_costs((1.5, 3.0) if quick else (1.5, 3.0, 6.0), records=10 if quick else 40),
    }


def report(results: dict) -> str:
    lsq = {row["n"]: row for row in results["lsq"]}
    at = lsq.get(2000) or lsq[max(lsq)]
    big = [row for row in results["lsq"] if row["n"] >= 1000]
    kf = results["kalman"]
    joint = results["joint"]
    ratios = [
        ("batched LSQ / floor, worst over n >= 1000", max(r["LSQ batch"] / r["floor"] for r in big), "<= 2"),
        (f"lstsq loop / batched LSQ at n = {at['n']}", at["lstsq loop"] / at["LSQ batch"], ">= 20"),
        (f"curve_fit / batched LSQ at n = {at['n']}", at["curve_fit"] / at["LSQ batch"], ""),
        ("filterpy loop / vectorised KF, worst over n", min(r["KF filterpy loop"] / r["KF vectorised"] for r in kf), ">= 30"),
        ("filterpy loop / vectorised UKF, worst over n", min(r["UKF filterpy loop"] / r["UKF vectorised"] for r in kf), ""),
        ("vectorised KF / floor, worst over n", max(r["KF vectorised"] / r["floor"] for r in kf), ""),
        ("cold / warm-started joint, worst over T_C", min(r["joint cold"] / r["joint warm batch"] for r in joint), ""),
        ("curve_fit / warm-started joint, worst over T_C", min(r["curve_fit"] / r["joint warm batch"] for r in joint), ""),
    ]
    width = max(len(r[0]) for r in ratios)
    out = ["MEASURED RATIOS (best of repeats; > 1 means the first is slower)",
           *(f"  {name:<{width}}  {value:9.1f}x   {('goal ' + goal) if goal else ''}" for name, value, goal in ratios),
           f"  largest relative difference in R, batched LSQ vs lstsq loop: {max(r['lstsq difference'] for r in results['lsq']):.1e}, "
           f"vs curve_fit: {max(r['curve_fit difference'] for r in results['lsq']):.1e}",
           f"  largest relative difference, vectorised KF vs filterpy (state histories): {max(r['KF difference'] for r in kf):.1e}",
           f"  extra memory of fit_lsq on {results['memory']['m']} x {results['memory']['n']} records: "
           f"{results['memory']['extra bytes per record']:.0f} bytes per record (the data: {8 * results['memory']['n']})",
           "", "LSQ: cost per record against n (batch of records)",
           B.format_table(results["lsq"], "n", ["floor", "LSQ batch", "lstsq loop", "curve_fit"],
                          ratios={"LSQ/floor": ("LSQ batch", "floor"), "loop/LSQ": ("lstsq loop", "LSQ batch")}),
           "", "LSQ: cost per batch against m (n = 1000)",
           B.format_table(results["lsq_m"], "m", ["floor", "LSQ batch"], ratios={"LSQ/floor": ("LSQ batch", "floor")}),
           "", "Kalman filters: cost per record against n",
           B.format_table(kf, "n", ["floor", "KF vectorised", "KF filterpy loop", "UKF vectorised", "UKF filterpy loop"],
                          ratios={"filterpy/KF": ("KF filterpy loop", "KF vectorised"), "filterpy/UKF": ("UKF filterpy loop", "UKF vectorised")},
                          others=["KF difference", "UKF R difference"]),
           "", "Joint estimator (omega, xi), nominal scenario: cost per record against observation time",
           B.format_table(joint, "periods", ["joint cold", "joint warm batch", "curve_fit"],
                          ratios={"cold/warm": ("joint cold", "joint warm batch"), "curve_fit/warm": ("curve_fit", "joint warm batch")},
                          others=["warm difference / se", "curve_fit elsewhere"])]
    return "\n".join(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes (about a minute)")
    parser.add_argument("--json", metavar="FILE", help="also write every measurement to FILE")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    results = suite(args.quick)
    print(f"gyrograv benchmarks on {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}")
    print(report(results))
    print(f"\n(measured in {time.perf_counter() - start:.0f} s)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
