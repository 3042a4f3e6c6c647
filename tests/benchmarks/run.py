"""The benchmark suite: ``make bench`` (or ``.venv/bin/python tests/benchmarks/run.py [--quick]``).

Prints one table of measured cost ratios, then how cost grows with the record length n and
the batch size m, for every estimator against the floor (reading the data once) and the
obvious alternatives. It asserts nothing: the times belong to the machine and the moment
(run it on an idle machine; the best of several repeats is reported). ``--json FILE`` also
writes every measurement. The goals it reports on (issue "Performance"):

- batched LSQ within 1.5x of the floor for 1000 <= n <= 30000, the two timed in turn in each of
  25 rounds and the minimum of each kept (the machine's memory bandwidth is shared and noisy); at
  n = 1e5 reported without a goal (BLAS packing costs as much as the product there); and >= 20x a
  loop over numpy.linalg.lstsq at n = 2000;
- the linearised batch joint fit >= 100x scipy's curve_fit per record, at 1000 records;
- the vectorised Kalman filter >= 30x filterpy's per-record loop, with identical results;
- the joint estimator's cost per record, per record and batched, against scipy's curve_fit;
- fitting on logged time stamps at most 3x the uniform path per record (issue "Real recordings");
  the costs of fit_recording's coloured-noise search and spike search printed as shares;
- the command-line tool on 200 files in one call >= 10x faster per file than 200 separate calls;
- a day of 50 files: one call with --table, --summary and --summary-plot >= 10x faster than a
  call per file (issue 26), in wall and in CPU seconds.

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

from gyrobook import benchmarks as B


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
        "stamped": B.stamped_costs(records=5 if quick else 20),
        "linearised": B.linearised_costs(records=200 if quick else 1000, compare=10 if quick else 40),
        "cli": B.cli_batch_costs(files=50 if quick else 200, separate=3 if quick else 10),
        "day": B.cli_day_costs(files=50, separate=3 if quick else 5),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes (about a minute)")
    parser.add_argument("--json", metavar="FILE", help="also write every measurement to FILE")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    results = suite(args.quick)
    print(f"gyrograv benchmarks on {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}")
    print(B.report(results))
    print(f"\n(measured in {time.perf_counter() - start:.0f} s)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
