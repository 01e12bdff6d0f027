"""The ISO-MME reader: the shipped example, the layouts labs really write (LF only, tab after
the colon, ISO-8859-1, zipped, upper-case names, NOVALUE samples, explicit time), and one
clear error naming the file and line for everything malformed."""
from __future__ import annotations

import json
import shutil
import subprocess
import zipfile

import numpy as np
import pytest

from helpers import console_script
from labtests import DT, EXAMPLE, N, T_FIRST, channel_file, line_of, replace_in, small_test
from sheetsim.cli import main
from sheetsim.errors import SheetsimError
from sheetsim.compare import load_test
from sheetsim.lab import read_isomme
from sheetsim.lab.write import ChannelData, write_isomme
from sheetsim.params import load_params


def test_example_test_channels_time_axis_and_status():
    test = read_isomme(EXAMPLE)
    assert test.name == "corkscrew" and test.header["data format"] == "ISO-MME"
    codes = [c.code for c in test.channels]
    assert codes == ["10VEHCCG0000AVX0", "10VEHCCG0000AVY0", "10VEHCCG0000ACZ0", "11WARC000000DSZ0",
                     "13WARC000000DSZ0", "17WARC000000DSZ0", "19WARC000000DSZ0", "10VEHCCG0000ANX0",
                     "10ZERO000000EV00"]
    failed = [c for c in test.channels if not c.ok]
    assert [(c.number, c.status, c.values) for c in failed] == [(8, "channel failed", None)]
    roll = test.channels[0]
    assert (roll.unit, roll.n_samples, roll.dt, roll.t_first) == ("deg/s", 15001, 1e-4, -0.1)
    t = roll.t()
    assert t[0] == -0.1 and t[1000] == -0.1 + 1000 * 1e-4 and abs(t[-1] - 1.4) < 1e-12   # t0 + i dt
    raw = channel_file(EXAMPLE, "corkscrew", 1).read_bytes()
    assert raw.count(b"\r\n") == raw.count(b"\n") > 15001                                  # CR LF throughout
    first = raw.split(b"\r\n")[roll.data_line - 1]
    assert roll.values[0] == float(first) and roll.values.dtype == np.float64
    pots = test.channels[3]
    assert pots.unit == "mm" and pots.iso.filter_class == "0" and pots.iso.position == "1"


def _same_as_small(test, unit="deg/s"):
    roll, pot, pitch = test.channels
    i = np.arange(N)
    assert roll.unit == unit and pot.unit == "mm"
    np.testing.assert_array_equal(roll.values, i * 0.5)
    np.testing.assert_allclose(pot.values, -i * 0.1, rtol=1e-6)
    assert roll.dt == DT and roll.t_first == T_FIRST and roll.n_samples == N
    np.testing.assert_array_equal(pitch.values, 7.0)


def test_lf_only_and_crlf_read_the_same(tmp_path):
    _same_as_small(read_isomme(small_test(tmp_path / "crlf", newline="\r\n")))
    lf = small_test(tmp_path / "lf", newline="\n")
    assert b"\r" not in channel_file(lf, "small", 1).read_bytes()
    _same_as_small(read_isomme(lf))


def test_tab_separated_headers(tmp_path):
    folder = small_test(tmp_path / "tabs")
    for path in [folder / "small.mme", *sorted((folder / "Channel").iterdir())]:
        lines = path.read_bytes().decode().split("\r\n")
        out = []
        for k, line in enumerate(lines):
            if ":" in line:
                key, value = line.split(":", 1)
                line = f"{key.strip()}:\t{value}" if k % 2 else f"{key.strip()}\t:{value}"
            out.append(line)
        path.write_bytes("\r\n".join(out).encode())
    assert b"Unit:\tmm" in channel_file(folder, "small", 2).read_bytes() or \
        b"Unit\t:mm" in channel_file(folder, "small", 2).read_bytes()
    _same_as_small(read_isomme(folder))


@pytest.mark.parametrize("encoding", ["iso-8859-1", "utf-8"])
def test_degree_sign_in_either_encoding(tmp_path, encoding):
    folder = tmp_path / encoding
    small_test(folder, encoding=encoding)
    replace_in(channel_file(folder, "small", 1), ":deg/s", ":\u00b0/s", encoding=encoding)
    raw = channel_file(folder, "small", 1).read_bytes()
    assert (b"\xb0/s" in raw and b"\xc2\xb0" not in raw) if encoding == "iso-8859-1" else b"\xc2\xb0/s" in raw
    test = read_isomme(folder)
    _same_as_small(test, unit="\u00b0/s")
    frame = load_test(folder, load_params("convertible"), t0=0.0)
    np.testing.assert_allclose(frame["roll_rate_deg"], (frame["t"] - T_FIRST) / DT * 0.5, atol=1e-9)


