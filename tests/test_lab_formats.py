"""Lab data as labs deliver it (issue 20): one series written as a plain CSV of channel codes,
as CSV exports in other dialects, as TDMS (npTDMS's writer) and as MDF4 (asammdf's writer)
gives the same RMS errors; every malformed case is one line naming the file, exit 2."""
from __future__ import annotations

import sys

import numpy as np
import pytest

import sheetsim
from sheetsim.cli import main
from sheetsim.compare import errors, load_test
from sheetsim.errors import SheetsimError
from sheetsim.lab import read_test
from sheetsim.lab.synthetic import SENSORS, lab_channels
from sheetsim.params import load_params

# what a Simulation CSV without a "# cfc = N" line says about the comparison
NO_CLASS_NOTE = "states no filter class (a '# cfc = N' line above the header); the model's outputs are compared unfiltered"

T0, T_END = 0.0417, 0.4
NAMES = {"roll_rate_deg": "Roll rate", "pitch_rate_deg": "Pitch rate", "az_g": "Acc Z", "s_fl": "Pot FL",
         "s_fr": "Pot FR", "s_rl": "Pot RL", "s_rr": "Pot RR"}
MAPPING = "[channels]\n" + "".join(
    f'"{NAMES[s.column]}" = {{ column = "{s.column}", sign = {-1 if s.code[14] == "Z" else 1} }}\n' for s in SENSORS)


@pytest.fixture(scope="module")
def series(tmp_path_factory):
    ps = load_params("convertible").with_values(t_end=T_END)
    frame = sheetsim.simulate(ps)
    chans = lab_channels(frame, t0=T0, sensors=SENSORS, switch=False, seed=11)
    root = tmp_path_factory.mktemp("formats")
    (root / "map.toml").write_text(MAPPING)
    t = chans[0].t_first + np.arange(chans[0].values.size) * chans[0].dt
    return ps, frame, chans, t, root


def _csv(path, names, units, rows, sep=",", decimal=".", encoding="utf-8"):
    def cell(v):
        return repr(float(v)).replace(".", decimal)
    lines = [sep.join(names)] + ([sep.join(units)] if units else [])
    lines += [sep.join(cell(v) for v in row) for row in rows]
    path.write_bytes(("\r\n".join(lines) + "\r\n").encode(encoding))
    return path


def _rms(ps, frame, path, **kw):
    test = load_test(path, ps, t0=T0, cfc=60, **kw)
    return {c: e["rms"] for c, e in errors(frame, test).items()}, test


def _plain(series):
    ps, frame, chans, t, root = series
    rows = np.column_stack([t] + [c.values for c in chans])
    path = _csv(root / "plain.csv", ["t"] + [c.code for c in chans], ["s"] + [c.unit for c in chans], rows)
    return _rms(ps, frame, path)[0]


def test_csv_dialects_give_the_plain_csvs_errors(series):
    ps, frame, chans, t, root = series
    want = _plain(series)
    assert set(want) == set(NAMES) and all(v > 0 for v in want.values())
    rows = np.column_stack([t] + [c.values for c in chans])
    codes, units = [c.code for c in chans], [c.unit for c in chans]
    semicolon = _csv(root / "semi.csv", ["Time"] + codes, ["s"] + units, rows, sep=";", decimal=",")
    assert b";-0,1;" not in semicolon.read_bytes()[:200] and b"-0,1;" in semicolon.read_bytes()
    rows_ms = np.column_stack([t * 1000] + [c.values for c in chans] + [np.full(t.size, 21.5)])
    tab = _csv(root / "tab.csv", ["Time [ms]"] + codes + ["Temperatur \u2013 Kabine \u20ac"],
               [""] + [u.replace("deg/s", "\u00b0/s") for u in units] + ["\u00b0C"], rows_ms, sep="\t",
               encoding="cp1252")
    assert b"\x96" in tab.read_bytes()[:300] and b"\xb0/s" in tab.read_bytes()[:300]       # cp1252 bytes
    for path, says in ((semicolon, "separator ';', decimal comma, a units row (line 2), time column 'Time' in s, "
                                   "text UTF-8"),
                       (tab, "separator tab, decimal point, a units row (line 2), time column 'Time [ms]' in ms, "
                             "text Windows-1252")):
        got, test = _rms(ps, frame, path)
        for col, rms in want.items():
            assert got[col] == pytest.approx(rms, rel=1e-6), (path.name, col)
        assert any(says in n for n in test.attrs["notes"]), test.attrs["notes"]
    names = [c.name for c in read_test(tab).channels]
    assert names[-1] == "Temperatur \u2013 Kabine \u20ac"              # not control characters


