"""NHTSA's test files against the specification: the guide's own EV5 example (76 INSTRUMENTATION
records, unwrapped by tests/data/nhtsa/unwrap_guide_example.py), tests written from the
specification with known signals (Y only and X-Y; UDS-1992 in both byte orders) read back to
the values written, and damaged or hostile files refused in one line, exit 2."""
from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from nhtsa_files import Curve, write_ev5, write_uds
from sheetsim.cli import main
from sheetsim.errors import SheetsimError
from sheetsim.lab import load_mapping, read_test, source_kind

DATA = Path(__file__).parent / "data" / "nhtsa"
# the guide's example as the guide prints it (section 2.2.2, wrapped, with its page headers),
# cut from NHTSA's Test Reference Guide Vol. I v5 so the suite needs nothing beside the checkout
GUIDE = DATA / "guide_example_wrapped.txt"
Y = np.sin(np.arange(400) / 17.0) * 123.456 + 0.5


def _curves():
    x = (-100 + np.arange(Y.size)) * 1e-4
    return [Curve("AV", "VECG", "XG", "DPS", Y, nfp=-100), Curve("AC", "VECG", "ZG", "G'S", Y / 100, nfp=-100, x=x),
            Curve("AV", "VECG", "YG", "DPS", -Y, nfp=-100, chstat="R"),
            Curve("AC", "VECG", "XG", "G'S", Y, nfp=-100, dastat="MN", comment="CABLE CUT")]


def test_the_guides_own_example_reads_all_76_instrumentation_records():
    test = read_test(DATA / "guide_example.EV5")
    assert test.kind == "EV5" and len(test.channels) == 76
    assert [c.number for c in test.channels] == list(range(1, 77))
    first, last = test.channels[0], test.channels[75]
    assert (first.code, first.unit, first.get("INSMAN")) == ("AC 01 HDCG XL", "g", "MFR: ENDEVCO, MODEL: 7264-2000, S/N: J24149")
    assert (last.code, last.unit, last.name) == ("ET NA BMPF NA", "V", "RIGHT BUMPER CONTACT, REFERENCE TO T=0 MOUNTED ON LEFT BUMPER")
    assert test.channels[3].code == "AC 01 HDCG XL R"                       # CHSTAT R: redundant, named so
    assert test.channels[66].status == "DASTAT MN: meaningless (ACCEL. LOCATION #17, NOT INSTALLED)"
    assert test.channels[70].get("NFP") == "-308" and test.channels[70].get("DELT") == "100"
    # its signal files are not in the guide: each channel says so, none is guessed
    assert all("no signal file" in c.error for c in test.channels if c.status != test.channels[66].status)
    assert test.header["test type"] == "NCA" and test.header["impact angle IMPANG (deg)"] == "270"
    assert "not a corkscrew-ramp rollover" in test.notes[0]
    assert sum("VEHICLE record of 80 fields (81 defined)" in n for n in test.notes) == 2


def test_the_committed_example_is_the_guides_text_unwrapped_by_the_rule():
    import runpy
    unwrap = runpy.run_path(str(DATA / "unwrap_guide_example.py"))["unwrap"]
    assert unwrap(GUIDE.read_text(encoding="utf-8")) == (DATA / "guide_example.EV5").read_text()


def test_a_test_written_from_the_specification_reads_back_the_values(tmp_path):
    spec = write_ev5(tmp_path / "v00001", "v00001", _curves())
    for where in (tmp_path / "v00001", spec, _zipped(tmp_path / "v00001", tmp_path / "v00001.zip")):
        assert source_kind(where) == "EV5"
        test = read_test(where)
        roll, az, pitch_r, bad = test.channels
        rounded = np.array([float("%12.5E" % v) for v in Y])        # what %12.5E keeps
        assert np.array_equal(roll.values, rounded) and np.max(np.abs(rounded - Y)) < 1e-3
        assert roll.dt == 1e-4 and roll.t_first == pytest.approx(-0.01, abs=1e-15) and roll.reference == "implicit"
        assert np.array_equal(az.values, [float("%12.5E" % v) for v in Y / 100])
        assert az.reference == "explicit" and az.time[0] == pytest.approx(-0.01) and az.dt == pytest.approx(1e-4)
        assert pitch_r.code == "AV NA VECG YG R" and pitch_r.ok
        assert not bad.ok and bad.status == "DASTAT MN: meaningless (CABLE CUT)"
        assert test.header["cart angle CARANG (deg)"] == "23" and test.header["orientation on cart VEHOR (deg)"] == "90"
        assert test.notes[0].startswith("warning: an NHTSA dolly rollover test") and "not corkscrew ramps" in test.notes[0]
    mapping = load_mapping()
    assert mapping.resolve(roll.code).column == "roll_rate_deg" and mapping.resolve(az.code).column == "az_g"
    assert mapping.resolve(pitch_r.code) is None                  # the redundant one only by a mapping file
    assert roll.iso.sign_to_sheetsim()[0] == 1 and az.iso.sign_to_sheetsim()[0] == -1      # J211 z down


def _zipped(folder, path):
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for p in sorted(folder.iterdir()):
            z.write(p, f"{folder.name}/{p.name}")
    return path


