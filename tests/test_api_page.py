"""The API reference page (book/api.md) covers the package's public names, and the book links it.

No book build: the page's autodoc directives are read as text. That the build renders them
cleanly (warnings as errors, nitpicky) is checked by the book build itself.
"""

import re
from pathlib import Path

import pytest

import gyrograv

ROOT = Path(__file__).resolve().parent.parent
BOOK = ROOT / "book"
API = (BOOK / "api.md").read_text()

# the directive that documents each kind of object, with its fully qualified name
DIRECTIVE = re.compile(r"^\.\. (autofunction|autoclass|autodata):: (gyrograv\.[\w.]+)\s*$", re.M)
DOCUMENTED = {name: kind for kind, name in DIRECTIVE.findall(API)}

# module-level constants: their docstrings live in the source, not on the object
DATA = {name for name in gyrograv.__all__ if not callable(getattr(gyrograv, name))}


def defining_module(name):
    value = getattr(gyrograv, name)
    if name in DATA:  # a float or a tuple has no __module__ of its own: the package's map says
        return f"gyrograv.{gyrograv._EXPORTS[name]}"
    return value.__module__


def documented_as(name):
    """Where book/api.md is to document gyrograv.<name>: under its defining module."""
    return f"{defining_module(name)}.{name}"


def test_data_constants_are_the_expected_ones():
    assert DATA == {"ARCSEC", "METHODS", "NOMINAL"}


@pytest.mark.parametrize("name", gyrograv.__all__)
def test_every_public_name_is_documented_under_its_module(name):
    target = documented_as(name)
    assert target in DOCUMENTED, f"book/api.md has no autodoc directive for {target}"
    expected = "autodata" if name in DATA else "autoclass" if isinstance(getattr(gyrograv, name), type) \
        else "autofunction"
    assert DOCUMENTED[target] == expected


def test_page_documents_nothing_twice_and_nothing_unknown():
    targets = [name for _, name in DIRECTIVE.findall(API)]
    assert len(targets) == len(set(targets))
    public = {documented_as(name) for name in gyrograv.__all__}
    assert set(targets) <= public


@pytest.mark.parametrize("name", sorted(set(gyrograv.__all__) - DATA))
def test_every_public_callable_has_a_docstring(name):
    value = getattr(gyrograv, name)
    assert (value.__doc__ or "").strip(), f"gyrograv.{name} has no docstring"


@pytest.mark.parametrize("name", sorted(DATA))
def test_every_public_constant_has_a_docstring_in_its_module(name):
    source = Path(gyrograv.__file__).parent.joinpath(*gyrograv._EXPORTS[name].split(".")).with_suffix(".py").read_text()
    assert re.search(rf'^{name} = .*\n"""\S', source, re.M), f"{name} has no docstring after its assignment"


def test_page_title_and_its_example_runs_as_printed(capsys):
    """The page's example is static text (the page executes nothing); here it runs, and prints what
    its comment says: the sample's R near its true 60''."""
    assert API.startswith("# API reference\n")
    assert "{code-cell}" not in API
    (code,) = re.findall(r"```python\n(.*?)```", API, re.S)
    assert "gg.fit_recording(psi, t, period=420)" in code
    exec(compile(code, "book/api.md", "exec"), {})
    printed = capsys.readouterr().out
    claimed = re.search(r"# R = ([\d.]+)'' \+/- ([\d.]+)''", code)
    assert claimed, "the example's comment states the result"
    assert f"{float(claimed.group(1)):.4g}'' +/- {float(claimed.group(2)):.2g}''" in printed, printed


def test_page_sections():
    sections = re.findall(r"^## (.+)$", API, re.M)
    assert sections[:2] == ["Fit a recording", "Read a recording file"] and "The yardstick" in sections


def test_page_is_in_the_toc_and_linked_from_the_intro():
    assert re.search(r"^\s*- file: book/api\s*$", (BOOK / "_toc.yml").read_text(), re.M)
    assert "{doc}`api`" in (BOOK / "intro.md").read_text()


def test_autodoc_and_napoleon_are_enabled():
    config = (BOOK / "_config.yml").read_text()
    for extension in ("sphinx.ext.autodoc", "sphinx.ext.napoleon"):
        assert re.search(rf"^\s*- {re.escape(extension)}\b", config, re.M), extension


def test_references_through_a_package_or_an_old_path_find_where_the_name_is_defined():
    """book/_ext/gyrograv_moved.py: the book's -n build resolves a reference that names an object where it is
    found (an old flat path, a package that re-exports its parts' names, a sibling part's unqualified name) at
    the module that defines it, under which this page documents it."""
    import sys

    sys.path.insert(0, str(BOOK / "_ext"))
    try:
        import gyrograv_moved as moved
    finally:
        sys.path.pop(0)
    joint = "gyrograv.estimators.joint"
    assert moved._moved("gyrograv.joint.fit_joint") == f"{joint}.fit_joint"
    assert moved._defined(f"{joint}.fit_joint", None) == f"{joint}.nonlinear.fit_joint"
    assert moved._defined("fit_joint", f"{joint}.batch") == f"{joint}.nonlinear.fit_joint"
    assert moved._defined("JointEstimate.fitted", f"{joint}.batch") == f"{joint}.results.JointEstimate.fitted"
    assert moved._defined("gyrograv.recordings.noise.NoiseModel.whitener", None) == \
        "gyrograv.recordings.noise.NoiseModel.whitener"
    assert moved._defined("no_such_name", f"{joint}.batch") is None
    assert moved._defined("fit_joint", "numpy") is None   # only gyrograv's names
    for name in ("fit_joint", "fit_joint_batch", "JointEstimate", "fit_joint_linearised", "JointBatch"):
        assert moved._defined(f"{joint}.{name}", None) in DOCUMENTED, name
