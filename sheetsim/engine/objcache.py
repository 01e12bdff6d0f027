"""The compiled engine's cache entries on disk, checked before LLVM sees them.

LLVM loads whatever object code it is given: a truncated, empty or garbage file killed the
process (SIGSEGV).  So an entry is a header, then the object code; the header holds the
sha256 of the cache key the entry was written for, the object code's length and its sha256.
Reading checks all three: a file copied under another key's name (a "foreign" entry), an
entry from before the header, or one damaged in any byte is removed and compiled again,
with a one-line notice.  Writes are atomic (a temporary file, then ``os.replace``), so
processes sharing a cache never see half an entry.  A folder that cannot be written costs
the cache, never the run: the loop is compiled in memory, with a one-line notice.
"""
from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

MAGIC = b"sheetsim compiled loop v1\n"
_DIGEST = 32
_LENGTH = 8
HEADER = len(MAGIC) + _DIGEST + _LENGTH + _DIGEST
_warned: set = set()                    # folders already named as unwritable in this process


def key_digest(key: str) -> bytes:
    return hashlib.sha256(key.encode()).digest()


def pack(key: str, obj: bytes) -> bytes:
    """The entry for ``obj`` compiled under ``key``."""
    return (MAGIC + key_digest(key) + len(obj).to_bytes(_LENGTH, "little")
            + hashlib.sha256(obj).digest() + obj)


def fault(data: bytes, key: str) -> str | None:
    """Why ``data`` is not a sound entry for ``key``, or None when it is."""
    if not data:
        return "empty"
    if not data.startswith(MAGIC):
        if MAGIC.startswith(data):
            return f"cut short at {len(data)} bytes"
        return "no checksum header: garbage, or written before entries carried one"
    if len(data) < HEADER:
        return f"cut short at {len(data)} bytes"
    at = len(MAGIC)
    if data[at:at + _DIGEST] != key_digest(key):
        return "written for another loop: a foreign entry"
    at += _DIGEST
    length = int.from_bytes(data[at:at + _LENGTH], "little")
    at += _LENGTH
    obj = data[HEADER:]
    if len(obj) != length:
        return f"{len(obj)} bytes of object code where {length} were written"
    if hashlib.sha256(obj).digest() != data[at:at + _DIGEST]:
        return "the object code does not match its checksum"
    return None


def read(path: Path, key: str) -> tuple[bytes | None, str | None]:
    """(the object code, None) for a sound entry; (None, None) when there is none to read;
    (None, why) when the entry was unsound (it is removed: a sound one replaces it)."""
    try:
        data = path.read_bytes()
    except OSError:
        return None, None
    why = fault(data, key)
    if why is None:
        return data[HEADER:], None
    try:
        path.unlink()
    except OSError:
        pass                            # the new entry's os.replace overwrites it anyway
    return None, why


def write(path: Path, key: str, obj: bytes) -> str | None:
    """Store the entry atomically; None, or why it could not be written."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_bytes(pack(key, obj))
        os.replace(tmp, path)
    except OSError as e:
        try:
            tmp.unlink()
        except OSError:
            pass
        return e.strerror or str(e)
    return None


def notice(path: Path, damaged: str | None, unwritten: str | None):
    """The one line a rebuilt entry, or a cache that could not take one, is worth."""
    if damaged:
        line = f"sheetsim: the compiled-loop cache entry {path} was damaged ({damaged}); " + (
            f"it cannot be rewritten ({unwritten}): compiled in memory for this run" if unwritten else "rebuilt it")
    elif unwritten and path.parent not in _warned:
        _warned.add(path.parent)
        line = (f"sheetsim: the compiled-loop cache {path.parent} cannot be written ({unwritten}); "
                f"compiled in memory for this run")
    else:
        return
    print(line, file=sys.stderr, flush=True)
