"""The reproduction scorecard: each claim of the paper, our verdict, the number behind it, where it is shown.

The chapters decide the verdicts: right after the cell whose asserts hold a verdict, a chapter
calls :func:`record` with the verdict that its asserts established and the evidence as a
sentence formatted from the numbers it computed. Each call writes one small JSON file into the
book's results folder (``book/results``, found from the working directory, or ``directory=``).
The scorecard page (the book's second page, executed after every chapter) renders them with
:func:`load` and :func:`table`; nothing in it is typed by hand except the paper's claims
themselves, listed here in :data:`CLAIMS` with the section of the paper they come from.

The files are committed with the book, so that ``git diff book/results`` shows a changed
verdict or number; ``tests/test_scorecard.py`` checks that every claim has exactly one record
and that the scorecard's stored output is what the records give.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Claim", "CLAIMS", "VERDICTS", "ADDITIONS", "record", "decide", "load", "results_directory", "table",
           "additions_table", "chapter_table"]

VERDICTS = (
    "confirmed",
    "confirmed as reconstructed",
    "confirmed and sharpened",
    "confirmed within limits",
    "not confirmed",
    "contradicted",
    "cannot be tested",
)
"""What a verdict may say. *As reconstructed*: the paper's own formula did not survive, and what
is confirmed is our reconstruction of it (the evidence says so). *Within limits*: true under the
conditions the chapter states, or in part, and false beyond them (the evidence says which)."""


@dataclass(frozen=True)
class Claim:
    """A claim of the paper: an identifier, where in the paper it is, and what it says."""

    id: str
    where: str
    says: str


CLAIMS = (
    Claim("solvability", "body, (7)", "the normal equations (6) are uniquely solvable when $\\alpha \\ne k\\pi$ and $\\alpha \\ne (1/2 + 2k)\\pi$"),
    Claim("closed-form-sums", "body, (8)", "the sums of the normal matrix have the closed forms (8)"),
    Claim("approximate-solution", "body, before (9)", "the approximate motion has the frequency $p = \\omega_0(1 - A_0^2/16)$ and a third harmonic $A_1 = A_0^3/192$, each decaying as the paper writes"),
    Claim("cofactor-solution", "body, after (8)", "Cramer's rule gives $\\hat R$ in the closed form printed after (8), with the coefficients $k_1, k_2, k_3$ and $K$"),
    Claim("error-formulas", "body, (11)-(13)", "first-order error terms of the five sources follow from (9), (10) and Cramer's rule (the formulas (11)–(13) themselves are lost)"),
    Claim("compensation", "body, after (13)", "subtracting the computed terms from the signal removes the five errors"),
    Claim("confirmed-by-simulation", "conclusions", "digital simulation fully confirmed the analytically derived error formulas"),
    Claim("confirmed-by-experiment", "conclusions", "experimental studies fully confirmed the analytically derived error formulas"),
    Claim("optimal-ratio", "conclusions", "an optimal ratio between the observation time and the initial conditions exists"),
    Claim("monotonic-disturbance", "conclusions", "the disturbance error decreases monotonically with observation time, faster for a smaller time constant"),
    Claim("twofold-gain", "conclusions", "compensation improves accuracy and speed more than twofold"),
    Claim("three-periods", "conclusions", "the observation time must be at least $3T_0$"),
    Claim("lsq-kf-adequate", "conclusions", "comparative simulation confirmed that LSQ and the Kalman filter are adequate"),
    Claim("ten-to-thirty-mgal", "introduction", "the five sources can cause unacceptably large errors, 10…30 mGal"),
)

ADDITIONS = {
    "cramer-rao": "the Cramér–Rao bound as the yardstick",
    "joint-estimator": "an estimator that needs no compensation",
    "classical-baselines": "the classical turning-point and transit methods",
    "batched-cost": "every estimator measured against the cost floor",
    "real-recordings": "real recordings: time stamps as logged, coloured noise, spikes, and an honest standard error",
    "outside-the-family": "outside the fit's own model family (simulated): a drifting zero, a transient on coloured "
                          "noise, a large swing, 1/f noise, a slow wander",
    "real-gyro-run": "a real gyro run: turning-point readings of a Wild GAK1 reduced with honest standard errors",
}
"""What this book adds that the paper does not have, by id (each recorded by the chapter that shows it)."""

_IDS = {c.id for c in CLAIMS} | set(ADDITIONS)
_LABEL = re.compile(r"^[A-Za-z0-9_-]+$")


def results_directory(start=None) -> Path:
    """``book/results`` of the repository that contains ``start`` (default: the working directory)."""
    here = Path(start or os.getcwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "book" / "_config.yml").is_file():
            return folder / "book" / "results"
    raise ValueError(f"no book/_config.yml above {here}: pass directory= to say where the results go")


def record(claim: str, verdict: str, evidence: str, *, chapter: str, section: str, directory=None) -> dict:
    """Record a chapter's verdict on one claim (or one addition) of the scorecard.

    Parameters
    ----------
    claim : str
        An id of :data:`CLAIMS` or :data:`ADDITIONS`.
    verdict : str
        One of :data:`VERDICTS` (for an addition: ``"added"``).
    evidence : str
        One sentence with the number(s) behind the verdict, formatted from computed values.
    chapter : str
        The chapter's document name, e.g. ``"03-error-terms"``.
    section : str
        The label of the section that shows it: a MyST target ``(label)=`` above a heading of
        the chapter. Labels are global to the book, so they carry the chapter's prefix
        (``ch3-optimal-ratio``); the book build (``-n -W``) fails on one that does not exist.
    directory : path, optional
        Where to write; default :func:`results_directory`.

    Returns the record. The file is replaced atomically, so readers never see half of it.
    """
    if claim not in _IDS:
        raise ValueError(f"unknown claim {claim!r}; the scorecard knows {sorted(_IDS)}")
    allowed = ("added",) if claim in ADDITIONS else VERDICTS
    if verdict not in allowed:
        raise ValueError(f"verdict must be one of {list(allowed)}, got {verdict!r}")
    if not isinstance(evidence, str) or not evidence.strip():
        raise ValueError("evidence must be a sentence with the number behind the verdict")
    for name, value in (("chapter", chapter), ("section", section)):
        if not isinstance(value, str) or not _LABEL.match(value):
            raise ValueError(f"{name} must be a plain label (letters, digits, - and _), got {value!r}")
    entry = {"claim": claim, "verdict": verdict, "evidence": evidence.strip(), "chapter": chapter, "section": section}
    folder = Path(directory) if directory is not None else results_directory()
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{claim}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(entry, fh, indent=1, sort_keys=True)
            fh.write("\n")
        os.replace(tmp, folder / f"{claim}.json")
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return entry


def decide(claim: str, checks: dict, *, expect: str, evidence: str, chapter: str, section: str,
           verdicts: tuple = ("confirmed", "confirmed within limits", "not confirmed"), directory=None) -> dict:
    """Compute a verdict from named checks, record it, print it, and assert it is the one the text states.

    Parameters
    ----------
    claim : str
        An id of :data:`CLAIMS` or :data:`ADDITIONS`.
    checks : dict
        What the verdict rests on: a short statement -> whether it holds, each computed by the
        chapter (``{"the ratios tend to 1": ..., ...}``).
    expect : str
        The verdict the chapter's text gives. If the computed one differs, the call raises
        ``AssertionError`` naming the checks that failed, before anything is written: the text
        and the numbers can then not drift apart.
    evidence, chapter, section, directory
        As :func:`record`.
    verdicts : (if all hold, if some hold, if none hold)
        Default ("confirmed", "confirmed within limits", "not confirmed"). For an addition the
        verdict is "added", and every check must hold.

    Returns the record, as :func:`record`.
    """
    if not isinstance(checks, dict) or not checks or not all(isinstance(k, str) for k in checks):
        raise ValueError("checks must be a non-empty dict of statement -> bool")
    held = {name: bool(ok) for name, ok in checks.items()}
    if claim in ADDITIONS:
        verdict = "added" if all(held.values()) else "not shown"
    else:
        if len(verdicts) != 3:
            raise ValueError("verdicts must be (if all hold, if some hold, if none hold)")
        verdict = verdicts[0] if all(held.values()) else verdicts[2] if not any(held.values()) else verdicts[1]
    if verdict != expect:
        failed = [name for name, ok in held.items() if not ok]
        raise AssertionError(f"{claim}: the checks give {verdict!r}, the text says {expect!r}; "
                             f"failing: {failed or 'none'}; holding: {[n for n, ok in held.items() if ok] or 'none'}")
    entry = record(claim, verdict, evidence, chapter=chapter, section=section, directory=directory)
    print(f"scorecard, {entry['claim']}: {entry['verdict']}: {entry['evidence']}")
    print("  checks: " + "; ".join(f"{name}: {'yes' if ok else 'no'}" for name, ok in held.items()))
    return entry


def load(directory=None) -> dict:
    """Every record in the results folder, by claim id; raises if a claim or addition has none."""
    folder = Path(directory) if directory is not None else results_directory()
    records = {}
    for path in sorted(folder.glob("*.json")):
        entry = json.loads(path.read_text())
        if entry.get("claim") != path.stem or path.stem not in _IDS:
            raise ValueError(f"{path} is not a record of a known claim")
        records[path.stem] = entry
    missing = sorted(_IDS - set(records))
    if missing:
        raise ValueError(f"no record yet for {missing}: execute the chapters that decide them first")
    return records


def _link(entry: dict) -> str:
    """A numbered MyST reference to the section, "§3.4" (Markdown outputs are rendered as MyST)."""
    return f"{{numref}}`§%s <{entry['section']}>`"


def table(records: dict) -> str:
    """The scorecard as a Markdown table: claim, where in the paper, verdict, number, where shown."""
    lines = ["| the paper says | where | verdict | the number behind it | shown in |",
             "|---|---|---|---|---|"]
    for c in CLAIMS:
        e = records[c.id]
        lines.append(f"| {c.says} | {c.where} | **{e['verdict']}** | {e['evidence']} | {_link(e)} |")
    return "\n".join(lines)


def chapter_table(chapter: str, directory=None) -> str:
    """The verdicts one chapter recorded, as a Markdown table (claim, verdict, where shown), in the
    order of :data:`CLAIMS` then :data:`ADDITIONS`: for a chapter's closing summary, read from the
    records rather than typed."""
    folder = Path(directory) if directory is not None else results_directory()
    says = {c.id: c.says for c in CLAIMS} | ADDITIONS
    order = list(says)
    rows = []
    for path in sorted(folder.glob("*.json")):
        entry = json.loads(path.read_text())
        if entry.get("chapter") == chapter and entry.get("claim") in says:
            rows.append((order.index(entry["claim"]), f"| {says[entry['claim']]} | **{entry['verdict']}** | {_link(entry)} |"))
    if not rows:
        raise ValueError(f"no records of chapter {chapter!r} in {folder}")
    return "\n".join(["| the paper says | verdict | shown in |", "|---|---|---|"] + [row for _, row in sorted(rows)])


def additions_table(records: dict) -> str:
    """What the book adds, as a Markdown table: what, the number, where shown."""
    lines = ["| added | the number behind it | shown in |", "|---|---|---|"]
    for a, what in ADDITIONS.items():
        e = records[a]
        lines.append(f"| {what} | {e['evidence']} | {_link(e)} |")
    return "\n".join(lines)
