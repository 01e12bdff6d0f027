"""A compiled-loop cache that cannot crash a run (issue 32): an entry that is empty, cut
short, garbage, written before entries carried a checksum, or copied from another loop's
entry is removed and rebuilt with one notice; a cache folder that cannot be made or written
costs only the cache.  Each run is a process of its own (a bad entry used to kill it with
SIGSEGV), and its numbers are the Python engine's to the bit."""
from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from sheetsim.engine.objcache import HEADER, MAGIC

# two loops, so two entries: the generic one and the one specialised on aero_on (a switch)
CHILD = """
import sys
import numpy as np
import sheetsim
base = sheetsim.load_params().with_values(t_end=0.05)
frames = [sheetsim.simulate(base), sheetsim.simulate(base.with_values(aero_on=1.0))]
np.save(sys.argv[1], np.concatenate([f.to_numpy() for f in frames]))
"""
COMPILING = "sheetsim: compiling the row loop"


def _run(cache, out, engine="compiled", preexec_fn=None):
    env = {k: v for k, v in os.environ.items() if k not in ("SHEETSIM_ENGINE", "SHEETSIM_CACHE")}
    env.update(SHEETSIM_CACHE=str(cache), SHEETSIM_ENGINE=engine)
    return subprocess.run([sys.executable, "-c", CHILD, str(out)], capture_output=True, text=True, env=env,
                          timeout=600, preexec_fn=preexec_fn)


def _numbers(proc, out):
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stderr}"
    assert "Traceback" not in proc.stderr
    return np.load(out)


def _same(got, want):
    assert got.shape == want.shape and got.tobytes() == want.tobytes()


@pytest.fixture(scope="module")
def python_numbers(tmp_path_factory):
    base = tmp_path_factory.mktemp("python")
    proc = _run(base / "cache", base / "python.npy", engine="python")
    numbers = _numbers(proc, base / "python.npy")
    assert proc.stderr == "" and numbers.shape[0] == 2 * 51
    return numbers


@pytest.fixture(scope="module")
def sound_cache(tmp_path_factory, python_numbers):
    """A cache holding the two loops' entries, as the first compiled run leaves it."""
    base = tmp_path_factory.mktemp("sound")
    cache = base / "cache"
    proc = _run(cache, base / "first.npy")
    _same(_numbers(proc, base / "first.npy"), python_numbers)
    assert proc.stderr.count(COMPILING) == 1 and "damaged" not in proc.stderr      # one notice, two loops
    entries = sorted(cache.glob("*.o"))
    assert len(entries) == 2 and all(e.read_bytes().startswith(MAGIC) for e in entries)
    return cache


def _garbage(entry, other):
    entry.write_bytes(np.random.default_rng(32).bytes(entry.stat().st_size))


def _empty(entry, other):
    entry.write_bytes(b"")


