"""Writing the command-line tool's outputs without destroying anything.

Every output is planned before any file is read (:func:`plan`), and all are written together at
the end (:func:`write_all`), all or nothing:

- a regular file (new, or existing with one link) is replaced atomically: the bytes go to a
  temporary file in the same directory, which is renamed onto it only once every output has
  been rendered and staged; it keeps its permission bits (a new one gets 0666 less the umask);
  the file it replaces is kept under a hard link until the whole batch has been written, so
  that a later failure can rename it back;
- a symbolic link is followed: the file it points to is replaced, the link stays a link;
- a regular file with several hard links is rewritten in place, so that every name still sees
  it: its blocks are reserved first (``posix_fallocate``: a full disk fails there, before a byte
  is changed) and its old bytes are held, so that it too can be restored;
- a name that goes through a file descriptor (``/dev/stdout``, ``/dev/fd/1``,
  ``/proc/self/fd/1``, or a symlink to one) is written to that descriptor as it is, never
  reopened: a stream opened for appending (``>> log``) is appended to, not truncated;
- anything else that is not a regular file (a device such as /dev/null, a FIFO) is written
  through, never replaced by a file; a FIFO is opened without blocking and refused when no
  process reads it within :data:`FIFO_WAIT` seconds;
- refused before any work: an output that is one of the inputs (by name, symlink, hard link,
  or as the file behind standard input), two outputs that are one file (compared by device and
  inode, so two hard links of one file are caught), a directory, a missing directory, a file
  without write permission (checked on its mode bits, so that root is refused too), a name the
  system rejects (too long).

A failure while writing renames every replaced file back, restores every file rewritten in place,
deletes the staged files, and raises :class:`WriteFailure`, which lists what could not be taken
back (the devices, FIFOs and streams written before the failure: they are written last). Signals
(SIGINT, SIGTERM, SIGHUP) are held while files are staged, renamed or restored, so that none
leaves a temporary file behind or a batch half renamed; the caller turns them into exceptions.
"""

from __future__ import annotations

import errno
import os
import re
import signal
import stat
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass

__all__ = ["OutputError", "Target", "WriteFailure", "plan", "write_all", "FIFO_WAIT"]

FIFO_WAIT = 5.0
"""Seconds an output FIFO may take to get a reader before the write is refused."""

_HELD = {getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)}
_FD_NAME = re.compile(r"^/(?:proc/(?:self|thread-self|\d+)|dev)/fd/(\d+)$")
_STD_NAME = {"/dev/stdin": 0, "/dev/stdout": 1, "/dev/stderr": 2}


class OutputError(ValueError):
    """An output that cannot, or must not, be written; the message names it.

    Parameters
    ----------
    message : str

    Examples
    --------
    >>> from gyrograv.cli.outputs import OutputError
    >>> isinstance(OutputError("--json: is a directory"), ValueError)
    True
    """


class WriteFailure(OSError):
    """Writing the outputs failed; ``changed`` names the outputs that were written anyway (devices,
    FIFOs and streams written before the failure, or files that could not be restored).

    Parameters
    ----------
    cause : OSError
        The failure.
    changed : sequence of str
        The outputs changed anyway.
    name : str, optional
        The output that failed (default: the cause's file name).

    Examples
    --------
    >>> import errno
    >>> from gyrograv.cli.outputs import WriteFailure
    >>> WriteFailure(OSError(errno.ENOSPC, "No space left on device", "fit.json")).changed
    ()
    """

    def __init__(self, cause: OSError, changed=(), name=None):
        super().__init__(cause.errno, cause.strerror or str(cause), name or cause.filename)
        self.changed = tuple(changed)


