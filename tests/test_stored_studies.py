"""Chapter 7's stored studies (book/gyrobook/stored.py): made by the code, refused when stale, checked against it."""

import json
import math
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from gyrobook import stored
from gyrograv.studies import departures as dp

TINY = {"cases": ("white", "gaps", "spikes"), "estimators": ("lsq (paper)", "turning points"), "records": 4,
        "seed": 3, "periods": 1.5, "frequency_error": 0.01}
CASES = TINY["cases"]


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A study of four records of three cases with two cheap estimators, made once."""
    folder = tmp_path_factory.mktemp("made")
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(stored.STUDIES, "tiny", TINY)
        stored.make("tiny", store=folder)
    return (folder / "tiny.json").read_bytes()


@pytest.fixture
def tiny(made, monkeypatch, tmp_path):
    """That study's file in a folder of its own, and its name among the studies."""
    monkeypatch.setitem(stored.STUDIES, "tiny", TINY)
    (tmp_path / "tiny.json").write_bytes(made)
    return tmp_path


def _tree(root, source):
    (root / "gyrograv").mkdir(parents=True, exist_ok=True)
    (root / "gyrograv" / "m.py").write_text(source)
    (root / "environment.txt").write_text("numpy==2.4.6\n")
    return stored.code_digest(root)


def test_the_digest_follows_the_code_not_its_docstrings_comments_or_layout(tmp_path):
    base = _tree(tmp_path / "a", '"""Module."""\ndef f(x):\n    """Doc."""\n    return x + 1\n')
    assert _tree(tmp_path / "b", '"""Another text."""\n# a comment\ndef f(x):\n    """Other."""\n\n    return (x +\n 1)\n') == base
    assert _tree(tmp_path / "c", 'def f(x):\n    return x + 2\n') != base
    assert _tree(tmp_path / "d", 'def f(x):\n    "not first"\n    return x + 1\n') == base   # a docstring is a docstring
    changed = tmp_path / "e"
    _tree(changed, '"""Module."""\ndef f(x):\n    """Doc."""\n    return x + 1\n')
    (changed / "environment.txt").write_text("numpy==2.4.7\n")
    assert stored.code_digest(changed) != base


def test_the_memoised_digest_follows_a_file_rewritten_in_place(tmp_path):
    """code_digest is memoised on the files' stamps: rewriting a module (the same size, the same inode),
    adding one or removing it gives the digest of what is there now, and putting it back the first one."""
    first = _tree(tmp_path, 'def f(x):\n    return x + 1\n')
    module = tmp_path / "gyrograv" / "m.py"
    with open(module, "r+") as f:                      # in place: same inode, same size
        f.write('def f(x):\n    return x + 2\n')
    assert module.stat().st_size == len('def f(x):\n    return x + 1\n')
    second = stored.code_digest(tmp_path)
    assert second != first
    (tmp_path / "gyrograv" / "n.py").write_text("y = 1\n")
    third = stored.code_digest(tmp_path)
    assert third not in (first, second)
    (tmp_path / "gyrograv" / "n.py").unlink()
    assert stored.code_digest(tmp_path) == second
    module.write_text('def f(x):\n    return x + 1\n')
    assert stored.code_digest(tmp_path) == first


def test_a_made_study_loads_as_its_answers(tiny):
    found = stored.load("tiny", store=tiny)
    direct = dp.answers(CASES, TINY["estimators"], records=4, seed=3, periods=1.5)
    for case in CASES:
        for estimator in TINY["estimators"]:
            a, b = found[case][estimator], direct[case][estimator]
            assert np.array_equal(a["R"], b["R"], equal_nan=True) and np.array_equal(a["se"], b["se"], equal_nan=True)
            assert np.array_equal(a["warned"], b["warned"]) and a["index"].tolist() == [0, 1, 2, 3]
    document = json.loads((tiny / "tiny.json").read_text())
    assert document["code_digest"] == stored.code_digest() and document["parameters"]["records"] == 4


