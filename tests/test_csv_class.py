"""A CSV says its filter class: ``# cfc = N`` above the header is read by both CSV readers, the
model's outputs are then filtered alike, a bad class is a one-line error naming the file and
line, a CSV that states none says so, and --cfc with such a CSV filters it as a lab channel."""
from __future__ import annotations

import importlib.util
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import console_script

import sheetsim
from sheetsim.compare import load_test
from sheetsim.errors import SheetsimError
from sheetsim.lab import read_test
from sheetsim.lab.cfc import cfc_filter
from sheetsim.params import load_params
from sheetsim.studies.tune import tune

PS = load_params("convertible")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
TRUTH = {"c_t_f": 10400.0, "k_t_f": 1.5e6, "k_t_r": 3.25e5}     # examples/corkscrew_truth.toml


def _sim_csv(path: Path, head: str = "", n: int = 400) -> Path:
    """A Simulation CSV on a 1 ms base: a slow wave and a 400 Hz ripple (CFC 60 takes it off)."""
    t = np.arange(n) * 1e-3
    y = 10 * np.sin(2 * np.pi * 2 * t) + 3 * np.where(np.arange(n) % 5 < 2, 1.0, -1.0)
    body = "".join(f"{a:.6g},{b:.6g}\n" for a, b in zip(t, y))
    path.write_text(head + "t,roll_rate_deg\n" + body, encoding="utf-8")
    return path


def _cli(*words, cwd=None):
    return subprocess.run([console_script(), *words], capture_output=True, text=True, cwd=cwd, timeout=300,
                          check=False)


def test_a_stated_class_filters_the_model_alike(tmp_path):
    test = load_test(_sim_csv(tmp_path / "c.csv", "# made by the lab's script\n# cfc = 60\n"), PS)
    assert test.attrs["cfc"] == 60 and test.attrs["cfc_model"] == 60
    assert test.attrs["notes"][-1] == ("CFC 60 (# cfc = 60, line 2); the model's outputs are filtered CFC 60 "
                                       "(SAE J211-1) for the comparison (--cfc-model none compares them unfiltered)")
    assert load_test(tmp_path / "c.csv", PS, cfc_model="none").attrs["cfc_model"] is None
    assert load_test(tmp_path / "c.csv", PS, cfc_model=180).attrs["cfc_model"] == 180
    # a spreadsheet pads the comment row with separators
    padded = tmp_path / "p.csv"
    padded.write_text("# cfc = 60;;\nt;roll_rate_deg;az_g\n0;1;2\n0,001;2;3\n")
    assert load_test(padded, PS).attrs["cfc_model"] == 60
    # unfiltered, said so: nothing to filter, and no 'unknown' note
    plain = load_test(_sim_csv(tmp_path / "u.csv", "# CFC = 0\n"), PS)
    assert plain.attrs["cfc"] is None and plain.attrs["cfc_model"] is None
    assert plain.attrs["notes"] == []
    assert load_test(tmp_path / "u.csv", PS, cfc_model=60).attrs["notes"] == [
        ("unfiltered (# cfc = 0, line 1); the model's outputs are filtered CFC 60 (SAE J211-1) for the comparison "
         "(--cfc-model none compares them unfiltered)")]


def test_a_csv_without_a_class_is_compared_unfiltered_and_says_so(tmp_path):
    path = _sim_csv(tmp_path / "n.csv")
    test = load_test(path, PS)
    assert test.attrs["cfc"] is None and test.attrs["cfc_model"] is None
    proc = _cli("run", "--test-data", str(path))
    assert proc.returncode == 0, proc.stderr
    said = [line for line in proc.stderr.splitlines() if "filter class" in line]
    assert said == [(f"test data {path}: states no filter class (a '# cfc = N' line above the header); the "
                     "model's outputs are compared unfiltered")]


def test_a_class_above_what_the_model_step_filters_compares_it_unfiltered(tmp_path):
    test = load_test(_sim_csv(tmp_path / "k.csv", "# cfc = 1000\n"), PS)      # 2 kHz design, 1 ms model
    assert test.attrs["cfc"] == 1000 and test.attrs["cfc_model"] is None
    assert any(n.startswith("note: the model's outputs are compared unfiltered: CFC 1000 cannot filter")
               for n in test.attrs["notes"])


@pytest.mark.parametrize("line, says", [
    ("# cfc = sixty", ("'# cfc = sixty' is not a filter class; expected '# cfc = N' with N one of 0, 20, 60, 180, "
                       "600, 1000 (0: unfiltered)")),
    ("# cfc = 100", "'# cfc = 100' is not a filter class sheetsim knows; expected '# cfc = N'"),
    ("# cfc: 60", "'# cfc: 60': expected '# cfc = N' with N one of"),
    ("# cfc =", "'# cfc = ' is not a filter class"),
])
def test_a_bad_class_is_an_error_naming_the_file_and_line(tmp_path, line, says):
    sim = _sim_csv(tmp_path / "s.csv", f"# lab export\n{line}\n")
    lab = tmp_path / "l.csv"
    lab.write_text(f"# lab export\n{line}\nt,10VEHCCG0000AVX0\ns,deg/s\n0,1\n0.001,2\n0.002,3\n")
    for path in (sim, lab):
        with pytest.raises(SheetsimError) as info:
            load_test(path, PS)
        assert str(info.value).startswith(f"{path}:2: ") and says in str(info.value), str(info.value)
        proc = _cli("run", "--test-data", str(path))
        assert proc.returncode == 2 and "Traceback" not in proc.stderr
        assert proc.stderr.strip().splitlines() == [f"sheetsim: error: {info.value}"]
    with pytest.raises(SheetsimError, match=r"l.csv:2: "):
        read_test(lab)


