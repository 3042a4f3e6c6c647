"""Tests for gyrograv.scorecard, and for the committed scorecard: every claim has one record, every
record points at a section that exists, and the scorecard page shows exactly what the records say."""

import json
import pathlib

import pytest

from gyrobook import scorecard as S

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESULTS = ROOT / "book" / "results"


def record_all(folder):
    for c in S.CLAIMS:
        S.record(c.id, "confirmed", f"evidence for {c.id}", chapter="01-model-and-lsq", section="ch1-x", directory=folder)
    for a in S.ADDITIONS:
        S.record(a, "added", f"number for {a}", chapter="06-cost", section="ch6-y", directory=folder)


def test_record_load_and_table(tmp_path):
    record_all(tmp_path)
    records = S.load(tmp_path)
    assert set(records) == {c.id for c in S.CLAIMS} | set(S.ADDITIONS)
    text = S.table(records)
    assert text.count("\n") == len(S.CLAIMS) + 1  # header, rule, one row per claim
    for c in S.CLAIMS:
        assert c.says in text and f"evidence for {c.id}" in text
    assert "{numref}`§%s <ch1-x>`" in text
    assert "{numref}`§%s <ch6-y>`" in S.additions_table(records)
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave nothing behind


def test_load_refuses_a_missing_or_foreign_record(tmp_path):
    record_all(tmp_path)
    (tmp_path / "solvability.json").unlink()
    with pytest.raises(ValueError, match="no record yet for \\['solvability'\\]"):
        S.load(tmp_path)
    record_all(tmp_path)
    (tmp_path / "stray.json").write_text(json.dumps({"claim": "stray"}))
    with pytest.raises(ValueError, match="not a record of a known claim"):
        S.load(tmp_path)


@pytest.mark.parametrize("kwargs, message", [
    (dict(claim="wind"), "unknown claim"),
    (dict(verdict="probably"), "verdict must be one of"),
    (dict(claim="joint-estimator", verdict="confirmed"), "verdict must be one of \\['added'\\]"),
    (dict(evidence="  "), "evidence must be"),
    (dict(section="ch1 x|y"), "section must be a plain label"),
    (dict(chapter=""), "chapter must be a plain label"),
])
def test_record_validates(tmp_path, kwargs, message):
    args = dict(claim="solvability", verdict="confirmed", evidence="n >= 3", chapter="01-model-and-lsq", section="ch1-x")
    args.update(kwargs)
    claim, verdict, evidence = args.pop("claim"), args.pop("verdict"), args.pop("evidence")
    with pytest.raises(ValueError, match=message):
        S.record(claim, verdict, evidence, directory=tmp_path, **args)


def test_results_directory_is_found_from_inside_the_repository(tmp_path):
    assert S.results_directory(ROOT / "notebooks") == RESULTS
    with pytest.raises(ValueError, match="no book/_config.yml"):
        S.results_directory(tmp_path)


# --- the committed scorecard ---------------------------------------------------------------


def test_every_claim_has_a_record_that_points_at_a_real_section():
    records = S.load(RESULTS)
    for claim, entry in records.items():
        notebook = ROOT / "notebooks" / f"{entry['chapter']}.ipynb"
        assert notebook.is_file(), f"{claim}: no chapter {entry['chapter']}"
        markdown = "".join("".join(c["source"]) for c in json.loads(notebook.read_text())["cells"] if c["cell_type"] == "markdown")
        assert f"({entry['section']})=" in markdown, f"{claim}: {entry['section']} is not a section target of {notebook.name}"
        assert f'scorecard.decide("{claim}"' in notebook.read_text().replace('\\"', '"'), f"{claim}: {notebook.name} does not decide it"


def test_the_scorecard_page_shows_what_the_records_say():
    cells = json.loads((ROOT / "notebooks" / "scorecard.ipynb").read_text())["cells"]
    shown = ["".join(o["data"]["text/markdown"]) for c in cells if c["cell_type"] == "code"
             for o in c["outputs"] if "text/markdown" in o.get("data", {})]
    records = S.load(RESULTS)
    assert shown[0] == S.table(records) and shown[-1] == S.additions_table(records)
    # between them the sensitivity section: its grids, and its table (recomputed by nbval, which
    # executes the page and compares this stored output; here only its shape)
    from gyrograv.studies import sensitivity
    assert len(shown) == 4 and shown[1] == sensitivity.ranges()
    assert shown[2].startswith("| verdict | the number it rests on |") and shown[2].count("\n") > len(sensitivity.QUANTITIES)


