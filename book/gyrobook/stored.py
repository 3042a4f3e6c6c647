"""The book's Monte Carlo studies (chapter 7's, chapters 4 and 5's, and the unit tests' two coverage
studies), made once by the code and stored, then checked against it on every run.

    python -m gyrobook.stored [--force] [NAME ...]      (``make studies``)

Chapter 7's two studies fit 1,800 and 1,200 seeded records with every estimator, several CPU-minutes
of work: too much to repeat in every test run, and more than a reader's ``make book`` should wait
for when nothing they depend on has changed. So the per-record answers (R-hat, its standard error,
whether the result carried a warning) are made by :func:`gyrograv.studies.departures.answers`
and written to ``book/studies/NAME.json`` with the parameters of the study and a digest of the
code that made them (:func:`code_digest`). A chapter then

1. loads them (:func:`load`), and refuses answers made by other code or with other parameters
   (:class:`StaleStudy`, whose message says to run ``make studies``);
2. recomputes a seeded few records of every case with every estimator (:func:`check`) and
   asserts that they agree with the stored answers, within tolerances measured between BLAS and
   SIMD kernels (:data:`TOLERANCE`);
3. makes every statistic it prints from the stored answers
   (:func:`gyrograv.studies.departures.rows`), as the whole study would.

The digest covers the code, not its text: every module of ``gyrograv`` parsed, with its
docstrings dropped (:mod:`ast`), so that a docstring or a comment does not stale a study, and
``environment.txt``, since the pinned packages compute too. ``make book`` remakes a stale study
before it executes the chapters; ``make test`` does not, so that a study left stale in a commit
fails the test run instead of being remade in it.

Printed from stored answers, the chapters' statistics are the same on every processor; only the
check runs on the reader's kernels, and its tolerances say how far they may move an answer.

Chapters 4 and 5's studies are made the same way by :func:`gyrograv.studies.experiment.monte_carlo`
(a study with ``"maker": "monte_carlo"`` in :data:`STUDIES`): each record's R-hat of every estimator
of a set of :mod:`gyrobook.estimator_sets` at every observation time. Their files hold the
description of every estimator as well, :func:`load` returns the table ``monte_carlo`` returns, and
:func:`check` recomputes a seeded few records of every observation time with every estimator
(``monte_carlo(..., indices=...)``, which gives a record the answer the whole study gives it).
"""

from __future__ import annotations

import argparse
import ast
import datetime
import hashlib
import json
import math
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
STORE = ROOT / "book" / "studies"
"""Where the stored studies live, committed with the book."""

STUDIES = {
    "departures": {"cases": "CASES", "estimators": ("lsq (paper)", "kalman (UKF)", "turning points", "joint"),
                   "records": 200, "seed": 2011, "periods": 3.5, "frequency_error": 0.01},
    "outside-the-family": {"cases": "OUTSIDE_CASES", "estimators": ("joint",),
                           "records": 200, "seed": 2011, "periods": 3.25, "frequency_error": 0.01},
    "outside-the-family-seed-99": {"cases": "OUTSIDE_CASES", "estimators": ("joint",),
                                   "records": 200, "seed": 99, "periods": 3.25, "frequency_error": 0.01},
    "outside-the-family-1f-parts": {"cases": "FLICKER_PART_CASES", "estimators": ("joint",),
                                    "records": 200, "seed": 2011, "periods": 3.25, "frequency_error": 0.01},
    "unit-joint-coverage": {"cases": ("white", "coloured", "all at once"), "estimators": ("joint",),
                            "records": 100, "seed": 7, "periods": 3.5, "frequency_error": 0.01},
    "unit-outside-coverage": {"cases": "OUTSIDE_CASES", "estimators": ("joint",),
                              "records": 20, "seed": 23, "periods": 3.25, "frequency_error": 0.01},
    "ch4-exact-model": {"maker": "monte_carlo", "set": "chapter 4, exact model",
                        "periods": (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0), "records": 200, "seed": 2011, "sources": (),
                        "searched": ("UKF (omega, xi)", "ML (omega, xi)")},
    "ch4-nominal": {"maker": "monte_carlo", "set": "chapter 4, nominal",
                    "periods": (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0), "records": 200, "seed": 7,
                    "sources": ("nonlinearity", "damping", "frequency_mismatch", "disturbance"),
                    "searched": ("UKF (omega, xi)", "ML (omega, xi)")},
    "ch5-comparison": {"maker": "monte_carlo", "set": "chapter 5",
                       "periods": (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0), "records": 100, "seed": 2011, "sources": None,
                       "searched": ("joint (omega, xi)", "joint (omega, xi, D, tau)")},
}
"""The stored studies by name. Without a ``maker``: the arguments of
:func:`gyrograv.studies.departures.answers` (``cases`` names a tuple of that module, or is a tuple of
cases). Chapter 7 reads ``departures``, chapter 7b ``outside-the-family`` and, as a check on records the
route's rules were not tuned on, ``outside-the-family-seed-99``, and, to ask what the error bar misses on the
1/f noise, ``outside-the-family-1f-parts`` (that noise without its parts slower than 1000 s, or 100 s); the unit tests' coverage of
the joint route reads ``unit-joint-coverage`` (tests/test_recording.py) and ``unit-outside-coverage``
(tests/test_departures.py), 420 fits of fit_recording (some 45 CPU-seconds) that every test run would
otherwise repeat.

With ``"maker": "monte_carlo"``: a study of :func:`gyrograv.studies.experiment.monte_carlo` on the
nominal scenario, with the estimators of :data:`gyrobook.estimator_sets.SETS` named by ``set`` and
its ``periods``, ``records``, ``seed`` and ``sources``; ``searched`` names the estimators whose answer
is where a search or a nonlinear filter's path stops, checked with the wider of the tolerances of
:data:`MONTE_CARLO_TOLERANCE`. Chapter 4 reads ``ch4-exact-model``
and ``ch4-nominal`` (1,400 records each, with the unscented filter some 20 CPU-seconds together),
chapter 5 ``ch5-comparison`` (800 records of six estimators, some 20 CPU-seconds)."""