def test_csv_columns_mapped_by_name(series):
    ps, frame, chans, t, root = series
    rows = np.column_stack([t] + [c.values for c in chans])
    path = _csv(root / "names.csv", ["time"] + [f"{NAMES[s.column]} [{s.unit}]" for s in SENSORS], None, rows,
                sep=";")
    got, test = _rms(ps, frame, path, channels=root / "map.toml")
    for col, rms in _plain(series).items():
        assert got[col] == pytest.approx(rms, rel=1e-6), col
    assert {p["unit_from"] for p in test.attrs["provenance"]} == {"deg/s", "g", "mm"}     # from the names


def test_tdms_and_mdf4_mapped_by_name_give_the_csvs_errors(series):
    from asammdf import MDF, Signal
    from nptdms import ChannelObject, GroupObject, TdmsWriter

    ps, frame, chans, t, root = series
    want = _plain(series)
    with TdmsWriter(root / "test.tdms") as w:
        w.write_segment([GroupObject("Measured")] + [
            ChannelObject("Measured", NAMES[s.column], c.values,
                          properties={"unit_string": c.unit, "wf_increment": c.dt, "wf_start_offset": c.t_first})
            for s, c in zip(SENSORS, chans)])
    mdf = MDF(version="4.10")
    mdf.append([Signal(c.values, t, name=NAMES[s.column], unit=c.unit) for s, c in zip(SENSORS, chans)])
    mdf.save(root / "test.mf4", overwrite=True)
    for path, kind in ((root / "test.tdms", "TDMS"), (root / "test.mf4", "MDF 4.10")):
        got, test = _rms(ps, frame, path, channels=root / "map.toml")
        assert test.attrs["kind"] == kind
        for col, rms in want.items():
            assert got[col] == pytest.approx(rms, rel=1e-6), (kind, col)
        prov = {p["column"]: p for p in test.attrs["provenance"]}
        assert prov["s_fl"]["unit_from"] == "mm" and prov["s_fl"]["sign"] == -1


def test_tdms_named_by_code_maps_by_the_built_in_mapping(tmp_path):
    from nptdms import ChannelObject, TdmsWriter

    y = np.arange(300) * 0.5
    with TdmsWriter(tmp_path / "c.tdms") as w:
        w.write_segment([ChannelObject("g", "10VEHCCG0000AVX0", y, properties={
            "unit_string": "deg/s", "wf_increment": 1e-3, "wf_start_offset": -0.05})])
    frame = load_test(tmp_path / "c.tdms", load_params("convertible"), t0=-0.05)
    np.testing.assert_allclose(frame["roll_rate_deg"], frame["t"] / 1e-3 * 0.5, atol=1e-9)


def _no_time_base(tmp_path, kind):
    y = np.arange(50.0)
    if kind == "tdms":
        from nptdms import ChannelObject, TdmsWriter

        path = tmp_path / "nt.tdms"
        with TdmsWriter(path) as w:
            w.write_segment([ChannelObject("g", "Roll rate", y, properties={"unit_string": "deg/s"})])
        return path, "no time base; expected the waveform properties wf_increment (s) and wf_start_offset"
    from asammdf import MDF, Signal
    from asammdf.blocks import v4_constants as v4c

    mdf = MDF(version="4.10")
    mdf.append([Signal(y, np.arange(50) * 1e-3, name="Roll rate", unit="deg/s")])
    master = mdf.groups[0].channels[0]
    master.channel_type, master.sync_type = v4c.CHANNEL_TYPE_VALUE, 0        # the group keeps no time base
    path = tmp_path / "nt.mf4"
    mdf.save(path, overwrite=True)
    return path, "no time base; expected a master (time) channel in its channel group"


