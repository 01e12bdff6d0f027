"""Nothing non-finite is printed as a number, and nothing wrong is accepted silently
(issue 22, items 5 and 6): absurd channel values refused per channel, strict JSON, an
empty channel said to be empty, a too-short channel named, a mapping entry that matches
nothing warned about, a study whose every sample is refused an error, an unreadable
folder beside a test ignored."""
from __future__ import annotations

import json

import numpy as np
import pytest

from labtests import channel_file, line_of, small_test
from sheetsim.cli import main
from sheetsim.cli.common import json_text
from sheetsim.compare import load_test
from sheetsim.errors import SheetsimError
from sheetsim.lab.write import ChannelData, write_isomme


def _strict(text):
    def refuse(name):
        raise AssertionError(f"{name} in JSON")
    return json.loads(text, parse_constant=refuse)


def _set_sample(folder, k, i, text):
    ch = channel_file(folder, "small", k)
    lines = ch.read_bytes().decode().split("\r\n")
    start = line_of(ch, "Data status") + 1
    lines[start - 1 + i] = text
    ch.write_bytes("\r\n".join(lines).encode())
    return ch, start + i


def test_a_channel_holding_1e308_is_refused_naming_it(tmp_path, convertible, capsys):
    folder = small_test(tmp_path / "t")
    ch, line = _set_sample(folder, 1, 5, "1.000000E+308")
    assert main(["run", "--test-data", str(folder), "--t0", "0", "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and "Traceback" not in captured.err
    assert (f"{ch}:{line}: channel 10VEHCCG0000AVX0: 1e+308 deg/s is beyond any measured angular velocity (at most "
            "1e+06 deg/s in size; 1 such samples)") in captured.err
    ch, line = _set_sample(folder, 1, 5, "9.000000E+05")               # fast, but a measurement
    assert load_test(folder, convertible, t0=-0.05)["roll_rate_deg"].abs().max() == pytest.approx(9e5, rel=1e-3)


def test_json_is_strict_null_with_a_note():
    text = json_text({"rms": float("inf"), "peak": 2.0, "rows": [1.0, float("nan")], "deep": {"x": -np.inf}})
    got = _strict(text)
    assert got["rms"] is None and got["peak"] == 2.0 and got["rows"] == [1.0, None] and got["deep"]["x"] is None
    assert got["non_finite"] == ("null here stands for a value that is not a finite number: rms was inf; "
                                 "rows[1] was nan; deep.x was -inf")
    assert "non_finite" not in _strict(json_text({"a": 1.0}))


def test_zero_samples_and_a_too_short_channel_are_named(tmp_path, convertible):
    folder = small_test(tmp_path / "z")
    ch1 = channel_file(folder, "small", 1)
    head = ch1.read_bytes().decode().split("\r\n")[:line_of(ch1, "Data status")]
    ch1.write_bytes(("\r\n".join(head) + "\r\n").replace("Number of samples           :200",
                                                          "Number of samples           :0").encode())
    with pytest.raises(SheetsimError, match=rf"^{ch1}: channel 10VEHCCG0000AVX0 has 0 samples$"):
        load_test(folder, convertible, t0=0.0)
    short = tmp_path / "s"
    write_isomme(short, "short", [ChannelData("10VEHCCG0000AVX0", "Roll rate", "deg/s", np.arange(50.0), 1e-4, 0.0)])
    with pytest.raises(SheetsimError) as exc:
        load_test(short, convertible, t0=0.0, cfc=60)
    assert str(exc.value).startswith(f"{short / 'Channel' / 'short.001'}: channel 10VEHCCG0000AVX0: CFC filter: 50 "
                                     "samples are too few")


def test_a_mapping_entry_that_matches_nothing_is_a_warning(tmp_path, convertible):
    folder = small_test(tmp_path / "m")
    mapping = tmp_path / "map.toml"
    mapping.write_text('[channels]\n"10VEHCCG0000AVX0" = "roll_rate_deg"\n"99NOSUCH0000AVX0" = "pitch_rate_deg"\n')
    notes = load_test(folder, convertible, t0=0.0, channels=mapping).attrs["notes"]
    warned = [n for n in notes if n.startswith("warning:")]
    assert warned == [f"warning: {mapping}:3: '99NOSUCH0000AVX0' matches no channel of the test (codes: "
                      "10VEHCCG0000AVX0, 11WARC000000DSZ0, 10VEHCCG0000AVY0)"]


def test_a_study_whose_every_sample_is_refused_is_an_error(tmp_path, capsys):
    u = tmp_path / "u.toml"
    u.write_text('[uncertain]\ndt = { dist = "uniform", low = 0.02, high = 0.03 }\n')
    assert main(["uq", "--uncertain", str(u), "--samples", "8", "--workers", "1", "--band-samples", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sheetsim: error: every one of the 8 samples was refused, e.g. sample 0: dt = ")
    assert "is beyond explicit stability" in err and err.count("\n") == 1


def test_an_unlistable_folder_beside_the_test_is_ignored(tmp_path, monkeypatch):
    from pathlib import Path

    from sheetsim.lab import read_isomme

    folder = small_test(tmp_path / "n")
    (folder / "private").mkdir()
    real = Path.iterdir

    def iterdir(self):
        if self.name == "private":
            raise PermissionError(13, "Permission denied", str(self))
        return real(self)

    monkeypatch.setattr(Path, "iterdir", iterdir)
    assert [c.values[4] for c in read_isomme(folder).channels] == [2.0, pytest.approx(-0.4), 7.0]
    (folder / "Channel" / "private").mkdir()                     # not the channel folder itself
    assert len(read_isomme(folder).channels) == 3


def test_uncertain_input_errors_print_single_braces(tmp_path, convertible):
    from sheetsim.studies.uncertain import load_uncertain

    for text in ("mass = 5", "mass = { pct = 150 }", "mass = { dist = \"nope\" }", "mass = { pct = 5, low = 1 }"):
        u = tmp_path / "u.toml"
        u.write_text(f"[uncertain]\n{text}\n")
        with pytest.raises(SheetsimError) as exc:
            load_uncertain(u, convertible)
        assert "{{" not in str(exc.value) and "}}" not in str(exc.value)



def test_a_repeated_key_that_disagrees_is_refused_naming_both_lines(tmp_path, capsys):
    folder = small_test(tmp_path / "r")
    chn = folder / "Channel" / "small.chn"
    line = line_of(chn, "Name of channel 002")
    text = chn.read_bytes().decode()
    first = next(x for x in text.split("\r\n") if x.startswith("Name of channel 002"))
    chn.write_bytes(text.replace(first, first + "\r\n" + "Name of channel 002         :10VEHCCG0000AVZ0 / Yaw rate").encode())
    assert main(["lab", "info", str(folder)]) == 2
    err = capsys.readouterr().err
    assert f"{chn}:{line + 1}: Name of channel 002 = '10VEHCCG0000AVZ0 / Yaw rate' repeats line {line}" in err
    assert err.count("\n") == 1 and "Traceback" not in err
    same = small_test(tmp_path / "s")                  # the same line twice says one thing: read
    chn = same / "Channel" / "small.chn"
    text = chn.read_bytes().decode()
    first = next(x for x in text.split("\r\n") if x.startswith("Name of channel 002"))
    chn.write_bytes(text.replace(first, first + "\r\n" + first).encode())
    assert main(["lab", "info", str(same)]) == 0


def test_t0_outside_the_data_is_said_on_either_side(tmp_path, capsys):
    folder = small_test(tmp_path / "t")            # samples at test time -0.05 .. 0.149 s
    assert main(["run", "--test-data", str(folder), "--t0", "-0.07", "--set", "t_end=0.2"]) == 0
    err = capsys.readouterr().err
    assert ("warning: the test's data start 0.02 s into the run: t0 = -0.07 s (--t0 -0.07) is before its first "
            "sample at test time -0.05 s") in err
    assert main(["run", "--test-data", str(folder), "--t0", "0.3", "--set", "t_end=0.2"]) == 2
    err = capsys.readouterr().err
    assert "after t0 = 0.3 s the test covers" in err and "is t0 after the test's data?" in err
    assert err.count("\n") == 1
    assert main(["run", "--test-data", str(folder), "--t0", "0", "--set", "t_end=0.2"]) == 0
    assert "warning" not in capsys.readouterr().err      # t0 inside the data: nothing to say