def test_the_scorecard_page_explains_every_verdict():
    cells = json.loads((ROOT / "notebooks" / "scorecard.ipynb").read_text())["cells"]
    legend = " ".join("".join(cells[0]["source"]).split())   # the page's opening cell, line breaks as spaces
    for verdict in S.VERDICTS:
        assert f"**{verdict}**" in legend, f"the scorecard page does not say what {verdict!r} means"


def test_a_verdict_on_a_reconstruction_says_so():
    records = S.load(RESULTS)
    for claim, entry in records.items():
        if entry["verdict"] == "confirmed as reconstructed":
            assert "reconstruction" in entry["evidence"], f"{claim}: the evidence does not say what was reconstructed"


def test_decide_computes_records_prints_and_asserts(tmp_path, capsys):
    checks = {"one thing holds": True, "another does not": False}
    entry = S.decide("solvability", checks, expect="confirmed within limits", evidence="n = 3",
                     chapter="01-model-and-lsq", section="ch1-x", directory=tmp_path)
    assert entry["verdict"] == "confirmed within limits"
    assert json.loads((tmp_path / "solvability.json").read_text())["verdict"] == "confirmed within limits"
    out = capsys.readouterr().out
    assert "scorecard, solvability: confirmed within limits: n = 3" in out
    assert "one thing holds: yes" in out and "another does not: no" in out
    for held, verdict in (((True, True), "confirmed"), ((False, False), "not confirmed")):
        assert S.decide("closed-form-sums", dict(zip("ab", held)), expect=verdict, evidence="e", chapter="c", section="s",
                        directory=tmp_path)["verdict"] == verdict
    custom = ("confirmed as reconstructed", "not confirmed", "not confirmed")
    assert S.decide("error-formulas", {"a": True}, verdicts=custom, expect="confirmed as reconstructed", evidence="e",
                    chapter="c", section="s", directory=tmp_path)["verdict"] == "confirmed as reconstructed"


def test_decide_refuses_a_verdict_the_text_does_not_give_and_writes_nothing(tmp_path):
    with pytest.raises(AssertionError, match=r"the checks give 'confirmed within limits', the text says 'confirmed'.*failing: \['b'\]"):
        S.decide("solvability", {"a": True, "b": False}, expect="confirmed", evidence="e", chapter="c", section="s", directory=tmp_path)
    with pytest.raises(AssertionError, match="'not shown'"):
        S.decide("cramer-rao", {"a": False}, expect="added", evidence="e", chapter="c", section="s", directory=tmp_path)
    assert not list(tmp_path.iterdir())
    with pytest.raises(ValueError, match="checks"):
        S.decide("solvability", {}, expect="confirmed", evidence="e", chapter="c", section="s", directory=tmp_path)


def test_chapter_table_shows_the_chapter_records_in_claim_order(tmp_path):
    record_all(tmp_path)
    S.record("solvability", "not confirmed", "e", chapter="02-x", section="ch2-a", directory=tmp_path)
    S.record("three-periods", "contradicted", "e", chapter="02-x", section="ch2-b", directory=tmp_path)
    lines = S.chapter_table("02-x", directory=tmp_path).splitlines()
    assert len(lines) == 4 and "**not confirmed**" in lines[2] and "**contradicted**" in lines[3] and "ch2-b" in lines[3]
    with pytest.raises(ValueError, match="no records of chapter"):
        S.chapter_table("99-none", directory=tmp_path)


def test_chapter_verdict_tables_are_computed_not_typed():
    """The chapters that close with a verdict table render it from the records (gyrograv.book.verdicts)."""
    for name in ("01-model-and-lsq", "03-error-terms"):
        cells = json.loads((ROOT / "notebooks" / f"{name}.ipynb").read_text())["cells"]
        typed = [c for c in cells if c["cell_type"] == "markdown" and "| verdict" in "".join(c["source"])]
        assert not typed, f"{name} types a verdict table by hand"
        assert any("verdicts(CHAPTER)" in "".join(c["source"]) for c in cells if c["cell_type"] == "code")
