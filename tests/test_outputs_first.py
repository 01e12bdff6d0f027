"""Every output of a study is checked before its first sample runs (issue 22, item 4):
``uq`` refuses a wrong suffix, parquet without pyarrow, an existing side file and a
figure it cannot write at once, and nothing is written."""
from __future__ import annotations

import importlib.util

import pytest

import sheetsim.studies.executors as executors
from sheetsim.cli import main
from sheetsim.outputs import check_output
from sheetsim.errors import SheetsimError


@pytest.fixture
def uncertain(tmp_path):
    u = tmp_path / "u.toml"
    u.write_text("[uncertain]\nmass = { pct = 5 }\n")
    return u


@pytest.fixture
def no_runs(monkeypatch):
    """Fails the test if any sample runs (the study's modules imported first, so the time
    measured is the command's own)."""
    import sheetsim.studies.uq  # noqa: F401
    def boom(*a, **k):
        raise AssertionError("a sample ran before the outputs were checked")
    monkeypatch.setattr(executors, "_chunk_task", boom)
    monkeypatch.setattr(executors, "_engine_for", boom)


@pytest.mark.parametrize("extra, message", [
    (["-o", "results.txt"], "results.txt: expected a name ending in .csv or .parquet"),
    (["-o", "r.csv", "--plot", "uq.xyz"], "uq.xyz: expected a name ending in .png or .svg or .pdf"),
    (["-o", "r.csv", "--workbook", "w.ods"], "w.ods: expected a name ending in .xlsx"),
    (["-o", "r.csv", "--workbook", "w.xlsx", "--band-samples", "0"], "--workbook needs bands"),
    (["-o", "nowhere/r.csv"], "the folder nowhere does not exist"),
])
def test_uq_refuses_an_output_before_any_sample(extra, message, uncertain, tmp_path, monkeypatch, capsys, no_runs):
    monkeypatch.chdir(tmp_path)
    code = main(["uq", "--uncertain", str(uncertain), "--samples", "4096", "--workers", "1", *extra])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1, err
    # no_runs proves no sample ran (the time it takes is a benchmark's business, not a test's)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["u.toml"]     # no .parts folder, nothing written


def test_an_existing_meta_file_is_refused_first(uncertain, tmp_path, monkeypatch, capsys, no_runs):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "r.meta.json").write_text("{}")
    assert main(["uq", "--uncertain", str(uncertain), "--samples", "8", "-o", "r.csv"]) == 2
    assert "r.meta.json exists; use --force" in capsys.readouterr().err
    assert (tmp_path / "r.meta.json").read_text() == "{}"


def test_parquet_without_pyarrow_is_refused_first(uncertain, tmp_path, monkeypatch, capsys, no_runs):
    monkeypatch.chdir(tmp_path)
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pyarrow" else real(name, *a))
    assert main(["uq", "--uncertain", str(uncertain), "--samples", "8", "-o", "r.parquet"]) == 2
    assert "writing parquet needs pyarrow" in capsys.readouterr().err


def test_check_output_refuses_a_folder_and_an_unwritable_folder(tmp_path, monkeypatch):
    (tmp_path / "d").mkdir()
    with pytest.raises(SheetsimError, match="is a folder; expected a file name"):
        check_output(tmp_path / "d", force=True)
    import os

    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if str(p) == str(tmp_path / "d") else real(p, mode))
    with pytest.raises(SheetsimError, match="cannot write in the folder"):
        check_output(tmp_path / "d" / "x.csv")