TOLERANCE = {"R": 1e-4, "se": 1e-4, "chaotic R": 1.0, "chaotic se": 0.1}
"""How far a recomputed answer may be from the stored one: R-hat in units of its stored standard
error, the standard error relative to itself. The deterministic estimators (the paper's LSQ,
turning points, the joint fit) move between BLAS and SIMD kernels only by rounding and by where
the joint fit's search stops within its tolerance: recomputed under OpenBLAS's Prescott kernels
with numpy at its X86_V2 baseline (12 records of every case of both studies), the LSQ moved by
3e-13 SE, turning points by 1e-10 and the joint fit by 4e-6 SE (its SE by 2e-6), so 1e-4 holds
them 25 times over. The unscented
filter of :data:`gyrograv.studies.departures.CHAOTIC` takes another path on many records when a
rounding differs: between this machine's kernels and OpenBLAS's Prescott kernels with numpy at its
X86_V2 baseline, its R-hat moved on 1,048 of 1,800 records, by up to 0.35 SE (its standard error
by up to a few per cent), so its check allows 1 SE and a tenth of the SE; whether a result was
warned must agree exactly for every estimator."""

MONTE_CARLO_TOLERANCE = {"R": 1e-8, "searched R": 1e-2}
"""How far a recomputed answer of a Monte Carlo study of :func:`gyrograv.studies.experiment.monte_carlo`
may be from the stored one, in units of the spread (standard deviation) of the estimator's stored
answers at that observation time, which is one record's error from noise. Measured on every record
of the three studies (3,600 per estimator set), made on this machine (OpenBLAS's Haswell kernels,
numpy's X86_V3 loops) and again under OpenBLAS's Prescott kernels with numpy at its X86_V2 baseline:
the closed-form estimators (LSQ, its compensation, the static and oscillator filters, turning
points, transits) moved by at most 2.1e-10 of the spread, so ``"R"``, 1e-8, holds them 50 times
over. Those of ``searched`` stop where a search meets its tolerance or follow a nonlinear path:
the unscented filter (told the frequency 0.1 % off it is not chaotic here, unlike chapter 7's 1 %)
moved by up to 9.0e-6, maximum likelihood by 7.4e-6, the joint fit by 1.8e-6 and with the
disturbance by 3.8e-4 (its poorly identified records of one and a half periods), so ``"searched
R"``, 1e-2, holds them 26 times over; a record moved by that much moves a bias or an RMS over 100
records by 1e-4 of the spread, a thousandth of its Monte Carlo standard error, so the printed
statistics cannot tell. A record refused (NaN) must be refused again."""

PER_CASE = 3
"""Records per case that :func:`check` recomputes by default (with every estimator)."""

PER_PERIOD = 2
"""Records per observation time that :func:`check` recomputes by default in a Monte Carlo study (with
every estimator, at every observation time)."""


