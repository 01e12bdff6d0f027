"""Faults of the machine around a write (issue 36): a file that appears at the output while
sheetsim works, a device or pipe at the output name, a full disk, a name too long, a study
running on the same output; each ends in one line, exit 2, and loses no file."""
from __future__ import annotations

import os
import signal
import stat
import subprocess
import time

import pytest

from faults import contents, full_disk, one_line, python, sheetsim, start, wait_for
from sheetsim.outputs import atomic_write, check_output, leftovers, temporary
from sheetsim.errors import SheetsimError

TINY = ("--set", "t_end=0.05")


def test_a_file_appearing_while_workbook_writes_is_never_replaced(tmp_path):
    out = tmp_path / "t.xlsx"
    proc = start("workbook", "-o", out, cwd=tmp_path)   # the whole run: seconds of writing
    wait_for(lambda: leftovers(out), step=0.005)        # checked, and writing: the analyst saves now
    out.write_text("the analyst's file")
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 2
    assert "appeared while sheetsim was writing it" in one_line(err) and str(out) in err
    assert out.read_text() == "the analyst's file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.xlsx"]


def test_force_replaces_a_regular_file_atomically(tmp_path):
    out = tmp_path / "t.csv"
    out.write_text("old")
    code, _, err = sheetsim("run", *TINY, "--csv", out, "--force", cwd=tmp_path)
    assert code == 0, err
    assert out.read_text().startswith("t,")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


def _special(path, kind):
    if kind == "fifo":
        os.mkfifo(path)
    else:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))      # /dev/null's numbers


@pytest.mark.parametrize("kind", ["fifo", "device"])
@pytest.mark.parametrize("force", [False, True])
@pytest.mark.parametrize("command", [("run", *TINY, "--csv"), ("workbook", *TINY, "-o"), ("uq", "--init", "-o"),
                                     ("plot", *TINY, "-o")])
def test_a_device_or_pipe_is_never_replaced(tmp_path, kind, force, command):
    if kind == "device" and os.geteuid() != 0:
        kind = "fifo"                                   # mknod of a device needs root; a pipe is as special
    suffix = {"run": ".csv", "workbook": ".xlsx", "uq": ".toml", "plot": ".png"}[command[0]]
    node = tmp_path / f"node{suffix}"
    _special(node, kind)
    code, _, err = sheetsim(*command, node, *(["--force"] if force else []), cwd=tmp_path, timeout=300)
    assert code == 2, err
    assert "not a regular file" in one_line(err) and str(node) in err
    assert not stat.S_ISREG(os.lstat(node).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == [node.name]


def test_a_link_to_a_regular_file_is_written_through(tmp_path):
    real, link = tmp_path / "real.csv", tmp_path / "link.csv"
    real.write_text("old")
    link.symlink_to(real)
    check_output(link, force=True)
    atomic_write(link, lambda tmp: open(tmp, "w").write("new"))
    assert link.is_symlink() and real.read_text() == "new"


@pytest.mark.parametrize("command", [("workbook", *TINY, "-o", "w.xlsx"), ("run", *TINY, "--csv", "r.csv"),
                                     ("uq", *TINY, "--uncertain", "U", "--samples", "2048", "--workers", "1",
                                      "-o", "u.csv"), ("plot", *TINY, "-o", "p.png"),
                                     ("uq", "--init", "-o", "U2.toml")])
def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, command):
    uncertain = tmp_path / "U.toml"
    assert sheetsim("uq", "--init", "-o", uncertain)[0] == 0
    disk = tmp_path / "disk"
    with full_disk(disk) as limit:
        args = [str(uncertain) if a == "U" else a for a in command]
        out = disk / args[-1]
        args[-1] = out
        code, _, err = sheetsim(*args, cwd=tmp_path, preexec_fn=limit)
        assert code == 2, err
        line = one_line(err)
        # the output, or a study's chunk (RESULTS.parts/chunk_N.csv): the chunks kept before
        # it stay for --resume once there is space, with no temporary and no lock among them
        # (or the study's lock file, .u.csv.parts.lock, when not even that fits)
        named = line.split(": ")[1][len("cannot write "):]
        assert named.startswith((str(out), str(disk / f".{out.name}.parts.lock"))), line
        assert "no space left" in line or "too large" in line
        left = contents(disk)
        assert left == [] or (command[0] == "uq" and left[0] == "u.csv.parts"
                              and all(p.startswith("u.csv.parts/chunk_") or p == "u.csv.parts/manifest.json"
                                      for p in left[1:])), left


def test_a_full_disk_keeps_the_file_force_would_replace(tmp_path):
    disk = tmp_path / "disk"
    with full_disk(disk, files={"w.xlsx": b"kept" * 100}) as limit:
        out = disk / "w.xlsx"
        code, _, err = sheetsim("workbook", *TINY, "-o", out, "--force", cwd=tmp_path, preexec_fn=limit)
        assert code == 2 and "cannot write" in one_line(err)
        assert out.read_bytes() == b"kept" * 100
        assert contents(disk) == ["w.xlsx"]


@pytest.mark.parametrize("option", ["--csv", "--params"])
def test_a_name_too_long_is_one_line(tmp_path, option):
    name = ("x" * 300 + ".csv") if option == "--csv" else ("y" * 4426 + ".toml")
    code, _, err = sheetsim("run", *TINY, option, name, cwd=tmp_path)
    assert code == 2 and "file name too long" in one_line(err)
    assert list(tmp_path.iterdir()) == []


