"""Book tooling: what the chapters use to show their results, and nothing a fit needs.

The library computes; the notebooks explain. What a chapter needs beyond the library's
results is only how to display them: :func:`show` typesets a line of mixed LaTeX and sympy
expressions, and :func:`verdicts` renders the chapter's verdicts from its recorded files (so no
chapter types a verdict table by hand). The scorecard writer is :mod:`gyrograv.scorecard`.
"""
from __future__ import annotations

__all__ = ["show", "verdicts", "strip_execution_metadata", "twin_path", "twin_text", "sync", "INCIDENTAL_METADATA", "TWIN_FORMAT"]


def show(*parts) -> None:
    """Display one typeset line: strings are LaTeX as written, anything else goes through ``sympy.latex``."""
    import sympy as sp
    from IPython.display import Math, display
    display(Math(" ".join(p if isinstance(p, str) else sp.latex(p) for p in parts)))


def verdicts(chapter: str, directory=None) -> None:
    """Display the verdicts ``chapter`` recorded (:func:`gyrograv.scorecard.chapter_table`) as a Markdown table."""
    from IPython.display import Markdown, display

    from .scorecard import chapter_table
    display(Markdown(chapter_table(chapter, directory=directory)))


# --- reviewable notebooks ----------------------------------------------------------------------
# A notebook's diff should show what changed and nothing else. Executing a notebook stamps each
# cell with timestamps (``metadata.execution``); they are incidental and stripped. Each notebook
# has a MyST-markdown twin (jupytext) under ``notebooks/myst/``: its sources, cell options and
# figure captions as text, without outputs, which is what a reviewer reads. ``make notebooks``
# does both; tests/test_book.py fails when a notebook carries timestamps or differs from its twin.

INCIDENTAL_METADATA = ("execution", "ExecuteTime")
"""Cell metadata keys that record when a cell ran, not what it says."""

TWIN_FORMAT = "md:myst"
"""The jupytext format of the twins."""


def strip_execution_metadata(notebook: dict) -> bool:
    """Remove :data:`INCIDENTAL_METADATA` from every cell of a notebook (a dict, changed in place).
    Returns whether anything was removed."""
    changed = False
    for cell in notebook.get("cells", []):
        meta = cell.get("metadata", {})
        for key in INCIDENTAL_METADATA:
            if key in meta:
                del meta[key]
                changed = True
    return changed


def twin_path(notebook_path):
    """Where the MyST twin of ``notebooks/NAME.ipynb`` lives: ``notebooks/myst/NAME.md``."""
    from pathlib import Path
    path = Path(notebook_path)
    return path.parent / "myst" / (path.stem + ".md")


def twin_text(notebook_path) -> str:
    """The MyST-markdown text of a stored notebook, as its twin must read (no outputs)."""
    import jupytext
    return jupytext.writes(jupytext.read(notebook_path), fmt=TWIN_FORMAT)


def sync(paths) -> list:
    """Strip execution timestamps from each notebook and (re)write its twin. Returns the files written."""
    from pathlib import Path

    import nbformat
    written = []
    for path in map(Path, paths):
        notebook = nbformat.read(path, as_version=nbformat.NO_CONVERT)
        if strip_execution_metadata(notebook):
            nbformat.write(notebook, path)
            written.append(path)
        twin, text = twin_path(path), twin_text(path)
        if not twin.is_file() or twin.read_text(encoding="utf-8") != text:
            twin.parent.mkdir(exist_ok=True)
            twin.write_text(text, encoding="utf-8")
            written.append(twin)
    return written


def main(argv=None) -> int:
    """``python -m gyrograv.book NOTEBOOK...``: :func:`sync` them, printing what was written."""
    import sys
    paths = sys.argv[1:] if argv is None else argv
    if not paths:
        print("usage: python -m gyrobook.book NOTEBOOK.ipynb ...", file=sys.stderr)
        return 2
    for path in sync(paths):
        print("wrote", path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
