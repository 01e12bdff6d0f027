#!/usr/bin/env bash
# Set up everything the tests need (LibreOffice, Chromium, Gnumeric and pdftotext headless included) and run them all.
set -euo pipefail
cd "$(dirname "$0")/.."
sh scripts/install-libreoffice.sh
sh scripts/install-chromium.sh
sh scripts/install-gnumeric.sh
sh scripts/install-poppler.sh
bash scripts/setup.sh test
.venv/bin/python -m pytest "$@"
