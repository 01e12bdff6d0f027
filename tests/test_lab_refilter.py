"""--cfc N filters every channel to the class asked for (issue 20): an unfiltered channel and
one the lab filtered at a higher class alike, a channel at N as is, one at a lower class as is
with a warning; the class from the header's Channel frequency class, else the code's letter,
the same answer in `lab info` and the loader."""
from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import sheetsim
from labtests import DT, N, T_FIRST
from sheetsim.cli import main
from sheetsim.compare import errors, load_test
from sheetsim.lab import cfc_filter
from sheetsim.lab.filterclass import filter_class
from sheetsim.lab.synthetic import SENSORS, lab_channels
from sheetsim.lab.write import ChannelData, write_isomme
from sheetsim.params import load_params

T0, T_END = 0.0417, 0.4
RATES = ("roll_rate_deg", "pitch_rate_deg")


@pytest.fixture(scope="module")
def vibrating(tmp_path_factory):
    """The model's run as a lab's gyros record it with a 400 Hz vibration (above CFC 60, kept
    by CFC 1000), written twice: unfiltered, and CFC 1000 filtered with the header saying so."""
    ps = load_params("convertible").with_values(t_end=T_END)
    frame = sheetsim.simulate(ps)
    gyros = [replace(s, ringing=4.0, ringing_hz=400.0) for s in SENSORS if s.column in RATES]
    raw = lab_channels(frame, t0=T0, sensors=gyros, switch=False, seed=3)
    root = tmp_path_factory.mktemp("refilter")
    write_isomme(root / "raw", "raw", raw)
    pre = [ChannelData(c.code[:15] + "P", c.name, c.unit, cfc_filter(c.values, c.dt, 1000), c.dt, c.t_first,
                       cfc=1000) for c in raw]
    write_isomme(root / "pre", "pre", pre)
    return ps, frame, root


def test_a_cfc_1000_channel_filtered_to_cfc_60_errs_as_the_unfiltered_one(vibrating):
    ps, frame, root = vibrating
    unfiltered = errors(frame, load_test(root / "raw", ps, t0=T0, cfc=60))
    test = load_test(root / "pre", ps, t0=T0, cfc=60)
    refiltered = errors(frame, test)
    as_is = errors(frame, load_test(root / "pre", ps, t0=T0, cfc_model=60))     # what main did: left as is
    for col in RATES:
        want = unfiltered[col]["rms"]
        assert refiltered[col]["rms"] == pytest.approx(want, rel=0.02), col
        assert as_is[col]["rms"] > 3 * want, (col, as_is[col]["rms"], want)      # the vibration stays in
    prov = {p["column"]: p["filter"] for p in test.attrs["provenance"]}
    assert prov["roll_rate_deg"].startswith("CFC 60 (SAE J211-1) by sheetsim, filtered again: already CFC 1000 "
                                            "in the test (Channel frequency class; code letter P")


def _one(folder, code, cfc):
    i = np.arange(N)
    rough = 3.0 + np.where(i % 2 == 0, 1.0, -1.0)                # 500 Hz at 1 kHz: CFC 60 removes it
    write_isomme(folder, "one", [ChannelData(code, "roll", "deg/s", rough, DT, T_FIRST, cfc=cfc)])
    return folder, rough


@pytest.mark.parametrize("code, cfc, asked, filtered, says", [
    ("10VEHCCG0000AVX0", None, 60, True, "CFC 60 (SAE J211-1) by sheetsim (unfiltered in the test)"),
    ("10VEHCCG0000AVXA", None, 60, True, "CFC 60 (SAE J211-1) by sheetsim, filtered again: already CFC 1000 in "
                                         "the test (filter class A)"),
    ("10VEHCCG0000AVX0", 180, 60, True, "CFC 60 (SAE J211-1) by sheetsim, filtered again: already CFC 180 in the "
                                        "test (Channel frequency class)"),
    ("10VEHCCG0000AVXD", None, 60, False, "already CFC 60 in the test (filter class D): left as is (the class "
                                          "asked for)"),
    ("10VEHCCG0000AVX0", 60, 60, False, "already CFC 60 in the test (Channel frequency class"),
    ("10VEHCCG0000AVXL", None, 60, False, "already CFC 20 in the test (filter class L), a lower class than --cfc "
                                          "60: left as is, since filtering cannot restore what CFC 20 removed"),
])
def test_each_filter_class_against_the_one_asked_for(tmp_path, code, cfc, asked, filtered, says):
    folder, rough = _one(tmp_path / "one", code, cfc)
    test = load_test(folder, load_params("convertible"), t0=T_FIRST, cfc=asked, cfc_model="none")
    y = test["roll_rate_deg"].to_numpy()
    if filtered:
        assert np.abs(y[50:150] - 3.0).max() < 0.01             # the 500 Hz gone, the level kept
    else:
        np.testing.assert_allclose(y, rough[:len(y)], atol=1e-12)
    prov = test.attrs["provenance"][0]
    assert prov["filter"].startswith(says), prov["filter"]
    warned = [n for n in test.attrs["notes"] if "warning" in n]
    assert bool(warned) == ("lower class" in says)


def test_header_and_code_disagreeing_is_said_and_the_header_wins(tmp_path, capsys):
    folder, _ = _one(tmp_path / "d", "10VEHCCG0000AVXD", 1000)       # letter D (CFC 60), header 1000
    test = load_test(folder, load_params("convertible"), t0=T_FIRST, cfc=60, cfc_model="none")
    assert "filtered again" in test.attrs["provenance"][0]["filter"]
    assert "the code's filter letter D says CFC 60, the header CFC 1000" in test.attrs["provenance"][0]["filter"]
    assert main(["lab", "info", str(folder), "--json"]) == 0
    row = json.loads(capsys.readouterr().out)["channels"][0]
    assert row["filter"] == "CFC 1000" and "filter letter D" in row["filter_conflict"]


def test_lab_info_and_the_loader_read_one_filter_class(tmp_path, capsys):
    # the case found: letter P and the header 1000; lab info said "prefiltered above CFC 1000 only"
    folder, _ = _one(tmp_path / "p", "10VEHCCG0000AVXP", 1000)
    assert main(["lab", "info", str(folder)]) == 0
    row = capsys.readouterr().out.splitlines()[2]
    assert " CFC 1000 " in row and "prefiltered" not in row
    fc = filter_class("10VEHCCG0000AVXP", "1000")
    assert (fc.kind, fc.cfc, fc.conflict) == ("cfc", 1000.0, "")
    assert filter_class("10VEHCCG0000AVXP", None).kind == "unfiltered"
    assert filter_class("Roll rate", None).kind == "unknown"
    assert filter_class("10VEHCCG0000AVX0", "CFC 180").cfc == 180.0
    assert filter_class("10VEHCCG0000AVX1", None).kind == "other"          # FIR 100: left as is