@pytest.mark.parametrize("kind", ["tdms", "mdf"])
def test_no_time_base_is_one_line_exit_2(tmp_path, kind, capsys):
    path, expect = _no_time_base(tmp_path, kind)
    assert main(["lab", "info", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and expect in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("module, suffix, extra", [("nptdms", ".tdms", "tdms"), ("asammdf", ".mf4", "mdf")])
def test_a_missing_extra_is_one_line_naming_it(tmp_path, monkeypatch, capsys, module, suffix, extra):
    path = tmp_path / f"x{suffix}"
    path.write_bytes(b"\0" * 64)
    monkeypatch.setitem(sys.modules, module, None)            # as if not installed: import fails
    assert main(["lab", "info", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: reading" in err and f"pip install sheetsim[{extra}]" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("text, encoding, expect", [
    ("Time;10VEHCCG0000AVX0\n0;1,5\n0,001;1,5;7\n", "utf-8", ":3: 3 values, expected 2"),
    ("Time;10VEHCCG0000AVX0\n0;1.234,5\n0,001;2\n", "utf-8", ":2: column 10VEHCCG0000AVX0 = '1.234,5'"),
    ("Time [h]\t10VEHCCG0000AVX0\n0\t1\n1\t2\n", "utf-8", ":1: the unit of the time column is 'h'; expected s or ms"),
    ("Time [ms];10VEHCCG0000AVX0\ns;deg/s\n0;1\n1;2\n", "utf-8", ":2: the time column is 'Time [ms]' but the units "
                                                              "row says 's'"),
    ("Zeitpunkt;10VEHCCG0000AVX0\n0;1\n1;2\n", "cp1252", ":1: the first column must be 't'"),
    ("Time;10VEHCCG0000AVX0\n0,1,2\n", "utf-8", ":2: 1 fields with separator ';', the header has 2"),
])
def test_each_csv_dialect_gone_wrong_is_one_line(tmp_path, text, encoding, expect, capsys):
    path = tmp_path / "bad.csv"
    path.write_bytes(text.encode(encoding))
    with pytest.raises(SheetsimError):
        read_test(path)
    assert main(["lab", "info", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}{expect}" in err and len(err.strip().splitlines()) == 1, err


def test_a_simulation_csv_in_a_dialect_is_converted_to_the_columns(tmp_path, capsys):
    path = tmp_path / "sim.csv"
    path.write_bytes("Time [ms];roll_rate_deg;s_fl\n;deg/s;mm\n0;1,5;2\n1;2,5;4\n2;3,5;-6\n".encode("cp1252"))
    test = load_test(path, load_params("convertible"))
    assert test["t"].tolist() == pytest.approx([0.0, 0.001, 0.002], abs=1e-15)
    assert test["roll_rate_deg"].tolist() == [1.5, 2.5, 3.5]
    assert test["s_fl"].tolist() == pytest.approx([0.002, 0.004, -0.006], rel=1e-12)      # mm -> m
    assert test.attrs["notes"] == ["CSV as exported: separator ';', decimal comma, a units row (line 2), time "
                                   "column 'Time [ms]' in ms, text UTF-8", NO_CLASS_NOTE]
    path.write_bytes(b"Time [ms];roll_rate_deg;s_fl\n;deg/s;deg\n0;1,5;2\n1;2,5;4\n")
    with pytest.raises(SheetsimError, match=r"sim.csv:2: column s_fl: unit 'deg' \(angle\) cannot be converted"):
        load_test(path, load_params("convertible"))
    plain = tmp_path / "plain.csv"
    plain.write_text("t,roll_rate_deg\n0,1\n0.001,2\n")
    assert load_test(plain, load_params("convertible")).attrs["notes"] == [NO_CLASS_NOTE]    # only the class
    data = tmp_path / "data.001"                                                    # a CSV, not a channel file
    data.write_text("t,roll_rate_deg\n0,1\n0.001,2\n")
    assert load_test(data, load_params("convertible"))["roll_rate_deg"].tolist() == [1.0, 2.0]


def test_tdms_without_waveform_properties_takes_its_groups_time_channel(tmp_path):
    from nptdms import ChannelObject, TdmsWriter

    i = np.arange(300)
    with TdmsWriter(tmp_path / "t.tdms") as w:
        w.write_segment([ChannelObject("g", "Time", (-0.05 + i * 1e-3) * 1000, properties={"unit_string": "ms"}),
                         ChannelObject("g", "10VEHCCG0000AVX0", i * 0.5, properties={"unit_string": "deg/s"}),
                         ChannelObject("g", "Label", np.array(["a", "b"]))])
    test = read_test(tmp_path / "t.tdms")
    roll = test.channel("10VEHCCG0000AVX0")
    assert roll.dt == pytest.approx(1e-3) and roll.t()[0] == pytest.approx(-0.05)
    assert [c.code for c in test.channels] == ["10VEHCCG0000AVX0"]
    assert any("the time channel of group 'g'" in n for n in test.notes)
    assert any(n.startswith("Label: not numeric") for n in test.notes)
    frame = load_test(tmp_path / "t.tdms", load_params("convertible"), t0=-0.05)
    np.testing.assert_allclose(frame["roll_rate_deg"], frame["t"] / 1e-3 * 0.5, atol=1e-6)


@pytest.mark.parametrize("name, expect", [("bad.mf4", "not an MDF file asammdf can read (MdfException"),
                                          ("bad.tdms", "not a TDMS file npTDMS can read (ValueError")])
def test_a_file_that_is_no_tdms_or_mdf_is_one_line(tmp_path, name, expect, capsys):
    path = tmp_path / name
    path.write_bytes(b"hello, this is text\n" * 4)
    assert main(["lab", "info", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {expect}" in err and len(err.strip().splitlines()) == 1, err
