"""Every public definition of gyrograv has a numpydoc docstring with a runnable example (issue 27).

What is walked: the package and every public module under it (no part of its dotted name starts
with ``_``: ``gyrograv._validation`` and ``gyrograv.__main__`` are not walked); in each module,
the names of its ``__all__`` and every other function or class bound in it under a public name
and defined there (``__module__`` is the module: a name a module re-exports is checked where it
is defined, once); in each public class, the public methods, class and static methods and
properties that the class itself defines (inherited ones are checked in the class that
defines them; a NamedTuple's or a dataclass's fields are data, described in the class's
Attributes).

What is required:

- a public **function**: a ``Parameters`` section naming each of its parameters if it has any,
  a ``Returns`` (or ``Yields``) section if its body returns a value (a ``return`` with a value
  other than None, or a ``yield``), and an ``Examples`` section with at least one ``>>>``
  line (the doctests run in the test command: pyproject's ``--doctest-modules``);
- a public **class**: an ``Attributes`` or ``Parameters`` section that names every field of a
  dataclass or NamedTuple (its public ones) and every parameter of an ``__init__`` the class
  writes itself, and an ``Examples`` section with a ``>>>`` line;
- a public **method or property** of a public class: a docstring, and no more. The API page
  documents them under their class (``:members:``), whose Example is where their use is shown;
  a numpydoc section on every one-line property would repeat its first line. A method that
  takes parameters besides ``self``/``cls`` names each of them in its docstring, in a
  ``Parameters`` section or in its text (``t``); a property's first line has no colon, which
  napoleon would read as ``type: text`` (the colon's left side set as the property's type).

Every docstring walked must also be fit for the book's API page, which the browser check fails
on the word Traceback (tests/browser_check.py) and the -W build on an undefined substitution:
no ``Traceback``, and no ``|name|`` outside a literal, as docutils reads the text napoleon makes
of the docstring (write abs(x)).

No exemptions.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import pkgutil
import re
import textwrap

from docutils import nodes
from docutils.frontend import get_default_settings
from docutils.parsers.rst import Parser
from docutils.utils import new_document
from sphinx.ext.napoleon import Config
from sphinx.ext.napoleon.docstring import NumpyDocstring

import gyrograv

SECTION = re.compile(r"^(?P<name>[A-Z][A-Za-z ]+)\n-{3,}[ \t]*$", re.M)


def public_modules():
    names = ["gyrograv"] + [info.name for info in pkgutil.walk_packages(gyrograv.__path__, "gyrograv.")]
    return [name for name in sorted(names) if not any(part.startswith("_") for part in name.split("."))]


def definition(value):
    """The function or class behind a module-level name (a memoised function's own function), or None."""
    value = inspect.unwrap(value) if callable(value) and hasattr(value, "__wrapped__") else value
    return value if inspect.isfunction(value) or inspect.isclass(value) else None


def definitions(module_name):
    """(qualified name, object) of the public functions and classes a module defines."""
    module = importlib.import_module(module_name)
    names = list(getattr(module, "__all__", []))
    names += [name for name, value in vars(module).items() if not name.startswith("_") and definition(value)]
    found = {}
    for name in names:
        value = definition(getattr(module, name))
        if value is not None and value.__module__ == module_name:
            found[f"{module_name}.{name}"] = value
    return found


def members(cls):
    """(name, object) of the public methods and properties a class defines itself."""
    found = {}
    for name, value in vars(cls).items():
        if name.startswith("_"):
            continue
        function = value.__func__ if isinstance(value, (classmethod, staticmethod)) else value
        if isinstance(function, property) or (inspect.isfunction(function) and function.__module__ == cls.__module__):
            found[name] = function
    return found


MODULES = public_modules()
DEFINITIONS = {qualified: value for module in MODULES for qualified, value in definitions(module).items()}
CLASSES = {qualified: value for qualified, value in DEFINITIONS.items() if inspect.isclass(value)}
MEMBERS = {f"{qualified}.{name}": value for qualified, cls in CLASSES.items() for name, value in members(cls).items()}


def sections(doc):
    """Section title -> its text, for a cleaned (dedented) docstring."""
    marks = list(SECTION.finditer(doc))
    return {mark["name"]: doc[mark.end():(marks[i + 1].start() if i + 1 < len(marks) else len(doc))]
            for i, mark in enumerate(marks)}


def documented_names(section_text):
    """The names a Parameters or Attributes section lists (``a, b : type`` lines at its left margin)."""
    names = set()
    for line in section_text.splitlines():
        if line and not line[0].isspace():
            head = line.split(" : ")[0].strip()
            names.update(part.strip().lstrip("*") for part in head.split(","))
    return names


def parameters(function):
    return [name for name, p in inspect.signature(function).parameters.items()
            if name not in ("self", "cls")] if callable(function) else []


def returns_value(function):
    """Whether a function's own body (not a nested def) returns a value or yields."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(function)))
    body = tree.body[0]
    stack = list(body.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            continue
        if isinstance(node, (ast.Yield, ast.YieldFrom)):
            return True
        if isinstance(node, ast.Return) and node.value is not None and not (
                isinstance(node.value, ast.Constant) and node.value.value is None):
            return True
        stack.extend(ast.iter_child_nodes(node))
    return False


def fields(cls):
    """The public names a class's Attributes/Parameters must list: a dataclass's or NamedTuple's
    fields, or the parameters of an ``__init__`` the class writes itself (private fields, which
    start with ``_``, are not the user's)."""
    if dataclasses.is_dataclass(cls):
        names = [f.name for f in dataclasses.fields(cls)]
    elif issubclass(cls, tuple) and hasattr(cls, "_fields"):
        names = list(cls._fields)
    elif "__init__" in vars(cls):
        names = parameters(cls.__init__)
    else:
        names = []
    return [name for name in names if not name.startswith("_")]


def problems_of_definition(value):
    doc = inspect.getdoc(value) or ""
    if not doc.strip():
        return ["no docstring"]
    found = sections(doc)
    problems = []
    if inspect.isclass(value):
        listed = [title for title in ("Attributes", "Parameters") if title in found]
        if not listed:
            problems.append("no Attributes or Parameters section")
        else:
            named = set().union(*(documented_names(found[title]) for title in listed))
            missing = [name for name in fields(value) if name not in named]
            if missing:
                problems.append(f"fields not in its {'/'.join(listed)}: {', '.join(missing)}")
    else:
        wanted = parameters(value)
        if wanted:
            if "Parameters" not in found:
                problems.append("no Parameters section")
            else:
                named = documented_names(found["Parameters"])
                missing = [name for name in wanted if name not in named]
                if missing:
                    problems.append(f"parameters not in its Parameters: {', '.join(missing)}")
        if returns_value(value) and not ({"Returns", "Yields"} & set(found)):
            problems.append("returns a value but has no Returns section")
    example = found.get("Examples", "")
    if not re.search(r"^\s*>>> ", example, re.M):
        problems.append("no Examples section with a >>> line")
    return problems


NAPOLEON = Config(napoleon_use_param=False, napoleon_use_rtype=False, napoleon_preprocess_types=False,
                  napoleon_custom_sections=[("Attributes", "params_style")])  # as book/_config.yml sets it
RST_SETTINGS = get_default_settings(Parser)
RST_SETTINGS.report_level = 5  # Sphinx's roles (:func:, :math:) are unknown to bare docutils: not this test's concern


def substitutions(name, value):
    """The RST substitution references (``|name|`` outside a literal) in the text napoleon makes of
    a docstring, as the book's build would parse it: -W fails on each, undefined."""
    if "|" not in (inspect.getdoc(value) or ""):
        return []
    what = "class" if inspect.isclass(value) else "property" if isinstance(value, property) else "function"
    rst = str(NumpyDocstring(inspect.getdoc(value) or "", NAPOLEON, what=what, name=name, obj=value))
    document = new_document(name, RST_SETTINGS)
    Parser().parse(rst, document)
    return [node.astext() for node in document.findall(nodes.substitution_reference)]


def rendering_problems(name, value):
    problems = []
    if "Traceback" in (inspect.getdoc(value) or ""):
        problems.append("the word Traceback (the API page is checked for it)")
    if found := substitutions(name, value):
        problems.append("RST substitutions (write abs(x), or put it in ``literal``): "
                        + ", ".join(f"|{text}|" for text in found))
    return problems


def problems_of_member(name, value):
    doc = inspect.getdoc(value) or ""
    if not doc.strip():
        return ["no docstring"]
    problems = []
    if isinstance(value, property):
        if ":" in doc.splitlines()[0]:
            problems.append("a colon in its first line (napoleon reads it as the property's type)")
    else:
        missing = [p for p in parameters(value) if not re.search(rf"(?<!\w)\**{re.escape(p)}(?!\w)", doc)]
        if missing:
            problems.append(f"parameters its docstring does not name: {', '.join(missing)}")
    return problems


def test_the_walk_finds_the_public_layers():
    """The enumeration is not empty by accident: it reaches every layer and the known result types."""
    for module in ("gyrograv.model.symbolic", "gyrograv.estimators.joint", "gyrograv.recordings.recording",
                   "gyrograv.studies.experiment", "gyrograv.cli.command", "gyrograv.result"):
        assert module in MODULES
    assert not [m for m in MODULES if "._" in m]
    for name in ("gyrograv.estimators.joint.results.JointEstimate", "gyrograv.estimators.joint.results.JointBatch",
                 "gyrograv.result.Result", "gyrograv.model.symbolic.lindstedt_poincare",
                 "gyrograv.model.symbolic.error_right_hand_sides"):   # memoised (functools.cache)
        assert name in DEFINITIONS
    assert "gyrograv.result.Result.fitted" in MEMBERS
    # every callable the package exports (the names the API page documents) is walked, where it is defined
    for name in gyrograv.__all__:
        value = getattr(gyrograv, name)
        if callable(value):
            assert f"{value.__module__}.{name}" in DEFINITIONS, name


def test_every_public_function_and_class_has_numpydoc_sections_and_an_example():
    offenders = {name: problems for name, value in DEFINITIONS.items() if (problems := problems_of_definition(value))}
    assert not offenders, "\n" + "\n".join(f"{name}: {'; '.join(p)}" for name, p in sorted(offenders.items()))


def test_every_public_method_and_property_has_a_docstring():
    offenders = {name: problems for name, value in MEMBERS.items() if (problems := problems_of_member(name, value))}
    assert not offenders, "\n" + "\n".join(f"{name}: {'; '.join(p)}" for name, p in sorted(offenders.items()))


def test_no_public_docstring_breaks_the_api_page():
    offenders = {name: problems for name, value in {**DEFINITIONS, **MEMBERS}.items()
                 if (problems := rendering_problems(name, value))}
    assert not offenders, "\n" + "\n".join(f"{name}: {'; '.join(p)}" for name, p in sorted(offenders.items()))


# --- the checks themselves find what they are for (each would pass vacuously otherwise) -------------

def _bare(x, y=1):
    """Does something."""
    return x + y


def _documented(x, y=1):
    """Adds.

    Parameters
    ----------
    x, y : float
        Two numbers.

    Returns
    -------
    float

    Examples
    --------
    >>> _documented(1.0)
    2.0
    """
    return x + y


def _half_documented(x, *, scale=2.0):
    """Prints, returns nothing.

    Parameters
    ----------
    x : float

    Examples
    --------
    The prompt is missing here.
    """
    print(x * scale)


class _Fields(tuple):
    """A class.

    Attributes
    ----------
    a : int

    Examples
    --------
    >>> 1
    1
    """
    _fields = ("a", "b")

    @property
    def colon(self):
        """Bytes: the size."""

    def method(self, t):
        """The value at each time."""


def test_the_checks_name_each_gap():
    assert problems_of_definition(_bare) == ["no Parameters section", "returns a value but has no Returns section",
                                             "no Examples section with a >>> line"]
    assert problems_of_definition(_documented) == []
    assert problems_of_definition(_half_documented) == ["parameters not in its Parameters: scale",
                                                        "no Examples section with a >>> line"]
    assert problems_of_definition(_Fields) == ["fields not in its Attributes: b"]
    assert problems_of_member("colon", vars(_Fields)["colon"]) == [
        "a colon in its first line (napoleon reads it as the property's type)"]
    assert problems_of_member("method", _Fields.method) == ["parameters its docstring does not name: t"]


def test_the_substitution_check_reads_rst_as_the_book_does():
    def doc(text):
        def f():
            pass
        f.__doc__ = text
        return f
    assert substitutions("f", doc("Where |As/A| is near 1.")) == ["As/A"]
    assert substitutions("f", doc("Where abs(As/A) is near 1, ``|z|`` > 3.5, or |W_0|^2.")) == []
    assert rendering_problems("f", doc("Traceback (most recent call last):")) == [
        "the word Traceback (the API page is checked for it)"]


def test_sections_are_found():
    assert set(sections(inspect.getdoc(_documented))) == {"Parameters", "Returns", "Examples"}
