"""Sphinx extension: cross-references that name a gyrograv object where it is found resolve to where it is defined.

Two cases. The library's modules moved into layers (gyrograv.model, .estimators, .recordings,
.studies, .cli); docstrings written before (and on branches merged after) still write
``:func:`gyrograv.recording.fit_recording```. Such a reference is looked up again under the
module's new path (``gyrograv.recordings.recording.fit_recording``), from the one table of old
names, ``gyrograv._MODULES``. And a package re-exports the names of its parts
(``gyrograv.estimators.joint`` those of ``.joint.results``, ``.joint.nonlinear``, ...), which the API
page documents under the part that defines them: a reference through the package
(``:func:`gyrograv.estimators.joint.fit_joint```), or an unqualified one from a sibling part
(``:func:`fit_joint``` in ``joint.batch``, whose package has the name), is looked up again at the
object's own module and qualified name. A reference that resolves nowhere stays a missing
reference, which the build (-n -W) reports as before.
"""

from importlib import import_module

import gyrograv

# the two modules whose old name is now their package: their contents live in one submodule
_CONTENTS = {"model": "model.motion", "cli": "cli.command"}


def _moved(target: str) -> str | None:
    parts = target.split(".")
    if len(parts) < 3 or parts[0] != "gyrograv" or parts[1] not in gyrograv._MODULES:
        return None
    return ".".join(["gyrograv", _CONTENTS.get(parts[1], gyrograv._MODULES[parts[1]]), *parts[2:]])


def _lookup(module_name: str, names: list):
    """The object ``module_name``.names[0].names[1]... (None if there is none)."""
    try:
        obj = import_module(module_name)
    except ImportError:
        return None
    for name in names:
        obj = getattr(obj, name, None)
        if obj is None:
            return None
    return obj


def _where_defined(obj) -> str | None:
    """``obj``'s module and qualified name (None for a module, or an object that does not say, as a number)."""
    module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if not (isinstance(module, str) and isinstance(qualname, str) and module.startswith("gyrograv")):
        return None
    return f"{module}.{qualname}"


def _defined(target: str, context: str | None) -> str | None:
    """Where the gyrograv object that ``target`` names is defined: a qualified target through the package it
    is found in, an unqualified one from the module ``context`` or, failing that, its packages."""
    parts = target.split(".")
    if parts[0] == "gyrograv":
        for k in range(len(parts) - 1, 0, -1):   # the longest module prefix, then attributes
            obj = _lookup(".".join(parts[:k]), parts[k:])
            if obj is not None:
                return _where_defined(obj)
        return None
    if not (context or "").startswith("gyrograv"):
        return None
    scope = context.split(".")
    while len(scope) > 1:                        # the module, then each package above it
        obj = _lookup(".".join(scope), parts)
        if obj is not None:
            return _where_defined(obj)
        scope.pop()
    return None


def _resolve(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    moved = _moved(target)
    candidates = [moved] if moved else []
    defined = _defined(moved or target, node.get("py:module"))
    if defined and defined not in (target, moved):
        candidates.append(defined)
    for candidate in candidates:
        ref = env.get_domain("py").resolve_xref(env, node["refdoc"], app.builder, node["reftype"], candidate, node,
                                                contnode)
        if ref is not None:
            return ref
    return None


def setup(app):
    app.connect("missing-reference", _resolve)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
