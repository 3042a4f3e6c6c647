"""Tests for the package's layout (gyrograv/__init__ and the subpackages' __init__): the layers, the
old module names that still work, laziness, and book tooling kept off the library's import path."""

import ast
import functools
import subprocess
import sys
import tomllib
from importlib import import_module
from pathlib import Path

import pytest

import gyrograv

ROOT = Path(__file__).resolve().parent.parent
LIBRARY = ROOT / "gyrograv"
GYROBOOK = ROOT / "book" / "gyrobook"
HEAVY = ("numpy", "scipy", "sympy", "pandas", "matplotlib", "gyrobook")
SUBPACKAGES = ("model", "estimators", "recordings", "studies", "cli")

# the modules of the flat layout before the layers (gyrograv/<name>.py), all still reachable by that name
FLAT_MODULES = ("model", "pendulum", "symbolic", "scenario", "gravity", "lsq", "cofactor", "kalman", "classical",
                "joint", "compensation", "errors", "crlb", "reversal", "csvfile", "spikes", "noise", "recording",
                "day", "experiment", "departures", "sensitivity", "cli", "_outputs", "selection")


def modules_after(code):
    """The modules of the library, gyrobook and the heavy dependencies that ``code`` leaves imported,
    run in a fresh interpreter."""
    probe = (f"import sys; {code}; "
             f"print(sorted(m for m in sys.modules if m.split('.')[0] in {('gyrograv', *HEAVY)!r}))")
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return ast.literal_eval(p.stdout.strip().splitlines()[-1])


def test_import_gyrograv_imports_nothing_else():
    assert modules_after("import gyrograv") == ["gyrograv"]


def test_importing_the_subpackages_imports_none_of_their_modules():
    code = "; ".join(f"import gyrograv.{name}" for name in SUBPACKAGES)
    assert modules_after(code) == sorted(["gyrograv", *(f"gyrograv.{name}" for name in SUBPACKAGES)])


def library_files():
    return sorted(LIBRARY.rglob("*.py"))


@functools.cache
def imported_names(path):
    """Every module an import statement of ``path`` names (relative ones resolved against its package);
    memoised, as two tests parse every library file."""
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    if path.name == "__init__.py":
        package = ".".join(path.relative_to(ROOT).parts[:-1])
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[:len(package.split(".")) - node.level + 1] if node.level else []
            module = ".".join([*base, *([node.module] if node.module else [])])
            names += [module] + [f"{module}.{alias.name}" for alias in node.names]
    return tuple(names)


def test_nothing_in_the_library_imports_book_tooling():
    for path in library_files():
        assert not [n for n in imported_names(path) if n.split(".")[0] == "gyrobook"], path


def test_every_library_module_imports_without_gyrobook():
    modules = [".".join(p.relative_to(ROOT).with_suffix("").parts) for p in library_files()
               if p.name not in ("__init__.py", "__main__.py")]
    loaded = modules_after("; ".join(f"import {m}" for m in modules))
    assert "gyrobook" not in {m.split(".")[0] for m in loaded}
    assert set(modules) <= set(loaded)


def test_arcsec_is_the_unit_module_s_and_only_the_scenario_re_exports_it():
    from gyrograv import units
    from gyrograv.model import scenario

    assert scenario.ARCSEC is units.ARCSEC is gyrograv.ARCSEC
    for path in library_files():
        if path.name != "scenario.py":
            assert "gyrograv.model.scenario.ARCSEC" not in imported_names(path), path


@pytest.mark.parametrize("name", FLAT_MODULES)
def test_every_module_of_the_flat_layout_is_found_under_its_old_name(name):
    module = getattr(gyrograv, name)
    assert module is import_module(f"gyrograv.{gyrograv._MODULES[name]}")
    assert Path(module.__file__).is_relative_to(LIBRARY)
    assert name in dir(gyrograv)


def test_old_module_names_are_the_table_and_nothing_more():
    assert set(gyrograv._MODULES) == set(FLAT_MODULES)
    assert not set(gyrograv._MODULES) & set(gyrograv.__all__)


def test_the_old_model_and_cli_modules_names_are_forwarded():
    """gyrograv.model and gyrograv.cli were modules; their public names are still found on the packages,
    and the names of their submodules are submodules."""
    from gyrograv.cli import command
    from gyrograv.model import motion

    assert gyrograv.model.simulate is motion.simulate and gyrograv.model.signal is motion.signal
    assert gyrograv.cli.main is command.main and gyrograv.cli.METHODS is command.METHODS
    from gyrograv.model import pendulum, signal
    assert signal is motion.signal and pendulum.__name__ == "gyrograv.model.pendulum"
    with pytest.raises(AttributeError, match="no attribute '_times'"):
        gyrograv.model._times  # noqa: B018 - private names are not forwarded
    with pytest.raises(AttributeError, match="no attribute 'no_such_thing'"):
        gyrograv.cli.no_such_thing  # noqa: B018 - the failing attribute access is what is tested


@pytest.mark.parametrize("name", ["book", "scorecard", "benchmarks"])
def test_book_tooling_is_gone_from_gyrograv_and_says_where(name):
    with pytest.raises(AttributeError, match=f"gyrobook.{name}"):
        getattr(gyrograv, name)
    assert import_module(f"gyrobook.{name}").__file__ == str(GYROBOOK / f"{name}.py")


def test_the_install_finds_every_package_and_gyrobook_in_book():
    """pyproject's package discovery (two roots: the repository and book/) finds every folder of the
    library and gyrobook, and nothing else."""
    from setuptools import find_packages

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]
    found = {name for where in config["where"] for name in find_packages(ROOT / where, include=config["include"])}
    folders = {".".join(p.parent.relative_to(ROOT).parts) for p in LIBRARY.rglob("__init__.py")}
    assert found == folders | {"gyrobook"}
    assert {"gyrograv.model", "gyrograv.estimators", "gyrograv.recordings", "gyrograv.studies", "gyrograv.cli"} <= found


def test_the_top_level_holds_only_what_is_not_a_layer():
    """A module added at the top level belongs in a layer (or in gyrobook); the top level keeps the
    package's face, the shared helpers and what users call directly."""
    top = {p.stem for p in LIBRARY.glob("*.py")}
    assert top == {"__init__", "__main__", "_validation", "_display", "_precision", "result", "record", "units",
                   "plots", "sample"}   # record: the checked record every layer's kernels take
    assert {p.name for p in LIBRARY.iterdir() if p.is_dir() and p.name != "__pycache__"} == {*SUBPACKAGES, "data"}

