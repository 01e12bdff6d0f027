"""Channel codes onto model columns: the code's fields, the built-in mapping, units, the
SAE J211 -> sheetsim sign table, mapping files, and CSVs of channel codes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from labtests import DT, N, T_FIRST, channel_file, small_test
from sheetsim.cli import main
from sheetsim.errors import SheetsimError
from sheetsim.compare import load_test
from sheetsim.lab import ChannelCode, Mapping, load_mapping
from sheetsim.lab.units import factor
from sheetsim.lab.write import ChannelData, write_isomme
from sheetsim.params import load_params

PS = load_params("convertible")


def test_decoding_a_code():
    c = ChannelCode.parse("13warc000000dsz0")
    assert c.code == "13WARC000000DSZ0"
    assert (c.test_object, c.position, c.main_location, c.fine_locations, c.dimension, c.direction,
            c.filter_class) == ("1", "3", "WARC", ("00", "00", "00"), "DS", "Z", "0")
    assert c.describe() == "vehicle 1, front right, wheel arch, displacement, z (J211), unfiltered"
    assert ChannelCode.parse("10VEHCCG0000AVXD").filtered_cfc == 60
    assert ChannelCode.parse("10VEHCCG0000AVXL").filtered_cfc == 20
    assert ChannelCode.parse("10VEHCCG0000AVXP").unfiltered and ChannelCode.parse("10VEHCCG0000AVX0").unfiltered
    assert ChannelCode.parse("10VEHCCG0000AVXS").filtered_cfc is None
    assert ChannelCode.parse("10VEHCCG0000AVX") is None and ChannelCode.parse("10VEHCCG0000AVX0 ") is not None
    assert ChannelCode.parse("10VEHCCG0000AV-0") is None


@pytest.mark.parametrize("code, column", [
    ("10VEHCCG0000AVX0", "roll_rate_deg"), ("10VEHCCG0000AVXD", "roll_rate_deg"), ("10VEHCCG0000AV10", "roll_rate_deg"),
    ("10VEHCCG0000AVY0", "pitch_rate_deg"), ("10VEHCCG0000AV20", "pitch_rate_deg"),
    ("10VEHCCG0000ANX0", "roll_deg"), ("10VEHCCG0000ANY0", "pitch_deg"),
    ("10VEHCCG0000ACZ0", "az_g"), ("10VEHCCG0000AC30", "az_g"),
    ("11WARC000000DSZ0", "s_fl"), ("13WARC000000DSZ0", "s_fr"), ("17WARC000000DSZ0", "s_rl"),
    ("19WARC000000DSZ0", "s_rr"), ("11SUUN000000DSZ0", "s_fl"), ("19SUUNLO0000DS30", "s_rr"),
    ("10VEHCCG0000AVZ0", "yaw_rate_deg"), ("10VEHCCG0000AV30", "yaw_rate_deg"),
    ("20VEHCCG0000AVX0", None), ("10VEHCCG0000ANZ0", None), ("10VEHCCG0000ACX0", None),
    ("12WARC000000DSZ0", None), ("11WARC000000DSX0", None), ("10VEHCFR0000AVX0", None),
])
def test_built_in_mapping(code, column):
    entry = Mapping.default().resolve(code)
    assert (entry.column if entry else None) == column


SIGNS = [  # dimension, direction -> sheetsim sign (docs/model.md, "Test data axes")
    ("AV", "X", 1), ("AV", "Y", 1), ("AV", "Z", -1), ("AN", "X", 1), ("AN", "Y", 1), ("AA", "Z", -1),
    ("AC", "X", 1), ("AC", "Y", -1), ("AC", "Z", -1), ("DS", "Z", -1), ("VE", "Y", -1), ("FO", "X", 1),
    ("AV", "1", -1), ("AV", "2", -1), ("AV", "3", 1), ("AC", "3", 1), ("DS", "3", 1), ("AC", "2", 1),
    ("AC", "R", 1), ("DC", "Z", 1), ("AC", "0", 1),
]


@pytest.mark.parametrize("dim, direction, sign", SIGNS)
def test_sign_table(dim, direction, sign):
    assert ChannelCode.parse(f"10VEHCCG0000{dim}{direction}0").sign_to_sheetsim()[0] == sign


def one_channel_test(folder, code, unit, values, name="ch"):
    write_isomme(folder, name, [ChannelData(code, name, unit, np.asarray(values, float), DT, T_FIRST)])
    return folder


@pytest.mark.parametrize("code, unit, value, column, expected", [
    ("10VEHCCG0000AVX0", "rad/s", 1.0, "roll_rate_deg", 180 / math.pi),
    ("10VEHCCG0000AVX0", "deg/s", 12.5, "roll_rate_deg", 12.5),
    ("10VEHCCG0000AVX0", "\u00b0/s", 12.5, "roll_rate_deg", 12.5),
    ("10VEHCCG0000AV10", "deg/s", 12.5, "roll_rate_deg", -12.5),        # direction 1: sign reversed
    ("10VEHCCG0000AVY0", "rad/s", -0.5, "pitch_rate_deg", -0.5 * 180 / math.pi),
    ("10VEHCCG0000AVZ0", "deg/s", 12.5, "yaw_rate_deg", -12.5),         # J211 z down: + yaw right
    ("10VEHCCG0000AV30", "deg/s", 12.5, "yaw_rate_deg", 12.5),          # direction 3: already z up
    ("10VEHCCG0000ANX0", "rad", 0.25, "roll_deg", 0.25 * 180 / math.pi),
    ("10VEHCCG0000ANY0", "deg", -3.0, "pitch_deg", -3.0),
    ("11WARC000000DSZ0", "mm", -25.0, "s_fl", 0.025),                   # z down: -25 mm = 25 mm bump
    ("11WARC000000DS30", "mm", -25.0, "s_fl", -0.025),                  # direction 3: already z up
    ("19WARC000000DSZ0", "m", 0.01, "s_rr", -0.01),
    ("10VEHCCG0000ACZ0", "g", -1.0, "az_g", 9.80665 / 9.81),            # lab g is standard gravity
    ("10VEHCCG0000ACZ0", "m/s\u00b2", -9.81, "az_g", 1.0),              # the model's g = 9.81
    ("10VEHCCG0000ACZ0", "m/(s*s)", -4.905, "az_g", 0.5),
    ("10VEHCCG0000AC30", "m/s^2", 9.81, "az_g", 1.0),
])
def test_units_and_signs_through_the_loader(tmp_path, code, unit, value, column, expected):
    folder = one_channel_test(tmp_path / "t", code, unit, np.full(N, value))
    frame = load_test(folder, PS, t0=0.0)
    assert list(frame.columns) == ["t", column]
    assert frame[column].to_numpy() == pytest.approx(np.full(len(frame), expected), rel=1e-12)
    assert frame.attrs["provenance"][0]["unit_from"] == unit


def test_a_sign_reversed_direction_flips_the_column(tmp_path):
    i = np.arange(N) * 0.3
    x = load_test(one_channel_test(tmp_path / "x", "10VEHCCG0000AVX0", "deg/s", i), PS, t0=0.0)
    one = load_test(one_channel_test(tmp_path / "one", "10VEHCCG0000AV10", "deg/s", i), PS, t0=0.0)
    assert np.abs(x["roll_rate_deg"]).max() > 10
    np.testing.assert_array_equal(one["roll_rate_deg"], -x["roll_rate_deg"])
    assert "direction 1: J211 sign reversed" in one.attrs["provenance"][0]["sign_reason"]


def test_unit_factors():
    assert factor("deg/s", "rad/s") == pytest.approx(math.pi / 180)
    assert factor("mm", "m") == 1e-3 and factor("cm", "mm") == pytest.approx(10)
    assert factor("g", "m/s^2") == 9.80665 and factor("g", "g", g=9.81) == pytest.approx(9.80665 / 9.81)
    with pytest.raises(SheetsimError, match="unit 'mm' \\(length\\) cannot be converted to 'deg/s'"):
        factor("mm", "deg/s")


@pytest.mark.parametrize("unit, message", [
    ("furlong/s", "unit 'furlong/s' is not one sheetsim converts"),
    ("mm", "unit 'mm' (length) cannot be converted to 'deg/s'"),
    ("NOVALUE", "has no Unit; give unit = \"...\" for it in a --channels mapping file"),
])
def test_an_unknown_or_wrong_unit_is_an_error_never_a_guess(tmp_path, unit, message, capsys):
    folder = one_channel_test(tmp_path / "u", "10VEHCCG0000AVX0", unit, np.zeros(N))
    assert main(["run", "--test-data", str(folder), "--t0", "0"]) == 2
    err = capsys.readouterr().err
    assert f"{channel_file(folder, 'ch', 1)}: channel 10VEHCCG0000AVX0" in err and message in err
    assert len(err.strip().splitlines()) == 1


def write_map(tmp_path, text):
    path = tmp_path / "map.toml"
    path.write_text(text)
    return path


def test_mapping_file_codes_patterns_scale_offset_sign_unit_axes_and_ignore(tmp_path):
    folder = small_test(tmp_path / "s")                      # roll i/2 deg/s, pot -i/10 mm, pitch 7 deg/s
    path = write_map(tmp_path, """