def test_a_refused_record_and_an_infinite_error_bar_round_trip(tiny):
    document = json.loads((tiny / "tiny.json").read_text())
    document["answers"]["white"]["turning points"]["R"][0] = math.nan
    (tiny / "tiny.json").write_text(json.dumps(document))
    document["answers"]["white"]["turning points"]["se"][1] = math.inf
    (tiny / "tiny.json").write_text(json.dumps(document))
    answer = stored.load("tiny", store=tiny)["white"]["turning points"]
    assert math.isnan(answer["R"][0]) and answer["se"][1] == math.inf


def test_a_stale_or_missing_study_is_refused_with_the_command_that_remakes_it(tiny, monkeypatch):
    with pytest.raises(stored.StaleStudy, match="has not been made: run `make studies`"):
        stored.load("tiny", store=tiny / "elsewhere")
    monkeypatch.setattr(stored, "code_digest", lambda root=stored.ROOT: "0" * 64)
    with pytest.raises(stored.StaleStudy, match="made by other code .*make studies"):
        stored.load("tiny", store=tiny)
    assert stored.stale(store=tiny) == list(stored.STUDIES)
    monkeypatch.undo()
    monkeypatch.setitem(stored.STUDIES, "tiny", {**TINY, "records": 5})
    with pytest.raises(stored.StaleStudy, match="other parameters"):
        stored.load("tiny", store=tiny)
    with pytest.raises(ValueError, match="study must be one of"):
        stored.load("nonesuch", store=tiny)


def test_the_check_agrees_with_a_fresh_study_and_catches_a_changed_answer(tiny):
    found = stored.load("tiny", store=tiny)
    good = stored.check("tiny", found, per_case=2, seed=1)
    assert good.agree and good.records == 2 * len(CASES) and good.total == 4 * len(CASES)
    assert "agree with the stored answers" in str(good)
    index = np.sort(np.random.default_rng(1).choice(4, size=2, replace=False))
    moved = stored.load("tiny", store=tiny)
    answer = moved["gaps"]["lsq (paper)"]
    answer["R"][index[0]] += 1e-3 * answer["se"][index[0]]          # ten times the tolerance
    bad = stored.check("tiny", moved, per_case=2, seed=1)
    assert not bad.agree and bad.largest["lsq (paper)"]["R"] == pytest.approx(1e-3, rel=1e-6)
    assert "DO NOT agree" in str(bad)
    flipped = stored.load("tiny", store=tiny)
    flipped["white"]["turning points"]["warned"][index[1]] ^= True
    assert not stored.check("tiny", flipped, per_case=2, seed=1).agree
    with pytest.raises(ValueError, match="per_case must be an integer from 1 to 4"):
        stored.check("tiny", found, per_case=5)


def test_a_failed_make_leaves_the_old_file_and_a_symlink_is_never_replaced(tiny, monkeypatch):
    before = (tiny / "tiny.json").read_bytes()

    def broken(**_):
        raise RuntimeError("the study failed")

    monkeypatch.setattr(dp, "answers", broken)
    with pytest.raises(RuntimeError, match="the study failed"):
        stored.make("tiny", store=tiny)
    assert (tiny / "tiny.json").read_bytes() == before and sorted(os.listdir(tiny)) == ["tiny.json"]
    monkeypatch.undo()
    monkeypatch.setitem(stored.STUDIES, "tiny", TINY)
    (tiny / "target.json").write_text("{}")
    os.replace(tiny / "tiny.json", tiny / "kept.json")
    os.symlink(tiny / "target.json", tiny / "tiny.json")
    with pytest.raises(ValueError, match="not a regular file"):
        stored.make("tiny", store=tiny)
    assert (tiny / "target.json").read_text() == "{}"


