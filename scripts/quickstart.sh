#!/usr/bin/env bash
# The main job on a fresh clone: set up, write the convertible's live-formula workbook,
# print its summary.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
.venv/bin/sheetsim workbook --vehicle convertible -o out/convertible.xlsx --force
.venv/bin/sheetsim run --vehicle convertible
