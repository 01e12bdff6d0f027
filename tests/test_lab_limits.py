"""Hostile lab tests (issue 22, items 2 and 6): zip bombs, encrypted, Deflate64 and corrupt
members, UTF-16 and empty files, links out of the test folder, absurd headers: each one
line naming the file (or member) and what was expected, exit 2; and channel values read
streaming, a bad value named by its line wherever it is."""
from __future__ import annotations

import shutil
import struct
import zipfile

import numpy as np
import pytest

from labtests import N, channel_file, line_of, replace_in, small_test
from sheetsim.cli import main
from sheetsim.errors import SheetsimError
from sheetsim.lab import archive, read_isomme


def _zip(folder, path, method=zipfile.ZIP_DEFLATED):
    with zipfile.ZipFile(path, "w", method) as z:
        for p in sorted(folder.rglob("*")):
            if p.is_file():
                z.write(p, p.relative_to(folder).as_posix())
    return path


def _patch_member(path, member, offset_local, offset_central, fmt, value):
    """Set a field of ``member``'s local and central headers (the way a zip tool would write it)."""
    raw = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as z:
        info = z.getinfo(member)
    struct.pack_into(fmt, raw, info.header_offset + offset_local, value)
    at = raw.find(member.encode(), raw.find(b"PK\x01\x02"))
    start = raw.rfind(b"PK\x01\x02", 0, at)
    assert start >= 0
    struct.pack_into(fmt, raw, start + offset_central, value)
    path.write_bytes(bytes(raw))
    return path