def _half(entry, other):
    entry.write_bytes(entry.read_bytes()[:entry.stat().st_size // 2])


def _header_only_half(entry, other):
    entry.write_bytes(entry.read_bytes()[:HEADER // 2])


def _foreign(entry, other):
    shutil.copyfile(other, entry)


def _before_checksums(entry, other):
    entry.write_bytes(entry.read_bytes()[HEADER:])     # the bare object code, as entries were


def _flipped(entry, other):
    data = bytearray(entry.read_bytes())
    data[HEADER + 1000] ^= 0x40
    entry.write_bytes(bytes(data))


DAMAGE = {  # how an entry is spoiled: the reason its notice gives
    "garbage": (_garbage, "no checksum header"),
    "empty": (_empty, "empty"),
    "truncated to half": (_half, r"\d+ bytes of object code where \d+ were written"),
    "cut inside its header": (_header_only_half, r"cut short at \d+ bytes"),
    "foreign": (_foreign, "a foreign entry"),
    "from before checksums": (_before_checksums, "written before entries carried one"),
    "one bit flipped": (_flipped, "does not match its checksum"),
}


@pytest.mark.parametrize("damage", DAMAGE)
def test_a_damaged_entry_is_rebuilt_with_one_notice_and_the_python_engines_numbers(damage, sound_cache,
                                                                                 python_numbers, tmp_path):
    cache = tmp_path / "cache"
    shutil.copytree(sound_cache, cache)
    entry, other = sorted(cache.glob("*.o"))
    sound, other_bytes = entry.read_bytes(), other.read_bytes()
    spoil, why = DAMAGE[damage]
    spoil(entry, other)
    assert entry.read_bytes() != sound

    proc = _run(cache, tmp_path / "second.npy")
    _same(_numbers(proc, tmp_path / "second.npy"), python_numbers)
    notice = re.escape(f"sheetsim: the compiled-loop cache entry {entry} was damaged (") + f".*{why}.*" + \
        re.escape("); rebuilt it")
    assert len(proc.stderr.splitlines()) == 1 and re.fullmatch(notice, proc.stderr.strip()), proc.stderr
    assert entry.read_bytes().startswith(MAGIC) and other.read_bytes() == other_bytes
    assert sorted(p.name for p in cache.iterdir()) == sorted(p.name for p in sound_cache.iterdir())  # no tmp left

    third = _run(cache, tmp_path / "third.npy")                  # the rebuilt entry is sound: loaded, silently
    _same(_numbers(third, tmp_path / "third.npy"), python_numbers)
    assert third.stderr == ""


@pytest.mark.parametrize("where", ["under a file", "a file"])
def test_a_cache_folder_that_cannot_be_made_compiles_in_memory_with_one_notice(where, python_numbers, tmp_path):
    blocker = tmp_path / "blocker"
    blocker.write_text("not a folder\n")
    cache = blocker / "cache" if where == "under a file" else blocker
    proc = _run(cache, tmp_path / "out.npy")
    _same(_numbers(proc, tmp_path / "out.npy"), python_numbers)
    lines = proc.stderr.splitlines()
    assert [line for line in lines if not line.startswith(COMPILING)] == [
        f"sheetsim: the compiled-loop cache {cache} cannot be written (Not a directory); compiled in memory for "
        f"this run"], proc.stderr
    assert len(lines) == 2                                        # and the one compile notice
    assert blocker.read_text() == "not a folder\n"


def _without_root_override():
    """Run the child subject to file permissions even as root: drop the capabilities that
    let root ignore them from the bounding set, so the exec'd interpreter lacks them."""
    libc = ctypes.CDLL(None, use_errno=True)
    for capability in (1, 2):                                    # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH
        if libc.prctl(24, capability, 0, 0, 0) != 0:             # PR_CAPBSET_DROP
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def _read_only_run(cache, out):
    assert os.name == "posix", "the cache's permission cases need POSIX permissions"
    preexec = _without_root_override if os.geteuid() == 0 else None
    cache.chmod(0o500)
    try:
        return _run(cache, out, preexec_fn=preexec)
    finally:
        cache.chmod(0o700)


def test_a_read_only_cache_folder_compiles_in_memory_with_one_notice(python_numbers, tmp_path):
    cache = tmp_path / "cache"
    cache.mkdir()
    proc = _read_only_run(cache, tmp_path / "out.npy")
    _same(_numbers(proc, tmp_path / "out.npy"), python_numbers)
    lines = proc.stderr.splitlines()
    assert [line for line in lines if not line.startswith(COMPILING)] == [
        f"sheetsim: the compiled-loop cache {cache} cannot be written (Permission denied); compiled in memory for "
        f"this run"], proc.stderr
    assert len(lines) == 2 and list(cache.iterdir()) == []


def test_a_read_only_cache_loads_its_sound_entries_and_compiles_past_a_damaged_one(sound_cache, python_numbers,
                                                                                   tmp_path):
    cache = tmp_path / "cache"
    shutil.copytree(sound_cache, cache)
    entry, other = sorted(cache.glob("*.o"))
    _garbage(entry, other)
    proc = _read_only_run(cache, tmp_path / "out.npy")
    _same(_numbers(proc, tmp_path / "out.npy"), python_numbers)
    assert proc.stderr.splitlines() == [
        f"sheetsim: the compiled-loop cache entry {entry} was damaged (no checksum header: garbage, or written "
        f"before entries carried one); it cannot be rewritten (Permission denied): compiled in memory for this run"]


BATCH = """
import sys
import numpy as np
import sheetsim
base = sheetsim.load_params().with_values(t_end=0.05)
result = sheetsim.simulate_batch([{"speed_kmh": 60.0 + i} for i in range(5)], base)
np.save(sys.argv[1], result.summaries.select_dtypes("number").to_numpy(dtype=float))
"""


def test_a_damaged_batch_kernel_entry_is_rebuilt_too(tmp_path):
    cache, outs = tmp_path / "cache", [tmp_path / f"{i}.npy" for i in range(4)]
    env = {k: v for k, v in os.environ.items() if k not in ("SHEETSIM_ENGINE", "SHEETSIM_CACHE")}

    def run(out, engine="compiled"):
        return subprocess.run([sys.executable, "-c", BATCH, str(out)], capture_output=True, text=True, timeout=600,
                              env=dict(env, SHEETSIM_CACHE=str(cache), SHEETSIM_ENGINE=engine))

    want = _numbers(run(outs[0], "python"), outs[0])
    assert want.shape[0] == 5 and want.shape[1] > 3
    first = run(outs[1])
    _same(_numbers(first, outs[1]), want)
    assert "compiling the batch kernel" in first.stderr
    (entry,) = cache.glob("summaries_*.o")
    _half(entry, None)
    second = run(outs[2])
    _same(_numbers(second, outs[2]), want)
    assert second.stderr.startswith(f"sheetsim: the compiled-loop cache entry {entry} was damaged (")
    assert second.stderr.strip().endswith("; rebuilt it") and len(second.stderr.splitlines()) == 1
    third = run(outs[3])
    _same(_numbers(third, outs[3]), want)
    assert third.stderr == ""
