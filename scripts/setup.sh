#!/usr/bin/env bash
# Create .venv (if missing) and install sheetsim into it, editable, with the given extras.
#   scripts/setup.sh          runtime only
#   scripts/setup.sh test     with the test dependencies
set -euo pipefail
cd "$(dirname "$0")/.."
extras="${1:-}"
if [ ! -x .venv/bin/python ]; then
    echo "setup: creating .venv"
    python3 -m venv .venv
fi
spec="."
[ -n "$extras" ] && spec=".[${extras}]"
echo "setup: installing sheetsim${extras:+ [$extras]}"
.venv/bin/python -m pip install --quiet --disable-pip-version-check -e "$spec"
