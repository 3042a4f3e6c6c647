"""gyrobook: the book's own tooling, off the library's import path (nothing in gyrograv imports it).

- :mod:`gyrobook.book`: typesetting, the chapters' verdict tables, the notebooks' MyST twins
  (``python -m gyrobook.book NOTEBOOK...``, run by ``make notebooks``);
- :mod:`gyrobook.scorecard`: the paper's claims and the verdicts the chapters record;
- :mod:`gyrobook.benchmarks`: the cost measurements of chapter 6 and ``make bench``;
- :mod:`gyrobook.sample`: the generator of the sample recording shipped in ``gyrograv/data``.

Installed with gyrograv by the same editable install (``make venv``; see ``pyproject.toml``).
"""
