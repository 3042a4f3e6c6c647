"""Chapter 7's stored studies (book/gyrobook/stored.py): made by the code, refused when stale, checked against it."""

import json
import math
import os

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
    for name in stored.STUDIES:
        found = stored.load(name)
        cases = stored.STUDIES[name]["cases"]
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