@pytest.mark.parametrize("numform", ["SUN", "PC"])
def test_uds_1992_in_both_byte_orders_reads_back_the_values(tmp_path, numform):
    y_only, xy = _curves()[:2]
    write_uds(tmp_path / "v1_001.uds", y_only, numform=numform)
    write_uds(tmp_path / "v1_002.uds", xy, numform=numform, curno=2)
    raw = (tmp_path / "v1_001.uds").read_bytes()
    assert len(raw) % 512 == 0 and raw[:8] == b"UDS-1992" and raw[1024:1030] == b"Y DATA"
    one = read_test(tmp_path / "v1_001.uds")
    assert one.kind == "UDS-1992" and len(one.channels) == 1
    test = read_test(tmp_path)
    roll, az = test.channels
    assert np.array_equal(roll.values, Y.astype(np.float32)) and roll.code == "AV NA VECG XG" and roll.unit == "deg/s"
    assert roll.dt == pytest.approx(1e-4, rel=1e-7) and roll.t_first == pytest.approx(-0.01, rel=1e-6)
    assert np.array_equal(az.values, (Y / 100).astype(np.float32)) and az.reference == "explicit"
    assert np.array_equal(az.time, ((-100 + np.arange(Y.size)) * 1e-4).astype(np.float32).astype(float))


def test_lab_info_shows_the_rollover_fields_and_the_test_type(tmp_path, capsys):
    write_ev5(tmp_path / "t", "v00002", _curves())
    assert main(["lab", "info", str(tmp_path / "t")]) == 0
    out = capsys.readouterr().out
    assert "EV5 test 'v00002', 4 channels (RSC; 01/JAN/2024; configuration DOL; CARANG (deg) 23; VEHOR (deg) 90)" in out
    assert "roll_rate_deg (deg/s, sign +1)" in out and "az_g (g, sign -1)" in out
    assert "left out: Data status 'DASTAT MN: meaningless (CABLE CUT)'" in out and "dolly rollover" in out
    assert main(["lab", "info", str(tmp_path / "t"), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["channels"]
    assert rows[0]["description"] == "angular rate sensor, vehicle c.g., X (vehicle global, J211)"


def test_a_mapping_file_keyed_by_sensor_type_location_attachment_and_axis(tmp_path, capsys):
    write_ev5(tmp_path / "t", "v00003", _curves())
    (tmp_path / "map.toml").write_text('[channels]\n"AV * VECG YG R" = "pitch_rate_deg"\n"AV NA VECG XG" = false\n')
    assert main(["lab", "info", str(tmp_path / "t"), "--channels", str(tmp_path / "map.toml")]) == 0
    out = capsys.readouterr().out
    assert "pitch_rate_deg (deg/s, sign +1)" in out and "left out by" in out


def _refused(capsys, target, expect):
    with pytest.raises(SheetsimError) as exc:
        read_test(target)
    assert expect in str(exc.value), str(exc.value)
    assert main(["lab", "info", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sheetsim: error: ") and expect in err and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("change, expect", [
    (lambda s: s.replace("----- END -----\n", ""), "ends without '----- END -----' (truncated?)"),
    (lambda s: s.replace("----- EV5 -----", "----- EV4 -----"), ":2: expected '----- EV5 -----'"),
    (lambda s: s.replace("|AM|P|NO COMMENTS", "|AM|P"), "an INSTRUMENTATION record of 19 fields; expected 20"),
    (lambda s: s.replace("|-100|299|", "|-100|abc|", 1), "NLP = 'abc'; expected an integer"),
    (lambda s: s.replace("|-100|299|", "|-100|200000|", 1), "is 200,101 points; at most 110,000 a channel"),
    (lambda s: s.replace("----- VEHICLE -----", "----- CARGO -----"), "record set 'CARGO'; expected one of"),
])
def test_a_damaged_ev5_is_refused_in_one_line(tmp_path, capsys, change, expect):
    spec = write_ev5(tmp_path / "t", "v00004", _curves())
    spec.write_text(change(spec.read_text()))
    _refused(capsys, tmp_path / "t", expect)


def test_a_signal_file_with_more_than_the_stated_points_is_refused(tmp_path, capsys):
    write_ev5(tmp_path / "t", "v00005", _curves())
    signal = tmp_path / "t" / "v00005.001"
    signal.write_text(signal.read_text() + "+1.00000E+00\n")
    _refused(capsys, tmp_path / "t", "v00005.001:401: more points than the 400 its INSTRUMENTATION record states")
    # fewer, or a bad number: that channel unreadable (mapped: a run fails with the line)
    lines = signal.read_text().splitlines()[:400]
    signal.write_text("\n".join(lines[:300]) + "\n")
    assert "300 points; its record states 400" in read_test(tmp_path / "t").channels[0].error
    signal.write_text("\n".join([lines[0], "banana"] + lines[2:]) + "\n")
    assert "v00005.001:2: 'banana'" in read_test(tmp_path / "t").channels[0].error


@pytest.mark.parametrize("kw, damage, expect", [
    ({"filever": "UDS-1991"}, None, "FILEVER 'UDS-1991'; expected 'UDS-1992'"),
    ({"numform": "VAX"}, None, "NUMFORM 'VAX'; sheetsim reads SUN (big-endian IEEE) and PC (little-endian IEEE)"),
    ({"chanform": "X-Y"}, None, "CHANFORM 'X-Y' with FILEFORM 'Y'"),
    ({"extra_records": 1}, None, "is 400 points, 4 data records"),
    ({}, lambda b: b[:-100], "bytes; a UDS-1992 file is whole 512-byte records"),
    ({}, lambda b: b[:1536] + b"Z DATA".ljust(12) + b[1548:], "byte 1536: 'Z DATA'; expected a 'Y DATA' record"),
    ({"numform": "PC"}, lambda b: b[:28] + b"SUN".ljust(12) + b[40:], "byte 790: NFP -1660944385, NLP 721485824; expected NFP <= 0 <= NLP"),
])
def test_a_uds_file_with_a_wrong_header_is_refused_in_one_line(tmp_path, capsys, kw, damage, expect):
    path = write_uds(tmp_path / "v1_001.uds", _curves()[0], **kw)
    if damage:
        path.write_bytes(damage(path.read_bytes()))
    _refused(capsys, path, expect)