def test_line_numbers_count_the_header_lines(tmp_path):
    path = tmp_path / "b.csv"
    path.write_text("# cfc = 60\nt,roll_rate_deg\n0,1\n0.001,x\n")
    with pytest.raises(SheetsimError, match=r"b.csv:4: column roll_rate_deg = 'x'"):
        load_test(path, PS)
    path.write_text("# cfc = 60\n# cfc = 180\nt,roll_rate_deg\n0,1\n0.001,2\n")
    with pytest.raises(SheetsimError, match=r"b.csv:2: a second '# cfc' line \(line 1 says 60\)"):
        load_test(path, PS)
    path.write_text("# cfc = 60\nt,roll_rat\n0,1\n0.001,2\n")
    with pytest.raises(SheetsimError, match=r"b.csv:2: column 2 'roll_rat' is not a Simulation column"):
        load_test(path, PS)


def test_cfc_with_a_stated_csv_filters_it_as_a_lab_channel(tmp_path):
    path = _sim_csv(tmp_path / "c.csv", "# cfc = 60\n")
    raw = load_test(path, PS)
    same = load_test(path, PS, cfc=60)                 # the class it has: left as is
    np.testing.assert_array_equal(same["roll_rate_deg"], raw["roll_rate_deg"])
    assert "left as is (the class asked for)" in same.attrs["notes"][-1] and same.attrs["cfc_model"] == 60
    lower = load_test(path, PS, cfc=20)                # a lower class: filtered again, the model at it too
    np.testing.assert_allclose(lower["roll_rate_deg"], cfc_filter(raw["roll_rate_deg"].to_numpy(), 1e-3, 20))
    assert "CFC 20 (SAE J211-1) by sheetsim, filtered again" in lower.attrs["notes"][-1]
    assert lower.attrs["cfc"] == 20 and lower.attrs["cfc_model"] == 20
    higher = load_test(path, PS, cfc=180)              # cannot restore what CFC 60 took: a warning
    np.testing.assert_array_equal(higher["roll_rate_deg"], raw["roll_rate_deg"])
    assert higher.attrs["notes"][-1].startswith("warning: already CFC 60 in the test (# cfc = 60, line 1), a lower "
                                                "class than --cfc 180")
    unknown = load_test(_sim_csv(tmp_path / "n.csv"), PS, cfc=60)   # no class stated: filtered at --cfc
    np.testing.assert_allclose(unknown["roll_rate_deg"], cfc_filter(raw["roll_rate_deg"].to_numpy(), 1e-3, 60))


def test_a_lab_csv_states_its_channels_class(tmp_path):
    path = tmp_path / "lab.csv"
    t = np.arange(300) * 1e-3
    rows = "".join(f"{a:.6g},{b:.6g}\n" for a, b in zip(t, np.sin(t)))
    path.write_text("# cfc = 60\nt,10VEHCCG0000AVX0\ns,deg/s\n" + rows)
    test = load_test(path, PS, t0=0.0)
    assert test.attrs["cfc"] == 60 and test.attrs["cfc_model"] == 60
    assert test.attrs["provenance"][0]["filter"].startswith("as in the test: CFC 60 (Channel frequency class)")
    lab = read_test(path)
    assert lab.stated.cfc == 60 and lab.stated.line == 1
    assert load_test(path, PS, t0=0.0, cfc=20).attrs["provenance"][0]["filter"].startswith(
        "CFC 20 (SAE J211-1) by sheetsim, filtered again")


def _example_csv(folder: Path) -> Path:
    spec = importlib.util.spec_from_file_location("make_examples", EXAMPLES / "make_examples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.make_columns_csv(folder / "corkscrew_test.csv", force=False)


def test_the_readme_csv_tune_covers_the_example_truth(tmp_path):
    """README: `sheetsim tune --test-data examples/corkscrew_test.csv --free c_t_f,k_t_f,k_t_r
    --starts 16 --local 1`: the CSV says CFC 60, so the model is filtered alike and the fit
    comes back to the truth (unfiltered it gave c_t_f 9854 [9754, 9955])."""
    path = _example_csv(tmp_path)
    assert path.read_text(encoding="utf-8").startswith("# cfc = 60\nt,roll_rate_deg,")
    test = sheetsim.load_test(path, PS)
    assert test.attrs["cfc_model"] == 60
    r = tune(PS, test, list(TRUTH), starts=16, local=1)
    for name, truth in TRUTH.items():
        low, high = r.ci95[name]
        assert low <= truth <= high, (name, low, high)
