"""Everything said (issue 33, A3): every file a command writes is named on stderr, once, in
the same words; --version; one compile notice a study; CSV numbers as the shortest text that
reads back exactly; a template's description as honest as its parameters' notes."""
from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import sheetsim
from sheetsim._version import __version__
from sheetsim.cli import main
from sheetsim.outputs import number_text
from sheetsim.params import available, load_params
from sheetsim.workbook import write_workbook

from helpers import console_script

WROTE = re.compile(r"sheetsim: wrote (.+?)(?:: .*)?")
U_TEXT = "[uncertain]\nI_roll = { pct = 15 }\nk_t_f = { pct = 30 }\n"

# each command that writes, with every file option it has: {d} is the test's folder
WRITERS = {
    "run": ["run", "--set", "t_end=0.2", "--csv", "{d}/r.csv", "--json"],
    "workbook": ["workbook", "--set", "t_end=0.05", "-o", "{d}/w.xlsx"],
    "regen": ["regen", "{d}/in/edited.xlsx", "-o", "{d}/fresh.xlsx"],
    "plot": ["plot", "--set", "t_end=0.2", "-o", "{d}/p.png"],
    "sweep": ["sweep", "speed_kmh=60:70:2", "--set", "t_end=0.2", "--csv", "{d}/s.csv", "--plot", "{d}/s.svg"],
    "corridor": ["corridor", "--vary", "I_pitch=-15%,+15%", "--samples", "2", "--set", "t_end=0.1",
                 "--csv", "{d}/c.csv", "--plot", "{d}/c.png", "--workbook", "{d}/c.xlsx"],
    "sensitivity": ["sensitivity", "--param", "mass", "--set", "t_end=0.2", "--csv", "{d}/t.csv",
                    "--plot", "{d}/t.png"],
    "sensitivity-sobol": ["sensitivity", "--method", "sobol", "--uncertain", "{d}/in/U.toml", "--samples", "4",
                          "--workers", "1", "--set", "t_end=0.3", "--output", "roll_at_exit_deg",
                          "--csv", "{d}/i.csv", "--plot", "{d}/i.png"],
    "tune": ["tune", "--test-data", "{d}/in/test.csv", "--free", "k_t_r", "--set", "t_end=0.2",
             "--set", "k_t_r=180000", "--starts", "0", "--max-evals", "3", "-o", "{d}/tuned.toml",
             "--plot", "{d}/fit.png", "--json"],
    "uq": ["uq", "--uncertain", "{d}/in/U.toml", "--samples", "8", "--band-samples", "4", "--workers", "1",
           "--set", "t_end=0.1", "-o", "{d}/res.csv", "--plot", "{d}/uq.png", "--workbook", "{d}/uq.xlsx"],
    "uq-init": ["uq", "--init", "-o", "{d}/U.toml"],
    "vehicle-new": ["vehicle", "new", "--mass", "1300", "--track", "1.45", "--wheelbase", "2.55", "--body", "coupe",
                    "-o", "{d}/new.toml"],
    "report": ["report", "--set", "t_end=0.2", "--no-animation", "-o", "{d}/r.html"],
    "animate": ["animate", "--set", "t_end=0.05", "--fps", "10", "--slowmo", "1", "--dpi", "20", "-o", "{d}/a.gif"],
}


def _inputs(folder: Path):
    """What the commands read, made beside (not among) what they write."""
    folder.mkdir()
    (folder / "U.toml").write_text(U_TEXT)
    ps = load_params(sets={"t_end": 0.2})
    write_workbook(ps.with_values(t_end=0.05), folder / "edited.xlsx")
    frame = sheetsim.simulate(ps)
    frame[["t", "roll", "pitch"]].to_csv(folder / "test.csv", index=False)