class StaleStudy(RuntimeError):
    """A stored study that other code, or other parameters, made, or that is missing."""


def code_digest(root: Path = ROOT) -> str:
    """SHA-256 of the code a study's answers depend on: ``gyrograv`` without its docstrings, and
    ``environment.txt``.

    Each module is parsed, its module, class and function docstrings are dropped, and the
    :func:`ast.dump` of what is left is digested with the module's path; comments and layout are
    not in the tree. Any change to what the library computes changes the digest.

    Parsing the library costs most of a CPU-second, and a test run loads a study a dozen times: the
    digest is memoised on every file's path, size, inode and modification time (in nanoseconds), so
    that it is computed again as soon as any of the files is written, moved, added or removed.

    Parameters
    ----------
    root : pathlib.Path
        The repository's root.

    Returns
    -------
    str

    Examples
    --------
    >>> from gyrobook.stored import code_digest
    >>> len(code_digest())
    64
    """
    root = Path(root)
    paths = sorted((root / "gyrograv").rglob("*.py"))
    key = (str(root.resolve()), tuple((str(p), *_stamp(p)) for p in [*paths, root / "environment.txt"]))
    if key not in _DIGESTS:
        _DIGESTS[key] = _digest(root, paths)
    return _DIGESTS[key]


_DIGESTS: dict = {}
"""code_digest's memo: (root, the files' paths and stamps) -> digest."""


def _stamp(path: Path) -> tuple:
    st = path.stat()
    return st.st_size, st.st_ino, st.st_mtime_ns


def _digest(root: Path, paths: list) -> str:
    h = hashlib.sha256()
    for path in paths:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            body = getattr(node, "body", None)
            if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body
                    and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                node.body = body[1:] or [ast.Pass()]
        h.update(str(path.relative_to(root)).encode())
        h.update(ast.dump(tree, include_attributes=False).encode())
    h.update((root / "environment.txt").read_bytes())
    return h.hexdigest()


def _is_monte_carlo(name: str) -> bool:
    return STUDIES[name].get("maker") == "monte_carlo"


def _monte_carlo_arguments(name: str) -> dict:
    """The arguments of :func:`gyrograv.studies.experiment.monte_carlo` for study ``name``."""
    from gyrograv.model.scenario import NOMINAL

    from .estimator_sets import SETS

    study = STUDIES[name]
    sources = study["sources"]
    return {"scenario": NOMINAL, "estimators": SETS[study["set"]](), "periods": tuple(float(P) for P in study["periods"]),
            "records": int(study["records"]), "seed": int(study["seed"]),
            "sources": None if sources is None else tuple(sources)}


def _arguments(name: str) -> dict:
    from gyrograv.studies import departures

    if name not in STUDIES:
        raise ValueError(f"study must be one of {tuple(STUDIES)}, got {name!r}")
    if _is_monte_carlo(name):
        return _monte_carlo_arguments(name)
    arguments = dict(STUDIES[name])
    cases = arguments["cases"]
    arguments["cases"] = tuple(getattr(departures, cases) if isinstance(cases, str) else cases)
    arguments["estimators"] = tuple(arguments["estimators"])
    return arguments


def _parameters(name: str) -> dict:
    """The study's arguments as they are written to, and compared with, its file."""
    arguments = _arguments(name)
    if _is_monte_carlo(name):
        from .estimator_sets import describe

        study = STUDIES[name]
        return {"maker": "gyrograv.studies.experiment.monte_carlo", "scenario": "gyrograv.NOMINAL",
                "set": study["set"], "estimators": {k: describe(e) for k, e in arguments["estimators"].items()},
                "periods": list(arguments["periods"]), "records": arguments["records"], "seed": arguments["seed"],
                "sources": None if arguments["sources"] is None else list(arguments["sources"])}
    return {key: list(value) if isinstance(value, tuple) else value for key, value in arguments.items()}


def path(name: str, store: Path | None = None) -> Path:
    """The file of study ``name`` (in ``store``, default :data:`STORE`)."""
    _arguments(name)
    return (STORE if store is None else Path(store)) / f"{name}.json"


def _shown(target: Path) -> Path:
    return target.relative_to(ROOT) if target.is_relative_to(ROOT) else target


def _floats(values) -> list:
    """Floats as JSON numbers; NaN (a refused record) and an infinite SE as JSON's NaN and Infinity,
    which Python's json module reads back exactly."""
    return [float(v) for v in np.asarray(values, dtype=float)]


