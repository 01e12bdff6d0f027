"""Units labs use (issue 20): µm/um, in, ft and lbf in the one table, each converted exactly
and through a channel's Unit header; an unknown unit stays an error. Repeated free-text header
keys are kept as a list; dummy codes are decoded."""
from __future__ import annotations

import json

import numpy as np
import pytest

from labtests import DT, N, T_FIRST, channel_file, replace_in
from sheetsim.cli import main
from sheetsim.compare import load_test
from sheetsim.errors import SheetsimError
from sheetsim.lab import ChannelCode, read_isomme
from sheetsim.lab.units import factor, normalise
from sheetsim.lab.write import ChannelData, write_isomme
from sheetsim.params import load_params


@pytest.mark.parametrize("unit, to, want", [
    ("\u00b5m", "m", 1e-6), ("\u03bcm", "m", 1e-6), ("um", "mm", 1e-3), ("UM", "m", 1e-6), ("micron", "m", 1e-6),
    ("in", "m", 0.0254), ("inch", "mm", 25.4), ("IN", "m", 0.0254),
    ("ft", "m", 0.3048), ("feet", "in", 12.0),
    ("lbf", "N", 4.4482216152605), ("lbf", "kN", 4.4482216152605e-3),
])
def test_each_new_unit_converts_exactly(unit, to, want):
    assert factor(unit, to) == pytest.approx(want, rel=1e-14)


@pytest.mark.parametrize("unit, values, want", [
    ("\u00b5m", [0.0, 2500.0], [0.0, -0.0025]),       # s_fl in m, J211 z down -> sheetsim up
    ("in", [0.0, 1.0], [0.0, -0.0254]),
    ("ft", [0.0, 0.5], [0.0, -0.1524]),
])
def test_a_channel_in_the_unit_reaches_its_column(tmp_path, unit, values, want):
    y = np.interp(np.arange(N), [0, N - 1], values)
    write_isomme(tmp_path / "u", "u", [ChannelData("11WARC000000DSZ0", "pot", unit, y, DT, T_FIRST)],
                 encoding="utf-8")
    frame = load_test(tmp_path / "u", load_params("convertible"), t0=T_FIRST)
    got = frame["s_fl"].to_numpy()
    assert got[0] == pytest.approx(want[0], abs=1e-15)
    assert got[-1] == pytest.approx(want[1] * (len(got) - 1) / (N - 1), rel=1e-9)


@pytest.mark.parametrize("unit", ["furlong", "lb", "mil", "kin"])
def test_an_unknown_unit_stays_an_error_naming_the_channel(tmp_path, unit, capsys):
    assert normalise(unit) is None
    write_isomme(tmp_path / "x", "x", [ChannelData("11WARC000000DSZ0", "pot", unit, np.zeros(N), DT, T_FIRST)])
    with pytest.raises(SheetsimError, match=f"unit '{unit}' is not one sheetsim converts"):
        load_test(tmp_path / "x", load_params("convertible"), t0=T_FIRST)
    assert main(["run", "--test-data", str(tmp_path / "x"), "--t0", str(T_FIRST)]) == 2
    err = capsys.readouterr().err
    assert "x.001: channel 11WARC000000DSZ0 -> s_fl: unit" in err and len(err.strip().splitlines()) == 1


def test_repeated_comments_are_a_list_and_dummy_codes_decoded(tmp_path, capsys):
    write_isomme(tmp_path / "c", "c", [ChannelData("11HEAD0000H3ACXA", "head", "g", np.zeros(N), DT, T_FIRST)],
                 {"Comments": ["first line", "second \u2013 line"]})
    replace_in(channel_file(tmp_path / "c", "c", 1), "Data status", "Comments                    :a\r\n"
               "Comments                    :b\r\nData status")
    test = read_isomme(tmp_path / "c")
    assert test.header["comments"] == ["first line", "second \u2013 line"]
    assert test.channels[0].get("Comments") == ["a", "b"]
    assert main(["lab", "info", str(tmp_path / "c"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["header"]["comments"] == ["first line", "second \u2013 line"]
    assert not any(k.startswith("comments ") for k in data["header"])
    assert "dummy Hybrid III 50th male" in data["channels"][0]["description"]
    assert ChannelCode.parse("11CHST0000HFDSXC").dummy == "Hybrid III 5th female"
    assert ChannelCode.parse("13TIBI0000WSFOZB").describe().startswith("vehicle 1, front right, tibia, dummy "
                                                                       "WorldSID 50th male, force")
    assert ChannelCode.parse("10VEHCCG0000AVX0").dummy is None


def test_windows_1252_header_text_is_decoded_as_such(tmp_path):
    write_isomme(tmp_path / "w", "w", [ChannelData("10VEHCCG0000AVX0", "roll \u2013 rate", "\u00b0/s", np.zeros(N), DT,
                                                   T_FIRST)], {"Test type": "Rollover \u2014 1 000 \u20ac"},
                 encoding="cp1252")
    assert b"\x97" in (tmp_path / "w" / "w.mme").read_bytes()          # the em dash, 0x97 in Windows-1252 only
    test = read_isomme(tmp_path / "w")
    assert test.header["test type"] == "Rollover \u2014 1 000 \u20ac"
    assert (test.channels[0].name, test.channels[0].unit) == ("roll \u2013 rate", "\u00b0/s")


@pytest.mark.parametrize("unit, quantity", [("\u00b5m", "length"), ("in", "length"), ("ft", "length"),
                                            ("lbf", "force")])
def test_each_new_unit_on_the_wrong_column_is_one_line_exit_2(tmp_path, unit, quantity, capsys):
    write_isomme(tmp_path / "w", "w", [ChannelData("10VEHCCG0000AVX0", "roll", unit, np.zeros(N), DT, T_FIRST)])
    assert main(["run", "--test-data", str(tmp_path / "w"), "--t0", str(T_FIRST)]) == 2
    err = capsys.readouterr().err
    assert (f"w.001: channel 10VEHCCG0000AVX0 -> roll_rate_deg: unit '{unit}' ({quantity}) cannot be converted to "
            "'deg/s' (angular velocity)") in err and len(err.strip().splitlines()) == 1
