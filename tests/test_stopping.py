"""How a study stops (issue 22, item 3): local workers end when their parent is killed
with SIGKILL; Ctrl-C ends the study with exit 130, its finished chunks kept and one line
saying how to resume; --resume removes the temporary files a kill left behind."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from helpers import console_script
from sheetsim.cli import main
from sheetsim.errors import Interrupted
from sheetsim.studies import stopping


def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"                       # a zombie has ended; only its parent's reaper is missing


def _study(tmp_path, workers: int):
    (tmp_path / "u.toml").write_text("[uncertain]\nmass = { pct = 5 }\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    return subprocess.Popen([console_script(), "uq", "--uncertain", "u.toml", "--samples", "65536", "--chunk", "64",
                             "--workers", str(workers), "-o", "r.csv"], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait(what, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if what():
            return True
        time.sleep(0.1)
    return False


def test_kill_9_of_a_study_leaves_no_worker(tmp_path):
    proc = _study(tmp_path, 3)                    # this process and 2 workers
    workers = []
    try:
        assert _wait(lambda: len(_children(proc.pid)) >= 2 or proc.poll() is not None, 120)
        workers = _children(proc.pid)
        assert len(workers) >= 2 and all(_alive(w) for w in workers)
        proc.kill()
        proc.wait()
        assert _wait(lambda: not any(_alive(w) for w in workers), 10), [w for w in workers if _alive(w)]
    finally:
        for w in workers:
            if _alive(w):
                os.kill(w, signal.SIGKILL)
        proc.kill()
        proc.communicate()


@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_ends_the_study_with_130_and_keeps_its_chunks(tmp_path, workers):
    proc = _study(tmp_path, workers)
    try:
        parts = tmp_path / "r.csv.parts"
        assert _wait(lambda: list(parts.glob("chunk_*.npz")) or proc.poll() is not None, 120)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    kept = sorted(parts.glob("chunk_*.npz"))
    assert proc.returncode == 130, err
    assert err.count("\n") == 1 and "Traceback" not in err and "SystemError" not in err, err
    assert err.startswith(f"sheetsim: interrupted; {len(kept)} of 1024 chunks kept in r.csv.parts, rerun the same "
                          "command with --resume")
    assert 1 <= len(kept) < 1024 and not (tmp_path / "r.csv").exists()
    if workers > 1:
        assert _wait(lambda: not _children(proc.pid), 5)


def test_a_worker_whose_parent_is_gone_ends_by_itself():
    pid = os.fork()
    if pid == 0:                                  # the child: "its parent" is a process that is not its parent
        stopping.die_with_parent(os.getppid() + 100000)
        os._exit(0)                               # not reached: die_with_parent ends it with 1
    _, status = os.waitpid(pid, 0)
    assert os.WEXITSTATUS(status) == 1


def test_a_worker_ended_while_sending_a_result_does_not_keep_the_study_from_exiting():
    # a worker ended mid-result (the study ended it while it sent a chunk this process had
    # also run) left the pool's thread reading the rest for ever, and Python's exit hook
    # joins that thread: the study printed its answer and never exited.  Here the half
    # result is written by hand (a length, then 10 of its bytes), the same state every time.
    code = ("import os, struct, time\n"
            "from concurrent.futures import ProcessPoolExecutor\n"
            "from sheetsim.studies.executors import _end_pool\n"
            "pool = ProcessPoolExecutor(max_workers=1)\n"
            "pool.submit(time.sleep, 60)\n"
            "time.sleep(1)\n"
            "os.write(pool._result_queue._writer.fileno(), struct.pack('!i', 1 << 20) + b'x' * 10)\n"
            "time.sleep(0.5)\n"
            "_end_pool(pool)\n"
            "print('ended', flush=True)\n")
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout == "ended\n", done.stderr[-2000:]
    assert time.perf_counter() - t0 < 30


def test_a_numba_wrapped_ctrl_c_is_an_interrupt():
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as ki:
            raise SystemError("CPUDispatcher(<function kernel>) returned a result with an exception set") from ki
    except SystemError as exc:
        assert stopping.is_interrupt(exc)
    assert not stopping.is_interrupt(SystemError("other"))


def test_resume_removes_the_temporary_files_a_kill_left(tmp_path, monkeypatch, capsys):
    import sheetsim.studies.executors as executors

    monkeypatch.chdir(tmp_path)
    (tmp_path / "u.toml").write_text("[uncertain]\nmass = { pct = 5 }\n")
    argv = ["uq", "--uncertain", "u.toml", "--samples", "8", "--chunk", "4", "--workers", "1", "--band-samples", "0",
            "--set", "t_end=0.3", "-o", "r.csv"]
    real, calls = executors._chunk_task, []

    def stopping_second(*a):
        calls.append(a[2])
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*a)

    monkeypatch.setattr(executors, "_chunk_task", stopping_second)
    assert main(argv) == 130
    assert "1 of 2 chunks kept in r.csv.parts, rerun the same command with --resume" in capsys.readouterr().err
    left = [tmp_path / ".r.k3j_x9aq.csv.tmp", tmp_path / ".r.meta.a1b2c3d4.json.tmp",
            tmp_path / "r.csv.parts" / ".chunk_000001.zz9zz9zz.npz.tmp"]
    for p in left:
        p.write_text("half a file")
    mine = tmp_path / ".r.notmine.csv.tmp"                     # not a name atomic_write makes: kept
    mine.write_text("keep")
    monkeypatch.setattr(executors, "_chunk_task", real)
    assert main([*argv, "--resume"]) == 0
    assert not any(p.exists() for p in left) and mine.read_text() == "keep"
    assert len((tmp_path / "r.csv").read_text().splitlines()) == 9
    with pytest.raises(Interrupted):
        raise Interrupted("x")


def test_a_study_killed_three_times_resumes_to_the_same_bytes(tmp_path):
    """SIGKILL (no handler runs) at three points, each after more chunks are kept, then
    --resume to the end: the results equal an uninterrupted run's to the byte."""
    (tmp_path / "u.toml").write_text("[uncertain]\nmass = { pct = 5 }\nh_cg = { pct = 10 }\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    argv = [console_script(), "uq", "--uncertain", "u.toml", "--samples", "8192", "--chunk", "64", "--workers", "1",
            "--band-samples", "0"]
    subprocess.run(argv + ["-o", "whole.csv"], cwd=tmp_path, env=env, check=True, capture_output=True, timeout=300)
    parts = tmp_path / "r.csv.parts"
    for kill in range(3):
        before = len(list(parts.glob("chunk_*.npz")))
        proc = subprocess.Popen(argv + ["-o", "r.csv"] + (["--resume"] if kill else []), cwd=tmp_path, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            assert _wait(lambda: len(list(parts.glob("chunk_*.npz"))) > before + 2 or proc.poll() is not None, 120)
            assert proc.poll() is None, "the study ended before it was killed"
            proc.kill()
            proc.wait()
        finally:
            proc.kill()
            proc.communicate()
    assert 3 <= len(list(parts.glob("chunk_*.npz"))) < 128 and not (tmp_path / "r.csv").exists()
    subprocess.run(argv + ["-o", "r.csv", "--resume"], cwd=tmp_path, env=env, check=True, capture_output=True,
                   timeout=300)
    assert (tmp_path / "r.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()
    assert not parts.exists()
