"""Writing the command-line tool's outputs without destroying anything.

Every output is planned before any file is read (:func:`plan`), and all are written together at
the end (:func:`write_all`):

- a regular file (new, or existing with one link) is replaced atomically: the bytes go to a
  temporary file in the same directory, which is renamed onto it only once every output has
  been rendered and staged; it keeps its permission bits (a new one gets 0666 less the umask);
- a symbolic link is followed: the file it points to is replaced, the link stays a link;
- a regular file with several hard links is rewritten in place, so that every name still sees
  it (that write is not atomic: it is done last, after everything that can fail);
- anything that is not a regular file (a device such as /dev/null, a FIFO, /proc/self/fd/1) is
  written through, never replaced by a file;
- refused before any work: an output that is one of the inputs (by name, symlink or hard link),
  two outputs naming one file, a directory, a missing directory, a file without write
  permission (checked on its mode bits, so that root is refused too), a name the system
  rejects (too long).

A failure while writing deletes the staged files and leaves every existing output as it was
(only the write-through and in-place targets, written after the staging, may have been touched).
"""

from __future__ import annotations

import os
import stat
import tempfile
from dataclasses import dataclass

__all__ = ["OutputError", "Target", "plan", "write_all"]


class OutputError(ValueError):
    """An output that cannot, or must not, be written; the message names it."""


@dataclass(frozen=True)
class Target:
    """Where and how one output is written: ``how`` is "replace", "through" or "in place"."""

    name: str
    real: str
    how: str
    mode: int | None


def plan(name, label: str, inputs=()) -> Target:
    """Check that ``name`` can be written as the output ``label`` (e.g. "--json"), and how."""
    name = os.fspath(name)
    if name == "":
        raise OutputError(f"{label} needs a file name")
    try:
        real = os.path.realpath(name)
        for source in inputs:
            if os.path.realpath(source) == real or _same_file(source, real):
                raise OutputError(f"{label} {name!r} is one of the input recordings; it would be overwritten")
        try:
            st = os.stat(name)  # follows symlinks, including /proc/self/fd/N, which realpath cannot name
        except FileNotFoundError:
            st = None
        if st is None:
            parent = os.path.dirname(real) or "."
            if not os.path.isdir(parent):
                raise OutputError(f"{label}: the directory {os.path.dirname(name) or '.'!r} does not exist")
            if not os.access(parent, os.W_OK):
                raise OutputError(f"{label}: cannot create files in {os.path.dirname(name) or '.'!r} (no permission)")
            return Target(name, real, "replace", None)
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{label} {name!r} is a directory")
        if not stat.S_ISREG(st.st_mode):
            return Target(name, name, "through", None)  # opened by its own name: the link is followed
        if not st.st_mode & 0o222:
            raise OutputError(f"{label} {name!r} is read-only (mode {stat.S_IMODE(st.st_mode):04o}); "
                              "make it writable or choose another name")
        if st.st_nlink > 1:
            return Target(name, real, "in place", stat.S_IMODE(st.st_mode))
        parent = os.path.dirname(real) or "."
        if not os.access(parent, os.W_OK):
            raise OutputError(f"{label}: cannot replace {name!r}: its directory is not writable")
        return Target(name, real, "replace", stat.S_IMODE(st.st_mode))
    except OutputError:
        raise
    except OSError as exc:  # a name too long, a loop of symlinks, ...
        raise OutputError(f"{label} {name!r}: {exc.strerror or exc}") from None


def _same_file(a, b):
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def write_all(outputs) -> None:
    """Write every ``(Target, bytes)``; raises OSError with nothing replaced if staging fails."""
    staged = []
    try:
        for target, data in outputs:
            if target.how == "replace":
                staged.append((target, _stage(target, data)))
        for target, data in outputs:
            if target.how == "through":
                with open(target.real, "wb") as fh:  # no O_CREAT surprise: it exists and is not a file
                    fh.write(data)
        for target, data in outputs:
            if target.how == "in place":
                with open(target.real, "r+b") as fh:
                    fh.write(data)
                    fh.truncate()
        for target, tmp in staged:
            os.replace(tmp, target.real)
        staged = []
    finally:
        for _, tmp in staged:
            if os.path.exists(tmp):
                os.unlink(tmp)


def _stage(target: Target, data: bytes) -> str:
    directory = os.path.dirname(target.real) or "."
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{os.path.basename(target.real)[:40]}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, target.mode if target.mode is not None else 0o666 & ~_umask())
    except BaseException:
        os.unlink(tmp)
        raise
    return tmp


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
