#!/usr/bin/env bash
# Set up everything the tests need (LibreOffice headless included) and run them all.
set -euo pipefail
cd "$(dirname "$0")/.."
sh scripts/install-libreoffice.sh
bash scripts/setup.sh test
.venv/bin/python -m pytest "$@"