def make(name: str, *, store: Path | None = None, executor=None) -> Path:
    """Run study ``name`` in full and write its answers, with its parameters and the code's digest.

    The file is written to a temporary file beside it and renamed over it only when complete, so
    that a run that fails leaves the old file as it was; a symlink or anything but a regular file
    at the path is refused.

    Parameters
    ----------
    name : str
        A key of :data:`STUDIES`.
    store : pathlib.Path, optional
        The folder of the stored studies, default :data:`STORE`.
    executor : concurrent.futures.Executor, optional
        As :func:`gyrograv.studies.departures.answers`.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    from gyrograv.studies import departures

    target = path(name, store)
    store = target.parent
    if os.path.lexists(target) and (target.is_symlink() or not target.is_file()):
        raise ValueError(f"{target} is not a regular file: refusing to replace it")
    digest = code_digest()
    if _is_monte_carlo(name):
        from gyrograv.studies import experiment

        arguments = _arguments(name)
        table = experiment.monte_carlo(**arguments, executor=executor)
        # per estimator, one list of R-hat (rad) per observation time, in the order of the study's periods
        answers = {estimator: [_floats(table[(table.estimator == estimator) & (table.periods == P)].R)
                               for P in arguments["periods"]]
                   for estimator in arguments["estimators"]}
    else:
        found = departures.answers(**_arguments(name), executor=executor)
        answers = {case: {estimator: {"R": _floats(a["R"]), "se": _floats(a["se"]),
                                      "warned": [bool(w) for w in a["warned"]]}
                          for estimator, a in by_estimator.items()}
                   for case, by_estimator in found.items()}
    document = {"study": name, "made_by": "python -m gyrobook.stored (make studies)",
                "made_on": datetime.date.today().isoformat(), "code_digest": digest,
                "parameters": _parameters(name), "answers": answers}
    store.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=store, prefix=f".{name}.", suffix=".json")
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)       # as an ordinary file, not mkstemp's 0600
        with os.fdopen(handle, "w", encoding="utf-8") as f:
            json.dump(document, f, indent=0)
            f.write("\n")
        os.replace(temporary, target)
    except BaseException:
        os.unlink(temporary)
        raise
    return target


def load(name: str, *, store: Path | None = None) -> dict:
    """The stored answers of study ``name``, refused when other code or other parameters made them.

    Parameters
    ----------
    name : str
        A key of :data:`STUDIES`.
    store : pathlib.Path, optional
        The folder of the stored studies, default :data:`STORE`.

    Returns
    -------
    dict or pandas.DataFrame
        As :func:`gyrograv.studies.departures.answers` returns them (radians; NaN where the
        estimator refused a record), for every record of the study; for a Monte Carlo study the
        table :func:`gyrograv.studies.experiment.monte_carlo` returns (the same rows in the same
        order).

    Raises
    ------
    StaleStudy
        The file is missing, or its digest or parameters are not this code's and this study's:
        ``make studies`` remakes it.
    """
    target = path(name, store)
    hint = f"run `make studies` to make it with this code ({_shown(target)})"
    if not target.is_file():
        raise StaleStudy(f"study {name!r} has not been made: {hint}")
    document = json.loads(target.read_text(encoding="utf-8"))
    if document.get("parameters") != _parameters(name):
        raise StaleStudy(f"study {name!r} was made with other parameters ({document.get('parameters')}): {hint}")
    if document.get("code_digest") != code_digest():
        raise StaleStudy(f"study {name!r} was made by other code (made on {document.get('made_on')}): {hint}")
    records = STUDIES[name]["records"]
    if _is_monte_carlo(name):
        return _table(name, document["answers"])
    found = {}
    for case, by_estimator in document["answers"].items():
        found[case] = {}
        for estimator, a in by_estimator.items():
            values = {key: np.array(a[key], dtype=float) for key in ("R", "se")}
            found[case][estimator] = {"index": np.arange(records), **values,
                                      "warned": np.array(a["warned"], dtype=bool)}
    return found


def _table(name: str, answers: dict):
    """A Monte Carlo study's stored answers as the table of :func:`gyrograv.studies.experiment.monte_carlo`."""
    import pandas as pd
    from gyrograv.model.scenario import NOMINAL

    study = STUDIES[name]
    periods, records = [float(P) for P in study["periods"]], int(study["records"])
    columns = {"periods": [], "estimator": [], "record": [], "R": []}
    for i, P in enumerate(periods):
        for estimator, by_period in answers.items():
            R = np.array(by_period[i], dtype=float)
            if R.shape != (records,):
                raise StaleStudy(f"study {name!r} holds {R.shape} answers of {estimator!r} at {P:g} T0, not {records}: "
                                 "run `make studies` to make it again")
            columns["periods"].extend([P] * records)
            columns["estimator"].extend([estimator] * records)
            columns["record"].extend(range(records))
            columns["R"].extend(R)
    table = pd.DataFrame(columns)
    table["error"] = table["R"] - NOMINAL.R
    return table


