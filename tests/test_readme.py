"""The README runs as written: every `sheetsim` line of its code blocks (and the example
script it starts with), in order, from a fresh copy of the repository's tracked example
files, through the project's console script; each must exit 0.  Left out are only the lines
the README marks "(needs ...)": a Dask scheduler or an optional extra.  The example files
the README's first step makes are then checked against what they were made from."""
from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pandas as pd
from helpers import console_script

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
LEFT_OUT = re.compile(r"#.*\(needs [^)]*\)")
MADE = ("corkscrew_test.zip", "corkscrew_channels.csv", "corkscrew_test.csv", "edited.xlsx")


def readme_lines(text: str) -> list[str]:
    """The command lines of the README's fenced code blocks, in order: `sheetsim ...` and
    `python examples/...` (the second line of a two-line step is a comment)."""
    lines = []
    for block in re.findall(r"^```[a-z]*\n(.*?)^```", text, re.S | re.M):
        for line in block.splitlines():
            line = line.strip()
            if line.startswith(("sheetsim ", "python examples/")):
                lines.append(line)
    return lines


def test_readme_lines_are_found_and_only_marked_ones_left_out():
    lines = readme_lines(README.read_text(encoding="utf-8"))
    left_out = [line for line in lines if LEFT_OUT.search(line)]
    assert len(lines) > 40
    assert [re.search(r"\(needs ([^)]*)\)", line).group(1) for line in left_out] == \
        ["a Dask scheduler", "sheetsim[pdf]", "sheetsim[mp4]"]
    # every output a line writes is its own: nothing is refused for existing
    outputs = [m.group(1) for line in lines if not LEFT_OUT.search(line)
               for m in re.finditer(r"(?:-o|--plot|--workbook|--csv|>)\s+(\S+)", line.split("#")[0])]
    assert len(outputs) == len(set(outputs)), sorted(o for o in outputs if outputs.count(o) > 1)


