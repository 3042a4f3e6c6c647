"""Sphinx extension: cross-references that name a module of gyrograv's flat layout resolve to its new place.

The library's modules moved into layers (gyrograv.model, .estimators, .recordings, .studies,
.cli); docstrings written before (and on branches merged after) still write
``:func:`gyrograv.recording.fit_recording```. Such a reference is looked up again under the
module's new path (``gyrograv.recordings.recording.fit_recording``), from the one table of old
names, ``gyrograv._MODULES``; one that does not resolve there stays a missing reference, which
the build (-n -W) reports as before.
"""

import gyrograv

# the two modules whose old name is now their package: their contents live in one submodule
_CONTENTS = {"model": "model.motion", "cli": "cli.command"}


def _moved(target: str) -> str | None:
    parts = target.split(".")
    if len(parts) < 3 or parts[0] != "gyrograv" or parts[1] not in gyrograv._MODULES:
        return None
    return ".".join(["gyrograv", _CONTENTS.get(parts[1], gyrograv._MODULES[parts[1]]), *parts[2:]])


def _resolve(app, env, node, contnode):
    if node.get("refdomain") != "py" or not (target := _moved(node.get("reftarget", ""))):
        return None
    return env.get_domain("py").resolve_xref(env, node["refdoc"], app.builder, node["reftype"], target, node,
                                             contnode)


def setup(app):
    app.connect("missing-reference", _resolve)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
