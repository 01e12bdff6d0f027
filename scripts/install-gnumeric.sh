#!/bin/sh
# Install Gnumeric's ssconvert: tests/test_readback.py checks that a workbook Gnumeric
# converted (its own XML spelling of every formula) reads back as unedited.
# Idempotent: exits at once when ssconvert is already there.
set -eu

if [ -x /usr/bin/ssconvert ]; then
    echo "install-gnumeric: /usr/bin/ssconvert already present, nothing to do"
    exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
    SUDO=
elif command -v sudo >/dev/null 2>&1; then
    SUDO=sudo
else
    echo "install-gnumeric: not root and sudo not found; install gnumeric" >&2
    exit 1
fi

echo "install-gnumeric: running apt-get update"
$SUDO apt-get update
echo "install-gnumeric: installing gnumeric"
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends gnumeric

if [ -x /usr/bin/ssconvert ]; then
    echo "install-gnumeric: done"
else
    echo "install-gnumeric: installed, but /usr/bin/ssconvert is missing" >&2
    exit 1
fi