def _fresh_copy(dest: Path) -> None:
    """The tracked example files, as a fresh clone has them (nothing made, nothing left over)."""
    tracked = subprocess.run(["git", "ls-files", "examples"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.split()
    assert tracked, "git ls-files found no example files"
    for name in tracked:
        (dest / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, dest / name)
    assert not any((dest / "examples" / m).exists() for m in MADE)       # made by the README, never committed


def _run(line: str, cwd: Path) -> tuple[int, str, float]:
    words = shlex.split(line, comments=True)
    target = None
    if ">" in words:                                   # `sheetsim params --toml > mine.toml`
        k = words.index(">")
        words, target = words[:k], words[k + 1]
    exe = [console_script()] if words[0] == "sheetsim" else [sys.executable]
    start = time.perf_counter()
    proc = subprocess.run(exe + words[1:], cwd=cwd, capture_output=True, text=True, timeout=900)
    if target is not None:
        (cwd / target).write_text(proc.stdout, encoding="utf-8")
    return proc.returncode, proc.stderr[-2000:], time.perf_counter() - start


def test_every_readme_line_runs_in_order_from_a_fresh_copy(tmp_path):
    _fresh_copy(tmp_path)
    timings = []
    for line in readme_lines(README.read_text(encoding="utf-8")):
        if LEFT_OUT.search(line):
            continue
        code, err, seconds = _run(line, tmp_path)
        timings.append((seconds, line[:90]))
        assert code == 0, f"README line exits {code}: {line}\n{err}"
    print("\n".join(f"{s:6.1f} s  {line}" for s, line in timings))
    made = tmp_path / "examples"
    # the zip holds the folder's files byte for byte
    with zipfile.ZipFile(made / "corkscrew_test.zip") as z:
        for name in z.namelist():
            assert z.read(name) == (made / name).read_bytes(), name
        assert len(z.namelist()) == len([p for p in (made / "corkscrew_test").rglob("*") if p.is_file()])
    # the CSVs carry the test's channels: the code CSV every fifth 10 kHz sample, the column CSV t from 0
    codes = pd.read_csv(made / "corkscrew_channels.csv", skiprows=[1])
    assert codes["t"].iloc[0] == -0.1 and abs(codes["t"].diff().iloc[1] - 5e-4) < 1e-9
    # ... and says the class it is filtered at, so that tune filters the model alike
    assert (made / "corkscrew_test.csv").read_text(encoding="utf-8").startswith("# cfc = 60\n")
    columns = pd.read_csv(made / "corkscrew_test.csv", comment="#")
    assert columns["t"].iloc[0] == 0.0 and {"roll_rate_deg", "pitch_rate_deg", "az_g"} <= set(columns)
    # the edited workbook carries the analyst's mass, and the worked path's tuning comes back to
    # the example's truth within its 95 % intervals, as the README says
    from sheetsim.workbook.reader import read_workbook

    assert read_workbook(made / "edited.xlsx").params["mass"] == 1450.0
    tuned = (tmp_path / "tuned.toml").read_text(encoding="utf-8")
    for name, truth in (("c_t_f", 10400.0), ("k_t_f", 1.5e6), ("k_t_r", 3.25e5)):
        low, high = map(float, re.search(rf"{name} = .*?95 % interval \[([-\d.e+]+), ([-\d.e+]+)\]", tuned).groups())
        assert low <= truth <= high, (name, low, high)
    # the hand-on report is the tuned mid-size car's: its headline numbers as `run` gives them,
    # and the prediction's spread over the README's 64 samples
    import json

    from sheetsim.model.labels import fmt

    run = subprocess.run([console_script(), "run", "--params", "tuned.toml", "--vehicle", "midsize", "--json"],
                         cwd=tmp_path, capture_output=True, text=True, check=True)
    summary = json.loads(run.stdout)
    html = (tmp_path / "midsize.html").read_text(encoding="utf-8")
    for key, unit in (("roll_at_contact_deg", "deg"), ("pitch_at_contact_deg", "deg"), ("roll_at_exit_deg", "deg")):
        assert f">{fmt(summary[key], unit, with_unit=False)}<" in html, key
    assert "midsize" in html and 'data-key="uq_samples" data-value="64"' in html


def _block_after(text: str, heading: str) -> list[str]:
    """The lines of the first code block under a heading, comments and continuations kept out."""
    section = text.split(heading, 1)[1]
    block = re.search(r"^```[a-z]*\n(.*?)^```", section, re.S | re.M).group(1)
    return [line.split(" #")[0].strip() for line in block.splitlines()
            if line.strip() and not line.strip().startswith("#")]


def _fresh_shell_env(home: Path) -> dict:
    """A new login's environment: no virtual environment active, none of this one's bin
    folders on PATH (the registries' pip settings kept: this machine's, not the project's)."""
    keep = {k: v for k, v in os.environ.items() if k.startswith(("PIP_", "LANG", "LC_", "TZ", "SHEETSIM_CACHE"))}
    path = [p for p in os.environ["PATH"].split(os.pathsep)
            if p and not (Path(p) / "activate").exists() and Path(p) != Path(sys.executable).parent]
    return keep | {"HOME": str(home), "PATH": os.pathsep.join(path), "SHELL": "/bin/bash"}


def test_quick_start_then_the_worked_path_in_a_fresh_shell(tmp_path):
    """As a newcomer does it: a copy of the repository, a new shell with no sheetsim on PATH,
    the Quick start's lines and then the worked path's, exactly as the README gives them, in
    one shell; then the README's numbers against what the commands printed."""
    text = README.read_text(encoding="utf-8")
    repo, home = tmp_path / "sheetsim", tmp_path / "home"
    home.mkdir()
    for name in subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split():
        if (ROOT / name).is_file():
            (repo / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, repo / name)
    quick, worked = _block_after(text, "## Quick start"), _block_after(text, "## A worked path")
    assert quick[0] == "bash scripts/quickstart.sh" and any("activate" in line for line in quick)
    env = _fresh_shell_env(home)
    none = subprocess.run(["bash", "-c", "command -v sheetsim || echo none"], env=env, capture_output=True, text=True)
    assert none.stdout.strip() == "none", none.stdout          # the shell starts without it
    logs = tmp_path / "logs"
    logs.mkdir()
    script = ["set -euo pipefail"] + quick + ['test "$(command -v sheetsim)" = "$PWD/.venv/bin/sheetsim"']
    script += [f"{line} > {logs}/{k}.out 2> {logs}/{k}.err" for k, line in enumerate(worked)]
    proc = subprocess.run(["bash", "-c", "\n".join(script)], cwd=repo, env=env, capture_output=True, text=True,
                          timeout=3000)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    outputs = [(logs / f"{k}.out").read_text() + (logs / f"{k}.err").read_text() for k in range(len(worked))]
    # the prose keeps the numbers the commands print: step 2's roll rate RMS error
    compare = next(k for k, line in enumerate(worked) if line.startswith("sheetsim run --test-data"))
    said = re.search(r"roll rate is (?:about )?([\d.]+) deg/s RMS", text).group(1)
    printed = re.search(r"test roll_rate_deg\s+RMS error ([\d.]+) deg/s", outputs[compare]).group(1)
    assert abs(float(said) - float(printed)) <= 0.5 * 10 ** -(len(said.split(".")[1]) if "." in said else 0) + 1e-12, \
        (said, printed)
    # step 3: each unknown's 95 % interval holds the truth the README names
    truth = re.search(r"\(the truth: ([^)]*)\)", text).group(1)
    tuned = (repo / "tuned.toml").read_text(encoding="utf-8")
    for name, value in re.findall(r"(\w+) ([\d.e+]+)", truth):
        low, high = map(float, re.search(rf"{name} = .*?95 % interval \[([-\d.e+]+), ([-\d.e+]+)\]", tuned).groups())
        assert low <= float(value) <= high, (name, low, high)
