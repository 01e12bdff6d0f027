"""Make the example files the README uses, from the shipped example test (corkscrew_test/):

    python examples/make_examples.py            # refuses to overwrite
    python examples/make_examples.py --force    # the same bytes again

- corkscrew_test.zip: the test folder as a lab mails it (fixed time stamps: the same bytes
  every run);
- corkscrew_channels.csv: the same channels as a CSV whose columns are channel codes, in
  test time, at 2 kHz (every fifth sample);
- corkscrew_test.csv: a CSV test of Simulation columns on the model's time base (t = 0 at the
  ramp toe), as `sheetsim.load_test` reads the test with --cfc 60 --t0 0.0523, its first line
  `# cfc = 60` saying so (a comparison then filters the model's outputs alike);
- edited.xlsx: the convertible's workbook (0.5 s) as an analyst hands it back: the mass typed
  over in its yellow Parameters cell (1412 -> 1450 kg) and saved.  The cell is edited in the
  file's XML, as a spreadsheet saves it, so every formula, chart and note stays as it was.

None of these is committed (they are made from files that are): run this first.
corkscrew_map.toml, the mapping file, is a file of its own, written by hand.
"""
from __future__ import annotations

import argparse
import csv
import io
import re
import sys
import zipfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))            # run from a checkout without installing

import sheetsim  # noqa: E402
from sheetsim.lab import read_test  # noqa: E402
from sheetsim.outputs import atomic_write, check_output  # noqa: E402
from sheetsim.params import load_params  # noqa: E402

TEST = HERE / "corkscrew_test"
ZIP_TIME = (2024, 6, 11, 12, 0, 0)
EDIT = ("mass", 1450.0)                         # the analyst's edit
EDITED_T_END = 0.5                              # s: past the ramp, a short workbook to read back
COLUMNS_CFC = 60                                # the class corkscrew_test.csv is filtered at


def make_zip(out: Path, force: bool) -> Path:
    check_output(out, force, (".zip",))

    def write(tmp):
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            for path in sorted(TEST.rglob("*")):
                if path.is_file():
                    info = zipfile.ZipInfo(f"{TEST.name}/{path.relative_to(TEST).as_posix()}", ZIP_TIME)
                    info.compress_type, info.external_attr = zipfile.ZIP_DEFLATED, 0o644 << 16
                    z.writestr(info, path.read_bytes())
    return atomic_write(out, write)


def make_channels_csv(out: Path, force: bool, every: int = 5) -> Path:
    check_output(out, force, (".csv",))
    test = read_test(TEST)
    chans = [c for c in test.channels if c.status == "ok" and c.values is not None]
    n = min(len(c.values) for c in chans)
    t = chans[0].t_first + chans[0].dt * (every * np.arange((n + every - 1) // every))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["t"] + [c.code for c in chans])
    w.writerow(["s"] + [c.unit or "" for c in chans])
    for i, ti in enumerate(t):
        w.writerow([f"{ti:.4f}"] + [f"{c.values[i * every]:.6g}" for c in chans])
    return atomic_write(out, lambda tmp: Path(tmp).write_text(buf.getvalue(), encoding="utf-8"))


def make_columns_csv(out: Path, force: bool) -> Path:
    check_output(out, force, (".csv",))
    frame = sheetsim.load_test(TEST, load_params("convertible"), cfc=COLUMNS_CFC, t0=0.0523)
    frame = frame.dropna()
    # the class it is filtered at, as a header line (docs/lab.md): the model is filtered alike
    text = f"# cfc = {COLUMNS_CFC:g}\n" + frame.to_csv(index=False, float_format="%.6g", lineterminator="\n")
    return atomic_write(out, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def make_edited(out: Path, force: bool) -> Path:
    check_output(out, force, (".xlsx",))
    ps = load_params("convertible").with_values(t_end=EDITED_T_END)
    book = sheetsim.write_workbook(ps, out.with_name(".unedited-" + out.name), force=True)
    try:
        name, value = EDIT
        with zipfile.ZipFile(book) as src:
            names = src.read("xl/workbook.xml").decode()
            ref = re.search(rf'<definedName name="{name}">Parameters!\$([A-Z]+)\$(\d+)</definedName>', names)
            cell = f"{ref.group(1)}{ref.group(2)}"
            parts = {info: src.read(info.filename) for info in src.infolist()}

        def write(tmp):
            with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
                for info, data in parts.items():
                    if info.filename == "xl/worksheets/sheet1.xml":          # Parameters
                        text, hits = re.subn(rf'(<c r="{cell}"[^>]*><v>)[^<]*(</v>)', rf"\g<1>{value:g}\g<2>",
                                             data.decode())
                        assert hits == 1, f"no value cell {cell} for {name}"
                        data = text.encode()
                    dst.writestr(info, data)
        return atomic_write(out, write)
    finally:
        book.unlink()


def make_all(folder: Path = HERE, force: bool = False) -> list[Path]:
    return [make_zip(folder / "corkscrew_test.zip", force),
            make_channels_csv(folder / "corkscrew_channels.csv", force),
            make_columns_csv(folder / "corkscrew_test.csv", force),
            make_edited(folder / "edited.xlsx", force)]


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-o", "--output", type=Path, default=HERE, help=f"folder (default {HERE})")
    ap.add_argument("--force", action="store_true", help="overwrite the files in that folder")
    args = ap.parse_args()
    try:
        for path in make_all(args.output, args.force):
            print(f"wrote {path} ({path.stat().st_size / 1e3:.0f} kB)")
    except sheetsim.SheetsimError as exc:
        sys.exit(f"make_examples: {exc}")