@dataclass(frozen=True)
class Target:
    """Where and how one output is written.

    ``how`` is "replace", "in place", "through" (a device or FIFO) or "stream" (the open
    descriptor ``fd``); ``identity`` is ``(st_dev, st_ino)`` of an existing file, else None.

    Attributes
    ----------
    name : str
        The output as named.
    real : str
        Its resolved path.
    how : str
    mode : int or None
        The permission bits of an existing file, else None.
    identity : tuple of int or None
    fd : int or None

    Examples
    --------
    >>> import os, tempfile
    >>> from gyrograv.cli.outputs import plan
    >>> target = plan(os.path.join(tempfile.mkdtemp(), "table.csv"), "--table")
    >>> target.how, target.identity
    ('replace', None)
    """

    name: str
    real: str
    how: str
    mode: int | None
    identity: tuple | None = None
    fd: int | None = None

    @property
    def key(self):
        """What two outputs that are one file share (the inode, or the resolved name of a new file)."""
        return self.identity if self.identity is not None else ("new", self.real)


def plan(name, label: str, inputs=()) -> Target:
    """Check that ``name`` can be written as the output ``label`` (e.g. "--json"), and how.

    ``inputs`` are the input file names; ``"-"`` stands for standard input (the file behind it).

    Parameters
    ----------
    name : str or os.PathLike
        The output's path, or ``"-"`` for standard output.
    label : str
        The option that names it, for messages.
    inputs : sequence of str
        The inputs, which no output may replace.

    Returns
    -------
    Target

    Raises
    ------
    OutputError
        An output that cannot or must not be written (an input, a directory, a missing folder...).

    Examples
    --------
    >>> import os, tempfile
    >>> from gyrograv.cli.outputs import OutputError, plan
    >>> folder = tempfile.mkdtemp()
    >>> plan(os.path.join(folder, "fit.json"), "--json").how
    'replace'
    >>> try:
    ...     plan(os.path.join(folder, "in.csv"), "--json", inputs=[os.path.join(folder, "in.csv")])
    ... except OutputError as exc:
    ...     print("refused")
    refused
    """
    name = os.fspath(name)
    if name == "":
        raise OutputError(f"{label} needs a file name")
    try:
        real = os.path.realpath(name)
        st = _stat_or_none(name)
        identity = (st.st_dev, st.st_ino) if st is not None else None
        _refuse_inputs(label, name, real, identity, inputs)
        fd = _descriptor(name)
        if fd is not None:
            return _stream_target(label, name, fd, st, identity)
        if st is None:
            return _new_target(label, name, real)
        return _existing_target(label, name, real, st, identity)
    except OutputError:
        raise
    except OSError as exc:  # a name too long, a loop of symlinks, ...
        raise OutputError(f"{label} {name!r}: {exc.strerror or exc}") from None


def _stat_or_none(name):
    """The status of what ``name`` names, None when nothing is there."""
    try:
        return os.stat(name)  # follows symlinks, including /proc/self/fd/N, which realpath cannot name
    except FileNotFoundError:
        return None


def _refuse_inputs(label, name, real, identity, inputs):
    """Refuse an output that is one of the inputs (by name, symlink, hard link, or behind standard input)."""
    for source in inputs:
        if _is_input(source, name, real, identity):
            which = "standard input, one of the inputs" if source == "-" else "one of the input recordings"
            raise OutputError(f"{label} {name!r} is {which}; it would be overwritten")


def _stream_target(label, name, fd, st, identity) -> Target:
    """A name that goes through an open file descriptor other than standard input: written to it as it is."""
    if st is None:
        raise OutputError(f"{label} {name!r} names file descriptor {fd}, which is not open")
    if fd == 0:
        raise OutputError(f"{label} {name!r} is standard input, which is read, not written")
    return Target(name, name, "stream", None, identity, fd)


