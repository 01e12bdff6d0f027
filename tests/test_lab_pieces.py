"""Any piece of an ISO-MME test is the test (issue 20): a channel file, the .chn or the .mme
given as --test-data reads the whole test; a channel that cannot be read (timing, values) is
reported and left out, and the test fails only when that channel is mapped."""
from __future__ import annotations

import json

import numpy as np
import pytest

from labtests import DT, N, T_FIRST, channel_file, replace_in, small_channels
from sheetsim.cli import main
from sheetsim.compare import load_test
from sheetsim.errors import SheetsimError
from sheetsim.lab import read_test
from sheetsim.lab.write import ChannelData, write_isomme
from sheetsim.params import load_params

PS = load_params("convertible")


def _test_with_switch(folder):
    """The small test plus an unmapped tape switch (channel 4)."""
    switch = ChannelData("10ZERO000000EV00", "Tape switch", "V", np.zeros(N), DT, T_FIRST)
    write_isomme(folder, "98_7707", small_channels() + [switch], {"Test type": "small"})
    return folder


@pytest.mark.parametrize("piece", ["Channel/98_7707.001", "Channel/98_7707.003", "Channel/98_7707.chn",
                                   "98_7707.mme", "."])
def test_a_channel_file_the_chn_or_the_mme_reads_the_whole_test(tmp_path, piece):
    folder = _test_with_switch(tmp_path / "T")
    whole = load_test(folder, PS, t0=T_FIRST)
    got = load_test(folder / piece, PS, t0=T_FIRST)
    assert list(got.columns) == list(whole.columns) == ["t", "roll_rate_deg", "s_fl", "pitch_rate_deg"]
    for col in whole.columns:
        np.testing.assert_array_equal(got[col], whole[col])
    if piece.startswith("Channel"):
        assert got.attrs["notes"][0].startswith(f"{piece.split('/')[1]} is a ") and "98_7707.mme" in got.attrs["notes"][0]
        assert len(read_test(folder / piece).channels) == 4


def test_lab_info_on_a_channel_file_lists_the_test(tmp_path, capsys):
    folder = _test_with_switch(tmp_path / "T")
    assert main(["lab", "info", str(channel_file(folder, "98_7707", 2))]) == 0
    out = capsys.readouterr().out
    assert "ISO-MME test '98_7707', 4 channels" in out and "note: 98_7707.002 is a channel file" in out


def test_a_channel_file_without_its_test_is_one_line(tmp_path, capsys):
    folder = _test_with_switch(tmp_path / "T")
    (folder / "98_7707.mme").unlink()
    assert main(["lab", "info", str(channel_file(folder, "98_7707", 1))]) == 2
    err = capsys.readouterr().err
    assert "98_7707.001: a channel file of an ISO-MME test, but no .mme file in" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("old, new, why", [
    ("Sampling interval           :1.000000E-03", "Sampling interval           :NOVALUE",
     "'Sampling interval' is needed for the time axis"),
    ("Number of samples           :200", "Number of samples           :199", "Number of samples says 199"),
])
def test_an_unreadable_unmapped_channel_is_left_out_and_the_test_reads(tmp_path, old, new, why, capsys):
    folder = _test_with_switch(tmp_path / "T")
    replace_in(channel_file(folder, "98_7707", 4), old, new)          # the tape switch: not mapped
    test = load_test(folder, PS, t0=T_FIRST)
    assert list(test.columns) == ["t", "roll_rate_deg", "s_fl", "pitch_rate_deg"]
    note = next(n for n in test.attrs["notes"] if n.startswith("10ZERO000000EV00"))
    assert "left out, cannot be read" in note and why in note and "98_7707.004" in note
    assert main(["lab", "info", str(folder), "--json"]) == 0
    row = json.loads(capsys.readouterr().out)["channels"][3]
    assert why in row["error"] and row["maps"].startswith("cannot be read (left out)")
    with pytest.raises(SheetsimError, match="t0-from .*10ZERO000000EV00 cannot be read: .*98_7707.004"):
        load_test(folder, PS, t0_from="10ZERO000000EV00:2.5")
    replace_in(channel_file(folder, "98_7707", 1), old, new)          # the roll rate: mapped
    with pytest.raises(SheetsimError, match=f"{why}.*mapped to roll_rate_deg"):
        load_test(folder, PS, t0=T_FIRST)
    assert main(["lab", "info", str(folder)]) == 0                    # lab info still lists the test
    assert "cannot be read (mapped to roll_rate_deg: a run fails)" in capsys.readouterr().out
