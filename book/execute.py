"""Execute the book's notebooks into the jupyter-cache that `make book` renders from, side by side.

    python book/execute.py CACHE NOTEBOOK [NOTEBOOK ...]

Jupyter Book executes the notebooks of a book one after another. This script executes every
notebook that the cache does not hold yet, in one process per core (jupyter-cache's
``local-parallel`` executor, each in its own folder, as the book build would), then the
scorecard, which reads the records the chapters write, so that the build that follows
(``execute_notebooks: cache``) finds all of them executed and only renders.

The cache is valid only for the library, the environment and the records it was made with:
jupyter-cache matches a notebook by its code alone, so a changed library would otherwise be
rendered from stale outputs. The cache therefore carries a digest of ``gyrograv/``, the book's
tooling ``book/gyrobook/``, ``environment.txt``, ``book/results/`` and the stored studies ``book/studies/`` (taken after the execution,
since the chapters rewrite their records), and is emptied when that digest changes.

It prints which notebooks it executed and which it took from the cache, and exits non-zero,
with the failing notebook's traceback, if any notebook fails.
"""

from __future__ import annotations

import hashlib
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DIGESTED = ("gyrograv", "book/gyrobook", "environment.txt", "book/results", "book/studies")
READERS = ("scorecard",)
"""Notebooks that read the records (``book/results``) the chapters write: executed after them."""


def digest() -> str:
    """SHA-256 over the files the notebooks' outputs depend on besides their own code."""
    h = hashlib.sha256()
    for name in DIGESTED:
        path = ROOT / name
        files = sorted(p for p in path.rglob("*") if p.is_file() and "__pycache__" not in p.parts) if path.is_dir() else [path]
        for f in files:
            h.update(str(f.relative_to(ROOT)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    from jupyter_cache import get_cache
    from jupyter_cache.executors import load_executor

    folder = Path(argv[0])
    stamp = folder / "gyrograv-digest"
    now = digest()
    if folder.exists() and (not stamp.exists() or stamp.read_text() != now):
        print(f"execute: the library, environment or records changed since {folder} was filled: emptying it")
        shutil.rmtree(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cache = get_cache(str(folder))
    notebooks = [str(Path(nb).resolve()) for nb in argv[1:]]
    for nb in notebooks:
        cache.add_nb_to_project(nb)
    # the chapters first, side by side; then the notebooks that read the records they write (the scorecard)
    readers = [nb for nb in notebooks if Path(nb).stem in READERS]
    executor = load_executor("local-parallel", cache)
    result = executor.run_and_cache(filter_uris=[nb for nb in notebooks if nb not in readers], timeout=900,
                                    allow_errors=False)
    if readers:
        late = load_executor("local-serial", cache).run_and_cache(filter_uris=readers, timeout=900, allow_errors=False)
        for name in ("succeeded", "excepted", "errored"):
            getattr(result, name).extend(getattr(late, name))
    stamp.write_text(digest())  # after the chapters have rewritten their records
    executed = set(result.all())
    for nb in notebooks:
        where = "executed" if nb in result.succeeded else "FAILED" if nb in executed else "from the cache"
        print(f"execute: {Path(nb).relative_to(ROOT)}: {where}")
    failed = result.excepted + result.errored
    for nb in failed:
        record = cache.get_project_record(nb)
        print(f"\n{Path(nb).relative_to(ROOT)} failed:\n{record.traceback}", file=sys.stderr)
    print(f"execute: {len(result.succeeded)} notebook(s) executed, {len(notebooks) - len(executed)} taken from the "
          f"cache in {folder}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
