"""Tests for gyrograv.book and for what it keeps true of the notebooks: no library code in them, no
execution timestamps stored, and a MyST twin of each that says what the notebook says."""

import ast
import json
import pathlib
import shutil

import pytest

from gyrobook import book

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def code_sources(path):
    return [("".join(c["source"]), i) for i, c in enumerate(json.loads(path.read_text())["cells"]) if c["cell_type"] == "code"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebooks_define_no_functions(path):
    """The library computes; notebooks explain: no def, class or lambda in a notebook's cells."""
    found = []
    for source, index in code_sources(path):
        tree = ast.parse("\n".join(line for line in source.splitlines() if not line.lstrip().startswith(("%", "!"))))
        found += [f"cell {index}: {type(node).__name__} at line {node.lineno}" for node in ast.walk(tree)
                  if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef | ast.Lambda)]
    assert not found, f"{path.name} defines functions: {found}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebooks_store_no_execution_timestamps(path):
    cells = json.loads(path.read_text())["cells"]
    stamped = [i for i, c in enumerate(cells) if set(c.get("metadata", {})) & set(book.INCIDENTAL_METADATA)]
    assert not stamped, f"{path.name}: cells {stamped} carry execution timestamps; run `make notebooks`"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_notebook_has_a_twin_in_sync(path):
    twin = book.twin_path(path)
    assert twin.is_file(), f"{path.name} has no MyST twin {twin.relative_to(ROOT)}; run `make notebooks`"
    assert twin.read_text(encoding="utf-8") == book.twin_text(path), \
        f"{twin.relative_to(ROOT)} differs from {path.name}; run `make notebooks` (or edit the notebook, not the twin)"


def test_no_twin_without_its_notebook():
    twins = {p.stem for p in (ROOT / "notebooks" / "myst").glob("*.md")}
    assert twins == {p.stem for p in NOTEBOOKS}


def test_the_twin_holds_sources_and_captions_but_no_outputs():
    path = ROOT / "notebooks" / "04-lsq-vs-kalman.ipynb"
    text = book.twin_text(path)
    assert "experiment.monte_carlo(" in text and "fig-ch4-exact-model" in text    # code and the figure's caption options
    assert "MSE / CRLB(frequency known) at 3 T0 =" in text                         # the f-string, in the source
    outputs = [o for c in json.loads(path.read_text())["cells"] if c["cell_type"] == "code" for o in c["outputs"]
               if o["output_type"] == "stream"]
    assert outputs and outputs[0]["text"][0].strip() not in text                   # but not what it printed


def test_sync_strips_timestamps_and_writes_the_twin(tmp_path):
    source = ROOT / "notebooks" / "02-nonlinear-pendulum.ipynb"
    copy = tmp_path / source.name
    shutil.copy(source, copy)
    notebook = json.loads(copy.read_text())
    notebook["cells"][1]["metadata"]["execution"] = {"iopub.status.busy": "2026-12-15T07:38:54.076712Z"}
    copy.write_text(json.dumps(notebook, indent=1, sort_keys=True, ensure_ascii=False) + "\n")
    assert set(book.sync([copy])) == {copy, book.twin_path(copy)}
    assert "execution" not in json.loads(copy.read_text())["cells"][1]["metadata"]
    assert copy.read_text() == source.read_text()                      # what nbformat writes, byte for byte
    assert book.twin_path(copy).read_text() == book.twin_text(source)
    assert book.sync([copy]) == []                                     # nothing left to do


def test_strip_execution_metadata_keeps_everything_else():
    notebook = {"cells": [{"metadata": {"execution": {}, "ExecuteTime": {}, "mystnb": {"figure": {"name": "x"}}, "tags": ["a"]}}]}
    assert book.strip_execution_metadata(notebook)
    assert notebook["cells"][0]["metadata"] == {"mystnb": {"figure": {"name": "x"}}, "tags": ["a"]}
    assert not book.strip_execution_metadata(notebook)


def test_main_needs_notebooks(capsys):
    assert book.main([]) == 2 and "usage" in capsys.readouterr().err
