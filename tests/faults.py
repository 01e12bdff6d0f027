"""Helpers of the fault suite (tests/test_faults_*.py): the console script in a subprocess,
a folder on a full file system, processes left behind."""
from __future__ import annotations

import contextlib
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

from helpers import console_script


def sheetsim(*args, cwd=None, env=None, timeout=300, preexec_fn=None, **kw):
    """``sheetsim ARGS`` to the end: (return code, stdout, stderr)."""
    done = subprocess.run([console_script(), *map(str, args)], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout, preexec_fn=preexec_fn, **kw)
    return done.returncode, done.stdout, done.stderr


def start(*args, cwd=None, env=None, preexec_fn=None):
    return subprocess.Popen([console_script(), *map(str, args)], cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=preexec_fn)


def one_line(err: str) -> str:
    """The single line a fault must end in: asserted one line, sheetsim's, no traceback."""
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith("sheetsim: wrote ")]
    assert "Traceback" not in err and len(lines) == 1 and lines[0].startswith("sheetsim: "), err[-3000:]
    return lines[0]


def wait_for(condition, seconds=60.0, step=0.02):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(step)
    raise AssertionError(f"not within {seconds} s: {condition}")


def imports_started(pid: int) -> bool:
    """The process has begun importing sheetsim's libraries (numpy loaded): sheetsim's
    package __init__ has run its first line (the early signal handlers)."""
    try:
        return "numpy" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def processes_with(text: str) -> list[str]:
    """Command lines of live (not zombie) processes that mention ``text``."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit() or int(proc.name) == os.getpid():
            continue
        try:
            cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            state = (proc / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if text in cmd and state != "Z":
            found.append(cmd)
    return found


FILLER = ".filler"


@contextlib.contextmanager
def full_disk(folder: Path, size="256k", files: dict | None = None):
    """``folder`` on a full file system: a tmpfs of ``size`` bytes where this test may mount
    one, filled by FILLER (yields None); else yields a preexec_fn that stops a child's files
    at 0 bytes (RLIMIT_FSIZE: every write then fails with EFBIG).  ``files``: name -> bytes
    written there before it is full."""
    folder.mkdir(parents=True, exist_ok=True)
    mounted = os.geteuid() == 0 and subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                                                   capture_output=True).returncode == 0
    try:
        for name, data in (files or {}).items():
            (folder / name).write_bytes(data)
        if mounted:
            fd = os.open(folder / FILLER, os.O_WRONLY | os.O_CREAT)
            with contextlib.suppress(OSError):
                while True:
                    os.write(fd, b"\0" * 4096)
            os.close(fd)
            yield None
        else:
            def limit():
                signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
                resource.setrlimit(resource.RLIMIT_FSIZE, (0, 0))
            yield limit
    finally:
        if mounted:
            subprocess.run(["umount", "-l", str(folder)], check=False)


def contents(folder: Path) -> list[str]:
    """What a folder holds, its subfolders' files too, the full disk's FILLER aside."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.name != FILLER)


def python(code: str, **kw):
    """A child Python (the test interpreter) running ``code``."""
    return subprocess.Popen([sys.executable, "-c", code], **kw)
