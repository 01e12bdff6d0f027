"""SIGTERM, SIGHUP and Ctrl-C (issue 36): handled from the console script's first import,
each ends in one line (130, or 143 for SIGTERM) with nothing left behind: no temporary,
no partial output, no LibreOffice and no profile folder."""
from __future__ import annotations

import os
import signal
import time

import pytest

from faults import imports_started, one_line, processes_with, sheetsim, start, wait_for
from sheetsim.outputs import leftovers
from sheetsim.recalc import libreoffice_available
from sheetsim import signals

CODES = {signal.SIGINT: 130, signal.SIGHUP: 130, signal.SIGTERM: 143}


def _stop(proc, sig):
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_while_the_libraries_import_is_one_line(tmp_path, sig):
    proc = start("run", cwd=tmp_path)
    wait_for(lambda: imports_started(proc.pid) or proc.poll() is not None, step=0.002)
    code, err = _stop(proc, sig)
    assert code == CODES[sig]
    assert one_line(err) in ("sheetsim: interrupted", "sheetsim: interrupted (SIGHUP)", "sheetsim: terminated (SIGTERM)")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_signal_while_the_workbook_is_written_leaves_nothing(tmp_path, sig):
    out = tmp_path / "w.xlsx"
    proc = start("workbook", "-o", out, cwd=tmp_path)   # the whole run: seconds of writing
    wait_for(lambda: leftovers(out) or proc.poll() is not None, step=0.005)
    time.sleep(0.05)
    code, err = _stop(proc, sig)
    assert code == CODES[sig], err
    assert one_line(err) == f"sheetsim: {signals.message(sig)}"
    assert list(tmp_path.iterdir()) == []


def test_an_ignored_hangup_stays_ignored(tmp_path):
    # nohup's promise: sheetsim started with SIGHUP ignored runs on through a hang-up
    proc = start("run", "--set", "t_end=0.3", "--csv", tmp_path / "r.csv", cwd=tmp_path,
                 preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN))
    wait_for(lambda: imports_started(proc.pid) or proc.poll() is not None, step=0.002)
    proc.send_signal(signal.SIGHUP)
    proc.communicate(timeout=300)
    assert proc.returncode == 0 and (tmp_path / "r.csv").is_file()


def test_main_in_process_puts_the_handlers_back():
    from sheetsim.cli import main

    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)}
    assert main(["templates"]) == 0
    assert {s: signal.getsignal(s) for s in before} == before


@pytest.fixture(scope="module")
def book(tmp_path_factory, convertible):
    from sheetsim.workbook import write_workbook

    return write_workbook(convertible.with_values(t_end=0.3), tmp_path_factory.mktemp("lo") / "book.xlsx")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGKILL])
def test_verify_stopped_leaves_no_libreoffice_and_no_profile(tmp_path, book, sig):
    assert libreoffice_available(), "LibreOffice is part of the test setup (scripts/setup.sh test)"
    temp = tmp_path / "tmp"
    temp.mkdir()
    env = {**os.environ, "TMPDIR": str(temp)}
    proc = start("verify", book, cwd=tmp_path, env=env)
    wait_for(lambda: processes_with(f"{temp}/sheetsim-lo-") and any("soffice" in c for c in
                                                                   processes_with(str(temp))), seconds=120)
    time.sleep(1.0)                                     # LibreOffice loading the workbook
    code, err = _stop(proc, sig)
    if sig == signal.SIGKILL:
        assert code == -signal.SIGKILL                  # no handler runs: the worker cleans up alone
    else:
        assert code == CODES[sig]
        assert one_line(err) == f"sheetsim: {signals.message(sig)}"
    wait_for(lambda: not processes_with(str(temp)) and not list(temp.iterdir()), seconds=10, step=0.2)