def _new_target(label, name, real) -> Target:
    """A file to create: its directory must exist and take new files."""
    parent = os.path.dirname(real) or "."
    if not os.path.isdir(parent):
        raise OutputError(f"{label}: the directory {os.path.dirname(name) or '.'!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise OutputError(f"{label}: cannot create files in {os.path.dirname(name) or '.'!r} (no permission)")
    return Target(name, real, "replace", None)


def _existing_target(label, name, real, st, identity) -> Target:
    """Something already there: a device or FIFO is written through, a file with several links in
    place, another file replaced; a directory, a read-only file or an unwritable directory refused."""
    if stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{label} {name!r} is a directory")
    if not stat.S_ISREG(st.st_mode):
        return Target(name, name, "through", None, identity)  # opened by its own name: the link is followed
    if not st.st_mode & 0o222:
        raise OutputError(f"{label} {name!r} is read-only (mode {stat.S_IMODE(st.st_mode):04o}); "
                          "make it writable or choose another name")
    if st.st_nlink > 1:
        return Target(name, real, "in place", stat.S_IMODE(st.st_mode), identity)
    parent = os.path.dirname(real) or "."
    if not os.access(parent, os.W_OK):
        raise OutputError(f"{label}: cannot replace {name!r}: its directory is not writable")
    return Target(name, real, "replace", stat.S_IMODE(st.st_mode), identity)


def _is_input(source, name, real, identity) -> bool:
    if source == "-":
        if _descriptor(name) == 0:
            return True
        try:
            st = os.fstat(0)
        except OSError:  # standard input closed: nothing to compare
            return False
        return identity is not None and identity == (st.st_dev, st.st_ino)
    if os.path.realpath(source) == real:
        return True
    try:
        st = os.stat(source)
    except OSError:
        return False
    return identity is not None and identity == (st.st_dev, st.st_ino)


def _descriptor(name):
    """The file descriptor a name goes through (``/dev/stdout``, ``/dev/fd/N``, ``/proc/self/fd/N``,
    possibly behind symlinks), or None."""
    path = os.path.abspath(name)
    for _ in range(40):  # the kernel's own limit on a chain of symlinks
        if path in _STD_NAME:
            return _STD_NAME[path]
        found = _FD_NAME.match(path)
        if found:
            return int(found.group(1))
        try:
            link = os.readlink(path)
        except OSError:  # not a symlink (or not there)
            return None
        path = os.path.normpath(os.path.join(os.path.dirname(path), link))
    return None


@contextmanager
def _held_signals():
    """Hold SIGINT, SIGTERM and SIGHUP for the block (delivered when it ends).

    The mask holds a signal sent to this thread. A signal sent to the process while another thread is
    alive goes to a thread that does not block it, and Python runs its handler in the main thread at
    once, in the middle of the block (it left a staged file behind). So in the main thread the block
    also gives each held signal a handler that only records it; when the block ends the handlers are
    restored, the mask lifted (a signal pending on it is delivered then), and each recorded signal is
    raised again, in the order of its first arrival.
    """
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    except (AttributeError, OSError, ValueError):  # a platform without signal masks
        yield
        return
    caught = []
    handlers = {}
    if threading.current_thread() is threading.main_thread():
        for number in sorted(_HELD):
            previous = signal.getsignal(number)
            if previous is None:  # a handler set outside Python: it could not be put back
                continue
            signal.signal(number, lambda signum, frame: caught.append(signum))
            handlers[number] = previous
    try:
        yield
    finally:
        for number, previous in handlers.items():
            signal.signal(number, previous)
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
        for number in dict.fromkeys(caught):
            signal.raise_signal(number)


class _Batch:
    """The state of one write_all: what was staged, renamed or rewritten, so that it can be undone."""

    def __init__(self):
        self.temporary = []    # files to delete at the end whatever happens
        self.staged = {}       # target -> its staged temporary file
        self.renamed = []      # (target, backup or None, identity of the new file) in order
        self.in_place = {}     # target -> (fd, old bytes)
        self.rewritten = []    # targets rewritten in place
        self.changed = []      # outputs that cannot be taken back
        self.current = None    # the output being written: a failure names it

    def apply(self, outputs):
        """Stage every replaced file and reserve every one rewritten in place, then rename the staged
        files and rewrite the others: all of it can be undone (:meth:`rollback`)."""
        for target, data in outputs:
            self.current = target
            if target.how == "replace":
                self.stage(target, data)
            elif target.how == "in place":
                self.prepare_in_place(target, data)
        for target, _ in outputs:
            self.current = target
            if target.how == "replace":
                self.rename(target)
        for target, data in outputs:
            self.current = target
            if target.how == "in place":
                self.rewrite(target, data)

    def write_through(self, outputs):
        """Write the devices, FIFOs and streams, which cannot be taken back (so they come last)."""
        for target, data in outputs:
            self.current = target
            if target.how in ("through", "stream"):
                _write_through(target, data)
                self.changed.append(target.name)

    def stage(self, target, data):
        directory = os.path.dirname(target.real) or "."
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{os.path.basename(target.real)[:40]}.", suffix=".tmp")
        self.temporary.append(tmp)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, target.mode if target.mode is not None else 0o666 & ~_umask())
        self.staged[target] = tmp

    def prepare_in_place(self, target, data):
        fd = os.open(target.real, os.O_RDWR)
        try:
            old = _read_all(fd)
            self.in_place[target] = (fd, old)
        except BaseException:
            os.close(fd)
            raise
        if len(data) > len(old):
            try:
                os.posix_fallocate(fd, 0, len(data))  # ENOSPC here, before a byte is changed
            except OSError as exc:
                if exc.errno not in (errno.EOPNOTSUPP, errno.EINVAL, errno.ENOSYS):
                    raise
                self.stage(target, data)  # no fallocate on this file system: a staged copy proves the space

    def rename(self, target):
        tmp = self.staged[target]
        backup = None
        if os.path.lexists(target.real):
            backup = self._backup(target.real)
        new = os.stat(tmp)
        os.replace(tmp, target.real)
        self.temporary.remove(tmp)
        self.renamed.append((target, backup, (new.st_dev, new.st_ino)))

    def _backup(self, path):
        """A second name for the file about to be replaced (a hard link; a copy where the file system has
        no hard links), so that a failure later in the batch can rename it back."""
        directory = os.path.dirname(path) or "."
        for _ in range(100):
            fd, backup = tempfile.mkstemp(dir=directory, prefix=f".{os.path.basename(path)[:40]}.", suffix=".old")
            os.close(fd)
            self.temporary.append(backup)
            os.unlink(backup)
            try:
                os.link(path, backup)
            except FileExistsError:
                self.temporary.remove(backup)
                continue
            except OSError as exc:
                if exc.errno not in (errno.EPERM, errno.EMLINK, errno.EXDEV, errno.EOPNOTSUPP, errno.ENOSYS):
                    raise
                import shutil

                shutil.copy2(path, backup)  # no hard links here: a copy, with the mode and times
            return backup
        raise OSError(errno.EEXIST, "cannot make a backup name", path)

    def rewrite(self, target, data):
        fd, _ = self.in_place[target]
        self.rewritten.append(target)
        os.lseek(fd, 0, os.SEEK_SET)
        _write_all(fd, data)
        os.ftruncate(fd, len(data))
        os.fsync(fd)

    def rollback(self):
        """Undo what was done, newest first; what cannot be undone is added to ``changed``."""
        for target in reversed(self.rewritten):
            fd, old = self.in_place[target]
            try:
                os.lseek(fd, 0, os.SEEK_SET)
                _write_all(fd, old)
                os.ftruncate(fd, len(old))
            except OSError:
                self.changed.append(target.name)
        for target, backup, new in reversed(self.renamed):
            try:
                if backup is not None:
                    os.replace(backup, target.real)
                    self.temporary.remove(backup)
                else:
                    st = os.lstat(target.real)
                    if (st.st_dev, st.st_ino) == new:
                        os.unlink(target.real)
            except OSError:
                self.changed.append(target.name)
        for target, (fd, old) in self.in_place.items():
            if target not in self.rewritten:  # blocks reserved past the old end: give them back
                try:
                    if os.fstat(fd).st_size != len(old):
                        os.ftruncate(fd, len(old))
                except OSError:
                    self.changed.append(target.name)
        self.renamed, self.rewritten = [], []

    def close(self):
        for fd, _ in self.in_place.values():
            try:
                os.close(fd)
            except OSError:
                pass
        self.in_place = {}
        for tmp in self.temporary:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass
        self.temporary = []