def test_the_committed_studies_are_made_by_this_code():
    """The chapters refuse a stale study; this says so first, with the command that remakes it."""
    from gyrobook import estimator_sets

    for name in stored.STUDIES:
        found = stored.load(name)
        study = stored.STUDIES[name]
        if study.get("maker") == "monte_carlo":
            assert found.estimator.unique().tolist() == list(estimator_sets.SETS[study["set"]]())
            assert found.periods.unique().tolist() == list(study["periods"]) and len(found.record.unique()) == study["records"]
            continue
        cases = study["cases"]
        assert set(found) == set(getattr(dp, cases) if isinstance(cases, str) else cases)


def test_the_command_makes_only_what_is_stale(tiny, monkeypatch, capsys):
    monkeypatch.setattr(stored, "STORE", tiny)
    before = (tiny / "tiny.json").stat().st_mtime_ns
    assert stored.main(["tiny"]) == 0
    assert "tiny is up to date" in capsys.readouterr().out and (tiny / "tiny.json").stat().st_mtime_ns == before
    assert stored.main(["tiny", "--force"]) == 0
    assert "wrote " in capsys.readouterr().out and (tiny / "tiny.json").read_bytes() != b""
    with pytest.raises(SystemExit):
        stored.main(["nonesuch"])


# --- the Monte Carlo studies of experiment.monte_carlo (chapters 4 and 5) ------------------------------

TINY_MC = {"maker": "monte_carlo", "set": "tiny", "periods": (0.5, 1.5), "records": 5, "seed": 3, "sources": None,
           "searched": ("joint",)}


def _tiny_set():
    from gyrograv import classical
    from gyrograv.studies import experiment as E

    dt = 1.0
    return {"LSQ": E.LSQ(dt), "turning points": E.PerRecord(classical.fit_turning_points, dt), "joint": E.Joint(dt)}


@pytest.fixture(scope="module")
def made_mc(tmp_path_factory):
    """A Monte Carlo study of five records at two observation times (turning points refuse half a period), made once."""
    from gyrobook import estimator_sets

    folder = tmp_path_factory.mktemp("made_mc")
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(stored.STUDIES, "tiny-mc", TINY_MC)
        patch.setitem(estimator_sets.SETS, "tiny", _tiny_set)
        stored.make("tiny-mc", store=folder)
    return (folder / "tiny-mc.json").read_bytes()


@pytest.fixture
def tiny_mc(made_mc, monkeypatch, tmp_path):
    from gyrobook import estimator_sets

    monkeypatch.setitem(stored.STUDIES, "tiny-mc", TINY_MC)
    monkeypatch.setitem(estimator_sets.SETS, "tiny", _tiny_set)
    (tmp_path / "tiny-mc.json").write_bytes(made_mc)
    return tmp_path


def test_a_made_monte_carlo_study_loads_as_the_table_monte_carlo_returns(tiny_mc):
    from gyrograv.model.scenario import NOMINAL
    from gyrograv.studies import experiment as E

    found = stored.load("tiny-mc", store=tiny_mc)
    direct = E.monte_carlo(NOMINAL, _tiny_set(), [0.5, 1.5], records=5, seed=3)
    assert found.equals(direct)
    assert found[(found.estimator == "turning points") & (found.periods == 0.5)].R.isna().all()   # refused, stored as NaN
    document = json.loads((tiny_mc / "tiny-mc.json").read_text())
    assert document["parameters"]["estimators"]["turning points"] == (
        "PerRecord(method=gyrograv.estimators.classical.fit_turning_points, dt=1.0)")


def test_a_stale_monte_carlo_study_or_one_of_other_estimators_is_refused(tiny_mc, monkeypatch):
    from gyrobook import estimator_sets
    from gyrograv.studies import experiment as E

    monkeypatch.setattr(stored, "code_digest", lambda root=stored.ROOT: "0" * 64)
    with pytest.raises(stored.StaleStudy, match="made by other code .*make studies"):
        stored.load("tiny-mc", store=tiny_mc)
    monkeypatch.undo()
    monkeypatch.setitem(stored.STUDIES, "tiny-mc", TINY_MC)
    monkeypatch.setitem(estimator_sets.SETS, "tiny", lambda: {**_tiny_set(), "joint": E.Joint(1.0, {"disturbance": True})})
    with pytest.raises(stored.StaleStudy, match="other parameters.*make studies"):
        stored.load("tiny-mc", store=tiny_mc)