@dataclass(frozen=True)
class Check:
    """What :func:`check` found: how many records it recomputed per estimator, and the largest
    differences from the stored answers against :data:`TOLERANCE`.

    Attributes
    ----------
    study : str
    records : int
        Records recomputed with each estimator (``per_case`` of every case).
    total : int
        Records the study holds per estimator.
    largest : dict
        Per estimator, the largest difference of R-hat in units of the stored SE (``"R"``) and of
        the SE relative to itself (``"se"``); NaN answers must be NaN in both.
    warned_agree : bool
        Whether every recomputed record was warned exactly as stored (in a Monte Carlo study, which
        holds no warnings: whether every record refused, NaN, is refused again and no other).
    skipped : tuple of str
        Estimators not recomputed (``check``'s ``skip``).
    """

    study: str
    records: int
    total: int
    largest: dict
    warned_agree: bool
    skipped: tuple = ()

    @property
    def agree(self) -> bool:
        """True when every recomputed answer is within :data:`TOLERANCE` (:data:`MONTE_CARLO_TOLERANCE` for a
        Monte Carlo study) of the stored one."""
        from gyrograv.studies.departures import CHAOTIC

        if _is_monte_carlo(self.study):
            wide, kind, tolerance, keys = STUDIES[self.study]["searched"], "searched", MONTE_CARLO_TOLERANCE, ("R",)
        else:
            wide, kind, tolerance, keys = CHAOTIC, "chaotic", TOLERANCE, ("R", "se")

        def within(estimator, key):
            limit = tolerance[f"{kind} {key}" if estimator in wide else key]
            return self.largest[estimator][key] <= limit

        return self.warned_agree and all(within(e, k) for e in self.largest for k in keys)

    def __str__(self) -> str:
        verdict = "agree with" if self.agree else "DO NOT agree with"
        if _is_monte_carlo(self.study):
            periods = len(STUDIES[self.study]["periods"])
            which = "each estimator" if not self.skipped else f"each estimator but {', '.join(self.skipped)}"
            return (f"{self.records} of the {self.total} records of {which} recomputed ({self.records // periods} "
                    f"at each of the {periods} observation times, seeded): they {verdict} the stored answers "
                    "within the stated tolerances")
        return (f"{self.records} of the {self.total} records of each estimator recomputed ({self.records // len(_arguments(self.study)['cases'])} "
                f"per case, seeded): they {verdict} the stored answers within the stated tolerances")


def check(name: str, stored, *, per_case: int | None = None, seed: int = 0, skip=(), executor=None) -> Check:
    """Recompute ``per_case`` seeded records of every case of study ``name`` and compare them with ``stored``.

    For a Monte Carlo study, ``per_case`` seeded records of every observation time, with every
    estimator (:func:`gyrograv.studies.experiment.monte_carlo` with ``indices``), each difference
    in units of the spread of the estimator's stored answers at that observation time; a NaN
    (a refused record) must be recomputed as NaN.

    Parameters
    ----------
    name : str
        A key of :data:`STUDIES`.
    stored : dict or pandas.DataFrame
        What :func:`load` returned.
    per_case : int, optional
        Records of each case (each observation time) to recompute, with every estimator; default
        :data:`PER_CASE` (:data:`PER_PERIOD`).
    seed : int
        Picks the records.
    skip : tuple of str
        Estimators of a Monte Carlo study not to recompute (a chapter that cannot afford one says
        why, and where else it is checked); they are named in the check's report.
    executor : concurrent.futures.Executor, optional

    Returns
    -------
    Check
    """
    if name in STUDIES and _is_monte_carlo(name):
        return _check_monte_carlo(name, stored, PER_PERIOD if per_case is None else per_case, seed, tuple(skip), executor)
    if skip:
        raise ValueError("skip is for the Monte Carlo studies; a study of departures.answers recomputes every estimator")
    per_case = PER_CASE if per_case is None else per_case
    from gyrograv.studies import departures

    arguments = _arguments(name)
    records = arguments["records"]
    if isinstance(per_case, bool) or not isinstance(per_case, int) or not 1 <= per_case <= records:
        raise ValueError(f"per_case must be an integer from 1 to {records}, got {per_case!r}")
    index = np.sort(np.random.default_rng(seed).choice(records, size=per_case, replace=False))
    again = departures.answers(**arguments, indices=index, executor=executor)
    largest, warned_agree = {}, True
    for estimator in arguments["estimators"]:
        dR, dse = 0.0, 0.0
        for case in arguments["cases"]:
            old, new = stored[case][estimator], again[case][estimator]
            R0, se0 = old["R"][index], old["se"][index]
            same_nan = np.array_equal(np.isnan(R0), np.isnan(new["R"])) and np.array_equal(np.isnan(se0), np.isnan(new["se"]))
            if not same_nan:
                dR = dse = math.inf
                continue
            ok = np.isfinite(R0) & np.isfinite(se0)
            if ok.any():
                dR = max(dR, float(np.max(np.abs(new["R"][ok] - R0[ok]) / se0[ok])))
                dse = max(dse, float(np.max(np.abs(new["se"][ok] - se0[ok]) / se0[ok])))
            warned_agree &= bool(np.array_equal(new["warned"], old["warned"][index]))
        largest[estimator] = {"R": dR, "se": dse}
    return Check(name, per_case * len(arguments["cases"]), records * len(arguments["cases"]), largest, warned_agree)


