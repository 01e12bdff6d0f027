"""The README runs as written: every `sheetsim` line of its code blocks (and the example
script it starts with), in order, from a fresh copy of the repository's tracked example
files, through the project's console script; each must exit 0.  Left out are only the lines
the README marks "(needs ...)": a Dask scheduler or an optional extra.  The example files
the README's first step makes are then checked against what they were made from."""
from __future__ import annotations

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
