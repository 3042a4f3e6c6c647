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
