"""The README's first two minutes hold: its findings are the book's recorded numbers, its sample
output is what the tool prints, and its library examples run."""

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
RESULTS = ROOT / "book" / "results"


def section(title):
    start = README.index(f"## {title}")
    end = README.find("\n## ", start + 1)
    return README[start:end if end > 0 else None]


@pytest.mark.parametrize("claim, quoted", [
    ("lsq-kf-adequate", ["11.9''"]),
    ("joint-estimator", ["11.9''", "3.8''", "0.101''", "1.09 times"]),
    ("real-recordings", ["92%", "90%", "1.52 times", "2.24 times"]),
    ("twofold-gain", ["×1.77"]),
    ("outside-the-family", ["94%", "96%", "92%", "88%", "59%"]),
    ("real-gyro-run", ["within 0.5''"]),
])
def test_findings_are_the_books_recorded_numbers(claim, quoted):
    found = section("What the book found").replace(" %", "%").replace("\n", " ")
    evidence = json.loads((RESULTS / f"{claim}.json").read_text())["evidence"]
    for text in quoted:
        assert text in evidence, (claim, text)
        assert text in found, text


def test_sample_output_is_what_the_tool_prints():
    from gyrograv import sample
    from gyrograv.cli import command as cli

    import contextlib
    import io

    quoted = re.findall(r"^#   (R|standard error)\s+(\S+ arcsec)$", section("Fit your recording"), re.M)
    assert len(quoted) == 2
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert cli.main([str(sample.sample_path()), "--period", "420", "--units", "arcsec"]) == 0
    for name, value in quoted:
        assert re.search(rf"^{name}\s+{re.escape(value)}$", out.getvalue(), re.M), (name, value)
    assert "true R is 60''" in README and sample.sample_parameters()["true_R_arcsec"] == 60


def test_library_examples_run():
    blocks = re.findall(r"```python\n(.*?)```", section("Using the library"), re.S)
    assert len(blocks) == 2
    namespace = {}
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        for code in blocks:
            exec(compile(code, "README.md", "exec"), namespace)
    fit = namespace["fit"]
    assert fit.method == "joint" and abs(fit.R / 4.84813681109536e-06 - 60) < 3 * fit.standard_error / 4.84813681109536e-06 + 0.05
    assert namespace["fits"] and len(namespace["fits"]) == 100
