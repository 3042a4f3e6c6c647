"""The tool's outputs on every kind of path: nothing is destroyed, and a failed run changes nothing.

Each case asserts the exit status, the message and the state of every file afterwards. Device
nodes are made with mknod in the test's own folder (copies of /dev/null and /dev/full), never
the real /dev; where the machine does not allow mknod those cases are skipped and say so.
"""

import json
import os
import stat
import subprocess
import sys
import threading

import pytest

from gyrograv import sample
from support import run  # the tool in this process

REC = sample.sample_path()
ARGS = ["--period", "420", "--units", "arcsec"]
PRE = '{"earlier": true}\n'


def device(tmp_path, name, minor):
    path = tmp_path / name
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, minor))
    except (PermissionError, OSError) as exc:
        pytest.skip(f"cannot make a device node here: {exc}")
    return path


def test_a_device_is_written_through_not_replaced(tmp_path):
    null = device(tmp_path, "null", 3)  # a copy of /dev/null
    p = run(REC, *ARGS, "--json", null)
    assert p.returncode == 0, p.stderr
    assert stat.S_ISCHR(os.stat(null).st_mode)


def test_a_full_device_fails_cleanly_and_no_other_output_is_replaced(tmp_path):
    full = device(tmp_path, "full", 7)  # a copy of /dev/full: every write fails with ENOSPC
    pre = tmp_path / "pre.json"
    pre.write_text(PRE)
    p = run(REC, *ARGS, "--json", pre, "--table", full)
    assert p.returncode == 2 and "No space left on device" in p.stderr and "no existing output was replaced" in p.stderr
    assert pre.read_text() == PRE and stat.S_ISCHR(os.stat(full).st_mode)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["full", "pre.json"]  # no temporary file left