def _refused(capsys, target, expect):
    """The whole test refused (a hostile or damaged file): one line naming it, exit 2."""
    with pytest.raises(SheetsimError) as exc:
        read_isomme(target)
    assert expect in str(exc.value), str(exc.value)
    assert main(["lab", "info", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sheetsim: error: ") and expect in err and err.count("\n") == 1 and "Traceback" not in err


def _left_out(capsys, target, expect):
    """A fault in one channel's own file (issue 20): that channel cannot be read and is left
    out, with the reason; ``lab info`` lists it; a run that maps it fails with that line."""
    test = read_isomme(target)
    bad = [ch for ch in test.channels if not ch.ok]
    assert len(bad) == 1 and expect in bad[0].error, [ch.error for ch in test.channels]
    assert main(["lab", "info", str(target)]) == 0
    assert "cannot be read" in capsys.readouterr().out
    assert main(["run", "--test-data", str(target), "--set", "t_end=0.1"]) == 2     # channel 1 maps to roll_rate_deg
    err = capsys.readouterr().err
    assert err.startswith("sheetsim: error: ") and expect in err and err.count("\n") == 1 and "Traceback" not in err


def test_a_zip_bomb_is_refused_by_what_its_header_allows(tmp_path, capsys):
    folder = small_test(tmp_path / "t")
    ch1 = channel_file(folder, "small", 1)
    ch1.write_bytes(ch1.read_bytes() + b"0\r\n" * 2_000_000)           # 6 MB of lines, 200 samples declared
    z = _zip(folder, tmp_path / "bomb.zip")
    assert z.stat().st_size < 100_000
    limit = archive.channel_limit(0, N, "", 0)
    _refused(capsys, z, "bomb.zip!Channel/small.001: refused: the member declares")
    _refused(capsys, z, f"its header declares {N} samples, at most {archive.MAX_LINE_BYTES} bytes a line")
    assert limit < 20_000


def test_a_file_beyond_its_header_is_refused_while_read(tmp_path, capsys, monkeypatch):
    folder = small_test(tmp_path / "t")
    ch1 = channel_file(folder, "small", 1)
    ch1.write_bytes(ch1.read_bytes() + b"0\r\n" * 2_000_000)           # a folder: no declared size to check
    read = []
    real = archive.Bounded.read
    monkeypatch.setattr(archive.Bounded, "read", lambda self, n=-1: read.append(n) or real(self, n))
    _refused(capsys, folder, f"{ch1}: refused: more than ")
    assert sum(max(n, 0) for n in read) < 2 * (4 << 20) + 2 * (1 << 16) * 4     # a few blocks, never all 6 MB


def test_the_whole_archive_has_a_cap(tmp_path, capsys, monkeypatch):
    z = _zip(small_test(tmp_path / "t"), tmp_path / "t.zip")
    monkeypatch.setattr(archive, "MAX_ARCHIVE_BYTES", 4000)
    _refused(capsys, z, "refused: its members declare")
    monkeypatch.setattr(archive, "check_archive", lambda zf, path: archive.Budget(path, 4000))
    import sheetsim.lab.isomme as isomme

    monkeypatch.setattr(isomme, "check_archive", lambda zf, path: archive.Budget(path, 9000))
    _refused(capsys, z, "inflates to more than")                 # counted while inflating


def test_encrypted_deflate64_and_corrupt_members_are_named(tmp_path, capsys):
    folder = small_test(tmp_path / "t")
    enc = _patch_member(_zip(folder, tmp_path / "enc.zip"), "Channel/small.002", 6, 8, "<H", 0x1)
    _refused(capsys, enc, "enc.zip!Channel/small.002: the member is encrypted")
    d64 = _patch_member(_zip(folder, tmp_path / "d64.zip"), "Channel/small.002", 8, 10, "<H", 9)
    _refused(capsys, d64, "d64.zip!Channel/small.002: the member is compressed with Deflate64")
    bad = _zip(folder, tmp_path / "bad.zip")
    with zipfile.ZipFile(bad) as z:
        info = z.getinfo("Channel/small.003")
    raw = bytearray(bad.read_bytes())
    name_len, extra_len = struct.unpack_from("<HH", raw, info.header_offset + 26)
    data = info.header_offset + 30 + name_len + extra_len
    raw[data + info.compress_size // 2] ^= 0xFF
    bad.write_bytes(bytes(raw))
    _refused(capsys, bad, "bad.zip!Channel/small.003: cannot read: corrupt or truncated")


def test_utf16_empty_mme_and_absurd_interval(tmp_path, capsys):
    folder = small_test(tmp_path / "u")
    mme = folder / "small.mme"
    mme.write_bytes(mme.read_bytes().decode().encode("utf-16"))
    _refused(capsys, folder, f"{mme}: UTF-16 text; save it as UTF-8")
    folder = small_test(tmp_path / "e")
    (folder / "small.mme").write_bytes(b"")
    _refused(capsys, folder, f"{folder / 'small.mme'}: empty; expected the test header")
    folder = small_test(tmp_path / "i")
    ch1 = channel_file(folder, "small", 1)
    replace_in(ch1, "Sampling interval           :1.000000E-03", "Sampling interval           :1e300")
    _left_out(capsys, folder, f"{ch1}:{line_of(ch1, 'Sampling interval')}: Sampling interval = 1e+300; expected a "
                             "positive number of seconds from 1e-09 to 10")


def test_a_link_out_of_the_test_folder_is_refused(tmp_path, capsys):
    folder = small_test(tmp_path / "l")
    outside = tmp_path / "elsewhere.001"
    shutil.move(channel_file(folder, "small", 2), outside)
    channel_file(folder, "small", 2).symlink_to(outside)
    _refused(capsys, folder, f"{channel_file(folder, 'small', 2)}: a link to {outside}, outside the test folder")
    inside = small_test(tmp_path / "ok")                         # a link within the folder is fine
    target = inside / "Channel" / "copy.002"
    shutil.move(channel_file(inside, "small", 2), target)
    channel_file(inside, "small", 2).symlink_to(target)
    assert read_isomme(inside).channels[1].values[3] == pytest.approx(-0.3)


@pytest.mark.parametrize("where", ["first", "middle", "last"])
def test_a_bad_value_is_named_by_its_line_wherever_it_is(tmp_path, where, capsys):
    folder = small_test(tmp_path / where)
    ch1 = channel_file(folder, "small", 1)
    lines = ch1.read_bytes().decode().split("\r\n")
    start = line_of(ch1, "Data status") + 1
    k = {"first": 0, "middle": N // 2, "last": N - 1}[where]
    lines[start - 1 + k] = "1.0e+5x"
    ch1.write_bytes("\r\n".join(lines).encode())
    _left_out(capsys, folder, f"{ch1}:{start + k}: '1.0e+5x' is not a sample value")


@pytest.mark.parametrize("text, line", [("inf", 7), ("nan", 7), ("", 7)])
def test_non_finite_and_blank_lines_inside_the_data(tmp_path, text, line, capsys):
    folder = small_test(tmp_path / "n")
    ch1 = channel_file(folder, "small", 1)
    lines = ch1.read_bytes().decode().split("\r\n")
    start = line_of(ch1, "Data status") + 1
    lines[start - 1 + line] = text
    ch1.write_bytes("\r\n".join(lines).encode())
    what = "an empty line" if not text else repr(text)
    _left_out(capsys, folder, f"{ch1}:{start + line}: {what} is not a sample value")


def test_values_stream_exactly_with_novalue_and_trailing_blank_lines(tmp_path, monkeypatch):
    import sheetsim.lab.values as values

    monkeypatch.setattr(values, "BLOCK", 256)                    # many blocks, lines cut at their edges
    rng = np.random.default_rng(1)
    x = rng.normal(size=N) * 10.0 ** rng.integers(-12, 12, N)
    folder = small_test(tmp_path / "v")
    ch1 = channel_file(folder, "small", 1)
    lines = ch1.read_bytes().decode().split("\r\n")
    start = line_of(ch1, "Data status")
    body = [repr(float(v)) for v in x]
    body[17] = body[150] = "NOVALUE"
    ch1.write_bytes(("\r\n".join(lines[:start] + body) + "\r\n\r\n  \r\n").encode())
    ch = read_isomme(folder).channels[0]
    want = x.copy()
    want[[17, 150]] = np.nan
    assert ch.missing == 2 and ch.values.size == N
    np.testing.assert_array_equal(ch.values, want)              # bit for bit, as float() reads them


def test_more_lines_than_declared_stop_the_reading_at_once(tmp_path, monkeypatch, capsys):
    import io

    import sheetsim.lab.values as values

    monkeypatch.setattr(values, "BLOCK", 4096)
    stream = io.BytesIO(b"1\r\n" * 100_000)                       # 300 kB, 10 samples declared
    with pytest.raises(SheetsimError, match=r"^T.001:19: Number of samples says 10, the file has more values "
                                            r"\(reading stopped at line 1392\)$"):
        values.read_values(b"", stream, "T.001", 27, most=10, declared="T.001:19")
    assert stream.tell() == 4096                                  # one block read, not 300 kB
    folder = small_test(tmp_path / "m")                           # and through the reader
    ch1 = channel_file(folder, "small", 1)
    ch1.write_bytes(ch1.read_bytes() + b"1\r\n" * 2000)
    _left_out(capsys, folder, f"{ch1}:{line_of(ch1, 'Number of samples')}: Number of samples says {N}, the file has "
                             "more values")