def _check_monte_carlo(name, stored, per_period, seed, skip, executor) -> Check:
    from gyrograv.studies import experiment

    arguments = _arguments(name)
    records = arguments["records"]
    if isinstance(per_period, bool) or not isinstance(per_period, int) or not 1 <= per_period <= records:
        raise ValueError(f"per_case must be an integer from 1 to {records}, got {per_period!r}")
    unknown = set(skip) - set(arguments["estimators"])
    if unknown or len(set(skip)) == len(arguments["estimators"]):
        raise ValueError(f"skip must name some, not all, of the estimators {tuple(arguments['estimators'])}, got {skip!r}")
    arguments["estimators"] = {k: e for k, e in arguments["estimators"].items() if k not in skip}
    index = np.sort(np.random.default_rng(seed).choice(records, size=per_period, replace=False))
    again = experiment.monte_carlo(**arguments, indices=index, executor=executor)
    largest, nan_agree = {}, True
    for estimator in arguments["estimators"]:
        dR = 0.0
        for P in arguments["periods"]:
            old = stored[(stored.estimator == estimator) & (stored.periods == P)]
            R_all = old.R.to_numpy()
            R0 = R_all[index]
            R1 = again[(again.estimator == estimator) & (again.periods == P)].R.to_numpy()
            if not np.array_equal(np.isnan(R0), np.isnan(R1)):
                nan_agree, dR = False, math.inf
                continue
            ok = np.isfinite(R0)
            spread = float(np.std(R_all[np.isfinite(R_all)])) if np.isfinite(R_all).sum() > 1 else math.nan
            if ok.any():
                dR = max(dR, float(np.max(np.abs(R1[ok] - R0[ok]))) / spread if spread > 0 else math.inf)
        largest[estimator] = {"R": dR}
    periods = len(arguments["periods"])
    return Check(name, per_period * periods, records * periods, largest, nan_agree, tuple(skip))


def stale(store: Path | None = None) -> list:
    """The names of the studies that :func:`load` would refuse."""
    out = []
    for name in STUDIES:
        try:
            load(name, store=store)
        except StaleStudy:
            out.append(name)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m gyrobook.stored",
                                     description="Make the book's stored studies that are missing or stale.")
    parser.add_argument("names", nargs="*", help=f"studies to make (default: every stale one of {', '.join(STUDIES)})")
    parser.add_argument("--force", action="store_true", help="make them even when they are up to date")
    options = parser.parse_args(argv)
    for name in options.names:
        if name not in STUDIES:
            parser.error(f"unknown study {name!r}; the studies are {', '.join(STUDIES)}")
    wanted = options.names or list(STUDIES)
    todo = wanted if options.force else [name for name in stale() if name in wanted]
    for name in wanted:
        if name not in todo:
            print(f"studies: {name} is up to date with this code ({_shown(path(name))})")
    for name in todo:
        start = datetime.datetime.now()
        print(f"studies: making {name} ...", flush=True)
        target = make(name)
        seconds = (datetime.datetime.now() - start).total_seconds()
        print(f"studies: wrote {_shown(target)} in {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