def write_all(outputs) -> None:
    """Write every ``(Target, bytes)``, all or nothing.

    Parameters
    ----------
    outputs : sequence of (Target, bytes)
        Each planned output (:func:`plan`) and what to write to it.

    Examples
    --------
    >>> import os, tempfile
    >>> from gyrograv.cli.outputs import plan, write_all
    >>> path = os.path.join(tempfile.mkdtemp(), "fit.json")
    >>> write_all([(plan(path, "--json"), b"{}")])
    >>> with open(path) as f:
    ...     f.read()
    '{}'

    Raises
    ------
    WriteFailure
        (an OSError) when any output cannot be written: every file output has then been put back
        as it was, and ``changed`` names what could not be (see the module's docstring).
    """
    outputs = list(outputs)
    batch = _Batch()
    try:
        try:
            with _held_signals():
                batch.apply(outputs)
            batch.write_through(outputs)  # last: these cannot be taken back (a signal may interrupt them)
            batch.renamed, batch.rewritten = [], []  # committed: the backups are deleted below
        except BaseException as exc:
            failure = _rolled_back(batch, exc)
            if failure is None:
                raise
            raise failure from None
    finally:
        with _held_signals():
            batch.close()


def _rolled_back(batch, exc):
    """Undo the batch after ``exc``: the WriteFailure to raise for an OSError, else None (``exc`` goes on)."""
    current = batch.current
    if current is not None and current.how in ("through", "stream") and getattr(exc, "written", 1):
        batch.changed.append(f"{current.name} (in part)")  # interrupted after some bytes went out
    with _held_signals():
        batch.rollback()
    if isinstance(exc, OSError):
        return WriteFailure(exc, batch.changed, current.name if current is not None else None)
    return None