def _files(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*") if p.is_file()}


def named(err: str) -> list[Path]:
    """The files stderr says were written, in its order (each line one file)."""
    return [Path(m.group(1)) for line in err.splitlines() if (m := WROTE.fullmatch(line))]


@pytest.mark.parametrize("command", WRITERS)
def test_every_file_a_command_writes_is_named_once_on_stderr(command, tmp_path, capsys):
    _inputs(tmp_path / "in")
    before = _files(tmp_path)
    args = [a.replace("{d}", str(tmp_path)) for a in WRITERS[command]]
    assert main(args) == 0, capsys.readouterr().err
    out, err = capsys.readouterr()
    written = _files(tmp_path) - before
    says = named(err)
    assert written, "the command wrote nothing"
    assert sorted(says) == sorted(set(says)), f"a file named twice:\n{err}"
    assert set(says) == written, f"wrote {sorted(written)}, named {says}:\n{err}"
    assert "wrote" not in out                     # stdout is the answer (JSON stays JSON)


def test_uq_names_its_three_files(tmp_path, capsys):
    _inputs(tmp_path / "in")
    args = [a.replace("{d}", str(tmp_path)) for a in WRITERS["uq"]]
    assert main(args) == 0
    says = named(capsys.readouterr().err)
    assert [p.name for p in says[:3]] == ["res.csv", "res.bands.csv", "res.meta.json"]


@pytest.mark.parametrize("args", [["templates"], ["params", "--vehicle", "suv"], ["run", "--set", "t_end=0.2"]])
def test_a_command_that_writes_nothing_names_nothing(args, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 0
    assert "wrote" not in capsys.readouterr().err and not _files(tmp_path)


def test_version_prints_the_release_and_exits_0():
    proc = subprocess.run([console_script(), "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == f"sheetsim {__version__}" and proc.stderr == ""


def test_a_study_on_an_empty_cache_says_it_compiles_once(tmp_path):
    # 128 samples of 1.5 s runs, and bands of 128: the study's batch kernel and the bands'
    # recording kernel each pay for compiling (128 Python runs take ~23 s, a compile 1.5-6 s),
    # so an empty cache compiles two loops
    (tmp_path / "U.toml").write_text(U_TEXT)
    env = {k: v for k, v in os.environ.items() if k not in ("SHEETSIM_ENGINE", "SHEETSIM_CACHE")}
    env["SHEETSIM_CACHE"] = str(tmp_path / "cache")
    proc = subprocess.run([console_script(), "uq", "--uncertain", str(tmp_path / "U.toml"), "--samples", "128",
                           "--band-samples", "128", "--workers", "1"], capture_output=True, text=True, env=env,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert len(list((tmp_path / "cache").glob("*.o"))) == 2          # two loops compiled ...
    notices = [line for line in proc.stderr.splitlines() if "compiling" in line]
    assert len(notices) == 1, proc.stderr                             # ... one notice


def test_run_csv_numbers_are_the_shortest_text_that_reads_back_exactly(tmp_path, capsys):
    ps = load_params(sets={"t_end": 0.2, "ramp_side": "right"})
    want = sheetsim.simulate(ps)
    x = want.select_dtypes("number").to_numpy(dtype=float)
    assert ((x == 0) & np.signbit(x)).any()                           # the run has -0.0 to write
    path = tmp_path / "r.csv"
    assert main(["run", "--set", "t_end=0.2", "--set", "ramp_side=right", "--csv", str(path)]) == 0
    text = path.read_text()
    fields = [f for line in text.splitlines()[1:] for f in line.split(",")]
    assert "-0" not in fields and "0.52" in fields and "0.52000000000000002" not in text
    numbers = [f for f in fields if f not in ("", "inf", "-inf", "nan")]
    assert all(number_text(float(f)) == f for f in numbers)          # none longer than it needs
    got = pd.read_csv(path)
    assert list(got.columns) == list(want.columns)
    assert (got.to_numpy(dtype=float) == want.to_numpy(dtype=float)).all()


@pytest.mark.parametrize("value, text", [(0.52, "0.52"), (-0.0, "0"), (0.0, "0"), (3.0, "3"), (-2.5, "-2.5"),
                                         (1 / 3, "0.3333333333333333"), (1e300, "1e+300"), (1e16, "1e+16"),
                                         (float("inf"), "inf"), (-float("inf"), "-inf")])
def test_number_text(value, text):
    assert number_text(value) == text and float(text) == value


def test_study_csv_files_read_back_exactly(tmp_path, capsys):
    path = tmp_path / "s.csv"
    assert main(["sweep", "speed_kmh=60:70:3", "--set", "t_end=0.2", "--csv", str(path)]) == 0
    text = path.read_text()
    fields = [f for line in text.splitlines()[1:] for f in line.split(",")]
    assert "-0" not in fields
    assert all(number_text(float(f)) == f for f in fields if re.fullmatch(r"-?[0-9.e+-]+", f))


ESTIMATE = re.compile(r"\bestimat", re.IGNORECASE)
NONE_ESTIMATED = re.compile(r"no tuning|no estimates?\b|nothing estimated|all measured", re.IGNORECASE)


@pytest.mark.parametrize("vehicle", available("vehicles"))
def test_a_template_with_an_estimate_never_says_it_has_none(vehicle):
    description = available("vehicles")[vehicle]
    ps = load_params(vehicle)
    estimated = sorted(name for name, note in ps.notes.items() if ESTIMATE.search(note or ""))
    if estimated:
        assert not NONE_ESTIMATED.search(description), (vehicle, description, estimated)
        assert ESTIMATE.search(description), f"{vehicle}: {description!r} hides the estimates of {estimated}"


def test_run_of_a_file_or_workbook_says_what_differs_from_its_template(tmp_path):
    """run --params FILE and run EDITED.xlsx list the values that differ from the template
    (issue 33 A3), on stderr, and in JSON."""
    exe = console_script()
    toml = tmp_path / "mine.toml"
    toml.write_text(subprocess.run([exe, "params", "--toml", "--set", "mass=1450", "--set", "c_t_f=9000"],
                                   capture_output=True, text=True, check=True).stdout)
    run = subprocess.run([exe, "run", "--params", str(toml), "--no-budget"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    line = next(x for x in run.stderr.splitlines() if "differs from" in x)
    assert line.startswith(f"sheetsim: {toml} differs from the convertible template on adac in 2: ")
    assert "mass 1450 kg (template 1300)" in line and "c_t_f 9000 N s/m (template " in line, line
    out = json.loads(subprocess.run([exe, "run", "--params", str(toml), "--json", "--no-budget"],
                                    capture_output=True, text=True, check=True).stdout)
    assert {c["name"] for c in out["differs_from_template"]} == {"mass", "c_t_f"}
    book = tmp_path / "b.xlsx"
    subprocess.run([exe, "workbook", "--set", "t_end=0.3", "--no-budget", "-o", str(book)], check=True,
                   capture_output=True)
    run = subprocess.run([exe, "run", str(book), "--no-budget"], capture_output=True, text=True)
    assert run.returncode == 0 and "differs from the convertible template on adac in 1: t_end 0.3 s (template 1.5)" \
        in run.stderr, run.stderr
    plain = subprocess.run([exe, "run", "--no-budget"], capture_output=True, text=True)
    assert "differs from" not in plain.stderr                 # a template run is the template


def _pandas_table_text(table) -> str:
    """The writer before it was made fast: pandas calling number_text once a value."""
    import io

    out = io.StringIO()
    table.to_csv(out, index=False, float_format=number_text)
    return out.getvalue()


@pytest.mark.parametrize("arrow", [True, False])
def test_write_table_is_pandas_text_to_the_byte_and_reads_back_exactly(tmp_path, monkeypatch, arrow):
    from sheetsim import csvtext
    from sheetsim.outputs import write_table

    assert csvtext.HAS_ARROW, "pyarrow is a test dependency (pyproject's test extra)"
    monkeypatch.setattr(csvtext, "HAS_ARROW", arrow)

    rng = np.random.default_rng(7)
    bits = rng.integers(0, 2 ** 63, 20000, dtype=np.uint64) * np.uint64(2) + rng.integers(0, 2, 20000, dtype=np.uint64)
    special = [-0.0, 0.0, 1e-300, -1e-300, 5e-324, -5e-324, 2.2250738585072014e-308, 2.225073858507201e-308,
               1e16, 9999999999999998.0, -9999999999999998.0, 1e15, 0.52, 1 / 3, 1e300, -1e300, 123.0, -5.0,
               float("inf"), -float("inf"), float("nan"), 2.0 ** 53, 2.0 ** 53 + 2, 1.7976931348623157e308]
    x = np.concatenate([bits.view(np.float64), rng.normal(0, 1e3, 5000), np.round(rng.normal(0, 1e4, 5000)),
                        np.array(special * 10)])
    rng.shuffle(x)
    n = x.size
    with np.errstate(over="ignore", invalid="ignore"):
        f32 = x.astype(np.float32)
    table = pd.DataFrame({"sample": np.arange(n), "refused": (x > 1e200).astype(np.int64),
                          "refused_reason": np.where(x > 1e200, 'too "big", really\nno', ""), "x": x,
                          "f32": f32, "ok": x > 0, "mixed": [1.5, "s", None, 3] * (n // 4)})
    path = write_table(tmp_path / "t.csv", table)
    assert path.read_text() == _pandas_table_text(table)
    back = pd.read_csv(path, keep_default_na=False, na_values=[""])["x"].to_numpy(dtype=float)
    same = (back == x) | (np.isnan(back) & np.isnan(x))
    assert same.all() and ((np.signbit(back) == np.signbit(x)) | (x == 0) | np.isnan(x)).all()   # -0.0 is written 0
    for one in (pd.DataFrame({"z": [np.nan, 1.0]}), pd.DataFrame({"z": ["", "a"]}), pd.DataFrame({"a": []}),
                pd.DataFrame({"d": pd.to_datetime(["2020-01-01"]), "v": [0.1]})):     # the last by pandas
        assert write_table(tmp_path / "o.csv", one).read_text() == _pandas_table_text(one)


@pytest.mark.parametrize("arrow", [True, False])
def test_write_array_is_write_tables_text_of_its_frame_to_the_byte(tmp_path, monkeypatch, arrow):
    # `run --csv` writes a run's rows from their array, without pandas: the bytes the
    # DataFrame of the same array gets (pyarrow's digits, and repr's, where it is not used)
    from sheetsim import csvtext
    from sheetsim.outputs import write_array, write_table

    monkeypatch.setattr(csvtext, "HAS_ARROW", arrow)
    monkeypatch.setattr(csvtext, "ARROW_WITH_PANDAS_FROM", csvtext.ARROW_FROM)      # pandas is loaded here anyway
    rng = np.random.default_rng(11)
    x = rng.integers(0, 2 ** 63, 30000, dtype=np.uint64).view(np.float64).reshape(-1, 3)
    x[:5] = [[-0.0, 0.0, np.nan], [1e16, 1e-5, 5e-324], [np.inf, -np.inf, 0.52], [123.0, -5.0, 1 / 3],
             [2.0 ** 53 + 2, 1e15, 1.7976931348623157e308]]
    names = ["t", "a,b", 'say "x"']
    for values in (x, x[:3], x[:0], x[:4, :1]):
        frame = pd.DataFrame(values, columns=names[:values.shape[1]])
        assert (write_array(tmp_path / "a.csv", values, frame.columns).read_bytes()
                == write_table(tmp_path / "t.csv", frame).read_bytes())
