"""Any piece of an ISO-MME test is the test: a channel file (``TEST.001``) or the channel list
(``TEST.chn``) given where a test is asked for stands for the test it belongs to, its
folder's ``.mme`` with all its channels. The layout is ``<TEST>.mme`` beside ``Channel/``, so
the ``.mme`` is looked for in the channel file's folder's parent (and, for files kept flat, in
its own folder); of several, the one named like the channel file.
"""
from __future__ import annotations

import re
from pathlib import Path

from ..errors import SheetsimError

_CHANNEL_FILE = re.compile(r"\.(\d+|chn)$", re.IGNORECASE)


def is_piece(path) -> bool:
    """A channel file (``.NNN``) or a channel list (``.chn``) of an ISO-MME test: named so, and
    its first line a ``key :value`` header line (a CSV named ``data.001`` is no piece)."""
    path = Path(path)
    if not (path.is_file() and _CHANNEL_FILE.search(path.name)):
        return False
    try:
        with path.open("rb") as f:
            first = f.read(200).split(b"\n", 1)[0]
    except OSError:
        return True                      # reading it will say what is wrong
    return b":" in first


def whole_test(path) -> tuple[Path, str]:
    """(the ``.mme`` of the test ``path`` belongs to, a note saying so)."""
    path = Path(path)
    stem = path.name.rsplit(".", 1)[0].lower()
    folders = [path.parent.parent, path.parent] if path.parent.name.lower() == "channel" else [path.parent]
    for folder in folders:
        try:
            found = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() == ".mme")
        except OSError as exc:
            raise SheetsimError(f"{path}: cannot list {folder} to find its test ({exc})") from None
        same = [p for p in found if p.stem.lower() == stem]
        if len(same) == 1 or len(found) == 1:
            mme = (same or found)[0]
            what = "channel list" if path.suffix.lower() == ".chn" else "channel file"
            return mme, f"{path.name} is a {what} of the ISO-MME test {mme}: the whole test was read"
        if found:
            raise SheetsimError(f"{path}: {folder} holds several tests ({', '.join(p.name for p in found)}) and "
                                f"none is named {stem}.mme; give the .mme file")
    raise SheetsimError(f"{path}: a channel file of an ISO-MME test, but no .mme file in "
                        f"{' or '.join(str(f) for f in folders)}; expected <TEST>.mme beside the Channel folder")