def test_zipped_with_upper_case_names_and_a_top_folder(tmp_path):
    folder = small_test(tmp_path / "small")
    archive = tmp_path / "SMALL.ZIP"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(folder / "small.mme", "SMALL/SMALL.MME")
        for p in sorted((folder / "Channel").iterdir()):
            z.write(p, f"SMALL/CHANNEL/{p.name.upper()}")
    test = read_isomme(archive)
    _same_as_small(test)
    assert test.channels[0].file == f"{archive}!SMALL/CHANNEL/SMALL.001"


def test_upper_case_extensions_in_a_folder_and_the_mme_named_directly(tmp_path):
    folder = small_test(tmp_path / "up")
    for p in sorted((folder / "Channel").iterdir()):
        p.rename(p.with_name(p.name.upper()))
    (folder / "Channel").rename(folder / "CHANNEL")
    (folder / "small.mme").rename(folder / "small.MME")
    _same_as_small(read_isomme(folder))
    _same_as_small(read_isomme(folder / "small.MME"))


def test_novalue_samples_are_missing_and_filled_linearly(tmp_path):
    folder = small_test(tmp_path / "nv")
    path = channel_file(folder, "small", 1)
    start = line_of(path, "Data status") + 1                 # first data line (1-based)
    lines = path.read_bytes().decode().split("\r\n")
    for k in (10, 11, 57):
        lines[start - 1 + k] = "NOVALUE"
    path.write_bytes("\r\n".join(lines).encode())
    roll = read_isomme(folder).channels[0]
    assert roll.missing == 3 and np.isnan(roll.values[[10, 11, 57]]).all() and roll.values[12] == 6.0
    frame = load_test(folder, load_params("convertible"), t0=T_FIRST)       # model t = i * DT
    assert frame["t"].iloc[10] == pytest.approx(10 * DT)
    assert frame["roll_rate_deg"].iloc[[10, 11, 57]].tolist() == pytest.approx([5.0, 5.5, 28.5])
    assert "3 NOVALUE samples interpolated" in frame.attrs["provenance"][0]["note"]


def test_explicit_time_channel(tmp_path):
    i = np.arange(N)
    times = ChannelData("100000000000TI00", "Time", "ms", (T_FIRST + i * DT) * 1000, DT, T_FIRST)
    roll = ChannelData("10VEHCCG0000AVX0", "Roll rate", "deg/s", i * 0.5, DT, T_FIRST,
                       extra={"Reference channel name": "100000000000TI00"})
    folder = write_isomme(tmp_path / "ex", "ex", [times, roll])
    path = channel_file(folder, "ex", 2)
    replace_in(path, "Reference channel           :implicit", "Reference channel           :explicit")
    replace_in(path, "Sampling interval           :1.000000E-03\r\n", "")
    replace_in(path, "Time of first sample        :-5.000000E-02\r\n", "")
    test = read_isomme(folder)
    ch = test.channels[1]
    assert ch.reference == "explicit" and ch.dt == pytest.approx(DT)
    np.testing.assert_allclose(ch.t(), T_FIRST + i * DT, atol=1e-12)
    frame = load_test(folder, load_params("convertible"), t0=0.0)
    assert list(frame.columns) == ["t", "roll_rate_deg"]
    assert frame["roll_rate_deg"].iloc[20] == pytest.approx((0.02 - T_FIRST) / DT * 0.5)
    assert any("a time channel" in n for n in frame.attrs["notes"])


def _malformed(tmp_path, how):
    folder = small_test(tmp_path / "bad")
    chn = folder / "Channel" / "small.chn"
    ch1 = channel_file(folder, "small", 1)
    if how == "missing channel file":
        channel_file(folder, "small", 2).unlink()
        return folder, f"{chn}:{line_of(chn, 'Name of channel 002')}: channel 002 (11WARC000000DSZ0) has no file small.002"
    if how == "sample count":
        replace_in(ch1, "Number of samples           :200", "Number of samples           :201")
        return folder, f"{ch1}:{line_of(ch1, 'Number of samples')}: Number of samples says 201, the file has 200 values"
    if how == "unparsable number":
        start = line_of(ch1, "Data status") + 1
        lines = ch1.read_bytes().decode().split("\r\n")
        lines[start - 1 + 5] = "2,5"
        ch1.write_bytes("\r\n".join(lines).encode())
        return folder, f"{ch1}:{start + 5}: '2,5' is not a sample value"
    if how == "channel count":
        replace_in(chn, "Number of channels          :3", "Number of channels          :4")
        return folder, f"{chn}:{line_of(chn, 'Number of channels')}: Number of channels says 4, the list names 3"
    if how == "sampling interval":
        replace_in(ch1, "Sampling interval           :1.000000E-03", "Sampling interval           :0.001s")
        return folder, f"{ch1}:{line_of(ch1, 'Sampling interval')}: Sampling interval = '0.001s'; expected a number"
    if how == "no sampling interval":
        replace_in(ch1, "Sampling interval           :1.000000E-03", "Sampling interval           :NOVALUE")
        return folder, f"{ch1}:{line_of(ch1, 'Sampling interval')}: 'Sampling interval' is needed for the time axis"
    if how == "not a header line":
        replace_in(chn, "Number of channels", "Number of channels 3\r\nNumber of channels")
        return folder, f"{chn}:{line_of(chn, 'Number of channels 3')}: 'Number of channels 3' is not a 'key :value' line"
    if how == "no mme":
        (folder / "small.mme").unlink()
        return folder, f"{folder}: no .mme file"
    if how == "unknown time reference":
        replace_in(ch1, "Reference channel           :implicit", "Reference channel           :explicit\r\n"
                        "Reference channel name      :NOSUCHCHANNEL")
        return folder, f"{ch1}:{line_of(ch1, 'Reference channel name')}: Reference channel name 'NOSUCHCHANNEL' is no other"
    raise AssertionError(how)


