"""An edit of dt or t_end in LibreOffice (issue 33 item 4): the sheet keeps its rows, says in
words that they no longer fit, and the reader calls no formula overwritten; ``run`` runs the
edited parameters (as ``run --set`` does) and says the rows were short; ``regen`` resizes."""
from __future__ import annotations

import json

import pytest
from openpyxl import load_workbook

from sheetsim.cli import main
from sheetsim.recalc import save_as
from sheetsim.workbook import write_workbook
from sheetsim.workbook.reader import find_edits, read_workbook



@pytest.fixture(scope="module")
def book(convertible, tmp_path_factory):
    # 0.4 s (401 rows): LibreOffice saves a small workbook in seconds
    return write_workbook(convertible.with_values(t_end=0.4), tmp_path_factory.mktemp("rows") / "book.xlsx")


def _run_json(args, capsys):
    assert main(args) == 0
    out = capsys.readouterr()
    data = json.loads(out.out)
    data.pop("differs_from_template", None)      # what the file differs in: said for a file, not for --set
    return data, out.err


def _rows_cell(path) -> str:
    return next(load_workbook(path, read_only=True, data_only=True)["Summary"].iter_rows(
        min_row=2, max_row=2, values_only=True))[0]


def test_the_rows_cell_says_they_fit_when_written(book):
    assert _rows_cell(book) == "Rows: 401 timesteps, t = 0 to 0.4 s, as dt and t_end ask"


@pytest.mark.parametrize("edit, words", [
    ({"dt": 0.0005}, "Rows short: the 401 rows cover 0.2 s of t_end 0.4 s (dt and t_end ask for 801): run sheetsim regen"),
    ({"t_end": 0.3}, "Too many rows: the 401 rows run to 0.4 s, past t_end 0.3 s (dt and t_end ask for 301): "
                     "run sheetsim regen"),
])
def test_an_edit_of_dt_or_t_end_is_said_and_run_as_edited(book, tmp_path, capsys, edit, words):
    saved = save_as(book, tmp_path / "saved.xlsx", overrides=edit)
    assert _rows_cell(saved).startswith(words)
    edits = find_edits(saved, read_workbook(saved).params)
    assert [e.kind for e in edits] == ["rows"]                   # no formula called overwritten
    (name, value), = edit.items()
    sets = ["--set", f"{name}={value}"] + (["--set", "t_end=0.4"] if name != "t_end" else [])
    from_book, err = _run_json(["run", str(saved), "--json"], capsys)
    from_set, _ = _run_json(["run", "--json"] + sets, capsys)
    assert from_book == from_set
    assert "401 rows" in err and ("fall short of t_end" if name == "dt" else "run past t_end") in err
    assert main(["regen", str(saved), "-o", str(tmp_path / "fresh.xlsx")]) == 0
    out = capsys.readouterr().out
    assert "resized the Simulation sheet" in out and "restored" not in out
    fresh = tmp_path / "fresh.xlsx"
    assert find_edits(fresh, read_workbook(fresh).params) == []
    assert _rows_cell(fresh).startswith("Rows: ")