def test_every_temporary_matches_the_one_pattern_and_goes_on_an_error(tmp_path):
    out = tmp_path / "w.xlsx"
    made = []

    def write(tmp):
        made.append(tmp)
        made.append(temporary(tmp))                    # a second stage, as the workbook's rows
        assert sorted(map(str, leftovers(out))) == sorted(made)
        raise OSError(28, "No space left on device")

    with pytest.raises(SheetsimError, match=f"cannot write {out}: no space left on device"):
        atomic_write(out, write)
    assert made and list(tmp_path.iterdir()) == []


HOLD = """
import sys, time
from sheetsim.studies.parts_lock import owned
with owned(sys.argv[1]):
    print("held", flush=True)
    time.sleep(120)
"""


def test_a_running_study_keeps_its_parts_from_force_and_resume(tmp_path):
    uncertain = tmp_path / "U.toml"
    assert sheetsim("uq", "--init", "-o", uncertain)[0] == 0
    parts = tmp_path / "same.csv.parts"
    parts.mkdir()
    (parts / "chunk_000000.csv").write_text("kept")
    holder = python(HOLD.replace("sys.argv[1]", repr(str(parts))), stdout=-1, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        for extra in (["--force"], ["--resume"]):
            code, _, err = sheetsim("uq", *TINY, "--uncertain", uncertain, "--samples", "64", "-o",
                                    tmp_path / "same.csv", *extra, cwd=tmp_path)
            assert code == 2, err
            line = one_line(err)
            assert "belongs to a study still running" in line and f"pid {holder.pid}" in line
            assert (parts / "chunk_000000.csv").read_text() == "kept"
    finally:
        holder.kill()
        holder.wait()
    # its owner gone (even by SIGKILL), the folder is free: --force starts over
    code, _, err = sheetsim("uq", *TINY, "--uncertain", uncertain, "--samples", "64", "-o", tmp_path / "same.csv",
                            "--force", cwd=tmp_path)
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["U.toml", "same.csv", "same.csv.bands.csv",
                                                          "same.csv.meta.json"] or not parts.exists()
    assert not parts.exists() and not list(tmp_path.glob(".*.lock"))


def test_two_studies_on_one_output_one_refuses(tmp_path):
    uncertain = tmp_path / "U.toml"
    assert sheetsim("uq", "--init", "-o", uncertain)[0] == 0
    out = tmp_path / "same.csv"
    args = ("uq", "--set", "t_end=2", "--uncertain", uncertain, "--samples", "16384", "--workers", "1",
            "-o", out, "--force")
    first = start(*args, cwd=tmp_path)
    try:
        wait_for(lambda: list(tmp_path.glob(".same.csv.parts.lock")), seconds=120)
        time.sleep(0.2)
        code, _, err = sheetsim(*args, cwd=tmp_path)
        assert first.poll() is None, "the first study ended before the second started: make it longer"
        assert code == 2 and "belongs to a study still running" in one_line(err)
        first.send_signal(signal.SIGINT)                # no need to wait for all of it: stopped, chunks kept
        _, first_err = first.communicate(timeout=600)
        # (after the compile notice, on a machine that has not compiled this study's kernel)
        said = [x for x in first_err.splitlines() if not x.startswith("sheetsim: compiling ")]
        assert first.returncode == 130 and len(said) == 1 and "--resume" in said[0], first_err
        code, _, err = sheetsim(*args[:-1], "--resume", cwd=tmp_path)      # and it resumes
        assert code == 0, err
    finally:
        if first.poll() is None:
            first.kill()
    assert out.is_file() and not (tmp_path / "same.csv.parts").exists()


def test_a_cache_that_cannot_be_written_leaves_no_temporary(tmp_path):
    cache = tmp_path / "cache"
    with full_disk(cache) as limit:
        env = {**os.environ, "SHEETSIM_CACHE": str(cache), "SHEETSIM_ENGINE": "compiled"}
        code, _, err = sheetsim("run", *TINY, cwd=tmp_path, env=env, preexec_fn=limit)
        assert code == 0, err
        assert "cannot be written" in err and "Traceback" not in err
        assert contents(cache) == []


def test_two_workbooks_forced_at_once_leave_one_valid_file(tmp_path):
    import zipfile

    out = tmp_path / "w.xlsx"
    procs = [start("workbook", *TINY, "-o", out, "--force", cwd=tmp_path) for _ in range(2)]
    for proc in procs:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
    assert [p.name for p in tmp_path.iterdir()] == ["w.xlsx"] and zipfile.ZipFile(out).testzip() is None


def test_a_read_only_folder_and_a_folder_as_the_name_are_one_line(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    (tmp_path / "dir.csv").mkdir()
    code, _, err = sheetsim("run", *TINY, "--csv", tmp_path / "dir.csv", cwd=tmp_path)
    assert code == 2 and "is a folder" in one_line(err)
    # root writes in any folder: a read-only file system for it, a folder without write permission otherwise
    mounted = os.geteuid() == 0 and subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(folder)],
                                                   capture_output=True).returncode == 0
    if not mounted:
        folder.chmod(0o555)
    try:
        code, _, err = sheetsim("run", *TINY, "--csv", folder / "r.csv", cwd=tmp_path)
        assert code == 2 and "cannot write in the folder" in one_line(err)
        assert list(folder.iterdir()) == []
    finally:
        if mounted:
            subprocess.run(["umount", "-l", str(folder)], check=False)