def test_the_monte_carlo_check_agrees_and_catches_a_moved_or_refused_answer(tiny_mc):
    found = stored.load("tiny-mc", store=tiny_mc)
    good = stored.check("tiny-mc", found, per_case=2, seed=1)
    assert good.agree and good.records == 4 and good.total == 10
    assert "4 of the 10 records of each estimator recomputed (2 at each of the 2 observation times" in str(good)
    index = np.sort(np.random.default_rng(1).choice(5, size=2, replace=False))
    lsq = (found.estimator == "LSQ") & (found.periods == 1.5)
    spread = found[lsq].R.std(ddof=0)
    moved = found.copy()
    moved.loc[moved.index[lsq][index[0]], "R"] += 1e-7 * spread               # ten times the tolerance
    bad = stored.check("tiny-mc", moved, per_case=2, seed=1)
    assert not bad.agree and bad.largest["LSQ"]["R"] == pytest.approx(1e-7, rel=1e-3) and "DO NOT agree" in str(bad)
    refused = found.copy()
    refused.loc[refused.index[(found.estimator == "joint") & (found.periods == 0.5)][index[1]], "R"] = np.nan
    assert not stored.check("tiny-mc", refused, per_case=2, seed=1).agree
    skipped = stored.check("tiny-mc", moved, per_case=2, seed=1, skip=("LSQ",))
    assert skipped.agree and "LSQ" not in skipped.largest and "each estimator but LSQ" in str(skipped)
    with pytest.raises(ValueError, match="skip must name some"):
        stored.check("tiny-mc", found, skip=("LSQ", "turning points", "joint"))
    with pytest.raises(ValueError, match="per_case must be an integer from 1 to 5"):
        stored.check("tiny-mc", found, per_case=6)


def test_a_failed_monte_carlo_make_leaves_the_old_file(tiny_mc, monkeypatch):
    from gyrograv.studies import experiment as E

    before = (tiny_mc / "tiny-mc.json").read_bytes()

    def broken(*_, **__):
        raise RuntimeError("the study failed")

    monkeypatch.setattr(E, "monte_carlo", broken)
    with pytest.raises(RuntimeError, match="the study failed"):
        stored.make("tiny-mc", store=tiny_mc)
    assert (tiny_mc / "tiny-mc.json").read_bytes() == before and sorted(os.listdir(tiny_mc)) == ["tiny-mc.json"]
    os.replace(tiny_mc / "tiny-mc.json", tiny_mc / "kept.json")
    os.symlink(tiny_mc / "kept.json", tiny_mc / "tiny-mc.json")
    with pytest.raises(ValueError, match="not a regular file"):
        stored.make("tiny-mc", store=tiny_mc)
    assert (tiny_mc / "kept.json").read_bytes() == before


def test_chapter_5s_compensation_answers_are_checked_here():
    """Chapter 5 checks every estimator of its study but the compensation, whose closed-form error terms
    sympy derives when first used in a process (4.4 CPU-seconds measured); the unit tests have derived them
    (tests/test_compensation.py, test_experiment.py), so its stored answers are checked here."""
    found = stored.load("ch5-comparison")
    others = tuple(name for name in found.estimator.unique() if name != "LSQ + compensation (instrument)")
    with ThreadPoolExecutor(1) as here:   # in this process, whose derivation forked workers may not share
        result = stored.check("ch5-comparison", found, skip=others, executor=here)
    assert result.agree, result.largest
    assert list(result.largest) == ["LSQ + compensation (instrument)"]
