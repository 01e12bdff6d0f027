"""The start-up stays light (issue 35): ``import sheetsim``, ``--version``, ``--help`` and every
command's argument parsing load none of the heavy libraries, and a single ``sheetsim run``
(text or JSON, with or without its timestep parts) runs on numpy arrays, without pandas.
Each case is a process of its own, as a user starts it: what it imports is read from the
interpreter's own import log (PYTHONPROFILEIMPORTTIME), nothing injected into it."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from sheetsim.cli import COMMANDS, build_parser

from helpers import console_script

# none of these at start-up or while any command's options are parsed
HEAVY = ("pandas", "pyarrow", "matplotlib", "scipy", "SALib", "openpyxl", "xlsxwriter", "jinja2", "dask", "llvmlite",
         "numba", "nptdms", "asammdf", "tqdm")
# nor these in a single run (it may load llvmlite: the compiled loop, when it is cached)
NOT_IN_A_RUN = ("pandas", "pyarrow", "matplotlib", "scipy", "SALib", "openpyxl", "xlsxwriter", "jinja2", "dask")


def imported(argv) -> tuple[set[str], str]:
    """(the top-level packages ``argv`` imported, its stdout); it must succeed."""
    env = dict(os.environ, PYTHONPROFILEIMPORTTIME="1")
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    names = {line.rsplit("|", 1)[1].strip().split(".")[0] for line in done.stderr.splitlines()
             if line.startswith("import time:") and line.count("|") == 2}
    assert names                                                         # the log was read
    return names, done.stdout


def test_the_import_log_sees_a_heavy_library():
    names, _ = imported([sys.executable, "-c", "import pandas"])
    assert "pandas" in names and "numpy" in names


@pytest.mark.parametrize("argv", [[sys.executable, "-c", "import sheetsim"], ["--version"], ["--help"]],
                         ids=["import sheetsim", "--version", "--help"])
def test_import_version_and_help_load_no_heavy_library(argv):
    names, _ = imported(argv if argv[0] == sys.executable else [console_script(), *argv])
    assert sorted(names & set(HEAVY)) == []


def test_every_commands_arguments_parse_without_a_heavy_library():
    code = ("import sys; from sheetsim.cli import build_parser; p = build_parser(); "
            "import numpy; print(len(p._subparsers._group_actions[0].choices))")
    names, out = imported([sys.executable, "-c", code])
    assert int(out) == len(COMMANDS)
    assert sorted(names & set(HEAVY)) == []


@pytest.mark.parametrize("args", [["run", "--json"], ["run", "--json", "--no-budget"], ["run"],
                                  ["run", "--no-budget", "--vehicle", "suv", "--set", "friction_on=1"]])
def test_a_run_needs_no_pandas(args):
    names, out = imported([console_script(), *args])
    assert sorted(names & set(NOT_IN_A_RUN)) == []
    if "--json" in args:
        summary = json.loads(out)
        assert summary["roll_at_contact_deg"] > 90 and ("timestep" in summary) == ("--no-budget" not in args)
    else:
        assert "roll at contact" in out


def test_each_command_parses_alone_as_in_the_whole_command_line():
    # the parser built for one command (its module alone imported) has that command's
    # options as the parser of every command has them; every command is listed in both
    def options(parser, name):
        sub = parser._subparsers._group_actions[0].choices[name]
        return [(a.dest, tuple(a.option_strings), a.default, a.help) for a in sub._actions]

    whole = build_parser()
    assert list(whole._subparsers._group_actions[0].choices) == list(COMMANDS)
    for name in COMMANDS:
        alone = build_parser([name])
        assert list(alone._subparsers._group_actions[0].choices) == list(COMMANDS)
        assert options(alone, name) == options(whole, name), name
        assert len(options(alone, name)) > 1 or name == "templates"
        others = [n for n in COMMANDS if n != name]
        assert all(len(options(alone, n)) == 1 for n in others)          # only -h: not built


def test_uq_runs_its_first_chunk_without_pandas(tmp_path):
    # what a study needs before its first runs (the distributions and the Sobol design, the
    # kernel), and neither scipy.stats (0.8-1 s to import; scipy's own bits without it,
    # test_sobol_points) nor pandas: its tables are made after its last chunk
    (tmp_path / "u.toml").write_text("[uncertain]\nmass = { pct = 5 }\nI_pitch = { pct = 15 }\n")
    code = ("import sys\n"
            "import sheetsim.studies.executors as ex, sheetsim.studies.uq as uq\n"
            "from sheetsim.cli import main\n"
            "seen = []\n"
            "def first(fn):\n"
            "    def f(*a, **k):\n"
            "        seen.append(sorted(m for m in ('pandas', 'pyarrow', 'matplotlib', 'scipy.stats') if m in sys.modules))\n"
            "        return fn(*a, **k)\n"
            "    return f\n"
            "ex._chunk_task, uq.kernel_series = first(ex._chunk_task), first(uq.kernel_series)\n"
            "code = main(['uq', '--uncertain', 'u.toml', '--samples', '64', '--workers', '1', '-o', 'r.csv'])\n"
            "print(code, seen[0], 'pandas' in sys.modules, len(seen))\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.split("\n")[-2] == "0 [] True 5"          # the bands' runs, then 4 chunks
    assert (tmp_path / "r.csv").read_text().startswith("sample,refused,refused_reason,mass,I_pitch,")