def _write_through(target: Target, data: bytes) -> None:
    if target.how == "stream":
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (AttributeError, OSError, ValueError):
                pass
        _write_all(target.fd, data)
        return
    fd = _open_through(target)
    try:
        _write_all(fd, data)
    finally:
        os.close(fd)


def _open_through(target: Target) -> int:
    """The descriptor of a device or FIFO, opened without O_CREAT or O_TRUNC; an error carries written = 0."""
    deadline = time.monotonic() + FIFO_WAIT
    while True:
        try:
            fd = os.open(target.real, os.O_WRONLY | os.O_NONBLOCK | os.O_NOCTTY)
            break
        except OSError as exc:
            if exc.errno != errno.ENXIO or time.monotonic() > deadline:  # ENXIO: a FIFO no process reads
                failure = exc if exc.errno != errno.ENXIO else \
                    OSError(errno.ENXIO, f"no process read the FIFO within {FIFO_WAIT:g} s", target.name)
                failure.written = 0
                raise failure from None
            time.sleep(0.05)
    try:
        if stat.S_ISREG(os.fstat(fd).st_mode):
            raise OSError(errno.EEXIST, "it became a regular file while the run went on", target.name)
        os.set_blocking(fd, True)
    except OSError as exc:
        os.close(fd)
        exc.written = 0
        raise
    return fd


def _write_all(fd, data):
    view, total = memoryview(data), 0
    try:
        while view:
            written = os.write(fd, view)
            view, total = view[written:], total + written
    except OSError as exc:
        exc.written = total  # what went out before the failure
        raise


def _read_all(fd):
    os.lseek(fd, 0, os.SEEK_SET)
    parts = []
    while True:
        part = os.read(fd, 1 << 20)
        if not part:
            return b"".join(parts)
        parts.append(part)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