defaults = false
[channels]
"10VEHCCG0000AVX0" = { column = "roll_deg", unit = "rad", scale = 2.0, offset = 1.5 }
"1?WARC??????DSZ?" = { column = "s_rr", sign = -1 }
"10VEHCCG0000AVY0" = false
""")
    frame = load_test(folder, PS, channels=path, t0=T_FIRST)
    assert list(frame.columns) == ["t", "roll_deg", "s_rr"]
    k = np.arange(len(frame))
    np.testing.assert_allclose(frame["roll_deg"], 2.0 * (k * 0.5) * 180 / math.pi + 1.5, rtol=1e-12)
    np.testing.assert_allclose(frame["s_rr"], -(k * 0.1e-3), rtol=1e-6, atol=1e-15)   # J211 -1, mapping -1
    prov = {p["column"]: p for p in frame.attrs["provenance"]}
    assert prov["roll_deg"]["mapping"] == f"{path}:4" and prov["s_rr"]["sign"] == 1
    assert any(f"left out by {path}:6" in n for n in frame.attrs["notes"])
    axes = write_map(tmp_path, '[channels]\n"11WARC000000DSZ0" = { column = "s_fl", axes = "sheetsim" }\n')
    kept = load_test(folder, PS, channels=axes, t0=T_FIRST)
    assert list(kept.columns) == ["t", "roll_rate_deg", "s_fl", "pitch_rate_deg"]      # defaults kept
    np.testing.assert_allclose(kept["s_fl"], -(k * 0.1e-3), rtol=1e-6, atol=1e-15)     # as recorded


@pytest.mark.parametrize("text, line, message", [
    ('[channels]\n"10VEHCCG0000AVX0" = "rol_rate_deg"\n', 2, "'rol_rate_deg' is not a Simulation column; did you mean roll_rate_deg?"),
    ('[channels]\n"10VEHCCG0000AVX0" = { column = "roll_deg", gain = 2 }\n', 2, "unknown key 'gain'"),
    ('[channels]\n\n"10VEHCCG0000AVX0" = { column = "roll_deg", sign = 2 }\n', 3, "sign = 2; expected 1 or -1"),
    ('[channels]\n"10VEHCCG0000AVX0" = { column = "roll_deg", unit = "furlong" }\n', 2, "unit 'furlong' is not one"),
    ('[channels]\n"10VEHCCG0000AVX0" = { column = "roll_deg", scale = 0 }\n', 2, "scale = 0 would erase"),
    ('[channels]\n"10VEHCCG0000AVX0" = { column = "roll_deg", axes = "ISO" }\n', 2, "axes = 'ISO'; expected"),
    ('defaults = "yes"\n[channels]\n"X" = "roll_deg"\n', 1, "defaults must be true or false"),
    ('[chanels]\n"X" = "roll_deg"\n', 1, "unknown key 'chanels'"),
])
def test_mapping_file_errors_name_file_and_line(tmp_path, text, line, message, capsys):
    path = write_map(tmp_path, text)
    with pytest.raises(SheetsimError) as exc:
        load_mapping(path, ["roll_rate_deg", "roll_deg", "s_fl"])
    assert str(exc.value).startswith(f"{path}:{line}: ") and message in str(exc.value), str(exc.value)
    folder = small_test(tmp_path / "s")
    assert main(["run", "--test-data", str(folder), "--channels", str(path)]) == 2
    assert f"{path}:{line}: " in capsys.readouterr().err


def test_mapping_file_that_is_not_toml(tmp_path):
    path = write_map(tmp_path, "[channels\n")
    with pytest.raises(SheetsimError, match=f"{path}: not a valid TOML mapping file"):
        load_mapping(path)


def test_two_channels_for_one_column_is_an_error_naming_both(tmp_path):
    folder = small_test(tmp_path / "s")
    path = write_map(tmp_path, '[channels]\n"10VEHCCG0000AVY0" = "roll_rate_deg"\n')
    with pytest.raises(SheetsimError, match="small.003: channels 10VEHCCG0000AVX0 and 10VEHCCG0000AVY0 both map to roll_rate_deg \\(built-in, "):
        load_test(folder, PS, channels=path)


def test_csv_of_channel_codes_maps_like_the_iso_mme_test(tmp_path):
    folder = small_test(tmp_path / "s")
    iso = load_test(folder, PS, t0=0.01, cfc=60)
    i = np.arange(N)
    rows = ["t,10VEHCCG0000AVX0,11WARC000000DSZ0,10VEHCCG0000AVY0", "s,deg/s,mm,\u00b0/s"]
    rows += [f"{float(T_FIRST + k * DT)!r},{float(k * 0.5)!r},{float(-k * 0.1)!r},7.0" for k in i]
    csv_path = tmp_path / "lab.csv"
    csv_path.write_bytes(("\r\n".join(rows) + "\r\n").encode("iso-8859-1"))
    lab = load_test(csv_path, PS, t0=0.01, cfc=60)
    assert list(lab.columns) == list(iso.columns) == ["t", "roll_rate_deg", "s_fl", "pitch_rate_deg"]
    for c in iso.columns:
        np.testing.assert_allclose(lab[c], iso[c], rtol=1e-9, atol=1e-12)
    assert lab.attrs["kind"] == "CSV" and lab.attrs["provenance"][2]["unit_from"] == "\u00b0/s"
    assert "CFC 60 (SAE J211-1) by sheetsim" in lab.attrs["provenance"][0]["filter"]


def test_csv_of_channel_codes_needs_units(tmp_path, capsys):
    csv_path = tmp_path / "lab.csv"
    csv_path.write_text("t,10VEHCCG0000AVX0\n0,1\n0.001,2\n0.002,3\n")
    assert main(["run", "--test-data", str(csv_path)]) == 2
    assert "channel 10VEHCCG0000AVX0 has no Unit" in capsys.readouterr().err
    path = write_map(tmp_path, '[channels]\n"10VEHCCG0000AVX0" = { column = "roll_rate_deg", unit = "rad/s" }\n')
    frame = load_test(csv_path, PS, channels=path)
    assert frame["roll_rate_deg"].tolist() == pytest.approx([v * 180 / math.pi for v in (1, 2, 3)])


def test_plain_csv_of_simulation_columns_still_works_and_refuses_lab_options(tmp_path, capsys):
    csv_path = tmp_path / "plain.csv"
    csv_path.write_text("t,roll_rate_deg\n0,1\n0.1,2\n")
    frame = load_test(csv_path, PS, t0=-0.5)
    assert frame["t"].tolist() == [0.5, 0.6] and frame["roll_rate_deg"].tolist() == [1.0, 2.0]
    assert main(["run", "--test-data", str(csv_path), "--t0-from", "10ZERO000000EV00:2.5"]) == 2
    assert "--t0-from applies to lab channels" in capsys.readouterr().err
    assert main(["run", "--test-data", str(csv_path), "--cfc", "60"]) == 2      # --cfc filters it: 10 Hz rows cannot
    assert "CFC 60 cannot filter" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("t,roll_rat\n0,1\n0.1,2\n")
    assert main(["run", "--test-data", str(bad)]) == 2
    assert "column 2 'roll_rat' is not a Simulation column; did you mean roll_rate" in capsys.readouterr().err


def test_already_filtered_channels_are_left_alone_and_say_so(tmp_path):
    i = np.arange(400)
    rough = np.where(i % 2 == 0, 1.0, -1.0) * 5.0                 # 500 Hz at 1 kHz: CFC 60 removes it
    write_isomme(tmp_path / "f", "f", [ChannelData("10VEHCCG0000AVXD", "roll, CFC 60", "deg/s", rough, DT, 0.0),
                                       ChannelData("10VEHCCG0000AVY0", "pitch, raw", "deg/s", rough, DT, 0.0)])
    frame = load_test(tmp_path / "f", PS, cfc=60, t0=0.0)
    np.testing.assert_array_equal(frame["roll_rate_deg"], rough[:len(frame)])
    assert np.abs(frame["pitch_rate_deg"][150:250]).max() < 0.01
    prov = {p["column"]: p["filter"] for p in frame.attrs["provenance"]}
    assert prov["roll_rate_deg"].startswith("already CFC 60 in the test (filter class D): left as is")
    assert prov["pitch_rate_deg"] == "CFC 60 (SAE J211-1) by sheetsim (unfiltered in the test)"