def test_a_fifo_is_written_through(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    def read():
        with open(fifo, "rb") as fh:
            got.append(fh.read())

    reader = threading.Thread(target=read)
    reader.start()
    p = run(REC, *ARGS, "--json", fifo)
    reader.join(timeout=30)
    assert p.returncode == 0, p.stderr
    assert json.loads(got[0])["method"] == "joint"
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_a_symlink_to_standard_output_writes_to_it(tmp_path):
    link = tmp_path / "out.json"
    link.symlink_to("/proc/self/fd/1")
    p = subprocess.run([sys.executable, "-m", "gyrograv", str(REC), *ARGS, "--json", str(link)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert '"method": "joint"' in p.stdout
    assert link.is_symlink() and os.readlink(link) == "/proc/self/fd/1"


def test_a_symlink_stays_a_link_and_its_target_is_replaced(tmp_path):
    target = tmp_path / "real.json"
    target.write_text(PRE)
    target.chmod(0o640)
    link = tmp_path / "link.json"
    link.symlink_to(target.name)
    p = run(REC, *ARGS, "--json", link)
    assert p.returncode == 0, p.stderr
    assert link.is_symlink() and json.loads(target.read_text())["method"] == "joint"
    assert stat.S_IMODE(target.stat().st_mode) == 0o640      # the mode is kept


def test_hard_links_are_kept(tmp_path):
    a = tmp_path / "a.json"
    a.write_text(PRE)
    b = tmp_path / "b.json"
    os.link(a, b)
    p = run(REC, *ARGS, "--json", a)
    assert p.returncode == 0, p.stderr
    assert os.path.samefile(a, b) and json.loads(b.read_text())["method"] == "joint"


def test_a_new_file_gets_the_umask_mode(tmp_path):
    out = tmp_path / "new.json"
    old = os.umask(0o022)
    try:
        assert run(REC, *ARGS, "--json", out).returncode == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o644


@pytest.mark.parametrize("case", ["read-only", "same as input", "hard link to input", "symlink to input",
                                  "missing directory", "directory", "name too long"])
def test_refused_outputs_leave_everything_as_it_was(tmp_path, case):
    rec = tmp_path / "rec.csv"
    rec.write_bytes(REC.read_bytes())
    pre = tmp_path / "pre.json"
    pre.write_text(PRE)
    if case == "read-only":
        out = tmp_path / "ro.json"
        out.write_text(PRE)
        out.chmod(0o444)
        message = "is read-only (mode 0444)"
    elif case == "same as input":
        out, message = rec, "is one of the input recordings"
    elif case == "hard link to input":
        out = tmp_path / "hard.csv"
        os.link(rec, out)
        message = "is one of the input recordings"
    elif case == "symlink to input":
        out = tmp_path / "soft.json"
        out.symlink_to(rec.name)
        message = "is one of the input recordings"
    elif case == "missing directory":
        out, message = tmp_path / "nodir" / "o.json", "does not exist"
    elif case == "directory":
        out, message = tmp_path, "is a directory"
    else:
        out, message = tmp_path / ("x" * 300 + ".json"), "File name too long"
    before = {x.name: (x.read_bytes() if x.is_file() else None) for x in tmp_path.iterdir()}
    p = run(rec, *ARGS, "--table", pre, "--json", out)
    assert p.returncode == 2 and message in p.stderr, p.stderr
    assert p.stdout == ""
    after = {x.name: (x.read_bytes() if x.is_file() else None) for x in tmp_path.iterdir()}
    assert after == before


def test_a_plot_that_cannot_be_written_replaces_no_earlier_output(tmp_path):
    pre = tmp_path / "pre.json"
    pre.write_text(PRE)
    p = run(REC, *ARGS, "--json", pre, "--plot", tmp_path / "nodir" / "p.png")
    assert p.returncode == 2 and "does not exist" in p.stderr
    assert pre.read_text() == PRE


def test_a_full_standard_output_is_a_message_not_a_traceback(tmp_path):
    """`gyrograv ... > /dev/full`: ENOSPC when the report is printed; exit 2, one line, no traceback."""
    with open("/dev/full", "w") as full:
        p = subprocess.run([sys.executable, "-m", "gyrograv", str(REC), *ARGS], stdout=full, stderr=subprocess.PIPE,
                           text=True)
    assert p.returncode == 2
    assert p.stderr.strip() == "gyrograv: error: cannot print the results: No space left on device", p.stderr


def test_an_input_name_too_long_and_a_directory_are_messages(tmp_path):
    p = run(tmp_path / ("y" * 300 + ".csv"), *ARGS)
    assert p.returncode == 2 and "File name too long" in p.stderr
    p = run(tmp_path, *ARGS)
    assert p.returncode == 2 and "is a directory" in p.stderr


# --- the issue-22 cases: stdin, append-mode streams, batches all or nothing, full disks, inodes -----

def listing(folder):
    return {x.name: (x.read_bytes() if x.is_file() else "dir") for x in folder.iterdir()}


def test_the_file_behind_standard_input_is_an_input(tmp_path):
    """`gg - --table data.csv < data.csv` destroyed data.csv: '-' was left out of the input check."""
    data = tmp_path / "data.csv"
    data.write_bytes(REC.read_bytes())
    saved = os.dup(0)
    try:
        with open(data, "rb") as fh:
            os.dup2(fh.fileno(), 0)
        p = run("-", *ARGS, "--table", data)
    finally:
        os.dup2(saved, 0)
        os.close(saved)
    assert p.returncode == 2 and "standard input" in p.stderr and "would be overwritten" in p.stderr, p.stderr
    assert data.read_bytes() == REC.read_bytes() and [x.name for x in tmp_path.iterdir()] == ["data.csv"]
    p = run("-", *ARGS, "--json", "/dev/stdin")
    assert p.returncode == 2 and "standard input" in p.stderr


def test_writing_through_standard_output_appends_to_the_file_behind_it(tmp_path):
    """`gg rec.csv --json /dev/stdout >> exp.log` truncated exp.log: the stream is written to, not reopened."""
    log = tmp_path / "exp.log"
    log.write_text("EARLIER LOG\n")
    with open(log, "ab") as fh:
        p = subprocess.run([sys.executable, "-m", "gyrograv", str(REC), *ARGS, "--json", "/dev/stdout"], stdout=fh,
                           stderr=subprocess.PIPE, text=True)
    assert p.returncode == 0, p.stderr
    text = log.read_text()
    assert text.startswith("EARLIER LOG\nfile ") and text.count("method           joint") == 1
    report_end = text.index("\n{")  # the report printed, then the JSON after it
    assert json.loads(text[report_end + 1:])["method"] == "joint"


@pytest.mark.parametrize("how", ["made a directory during the fit", "immutable", "rename fails"])
def test_a_batch_is_written_all_or_nothing(tmp_path, monkeypatch, how):
    """--json A.json --table B.csv with B.csv unwritable at the end: A.json was replaced, and the message said not."""
    from gyrograv.cli import outputs as _outputs, command as cli

    a, b = tmp_path / "A.json", tmp_path / "B.csv"
    a.write_text(PRE)
    if how == "made a directory during the fit":
        one = cli._one

        def fit_then_spoil(*args, **kwargs):
            row = one(*args, **kwargs)
            b.mkdir()
            return row
        monkeypatch.setattr(cli, "_one", fit_then_spoil)
    elif how == "immutable":
        b.write_text("old table\n")
        if subprocess.run(["chattr", "+i", str(b)], capture_output=True).returncode != 0:
            pytest.skip("chattr +i is not available on this file system")
    else:
        b.write_text("old table\n")
        real = os.replace

        def replace(src, dst):
            if str(dst).endswith("B.csv"):
                raise PermissionError(1, "Operation not permitted (simulated)", str(dst))
            return real(src, dst)
        monkeypatch.setattr(_outputs.os, "replace", replace)
    before = listing(tmp_path)
    try:
        p = run(REC, *ARGS, "--json", a, "--table", b)
    finally:
        if how == "immutable":
            subprocess.run(["chattr", "-i", str(b)])
    assert p.returncode == 2 and "cannot write" in p.stderr and "no existing output was replaced" in p.stderr, p.stderr
    if how == "made a directory during the fit":
        before["B.csv"] = "dir"  # what the test itself made
    assert listing(tmp_path) == before  # A.json as it was, and no temporary file left


def test_the_rollback_restores_a_hard_linked_output_too(tmp_path, monkeypatch):
    """The device written last fails: the table rewritten in place (it has two links) gets its old bytes back."""
    from gyrograv.cli import outputs as _outputs

    h, h2 = tmp_path / "h.csv", tmp_path / "h2.csv"
    h.write_text("old,table\n")
    os.link(h, h2)
    null = device(tmp_path, "null", 3)

    def fail(target, data):
        exc = OSError(5, "Input/output error (simulated)", target.name)
        exc.written = 0  # as _write_all marks it: nothing went out
        raise exc
    monkeypatch.setattr(_outputs, "_write_through", fail)
    before = listing(tmp_path)
    p = run(REC, *ARGS, "--json", null, "--table", h)
    assert p.returncode == 2 and "Input/output error" in p.stderr and "no existing output was replaced" in p.stderr
    assert listing(tmp_path) == before and os.path.samefile(h, h2)


def test_two_hard_links_of_one_file_are_one_output(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.csv"
    a.write_text(PRE)
    os.link(a, b)
    p = run(REC, *ARGS, "--json", a, "--table", b)
    assert p.returncode == 2 and "name the same file" in p.stderr and p.stdout == ""
    assert a.read_text() == PRE and os.path.samefile(a, b)


def test_a_fifo_without_a_reader_is_refused_not_waited_on_forever(tmp_path, monkeypatch):
    from gyrograv.cli import outputs as _outputs

    monkeypatch.setattr(_outputs, "FIFO_WAIT", 0.2)
    fifo, pre = tmp_path / "keep.json", tmp_path / "pre.csv"
    os.mkfifo(fifo)
    pre.write_text("old,table\n")
    p = run(REC, *ARGS, "--json", fifo, "--table", pre)
    assert p.returncode == 2 and "no process read the FIFO" in p.stderr, p.stderr
    assert "no existing output was replaced" in p.stderr
    assert pre.read_text() == "old,table\n" and stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["keep.json", "pre.csv"]  # no .keep.json.*.tmp


@pytest.mark.parametrize("signame", ["SIGTERM", "SIGINT", "SIGHUP"])
def test_a_signal_while_staging_leaves_no_temporary_file(tmp_path, monkeypatch, signame, ctrl_c):
    """The signal arrives during the fsync of a staged file; it is held until the batch is undone."""
    import signal

    from gyrograv.cli import outputs as _outputs

    number = getattr(signal, signame)
    real = os.fsync

    def fsync_and_signal(fd):
        os.kill(os.getpid(), number)
        return real(fd)
    monkeypatch.setattr(_outputs.os, "fsync", fsync_and_signal)
    a, b = tmp_path / "a.json", tmp_path / "b.csv"
    a.write_text(PRE)
    before = listing(tmp_path)
    p = run(REC, *ARGS, "--json", a, "--table", b)
    assert p.returncode == 128 + number, (p.returncode, p.stderr)
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    assert listing(tmp_path) == before
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL or signame != "SIGTERM"  # the handler is restored


@pytest.mark.parametrize("signame", ["SIGTERM", "SIGINT", "SIGHUP"])
def test_a_signal_another_thread_takes_is_held_too(tmp_path, monkeypatch, signame, ctrl_c):
    """The mask holds a signal for the thread that sets it; a signal sent to the process while another
    thread is alive (and does not block it) is taken by that thread, and Python then runs its handler in
    the main thread at once, in the middle of the batch. The batch must still finish staging, then be
    undone: both staged files reach their fsync, and nothing is left behind."""
    import signal
    import time

    from gyrograv.cli import outputs as _outputs

    number = getattr(signal, signame)
    real = os.fsync
    synced = []

    def fsync_and_signal(fd):
        if not synced:
            os.kill(os.getpid(), number)   # the other thread takes it: the main thread blocks it
            time.sleep(0.05)               # time for its handler to run (in the main thread, if it is not held)
        synced.append(fd)
        return real(fd)
    monkeypatch.setattr(_outputs.os, "fsync", fsync_and_signal)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=True)
    other.start()
    try:
        a, b = tmp_path / "a.json", tmp_path / "b.csv"
        a.write_text(PRE)
        before = listing(tmp_path)
        p = run(REC, *ARGS, "--json", a, "--table", b)
    finally:
        stop.set()
        other.join(timeout=10)
    assert p.returncode == 128 + number, (p.returncode, p.stderr)
    assert len(synced) >= 2                # held: the second file was staged before the batch was undone
    assert listing(tmp_path) == before


# --- a full disk: a small tmpfs of our own -------------------------------------------------------

@pytest.fixture
def full_disk(tmp_path):
    """A 64 KiB tmpfs, filled to the last block (root only: skipped where it cannot be mounted)."""
    mount = tmp_path / "small"
    mount.mkdir()
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)], capture_output=True, text=True)
    if p.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here (needs root): {p.stderr.strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=True)


