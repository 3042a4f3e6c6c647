"""The command-line tool ``gyrograv`` (and ``python -m gyrograv``).

- :mod:`gyrograv.cli.command`: the command: arguments, reading the files, the fits, the reports;
- :mod:`gyrograv.cli.outputs`: writing its output files all or nothing, destroying nothing.

Before the layers, ``gyrograv.cli`` was the module now named ``gyrograv.cli.command``; its public
names are still found here (``gyrograv.cli.main``), imported on first use. (The command is not
called ``cli/main.py``: a submodule ``main`` would take the name of the function ``main`` in this
package once imported.)
"""

from importlib import import_module

_SUBMODULES = ("command", "outputs")


def __getattr__(name):
    if name.startswith("_") or name in _SUBMODULES:  # a submodule not yet imported: the import system finds it
        raise AttributeError(f"module 'gyrograv.cli' has no attribute {name!r}")
    value = getattr(import_module(".command", __name__), name)
    globals()[name] = value
    return value
