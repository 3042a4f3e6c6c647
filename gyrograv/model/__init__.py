"""The model: what a gyroscopic gravimeter's record is.

- :mod:`gyrograv.model.motion`: the observed motion psi(t) = R + delta(t) + phi(t), equations
  (1)-(3), its simulation, and the one fitted signal every estimator, the bound and the tool share
  (with its derivatives and its sympy form);
- :mod:`gyrograv.model.pendulum`: the nonlinear pendulum, the paper's Lindstedt solution;
- :mod:`gyrograv.model.symbolic`: the sympy derivations that the notebooks show and the tests check;
- :mod:`gyrograv.model.scenario`: the nominal parameters, each with its reason;
- :mod:`gyrograv.model.gravity`: the book's angles and frequencies read in milligals.

Before the layers, ``gyrograv.model`` was the module now named ``gyrograv.model.motion``; its
public names are still found here (``gyrograv.model.simulate``), imported on first use.
"""

from importlib import import_module

_SUBMODULES = ("motion", "pendulum", "symbolic", "scenario", "gravity")


def __getattr__(name):
    if name.startswith("_") or name in _SUBMODULES:  # a submodule not yet imported: the import system finds it
        raise AttributeError(f"module 'gyrograv.model' has no attribute {name!r}")
    value = getattr(import_module(".motion", __name__), name)
    globals()[name] = value
    return value
