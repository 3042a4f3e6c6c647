"""Helpers that several test modules share (a plain module, not a test module: nothing here is collected).

- :func:`run`: the command-line tool in this process, as a subprocess would see it;
- :func:`examples` and :data:`PROFILE`: the Hypothesis settings of the fuzz profile (``GYROGRAV_FUZZ``);
- :func:`random_well_conditioned_cases`: (n, gamma) pairs for which least squares is well conditioned;
- :func:`rows_without_bounds`: the rows of a stored study of departures, without the Cramer-Rao bounds.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import types

import numpy as np
from hypothesis import HealthCheck, settings

PROFILE = os.environ.get("GYROGRAV_FUZZ", "ci")
if PROFILE not in ("ci", "long"):
    raise RuntimeError(f"GYROGRAV_FUZZ must be 'ci' or 'long', got {PROFILE!r}")
FACTOR = 25 if PROFILE == "long" else 1


def examples(n):
    """Hypothesis settings for n examples of the ci profile (derandomised), 25 n of the long one."""
    return settings(max_examples=n * FACTOR, derandomize=PROFILE == "ci", database=None, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def run(*args):
    """The tool in this process (the import is paid once for the whole file), as a subprocess would see it."""
    from gyrograv.cli import command as cli

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main([str(a) for a in args])
        except SystemExit as exc:  # argparse: --help, --version, bad options
            code = exc.code if isinstance(exc.code, int) else 2
    return types.SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


def random_well_conditioned_cases(count, seed):
    """(n, gamma) with the record covering >= 0.1 period and gamma in [1e-4, pi - 0.01]."""
    rng = np.random.default_rng(seed)
    cases = []
    while len(cases) < count:
        n = int(np.round(np.exp(rng.uniform(np.log(3), np.log(1e5)))))
        gamma = float(np.exp(rng.uniform(np.log(1e-4), np.log(np.pi - 0.01))))
        if (n - 1) * gamma >= 2 * np.pi / 10:
            cases.append((n, gamma, rng))
    return cases


def rows_without_bounds(found, spec):
    """dp.rows of the stored answers, with each case's Cramer-Rao bound left NaN: the tests read the
    coverage, the unwarned far answers, the mean SE and the RMS, which the bound does not enter (only the
    rows' "bound" and "rms_over_bound" do; see dp._row), and each case's dense true-noise bound costs
    a few tenths of a CPU-second.
    rows() with its bounds is tested in tests/test_departures.py (test_study_is_the_rows_of_its_answers)."""
    from concurrent.futures import ThreadPoolExecutor

    import pytest

    from gyrograv.studies import departures as dp

    with pytest.MonkeyPatch.context() as mp, ThreadPoolExecutor(1) as here:
        mp.setattr(dp, "_bound", lambda *_: math.nan)
        return dp.rows(found, seed=spec["seed"], periods=spec["periods"], frequency_error=spec["frequency_error"],
                       executor=here)