def test_a_study_terminated_keeps_its_chunks_and_resumes_bit_for_bit(tmp_path):
    uncertain = tmp_path / "U.toml"
    assert sheetsim("uq", "--init", "-o", uncertain)[0] == 0
    study = ("uq", "--set", "t_end=0.5", "--uncertain", uncertain, "--samples", "4096", "--workers", "1")
    whole = tmp_path / "whole" / "r.csv"
    whole.parent.mkdir()
    assert sheetsim(*study, "-o", whole)[0] == 0
    out = tmp_path / "r.csv"
    proc = start(*study, "-o", out, cwd=tmp_path)
    wait_for(lambda: list(tmp_path.glob("r.csv.parts/chunk_*.npz")) or proc.poll() is not None, seconds=120)
    code, err = _stop(proc, signal.SIGTERM)
    assert code == 143, err
    line = one_line(err)
    assert line.startswith("sheetsim: terminated (SIGTERM); ") and "chunks kept in" in line and "--resume" in line
    assert not list(tmp_path.glob(".*.tmp")) and not list(tmp_path.glob("r.csv.parts/.*.tmp"))
    assert not list(tmp_path.glob(".*.lock"))
    code, _, err = sheetsim(*study, "-o", out, "--resume", cwd=tmp_path)
    assert code == 0, err
    assert out.read_bytes() == whole.read_bytes()


@pytest.fixture(scope="module")
def edited(tmp_path_factory, convertible):
    from sheetsim.workbook import write_workbook

    return write_workbook(convertible, tmp_path_factory.mktemp("regen") / "edited.xlsx")


@pytest.mark.parametrize("delay", [0.5, 1.2, 2.0, 3.0])
@pytest.mark.parametrize("command", ["workbook", "regen"])
def test_a_signal_at_any_moment_leaves_the_whole_file_or_nothing(tmp_path, edited, command, delay):
    import zipfile

    out = tmp_path / "w.xlsx"
    args = ("workbook", "-o", out) if command == "workbook" else ("regen", edited, "-o", out)
    proc = start(*args, cwd=tmp_path)
    time.sleep(delay)
    code, err = _stop(proc, signal.SIGTERM)
    assert code in (0, 143), err
    if code == 143 and one_line(err) == "sheetsim: terminated (SIGTERM)":
        assert list(tmp_path.iterdir()) == []
    elif code == 143:                                   # in place just before: whole, and the line says so
        assert one_line(err) == f"sheetsim: terminated (SIGTERM); {out} written whole before it"
        assert [p.name for p in tmp_path.iterdir()] == ["w.xlsx"] and zipfile.ZipFile(out).testzip() is None
    else:                                               # it ended first: the whole file, nothing else
        assert [p.name for p in tmp_path.iterdir()] == ["w.xlsx"] and zipfile.ZipFile(out).testzip() is None


def test_a_signal_as_the_file_is_put_in_place_names_it_whole(tmp_path, monkeypatch, capsys):
    # the signal arrives the instant the file is linked into place: held until it is noted
    import zipfile
    from sheetsim import outputs
    from sheetsim.cli import main

    link = os.link

    def link_then_signal(src, dst):
        link(src, dst)
        os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(outputs.os, "link", link_then_signal)
    out = tmp_path / "w.xlsx"
    assert main(["workbook", "--set", "t_end=0.2", "-o", str(out)]) == 143
    assert capsys.readouterr().err.strip().splitlines()[-1] == \
        f"sheetsim: terminated (SIGTERM); {out} written whole before it"
    assert [p.name for p in tmp_path.iterdir()] == ["w.xlsx"] and zipfile.ZipFile(out).testzip() is None


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_a_study_s_workers_end_with_it(tmp_path, sig):
    uncertain = tmp_path / "U.toml"
    assert sheetsim("uq", "--init", "-o", uncertain)[0] == 0
    out = tmp_path / "r.csv"
    proc = start("uq", "--set", "t_end=2", "--uncertain", uncertain, "--samples", "16384", "--workers", "2",
                 "-o", out, cwd=tmp_path)
    wait_for(lambda: len(processes_with(str(out))) >= 2 or proc.poll() is not None, seconds=120)
    assert proc.poll() is None, "the study ended before its workers were seen: make it longer"
    code, _ = _stop(proc, sig)
    assert code == (143 if sig == signal.SIGTERM else -signal.SIGKILL)
    wait_for(lambda: not processes_with(str(out)), seconds=10, step=0.2)
    assert not list(tmp_path.glob(".*.lock")) or sig == signal.SIGKILL     # SIGKILL: left, but unlocked
