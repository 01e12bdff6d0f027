#!/usr/bin/env bash
# The main job on a fresh clone: set up, write the convertible's live-formula workbook,
# print its summary.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
.venv/bin/sheetsim workbook --vehicle convertible -o out/convertible.xlsx --force
.venv/bin/sheetsim run --vehicle convertible
echo
echo "quickstart: sheetsim is installed in .venv; in this shell and each new one:  source .venv/bin/activate"
echo "            (or call .venv/bin/sheetsim and .venv/bin/python by their paths)"