MALFORMED = ["missing channel file", "sample count", "unparsable number", "channel count", "sampling interval",
             "no sampling interval", "not a header line", "no mme", "unknown time reference"]


# one channel's timing or values: that channel cannot be read, the others can (issue 20); the
# test fails when it is mapped (channel 1 is, the roll rate)
ONE_CHANNEL = {"sample count", "unparsable number", "sampling interval", "no sampling interval",
               "unknown time reference"}


@pytest.mark.parametrize("how", MALFORMED)
def test_malformed_test_is_one_error_naming_file_and_line(tmp_path, how, capsys):
    folder, expect = _malformed(tmp_path, how)
    if how in ONE_CHANNEL:
        bad = read_isomme(folder).channels[0]
        assert not bad.ok and bad.error.startswith(expect), bad.error
        with pytest.raises(SheetsimError) as exc:
            load_test(folder, load_params("convertible"), t0=0.0)
        assert main(["run", "--test-data", str(folder), "--t0", "0"]) == 2
    else:
        with pytest.raises(SheetsimError) as exc:
            read_isomme(folder)
        assert main(["lab", "info", str(folder)]) == 2
    assert str(exc.value).startswith(expect), str(exc.value)
    err = capsys.readouterr().err
    assert err.startswith(f"sheetsim: error: {expect}") and len(err.strip().splitlines()) == 1


def test_malformed_exit_2_without_traceback_from_the_console_script(tmp_path):
    folder, expect = _malformed(tmp_path, "sample count")
    out = tmp_path / "out.xlsx"
    r = subprocess.run([console_script(), "workbook", "--test-data", str(folder), "-o", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr and expect in r.stderr
    assert not out.exists()


def test_lab_info_lists_channels_and_their_columns(capsys):
    assert main(["lab", "info", str(EXAMPLE)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "ISO-MME test 'corkscrew', 9 channels" in out[0]
    rows = {line.split()[0]: line for line in out[2:]}
    assert rows["001"].split()[1] == "10VEHCCG0000AVX0" and "deg/s  15001   0.0001" in rows["001"]
    assert "unfiltered roll_rate_deg (deg/s, sign +1)" in rows["001"]
    assert "s_fl (mm -> m, sign -1)" in rows["004"] and "az_g (g, sign -1)" in rows["003"]
    assert "left out: Data status 'channel failed'" in rows["008"]
    assert rows["009"].rstrip().endswith(" -")                      # the tape switch maps to nothing
    assert main(["lab", "info", str(EXAMPLE), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [c["column"] for c in data["channels"]] == ["roll_rate_deg", "pitch_rate_deg", "az_g", "s_fl", "s_fr",
                                                       "s_rl", "s_rr", None, None]
    assert data["channels"][0]["interval_s"] == 1e-4 and data["channels"][7]["samples"] is None


def test_a_folder_of_two_tests_needs_the_mme_named(tmp_path, capsys):
    small_test(tmp_path / "a")
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    assert main(["lab", "info", str(tmp_path)]) == 2
    assert "holds several tests" in capsys.readouterr().err
    assert main(["lab", "info", str(tmp_path / "b" / "small.mme")]) == 0


def test_the_example_is_what_its_script_makes(tmp_path):
    import importlib.util

    from labtests import ROOT

    spec = importlib.util.spec_from_file_location("make_example_test", ROOT / "examples" / "make_example_test.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    again = script.make(tmp_path / "again")
    shipped = sorted(p.relative_to(EXAMPLE) for p in EXAMPLE.rglob("*") if p.is_file())
    assert shipped == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    assert len(shipped) == 11 and sum((EXAMPLE / p).stat().st_size for p in shipped) < 3e6
    for p in shipped:
        assert (again / p).read_bytes() == (EXAMPLE / p).read_bytes(), p       # seeded: the same bytes
    with pytest.raises(SheetsimError, match="exists; use --force"):
        script.make(again)