def fill(folder):
    with open(folder / "filler", "wb", buffering=0) as fh:
        try:
            while True:
                fh.write(b"\0" * 4096)
        except OSError as exc:
            assert exc.errno == 28  # ENOSPC
    with pytest.raises(OSError):
        (folder / "probe").write_bytes(b"x" * 4096)
    (folder / "probe").unlink(missing_ok=True)


def test_a_full_disk_and_a_hard_linked_output_change_nothing(full_disk):
    """--json h.json, hard-linked to h2.json, on a full disk: h.json was left as 4,096 bytes of truncated JSON."""
    h, h2, pre = full_disk / "h.json", full_disk / "h2.json", full_disk / "pre.csv"
    h.write_bytes(b"")  # no block: the new JSON needs one
    os.link(h, h2)
    pre.write_text("old,table\n")
    fill(full_disk)
    before = listing(full_disk)
    for extra in (["--json", h], ["--table", pre, "--json", h], ["--json", full_disk / "new.json"]):
        p = run(REC, *ARGS, *extra)
        assert p.returncode == 2 and "No space left on device" in p.stderr, p.stderr
        assert "no existing output was replaced" in p.stderr
        assert listing(full_disk) == before and os.path.samefile(h, h2)


def test_a_hard_linked_output_is_written_when_there_is_room(full_disk):
    h, h2 = full_disk / "h.json", full_disk / "h2.json"
    h.write_text(PRE)
    os.link(h, h2)
    assert run(REC, *ARGS, "--json", h).returncode == 0
    assert json.loads(h2.read_text())["method"] == "joint" and os.path.samefile(h, h2)


def test_without_hard_links_the_backup_is_a_copy_and_the_rollback_still_works(tmp_path, monkeypatch):
    """A file system without hard links (EPERM from link): the replaced file is kept as a copy instead."""
    from gyrograv.cli import outputs as _outputs

    def no_links(src, dst):
        raise PermissionError(1, "Operation not permitted (simulated: no hard links)", str(src))
    monkeypatch.setattr(_outputs.os, "link", no_links)
    a, b = tmp_path / "A.json", tmp_path / "B.csv"
    a.write_text(PRE)
    b.write_text("old table\n")
    real = os.replace

    def replace(src, dst):
        if str(dst).endswith("B.csv") and str(src).endswith(".tmp"):
            raise PermissionError(1, "Operation not permitted (simulated)", str(dst))
        return real(src, dst)
    monkeypatch.setattr(_outputs.os, "replace", replace)
    before = listing(tmp_path)
    p = run(REC, *ARGS, "--json", a, "--table", b)
    assert p.returncode == 2 and "no existing output was replaced" in p.stderr, p.stderr
    assert listing(tmp_path) == before
